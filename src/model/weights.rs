//! The PICNN's weights as plain numbers, and the network evaluated from them in f64.
//!
//! This is the exchange form of a trained model (`v2g export`) and the reference for
//! checks that must not be blurred by f32 rounding (the convexity report). A [`Dense`]
//! layer computes `out = in · W + b` with `W` stored row-major as `[d_in][d_out]`.

use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::floor::{CyclingFloor, hinge};
use super::normalization::FloorRate;
use super::scale::ScaleWeights;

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
    softplus_dual(a)
}

/// softplus of a (dual) number, without overflow: a + ln(1 + e⁻ᵃ) for a > 0.
pub(crate) fn softplus_dual<D: DualNum<Primitive = f64> + Copy>(a: D) -> D {
    if a.re() > 0.0 {
        a + (-a).exp().ln_1p()
    } else {
        a.exp().ln_1p()
    }
}

impl PicnnWeights {
    /// The network output for one normalised input (x: the non-convex inputs; y: the convex one).
    pub fn forward(&self, x: &[f64], y: f64) -> f64 {
        self.forward_dual(x, y)
    }

    /// The forward pass with y a (possibly dual) number: the x path, gates and y-gates are
    /// plain f64, only the convex path carries y's derivatives (exact forward mode).
    pub fn forward_dual<D: DualNum<Primitive = f64> + Copy>(&self, x: &[f64], y: D) -> D {
        let mut u = x.to_vec();
        let mut z: Vec<D> = Vec::new();
        for (i, layer) in self.layers.iter().enumerate() {
            let y_gate = layer.y_gate.apply(&u)[0]; // one convex input: W⁽ʸᵘ⁾ is [n_u][1]
            let mut pre: Vec<D> = layer
                .u
                .apply(&u)
                .into_iter()
                .zip(&layer.y.weight) // W⁽ʸ⁾ is [1][d_out]
                .map(|(b, w)| y * (w * y_gate) + b)
                .collect();
            if let (Some(gate), Some(wz)) = (&layer.gate, &layer.z) {
                let gate = gate.apply(&u);
                for (m, (z_m, g)) in z.iter().zip(&gate).enumerate() {
                    let gated = *z_m * g.max(0.0);
                    let row = &wz.weight[m * wz.d_out..(m + 1) * wz.d_out];
                    for (p, w) in pre.iter_mut().zip(row) {
                        *p += gated * *w;
                    }
                }
            }
            z = pre.into_iter().map(softplus_dual).collect();
            if let Some(step) = self.x_path.get(i) {
                u = step.apply(&u).into_iter().map(f64::tanh).collect();
            }
        }
        z.first().copied().unwrap_or(D::from(f64::NAN))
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

/// The parts of a [`super::fade_net::FadeNet`] as plain numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FadeWeights {
    /// log A(x).
    pub calendar_scale: ScaleWeights,
    /// κ ≥ 0: r_cal = A(x)·exp(κ·y_soc) (absent: no state-of-charge input).
    pub soc_exponent: Option<f64>,
    /// log B(x).
    pub cycling_scale: ScaleWeights,
    /// a ≥ 0: the wear per unit of √(c² + δ²) − δ (c in 1/h).
    pub throughput: f64,
    /// f(c): a PICNN with the constant non-convex input 1.
    pub cycling: PicnnWeights,
    /// The window term (absent: the model has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<DepthWeights>,
    /// The cycling floor ([`super::floor`]; absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor: Option<CyclingFloor>,
}

/// The window term w = B(x)·β·((Θ + κ·D + ε)^γ − ε^γ) of a 24-h window
/// ([`super::fade_net`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthWeights {
    /// β > 0, hours of the cycling scale B.
    pub beta: f64,
    /// γ ≥ 1.
    pub gamma: f64,
    /// κ > 0: the weight of the depth D beside the charge moved Θ.
    pub kappa: f64,
}

impl DepthWeights {
    /// β·((u + ε)^γ − ε^γ) with its first two derivatives in u = Θ + κ·D ≥ 0.
    pub fn swing(&self, u: f64) -> (f64, f64, f64) {
        let eps = super::fade_net::DEPTH_SMOOTHING;
        let (b, g) = (self.beta, self.gamma);
        let d = u.max(0.0) + eps;
        (
            b * (d.powf(g) - eps.powf(g)),
            b * g * d.powf(g - 1.0),
            b * g * (g - 1.0) * d.powf(g - 2.0),
        )
    }
}

impl FadeWeights {
    /// The calendar part (before the rate scale): A(x)·exp(κ·y_soc).
    pub fn calendar(&self, x: &[f64], y_soc: f64) -> f64 {
        (self.calendar_scale.log_scale(x) + self.soc_exponent.unwrap_or(0.0) * y_soc).exp()
    }

    /// The cycling part (before the rate scale) at C-rate `c` (1/h, normalised `y`):
    /// B(x)·[a·(√(c² + δ²) − δ) + ½·(f(y) + f(2y₀ − y)) − f(y₀)].
    pub fn cycling(&self, x: &[f64], c: f64, y: f64, y0: f64) -> f64 {
        self.cycling_scale.log_scale(x).exp() * self.cycling_shape(c, y, y0)
    }

    /// g(c): u(c) = a·(√(c² + δ²) − δ) + ½·(f(y) + f(2y₀ − y)) − f(y₀), raised to the
    /// floor's chord below c₀ if the model has one; even in c (2y₀ − y is −c).
    pub fn cycling_shape(&self, c: f64, y: f64, y0: f64) -> f64 {
        let u = self.unfloored_shape(c, y, y0);
        self.floor.map_or(u, |floor| floor.apply(u, c))
    }

    /// u(c), the cycling shape without the floor.
    fn unfloored_shape(&self, c: f64, y: f64, y0: f64) -> f64 {
        let f = |y| self.cycling.forward(&[1.0], y);
        self.throughput * hinge(c) + 0.5 * (f(y) + f(2.0 * y0 - y)) - f(y0)
    }

    /// These weights with the floor at `rate` ([`super::floor`]; none for None), y₀ the
    /// normalised C-rate of 0.
    pub fn with_floor(self, rate: Option<FloorRate>, y0: f64) -> Self {
        let floor =
            rate.and_then(|r| CyclingFloor::new(r.c_rate, self.unfloored_shape(r.c_rate, r.y, y0)));
        Self { floor, ..self }
    }

    /// The wear of a window (before the rate scale): B(x)·β·((Θ + κ·D + ε)^γ − ε^γ), 0
    /// without a window term.
    pub fn window_wear(&self, x: &[f64], depth: f64, moved: f64) -> f64 {
        self.depth.map_or(0.0, |d| {
            self.cycling_scale.log_scale(x).exp() * d.swing(moved + d.kappa * depth).0
        })
    }

    /// The smallest W⁽ᶻ⁾ entry of the cycling PICNN, κ, a and γ − 1 (all must be ≥ 0).
    pub fn min_convex_weight(&self) -> f64 {
        self.cycling
            .min_convex_weight()
            .min(self.soc_exponent.unwrap_or(0.0))
            .min(self.throughput)
            .min(self.depth.map_or(f64::INFINITY, |d| d.gamma - 1.0))
    }
}
