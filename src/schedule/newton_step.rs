//! The Newton step: the quadratic model of J at uₖ minimised over Ω,
//!
//! ```text
//! min_{u ∈ Ω}  gᵀ(u − uₖ) + ½·(u − uₖ)ᵀ·D·(u − uₖ) + ½·Σₜ hₜ·(sₜ − sₜ(uₖ))²
//! ```
//!
//! with g = ∇J(uₖ) and the Hessian in its factors ([`Curvature`]): D on the power and h on
//! the mean state of charge sₜ = (eₜ₋₁ + eₜ)/2. In the [`OmegaQp`]'s variables (u, e) the
//! s-term is tridiagonal in e, so P stays sparse (3T entries) and keeps its pattern from
//! one step to the next. It is the projection onto Ω in the metric of the Hessian of
//! uₖ − ∇²J⁻¹·g: projected gradient descent with the Newton metric.

#![allow(non_snake_case)] // P: the name of clarabel's problem data

use clarabel::algebra::CscMatrix;

use super::conditioned::Curvature;
use super::feasible::Bounds;
use super::omega_qp::{OmegaQp, QpFailed, QpSolution, energy_column, power_column};

/// Smallest curvature kept, relative to the largest: keeps P's pattern and the step
/// bounded where J is (nearly) linear.
const CURVATURE_FLOOR: f64 = 1e-9;

/// The reusable Newton-step QP of one session.
#[derive(Debug)]
pub struct NewtonStep {
    bounds: Bounds,
    /// Built at the first step, so that clarabel's equilibration sees the real Hessian.
    qp: Option<OmegaQp>,
}

/// P's values in the pattern's order (column by column: uⱼ; then per eₜ the entry
/// (eₜ₋₁, eₜ) for t ≥ 1 and the diagonal (eₜ, eₜ)) and q, for the model at `point`.
fn model(
    bounds: &Bounds,
    point: &[f64],
    gradient: &[f64],
    curvature: &Curvature,
) -> (Vec<f64>, Vec<f64>) {
    let steps = bounds.steps;
    let largest = curvature
        .power
        .iter()
        .chain(&curvature.soc)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = gradient.iter().fold(largest, |m, g| m.max(g.abs()));
    let floor = CURVATURE_FLOOR * scale.max(f64::MIN_POSITIVE);
    let d: Vec<f64> = curvature.power.iter().map(|v| v.max(floor)).collect();
    let h: Vec<f64> = curvature.soc.iter().map(|v| v.max(floor)).collect();
    // The s-term: ½·hₜ·((δeₜ₋₁ + δeₜ)/2)², δe₋₁ = 0.
    let mut diag = vec![0.0; steps];
    let mut upper = vec![0.0; steps]; // (eₜ₋₁, eₜ)
    for t in 0..steps {
        diag[t] += 0.25 * h[t];
        if t > 0 {
            diag[t - 1] += 0.25 * h[t];
            upper[t] = 0.25 * h[t];
        }
    }
    let energy = &bounds.energy(point)[1..];
    let mut values = d.clone();
    let mut q = vec![0.0; 2 * steps];
    for t in 0..steps {
        if t > 0 {
            values.push(upper[t]);
        }
        values.push(diag[t]);
        q[power_column(t)] = gradient[t] - d[t] * point[t];
        // −(P_e·ē)ₜ with the symmetric P_e.
        let mut pe = diag[t] * energy[t];
        if t > 0 {
            pe += upper[t] * energy[t - 1];
        }
        if t + 1 < steps {
            pe += upper[t + 1] * energy[t + 1];
        }
        q[energy_column(steps, t)] = -pe;
    }
    (values, q)
}

/// P's sparsity pattern with the given values.
fn pattern(steps: usize, values: Vec<f64>) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(2 * steps + 1);
    let mut rowval = Vec::with_capacity(3 * steps);
    colptr.push(0);
    for j in 0..steps {
        rowval.push(power_column(j));
        colptr.push(rowval.len());
    }
    for t in 0..steps {
        if t > 0 {
            rowval.push(energy_column(steps, t - 1));
        }
        rowval.push(energy_column(steps, t));
        colptr.push(rowval.len());
    }
    CscMatrix::new(2 * steps, 2 * steps, colptr, rowval, values)
}

impl NewtonStep {
    pub fn new(bounds: &Bounds) -> Self {
        Self {
            bounds: bounds.clone(),
            qp: None,
        }
    }

    /// The minimiser over Ω of the quadratic model of J at `point` (a point of Ω).
    pub fn minimise(
        &mut self,
        point: &[f64],
        gradient: &[f64],
        curvature: &Curvature,
    ) -> Result<QpSolution, QpFailed> {
        let (values, q) = model(&self.bounds, point, gradient, curvature);
        match &mut self.qp {
            Some(qp) => qp.solve(Some(&values), &q),
            None => {
                let steps = self.bounds.steps;
                let qp = self
                    .qp
                    .insert(OmegaQp::new(&self.bounds, pattern(steps, values), &q)?);
                qp.solve(None, &q)
            }
        }
    }
}
