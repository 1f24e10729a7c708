//! Scoring a fade-rate model on a cell: rebuild the cell's capacity curve from its usage
//! alone and compare it with the measured one.
//!
//! Q̂₀ = Q₀ (the first reference), Q̂ₖ₊₁ = Q₀·(1 − Σ_{j≤k} Σ_{rows n of interval j} rₙ·hₙ).
//! All references count as points (n = number of references), the first one included.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::metrics::Fit;
use crate::data::PreparedCell;
use crate::model::Conditions;
use crate::model::Normalization;
use crate::model::weights::PicnnWeights;

/// Raw conditions of a cell's usage rows.
pub fn conditions(cell: &PreparedCell) -> Conditions {
    Conditions {
        age_days: cell.usage.age_days.clone(),
        temperature_c: cell.usage.temperature_c.clone(),
        c_rate: cell.usage.c_rate.clone(),
    }
}

/// The capacity curve (Ah, one value per reference) implied by per-row fade rates.
pub fn predicted_capacity(cell: &PreparedCell, rates: &[f64]) -> Vec<f64> {
    let intervals = cell.curve.references.len() - 1;
    let mut fade = vec![0.0; intervals];
    for ((&k, &h), r) in cell.usage.interval.iter().zip(&cell.usage.hours).zip(rates) {
        if let Some(f) = fade.get_mut(k as usize) {
            *f += r * h;
        }
    }
    let q0 = cell.curve.initial_ah();
    let mut cumulative = 0.0;
    let mut curve = vec![q0];
    for f in fade {
        cumulative += f;
        curve.push(q0 * (1.0 - cumulative));
    }
    curve
}

/// A model's capacity curve on one cell and its fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellScore {
    pub name: String,
    pub simulated: bool,
    pub r2: f64,
    pub rmse_ah: f64,
    pub mae_ah: f64,
    pub n: usize,
    #[serde(skip)]
    pub age_days: Vec<f64>,
    #[serde(skip)]
    pub measured_ah: Vec<f64>,
    #[serde(skip)]
    pub predicted_ah: Vec<f64>,
}

/// Scores per-row `rates` (fraction of Q₀ per hour) on `cell`.
pub fn score(cell: &PreparedCell, rates: &[f64]) -> Result<CellScore> {
    let measured: Vec<f64> = cell
        .curve
        .references
        .iter()
        .map(|r| r.capacity_ah)
        .collect();
    let predicted = predicted_capacity(cell, rates);
    let fit =
        Fit::of(&measured, &predicted).with_context(|| format!("cell {}", cell.summary.name))?;
    Ok(CellScore {
        name: cell.summary.name.clone(),
        simulated: cell.summary.simulated,
        r2: fit.r2,
        rmse_ah: fit.rmse,
        mae_ah: fit.mae,
        n: fit.n,
        age_days: cell.curve.age_days(),
        measured_ah: measured,
        predicted_ah: predicted,
    })
}

/// Mean R² over scored cells.
pub fn mean_r2(scores: &[CellScore]) -> f64 {
    scores.iter().map(|s| s.r2).sum::<f64>() / scores.len().max(1) as f64
}

/// The constant-rate baseline: the least-squares rate r of cumulative fade ≈ r·(cumulative
/// hours) over the training cells' intervals.
pub fn constant_rate(cells: &[&PreparedCell]) -> f64 {
    let (mut hf, mut hh) = (0.0, 0.0);
    for cell in cells {
        let intervals = cell.curve.references.len() - 1;
        let mut hours = vec![0.0; intervals];
        for (&k, &h) in cell.usage.interval.iter().zip(&cell.usage.hours) {
            hours[k as usize] += h;
        }
        let (mut cum_h, mut cum_f) = (0.0, 0.0);
        for (h, f) in hours.iter().zip(cell.curve.interval_fade()) {
            cum_h += h;
            cum_f += f;
            hf += cum_h * cum_f;
            hh += cum_h * cum_h;
        }
    }
    if hh > 0.0 { hf / hh } else { 0.0 }
}

/// Convexity of a PICNN checked from its weights (f64, so rounding cannot hide a violation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConvexityReport {
    /// Smallest W⁽ᶻ⁾ entry (must be ≥ 0).
    pub min_convex_weight: f64,
    /// Smallest second difference f(c−h) − 2f(c) + f(c+h) of the network output over the grid
    /// (must be ≥ −1e-9).
    pub min_second_difference: f64,
    /// Number of second differences evaluated.
    pub points: usize,
}

impl ConvexityReport {
    pub fn holds(&self) -> bool {
        self.min_convex_weight >= 0.0 && self.min_second_difference >= -1e-9
    }

    /// Second differences in the C-rate on a grid over the training range of age, temperature
    /// and C-rate: 8 × 8 (age, temperature) points, 41 C-rates each.
    pub fn check(weights: &PicnnWeights, norm: &Normalization) -> Self {
        let grid = |min: f64, max: f64, n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| min + (max - min) * i as f64 / (n - 1) as f64)
                .collect()
        };
        let (a, t, c) = (&norm.age_days, &norm.temperature_c, &norm.c_rate);
        let c_values = grid(c.apply(c.min), c.apply(c.max), 41);
        let mut min_second = f64::INFINITY;
        let mut points = 0;
        for age in grid(a.apply(a.min), a.apply(a.max), 8) {
            for temperature in grid(t.apply(t.min), t.apply(t.max), 8) {
                let f: Vec<f64> = c_values
                    .iter()
                    .map(|&y| weights.forward([age, temperature], y))
                    .collect();
                for w in f.windows(3) {
                    min_second = min_second.min(w[0] - 2.0 * w[1] + w[2]);
                    points += 1;
                }
            }
        }
        Self {
            min_convex_weight: weights.min_convex_weight(),
            min_second_difference: min_second,
            points,
        }
    }
}
