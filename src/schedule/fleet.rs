//! Fleet scheduling: many EV sessions sharing one tariff and temperature source, solved in
//! parallel; one bad row never stops the others.
//!
//! `sessions.csv` has one row per EV with the column `id` and any of `start` (RFC 3339; or
//! `arrival` with `departure`, which also sets the horizon), `horizon_h`, `e0`, `e_des`,
//! `capacity_kwh`, `p_max_kw`, `rho`, `age_days`, `efc`, `soh`, `eta`. Missing columns and empty cells take the
//! base session's values; `start` moves the tariff and temperature windows when those come
//! from files.

use std::path::{Path, PathBuf};

use chrono::{DateTime, FixedOffset};
use rayon::prelude::*;
use serde::Serialize;

use super::newton_step::NewtonStep;
use super::series::{SeriesCache, parse_timestamp};
use super::session::{Session, SessionFile};
use super::{Schedule, Scheduler};
use crate::model::evaluator::RateEvaluator;
use crate::model::{FadeModel, FadeNet};

pub const COLUMNS: [&str; 17] = [
    "id",
    "start",
    "arrival",
    "departure",
    "horizon_h",
    "e0",
    "e_des",
    "capacity_kwh",
    "p_max_kw",
    "rho",
    "age_days",
    "efc",
    "history_temperature_c",
    "soh",
    "eta",
    "eta_charge",
    "eta_discharge",
];

#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    #[error("{}: cannot read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error("{}: unknown column `{column}`; the columns are {}", path.display(), COLUMNS.join(", "))]
    UnknownColumn { path: PathBuf, column: String },
    #[error("{}: no column `id`", path.display())]
    NoId { path: PathBuf },
    #[error(
        "{}: none of the {rows} session(s) could be scheduled (see the status of each row in {}); fix the rows or the base session",
        path.display(),
        results.display()
    )]
    NothingScheduled {
        path: PathBuf,
        rows: usize,
        results: PathBuf,
    },
}

/// One EV of the fleet file, as text.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetRow {
    /// The file the row comes from.
    pub source: PathBuf,
    /// Row number in the file (the header is row 1).
    pub row: usize,
    pub id: String,
    fields: Vec<(String, String)>,
}

/// Reads the rows of a fleet file (every cell as text; checked per row later).
pub fn read_rows(path: &Path) -> Result<Vec<FleetRow>, FleetError> {
    let unreadable = |reason: String| FleetError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    if !path.is_file() {
        return Err(unreadable("file not found".to_string()));
    }
    let bytes = std::fs::read(path).map_err(|e| unreadable(e.to_string()))?;
    parse_rows(path, bytes)
}

/// Parses the CSV `bytes` of a sessions table (named `path` in errors). The CSV reader runs
/// inside the panic guard: malformed bytes become an error, never a crash.
pub fn parse_rows(path: &Path, bytes: Vec<u8>) -> Result<Vec<FleetRow>, FleetError> {
    let unreadable = |reason: String| FleetError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let table = crate::data::tables::text_table(bytes).map_err(unreadable)?;
    let names = &table.names;
    if let Some(column) = names.iter().find(|n| !COLUMNS.contains(&n.as_str())) {
        return Err(FleetError::UnknownColumn {
            path: path.to_path_buf(),
            column: column.clone(),
        });
    }
    if !names.iter().any(|n| n == "id") {
        return Err(FleetError::NoId {
            path: path.to_path_buf(),
        });
    }
    let columns = &table.columns;
    let rows = (0..table.height)
        .map(|i| {
            let fields: Vec<(String, String)> = names
                .iter()
                .zip(columns)
                .filter_map(|(n, c)| {
                    c[i].clone()
                        .filter(|v| !v.is_empty())
                        .map(|v| (n.clone(), v))
                })
                .collect();
            let id = fields
                .iter()
                .find(|(n, _)| n == "id")
                .map(|(_, v)| v.clone())
                .unwrap_or_default();
            FleetRow {
                source: path.to_path_buf(),
                row: i + 2,
                id,
                fields,
            }
        })
        .collect();
    Ok(rows)
}

impl FleetRow {
    fn get(&self, name: &str) -> Option<&str> {
        self.fields
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn number(&self, name: &str) -> Result<Option<f64>, String> {
        self.get(name)
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| format!("`{name}` = {v:?} is not a number"))
            })
            .transpose()
    }

    fn time(&self, name: &str) -> Result<Option<DateTime<FixedOffset>>, String> {
        self.get(name)
            .map(|v| {
                parse_timestamp(v)
                    .ok_or_else(|| format!("`{name}` = {v:?} is not an RFC 3339 timestamp"))
            })
            .transpose()
    }

    /// The session of this EV: `base` with this row's values.
    pub fn session_file(&self, base: &SessionFile) -> Result<SessionFile, String> {
        let mut file = base.clone();
        let start = match (
            self.time("start")?,
            self.time("arrival")?,
            self.time("departure")?,
        ) {
            (Some(start), None, None) => Some(start),
            (None, Some(arrival), Some(departure)) => {
                file.horizon_h = (departure - arrival).num_seconds() as f64 / 3600.0;
                Some(arrival)
            }
            (None, None, None) => None,
            _ => return Err("give either `start`, or `arrival` and `departure`".to_string()),
        };
        if let Some(start) = start {
            let text = start.to_rfc3339();
            if file.tariff.file.is_some() {
                file.tariff.start = Some(text.clone());
            }
            if file.temperature.file.is_some() {
                file.temperature.start = Some(text);
            }
        }
        let numbers: [(&str, &mut f64); 7] = [
            ("horizon_h", &mut file.horizon_h),
            ("e0", &mut file.e0),
            ("e_des", &mut file.e_des),
            ("capacity_kwh", &mut file.capacity_kwh),
            ("p_max_kw", &mut file.p_max_kw),
            ("rho", &mut file.rho),
            ("age_days", &mut file.age_days),
        ];
        for (name, slot) in numbers {
            if let Some(v) = self.number(name)? {
                *slot = v;
            }
        }
        let optional: [(&str, &mut Option<f64>); 6] = [
            ("efc", &mut file.efc),
            ("history_temperature_c", &mut file.history_temperature_c),
            ("soh", &mut file.soh),
            ("eta", &mut file.eta),
            ("eta_charge", &mut file.eta_charge),
            ("eta_discharge", &mut file.eta_discharge),
        ];
        for (name, slot) in optional {
            if let Some(v) = self.number(name)? {
                *slot = Some(v);
            }
        }
        Ok(file)
    }
}

