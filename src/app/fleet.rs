//! `v2g fleet`: schedule a parking lot of EV sessions in parallel.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use polars::prelude::*;
use serde::Serialize;

use crate::checkpoint::load_model;
use crate::config::read_toml;
use crate::data::tables::write_csv;
use crate::schedule::Algorithm;
use crate::schedule::fleet::{FleetResult, read_rows, schedule_fleet};
use crate::schedule::session::SessionFile;

/// Sums over the rows that were scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Totals {
    pub sessions: usize,
    pub scheduled: usize,
    pub failed: usize,
    pub v2g_cost_eur: f64,
    pub degradation_cost_eur: f64,
    pub idle_degradation_eur: f64,
    pub schedule_wear_eur: f64,
    pub objective_eur: f64,
    pub seconds: f64,
    pub sessions_per_second: f64,
}

fn totals(results: &[FleetResult], seconds: f64) -> Totals {
    let done: Vec<_> = results.iter().filter_map(|r| r.schedule.as_ref()).collect();
    Totals {
        sessions: results.len(),
        scheduled: done.len(),
        failed: results.len() - done.len(),
        v2g_cost_eur: done.iter().map(|s| s.v2g_cost_eur).sum(),
        degradation_cost_eur: done.iter().map(|s| s.degradation_cost_eur).sum(),
        idle_degradation_eur: done.iter().map(|s| s.idle_degradation_eur).sum(),
        schedule_wear_eur: done.iter().map(|s| s.schedule_wear_eur).sum(),
        objective_eur: done.iter().map(|s| s.objective_eur).sum(),
        seconds,
        sessions_per_second: results.len() as f64 / seconds.max(1e-9),
    }
}

fn results_table(results: &[FleetResult], totals: &Totals) -> PolarsResult<DataFrame> {
    let pick = |f: &dyn Fn(&crate::schedule::Schedule) -> f64| -> Vec<Option<f64>> {
        results.iter().map(|r| r.schedule.as_ref().map(f)).collect()
    };
    let mut id: Vec<String> = results.iter().map(|r| r.id.clone()).collect();
    let mut status: Vec<String> = results.iter().map(|r| r.status.to_string()).collect();
    let mut reason: Vec<String> = results.iter().map(|r| r.reason.clone()).collect();
    let mut v2g = pick(&|s| s.v2g_cost_eur);
    let mut degradation = pick(&|s| s.degradation_cost_eur);
    let mut idle = pick(&|s| s.idle_degradation_eur);
    let mut wear = pick(&|s| s.schedule_wear_eur);
    let wear_per_kwh = pick(&|s| s.wear_eur_per_kwh);
    let simultaneous = pick(&|s| s.max_simultaneous_kw);
    let warnings: Vec<String> = results
        .iter()
        .map(|r| {
            r.schedule
                .as_ref()
                .map(|s| s.warnings.join("; "))
                .unwrap_or_default()
        })
        .chain(std::iter::once(String::new()))
        .collect();
    let mut objective = pick(&|s| s.objective_eur);
    let final_energy = pick(&|s| s.energy_pu.last().copied().unwrap_or(f64::NAN));
    let iterations = pick(&|s| s.iterations as f64);
    let solve_ms = pick(&|s| s.solve_ms);
    id.push("TOTAL".to_string());
    status.push(format!(
        "{} of {} scheduled",
        totals.scheduled, totals.sessions
    ));
    reason.push(String::new());
    v2g.push(Some(totals.v2g_cost_eur));
    degradation.push(Some(totals.degradation_cost_eur));
    idle.push(Some(totals.idle_degradation_eur));
    wear.push(Some(totals.schedule_wear_eur));
    objective.push(Some(totals.objective_eur));
    let pad = |mut v: Vec<Option<f64>>| {
        v.push(None);
        v
    };
    df!(
        "id" => id,
        "status" => status,
        "reason" => reason,
        "v2g_cost_eur" => v2g,
        "degradation_cost_eur" => degradation,
        "idle_degradation_eur" => idle,
        "schedule_wear_eur" => wear,
        "wear_eur_per_kwh" => pad(wear_per_kwh),
        "max_simultaneous_kw" => pad(simultaneous),
        "objective_eur" => objective,
        "final_energy_pu" => pad(final_energy),
        "iterations" => pad(iterations),
        "solve_ms" => pad(solve_ms),
        "warnings" => warnings,
    )
}

