//! The calendar part's growth with the state of charge, from storage tests
//! ([`crate::data::ageing_tests::STORAGE_TESTS`]).
//!
//! A cell stored at one state of charge s loses q = K(s)·tᵖ of its capacity after t days:
//! [`super::power_fit::pooled`] fits one p and ln K(s) per state of charge, and a straight
//! line through ln K(s) by least squares gives d ln K / d s. The rate at a loss q is
//! p·K^(1/p)·q^(1 − 1/p), so at a given state of the cell the calendar rate grows as
//! K(s)^(1/p) = e^(k·s) with k = (d ln K / d s) / p: the model's
//! `[model] calendar_soc_exponent`. At a constant state of charge and temperature the rate
//! falls with storage time as t^(p − 1): the model's `[model] calendar_age_exponent`, its
//! calendar part's power law in age (capacity records of cells that age together with their
//! use fix it only loosely).
//!
//! Constant-soc tests give the cell's response to the state of charge it rests at now only
//! where one loss mechanism ages it: a cell whose loss comes from several states (an LFP cell
//! model's three) needs tests that move stored cells from one state of charge to another.

use serde::Serialize;

use super::power_fit::{
    Concern, LawFitError, Words, concerns, law_lines, range, slope_per_kelvin, spread_concerns,
};
use crate::data::ageing_tests::AgeingCheck;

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
    /// p − 1: the calendar rate ∝ t^(p − 1) at a constant state.
    pub calendar_age_exponent: f64,
}

/// The laws of a storage-test table: what `v2g storage-law --json` prints beside the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StorageFit {
    /// Rows of the table (day-0 checks included).
    pub checks: usize,
    /// One fit per storage temperature, in increasing temperature.
    pub laws: Vec<StorageLaw>,
    /// With tests at several temperatures: the one law a model holds for all of them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub across_temperatures: Option<StorageAcrossTemperatures>,
}

/// Storage tests at several temperatures as one law: the model's state-of-charge law does
/// not depend on the temperature, so k is the mean of the temperatures' fits, and the
/// calendar rate grows with it as e^(q·T).
///
/// At a given state of the cell the calendar rate grows as K^(1/p), so q = d ln K(s₀)/dT ÷ p̄:
/// the least-squares slope over the temperatures of each fit's line ln K = a + b·s at one
/// reference state of charge s₀ (the mean of the tested ones), divided by the mean power p̄.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StorageAcrossTemperatures {
    /// The storage temperatures, °C.
    pub celsius: Vec<f64>,
    /// Mean p.
    pub p: f64,
    /// Mean k.
    pub calendar_soc_exponent: f64,
    /// Mean p − 1.
    pub calendar_age_exponent: f64,
    /// s₀.
    pub reference_soc: f64,
    /// ln K(s₀) of each temperature.
    pub ln_k: Vec<f64>,
    /// q, per K: `[model] calendar_per_kelvin`.
    pub calendar_per_kelvin: f64,
    /// The smallest and largest p and k of the temperatures' fits.
    pub p_range: (f64, f64),
    pub calendar_soc_exponent_range: (f64, f64),
}

impl StorageAcrossTemperatures {
    /// None unless at least two fits have distinct temperatures.
    pub fn of(laws: &[StorageLaw]) -> Option<Self> {
        let celsius: Vec<f64> = laws.iter().map(|l| l.celsius).collect::<Option<_>>()?;
        let socs: Vec<f64> = laws
            .iter()
            .flat_map(|l| l.levels.iter().map(|level| level.soc))
            .collect();
        let reference = socs.iter().sum::<f64>() / socs.len() as f64;
        let ln_k: Vec<f64> = laws
            .iter()
            .map(|law| {
                let level = &law.levels[0];
                level.ln_k - level.off_line + law.ln_k_slope * (reference - level.soc)
            })
            .collect();
        let slope = slope_per_kelvin(&celsius, &ln_k)?;
        let n = laws.len() as f64;
        let p = laws.iter().map(|l| l.p).sum::<f64>() / n;
        Some(Self {
            p,
            calendar_age_exponent: p - 1.0,
            calendar_soc_exponent: laws.iter().map(|l| l.calendar_soc_exponent).sum::<f64>() / n,
            reference_soc: reference,
            calendar_per_kelvin: slope / p,
            p_range: range(laws.iter().map(|l| l.p)),
            calendar_soc_exponent_range: range(laws.iter().map(|l| l.calendar_soc_exponent)),
            ln_k,
            celsius,
        })
    }

