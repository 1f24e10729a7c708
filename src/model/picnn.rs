//! The partially input-convex neural network (PICNN, Amos et al. 2017; the paper's Algorithm 2).
//!
//! With x the non-convex inputs (the cell's state: age, temperature, throughput) and y one
//! convex input (the C-rate, or the state of charge), layer i computes
//!
//! ```text
//! u_{i+1} = tanh(W̃ᵢ uᵢ + b̃ᵢ),                                  u₀ = x
//! z_{i+1} = softplus( W⁽ᶻ⁾ᵢ (zᵢ ⊙ relu(W⁽ᶻᵘ⁾ᵢ uᵢ + b⁽ᶻ⁾ᵢ))
//!                    + W⁽ʸ⁾ᵢ (y ⊙ (W⁽ʸᵘ⁾ᵢ uᵢ + b⁽ʸ⁾ᵢ))
//!                    + W⁽ᵘ⁾ᵢ uᵢ + bᵢ )
//! ```
//!
//! (layer 0 has no z term). softplus is convex and non-decreasing, the gates relu(·) are
//! non-negative, so with every W⁽ᶻ⁾ ≥ 0 each z_{i+1} is convex in y by induction; the output
//! z_k is convex in y and, being a softplus, never negative. Nothing constrains the x path.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, softplus, tanh};
use burn::tensor::{Device, Tensor};

use super::fade::{TensorReadError, values};
use super::rows::over_rows;
use super::weights::{Dense, LayerWeights, PicnnWeights};

/// Number of convex inputs y of one PICNN.
pub const N_Y: usize = 1;

/// Architecture of a [`Picnn`].
#[derive(Debug, Clone, PartialEq)]
pub struct PicnnConfig {
    /// Number of non-convex inputs x.
    pub n_x: usize,
    /// Width of each z layer; the last is the output width (1).
    pub hidden: Vec<usize>,
}

/// One layer of the convex path.
#[derive(Module, Debug)]
pub struct ConvexLayer {
    /// W⁽ᶻᵘ⁾ᵢ, b⁽ᶻ⁾ᵢ: the gate of zᵢ (absent in layer 0).
    gate: Option<Linear>,
    /// W⁽ᶻ⁾ᵢ (kept ≥ 0, no bias; absent in layer 0).
    z: Option<Linear>,
    /// W⁽ʸᵘ⁾ᵢ, b⁽ʸ⁾ᵢ: the x-dependent scaling of y.
    y_gate: Linear,
    /// W⁽ʸ⁾ᵢ (no bias).
    y: Linear,
    /// W⁽ᵘ⁾ᵢ, bᵢ.
    u: Linear,
}

/// The PICNN: a non-convex path over x and a convex path over y.
#[derive(Module, Debug)]
pub struct Picnn {
    /// W̃ᵢ, b̃ᵢ for i = 0 … k−2.
    x_path: Vec<Linear>,
    layers: Vec<ConvexLayer>,
}

impl PicnnConfig {
    pub fn init(&self, device: &Device) -> Picnn {
        let k = self.hidden.len();
        // Width of uᵢ: u₀ = x, then the z widths (the x path mirrors the convex path).
        let u_width = |i: usize| if i == 0 { self.n_x } else { self.hidden[i - 1] };
        let x_path = (0..k - 1)
            .map(|i| LinearConfig::new(u_width(i), self.hidden[i]).init(device))
            .collect();
        let layers = (0..k)
            .map(|i| {
                let (n_u, n_out) = (u_width(i), self.hidden[i]);
                let (gate, z) = if i == 0 {
                    (None, None)
                } else {
                    let n_z = self.hidden[i - 1];
                    let z = LinearConfig::new(n_z, n_out).with_bias(false).init(device);
                    (
                        Some(LinearConfig::new(n_u, n_z).init(device)),
                        Some(nonnegative(z)),
                    )
                };
                ConvexLayer {
                    gate,
                    z,
                    y_gate: LinearConfig::new(n_u, N_Y).init(device),
                    y: LinearConfig::new(N_Y, n_out).with_bias(false).init(device),
                    u: LinearConfig::new(n_u, n_out).init(device),
                }
            })
            .collect();
        Picnn { x_path, layers }
    }
}

