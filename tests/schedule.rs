//! The scheduler: projection properties, known optima, global optimality against random
//! feasible points, and the monotone trade-off.

mod common;

use std::path::Path;

use proptest::prelude::*;

use v2g::app::schedule::load_model;
use v2g::app::tradeoff::tradeoff;
use v2g::schedule::feasible::Bounds;
use v2g::schedule::problem::Project;
use v2g::schedule::projection::Projector;
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::{Session, SessionFile, TariffSource, TemperatureSource};
use v2g::schedule::{Algorithm, Scheduler, describe};

fn session(edit: impl FnOnce(&mut SessionFile)) -> Session {
    let mut file = SessionFile {
        tariff: TariffSource {
            file: Some(common::repo().join("data/prices/nl_day_ahead_hourly_utc.csv")),
            start: Some("2024-06-14T08:00:00Z".into()),
            ..TariffSource::default()
        },
        temperature: TemperatureSource {
            celsius: Some(25.0),
            ..TemperatureSource::default()
        },
        age_days: 365.0,
        efc: Some(250.0),
        ..SessionFile::default()
    };
    edit(&mut file);
    Session::resolve(file, Path::new("test-session"), &SeriesCache::default()).unwrap()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Π_Ω(v) ∈ Ω (to 1e-7), Π_Ω(Π_Ω(v)) = Π_Ω(v) and ‖Π_Ω(a) − Π_Ω(b)‖ ≤ ‖a − b‖ (both to
    /// the interior-point solver's accuracy, 1e-4 kW).
    #[test]
    fn projection_is_feasible_idempotent_and_nonexpansive(
        a in prop::collection::vec(-60.0f64..60.0, 48),
        b in prop::collection::vec(-60.0f64..60.0, 48),
        e0 in 0.25f64..0.85,
    ) {
        let s = session(|f| f.e0 = e0);
        let bounds = Bounds::of(&s);
        let mut projector = Projector::new(&bounds).unwrap();
        let pa = projector.project(&a).unwrap().point;
        let pb = projector.project(&b).unwrap().point;
        prop_assert!(bounds.violation(&pa) <= 1e-7, "violation {}", bounds.violation(&pa));
        let paa = projector.project(&pa).unwrap().point;
        prop_assert!(dist(&paa, &pa) <= 1e-4, "not idempotent: {}", dist(&paa, &pa));
        prop_assert!(dist(&pa, &pb) <= dist(&a, &b) + 1e-4);
    }
}

#[test]
fn linear_prices_rho_one_gives_the_known_optimum() {
    // Rising prices: charge as early and discharge as late as the bounds allow.
    // k = 0.9·0.25/50 = 0.0045 pu/kW, one full interval = 0.099 pu. From 0.5: four full
    // charges reach 0.896, 0.004/k = 0.8889 kW tops up to e_max = 0.9; the last two full
    // discharges bring 0.9 − 0.198 = 0.702, so interval 6 discharges 0.002/k = 0.4444 kW.
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let s = session(|f| {
        f.horizon_h = 2.0;
        f.eps = 0.0;
        f.rho = 1.0;
        f.tariff = TariffSource {
            values_eur_per_kwh: Some((0..8).map(|t| 0.1 + 0.01 * t as f64).collect()),
            ..TariffSource::default()
        };
    });
    let scheduler = Scheduler::new(&model, device).unwrap();
    let schedule = scheduler.schedule(&s, "test-session").unwrap();
    let k = 0.0045;
    let expected = [22.0, 22.0, 22.0, 22.0, 0.004 / k, -0.002 / k, -22.0, -22.0];
    assert!(schedule.converged);
    for (t, (p, e)) in schedule.power_kw.iter().zip(expected).enumerate() {
        assert!(
            (p - e).abs() < 1e-3,
            "interval {t}: {p} kW, expected {e} kW ({:?})",
            schedule.power_kw
        );
    }
}

#[test]
fn constant_price_rho_one_buys_the_least_energy() {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let s = session(|f| {
        f.rho = 1.0;
        f.tariff = TariffSource {
            values_eur_per_kwh: Some(vec![0.2; 48]),
            ..TariffSource::default()
        };
    });
    let scheduler = Scheduler::new(&model, device).unwrap();
    let schedule = scheduler.schedule(&s, "test-session").unwrap();
    // J* = α·(e_des − ε − e0)·capacity/η = 0.2 · 0.18 · 50 / 0.9 = 2.0 €.
    assert!(
        (schedule.objective_eur - 2.0).abs() < 1e-4,
        "J = {}",
        schedule.objective_eur
    );
    assert!((schedule.energy_pu.last().unwrap() - 0.68).abs() < 1e-6);
}

#[test]
fn both_algorithms_beat_every_random_feasible_point() {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    for algorithm in [Algorithm::Newton, Algorithm::Fista] {
        beats_random_points(
            Scheduler::new(&model, device.clone())
                .unwrap()
                .with_algorithm(algorithm),
        );
    }
}

fn beats_random_points(scheduler: Scheduler) {
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for rho in [0.0, 0.3, 0.7, 1.0] {
        let s = session(|f| f.rho = rho);
        let mut prepared = scheduler.prepare(&s, "test-session").unwrap();
        let best = scheduler.solve(&mut prepared, None).unwrap();
        assert!(best.converged, "ρ = {rho}: {:?}", best.stopped_by);
        assert!(best.violation <= 1e-7);
        let mut projector = Projector::new(&prepared.bounds).unwrap();
        for _ in 0..40 {
            let v: Vec<f64> = (0..48).map(|_| 44.0 * uniform() - 22.0).collect();
            let point = projector.project(&v).unwrap().point;
            let other = describe(&prepared, point);
            assert!(
                best.objective_eur
                    <= other.objective_eur + 1e-6 * other.objective_eur.abs().max(1.0),
                "ρ = {rho}, {:?}: {} > random feasible {}",
                scheduler.algorithm,
                best.objective_eur,
                other.objective_eur
            );
        }
    }
}

#[test]
fn tradeoff_is_monotone_in_rho() {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let scheduler = Scheduler::new(&model, device).unwrap();
    let result = tradeoff(&scheduler, &session(|_| {}), "test-session", 11, false).unwrap();
    assert_eq!(result.curve.len(), 11);
    for w in result.curve.windows(2) {
        let tol = 1e-4;
        assert!(
            w[1].v2g_cost_eur <= w[0].v2g_cost_eur + tol,
            "θ1 rose from ρ={} to ρ={}",
            w[0].rho,
            w[1].rho
        );
        assert!(
            w[1].degradation_cost_eur >= w[0].degradation_cost_eur - tol,
            "θ2 fell from ρ={} to ρ={}",
            w[0].rho,
            w[1].rho
        );
    }
    assert!(result.curve.iter().all(|r| r.converged));
    let labels: Vec<&str> = result.references.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["uncontrolled", "price-only"]);
    // The price-only optimum is never costlier than uncontrolled charging.
    assert!(result.references[1].v2g_cost_eur <= result.references[0].v2g_cost_eur);
}
