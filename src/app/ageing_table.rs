//! What `storage-law` and `cycle-law` print alike: the JSON object and the table of levels.

use std::path::Path;

use anyhow::Result;
use serde::Serialize;

use crate::checkpoint::Checkpoint;
use crate::device;
use crate::model::evaluator::RateEvaluator;
use crate::training::model_at_tests::{ModelAtLevel, ModelAtTests};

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
