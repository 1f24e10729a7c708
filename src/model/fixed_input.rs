//! A PICNN with its non-convex input fixed: the convex path alone, for evaluating one
//! network at many values of y (every interval of a session, every Newton iteration).
//!
//! With x fixed, the whole x path is constant: u, the gates relu(W⁽ᶻᵘ⁾u + b⁽ᶻ⁾), the
//! y-gates W⁽ʸᵘ⁾u + b⁽ʸ⁾ and W⁽ᵘ⁾u + b. Each layer of [`super::picnn`] then reduces to
//!
//! ```text
//! zᵢ₊₁ = softplus(aᵢ·y + bᵢ + zᵢ·W̃ᵢ),   aᵢ = W⁽ʸ⁾ᵢ·(W⁽ʸᵘ⁾ᵢu + b⁽ʸ⁾ᵢ),  bᵢ = W⁽ᵘ⁾ᵢu + bᵢ,
//! W̃ᵢ = diag(relu(W⁽ᶻᵘ⁾ᵢu + b⁽ᶻ⁾ᵢ))·W⁽ᶻ⁾ᵢ  (≥ 0 wherever W⁽ᶻ⁾ ≥ 0: still convex in y)
//! ```
//!
//! which is the same arithmetic as [`PicnnWeights::forward`] with the constant part
//! computed once.

use num_dual::DualNum;

use super::weights::{PicnnWeights, softplus_dual};

/// One layer of the convex path with the x path folded in.
#[derive(Debug, Clone, PartialEq)]
struct FixedLayer {
    /// aᵢ, `[d_out]`.
    y_weight: Vec<f64>,
    /// bᵢ, `[d_out]`.
    bias: Vec<f64>,
    /// W̃ᵢ row-major `[d_in][d_out]` (absent in layer 0).
    z_weight: Option<Vec<f64>>,
}

/// The network y ↦ f(x, y) at one fixed x.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedInputPicnn {
    layers: Vec<FixedLayer>,
}

impl FixedInputPicnn {
    /// Folds the x path of `weights` at the (normalised) non-convex input `x`.
    pub fn new(weights: &PicnnWeights, x: &[f64]) -> Self {
        let mut u = x.to_vec();
        let mut layers = Vec::with_capacity(weights.layers.len());
        for (i, layer) in weights.layers.iter().enumerate() {
            let y_gate = layer.y_gate.apply(&u)[0]; // one convex input: W⁽ʸᵘ⁾ is [n_u][1]
            let y_weight = layer.y.weight.iter().map(|w| w * y_gate).collect();
            let z_weight = layer.gate.as_ref().zip(layer.z.as_ref()).map(|(gate, wz)| {
                let gate = gate.apply(&u);
                wz.weight
                    .chunks(wz.d_out)
                    .zip(&gate)
                    .flat_map(|(row, g)| row.iter().map(move |w| w * g.max(0.0)))
                    .collect()
            });
            layers.push(FixedLayer {
                y_weight,
                bias: layer.u.apply(&u),
                z_weight,
            });
            if let Some(step) = weights.x_path.get(i) {
                u = step.apply(&u).into_iter().map(f64::tanh).collect();
            }
        }
        Self { layers }
    }

    /// f at y, a plain or dual number (exact forward-mode derivatives).
    pub fn forward<D: DualNum<Primitive = f64> + Copy>(&self, y: D) -> D {
        let mut z: Vec<D> = Vec::new();
        for layer in &self.layers {
            let mut pre: Vec<D> = layer
                .y_weight
                .iter()
                .zip(&layer.bias)
                .map(|(a, b)| y * *a + *b)
                .collect();
            if let Some(weight) = &layer.z_weight {
                for (z_m, row) in z.iter().zip(weight.chunks(pre.len())) {
                    for (p, w) in pre.iter_mut().zip(row) {
                        *p += *z_m * *w;
                    }
                }
            }
            z = pre.into_iter().map(softplus_dual).collect();
        }
        z.first().copied().unwrap_or(D::from(f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::weights::{Dense, LayerWeights};
    use num_dual::Dual2_64;

    fn dense(d_in: usize, d_out: usize, seed: f64, bias: bool) -> Dense {
        let value = |k: usize| ((k as f64 + 1.0) * seed).sin();
        Dense {
            d_in,
            d_out,
            weight: (0..d_in * d_out).map(value).collect(),
            bias: bias.then(|| (0..d_out).map(|k| value(k + 100)).collect()),
        }
    }

    /// A three-layer PICNN (widths 3, 2, 1) on two non-convex inputs, W⁽ᶻ⁾ ≥ 0; the first
    /// gate of layers 1 and 2 is negative at every input (|u·W| ≤ 2 after tanh), so relu cuts it.
    fn network() -> PicnnWeights {
        let widths = [3, 2, 1];
        let layers = widths
            .iter()
            .enumerate()
            .map(|(i, &d_out)| {
                let seed = 0.7 + i as f64;
                let d_in = if i == 0 { 0 } else { widths[i - 1] };
                LayerWeights {
                    gate: (i > 0).then(|| {
                        let mut gate = dense(2, d_in, seed * 1.3, true);
                        gate.bias.as_mut().expect("bias")[0] = -5.0;
                        gate
                    }),
                    z: (i > 0).then(|| {
                        let mut z = dense(d_in, d_out, seed * 1.7, false);
                        z.weight.iter_mut().for_each(|w| *w = w.abs());
                        z
                    }),
                    y_gate: dense(2, 1, seed * 1.9, true),
                    y: dense(1, d_out, seed * 2.3, false),
                    u: dense(2, d_out, seed * 2.9, true),
                }
            })
            .collect();
        PicnnWeights {
            x_path: vec![dense(2, 2, 3.1, true), dense(2, 2, 3.7, true)],
            layers,
        }
    }

    #[test]
    fn matches_the_full_network_at_its_input() {
        let weights = network();
        for x in [[0.3, -1.2], [-0.8, 0.5], [2.0, 2.0]] {
            let fixed = FixedInputPicnn::new(&weights, &x);
            for y in [-3.0, -0.4, 0.0, 0.9, 4.0] {
                let dual = Dual2_64::from_re(y).derivative();
                let (full, folded) = (weights.forward_dual(&x, dual), fixed.forward(dual));
                for (a, b) in [
                    (full.re, folded.re),
                    (full.v1, folded.v1),
                    (full.v2, folded.v2),
                ] {
                    assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
                }
                assert!((fixed.forward(y) - full.re).abs() <= 1e-12 * full.re.abs().max(1.0));
            }
        }
    }
}
