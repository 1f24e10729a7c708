//! Euclidean projection onto Ω: the [`OmegaQp`] min ½‖x − v‖² over Ω for a schedule
//! x = (P⁺, P⁻), i.e. P = diag(I_2T, 0) and q = (−v, 0). Each projection replaces q only.
//! An interior-point gap ε leaves a distance of order √ε: at [`PROJECTION_GAP`] the result
//! lies within ~1e-5 kW of the exact projection.

use clarabel::algebra::CscMatrix;

use super::feasible::Bounds;
use super::omega_qp::{OmegaQp, QpFailed, QpSolution};

/// clarabel's duality-gap tolerance for a projection.
const PROJECTION_GAP: f64 = 1e-12;

/// The reusable projector of one session.
#[derive(Debug)]
pub struct Projector {
    qp: OmegaQp,
    q: Vec<f64>,
}

impl Projector {
    pub fn new(bounds: &Bounds) -> Result<Self, QpFailed> {
        let (n, x) = (3 * bounds.steps, bounds.variables());
        let identity =
            CscMatrix::new_from_triplets(n, n, (0..x).collect(), (0..x).collect(), vec![1.0; x]);
        let q = vec![0.0; n];
        Ok(Self {
            qp: OmegaQp::new(bounds, identity, &q, &[], PROJECTION_GAP)?,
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
