//! A year of one car, day by day, under several policies on the same days and prices.
//!
//! Each day, per policy:
//! 1. The car drives (the day's energy, over `driving_h` hours) and parks unplugged; on a
//!    plug-in day it arrives with e₀ = the energy left, in pu of today's capacity.
//! 2. The policy schedules the session from plug-in to departure, as `v2g schedule` would
//!    with the day's prices, temperatures and the battery's current state.
//! 3. The state advances: age by one day; efc by the cell-side energy moved (charging,
//!    discharging and driving) ÷ (2 × nominal capacity); the state of health by the fade the
//!    model predicts for the session, the driving and the unplugged hours; the history
//!    temperature by the day's mean temperature (a running mean over the age). The next
//!    day's capacity is state of health × nominal capacity.
//!
//! A model with a window term prices each day as one 24-h window, as its training cells'
//! days were: the drive down and the session's path together set the day's depth and charge
//! moved. The session's schedule is priced (and optimised) on its own window; what the day's
//! window adds to it, the depth the drive takes, is the driving's.
//!
//! A session whose target cannot be reached is scheduled to the closest reachable target
//! (and, when the car arrives below e_min, with e_min lowered to its arrival energy),
//! flagged and counted; it never stops the year.

use chrono::{Datelike, Duration, NaiveDate, NaiveDateTime, Timelike};
use rayon::prelude::*;
use serde::Serialize;

use super::profile::CheckedProfile;
use crate::config::ConfigError;
use crate::model::evaluator::{CellState, RateEvaluator};
use crate::model::{FadeModel, FadeNet};
use crate::schedule::feasible::Infeasible;
use crate::schedule::series::{Columns, SeriesCache};
use crate::schedule::session::{Session, SessionFile, TemperatureSource};
use crate::schedule::{Scheduler, describe};

/// How a day's session is scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Policy {
    /// Full power from plug-in until the target, charging only.
    Uncontrolled,
    /// Charging only (V1G), cheapest: ρ = 1 without discharging.
    Smart,
    /// V2G at the owner's ρ.
    V2g(f64),
    /// V2G for revenue only: ρ = 1.
    PriceOnly,
}

impl Policy {
    /// `uncontrolled`, `smart`, `v2g:0.5` or `price-only`.
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let invalid = |fix: &str| ConfigError::Invalid {
            path: "--policies".into(),
            key: "policies".to_string(),
            value: text.to_string(),
            fix: fix.to_string(),
        };
        match text.trim() {
            "uncontrolled" => Ok(Self::Uncontrolled),
            "smart" => Ok(Self::Smart),
            "price-only" => Ok(Self::PriceOnly),
            other => match other.strip_prefix("v2g:").map(str::parse::<f64>) {
                Some(Ok(rho)) if (0.0..=1.0).contains(&rho) => Ok(Self::V2g(rho)),
                Some(_) => Err(invalid(
                    "ρ of v2g:ρ must be a number in [0, 1], e.g. v2g:0.5",
                )),
                None => Err(invalid(
                    "policies are uncontrolled, smart, v2g:ρ (e.g. v2g:0.5) and price-only",
                )),
            },
        }
    }

    pub fn name(&self) -> String {
        match self {
            Self::Uncontrolled => "uncontrolled".into(),
            Self::Smart => "smart".into(),
            Self::V2g(rho) => format!("v2g:{rho}"),
            Self::PriceOnly => "price-only".into(),
        }
    }

    /// ρ and whether the car may feed the grid.
    fn session(&self) -> (f64, bool) {
        match self {
            Self::Uncontrolled | Self::Smart => (1.0, false),
            Self::V2g(rho) => (*rho, true),
            Self::PriceOnly => (1.0, true),
        }
    }
}

