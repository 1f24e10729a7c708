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
    /// The size of J's terms at u, €, against which a solver's accuracy is measured: where
    /// terms of opposite sign cancel, |J| alone would demand digits J does not have.
    fn scale(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.value(power_kw)?.abs())
    }
}

/// An objective that also gives its Hessian, in the factors the Newton step's QP takes.
pub trait SecondOrder: SmoothObjective {
    /// J(u), ∇J(u) and ∇²J(u), computed together (a Newton step needs all three).
    fn second_order(&self, power_kw: &[f64]) -> Result<(f64, Vec<f64>, Curvature), ObjectiveError>;
}

/// The oracles of a closed, bounded convex set.
pub trait Project {
    /// The Euclidean projection of `v` onto the set.
    fn project(&mut self, v: &[f64]) -> Result<QpSolution, QpFailed>;
    /// A point of the set minimising `cost`ᵀz.
    fn minimize_linear(&mut self, cost: &[f64]) -> Result<QpSolution, QpFailed>;
}

/// J's values from one implementation and its gradient from another: the reference path
/// takes ∇J from burn's autodiff and J from the f64 evaluator, which computes the same
/// values (to 1e-13) without a pass through burn for each backtracking test. J's scale
/// comes from the values' implementation too.
pub struct ExactValues<'o, V, G> {
    pub values: &'o V,
    pub gradients: &'o G,
}

impl<V: SmoothObjective, G: SmoothObjective> SmoothObjective for ExactValues<'_, V, G> {
    fn value(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError> {
        self.values.value(power_kw)
    }

    fn value_and_gradient(&self, power_kw: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let (_, gradient) = self.gradients.value_and_gradient(power_kw)?;
        Ok((self.values.value(power_kw)?, gradient))
    }

    fn scale(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError> {
        self.values.scale(power_kw)
    }
}
