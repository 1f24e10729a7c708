//! `v2g storage-law`: the calendar part's growth with the state of charge and its power law in
//! age from a cell's storage tests, as the values of `[model] calendar_soc_exponent` and
//! `calendar_age_exponent`.

use std::path::Path;

use anyhow::{Context, Result};

use super::ageing_table::{LevelRow, Replay, print_json, print_levels, print_model_levels};
use crate::data::ageing_tests::{STORAGE_TESTS, read_checks};
use crate::training::model_at_tests::ModelAtTests;
use crate::training::storage_law::{StorageFit, StorageLaw};

pub fn run(tests: &Path, json: bool, replay: Option<Replay>) -> Result<()> {
    let checks = read_checks(&STORAGE_TESTS, tests)?;
    let fit =
        StorageFit::of(&checks).with_context(|| format!("{}: cannot fit", tests.display()))?;
    let model = match replay {
        Some(replay) => Some(ModelAtTests::storage(
            replay.checkpoint,
            &replay.evaluator()?,
            tests,
            &fit,
            replay.celsius,
        )?),
        None => None,
    };
    if json {
        return print_json(tests, &fit, model.as_ref());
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
        match law.holdable_age_exponent() {
            Some(a) => println!(
                "calendar part ∝ t^(p − 1) at a constant state: [model] calendar_age_exponent = {a:.3}"
            ),
            None => println!(
                "p = {:.3} is outside (0, 1]: the model's calendar law in age, (1 + age)^(p − 1), cannot hold it and training leaves it free",
                law.p
            ),
        }
        for concern in law.concerns() {
            println!("{}", StorageLaw::explain(concern));
        }
    }
    if let Some(across) = &fit.across_temperatures {
        let at: Vec<String> = across
            .celsius
            .iter()
            .zip(&across.ln_k)
            .map(|(t, k)| format!("{k:.3} at {t} °C"))
            .collect();
        println!(
            "across the temperatures: ln K at soc {:.3} {}; the calendar rate at a given state ∝ e^(q·T), q = d ln K / dT ÷ p = {:.4} per K (×{:.2} per 10 K)",
            across.reference_soc,
            at.join(", "),
            across.calendar_per_kelvin,
            (10.0 * across.calendar_per_kelvin).exp()
        );
        println!(
            "one law for all of them (as [laws] storage_tests holds it): [model] calendar_soc_exponent = {:.2} (the mean), calendar_age_exponent = {:.3} (the mean p − 1), calendar_per_kelvin = {:.4}",
            across.calendar_soc_exponent, across.calendar_age_exponent, across.calendar_per_kelvin
        );
        for concern in across.concerns() {
            println!("{concern}");
        }
    }
    if let Some(model) = &model {
        for (law, at) in fit.laws.iter().zip(&model.laws) {
            println!(
                "the model {} stored as these tests from a fresh cell (its calendar part at {} °C):",
                model.checkpoint, at.celsius
            );
            print_model_levels(
                "soc    last day  tests' loss  model's loss  model / tests",
                &at.levels,
            );
            if let Some(k) = model.power_laws.calendar_soc_exponent {
                println!(
                    "the model's calendar part ∝ e^({k:.3}·soc); these tests' k = {:.3}",
                    law.calendar_soc_exponent
                );
                println!(
                    "(the model's rate reads the age, not the loss so far: it prices storage at one state of charge as e^(k·soc) where these tests' loss grows as e^(k·p·soc) = e^({:.3}·soc), so even the tests' own k gives ratios that grow with the state of charge)",
                    law.ln_k_slope
                );
            }
            if let Some(a) = model.power_laws.calendar_age_exponent {
                println!(
                    "the model's calendar part ∝ (1 + age)^({a:.3}); these tests' p − 1 = {:.3}",
                    law.calendar_age_exponent
                );
            }
        }
    }
    Ok(())
}
