//! A parking session (`configs/session.toml`): the EV, the charger, the user's wishes and
//! the tariff and temperature over the horizon. Defaults follow the paper's §VI-A.
//!
//! Energies are per unit of `capacity_kwh`, the capacity now; power P is positive when
//! charging. The model counts charge in units of the capacity when new, capacity_kwh/soh
//! ([`Session::state_of_health`]). File paths are relative to the current folder.
//!
//! Losses: with `efficiency = "split"` (default) charging P⁺ at the charger stores η_c·P⁺
//! and discharging P⁻ to the grid takes P⁻/η_d from the battery, so a round trip returns
//! η_c·η_d of the energy bought; with `efficiency = "average"` (the paper's model) both
//! directions move η·P. The battery sees the stored power: its C-rate is soh·Δe/dt.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::series::{Columns, SeriesCache, hours_needed, per_interval};
use crate::config::{ConfigError, read_toml};
use crate::data::history::{HISTORY_C_FIX, is_plausible_history_c};

/// The session file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SessionFile {
    pub horizon_h: f64,
    pub dt_h: f64,
    pub capacity_kwh: f64,
    pub e_min: f64,
    pub e_max: f64,
    pub e0: f64,
    pub e_des: f64,
    pub eps: f64,
    pub p_max_kw: f64,
    /// May the car feed the grid? `false`: charging only (V1G, smart charging).
    pub allow_discharge: bool,
    /// How charging and discharging lose energy.
    pub efficiency: Efficiency,
    /// `average`: one efficiency for both directions (paper: 0.9).
    pub eta: Option<f64>,
    /// `split`: charging efficiency (default 0.90, below).
    pub eta_charge: Option<f64>,
    /// `split`: discharging efficiency (default 0.90, below).
    pub eta_discharge: Option<f64>,
    /// Effective capacity cost γ, €/kWh (paper: (207 − 0.7·45)/0.3 = 585).
    pub gamma_eur_per_kwh: f64,
    /// Battery age in days since its first capacity check (model input).
    pub age_days: f64,
    /// Equivalent full cycles the battery has done (model input of a checkpoint trained with
    /// throughput): kilometres × kWh per km ÷ (2 × capacity), plus any V2G cycling.
    pub efc: Option<f64>,
    /// The mean cell temperature the battery has lived at so far, °C (model input of a
    /// checkpoint trained with `history_temperature_c`): about the local annual mean
    /// ambient for a car parked outside. Without it the model takes its training cells'
    /// history at the session's temperature.
    pub history_temperature_c: Option<f64>,
    /// State of health: the battery's capacity now ÷ its capacity when new, as the battery
    /// management reports it. `capacity_kwh` and the energies are those of today's capacity,
    /// while the model counts charge and fade in units of the capacity when new (its Q₀), so
    /// the same swing of state of charge moves `soh` times the charge in those units.
    pub soh: Option<f64>,
    /// User preference ρ ∈ [0, 1]: 1 = revenue only, 0 = battery health only.
    pub rho: f64,
    pub tariff: TariffSource,
    pub temperature: TemperatureSource,
}

impl Default for SessionFile {
    fn default() -> Self {
        Self {
            horizon_h: 12.0,
            dt_h: 0.25,
            capacity_kwh: 50.0,
            e_min: 0.2,
            e_max: 0.9,
            e0: 0.5,
            e_des: 0.7,
            eps: 0.02,
            p_max_kw: 22.0,
            allow_discharge: true,
            efficiency: Efficiency::Split,
            eta: None,
            eta_charge: None,
            eta_discharge: None,
            gamma_eur_per_kwh: 585.0,
            age_days: 0.0,
            efc: None,
            history_temperature_c: None,
            soh: None,
            rho: 0.5,
            tariff: TariffSource {
                file: Some(PathBuf::from("data/prices/nl_day_ahead_hourly_utc.csv")),
                start: Some("2024-06-14T08:00:00Z".to_string()),
                ..TariffSource::default()
            },
            temperature: TemperatureSource {
                celsius: Some(25.0),
                ..TemperatureSource::default()
            },
        }
    }
}

/// The loss model of charging and discharging.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Efficiency {
    /// η_c on charging, 1/η_d on discharging.
    #[default]
    Split,
    /// The paper's single η for both directions.
    Average,
}

/// Default η_c and η_d: the Tesla Model 3's three-phase on-board charger efficiency at 16 A
/// (11 kW), 90 %, in `data/ev/ev_specs_v2g_enabled2024.json` (EV2Gym). The file has no
/// discharge curve, so discharging takes the same value: the bidirectional converter run
/// backwards; a round trip then returns 81 %.
pub const DEFAULT_EFFICIENCY: f64 = 0.9;

