//! The calendar part's growth with the state of charge, from storage tests
//! ([`crate::data::storage_tests`]).
//!
//! A cell stored at one state of charge s loses q = K(s)·tᵖ of its capacity after t days. With
//! one p shared by all states of charge and one ln K per state of charge, least squares of
//!
//! ```text
//! ln q = ln K(s) + p·ln t
//! ```
//!
//! gives p = Σ (ln t − mean_s ln t)(ln q − mean_s ln q) / Σ (ln t − mean_s ln t)² (means over
//! each state of charge's checks) and ln K(s) = mean_s ln q − p·mean_s ln t. A straight line
//! through ln K(s) by least squares gives d ln K / d s. The rate at a loss q is
//! p·K^(1/p)·q^(1 − 1/p), so at a given state of the cell the calendar rate grows as
//! K(s)^(1/p) = e^(k·s) with k = (d ln K / d s) / p: the model's
//! `[model] calendar_soc_exponent`. Checks at day 0 (the reference) are not fitted.
//!
//! Constant-soc tests give the cell's response to the state of charge it rests at now only
//! where one loss mechanism ages it: a cell whose loss comes from several states (an LFP cell
//! model's three) needs tests that move stored cells from one state of charge to another.

use serde::Serialize;

use crate::data::storage_tests::StorageCheck;

/// One state of charge of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StorageLevel {
    pub soc: f64,
    /// Checks fitted (day > 0).
    pub checks: usize,
    pub last_days: f64,
    /// 1 − relative capacity at the last check.
    pub last_loss: f64,
    pub ln_k: f64,
    /// ln K(s) minus the straight line through all of them.
    pub off_line: f64,
    /// This state of charge's own power of time (None with checks on one day only): where
    /// the levels' p differ, the loss is not one power law of time (several mechanisms).
    pub own_p: Option<f64>,
}

/// The fit of the tests at one temperature.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StorageLaw {
    /// The storage temperature, if the table gives one.
    pub celsius: Option<f64>,
    pub levels: Vec<StorageLevel>,
    /// The power of time, q ∝ tᵖ.
    pub p: f64,
    /// d ln K / d soc, per unit of state of charge.
    pub ln_k_slope: f64,
    /// k = (d ln K / d soc) / p.
    pub calendar_soc_exponent: f64,
}

/// The laws of a storage-test table: what `v2g storage-law --json` prints beside the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StorageFit {
    /// Rows of the table (day-0 checks included).
    pub checks: usize,
    /// One fit per storage temperature, in increasing temperature.
    pub laws: Vec<StorageLaw>,
}

impl StorageFit {
    pub fn of(checks: &[StorageCheck]) -> Result<Self, StorageFitError> {
        Ok(Self {
            checks: checks.len(),
            laws: fit(checks)?,
        })
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StorageFitError {
    #[error(
        "{at}: tests at {found} state(s) of charge; the law needs checks after storage at two or more"
    )]
    OneLevel { at: String, found: usize },
    #[error(
        "{at}: each state of charge was checked after one storage time only; p needs two or more check days at one state of charge at least"
    )]
    OneDay { at: String },
    #[error(
        "{at}: the loss does not grow with the storage time (p = {p:.3}); check the days and capacities"
    )]
    NotGrowing { at: String, p: f64 },
}

/// Fits the law at each storage temperature (one fit when the table gives none), in
/// increasing temperature.
pub fn fit(checks: &[StorageCheck]) -> Result<Vec<StorageLaw>, StorageFitError> {
    let mut temperatures: Vec<Option<f64>> = Vec::new();
    for c in checks {
        if !temperatures.contains(&c.celsius) {
            temperatures.push(c.celsius);
        }
    }
    temperatures.sort_by(|a, b| a.unwrap_or(f64::NAN).total_cmp(&b.unwrap_or(f64::NAN)));
    temperatures
        .into_iter()
        .map(|celsius| {
            let group: Vec<&StorageCheck> =
                checks.iter().filter(|c| c.celsius == celsius).collect();
            fit_one(celsius, &group)
        })
        .collect()
}

