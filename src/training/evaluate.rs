//! Scoring a fade-rate model on a cell: rebuild the cell's capacity curve from its usage
//! alone and compare it with the measured one.
//!
//! Q̂₀ = Q₀ (the first reference), Q̂ₖ₊₁ = Q₀·(1 − Σ_{j≤k} Σ_{rows n of interval j} rₙ·hₙ +
//! β·(Tₖ₊₁ − T₀)), β the reading's sensitivity to the reference's temperature
//! ([`super::reading`]).
//! All references count as points (n = number of references), the first one included.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::metrics::Fit;
use crate::data::PreparedCell;
use crate::data::history::{history_c_of, interval_history_c, row_history_c};
use crate::model::Conditions;
use crate::model::evaluator::{CellState, RateEvaluator};

/// Raw conditions of a cell's usage rows.
pub fn conditions(cell: &PreparedCell) -> Conditions {
    Conditions {
        age_days: cell.usage.age_days.clone(),
        temperature_c: cell.usage.temperature_c.clone(),
        efc: cell.usage.efc.clone(),
        history_c: row_history_c(&cell.usage),
        soc: cell.usage.soc.clone(),
        c_rate: cell.usage.c_rate.clone(),
    }
}

/// Raw conditions of a cell's 24-h windows (at rest: C-rate and state of charge 0, unread
/// by the depth term).
pub fn window_conditions(cell: &PreparedCell) -> Conditions {
    let w = &cell.windows;
    Conditions {
        age_days: w.age_days.clone(),
        temperature_c: w.temperature_c.clone(),
        efc: w.efc.clone(),
        history_c: history_c_of(&interval_history_c(&cell.usage), &w.interval),
        soc: vec![0.0; w.len()],
        c_rate: vec![0.0; w.len()],
    }
}

/// The capacity curve (Ah, one value per reference) the reference tests read, implied by
/// per-row fade rates, the depth fade of each window (fraction of Q₀) and the reading's
/// sensitivity to temperature (fraction of Q₀ per K).
pub fn predicted_capacity(
    cell: &PreparedCell,
    rates: &[f64],
    window_fades: &[f64],
    reading_per_k: f64,
) -> Vec<f64> {
    let intervals = cell.curve.references.len() - 1;
    let mut fade = vec![0.0; intervals];
    for ((&k, &h), r) in cell.usage.interval.iter().zip(&cell.usage.hours).zip(rates) {
        if let Some(f) = fade.get_mut(k as usize) {
            *f += r * h;
        }
    }
    for (&k, w) in cell.windows.interval.iter().zip(window_fades) {
        if let Some(f) = fade.get_mut(k as usize) {
            *f += w;
        }
    }
    let q0 = cell.curve.initial_ah();
    let mut cumulative = 0.0;
    let mut curve = vec![q0];
    for (f, d) in fade.into_iter().zip(cell.curve.reading_offsets_k()) {
        cumulative += f;
        curve.push(q0 * (1.0 - cumulative + reading_per_k * d));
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

/// Scores per-row `rates` (fraction of Q₀ per hour), per-window depth fades (fraction of
/// Q₀; empty: none) and the reading's sensitivity (fraction of Q₀ per K) on `cell`.
pub fn score(
    cell: &PreparedCell,
    rates: &[f64],
    window_fades: &[f64],
    reading_per_k: f64,
) -> Result<CellScore> {
    let measured: Vec<f64> = cell
        .curve
        .references
        .iter()
        .map(|r| r.capacity_ah)
        .collect();
    let predicted = predicted_capacity(cell, rates, window_fades, reading_per_k);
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

/// The model's structure checked from its weights (f64, so rounding cannot hide a violation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConvexityReport {
    /// Smallest W⁽ᶻ⁾ entry of both networks (must be ≥ 0).
    pub min_convex_weight: f64,
    /// Smallest second difference g(v−h) − 2g(v) + g(v+h) over the grid, of the network's
    /// cycling part in the C-rate and of its calendar part in the state of charge (in units
    /// of the rate scale; must be ≥ −1e-9).
    pub min_second_difference: f64,
    /// Smallest cycling rate r_cyc over the grid, fraction of Q₀ per hour (must be ≥ −1e-12;
    /// it is 0 at c = 0 by construction).
    pub min_cycling_per_h: f64,
    /// Number of grid points evaluated.
    pub points: usize,
}

impl ConvexityReport {
    pub fn holds(&self) -> bool {
        self.min_convex_weight >= 0.0
            && self.min_second_difference >= -1e-9
            && self.min_cycling_per_h >= -1e-12
    }

    /// Second differences and cycling rates on a grid over the training ranges: 6 ages ×
    /// 6 temperatures (× 4 throughputs), 41 C-rates and 21 states of charge each.
    pub fn check(model: &RateEvaluator) -> Self {
        let grid = |min: f64, max: f64, n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| min + (max - min) * i as f64 / (n - 1) as f64)
                .collect()
        };
        let norm = &model.norm;
        let (a, t, c) = (&norm.age_days, &norm.temperature_c, &norm.c_rate);
        let efcs = norm.efc.map_or(vec![0.0], |e| grid(e.min, e.max, 4));
        let socs = norm.soc.map_or(vec![0.5], |s| grid(s.min, s.max, 21));
        let c_values = grid(c.min.min(0.0), c.max.max(0.0), 41);
        let (mut min_second, mut min_cycling, mut points) = (f64::INFINITY, f64::INFINITY, 0);
        let scale = norm.rate_scale_per_h;
        let mut second = |values: &[f64]| {
            for w in values.windows(3) {
                min_second = min_second.min((w[0] - 2.0 * w[1] + w[2]) / scale);
            }
        };
        for age_days in grid(a.min, a.max, 6) {
            for temperature_c in grid(t.min, t.max, 6) {
                for &efc in &efcs {
                    let state = CellState {
                        age_days,
                        temperature_c,
                        efc,
                        history_temperature_c: None,
                    };
                    let cycling: Vec<f64> = c_values
                        .iter()
                        .map(|&c| model.parts(&state, 0.5, c).cycling_per_h)
                        .collect();
                    second(&cycling);
                    min_cycling = cycling.iter().copied().fold(min_cycling, f64::min);
                    let calendar: Vec<f64> = socs
                        .iter()
                        .map(|&s| model.parts(&state, s, 0.0).calendar_per_h)
                        .collect();
                    second(&calendar);
                    points += cycling.len() + calendar.len();
                }
            }
        }
        Self {
            min_convex_weight: model.weights.min_convex_weight(),
            min_second_difference: min_second,
            min_cycling_per_h: min_cycling,
            points,
        }
    }
}
