//! One session solved by the chosen method, and certified by the exact cone program when
//! asked: the dispatch behind `v2g schedule`.

use anyhow::Result;
use clarabel::solver::SolverStatus;

use super::session::Session;
use super::{Schedule, Scheduler, conic, describe};

/// How to solve the schedule problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Projected gradient descent (burn autodiff + clarabel projections).
    Pgd,
    /// The exact exponential-cone program in clarabel, with its dual bound.
    Conic,
    /// Both, reporting how far PGD is from the certified optimum.
    Both,
}

/// A schedule with the method that produced it and, with the cone program, its certificate.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Report {
    #[serde(flatten)]
    pub schedule: Schedule,
    pub method: Method,
    /// Dual bound of the cone program: no schedule in Ω has a lower J, €.
    pub lower_bound_eur: Option<f64>,
    /// Relative primal-dual gap of the cone program.
    pub gap_rel: Option<f64>,
    /// The cone program's own primal objective (exact softplus, f64), €.
    pub conic_objective_eur: Option<f64>,
    pub conic_solve_ms: Option<f64>,
    /// `both`: (J_pgd − J_conic)/scale, both evaluated by the same network, with
    /// scale = max(|J_conic|, ρ·|θ1| + (1 − ρ)·|θ2|): J is a difference of its two terms and
    /// can be near 0 where a plain relative error says nothing.
    pub pgd_vs_conic_rel: Option<f64>,
}

/// Solves `session` (named `path` in errors) with `method`.
pub fn solve(
    scheduler: &Scheduler,
    session: &Session,
    path: &str,
    method: Method,
) -> Result<Report> {
    let mut prepared = scheduler.prepare(session, path)?;
    let pgd = match method {
        Method::Conic => None,
        Method::Pgd | Method::Both => Some(scheduler.solve(&mut prepared, None)?),
    };
    let mut report = Report {
        schedule: Schedule::default(),
        method,
        lower_bound_eur: None,
        gap_rel: None,
        conic_objective_eur: None,
        conic_solve_ms: None,
        pgd_vs_conic_rel: None,
    };
    if method == Method::Pgd {
        scheduler.recycle(prepared);
        report.schedule = pgd.expect("solved above");
        return Ok(report);
    }
    let certified = conic::solve(scheduler.model, &prepared.session)?;
    let mut exact = describe(
        &prepared,
        prepared.bounds.without_round_trips(&certified.schedule),
    );
    scheduler.recycle(prepared);
    exact.iterations = certified.iterations as usize;
    exact.converged = certified.status == SolverStatus::Solved;
    exact.solve_ms = certified.solve_ms;
    report.lower_bound_eur = Some(certified.lower_bound_eur);
    report.gap_rel = Some(certified.gap_rel);
    report.conic_objective_eur = Some(certified.objective_eur);
    report.conic_solve_ms = Some(certified.solve_ms);
    report.schedule = match pgd {
        Some(pgd) => {
            let scale = exact.costs().scale(session.file.rho).max(1e-12);
            report.pgd_vs_conic_rel = Some((pgd.objective_eur - exact.objective_eur) / scale);
            pgd
        }
        None => exact,
    };
    Ok(report)
}