/// A spread of ln t below this is one check day.
const MIN_SPREAD: f64 = 1e-12;

/// Means and centred sums of one state of charge's (ln t, ln q).
struct Moments {
    mean_x: f64,
    mean_y: f64,
    sxx: f64,
    sxy: f64,
}

impl Moments {
    fn of(xy: &[(f64, f64)]) -> Self {
        let n = xy.len() as f64;
        let mean_x = xy.iter().map(|p| p.0).sum::<f64>() / n;
        let mean_y = xy.iter().map(|p| p.1).sum::<f64>() / n;
        Self {
            mean_x,
            mean_y,
            sxx: xy.iter().map(|(x, _)| (x - mean_x) * (x - mean_x)).sum(),
            sxy: xy.iter().map(|(x, y)| (x - mean_x) * (y - mean_y)).sum(),
        }
    }
}

fn fit_one(celsius: Option<f64>, checks: &[&StorageCheck]) -> Result<StorageLaw, StorageFitError> {
    let at = celsius.map_or("storage tests".to_string(), |t| {
        format!("storage at {t} °C")
    });
    let mut socs: Vec<f64> = Vec::new();
    for c in checks.iter().filter(|c| c.days > 0.0) {
        if !socs.contains(&c.soc) {
            socs.push(c.soc);
        }
    }
    socs.sort_by(f64::total_cmp);
    if socs.len() < 2 {
        return Err(StorageFitError::OneLevel {
            at,
            found: socs.len(),
        });
    }
    // Each state of charge's checks after storage.
    let groups: Vec<Vec<&StorageCheck>> = socs
        .iter()
        .map(|&s| {
            checks
                .iter()
                .copied()
                .filter(|c| c.soc == s && c.days > 0.0)
                .collect()
        })
        .collect();
    // Per state of charge: the means of ln t and ln q and the sums Σ(ln t − mean)² and
    // Σ(ln t − mean)(ln q − mean), whose totals give the shared p.
    let moments: Vec<Moments> = groups
        .iter()
        .map(|g| {
            let xy: Vec<(f64, f64)> = g
                .iter()
                .map(|c| (c.days.ln(), (1.0 - c.relative_capacity).ln()))
                .collect();
            Moments::of(&xy)
        })
        .collect();
    let sxx: f64 = moments.iter().map(|m| m.sxx).sum();
    let sxy: f64 = moments.iter().map(|m| m.sxy).sum();
    // Days that differ by rounding only carry no information on p.
    if sxx <= MIN_SPREAD {
        return Err(StorageFitError::OneDay { at });
    }
    let p = sxy / sxx;
    if p.is_nan() || p <= 0.0 {
        return Err(StorageFitError::NotGrowing { at, p });
    }
    let ln_k: Vec<f64> = moments.iter().map(|m| m.mean_y - p * m.mean_x).collect();
    let n = socs.len() as f64;
    let (ms, mk) = (socs.iter().sum::<f64>() / n, ln_k.iter().sum::<f64>() / n);
    let slope = socs
        .iter()
        .zip(&ln_k)
        .map(|(s, k)| (s - ms) * (k - mk))
        .sum::<f64>()
        / socs.iter().map(|s| (s - ms) * (s - ms)).sum::<f64>();
    let levels = socs
        .iter()
        .zip(&ln_k)
        .zip(groups.iter().zip(&moments))
        .map(|((&soc, &lk), (group, m))| {
            let last = group.iter().max_by(|a, b| a.days.total_cmp(&b.days));
            StorageLevel {
                soc,
                checks: group.len(),
                last_days: last.map_or(f64::NAN, |c| c.days),
                last_loss: last.map_or(f64::NAN, |c| 1.0 - c.relative_capacity),
                ln_k: lk,
                off_line: lk - (mk + slope * (soc - ms)),
                own_p: (m.sxx > MIN_SPREAD).then(|| m.sxy / m.sxx),
            }
        })
        .collect();
    Ok(StorageLaw {
        celsius,
        levels,
        p,
        ln_k_slope: slope,
        calendar_soc_exponent: slope / p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(soc: f64, days: f64, loss: f64, celsius: Option<f64>) -> StorageCheck {
        StorageCheck {
            soc,
            days,
            relative_capacity: 1.0 - loss,
            celsius,
        }
    }

    /// Exact q = e^(a + b·s)·tᵖ at a few states of charge and days.
    fn exact(a: f64, b: f64, p: f64, celsius: Option<f64>) -> Vec<StorageCheck> {
        let mut rows = vec![];
        for s in [0.2, 0.5, 0.8] {
            rows.push(check(s, 0.0, 0.0, celsius));
            for t in [30.0, 90.0, 300.0] {
                rows.push(check(s, t, (a + b * s).exp() * f64::powf(t, p), celsius));
            }
        }
        rows
    }

    #[test]
    fn an_exact_power_law_is_recovered() {
        let laws = fit(&exact(-7.0, 1.2, 0.5, None)).unwrap();
        assert_eq!(laws.len(), 1);
        let law = &laws[0];
        assert!((law.p - 0.5).abs() < 1e-12, "p {}", law.p);
        assert!((law.ln_k_slope - 1.2).abs() < 1e-12);
        assert!((law.calendar_soc_exponent - 2.4).abs() < 1e-12);
        assert!(law.levels.iter().all(|l| l.off_line.abs() < 1e-12));
        assert!(
            law.levels
                .iter()
                .all(|l| (l.own_p.unwrap() - 0.5).abs() < 1e-12)
        );
        assert_eq!(law.levels[0].checks, 3);
        assert_eq!(law.levels[2].last_days, 300.0);
    }

    #[test]
    fn temperatures_are_fitted_apart_in_increasing_order() {
        let mut rows = exact(-6.0, 0.3, 0.7, Some(45.0));
        rows.extend(exact(-7.0, 1.2, 0.5, Some(25.0)));
        let laws = fit(&rows).unwrap();
        let ks: Vec<(Option<f64>, f64)> = laws
            .iter()
            .map(|l| (l.celsius, l.calendar_soc_exponent))
            .collect();
        assert_eq!(ks.len(), 2);
        assert_eq!(ks[0].0, Some(25.0));
        assert!((ks[0].1 - 2.4).abs() < 1e-12);
        assert!((ks[1].1 - 0.3 / 0.7).abs() < 1e-12);
    }

    #[test]
    fn a_curved_ln_k_is_reported_off_the_line() {
        let mut rows = vec![];
        for (s, ln_k) in [(0.2, -7.0), (0.5, -6.0), (0.8, -7.0)] {
            for t in [30.0, 300.0] {
                rows.push(check(s, t, f64::exp(ln_k) * f64::powf(t, 0.5), None));
            }
        }
        let law = &fit(&rows).unwrap()[0];
        assert!(law.ln_k_slope.abs() < 1e-12);
        assert!((law.levels[1].off_line - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn too_few_levels_or_days_and_a_shrinking_loss_are_refused() {
        let one_level: Vec<StorageCheck> = exact(-7.0, 1.2, 0.5, None)
            .into_iter()
            .filter(|c| c.soc == 0.5)
            .collect();
        assert!(matches!(
            fit(&one_level),
            Err(StorageFitError::OneLevel { found: 1, .. })
        ));
        let one_day: Vec<StorageCheck> = exact(-7.0, 1.2, 0.5, None)
            .into_iter()
            .filter(|c| c.days == 0.0 || c.days == 90.0)
            .collect();
        assert!(matches!(fit(&one_day), Err(StorageFitError::OneDay { .. })));
        let shrinking = exact(-7.0, 1.2, -0.2, None);
        assert!(matches!(
            fit(&shrinking),
            Err(StorageFitError::NotGrowing { .. })
        ));
    }
}
