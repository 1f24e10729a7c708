//! `v2g simulate`: the state carried from day to day, orderings that must hold on a fixed
//! week, and the command's outputs and errors.

mod common;

use std::path::Path;

use v2g::checkpoint::load_model;
use v2g::config::read_toml;
use v2g::schedule::Scheduler;
use v2g::schedule::describe;
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::Session;
use v2g::simulate::profile::{CheckedProfile, Profile};
use v2g::simulate::year::{Battery, Day, Policy, Span, YearClimate, day_session, simulate};

fn profile() -> CheckedProfile {
    let path = common::repo().join("configs/commuter.toml");
    let mut profile: Profile = read_toml(&path).unwrap();
    let repo = common::repo();
    profile.tariff.file = profile.tariff.file.map(|f| repo.join(f));
    profile.temperature.file = profile.temperature.file.map(|f| repo.join(f));
    profile.check(&path).unwrap()
}

const POLICIES: [Policy; 4] = [
    Policy::Uncontrolled,
    Policy::Smart,
    Policy::V2g(0.5),
    Policy::PriceOnly,
];

fn week(profile: &CheckedProfile) -> Vec<Vec<Day>> {
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    simulate(
        &model,
        &device,
        profile,
        Path::new("commuter.toml"),
        Span {
            year: 2024,
            days: Some(7),
        },
        &POLICIES,
        &|| {},
    )
    .unwrap()
}

#[test]
fn the_state_carries_over_from_day_to_day() {
    let profile = profile();
    let f = &profile.file;
    for days in week(&profile) {
        assert_eq!(days.len(), 7);
        let climate = YearClimate::load(&profile, &SeriesCache::default()).unwrap();
        assert_eq!(days[0].before, Battery::at_start(&profile, &climate));
        for pair in days.windows(2) {
            let (d, next) = (&pair[0], &pair[1]);
            let start_capacity = d.before.state_of_health * f.capacity_kwh;
            // Age by one day, efc up by at least the driving, health down by the day's fade:
            // the session's and the unplugged hours' wear are γ × the capacity when new ×
            // fade (a fraction of it).
            assert_eq!(next.before.age_days, d.before.age_days + 1.0);
            // The history temperature is a running mean over the age: the day added one
            // day at a temperature of the year's climate.
            let day_c = next.before.history_temperature_c * next.before.age_days
                - d.before.history_temperature_c * d.before.age_days;
            assert!((-30.0..45.0).contains(&day_c), "{day_c}");
            assert!(
                next.before.efc
                    >= d.before.efc + profile.driven_kwh(d.date) / (2.0 * f.capacity_kwh) - 1e-12
            );
            let fade = (d.wear_eur + d.unplugged_wear_eur) / (f.gamma_eur_per_kwh * f.capacity_kwh);
            // The cycling part (session and driving) is positive on a day that drives and
            // less than all the day's wear, whose rest is calendar ageing.
            assert!(profile.driven_kwh(d.date) > 0.0);
            assert!(
                d.cycling_wear_eur > 0.0 && d.cycling_wear_eur < d.wear_eur + d.unplugged_wear_eur,
                "{d:?}"
            );
            assert!((d.before.state_of_health - next.before.state_of_health - fade).abs() < 1e-12);
            assert!((d.capacity_kwh - next.before.state_of_health * f.capacity_kwh).abs() < 1e-9);
            // The energy left at departure, in kWh, is what the next day starts from; the
            // next arrival is that minus the driving, in pu of the next day's capacity.
            let left = (d.e_final * start_capacity).min(d.capacity_kwh);
            assert!((next.before.energy_kwh - left).abs() < 1e-9);
            let e0 = (left - profile.driven_kwh(next.date)) / d.capacity_kwh;
            assert!(
                (next.e0 - e0).abs() < 1e-9,
                "{}: e0 {} vs {e0}",
                next.date,
                next.e0
            );
            // Every day reaches the target window (or its flagged substitute).
            assert!((d.e_final - d.target).abs() <= f.target.eps + 1e-7, "{d:?}");
        }
    }
}

#[test]
fn the_year_starts_from_the_profiles_history_or_its_climates_mean() {
    let mut profile = profile();
    let climate = YearClimate::load(&profile, &SeriesCache::default()).unwrap();
    assert_eq!(profile.file.history_temperature_c, None);
    let mean = climate.mean();
    assert!((0.0..20.0).contains(&mean), "{mean}");
    assert_eq!(
        Battery::at_start(&profile, &climate).history_temperature_c,
        mean
    );
    profile.file.history_temperature_c = Some(9.5);
    assert_eq!(
        Battery::at_start(&profile, &climate).history_temperature_c,
        9.5
    );
}

