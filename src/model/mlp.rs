//! Baseline: a plain multilayer perceptron of the PICNN's size, with no convexity constraint.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{softplus, tanh};
use burn::tensor::{Device, Tensor};

use super::picnn::{N_X, N_Y};

/// tanh hidden layers over (x, y) and a softplus output (a fade rate is never negative).
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

/// Builds an [`Mlp`] with the given layer widths (the last is the output width).
pub fn mlp(hidden: &[usize], device: &Device) -> Mlp {
    let mut width = N_X + N_Y;
    let layers = hidden
        .iter()
        .map(|&next| {
            let layer = LinearConfig::new(width, next).init(device);
            width = next;
            layer
        })
        .collect();
    Mlp { layers }
}

impl Mlp {
    /// - x: `[batch, 2]`, y: `[batch, 1]` (normalised as for the PICNN)
    /// - output: `[batch, width of the last layer]`, ≥ 0
    pub fn forward(&self, x: Tensor<2>, y: Tensor<2>) -> Tensor<2> {
        let mut h = Tensor::cat(vec![x, y], 1);
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(h);
            h = if i == last { softplus(h, 1.0) } else { tanh(h) };
        }
        h
    }
}
