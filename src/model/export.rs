//! The exchange form of a trained PICNN (`v2g export`): every weight with its shape, the
//! activations, the normalisation and the units, as one JSON document.
//!
//! Schema (`format` = `v2g-picnn/1`), with `Dense = {d_in, d_out, weight, bias}` computing
//! `out = in · W + b`, `W` row-major `[d_in][d_out]`, `bias` absent (null) for W⁽ᶻ⁾ and W⁽ʸ⁾:
//!
//! ```text
//! inputs.x        ["age_days", "temperature_c"]  normalised (v − mean)/std
//! inputs.y        ["c_rate"]                     normalised (v − mean)/std
//! normalization   {age_days, temperature_c, c_rate: {mean, std, min, max}, rate_scale_per_h}
//! x_path[i]       Dense W̃ᵢ, b̃ᵢ, followed by tanh            (i = 0 … k−2)
//! layers[i]       {gate: Dense W⁽ᶻᵘ⁾ᵢ,b⁽ᶻ⁾ᵢ | null, z: Dense W⁽ᶻ⁾ᵢ | null,
//!                  y_gate: Dense W⁽ʸᵘ⁾ᵢ,b⁽ʸ⁾ᵢ, y: Dense W⁽ʸ⁾ᵢ, u: Dense W⁽ᵘ⁾ᵢ,bᵢ}
//! output          rate = rate_scale_per_h · z_k, fraction of Q₀ per hour
//! ```

use serde::{Deserialize, Serialize};

use super::normalization::Normalization;
use super::weights::PicnnWeights;

pub const FORMAT: &str = "v2g-picnn/1";

/// Names and units of the model's inputs and output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Interface {
    pub x: Vec<String>,
    pub y: Vec<String>,
    pub units: Vec<(String, String)>,
    pub output: String,
}

/// The exported model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportedModel {
    pub format: String,
    pub formula: Vec<String>,
    pub activations: Vec<(String, String)>,
    pub inputs: Interface,
    pub normalization: Normalization,
    #[serde(flatten)]
    pub weights: PicnnWeights,
}

impl ExportedModel {
    pub fn new(weights: PicnnWeights, normalization: Normalization) -> Self {
        let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
        Self {
            format: FORMAT.to_string(),
            formula: vec![
                "u_0 = x_normalised; u_{i+1} = tanh(u_i · x_path[i].W + x_path[i].b)".to_string(),
                "z_1 = softplus(layers[0].y(y ⊙ layers[0].y_gate(u_0)) + layers[0].u(u_0))".to_string(),
                "z_{i+1} = softplus(layers[i].z(z_i ⊙ relu(layers[i].gate(u_i))) + layers[i].y(y ⊙ layers[i].y_gate(u_i)) + layers[i].u(u_i))".to_string(),
                "rate_per_h = normalization.rate_scale_per_h · z_k".to_string(),
            ],
            activations: vec![pair("x_path", "tanh"), pair("z", "softplus(a) = ln(1 + e^a)"), pair("gate", "relu")],
            inputs: Interface {
                x: vec!["age_days".to_string(), "temperature_c".to_string()],
                y: vec!["c_rate".to_string()],
                units: vec![
                    pair("age_days", "days since the cell's first reference discharge"),
                    pair("temperature_c", "°C"),
                    pair("c_rate", "1/h, charging power / capacity (positive = charging)"),
                ],
                output: "relative capacity-fade rate, fraction of Q0 per hour".to_string(),
            },
            normalization,
            weights,
        }
    }
}
