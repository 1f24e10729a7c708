//! The window term (the `depth` input): trained, priced and certified like the rest of J.

mod common;

use std::path::{Path, PathBuf};

use v2g::checkpoint::load_model;
use v2g::schedule::certify::{Method, solve};
use v2g::schedule::session::Session;
use v2g::schedule::{Algorithm, Scheduler};

/// A checkpoint with the window term, trained once per test binary (the test config with
/// `depth` among the inputs).
fn depth_checkpoint() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let config = common::test_config(&dir);
        let text = std::fs::read_to_string(&config).unwrap();
        let with_depth = text.replace("\"soc\", \"c_rate\"", "\"soc\", \"depth\", \"c_rate\"");
        assert_ne!(text, with_depth, "the test config lists its inputs");
        std::fs::write(&config, with_depth).unwrap();
        common::train_quiet(&dir, &config);
        dir.join("ckpt")
    })
}

#[test]
fn the_cone_program_certifies_both_algorithms_with_the_window_term() {
    let dir = tempfile::tempdir().unwrap();
    let session_path = common::session_with(dir.path(), "", "");
    let (model, device) = load_model(depth_checkpoint()).unwrap();
    for (algorithm, tolerance) in [(Algorithm::Newton, 1e-6), (Algorithm::Fista, 1e-4)] {
        let scheduler = Scheduler::new(&model, device.clone())
            .unwrap()
            .with_algorithm(algorithm);
        for rho in [0.0, 0.5, 1.0] {
            let session = Session::load(&session_path).unwrap().with_rho(rho).unwrap();
            let report = solve(&scheduler, &session, "session.toml", Method::Both).unwrap();
            let gap = report.gap_rel.unwrap();
            let diff = report.pgd_vs_conic_rel.unwrap();
            assert!(gap <= 1e-5, "ρ = {rho}: relative gap {gap}");
            assert!(
                diff.abs() <= tolerance,
                "ρ = {rho}, {algorithm:?} vs conic {diff}"
            );
            assert!(report.schedule.converged, "ρ = {rho}, {algorithm:?}");
        }
    }
}

#[test]
fn degradation_prices_the_window_fade_which_grows_with_cycling() {
    let dir = tempfile::tempdir().unwrap();
    let session = common::session_with(dir.path(), "", "");
    let checkpoint = depth_checkpoint().to_str().unwrap();
    let run = |rho: &str| -> serde_json::Value {
        let out = common::v2g(
            dir.path(),
            &[
                "schedule",
                "--checkpoint",
                checkpoint,
                "--session",
                session.to_str().unwrap(),
                "--rho",
                rho,
                "--json",
            ],
        );
        assert!(out.status.success(), "{}", common::stderr(&out));
        serde_json::from_str(&common::stdout(&out)).unwrap()
    };
    let sum = |v: &serde_json::Value| -> f64 {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .sum()
    };
    let (calm, v2g) = (run("0"), run("1"));
    let file = &Session::load(&session).unwrap().file;
    for report in [&calm, &v2g] {
        // θ2 is γ × the capacity when new (capacity_kwh ÷ the state of health) × the fade.
        let price = file.gamma_eur_per_kwh * file.capacity_kwh
            / report["state_of_health"].as_f64().unwrap();
        // One 24-h window for the default day; θ2 prices the rate fade and the window fade.
        assert_eq!(report["depth_fade"].as_array().unwrap().len(), 1);
        assert!(sum(&report["depth_fade"]) > 0.0);
        let fade = sum(&report["fade"]) + sum(&report["depth_fade"]);
        let priced = report["degradation_cost_eur"].as_f64().unwrap();
        assert!(
            (price * fade - priced).abs() <= 1e-9 * priced,
            "{priced} vs {}",
            price * fade
        );
    }
    // V2G cycles deeper and moves more charge than charging to e_des: a larger window fade.
    assert!(sum(&v2g["depth"]) > sum(&calm["depth"]));
    assert!(sum(&v2g["depth_fade"]) > sum(&calm["depth_fade"]));
}

