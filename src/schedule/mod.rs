//! User-centric smart charging: the session, its feasible set Ω, the objective J and its
//! solvers.
//!
//! - [`newton`] (default): projected Newton on J conditioned on the session in f64
//!   ([`conditioned`]), each step a clarabel QP over Ω in the Hessian's metric; once the
//!   steps' active set settles, a step is one linear solve on it, accepted only when its KKT
//!   conditions hold ([`active_set`]).
//! - [`pgd`]: the reference path, accelerated projected gradient with ∇J from burn's
//!   autodiff through the loaded network ([`objective`]) and clarabel's Euclidean
//!   projection; hundreds of iterations where Newton takes a handful.
//! - [`conic`]: the exact cone program, which certifies either.

pub mod active_set;
pub mod certify;
pub mod conditioned;
pub mod conic;
pub mod depth;
pub mod feasible;
pub mod fleet;
pub mod fleet_results;
pub mod health;
pub mod history;
pub mod newton;
pub mod newton_step;
pub mod objective;
pub mod omega;
pub mod omega_qp;
pub mod pgd;
pub mod problem;
pub mod projection;
pub mod range;
pub mod series;
pub mod session;
pub mod step_pool;
pub mod tradeoff;

use std::time::Instant;

use anyhow::Result;
use burn::tensor::Device;
use serde::Serialize;

use crate::model::evaluator::RateEvaluator;
use crate::model::fade::TensorReadError;
use crate::model::power_laws::PowerLaws;
use crate::model::{FadeModel, FadeNet};
use conditioned::Conditioned;
use feasible::Bounds;
use health::HealthSource;
use newton::NewtonSettings;
use newton_step::NewtonStep;
use objective::{Costs, Objective};
use pgd::{PgdSettings, Timings};
use projection::Projector;
use session::Session;
use step_pool::StepPool;

/// How a session is optimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Projected Newton on J in f64 (fast).
    #[default]
    Newton,
    /// Accelerated projected gradient with burn's autodiff gradient and J in f64 (the
    /// reference path).
    Fista,
}

/// One optimised (or reference) schedule with everything a user reads off it.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Schedule {
    pub rho: f64,
    pub dt_h: f64,
    /// Net power at the charger, P⁺ₜ − P⁻ₜ (kW, + = charging).
    pub power_kw: Vec<f64>,
    /// Power bought, P⁺ₜ ≥ 0 (kW).
    pub charge_kw: Vec<f64>,
    /// Power sold, P⁻ₜ ≥ 0 (kW).
    pub discharge_kw: Vec<f64>,
    /// e₀ … e_T, per unit.
    pub energy_pu: Vec<f64>,
    /// Relative capacity fade of each interval by the rate terms (fraction of Q₀).
    pub fade: Vec<f64>,
    /// The calendar part of each interval's `fade` (fraction of Q₀): the ageing its state of
    /// charge and temperature cause; `fade` minus it is the cycling part.
    pub calendar_fade: Vec<f64>,
    /// Depth fade of each 24-h window from the session's start (fraction of Q₀; empty for
    /// a model without a depth term): θ2 = γ·capacity·(Σ fade + Σ depth_fade).
    pub depth_fade: Vec<f64>,
    /// The depth of each 24-h window (smooth max − min of the energy, per unit).
    pub depth: Vec<f64>,
    /// Day-ahead, import and export prices, €/kWh.
    pub tariff_eur_per_kwh: Vec<f64>,
    pub import_eur_per_kwh: Vec<f64>,
    pub export_eur_per_kwh: Vec<f64>,
    pub temperature_c: Vec<f64>,
    pub v2g_cost_eur: f64,
    pub degradation_cost_eur: f64,
    /// θ2 of the same session at zero power: calendar ageing only, €.
    pub idle_degradation_eur: f64,
    /// θ2 minus the idle part: the wear this schedule adds, €.
    pub schedule_wear_eur: f64,
    /// θ2's calendar part, €: with the state of charge as an input it differs from the idle
    /// part by what the schedule's states of charge add (or save) over resting at e₀.
    pub calendar_degradation_eur: f64,
    /// θ2's cycling part (the rate terms' cycling and the window fade), €:
    /// θ2 = calendar + cycling, and schedule wear = (calendar − idle) + cycling.
    pub cycling_degradation_eur: f64,
    /// Schedule wear per kWh of energy throughput Σ|Pₜ|·dt (NaN/null when nothing flows).
    pub wear_eur_per_kwh: f64,
    /// Σ(P⁺ₜ + P⁻ₜ)·dt, kWh at the charger.
    pub throughput_kwh: f64,
    pub objective_eur: f64,
    /// The solver that found it.
    pub algorithm: Algorithm,
    pub iterations: usize,
    pub converged: bool,
    /// Optimality when the solver stopped: Newton's predicted decrease (€) or FISTA's
    /// gradient-mapping norm (€/kW).
    pub stationarity: f64,
    pub stopped_by: Option<String>,
    pub solve_ms: f64,
    pub timings: Timings,
    /// Largest constraint violation of Ω (0 inside).
    pub violation: f64,
    /// The state of health priced (capacity now ÷ when new): C-rates and charge moved are
    /// `soh` × the energy steps, θ2 is γ·(capacity_kwh/soh)·fade.
    pub state_of_health: f64,
    pub state_of_health_source: HealthSource,
    /// The mean temperature the battery has lived at, as priced, °C (None for a model
    /// without the history input).
    pub history_temperature_c: Option<f64>,
    /// Whether that is the session's `history_temperature_c` (false: the training cells'
    /// history at the session's mean temperature).
    pub history_temperature_given: bool,
    /// Session conditions outside the model's training range.
    pub warnings: Vec<String>,
}

