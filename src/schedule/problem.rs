//! What the solvers need from a problem, apart from how it is computed (argmin's split of
//! problem and solver): J with its gradient, its curvature, and a projection onto Ω.

use super::conditioned::Curvature;
use super::objective::ObjectiveError;
use super::omega_qp::{QpFailed, QpSolution};

/// A differentiable objective J of the power profile (kW).
pub trait SmoothObjective {
    /// J(u).
    fn value(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError>;
    /// J(u) and ∇J(u), €/kW.
    fn value_and_gradient(&self, power_kw: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError>;
}

/// An objective that also gives its Hessian, in the factors the Newton step's QP takes.
pub trait SecondOrder: SmoothObjective {
    fn curvature(&self, power_kw: &[f64]) -> Curvature;
}

/// The Euclidean projection onto a closed convex set.
pub trait Project {
    fn project(&mut self, v: &[f64]) -> Result<QpSolution, QpFailed>;
}
