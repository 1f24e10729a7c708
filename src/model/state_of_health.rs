//! The state of health h (capacity now ÷ capacity when new) of a battery whose session does
//! not give it, from the model itself.
//!
//! A session's energies are per unit of today's capacity, while the model counts charge and
//! fade in units of the capacity when new (Q₀, as its training cells' currents and capacity
//! references do): the same swing of state of charge moves h times the charge. A battery
//! management system reports h; without it the model's own fade so far for a car of the
//! session's age and throughput, used as its training cells were, stands in:
//!
//! ```text
//! 1 − h ≈ scale·[ ē·∫₀^age A(a, T, n(a))·24 da  +  w̄·∫₀^efc B(a(n), T, n) dn ]
//! ē = Σ A·exp(κ·y)·hours / Σ A·hours                         (training rows)
//! w̄ = (Σ B·g(c)·hours + Σ_windows B·W(Θ, D)) / Σ B·|c|·hours/2
//! ```
//!
//! with the throughput growing evenly with age (n(a) = efc·a/age), T the session's mean
//! temperature, A and B the calendar and cycling scales, g the cycling shape and W the
//! window term: ē is the training cells' mean state-of-charge factor of calendar ageing,
//! w̄ their cycling fade per equivalent full cycle at B = 1. Both integrals are taken in
//! ln(1 + ·), where the power laws of A and B are smooth.

use serde::{Deserialize, Serialize};

use super::evaluator::{CellState, RateEvaluator};
use crate::data::history::{history_c_of, interval_history_c, row_history_c};
use crate::data::usage::UsageTable;
use crate::data::windows::WindowTable;

/// The training cells' use as the trained model prices it: what [`estimate`] needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainingUse {
    /// ē: the calendar-weighted mean of exp(κ·y_soc) over the training rows.
    pub calendar_soc_factor: f64,
    /// w̄: cycling fade per equivalent full cycle at B = 1, network output units.
    pub cycling_per_efc: f64,
}

/// Trapezoid nodes of each integral.
const NODES: usize = 64;

impl TrainingUse {
    /// ē and w̄ of the training cells (None for a model without a throughput input, whose
    /// cycling scale does not follow the charge moved, or for cells that moved no charge).
    pub fn fit(
        evaluator: &RateEvaluator,
        usage: &[&UsageTable],
        windows: &[&WindowTable],
    ) -> Option<Self> {
        evaluator.norm.efc.as_ref()?;
        let w = &evaluator.weights;
        let norm = &evaluator.norm;
        let (mut calendar, mut scale_hours, mut cycling, mut cycles) = (0.0, 0.0, 0.0, 0.0);
        for u in usage {
            for (i, history) in row_history_c(u).into_iter().enumerate() {
                let x = evaluator.x(&CellState {
                    age_days: u.age_days[i],
                    temperature_c: u.temperature_c[i],
                    efc: u.efc[i],
                    history_temperature_c: Some(history),
                });
                let hours = u.hours[i];
                let c = u.c_rate[i];
                calendar += w.calendar(&x, norm.soc_input(u.soc[i])) * hours;
                scale_hours += w.calendar_scale.log_scale(&x).exp() * hours;
                cycling += w.cycling(&x, c, norm.c_rate.apply(c), norm.c_zero()) * hours;
                cycles += w.cycling_scale.log_scale(&x).exp() * c.abs() * hours / 2.0;
            }
        }
        // Each cell's windows come with its usage, in the same order.
        for (table, u) in windows.iter().zip(usage) {
            let history = history_c_of(&interval_history_c(u), &table.interval);
            for (i, history) in history.into_iter().enumerate() {
                let x = evaluator.x(&CellState {
                    age_days: table.age_days[i],
                    temperature_c: table.temperature_c[i],
                    efc: table.efc[i],
                    history_temperature_c: Some(history),
                });
                cycling += w.window_wear(&x, table.depth[i], table.moved[i]);
            }
        }
        (cycles > 0.0 && scale_hours > 0.0).then(|| Self {
            calendar_soc_factor: calendar / scale_hours,
            cycling_per_efc: cycling / cycles,
        })
    }

    /// The model's capacity fade so far (fraction of Q₀) of a battery at `now` (its age and
    /// throughput, at its temperature throughout), used as the training cells were.
    pub fn fade_so_far(&self, evaluator: &RateEvaluator, now: &CellState) -> f64 {
        let w = &evaluator.weights;
        // The battery has lived at its history temperature, where one is given.
        let lived_c = now.history_temperature_c.unwrap_or(now.temperature_c);
        let x = |age_days: f64, efc: f64| {
            evaluator.x(&CellState {
                age_days,
                efc,
                temperature_c: lived_c,
                history_temperature_c: Some(lived_c),
            })
        };
        // The throughput grows evenly with age.
        let (age, cycles) = (now.age_days, now.efc);
        let calendar = log_integral(age, |a| {
            let n = if age > 0.0 { cycles * a / age } else { 0.0 };
            24.0 * w.calendar_scale.log_scale(&x(a, n)).exp()
        });
        let cycling = log_integral(cycles, |n| {
            let a = if cycles > 0.0 { age * n / cycles } else { 0.0 };
            w.cycling_scale.log_scale(&x(a, n)).exp()
        });
        evaluator.norm.rate_scale_per_h
            * (self.calendar_soc_factor * calendar + self.cycling_per_efc * cycling)
    }

    /// h = 1 − [`Self::fade_so_far`], kept in [`MIN_ESTIMATE`, 1].
    pub fn estimate(&self, evaluator: &RateEvaluator, now: &CellState) -> f64 {
        (1.0 - self.fade_so_far(evaluator, now)).clamp(MIN_ESTIMATE, 1.0)
    }
}

/// The lowest estimate: a model extrapolated far past its cells may price more fade than
/// the battery has capacity; the C-rates stay finite.
pub const MIN_ESTIMATE: f64 = 0.05;

/// ∫₀^end f(v) dv by the trapezoid rule in u = ln(1 + v) (dv = e^u du).
fn log_integral(end: f64, f: impl Fn(f64) -> f64) -> f64 {
    if end <= 0.0 {
        return 0.0;
    }
    let top = end.ln_1p();
    let du = top / (NODES - 1) as f64;
    (0..NODES)
        .map(|k| {
            let u = k as f64 * du;
            let weight = if k == 0 || k == NODES - 1 { 0.5 } else { 1.0 };
            weight * f(u.exp_m1()) * u.exp()
        })
        .sum::<f64>()
        * du
}

#[cfg(test)]
mod tests {
    use super::log_integral;

    #[test]
    fn log_integral_matches_power_laws_and_is_zero_at_zero() {
        // ∫₀^V (1 + v)^p dv = ((1 + V)^(p+1) − 1)/(p + 1), the shape of A and B.
        for (end, p) in [(700.0, -0.5), (2900.0, -0.3), (1.0, 0.0), (50.0, -0.9)] {
            let exact = ((1.0f64 + end).powf(p + 1.0) - 1.0) / (p + 1.0);
            let got = log_integral(end, |v| (1.0 + v).powf(p));
            assert!(
                (got / exact - 1.0).abs() < 1e-3,
                "{end} {p}: {got} vs {exact}"
            );
        }
        assert_eq!(log_integral(0.0, |_| 1.0), 0.0);
    }
}
