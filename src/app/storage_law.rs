//! `v2g storage-law`: the calendar part's growth with the state of charge from a cell's storage
//! tests, as the value of `[model] calendar_soc_exponent`.

use std::path::Path;

use anyhow::{Context, Result};

use super::ageing_table::{LevelRow, print_json, print_levels};
use crate::data::ageing_tests::{STORAGE_TESTS, read_checks};
use crate::training::power_fit::spread;
use crate::training::storage_law::StorageFit;

/// A ln K this far off the straight line marks a law that e^(k·soc) follows only as a chord.
const CURVED: f64 = 0.1;
/// Levels whose own powers of time spread this far are not one power law of time.
const P_SPREAD: f64 = 0.05;

pub fn run(tests: &Path, json: bool) -> Result<()> {
    let checks = read_checks(&STORAGE_TESTS, tests)?;
    let fit =
        StorageFit::of(&checks).with_context(|| format!("{}: cannot fit", tests.display()))?;
    if json {
        return print_json(tests, &fit);
    }
    println!("storage tests: {} ({} checks)", tests.display(), fit.checks);
    for law in &fit.laws {
        if let Some(t) = law.celsius {
            println!("at {t} °C:");
        }
        print_levels(
            "soc    checks  last day  loss at it   ln K     off the line  own p",
            law.levels.iter().map(|l| LevelRow {
                level: l.soc,
                checks: l.checks,
                last_clock: l.last_days,
                last_loss: l.last_loss,
                ln_k: l.ln_k,
                off_line: l.off_line,
                own_p: l.own_p,
            }),
        );
        println!(
            "fade = K(soc)·t^p: p = {:.3}, d ln K / d soc = {:.3}",
            law.p, law.ln_k_slope
        );
        let k = law.calendar_soc_exponent;
        println!(
            "calendar part ∝ e^(k·soc) at a given state of the cell: k = {:.3} / {:.3} = {k:.3} per unit of soc",
            law.ln_k_slope, law.p
        );
        if k > 0.0 {
            println!("[model] calendar_soc_exponent = {k:.2}");
        } else {
            println!(
                "k ≤ 0: calendar ageing does not grow with the state of charge in these tests; a model for them leaves soc out of model.inputs"
            );
        }
        let off = law
            .levels
            .iter()
            .map(|l| l.off_line.abs())
            .fold(0.0, f64::max);
        if let Some((low, high)) = spread(law.levels.iter().filter_map(|l| l.own_p))
            && high - low > P_SPREAD
        {
            println!(
                "the states of charge age with different powers of time ({low:.3}–{high:.3}): more than one loss mechanism, so these constant-soc tests may give another k than the cell's response to the state of charge it rests at now"
            );
        }
        if off > CURVED {
            println!(
                "ln K is off its straight line by up to {off:.2}: e^(k·soc) follows this law only as a chord over the tested states of charge"
            );
        }
    }
    Ok(())
}
