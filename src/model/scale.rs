//! A positive, log-additive function of the cell's state: the x-dependent factor of each part
//! of the fade rate.
//!
//! ```text
//! log A(x) = Σᵢ mᵢ(xᵢ) + Σⱼ sⱼ·xⱼ + b,   mᵢ(v) = Σₖ Vᵢₖ · tanh(Wᵢₖ · v + Bᵢₖ)
//! ```
//!
//! Each scale reads some of the state's columns, either through a small free net mᵢ or
//! linearly with a signed slope sⱼ (in ln(1 + age) or ln(1 + efc) a power law of the rate, in
//! temperature an exponential growth). Additive in the logarithm, as calendar ageing is in the
//! physics (a power law in time times an exponential in temperature): each input's effect is
//! learned from all the data, instead of from the few (age, temperature) pairs the training
//! cells happen to visit together.

use burn::module::{Module, Param};
use burn::nn::Initializer;
use burn::tensor::activation::{softplus, tanh};
use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::fade::{TensorReadError, scalar, values};
use super::rows::over_rows;

/// How a term reads its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Trend {
    /// A free net of tanh units (any shape).
    Free,
    /// Linear in the (log-normalised) input with a slope ≤ 0: a decaying power law.
    PowerLaw,
    /// Linear with a slope ≥ 0 (an Arrhenius-like exponential growth of the rate, which
    /// keeps growing outside the training range where a tanh term would saturate).
    LinearIncreasing,
    /// Linear with a slope ≤ 0 (an exponential decline of the rate).
    LinearDecreasing,
}

/// One term of a scale: the column of x it reads and how.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TermSpec {
    pub column: usize,
    pub trend: Trend,
}

/// The free terms of a scale, all in one batch of tensor operations:
/// h = tanh(xᵢ·W[i, k] + B[i, k]), Σᵢₖ V[i, k]·h[i, k].
#[derive(Module, Debug)]
pub struct TanhTerms {
    /// The columns of x they read, one term each.
    columns: Vec<usize>,
    /// `[terms, width]` input weights and biases of the hidden units.
    weight: Param<Tensor<2>>,
    bias: Param<Tensor<2>>,
    /// `[terms · width, 1]` output weights.
    out: Param<Tensor<2>>,
}

/// log A(x): free tanh terms, signed linear terms and a bias. A linear term's slope is
/// ±softplus(θ): −1 for a power law (≤ 0), +1 for a growing term (≥ 0), so no constraint
/// ever traps a parameter.
#[derive(Module, Debug)]
pub struct AdditiveScale {
    tanh: Option<TanhTerms>,
    /// The columns of x that enter linearly, with θ `[n, 1]` and the sign of each slope.
    power_columns: Vec<usize>,
    power_signs: Vec<i8>,
    power: Option<Param<Tensor<2>>>,
    /// The slopes held instead of ±softplus(θ), from outside the data: one entry per linear
    /// term, None where the term's slope is trained.
    held_slopes: Vec<Option<f64>>,
    /// The output bias `[1]`.
    out_bias: Param<Tensor<1>>,
}

/// θ of a linear term's first step, its slope ±softplus(θ) per standard deviation: θ = 0
/// (0.69) for the power laws and the Arrhenius term, whose slopes are of that order; a
/// decline starts nearly flat (θ = −3: 0.049), as the history temperature's does: from
/// 0.69 per standard deviation the fit of a cell whose calendar rate barely depends on its
/// history (NMC811 LGMJ1: 0.02) stalls where softplus is flat (training loss 1.4e-3 against
/// 1.6e-5 without the term).
fn slope_start(trend: Trend) -> f32 {
    match trend {
        Trend::LinearDecreasing => -3.0,
        Trend::Free | Trend::PowerLaw | Trend::LinearIncreasing => 0.0,
    }
}

/// Builds an [`AdditiveScale`] over the given terms with `width` hidden units per free term.
pub fn additive_scale(terms: &[TermSpec], width: usize, device: &Device) -> AdditiveScale {
    let (free, linear): (Vec<TermSpec>, Vec<TermSpec>) =
        terms.iter().partition(|t| t.trend == Trend::Free);
    // burn's Linear default: Kaiming-uniform with gain 1/√3 over the fan-in.
    let kaiming = |shape: [usize; 2], fan_in: usize, fan_out: usize| {
        Initializer::KaimingUniform {
            gain: 1.0 / 3f64.sqrt(),
            fan_out_only: false,
        }
        .init_with(shape, Some(fan_in), Some(fan_out), device)
    };
    let n = free.len();
    AdditiveScale {
        tanh: (n > 0).then(|| TanhTerms {
            columns: free.iter().map(|t| t.column).collect(),
            weight: kaiming([n, width], 1, width),
            bias: kaiming([n, width], 1, width),
            out: kaiming([n * width, 1], width, 1),
        }),
        power: (!linear.is_empty()).then(|| {
            let start: Vec<f32> = linear.iter().map(|t| slope_start(t.trend)).collect();
            let n = start.len();
            Param::from_tensor(Tensor::from_data(TensorData::new(start, [n, 1]), device))
        }),
        power_columns: linear.iter().map(|t| t.column).collect(),
        power_signs: linear
            .iter()
            .map(|t| match t.trend {
                Trend::PowerLaw | Trend::LinearDecreasing => -1,
                Trend::Free | Trend::LinearIncreasing => 1,
            })
            .collect(),
        out_bias: Initializer::Zeros.init_with([1], Some(1), Some(1), device),
        held_slopes: vec![None; linear.len()],
    }
}

