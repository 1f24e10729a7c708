//! `v2g tradeoff`: optimal schedules along ρ ∈ [0, 1] and two reference schedules.

use std::path::Path;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use polars::prelude::*;
use serde::Serialize;

use super::schedule::{load_model, load_session, warn};
use crate::config::ConfigError;
use crate::data::tables::write_csv;
use crate::plot::{self, TradeoffPoint};
use crate::schedule::session::Session;
use crate::schedule::{Algorithm, Schedule, Scheduler, describe};

/// One row of the trade-off table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TradeoffRow {
    /// `rho=0.30`, `uncontrolled` or `price-only`.
    pub label: String,
    pub rho: f64,
    pub v2g_cost_eur: f64,
    pub degradation_cost_eur: f64,
    pub idle_degradation_eur: f64,
    pub schedule_wear_eur: f64,
    pub wear_eur_per_kwh: f64,
    pub max_simultaneous_kw: f64,
    /// J at the row's ρ (curve) or at the session's ρ (references).
    pub objective_eur: f64,
    pub iterations: usize,
    pub converged: bool,
    pub solve_ms: f64,
}

impl TradeoffRow {
    fn of(label: String, s: &Schedule) -> Self {
        Self {
            label,
            rho: s.rho,
            v2g_cost_eur: s.v2g_cost_eur,
            degradation_cost_eur: s.degradation_cost_eur,
            idle_degradation_eur: s.idle_degradation_eur,
            schedule_wear_eur: s.schedule_wear_eur,
            wear_eur_per_kwh: s.wear_eur_per_kwh,
            max_simultaneous_kw: s.max_simultaneous_kw,
            objective_eur: s.objective_eur,
            iterations: s.iterations,
            converged: s.converged,
            solve_ms: s.solve_ms,
        }
    }
}

/// The curve (one row per ρ, increasing) and the references (uncontrolled, price-only).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tradeoff {
    pub curve: Vec<TradeoffRow>,
    pub references: Vec<TradeoffRow>,
    /// Session conditions outside the model's training range.
    pub warnings: Vec<String>,
}

/// Solves `session` for `points` values of ρ from 0 to 1, each warm-started from the last.
pub fn tradeoff(
    scheduler: &Scheduler,
    session: &Session,
    path: &str,
    points: usize,
    progress: bool,
) -> Result<Tradeoff> {
    if points < 2 {
        return Err(ConfigError::Invalid {
            path: "--points".into(),
            key: "points".to_string(),
            value: points.to_string(),
            fix: "at least 2 points (ρ = 0 and ρ = 1) are needed".to_string(),
        }
        .into());
    }
    let bar = if progress {
        ProgressBar::new(points as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} ρ {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut curve = Vec::with_capacity(points);
    let mut warm: Option<Vec<f64>> = None;
    let mut last: Option<Schedule> = None;
    for i in 0..points {
        let rho = i as f64 / (points - 1) as f64;
        let mut prepared = scheduler.prepare(&session.with_rho(rho)?, path)?;
        let schedule = scheduler.solve(&mut prepared, warm.as_deref())?;
        bar.set_message(format!("ρ = {rho:.2}: {} iterations", schedule.iterations));
        bar.inc(1);
        curve.push(TradeoffRow::of(format!("rho={rho:.2}"), &schedule));
        warm = Some(schedule.point());
        last = Some(schedule);
    }
    bar.finish_and_clear();
    let prepared = scheduler.prepare(session, path)?;
    let uncontrolled = describe(&prepared, prepared.bounds.uncontrolled(session.file.e_des));
    let mut references = vec![TradeoffRow::of("uncontrolled".to_string(), &uncontrolled)];
    if let Some(price_only) = last {
        let mut row = TradeoffRow::of("price-only".to_string(), &price_only);
        row.rho = session.file.rho;
        row.objective_eur = prepared
            .objective
            .evaluate(&price_only.point())
            .0
            .objective(session.file.rho);
        references.push(row);
    }
    Ok(Tradeoff {
        curve,
        references,
        warnings: prepared.warnings.clone(),
    })
}

fn table(rows: &[&TradeoffRow]) -> PolarsResult<DataFrame> {
    df!(
        "label" => rows.iter().map(|r| r.label.clone()).collect::<Vec<_>>(),
        "rho" => rows.iter().map(|r| r.rho).collect::<Vec<_>>(),
        "v2g_cost_eur" => rows.iter().map(|r| r.v2g_cost_eur).collect::<Vec<_>>(),
        "degradation_cost_eur" => rows.iter().map(|r| r.degradation_cost_eur).collect::<Vec<_>>(),
        "idle_degradation_eur" => rows.iter().map(|r| r.idle_degradation_eur).collect::<Vec<_>>(),
        "schedule_wear_eur" => rows.iter().map(|r| r.schedule_wear_eur).collect::<Vec<_>>(),
        "wear_eur_per_kwh" => rows.iter().map(|r| r.wear_eur_per_kwh).collect::<Vec<_>>(),
        "max_simultaneous_kw" => rows.iter().map(|r| r.max_simultaneous_kw).collect::<Vec<_>>(),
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
    let result = tradeoff(&scheduler, &session, &path, points, !json)?;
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
                "idle degradation (calendar ageing at zero power, every row): {:.4} €; reference rows show J at the session's ρ = {:.2}",
                first.idle_degradation_eur, session.file.rho
            );
        }
        println!("tradeoff.csv, tradeoff.png in {}", out.display());
    }
    Ok(())
}
