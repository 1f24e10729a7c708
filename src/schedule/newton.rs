//! Projected Newton for min_{u∈Ω} J(u): gradient projection in the metric of the Hessian
//! (Bertsekas 1982; the scaled gradient projection of proximal Newton methods).
//!
//! Each iteration takes g = ∇J(uₖ) and the Hessian H (exact, from [`SecondOrder`]), solves
//! the QP û = argmin_{u∈Ω} gᵀ(u − uₖ) + ½‖u − uₖ‖²_H ([`NewtonStep`]) and moves along
//! d = û − uₖ with a backtracking (Armijo) line search, uₖ₊₁ = uₖ + t·d, t ∈ {1, ½, …}.
//! Every iterate stays in Ω (Ω is convex and both ends of the segment are in it). With an
//! exact Hessian the full step is taken near the optimum and convergence is quadratic, so a
//! session takes a handful of QPs where the Euclidean gradient method takes hundreds: J's
//! curvature varies by orders of magnitude between idle and cycling intervals.
//!
//! The stopping test is the model's predicted decrease −(gᵀd + ½dᵀHd), the Newton
//! decrement: it bounds J(uₖ) − J* to second order and is zero exactly at a minimiser.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::conditioned::Curvature;
use super::feasible::Bounds;
use super::newton_step::NewtonStep;
use super::pgd::{SolveResult, Timings, ms};
use super::problem::SecondOrder;

/// Iteration limits and tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NewtonSettings {
    /// Most iterations (default 50).
    pub max_iterations: usize,
    /// Stop when the predicted decrease is ≤ tolerance·max(1e-3, |J|) (default 1e-10).
    pub tolerance: f64,
    /// Also stop right after a full step whose predicted decrease was ≤ this·max(1e-3, |J|),
    /// matched the actual decrease to 10 % and was at most a tenth of the step before's
    /// (default 1e-6): the model is then accurate, convergence is in its quadratic phase and
    /// what is left is below this decrease, so the confirming QP is skipped. Without the
    /// tenth, ev-532 of the 1000-session fleet bench stopped 1.95e-6 (of J's scale) above
    /// the certified optimum: its decreases 1.3e-4, 6.7e-5, 1.2e-5 €, … shrank linearly.
    /// At 1e-5, with the window term, ev-721 stopped 7.75e-6 above it after a step that
    /// predicted 1.88e-5 € where as much was left: what remains is of the order of the last
    /// decrease, so this tolerance bounds the error of J's scale.
    pub final_step_tolerance: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tolerance: 1e-10,
            final_step_tolerance: 1e-6,
        }
    }
}

/// Armijo's sufficient-decrease fraction.
const ARMIJO: f64 = 1e-4;
/// Most halvings of the step length in one line search (2⁻⁴⁰ ≈ 1e-12).
const MAX_HALVINGS: u32 = 40;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// dᵀHd for the Hessian in its factors: Σₜ Dₜ·Δdₜ² + hₜ·((Σ_{j<t} Δdⱼ + Σ_{j≤t} Δdⱼ)/2)², with
/// Δd the energy steps of the direction.
fn curvature_along(curvature: &Curvature, bounds: &Bounds, direction: &[f64]) -> f64 {
    let mut before = 0.0;
    let mut total = 0.0;
    for ((step, d), h) in bounds
        .energy_steps(direction)
        .iter()
        .zip(&curvature.energy_step)
        .zip(&curvature.soc)
    {
        let ds = before + 0.5 * step;
        total += d * step * step + h * ds * ds;
        before += step;
    }
    total
}

/// Minimises `objective` over Ω (`bounds`) from `start`, a point of Ω.
pub fn solve(
    objective: &impl SecondOrder,
    bounds: &Bounds,
    step: &mut NewtonStep,
    start: &[f64],
    settings: &NewtonSettings,
) -> anyhow::Result<SolveResult> {
    let mut timings = Timings::default();
    let mut u = start.to_vec();
    let mut decrease = f64::INFINITY;
    // The previous step's predicted decrease.
    let mut previous = f64::INFINITY;
    for iteration in 1..=settings.max_iterations {
        let clock = Instant::now();
        let (value, gradient, curvature) = objective.second_order(&u)?;
        timings.gradient_ms += ms(clock.elapsed());
        timings.gradients += 1;

        let clock = Instant::now();
        let solved = step.minimise(&u, &gradient, &curvature);
        timings.projection_ms += ms(clock.elapsed());
        timings.projections += 1;
        let target = match solved {
            Ok(s) => {
                timings.inexact_projections += usize::from(!s.exact);
                timings.on_active_set += usize::from(s.on_active_set);
                s.point
            }
            Err(failed) => {
                return Ok(SolveResult::stopped(
                    u,
                    value,
                    iteration,
                    decrease,
                    failed.to_string(),
                    timings,
                ));
            }
        };
        let direction: Vec<f64> = target.iter().zip(&u).map(|(a, b)| a - b).collect();
        let slope = dot(&gradient, &direction);
        decrease = -(slope + 0.5 * curvature_along(&curvature, bounds, &direction));
        if decrease <= settings.tolerance * value.abs().max(1e-3) || slope >= 0.0 {
            return Ok(SolveResult::converged(
                u, value, iteration, decrease, timings,
            ));
        }
        let clock = Instant::now();
        let mut length = 1.0;
        let mut halvings = 0;
        let (next, next_value) = loop {
            let trial: Vec<f64> = u
                .iter()
                .zip(&direction)
                .map(|(a, d)| a + length * d)
                .collect();
            let trial_value = objective.value(&trial)?;
            timings.values += 1;
            if trial_value.is_finite() && trial_value <= value + ARMIJO * length * slope {
                break (trial, trial_value);
            }
            if halvings >= MAX_HALVINGS {
                timings.value_ms += ms(clock.elapsed());
                let why = if trial_value.is_finite() {
                    format!("line search failed after {MAX_HALVINGS} halvings")
                } else {
                    format!("objective not finite ({trial_value}) at a trial point")
                };
                return Ok(SolveResult::stopped(
                    u, value, iteration, decrease, why, timings,
                ));
            }
            length *= 0.5;
            halvings += 1;
        };
        timings.value_ms += ms(clock.elapsed());
        let actual = value - next_value;
        let accurate = halvings == 0 && (actual - decrease).abs() <= 0.1 * decrease;
        let quadratic = decrease <= 0.1 * previous;
        previous = decrease;
        u = next;
        if accurate
            && quadratic
            && decrease <= settings.final_step_tolerance * value.abs().max(1e-3)
        {
            return Ok(SolveResult::converged(
                u, next_value, iteration, decrease, timings,
            ));
        }
    }
    let value = objective.value(&u)?;
    let limit = format!("iteration limit {} reached", settings.max_iterations);
    Ok(SolveResult::stopped(
        u,
        value,
        settings.max_iterations,
        decrease,
        limit,
        timings,
    ))
}