fn profiles_table(results: &[FleetResult]) -> PolarsResult<DataFrame> {
    let (mut id, mut t, mut start_h, mut power, mut energy) =
        (vec![], vec![], vec![], vec![], vec![]);
    for r in results {
        if let Some(s) = &r.schedule {
            for (i, p) in s.power_kw.iter().enumerate() {
                id.push(r.id.clone());
                t.push(i as u32);
                start_h.push(i as f64 * s.dt_h);
                power.push(*p);
                energy.push(s.energy_pu[i + 1]);
            }
        }
    }
    df!("id" => id, "t" => t, "start_h" => start_h, "power_kw" => power, "energy_pu" => energy)
}

/// `results.csv` → `results-profiles.csv`.
pub fn profiles_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "results".into());
    out.with_file_name(format!("{stem}-profiles.csv"))
}

pub fn run(
    checkpoint: &Path,
    sessions: &Path,
    session: &Path,
    algorithm: Algorithm,
    out: &Path,
    json: bool,
) -> Result<()> {
    let (model, device) = load_model(checkpoint)?;
    let base: SessionFile = read_toml(session)?;
    // A bad base session is reported once, before any row, even where rows override the
    // offending field.
    crate::schedule::session::Session::resolve(
        base.clone(),
        session,
        &crate::schedule::series::SeriesCache::default(),
    )?;
    let rows = read_rows(sessions)?;
    let bar = if json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(rows.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} sessions [{elapsed_precise}<{eta_precise}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let clock = Instant::now();
    let results = schedule_fleet(&model, &device, algorithm, &base, session, &rows, &|| {
        bar.inc(1)
    });
    let seconds = clock.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let totals = totals(&results, seconds);
    write_csv(out, &mut results_table(&results, &totals)?)?;
    write_csv(&profiles_path(out), &mut profiles_table(&results)?)?;
    if json {
        #[derive(Serialize)]
        struct Report<'a> {
            totals: Totals,
            rows: Vec<Row<'a>>,
        }
        #[derive(Serialize)]
        struct Row<'a> {
            #[serde(flatten)]
            result: &'a FleetResult,
            v2g_cost_eur: Option<f64>,
            degradation_cost_eur: Option<f64>,
            idle_degradation_eur: Option<f64>,
            schedule_wear_eur: Option<f64>,
            wear_eur_per_kwh: Option<f64>,
            max_simultaneous_kw: Option<f64>,
            objective_eur: Option<f64>,
            warnings: Vec<String>,
        }
        let rows = results
            .iter()
            .map(|r| Row {
                result: r,
                v2g_cost_eur: r.schedule.as_ref().map(|s| s.v2g_cost_eur),
                degradation_cost_eur: r.schedule.as_ref().map(|s| s.degradation_cost_eur),
                idle_degradation_eur: r.schedule.as_ref().map(|s| s.idle_degradation_eur),
                schedule_wear_eur: r.schedule.as_ref().map(|s| s.schedule_wear_eur),
                wear_eur_per_kwh: r.schedule.as_ref().map(|s| s.wear_eur_per_kwh),
                max_simultaneous_kw: r.schedule.as_ref().map(|s| s.max_simultaneous_kw),
                objective_eur: r.schedule.as_ref().map(|s| s.objective_eur),
                warnings: r
                    .schedule
                    .as_ref()
                    .map(|s| s.warnings.clone())
                    .unwrap_or_default(),
            })
            .collect();
        println!("{}", serde_json::to_string(&Report { totals, rows })?);
    } else {
        for r in results.iter().filter(|r| r.schedule.is_none()) {
            eprintln!("{} (row {}): {}: {}", r.id, r.row, r.status, r.reason);
        }
        println!(
            "{} of {} sessions scheduled in {:.2} s ({:.0} sessions/s); totals: V2G cost {:.2} €, degradation cost {:.2} € (idle {:.2} € + schedule wear {:.2} €), objective {:.2} €",
            totals.scheduled,
            totals.sessions,
            seconds,
            totals.sessions_per_second,
            totals.v2g_cost_eur,
            totals.degradation_cost_eur,
            totals.idle_degradation_eur,
            totals.schedule_wear_eur,
            totals.objective_eur
        );
        println!("{} and {}", out.display(), profiles_path(out).display());
    }
    if totals.scheduled == 0 && totals.sessions > 0 {
        return Err(crate::schedule::fleet::FleetError::NothingScheduled {
            path: sessions.to_path_buf(),
            rows: totals.sessions,
            results: out.to_path_buf(),
        }
        .into());
    }
    Ok(())
}
