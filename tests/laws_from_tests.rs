//! `[laws]`: training fits the laws of the cell's storage and cycle-ageing tests and holds
//! them, as `v2g storage-law` and `v2g cycle-law` fit them.

mod common;

use std::path::{Path, PathBuf};

fn shipped(table: &str) -> String {
    common::repo().join(table).display().to_string()
}

const STORAGE: &str = "data/storage/sim-storage-nca-25c.csv";
const CYCLES: &str = "data/cycling/sim-cycle-nca-25c.csv";

/// The test config with `model` (TOML lines) after its inputs and `laws` as its `[laws]`.
fn config_with(dir: &Path, model: &str, laws: &str) -> PathBuf {
    let config = common::test_config(dir);
    let text = std::fs::read_to_string(&config).unwrap();
    let inputs = "\"soc\", \"c_rate\"]";
    assert!(text.contains(inputs), "the test config lists its inputs");
    let text = text.replace(inputs, &format!("{inputs}\n{model}"));
    std::fs::write(&config, format!("{text}\n[laws]\n{laws}\n")).unwrap();
    config
}

/// The inputs line of a window-term model.
const DEPTH_INPUTS: &str =
    "inputs = [\"age_days\", \"temperature_c\", \"efc\", \"soc\", \"depth\", \"c_rate\"]";

/// Replaces the line of `config` that starts with `start` by `line`.
fn set_line(config: &Path, start: &str, line: &str) {
    let text = std::fs::read_to_string(config).unwrap();
    let old = text
        .lines()
        .find(|l| l.starts_with(start))
        .unwrap_or_else(|| panic!("no line starts with {start:?}"))
        .to_string();
    std::fs::write(config, text.replace(&old, line)).unwrap();
}

