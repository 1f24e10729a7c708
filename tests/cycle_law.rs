//! `v2g cycle-law`: the window term's depth law and the throughput law from cycle tests.

mod common;

use std::path::Path;

/// The shipped simulated cycle tests of the cells' generating cell model.
fn shipped() -> String {
    common::repo()
        .join("data/cycling/sim-cycle-nca-25c.csv")
        .display()
        .to_string()
}

#[test]
fn the_shipped_tests_give_the_generators_depth_law_in_text_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::v2g(dir.path(), &["cycle-law", "--tests", &shipped()]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let text = common::stdout(&out);
    // With the stored control's calendar loss taken off, the cycling loss of these tests
    // fits p = 0.679 and γ = 2.454 (validation/cycle_fit.py fits the generator's cycling
    // state alone to 0.683 and 2.405; its one-day response in the depth gives γ − 1 = 1.377).
    assert!(text.contains("p = 0.679"), "{text}");
    assert!(
        text.contains("[model] depth_law = { exponent = 2.45, depth_weight = κ }"),
        "{text}"
    );
    assert!(text.contains("[model] efc_exponent = -0.32"), "{text}");
    let out = common::v2g(dir.path(), &["cycle-law", "--tests", &shipped(), "--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    assert_eq!(json["checks"].as_u64(), Some(126));
    let law = &json["laws"][0];
    assert_eq!(law["celsius"].as_f64(), Some(25.0));
    assert_eq!(law["levels"].as_array().unwrap().len(), 6);
    let p = law["p"].as_f64().unwrap();
    let gamma = law["depth_exponent"].as_f64().unwrap();
    assert!((gamma - (1.0 + law["ln_f_slope"].as_f64().unwrap() / p)).abs() < 1e-12);
    assert!((gamma - 2.454).abs() < 5e-4, "γ = {gamma}");
    assert!((law["efc_exponent"].as_f64().unwrap() - (p - 1.0)).abs() < 1e-12);
    assert!(!text.contains("different powers"), "{text}");
    assert!(!text.contains("off its straight line"), "{text}");
}

/// A cycle-test table in `dir` with `text` as its content; returns its path.
fn table(dir: &Path, text: &str) -> String {
    let path = dir.join("cycles.csv");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// Checks of loss c·D^s·EFC^0.5 at depths 0.2 and 0.8.
fn exact(s: f64) -> String {
    let mut text = String::from("depth,efc,relative_capacity\n");
    for depth in [0.2_f64, 0.8] {
        text.push_str(&format!("{depth},0,1\n"));
        for efc in [100.0_f64, 400.0] {
            let loss = 1e-3 * depth.powf(s) * efc.sqrt();
            text.push_str(&format!("{depth},{efc},{}\n", 1.0 - loss));
        }
    }
    text
}

#[test]
fn a_wear_per_cycle_falling_with_depth_gives_no_depth_law() {
    let dir = tempfile::tempdir().unwrap();
    let path = table(dir.path(), &exact(-0.25));
    let out = common::v2g(dir.path(), &["cycle-law", "--tests", &path]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let printed = common::stdout(&out);
    assert!(
        printed.contains("γ = 1 + -0.250 / 0.500 = 0.500"),
        "{printed}"
    );
    assert!(printed.contains("γ < 1"), "{printed}");
    assert!(!printed.contains("depth_law ="), "{printed}");
    assert!(
        printed.contains("[model] efc_exponent = -0.50"),
        "{printed}"
    );
}

#[test]
fn a_bad_cycle_table_is_refused_naming_the_row_and_the_fix() {
    let good = exact(0.9);
    for (text, needles) in [
        (
            good.replace("depth,efc", "soc,efc"),
            vec!["unknown column `soc`", "depth, efc, relative_capacity"],
        ),
        (
            good.replacen("0.2,0,1", "0,0,1", 1),
            vec!["row 2", "`depth` = 0", "above 0 and at most 1"],
        ),
        (
            good.replacen("0.8,0,1", "80,0,1", 1),
            vec!["row 5", "`depth` = 80", "percent ÷ 100"],
        ),
        (
            good.replacen("0.2,0,1", "0.2,0,0.99", 1),
            vec!["row 2", "1 at 0 efc"],
        ),
        (
            good.replacen(",100,", ",-100,", 1),
            vec!["row 3", "`efc` = -100", "equivalent full cycles"],
        ),
        (
            good.replace("0.8,", "0.2,"),
            vec!["cannot fit", "1 depth level(s)", "two or more"],
        ),
        (
            good.replace(",400,", ",100,"),
            vec!["cannot fit", "one throughput only"],
        ),
        (
            with_control_losing_all(&good),
            vec!["row 3", "`calendar_loss`", "no cycling loss is left"],
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = table(dir.path(), &text);
        let out = common::v2g(dir.path(), &["cycle-law", "--tests", &path]);
        let mut expected = vec!["cycles.csv"];
        expected.extend(needles);
        common::assert_input_error(&out, &expected);
    }
}

/// `text` with a `calendar_loss` column equal to each check's whole loss.
fn with_control_losing_all(text: &str) -> String {
    let mut lines = text.lines();
    let mut out = format!("{},calendar_loss\n", lines.next().unwrap());
    for line in lines {
        let capacity: f64 = line.rsplit(',').next().unwrap().parse().unwrap();
        out.push_str(&format!("{line},{}\n", 1.0 - capacity));
    }
    out
}

#[test]
fn a_stored_controls_calendar_loss_is_taken_off_before_the_fit() {
    // Each check's loss is its cycling law plus the calendar loss 2e-3·efc^0.3 that the
    // stored control shows: taking the control off leaves the cycling law exactly.
    let mut text = String::from("depth,efc,relative_capacity,calendar_loss\n");
    for depth in [0.2_f64, 0.8] {
        text.push_str(&format!("{depth},0,1,0\n"));
        for efc in [100.0_f64, 400.0] {
            let cycling = 1e-3 * depth.powf(0.9) * efc.sqrt();
            let control = 2e-3 * efc.powf(0.3);
            text.push_str(&format!(
                "{depth},{efc},{},{control}\n",
                1.0 - cycling - control
            ));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = table(dir.path(), &text);
    let out = common::v2g(dir.path(), &["cycle-law", "--tests", &path, "--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    let law = &json["laws"][0];
    assert!((law["p"].as_f64().unwrap() - 0.5).abs() < 1e-9, "{law}");
    assert!(
        (law["ln_f_slope"].as_f64().unwrap() - 0.9).abs() < 1e-9,
        "{law}"
    );
    // Without the column the calendar loss is fitted as cycling: another law.
    let plain: String = text
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect();
    let path = table(dir.path(), &plain);
    let out = common::v2g(dir.path(), &["cycle-law", "--tests", &path, "--json"]);
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    let p = json["laws"][0]["p"].as_f64().unwrap();
    assert!((p - 0.5).abs() > 0.05, "p = {p}");
}

/// The cycling rate at ±0.5 C (their mean) of the shared checkpoint at `efc`, 25 °C.
fn cycling_rate(dir: &Path, efc: &str) -> f64 {
    let checkpoint = common::shared_checkpoint().to_str().unwrap().to_string();
    let out = common::v2g(
        dir,
        &[
            "rates",
            "--checkpoint",
            &checkpoint,
            "--age-days",
            "30",
            "--efc",
            efc,
            "--celsius",
            "25",
            "--json",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    let at = |c: f64| {
        json["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|row| (row["c_rate"].as_f64().unwrap() - c).abs() < 1e-9)
            .unwrap_or_else(|| panic!("a row at {c}"))["cycling_per_h"]
            .as_f64()
            .unwrap()
    };
    0.5 * (at(0.5) + at(-0.5))
}

#[test]
fn a_checkpoint_replays_the_tests_through_its_cycling_part() {
    let dir = tempfile::tempdir().unwrap();
    let checkpoint = common::shared_checkpoint().to_str().unwrap().to_string();
    let args = [
        "cycle-law",
        "--tests",
        &shipped(),
        "--checkpoint",
        &checkpoint,
        "--c-rate",
        "0.5",
    ];
    let out = common::v2g(dir.path(), &[&args[..], &["--json"]].concat());
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    let model = &json["model"];
    assert_eq!(model["c_rate"].as_f64(), Some(0.5));
    let levels = model["laws"][0]["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 6);
    // The test model has no window term, and its cycling part is a power law in throughput,
    // r = r₀·(1 + efc)^p′ at a C-rate: cycling at 0.5 C adds 0.25 EFC an hour, so N EFC
    // lose (2 / 0.5)·r₀·((1 + N)^(p′ + 1) − 1)/(p′ + 1) (hourly steps: within 0.1 %).
    let p_prime = model["power_laws"]["cycling_efc_exponent"]
        .as_f64()
        .unwrap();
    let r0 = cycling_rate(dir.path(), "0");
    for level in levels {
        let value = |key: &str| level[key].as_f64().unwrap();
        let n = value("clock");
        let exact = 4.0 * r0 * ((1.0 + n).powf(p_prime + 1.0) - 1.0) / (p_prime + 1.0);
        assert!(
            (value("model_loss") / exact - 1.0).abs() < 1e-3,
            "depth {}: {} against {exact}",
            value("level"),
            value("model_loss")
        );
        assert_eq!(value("ratio"), value("model_loss") / value("tests_loss"));
    }
    let text = common::stdout(&common::v2g(dir.path(), &args));
    assert!(
        text.contains("cycled as these tests from a fresh cell (its cycling part at 0.5 C, 25 °C)"),
        "{text}"
    );
    assert!(text.contains("6.0 EFC a day at 0.5 C"), "{text}");
    // A C-rate the tests cannot have run at, and a C-rate without a checkpoint.
    let out = common::v2g(dir.path(), &[&args[..5], &["--c-rate", "0"]].concat());
    common::assert_input_error(&out, &["c_rate (--c-rate) = 0", "per h", "e.g. 0.5"]);
    let out = common::v2g(
        dir.path(),
        &["cycle-law", "--tests", &shipped(), "--c-rate", "0.5"],
    );
    assert_eq!(out.status.code(), Some(2));
    let out = common::v2g(
        dir.path(),
        &[
            "cycle-law",
            "--tests",
            &shipped(),
            "--checkpoint",
            &checkpoint,
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        common::stderr(&out).contains("--c-rate"),
        "{}",
        common::stderr(&out)
    );
}
