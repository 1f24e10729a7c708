//! The history temperature a session is priced with: given (`history_temperature_c`), or,
//! for a model with the history input, the training cells' history at the session's mean
//! temperature ([`crate::model::history_prior`]).

use super::session::Session;
use crate::model::Normalization;

/// The history temperature priced (°C) and whether the session gave it; None for a model
/// without the history input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct History {
    pub temperature_c: f64,
    pub given: bool,
}

/// The session with its history temperature set where the model reads one.
pub fn resolve(norm: &Normalization, session: &Session) -> (Session, Option<History>) {
    if norm.history_c.is_none() {
        return (session.clone(), None);
    }
    let given = session.file.history_temperature_c;
    let temperature_c = given.unwrap_or_else(|| {
        let now = session.mean_temperature_c();
        norm.history_prior.map_or(now, |prior| prior.impute(now))
    });
    let mut resolved = session.clone();
    resolved.file.history_temperature_c = Some(temperature_c);
    let history = History {
        temperature_c,
        given: given.is_some(),
    };
    (resolved, Some(history))
}