/// `[tariff]`: inline prices, or an hourly day-ahead file (€/MWh) read from `start`.
/// Without a `[tariff]` table: the shipped Dutch day-ahead prices from 2024-06-14 08:00 UTC.
///
/// What the owner pays per kWh bought is (α + import markup)·import VAT factor, and earns
/// per kWh sold α − export markup; both markups default to 0 and the factor to 1 (the
/// paper's single price).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TariffSource {
    /// One day-ahead price per interval, €/kWh (negative = paid to charge).
    pub values_eur_per_kwh: Option<Vec<f64>>,
    pub file: Option<PathBuf>,
    pub start: Option<String>,
    pub time_column: String,
    /// Price column, €/MWh.
    pub value_column: String,
    /// Added to the day-ahead price of energy bought (energy tax, grid fee, supplier
    /// margin), €/kWh.
    pub import_markup_eur_per_kwh: f64,
    /// Subtracted from the day-ahead price of energy sold, €/kWh.
    pub export_markup_eur_per_kwh: f64,
    /// Multiplies the import price after its markup (e.g. 1.21 for Dutch VAT).
    pub import_vat_factor: f64,
    /// Longest run of missing hours in the price file filled by linear interpolation
    /// (default 0: a gap is an error).
    pub fill_gaps_h: u32,
}

impl Default for TariffSource {
    fn default() -> Self {
        Self {
            import_markup_eur_per_kwh: 0.0,
            export_markup_eur_per_kwh: 0.0,
            import_vat_factor: 1.0,
            fill_gaps_h: 0,
            values_eur_per_kwh: None,
            file: None,
            start: None,
            time_column: "datetime_utc".to_string(),
            value_column: "price_eur_per_mwh".to_string(),
        }
    }
}

/// `[temperature]`: a constant, inline values, or an hourly file (°C) read from `start`.
/// Without a `[temperature]` table: a constant 25 °C.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TemperatureSource {
    pub celsius: Option<f64>,
    pub values_c: Option<Vec<f64>>,
    pub file: Option<PathBuf>,
    pub start: Option<String>,
    pub time_column: String,
    pub value_column: String,
}

impl Default for TemperatureSource {
    fn default() -> Self {
        Self {
            celsius: None,
            values_c: None,
            file: None,
            start: None,
            time_column: "datetime_local_cet".to_string(),
            value_column: "temp_2m_c".to_string(),
        }
    }
}

/// A validated session with its tariff and temperature resolved per interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Session {
    #[serde(flatten)]
    pub file: SessionFile,
    /// T = horizon_h / dt_h.
    pub steps: usize,
    /// Day-ahead αₜ, €/kWh.
    pub tariff_eur_per_kwh: Vec<f64>,
    /// What a kWh bought costs, (αₜ + import markup)·VAT factor, €/kWh.
    pub import_eur_per_kwh: Vec<f64>,
    /// What a kWh sold earns, αₜ − export markup, €/kWh (never above the import price).
    pub export_eur_per_kwh: Vec<f64>,
    /// η_c and η_d (both η under `average`).
    pub eta_charge: f64,
    pub eta_discharge: f64,
    /// Cell temperature forecast, °C.
    pub temperature_c: Vec<f64>,
}

impl Session {
    /// Reads, validates and resolves a session file.
    pub fn load(path: &Path) -> Result<Self, anyhow::Error> {
        let file: SessionFile = read_toml(path)?;
        Self::resolve(file, path, &SeriesCache::default())
    }

