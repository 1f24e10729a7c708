//! κ, the depth's weight in the window term, from the cycle tests' law and the training
//! cells' own windows.
//!
//! Cycle-ageing tests over depths give the wear per equivalent full cycle ∝ D^(γ−1)
//! ([`super::cycle_law`]). For a 24-h window that moves Θ (in and out, per unit of capacity)
//! over a depth D, the law they state is the throughput times the depth's stress,
//! Θ·D^(γ−1). That product is not convex in the schedule; the window term
//! (Θ + κ·D + ε)^γ − ε^γ is, and along one excursion (Θ = 2D) both grow as D^γ. κ sets how
//! the term parts from the product when a window moves more or less than one cycle, which
//! full cycles do not show. It is chosen so that the term follows the product over the
//! windows the training cells had, by weighted least squares of the logarithms (a common
//! scale is free: it is the window term's β, which training fits):
//!
//! ```text
//! κ = argmin Σᵢ wᵢ·(rᵢ − r̄)²,   rᵢ = ln((Θᵢ + κ·Dᵢ + ε)^γ − ε^γ) − ln(Θᵢ·Dᵢ^(γ−1)),
//! wᵢ = Θᵢ·Dᵢ^(γ−1) / Σⱼ Θⱼ·Dⱼ^(γ−1),   r̄ = Σᵢ wᵢ·rᵢ
//! ```
//!
//! over ln κ in [ln κ_min, ln κ_max] by Brent's method (argmin). The weights are each window's
//! share of the law's wear, so the windows that wear the cell decide, not the idle ones.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use serde::{Deserialize, Serialize};

use crate::data::windows::WindowTable;
use crate::model::weights::DepthWeights;

/// The range κ is sought in: below it the depth hardly counts beside the charge moved,
/// above it the charge moved hardly counts beside the depth.
pub const DEPTH_WEIGHT_RANGE: (f64, f64) = (0.01, 100.0);

/// Windows that moved less than this share of the capacity, or swung over less, carry no
/// law to fit (rest days).
const MIN_WINDOW_SWING: f64 = 1e-3;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DepthWeightError {
    #[error(
        "the training cells have {found} window(s) that moved charge over a depth of at least {MIN_WINDOW_SWING}; the depth weight needs two or more: give laws.depth_weight = κ"
    )]
    TooFewWindows { found: usize },
    #[error("the depth weight's fit failed: {0}")]
    Search(String),
}

/// The fitted κ and how closely the window term then follows the tests' law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthWeightFit {
    pub depth_weight: f64,
    /// √(Σ wᵢ·(rᵢ − r̄)²) at κ: the wear-weighted RMS of ln(term / law) about its mean.
    pub rms_log_error: f64,
    /// Windows fitted.
    pub windows: usize,
}

/// κ for the window term of exponent `exponent` (γ ≥ 1) over the training cells' windows.
pub fn fit_depth_weight(
    exponent: f64,
    windows: &[&WindowTable],
) -> Result<DepthWeightFit, DepthWeightError> {
    let swings: Vec<(f64, f64)> = windows
        .iter()
        .flat_map(|w| w.moved.iter().copied().zip(w.depth.iter().copied()))
        .filter(|&(moved, depth)| moved >= MIN_WINDOW_SWING && depth >= MIN_WINDOW_SWING)
        .collect();
    if swings.len() < 2 {
        return Err(DepthWeightError::TooFewWindows {
            found: swings.len(),
        });
    }
    let misfit = Misfit::new(exponent, swings);
    let (low, high) = DEPTH_WEIGHT_RANGE;
    let result = Executor::new(&misfit, BrentOpt::new(low.ln(), high.ln()))
        .configure(|state| state.max_iters(200))
        .run()
        .map_err(|e| DepthWeightError::Search(e.to_string()))?;
    let ln_kappa = *result
        .state()
        .get_best_param()
        .ok_or_else(|| DepthWeightError::Search("no best point".into()))?;
    Ok(DepthWeightFit {
        depth_weight: ln_kappa.exp(),
        rms_log_error: misfit.variance(ln_kappa.exp()).sqrt(),
        windows: misfit.swings.len(),
    })
}

/// The weighted variance of ln(term / law) as a function of ln κ.
struct Misfit {
    exponent: f64,
    /// (Θ, D, ln law, weight) of each window.
    swings: Vec<(f64, f64, f64, f64)>,
}