impl Schedule {
    /// θ1 and θ2.
    pub fn costs(&self) -> Costs {
        Costs {
            v2g_cost_eur: self.v2g_cost_eur,
            degradation_cost_eur: self.degradation_cost_eur,
        }
    }

    /// The schedule as the solvers' variable x = (P⁺, P⁻): a warm start.
    pub fn point(&self) -> Vec<f64> {
        self.charge_kw
            .iter()
            .chain(&self.discharge_kw)
            .copied()
            .collect()
    }
}

/// Solves sessions with one model; build once, schedule many times.
pub struct Scheduler<'a> {
    pub model: &'a FadeModel<FadeNet>,
    /// The model's weights in f64 (J, its derivatives and the cone program).
    pub evaluator: RateEvaluator,
    pub device: Device,
    pub algorithm: Algorithm,
    pub newton: NewtonSettings,
    pub fista: PgdSettings,
    /// Newton steps of earlier sessions, taken over by later ones ([`StepPool`]).
    pub steps: StepPool,
}

/// The solver state of a prepared session.
enum Method {
    Newton(NewtonStep),
    Fista {
        objective: Box<Objective>,
        projector: Projector,
    },
}

/// The problem data of one session: Ω checked non-empty, J and the solver's state.
pub struct Prepared<'a> {
    pub session: Session,
    pub bounds: Bounds,
    /// J in f64: the costs every output reports.
    pub objective: Conditioned<'a>,
    method: Method,
    /// θ2 at zero power.
    pub idle_degradation_eur: f64,
    /// Where `session`'s state of health came from.
    pub health: HealthSource,
    /// The history temperature priced (None: the model has no history input).
    pub history: Option<history::History>,
    /// Session conditions outside the model's training range.
    pub warnings: Vec<String>,
}

impl Prepared<'_> {
    /// The Newton solver state, for [`Scheduler::prepare_reusing`] (None for FISTA).
    pub fn into_newton_step(self) -> Option<NewtonStep> {
        match self.method {
            Method::Newton(step) => Some(step),
            Method::Fista { .. } => None,
        }
    }
}

