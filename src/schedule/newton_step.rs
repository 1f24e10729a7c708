//! The Newton step: the quadratic model of J at xₖ minimised over Ω,
//!
//! ```text
//! min_{x ∈ Ω, m, n}  gᵀ(x − xₖ) + ½·Σₜ [Dₜ·(Δeₜ − Δeₜ(xₖ))² + hₜ·(sₜ − sₜ(xₖ))²] + ½·μ·‖x − xₖ‖²
//!                    + ½·Σ_w [s_w·Σᵢ (pᵢ·(vᵢ − m_w)² + qᵢ·(vᵢ − n_w)²) + k_w·(m_w − n_w)²]
//! ```
//!
//! with g = ∇J(xₖ) and the Hessian in its factors ([`Curvature`]): D on the energy steps
//! Δeₜ = eₜ − eₜ₋₁, h on the mean state of charge sₜ = (eₜ₋₁ + eₜ)/2. The last line is the
//! depth term's Hessian in window w's energy displacements vᵢ = eᵢ − eᵢ(xₖ) (v₀ = 0): the
//! minimum over the free m_w, n_w is exactly ½·vᵀ·[s·(diag(p) − ppᵀ + diag(q) − qqᵀ)]·v
//! when k = 0, and below the full ½·vᵀHv (which takes m = pᵀv, n = qᵀv) otherwise
//! ([`super::depth`]); m and n add two columns per window and keep P sparse. In the
//! [`OmegaQp`]'s variables both are tridiagonal in e, so P stays sparse (2T + 2T − 1 entries:
//! μ on x, the band on e) and keeps its pattern from one step to the next. μ, a tiny floor,
//! keeps the step unique where J is linear in a direction (prices alone, or buying and
//! selling at once under average losses). The minimiser is the projection onto Ω, in the
//! Hessian's metric, of xₖ − ∇²J⁻¹·g: projected gradient descent in the Newton metric.
//! After the first step each QP first tries the active set of the step before
//! ([`super::active_set`]): in the default session steps 2 to 5 are solved that way.

#![allow(non_snake_case)] // P: the name of clarabel's problem data

use std::ops::Range;

use clarabel::algebra::CscMatrix;

use super::conditioned::Curvature;
use super::depth::WindowCurvature;
use super::feasible::Bounds;
use super::omega::Columns;
use super::omega_qp::{OmegaQp, QpFailed, QpSolution};

/// clarabel's duality-gap tolerance for the step. Against 1e-12: 15 % fewer interior-point
/// iterations (131 → 111 on a week at 15 min, 69 → 59 on the default session), and J at
/// the end moves by 4e-9 € and 1e-10 € on those; Newton's line search and stopping test
/// need the step's predicted decrease to ≲ 1e-6 of |J| only.
const STEP_GAP: f64 = 1e-8;

/// The floor μ relative to J's largest curvature or slope.
const CURVATURE_FLOOR: f64 = 1e-9;

/// The reusable Newton-step QP of one session.
#[derive(Debug)]
pub struct NewtonStep {
    bounds: Bounds,
    /// Built at the first step, when the Hessian's depth windows (P's pattern) are known.
    qp: Option<OmegaQp>,
    /// The depth windows (point ranges) the QP was built for.
    windows: Vec<Range<usize>>,
}

