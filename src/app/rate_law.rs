//! `v2g rate-law`: whether a cell's cycling wear per charge moved grows with the C-rate, from
//! its cycle tests over C-rates, as the value of `[model] flat_rate_law`.

use std::path::Path;

use anyhow::{Context, Result};

use super::ageing_table::{LevelRow, print_json, print_levels};
use crate::data::ageing_tests::{RATE_TESTS, read_checks};
use crate::training::rate_law::{NO_RATE, RateFit, RateResponse};

pub fn run(tests: &Path, json: bool) -> Result<()> {
    let checks = read_checks(&RATE_TESTS, tests)?;
    let fit = RateFit::of(&checks).with_context(|| format!("{}: cannot fit", tests.display()))?;
    if json {
        return print_json(tests, &fit, None);
    }
    println!("rate tests: {} ({} checks)", tests.display(), fit.checks);
    for law in &fit.laws {
        if let Some(t) = law.celsius {
            println!("at {t} °C:");
        }
        print_levels(
            "c_rate checks  last efc  loss at it   ln F     off the line  own p",
            law.levels.iter().map(|l| LevelRow {
                level: l.c_rate,
                checks: l.checks,
                last_clock: l.last_efc,
                last_loss: l.last_loss,
                ln_k: l.ln_f,
                off_line: l.off_line,
                own_p: l.own_p,
            }),
        );
        println!(
            "fade = F(C)·EFC^p: p = {:.3}, d ln F / d ln C = {:.3}; wear per EFC ∝ C^m at a given state of the cell: m = {:.3} / {:.3} = {:.3}",
            law.p, law.ln_f_slope, law.ln_f_slope, law.p, law.rate_exponent
        );
        match law.response() {
            RateResponse::Flat { .. } => println!(
                "|m| < {NO_RATE}: the wear per charge moved does not grow with the C-rate: [model] flat_rate_law = true (the PICNN's rate shape held at 0)"
            ),
            RateResponse::Grows { .. } => println!(
                "m ≥ {NO_RATE}: the wear per charge moved grows with the C-rate; the PICNN's rate shape carries it, trained from the capacities (no flat_rate_law)"
            ),
            RateResponse::Falls { .. } => println!(
                "m ≤ −{NO_RATE}: the wear per charge moved falls with the C-rate, which a convex rate shape cannot hold; the PICNN's shape is trained from the capacities (no flat_rate_law)"
            ),
        }
        for concern in law.concerns() {
            println!("{concern}");
        }
    }
    Ok(())
}
