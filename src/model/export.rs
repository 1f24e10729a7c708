//! The exchange form of a trained model (`v2g export`): every weight of both PICNNs with
//! its shape, the activations, the normalisation and the units, as one JSON document.
//!
//! Schema (`format` = `v2g-picnn/7`), with `Dense = {d_in, d_out, weight, bias}` computing
//! `out = in · W + b`, `W` row-major `[d_in][d_out]`, `bias` absent (null) for W⁽ᶻ⁾ and W⁽ʸ⁾:
//!
//! ```text
//! inputs.x        ["age_days", "temperature_c"(, "efc")(, "history_temperature_c")]
//!                 normalised (v − mean)/std
//! inputs.y        {calendar: "soc" | null, cycling: "c_rate"}
//! normalization   {age_days, temperature_c, efc?, history_temperature_c?, soc?, c_rate: {mean, std, min, max},
//!                  rate_scale_per_h}
//! calendar, cycling   one PICNN each:
//!   x_path[i]     Dense W̃ᵢ, b̃ᵢ, followed by tanh            (i = 0 … k−2)
//!   layers[i]     {gate: Dense W⁽ᶻᵘ⁾ᵢ,b⁽ᶻ⁾ᵢ | null, z: Dense W⁽ᶻ⁾ᵢ | null,
//!                  y_gate: Dense W⁽ʸᵘ⁾ᵢ,b⁽ʸ⁾ᵢ, y: Dense W⁽ʸ⁾ᵢ, u: Dense W⁽ᵘ⁾ᵢ,bᵢ}
//! output          rate = rate_scale_per_h · (g(x, y_soc) + (f(x, y) + f(x, 2y₀ − y))/2 − f(x, y₀))
//!                 g = calendar, f = cycling, y₀ = (0 − c_rate.mean)/c_rate.std,
//!                 y_soc = 0 when soc is not an input; fraction of Q₀ per hour
//! depth           {beta, gamma, kappa} | absent: the window term of a model with the `depth`
//!                 input, window_fade = rate_scale_per_h · exp(log_scale(cycling_scale)) ·
//!                 beta · ((Θ + kappa·D + ε)^gamma − ε^gamma) per 24-h window (new in /4)
//! floor           {c_rate, slope, softness} | absent: the cycling floor, the bracket u of
//!                 `cycling` replaced by smax(u, slope·(√(c_rate² + δ²) − δ)) with
//!                 smax(u, v) = softness·ln(e^{u/softness} + e^{v/softness}) − softness·ln 2;
//!                 normalization.c_floor_per_h = c_rate (new in /5)
//! normalization.training_use   {calendar_soc_factor, cycling_per_efc} | absent: ē and w̄ of
//!                 the state-of-health estimate ([`super::state_of_health`]; new in /6).
//!                 C-rates and charge moved are per unit of the capacity when new: a
//!                 session's are soh × its energy steps
//! history_temperature_c   x's last column where present: the mean cell temperature lived at
//!                 so far (°C), a term of calendar_scale (new in /7)
//! ```

use serde::{Deserialize, Serialize};

use super::fade_net::{DEPTH_SMOOTHING, THROUGHPUT_SMOOTHING};
use super::normalization::Normalization;
use super::weights::FadeWeights;

pub const FORMAT: &str = "v2g-picnn/7";

/// The convex input of each network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvexInputs {
    pub calendar: Option<String>,
    pub cycling: String,
}

/// Names and units of the model's inputs and output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Interface {
    pub x: Vec<String>,
    pub y: ConvexInputs,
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
    pub weights: FadeWeights,
}