    /// Validates `file` (read from `path`, named in errors) and resolves its series, reading
    /// series files through `cache`.
    pub fn resolve(
        file: SessionFile,
        path: &Path,
        cache: &SeriesCache,
    ) -> Result<Self, anyhow::Error> {
        let invalid = |key: &str, value: String, fix: &str| ConfigError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value,
            fix: fix.to_string(),
        };
        let positive = [
            ("horizon_h", file.horizon_h),
            ("dt_h", file.dt_h),
            ("capacity_kwh", file.capacity_kwh),
            ("p_max_kw", file.p_max_kw),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(key, value.to_string(), "must be a positive number").into());
            }
        }
        let ratio = file.horizon_h / file.dt_h;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(invalid(
                "dt_h",
                file.dt_h.to_string(),
                &format!(
                    "must divide horizon_h = {} into a whole number of intervals",
                    file.horizon_h
                ),
            )
            .into());
        }
        let steps = ratio.round() as usize;
        for (key, value) in [
            ("e_min", file.e_min),
            ("e_max", file.e_max),
            ("e0", file.e0),
            ("e_des", file.e_des),
        ] {
            if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
                return Err(invalid(
                    key,
                    value.to_string(),
                    "energies are per unit of capacity: in [0, 1]",
                )
                .into());
            }
        }
        if file.e_min >= file.e_max {
            return Err(invalid(
                "e_min",
                file.e_min.to_string(),
                &format!("must be below e_max = {}", file.e_max),
            )
            .into());
        }
        if !(file.e_min..=file.e_max).contains(&file.e_des) {
            return Err(invalid(
                "e_des",
                file.e_des.to_string(),
                &format!(
                    "must lie in [e_min, e_max] = [{}, {}]",
                    file.e_min, file.e_max
                ),
            )
            .into());
        }
        if !(file.eps.is_finite() && file.eps >= 0.0) {
            return Err(invalid(
                "eps",
                file.eps.to_string(),
                "the tolerance on the final energy must be ≥ 0",
            )
            .into());
        }
        let (eta_charge, eta_discharge) = efficiencies(&file, path)?;
        if !(file.gamma_eur_per_kwh.is_finite() && file.gamma_eur_per_kwh >= 0.0) {
            return Err(invalid(
                "gamma_eur_per_kwh",
                file.gamma_eur_per_kwh.to_string(),
                "a cost ≥ 0 in €/kWh",
            )
            .into());
        }
        if !(file.age_days.is_finite() && file.age_days >= 0.0) {
            return Err(
                invalid("age_days", file.age_days.to_string(), "an age ≥ 0 in days").into(),
            );
        }
        if let Some(efc) = file.efc
            && !(efc.is_finite() && efc >= 0.0)
        {
            return Err(invalid(
                "efc",
                efc.to_string(),
                "equivalent full cycles ≥ 0 (kilometres × kWh per km ÷ (2 × capacity))",
            )
            .into());
        }
        if let Some(history) = file.history_temperature_c
            && !is_plausible_history_c(history)
        {
            return Err(
                invalid("history_temperature_c", history.to_string(), HISTORY_C_FIX).into(),
            );
        }
        if let Some(soh) = file.soh
            && !(soh.is_finite() && soh > 0.0 && soh <= 1.0)
        {
            return Err(invalid(
                "soh",
                soh.to_string(),
                "the state of health in (0, 1]: the capacity now ÷ the capacity when new",
            )
            .into());
        }
        check_rho(file.rho).map_err(|fix| invalid("rho", file.rho.to_string(), fix))?;
        let tariff = resolve_tariff(&file.tariff, file.dt_h, steps, path, cache)?;
        let (import, export) = tariff_prices(&file.tariff, &tariff, file.dt_h, path)?;
        let temperature = resolve_temperature(&file.temperature, file.dt_h, steps, path, cache)?;
        Ok(Self {
            file,
            steps,
            tariff_eur_per_kwh: tariff,
            import_eur_per_kwh: import,
            export_eur_per_kwh: export,
            eta_charge,
            eta_discharge,
            temperature_c: temperature,
        })
    }

    /// Energy (per unit) stored per kW charged over one interval: η_c·dt/capacity.
    pub fn charge_gain(&self) -> f64 {
        self.eta_charge * self.file.dt_h / self.file.capacity_kwh
    }

    /// Energy (per unit) taken per kW discharged over one interval: dt/(η_d·capacity), or
    /// η·dt/capacity under `average`.
    pub fn discharge_gain(&self) -> f64 {
        let factor = match self.file.efficiency {
            Efficiency::Split => 1.0 / self.eta_discharge,
            Efficiency::Average => self.eta_discharge,
        };
        factor * self.file.dt_h / self.file.capacity_kwh
    }

    /// The mean temperature the battery has lived at, °C: `history_temperature_c` (set by
    /// [`super::history::resolve`] for a model that reads it), or the session's mean
    /// temperature.
    pub fn history_temperature_c(&self) -> f64 {
        self.file
            .history_temperature_c
            .unwrap_or_else(|| self.mean_temperature_c())
    }

    /// The mean of the session's temperature forecast, °C.
    pub fn mean_temperature_c(&self) -> f64 {
        let t = &self.temperature_c;
        t.iter().sum::<f64>() / t.len().max(1) as f64
    }

    /// The state of health `soh` (1 when not given: a new battery).
    pub fn state_of_health(&self) -> f64 {
        self.file.soh.unwrap_or(1.0)
    }

    /// € per unit of relative fade (fraction of Q₀, the capacity when new):
    /// γ·capacity_kwh/soh.
    pub fn fade_price_eur(&self) -> f64 {
        self.file.gamma_eur_per_kwh * self.file.capacity_kwh / self.state_of_health()
    }

    /// The same session with another preference ρ.
    pub fn with_rho(&self, rho: f64) -> Result<Self, ConfigError> {
        check_rho(rho).map_err(|fix| ConfigError::Invalid {
            path: PathBuf::from("--rho"),
            key: "rho".to_string(),
            value: rho.to_string(),
            fix: fix.to_string(),
        })?;
        let mut session = self.clone();
        session.file.rho = rho;
        Ok(session)
    }
}

