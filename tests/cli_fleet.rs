//! `v2g fleet`: parallel scheduling where bad rows are reported, not fatal.

mod common;

use std::path::Path;

/// Runs `v2g fleet` on `sessions` with the default session and the shared checkpoint.
fn fleet(dir: &Path, sessions: &Path, extra: &[&str]) -> std::process::Output {
    let session = common::session_with(dir, "", "");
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

#[test]
fn fleet_schedules_good_rows_and_reports_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = common::repo().join("configs/fleet-sessions.csv");
    let results = dir.path().join("results.csv");
    let out = fleet(
        dir.path(),
        &sessions,
        &["--out", results.to_str().unwrap(), "--json"],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let report: serde_json::Value = serde_json::from_str(common::stdout(&out).trim()).unwrap();
    let status = |id: &str| {
        report["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["id"] == id)
            .unwrap()["status"]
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
