//! The history temperature a session does not give: what the training cells' history was at
//! the session's temperature.
//!
//! A model with the history input prices a battery that lived warmer as ageing slower now,
//! e^(h·T_history) with h < 0. A session without `history_temperature_c` gets the
//! least-squares line of the training rows' history temperature on their temperature,
//! weighted by duration:
//!
//! ```text
//! T_history ≈ H̄ + b·(T − T̄),   b = cov(T, H) / var(T)
//! ```
//!
//! b is the share of the training cells' temperature spread that their climates (not the
//! seasons and days) make up: a warm session is partly a warm climate and partly a warm
//! day. It is the model's best guess for a battery used as the training cells were; one
//! that lived in a climate outside theirs is priced right only with its own history.

use serde::{Deserialize, Serialize};

/// The line T_history ≈ mean_history_c + slope·(T − mean_temperature_c).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryPrior {
    pub mean_temperature_c: f64,
    pub mean_history_c: f64,
    pub slope: f64,
}

impl HistoryPrior {
    /// The duration-weighted least-squares line through (temperature, history, hours)
    /// rows; None without two distinct temperatures.
    pub fn fit(rows: impl Iterator<Item = (f64, f64, f64)>) -> Option<Self> {
        let (mut w, mut t, mut h, mut tt, mut th) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (temperature, history, hours) in rows {
            w += hours;
            t += hours * temperature;
            h += hours * history;
            tt += hours * temperature * temperature;
            th += hours * temperature * history;
        }
        if w <= 0.0 {
            return None;
        }
        let (mean_t, mean_h) = (t / w, h / w);
        let var_t = tt / w - mean_t * mean_t;
        (var_t > 1e-9).then(|| Self {
            mean_temperature_c: mean_t,
            mean_history_c: mean_h,
            slope: (th / w - mean_t * mean_h) / var_t,
        })
    }

    /// The history temperature of a battery used as the training cells were, at a mean
    /// temperature of `temperature_c` now.
    pub fn impute(&self, temperature_c: f64) -> f64 {
        self.mean_history_c + self.slope * (temperature_c - self.mean_temperature_c)
    }
}

#[cfg(test)]
mod tests {
    use super::HistoryPrior;

    #[test]
    fn the_line_recovers_an_exact_relation_and_weights_by_duration() {
        let rows = [(10.0, 14.0, 1.0), (20.0, 19.0, 1.0), (30.0, 24.0, 2.0)];
        let prior = HistoryPrior::fit(rows.into_iter()).unwrap();
        assert!((prior.slope - 0.5).abs() < 1e-12);
        assert!((prior.impute(40.0) - 29.0).abs() < 1e-9);
        // Weighted means: T̄ = (10 + 20 + 60) / 4.
        assert!((prior.mean_temperature_c - 22.5).abs() < 1e-12);
    }

    #[test]
    fn one_temperature_gives_no_line() {
        assert_eq!(HistoryPrior::fit([(20.0, 15.0, 3.0)].into_iter()), None);
        assert_eq!(HistoryPrior::fit(std::iter::empty()), None);
    }
}
