//! `v2g schedule` and `v2g tradeoff` through the real binary, and every bad session input.

mod common;

use std::path::Path;

use common::{assert_input_error, session_with, shared_checkpoint, v2g};

fn schedule(dir: &Path, session: &Path, extra: &[&str]) -> std::process::Output {
    let ckpt = shared_checkpoint().to_str().unwrap().to_string();
    let out = dir.join("out").to_str().unwrap().to_string();
    let mut args = vec![
        "schedule",
        "--checkpoint",
        &ckpt,
        "--session",
        session.to_str().unwrap(),
        "--out",
        &out,
    ];
    args.extend_from_slice(extra);
    v2g(dir, &args)
}

/// With e_min = e₀ a schedule never drops below its start and ends 0.2 above it, so its
/// calendar part exceeds the idle session's (calendar ageing grows with the state of charge,
/// an input of the test model), and the schedule wear is that excess plus the cycling part.
#[test]
fn calendar_part_follows_the_state_of_charge() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), "e_min = 0.2", "e_min = 0.5");
    let out = schedule(dir.path(), &session, &["--json", "--rho", "1"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let s: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    let f = |k: &str| s[k].as_f64().unwrap();
    let lowest = s["energy_pu"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(lowest >= 0.5 - 1e-9, "lowest energy {lowest}");
    let added = f("calendar_degradation_eur") - f("idle_degradation_eur");
    assert!(added > 0.0, "calendar part minus idle: {added} €");
    assert!((added + f("cycling_degradation_eur") - f("schedule_wear_eur")).abs() < 1e-9);
    assert!(f("cycling_degradation_eur") > 0.0);
    let text = schedule(dir.path(), &session, &["--rho", "1"]);
    assert!(
        common::stdout(&text).contains(&format!(
            "calendar ageing of its states of charge {added:+.4} € + cycling {:.4} €",
            f("cycling_degradation_eur")
        )),
        "{}",
        common::stdout(&text)
    );
}

#[test]
fn schedule_json_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), "", "");
    let out = schedule(dir.path(), &session, &["--json", "--rho", "0.3"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let stdout = common::stdout(&out);
    assert_eq!(stdout.trim().lines().count(), 1);
    let s: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(s["rho"], 0.3);
    assert_eq!(s["dt_h"], 0.25);
    assert_eq!(s["power_kw"].as_array().unwrap().len(), 48);
    let energy = s["energy_pu"].as_array().unwrap();
    assert_eq!(energy.len(), 49);
    assert_eq!(energy[0], 0.5);
    let last = energy[48].as_f64().unwrap();
    assert!(
        (0.68 - 1e-7..=0.72 + 1e-7).contains(&last),
        "final energy {last}"
    );
    for key in [
        "v2g_cost_eur",
        "degradation_cost_eur",
        "idle_degradation_eur",
        "schedule_wear_eur",
        "wear_eur_per_kwh",
        "objective_eur",
        "stationarity",
        "solve_ms",
    ] {
        assert!(s[key].is_number(), "{key}");
    }
    assert_eq!(s["algorithm"], "newton");
    // θ2 splits exactly into the idle session's calendar ageing and the schedule's wear.
    let f = |k: &str| s[k].as_f64().unwrap();
    assert!(
        (f("idle_degradation_eur") + f("schedule_wear_eur") - f("degradation_cost_eur")).abs()
            < 1e-9
    );
    assert!(f("idle_degradation_eur") > 0.0);
    let throughput = f("throughput_kwh");
    assert!((f("wear_eur_per_kwh") - f("schedule_wear_eur") / throughput).abs() < 1e-12);
    // θ2 splits as exactly into its calendar and cycling parts; each interval's calendar
    // part is positive and at most its fade (the cycling part is ≥ 0), and the calendar
    // fades are priced at θ2's € per unit of fade.
    assert!(
        (f("calendar_degradation_eur") + f("cycling_degradation_eur") - f("degradation_cost_eur"))
            .abs()
            < 1e-9
    );
    let numbers = |k: &str| -> Vec<f64> {
        s[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (fade, calendar) = (numbers("fade"), numbers("calendar_fade"));
    assert_eq!(calendar.len(), 48);
    for (t, (c, total)) in calendar.iter().zip(&fade).enumerate() {
        assert!(
            *c > 0.0 && *c <= total + 1e-15,
            "interval {t}: calendar {c}, fade {total}"
        );
    }
    let price = f("degradation_cost_eur")
        / (fade.iter().sum::<f64>() + numbers("depth_fade").iter().sum::<f64>());
    let calendar_eur = price * calendar.iter().sum::<f64>();
    assert!((calendar_eur - f("calendar_degradation_eur")).abs() < 1e-9 * calendar_eur);
    assert_eq!(
        s["warnings"].as_array().unwrap().len(),
        0,
        "{}",
        s["warnings"]
    );
    assert_eq!(s["converged"], true);
    assert!(s["iterations"].as_u64().unwrap() >= 1);
    let csv = std::fs::read_to_string(dir.path().join("out/schedule.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "t,start_h,tariff_eur_per_kwh,import_eur_per_kwh,export_eur_per_kwh,temperature_c,power_kw,charge_kw,discharge_kw,energy_pu,fade,calendar_fade"
    );
    assert_eq!(csv.lines().count(), 49);
    assert!(
        dir.path().join("out/schedule.png").is_file()
            && dir.path().join("out/energy.png").is_file()
    );
}

#[test]
fn tradeoff_writes_table_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), "", "");
    let ckpt = shared_checkpoint().to_str().unwrap();
    let out_dir = dir.path().join("out");
    let args = [
        "tradeoff",
        "--checkpoint",
        ckpt,
        "--session",
        session.to_str().unwrap(),
        "--points",
        "5",
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ];
    let out = v2g(dir.path(), &args);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let t: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    assert_eq!(t["curve"].as_array().unwrap().len(), 5);
    assert_eq!(t["references"][0]["label"], "uncontrolled");
    let csv = std::fs::read_to_string(out_dir.join("tradeoff.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5 + 2);
    // Every row's cycling part is ≥ 0 and at most its θ2 (the rest is calendar ageing).
    for row in t["curve"].as_array().unwrap() {
        let (cycling, total) = (
            row["cycling_degradation_eur"].as_f64().unwrap(),
            row["degradation_cost_eur"].as_f64().unwrap(),
        );
        assert!((0.0..total).contains(&cycling), "{row}");
    }
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains(",schedule_wear_eur,cycling_degradation_eur,")
    );
    assert!(out_dir.join("tradeoff.png").is_file());
}

fn bad_session(from: &str, to: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), from, to);
    let out = schedule(dir.path(), &session, &[]);
    assert_input_error(&out, needles);
    assert!(
        !dir.path().join("out/schedule.csv").exists(),
        "no output on error"
    );
}

