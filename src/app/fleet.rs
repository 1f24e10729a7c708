//! `v2g fleet`: schedule a parking lot of EV sessions in parallel.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;

use crate::checkpoint::load_model;
use crate::config::read_toml;
use crate::data::tables::write_csv;
use crate::schedule::Algorithm;
use crate::schedule::fleet::{FleetResult, prepare_base, read_rows, schedule_fleet};
use crate::schedule::fleet_results::{Totals, profiles_frame, results_frame};
use crate::schedule::health::HealthSource;
use crate::schedule::session::SessionFile;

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
    let cache = prepare_base(&base, session)?;
    let rows = read_rows(sessions)?;
    let bar = super::progress::bar(
        rows.len(),
        "{bar:30} {pos}/{len} sessions [{elapsed_precise}<{eta_precise}]",
        !json,
    );
    let clock = Instant::now();
    let results = schedule_fleet(&model, &device, algorithm, &base, &cache, &rows, &|| {
        bar.inc(1)
    });
    let seconds = clock.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let totals = Totals::of(&results, seconds);
    write_csv(out, &mut results_frame(&results, Some(&totals))?)?;
    write_csv(&profiles_path(out), &mut profiles_frame(&results)?)?;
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
            cycling_degradation_eur: Option<f64>,
            wear_eur_per_kwh: Option<f64>,
            soh: Option<f64>,
            soh_source: Option<HealthSource>,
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
                cycling_degradation_eur: r.schedule.as_ref().map(|s| s.cycling_degradation_eur),
                wear_eur_per_kwh: r.schedule.as_ref().map(|s| s.wear_eur_per_kwh),
                soh: r.schedule.as_ref().map(|s| s.state_of_health),
                soh_source: r.schedule.as_ref().map(|s| s.state_of_health_source),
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
            "{} of {} sessions scheduled in {:.2} s ({:.0} sessions/s); totals: V2G cost {:.2} €, degradation cost {:.2} € (idle {:.2} € + schedule wear {:.2} €; calendar {:.2} € + cycling {:.2} €), objective {:.2} €",
            totals.scheduled,
            totals.sessions,
            seconds,
            totals.sessions_per_second,
            totals.v2g_cost_eur,
            totals.degradation_cost_eur,
            totals.idle_degradation_eur,
            totals.schedule_wear_eur,
            totals.degradation_cost_eur - totals.cycling_degradation_eur,
            totals.cycling_degradation_eur,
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
