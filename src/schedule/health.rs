//! The state of health a session is priced with: given (`soh`), or estimated by the model
//! ([`crate::model::state_of_health`]).

use serde::Serialize;

use super::session::Session;
use crate::model::evaluator::{CellState, RateEvaluator};

/// Where a schedule's state of health came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HealthSource {
    /// The session's `soh`.
    #[default]
    Given,
    /// The model's fade so far for a car of the session's age and throughput.
    Estimated,
    /// Neither: a checkpoint without throughput (or from before the estimate) prices the
    /// battery as new.
    New,
}

impl HealthSource {
    /// The name in JSON and CSV output.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Given => "given",
            Self::Estimated => "estimated",
            Self::New => "new",
        }
    }
}

/// The session with its state of health set, and where it came from.
pub fn resolve(evaluator: &RateEvaluator, session: &Session) -> (Session, HealthSource) {
    if session.file.soh.is_some() {
        return (session.clone(), HealthSource::Given);
    }
    let Some(training_use) = evaluator.norm.training_use else {
        return (session.clone(), HealthSource::New);
    };
    let s = &session.file;
    let soh = training_use.estimate(
        evaluator,
        &CellState {
            age_days: s.age_days,
            temperature_c: session.mean_temperature_c(),
            efc: s.efc.unwrap_or(0.0),
            history_temperature_c: Some(session.history_temperature_c()),
        },
    );
    let mut resolved = session.clone();
    resolved.file.soh = Some(soh);
    (resolved, HealthSource::Estimated)
}
