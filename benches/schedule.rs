//! Single sessions from the default checkpoint: the default session (T = 48, ρ = 0.5) by
//! projected Newton (default) and by the FISTA reference path, longer horizons against the
//! cone program, and an 11-point trade-off curve.
//!
//! Needs `checkpoints/picnn` (run `v2g train` first). Also prints the iteration counts and
//! the time split of one solve.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

use v2g::app::schedule::summary;
use v2g::checkpoint::load_model;
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::Session;
use v2g::schedule::tradeoff::tradeoff;
use v2g::schedule::{Algorithm, Scheduler, conic};

const PATH: &str = "configs/session.toml";

fn schedule(c: &mut Criterion) {
    let (model, device) = load_model(Path::new("checkpoints/picnn"))
        .expect("train the default checkpoint first: v2g train");
    let session = Session::load(Path::new(PATH))
        .and_then(|s| Ok(s.with_rho(0.5)?))
        .expect(PATH);
    for algorithm in [Algorithm::Newton, Algorithm::Fista] {
        let scheduler = Scheduler::new(&model, device.clone())
            .expect("weights")
            .with_algorithm(algorithm);
        let once = scheduler.schedule(&session, PATH).expect("schedule");
        println!(
            "T = 48, {algorithm:?}: {}",
            summary(&once).replace('\n', "; ")
        );
        c.bench_function(
            &format!("schedule T=48 {algorithm:?} (prepare + solve)"),
            |b| b.iter(|| scheduler.schedule(&session, PATH).expect("schedule")),
        );
    }

    let scheduler = Scheduler::new(&model, device).expect("weights");
    let mut group = c.benchmark_group("horizons");
    group.sample_size(10);
    group.bench_function("conic T=48", |b| {
        b.iter(|| conic::solve(&model, &session).expect("conic"))
    });
    for horizon_h in [24.0, 168.0] {
        let mut file = session.file.clone();
        file.horizon_h = horizon_h;
        file.dt_h = if horizon_h > 24.0 { 0.25 } else { file.dt_h };
        let long =
            Session::resolve(file, Path::new(PATH), &SeriesCache::default()).expect("session");
        let steps = long.steps;
        let newton = scheduler.schedule(&long, PATH).expect("newton");
        println!(
            "T = {steps}, Newton: {}",
            summary(&newton).replace('\n', "; ")
        );
        group.bench_function(format!("newton T={steps}"), |b| {
            b.iter(|| scheduler.schedule(&long, PATH).expect("newton"))
        });
        if steps <= 96 {
            let exact = conic::solve(&model, &long).expect("conic");
            println!(
                "T = {steps}: conic {} iterations, gap {:.1e}, {} exponential cones; J_newton − J_conic = {:.2e} €",
                exact.iterations,
                exact.gap_rel,
                exact.exponential_cones,
                newton.objective_eur - exact.schedule_objective_eur
            );
            group.bench_function(format!("conic T={steps}"), |b| {
                b.iter(|| conic::solve(&model, &long).expect("conic"))
            });
        }
    }
    group.bench_function("tradeoff 11 points T=48", |b| {
        b.iter(|| tradeoff(&scheduler, &session, PATH, 11, &|_| {}).expect("tradeoff"))
    });
    group.finish();
}

criterion_group!(benches, schedule);
criterion_main!(benches);
