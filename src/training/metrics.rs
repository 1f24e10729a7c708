//! Goodness-of-fit metrics of a predicted capacity curve.
//!
//! - R² = 1 − Σ(f*ᵢ − fᵢ)² / Σ(f*ᵢ − f̄*)² (the paper's definition; f* measured, f predicted)
//! - RMSE = √(Σ(f*ᵢ − fᵢ)²/n), MAE = Σ|f*ᵢ − fᵢ|/n, in the unit of f (Ah for capacities)

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    #[error("{measured} measured values but {predicted} predictions")]
    LengthMismatch { measured: usize, predicted: usize },
    #[error("no values to compare")]
    Empty,
    #[error("the measured values are all equal ({value}): R² is undefined for a constant truth")]
    ConstantTruth { value: f64 },
    #[error("non-finite value at position {index}")]
    NonFinite { index: usize },
}

/// Fit of a predicted curve to a measured one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    pub r2: f64,
    pub rmse: f64,
    pub mae: f64,
    pub n: usize,
}

impl Fit {
    pub fn of(measured: &[f64], predicted: &[f64]) -> Result<Self, MetricError> {
        if measured.len() != predicted.len() {
            return Err(MetricError::LengthMismatch {
                measured: measured.len(),
                predicted: predicted.len(),
            });
        }
        if measured.is_empty() {
            return Err(MetricError::Empty);
        }
        if let Some(index) = measured
            .iter()
            .chain(predicted)
            .position(|v| !v.is_finite())
        {
            return Err(MetricError::NonFinite {
                index: index % measured.len(),
            });
        }
        let n = measured.len() as f64;
        let mean = measured.iter().sum::<f64>() / n;
        let total: f64 = measured.iter().map(|m| (m - mean).powi(2)).sum();
        if total == 0.0 {
            return Err(MetricError::ConstantTruth { value: mean });
        }
        let residual: f64 = measured
            .iter()
            .zip(predicted)
            .map(|(m, p)| (m - p).powi(2))
            .sum();
        let abs: f64 = measured
            .iter()
            .zip(predicted)
            .map(|(m, p)| (m - p).abs())
            .sum();
        Ok(Self {
            r2: 1.0 - residual / total,
            rmse: (residual / n).sqrt(),
            mae: abs / n,
            n: measured.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_fit_is_one() {
        let f = Fit::of(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((f.r2, f.rmse, f.mae, f.n), (1.0, 0.0, 0.0, 3));
    }

    #[test]
    fn predicting_the_mean_is_zero() {
        let f = Fit::of(&[1.0, 2.0, 3.0], &[2.0, 2.0, 2.0]).unwrap();
        assert!(f.r2.abs() < 1e-15);
        assert!((f.rmse - (2.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((f.mae - 2.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn worse_than_the_mean_is_negative() {
        assert!(Fit::of(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap().r2 < 0.0);
    }

    #[test]
    fn constant_truth_is_an_error_not_nan() {
        assert_eq!(
            Fit::of(&[2.0, 2.0], &[2.0, 2.1]),
            Err(MetricError::ConstantTruth { value: 2.0 })
        );
    }

    #[test]
    fn empty_and_mismatched_inputs_are_errors() {
        assert_eq!(Fit::of(&[], &[]), Err(MetricError::Empty));
        assert_eq!(
            Fit::of(&[1.0], &[1.0, 2.0]),
            Err(MetricError::LengthMismatch {
                measured: 1,
                predicted: 2
            })
        );
        assert_eq!(
            Fit::of(&[1.0, 2.0], &[1.0, f64::NAN]),
            Err(MetricError::NonFinite { index: 1 })
        );
    }
}
