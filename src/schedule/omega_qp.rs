//! A quadratic program over Ω, solved by one reusable clarabel solver.
//!
//! Variables (P⁺₁…P⁺_T, P⁻₁…P⁻_T, e₁…e_T): the power bought and sold and the energy after
//! each interval ([`Columns`]), with
//!
//! ```text
//! min ½·zᵀPz + qᵀz
//! e_t − e_{t−1} − k⁺·P⁺_t + k⁻·P⁻_t = 0     (e_0 = e₀)                     ZeroCone(T)
//! P⁺_t ≥ 0,  0 ≤ P⁻_t ≤ d_max,  P⁺_t + P⁻_t ≤ p_max,  lo_t ≤ e_t ≤ hi_t   NonnegativeCone(6T)
//! ```
//!
//! The constraints are built once per session; each solve replaces q and, if given, the
//! values of P on its fixed sparsity pattern, so one solver (presolve off, as data updates
//! require) serves every iteration. The feasibility tolerance 1e-11 puts the result inside
//! Ω to ~1e-9; the duality-gap tolerance is the caller's ([`OmegaQp::new`]); iterative
//! refinement of the KKT solves is off, and so is equilibration: clarabel scales a solver's
//! data once, at set-up, and keeps that scaling through data updates, so with it a reused
//! solver's result would depend on the data it was built from.

#![allow(non_snake_case)] // P, A, b: the names of clarabel's problem data

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::active_set::{self, Row};
use super::feasible::Bounds;
use super::omega::{Columns, Rows, bound_rows};

/// A QP over Ω that gave no point; clarabel's status is kept as data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpFailed {
    #[error("clarabel rejected the QP over the feasible set: {0}")]
    Setup(String),
    #[error("clarabel refused a data update of the QP over the feasible set: {0}")]
    Update(String),
    #[error("the QP over the feasible set ended with clarabel status {0:?}")]
    Status(SolverStatus),
}

/// A solution; `exact` is false when clarabel reached only its reduced accuracy
/// (`AlmostSolved`), which the caller counts and reports.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The schedule x = (P⁺, P⁻), kW.
    pub point: Vec<f64>,
    pub exact: bool,
    /// Solved on the previous solution's active set ([`active_set`]), not by clarabel.
    pub on_active_set: bool,
}

fn settings(gap: f64) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .tol_gap_abs(gap)
        .tol_gap_rel(gap)
        .tol_feas(1e-11)
        // The KKT systems of these small, well-scaled QPs are solved accurately enough
        // without refinement; it halves the solve time (same optimum to 1e-9, tested).
        .iterative_refinement_enable(false)
        // Without equilibration a solve depends on its own data only, whatever the solver
        // solved before (the fleet reuses one across its rows); the 1000-session fleet bench
        // takes 57 638 interior-point iterations instead of 57 199 with it.
        .equilibrate_enable(false)
        .build()
        .expect("valid clarabel settings")
}

/// Ω's rows: the energy balance (ZeroCone), then the `links`, then the bounds.
fn constraint_rows(bounds: &Bounds, links: &[Vec<(usize, f64)>]) -> Rows {
    let columns = Columns {
        steps: bounds.steps,
    };
    let mut rows = Rows::default();
    rows.energy_balance(bounds, &columns);
    for link in links {
        rows.push(link, 0.0);
    }
    rows.bounds(bounds, &columns);
    rows
}

/// The reusable QP solver of one session.
pub struct OmegaQp {
    steps: usize,
    gap: f64,
    P: CscMatrix<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: [SupportedConeT<f64>; 2],
    q: Vec<f64>,
    solver: DefaultSolver<f64>,
    /// A's rows, and the active set of the last solution, when solves first try that set
    /// ([`OmegaQp::trying_active_sets`]).
    rows: Option<Vec<Row>>,
    active: Option<Vec<usize>>,
    /// The last solution's multipliers of every row: where several held rows imply each
    /// other, the next solve takes the split nearest to them ([`active_set`]).
    duals: Vec<f64>,
}

impl std::fmt::Debug for OmegaQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OmegaQp")
            .field("steps", &self.steps)
            .finish()
    }
}

impl OmegaQp {
    /// The QP with the objective ½·zᵀPz + qᵀz (`P` upper triangular, n × n with n ≥ 3T:
    /// columns beyond Ω's 3T are further variables, tied to Ω's by the equations
    /// `links` (each Σ coefficient·variable = 0)), solved to the absolute and relative
    /// duality gap `gap`; later solves may change P's values on this pattern.
    pub fn new(
        bounds: &Bounds,
        P: CscMatrix<f64>,
        q: &[f64],
        links: &[Vec<(usize, f64)>],
        gap: f64,
    ) -> Result<Self, QpFailed> {
        let steps = bounds.steps;
        let rows = constraint_rows(bounds, links);
        let A = rows.matrix(P.n.max(Columns { steps }.len()));
        let cones = [
            SupportedConeT::ZeroConeT(steps + links.len()),
            SupportedConeT::NonnegativeConeT(bound_rows(bounds) * steps),
        ];
        let solver = DefaultSolver::new(&P, q, &A, &rows.b, &cones, settings(gap))
            .map_err(|e| QpFailed::Setup(e.to_string()))?;
        Ok(Self {
            steps,
            gap,
            P,
            A,
            b: rows.b,
            cones,
            q: q.to_vec(),
            solver,
            rows: None,
            active: None,
            duals: Vec::new(),
        })
    }

