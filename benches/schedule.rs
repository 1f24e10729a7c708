//! One T = 48 schedule of the default session (ρ = 0.5) from the default checkpoint.
//!
//! Needs `checkpoints/picnn` (run `v2g train` first). Also prints the iteration count and
//! the time split of one solve (gradients, values, projections).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

use v2g::app::schedule::{load_model, load_session};
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::Session;
use v2g::schedule::{Scheduler, conic};

fn schedule(c: &mut Criterion) {
    let checkpoint = Path::new("checkpoints/picnn");
    let (model, device) =
        load_model(checkpoint).expect("train the default checkpoint first: v2g train");
    let session =
        load_session(Path::new("configs/session.toml"), Some(0.5)).expect("configs/session.toml");
    let scheduler = Scheduler::new(&model, device);
    let once = scheduler
        .schedule(&session, "configs/session.toml")
        .expect("schedule");
    let t = once.timings;
    println!(
        "T = {}: {} iterations, converged {}, ‖G‖ = {:.2e}; {:.2} ms = gradients {:.2} ms ({}) + values {:.2} ms ({}) + projections {:.2} ms ({})",
        once.power_kw.len(),
        once.iterations,
        once.converged,
        once.grad_map_norm,
        once.solve_ms,
        t.gradient_ms,
        t.gradients,
        t.value_ms,
        t.values,
        t.projection_ms,
        t.projections
    );
    c.bench_function("schedule T=48 (prepare + PGD)", |b| {
        b.iter(|| {
            scheduler
                .schedule(&session, "configs/session.toml")
                .expect("schedule")
        })
    });
    let mut prepared = scheduler
        .prepare(&session, "configs/session.toml")
        .expect("prepare");
    c.bench_function("schedule T=48 (PGD only)", |b| {
        b.iter(|| scheduler.solve(&mut prepared, None).expect("solve"))
    });

    // Conic vs PGD at T = 48 (12 h) and T = 96 (24 h).
    let mut group = c.benchmark_group("conic vs pgd");
    group.sample_size(10);
    for horizon_h in [12.0, 24.0] {
        let mut file = session.file.clone();
        file.horizon_h = horizon_h;
        let long = Session::resolve(
            file,
            Path::new("configs/session.toml"),
            &SeriesCache::default(),
        )
        .expect("session");
        let steps = long.steps;
        let exact = conic::solve(&model, &long).expect("conic");
        let pgd = scheduler
            .schedule(&long, "configs/session.toml")
            .expect("pgd");
        println!(
            "T = {steps}: conic {} iterations, gap {:.1e}, {} exponential cones; PGD {} iterations; J_pgd − J_conic = {:.2e} €",
            exact.iterations,
            exact.gap_rel,
            exact.exponential_cones,
            pgd.iterations,
            pgd.objective_eur - exact.objective_eur
        );
        group.bench_function(format!("pgd T={steps}"), |b| {
            b.iter(|| {
                scheduler
                    .schedule(&long, "configs/session.toml")
                    .expect("pgd")
            })
        });
        group.bench_function(format!("conic T={steps}"), |b| {
            b.iter(|| conic::solve(&model, &long).expect("conic"))
        });
    }
    group.finish();
}

criterion_group!(benches, schedule);
criterion_main!(benches);