impl ExportedModel {
    pub fn new(weights: FadeWeights, normalization: Normalization) -> Self {
        let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
        let mut x = vec!["age_days".to_string(), "temperature_c".to_string()];
        let mut units = vec![
            pair(
                "age_days",
                "days since the cell's first reference discharge",
            ),
            pair("temperature_c", "°C"),
        ];
        if normalization.efc.is_some() {
            x.push("efc".to_string());
            units.push(pair(
                "efc",
                "equivalent full cycles since the first reference, ∫|I| dt / (2·Q0)",
            ));
        }
        if normalization.history_c.is_some() {
            x.push("history_temperature_c".to_string());
            units.push(pair(
                "history_temperature_c",
                "°C, the mean cell temperature since the first reference",
            ));
        }
        if normalization.soc.is_some() {
            units.push(pair("soc", "state of charge, per unit"));
        }
        units.push(pair(
            "c_rate",
            "1/h, charging power / capacity (positive = charging)",
        ));
        let mut formula = vec![
                "x = (age_days, temperature_c[, efc][, history_temperature_c]) normalised: v ↦ (ln(1 + v) − mean)/std where normalization.<input>.log1p, else (v − mean)/std; y_soc and y likewise for soc and c_rate".to_string(),
                "log_scale(s) = s.out_bias + Σ_j s.power[j]·x[s.power_columns[j]] + Σ_i Σ_k s.out[i][k]·tanh(x[s.columns[i]]·s.weight[i][k] + s.bias[i][k])".to_string(),
                "calendar = exp(log_scale(calendar_scale) + soc_exponent·y_soc)   (soc_exponent null: no soc input, the term is 0)".to_string(),
                "f(y) = the PICNN `cycling` with non-convex input u_0 = [1]: u_{i+1} = tanh(u_i · x_path[i].W + x_path[i].b); z_1 = softplus(layers[0].y(y ⊙ layers[0].y_gate(u_0)) + layers[0].u(u_0)); z_{i+1} = softplus(layers[i].z(z_i ⊙ relu(layers[i].gate(u_i))) + layers[i].y(y ⊙ layers[i].y_gate(u_i)) + layers[i].u(u_i)); f = z_k".to_string(),
                format!("cycling = exp(log_scale(cycling_scale)) · (throughput·(√(c_rate² + δ²) − δ) + (f(y) + f(2·y0 − y))/2 − f(y0)), δ = {THROUGHPUT_SMOOTHING} /h, y0 = y at c_rate = 0"),
                "rate_per_h = normalization.rate_scale_per_h · (calendar + cycling)".to_string(),
            ];
        if weights.floor.is_some() {
            formula.push(format!("with floor: cycling = exp(log_scale(cycling_scale)) · smax(u, floor.slope·(√(c_rate² + δ²) − δ)), u the bracket above, smax(u, v) = floor.softness·ln(e^(u/floor.softness) + e^(v/floor.softness)) − floor.softness·ln 2, δ = {THROUGHPUT_SMOOTHING} /h"));
        }
        if weights.depth.is_some() {
            units.push(pair("window", "24 h from the session's start"));
            units.push(pair(
                "D",
                "a window's max − min of the state of charge, per unit",
            ));
            units.push(pair(
                "Θ",
                "a window's charge moved in and out, per unit of capacity",
            ));
            formula.push(format!("window_fade = normalization.rate_scale_per_h · exp(log_scale(cycling_scale)) · depth.beta · ((Θ + depth.kappa·D + ε)^depth.gamma − ε^depth.gamma) per window, ε = {DEPTH_SMOOTHING}; fraction of Q0"));
        }
        Self {
            format: FORMAT.to_string(),
            formula,
            activations: vec![
                pair("x_path", "tanh"),
                pair("z", "softplus(a) = ln(1 + e^a)"),
                pair("gate", "relu"),
            ],
            inputs: Interface {
                x,
                y: ConvexInputs {
                    calendar: normalization.soc.is_some().then(|| "soc".to_string()),
                    cycling: "c_rate".to_string(),
                },
                units,
                output: "relative capacity-fade rate, fraction of Q0 per hour".to_string(),
            },
            normalization,
            weights,
        }
    }
}
