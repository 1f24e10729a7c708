//! One cell state at which to read a model's fade rate, checked against the model's inputs:
//! throughput is required exactly when the model has it, the state of charge is optional
//! (0.5) and refused by a model without it, and so is the history temperature (default: the
//! training cells' history at the cell's temperature now, as a session prices it).

use std::path::PathBuf;

use super::evaluator::CellState;
use super::normalization::Normalization;
use crate::config::ConfigError;
use crate::data::history::{HISTORY_C_FIX, is_plausible_history_c};

/// The state of charge the calendar part is read at when none is given.
pub const DEFAULT_SOC: f64 = 0.5;

/// A cell state as a caller gives it, before it is checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateQuery {
    pub age_days: f64,
    pub efc: Option<f64>,
    pub celsius: f64,
    pub soc: Option<f64>,
    /// The mean temperature the cell has lived at, °C (models with the history input;
    /// None: the training cells' history at `celsius`, as for a session without one).
    pub history_celsius: Option<f64>,
}

impl RateQuery {
    /// The checked state and state of charge. `name` turns an input (`age_days`, `celsius`,
    /// `efc`, `soc`, `history_celsius`) into where the caller takes it and the caller's name for it, used in
    /// errors: (`--age-days`, `age-days`) for a flag, (`rates`, `age_days[3]`) for an array.
    pub fn resolve(
        &self,
        norm: &Normalization,
        name: &dyn Fn(&str) -> (String, String),
    ) -> Result<(CellState, f64), ConfigError> {
        let invalid = |key: &str, value: String, fix: &str| {
            let (source, key) = name(key);
            ConfigError::Invalid {
                path: PathBuf::from(source),
                key,
                value,
                fix: fix.to_string(),
            }
        };
        let efc = match (norm.efc.is_some(), self.efc) {
            (true, Some(efc)) if efc.is_finite() && efc >= 0.0 => efc,
            (true, Some(efc)) => {
                return Err(invalid(
                    "efc",
                    efc.to_string(),
                    "equivalent full cycles ≥ 0",
                ));
            }
            (true, None) => {
                return Err(invalid(
                    "efc",
                    "nothing".into(),
                    "this checkpoint uses throughput: give the equivalent full cycles, e.g. kilometres × kWh per km ÷ (2 × capacity)",
                ));
            }
            (false, Some(efc)) => {
                return Err(invalid(
                    "efc",
                    efc.to_string(),
                    "this checkpoint has no throughput input; leave it out",
                ));
            }
            (false, None) => 0.0,
        };
        let soc = match (norm.soc.is_some(), self.soc) {
            (true, Some(s)) if (0.0..=1.0).contains(&s) => s,
            (true, Some(s)) => {
                return Err(invalid("soc", s.to_string(), "a state of charge in [0, 1]"));
            }
            (true, None) => DEFAULT_SOC,
            (false, Some(s)) => {
                return Err(invalid(
                    "soc",
                    s.to_string(),
                    "this checkpoint has no state-of-charge input; leave it out",
                ));
            }
            (false, None) => DEFAULT_SOC,
        };
        if !(self.age_days.is_finite() && self.age_days >= 0.0) {
            return Err(invalid(
                "age_days",
                self.age_days.to_string(),
                "an age in days ≥ 0",
            ));
        }
        if !self.celsius.is_finite() {
            return Err(invalid(
                "celsius",
                self.celsius.to_string(),
                "a finite temperature in °C",
            ));
        }
        let history_temperature_c = match (norm.history_c.is_some(), self.history_celsius) {
            (true, Some(t)) if is_plausible_history_c(t) => Some(t),
            (true, Some(t)) => {
                return Err(invalid("history_celsius", t.to_string(), HISTORY_C_FIX));
            }
            (false, Some(t)) => {
                return Err(invalid(
                    "history_celsius",
                    t.to_string(),
                    "this checkpoint has no history-temperature input; leave it out",
                ));
            }
            // As a session without one: the training cells' history at this temperature.
            (true, None) => Some(
                norm.history_prior
                    .map_or(self.celsius, |prior| prior.impute(self.celsius)),
            ),
            (false, None) => None,
        };
        let state = CellState {
            age_days: self.age_days,
            temperature_c: self.celsius,
            efc,
            history_temperature_c,
        };
        Ok((state, soc))
    }
}
