//! One power of the clock shared by an ageing test's levels: the fit that
//! [`super::storage_law`] and [`super::cycle_law`] share.
//!
//! A cell tested at one level (a state of charge, a depth of discharge) loses q = K·clockᵖ of
//! its capacity. With one p shared by all levels and one ln K per level, least squares of
//!
//! ```text
//! ln q = ln K(level) + p·ln clock
//! ```
//!
//! gives p = Σ (ln c − mean_l ln c)(ln q − mean_l ln q) / Σ (ln c − mean_l ln c)² (means over
//! each level's checks) and ln K(level) = mean_l ln q − p·mean_l ln c. Checks at clock 0 (the
//! first check) are not fitted. Where the fade grows as a power of the clock, the rate at a
//! loss q is p·K^(1/p)·q^(1 − 1/p): at a given state of the cell the rate grows as K^(1/p),
//! so a law in ln K becomes the rate's law divided by p.

use serde::Serialize;

use crate::data::ageing_tests::AgeingCheck;

/// One level of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LevelFit {
    /// The state of charge or depth of discharge, per unit.
    pub level: f64,
    /// Checks fitted (clock > 0).
    pub checks: usize,
    /// The clock (days, equivalent full cycles) of the last check.
    pub last_clock: f64,
    /// The loss at the last check ([`AgeingCheck::loss`]).
    pub last_loss: f64,
    pub ln_k: f64,
    /// This level's own power of the clock (None with checks at one clock only): where the
    /// levels' p differ, the loss is not one power law (several mechanisms).
    pub own_p: Option<f64>,
}

/// The shared power p and each level's ln K.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledFit {
    /// In increasing level.
    pub levels: Vec<LevelFit>,
    pub p: f64,
}

/// Why a table gives no law: `at` names the tests ("storage at 25 °C"), `level` and `clock`
/// what they vary ("state of charge", "storage time").
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawFitError {
    #[error("{at}: tests at {found} {level} level(s); the law needs checks at two or more")]
    OneLevel {
        at: String,
        found: usize,
        level: &'static str,
    },
    #[error(
        "{at}: each {level} has checks after one {clock} only; p needs checks after two or more {clock}s at one {level} at least"
    )]
    OneClock {
        at: String,
        level: &'static str,
        clock: &'static str,
    },
    #[error(
        "{at}: the loss does not grow with the {clock} (p = {p:.3}); check the {clock} and capacities"
    )]
    NotGrowing {
        at: String,
        p: f64,
        clock: &'static str,
    },
}

/// What a law's tests are and vary, in its errors.
#[derive(Debug, Clone, Copy)]
pub struct Words {
    /// The tests of a table without temperatures: "storage tests".
    pub tests: &'static str,
    /// Before a temperature: "storage at".
    pub at: &'static str,
    pub level: &'static str,
    pub clock: &'static str,
}

/// One temperature's pooled fit and the least-squares line of its ln K against x(level).
#[derive(Debug, Clone, PartialEq)]
pub struct LawLine {
    pub celsius: Option<f64>,
    pub fit: PooledFit,
    /// d ln K / d x.
    pub slope: f64,
    /// Per level, ln K minus the line.
    pub off_line: Vec<f64>,
}

/// Fits the checks at each temperature (one fit when the table gives none), in increasing
/// temperature, and a line through each fit's ln K against `x` of the level.
pub fn law_lines(
    checks: &[AgeingCheck],
    words: Words,
    x: fn(f64) -> f64,
) -> Result<Vec<LawLine>, LawFitError> {
    by_temperature(checks)
        .into_iter()
        .map(|(celsius, group)| {
            let at = celsius.map_or(words.tests.to_string(), |t| format!("{} {t} °C", words.at));
            let fit = pooled(&at, words, &group)?;
            let xy: Vec<(f64, f64)> = fit.levels.iter().map(|l| (x(l.level), l.ln_k)).collect();
            let m = Moments::of(&xy);
            let slope = m.sxy / m.sxx;
            let off_line = xy
                .iter()
                .map(|(x, y)| y - (m.mean_y + slope * (x - m.mean_x)))
                .collect();
            Ok(LawLine {
                celsius,
                fit,
                slope,
                off_line,
            })
        })
        .collect()
}

/// The checks grouped by temperature (one group when the table gives none), in increasing
/// temperature.
fn by_temperature(checks: &[AgeingCheck]) -> Vec<(Option<f64>, Vec<&AgeingCheck>)> {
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
            let group = checks.iter().filter(|c| c.celsius == celsius).collect();
            (celsius, group)
        })
        .collect()
}

/// A spread of ln clock below this is one check.
const MIN_SPREAD: f64 = 1e-12;

/// Means and centred sums of one level's (ln clock, ln q).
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

