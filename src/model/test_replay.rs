//! What a model predicts for a cell's own ageing tests, to hold beside what the tests
//! measured (`v2g storage-law --checkpoint`, `v2g cycle-law --checkpoint`).
//!
//! - **Storage** at one state of charge s and temperature T from a fresh cell: the calendar
//!   loss ∫₀ᵗ r_cal(age τ, T, efc 0, s) dτ.
//! - **Cycling** over one depth D at one C-rate C and temperature T, as many cycles a day as
//!   fit (the protocol of the shipped cycle tests): charge and discharge at C alternate, so a
//!   day moves Θ = 24·C of the capacity in and out and adds C/2 equivalent full cycles per
//!   hour. The cycling loss is ∫ ½·(r_cyc(x, C) + r_cyc(x, −C)) dt plus, for a model with
//!   the window term, each 24-h window's fade at depth D and the charge it moved; the state x
//!   (age, T, throughput) follows the test. The calendar part is left out, as a stored
//!   control's loss is taken off the tests.
//!
//! Both integrate the rate at the middle of each hour (the state scales are smooth power laws
//! and exponentials, so an hour is fine against the days of a test).

use super::evaluator::{CellState, RateEvaluator};

/// Hours per integration step.
const STEP_H: f64 = 1.0;

/// The calendar loss (fraction of Q₀) of a fresh cell stored `days` at `soc` and `celsius`.
pub fn storage_loss(model: &RateEvaluator, celsius: f64, soc: f64, days: f64) -> f64 {
    integrate(days * 24.0, |hour| {
        let state = CellState {
            age_days: hour / 24.0,
            temperature_c: celsius,
            efc: 0.0,
            history_temperature_c: None,
        };
        model.parts(&state, soc, 0.0).calendar_per_h
    })
}

/// The cycling loss (fraction of Q₀) of a fresh cell cycled over `depth` at `c_rate` (per h)
/// and `celsius` until it has done `efc` equivalent full cycles.
pub fn cycling_loss(model: &RateEvaluator, celsius: f64, depth: f64, c_rate: f64, efc: f64) -> f64 {
    let hours = 2.0 * efc / c_rate;
    let state = |hour: f64| CellState {
        age_days: hour / 24.0,
        temperature_c: celsius,
        efc: hour * c_rate / 2.0,
        history_temperature_c: None,
    };
    let rates = integrate(hours, |hour| {
        let state = state(hour);
        // The cycling part does not read the state of charge.
        let charging = model.parts(&state, 0.5, c_rate).cycling_per_h;
        let discharging = model.parts(&state, 0.5, -c_rate).cycling_per_h;
        0.5 * (charging + discharging)
    });
    // Each 24-h window (the last one partly) at the state of its start.
    let mut windows = 0.0;
    let mut start = 0.0;
    while start < hours {
        let length = f64::min(24.0, hours - start);
        windows += model
            .window_fade(&state(start), depth, length * c_rate)
            .unwrap_or(0.0);
        start += 24.0;
    }
    rates + windows
}

/// ∫₀^hours f(h) dh by the rate at the middle of each step (the last one partial).
fn integrate(hours: f64, f: impl Fn(f64) -> f64) -> f64 {
    let mut total = 0.0;
    let mut start = 0.0;
    while start < hours {
        let length = f64::min(STEP_H, hours - start);
        total += f(start + 0.5 * length) * length;
        start += STEP_H;
    }
    total
}
