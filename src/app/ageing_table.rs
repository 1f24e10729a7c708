//! What `storage-law` and `cycle-law` print alike: the JSON object and the table of levels.

use std::path::Path;

use std::path::PathBuf;

use anyhow::Result;
use serde::Serialize;

use crate::checkpoint::Checkpoint;
use crate::config::ConfigError;
use crate::device;
use crate::model::evaluator::RateEvaluator;
use crate::model::power_laws::PowerLaws;

#[derive(Serialize)]
struct Output<'a, T: Serialize> {
    tests: String,
    #[serde(flatten)]
    fit: &'a T,
    #[serde(skip_serializing_if = "Option::is_none")]
    model: Option<&'a ModelAtTests>,
}

/// Prints `fit` as one JSON object with the file name of the `tests` beside it, and what a
/// model predicts for them if one was asked.
pub fn print_json<T: Serialize>(tests: &Path, fit: &T, model: Option<&ModelAtTests>) -> Result<()> {
    let output = Output {
        tests: tests.display().to_string(),
        fit,
        model,
    };
    println!("{}", serde_json::to_string(&output)?);
    Ok(())
}

/// One level of a law's table.
pub struct LevelRow {
    pub level: f64,
    pub checks: usize,
    pub last_clock: f64,
    pub last_loss: f64,
    pub ln_k: f64,
    pub off_line: f64,
    pub own_p: Option<f64>,
}

/// Prints the `header` line and one line per level.
pub fn print_levels(header: &str, rows: impl IntoIterator<Item = LevelRow>) {
    println!("{header}");
    for l in rows {
        let own = l.own_p.map_or("—".to_string(), |p| format!("{p:.3}"));
        println!(
            "{:<6} {:>6}  {:>8}  {:>10.4e}  {:>7.3}  {:>+8.3}      {own}",
            l.level, l.checks, l.last_clock, l.last_loss, l.ln_k, l.off_line
        );
    }
}

/// What a checkpoint predicts for the tests, beside what they measured.
#[derive(Debug, Clone, Serialize)]
pub struct ModelAtTests {
    pub checkpoint: String,
    /// The C-rate the cycle tests ran at (`--c-rate`; none for storage tests).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_rate: Option<f64>,
    /// One per fitted law (test temperature).
    pub laws: Vec<ModelAtLaw>,
    /// The model's laws in raw units (`v2g rates`' `power_laws`).
    pub power_laws: PowerLaws,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelAtLaw {
    pub celsius: f64,
    pub levels: Vec<ModelAtLevel>,
}

/// One level at its last check.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ModelAtLevel {
    pub level: f64,
    pub clock: f64,
    pub tests_loss: f64,
    pub model_loss: f64,
    /// model_loss ÷ tests_loss.
    pub ratio: f64,
}

impl ModelAtLevel {
    pub fn new(level: f64, clock: f64, tests_loss: f64, model_loss: f64) -> Self {
        Self {
            level,
            clock,
            tests_loss,
            model_loss,
            ratio: model_loss / tests_loss,
        }
    }
}

/// Prints the `header` line and one line per level of the model's prediction.
pub fn print_model_levels(header: &str, levels: &[ModelAtLevel]) {
    println!("{header}");
    for l in levels {
        println!(
            "{:<6} {:>8}  {:>11.4e}  {:>12.4e}  {:>13.2}",
            l.level, l.clock, l.tests_loss, l.model_loss, l.ratio
        );
    }
}

/// The temperature a model replays a law's tests at: the table's, or the `--celsius` given
/// for a table without one.
pub fn replay_celsius(
    tests: &Path,
    table: Option<f64>,
    flag: Option<f64>,
) -> Result<f64, ConfigError> {
    let invalid = |value: String, fix: &str| ConfigError::Invalid {
        path: PathBuf::from("--celsius"),
        key: "celsius".into(),
        value,
        fix: fix.to_string(),
    };
    match (table, flag) {
        (Some(t), None) => Ok(t),
        (None, Some(t)) if t.is_finite() && (-40.0..=80.0).contains(&t) => Ok(t),
        (None, Some(t)) => Err(invalid(
            t.to_string(),
            "a cell temperature in °C, -40 to 80",
        )),
        (Some(_), Some(t)) => Err(invalid(
            t.to_string(),
            &format!(
                "{} gives each check's temperature (celsius): drop --celsius",
                tests.display()
            ),
        )),
        (None, None) => Err(invalid(
            "nothing".into(),
            &format!(
                "{} has no celsius column: give the tests' temperature, e.g. --celsius 25",
                tests.display()
            ),
        )),
    }
}

/// A checkpoint to replay a table's tests through (`--checkpoint`), and the tests'
/// temperature for a table without one (`--celsius`).
#[derive(Debug, Clone, Copy)]
pub struct Replay<'a> {
    pub checkpoint: &'a Path,
    pub celsius: Option<f64>,
}

impl Replay<'_> {
    pub fn evaluator(&self) -> Result<RateEvaluator> {
        let checkpoint = Checkpoint::load(self.checkpoint, &device::cpu())?;
        Ok(RateEvaluator::new(&checkpoint.model)?)
    }
}
