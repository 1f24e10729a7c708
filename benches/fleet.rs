//! Throughput of `fleet`: 1000 default-like sessions scheduled in parallel.
//!
//! Needs `checkpoints/picnn` (run `v2g train` first).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

use v2g::checkpoint::load_model;
use v2g::config::read_toml;
use v2g::schedule::Algorithm;
use v2g::schedule::fleet::{FleetStatus, read_rows, schedule_fleet};
use v2g::schedule::session::SessionFile;

/// 1000 sessions: the default one with e0, e_des, ρ and the arrival hour varied.
fn sessions_csv(path: &Path) {
    let mut csv = String::from("id,start,e0,e_des,rho\n");
    for i in 0..1000 {
        let e0 = 0.3 + 0.3 * ((i * 37) % 100) as f64 / 100.0;
        let e_des = 0.6 + 0.2 * ((i * 53) % 100) as f64 / 100.0;
        let rho = ((i * 71) % 101) as f64 / 100.0;
        let day = 1 + i % 28;
        let hour = 6 + i % 6;
        csv.push_str(&format!(
            "ev-{i},2024-05-{day:02}T{hour:02}:00:00Z,{e0:.3},{e_des:.3},{rho:.2}\n"
        ));
    }
    std::fs::write(path, csv).expect("write sessions");
}

fn fleet(c: &mut Criterion) {
    let (model, device) =
        load_model(Path::new("checkpoints/picnn")).expect("train the default checkpoint first");
    let base: SessionFile =
        read_toml(Path::new("configs/session.toml")).expect("configs/session.toml");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sessions.csv");
    sessions_csv(&path);
    let rows = read_rows(&path).expect("rows");
    let run = |algorithm| {
        schedule_fleet(
            &model,
            &device,
            algorithm,
            &base,
            Path::new("configs/session.toml"),
            &rows,
            &|| {},
        )
    };
    for algorithm in [Algorithm::Newton, Algorithm::Fista] {
        let start = std::time::Instant::now();
        let results = run(algorithm);
        let seconds = start.elapsed().as_secs_f64();
        let ok = results
            .iter()
            .filter(|r| r.status == FleetStatus::Ok)
            .count();
        println!(
            "1000 sessions, {algorithm:?}: {ok} ok in {seconds:.2} s = {:.0} sessions/s on {} threads",
            1000.0 / seconds,
            rayon::current_num_threads()
        );
    }
    let mut group = c.benchmark_group("fleet");
    group.sample_size(10);
    group.bench_function("1000 sessions (Newton)", |b| {
        b.iter(|| run(Algorithm::Newton))
    });
    group.finish();
}

criterion_group!(benches, fleet);
criterion_main!(benches);
