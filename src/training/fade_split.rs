//! Where a model puts a cell's fade: calendar ageing, the rate terms' cycling wear and the
//! window term's, summed over the cell's record.
//!
//! For cell rows n (interval kₙ < K, duration hₙ) and windows m (interval kₘ < K), K the
//! number of intervals between references:
//!
//! ```text
//! calendar = Σₙ r_cal(xₙ, sₙ)·hₙ      cycling = Σₙ r_cyc(xₙ, cₙ)·hₙ      window = Σₘ w(xₘ, Θₘ, Dₘ)
//! ```
//!
//! in fraction of Q₀, evaluated in f64 from the weights. Their sum is the model's fade from
//! the first reference to the last (the reading term aside). Capacities fix that sum, not how
//! it splits: age and throughput grow together in a cell's record, so a split that differs
//! from the cell's own shows only when the model prices another use (a schedule), and a cell
//! model that reports its own split (a simulated cell's generator) can be compared part by
//! part (`validation/split_check.py`).

use serde::{Deserialize, Serialize};

use super::evaluate::{conditions, window_conditions};
use crate::data::PreparedCell;
use crate::model::evaluator::RateEvaluator;

/// One cell's fade by part, fraction of Q₀.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FadeSplit {
    pub name: String,
    pub simulated: bool,
    /// Calendar ageing, the rate terms' r_cal.
    pub calendar: f64,
    /// Cycling wear of the rate terms, r_cyc.
    pub cycling: f64,
    /// Cycling wear of the window term (0 for a model without one).
    pub window: f64,
}

impl FadeSplit {
    /// The model's fade over the record.
    pub fn total(&self) -> f64 {
        self.calendar + self.cycling + self.window
    }

    /// The share of the fade that is calendar ageing (0 for a record without fade).
    pub fn calendar_share(&self) -> f64 {
        let total = self.total();
        if total > 0.0 {
            self.calendar / total
        } else {
            0.0
        }
    }
}

/// The split of `cell`'s fade by `model`.
pub fn fade_split(cell: &PreparedCell, model: &RateEvaluator) -> FadeSplit {
    let intervals = cell.curve.references.len().saturating_sub(1) as u32;
    let rows = conditions(cell);
    let (mut calendar, mut cycling) = (0.0, 0.0);
    for (i, (&k, &hours)) in cell
        .usage
        .interval
        .iter()
        .zip(&cell.usage.hours)
        .enumerate()
    {
        if k < intervals {
            let parts = model.parts(&rows.state(i), rows.soc[i], rows.c_rate[i]);
            calendar += parts.calendar_per_h * hours;
            cycling += parts.cycling_per_h * hours;
        }
    }
    let windows = window_conditions(cell);
    let w = &cell.windows;
    let window = (0..w.len())
        .filter(|&m| w.interval[m] < intervals)
        .filter_map(|m| model.window_fade(&windows.state(m), w.depth[m], w.moved[m]))
        .fold(0.0, |sum, fade| sum + fade);
    FadeSplit {
        name: cell.summary.name.clone(),
        simulated: cell.summary.simulated,
        calendar,
        cycling,
        window,
    }
}