#[test]
fn infeasible_session_shows_the_reachable_range() {
    bad_session(
        "p_max_kw = 22",
        "p_max_kw = 0.5",
        // 48 intervals at 0.5 kW: up 48·0.9·0.25·0.5/50 = 0.108, down 48·0.25·0.5/(0.9·50) = 0.133.
        &["infeasible session", "reachable range", "[0.367, 0.608]"],
    );
}

#[test]
fn session_syntax_error() {
    bad_session(
        "e0 = 0.5",
        "e0 = 0..5",
        &["session.toml", "line 7, column 8"],
    );
}

#[test]
fn session_unknown_key() {
    bad_session(
        "e0 = 0.5",
        "e_0 = 0.5",
        &["session.toml", "unknown field `e_0`"],
    );
}

#[test]
fn session_wrong_type() {
    bad_session(
        "e0 = 0.5",
        "e0 = \"half\"",
        &["session.toml", "expected f64"],
    );
}

#[test]
fn session_rho_outside_unit_interval() {
    bad_session("rho = 0.5", "rho = 1.5", &["`rho` = 1.5", "[0, 1]"]);
}

#[test]
fn cli_rho_outside_unit_interval() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), "", "");
    assert_input_error(
        &schedule(dir.path(), &session, &["--rho=-0.1"]),
        &["--rho", "`rho` = -0.1"],
    );
}

#[test]
fn session_energy_bounds_out_of_order() {
    bad_session(
        "e_min = 0.2",
        "e_min = 0.95",
        &["`e_min` = 0.95", "below e_max"],
    );
}

#[test]
fn session_target_outside_bounds() {
    bad_session(
        "e_des = 0.7",
        "e_des = 0.95",
        &["`e_des` = 0.95", "[e_min, e_max]"],
    );
}

