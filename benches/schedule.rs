//! One T = 48 schedule of the default session (ρ = 0.5) from the default checkpoint.
//!
//! Needs `checkpoints/picnn` (run `v2g train` first). Also prints the iteration count and
//! the time split of one solve (gradients, values, projections).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

use v2g::app::schedule::{load_model, load_session};
use v2g::schedule::pgd::PgdSettings;
use v2g::schedule::{Scheduler, conic};

fn schedule(c: &mut Criterion) {
    let checkpoint = Path::new("checkpoints/picnn");
    let (model, device) =
        load_model(checkpoint).expect("train the default checkpoint first: v2g train");
    let session =
        load_session(Path::new("configs/session.toml"), Some(0.5)).expect("configs/session.toml");
    let scheduler = Scheduler {
        model: &model,
        device,
        settings: PgdSettings::default(),
    };
    let once = scheduler.schedule(&session).expect("schedule");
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
        b.iter(|| scheduler.schedule(&session).expect("schedule"))
    });
    let mut prepared = scheduler.prepare(&session).expect("prepare");
    c.bench_function("schedule T=48 (PGD only)", |b| {
        b.iter(|| scheduler.solve(&mut prepared, None).expect("solve"))
    });
}

criterion_group!(benches, schedule);
criterion_main!(benches);
