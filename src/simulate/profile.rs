//! A driver profile for a year of V2G (`configs/commuter.toml`): the car, when it is
//! plugged in, how far it drives and what the owner wants at departure.

use std::path::{Path, PathBuf};

use chrono::{Datelike, NaiveTime, Weekday};
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::data::history::{HISTORY_C_FIX, is_plausible_history_c};
use crate::schedule::session::{Efficiency, TariffSource};

/// The profile file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Nominal (new) usable capacity, kWh.
    pub capacity_kwh: f64,
    /// Capacity at the start of the year as a fraction of the nominal one.
    #[serde(default = "one")]
    pub state_of_health: f64,
    /// Battery age on 1 January, days.
    pub age_days: f64,
    /// Equivalent full cycles done by 1 January.
    pub efc: f64,
    /// The mean cell temperature the battery has lived at by 1 January, °C (read by a
    /// model with the history input; default: the year's mean temperature).
    #[serde(default)]
    pub history_temperature_c: Option<f64>,
    /// Charger power in either direction, kW.
    pub p_max_kw: f64,
    #[serde(default)]
    pub efficiency: Efficiency,
    pub eta: Option<f64>,
    pub eta_charge: Option<f64>,
    pub eta_discharge: Option<f64>,
    #[serde(default = "default_e_min")]
    pub e_min: f64,
    #[serde(default = "default_e_max")]
    pub e_max: f64,
    /// Capacity cost γ, €/kWh.
    pub gamma_eur_per_kwh: f64,
    /// Interval length, h.
    #[serde(default = "default_dt")]
    pub dt_h: f64,
    /// The profile's clock (plug-in times, the temperature file) in hours from UTC: 1 for CET.
    /// Daylight saving time is not applied.
    #[serde(default = "one")]
    pub utc_offset_h: f64,
    /// ρ of the `v2g:ρ` policies run by default.
    pub rho: Vec<f64>,
    pub plug: Plug,
    pub driving: Driving,
    pub target: Target,
    pub tariff: TariffSource,
    pub temperature: YearTemperature,
}

fn one() -> f64 {
    1.0
}
fn default_e_min() -> f64 {
    0.2
}
fn default_e_max() -> f64 {
    0.9
}
fn default_dt() -> f64 {
    0.25
}

/// `[plug]`: when the car stands at a V2G charger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plug {
    /// Plug-in time, "HH:MM" on a whole hour (the tariff file is hourly).
    pub arrive: String,
    /// Departure, "HH:MM"; at or before `arrive` means the next morning.
    pub depart: String,
    /// Days that start with a plug-in.
    pub days: PlugDays,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlugDays {
    EveryDay,
    Weekdays,
    Never,
}

/// `[driving]`: the energy driven per day, as kWh or as km × kWh/km.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Driving {
    pub weekday_kwh: Option<f64>,
    pub weekend_kwh: Option<f64>,
    pub weekday_km: Option<f64>,
    pub weekend_km: Option<f64>,
    pub kwh_per_km: Option<f64>,
    /// Hours spent driving per day (the discharge's C-rate), default 1.
    #[serde(default = "one")]
    pub driving_h: f64,
}

/// `[target]`: the energy wanted at departure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    pub e_des: f64,
    pub eps: f64,
}

/// `[temperature]`: an hourly file covering one year, which stands in for every simulated
/// year by day of year and hour (day 366 takes day 365), or a constant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YearTemperature {
    pub celsius: Option<f64>,
    pub file: Option<PathBuf>,
    #[serde(default = "time_column")]
    pub time_column: String,
    #[serde(default = "value_column")]
    pub value_column: String,
}

fn time_column() -> String {
    "datetime_local_cet".to_string()
}
fn value_column() -> String {
    "temp_2m_c".to_string()
}

/// The checked profile, with its times parsed.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedProfile {
    pub file: Profile,
    pub arrive: NaiveTime,
    /// Plugged-in hours per session.
    pub plugged_h: f64,
    pub weekday_kwh: f64,
    pub weekend_kwh: f64,
}

impl CheckedProfile {
    /// Is the car plugged in on the evening (or day) of `date`?
    pub fn plugs_in(&self, date: chrono::NaiveDate) -> bool {
        match self.file.plug.days {
            PlugDays::EveryDay => true,
            PlugDays::Weekdays => !matches!(date.weekday(), Weekday::Sat | Weekday::Sun),
            PlugDays::Never => false,
        }
    }

    /// Energy driven on `date`, kWh.
    pub fn driven_kwh(&self, date: chrono::NaiveDate) -> f64 {
        match date.weekday() {
            Weekday::Sat | Weekday::Sun => self.weekend_kwh,
            _ => self.weekday_kwh,
        }
    }
}