/// η_c and η_d from the keys of the chosen loss model; a key of the other model is refused.
fn efficiencies(file: &SessionFile, path: &Path) -> Result<(f64, f64), ConfigError> {
    let invalid = |key: &str, value: f64, fix: &str| ConfigError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        value: value.to_string(),
        fix: fix.to_string(),
    };
    let check = |key: &str, value: Option<f64>| match value {
        Some(v) if !(v.is_finite() && v > 0.0 && v <= 1.0) => {
            Err(invalid(key, v, "an efficiency in (0, 1]"))
        }
        v => Ok(v.unwrap_or(DEFAULT_EFFICIENCY)),
    };
    match file.efficiency {
        Efficiency::Split => {
            if let Some(eta) = file.eta {
                return Err(invalid(
                    "eta",
                    eta,
                    "eta belongs to efficiency = \"average\"; with the default efficiency = \"split\" give eta_charge and eta_discharge",
                ));
            }
            Ok((
                check("eta_charge", file.eta_charge)?,
                check("eta_discharge", file.eta_discharge)?,
            ))
        }
        Efficiency::Average => {
            for (key, value) in [
                ("eta_charge", file.eta_charge),
                ("eta_discharge", file.eta_discharge),
            ] {
                if let Some(v) = value {
                    return Err(invalid(
                        key,
                        v,
                        "eta_charge and eta_discharge belong to efficiency = \"split\"; with efficiency = \"average\" give eta",
                    ));
                }
            }
            let eta = check("eta", file.eta)?;
            Ok((eta, eta))
        }
    }
}

/// Import and export prices per interval; the import price must never be below the export
/// price, or J would not be convex (selling and buying at once would pay).
fn tariff_prices(
    t: &TariffSource,
    day_ahead: &[f64],
    dt_h: f64,
    path: &Path,
) -> Result<(Vec<f64>, Vec<f64>), ConfigError> {
    let invalid = |key: &str, value: String, fix: String| ConfigError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        value,
        fix,
    };
    for (key, value) in [
        (
            "tariff.import_markup_eur_per_kwh",
            t.import_markup_eur_per_kwh,
        ),
        (
            "tariff.export_markup_eur_per_kwh",
            t.export_markup_eur_per_kwh,
        ),
    ] {
        if !value.is_finite() {
            return Err(invalid(
                key,
                value.to_string(),
                "a finite price in €/kWh".into(),
            ));
        }
    }
    if !(t.import_vat_factor.is_finite() && t.import_vat_factor > 0.0) {
        return Err(invalid(
            "tariff.import_vat_factor",
            t.import_vat_factor.to_string(),
            "a factor > 0 (1.21 for 21 % VAT)".into(),
        ));
    }
    let import: Vec<f64> = day_ahead
        .iter()
        .map(|a| (a + t.import_markup_eur_per_kwh) * t.import_vat_factor)
        .collect();
    let export: Vec<f64> = day_ahead
        .iter()
        .map(|a| a - t.export_markup_eur_per_kwh)
        .collect();
    if let Some(i) = (0..import.len()).find(|&i| import[i] < export[i] - 1e-12) {
        return Err(invalid(
            "tariff",
            format!(
                "import {:.4} €/kWh below export {:.4} €/kWh in interval {i} (day-ahead {:.4} €/kWh, {:.2} h after the start)",
                import[i],
                export[i],
                day_ahead[i],
                i as f64 * dt_h
            ),
            "the import price must be at least the export price in every interval: raise import_markup_eur_per_kwh or export_markup_eur_per_kwh (a VAT factor above 1 lowers negative import prices)".into(),
        ));
    }
    Ok((import, export))
}

fn check_rho(rho: f64) -> Result<(), &'static str> {
    if rho.is_finite() && (0.0..=1.0).contains(&rho) {
        Ok(())
    } else {
        Err("ρ must lie in [0, 1]")
    }
}

