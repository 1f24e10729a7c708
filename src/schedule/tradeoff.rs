//! The ρ trade-off: optimal schedules along ρ ∈ [0, 1] and two reference schedules
//! (uncontrolled charging and the price-only optimum), the library behind `v2g tradeoff`.

use anyhow::Result;
use serde::Serialize;

use super::health::HealthSource;
use super::session::Session;
use super::{Schedule, Scheduler, describe};
use crate::config::ConfigError;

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
    /// θ2's cycling part ([`Schedule::cycling_degradation_eur`]).
    pub cycling_degradation_eur: f64,
    pub wear_eur_per_kwh: f64,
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
            cycling_degradation_eur: s.cycling_degradation_eur,
            wear_eur_per_kwh: s.wear_eur_per_kwh,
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
    /// The state of health every row is priced with, and where it came from.
    pub state_of_health: f64,
    pub state_of_health_source: HealthSource,
    /// Session conditions outside the model's training range.
    pub warnings: Vec<String>,
}

/// Solves `session` for `points` values of ρ from 0 to 1, each warm-started from the last;
/// `progress` is called after each ρ with the schedule found.
pub fn tradeoff(
    scheduler: &Scheduler,
    session: &Session,
    path: &str,
    points: usize,
    progress: &dyn Fn(&Schedule),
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
    let mut curve = Vec::with_capacity(points);
    let mut warm: Option<Vec<f64>> = None;
    let mut last: Option<Schedule> = None;
    // Ω does not depend on ρ: one Newton QP (the scheduler's pool's at first) serves every
    // point.
    let mut step = None;
    for i in 0..points {
        let rho = i as f64 / (points - 1) as f64;
        let mut prepared = scheduler.prepare_reusing(&session.with_rho(rho)?, path, step)?;
        let schedule = scheduler.solve(&mut prepared, warm.as_deref())?;
        step = prepared.into_newton_step();
        progress(&schedule);
        curve.push(TradeoffRow::of(format!("rho={rho:.2}"), &schedule));
        warm = Some(schedule.point());
        last = Some(schedule);
    }
    if let Some(step) = step {
        scheduler.steps.give(step);
    }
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
    let warnings = prepared.warnings.clone();
    let (state_of_health, state_of_health_source) =
        (prepared.session.state_of_health(), prepared.health);
    scheduler.recycle(prepared);
    Ok(Tradeoff {
        curve,
        references,
        state_of_health,
        state_of_health_source,
        warnings,
    })
}
