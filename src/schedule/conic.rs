//! The schedule problem solved exactly as an exponential-cone program (clarabel).
//!
//! For a fixed x per interval the PICNN is a composition in y of softplus units whose
//! z-inputs enter with non-negative weights W⁽ᶻ⁾ times non-negative gates relu(·), so
//! with epigraph variables sⱼ ≥ softplus(preⱼ) per unit and interval, J becomes linear and
//! the problem convex:
//!
//! ```text
//! softplus(a) ≤ s  ⇔  e^{a−s} + e^{−s} ≤ 1
//!                  ⇔  (a − s, 1, v₁) ∈ K_exp,  (−s, 1, v₂) ∈ K_exp,  v₁ + v₂ ≤ 1
//! ```
//!
//! with K_exp = {(x, y, z) : y·e^{x/y} ≤ z}. preⱼ = Σₘ W⁽ᶻ⁾ₘⱼ·gateₘ·s_{prev,m} + aⱼ·Pₜ + bⱼ
//! is affine in the variables (the x path, the gates and the y scaling are constants of the
//! interval). Minimising ρ·Σαₜ·Pₜ·dt + (1−ρ)·γ·capacity·dt·scale·Σₜ s_out,t pushes every s onto
//! its softplus, since the output is non-decreasing in every s. clarabel returns the primal
//! objective and a dual bound: their gap certifies global optimality.

#![allow(non_snake_case)] // P, q, A, b: the names of clarabel's problem data

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::Serialize;

use super::feasible::Bounds;
use super::omega::Rows;
use super::session::Session;
use crate::model::weights::{Dense, PicnnWeights};
use crate::model::{FadeModel, Picnn};

/// The cone program did not end `Solved` (or `AlmostSolved`): clarabel's status as data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the exponential-cone program ended with clarabel status {status}")]
pub struct ConicFailed {
    pub status: String,
}

/// The conic solve: a schedule, its certificate and clarabel's account of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConicResult {
    pub power_kw: Vec<f64>,
    /// Primal objective J, €.
    pub objective_eur: f64,
    /// Dual objective: a lower bound on J over Ω, €.
    pub lower_bound_eur: f64,
    /// (primal − dual)/|primal|.
    pub gap_rel: f64,
    pub status: String,
    pub iterations: u32,
    pub solve_ms: f64,
    /// Size of the cone program.
    pub variables: usize,
    pub exponential_cones: usize,
}

/// A unit's pre-activation: Σ coefficient·variable + constant.
struct Affine {
    terms: Vec<(usize, f64)>,
    constant: f64,
}

fn relu(v: f64) -> f64 {
    v.max(0.0)
}

fn apply(d: &Dense, input: &[f64]) -> Vec<f64> {
    d.apply(input)
}