/// How one row ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FleetStatus {
    /// Scheduled, and the solver converged.
    #[serde(rename = "ok")]
    Ok,
    /// Scheduled, but the solver stopped early (the reason says why); the schedule is the
    /// best point of Ω it found.
    #[serde(rename = "not converged")]
    NotConverged,
    /// Ω is empty: the target cannot be reached (the reason gives the reachable range).
    #[serde(rename = "infeasible")]
    Infeasible,
    /// A value of the row is invalid, or a required one (`efc`) is missing.
    #[serde(rename = "invalid")]
    Invalid,
    /// Anything else: a solver or model failure.
    #[serde(rename = "error")]
    Error,
}

impl FleetStatus {
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::NotConverged => "not converged",
            Self::Infeasible => "infeasible",
            Self::Invalid => "invalid",
            Self::Error => "error",
        }
    }
}

impl std::fmt::Display for FleetStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What became of one EV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FleetResult {
    pub id: String,
    pub row: usize,
    pub status: FleetStatus,
    pub reason: String,
    #[serde(skip)]
    pub schedule: Option<Schedule>,
}

/// Validates the base session on its own (named `path` in errors), so that a bad one is
/// reported once, before any row, even where rows override the offending field; returns its
/// series files read once, for every row of [`schedule_fleet`] to share.
pub fn prepare_base(base: &SessionFile, path: &Path) -> anyhow::Result<SeriesCache> {
    let cache = SeriesCache::default();
    Session::resolve(base.clone(), path, &cache)?;
    Ok(cache)
}

/// Schedules every row, in parallel over the cores; each worker has its own model copy and
/// keeps one Newton QP for its rows (a row's result does not depend on its worker or order).
/// `cache` holds the base session's series ([`prepare_base`]): read before the workers start,
/// because polars' own thread pool inside rayon workers would nest stolen tasks on their
/// stacks. `progress` is called once per row as it finishes.
pub fn schedule_fleet(
    model: &FadeModel<FadeNet>,
    device: &burn::tensor::Device,
    algorithm: super::Algorithm,
    base: &SessionFile,
    cache: &SeriesCache,
    rows: &[FleetRow],
    progress: &(dyn Fn() + Sync),
) -> Vec<FleetResult> {
    rows.par_iter()
        .map_init(
            || {
                let model = model.clone();
                let evaluator = RateEvaluator::new(&model);
                // The previous row's Newton state: rows of one layout reuse its QP, which
                // solves as a fresh one would (`OmegaQp::rebind`).
                let step: Option<NewtonStep> = None;
                (model, evaluator, step)
            },
            |(model, evaluator, step), row| {
                let scheduler = match evaluator {
                    Ok(evaluator) => {
                        Scheduler::with_evaluator(model, evaluator.clone(), device.clone())
                            .with_algorithm(algorithm)
                    }
                    Err(e) => {
                        return FleetResult {
                            id: row.id.clone(),
                            row: row.row,
                            status: FleetStatus::Error,
                            reason: e.to_string(),
                            schedule: None,
                        };
                    }
                };
                let label = PathBuf::from(format!(
                    "{} row {} (id {})",
                    row.source.display(),
                    row.row,
                    row.id
                ));
                let outcome = row
                    .session_file(base)
                    .map_err(|e| (FleetStatus::Invalid, format!("{}: {e}", label.display())))
                    .and_then(|file| {
                        Session::resolve(file, &label, cache)
                            .map_err(|e| (FleetStatus::Invalid, format!("{e:#}")))
                    })
                    .and_then(|session| {
                        scheduler
                            .prepare_reusing(&session, &label.display().to_string(), step.take())
                            .and_then(|mut prepared| {
                                let schedule = scheduler.solve(&mut prepared, None);
                                *step = prepared.into_newton_step();
                                schedule
                            })
                            .map_err(|e| {
                                let kind = if e.is::<super::feasible::Infeasible>() {
                                    FleetStatus::Infeasible
                                } else if e.is::<super::range::InputError>() {
                                    FleetStatus::Invalid
                                } else {
                                    FleetStatus::Error
                                };
                                (kind, format!("{e:#}"))
                            })
                    });
                progress();
                match outcome {
                    Ok(schedule) => FleetResult {
                        id: row.id.clone(),
                        row: row.row,
                        status: if schedule.converged {
                            FleetStatus::Ok
                        } else {
                            FleetStatus::NotConverged
                        },
                        reason: schedule.stopped_by.clone().unwrap_or_default(),
                        schedule: Some(schedule),
                    },
                    Err((kind, reason)) => FleetResult {
                        id: row.id.clone(),
                        row: row.row,
                        status: kind,
                        reason,
                        schedule: None,
                    },
                }
            },
        )
        .collect()
}