impl<'a> Scheduler<'a> {
    /// A scheduler with the default algorithm and settings.
    pub fn new(model: &'a FadeModel<FadeNet>, device: Device) -> Result<Self, TensorReadError> {
        Ok(Self::with_evaluator(
            model,
            RateEvaluator::new(model)?,
            device,
        ))
    }

    /// A scheduler with the default algorithm around weights already read.
    pub fn with_evaluator(
        model: &'a FadeModel<FadeNet>,
        evaluator: RateEvaluator,
        device: Device,
    ) -> Self {
        Self {
            model,
            evaluator,
            device,
            algorithm: Algorithm::default(),
            newton: NewtonSettings::default(),
            fista: PgdSettings::default(),
            steps: StepPool::default(),
        }
    }

    /// The same scheduler keeping its Newton steps in `steps` (shared with other schedulers).
    pub fn with_steps(self, steps: StepPool) -> Self {
        Self { steps, ..self }
    }

    /// The same scheduler with another algorithm.
    pub fn with_algorithm(self, algorithm: Algorithm) -> Self {
        Self { algorithm, ..self }
    }

    /// Checks the session's inputs and Ω, and builds J and the solver state of `session`
    /// (`path` names the session in errors).
    pub fn prepare(&self, session: &Session, path: &str) -> Result<Prepared<'_>> {
        self.prepare_reusing(session, path, None)
    }

    /// [`Self::prepare`] with the Newton solver state of an earlier session (or, when None,
    /// one from the scheduler's [`StepPool`]), whose QP is reused when its layout fits
    /// ([`NewtonStep::reuse`]): sessions of one length skip clarabel's set-up
    /// ([`Prepared::into_newton_step`] hands it back, [`Self::recycle`] returns it to the
    /// pool).
    pub fn prepare_reusing(
        &self,
        session: &Session,
        path: &str,
        previous: Option<NewtonStep>,
    ) -> Result<Prepared<'_>> {
        range::require_inputs(&self.model.norm, session, path)?;
        // The resolved session is the prepared one: one copy per session.
        let (session, history) = history::resolve(&self.model.norm, session);
        let (session, health) = health::resolve(&self.evaluator, &session);
        let laws = PowerLaws::of(&self.evaluator);
        let warnings = range::warnings(&self.model.norm, &laws, &session);
        let bounds = Bounds::of(&session);
        bounds.check()?;
        let method = match self.algorithm {
            Algorithm::Newton => Method::Newton(match previous.or_else(|| self.steps.take()) {
                Some(step) => step.reuse(&bounds),
                None => NewtonStep::new(&bounds),
            }),
            Algorithm::Fista => Method::Fista {
                objective: Box::new(Objective::new(self.model, &session, &self.device)),
                projector: Projector::new(&bounds)?,
            },
        };
        let objective = Conditioned::new(&self.evaluator, &session);
        let idle_degradation_eur = objective
            .evaluate(&vec![0.0; bounds.variables()])
            .0
            .degradation_cost_eur;
        Ok(Prepared {
            session,
            bounds,
            objective,
            method,
            idle_degradation_eur,
            health,
            history,
            warnings,
        })
    }

    /// Optimises a prepared session from `start` (default: the constant power that reaches
    /// e_des, [`Bounds::even`]; a start outside Ω is projected onto it first).
    pub fn solve(&self, prepared: &mut Prepared, start: Option<&[f64]>) -> Result<Schedule> {
        let clock = Instant::now();
        let start = match start {
            Some(s) => s.to_vec(),
            None => prepared.bounds.even(prepared.session.file.e_des),
        };
        let result = match &mut prepared.method {
            Method::Newton(step) => {
                let start = if prepared.bounds.violation(&start) > START_TOLERANCE {
                    let mut projector = Projector::new(&prepared.bounds)?;
                    problem::Project::project(&mut projector, &start)?.point
                } else {
                    start
                };
                newton::solve(
                    &prepared.objective,
                    &prepared.bounds,
                    step,
                    &start,
                    &self.newton,
                )?
            }
            Method::Fista {
                objective,
                projector,
            } => {
                let reference = problem::ExactValues {
                    values: &prepared.objective,
                    gradients: &**objective,
                };
                pgd::solve(&reference, projector, &start, &self.fista)?
            }
        };
        let solve_ms = clock.elapsed().as_secs_f64() * 1e3;
        // Interior-point residue (|P| < 1e-9 kW) is no power at all.
        let x: Vec<f64> = result
            .power_kw
            .iter()
            .map(|p| if p.abs() < 1e-9 { 0.0 } else { *p })
            .collect();
        let mut schedule = describe(prepared, prepared.bounds.without_round_trips(&x));
        schedule.algorithm = self.algorithm;
        schedule.iterations = result.iterations;
        schedule.converged = result.converged;
        schedule.stationarity = result.stationarity;
        schedule.stopped_by = result.stopped_by;
        schedule.solve_ms = solve_ms;
        schedule.timings = result.timings;
        Ok(schedule)
    }

    /// Returns a prepared session's Newton step to the pool for the next session.
    pub fn recycle(&self, prepared: Prepared) {
        if let Some(step) = prepared.into_newton_step() {
            self.steps.give(step);
        }
    }

    /// Prepares and optimises in one call.
    pub fn schedule(&self, session: &Session, path: &str) -> Result<Schedule> {
        let mut prepared = self.prepare(session, path)?;
        let schedule = self.solve(&mut prepared, None);
        self.recycle(prepared);
        schedule
    }
}

