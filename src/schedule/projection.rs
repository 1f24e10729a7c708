//! The two oracles of Ω the first-order path needs, each a reusable [`OmegaQp`] over a
//! schedule x = (P⁺, P⁻):
//! - the Euclidean projection min ½‖x − v‖² over Ω, i.e. P = diag(I_2T, 0) and q = (−v, 0).
//!   An interior-point gap ε leaves a distance of order √ε: at [`PROJECTION_GAP`] the result
//!   lies within ~1e-5 kW of the exact projection;
//! - the linear minimisation min cᵀx over Ω (P = 0), built on first use, which bounds how far
//!   a point's J is above min J ([`super::pgd`]). Ω is bounded (0 ≤ P± and P⁺ + P⁻ ≤ p_max),
//!   so it always has a solution; c is scaled to unit length, since clarabel's tolerances
//!   are absolute for small costs.

use clarabel::algebra::CscMatrix;

use super::feasible::Bounds;
use super::omega_qp::{OmegaQp, QpFailed, QpSolution};

/// clarabel's duality-gap tolerance for a projection.
const PROJECTION_GAP: f64 = 1e-12;

/// clarabel's duality-gap tolerance for a linear minimisation (of a unit-length cost).
const LINEAR_GAP: f64 = 1e-8;

/// The reusable oracles of one session.
#[derive(Debug)]
pub struct Projector {
    bounds: Bounds,
    qp: OmegaQp,
    linear: Option<Box<OmegaQp>>,
    q: Vec<f64>,
}

impl Projector {
    pub fn new(bounds: &Bounds) -> Result<Self, QpFailed> {
        let (n, x) = (3 * bounds.steps, bounds.variables());
        let identity =
            CscMatrix::new_from_triplets(n, n, (0..x).collect(), (0..x).collect(), vec![1.0; x]);
        let q = vec![0.0; n];
        Ok(Self {
            bounds: bounds.clone(),
            qp: OmegaQp::new(bounds, identity, &q, &[], PROJECTION_GAP)?,
            linear: None,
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

    /// A point of Ω minimising `cost`ᵀx.
    fn minimize_linear(&mut self, cost: &[f64]) -> Result<QpSolution, QpFailed> {
        let linear = match &mut self.linear {
            Some(linear) => linear,
            empty => {
                let n = self.q.len();
                let zero = CscMatrix::zeros((n, n));
                empty.insert(Box::new(OmegaQp::new(
                    &self.bounds,
                    zero,
                    &self.q,
                    &[],
                    LINEAR_GAP,
                )?))
            }
        };
        let length = cost.iter().map(|c| c * c).sum::<f64>().sqrt();
        let q: Vec<f64> = (0..self.q.len())
            .map(|i| {
                cost.get(i)
                    .map_or(0.0, |c| c / length.max(f64::MIN_POSITIVE))
            })
            .collect();
        linear.solve(None, &q)
    }
}
