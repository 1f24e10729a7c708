//! `v2g tradeoff`: optimal schedules along ρ ∈ [0, 1] and two reference schedules.

use std::path::Path;

use anyhow::Result;
use polars::prelude::*;

use super::schedule::{load_session, warn};
use crate::checkpoint::load_model;
use crate::data::tables::write_csv;
use crate::plot::{self, TradeoffPoint};
use crate::schedule::tradeoff::{TradeoffRow, tradeoff};
use crate::schedule::{Algorithm, Scheduler};

fn table(rows: &[&TradeoffRow]) -> PolarsResult<DataFrame> {
    df!(
        "label" => rows.iter().map(|r| r.label.clone()).collect::<Vec<_>>(),
        "rho" => rows.iter().map(|r| r.rho).collect::<Vec<_>>(),
        "v2g_cost_eur" => rows.iter().map(|r| r.v2g_cost_eur).collect::<Vec<_>>(),
        "degradation_cost_eur" => rows.iter().map(|r| r.degradation_cost_eur).collect::<Vec<_>>(),
        "idle_degradation_eur" => rows.iter().map(|r| r.idle_degradation_eur).collect::<Vec<_>>(),
        "schedule_wear_eur" => rows.iter().map(|r| r.schedule_wear_eur).collect::<Vec<_>>(),
        "cycling_degradation_eur" => rows.iter().map(|r| r.cycling_degradation_eur).collect::<Vec<_>>(),
        "wear_eur_per_kwh" => rows.iter().map(|r| r.wear_eur_per_kwh).collect::<Vec<_>>(),
        "objective_eur" => rows.iter().map(|r| r.objective_eur).collect::<Vec<_>>(),
        "iterations" => rows.iter().map(|r| r.iterations as u32).collect::<Vec<_>>(),
        "converged" => rows.iter().map(|r| r.converged).collect::<Vec<_>>(),
        "solve_ms" => rows.iter().map(|r| r.solve_ms).collect::<Vec<_>>(),
    )
}

fn point(r: &TradeoffRow, label: String) -> TradeoffPoint {
    TradeoffPoint {
        label,
        schedule_wear_eur: r.schedule_wear_eur,
        v2g_cost_eur: r.v2g_cost_eur,
    }
}

pub fn run(
    checkpoint: &Path,
    session: &Path,
    points: usize,
    algorithm: Algorithm,
    out: &Path,
    json: bool,
    strict: bool,
) -> Result<()> {
    let (model, device) = load_model(checkpoint)?;
    let path = session.display().to_string();
    let session = load_session(session, None)?;
    let scheduler = Scheduler::new(&model, device)?.with_algorithm(algorithm);
    let bar = super::progress::bar(points, "{bar:30} ρ {pos}/{len} {msg}", !json);
    let result = tradeoff(&scheduler, &session, &path, points, &|s| {
        bar.set_message(format!("ρ = {:.2}: {} iterations", s.rho, s.iterations));
        bar.inc(1);
    });
    bar.finish_and_clear();
    let result = result?;
    warn(&result.warnings, strict)?;
    std::fs::create_dir_all(out)?;
    let rows: Vec<&TradeoffRow> = result.curve.iter().chain(&result.references).collect();
    write_csv(&out.join("tradeoff.csv"), &mut table(&rows)?)?;
    let curve: Vec<TradeoffPoint> = result
        .curve
        .iter()
        .map(|r| point(r, format!("ρ={:.2}", r.rho)))
        .collect();
    let references: Vec<TradeoffPoint> = result
        .references
        .iter()
        .map(|r| point(r, r.label.clone()))
        .collect();
    plot::tradeoff(
        &out.join("tradeoff.png"),
        "Trade-off: V2G cost vs schedule wear (θ2 minus idle calendar ageing)",
        &curve,
        &references,
    )?;
    if json {
        println!("{}", serde_json::to_string(&result)?);
    } else {
        let body: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                vec![
                    r.label.clone(),
                    format!("{:.4}", r.v2g_cost_eur),
                    format!("{:.4}", r.degradation_cost_eur),
                    format!("{:.4}", r.schedule_wear_eur),
                    format!("{:.4}", r.cycling_degradation_eur),
                    if r.wear_eur_per_kwh.is_finite() {
                        format!("{:.4}", r.wear_eur_per_kwh)
                    } else {
                        "-".to_string()
                    },
                    format!("{:.4}", r.objective_eur),
                    r.iterations.to_string(),
                    r.converged.to_string(),
                    format!("{:.1}", r.solve_ms),
                ]
            })
            .collect();
        println!(
            "{}",
            crate::report::table(
                &[
                    "schedule",
                    "θ1 V2G €",
                    "θ2 degradation €",
                    "schedule wear €",
                    "of it cycling €",
                    "wear €/kWh",
                    "J €",
                    "iterations",
                    "converged",
                    "ms"
                ],
                &body
            )
        );
        if let Some(first) = result.curve.first() {
            println!(
                "idle degradation (calendar ageing at zero power, every row): {:.4} €; the rest of each schedule's wear is the calendar ageing its states of charge add; reference rows show J at the session's ρ = {:.2}",
                first.idle_degradation_eur, session.file.rho
            );
        }
        println!(
            "{}",
            super::schedule::health_line(result.state_of_health, result.state_of_health_source)
        );
        println!("tradeoff.csv, tradeoff.png in {}", out.display());
    }
    Ok(())
}