/// Largest violation of Ω (pu or kW) of a start point that Newton takes as it is.
const START_TOLERANCE: f64 = 1e-9;

/// Costs, energy and fade of a given power profile (no optimisation).
pub fn describe(prepared: &Prepared, x: Vec<f64>) -> Schedule {
    let session = &prepared.session;
    let bounds = &prepared.bounds;
    let (costs, fade): (Costs, Vec<f64>) = prepared.objective.evaluate(&x);
    let (depth_fade, depth) = prepared.objective.windows(&x);
    let (calendar_fade, calendar_degradation_eur) = prepared.objective.calendar(&x);
    let throughput_kwh: f64 = x.iter().map(|p| p.abs() * session.file.dt_h).sum();
    let (charge, discharge) = bounds.split(&x);
    let schedule_wear_eur = costs.degradation_cost_eur - prepared.idle_degradation_eur;
    Schedule {
        rho: session.file.rho,
        dt_h: session.file.dt_h,
        energy_pu: bounds.energy(&x),
        violation: bounds.violation(&x),
        power_kw: bounds.net_power(&x),
        charge_kw: charge.to_vec(),
        discharge_kw: discharge.to_vec(),
        import_eur_per_kwh: session.import_eur_per_kwh.clone(),
        export_eur_per_kwh: session.export_eur_per_kwh.clone(),
        fade,
        calendar_fade,
        depth_fade,
        depth,
        tariff_eur_per_kwh: session.tariff_eur_per_kwh.clone(),
        temperature_c: session.temperature_c.clone(),
        v2g_cost_eur: costs.v2g_cost_eur,
        degradation_cost_eur: costs.degradation_cost_eur,
        idle_degradation_eur: prepared.idle_degradation_eur,
        schedule_wear_eur,
        calendar_degradation_eur,
        cycling_degradation_eur: costs.degradation_cost_eur - calendar_degradation_eur,
        wear_eur_per_kwh: if throughput_kwh > 1e-9 {
            schedule_wear_eur / throughput_kwh
        } else {
            f64::NAN
        },
        throughput_kwh,
        objective_eur: costs.objective(session.file.rho),
        algorithm: Algorithm::default(),
        iterations: 0,
        converged: false,
        stationarity: f64::NAN,
        stopped_by: None,
        solve_ms: 0.0,
        timings: Timings::default(),
        state_of_health: session.state_of_health(),
        state_of_health_source: prepared.health,
        history_temperature_c: prepared.history.map(|h| h.temperature_c),
        history_temperature_given: prepared.history.is_some_and(|h| h.given),
        warnings: prepared.warnings.clone(),
    }
}
