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

use burn::module::{Module, Param};
use burn::nn::Initializer;
use burn::tensor::activation::{softplus, tanh};
use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::fade::{TensorReadError, scalar, values};

/// The direction a term is allowed to move in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Trend {
    Free,
    /// Non-decreasing: |W| and |V| in effect.
    Increasing,
    /// Non-increasing: |W| and −|V| in effect.
    Decreasing,
    /// Linear in the (log-normalised) input with a slope ≤ 0: a decaying power law.
    PowerLaw,
    /// Linear with a slope ≥ 0 (an Arrhenius-like exponential growth of the rate, which
    /// keeps growing outside the training range where a tanh term saturates).
    LinearIncreasing,
}

/// One term of a scale: the column of x it reads and its allowed trend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TermSpec {
    pub column: usize,
    pub trend: Trend,
}

/// log A(x) as a sum of one term per input it reads, all terms in one batch of tensor
/// operations: h = tanh(xᵢ·W[i, k] + B[i, k]), log A = Σᵢₖ V[i, k]·h[i, k] + c.
/// A term with a trend is monotone by construction (tanh is increasing: |W| with |V| is
/// non-decreasing, |W| with −|V| non-increasing); a power law has slope −softplus(θ) ≤ 0, a
/// growing linear term softplus(θ) ≥ 0.
#[derive(Module, Debug)]
pub struct AdditiveScale {
    /// The columns of x it reads, one term each.
    columns: Vec<usize>,
    /// Per term: 0 free, 1 increasing, −1 decreasing.
    trends: Vec<i8>,
    /// The columns of x that enter linearly, with θ `[n, 1]` and the sign of each slope:
    /// −1: −softplus(θ), +1: softplus(θ).
    power_columns: Vec<usize>,
    power_signs: Vec<i8>,
    power: Option<Param<Tensor<2>>>,
    /// `[terms, width]` input weights and biases of the hidden units.
    weight: Param<Tensor<2>>,
    bias: Param<Tensor<2>>,
    /// `[terms · width, 1]` output weights, and the output bias `[1]`.
    out: Param<Tensor<2>>,
    out_bias: Param<Tensor<1>>,
}

/// Builds an [`AdditiveScale`] over the given terms with `width` hidden units per term.
pub fn additive_scale(terms: &[TermSpec], width: usize, device: &Device) -> AdditiveScale {
    let linear = |t: &TermSpec| matches!(t.trend, Trend::PowerLaw | Trend::LinearIncreasing);
    let power_columns: Vec<usize> = terms
        .iter()
        .filter(|t| linear(t))
        .map(|t| t.column)
        .collect();
    let power_signs: Vec<i8> = terms
        .iter()
        .filter(|t| linear(t))
        .map(|t| match t.trend {
            Trend::PowerLaw => -1,
            _ => 1,
        })
        .collect();
    let terms: Vec<TermSpec> = terms.iter().copied().filter(|t| !linear(t)).collect();
    let n = terms.len();
    // burn's Linear default: Kaiming-uniform with gain 1/√3 over the fan-in.
    let kaiming = |shape: [usize; 2], fan_in: usize, fan_out: usize| {
        Initializer::KaimingUniform {
            gain: 1.0 / 3f64.sqrt(),
            fan_out_only: false,
        }
        .init_with(shape, Some(fan_in), Some(fan_out), device)
    };
    AdditiveScale {
        columns: terms.iter().map(|t| t.column).collect(),
        trends: terms
            .iter()
            .map(|t| match t.trend {
                Trend::Increasing => 1,
                Trend::Decreasing => -1,
                _ => 0,
            })
            .collect(),
        power: (!power_columns.is_empty()).then(|| {
            Initializer::Zeros.init_with([power_columns.len(), 1], Some(1), Some(1), device)
        }),
        power_columns,
        power_signs,
        weight: kaiming([n, width], 1, width),
        bias: kaiming([n, width], 1, width),
        out: kaiming([n * width, 1], width, 1),
        out_bias: Initializer::Zeros.init_with([1], Some(1), Some(1), device),
    }
}

