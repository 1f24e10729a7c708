//! Throughput of `fleet`: 1000 default-like sessions scheduled in parallel, and the agreement
//! of the fast path (projected Newton) with the plain path (FISTA) and the cone program.
//!
//! Needs `checkpoints/picnn` (run `v2g train` first).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

use rayon::prelude::*;
use v2g::checkpoint::load_model;
use v2g::config::read_toml;
use v2g::model::{FadeModel, FadeNet};
use v2g::schedule::fleet::{
    FleetResult, FleetRow, FleetStatus, prepare_base, read_rows, schedule_fleet,
};
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::{Session, SessionFile};
use v2g::schedule::{Algorithm, Schedule, conic};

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
    let cache = prepare_base(&base, Path::new("configs/session.toml")).expect("base session");
    let run = |algorithm| schedule_fleet(&model, &device, algorithm, &base, &cache, &rows, &|| {});
    let mut objectives = Vec::new();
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
        objectives.push(results);
    }
    agreement(&model, &base, &cache, &rows, &objectives[0], &objectives[1]);
    let mut group = c.benchmark_group("fleet");
    group.sample_size(10);
    group.bench_function("1000 sessions (Newton)", |b| {
        b.iter(|| run(Algorithm::Newton))
    });
    group.finish();
}

/// (J − J_ref)/scale with scale = max(|J_ref|, ρ·|θ1| + (1 − ρ)·|θ2|), as `--method both`.
fn relative(j: &Schedule, reference: &Schedule) -> f64 {
    let scale = reference.costs().scale(reference.rho);
    (j.objective_eur - reference.objective_eur) / scale.max(1e-12)
}

/// The fast path (Newton on J in f64) against the plain path (FISTA with burn's autodiff) and
/// against the cone program on every session of the fleet.
fn agreement(
    model: &FadeModel<FadeNet>,
    base: &SessionFile,
    cache: &SeriesCache,
    rows: &[FleetRow],
    newton: &[FleetResult],
    fista: &[FleetResult],
) {
    let checks: Vec<(f64, Option<(f64, f64)>)> = rows
        .par_iter()
        .zip(newton.par_iter().zip(fista))
        .map(|(row, (n, f))| {
            let Some(n) = n.schedule.as_ref() else {
                return (f64::NAN, None);
            };
            let vs_plain = f.schedule.as_ref().map_or(f64::NAN, |f| relative(n, f));
            let exact = row
                .session_file(base)
                .ok()
                .and_then(|file| {
                    Session::resolve(file, Path::new("configs/session.toml"), cache).ok()
                })
                .and_then(|session| conic::solve(model, &session).ok())
                .map(|c| {
                    let mut certified = n.clone();
                    certified.objective_eur = c.schedule_objective_eur;
                    (relative(n, &certified), c.gap_rel)
                });
            (vs_plain, exact)
        })
        .collect();
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |m, x| m.max(x.abs()));
    let within = |v: &mut dyn Iterator<Item = f64>| v.filter(|x| x.abs() <= 1e-6).count();
    let plain = || checks.iter().map(|c| c.0).filter(|x| x.is_finite());
    let exact = || checks.iter().filter_map(|c| c.1);
    println!(
        "Newton vs FISTA (burn autodiff), {} sessions: max |ΔJ|/scale {:.2e}, {} within 1e-6",
        plain().count(),
        max(&mut plain()),
        within(&mut plain())
    );
    let worst = largest(
        checks
            .iter()
            .map(|c| c.0)
            .enumerate()
            .filter(|(_, d)| d.is_finite()),
    );
    if let Some((i, difference)) = worst
        && let Some(f) = fista[i].schedule.as_ref()
    {
        println!(
            "  largest difference {difference:.2e} at {}: FISTA {} iterations, converged {}, stopped by {:?}",
            rows[i].id, f.iterations, f.converged, f.stopped_by
        );
    }
    println!(
        "Newton vs cone program, {} sessions: max (J_newton − J_conic)/scale {:.2e}, {} within 1e-6; max gap {:.2e}, {} gaps ≤ 1e-6",
        exact().count(),
        max(&mut exact().map(|e| e.0)),
        within(&mut exact().map(|e| e.0)),
        max(&mut exact().map(|e| e.1)),
        exact().filter(|e| e.1 <= 1e-6).count()
    );
    let worst = largest(
        checks
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.1.map(|e| (i, e.0))),
    );
    if let Some((i, difference)) = worst
        && let Some((_, gap)) = checks[i].1
    {
        println!(
            "  largest difference {difference:.2e} at {}: the cone program's gap there {gap:.2e}",
            rows[i].id
        );
    }
    let widest = largest(
        checks
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.1.map(|e| (i, e.1))),
    );
    if let Some((i, gap)) = widest {
        println!("  largest gap {gap:.2e} at {}", rows[i].id);
    }
}

/// The session (index) with the largest |difference|.
fn largest(differences: impl Iterator<Item = (usize, f64)>) -> Option<(usize, f64)> {
    differences.max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
}

criterion_group!(benches, fleet);
criterion_main!(benches);