/// Fits one p and a ln K per level to the checks of one temperature (`at` in errors).
fn pooled(at: &str, words: Words, checks: &[&AgeingCheck]) -> Result<PooledFit, LawFitError> {
    let mut levels: Vec<f64> = Vec::new();
    for c in checks.iter().filter(|c| c.clock > 0.0) {
        if !levels.contains(&c.level) {
            levels.push(c.level);
        }
    }
    levels.sort_by(f64::total_cmp);
    if levels.len() < 2 {
        return Err(LawFitError::OneLevel {
            at: at.to_string(),
            found: levels.len(),
            level: words.level,
        });
    }
    let groups: Vec<Vec<&AgeingCheck>> = levels
        .iter()
        .map(|&l| {
            checks
                .iter()
                .copied()
                .filter(|c| c.level == l && c.clock > 0.0)
                .collect()
        })
        .collect();
    // Per level: the means of ln clock and ln q and the centred sums, whose totals give p.
    let moments: Vec<Moments> = groups
        .iter()
        .map(|g| {
            let xy: Vec<(f64, f64)> = g.iter().map(|c| (c.clock.ln(), c.loss().ln())).collect();
            Moments::of(&xy)
        })
        .collect();
    let sxx: f64 = moments.iter().map(|m| m.sxx).sum();
    let sxy: f64 = moments.iter().map(|m| m.sxy).sum();
    // Clocks that differ by rounding only carry no information on p.
    if sxx <= MIN_SPREAD {
        return Err(LawFitError::OneClock {
            at: at.to_string(),
            level: words.level,
            clock: words.clock,
        });
    }
    let p = sxy / sxx;
    if p.is_nan() || p <= 0.0 {
        return Err(LawFitError::NotGrowing {
            at: at.to_string(),
            p,
            clock: words.clock,
        });
    }
    let levels = levels
        .iter()
        .zip(groups.iter().zip(&moments))
        .map(|(&level, (group, m))| {
            let last = group.iter().max_by(|a, b| a.clock.total_cmp(&b.clock));
            LevelFit {
                level,
                checks: group.len(),
                last_clock: last.map_or(f64::NAN, |c| c.clock),
                last_loss: last.map_or(f64::NAN, |c| c.loss()),
                ln_k: m.mean_y - p * m.mean_x,
                own_p: (m.sxx > MIN_SPREAD).then(|| m.sxy / m.sxx),
            }
        })
        .collect();
    Ok(PooledFit { levels, p })
}

/// A level's ln K this far off the line marks a law that the line follows only as a chord.
pub const CURVED: f64 = 0.1;
/// Levels whose own powers spread this far are not one power law.
pub const POWERS_SPREAD: f64 = 0.05;

/// What a fit shows beside its law that the held law does not carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Concern {
    /// The levels' own powers run from `low` to `high`: more than one loss mechanism.
    SeveralPowers { low: f64, high: f64 },
    /// A level's ln K lies up to `off` from the line: the law is curved.
    Curved { off: f64 },
}

/// The concerns of a fit whose levels have `own_p` (where known) and lie `off_line`.
pub fn concerns(
    own_p: impl IntoIterator<Item = f64>,
    off_line: impl IntoIterator<Item = f64>,
) -> Vec<Concern> {
    let range = own_p.into_iter().fold(None, |range, v| match range {
        None => Some((v, v)),
        Some((low, high)) => Some((f64::min(low, v), f64::max(high, v))),
    });
    let off = off_line.into_iter().map(f64::abs).fold(0.0, f64::max);
    let mut found = vec![];
    if let Some((low, high)) = range.filter(|(low, high)| high - low > POWERS_SPREAD) {
        found.push(Concern::SeveralPowers { low, high });
    }
    if off > CURVED {
        found.push(Concern::Curved { off });
    }
    found
}

/// The least-squares slope of `values` against `celsius` (per K); None unless the
/// temperatures differ.
pub fn slope_per_kelvin(celsius: &[f64], values: &[f64]) -> Option<f64> {
    let n = celsius.len() as f64;
    let mean_t = celsius.iter().sum::<f64>() / n;
    let mean_v = values.iter().sum::<f64>() / n;
    let spread: f64 = celsius.iter().map(|t| (t - mean_t).powi(2)).sum();
    (spread > 0.0).then(|| {
        celsius
            .iter()
            .zip(values)
            .map(|(t, v)| (t - mean_t) * (v - mean_v))
            .sum::<f64>()
            / spread
    })
}

/// A spread of an exponent between temperatures above this is named: the mean holds only
/// roughly.
const TEMPERATURE_SPREAD: f64 = 0.05;

/// What the means of the fits at several temperatures do not carry: each named exponent whose
/// (smallest, largest) over the temperatures lie more than [`TEMPERATURE_SPREAD`] apart.
pub fn spread_concerns(ranges: &[(&str, (f64, f64))]) -> Vec<String> {
    ranges
        .iter()
        .filter(|(_, (low, high))| high - low > TEMPERATURE_SPREAD)
        .map(|(name, (low, high))| {
            format!(
                "the temperatures' fits differ in {name} ({low:.3}–{high:.3}): the model holds their mean at every temperature"
            )
        })
        .collect()
}

/// The smallest and largest of `values`.
pub fn range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_exponents_spread_beyond_the_limit_are_named() {
        let named = spread_concerns(&[("p", (0.50, 0.56)), ("k", (2.00, 2.04))]);
        assert_eq!(named.len(), 1, "{named:?}");
        assert!(
            named[0].contains("differ in p (0.500–0.560)"),
            "{}",
            named[0]
        );
        assert!(spread_concerns(&[("γ", (1.40, 1.44))]).is_empty());
    }

    #[test]
    fn the_slope_per_kelvin_is_the_least_squares_line_and_needs_two_temperatures() {
        let slope = slope_per_kelvin(&[10.0, 25.0, 35.0], &[1.0, 1.3, 1.5]).unwrap();
        // Σ(t − 23.33)(v − 1.2667) / Σ(t − 23.33)²
        assert!((slope - 0.02).abs() < 1e-3, "{slope}");
        assert!(slope_per_kelvin(&[25.0, 25.0], &[1.0, 2.0]).is_none());
        assert_eq!(range([0.3, -1.0, 2.0]), (-1.0, 2.0));
    }

    #[test]
    fn concerns_start_past_their_thresholds() {
        assert!(concerns([0.5, 0.549], [0.1, -0.1]).is_empty());
        assert_eq!(
            concerns([0.5, 0.5501], [0.0]),
            [Concern::SeveralPowers {
                low: 0.5,
                high: 0.5501
            }]
        );
        assert_eq!(concerns([], [0.05, -0.11]), [Concern::Curved { off: 0.11 }]);
    }
}
