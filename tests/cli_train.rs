//! `v2g train` and `v2g eval` through the real binary: outputs, determinism, durability,
//! and clean errors for broken checkpoints.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{assert_input_error, test_config, v2g};

/// The checkpoint trained once with the test config, shared by the tests that only read it.
fn trained() -> &'static Path {
    common::shared_checkpoint()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

fn eval(dir: &Path, checkpoint: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["eval", "--checkpoint", checkpoint.to_str().unwrap()];
    args.extend_from_slice(extra);
    v2g(dir, &args)
}

#[test]
fn checkpoint_holds_weights_config_metrics_and_loss_history() {
    let ckpt = trained();
    for file in [
        "model.bpk",
        "baseline-mlp.bpk",
        "config.toml",
        "normalization.json",
        "baselines.json",
        "reading.json",
        "metrics.json",
        "loss.csv",
        "loss.png",
    ] {
        assert!(ckpt.join(file).is_file(), "{file} missing");
    }
    let loss = std::fs::read_to_string(ckpt.join("loss.csv")).unwrap();
    assert_eq!(
        loss.lines().next().unwrap(),
        "epoch,learning_rate,train_loss,validation_loss"
    );
    assert_eq!(loss.lines().count(), 121);
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ckpt.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["epochs"], 120);
    assert!((metrics["learning_rate_final"].as_f64().unwrap() - 0.006).abs() < 1e-9);
    assert!(metrics["evaluation"]["cells"][0]["r2"].as_f64().unwrap() > 0.9);
    // The EV cells' references lie 19.8 K apart: the reading term is fitted and recorded.
    assert!(metrics["reference_span_k"].as_f64().unwrap() > 19.0);
    let reading: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ckpt.join("reading.json")).unwrap()).unwrap();
    assert_eq!(reading["picnn_per_k"], metrics["reading_per_k"]);
    // The late fall: the share of the training loss the last 12 of the 120 epochs removed.
    let train_loss: Vec<f64> = loss
        .lines()
        .skip(1)
        .map(|line| line.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    let fall = (train_loss[107] - train_loss[119]) / train_loss[107];
    let recorded = metrics["late_train_loss_fall"].as_f64().unwrap();
    assert!(
        (recorded - fall).abs() < 1e-6 * fall.abs(),
        "{recorded} vs {fall}"
    );
    // The laws recorded at training are those `rates` reads from the checkpoint.
    let dir = tempfile::tempdir().unwrap();
    let out = v2g(
        dir.path(),
        &[
            "rates",
            "--checkpoint",
            ckpt.to_str().unwrap(),
            "--age-days",
            "100",
            "--efc",
            "50",
            "--celsius",
            "20",
            "--json",
            "--out",
            dir.path().to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let rates: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    assert_eq!(metrics["power_laws"], rates["power_laws"]);
    assert!(
        metrics["power_laws"]["calendar_soc_exponent"]
            .as_f64()
            .unwrap()
            > 0.0
    );
}

#[test]
fn train_warns_while_the_loss_still_falls() {
    // 15 epochs stop while the loss still falls fast; at a learning rate of 1e-7 it barely moves.
    for (learning_rate, warned) in [("0.06", true), ("1e-7", false)] {
        let dir = tempfile::tempdir().unwrap();
        let config = test_config(dir.path());
        let text = std::fs::read_to_string(&config).unwrap();
        let edited = text.replace("epochs = 120", "epochs = 15").replace(
            "learning_rate = 0.06",
            &format!("learning_rate = {learning_rate}"),
        );
        assert_ne!(text, edited, "the test config sets its epochs");
        std::fs::write(&config, edited).unwrap();
        let out = v2g(
            dir.path(),
            &["train", "--config", config.to_str().unwrap(), "--quiet"],
        );
        assert!(out.status.success(), "{}", common::stderr(&out));
        let err = common::stderr(&out);
        let warning = err
            .lines()
            .find(|line| line.starts_with("warning: the training loss still fell"));
        assert_eq!(
            warning.is_some(),
            warned,
            "learning rate {learning_rate}: {err}"
        );
        if let Some(line) = warning {
            assert!(line.contains("over the last 2 epochs"), "{line}");
            assert!(line.contains("more [training] epochs"), "{line}");
            assert!(line.contains(config.to_str().unwrap()), "{line}");
        }
        assert!(dir.path().join("ckpt/metrics.json").is_file());
    }
}

#[test]
fn eval_json_is_one_object_with_cells_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = eval(
        dir.path(),
        trained(),
        &["--json", "--out", dir.path().to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let stdout = common::stdout(&out);
    assert_eq!(stdout.trim().lines().count(), 1);
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let cells = report["cells"].as_array().unwrap();
    let names: Vec<&str> = cells.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["sim-ev-c"]);
    for cell in cells {
        for key in ["r2", "rmse_ah", "mae_ah", "n"] {
            assert!(cell[key].is_number(), "{key} in {cell}");
        }
    }
    assert_eq!(cells[0]["n"], 53);
    assert!(report["r2_mean"].is_number());
    assert!(report["baselines"]["mlp"]["r2_mean"].is_number());
    assert!(report["baselines"]["constant"]["r2_mean"].is_number());
    assert!(
        report["convexity"]["min_second_difference"]
            .as_f64()
            .unwrap()
            >= -1e-9
    );
    assert!(dir.path().join("capacity-sim-ev-c.png").is_file());
    assert!(
        report["convexity"]["min_cycling_per_h"].as_f64().unwrap() >= -1e-12,
        "{}",
        report["convexity"]
    );
}

#[test]
fn eval_table_names_cells_and_convexity() {
    let dir = tempfile::tempdir().unwrap();
    let out = eval(
        dir.path(),
        trained(),
        &["--out", dir.path().to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let stdout = common::stdout(&out);
    assert!(
        stdout.contains("sim-ev-c") && stdout.contains("simulated"),
        "{stdout}"
    );
    assert!(
        stdout.contains("structure:") && stdout.contains(": convex, cycling wear ≥ 0"),
        "{stdout}"
    );
}

#[test]
fn same_seed_gives_byte_identical_weights_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let config = test_config(dir.path());
    let out = v2g(
        dir.path(),
        &["train", "--config", config.to_str().unwrap(), "--quiet"],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let ckpt = dir.path().join("ckpt");
    for file in [
        "model.bpk",
        "baseline-mlp.bpk",
        "normalization.json",
        "loss.csv",
    ] {
        assert_eq!(
            std::fs::read(ckpt.join(file)).unwrap(),
            std::fs::read(trained().join(file)).unwrap(),
            "{file}"
        );
    }
    let metrics = |p: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p.join("metrics.json")).unwrap())
                .unwrap();
        v["seconds"] = serde_json::Value::Null;
        v["mlp_seconds"] = serde_json::Value::Null;
        v
    };
    assert_eq!(metrics(&ckpt), metrics(trained()));
}

#[test]
fn killed_training_leaves_the_previous_checkpoint_loadable() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("ckpt");
    copy_dir(trained(), &ckpt);
    let before = std::fs::read(ckpt.join("model.bpk")).unwrap();
    let config = test_config(dir.path());
    let short = std::fs::read_to_string(&config)
        .unwrap()
        .replace("epochs = 120", "epochs = 3");
    std::fs::write(&config, short).unwrap();
    // The new checkpoint is staged in full, then `train` waits before the commit: kill it there.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_v2g"))
        .current_dir(dir.path())
        .env("V2G_TEST_PAUSE_BEFORE_COMMIT_MS", "120000")
        .args(["train", "--config", config.to_str().unwrap(), "--quiet"])
        .spawn()
        .unwrap();
    let staging = dir.path().join(".ckpt.staging");
    let paused = dir.path().join(".ckpt.staging.paused");
    let deadline = std::time::Instant::now() + Duration::from_secs(300);
    while !paused.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "train ended before its commit window"
        );
        assert!(std::time::Instant::now() < deadline, "no commit window");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // Killed inside the window: the new checkpoint was complete but never replaced the old one.
    assert!(staging.join("model.bpk").is_file() && staging.join("metrics.json").is_file());
    assert_ne!(std::fs::read(staging.join("model.bpk")).unwrap(), before);
    assert_eq!(std::fs::read(ckpt.join("model.bpk")).unwrap(), before);
    let out = eval(
        dir.path(),
        &ckpt,
        &["--json", "--out", dir.path().to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
}

#[test]
fn missing_checkpoint_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = eval(dir.path(), &dir.path().join("nowhere"), &[]);
    assert_input_error(&out, &["nowhere", "no such checkpoint folder", "v2g train"]);
}

