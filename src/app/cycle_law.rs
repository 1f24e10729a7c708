//! `v2g cycle-law`: the window term's depth law and the cycling part's throughput law from a
//! cell's cycle-ageing tests, as the values of `[model] depth_law` and `[model] efc_exponent`.

use std::path::Path;

use anyhow::{Context, Result};

use super::ageing_table::{LevelRow, Replay, print_json, print_levels, print_model_levels};
use crate::data::ageing_tests::{CYCLE_TESTS, read_checks};
use crate::training::cycle_law::{CycleFit, CycleLaw, DepthResponse};
use crate::training::model_at_tests::ModelAtTests;

/// `replay` with the C-rate the tests cycled at (`--c-rate`).
pub fn run(tests: &Path, json: bool, replay: Option<(Replay, f64)>) -> Result<()> {
    let checks = read_checks(&CYCLE_TESTS, tests)?;
    let fit = CycleFit::of(&checks).with_context(|| format!("{}: cannot fit", tests.display()))?;
    let model = match replay {
        Some((replay, c_rate)) => Some(ModelAtTests::cycling(
            replay.checkpoint,
            &replay.evaluator()?,
            tests,
            &fit,
            c_rate,
            replay.celsius,
        )?),
        None => None,
    };
    if json {
        return print_json(tests, &fit, model.as_ref());
    }
    println!("cycle tests: {} ({} checks)", tests.display(), fit.checks);
    for law in &fit.laws {
        if let Some(t) = law.celsius {
            println!("at {t} °C:");
        }
        print_levels(
            "depth  checks  last efc  loss at it   ln F     off the line  own p",
            law.levels.iter().map(|l| LevelRow {
                level: l.depth,
                checks: l.checks,
                last_clock: l.last_efc,
                last_loss: l.last_loss,
                ln_k: l.ln_f,
                off_line: l.off_line,
                own_p: l.own_p,
            }),
        );
        println!(
            "fade = F(depth)·EFC^p: p = {:.3}, d ln F / d ln depth = {:.3}",
            law.p, law.ln_f_slope
        );
        let gamma = law.depth_exponent;
        println!(
            "wear per EFC ∝ depth^(γ − 1) at a given state of the cell: γ = 1 + {:.3} / {:.3} = {gamma:.3}",
            law.ln_f_slope, law.p
        );
        match law.depth_response() {
            DepthResponse::Flat { .. } => println!(
                "γ ≈ 1: the wear per EFC does not grow with the depth in these tests; the rate terms price it without the window term (leave depth out of model.inputs)"
            ),
            DepthResponse::Grows { exponent } => {
                println!("[model] depth_law = {{ exponent = {exponent:.2}, depth_weight = κ }}");
                println!(
                    "κ > 0 weighs a window's depth beside its charge moved; full cycles do not show it (it scales their wear by (2 + κ)^γ, which training's β takes): with these tests as [laws] cycle_tests and no laws.depth_weight, training fits κ so that the window term follows charge moved × depth^(γ − 1) over the training cells' windows"
                );
            }
            DepthResponse::Falls { .. } => println!(
                "γ < 1: the wear per EFC falls with the depth in these tests, which the window term (convex, γ ≥ 1) cannot hold; a model for them leaves depth out of model.inputs"
            ),
        }
        match law.holdable_efc_exponent() {
            Some(p_prime) => println!("[model] efc_exponent = {p_prime:.2}"),
            None => println!(
                "p = {:.3} > 1: the fade accelerates with the cycles, which the throughput law (1 + efc)^(p − 1) with −1 < p − 1 ≤ 0 cannot hold; leave efc_exponent to training",
                law.p
            ),
        }
        for concern in law.concerns() {
            println!("{}", CycleLaw::explain(concern));
        }
    }
    if let Some(across) = &fit.across_temperatures {
        let at: Vec<String> = across
            .celsius
            .iter()
            .zip(&across.ln_f)
            .map(|(t, f)| format!("{f:.3} at {t} °C"))
            .collect();
        println!(
            "across the temperatures: ln F at depth {:.3} {}; the cycling rate at a given state ∝ e^(c·T), c = d ln F / dT ÷ p = {:.4} per K (×{:.2} per 10 K)",
            across.reference_depth,
            at.join(", "),
            across.cycling_per_kelvin,
            (10.0 * across.cycling_per_kelvin).exp()
        );
        println!(
            "one law for all of them (as [laws] cycle_tests holds it): [model] efc_exponent = {:.2}, depth_law exponent {:.2} (the means), cycling_per_kelvin = {:.4}",
            across.efc_exponent, across.depth_exponent, across.cycling_per_kelvin
        );
        for concern in across.concerns() {
            println!("{concern}");
        }
    }
    if let Some(model) = &model {
        let c_rate = model.c_rate.unwrap_or_default();
        for (law, at) in fit.laws.iter().zip(&model.laws) {
            println!(
                "the model {} cycled as these tests from a fresh cell (its cycling part at {c_rate} C, {} °C):",
                model.checkpoint, at.celsius
            );
            print_model_levels(
                "depth  last efc  tests' loss  model's loss  model / tests",
                &at.levels,
            );
            if let Some(p_prime) = model.power_laws.cycling_efc_exponent {
                println!(
                    "the model's cycling part ∝ (1 + efc)^({p_prime:.3}); these tests' p − 1 = {:.3}",
                    law.efc_exponent
                );
            }
        }
        println!(
            "(these tests cycle without rest, {:.1} EFC a day at {c_rate} C, where EV days do less than one: the ratios show how the model prices continuous cycling)",
            12.0 * c_rate
        );
        if checks.iter().any(|c| c.calendar_loss.is_none()) {
            println!(
                "the table gives no calendar_loss for some checks: their loss includes calendar ageing, which the model's cycling part leaves out"
            );
        }
    }
    Ok(())
}
