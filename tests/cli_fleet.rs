//! `v2g fleet`: parallel scheduling where bad rows are reported, not fatal.

mod common;

use std::path::Path;

/// Runs `v2g fleet` on `sessions` with the default session and the shared checkpoint.
fn fleet(dir: &Path, sessions: &Path, extra: &[&str]) -> std::process::Output {
    fleet_with(dir, &common::session_with(dir, "", ""), sessions, extra)
}

/// Runs `v2g fleet` on `sessions` with the base session `session` and the shared checkpoint.
fn fleet_with(dir: &Path, session: &Path, sessions: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "fleet",
        "--checkpoint",
        common::shared_checkpoint().to_str().unwrap(),
        "--sessions",
        sessions.to_str().unwrap(),
        "--session",
        session.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    common::v2g(dir, &args)
}

/// `v2g fleet --json` on the shipped `configs/fleet-sessions.csv` in `dir`, results in
/// `dir/results.csv`: the parsed report.
fn shipped_fleet_report(dir: &Path) -> serde_json::Value {
    let sessions = common::repo().join("configs/fleet-sessions.csv");
    let results = dir.join("results.csv");
    let out = fleet(
        dir,
        &sessions,
        &["--out", results.to_str().unwrap(), "--json"],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    serde_json::from_str(common::stdout(&out).trim()).unwrap()
}

/// The row of `report` with id `id`.
fn report_row<'a>(report: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == id)
        .unwrap()
}

#[test]
fn fleet_schedules_good_rows_and_reports_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results.csv");
    let report = shipped_fleet_report(dir.path());
    let status = |id: &str| {
        report_row(&report, id)["status"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(status("ev-05"), "infeasible");
    assert_eq!(status("ev-07"), "invalid");
    for id in ["ev-01", "ev-02", "ev-03", "ev-04", "ev-06", "ev-08"] {
        assert_eq!(status(id), "ok", "{id}");
    }
    assert_eq!(report["totals"]["scheduled"], 6);
    assert_eq!(report["totals"]["failed"], 2);
    // The totals' cycling part is the rows' sum, and a row's is at most its θ2.
    let ok: Vec<&serde_json::Value> = report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["status"] == "ok")
        .collect();
    let cycling = |r: &serde_json::Value| r["cycling_degradation_eur"].as_f64().unwrap();
    for r in &ok {
        assert!((0.0..r["degradation_cost_eur"].as_f64().unwrap()).contains(&cycling(r)));
    }
    let sum: f64 = ok.iter().map(|r| cycling(r)).sum();
    assert!((sum - cycling(&report["totals"])).abs() < 1e-9);
    let csv = std::fs::read_to_string(&results).unwrap();
    assert_eq!(csv.lines().count(), 1 + 8 + 1);
    assert!(csv.lines().last().unwrap().starts_with("TOTAL"));
    let profiles = std::fs::read_to_string(dir.path().join("results-profiles.csv")).unwrap();
    assert_eq!(
        profiles.lines().next().unwrap(),
        "id,t,start_h,power_kw,energy_pu"
    );
    // ev-01: 12 h of 15 min = 48 rows; ev-02: 10 h = 40 rows.
    assert_eq!(
        profiles.lines().filter(|l| l.starts_with("ev-01,")).count(),
        48
    );
    assert_eq!(
        profiles.lines().filter(|l| l.starts_with("ev-02,")).count(),
        40
    );
}

#[test]
fn fleet_file_with_an_unknown_column() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = dir.path().join("sessions.csv");
    std::fs::write(&sessions, "id,soc\nev-1,0.5\n").unwrap();
    let out = fleet(dir.path(), &sessions, &[]);
    common::assert_input_error(&out, &["sessions.csv", "unknown column `soc`", "e0"]);
}

