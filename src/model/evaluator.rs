//! The fade-rate model evaluated from its weights in f64, in raw units.
//!
//! The reference for checks that f32 rounding must not blur (convexity, r_cyc ≥ 0), for
//! `v2g rates` and for the exported weights.

use serde::Serialize;

use super::FadeModel;
use super::fade::TensorReadError;
use super::fade_net::FadeNet;
use super::normalization::Normalization;
use super::weights::FadeWeights;

/// The cell's state during an interval: the model's non-convex inputs, raw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CellState {
    pub age_days: f64,
    pub temperature_c: f64,
    /// Equivalent full cycles so far (ignored by a model without throughput).
    pub efc: f64,
    /// The mean cell temperature so far, °C (read by a model with the history input; None:
    /// the cell has lived at `temperature_c`).
    pub history_temperature_c: Option<f64>,
}

/// A fade rate split into its parts, fraction of Q₀ per hour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RateParts {
    pub calendar_per_h: f64,
    pub cycling_per_h: f64,
}

impl RateParts {
    pub fn total_per_h(&self) -> f64 {
        self.calendar_per_h + self.cycling_per_h
    }
}

/// Weights and normalisation of a trained model, evaluated in f64.
#[derive(Debug, Clone, PartialEq)]
pub struct RateEvaluator {
    pub weights: FadeWeights,
    pub norm: Normalization,
}

impl RateEvaluator {
    pub fn new(model: &FadeModel<FadeNet>) -> Result<Self, TensorReadError> {
        Ok(Self {
            weights: model.weights()?,
            norm: model.norm.clone(),
        })
    }

    /// Normalised x of a state.
    pub fn x(&self, state: &CellState) -> Vec<f64> {
        self.norm.x_row(
            state.age_days,
            state.temperature_c,
            state.efc,
            state.history_temperature_c.unwrap_or(state.temperature_c),
        )
    }

    /// The fade of one 24-h window that swings the state of charge by `depth` and moves
    /// `moved` (per unit of Q₀, in and out) (fraction of Q₀); None for a model without a
    /// window term.
    pub fn window_fade(&self, state: &CellState, depth: f64, moved: f64) -> Option<f64> {
        self.weights.depth?;
        let x = self.x(state);
        Some(self.norm.rate_scale_per_h * self.weights.window_wear(&x, depth, moved))
    }

    /// The two parts of the rate at a state, state of charge and C-rate.
    pub fn parts(&self, state: &CellState, soc: f64, c_rate: f64) -> RateParts {
        let x = self.x(state);
        let scale = self.norm.rate_scale_per_h;
        RateParts {
            calendar_per_h: scale * self.weights.calendar(&x, self.norm.soc_input(soc)),
            cycling_per_h: scale
                * self.weights.cycling(
                    &x,
                    c_rate,
                    self.norm.c_rate.apply(c_rate),
                    self.norm.c_zero(),
                ),
        }
    }
}