#[test]
fn rates_lists_the_window_fade_growing_with_depth_and_only_for_such_a_model() {
    let dir = tempfile::tempdir().unwrap();
    let args = |checkpoint: &Path| common::rates_json(dir.path(), checkpoint, &[]);
    let depths = args(depth_checkpoint())["depths"]
        .as_array()
        .unwrap()
        .clone();
    assert!(depths.len() >= 5);
    let fades: Vec<f64> = depths
        .iter()
        .map(|d| d["depth_fade"].as_f64().unwrap())
        .collect();
    assert!(
        fades[0] > 0.0 && fades.windows(2).all(|w| w[1] > w[0]),
        "{fades:?}"
    );
    assert!(
        args(common::shared_checkpoint())["depths"]
            .as_array()
            .unwrap()
            .is_empty()
    );
}

#[test]
fn a_held_throughput_law_needs_the_throughput_input() {
    let dir = tempfile::tempdir().unwrap();
    let config = common::test_config(dir.path());
    let text = std::fs::read_to_string(&config).unwrap();
    let broken = text.replace(
        "\"efc\", \"history_temperature_c\", \"soc\", \"c_rate\"]",
        "\"soc\", \"c_rate\"]\nefc_exponent = -0.3",
    );
    assert_ne!(text, broken, "the test config lists its inputs");
    std::fs::write(&config, broken).unwrap();
    common::assert_train_refused(
        dir.path(),
        &config,
        &["model.efc_exponent", "add efc to model.inputs"],
    );
}

#[test]
fn the_window_term_needs_the_throughput_input() {
    let dir = tempfile::tempdir().unwrap();
    let config = common::test_config(dir.path());
    let text = std::fs::read_to_string(&config).unwrap();
    let broken = text.replace(
        "\"efc\", \"history_temperature_c\", \"soc\", \"c_rate\"",
        "\"soc\", \"depth\", \"c_rate\"",
    );
    std::fs::write(&config, broken).unwrap();
    common::assert_train_refused(dir.path(), &config, &["model.inputs", "add efc"]);
}

/// The test config with the window term and `law` (TOML) after its inputs.
fn config_with_depth_law(dir: &Path, law: &str) -> PathBuf {
    let config = common::test_config(dir);
    let text = std::fs::read_to_string(&config).unwrap();
    let inputs_end = text
        .find("\"c_rate\"]")
        .expect("the test config lists its inputs")
        + 9;
    let with_law = format!(
        "{}\ndepth_law = {law}{}",
        &text[..inputs_end],
        &text[inputs_end..]
    )
    .replace("\"soc\", \"c_rate\"", "\"soc\", \"depth\", \"c_rate\"");
    std::fs::write(&config, with_law).unwrap();
    config
}

#[test]
fn a_held_depth_law_is_what_training_ends_with_and_what_export_reports() {
    let dir = tempfile::tempdir().unwrap();
    let config = config_with_depth_law(
        dir.path(),
        "{ exponent = 2.432, depth_weight = 3.568 }\nefc_exponent = -0.3",
    );
    let trained = common::train_quiet(dir.path(), &config);
    assert!(
        trained.contains("cycling part ∝ (1 + efc)^(-0.300): held (model.efc_exponent)"),
        "{trained}"
    );
    // The soc law is still trained, and the line says that capacities hardly set it.
    assert!(
        trained.contains("·soc): trained (capacity records barely move it from where training starts; storage tests can hold it: v2g storage-law, model.calendar_soc_exponent)"),
        "{trained}"
    );
    let weights = |checkpoint: &Path| -> serde_json::Value {
        let path = dir.path().join("weights.json");
        let out = common::v2g(
            dir.path(),
            &[
                "export",
                "--checkpoint",
                checkpoint.to_str().unwrap(),
                "--out",
                path.to_str().unwrap(),
            ],
        );
        assert!(out.status.success(), "{}", common::stderr(&out));
        let text = std::fs::read_to_string(&path).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()["depth"].clone()
    };
    let held = weights(&dir.path().join("ckpt"));
    // Held in f32 parameters: within their rounding of the configured values.
    let gamma = held["gamma"].as_f64().unwrap();
    let kappa = held["kappa"].as_f64().unwrap();
    assert!((gamma - 2.432).abs() < 1e-5, "γ = {gamma}");
    assert!((kappa - 3.568).abs() < 1e-5, "κ = {kappa}");
    // β is still trained: it leaves its start of 24·e⁻⁴ h.
    let beta = held["beta"].as_f64().unwrap();
    assert!((beta - 24.0 * (-4.0f64).exp()).abs() > 1e-3, "β = {beta}");
    // The throughput law as held, in raw units.
    let rates = common::rates_json(dir.path(), &dir.path().join("ckpt"), &[]);
    let law = rates["power_laws"]["cycling_efc_exponent"]
        .as_f64()
        .unwrap();
    assert!((law + 0.3).abs() < 1e-6, "p′ = {law}");
    // Free, training moves γ and κ from their start (1 + ln 2, 1).
    let free = weights(depth_checkpoint());
    let moved = (free["gamma"].as_f64().unwrap() - (1.0 + 2f64.ln())).abs()
        + (free["kappa"].as_f64().unwrap() - 1.0).abs();
    assert!(moved > 1e-3, "{free}");
}