    /// What the means do not carry: p or k that differ between the temperatures.
    pub fn concerns(&self) -> Vec<String> {
        spread_concerns(&[("p", self.p_range), ("k", self.calendar_soc_exponent_range)])
    }
}

impl StorageLaw {
    /// k, if the tests show a calendar rate that grows with the state of charge (k > 0): the
    /// value `[model] calendar_soc_exponent` can hold.
    pub fn holdable_exponent(&self) -> Option<f64> {
        Some(self.calendar_soc_exponent).filter(|&k| k > 0.0)
    }

    /// p − 1, if the tests' loss grows as tᵖ with 0 < p ≤ 1: the value
    /// `[model] calendar_age_exponent` can hold (the calendar rate ∝ t^(p − 1) at a constant
    /// state of charge and temperature).
    pub fn holdable_age_exponent(&self) -> Option<f64> {
        Some(self.calendar_age_exponent).filter(|&e| e > -1.0 && e <= 0.0)
    }

    /// What the fit shows that a held k does not carry.
    pub fn concerns(&self) -> Vec<Concern> {
        concerns(
            self.levels.iter().filter_map(|l| l.own_p),
            self.levels.iter().map(|l| l.off_line),
        )
    }

    /// A concern in the words of storage tests.
    pub fn explain(concern: Concern) -> String {
        match concern {
            Concern::SeveralPowers { low, high } => format!(
                "the states of charge age with different powers of time ({low:.3}–{high:.3}): more than one loss mechanism, so these constant-soc tests may give another k than the cell's response to the state of charge it rests at now"
            ),
            Concern::Curved { off } => format!(
                "ln K is off its straight line by up to {off:.2}: e^(k·soc) follows this law only as a chord over the tested states of charge"
            ),
        }
    }
}

impl StorageFit {
    pub fn of(checks: &[AgeingCheck]) -> Result<Self, LawFitError> {
        let laws = fit(checks)?;
        Ok(Self {
            checks: checks.len(),
            across_temperatures: StorageAcrossTemperatures::of(&laws),
            laws,
        })
    }
}

const WORDS: Words = Words {
    tests: "storage tests",
    at: "storage at",
    level: "state of charge",
    clock: "storage time",
};

/// Fits the law at each storage temperature (one fit when the table gives none), in
/// increasing temperature.
pub fn fit(checks: &[AgeingCheck]) -> Result<Vec<StorageLaw>, LawFitError> {
    Ok(law_lines(checks, WORDS, |soc| soc)?
        .into_iter()
        .map(|line| StorageLaw {
            celsius: line.celsius,
            levels: line
                .fit
                .levels
                .iter()
                .zip(&line.off_line)
                .map(|(l, &off_line)| StorageLevel {
                    soc: l.level,
                    checks: l.checks,
                    last_days: l.last_clock,
                    last_loss: l.last_loss,
                    ln_k: l.ln_k,
                    off_line,
                    own_p: l.own_p,
                })
                .collect(),
            p: line.fit.p,
            ln_k_slope: line.slope,
            calendar_soc_exponent: line.slope / line.fit.p,
            calendar_age_exponent: line.fit.p - 1.0,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(soc: f64, days: f64, loss: f64, celsius: Option<f64>) -> AgeingCheck {
        AgeingCheck {
            level: soc,
            clock: days,
            relative_capacity: 1.0 - loss,
            celsius,
            calendar_loss: None,
        }
    }

    /// Exact q = e^(a + b·s)·tᵖ at a few states of charge and days.
    fn exact(a: f64, b: f64, p: f64, celsius: Option<f64>) -> Vec<AgeingCheck> {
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
        let one_level: Vec<AgeingCheck> = exact(-7.0, 1.2, 0.5, None)
            .into_iter()
            .filter(|c| c.level == 0.5)
            .collect();
        assert!(matches!(
            fit(&one_level),
            Err(LawFitError::OneLevel { found: 1, .. })
        ));
        let one_day: Vec<AgeingCheck> = exact(-7.0, 1.2, 0.5, None)
            .into_iter()
            .filter(|c| c.clock == 0.0 || c.clock == 90.0)
            .collect();
        assert!(matches!(fit(&one_day), Err(LawFitError::OneClock { .. })));
        let shrinking = exact(-7.0, 1.2, -0.2, None);
        assert!(matches!(
            fit(&shrinking),
            Err(LawFitError::NotGrowing { .. })
        ));
    }
}
