//! Euclidean projection onto Ω: the [`OmegaQp`] min ½‖u − v‖² over Ω, i.e.
//! P = diag(I_T, 0) and q = (−v, 0). Each projection replaces q only. An interior-point gap ε
//! leaves a distance of order √ε: the result lies within ~1e-5 kW of the exact projection.

use clarabel::algebra::CscMatrix;

use super::feasible::Bounds;
use super::omega_qp::{OmegaQp, QpFailed, QpSolution};

/// The reusable projector of one session.
#[derive(Debug)]
pub struct Projector {
    qp: OmegaQp,
    q: Vec<f64>,
}

impl Projector {
    pub fn new(bounds: &Bounds) -> Result<Self, QpFailed> {
        let steps = bounds.steps;
        let identity = CscMatrix::new_from_triplets(
            2 * steps,
            2 * steps,
            (0..steps).collect(),
            (0..steps).collect(),
            vec![1.0; steps],
        );
        let q = vec![0.0; 2 * steps];
        Ok(Self {
            qp: OmegaQp::new(bounds, identity, &q)?,
            q,
        })
    }
}

impl super::problem::Project for Projector {
    /// The point of Ω nearest to `v`.
    fn project(&mut self, v: &[f64]) -> Result<QpSolution, QpFailed> {
        for (q, v) in self.q.iter_mut().zip(v) {
            *q = -v;
        }
        self.qp.solve(None, &self.q)
    }
}