/// One day of one policy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Day {
    #[serde(serialize_with = "iso_date")]
    pub date: NaiveDate,
    pub policy: String,
    pub plugged_in: bool,
    /// Energy on arrival and at departure, pu of the day's capacity.
    pub e0: f64,
    pub e_final: f64,
    /// The final energy aimed at (the profile's, or the closest reachable one).
    pub target: f64,
    /// Why the target or e_min was moved, when it was.
    pub flagged: Option<String>,
    /// θ1: what charging cost net of V2G revenue, €.
    pub net_cost_eur: f64,
    /// Σ α⁻ₜ·P⁻ₜ·dt, €.
    pub v2g_revenue_eur: f64,
    /// θ2 of the session and its parts, €.
    pub wear_eur: f64,
    pub idle_degradation_eur: f64,
    pub schedule_wear_eur: f64,
    /// The fade of the driving and the unplugged hours priced at γ, €.
    pub unplugged_wear_eur: f64,
    /// The cycling part of the session's and the driving's wear, €: the rest of
    /// `wear_eur + unplugged_wear_eur` is calendar ageing.
    pub cycling_wear_eur: f64,
    pub throughput_kwh: f64,
    /// After the day.
    pub capacity_kwh: f64,
    pub state_of_health: f64,
    pub efc: f64,
    pub age_days: f64,
    pub warnings: Vec<String>,
    /// The battery at the start of the day.
    #[serde(skip)]
    pub before: Battery,
}

fn iso_date<S: serde::Serializer>(date: &NaiveDate, out: S) -> Result<S::Ok, S::Error> {
    out.serialize_str(&date.to_string())
}

/// The battery carried from one day to the next.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Battery {
    pub age_days: f64,
    pub efc: f64,
    pub state_of_health: f64,
    /// The mean temperature the battery has lived at, °C.
    pub history_temperature_c: f64,
    /// Energy at the last departure, kWh.
    pub energy_kwh: f64,
}

impl Battery {
    /// The battery on 1 January, full to the departure target, having lived at the
    /// profile's history temperature (or, without one, at the year's mean temperature).
    pub fn at_start(profile: &CheckedProfile, climate: &YearClimate) -> Self {
        let f = &profile.file;
        Self {
            age_days: f.age_days,
            efc: f.efc,
            state_of_health: f.state_of_health,
            history_temperature_c: f.history_temperature_c.unwrap_or_else(|| climate.mean()),
            energy_kwh: f.target.e_des * f.state_of_health * f.capacity_kwh,
        }
    }

    /// Energy on arrival after the driving of `date`, pu of the day's capacity (≥ 0).
    pub fn arrival_energy(&self, profile: &CheckedProfile, date: NaiveDate) -> f64 {
        let capacity = self.state_of_health * profile.file.capacity_kwh;
        ((self.energy_kwh - profile.driven_kwh(date)) / capacity).max(0.0)
    }
}

/// Hourly temperatures of one year, looked up by day of year and hour of the profile's clock.
#[derive(Debug, Clone)]
pub struct YearClimate {
    hourly: Option<Vec<f64>>,
    celsius: f64,
}

impl YearClimate {
    pub fn load(profile: &CheckedProfile, cache: &SeriesCache) -> anyhow::Result<Self> {
        let t = &profile.file.temperature;
        let Some(file) = &t.file else {
            return Ok(Self {
                hourly: None,
                celsius: t.celsius.unwrap_or(f64::NAN),
            });
        };
        let columns = Columns {
            time: &t.time_column,
            value: &t.value_column,
            time_key: "temperature.time_column",
            value_key: "temperature.value_column",
        };
        let series = cache.get(file, &columns)?;
        let hours = 365 * 24;
        let (first, rows) = series.span().unwrap_or((Default::default(), 0));
        if rows < hours || first.ordinal() != 1 || first.hour() != 0 {
            return Err(ConfigError::Invalid {
                path: file.clone(),
                key: "temperature.file".to_string(),
                value: format!("{rows} rows from {}", first.to_rfc3339()),
                fix: "a year of hourly temperatures from 1 January 00:00 (8760 rows)".to_string(),
            }
            .into());
        }
        Ok(Self {
            hourly: Some(series.window(&first.to_rfc3339(), hours, 0)?),
            celsius: f64::NAN,
        })
    }

    /// The year's mean temperature, °C.
    pub fn mean(&self) -> f64 {
        match &self.hourly {
            Some(h) => h.iter().sum::<f64>() / h.len().max(1) as f64,
            None => self.celsius,
        }
    }

    /// The temperature at a time of the profile's clock.
    pub fn at(&self, local: NaiveDateTime) -> f64 {
        match &self.hourly {
            Some(h) => h[(local.ordinal0().min(364) * 24 + local.hour()) as usize],
            None => self.celsius,
        }
    }
}

