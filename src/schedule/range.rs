//! Session conditions against the model's training range, and the inputs a model requires.
//!
//! A learned fade rate is only known where the training cells have been: outside their
//! ages, temperatures, throughputs, states of charge and C-rates the network extrapolates.
//! Each such condition gives one warning (the CLI prints it and lists it in `warnings`;
//! `--strict` turns it into an error).

use super::session::Session;
use crate::model::Normalization;
use crate::model::normalization::Affine;
use crate::model::power_laws::PowerLaws;

/// The session's inputs do not fit the model's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error(
        "{path}: `efc` is missing: this checkpoint uses the battery's throughput; give the equivalent full cycles done so far, e.g. efc = kilometres driven × kWh per km ÷ (2 × capacity_kwh) (50 000 km at 0.18 kWh/km on 60 kWh: 75)"
    )]
    MissingEfc { path: String },
    #[error(
        "{path}: `history_temperature_c` = {value} is given, but this checkpoint was trained without the history temperature, so it would change nothing: remove the key, or use a checkpoint with history_temperature_c among its [model] inputs"
    )]
    UnusedHistory { path: String, value: f64 },
}

/// A session condition outside the training range, turned into an error by `--strict`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0} (--strict)")]
pub struct OutOfRange(pub String);

/// Checks that `session` gives every input the model requires, and none it does not read.
pub fn require_inputs(
    norm: &Normalization,
    session: &Session,
    path: &str,
) -> Result<(), InputError> {
    if norm.efc.is_some() && session.file.efc.is_none() {
        return Err(InputError::MissingEfc {
            path: path.to_string(),
        });
    }
    if let (None, Some(value)) = (&norm.history_c, session.file.history_temperature_c) {
        return Err(InputError::UnusedHistory {
            path: path.to_string(),
            value,
        });
    }
    Ok(())
}

/// A warning when [lo, hi] leaves `range`; `law` names the power law that carries the rate
/// beyond the range's top, when the model has one for this input.
fn outside(
    name: &str,
    unit: &str,
    (lo, hi): (f64, f64),
    range: &Affine,
    law: Option<String>,
) -> Option<String> {
    let tolerance = 1e-9 * (range.max - range.min).abs().max(1.0);
    let above = hi > range.max + tolerance;
    (lo < range.min - tolerance || above).then(|| {
        let shown = if (hi - lo).abs() < 1e-12 {
            format!("{lo:.3}")
        } else {
            format!("{lo:.3} … {hi:.3}")
        };
        let how = match law.filter(|_| above) {
            Some(law) => format!(" along the model's {law}"),
            None => String::new(),
        };
        format!(
            "{name} = {shown}{unit} is outside the training range {:.3} … {:.3}{unit}: the fade rate there is extrapolated{how}",
            range.min, range.max
        )
    })
}

/// Warnings for the cell's state: an age, a temperature range and, if the model uses them,
/// throughput and the history temperature (None: not given, the session's temperature
/// stands for it and is checked as such).
fn state_range_warnings(
    norm: &Normalization,
    laws: &PowerLaws,
    age_days: f64,
    temperatures: (f64, f64),
    efc: Option<f64>,
    history_c: Option<f64>,
) -> Vec<String> {
    let age_law = laws
        .calendar_age_exponent
        .map(|p| format!("calendar power law (1 + age)^{p:.3}"));
    let efc_law = laws
        .cycling_efc_exponent
        .map(|p| format!("cycling power law (1 + efc)^{p:.3}"));
    let mut out: Vec<String> = [
        outside(
            "age_days",
            " d",
            (age_days, age_days),
            &norm.age_days,
            age_law,
        ),
        outside(
            "temperature",
            " °C",
            temperatures,
            &norm.temperature_c,
            None,
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    if let (Some(range), Some(efc)) = (&norm.efc, efc) {
        out.extend(outside("efc", "", (efc, efc), range, efc_law));
    }
    if let (Some(range), Some(history)) = (&norm.history_c, history_c) {
        let law = laws
            .calendar_history_per_kelvin
            .map(|h| format!("calendar term e^({h:.4}·T_history)"));
        out.extend(outside(
            "history_temperature_c",
            " °C",
            (history, history),
            range,
            law,
        ));
    }
    out
}

/// Warnings for a cell state outside the training range.
pub fn state_warnings(
    norm: &Normalization,
    laws: &PowerLaws,
    state: &crate::model::evaluator::CellState,
) -> Vec<String> {
    let t = state.temperature_c;
    state_range_warnings(
        norm,
        laws,
        state.age_days,
        (t, t),
        Some(state.efc),
        state.history_temperature_c,
    )
}

/// One warning per session condition outside the model's training range. The C-rate and
/// state of charge are checked over what the session allows (the cell side of ±p_max, [e_min, e_max]).
pub fn warnings(norm: &Normalization, laws: &PowerLaws, session: &Session) -> Vec<String> {
    let s = &session.file;
    let temperatures = session
        .temperature_c
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &t| {
            (lo.min(t), hi.max(t))
        });
    let mut out = state_range_warnings(
        norm,
        laws,
        s.age_days,
        temperatures,
        s.efc,
        s.history_temperature_c,
    );
    // The cell's C-rate soh·Δe/dt (per unit of the capacity when new) at full power in
    // either direction.
    let soh = session.state_of_health();
    let (up, down) = (
        soh * session.charge_gain() * s.p_max_kw / s.dt_h,
        soh * session.discharge_gain() * s.p_max_kw / s.dt_h,
    );
    out.extend(outside("C-rate", " /h", (-down, up), &norm.c_rate, None));
    if let Some(range) = &norm.soc {
        out.extend(outside(
            "state of charge",
            " pu",
            (s.e_min, s.e_max),
            range,
            None,
        ));
    }
    out
}
