//! User-centric smart charging: the session, its feasible set Ω, the objective J and the
//! projected-gradient solver (burn autodiff for ∇J, clarabel for Π_Ω).

pub mod conic;
pub mod feasible;
pub mod fleet;
pub mod objective;
pub mod omega;
pub mod pgd;
pub mod projection;
pub mod range;
pub mod series;
pub mod session;

use std::time::Instant;

use anyhow::Result;
use burn::tensor::Device;
use serde::Serialize;

use crate::model::{FadeModel, FadeNet};
use feasible::Bounds;
use objective::{Costs, Objective};
use pgd::{PgdSettings, Timings};
use projection::Projector;
use session::Session;

/// One optimised (or reference) schedule with everything a user reads off it.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Schedule {
    pub rho: f64,
    pub dt_h: f64,
    pub power_kw: Vec<f64>,
    /// e₀ … e_T, per unit.
    pub energy_pu: Vec<f64>,
    /// Relative capacity fade of each interval (fraction of Q₀).
    pub fade: Vec<f64>,
    pub tariff_eur_per_kwh: Vec<f64>,
    pub temperature_c: Vec<f64>,
    pub v2g_cost_eur: f64,
    pub degradation_cost_eur: f64,
    /// θ2 of the same session at zero power: calendar ageing only, €.
    pub idle_degradation_eur: f64,
    /// θ2 minus the idle part: the wear this schedule adds, €.
    pub schedule_wear_eur: f64,
    /// Schedule wear per kWh of energy throughput Σ|Pₜ|·dt (NaN/null when nothing flows).
    pub wear_eur_per_kwh: f64,
    /// Σ|Pₜ|·dt, kWh at the charger.
    pub throughput_kwh: f64,
    pub objective_eur: f64,
    pub iterations: usize,
    pub converged: bool,
    pub grad_map_norm: f64,
    pub stopped_by: Option<String>,
    pub solve_ms: f64,
    pub timings: Timings,
    /// Largest constraint violation of Ω (0 inside).
    pub violation: f64,
    /// Session conditions outside the model's training range.
    pub warnings: Vec<String>,
}

/// Solves sessions with one model; build once, schedule many times.
pub struct Scheduler<'a> {
    pub model: &'a FadeModel<FadeNet>,
    pub device: Device,
    pub settings: PgdSettings,
}

/// The problem data of one session: Ω checked non-empty, its projector and J.
pub struct Prepared<'a> {
    pub session: Session,
    pub bounds: Bounds,
    pub projector: Projector,
    pub objective: Objective<'a>,
    /// θ2 at zero power.
    pub idle_degradation_eur: f64,
    /// Session conditions outside the model's training range.
    pub warnings: Vec<String>,
}

impl<'a> Scheduler<'a> {
    /// A scheduler with the default PGD settings.
    pub fn new(model: &'a FadeModel<FadeNet>, device: Device) -> Self {
        Self {
            model,
            device,
            settings: PgdSettings::default(),
        }
    }

    /// Checks the session's inputs and Ω, and builds the projector and objective of
    /// `session` (`path` names the session in errors).
    pub fn prepare(&self, session: &Session, path: &str) -> Result<Prepared<'a>> {
        range::require_inputs(&self.model.norm, session, path)?;
        let warnings = range::warnings(&self.model.norm, session);
        let bounds = Bounds::of(session);
        bounds.check()?;
        let projector = Projector::new(&bounds)?;
        let objective = Objective::new(self.model, session, &self.device);
        let idle_degradation_eur = objective
            .evaluate(&vec![0.0; session.steps])?
            .0
            .degradation_cost_eur;
        Ok(Prepared {
            session: session.clone(),
            bounds,
            projector,
            objective,
            idle_degradation_eur,
            warnings,
        })
    }

    /// Optimises a prepared session from `start` (default: uncontrolled charging).
    pub fn solve(&self, prepared: &mut Prepared, start: Option<&[f64]>) -> Result<Schedule> {
        let clock = Instant::now();
        let uncontrolled;
        let start = match start {
            Some(s) => s,
            None => {
                uncontrolled = prepared.bounds.uncontrolled(prepared.session.file.e_des);
                &uncontrolled
            }
        };
        let result = pgd::solve(
            &prepared.objective,
            &mut prepared.projector,
            start,
            &self.settings,
        )?;
        let solve_ms = clock.elapsed().as_secs_f64() * 1e3;
        let mut schedule = describe(prepared, result.power_kw.clone())?;
        schedule.iterations = result.iterations;
        schedule.converged = result.converged;
        schedule.grad_map_norm = result.grad_map_norm;
        schedule.stopped_by = result.stopped_by;
        schedule.solve_ms = solve_ms;
        schedule.timings = result.timings;
        Ok(schedule)
    }

    /// Prepares and optimises in one call.
    pub fn schedule(&self, session: &Session, path: &str) -> Result<Schedule> {
        let mut prepared = self.prepare(session, path)?;
        self.solve(&mut prepared, None)
    }
}

/// Costs, energy and fade of a given power profile (no optimisation).
pub fn describe(prepared: &Prepared, power_kw: Vec<f64>) -> Result<Schedule> {
    let session = &prepared.session;
    let (costs, fade): (Costs, Vec<f64>) = prepared.objective.evaluate(&power_kw)?;
    let throughput_kwh: f64 = power_kw.iter().map(|p| p.abs() * session.file.dt_h).sum();
    let schedule_wear_eur = costs.degradation_cost_eur - prepared.idle_degradation_eur;
    Ok(Schedule {
        rho: session.file.rho,
        dt_h: session.file.dt_h,
        energy_pu: prepared.bounds.energy(&power_kw),
        violation: prepared.bounds.violation(&power_kw),
        fade,
        tariff_eur_per_kwh: session.tariff_eur_per_kwh.clone(),
        temperature_c: session.temperature_c.clone(),
        v2g_cost_eur: costs.v2g_cost_eur,
        degradation_cost_eur: costs.degradation_cost_eur,
        idle_degradation_eur: prepared.idle_degradation_eur,
        schedule_wear_eur,
        wear_eur_per_kwh: if throughput_kwh > 1e-9 {
            schedule_wear_eur / throughput_kwh
        } else {
            f64::NAN
        },
        throughput_kwh,
        objective_eur: costs.objective(session.file.rho),
        power_kw,
        iterations: 0,
        converged: false,
        grad_map_norm: f64::NAN,
        stopped_by: None,
        solve_ms: 0.0,
        timings: Timings::default(),
        warnings: prepared.warnings.clone(),
    })
}