/// A fleet where no row can be scheduled still writes its per-row statuses, then exits 2.
#[test]
fn fleet_with_no_schedulable_row_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = dir.path().join("sessions.csv");
    std::fs::write(&sessions, "id,e0\nev-1,1.4\nev-2,-0.1\n").unwrap();
    let results = dir.path().join("results.csv");
    let out = fleet(dir.path(), &sessions, &["--out", results.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    let err = common::stderr(&out);
    assert!(
        err.contains("none of the 2 session(s) could be scheduled"),
        "{err}"
    );
    let csv = std::fs::read_to_string(&results).unwrap();
    assert_eq!(
        csv.lines().filter(|l| l.contains(",invalid,")).count(),
        2,
        "{csv}"
    );
}

/// A row's `efc` reaches the model: more throughput so far prices cycling differently.
#[test]
fn fleet_rows_carry_efc() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = dir.path().join("sessions.csv");
    std::fs::write(&sessions, "id,efc\nyoung,20\nworn,700\nbad,-1\n").unwrap();
    let out = fleet(
        dir.path(),
        &sessions,
        &[
            "--json",
            "--out",
            dir.path().join("r.csv").to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let report: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    let (young, worn) = (report_row(&report, "young"), report_row(&report, "worn"));
    assert_eq!(young["status"], "ok");
    assert_eq!(worn["status"], "ok");
    assert_ne!(young["degradation_cost_eur"], worn["degradation_cost_eur"]);
    assert_eq!(report_row(&report, "bad")["status"], "invalid");
    assert!(
        report_row(&report, "bad")["reason"]
            .as_str()
            .unwrap()
            .contains("`efc` = -1")
    );
}

#[test]
fn fleet_rows_carry_the_history_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = dir.path().join("sessions.csv");
    std::fs::write(
        &sessions,
        "id,history_temperature_c,soh\ncool,8,0.95\nwarm,24,0.95\nbase,,0.95\n",
    )
    .unwrap();
    let results = dir.path().join("r.csv");
    let out = fleet(
        dir.path(),
        &sessions,
        &["--json", "--out", results.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let report: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    let idle = |id: &str| {
        let row = report_row(&report, id);
        assert_eq!(row["status"], "ok", "{row}");
        row["idle_degradation_eur"].as_f64().unwrap()
    };
    // A battery that lived warmer ages slower now; an empty cell keeps the base session's 12 °C.
    assert!(idle("warm") < idle("base") && idle("base") < idle("cool"));
    let csv = std::fs::read_to_string(&results).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = header
        .iter()
        .position(|c| *c == "history_temperature_c")
        .expect("results.csv has the history temperature priced");
    let priced: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(column).unwrap())
        .collect();
    assert_eq!(&priced[..3], &["8.0", "24.0", "12.0"]);
}

/// The base session is checked on its own first, even where every row overrides the bad field.
#[test]
fn fleet_refuses_a_bad_base_session_before_any_row() {
    let dir = tempfile::tempdir().unwrap();
    let base = common::session_with(dir.path(), "rho = 0.5", "rho = 1.5");
    let sessions = dir.path().join("sessions.csv");
    std::fs::write(&sessions, "id,rho\nev-1,0.5\n").unwrap();
    let results = dir.path().join("r.csv");
    let out = fleet_with(
        dir.path(),
        &base,
        &sessions,
        &["--out", results.to_str().unwrap()],
    );
    common::assert_input_error(&out, &["session.toml", "`rho` = 1.5"]);
    assert!(!results.exists());
}

#[test]
fn ev_01_is_the_default_session_and_gets_the_same_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let session = common::session_with(dir.path(), "", "");
    let report = shipped_fleet_report(dir.path());
    let row = report_row(&report, "ev-01").clone();
    let single = common::v2g(
        dir.path(),
        &[
            "schedule",
            "--checkpoint",
            common::shared_checkpoint().to_str().unwrap(),
            "--session",
            session.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(single.status.success(), "{}", common::stderr(&single));
    let s: serde_json::Value = serde_json::from_str(common::stdout(&single).trim()).unwrap();
    for key in [
        "objective_eur",
        "v2g_cost_eur",
        "degradation_cost_eur",
        "idle_degradation_eur",
    ] {
        assert_eq!(row[key], s[key], "{key}");
    }
}