fn broken(edit: impl FnOnce(&Path)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("ckpt");
    copy_dir(trained(), &ckpt);
    edit(&ckpt);
    (dir, ckpt)
}

#[test]
fn truncated_weight_file() {
    let (dir, ckpt) = broken(|c| {
        let bytes = std::fs::read(c.join("model.bpk")).unwrap();
        std::fs::write(c.join("model.bpk"), &bytes[..bytes.len() / 3]).unwrap();
    });
    assert_input_error(&eval(dir.path(), &ckpt, &[]), &["model.bpk", "corrupted"]);
}

#[test]
fn corrupted_weight_file() {
    let (dir, ckpt) = broken(|c| std::fs::write(c.join("model.bpk"), vec![0x5a; 4096]).unwrap());
    assert_input_error(&eval(dir.path(), &ckpt, &[]), &["model.bpk", "corrupted"]);
}

#[test]
fn missing_weight_file() {
    let (dir, ckpt) = broken(|c| std::fs::remove_file(c.join("model.bpk")).unwrap());
    assert_input_error(
        &eval(dir.path(), &ckpt, &[]),
        &["model.bpk", "missing from the checkpoint"],
    );
}

#[test]
fn checkpoint_from_an_incompatible_model_config() {
    let (dir, ckpt) = broken(|c| {
        let text = std::fs::read_to_string(c.join("config.toml")).unwrap();
        std::fs::write(
            c.join("config.toml"),
            text.replace("hidden = [\n    8,", "hidden = [\n    16,"),
        )
        .unwrap();
    });
    let text = std::fs::read_to_string(ckpt.join("config.toml")).unwrap();
    assert!(text.contains("16"), "edit did not apply: {text}");
    assert_input_error(
        &eval(dir.path(), &ckpt, &[]),
        &["model.bpk", "[16, 4, 1]", "incompatible"],
    );
}

