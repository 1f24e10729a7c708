//! `v2g storage-law`: the calendar part's state-of-charge law from storage tests.

mod common;

use std::path::Path;

/// The shipped simulated storage tests of the cells' generating cell model.
fn shipped() -> String {
    common::repo()
        .join("data/storage/sim-storage-nca-25c.csv")
        .display()
        .to_string()
}

#[test]
fn the_shipped_tests_give_the_generators_law_in_text_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::v2g(dir.path(), &["storage-law", "--tests", &shipped()]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let text = common::stdout(&out);
    // validation/storage_fit.py fits the same tests to p = 0.507, k = 2.335.
    assert!(text.contains("p = 0.507"), "{text}");
    assert!(
        text.contains("[model] calendar_soc_exponent = 2.34"),
        "{text}"
    );
    assert!(text.contains("at 25 °C:"), "{text}");
    assert!(
        text.contains("[model] calendar_age_exponent = -0.493"),
        "{text}"
    );
    let out = common::v2g(
        dir.path(),
        &["storage-law", "--tests", &shipped(), "--json"],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    assert_eq!(json["checks"].as_u64(), Some(120));
    let law = &json["laws"][0];
    assert_eq!(law["celsius"].as_f64(), Some(25.0));
    assert_eq!(law["levels"].as_array().unwrap().len(), 6);
    let k = law["calendar_soc_exponent"].as_f64().unwrap();
    let ratio = law["ln_k_slope"].as_f64().unwrap() / law["p"].as_f64().unwrap();
    assert!((k - ratio).abs() < 1e-12);
    assert!((k - 2.335).abs() < 5e-4, "k = {k}");
    for level in law["levels"].as_array().unwrap() {
        let own = level["own_p"].as_f64().unwrap();
        assert!((own - 0.507).abs() < 5e-4, "own p {own}");
    }
    assert!(!text.contains("different powers of time"), "{text}");
}

#[test]
fn levels_ageing_with_different_powers_of_time_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("soc,days,relative_capacity\n");
    for (soc, p) in [(0.3, 0.4), (0.9, 0.6)] {
        for days in [30.0_f64, 300.0] {
            let loss = 1e-3 * days.powf(p);
            text.push_str(&format!("{soc},{days},{}\n", 1.0 - loss));
        }
    }
    let path = table(dir.path(), &text);
    let out = common::v2g(dir.path(), &["storage-law", "--tests", &path]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let printed = common::stdout(&out);
    assert!(
        printed.contains("different powers of time (0.400–0.600)"),
        "{printed}"
    );
}

#[test]
fn a_loss_that_accelerates_with_time_gives_no_age_law_to_hold() {
    let dir = tempfile::tempdir().unwrap();
    let text = common::accelerating_storage_tests();
    let path = table(dir.path(), &text);
    let out = common::v2g(dir.path(), &["storage-law", "--tests", &path]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let printed = common::stdout(&out);
    assert!(
        printed.contains("p = 1.500 is outside (0, 1]")
            && !printed.contains("[model] calendar_age_exponent"),
        "{printed}"
    );
}

/// A storage table in `dir` with `text` as its content; returns its path.
fn table(dir: &Path, text: &str) -> String {
    let path = dir.join("storage.csv");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn a_bad_storage_table_is_refused_naming_the_row_and_the_fix() {
    let good = "soc,days,relative_capacity\n0.2,0,1\n0.2,30,0.99\n0.2,90,0.985\n0.8,0,1\n0.8,30,0.98\n0.8,90,0.97\n";
    for (text, needles) in [
        (
            good.replace("soc,days", "cell,soc,days")
                .replace("\n0.", "\nx,0."),
            vec!["unknown column `cell`", "optionally celsius"],
        ),
        (
            "soc,days\n0.2,0\n0.2,30\n0.8,30\n".to_string(),
            vec!["no column `relative_capacity`"],
        ),
        (
            good.replace("0.8,30,0.98", "80,30,0.98"),
            vec!["row 6", "`soc` = 80", "percent ÷ 100"],
        ),
        (
            good.replace("0.2,30,0.99", "0.2,30,2.9"),
            vec!["row 3", "`relative_capacity` = 2.9", "amp-hours"],
        ),
        (
            good.replace("0.2,0,1", "0.2,0,0.98"),
            vec!["row 2", "1 at day 0"],
        ),
        (
            good.replace("0.2,90,0.985", "0.2,ninety,0.985"),
            vec!["row 4", "`days` = \"ninety\"", "must be a number"],
        ),
        (
            good.replace("0.8,", "0.2,"),
            vec!["cannot fit", "two or more"],
        ),
        (
            good.replace(",90,", ",30,"),
            vec!["cannot fit", "one storage time only"],
        ),
        ("soc,days,relative_capacity\n".to_string(), vec!["no rows"]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = table(dir.path(), &text);
        let out = common::v2g(dir.path(), &["storage-law", "--tests", &path]);
        let mut expected = vec!["storage.csv"];
        expected.extend(needles);
        common::assert_input_error(&out, &expected);
    }
    let dir = tempfile::tempdir().unwrap();
    let out = common::v2g(dir.path(), &["storage-law", "--tests", "missing.csv"]);
    common::assert_input_error(&out, &["missing.csv", "file not found"]);
}

/// `v2g rates --json` of the shared checkpoint at `age` days, 25 °C, efc 0 and `soc`: the
/// calendar rate at rest, per h.
fn calendar_rate(dir: &Path, age: &str, soc: &str) -> f64 {
    let args = [
        "--age-days",
        age,
        "--efc",
        "0",
        "--celsius",
        "25",
        // A storage test's cell has lived at its storage temperature.
        "--history-celsius",
        "25",
        "--soc",
        soc,
        "--json",
    ];
    let out = common::v2g(
        dir,
        &[
            &[
                "rates",
                "--checkpoint",
                common::shared_checkpoint().to_str().unwrap(),
                "--out",
            ],
            &[dir.to_str().unwrap()][..],
            &args[..],
        ]
        .concat(),
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|row| row["c_rate"].as_f64() == Some(0.0))
        .unwrap()["calendar_per_h"]
        .as_f64()
        .unwrap()
}

#[test]
fn a_checkpoint_replays_the_tests_through_its_calendar_part() {
    let dir = tempfile::tempdir().unwrap();
    let checkpoint = common::shared_checkpoint().to_str().unwrap().to_string();
    let out = common::v2g(
        dir.path(),
        &[
            "storage-law",
            "--tests",
            &shipped(),
            "--checkpoint",
            &checkpoint,
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    let model = &json["model"];
    assert_eq!(model["laws"][0]["celsius"].as_f64(), Some(25.0));
    let levels = model["laws"][0]["levels"].as_array().unwrap();
    let fitted = json["laws"][0]["levels"].as_array().unwrap();
    assert_eq!(levels.len(), fitted.len());
    for (level, fit) in levels.iter().zip(fitted) {
        let value = |key: &str| level[key].as_f64().unwrap();
        assert_eq!(level["level"], fit["soc"]);
        assert_eq!(level["tests_loss"], fit["last_loss"]);
        assert_eq!(value("ratio"), value("model_loss") / value("tests_loss"));
        // The calendar part is a power law in age, r = r₀·(1 + age)^a, so a fresh cell
        // stored t days loses 24·r₀·((1 + t)^(a + 1) − 1)/(a + 1) (hourly steps: within 0.1 %).
        let a = model["power_laws"]["calendar_age_exponent"]
            .as_f64()
            .unwrap();
        let soc = fit["soc"].to_string();
        let r0 = calendar_rate(dir.path(), "0", &soc);
        let t = value("clock");
        let exact = 24.0 * r0 * ((1.0 + t).powf(a + 1.0) - 1.0) / (a + 1.0);
        assert!(
            (value("model_loss") / exact - 1.0).abs() < 1e-3,
            "soc {soc}: {} against {exact}",
            value("model_loss")
        );
    }
    assert!(
        model["power_laws"]["calendar_soc_exponent"]
            .as_f64()
            .is_some()
    );
    // The text names the replay and the tests' k beside the model's.
    let out = common::v2g(
        dir.path(),
        &[
            "storage-law",
            "--tests",
            &shipped(),
            "--checkpoint",
            &checkpoint,
        ],
    );
    let text = common::stdout(&out);
    assert!(
        text.contains("stored as these tests from a fresh cell (its calendar part at 25 °C)"),
        "{text}"
    );
    assert!(text.contains("these tests' k = 2.335"), "{text}");
}

#[test]
fn a_replay_needs_one_temperature_and_a_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let checkpoint = common::shared_checkpoint().to_str().unwrap().to_string();
    let out = common::v2g(
        dir.path(),
        &[
            "storage-law",
            "--tests",
            &shipped(),
            "--checkpoint",
            &checkpoint,
            "--celsius",
            "30",
        ],
    );
    common::assert_input_error(
        &out,
        &[
            "sim-storage-nca-25c.csv",
            "celsius (--celsius) = 30",
            "drop it",
        ],
    );
    let path = table(
        dir.path(),
        "soc,days,relative_capacity\n0.2,0,1\n0.2,30,0.99\n0.2,90,0.985\n0.8,0,1\n0.8,30,0.98\n0.8,90,0.97\n",
    );
    let out = common::v2g(
        dir.path(),
        &["storage-law", "--tests", &path, "--checkpoint", &checkpoint],
    );
    common::assert_input_error(&out, &["storage.csv", "no celsius column", "e.g. 25"]);
    let out = common::v2g(
        dir.path(),
        &[
            "storage-law",
            "--tests",
            &path,
            "--checkpoint",
            &checkpoint,
            "--celsius",
            "25",
        ],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    // --celsius alone changes nothing: refused.
    let out = common::v2g(
        dir.path(),
        &["storage-law", "--tests", &path, "--celsius", "25"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        common::stderr(&out).contains("--checkpoint"),
        "{}",
        common::stderr(&out)
    );
}
