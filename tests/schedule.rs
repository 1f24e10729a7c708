//! The scheduler: projection properties, known optima, global optimality against random
//! feasible points, and the monotone trade-off.

mod common;

use std::path::Path;

use proptest::prelude::*;

use v2g::checkpoint::load_model;
use v2g::schedule::feasible::Bounds;
use v2g::schedule::health::HealthSource;
use v2g::schedule::problem::Project;
use v2g::schedule::projection::Projector;
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::{Efficiency, Session, SessionFile, TariffSource, TemperatureSource};
use v2g::schedule::tradeoff::tradeoff;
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
    // The paper's average efficiency, η = 0.9 both ways. Rising prices: charge as early and discharge as late as the bounds allow.
    // k = 0.9·0.25/50 = 0.0045 pu/kW, one full interval = 0.099 pu. From 0.5: four full
    // charges reach 0.896, 0.004/k = 0.8889 kW tops up to e_max = 0.9; the last two full
    // discharges bring 0.9 − 0.198 = 0.702, so interval 6 discharges 0.002/k = 0.4444 kW.
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let s = session(|f| {
        f.efficiency = Efficiency::Average;
        f.eta = Some(0.9);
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
    let result = tradeoff(&scheduler, &session(|_| {}), "test-session", 11, &|_| {}).unwrap();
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

/// A two-interval session at ρ = 1 (price only) from e₀ = e_des = 0.5 with `prices`.
fn round_trip(prices: [f64; 2], edit: impl FnOnce(&mut SessionFile)) -> v2g::schedule::Schedule {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let s = session(|f| {
        f.horizon_h = 0.5;
        f.e_des = 0.5;
        f.eps = 0.0;
        f.rho = 1.0;
        f.tariff = TariffSource {
            values_eur_per_kwh: Some(prices.to_vec()),
            ..TariffSource::default()
        };
        edit(f);
    });
    let scheduler = Scheduler::new(&model, device).unwrap();
    let schedule = scheduler.schedule(&s, "test-session").unwrap();
    assert!(schedule.converged, "{:?}", schedule.stopped_by);
    schedule
}

/// maxₜ min(P⁺ₜ, P⁻ₜ): power bought and sold in the same interval, kW.
fn bought_and_sold_at_once(schedule: &v2g::schedule::Schedule) -> f64 {
    schedule
        .charge_kw
        .iter()
        .zip(&schedule.discharge_kw)
        .map(|(p, m)| p.min(*m))
        .fold(0.0, f64::max)
}

fn assert_close(actual: &[f64], expected: &[f64], what: &str) {
    for (t, (a, e)) in actual.iter().zip(expected).enumerate() {
        assert!((a - e).abs() < 1e-4, "{what} {t}: {a} vs {e} ({actual:?})");
    }
}

#[test]
fn at_rho_zero_the_schedule_buys_and_sells_in_no_interval_at_once() {
    // With money weighted 0, buying and selling at once costs nothing in J, so the solvers
    // may end anywhere on that face of optima; the reported schedule is the one without
    // such round trips, at the same J.
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let s = session(|f| f.rho = 0.0);
    for algorithm in [Algorithm::Newton, Algorithm::Fista] {
        let scheduler = Scheduler::new(&model, device.clone())
            .unwrap()
            .with_algorithm(algorithm);
        let schedule = scheduler.schedule(&s, "test-session").unwrap();
        assert_eq!(bought_and_sold_at_once(&schedule), 0.0, "{algorithm:?}");
        let moved: f64 = schedule
            .energy_pu
            .windows(2)
            .map(|e| (e[1] - e[0]).abs())
            .sum();
        assert!(
            moved > 0.1,
            "{algorithm:?} hardly moves energy ({moved} pu): a vacuous check"
        );
    }
}

#[test]
fn split_losses_make_a_round_trip_return_less_than_it_bought() {
    // Buy at 0.10 €/kWh, sell at 0.15 €/kWh, back to e₀. Split losses (0.9 each way): a kWh
    // bought stores 0.9, which delivers 0.81 to the grid, so P⁻ = 0.81·P⁺ and one unit of P⁺
    // nets 0.10 − 0.81·0.15 = −0.0215 €/kWh: full power, P⁺ = 22, P⁻ = 17.82 kW,
    // J = 0.25·22·(−0.0215) = −0.11825 €.
    let split = round_trip([0.10, 0.15], |_| {});
    assert_close(&split.charge_kw, &[22.0, 0.0], "charge");
    assert_close(&split.discharge_kw, &[0.0, 17.82], "discharge");
    assert!(
        (split.objective_eur + 0.11825).abs() < 1e-6,
        "J = {}",
        split.objective_eur
    );
    assert!((split.energy_pu[2] - 0.5).abs() < 1e-7);
    assert_eq!(bought_and_sold_at_once(&split), 0.0);
    // The paper's average η moves η·P both ways, so the same trip returns everything:
    // P⁻ = P⁺ = 22 kW, J = 0.25·22·(0.10 − 0.15) = −0.275 €.
    let average = round_trip([0.10, 0.15], |f| {
        f.efficiency = Efficiency::Average;
        f.eta = Some(0.9);
    });
    assert_close(&average.power_kw, &[22.0, -22.0], "power");
    assert!((average.objective_eur + 0.275).abs() < 1e-6);
    // Selling at 0.12: 0.81·0.12 = 0.0972 < 0.10, the round trip loses money: stay idle.
    let idle = round_trip([0.10, 0.12], |_| {});
    assert_close(&idle.power_kw, &[0.0, 0.0], "power");
    assert!(idle.objective_eur.abs() < 1e-6);
}

#[test]
fn no_interval_buys_and_sells_at_once_even_where_that_would_pay() {
    // Paid 0.10 €/kWh to consume and 0.10 €/kWh to export: buying P⁺ and selling the 0.81·P⁺
    // that leaves the energy unchanged would earn 0.019 €/kWh bought, a charger with one set
    // point cannot do it, and the cell would cycle unseen by the energy path. From e₀ = e_des
    // with eps = 0 the only schedule left is idle.
    let paid = round_trip([-0.10, -0.10], |_| {});
    assert_close(&paid.charge_kw, &[0.0, 0.0], "charge");
    assert_close(&paid.discharge_kw, &[0.0, 0.0], "discharge");
    assert!(
        paid.objective_eur.abs() < 1e-6,
        "J = {}",
        paid.objective_eur
    );
    // Across intervals a round trip stays: buy while paid to, sell at 0.30 €/kWh.
    // J = 0.25·(22·(−0.10) − 17.82·0.30) = −1.8865 €.
    let across = round_trip([-0.10, 0.30], |_| {});
    assert_close(&across.charge_kw, &[22.0, 0.0], "charge");
    assert_close(&across.discharge_kw, &[0.0, 17.82], "discharge");
    assert!(
        (across.objective_eur + 1.8865).abs() < 1e-6,
        "J = {}",
        across.objective_eur
    );
    // A car above its target must sell where a round trip pays: from 0.7 to 0.5 pu both
    // intervals sell (at most 0.122 pu each), 0.2 pu = 36 kW·intervals at 0.10 €/kWh of
    // export cost, J = 0.25·36·0.10 = 0.9 €, and still no interval buys as well.
    let must_sell = round_trip([-0.10, -0.10], |f| f.e0 = 0.7);
    assert_close(&must_sell.charge_kw, &[0.0, 0.0], "charge");
    assert!((must_sell.energy_pu[2] - 0.5).abs() < 1e-7);
    assert!(
        (must_sell.objective_eur - 0.9).abs() < 1e-6,
        "J = {}",
        must_sell.objective_eur
    );
    // With the paper's average losses the trip returns what it bought, so it never pays
    // within an interval and Ω keeps selling: at 0.10 €/kWh paid both ways J is 0.
    let average = round_trip([-0.10, -0.10], |f| {
        f.efficiency = Efficiency::Average;
        f.eta = Some(0.9);
    });
    assert_eq!(bought_and_sold_at_once(&average), 0.0);
    assert!(
        average.objective_eur.abs() < 1e-6,
        "J = {}",
        average.objective_eur
    );
}

#[test]
fn an_export_markup_above_the_spread_stops_discharging() {
    // Average losses, buy at 0.10 and sell at 0.15 − 0.06 = 0.09 €/kWh: every round trip
    // loses 0.01 €/kWh, so the optimum is not to trade (J = 0), where without the markup it
    // earned 0.275 € (test above).
    let schedule = round_trip([0.10, 0.15], |f| {
        f.efficiency = Efficiency::Average;
        f.eta = Some(0.9);
        f.tariff.export_markup_eur_per_kwh = 0.06;
    });
    assert_close(&schedule.discharge_kw, &[0.0, 0.0], "discharge");
    assert_close(&schedule.charge_kw, &[0.0, 0.0], "charge");
    assert!(schedule.objective_eur.abs() < 1e-6);
    // An import markup with VAT prices what is bought: charging 1 kW for one interval at
    // 0.10 €/kWh costs (0.10 + 0.12)·1.21·0.25.
    let s = session(|f| {
        f.horizon_h = 0.25;
        f.tariff = TariffSource {
            values_eur_per_kwh: Some(vec![0.10]),
            import_markup_eur_per_kwh: 0.12,
            import_vat_factor: 1.21,
            ..TariffSource::default()
        };
    });
    assert!((s.import_eur_per_kwh[0] - 0.22 * 1.21).abs() < 1e-12);
    assert!((s.export_eur_per_kwh[0] - 0.10).abs() < 1e-12);
}

#[test]
fn intervals_take_the_duration_weighted_mean_of_the_hours_they_span() {
    use v2g::schedule::series::{hours_needed, per_interval};
    let hourly = [10.0, 20.0, 30.0, 40.0];
    // dt = 0.4 h: [0.8, 1.2) is 0.2 h of hour 0 and 0.2 h of hour 1.
    let short = per_interval(&hourly, 0.4, 5);
    for (got, want) in short.iter().zip([10.0, 10.0, 15.0, 20.0, 20.0]) {
        assert!((got - want).abs() < 1e-12, "{short:?}");
    }
    // dt = 1.5 h: [0, 1.5) = (10 + 0.5·20)/1.5, [1.5, 3) = (0.5·20 + 30)/1.5.
    let long = per_interval(&hourly, 1.5, 2);
    assert!((long[0] - 20.0 / 1.5).abs() < 1e-12 && (long[1] - 40.0 / 1.5).abs() < 1e-12);
    // An hour's own value when dt divides it.
    assert_eq!(
        per_interval(&hourly, 0.25, 8),
        [10.0, 10.0, 10.0, 10.0, 20.0, 20.0, 20.0, 20.0]
    );
    assert_eq!(
        (
            hours_needed(1.5, 2),
            hours_needed(0.4, 5),
            hours_needed(0.25, 48)
        ),
        (3, 2, 12)
    );
}

#[test]
fn the_feasibility_check_and_the_projector_agree_at_the_boundary() {
    // From 0.5 the final window starts at 0.68: 0.18 pu in 48 intervals of
    // k⁺ = 0.9·0.25/50 pu/kW needs exactly 0.18/(48·0.0045) = 0.8333 kW.
    let needed = 0.18 / (48.0 * 0.0045);
    let just = session(|f| f.p_max_kw = needed * (1.0 + 1e-6));
    let bounds = Bounds::of(&just);
    assert!(bounds.check().is_ok());
    let point = Projector::new(&bounds)
        .unwrap()
        .project(&vec![0.0; 96])
        .unwrap()
        .point;
    assert!(
        bounds.violation(&point) <= 1e-7,
        "violation {}",
        bounds.violation(&point)
    );
    let short = session(|f| f.p_max_kw = needed * (1.0 - 1e-3));
    let err = Bounds::of(&short).check().unwrap_err();
    assert!(err.reason.contains("reachable range"), "{}", err.reason);
    let (_, hi) = err.reachable.unwrap();
    assert!((hi - (0.5 + 0.18 * (1.0 - 1e-3))).abs() < 1e-9, "{hi}");
}

#[test]
fn a_scheduler_that_solved_another_session_gives_a_fresh_schedulers_answer() {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let first = session(|f| f.e0 = 0.3);
    let second = session(|f| {
        f.e0 = 0.6;
        f.tariff.start = Some("2024-03-02T17:00:00Z".into());
    });
    let used = Scheduler::new(&model, device.clone()).unwrap();
    assert!(used.steps.is_empty());
    used.schedule(&first, "first").unwrap();
    // The first session's Newton step waits in the pool and the second takes it over.
    assert_eq!(used.steps.len(), 1);
    let reused = used.schedule(&second, "second").unwrap();
    assert_eq!(used.steps.len(), 1);
    let fresh = Scheduler::new(&model, device)
        .unwrap()
        .schedule(&second, "second")
        .unwrap();
    assert!(reused.converged && fresh.converged);
    assert_eq!(reused.power_kw, fresh.power_kw);
    assert_eq!(reused.objective_eur, fresh.objective_eur);
}

/// Energies are per unit of today's capacity, the model's charge per unit of the capacity
/// when new: a battery at a state of health of 0.8 with 40 kWh moving P kW has the rate
/// terms' cycling of a new 50-kWh battery moving the same P (both at C-rates η·P/50), and
/// θ2 prices its fade at γ × 50 kWh.
#[test]
fn the_state_of_health_counts_charge_in_units_of_the_capacity_when_new() {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let scheduler = Scheduler::new(&model, device).unwrap();
    let new = session(|f| f.soh = Some(1.0));
    let aged = session(|f| {
        f.soh = Some(0.8);
        f.capacity_kwh = 40.0;
    });
    // 4 kW for the first 4 h, within [e_min, e_max] for both batteries.
    let x: Vec<f64> = (0..96).map(|t| if t < 16 { 4.0 } else { 0.0 }).collect();
    let a = describe(&scheduler.prepare(&new, "new").unwrap(), x.clone());
    let b = describe(&scheduler.prepare(&aged, "aged").unwrap(), x);
    let cycling = |s: &v2g::schedule::Schedule| -> Vec<f64> {
        s.fade
            .iter()
            .zip(&s.calendar_fade)
            .map(|(f, c)| f - c)
            .collect()
    };
    let (ca, cb) = (cycling(&a), cycling(&b));
    assert!(ca[0] > 0.0);
    for (t, (p, q)) in ca.iter().zip(&cb).enumerate() {
        assert!(
            (p - q).abs() <= 1e-12 * p.abs().max(1e-12),
            "interval {t}: {p} vs {q}"
        );
    }
    // The aged battery's energy climbs faster (per unit of 40 kWh), so its calendar part differs.
    assert!(b.energy_pu[16] > a.energy_pu[16]);
    let fade: f64 = b.fade.iter().sum::<f64>() + b.depth_fade.iter().sum::<f64>();
    let theta2 = b.degradation_cost_eur;
    assert!(
        (theta2 - 585.0 * 50.0 * fade).abs() <= 1e-12 * theta2,
        "{theta2} vs {}",
        585.0 * 50.0 * fade
    );
    assert_eq!(b.state_of_health, 0.8);
    assert_eq!(b.state_of_health_source, HealthSource::Given);
}

/// Without `soh` the model estimates it: below 1 for a battery of a year and 250 cycles,
/// exactly 1 for a new one, and the session priced with the estimate given as `soh` is the
/// same schedule.
#[test]
fn a_missing_state_of_health_is_the_models_estimate() {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let scheduler = Scheduler::new(&model, device).unwrap();
    let estimated = scheduler.schedule(&session(|_| {}), "estimated").unwrap();
    assert_eq!(estimated.state_of_health_source, HealthSource::Estimated);
    let h = estimated.state_of_health;
    assert!((0.5..1.0).contains(&h), "estimate {h}");
    let given = scheduler
        .schedule(&session(|f| f.soh = Some(h)), "given")
        .unwrap();
    assert_eq!(given.power_kw, estimated.power_kw);
    assert_eq!(given.objective_eur, estimated.objective_eur);
    let fresh = scheduler
        .schedule(
            &session(|f| {
                f.age_days = 0.0;
                f.efc = Some(0.0);
            }),
            "fresh",
        )
        .unwrap();
    assert_eq!(fresh.state_of_health, 1.0);
}