/// `x[:, columns]` as `[batch, columns.len()]`.
fn select(x: Tensor<2>, columns: &[usize]) -> Tensor<2> {
    let device = x.device();
    let index = Tensor::<1, Int>::from_data(
        TensorData::new(columns.iter().map(|&c| c as i64).collect(), [columns.len()]),
        &device,
    );
    x.select(1, index)
}

impl TanhTerms {
    /// - x: `[batch, n_x]` normalised
    /// - output: `[batch, 1]`
    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let [batch, _] = x.dims();
        let [n, width] = self.weight.val().dims();
        let xs: Tensor<3> = select(x, &self.columns).reshape([batch, n, 1]);
        let w: Tensor<3> = self.weight.val().reshape([1, n, width]);
        let b: Tensor<3> = self.bias.val().reshape([1, n, width]);
        tanh(xs * w + b)
            .reshape([batch, n * width])
            .matmul(self.out.val())
    }
}

impl AdditiveScale {
    /// The same scale with its linear terms' slopes held at `slopes` (normalised units, one
    /// entry per linear term in the order of the terms, None to train that one): a held
    /// term's θ receives no gradient. Entries past the linear terms are ignored.
    pub fn with_held_slopes(self, slopes: Vec<Option<f64>>) -> Self {
        let n = self.power_signs.len();
        let mut held = slopes;
        held.resize(n, None);
        Self {
            held_slopes: held,
            ..self
        }
    }

    /// - x: `[batch, n_x]` normalised
    /// - output: `[batch, 1]`, log A(x)
    pub fn log_scale(&self, x: Tensor<2>) -> Tensor<2> {
        let [batch, _] = x.dims();
        let mut log = over_rows(self.out_bias.val().reshape([1, 1]), batch);
        if let Some(tanh) = &self.tanh {
            log = log + tanh.forward(x.clone());
        }
        if let Some(slopes) = self.slopes() {
            log = log + select(x, &self.power_columns).matmul(slopes);
        }
        log
    }

    /// The linear terms' slopes in effect, `[n, 1]`: ±softplus(θ), or the held value.
    fn slopes(&self) -> Option<Tensor<2>> {
        self.power.as_ref().map(|p| {
            let theta = p.val();
            let options = (&theta.device(), theta.dtype());
            let column = |v: Vec<f64>| {
                let n = v.len();
                Tensor::<2>::from_data(TensorData::new(v, [n, 1]), options)
            };
            if self.held_slopes.iter().all(Option::is_some) {
                return column(self.held_slopes.iter().flatten().copied().collect());
            }
            let signs: Vec<f64> = self.power_signs.iter().map(|&s| f64::from(s)).collect();
            let trained = softplus(theta.clone(), 1.0) * column(signs);
            if self.held_slopes.iter().all(Option::is_none) {
                return trained;
            }
            // Some held: theirs replace the trained entries, whose θ then gets no gradient.
            let trained_mask = self
                .held_slopes
                .iter()
                .map(|h| f64::from(u8::from(h.is_none())));
            let held = self.held_slopes.iter().map(|h| h.unwrap_or(0.0));
            trained * column(trained_mask.collect()) + column(held.collect())
        })
    }

    pub fn weights(&self) -> Result<ScaleWeights, TensorReadError> {
        let (mut columns, mut weight, mut bias, mut out) = (vec![], vec![], vec![], vec![]);
        if let Some(t) = &self.tanh {
            let [_, width] = t.weight.val().dims();
            let rows = |t: Tensor<2>| -> Result<Vec<Vec<f64>>, TensorReadError> {
                Ok(values(t)?.chunks(width).map(<[f64]>::to_vec).collect())
            };
            columns = t.columns.clone();
            weight = rows(t.weight.val())?;
            bias = rows(t.bias.val())?;
            out = rows(t.out.val())?;
        }
        Ok(ScaleWeights {
            columns,
            weight,
            bias,
            out,
            power_columns: self.power_columns.clone(),
            power: self.slopes().map(values).transpose()?.unwrap_or_default(),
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
    /// Columns that enter linearly, and their signed slopes: Σ power[j]·x[power_columns[j]].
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