fn exactly_one(path: &Path, table: &str, given: &[(&str, bool)]) -> Result<(), ConfigError> {
    let set: Vec<&str> = given
        .iter()
        .filter(|(_, on)| *on)
        .map(|(k, _)| *k)
        .collect();
    if set.len() == 1 {
        return Ok(());
    }
    let options = given.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ");
    Err(ConfigError::Invalid {
        path: path.to_path_buf(),
        key: table.to_string(),
        value: if set.is_empty() {
            "nothing".to_string()
        } else {
            set.join(" and ")
        },
        fix: format!("give exactly one of {options}"),
    })
}

fn inline(path: &Path, key: &str, values: &[f64], steps: usize) -> Result<Vec<f64>, ConfigError> {
    let invalid = |value: String, fix: String| ConfigError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        value,
        fix,
    };
    if values.len() != steps {
        return Err(invalid(
            format!("{} values", values.len()),
            format!("give one value per interval: {steps}"),
        ));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            values[i].to_string(),
            format!("value {i} must be finite"),
        ));
    }
    Ok(values.to_vec())
}

/// A series file named by a `[tariff]` or `[temperature]` table.
struct FileSource<'a> {
    table: &'a str,
    file: &'a Option<PathBuf>,
    start: &'a Option<String>,
    time_column: &'a str,
    value_column: &'a str,
    /// Longest run of missing hours filled by interpolation.
    fill_h: u32,
}

fn from_file(
    path: &Path,
    source: FileSource,
    dt_h: f64,
    steps: usize,
    cache: &SeriesCache,
) -> Result<Vec<f64>, anyhow::Error> {
    let FileSource {
        table,
        file,
        start,
        time_column,
        value_column,
        fill_h,
    } = source;
    let file = file.as_ref().expect("checked by exactly_one");
    let start = start.as_deref().ok_or_else(|| ConfigError::Invalid {
        path: path.to_path_buf(),
        key: format!("{table}.start"),
        value: "nothing".to_string(),
        fix: format!(
            "give the first timestamp of the session in {}, e.g. 2024-06-14T08:00:00Z",
            file.display()
        ),
    })?;
    let (time_key, value_key) = (
        format!("{table}.time_column"),
        format!("{table}.value_column"),
    );
    let columns = Columns {
        time: time_column,
        value: value_column,
        time_key: &time_key,
        value_key: &value_key,
    };
    let hourly = cache
        .get(file, &columns)?
        .window(start, hours_needed(dt_h, steps), fill_h)?;
    Ok(per_interval(&hourly, dt_h, steps))
}

fn resolve_tariff(
    t: &TariffSource,
    dt_h: f64,
    steps: usize,
    path: &Path,
    cache: &SeriesCache,
) -> Result<Vec<f64>, anyhow::Error> {
    exactly_one(
        path,
        "tariff",
        &[
            ("values_eur_per_kwh", t.values_eur_per_kwh.is_some()),
            ("file", t.file.is_some()),
        ],
    )?;
    match &t.values_eur_per_kwh {
        Some(values) => Ok(inline(path, "tariff.values_eur_per_kwh", values, steps)?),
        None => {
            let per_mwh = from_file(
                path,
                FileSource {
                    table: "tariff",
                    file: &t.file,
                    start: &t.start,
                    time_column: &t.time_column,
                    value_column: &t.value_column,
                    fill_h: t.fill_gaps_h,
                },
                dt_h,
                steps,
                cache,
            )?;
            Ok(per_mwh.into_iter().map(|p| p / 1000.0).collect())
        }
    }
}

fn resolve_temperature(
    t: &TemperatureSource,
    dt_h: f64,
    steps: usize,
    path: &Path,
    cache: &SeriesCache,
) -> Result<Vec<f64>, anyhow::Error> {
    exactly_one(
        path,
        "temperature",
        &[
            ("celsius", t.celsius.is_some()),
            ("values_c", t.values_c.is_some()),
            ("file", t.file.is_some()),
        ],
    )?;
    if let Some(c) = t.celsius {
        return Ok(inline(path, "temperature.celsius", &vec![c; steps], steps)?);
    }
    if let Some(values) = &t.values_c {
        return Ok(inline(path, "temperature.values_c", values, steps)?);
    }
    from_file(
        path,
        FileSource {
            table: "temperature",
            file: &t.file,
            start: &t.start,
            time_column: &t.time_column,
            value_column: &t.value_column,
            fill_h: 0,
        },
        dt_h,
        steps,
        cache,
    )
}