/// Builds and solves the cone program of `session` with `model`.
pub fn solve(model: &FadeModel<Picnn>, session: &Session) -> Result<ConicResult, ConicFailed> {
    let clock = Instant::now();
    let weights: PicnnWeights = model.net.weights();
    let norm = &model.norm;
    let s = &session.file;
    let bounds = Bounds::of(session);
    let steps = session.steps;
    let (c_mean, c_std) = (norm.c_rate.mean, norm.c_rate.std);
    // y = (P/capacity − mean)/std = P·dy + y0
    let (dy, y0) = (1.0 / (s.capacity_kwh * c_std), -c_mean / c_std);

    // Variables: u (T), e (T), then (s, v1, v2) per unit and interval.
    let (u, e) = (|t: usize| t, |t: usize| steps + t);
    let mut next = 2 * steps;
    let mut exp_rows: Vec<(Affine, usize, usize, usize)> = Vec::new(); // (pre, s, v1, v2)
    let mut outputs = Vec::with_capacity(steps);
    for t in 0..steps {
        let x = [
            norm.age_days.apply(s.age_days),
            norm.temperature_c.apply(session.temperature_c[t]),
        ];
        let mut u_path = x.to_vec();
        let mut previous: Vec<usize> = Vec::new();
        for (i, layer) in weights.layers.iter().enumerate() {
            let y_gate = apply(&layer.y_gate, &u_path)[0];
            let u_term = apply(&layer.u, &u_path);
            let gate: Vec<f64> = layer
                .gate
                .as_ref()
                .map(|g| apply(g, &u_path).into_iter().map(relu).collect())
                .unwrap_or_default();
            let mut units = Vec::with_capacity(layer.u.d_out);
            for (j, &u_j) in u_term.iter().enumerate() {
                let a = layer.y.weight[j] * y_gate; // W⁽ʸ⁾ is [1][d_out]
                let mut terms = vec![(u(t), a * dy)];
                if let Some(wz) = &layer.z {
                    for (m, &s_prev) in previous.iter().enumerate() {
                        let c = wz.weight[m * wz.d_out + j] * gate[m];
                        if c != 0.0 {
                            terms.push((s_prev, c));
                        }
                    }
                }
                let pre = Affine {
                    terms,
                    constant: u_j + a * y0,
                };
                let (sv, v1, v2) = (next, next + 1, next + 2);
                next += 3;
                exp_rows.push((pre, sv, v1, v2));
                units.push(sv);
            }
            previous = units;
            if let Some(step) = weights.x_path.get(i) {
                u_path = apply(step, &u_path).into_iter().map(f64::tanh).collect();
            }
        }
        outputs.push(previous[0]);
    }
    let n = next;

    let mut q = vec![0.0; n];
    for t in 0..steps {
        q[u(t)] = s.rho * session.tariff_eur_per_kwh[t] * s.dt_h;
        q[outputs[t]] =
            (1.0 - s.rho) * s.gamma_eur_per_kwh * s.capacity_kwh * s.dt_h * norm.rate_scale_per_h;
    }

    let mut rows = Rows::default();
    rows.energy_balance(&bounds, u, e);
    rows.bounds(&bounds, u, e);
    // v₁ + v₂ ≤ 1 per unit (Nonnegative).
    for (_, _, v1, v2) in &exp_rows {
        rows.push(&[(*v1, 1.0), (*v2, 1.0)], 1.0);
    }
    // (pre − s, 1, v₁) and (−s, 1, v₂) ∈ K_exp, as slack = b − A·x.
    for (pre, sv, v1, v2) in &exp_rows {
        let mut first: Vec<(usize, f64)> =
            pre.terms.iter().map(|&(col, coef)| (col, -coef)).collect();
        first.push((*sv, 1.0));
        rows.push(&first, pre.constant);
        rows.push(&[], 1.0);
        rows.push(&[(*v1, -1.0)], 0.0);
        rows.push(&[(*sv, 1.0)], 0.0);
        rows.push(&[], 1.0);
        rows.push(&[(*v2, -1.0)], 0.0);
    }
    let A = rows.matrix(n);
    let P = CscMatrix::zeros((n, n));
    let units = exp_rows.len();
    let mut cones = vec![
        SupportedConeT::ZeroConeT(steps),
        SupportedConeT::NonnegativeConeT(4 * steps + units),
    ];
    cones.extend(std::iter::repeat_n(
        SupportedConeT::ExponentialConeT(),
        2 * units,
    ));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .build()
        .expect("valid clarabel settings");
    let failed = |status: String| ConicFailed { status };
    let mut solver = DefaultSolver::new(&P, &q, &A, &rows.b, &cones, settings)
        .map_err(|e| failed(format!("setup error: {e}")))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(failed(format!("{status:?}")));
    }
    let info = &solver.info;
    let (primal, dual) = (info.cost_primal, info.cost_dual);
    Ok(ConicResult {
        power_kw: solver.solution.x[..steps].to_vec(),
        objective_eur: primal,
        lower_bound_eur: dual,
        gap_rel: (primal - dual).abs() / primal.abs().max(1e-12),
        status: format!("{status:?}"),
        iterations: info.iterations,
        solve_ms: clock.elapsed().as_secs_f64() * 1e3,
        variables: n,
        exponential_cones: 2 * units,
    })
}
