//! The calendar part's growth with the state of charge: trained, or held from storage tests
//! (`[model] calendar_soc_exponent`).

mod common;

use std::path::{Path, PathBuf};

/// The test config with `key` (TOML) after its inputs.
fn config_with(dir: &Path, key: &str) -> PathBuf {
    let config = common::test_config(dir);
    let text = std::fs::read_to_string(&config).unwrap();
    let inputs = "\"soc\", \"c_rate\"]";
    assert!(text.contains(inputs), "the test config lists its inputs");
    std::fs::write(&config, text.replace(inputs, &format!("{inputs}\n{key}"))).unwrap();
    config
}

fn soc_exponent(rates: &serde_json::Value) -> f64 {
    rates["power_laws"]["calendar_soc_exponent"]
        .as_f64()
        .unwrap()
}

/// The calendar rate at rest at `soc`, per h.
fn calendar_at(dir: &Path, checkpoint: &Path, soc: &str) -> f64 {
    let json = common::rates_json(dir, checkpoint, &["--soc", soc]);
    let rest = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|row| row["c_rate"].as_f64() == Some(0.0))
        .expect("a row at rest")
        .clone();
    rest["calendar_per_h"].as_f64().unwrap()
}

#[test]
fn a_held_soc_law_is_what_training_ends_with_and_what_rates_reports() {
    let dir = tempfile::tempdir().unwrap();
    let config = config_with(dir.path(), "calendar_soc_exponent = 0.26");
    let trained = common::train_quiet(dir.path(), &config);
    assert!(
        trained.contains("calendar part ∝ e^(0.260·soc): held (model.calendar_soc_exponent)"),
        "{trained}"
    );
    // The throughput law is still trained, and the line names where it can come from.
    assert!(
        trained.contains("): trained (capacities fix it only weakly; cycle-ageing tests can hold it: v2g cycle-law, model.efc_exponent)"),
        "{trained}"
    );
    let held = dir.path().join("ckpt");
    let text = common::rates(dir.path(), &held, "20", &[]);
    let json = common::rates_json(dir.path(), &held, &[]);
    // Held in an f32 parameter: within its rounding of the configured value.
    let k = soc_exponent(&json);
    assert!((k - 0.26).abs() < 1e-5, "k = {k}");
    assert!(text.contains("e^(0.260·soc)"), "{text}");
    // What the law means: the calendar rate at rest grows e^(k·Δsoc).
    let ratio = calendar_at(dir.path(), &held, "0.9") / calendar_at(dir.path(), &held, "0.4");
    assert!((ratio.ln() / 0.5 - 0.26).abs() < 1e-5, "ratio {ratio}");
    // Trained free on the same cells, the exponent lands elsewhere.
    let free = common::rates_json(dir.path(), common::shared_checkpoint(), &[]);
    let free_k = soc_exponent(&free);
    assert!((free_k - 0.26).abs() > 0.1, "free k = {free_k}");
}

#[test]
fn a_soc_law_is_checked_and_needs_the_soc_input() {
    for (key, soc_input, expected) in [
        (
            "calendar_soc_exponent = 2.3",
            false,
            ["model.calendar_soc_exponent", "add soc to model.inputs"],
        ),
        (
            "calendar_soc_exponent = 0.0",
            true,
            [
                "model.calendar_soc_exponent",
                "remove soc from model.inputs",
            ],
        ),
        (
            "calendar_soc_exponent = -1.0",
            true,
            ["model.calendar_soc_exponent", "a positive growth"],
        ),
        (
            "calendar_soc_exponent = nan",
            true,
            ["model.calendar_soc_exponent", "a positive growth"],
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let config = config_with(dir.path(), key);
        if !soc_input {
            common::drop_input(&config, "soc");
        }
        common::assert_train_refused(dir.path(), &config, &expected);
    }
}