/// P's values in the pattern's order (column by column: μ for each of the 2T powers; then
/// per eₜ the entry (eₜ₋₁, eₜ) for t ≥ 1 and the diagonal (eₜ, eₜ)) and q, for the model
/// at `point`.
fn model(
    bounds: &Bounds,
    point: &[f64],
    gradient: &[f64],
    curvature: &Curvature,
) -> (Vec<f64>, Vec<f64>) {
    let steps = bounds.steps;
    let columns = Columns { steps };
    let gain = bounds.charge_gain.max(bounds.discharge_gain);
    let largest = curvature
        .energy_step
        .iter()
        .zip(&curvature.soc)
        .fold(0.0f64, |m, (d, h)| m.max(d + h))
        .max(
            curvature
                .depth
                .iter()
                .fold(0.0f64, |m, w| m.max(w.spread + w.bend)),
        )
        * gain
        * gain;
    let slope = gradient.iter().fold(0.0f64, |m, g| m.max(g.abs())) / bounds.p_max_kw;
    let floor = CURVATURE_FLOOR * largest.max(slope).max(f64::MIN_POSITIVE);
    // ½·Dₜ·(δeₜ − δeₜ₋₁)² + ½·hₜ·((δeₜ₋₁ + δeₜ)/2)², δe₋₁ = 0.
    let mut diag = vec![0.0; steps];
    let mut upper = vec![0.0; steps]; // (eₜ₋₁, eₜ)
    for t in 0..steps {
        let (d, h) = (curvature.energy_step[t], curvature.soc[t]);
        diag[t] += d + 0.25 * h;
        if t > 0 {
            diag[t - 1] += d + 0.25 * h;
            upper[t] = 0.25 * h - d;
        }
    }
    let path = bounds.energy(point);
    // The windows' s·(pᵢ + qᵢ) on eᵢ's diagonal, and the linear terms of m, n and θ.
    let moved = window_moved(bounds, point, &curvature.depth);
    let mut q = vec![0.0; columns.len() + 3 * curvature.depth.len()];
    for (w, window) in curvature.depth.iter().enumerate() {
        let (m, n, theta) = depth_columns(&columns, w);
        for (k, i) in window.points.clone().enumerate().filter(|&(_, i)| i > 0) {
            let (p, r) = (window.spread * window.p[k], window.spread * window.q[k]);
            diag[i - 1] += p + r; // its linear term −diag·ē follows with the band's
            q[m] += p * path[i];
            q[n] += r * path[i];
        }
        // ½·k·(θ − θ̄ + κ·(m − n))².
        let (bend, kappa) = (window.bend, window.kappa);
        q[theta] -= bend * moved[w];
        q[m] -= bend * kappa * moved[w];
        q[n] += bend * kappa * moved[w];
    }
    let energy = &path[1..];
    let mut values = vec![floor; 2 * steps];
    for (i, (g, x)) in gradient.iter().zip(point).enumerate() {
        q[i] = g - floor * x;
    }
    for t in 0..steps {
        if t > 0 {
            values.push(upper[t]);
        }
        values.push(diag[t]);
        // −(Q·ē)ₜ with the symmetric band Q.
        let mut band = diag[t] * energy[t];
        if t > 0 {
            band += upper[t] * energy[t - 1];
        }
        if t + 1 < steps {
            band += upper[t + 1] * energy[t + 1];
        }
        q[columns.energy(t)] -= band;
    }
    for window in &curvature.depth {
        // Column m: (eᵢ, m) = −s·pᵢ, (m, m) = s + k·κ²; column n: (eᵢ, n) = −s·qᵢ,
        // (m, n) = −k·κ², (n, n) = s + k·κ²; column θ: (m, θ) = k·κ, (n, θ) = −k·κ, (θ, θ) = k.
        let energies = |weights: &[f64]| -> Vec<f64> {
            let points = window.points.clone().zip(weights);
            points
                .filter(|&(i, _)| i > 0)
                .map(|(_, w)| -window.spread * w)
                .collect()
        };
        let (bend, kappa) = (window.bend, window.kappa);
        let diagonal = window.spread + bend * kappa * kappa + floor;
        values.extend(energies(&window.p));
        values.push(diagonal);
        values.extend(energies(&window.q));
        values.push(-bend * kappa * kappa);
        values.push(diagonal);
        values.extend([bend * kappa, -bend * kappa, bend + floor]);
    }
    (values, q)
}

/// The charge each window moves at `point`, Θ_w = h·Σₜ (k⁺·P⁺ₜ + k⁻·P⁻ₜ) over its intervals.
fn window_moved(bounds: &Bounds, point: &[f64], windows: &[WindowCurvature]) -> Vec<f64> {
    let (plus, minus) = bounds.split(point);
    windows
        .iter()
        .map(|w| {
            let intervals = w.points.start..w.points.end - 1;
            intervals
                .map(|t| bounds.charge_moved() * plus[t] + bounds.discharge_moved() * minus[t])
                .sum()
        })
        .collect()
}

