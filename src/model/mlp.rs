//! Baseline: a plain multilayer perceptron of the PICNN's size, with no convexity constraint.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{softplus, tanh};
use burn::tensor::{Device, Tensor};

use super::rows::over_rows;

/// tanh hidden layers over (x, y) and a softplus output (a fade rate is never negative).
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

/// Builds an [`Mlp`] over `n_in` inputs with the given layer widths (the last is the output
/// width).
pub fn mlp(n_in: usize, hidden: &[usize], device: &Device) -> Mlp {
    let mut width = n_in;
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
    /// - input: `[batch, n_in]` (every input, normalised as for the PICNN)
    /// - output: `[batch, width of the last layer]`, ≥ 0
    pub fn forward(&self, input: Tensor<2>) -> Tensor<2> {
        let batch = input.dims()[0];
        let mut h = input;
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            // W·h + b with the bias repeated as an outer product ([`over_rows`]), whose
            // gradient is one matrix product, where `Linear::forward`'s broadcast is not.
            h = h.matmul(layer.weight.val());
            if let Some(bias) = &layer.bias {
                let width = bias.dims()[0];
                h = h + over_rows(bias.val().reshape([1, width]), batch);
            }
            h = if i == last { softplus(h, 1.0) } else { tanh(h) };
        }
        h
    }
}
