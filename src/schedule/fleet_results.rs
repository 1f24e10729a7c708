//! A fleet's results as tables: one row per session (the `results.csv` columns), the
//! totals over the scheduled rows, and the per-interval profiles.

use polars::prelude::*;
use serde::Serialize;

use super::Schedule;
use super::fleet::FleetResult;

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
    pub cycling_degradation_eur: f64,
    pub objective_eur: f64,
    pub seconds: f64,
    pub sessions_per_second: f64,
}

impl Totals {
    /// The totals of `results`, scheduled in `seconds`.
    pub fn of(results: &[FleetResult], seconds: f64) -> Self {
        let done: Vec<_> = results.iter().filter_map(|r| r.schedule.as_ref()).collect();
        Self {
            sessions: results.len(),
            scheduled: done.len(),
            failed: results.len() - done.len(),
            v2g_cost_eur: done.iter().map(|s| s.v2g_cost_eur).sum(),
            degradation_cost_eur: done.iter().map(|s| s.degradation_cost_eur).sum(),
            idle_degradation_eur: done.iter().map(|s| s.idle_degradation_eur).sum(),
            schedule_wear_eur: done.iter().map(|s| s.schedule_wear_eur).sum(),
            cycling_degradation_eur: done.iter().map(|s| s.cycling_degradation_eur).sum(),
            objective_eur: done.iter().map(|s| s.objective_eur).sum(),
            seconds,
            sessions_per_second: results.len() as f64 / seconds.max(1e-9),
        }
    }
}

/// One row per session with the `results.csv` columns (a failed row has its status and
/// reason and no numbers); with `totals`, a last row `TOTAL` holds the sums.
pub fn results_frame(results: &[FleetResult], totals: Option<&Totals>) -> PolarsResult<DataFrame> {
    let pick = |f: &dyn Fn(&Schedule) -> f64| -> Vec<Option<f64>> {
        results.iter().map(|r| r.schedule.as_ref().map(f)).collect()
    };
    let mut id: Vec<String> = results.iter().map(|r| r.id.clone()).collect();
    let mut status: Vec<String> = results.iter().map(|r| r.status.to_string()).collect();
    let mut reason: Vec<String> = results.iter().map(|r| r.reason.clone()).collect();
    let mut v2g = pick(&|s| s.v2g_cost_eur);
    let mut degradation = pick(&|s| s.degradation_cost_eur);
    let mut idle = pick(&|s| s.idle_degradation_eur);
    let mut wear = pick(&|s| s.schedule_wear_eur);
    let mut cycling = pick(&|s| s.cycling_degradation_eur);
    let mut wear_per_kwh = pick(&|s| s.wear_eur_per_kwh);
    let mut soh = pick(&|s| s.state_of_health);
    let mut soh_source: Vec<String> = results
        .iter()
        .map(|r| {
            r.schedule
                .as_ref()
                .map(|s| s.state_of_health_source.name().to_string())
                .unwrap_or_default()
        })
        .collect();
    let mut history: Vec<Option<f64>> = results
        .iter()
        .map(|r| r.schedule.as_ref().and_then(|s| s.history_temperature_c))
        .collect();
    let mut warnings: Vec<String> = results
        .iter()
        .map(|r| {
            r.schedule
                .as_ref()
                .map(|s| s.warnings.join("; "))
                .unwrap_or_default()
        })
        .collect();
    let mut objective = pick(&|s| s.objective_eur);
    let mut final_energy = pick(&|s| s.energy_pu.last().copied().unwrap_or(f64::NAN));
    let mut iterations = pick(&|s| s.iterations as f64);
    let mut solve_ms = pick(&|s| s.solve_ms);
    if let Some(totals) = totals {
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
        cycling.push(Some(totals.cycling_degradation_eur));
        objective.push(Some(totals.objective_eur));
        soh_source.push(String::new());
        for column in [
            &mut wear_per_kwh,
            &mut soh,
            &mut history,
            &mut final_energy,
            &mut iterations,
            &mut solve_ms,
        ] {
            column.push(None);
        }
        warnings.push(String::new());
    }
    df!(
        "id" => id,
        "status" => status,
        "reason" => reason,
        "v2g_cost_eur" => v2g,
        "degradation_cost_eur" => degradation,
        "idle_degradation_eur" => idle,
        "schedule_wear_eur" => wear,
        "cycling_degradation_eur" => cycling,
        "wear_eur_per_kwh" => wear_per_kwh,
        "soh" => soh,
        "soh_source" => soh_source,
        "history_temperature_c" => history,
        "objective_eur" => objective,
        "final_energy_pu" => final_energy,
        "iterations" => iterations,
        "solve_ms" => solve_ms,
        "warnings" => warnings,
    )
}

/// The schedule of every scheduled row, one row per interval.
pub fn profiles_frame(results: &[FleetResult]) -> PolarsResult<DataFrame> {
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
