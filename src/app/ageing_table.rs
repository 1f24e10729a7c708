//! What `storage-law` and `cycle-law` print alike: the JSON object and the table of levels.

use std::path::Path;

use anyhow::Result;
use serde::Serialize;

#[derive(Serialize)]
struct Output<'a, T: Serialize> {
    tests: String,
    #[serde(flatten)]
    fit: &'a T,
}

/// Prints `fit` as one JSON object with the file name of the `tests` beside it.
pub fn print_json<T: Serialize>(tests: &Path, fit: &T) -> Result<()> {
    let output = Output {
        tests: tests.display().to_string(),
        fit,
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