fn law_json(dir: &Path, command: &str, table: &str) -> serde_json::Value {
    let out = common::v2g(dir, &[command, "--tests", table, "--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    serde_json::from_str(&common::stdout(&out)).unwrap()
}

#[test]
fn training_holds_the_laws_the_tests_fit_and_says_where_they_come_from() {
    let dir = tempfile::tempdir().unwrap();
    let laws = format!(
        "storage_tests = {:?}\ncycle_tests = {:?}",
        shipped(STORAGE),
        shipped(CYCLES)
    );
    let config = config_with(dir.path(), "", &laws);
    let printed = common::train_quiet(dir.path(), &config);
    assert!(
        printed.contains(&format!(
            "calendar part ∝ e^(2.335·soc): held (laws.storage_tests: {})",
            shipped(STORAGE)
        )),
        "{printed}"
    );
    assert!(
        printed.contains(&format!(
            "calendar part ∝ (1 + age)^(-0.493): held (laws.storage_tests: {})",
            shipped(STORAGE)
        )),
        "{printed}"
    );
    assert!(
        printed.contains(&format!(
            "cycling part ∝ (1 + efc)^(-0.321): held (laws.cycle_tests: {})",
            shipped(CYCLES)
        )),
        "{printed}"
    );
    // Without depth among the inputs the cycle tests hold the throughput law only.
    assert!(!printed.contains("depth law"), "{printed}");

    // Held at the fits' full precision: what the two commands report.
    let storage = law_json(dir.path(), "storage-law", &shipped(STORAGE));
    let k = storage["laws"][0]["calendar_soc_exponent"]
        .as_f64()
        .unwrap();
    let age_exponent = storage["laws"][0]["calendar_age_exponent"]
        .as_f64()
        .unwrap();
    assert_eq!(
        age_exponent,
        storage["laws"][0]["p"].as_f64().unwrap() - 1.0
    );
    let p_prime = law_json(dir.path(), "cycle-law", &shipped(CYCLES))["laws"][0]["efc_exponent"]
        .as_f64()
        .unwrap();
    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("ckpt/metrics.json")).unwrap(),
    )
    .unwrap();
    let held = metrics["held_from_tests"].as_array().unwrap();
    let value = |key: &str| {
        held.iter()
            .find(|l| l["key"] == key)
            .unwrap_or_else(|| panic!("{key} held: {held:?}"))["value"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(held.len(), 3, "{held:?}");
    assert_eq!(value("calendar_soc_exponent"), k);
    assert_eq!(value("calendar_age_exponent"), age_exponent);
    assert_eq!(value("efc_exponent"), p_prime);
    // The checkpoint's configuration holds the values, so it loads without the tables.
    let stored = std::fs::read_to_string(dir.path().join("ckpt/config.toml")).unwrap();
    assert!(!stored.contains("[laws]"), "{stored}");
    assert!(
        stored.contains(&format!("calendar_soc_exponent = {k}")),
        "{stored}"
    );
    assert!(
        stored.contains(&format!("efc_exponent = {p_prime}")),
        "{stored}"
    );
    assert!(
        stored.contains(&format!("calendar_age_exponent = {age_exponent}")),
        "{stored}"
    );
    let rates = common::rates_json(dir.path(), &dir.path().join("ckpt"), &[]);
    let laws = &rates["power_laws"];
    assert!((laws["calendar_soc_exponent"].as_f64().unwrap() - k).abs() < 1e-4);
    assert!((laws["calendar_age_exponent"].as_f64().unwrap() - age_exponent).abs() < 1e-4);
    assert!((laws["cycling_efc_exponent"].as_f64().unwrap() - p_prime).abs() < 1e-4);
}

/// Cycle tests over C-rates whose wear per EFC does not depend on the rate (m = 0).
const FLAT_RATES: &str = "c_rate,efc,relative_capacity\n0.5,0,1\n0.5,100,0.99\n0.5,400,0.98\n2,0,1\n2,100,0.99\n2,400,0.98\n";
/// The same with the wear growing with the rate (m = ln 2 / ln 4 / p ≈ 1).
const GROWING_RATES: &str = "c_rate,efc,relative_capacity\n0.5,0,1\n0.5,100,0.99\n0.5,400,0.98\n2,0,1\n2,100,0.98\n2,400,0.96\n";

#[test]
fn flat_rate_tests_hold_the_cycling_wear_per_charge_at_any_c_rate() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("rates.csv");
    std::fs::write(&table, FLAT_RATES).unwrap();
    let fit = law_json(dir.path(), "rate-law", table.to_str().unwrap());
    let m = fit["laws"][0]["rate_exponent"].as_f64().unwrap();
    assert!(m.abs() < 1e-12, "{fit}");

    let config = config_with(dir.path(), "", &format!("rate_tests = {table:?}"));
    let printed = common::train_quiet(dir.path(), &config);
    assert!(
        printed.contains("cycling part's rate shape: flat")
            && printed.contains(&format!("held (laws.rate_tests: {}", table.display())),
        "{printed}"
    );
    let stored = std::fs::read_to_string(dir.path().join("ckpt/config.toml")).unwrap();
    assert!(stored.contains("flat_rate_law = true"), "{stored}");
    // The rate terms' cycling is the throughput term alone: r_cyc ∝ √(c² + δ²) − δ.
    let rates = common::rates_json(dir.path(), &dir.path().join("ckpt"), &[]);
    let per_hinge: Vec<f64> = rates["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["c_rate"].as_f64().unwrap().abs() >= 0.1)
        .map(|r| {
            let c = r["c_rate"].as_f64().unwrap();
            let delta = v2g::model::fade_net::THROUGHPUT_SMOOTHING;
            r["cycling_per_h"].as_f64().unwrap() / ((c * c + delta * delta).sqrt() - delta)
        })
        .collect();
    let (low, high) = per_hinge
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(low > 0.0 && high / low - 1.0 < 1e-9, "{per_hinge:?}");
}

/// A cycle-test table whose wear per EFC does not depend on the depth (γ = 1).
const FLAT_CYCLES: &str = "depth,efc,relative_capacity\n0.2,0,1\n0.2,100,0.99\n0.2,400,0.98\n0.8,0,1\n0.8,100,0.99\n0.8,400,0.98\n";
/// Storage tests whose loss falls with the state of charge (k < 0).
const FALLING_STORAGE: &str = "soc,days,relative_capacity\n0.2,0,1\n0.2,30,0.98\n0.2,90,0.97\n0.8,0,1\n0.8,30,0.99\n0.8,90,0.985\n";

#[test]
fn laws_a_model_cannot_hold_or_keys_that_change_nothing_are_refused_before_training() {
    let storage = format!("storage_tests = {:?}", shipped(STORAGE));
    let cycles = format!("cycle_tests = {:?}", shipped(CYCLES));
    for (model, laws, table, needles) in [
        (
            "calendar_soc_exponent = 2.3",
            storage.clone(),
            None,
            vec![
                "`model.calendar_soc_exponent` = 2.3",
                "laws.storage_tests",
                "remove one of the two",
            ],
        ),
        (
            "calendar_age_exponent = -0.5",
            storage.clone(),
            None,
            vec![
                "`model.calendar_age_exponent` = -0.5",
                "sets it from the tests' power of time",
                "remove one of the two",
            ],
        ),
        (
            "calendar_age_exponent = 0.2",
            String::new(),
            None,
            vec!["`model.calendar_age_exponent` = 0.2", "in (-1, 0]"],
        ),
        (
            "efc_exponent = -0.3",
            cycles.clone(),
            None,
            vec!["`model.efc_exponent` = -0.3", "remove one of the two"],
        ),
        (
            "",
            "depth_weight = 3.6".to_string(),
            None,
            vec!["`laws.depth_weight` = 3.6", "remove the key"],
        ),
        (
            "cycling_per_kelvin = 0.9",
            String::new(),
            None,
            vec!["`model.cycling_per_kelvin` = 0.9", "within ±0.5"],
        ),
        (
            "calendar_per_kelvin = -0.1",
            String::new(),
            None,
            vec!["`model.calendar_per_kelvin` = -0.1", "in [0, 0.5]"],
        ),
        (
            "calendar_per_kelvin = 0.04",
            storage.clone(),
            None,
            vec![
                "`model.calendar_per_kelvin` = 0.04",
                "sets it where its tests span several temperatures",
            ],
        ),
        (
            DEPTH_INPUTS,
            format!("{cycles}\ndepth_weight = -1"),
            None,
            vec!["`laws.depth_weight` = -1", "positive weight"],
        ),
        (
            "",
            format!("{storage}\nsoc_tests = \"x.csv\""),
            None,
            vec!["unknown field `soc_tests`"],
        ),
        (
            "",
            "storage_tests = \"missing.csv\"".to_string(),
            None,
            vec!["laws.storage_tests: missing.csv", "file not found"],
        ),
        (
            DEPTH_INPUTS,
            "cycle_tests = \"TABLE\"\ndepth_weight = 3.6".to_string(),
            Some(FLAT_CYCLES),
            vec![
                "laws.cycle_tests",
                "γ = 1.000",
                "does not grow with the depth",
                "remove depth from model.inputs",
            ],
        ),
        (
            "",
            "rate_tests = \"TABLE\"".to_string(),
            Some(GROWING_RATES),
            vec![
                "laws.rate_tests",
                "grows with the C-rate",
                "remove laws.rate_tests",
            ],
        ),
        (
            "flat_rate_law = true",
            "rate_tests = \"TABLE\"".to_string(),
            Some(FLAT_RATES),
            vec!["`model.flat_rate_law` = true", "remove one of the two"],
        ),
        (
            "",
            "storage_tests = \"TABLE\"".to_string(),
            Some(FALLING_STORAGE),
            vec![
                "laws.storage_tests",
                "≤ 0",
                "remove laws.storage_tests and soc",
            ],
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let laws = match table {
            Some(text) => {
                let path = dir.path().join("tests.csv");
                std::fs::write(&path, text).unwrap();
                laws.replace("TABLE", path.to_str().unwrap())
            }
            None => laws,
        };
        // The depth inputs replace the test config's inputs line.
        let config = if model == DEPTH_INPUTS {
            let config = config_with(dir.path(), "", &laws);
            set_line(&config, "inputs = ", DEPTH_INPUTS);
            config
        } else {
            config_with(dir.path(), model, &laws)
        };
        common::assert_train_refused(dir.path(), &config, &needles);
    }
}

/// Windows of a cycle down by D and back, and of charging by D alone, at depths 0.1–0.6.
fn one_cycle_a_day_and_a_charge_only_day() -> v2g::data::windows::WindowTable {
    let depths = [0.1, 0.2, 0.4, 0.6];
    let n = 2 * depths.len();
    v2g::data::windows::WindowTable {
        interval: vec![0; n],
        age_days: vec![0.0; n],
        temperature_c: vec![25.0; n],
        efc: vec![0.0; n],
        depth: depths.iter().flat_map(|&d| [d, d]).collect(),
        moved: depths.iter().flat_map(|&d| [2.0 * d, d]).collect(),
    }
}

#[test]
fn the_shipped_training_configurations_are_valid_and_the_default_holds_its_tests_laws() {
    let configs = common::repo().join("configs");
    let mut checked = 0;
    for entry in std::fs::read_dir(&configs).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        if !(name.starts_with("picnn") && name.ends_with(".toml")) {
            continue;
        }
        let config = v2g::config::TrainConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        // The tables' paths are relative to the repository root, where cargo runs tests.
        // The default configuration fits κ to its training windows: a stand-in for them.
        let days = one_cycle_a_day_and_a_charge_only_day();
        let v2g::training::cell_tests::LawsOfTests {
            config: resolved,
            held,
            depth_weight_fit,
        } = v2g::training::cell_tests::fit_tables(&config)
            .and_then(|tables| tables.hold(&[&days]))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(depth_weight_fit.is_some(), name == "picnn.toml", "{name}");
        if name == "picnn.toml" {
            let keys: Vec<&str> = held.iter().map(|l| l.key.as_str()).collect();
            assert_eq!(
                keys,
                [
                    "calendar_soc_exponent",
                    "calendar_age_exponent",
                    "calendar_per_kelvin",
                    "depth_law.exponent",
                    "depth_law.depth_weight",
                    "efc_exponent"
                ]
            );
            let law = resolved.model.depth_law.unwrap();
            assert!((law.exponent - 2.454).abs() < 5e-4, "{law:?}");
            assert_eq!(law.depth_weight, depth_weight_fit.unwrap().depth_weight);
            // The one concern: the storage tests' soc law differs between their
            // temperatures (the generator's is k ∝ 1/T), of which the model holds the mean.
            let concerns: Vec<&String> = held.iter().flat_map(|l| &l.concerns).collect();
            assert!(
                concerns.iter().all(|c| c.contains("differ in k")),
                "{concerns:?}"
            );
        } else {
            assert!(held.is_empty(), "{name}: {held:?}");
        }
        checked += 1;
    }
    assert!(checked >= 5, "{checked} configurations");
}

#[test]
fn storage_tests_whose_loss_accelerates_leave_the_age_law_to_training_and_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("storage.csv");
    std::fs::write(&table, common::accelerating_storage_tests()).unwrap();
    let config = config_with(dir.path(), "", &format!("storage_tests = {table:?}"));
    let config = v2g::config::TrainConfig::load(&config).unwrap();
    let laws = v2g::training::cell_tests::fit_tables(&config)
        .and_then(|tables| tables.hold(&[]))
        .unwrap();
    let keys: Vec<&str> = laws.held.iter().map(|l| l.key.as_str()).collect();
    assert_eq!(keys, ["calendar_soc_exponent"]);
    assert_eq!(laws.config.model.calendar_age_exponent, None);
    assert!(
        laws.held[0]
            .concerns
            .iter()
            .any(|c| c.starts_with("p = 1.500") && c.ends_with("is left to training")),
        "{:?}",
        laws.held[0].concerns
    );
}

#[test]
fn without_a_depth_weight_training_fits_it_to_the_tests_law_over_the_training_windows() {
    let dir = tempfile::tempdir().unwrap();
    let config = config_with(
        dir.path(),
        "",
        &format!("cycle_tests = {:?}", shipped(CYCLES)),
    );
    set_line(&config, "inputs = ", DEPTH_INPUTS);
    let printed = common::train_quiet(dir.path(), &config);
    assert!(
        printed.contains("window term's depth weight: κ ")
            && printed.contains("fitted so that the term follows that law"),
        "{printed}"
    );

    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("ckpt/metrics.json")).unwrap(),
    )
    .unwrap();
    let kappa = metrics["depth_weight_fit"]["depth_weight"]
        .as_f64()
        .unwrap();
    let held = metrics["held_from_tests"].as_array().unwrap();
    let value = |key: &str| {
        held.iter().find(|l| l["key"] == key).unwrap()["value"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(value("depth_law.depth_weight"), kappa);
    // The checkpoint holds it, so it loads and schedules without the tables.
    let stored = v2g::config::TrainConfig::load(&dir.path().join("ckpt/config.toml")).unwrap();
    assert_eq!(stored.model.depth_law.unwrap().depth_weight, kappa);

    // It is the fit of the tests' exponent over these training cells' windows.
    let written = v2g::config::TrainConfig::load(&config).unwrap();
    let cells = v2g::data::prepare::load_all(
        &written.data.processed,
        &written.data.train,
        written.data.binning(),
    )
    .unwrap();
    let windows: Vec<_> = cells.iter().map(|c| &c.windows).collect();
    let again =
        v2g::training::depth_weight::fit_depth_weight(value("depth_law.exponent"), &windows)
            .unwrap();
    assert_eq!(again.depth_weight, kappa);
    let (low, high) = v2g::training::depth_weight::DEPTH_WEIGHT_RANGE;
    assert!(
        low < kappa && kappa < high,
        "κ {kappa} at the end of its range"
    );
}

/// A shipped table at 25 °C and copies at 15 and 35 °C whose loss (less the control's
/// calendar loss, in a cycle table) is e^(a·(T − 25)) times as large.
fn at_three_temperatures(table: &str, a: f64) -> String {
    let text = std::fs::read_to_string(shipped(table)).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let columns: Vec<&str> = header.split(',').collect();
    let at = |name: &str| columns.iter().position(|c| *c == name);
    let (capacity, calendar, celsius) = (
        at("relative_capacity").unwrap(),
        at("calendar_loss"),
        at("celsius").unwrap(),
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let mut out = format!("{header}\n");
    for t in [15.0, 25.0, 35.0] {
        let factor = f64::exp(a * (t - 25.0));
        for row in &rows {
            let loss = 1.0 - row[capacity].parse::<f64>().unwrap();
            let control = calendar.map_or(0.0, |c| row[c].parse().unwrap());
            let mut row = row.clone();
            row[capacity] = (1.0 - control - (loss - control) * factor).to_string();
            row[celsius] = t.to_string();
            out.push_str(&format!("{}\n", row.join(",")));
        }
    }
    out
}

#[test]
fn tests_at_several_temperatures_hold_each_rates_growth_with_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: String| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let storage = write("storage.csv", at_three_temperatures(STORAGE, 0.03));
    let cycles = write("cycles.csv", at_three_temperatures(CYCLES, -0.02));
    // ln K and ln F shift by 0.03 and −0.02 per K; the rates at a given state by that ÷ p.
    let across = |command: &str, table: &str, key: &str, shift: f64| {
        let fit = law_json(dir.path(), command, table);
        let across = &fit["across_temperatures"];
        let per_kelvin = across[key].as_f64().unwrap();
        let p = across["p"].as_f64().unwrap();
        assert!((per_kelvin * p - shift).abs() < 1e-3, "{across}");
        let text = common::stdout(&common::v2g(dir.path(), &[command, "--tests", table]));
        assert!(text.contains(&format!("{key} = ")), "{text}");
        per_kelvin
    };
    let q = across("storage-law", &storage, "calendar_per_kelvin", 0.03);
    let c = across("cycle-law", &cycles, "cycling_per_kelvin", -0.02);

    let laws = format!("storage_tests = {storage:?}\ncycle_tests = {cycles:?}");
    let config = config_with(dir.path(), "", &laws);
    let printed = common::train_quiet(dir.path(), &config);
    for (part, value, key, table) in [
        ("calendar", q, "storage_tests", &storage),
        ("cycling", c, "cycle_tests", &cycles),
    ] {
        let line = format!(
            "{part} part ∝ e^({value:.4}·T), ×{:.2} per 10 K: held (laws.{key}: {table})",
            (10.0 * value).exp()
        );
        assert!(printed.contains(&line), "{line}\n{printed}");
    }
    let stored = v2g::config::TrainConfig::load(&dir.path().join("ckpt/config.toml")).unwrap();
    assert_eq!(stored.model.calendar_per_kelvin, Some(q));
    assert_eq!(stored.model.cycling_per_kelvin, Some(c));
    // Each part at a given C-rate and state grows by e^(slope·ΔT) from 15 to 25 °C.
    let checkpoint = dir.path().join("ckpt");
    let parts_at = |celsius: &str| {
        // One history for both, so that the calendar part moves with T alone.
        let rates = common::rates_json_at(
            dir.path(),
            &checkpoint,
            celsius,
            &["--history-celsius", "20"],
        );
        let laws = &rates["power_laws"];
        assert!((laws["calendar_per_kelvin"].as_f64().unwrap() - q).abs() < 1e-9);
        assert!((laws["cycling_per_kelvin"].as_f64().unwrap() - c).abs() < 1e-9);
        let row = rates["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| (r["c_rate"].as_f64().unwrap() - 0.5).abs() < 1e-9)
            .unwrap()
            .clone();
        let value = |key: &str| row[key].as_f64().unwrap();
        (value("calendar_per_h"), value("cycling_per_h"))
    };
    let ((calendar_15, cycling_15), (calendar_25, cycling_25)) = (parts_at("15"), parts_at("25"));
    for (ratio, slope) in [(calendar_25 / calendar_15, q), (cycling_25 / cycling_15, c)] {
        assert!(
            (ratio / (10.0 * slope).exp() - 1.0).abs() < 1e-6,
            "ratio {ratio} for {slope}"
        );
    }
}

#[test]
fn a_tables_error_comes_before_any_cell_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("tests.csv");
    std::fs::write(&table, FALLING_STORAGE).unwrap();
    let config = config_with(
        dir.path(),
        "",
        &format!("storage_tests = {:?}", table.display().to_string()),
    );
    let absent = dir.path().join("absent.mat");
    set_line(
        &config,
        "train = ",
        &format!("train = [{:?}]", absent.display().to_string()),
    );
    common::assert_train_refused(dir.path(), &config, &["laws.storage_tests", "≤ 0"]);
}