#[test]
fn session_negative_tolerance() {
    bad_session("eps = 0.02", "eps = -0.01", &["`eps` = -0.01", "≥ 0"]);
}

#[test]
fn session_interval_does_not_divide_horizon() {
    bad_session(
        "dt_h = 0.25",
        "dt_h = 0.7",
        &["`dt_h` = 0.7", "divide horizon_h"],
    );
}

#[test]
fn session_nonpositive_power() {
    bad_session(
        "p_max_kw = 22",
        "p_max_kw = 0",
        &["`p_max_kw` = 0", "positive"],
    );
}

#[test]
fn session_nonpositive_capacity() {
    bad_session(
        "capacity_kwh = 50",
        "capacity_kwh = -50",
        &["`capacity_kwh` = -50", "positive"],
    );
}

#[test]
fn tariff_values_of_wrong_length() {
    let dir = tempfile::tempdir().unwrap();
    let text = common::session_text();
    let start = text.find("[tariff]").unwrap();
    let end = text.find("[temperature]").unwrap();
    let text = format!(
        "{}[tariff]\nvalues_eur_per_kwh = [0.1, 0.2, 0.3]\n\n{}",
        &text[..start],
        &text[end..]
    );
    let path = dir.path().join("session.toml");
    std::fs::write(&path, text).unwrap();
    assert_input_error(
        &schedule(dir.path(), &path, &[]),
        &["tariff.values_eur_per_kwh", "3 values", "48"],
    );
}

fn tariff_file(dir: &Path, csv: &str, start: &str) -> std::path::PathBuf {
    std::fs::write(dir.join("prices.csv"), csv).unwrap();
    let text = common::session_text();
    let begin = text.find("[tariff]").unwrap();
    let end = text.find("[temperature]").unwrap();
    let tariff = format!(
        "[tariff]\nfile = {:?}\nstart = \"{start}\"\n\n",
        dir.join("prices.csv").display().to_string()
    );
    let path = dir.join("session.toml");
    std::fs::write(&path, format!("{}{tariff}{}", &text[..begin], &text[end..])).unwrap();
    path
}

fn hourly_csv(header: &str, hours: usize, value: impl Fn(usize) -> String) -> String {
    let mut csv = format!("{header}\n");
    for h in 0..hours {
        csv.push_str(&format!("2024-06-14T{:02}:00:00Z,{}\n", h, value(h)));
    }
    csv
}

#[test]
fn tariff_file_with_wrong_column_names() {
    let dir = tempfile::tempdir().unwrap();
    let csv = hourly_csv("time,price", 13, |_| "50".into());
    let session = tariff_file(dir.path(), &csv, "2024-06-14T00:00:00Z");
    assert_input_error(
        &schedule(dir.path(), &session, &[]),
        &[
            "prices.csv",
            "no column `datetime_utc`",
            "time, price",
            "tariff.time_column",
        ],
    );
}

#[test]
fn tariff_start_outside_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = hourly_csv("datetime_utc,price_eur_per_mwh", 13, |_| "50".into());
    let session = tariff_file(dir.path(), &csv, "2025-01-01T00:00:00Z");
    assert_input_error(
        &schedule(dir.path(), &session, &[]),
        &[
            "prices.csv",
            "outside the file",
            "covers 2024-06-14T00:00:00+00:00",
        ],
    );
}

#[test]
fn tariff_file_too_short_for_the_horizon() {
    let dir = tempfile::tempdir().unwrap();
    let csv = hourly_csv("datetime_utc,price_eur_per_mwh", 10, |_| "50".into());
    let session = tariff_file(dir.path(), &csv, "2024-06-14T00:00:00Z");
    assert_input_error(
        &schedule(dir.path(), &session, &[]),
        &["prices.csv", "needs 12 hourly rows", "ends after 10"],
    );
}

#[test]
fn tariff_file_with_nan() {
    let dir = tempfile::tempdir().unwrap();
    let csv = hourly_csv("datetime_utc,price_eur_per_mwh", 13, |h| {
        if h == 4 { "NaN".into() } else { "50".into() }
    });
    let session = tariff_file(dir.path(), &csv, "2024-06-14T00:00:00Z");
    assert_input_error(
        &schedule(dir.path(), &session, &[]),
        &["prices.csv", "row 6", "not finite"],
    );
}

