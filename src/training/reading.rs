//! How a reference discharge reads the capacity: the fade, and the cell's temperature.
//!
//! A reference test discharges the cell at a fixed current to a cut-off voltage. A warmer cell
//! has less internal resistance and reaches the cut-off later, so it reads a larger capacity
//! than the same cell at the first reference's temperature:
//!
//! ```text
//! Q_read,k / Q₀ = 1 − F_k + β·(T_k − T₀)
//! ```
//!
//! with F_k the cumulative fade up to reference k, T_k the reference discharge's mean cell
//! temperature and β ≥ 0 (fraction of Q₀ per K). Cells whose references ran in a chamber at
//! one temperature carry no information on β (it stays 0); cells referenced through the
//! seasons would otherwise have their summer readings pull the fade down and their winter
//! readings push it up. β is a property of the measurement, not of ageing: schedules never
//! use it.
//!
//! β is fitted only when some training cell's references lie at least
//! [`MIN_READING_SPAN_K`] apart. In a chamber the references differ by the tenths of a kelvin
//! of their self-heating, which grows as the cell ages: those offsets follow the fade itself,
//! and a β fitted on them takes over part of the fade (the paper's lab cells, 0.07–0.2 K
//! apart, gave 2.4 % of Q₀ per K, a hundred times the 1.7e-4 to 2.0e-4 per K of the EV cells'
//! generator).

use serde::{Deserialize, Serialize};

use crate::data::PreparedCell;

/// The least spread of one cell's reference temperatures (K) for which β is fitted. Below
/// it a β of the EV cells' size moves a reading by less than 4e-4 of Q₀.
pub const MIN_READING_SPAN_K: f64 = 2.0;

/// The largest spread max − min of one cell's reference temperatures (K) among `cells`.
pub fn reference_span_k(cells: &[&PreparedCell]) -> f64 {
    cells
        .iter()
        .map(|cell| {
            let temperatures = cell.curve.references.iter().map(|r| r.temperature_c);
            let max = temperatures.clone().fold(f64::NEG_INFINITY, f64::max);
            let min = temperatures.fold(f64::INFINITY, f64::min);
            max - min
        })
        .fold(0.0, f64::max)
}

/// How [`crate::training::dataset::FadeTargets::loss`] chooses β.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// The least-squares β ≥ 0 of these cells for the current rates (training cells; 0 when
    /// their references lie within [`MIN_READING_SPAN_K`]).
    Fitted,
    /// A β found on other cells (validation against the training cells' β).
    Given(f64),
}

/// The β of a checkpoint's two networks, `reading.json` (fraction of Q₀ per K).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ReadingSensitivity {
    pub picnn_per_k: f64,
    pub mlp_per_k: f64,
}

/// The least-squares β ≥ 0 of residuals e (predicted minus measured cumulative fade) on the
/// reference temperature offsets d, argmin_β Σ (e − β·d)² clamped at 0, from the moment Σ d·e
/// and Σ d² (0 when Σ d² = 0).
pub fn fitted_per_k(moment: f64, offsets_energy: f64) -> f64 {
    if offsets_energy > 0.0 {
        (moment / offsets_energy).max(0.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_at_one_temperature_leave_the_reading_at_zero() {
        assert_eq!(fitted_per_k(0.0, 0.0), 0.0);
        assert_eq!(fitted_per_k(3.0, 0.0), 0.0);
    }

    #[test]
    fn a_reading_that_falls_with_temperature_is_clamped() {
        assert_eq!(fitted_per_k(-2.0, 4.0), 0.0);
        assert_eq!(fitted_per_k(2.0, 4.0), 0.5);
    }
}