impl Profile {
    /// Checks every field; `path` names the profile in errors.
    pub fn check(self, path: &Path) -> Result<CheckedProfile, ConfigError> {
        let invalid = |key: &str, value: String, fix: &str| ConfigError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value,
            fix: fix.to_string(),
        };
        for (key, value) in [
            ("capacity_kwh", self.capacity_kwh),
            ("p_max_kw", self.p_max_kw),
            ("dt_h", self.dt_h),
            ("driving.driving_h", self.driving.driving_h),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(key, value.to_string(), "must be a positive number"));
            }
        }
        if !(self.state_of_health > 0.0 && self.state_of_health <= 1.0) {
            return Err(invalid(
                "state_of_health",
                self.state_of_health.to_string(),
                "the capacity left as a fraction of the nominal one, in (0, 1]",
            ));
        }
        if let Some(t) = self.history_temperature_c
            && !is_plausible_history_c(t)
        {
            return Err(invalid(
                "history_temperature_c",
                t.to_string(),
                HISTORY_C_FIX,
            ));
        }
        if !(self.utc_offset_h.is_finite() && self.utc_offset_h.abs() <= 14.0) {
            return Err(invalid(
                "utc_offset_h",
                self.utc_offset_h.to_string(),
                "hours from UTC in [−14, 14] (1 for CET)",
            ));
        }
        if self.rho.is_empty() || self.rho.iter().any(|r| !(0.0..=1.0).contains(r)) {
            return Err(invalid(
                "rho",
                format!("{:?}", self.rho),
                "a list of one or more ρ in [0, 1], e.g. rho = [0.5]",
            ));
        }
        let time = |key: &str, text: &str| {
            NaiveTime::parse_from_str(text, "%H:%M")
                .map_err(|_| invalid(key, format!("{text:?}"), "a time of day \"HH:MM\""))
        };
        let arrive = time("plug.arrive", &self.plug.arrive)?;
        let depart = time("plug.depart", &self.plug.depart)?;
        if arrive.format("%M").to_string() != "00" {
            return Err(invalid(
                "plug.arrive",
                format!("{:?}", self.plug.arrive),
                "plug-in on a whole hour (the day-ahead prices are hourly), e.g. \"18:00\"",
            ));
        }
        let mut plugged_h = (depart - arrive).num_minutes() as f64 / 60.0;
        if plugged_h <= 0.0 {
            plugged_h += 24.0;
        }
        let steps = plugged_h / self.dt_h;
        if (steps - steps.round()).abs() > 1e-9 {
            return Err(invalid(
                "plug.depart",
                format!("{:?}", self.plug.depart),
                &format!(
                    "the plugged-in time ({plugged_h} h) must be a whole number of dt_h = {} h",
                    self.dt_h
                ),
            ));
        }
        if plugged_h + self.driving.driving_h > 24.0 {
            return Err(invalid(
                "driving.driving_h",
                self.driving.driving_h.to_string(),
                &format!("the car is plugged in {plugged_h} h a day: it cannot drive that long"),
            ));
        }
        let d = &self.driving;
        let per_day = |kwh: Option<f64>, km: Option<f64>, key: &str| match (kwh, km, d.kwh_per_km) {
            (Some(kwh), None, _) => Ok(kwh),
            (None, Some(km), Some(per_km)) => Ok(km * per_km),
            (None, Some(_), None) => Err(invalid(
                "driving.kwh_per_km",
                "nothing".into(),
                "give the consumption with the distances, e.g. kwh_per_km = 0.18",
            )),
            _ => Err(invalid(
                &format!("driving.{key}"),
                "nothing or both".into(),
                &format!("give exactly one of {key}_kwh and {key}_km"),
            )),
        };
        let weekday_kwh = per_day(d.weekday_kwh, d.weekday_km, "weekday")?;
        let weekend_kwh = per_day(d.weekend_kwh, d.weekend_km, "weekend")?;
        for (key, value) in [("weekday", weekday_kwh), ("weekend", weekend_kwh)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(invalid(
                    &format!("driving.{key}"),
                    value.to_string(),
                    "a driving energy ≥ 0",
                ));
            }
        }
        if d.kwh_per_km.is_some() && d.weekday_km.is_none() && d.weekend_km.is_none() {
            return Err(invalid(
                "driving.kwh_per_km",
                format!("{:?}", d.kwh_per_km),
                "kwh_per_km applies to weekday_km and weekend_km; remove it or give distances",
            ));
        }
        if self.plug.days == PlugDays::Never {
            return Err(invalid(
                "plug.days",
                "\"never\"".into(),
                "this profile never plugs in, so there is nothing to schedule: use \"every-day\" or \"weekdays\"",
            ));
        }
        match (&self.temperature.celsius, &self.temperature.file) {
            (Some(_), None) | (None, Some(_)) => {}
            _ => {
                return Err(invalid(
                    "temperature",
                    "nothing or both".into(),
                    "give exactly one of celsius and file",
                ));
            }
        }
        if self.tariff.file.is_none() || self.tariff.values_eur_per_kwh.is_some() {
            return Err(invalid(
                "tariff",
                "no file".into(),
                "a year needs an hourly price file: tariff.file = \"data/prices/nl_day_ahead_hourly_utc.csv\"",
            ));
        }
        if self.tariff.start.is_some() {
            return Err(invalid(
                "tariff.start",
                format!("{:?}", self.tariff.start),
                "the year sets the start (--year); remove tariff.start",
            ));
        }
        Ok(CheckedProfile {
            arrive,
            plugged_h,
            weekday_kwh,
            weekend_kwh,
            file: self,
        })
    }
}
