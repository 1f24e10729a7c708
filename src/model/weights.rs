//! The PICNN's weights as plain numbers, and the network evaluated from them in f64.
//!
//! This is the exchange form of a trained model (`v2g export`) and the reference for
//! checks that must not be blurred by f32 rounding (the convexity report). A [`Dense`]
//! layer computes `out = in · W + b` with `W` stored row-major as `[d_in][d_out]`.

use serde::{Deserialize, Serialize};

/// An affine map `out = in · W + b`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dense {
    pub d_in: usize,
    pub d_out: usize,
    /// Row-major `[d_in][d_out]`.
    pub weight: Vec<f64>,
    /// `[d_out]`, absent for the bias-free maps W⁽ᶻ⁾ and W⁽ʸ⁾.
    pub bias: Option<Vec<f64>>,
}

impl Dense {
    pub fn apply(&self, input: &[f64]) -> Vec<f64> {
        let mut out = self.bias.clone().unwrap_or_else(|| vec![0.0; self.d_out]);
        for (i, v) in input.iter().enumerate() {
            let row = &self.weight[i * self.d_out..(i + 1) * self.d_out];
            for (o, w) in out.iter_mut().zip(row) {
                *o += v * w;
            }
        }
        out
    }
}

/// One convex-path layer (see [`super::picnn`] for the formula).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayerWeights {
    /// W⁽ᶻᵘ⁾, b⁽ᶻ⁾ (absent in layer 0).
    pub gate: Option<Dense>,
    /// W⁽ᶻ⁾ ≥ 0 (absent in layer 0).
    pub z: Option<Dense>,
    /// W⁽ʸᵘ⁾, b⁽ʸ⁾.
    pub y_gate: Dense,
    /// W⁽ʸ⁾.
    pub y: Dense,
    /// W⁽ᵘ⁾, b.
    pub u: Dense,
}

/// All weights of a PICNN.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PicnnWeights {
    /// W̃ᵢ, b̃ᵢ of the non-convex path (tanh after each).
    pub x_path: Vec<Dense>,
    pub layers: Vec<LayerWeights>,
}

/// softplus(a) = ln(1 + eᵃ), evaluated without overflow.
pub fn softplus(a: f64) -> f64 {
    a.max(0.0) + (-a.abs()).exp().ln_1p()
}

impl PicnnWeights {
    /// The network output for one normalised input (x: age, temperature; y: C-rate).
    pub fn forward(&self, x: [f64; 2], y: f64) -> f64 {
        let mut u = x.to_vec();
        let mut z: Option<Vec<f64>> = None;
        for (i, layer) in self.layers.iter().enumerate() {
            let scaled_y: Vec<f64> = layer.y_gate.apply(&u).iter().map(|g| g * y).collect();
            let mut pre: Vec<f64> = layer
                .y
                .apply(&scaled_y)
                .iter()
                .zip(layer.u.apply(&u))
                .map(|(a, b)| a + b)
                .collect();
            if let (Some(z_prev), Some(gate), Some(wz)) = (&z, &layer.gate, &layer.z) {
                let gated: Vec<f64> = z_prev
                    .iter()
                    .zip(gate.apply(&u))
                    .map(|(z, g)| z * g.max(0.0))
                    .collect();
                for (p, v) in pre.iter_mut().zip(wz.apply(&gated)) {
                    *p += v;
                }
            }
            z = Some(pre.into_iter().map(softplus).collect());
            if let Some(step) = self.x_path.get(i) {
                u = step.apply(&u).into_iter().map(f64::tanh).collect();
            }
        }
        z.and_then(|z| z.first().copied()).unwrap_or(f64::NAN)
    }

    /// The smallest entry of every W⁽ᶻ⁾ (convexity needs it ≥ 0); +∞ for a one-layer net.
    pub fn min_convex_weight(&self) -> f64 {
        self.layers
            .iter()
            .filter_map(|l| l.z.as_ref())
            .flat_map(|z| z.weight.iter().copied())
            .fold(f64::INFINITY, f64::min)
    }
}
