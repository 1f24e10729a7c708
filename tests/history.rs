//! The history temperature: the mean temperature a battery has lived at, a non-convex input
//! of the calendar part. Given, it moves the price by the model's e^(h·T_history); left
//! out, the training cells' history at the session's temperature stands for it; a value out
//! of range or one a checkpoint would not read is refused.

mod common;

use std::path::Path;

use common::{assert_input_error, session_with, shared_checkpoint};
use v2g::checkpoint::Checkpoint;
use v2g::device;
use v2g::schedule::range::{InputError, require_inputs};
use v2g::schedule::session::Session;

const GIVEN: &str = "history_temperature_c = 12";

/// `v2g schedule` of `session` with the shared checkpoint, outputs in `dir/out`.
fn schedule(dir: &Path, session: &Path, extra: &[&str]) -> std::process::Output {
    let out_dir = dir.join("out");
    let mut args = vec![
        "schedule",
        "--checkpoint",
        shared_checkpoint().to_str().unwrap(),
        "--session",
        session.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    common::v2g(dir, &args)
}

fn schedule_json(dir: &Path, session: &Path) -> serde_json::Value {
    let out = schedule(dir, session, &["--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    serde_json::from_str(common::stdout(&out).trim()).unwrap()
}

fn normalization() -> serde_json::Value {
    let text = std::fs::read_to_string(shared_checkpoint().join("normalization.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The model's h, d ln r_cal / d T_history, as `v2g rates` reports it.
fn history_law(dir: &Path) -> f64 {
    let rates = common::rates_json(dir, shared_checkpoint(), &[]);
    rates["power_laws"]["calendar_history_per_kelvin"]
        .as_f64()
        .unwrap()
}

#[test]
fn a_warmer_history_prices_the_idle_session_lower_by_the_models_law() {
    let dir = tempfile::tempdir().unwrap();
    // soh given, so that the price per unit of fade is the same for both histories.
    let idle = |history: &str| {
        let session = session_with(
            dir.path(),
            GIVEN,
            &format!("history_temperature_c = {history}\nsoh = 0.95"),
        );
        let s = schedule_json(dir.path(), &session);
        assert_eq!(s["history_temperature_given"], true);
        assert_eq!(
            s["history_temperature_c"].as_f64(),
            Some(history.parse().unwrap())
        );
        s["idle_degradation_eur"].as_f64().unwrap()
    };
    let (cool, warm) = (idle("8"), idle("24"));
    let h = history_law(dir.path());
    assert!(h < 0.0, "h = {h}");
    // The idle session is calendar ageing only, ∝ e^(h·T_history) at every interval.
    assert!(
        ((warm / cool).ln() / 16.0 - h).abs() < 1e-9,
        "{warm} / {cool} against h = {h}"
    );
}

#[test]
fn a_session_without_its_history_gets_the_training_cells_history_at_its_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), GIVEN, "");
    let s = schedule_json(dir.path(), &session);
    assert_eq!(s["history_temperature_given"], false);
    let prior = &normalization()["history_prior"];
    let f = |k: &str| prior[k].as_f64().unwrap();
    assert!(f("slope") > 0.0 && f("slope") < 1.0, "{prior}");
    // The default session is at a constant 25 °C.
    let expected = f("mean_history_c") + f("slope") * (25.0 - f("mean_temperature_c"));
    assert!((s["history_temperature_c"].as_f64().unwrap() - expected).abs() < 1e-9);
    let text = schedule(dir.path(), &session, &[]);
    assert!(common::stdout(&text).contains("history temperature"));
    assert!(common::stdout(&text).contains("estimated"));
}

#[test]
fn a_history_outside_the_training_climates_warns_and_strict_refuses_it() {
    let dir = tempfile::tempdir().unwrap();
    let max = normalization()["history_temperature_c"]["max"]
        .as_f64()
        .unwrap();
    let hot = format!("history_temperature_c = {}", (max + 5.0).round());
    let session = session_with(dir.path(), GIVEN, &hot);
    let s = schedule_json(dir.path(), &session);
    let warnings = s["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().starts_with("history_temperature_c")),
        "{warnings:?}"
    );
    let out = schedule(dir.path(), &session, &["--strict"]);
    assert_input_error(
        &out,
        &["history_temperature_c", "training range", "--strict"],
    );
}

#[test]
fn an_impossible_history_is_refused_with_the_key_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let session = session_with(dir.path(), GIVEN, "history_temperature_c = 120");
    let out = schedule(dir.path(), &session, &[]);
    assert_input_error(&out, &["history_temperature_c", "120", "annual mean"]);
    assert!(!dir.path().join("out/schedule.csv").exists());
}

#[test]
fn a_checkpoint_without_the_history_input_refuses_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let checkpoint = Checkpoint::load(shared_checkpoint(), &device::cpu()).unwrap();
    let mut norm = checkpoint.model.norm.clone();
    let session = Session::load(&session_with(dir.path(), "", "")).unwrap();
    assert_eq!(require_inputs(&norm, &session, "session.toml"), Ok(()));
    norm.history_c = None;
    assert_eq!(
        require_inputs(&norm, &session, "session.toml"),
        Err(InputError::UnusedHistory {
            path: "session.toml".to_string(),
            value: 12.0,
        })
    );
    let without = Session::load(&session_with(dir.path(), GIVEN, "")).unwrap();
    assert_eq!(require_inputs(&norm, &without, "session.toml"), Ok(()));
}

#[test]
fn the_history_input_needs_the_throughput_input() {
    let dir = tempfile::tempdir().unwrap();
    let config = common::test_config(dir.path());
    common::drop_input(&config, "efc");
    common::assert_train_refused(
        dir.path(),
        &config,
        &["model.inputs", "history_temperature_c", "add efc"],
    );
}
