//! Projected gradient descent for min_{u∈Ω} J(u): accelerated (FISTA, Beck & Teboulle 2009)
//! with backtracking on the Lipschitz estimate L and function-value restarts
//! (O'Donoghue & Candès 2015).
//!
//! Each iteration takes y, its value and gradient, and the proximal step
//! u⁺ = Π_Ω(y − ∇J(y)/L), doubling L until the descent condition
//! J(u⁺) ≤ J(y) + ∇J(y)ᵀ(u⁺ − y) + L/2‖u⁺ − y‖² holds. Before each iteration L shrinks by
//! `LIPSCHITZ_DECAY` (0.9), so that it follows J's local curvature, which varies by orders of
//! magnitude between cycling and idle intervals, instead of keeping the largest value met
//! (with a monotone L, the classic O(1/k²) bound: 131 iterations on the default session
//! against 40 at the former tolerance 1e-6, and 822 instead of 877 of the fleet bench's
//! 1000 sessions within 1e-6 of projected Newton). Restarts (momentum reset when the step
//! turns against it) keep it fast on the strongly convex pieces.
//!
//! Stopping: a small gradient mapping G(y) = L·(y − u⁺) (zero exactly at a minimiser) does
//! not mean a small excess in J where J is flat over a long stretch of Ω. So once ‖G‖ is
//! small, the point is also certified by its Frank–Wolfe gap: for convex J and every z ∈ Ω,
//! J(z) ≥ J(u) + ∇J(u)ᵀ(z − u), so
//!
//! ```text
//! J(u) − min_Ω J ≤ ∇J(u)ᵀu − min_{z∈Ω} ∇J(u)ᵀz,
//! ```
//!
//! one linear minimisation over Ω ([`Project::minimize_linear`]). The method stops when the
//! gap is at most `gap_tolerance` of J's scale ([`SmoothObjective::scale`]). The bound needs
//! an accurate gradient: with f32 gradients (noise ~1e-7 of ‖∇J‖, times Ω's diameter) it
//! stalled at 2.5e-7 of J in the default session at ρ = 0, where J itself was within
//! 2.4e-12 of the optimum.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::objective::ObjectiveError;
use super::omega_qp::QpFailed;
use super::problem::{Project, SmoothObjective};

/// Iteration limits and tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PgdSettings {
    /// Most iterations (default 3000: at 1000, 29 of the fleet bench's 1000 sessions stopped
    /// there; at 3000 all converge, the most in 456 iterations where J ended furthest from
    /// projected Newton's).
    pub max_iterations: usize,
    /// Stop when ‖G‖ ≤ tolerance·max(1, ‖∇J(u₀)‖) (default 1e-7: this method is the
    /// reference the fast path is checked against; with f64 values and a shrinking L, at 1e-6
    /// 901 of the fleet bench's 1000 sessions ended within 1e-6 of projected Newton in J, the
    /// worst 4.3e-5 above; at 1e-7, 973 within 1000 iterations, 993 within 3000, the worst
    /// 6.5e-6 above).
    pub tolerance: f64,
    /// Accuracy of one projection, kW (default 1e-8; clarabel at the projector's
    /// tolerances lands within about 1e-9 kW): ‖G‖ = L·‖y − u⁺‖ cannot be resolved below L
    /// times it, so the stopping test also accepts ‖G‖ ≤ L·projection_accuracy_kw.
    pub projection_accuracy_kw: f64,
    /// Longest first gradient step, kW (default 1e4: far beyond any charger's range).
    pub max_step_kw: f64,
    /// Stop only when the Frank–Wolfe gap, a bound on J − min J, is at most this share of
    /// J's scale (default 5e-7, half the agreement asked of the fast path; with the
    /// gradient-mapping test alone, 7 of the fleet bench's 1000 sessions ended up to 6.5e-6
    /// above projected Newton, with burn's gradient and with the f64 one alike).
    pub gap_tolerance: f64,
}

impl Default for PgdSettings {
    fn default() -> Self {
        Self {
            max_iterations: 3000,
            tolerance: 1e-7,
            projection_accuracy_kw: 1e-8,
            max_step_kw: 1e4,
            gap_tolerance: 5e-7,
        }
    }
}

/// Where the time went.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Timings {
    /// Autodiff value-and-gradient passes.
    pub gradient_ms: f64,
    /// Forward-only values (backtracking tests).
    pub value_ms: f64,
    /// clarabel projections.
    pub projection_ms: f64,
    /// clarabel linear minimisations (the stopping test's bound).
    pub certificate_ms: f64,
    pub gradients: usize,
    pub values: usize,
    pub projections: usize,
    pub certificates: usize,
    /// Projections that reached only clarabel's reduced accuracy (`AlmostSolved`).
    pub inexact_projections: usize,
    /// Newton-step QPs solved on the previous step's active set instead of by clarabel
    /// ([`super::active_set`]).
    pub on_active_set: usize,
}