#[test]
fn a_depth_law_is_checked_and_needs_the_window_term() {
    for (law, depth, expected) in [
        (
            "{ exponent = 2.4, depth_weight = 3.6 }",
            false,
            ["model.depth_law", "add depth to model.inputs"],
        ),
        (
            "{ exponent = 0.5, depth_weight = 3.6 }",
            true,
            ["model.depth_law.exponent", "at least 1"],
        ),
        (
            "{ exponent = 2.4, depth_weight = 0.0 }",
            true,
            ["model.depth_law.depth_weight", "a positive weight"],
        ),
        (
            "{ exponent = 2.4, depth_weight = 3.6 }\nefc_exponent = -1.5",
            true,
            ["model.efc_exponent", "in (-1, 0]"],
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let config = config_with_depth_law(dir.path(), law);
        if !depth {
            common::drop_input(&config, "depth");
        }
        common::assert_train_refused(dir.path(), &config, &expected);
    }
}

#[test]
fn fade_split_adds_up_to_the_fade_the_capacity_curve_predicts() {
    use v2g::data::prepare;
    use v2g::model::evaluator::RateEvaluator;
    use v2g::training::evaluate::{conditions, predicted_capacity, window_conditions};
    use v2g::training::fade_split::fade_split;
    let cpu = v2g::device::cpu();
    let checkpoint = v2g::checkpoint::Checkpoint::load(depth_checkpoint(), &cpu).unwrap();
    let evaluator = RateEvaluator::new(&checkpoint.model).unwrap();
    let data = &checkpoint.config.data;
    let cells = prepare::load_all(&data.processed, &data.train, data.binning()).unwrap();
    for cell in &cells {
        let model = &checkpoint.model;
        let rates = model.rates(&conditions(cell), &cpu).unwrap();
        let w = &cell.windows;
        let windows = model
            .window_fades(&window_conditions(cell), &w.depth, &w.moved, &cpu)
            .unwrap();
        // Without the reading term the curve's last point is Q₀·(1 − the record's fade).
        let curve = predicted_capacity(cell, &rates, &windows, 0.0);
        let predicted = 1.0 - curve.last().unwrap() / curve[0];
        let split = fade_split(cell, &evaluator);
        // The calendar part is what the rows cost at rest (r_cyc(x, 0) = 0).
        let rows = conditions(cell);
        let at_rest: f64 = (0..rows.len())
            .filter(|&i| (cell.usage.interval[i] as usize) < curve.len() - 1)
            .map(|i| {
                evaluator
                    .parts(&rows.state(i), rows.soc[i], 0.0)
                    .total_per_h()
                    * cell.usage.hours[i]
            })
            .sum();
        assert!(
            (split.calendar - at_rest).abs() <= 1e-9 * at_rest,
            "{split:?}: {at_rest}"
        );
        assert!(
            split.calendar > 0.0 && split.cycling > 0.0 && split.window > 0.0,
            "{split:?}"
        );
        // burn evaluates in f32, the split in f64.
        assert!(
            (split.total() - predicted).abs() <= 1e-4 * predicted,
            "{}: split {} against the curve's {predicted}",
            cell.summary.name,
            split.total()
        );
    }
}