/// Clamps a weight to ≥ 0 as a new graph leaf (a clamp node would be consumed by the
/// first backward pass and break the next one).
fn nonnegative(mut linear: Linear) -> Linear {
    linear.weight = linear.weight.map(|w| {
        let trainable = w.is_require_grad();
        let clamped = w.clamp_min(0.0).detach();
        if trainable {
            clamped.require_grad()
        } else {
            clamped
        }
    });
    linear
}

impl Picnn {
    /// - x: `[batch, n_x]` normalised non-convex inputs (or `[1, n_x]`, broadcast over y's batch)
    /// - y: `[batch, 1]` normalised convex input
    /// - output: `[batch, width of the last layer]`, ≥ 0 and convex in y
    pub fn forward(&self, x: Tensor<2>, y: Tensor<2>) -> Tensor<2> {
        let batch = y.dims()[0];
        let mut u = x;
        let mut z: Option<Tensor<2>> = None;
        for (i, layer) in self.layers.iter().enumerate() {
            let y_gate = over_rows(layer.y_gate.forward(u.clone()), batch);
            let mut pre =
                layer.y.forward(y.clone() * y_gate) + over_rows(layer.u.forward(u.clone()), batch);
            if let (Some(z_prev), Some(gate), Some(wz)) = (z, &layer.gate, &layer.z) {
                let gate = over_rows(relu(gate.forward(u.clone())), batch);
                pre = pre + wz.forward(z_prev * gate);
            }
            z = Some(softplus(pre, 1.0));
            if let Some(step) = self.x_path.get(i) {
                u = tanh(step.forward(u));
            }
        }
        z.expect("a PICNN has at least one layer")
    }

    /// Projects every W⁽ᶻ⁾ onto the non-negative orthant (after each optimiser step).
    /// `Param::map` keeps the parameter ids, so the optimiser state carries over.
    pub fn clamp_convex_weights(mut self) -> Self {
        for layer in &mut self.layers {
            layer.z = layer.z.take().map(nonnegative);
        }
        self
    }

    /// The same network with its output independent of y: the last layer's W⁽ʸ⁾ and W⁽ᶻ⁾
    /// set to 0 (`Param::map` keeps the ids). Its output is then a function of x alone, so
    /// the even part ½·(f(c) + f(−c)) − f(0) of [`super::fade_net`] is exactly 0. Applied
    /// after each optimiser step (as the W⁽ᶻ⁾ clamp), it holds a flat rate law.
    pub fn without_rate_shape(mut self) -> Self {
        let zero = |mut linear: Linear| {
            linear.weight = linear.weight.map(|w| w.zeros_like());
            linear
        };
        if let Some(last) = self.layers.last_mut() {
            let y = last.y.clone();
            last.y = zero(y);
            last.z = last.z.take().map(zero);
        }
        self
    }

    /// The weights as plain numbers.
    pub fn weights(&self) -> Result<PicnnWeights, TensorReadError> {
        let optional = |l: &Option<Linear>| l.as_ref().map(dense).transpose();
        Ok(PicnnWeights {
            x_path: self.x_path.iter().map(dense).collect::<Result<_, _>>()?,
            layers: self
                .layers
                .iter()
                .map(|l| {
                    Ok(LayerWeights {
                        gate: optional(&l.gate)?,
                        z: optional(&l.z)?,
                        y_gate: dense(&l.y_gate)?,
                        y: dense(&l.y)?,
                        u: dense(&l.u)?,
                    })
                })
                .collect::<Result<_, TensorReadError>>()?,
        })
    }
}

fn dense(linear: &Linear) -> Result<Dense, TensorReadError> {
    let [d_in, d_out] = linear.weight.val().dims();
    Ok(Dense {
        d_in,
        d_out,
        weight: values(linear.weight.val().flatten::<1>(0, 1))?,
        bias: linear.bias.as_ref().map(|b| values(b.val())).transpose()?,
    })
}