impl Misfit {
    fn new(exponent: f64, swings: Vec<(f64, f64)>) -> Self {
        let laws: Vec<f64> = swings
            .iter()
            .map(|&(moved, depth)| moved * depth.powf(exponent - 1.0))
            .collect();
        let total: f64 = laws.iter().sum();
        let swings = swings
            .iter()
            .zip(&laws)
            .map(|(&(moved, depth), &law)| (moved, depth, law.ln(), law / total))
            .collect();
        Self { exponent, swings }
    }

    fn variance(&self, kappa: f64) -> f64 {
        // The window term at β = 1: its scale is the one the residuals' mean takes off.
        let term = DepthWeights {
            beta: 1.0,
            gamma: self.exponent,
            kappa,
        };
        let residuals: Vec<(f64, f64)> = self
            .swings
            .iter()
            .map(|&(moved, depth, ln_law, weight)| {
                let wear = term.swing(moved + kappa * depth).0;
                (wear.ln() - ln_law, weight)
            })
            .collect();
        let mean: f64 = residuals.iter().map(|(r, w)| r * w).sum();
        residuals.iter().map(|(r, w)| w * (r - mean).powi(2)).sum()
    }
}

impl CostFunction for &Misfit {
    type Param = f64;
    type Output = f64;

    fn cost(&self, ln_kappa: &f64) -> Result<f64, argmin::core::Error> {
        Ok(self.variance(ln_kappa.exp()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(swings: &[(f64, f64)]) -> WindowTable {
        WindowTable {
            interval: vec![0; swings.len()],
            age_days: vec![0.0; swings.len()],
            temperature_c: vec![25.0; swings.len()],
            efc: vec![0.0; swings.len()],
            moved: swings.iter().map(|s| s.0).collect(),
            depth: swings.iter().map(|s| s.1).collect(),
        }
    }

    /// Windows that charge only (Θ = D), cycle once (2D) or twice (4D), at several depths.
    fn mixed_days() -> WindowTable {
        let mut swings = vec![];
        for depth in [0.05, 0.1, 0.2, 0.35, 0.5, 0.7] {
            for cycles in [0.5, 1.0, 2.0] {
                swings.push((2.0 * cycles * depth, depth));
            }
        }
        table(&swings)
    }

    #[test]
    fn the_weight_is_the_minimum_of_the_misfit_over_its_range() {
        let days = mixed_days();
        for exponent in [1.44, 2.45, 3.0] {
            let fit = fit_depth_weight(exponent, &[&days]).unwrap();
            let misfit = Misfit::new(
                exponent,
                days.moved
                    .iter()
                    .copied()
                    .zip(days.depth.iter().copied())
                    .collect(),
            );
            let (low, high) = DEPTH_WEIGHT_RANGE;
            let grid_best = (0..=4000)
                .map(|i| (low.ln() + (high.ln() - low.ln()) * i as f64 / 4000.0).exp())
                .min_by(|a, b| misfit.variance(*a).total_cmp(&misfit.variance(*b)))
                .unwrap();
            assert!(
                (fit.depth_weight / grid_best - 1.0).abs() < 0.01,
                "γ {exponent}: {fit:?}, grid {grid_best}"
            );
            assert!(fit.rms_log_error <= misfit.variance(grid_best).sqrt() + 1e-9);
            assert_eq!(fit.windows, 18);
        }
    }

    #[test]
    fn a_steeper_depth_law_weighs_the_depth_more() {
        // Along the product Θ·D^(γ−1) a charge-only window costs half a cycle whatever γ;
        // the term ((1 + κ)/(2 + κ))^γ keeps that half only with κ growing with γ.
        let days = mixed_days();
        let kappa = |g| fit_depth_weight(g, &[&days]).unwrap().depth_weight;
        assert!(kappa(1.5) < kappa(2.5) && kappa(2.5) < kappa(3.5));
    }

    #[test]
    fn rest_days_alone_are_refused() {
        let rest = table(&[(0.0, 0.0), (1e-4, 0.2), (0.3, 0.0)]);
        assert_eq!(
            fit_depth_weight(2.45, &[&rest]),
            Err(DepthWeightError::TooFewWindows { found: 0 })
        );
    }
}
