//! `v2g storage-law`: the calendar part's growth with the state of charge from a cell's storage
//! tests, as the value of `[model] calendar_soc_exponent`.

use std::path::Path;

use anyhow::{Context, Result};

use super::ageing_table::{LevelRow, print_json, print_levels};
use crate::data::ageing_tests::{STORAGE_TESTS, read_checks};
use crate::training::storage_law::{StorageFit, StorageLaw};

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
        match law.holdable_exponent() {
            Some(k) => println!("[model] calendar_soc_exponent = {k:.2}"),
            None => println!(
                "k ≤ 0: calendar ageing does not grow with the state of charge in these tests; a model for them leaves soc out of model.inputs"
            ),
        }
        for concern in law.concerns() {
            println!("{}", StorageLaw::explain(concern));
        }
    }
    Ok(())
}
