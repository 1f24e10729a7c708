//! Shared helpers of the integration tests: synthetic cells in NASA's `.mat` layout, temp
//! folders and running the real binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use matrw::{MatFile, MatVariable, StructureArray, matvar, save_matfile_v7};

/// The repository root (where `data/` and `configs/` are).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A step of a synthetic cell.
#[derive(Clone, Debug)]
pub struct SynthStep {
    pub comment: String,
    pub kind: char,
    pub time: Vec<f64>,
    pub relative_time: Vec<f64>,
    pub current: Vec<f64>,
    pub temperature: Vec<f64>,
    pub voltage: Vec<f64>,
}

impl SynthStep {
    /// A constant-current step of `seconds` sampled every `dt` s, starting at `start`.
    pub fn constant(
        comment: &str,
        start: f64,
        seconds: f64,
        dt: f64,
        current: f64,
        temperature: f64,
    ) -> Self {
        let n = (seconds / dt).round() as usize + 1;
        let relative_time: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let kind = if current > 0.0 {
            'D'
        } else if current < 0.0 {
            'C'
        } else {
            'R'
        };
        Self {
            comment: comment.to_string(),
            kind,
            time: relative_time.iter().map(|t| start + t).collect(),
            relative_time,
            current: vec![current; n],
            temperature: vec![temperature; n],
            voltage: vec![3.7; n],
        }
    }

    pub fn end(&self) -> f64 {
        *self.time.last().unwrap()
    }

    fn to_mat(&self) -> MatVariable {
        matvar!({
            comment: self.comment.as_str(),
            type: self.kind.to_string().as_str(),
            relativeTime: self.relative_time.clone(),
            time: self.time.clone(),
            voltage: self.voltage.clone(),
            current: self.current.clone(),
            temperature: self.temperature.clone(),
            date: "01-Jan-2014 00:00:00",
        })
    }
}

/// A small cell: `references` reference discharges of shrinking capacity, each followed by
/// random-walk-like usage (charge at 1.5 A, discharge at 2 A, rest).
pub fn synthetic_steps(references: usize) -> Vec<SynthStep> {
    let mut steps = Vec::new();
    let mut t = 0.0;
    for k in 0..references {
        let capacity_s = 7200.0 - 90.0 * k as f64; // 2 Ah at 1 A, fading 1.25 % of Q₀ per check
        let reference = SynthStep::constant("reference discharge", t, capacity_s, 10.0, 1.0, 25.0);
        t = reference.end() + 1.0;
        steps.push(reference);
        for (comment, current, seconds, temperature) in [
            ("charge (random walk)", -1.5, 3000.0, 27.0),
            ("rest (random walk)", 0.0, 600.0, 25.0),
            ("discharge (random walk)", 2.0, 1800.0, 30.0),
        ] {
            let step = SynthStep::constant(comment, t, seconds, 100.0, current, temperature);
            t = step.end() + 0.5;
            steps.push(step);
        }
    }
    steps
}

/// Writes `steps` as a NASA-layout MAT file (variable `data` with `data.step`).
pub fn write_cell(path: &Path, steps: &[SynthStep]) {
    let structs: Vec<MatVariable> = steps.iter().map(SynthStep::to_mat).collect();
    let step = MatVariable::StructureArray(StructureArray::from_structures(
        vec![1, structs.len()],
        structs,
    ));
    write_data(path, step);
}

/// Writes a MAT file whose `data.step` is `step` (any variable).
pub fn write_data(path: &Path, step: MatVariable) {
    let mut mat = MatFile::new();
    mat.insert(
        "data",
        matvar!({ procedure: "synthetic", description: "test cell", step: step }),
    );
    save_matfile_v7(path.to_str().unwrap(), mat, true).unwrap();
}