#[test]
fn tariff_file_with_a_missing_hour() {
    let dir = tempfile::tempdir().unwrap();
    let csv = hourly_csv("datetime_utc,price_eur_per_mwh", 14, |_| "50".into())
        .replace("2024-06-14T05:00:00Z,50\n", "");
    let session = tariff_file(dir.path(), &csv, "2024-06-14T00:00:00Z");
    assert_input_error(
        &schedule(dir.path(), &session, &[]),
        &["prices.csv", "hours missing", "06:00"],
    );
}

#[test]
fn shipped_price_gap_is_detected() {
    // 2023-12-30 23:00 is missing from the shipped file.
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), "2024-06-14T08:00:00Z", "2023-12-30T18:00:00Z");
    assert_input_error(
        &schedule(dir.path(), &session, &[]),
        &["nl_day_ahead_hourly_utc.csv", "hours missing"],
    );
}

#[test]
fn temperature_from_the_weather_file() {
    let dir = tempfile::tempdir().unwrap();
    let weather = common::repo().join("data/weather/hourly_temp2m_2010_degC.csv");
    let session = session_with(
        dir.path(),
        "celsius = 25",
        &format!(
            "file = {:?}\nstart = \"2010-07-10 08:00:00+02:00\"",
            weather.display().to_string()
        ),
    );
    let out = schedule(dir.path(), &session, &["--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let s: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    // 08:00 local on 2010-07-10 was 23.58 °C, the next hour 25.94 °C.
    assert_eq!(s["temperature_c"][0], 23.58);
    assert_eq!(s["temperature_c"][4], 25.94);
}

#[test]
fn temperature_given_twice() {
    bad_session(
        "celsius = 25",
        "celsius = 25\nvalues_c = [20.0]",
        &["`temperature`", "exactly one of"],
    );
}

/// Conditions outside the training range: finite results, one warning line each on stderr
/// and in the JSON; `--strict` refuses them with exit code 2.
#[test]
fn out_of_range_sessions_are_finite_and_warned() {
    // Beyond the trained ages the warning names the power law that carries the rate there.
    let cases: [(&str, &str, &str, Option<&str>); 3] = [
        ("age_days = 365", "age_days = 0", "age_days", None),
        (
            "age_days = 365",
            "age_days = 2900",
            "age_days",
            Some("along the model's calendar power law (1 + age)^-0."),
        ),
        (
            "celsius = 25",
            &format!(
                "values_c = [{}]",
                (0..48)
                    .map(|t| format!("{:.3}", 25.0 + 15.0 * t as f64 / 47.0))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            "temperature",
            None,
        ),
    ];
    for (from, to, needle, law) in cases {
        let dir = tempfile::tempdir().unwrap();
        let session = session_with(dir.path(), from, to);
        let out = schedule(dir.path(), &session, &["--json"]);
        assert!(out.status.success(), "{}", common::stderr(&out));
        let err = common::stderr(&out);
        let s: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
        let warnings = s["warnings"].as_array().unwrap();
        assert_eq!(warnings.len(), err.lines().count(), "{err}");
        assert!(
            warnings
                .iter()
                .any(|w| w.as_str().unwrap().contains(needle)),
            "{to}: {warnings:?}"
        );
        match law {
            Some(law) => assert!(err.contains(law), "{to}: {err}"),
            None => assert!(!err.contains("along the model's"), "{to}: {err}"),
        }
        assert!(err.lines().all(|l| l.starts_with("warning: ")), "{err}");
        for key in ["objective_eur", "degradation_cost_eur", "schedule_wear_eur"] {
            assert!(s[key].as_f64().is_some_and(f64::is_finite), "{to}: {key}");
        }
        assert_input_error(
            &schedule(dir.path(), &session, &["--strict"]),
            &[needle, "outside the training range", "--strict"],
        );
    }
}

#[test]
fn missing_efc_names_the_estimate() {
    bad_session(
        "efc = 250",
        "",
        &[
            "`efc` is missing",
            "kilometres driven × kWh per km ÷ (2 × capacity_kwh)",
        ],
    );
}

#[test]
fn negative_efc_is_refused() {
    bad_session(
        "efc = 250",
        "efc = -3",
        &["`efc` = -3", "equivalent full cycles ≥ 0"],
    );
}

#[test]
fn a_state_of_health_outside_zero_to_one_is_refused() {
    bad_session(
        "efc = 250",
        "efc = 250\nsoh = 1.2",
        &["`soh` = 1.2", "state of health in (0, 1]"],
    );
}

#[test]
fn rates_show_calendar_and_cycling_parts() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = shared_checkpoint().to_str().unwrap();
    let out_dir = dir.path().join("out");
    let args = [
        "rates",
        "--checkpoint",
        ckpt,
        "--age-days",
        "365",
        "--efc",
        "250",
        "--celsius",
        "25",
        "--history-celsius",
        "15",
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ];
    let out = v2g(dir.path(), &args);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let r: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    let rows = r["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 31);
    let c0 = r["floor_c_rate"].as_f64().unwrap();
    assert!(c0 > 0.0 && c0 < 1.5, "the cycling floor's c0 = {c0} /h");
    for row in rows {
        let f = |k: &str| row[k].as_f64().unwrap();
        assert!((f("rate_per_h") - f("calendar_per_h") - f("cycling_per_h")).abs() < 1e-18);
        assert!(f("cycling_per_h") >= 0.0 && f("calendar_per_h") > 0.0);
        if f("c_rate") == 0.0 {
            assert_eq!(f("cycling_per_h"), 0.0);
            assert!(row["cycling_per_efc"].is_null());
        } else {
            // One equivalent full cycle takes 2/|c| hours at the rate c.
            let per_efc = f("cycling_per_h") * 2.0 / f("c_rate").abs();
            assert!((f("cycling_per_efc") - per_efc).abs() <= 1e-12 * per_efc);
        }
    }
    assert!(out_dir.join("rates.png").is_file());

    // The reported power laws are the rates' own growth: r_cal ∝ (1 + age)^p·e^{q·T}·
    // e^{h·T_history}·e^{k·soc} at rest, r_cyc ∝ (1 + efc)^p′ at a given C-rate.
    let laws = &r["power_laws"];
    let law = |key: &str| laws[key].as_f64().unwrap();
    assert_eq!(r["history_temperature_c"].as_f64(), Some(15.0));
    assert_eq!(r["history_temperature_given"], true);
    let rate_at = |age: &str, efc: &str, celsius: &str, c_rate: f64, key: &str| {
        let mut a: [&str; 14] = args;
        (a[4], a[6], a[8]) = (age, efc, celsius);
        let out = v2g(dir.path(), &a);
        assert!(out.status.success(), "{}", common::stderr(&out));
        let r: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
        let row = r["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|row| row["c_rate"].as_f64() == Some(c_rate))
            .cloned()
            .unwrap();
        row[key].as_f64().unwrap()
    };
    let base_calendar = rate_at("365", "250", "25", 0.0, "calendar_per_h");
    let older = rate_at("730", "250", "25", 0.0, "calendar_per_h") / base_calendar;
    assert!((older.ln() / (731f64 / 366.0).ln() - law("calendar_age_exponent")).abs() < 1e-9);
    let warmer = rate_at("365", "250", "35", 0.0, "calendar_per_h") / base_calendar;
    assert!((warmer.ln() / 10.0 - law("calendar_per_kelvin")).abs() < 1e-9);
    let lived_warmer = {
        let mut a: [&str; 14] = args;
        a[10] = "25";
        let out = v2g(dir.path(), &a);
        let r: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
        let rows = r["rows"].as_array().unwrap();
        let rest = rows.iter().find(|row| row["c_rate"].as_f64() == Some(0.0));
        rest.unwrap()["calendar_per_h"].as_f64().unwrap() / base_calendar
    };
    // A battery that lived warmer has lost more and ages slower now.
    assert!((lived_warmer.ln() / 10.0 - law("calendar_history_per_kelvin")).abs() < 1e-9);
    assert!(law("calendar_history_per_kelvin") < 0.0);
    // Without --history-celsius: the training cells' history at 25 °C, as a session prices it.
    let estimated = common::rates_json_at(dir.path(), shared_checkpoint(), "25", &[]);
    assert_eq!(estimated["history_temperature_given"], false);
    let prior: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(shared_checkpoint().join("normalization.json")).unwrap(),
    )
    .unwrap();
    let p = &prior["history_prior"];
    let f = |k: &str| p[k].as_f64().unwrap();
    let imputed = f("mean_history_c") + f("slope") * (25.0 - f("mean_temperature_c"));
    assert!((estimated["history_temperature_c"].as_f64().unwrap() - imputed).abs() < 1e-9);
    let cycled = rate_at("365", "2000", "25", 0.3, "cycling_per_h")
        / rate_at("365", "250", "25", 0.3, "cycling_per_h");
    assert!((cycled.ln() / (2001f64 / 251.0).ln() - law("cycling_efc_exponent")).abs() < 1e-9);
    assert!(law("calendar_age_exponent") < 0.0 && law("cycling_efc_exponent") < 0.0);
    let calendar_at_soc = |soc: &str| {
        let mut a = args.to_vec();
        a.extend(["--soc", soc]);
        let out = v2g(dir.path(), &a);
        assert!(out.status.success(), "{}", common::stderr(&out));
        let r: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
        let rows = r["rows"].as_array().unwrap();
        let rest = rows.iter().find(|row| row["c_rate"].as_f64() == Some(0.0));
        rest.unwrap()["calendar_per_h"].as_f64().unwrap()
    };
    let fuller = calendar_at_soc("0.9") / calendar_at_soc("0.3");
    assert!((fuller.ln() / 0.6 - law("calendar_soc_exponent")).abs() < 1e-9);
    assert!(law("calendar_soc_exponent") > 0.0);

    assert_input_error(
        &v2g(
            dir.path(),
            &[
                "rates",
                "--checkpoint",
                ckpt,
                "--age-days",
                "365",
                "--celsius",
                "25",
            ],
        ),
        &["--efc", "throughput"],
    );
}

#[test]
fn import_price_below_export_price_is_rejected() {
    // A VAT factor above 1 makes a negative import price more negative than the export
    // price: 2024-05-01 08:00 UTC cleared at a negative price.
    bad_session(
        "start = \"2024-06-14T08:00:00Z\"",
        "start = \"2024-05-01T08:00:00Z\"\nimport_vat_factor = 1.21",
        &[
            "tariff",
            "below export",
            "interval 0",
            "import price must be at least the export price",
        ],
    );
}

#[test]
fn eta_under_split_losses_is_rejected() {
    bad_session(
        "efficiency = \"split\"",
        "efficiency = \"split\"\neta = 0.9",
        &["`eta` = 0.9", "efficiency = \"average\"", "eta_charge"],
    );
}

#[test]
fn fill_gaps_h_interpolates_the_shipped_price_gap() {
    // 23:00 UTC on 2023-12-30 is missing: with fill_gaps_h = 1 it is the mean of 22:00 and
    // 00:00, held for the four intervals of that hour (20–23 from an 18:00 start).
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(
        dir.path(),
        "start = \"2024-06-14T08:00:00Z\"",
        "start = \"2023-12-30T18:00:00Z\"\nfill_gaps_h = 1",
    );
    let out = schedule(dir.path(), &session, &["--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let s: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    let tariff: Vec<f64> = s["tariff_eur_per_kwh"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let (before, after) = (tariff[16], tariff[24]);
    for (t, price) in tariff.iter().enumerate().take(24).skip(20) {
        assert!(
            (price - 0.5 * (before + after)).abs() < 1e-12,
            "{t}: {price}"
        );
    }
}

/// `v2g rates` names the state of health a session of that battery without `soh` is priced
/// with: the schedule's estimate at the same age, throughput and temperature.
#[test]
fn rates_name_the_state_of_health_a_session_is_priced_with() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), "age_days = 365", "age_days = 200");
    let session = std::fs::read_to_string(&session)
        .unwrap()
        .replacen("efc = 250", "efc = 120", 1)
        .replacen("celsius = 25", "celsius = 20", 1);
    let path = dir.path().join("session.toml");
    std::fs::write(&path, session).unwrap();
    let out = schedule(dir.path(), &path, &["--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let s: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    assert_eq!(s["state_of_health_source"], "estimated");
    // The default session's battery has lived at 12 °C.
    assert_eq!(s["history_temperature_c"].as_f64(), Some(12.0));
    let rates = common::rates_json(
        dir.path(),
        shared_checkpoint(),
        &["--history-celsius", "12"],
    );
    let estimate = rates["soh_estimate"].as_f64().unwrap();
    assert!(estimate < 1.0);
    assert!((estimate - s["state_of_health"].as_f64().unwrap()).abs() < 1e-12);
}