#[test]
fn a_checkpoint_trained_with_relative_paths_evaluates_from_any_folder() {
    let dir = tempfile::tempdir().unwrap();
    let project = dir.path().join("project");
    std::fs::create_dir_all(project.join("cells")).unwrap();
    common::write_cell(&project.join("cells/a.mat"), &common::synthetic_steps(5));
    common::write_cell(&project.join("cells/b.mat"), &common::synthetic_steps(4));
    std::fs::write(
        project.join("config.toml"),
        "[data]\ntrain = [\"cells/a.mat\"]\nvalidate = [\"cells/b.mat\"]\nreal = []\nprocessed = \"processed\"\n\n[training]\nseed = 1\nepochs = 5\n\n[output]\ncheckpoint = \"checkpoints/relative\"\n",
    )
    .unwrap();
    let trained = v2g(&project, &["train", "--config", "config.toml", "--quiet"]);
    assert!(trained.status.success(), "{}", common::stderr(&trained));
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let ckpt = project.join("checkpoints/relative");
    let out = eval(&elsewhere, &ckpt, &["--json", "--out", "."]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    assert!(
        common::stdout(&out).contains("\"b\""),
        "{}",
        common::stdout(&out)
    );
    // The synthetic cells' references run at one temperature: no reading term is fitted.
    let scores: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    assert_eq!(scores["reading_per_k"], 0.0, "{scores}");
}