/// Runs the real `v2g` binary in `dir` with `args`.
pub fn v2g(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_v2g"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run v2g")
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Asserts a clean input error: exit code 2, one `error:` line naming `needles`, no panic.
pub fn assert_input_error(output: &Output, needles: &[&str]) {
    let err = stderr(output);
    if std::env::var_os("V2G_SHOW_ERRORS").is_some() {
        println!("SHOWN {}", err.trim_end());
    }
    assert_eq!(output.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "panic: {err}"
    );
    assert!(err.starts_with("error: "), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` missing from: {err}");
    }
}

/// Removes `input` from the model inputs of the config file at `config`.
pub fn drop_input(config: &Path, input: &str) {
    let text = std::fs::read_to_string(config).unwrap();
    let dropped = text.replace(&format!("\"{input}\", "), "");
    assert_ne!(
        text,
        dropped,
        "{input} is not among the inputs of {}",
        config.display()
    );
    std::fs::write(config, dropped).unwrap();
}

/// `v2g train --config config` in `dir` is refused: exit 2, one error line with `needles`, and
/// no checkpoint written (the test config writes to `dir/ckpt`).
pub fn assert_train_refused(dir: &Path, config: &Path, needles: &[&str]) {
    let out = v2g(dir, &["train", "--config", config.to_str().unwrap()]);
    assert_input_error(&out, needles);
    assert!(!dir.join("ckpt").exists(), "a checkpoint was written");
}

/// A training config in `dir` over the given cells; returns its path.
pub fn write_config(dir: &Path, train: &[&Path], validate: &[&Path], extra: &str) -> PathBuf {
    let list = |paths: &[&Path]| {
        paths
            .iter()
            .map(|p| format!("{:?}", p.display().to_string()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = format!(
        "[data]\ntrain = [{}]\nvalidate = [{}]\nreal = []\nprocessed = \"processed\"\n\n[training]\nseed = 1\nepochs = 5\n\n[output]\ncheckpoint = \"ckpt\"\n{extra}",
        list(train),
        list(validate)
    );
    let path = dir.join("config.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `configs/picnn-test.toml` rewritten for a temp folder: absolute data paths, tables
/// shared by all tests under `target/test-processed`, checkpoint in `dir/ckpt`.
pub fn test_config(dir: &Path) -> PathBuf {
    let repo = repo();
    let text = std::fs::read_to_string(repo.join("configs/picnn-test.toml")).unwrap();
    let text = text
        .replace(
            "\"data/processed\"",
            &format!(
                "{:?}",
                repo.join("target/test-processed").display().to_string()
            ),
        )
        .replace("\"data/", &format!("\"{}/data/", repo.display()))
        .replace(
            "\"checkpoints/picnn-test\"",
            &format!("{:?}", dir.join("ckpt").display().to_string()),
        );
    let path = dir.join("picnn-test.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A checkpoint trained once per test binary with the test config.
pub fn shared_checkpoint() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let config = test_config(&dir);
        let out = v2g(
            &dir,
            &["train", "--config", config.to_str().unwrap(), "--quiet"],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        dir.join("ckpt")
    })
}

/// The default session file with the shipped tariff named by absolute path, plus `extra` lines
/// (appended before the tables; later keys of the same name are not allowed in TOML, so
/// callers replace keys with [`session_with`]).
pub fn session_text() -> String {
    let text = std::fs::read_to_string(repo().join("configs/session.toml")).unwrap();
    text.replace("\"data/", &format!("\"{}/data/", repo().display()))
}

/// `session_text()` with `from` replaced by `to`, written to `dir/session.toml`.
pub fn session_with(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = session_text();
    assert!(
        from.is_empty() || text.contains(from),
        "`{from}` not in the session file"
    );
    let path = dir.join("session.toml");
    std::fs::write(
        &path,
        if from.is_empty() {
            text
        } else {
            text.replacen(from, to, 1)
        },
    )
    .unwrap();
    path
}

/// `v2g train --config config --quiet` in `dir`, which must succeed; its stdout.
pub fn train_quiet(dir: &Path, config: &Path) -> String {
    let out = v2g(
        dir,
        &["train", "--config", config.to_str().unwrap(), "--quiet"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    stdout(&out)
}

/// The stdout of `v2g rates` of `checkpoint` at 200 days, 120 efc and `celsius` °C, with
/// `extra`.
pub fn rates(dir: &Path, checkpoint: &Path, celsius: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "rates",
        "--checkpoint",
        checkpoint.to_str().unwrap(),
        "--age-days",
        "200",
        "--efc",
        "120",
        "--celsius",
        celsius,
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = v2g(dir, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    stdout(&out)
}

/// `v2g rates --json` of `checkpoint` at 200 days, 120 efc and 20 °C, with `extra`.
pub fn rates_json(dir: &Path, checkpoint: &Path, extra: &[&str]) -> serde_json::Value {
    rates_json_at(dir, checkpoint, "20", extra)
}

/// The same at `celsius` °C.
pub fn rates_json_at(
    dir: &Path,
    checkpoint: &Path,
    celsius: &str,
    extra: &[&str],
) -> serde_json::Value {
    let mut args = vec!["--json"];
    args.extend_from_slice(extra);
    serde_json::from_str(&rates(dir, checkpoint, celsius, &args)).unwrap()
}

/// Storage tests whose loss accelerates with time (q = K·t^1.5 at two states of charge), which
/// the calendar part's age law (1 + age)^(p − 1) with p ≤ 1 cannot hold.
pub fn accelerating_storage_tests() -> String {
    let mut text = String::from("soc,days,relative_capacity\n");
    for (soc, k) in [(0.3, 1e-4), (0.9, 2e-4)] {
        text.push_str(&format!("{soc},0,1\n"));
        for days in [30.0_f64, 100.0] {
            text.push_str(&format!("{soc},{days},{}\n", 1.0 - k * days.powf(1.5)));
        }
    }
    text
}