/// The outcome of a solve: always a point of Ω (the best one found) and how it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveResult {
    pub power_kw: Vec<f64>,
    pub objective: f64,
    pub iterations: usize,
    pub converged: bool,
    /// The solver's optimality measure when it stopped: the gradient-mapping norm (€/kW)
    /// for this method, the predicted decrease (€) for [`super::newton`].
    pub stationarity: f64,
    /// Why it stopped early, if it did: an iteration limit or a QP status.
    pub stopped_by: Option<String>,
    pub timings: Timings,
}

impl SolveResult {
    pub fn converged(
        power_kw: Vec<f64>,
        objective: f64,
        iterations: usize,
        stationarity: f64,
        timings: Timings,
    ) -> Self {
        Self {
            power_kw,
            objective,
            iterations,
            converged: true,
            stationarity,
            stopped_by: None,
            timings,
        }
    }

    pub fn stopped(
        power_kw: Vec<f64>,
        objective: f64,
        iterations: usize,
        stationarity: f64,
        why: String,
        timings: Timings,
    ) -> Self {
        Self {
            power_kw,
            objective,
            iterations,
            converged: false,
            stationarity,
            stopped_by: Some(why),
            timings,
        }
    }
}

/// Most doublings of the Lipschitz estimate in one step-size search (2⁶⁰ ≈ 1e18).
const MAX_DOUBLINGS: u32 = 60;

/// Slack of the descent test relative to |J(y)|: rounding of J's f64 values. With values
/// through burn's f32 network the slack had to be 1e-6 (their noise is ~1e-7), which let
/// the iterates stall up to that far above the optimum.
const VALUE_SLACK: f64 = 1e-12;

/// Factor on L before each iteration's backtracking, so that L follows the local curvature
/// down again after a curved stretch (a failed test doubles it).
const LIPSCHITZ_DECAY: f64 = 0.9;

pub(super) fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

struct Counted<'a, O, P> {
    objective: &'a O,
    projector: &'a mut P,
    timings: Timings,
}