impl AdditiveScale {
    /// - x: `[batch, n_x]` normalised
    /// - output: `[batch, 1]`, log A(x)
    pub fn log_scale(&self, x: Tensor<2>) -> Tensor<2> {
        let [batch, _] = x.dims();
        let device = x.device();
        let [n, width] = self.weight.val().dims();
        let (weight, out, power) = self.effective();
        let index = Tensor::<1, Int>::from_data(
            TensorData::new(self.columns.iter().map(|&c| c as i64).collect(), [n]),
            &device,
        );
        let xs: Tensor<3> = x.clone().select(1, index).reshape([batch, n, 1]);
        let w: Tensor<3> = weight.reshape([1, n, width]);
        let b: Tensor<3> = self.bias.val().reshape([1, n, width]);
        let h = tanh(xs * w + b).reshape([batch, n * width]);
        let mut log = h.matmul(out) + self.out_bias.val().reshape([1, 1]);
        if let Some(power) = power {
            let columns = self.power_columns.iter().map(|&c| c as i64).collect();
            let index = Tensor::<1, Int>::from_data(
                TensorData::new(columns, [self.power_columns.len()]),
                &device,
            );
            log = log + x.select(1, index).matmul(power);
        }
        log
    }

    /// Masks `[rows, 1]`-blocks of the terms whose trend passes `f`, as `[rows, cols]`.
    fn mask(&self, f: fn(i8) -> bool, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
        let n = self.trends.len().max(1);
        let data: Vec<f32> = self
            .trends
            .iter()
            .flat_map(|&t| std::iter::repeat_n(if f(t) { 1.0 } else { 0.0 }, rows * cols / n))
            .collect();
        Tensor::<2>::from_data(TensorData::new(data, [rows, cols]), device)
    }

    /// The hidden weights, output weights and power slopes in effect: monotone terms use
    /// |W| and ±|V|, power laws −softplus(θ) (≤ 0), so no constraint ever traps a parameter.
    fn effective(&self) -> (Tensor<2>, Tensor<2>, Option<Tensor<2>>) {
        let (w, v) = (self.weight.val(), self.out.val());
        let device = w.device();
        let [n, width] = w.dims();
        let free_w = self.mask(|t| t == 0, n, width, &device);
        let w = w.clone() * free_w.clone() + w.abs() * (free_w.neg() + 1.0);
        let free_v = self.mask(|t| t == 0, n * width, 1, &device);
        let up = self.mask(|t| t == 1, n * width, 1, &device);
        let down = self.mask(|t| t == -1, n * width, 1, &device);
        let v = v.clone() * free_v + v.clone().abs() * up - v.abs() * down;
        let power = self.power.as_ref().map(|p| {
            let theta = p.val();
            let signs: Vec<f32> = self.power_signs.iter().map(|&s| f32::from(s)).collect();
            let n = signs.len();
            softplus(theta, 1.0) * Tensor::<2>::from_data(TensorData::new(signs, [n, 1]), &device)
        });
        (w, v, power)
    }

    pub fn weights(&self) -> Result<ScaleWeights, TensorReadError> {
        let [_, width] = self.weight.val().dims();
        let (weight, out, power) = self.effective();
        let rows = |t: Tensor<2>| -> Result<Vec<Vec<f64>>, TensorReadError> {
            Ok(values(t)?.chunks(width).map(<[f64]>::to_vec).collect())
        };
        Ok(ScaleWeights {
            columns: self.columns.clone(),
            weight: rows(weight)?,
            bias: rows(self.bias.val())?,
            out: rows(out)?,
            power_columns: self.power_columns.clone(),
            power: power.map(values).transpose()?.unwrap_or_default(),
            out_bias: scalar(self.out_bias.val())?,
        })
    }
}

/// The weights of an [`AdditiveScale`]: one term per column of x it reads, term i computing
/// mᵢ(v) = Σₖ out[i][k]·tanh(v·weight[i][k] + bias[i][k]); log A = Σᵢ mᵢ(x[columns[i]])
/// + Σⱼ power[j]·x[power_columns[j]] + out_bias.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleWeights {
    /// Indices into x (age_days, temperature_c, efc).
    pub columns: Vec<usize>,
    pub weight: Vec<Vec<f64>>,
    pub bias: Vec<Vec<f64>>,
    pub out: Vec<Vec<f64>>,
    /// Columns that enter linearly, and their slopes (≤ 0): Σ power[j]·x[power_columns[j]].
    pub power_columns: Vec<usize>,
    pub power: Vec<f64>,
    pub out_bias: f64,
}

impl ScaleWeights {
    /// log A(x) for one normalised input.
    pub fn log_scale(&self, x: &[f64]) -> f64 {
        let mut sum = self.out_bias;
        for (&column, slope) in self.power_columns.iter().zip(&self.power) {
            sum += slope * x[column];
        }
        for (i, &column) in self.columns.iter().enumerate() {
            let v = x[column];
            for ((w, b), o) in self.weight[i].iter().zip(&self.bias[i]).zip(&self.out[i]) {
                sum += o * (v * w + b).tanh();
            }
        }
        sum
    }
}