#[test]
fn orderings_hold_on_a_fixed_week() {
    let profile = profile();
    let results = week(&profile);
    let net = |i: usize| results[i].iter().map(|d| d.net_cost_eur).sum::<f64>();
    let (uncontrolled, smart, price_only) = (net(0), net(1), net(3));
    // Smart and price-only are ρ = 1 optima (J = θ1, the net cost), each day's within 1e-6
    // of its scale |θ1| of the optimum (Newton's agreement with the cone program on the
    // fleet bench), so their weeks may differ by that much either way: where V2G does not
    // pay, the two schedules coincide and only that noise is left (about 2e-6 € here).
    let tolerance = 1e-6
        * results[1]
            .iter()
            .map(|d| d.net_cost_eur.abs().max(1e-3))
            .sum::<f64>();
    assert!(
        price_only <= smart + tolerance,
        "{price_only} > {smart} + {tolerance}"
    );
    assert!(
        smart <= uncontrolled + tolerance,
        "{smart} > {uncontrolled} + {tolerance}"
    );

    // Each v2g:0.5 day's own J is at most that of the smart and the uncontrolled schedule of
    // the same day (same battery, same arrival).
    let (model, device) = load_model(common::shared_checkpoint()).unwrap();
    let scheduler = Scheduler::new(&model, device).unwrap();
    let cache = SeriesCache::default();
    let climate = YearClimate::load(&profile, &cache).unwrap();
    for d in &results[2] {
        let session = |policy| {
            let file = day_session(&profile, &climate, policy, d.date, &d.before).unwrap();
            Session::resolve(file, Path::new("day"), &cache).unwrap()
        };
        let mut v2g = scheduler
            .prepare(&session(Policy::V2g(0.5)), "day")
            .unwrap();
        let best = scheduler.solve(&mut v2g, None).unwrap();
        let mut smart = scheduler.prepare(&session(Policy::Smart), "day").unwrap();
        let charge_only = scheduler.solve(&mut smart, None).unwrap().point();
        let uncontrolled = smart.bounds.uncontrolled(smart.session.file.e_des);
        for (name, other) in [("smart", charge_only), ("uncontrolled", uncontrolled)] {
            let j = describe(&v2g, other).objective_eur;
            assert!(
                best.objective_eur <= j + 1e-6 * j.abs().max(1.0),
                "{}: v2g J {} > {name} J {j}",
                d.date,
                best.objective_eur
            );
        }
        assert!((best.objective_eur - (0.5 * d.net_cost_eur + 0.5 * d.wear_eur)).abs() < 1e-9);
    }
}

fn run(dir: &Path, profile: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "simulate",
        "--checkpoint",
        common::shared_checkpoint().to_str().unwrap(),
        "--profile",
        profile.to_str().unwrap(),
        "--out",
        "year",
    ];
    args.extend(extra);
    common::v2g(dir, &args)
}

/// configs/commuter.toml with `from` replaced by `to` and absolute data paths.
fn profile_with(dir: &Path, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::repo().join("configs/commuter.toml")).unwrap();
    assert!(text.contains(from), "`{from}` not in the profile");
    let text = text
        .replace(from, to)
        .replace("\"data/", &format!("\"{}/data/", common::repo().display()));
    let path = dir.join("profile.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_week_writes_days_months_plots_and_one_json_object() {
    let dir = tempfile::tempdir().unwrap();
    let profile = profile_with(dir.path(), "", "");
    let out = run(dir.path(), &profile, &["--days", "7", "--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let report: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    assert_eq!(report["year"], 2024);
    assert_eq!(report["days"], 7);
    let names: Vec<&str> = report["policies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["uncontrolled", "smart", "v2g:0.5", "price-only"]);
    for p in report["policies"].as_array().unwrap() {
        for key in [
            "net_cost_eur",
            "v2g_revenue_eur",
            "wear_eur",
            "idle_degradation_eur",
            "schedule_wear_eur",
            "cycling_wear_eur",
            "capacity_lost_pct",
            "throughput_kwh",
            "infeasible_days",
        ] {
            assert!(p[key].is_number(), "{key}");
        }
        let parts =
            p["idle_degradation_eur"].as_f64().unwrap() + p["schedule_wear_eur"].as_f64().unwrap();
        assert!((parts - p["wear_eur"].as_f64().unwrap()).abs() < 1e-9);
    }
    let days = std::fs::read_to_string(dir.path().join("year/days.csv")).unwrap();
    assert_eq!(days.lines().count(), 1 + 4 * 7);
    let months = std::fs::read_to_string(dir.path().join("year/months.csv")).unwrap();
    assert_eq!(months.lines().count(), 1 + 4, "{months}");
    for png in ["year-cost.png", "year-health.png"] {
        assert!(dir.path().join("year").join(png).metadata().unwrap().len() > 1000);
    }
}

#[test]
fn too_little_plug_in_time_is_flagged_not_fatal() {
    // Plugged in 15 min at 11 kW: +0.045 pu, far short of the 0.8 target after the driving.
    let dir = tempfile::tempdir().unwrap();
    let profile = profile_with(dir.path(), "depart = \"07:30\"", "depart = \"18:15\"");
    let out = run(
        dir.path(),
        &profile,
        &["--days", "3", "--json", "--policies", "v2g:0.5"],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let report: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    assert_eq!(report["policies"][0]["infeasible_days"], 3);
}

#[test]
fn a_profile_that_never_plugs_in_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let profile = profile_with(dir.path(), "days = \"every-day\"", "days = \"never\"");
    common::assert_input_error(
        &run(dir.path(), &profile, &[]),
        &["plug.days", "never plugs in"],
    );
    assert!(!dir.path().join("year").exists(), "nothing written");
}

#[test]
fn bad_policies_and_years_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let profile = profile_with(dir.path(), "", "");
    common::assert_input_error(
        &run(dir.path(), &profile, &["--policies", "v2g:1.5"]),
        &["--policies", "v2g:1.5", "[0, 1]"],
    );
    // The shipped prices end on 2025-01-07: 2026 lies outside the file.
    common::assert_input_error(
        &run(dir.path(), &profile, &["--year", "2026", "--days", "1"]),
        &["nl_day_ahead_hourly_utc.csv", "2026-01-01"],
    );
}
