//! Euclidean projection onto Ω by clarabel.
//!
//! The QP  min ½‖u − v‖²  s.t. u ∈ Ω  is posed with explicit energies, x = (u₁…u_T, e₁…e_T):
//!
//! ```text
//! P = diag(I_T, 0),  q = (−v, 0)
//! e_t − e_{t−1} − k·u_t = 0        (e_0 = e₀)               ZeroCone(T)
//! ±u_t ≤ p_max,  e_t ≤ hi_t,  −e_t ≤ −lo_t                  NonnegativeCone(4T)
//! ```
//!
//! The matrices are built once per session; each projection only replaces q, so one solver
//! (presolve off, as data updates require) serves every iteration. Tolerances (gap
//! 1e-12, feasibility 1e-11) put the result inside Ω to ~1e-9 and within ~1e-5 kW of the
//! exact projection (an interior-point gap ε leaves a distance of order √ε).

#![allow(non_snake_case)] // P, A, b: the names of clarabel's problem data

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::feasible::Bounds;
use super::omega::Rows;

/// A projection that did not end `Solved`: clarabel's status, kept as data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("projection onto the feasible set ended with clarabel status {status:?}")]
pub struct ProjectionFailed {
    pub status: String,
}

/// A projected point; `exact` is false when clarabel reached only its reduced accuracy
/// (`AlmostSolved`), which the caller counts and reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    pub point: Vec<f64>,
    pub exact: bool,
}

/// The problem data that stay fixed over a session.
struct Data {
    P: CscMatrix<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: [SupportedConeT<f64>; 2],
}

impl Data {
    fn solver(&self, q: &[f64]) -> Result<DefaultSolver<f64>, ProjectionFailed> {
        DefaultSolver::new(&self.P, q, &self.A, &self.b, &self.cones, settings()).map_err(|e| {
            ProjectionFailed {
                status: format!("setup error: {e}"),
            }
        })
    }
}

/// The reusable projector of one session.
pub struct Projector {
    steps: usize,
    data: Data,
    solver: DefaultSolver<f64>,
    q: Vec<f64>,
}

impl std::fmt::Debug for Projector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Projector")
            .field("steps", &self.steps)
            .finish()
    }
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-11)
        .build()
        .expect("valid clarabel settings")
}

impl Projector {
    pub fn new(bounds: &Bounds) -> Result<Self, ProjectionFailed> {
        let t_max = bounds.steps;
        let n = 2 * t_max;
        let (u, e) = (|t: usize| t, |t: usize| t_max + t); // column of u_t, e_t (0-based t)
        let P = CscMatrix::new_from_triplets(
            n,
            n,
            (0..t_max).collect(),
            (0..t_max).collect(),
            vec![1.0; t_max],
        );
        let mut rows = Rows::default();
        rows.energy_balance(bounds, u, e);
        rows.bounds(bounds, u, e);
        let A = rows.matrix(n);
        let cones = [
            SupportedConeT::ZeroConeT(t_max),
            SupportedConeT::NonnegativeConeT(4 * t_max),
        ];
        let q = vec![0.0; n];
        let data = Data {
            P,
            A,
            b: rows.b,
            cones,
        };
        let solver = data.solver(&q)?;
        Ok(Self {
            steps: t_max,
            data,
            solver,
            q,
        })
    }

    /// The point of Ω nearest to `v`.
    pub fn project(&mut self, v: &[f64]) -> Result<Projection, ProjectionFailed> {
        for (q, v) in self.q.iter_mut().zip(v) {
            *q = -v;
        }
        self.solver
            .update_q(&self.q)
            .map_err(|e| ProjectionFailed {
                status: format!("data update error: {e}"),
            })?;
        self.solver.solve();
        if !matches!(
            self.solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            // A reused interior-point solver occasionally stalls (InsufficientProgress) where a
            // fresh one succeeds: rebuild it once from the fixed data before giving up.
            self.solver = self.data.solver(&self.q)?;
            self.solver.solve();
        }
        match self.solver.solution.status {
            status @ (SolverStatus::Solved | SolverStatus::AlmostSolved) => Ok(Projection {
                point: self.solver.solution.x[..self.steps].to_vec(),
                exact: status == SolverStatus::Solved,
            }),
            status => Err(ProjectionFailed {
                status: format!("{status:?}"),
            }),
        }
    }
}