/// The session of `date` under `policy` for a car in state `battery` (plugged-in days only):
/// the day's prices from plug-in, its temperatures, the battery's age, efc and capacity,
/// and e_min lowered to the arrival energy when the car arrives below it.
pub fn day_session(
    profile: &CheckedProfile,
    climate: &YearClimate,
    policy: Policy,
    date: NaiveDate,
    battery: &Battery,
) -> Option<SessionFile> {
    if !profile.plugs_in(date) {
        return None;
    }
    let f = &profile.file;
    let e0 = battery.arrival_energy(profile, date);
    let (rho, allow_discharge) = policy.session();
    let steps = (profile.plugged_h / f.dt_h).round() as usize;
    let arrival = date.and_time(profile.arrive);
    let utc_start = arrival - Duration::minutes((f.utc_offset_h * 60.0).round() as i64);
    let mut tariff = f.tariff.clone();
    tariff.start = Some(format!("{}Z", utc_start.format("%Y-%m-%dT%H:%M:%S")));
    let temperatures = (0..steps)
        .map(|t| climate.at(arrival + Duration::minutes((t as f64 * f.dt_h * 60.0) as i64)))
        .collect();
    Some(SessionFile {
        horizon_h: profile.plugged_h,
        dt_h: f.dt_h,
        capacity_kwh: battery.state_of_health * f.capacity_kwh,
        e_min: f.e_min.min(e0),
        e_max: f.e_max,
        e0,
        e_des: f.target.e_des,
        eps: f.target.eps,
        p_max_kw: f.p_max_kw,
        allow_discharge,
        efficiency: f.efficiency,
        eta: f.eta,
        eta_charge: f.eta_charge,
        eta_discharge: f.eta_discharge,
        gamma_eur_per_kwh: f.gamma_eur_per_kwh,
        age_days: battery.age_days,
        efc: Some(battery.efc),
        history_temperature_c: Some(battery.history_temperature_c),
        soh: Some(battery.state_of_health),
        rho,
        tariff,
        temperature: TemperatureSource {
            values_c: Some(temperatures),
            ..TemperatureSource::default()
        },
    })
}

/// Which days to simulate: the first `days` (default all) of `year`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    pub year: i32,
    pub days: Option<usize>,
}