    /// The same QP whose solves first try the previous solution's active set: a step of
    /// projected Newton, whose successive QPs share it once the optimum's constraints are
    /// identified. Without this, every solve is clarabel's.
    pub fn trying_active_sets(self) -> Self {
        Self {
            rows: Some(active_set::rows_of(&self.A)),
            ..self
        }
    }

    /// Rows of the ZeroCone: the energy balance and the links.
    fn equalities(&self) -> usize {
        match self.cones[0] {
            SupportedConeT::ZeroConeT(rows) => rows,
            _ => 0,
        }
    }

    /// Takes the constraints of another session with the same layout (T, the bound rows and
    /// the links' pattern: the same sparsity of A), keeping clarabel's symbolic factorisation
    /// and allocations, so the next solve skips the set-up (about 0.17 ms at T = 48). False,
    /// and nothing changed, when the layout differs or clarabel refuses the update. The
    /// solver has no equilibration to carry over, so the rebound QP solves exactly as a fresh
    /// one would (tested): a fleet's results do not depend on how its rows are spread over
    /// workers.
    pub fn rebind(&mut self, bounds: &Bounds, links: &[Vec<(usize, f64)>]) -> bool {
        let rows = constraint_rows(bounds, links);
        // As many columns as the rows use, so that another layout is compared, not indexed.
        let used = rows.cols.iter().max().map_or(0, |c| c + 1);
        let A = rows.matrix(self.A.n.max(used));
        let same = (A.m, A.n) == (self.A.m, self.A.n)
            && A.colptr == self.A.colptr
            && A.rowval == self.A.rowval;
        if !same
            || self.solver.update_A(&A.nzval).is_err()
            || self.solver.update_b(&rows.b).is_err()
        {
            return false;
        }
        if self.rows.is_some() {
            self.rows = Some(active_set::rows_of(&A));
        }
        self.A = A;
        self.b = rows.b;
        self.active = None;
        true
    }

    /// Minimises with new q and, when `p_values` is given, new values of P (in the order
    /// of the pattern's entries).
    pub fn solve(&mut self, p_values: Option<&[f64]>, q: &[f64]) -> Result<QpSolution, QpFailed> {
        if let Some(values) = p_values {
            self.P.nzval.copy_from_slice(values);
        }
        self.q.copy_from_slice(q);
        if let (Some(rows), Some(active)) = (&self.rows, &self.active) {
            let qp = active_set::Qp {
                p: &self.P,
                q: &self.q,
                rows,
                b: &self.b,
                equalities: self.equalities(),
            };
            // A refused guess (either reason) leaves this step to clarabel; the next step
            // tries the active set clarabel finds.
            if let Ok(solved) = qp.solve_near(active, &self.duals) {
                self.active = Some(solved.active);
                self.duals = solved.duals;
                return Ok(QpSolution {
                    point: solved.z[..2 * self.steps].to_vec(),
                    exact: true,
                    on_active_set: true,
                });
            }
        }
        // With active sets tried, clarabel may not have seen the values of earlier solves.
        if p_values.is_some() || self.rows.is_some() {
            self.solver
                .update_P(&self.P.nzval)
                .map_err(|e| QpFailed::Update(e.to_string()))?;
        }
        self.solver
            .update_q(&self.q)
            .map_err(|e| QpFailed::Update(e.to_string()))?;
        self.solver.solve();
        if !matches!(
            self.solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            // A reused interior-point solver occasionally stalls (InsufficientProgress) where a
            // fresh one succeeds: rebuild it once from the current data before giving up.
            self.solver = DefaultSolver::new(
                &self.P,
                q,
                &self.A,
                &self.b,
                &self.cones,
                settings(self.gap),
            )
            .map_err(|e| QpFailed::Setup(e.to_string()))?;
            self.solver.solve();
        }
        let solution = &self.solver.solution;
        if self.rows.is_some() {
            self.active = Some(active_set::active_rows(
                self.equalities(),
                &solution.s,
                &solution.z,
                &self.b,
            ));
            self.duals = solution.z.clone();
        }
        match solution.status {
            status @ (SolverStatus::Solved | SolverStatus::AlmostSolved) => Ok(QpSolution {
                point: solution.x[..2 * self.steps].to_vec(),
                exact: status == SolverStatus::Solved,
                on_active_set: false,
            }),
            status => Err(QpFailed::Status(status)),
        }
    }
}
