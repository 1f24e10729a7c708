//! The exact cone program certifies the solvers: tiny duality gap, projected Newton within
//! 1e-6 and the FISTA reference path within 1e-4 of the optimum.

mod common;

use v2g::checkpoint::load_model;
use v2g::schedule::certify::{Method, solve};
use v2g::schedule::session::Session;
use v2g::schedule::{Algorithm, Scheduler};

#[test]
fn conic_certifies_both_algorithms_on_the_default_session_for_every_rho() {
    let dir = tempfile::tempdir().unwrap();
    let session_path = common::session_with(dir.path(), "", "");
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    for (algorithm, tolerance) in [(Algorithm::Newton, 1e-6), (Algorithm::Fista, 1e-4)] {
        let scheduler = Scheduler::new(&model, device.clone())
            .unwrap()
            .with_algorithm(algorithm);
        certified(&scheduler, &session_path, tolerance);
    }
}

fn certified(scheduler: &Scheduler, session_path: &std::path::Path, tolerance: f64) {
    for rho in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let session = Session::load(session_path).unwrap().with_rho(rho).unwrap();
        let report = solve(scheduler, &session, "session.toml", Method::Both).unwrap();
        let gap = report.gap_rel.unwrap();
        let diff = report.pgd_vs_conic_rel.unwrap();
        let algorithm = scheduler.algorithm;
        assert!(gap <= 1e-6, "ρ = {rho}: relative gap {gap}");
        assert!(
            diff.abs() <= tolerance,
            "ρ = {rho}, {algorithm:?} vs conic {diff}"
        );
        // The certificate bounds every schedule: PGD's J cannot undercut the dual bound.
        let bound = report.lower_bound_eur.unwrap();
        assert!(
            report.schedule.objective_eur >= bound - 1e-4 * bound.abs().max(1.0),
            "ρ = {rho}"
        );
        assert!(report.schedule.converged);
    }
}

#[test]
fn conic_schedule_is_feasible_and_matches_its_own_objective() {
    let dir = tempfile::tempdir().unwrap();
    let session = Session::load(&common::session_with(dir.path(), "", "")).unwrap();
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let scheduler = Scheduler::new(&model, device).unwrap();
    let report = solve(&scheduler, &session, "session.toml", Method::Conic).unwrap();
    assert!(
        report.schedule.violation <= 1e-6,
        "violation {}",
        report.schedule.violation
    );
    // J evaluated at the conic schedule from the weights (f64) agrees with the cone
    // program's primal objective (its epigraph variables) to the solver's accuracy.
    let primal = report.conic_objective_eur.unwrap();
    assert!(
        (report.schedule.objective_eur - primal).abs() <= 1e-7 * primal.abs().max(1.0),
        "{} vs {primal}",
        report.schedule.objective_eur
    );
}