impl<O: SmoothObjective, P: Project> Counted<'_, O, P> {
    fn value_and_gradient(&mut self, u: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let start = Instant::now();
        let out = self.objective.value_and_gradient(u);
        self.timings.gradient_ms += ms(start.elapsed());
        self.timings.gradients += 1;
        out
    }
    fn value(&mut self, u: &[f64]) -> Result<f64, ObjectiveError> {
        let start = Instant::now();
        let out = self.objective.value(u);
        self.timings.value_ms += ms(start.elapsed());
        self.timings.values += 1;
        out
    }
    fn project(&mut self, v: &[f64]) -> Result<Vec<f64>, QpFailed> {
        let start = Instant::now();
        let out = self.projector.project(v);
        self.timings.projection_ms += ms(start.elapsed());
        self.timings.projections += 1;
        out.map(|p| {
            self.timings.inexact_projections += usize::from(!p.exact);
            p.point
        })
    }

    /// The Frank–Wolfe gap of `u`, a bound on J(u) − min J (module docs); None when the
    /// linear minimisation failed.
    fn gap(&mut self, u: &[f64]) -> Result<Result<f64, QpFailed>, ObjectiveError> {
        let start = Instant::now();
        let (_, g) = self.objective.value_and_gradient(u)?;
        let vertex = self.projector.minimize_linear(&g);
        self.timings.certificate_ms += ms(start.elapsed());
        self.timings.certificates += 1;
        Ok(vertex.map(|z| (dot(&g, u) - dot(&g, &z.point)).max(0.0)))
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimises `objective` over Ω from `start` (any point; it is projected first).
pub fn solve(
    objective: &impl SmoothObjective,
    projector: &mut impl Project,
    start: &[f64],
    settings: &PgdSettings,
) -> anyhow::Result<SolveResult> {
    let mut run = Counted {
        objective,
        projector,
        timings: Timings::default(),
    };
    let mut x = run.project(start)?;
    let (mut fx, gx) = run.value_and_gradient(&x)?;
    let threshold = settings.tolerance * norm(&gx).max(1.0);
    // Initial L: the gradient's change over a 1 kW step against it (a secant). For a (nearly)
    // linear J that is ~0: the floor keeps the first step within `max_step_kw`, far enough
    // for the projection to land on the optimal vertex, near enough for the solver's numerics.
    let direction = norm(&gx).max(f64::MIN_POSITIVE);
    let probe: Vec<f64> = x.iter().zip(&gx).map(|(u, g)| u - g / direction).collect();
    let (_, g_probe) = run.value_and_gradient(&probe)?;
    let diff: Vec<f64> = g_probe.iter().zip(&gx).map(|(a, b)| a - b).collect();
    let mut lipschitz = norm(&diff).max(direction / settings.max_step_kw);

    let (mut y, mut fy, mut gy) = (x.clone(), fx, gx);
    let mut momentum = 1.0f64;
    let mut grad_map_norm = f64::INFINITY;
    let mut last_certificate: Option<(f64, usize)> = None;
    for iteration in 1..=settings.max_iterations {
        // Ends the solve at the best point so far, with the reason.
        macro_rules! stop {
            ($why:expr) => {
                return Ok(SolveResult::stopped(
                    x,
                    fx,
                    iteration,
                    grad_map_norm,
                    $why,
                    run.timings,
                ))
            };
        }
        lipschitz *= LIPSCHITZ_DECAY;
        let mut doublings = 0;
        let (candidate, f_candidate, step) = loop {
            let target: Vec<f64> = y.iter().zip(&gy).map(|(u, g)| u - g / lipschitz).collect();
            let candidate = match run.project(&target) {
                Ok(c) => c,
                Err(failed) => stop!(failed.to_string()),
            };
            let step: Vec<f64> = candidate.iter().zip(&y).map(|(a, b)| a - b).collect();
            let f_candidate = run.value(&candidate)?;
            if !f_candidate.is_finite() || doublings >= MAX_DOUBLINGS {
                let why = if f_candidate.is_finite() {
                    format!("step-size search failed after {MAX_DOUBLINGS} halvings")
                } else {
                    format!("objective not finite ({f_candidate}) at a trial point")
                };
                stop!(why);
            }
            let model = fy + dot(&gy, &step) + 0.5 * lipschitz * dot(&step, &step);
            // Values are f64: the slack only absorbs rounding.
            if f_candidate <= model + VALUE_SLACK * fy.abs().max(1e-3) {
                break (candidate, f_candidate, step);
            }
            lipschitz *= 2.0;
            doublings += 1;
        };
        grad_map_norm = lipschitz * norm(&step);
        // The gap shrinks with the distance to the optimum: after a failed certificate, the
        // next one waits until ‖G‖ has halved or 20 iterations have passed.
        let due = last_certificate
            .is_none_or(|(norm, at)| grad_map_norm <= 0.5 * norm || iteration >= at + 20);
        if grad_map_norm <= threshold.max(lipschitz * settings.projection_accuracy_kw) && due {
            let bound = match run.gap(&candidate)? {
                Ok(bound) => bound,
                Err(failed) => stop!(failed.to_string()),
            };
            if bound <= settings.gap_tolerance * run.objective.scale(&candidate)? {
                let better = f_candidate <= fx;
                let (x, fx) = if better {
                    (candidate, f_candidate)
                } else {
                    (x, fx)
                };
                return Ok(SolveResult::converged(
                    x,
                    fx,
                    iteration,
                    grad_map_norm,
                    run.timings,
                ));
            }
            last_certificate = Some((grad_map_norm, iteration));
        }
        // Gradient restart (O'Donoghue & Candès): drop the momentum when the step turns
        // against it, (y − u⁺)ᵀ(u⁺ − x) > 0; it needs no (noisy) function values.
        let against: f64 = y
            .iter()
            .zip(&candidate)
            .zip(&x)
            .map(|((y, c), p)| (y - c) * (c - p))
            .sum();
        if against > 0.0 && f_candidate > fx {
            momentum = 1.0;
            y = x.clone();
        } else if against > 0.0 {
            momentum = 1.0;
            x = candidate;
            fx = f_candidate;
            y.clone_from(&x);
        } else {
            let next = 0.5 * (1.0 + (1.0 + 4.0 * momentum * momentum).sqrt());
            let beta = (momentum - 1.0) / next;
            y = candidate
                .iter()
                .zip(&x)
                .map(|(c, p)| c + beta * (c - p))
                .collect();
            momentum = next;
            x = candidate;
            fx = f_candidate;
            if beta == 0.0 {
                y.clone_from(&x);
            }
        }
        let (f, g) = run.value_and_gradient(&y)?;
        fy = f;
        gy = g;
    }
    let limit = format!("iteration limit {} reached", settings.max_iterations);
    Ok(SolveResult::stopped(
        x,
        fx,
        settings.max_iterations,
        grad_map_norm,
        limit,
        run.timings,
    ))
}
