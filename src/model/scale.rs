//! A positive, log-additive function of the cell's state: the x-dependent factor of each part
//! of the fade rate.
//!
//! ```text
//! log A(x) = Σᵢ mᵢ(xᵢ),   mᵢ(v) = w₂ᵢ · tanh(w₁ᵢ · v + b₁ᵢ) + b₂ᵢ      (one small net per input)
//! ```
//!
//! Each scale reads some of the state's columns: calendar ageing age and temperature,
//! cycling wear temperature and throughput (age where the model has no throughput input).
//! Additive in the logarithm, as calendar ageing is in the physics (Arrhenius in temperature
//! times a power law in time): each input's effect is learned from all the data, instead of
//! from the few (age, temperature) pairs the training cells happen to visit together.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::tanh;
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::weights::Dense;

/// One input's term mᵢ.
#[derive(Module, Debug)]
pub struct InputTerm {
    hidden: Linear,
    out: Linear,
}

/// log A(x) as a sum of one term per input it reads.
#[derive(Module, Debug)]
pub struct AdditiveScale {
    /// The columns of x it reads, one term each.
    columns: Vec<usize>,
    terms: Vec<InputTerm>,
}

/// Builds an [`AdditiveScale`] over the given columns of x with `width` hidden units per term.
pub fn additive_scale(columns: &[usize], width: usize, device: &Device) -> AdditiveScale {
    AdditiveScale {
        columns: columns.to_vec(),
        terms: columns
            .iter()
            .map(|_| InputTerm {
                hidden: LinearConfig::new(1, width).init(device),
                out: LinearConfig::new(width, 1).init(device),
            })
            .collect(),
    }
}

impl AdditiveScale {
    /// - x: `[batch, n_x]` normalised
    /// - output: `[batch, 1]`, log A(x)
    pub fn log_scale(&self, x: Tensor<2>) -> Tensor<2> {
        let [batch, _] = x.dims();
        let mut sum: Option<Tensor<2>> = None;
        for (&i, term) in self.columns.iter().zip(&self.terms) {
            let v = x.clone().slice([0..batch, i..i + 1]);
            let m = term.out.forward(tanh(term.hidden.forward(v)));
            sum = Some(match sum {
                Some(s) => s + m,
                None => m,
            });
        }
        sum.unwrap_or_else(|| Tensor::zeros([batch, 1], &x.device()))
    }

    pub fn weights(&self) -> ScaleWeights {
        ScaleWeights {
            columns: self.columns.clone(),
            terms: self
                .terms
                .iter()
                .map(|t| TermWeights {
                    hidden: super::picnn::dense(&t.hidden),
                    out: super::picnn::dense(&t.out),
                })
                .collect(),
        }
    }
}

/// One term's weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermWeights {
    pub hidden: Dense,
    pub out: Dense,
}

/// The weights of an [`AdditiveScale`]: one term per column of x it reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleWeights {
    /// Indices into x (age_days, temperature_c, efc).
    pub columns: Vec<usize>,
    pub terms: Vec<TermWeights>,
}

impl ScaleWeights {
    /// log A(x) for one normalised input.
    pub fn log_scale(&self, x: &[f64]) -> f64 {
        self.terms
            .iter()
            .zip(&self.columns)
            .map(|(t, &i)| {
                let v = x[i];
                let h: Vec<f64> = t.hidden.apply(&[v]).into_iter().map(f64::tanh).collect();
                t.out.apply(&h)[0]
            })
            .sum()
    }
}
