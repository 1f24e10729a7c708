//! How a model's state scales grow, in raw units: the exponents of its power laws in age
//! and throughput and the growth of its calendar rate with temperature and state of charge.
//!
//! ```text
//! r_cal ∝ (1 + age)^p · e^{q·T} · e^{h·T_history} · e^{k·soc},     r_cyc ∝ (1 + efc)^p′ · e^{c·T}
//! ```
//!
//! Each is a linear term's slope in the normalised input divided by that input's standard
//! deviation (age and throughput enter as ln(1 + v)). They decide how the model extrapolates
//! beyond the training cells' ages and throughputs, and how it prices a session that rests
//! at another state of charge than the training cells did.

use serde::{Deserialize, Serialize};

use super::evaluator::RateEvaluator;
use super::normalization::Affine;
use super::scale::ScaleWeights;

/// The columns of x: age, temperature and throughput.
const AGE: usize = 0;
const TEMPERATURE: usize = 1;
const EFC: usize = 2;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLaws {
    /// p: the calendar rate at a fixed temperature and state of charge ∝ (1 + age)^p.
    pub calendar_age_exponent: Option<f64>,
    /// q: d ln r_cal / dT, per K.
    pub calendar_per_kelvin: Option<f64>,
    /// h: d ln r_cal / d T_history, per K, the mean temperature lived at so far (None
    /// without the history input).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calendar_history_per_kelvin: Option<f64>,
    /// k: d ln r_cal / d soc, per unit of state of charge (None without a soc input).
    pub calendar_soc_exponent: Option<f64>,
    /// p′: the cycling rate at a fixed C-rate ∝ (1 + efc)^p′ (None for a model without
    /// throughput, whose cycling scale has free terms in age and temperature instead).
    pub cycling_efc_exponent: Option<f64>,
    /// c: d ln r_cyc / dT, per K, where the cycling scale has a temperature term (held from
    /// cycle tests at several temperatures; None without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycling_per_kelvin: Option<f64>,
}

/// The raw-unit slope of `column` in `scale`: None when the scale has no linear term in it,
/// or also reads it through a free term (then it is no power law).
fn slope(
    scale: &ScaleWeights,
    column: usize,
    input: Option<&Affine>,
    logarithmic: bool,
) -> Option<f64> {
    let input = input.filter(|a| a.log1p == logarithmic)?;
    if scale.columns.contains(&column) {
        return None;
    }
    let j = scale.power_columns.iter().position(|&c| c == column)?;
    Some(scale.power[j] / input.std)
}

impl PowerLaws {
    pub fn of(model: &RateEvaluator) -> Self {
        let (w, norm) = (&model.weights, &model.norm);
        Self {
            calendar_age_exponent: slope(&w.calendar_scale, AGE, Some(&norm.age_days), true),
            calendar_per_kelvin: slope(
                &w.calendar_scale,
                TEMPERATURE,
                Some(&norm.temperature_c),
                false,
            ),
            calendar_history_per_kelvin: norm.history_column().and_then(|column| {
                slope(&w.calendar_scale, column, norm.history_c.as_ref(), false)
            }),
            calendar_soc_exponent: w
                .soc_exponent
                .zip(norm.soc.as_ref())
                .map(|(kappa, soc)| kappa / soc.std),
            cycling_efc_exponent: slope(&w.cycling_scale, EFC, norm.efc.as_ref(), true),
            cycling_per_kelvin: slope(
                &w.cycling_scale,
                TEMPERATURE,
                Some(&norm.temperature_c),
                false,
            ),
        }
    }
}