/// The columns of window w's free variables (m_w, n_w, θ_w), after Ω's 3T.
fn depth_columns(columns: &Columns, w: usize) -> (usize, usize, usize) {
    let first = columns.len() + 3 * w;
    (first, first + 1, first + 2)
}

/// The rows θ_w − h·Σₜ (k⁺·P⁺ₜ + k⁻·P⁻ₜ) = 0 that tie each window's θ to its charge moved.
fn moved_rows(bounds: &Bounds, windows: &[Range<usize>]) -> Vec<Vec<(usize, f64)>> {
    let columns = Columns {
        steps: bounds.steps,
    };
    windows
        .iter()
        .enumerate()
        .map(|(w, points)| {
            let mut row = vec![(depth_columns(&columns, w).2, 1.0)];
            for t in points.start..points.end - 1 {
                row.push((columns.plus(t), -bounds.charge_moved()));
                row.push((columns.minus(t), -bounds.discharge_moved()));
            }
            row
        })
        .collect()
}

/// P's sparsity pattern with the given values, with the depth windows' columns for windows
/// of the given point ranges.
fn pattern(steps: usize, windows: &[Range<usize>], values: Vec<f64>) -> CscMatrix<f64> {
    let columns = Columns { steps };
    let n = columns.len() + 3 * windows.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(values.len());
    colptr.push(0);
    for j in 0..2 * steps {
        rowval.push(j);
        colptr.push(rowval.len());
    }
    for t in 0..steps {
        if t > 0 {
            rowval.push(columns.energy(t - 1));
        }
        rowval.push(columns.energy(t));
        colptr.push(rowval.len());
    }
    for (w, points) in windows.iter().enumerate() {
        let (m, n_col, theta) = depth_columns(&columns, w);
        for (column, extra) in [(m, vec![]), (n_col, vec![m])] {
            rowval.extend(
                points
                    .clone()
                    .filter(|&i| i > 0)
                    .map(|i| columns.energy(i - 1)),
            );
            rowval.extend(extra);
            rowval.push(column);
            colptr.push(rowval.len());
        }
        rowval.extend([m, n_col, theta]);
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, values)
}
impl NewtonStep {
    pub fn new(bounds: &Bounds) -> Self {
        Self {
            bounds: bounds.clone(),
            qp: None,
            windows: Vec::new(),
        }
    }

    /// This step's solver for another session (`bounds`): its QP is kept, with new
    /// constraint data, when the layout is the same ([`OmegaQp::rebind`]), and built anew
    /// at the first step otherwise.
    pub fn reuse(mut self, bounds: &Bounds) -> Self {
        if let Some(qp) = &mut self.qp
            && !qp.rebind(bounds, &moved_rows(bounds, &self.windows))
        {
            self.qp = None;
        }
        self.bounds = bounds.clone();
        self
    }

    /// The minimiser over Ω of the quadratic model of J at `point` (a point of Ω).
    pub fn minimise(
        &mut self,
        point: &[f64],
        gradient: &[f64],
        curvature: &Curvature,
    ) -> Result<QpSolution, QpFailed> {
        let (values, q) = model(&self.bounds, point, gradient, curvature);
        let windows: Vec<Range<usize>> = curvature.depth.iter().map(|w| w.points.clone()).collect();
        match &mut self.qp {
            Some(qp) if windows == self.windows => qp.solve(Some(&values), &q),
            _ => {
                let steps = self.bounds.steps;
                let qp = self.qp.insert(
                    OmegaQp::new(
                        &self.bounds,
                        pattern(steps, &windows, values),
                        &q,
                        &moved_rows(&self.bounds, &windows),
                        STEP_GAP,
                    )?
                    .trying_active_sets(),
                );
                self.windows = windows;
                qp.solve(None, &q)
            }
        }
    }
}