/// Runs `policies` over the days of `span`; `progress` is called
/// once per day and policy.
/// Policies run in parallel, each with its own copy of the model; the days of one policy are
/// chained.
pub fn simulate(
    model: &FadeModel<FadeNet>,
    device: &burn::tensor::Device,
    profile: &CheckedProfile,
    path: &std::path::Path,
    span: Span,
    policies: &[Policy],
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Vec<Vec<Day>>> {
    let Span { year, days } = span;
    let cache = SeriesCache::default();
    let climate = YearClimate::load(profile, &cache)?;
    let first = NaiveDate::from_ymd_opt(year, 1, 1).ok_or_else(|| ConfigError::Invalid {
        path: "--year".into(),
        key: "year".to_string(),
        value: year.to_string(),
        fix: "a calendar year, e.g. 2024".to_string(),
    })?;
    let days: Vec<NaiveDate> = first
        .iter_days()
        .take_while(|d| d.year() == year)
        .take(days.unwrap_or(usize::MAX))
        .collect();
    policies
        .par_iter()
        .map(|policy| {
            let model = model.clone();
            let scheduler = Scheduler::new(&model, device.clone())?;
            let evaluator = RateEvaluator::new(&model)?;
            let mut battery = Battery::at_start(profile, &climate);
            days.iter()
                .map(|&date| {
                    let day = run_day(
                        &scheduler,
                        &evaluator,
                        profile,
                        path,
                        &climate,
                        &cache,
                        *policy,
                        date,
                        &mut battery,
                    );
                    progress();
                    day
                })
                .collect()
        })
        .collect()
}

/// The span of the state of charge over one day: from the last departure down to the
/// arrival, then along the session's path (pu of today's capacity).
#[derive(Debug, Clone, Copy, PartialEq)]
struct DayWindow {
    high: f64,
    low: f64,
}

impl DayWindow {
    /// The day's drive from `departure` down to `arrival`.
    fn driven(departure: f64, arrival: f64) -> Self {
        Self {
            high: departure.max(arrival),
            low: departure.min(arrival),
        }
    }

    /// Widens the span to a session's energy path.
    fn follow(&mut self, energy: &[f64]) {
        for &e in energy {
            self.high = self.high.max(e);
            self.low = self.low.min(e);
        }
    }

    /// The depth of the day's cycle, max − min.
    fn depth(&self) -> f64 {
        self.high - self.low
    }
}

/// Simulates `date` for `policy`, advancing `battery`.
#[allow(clippy::too_many_arguments)]
fn run_day(
    scheduler: &Scheduler,
    evaluator: &RateEvaluator,
    profile: &CheckedProfile,
    path: &std::path::Path,
    climate: &YearClimate,
    cache: &SeriesCache,
    policy: Policy,
    date: NaiveDate,
    battery: &mut Battery,
) -> anyhow::Result<Day> {
    let f = &profile.file;
    let before = *battery;
    let capacity = battery.state_of_health * f.capacity_kwh;
    let driven = profile.driven_kwh(date);
    let departure_level = battery.energy_kwh / capacity;
    let e0 = battery.arrival_energy(profile, date);
    let plugged = profile.plugs_in(date);
    let arrival = date.and_time(profile.arrive);
    let mut day = Day {
        date,
        policy: policy.name(),
        plugged_in: plugged,
        e0,
        e_final: e0,
        target: f.target.e_des,
        flagged: None,
        net_cost_eur: 0.0,
        v2g_revenue_eur: 0.0,
        wear_eur: 0.0,
        idle_degradation_eur: 0.0,
        schedule_wear_eur: 0.0,
        unplugged_wear_eur: 0.0,
        cycling_wear_eur: 0.0,
        throughput_kwh: 0.0,
        capacity_kwh: capacity,
        state_of_health: battery.state_of_health,
        efc: battery.efc,
        age_days: battery.age_days,
        warnings: Vec::new(),
        before,
    };
    let mut session_fade = 0.0;
    let mut moved_kwh = driven;
    let mut day_span = DayWindow::driven(departure_level.min(1.0), e0);
    let mut session_span = DayWindow::driven(e0, e0);
    let mut session_hours = 0.0;
    let mut session_temperature_h = 0.0;
    if let Some(mut file) = day_session(profile, climate, policy, date, battery) {
        if e0 < f.e_min {
            day.flagged = Some(format!(
                "arrived at {e0:.3} pu, below e_min = {}: e_min lowered for the day",
                f.e_min
            ));
        }
        let label = format!("{} ({}, {})", path.display(), date, policy.name());
        let session = Session::resolve(file.clone(), std::path::Path::new(&label), cache)?;
        let mut prepared = match scheduler.prepare(&session, &label) {
            Ok(p) => p,
            Err(e) => match e.downcast_ref::<Infeasible>().and_then(|i| i.reachable) {
                Some((lo, hi)) => {
                    let target = file.e_des.clamp(lo, hi);
                    day.flagged = Some(format!(
                        "target {:.3} pu unreachable (reachable [{lo:.3}, {hi:.3}]): aimed at {target:.3}",
                        file.e_des
                    ));
                    file.e_des = target;
                    file.eps = 0.0;
                    let session = Session::resolve(file, std::path::Path::new(&label), cache)?;
                    scheduler.prepare(&session, &label)?
                }
                None => return Err(e),
            },
        };
        day.target = prepared.session.file.e_des;
        let schedule = match policy {
            Policy::Uncontrolled => describe(
                &prepared,
                prepared.bounds.uncontrolled(prepared.session.file.e_des),
            ),
            _ => scheduler.solve(&mut prepared, None)?,
        };
        let dt = f.dt_h;
        day.net_cost_eur = schedule.v2g_cost_eur;
        day.v2g_revenue_eur = schedule
            .discharge_kw
            .iter()
            .zip(&schedule.export_eur_per_kwh)
            .map(|(p, a)| p * a * dt)
            .sum();
        day.wear_eur = schedule.degradation_cost_eur;
        day.idle_degradation_eur = schedule.idle_degradation_eur;
        day.schedule_wear_eur = schedule.schedule_wear_eur;
        day.cycling_wear_eur = schedule.cycling_degradation_eur;
        day.throughput_kwh = schedule.throughput_kwh;
        day.e_final = schedule.energy_pu.last().copied().unwrap_or(e0);
        day.warnings = schedule.warnings.clone();
        session_fade = schedule.fade.iter().sum::<f64>() + schedule.depth_fade.iter().sum::<f64>();
        moved_kwh += schedule
            .energy_pu
            .windows(2)
            .map(|w| (w[1] - w[0]).abs() * capacity)
            .sum::<f64>();
        day_span.follow(&schedule.energy_pu);
        session_span.follow(&schedule.energy_pu);
        session_hours = dt * schedule.temperature_c.len() as f64;
        session_temperature_h = dt * schedule.temperature_c.iter().sum::<f64>();
    }
    // Driving and parking outside the session, at the mean of the departure and arrival
    // energy and the mean temperature of those hours.
    let unplugged_h = if plugged {
        24.0 - profile.plugged_h
    } else {
        24.0
    };
    let driving_h = f.driving.driving_h.min(unplugged_h);
    let back = if plugged {
        arrival
    } else {
        date.and_hms_opt(23, 0, 0).unwrap_or(arrival)
    };
    let mean_temperature = (0..unplugged_h.ceil() as i64)
        .map(|h| climate.at(back - Duration::hours(h + 1)))
        .sum::<f64>()
        / unplugged_h.ceil().max(1.0);
    let state = CellState {
        age_days: battery.age_days,
        temperature_c: mean_temperature,
        efc: battery.efc,
        history_temperature_c: Some(battery.history_temperature_c),
    };
    let soc = 0.5 * (departure_level.min(1.0) + e0);
    // The model's C-rate and charge are per unit of the capacity when new.
    let drive_rate = -driven / (f.capacity_kwh * driving_h.max(1e-9));
    let driving = evaluator.parts(&state, soc, drive_rate);
    let day_state = CellState {
        temperature_c: (session_temperature_h + unplugged_h * mean_temperature)
            / (session_hours + unplugged_h).max(1e-9),
        ..state
    };
    // The day's window less the session's alone, both at the day's state: the depth and
    // charge the drive adds (0 without a window term).
    let window_fade = |span: DayWindow, moved_kwh: f64| {
        evaluator
            .window_fade(&day_state, span.depth(), moved_kwh / f.capacity_kwh)
            .unwrap_or(0.0)
    };
    let drive_window_fade =
        window_fade(day_span, moved_kwh) - window_fade(session_span, moved_kwh - driven);
    let driving_cycling_fade = driving_h * driving.cycling_per_h + drive_window_fade;
    let unplugged_fade = driving_h * driving.calendar_per_h
        + driving_cycling_fade
        + (unplugged_h - driving_h) * evaluator.parts(&state, soc, 0.0).total_per_h();
    // Priced as the session's θ2: γ × the capacity when new × the fade (a fraction of it).
    let price = f.gamma_eur_per_kwh * f.capacity_kwh;
    day.unplugged_wear_eur = price * unplugged_fade;
    day.cycling_wear_eur += price * driving_cycling_fade;

    // The day joins the history: its mean temperature weighted by one day in age + 1.
    battery.history_temperature_c = (battery.history_temperature_c * battery.age_days
        + day_state.temperature_c)
        / (battery.age_days + 1.0);
    battery.age_days += 1.0;
    battery.efc += moved_kwh / (2.0 * f.capacity_kwh);
    battery.state_of_health -= session_fade + unplugged_fade;
    let new_capacity = battery.state_of_health * f.capacity_kwh;
    battery.energy_kwh = day.e_final * capacity;
    battery.energy_kwh = battery.energy_kwh.min(new_capacity);
    day.capacity_kwh = new_capacity;
    day.state_of_health = battery.state_of_health;
    day.efc = battery.efc;
    day.age_days = battery.age_days;
    Ok(day)
}

#[cfg(test)]
mod tests {
    use super::DayWindow;

    #[test]
    fn a_day_spans_the_drive_down_and_the_session_path() {
        // Left at 0.8, driven down to 0.7, then sold to 0.5 and charged to 0.75.
        let mut day = DayWindow::driven(0.8, 0.7);
        assert!((day.depth() - 0.1).abs() < 1e-12);
        day.follow(&[0.7, 0.5, 0.75]);
        assert!((day.depth() - 0.3).abs() < 1e-12);
        // The session alone spans 0.5 … 0.75; above the departure level the path sets the top.
        let mut session = DayWindow::driven(0.7, 0.7);
        session.follow(&[0.7, 0.5, 0.75]);
        assert!((session.depth() - 0.25).abs() < 1e-12);
        day.follow(&[0.9]);
        assert!((day.depth() - 0.4).abs() < 1e-12);
    }
}
