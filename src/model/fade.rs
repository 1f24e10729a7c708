//! A fade-rate model in raw units: a network plus its normalisation.
//!
//! r(age, T, efc, soc, c) = rate_scale · net(norm(x), norm(soc), norm(c)), in fraction of Q₀
//! per hour.

use burn::module::Module;
use std::collections::HashMap;

use burn::tensor::{Device, Int, Tensor, TensorCreationOptions, TensorData};

use super::evaluator::CellState;
use super::fade_net::{DistinctRates, FadeNet, NetInput};
use super::mlp::Mlp;
use super::normalization::Normalization;
use super::weights::FadeWeights;

/// A tensor could not be read back as numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot read a tensor's values: {0}")]
pub struct TensorReadError(pub String);

/// The values of a tensor as f64 (the one conversion every reader uses).
pub fn values<const D: usize>(t: Tensor<D>) -> Result<Vec<f64>, TensorReadError> {
    t.into_data()
        .convert::<f64>()
        .try_into_vec::<f64>()
        .map_err(|e| TensorReadError(format!("{e:?}")))
}

/// The single value of a one-element tensor.
pub fn scalar<const D: usize>(t: Tensor<D>) -> Result<f64, TensorReadError> {
    values(t)?
        .first()
        .copied()
        .ok_or_else(|| TensorReadError("empty tensor".to_string()))
}

/// A network mapping normalised inputs to a non-negative rate.
pub trait RateNet: Module + Clone + Send + 'static {
    /// `[batch, 1]`.
    fn rate(&self, input: &NetInput) -> Tensor<2>;
    /// The wear of 24-h windows `[windows, 1]` from their normalised x, depths and charge
    /// moved; None for a network without a window term.
    fn window_wear(
        &self,
        _x: Tensor<2>,
        _depth: Tensor<2>,
        _moved: Tensor<2>,
    ) -> Option<Tensor<2>> {
        None
    }
    /// Restores the network's constraints after an optimiser step.
    fn project(self) -> Self {
        self
    }
}

impl RateNet for FadeNet {
    fn rate(&self, input: &NetInput) -> Tensor<2> {
        let (calendar, cycling) = self.parts(input);
        calendar + cycling
    }
    fn window_wear(&self, x: Tensor<2>, depth: Tensor<2>, moved: Tensor<2>) -> Option<Tensor<2>> {
        FadeNet::window_wear(self, x, depth, moved)
    }
    fn project(self) -> Self {
        self.clamp_convex_weights()
    }
}

impl RateNet for Mlp {
    fn rate(&self, input: &NetInput) -> Tensor<2> {
        self.forward(Tensor::cat(
            vec![input.x.clone(), input.soc.clone(), input.c.clone()],
            1,
        ))
    }
}

/// Raw model inputs of a batch, one entry per row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Conditions {
    pub age_days: Vec<f64>,
    pub temperature_c: Vec<f64>,
    /// Equivalent full cycles since the first reference.
    pub efc: Vec<f64>,
    /// The mean cell temperature since the first reference, °C (read by a model with the
    /// history input; empty otherwise).
    pub history_c: Vec<f64>,
    /// State of charge, per unit.
    pub soc: Vec<f64>,
    pub c_rate: Vec<f64>,
}

impl Conditions {
    pub fn len(&self) -> usize {
        self.c_rate.len()
    }

    pub fn is_empty(&self) -> bool {
        self.c_rate.is_empty()
    }

    /// Row `i`'s cell state (its history temperature when the rows carry one).
    pub fn state(&self, i: usize) -> CellState {
        CellState {
            age_days: self.age_days[i],
            temperature_c: self.temperature_c[i],
            efc: self.efc[i],
            history_temperature_c: self.history_c.get(i).copied(),
        }
    }

    /// Appends `other`'s rows.
    pub fn extend(&mut self, other: &Conditions) {
        self.age_days.extend_from_slice(&other.age_days);
        self.temperature_c.extend_from_slice(&other.temperature_c);
        self.efc.extend_from_slice(&other.efc);
        self.history_c.extend_from_slice(&other.history_c);
        self.soc.extend_from_slice(&other.soc);
        self.c_rate.extend_from_slice(&other.c_rate);
    }
}

/// A network with the normalisation it was trained with.
#[derive(Debug, Clone)]
pub struct FadeModel<N> {
    pub net: N,
    pub norm: Normalization,
}

/// A `[n, 1]` tensor of `values` in the float type `options` ask for (the device's default,
/// f32, unless given).
pub(crate) fn column(
    values: impl Iterator<Item = f64>,
    options: impl Into<TensorCreationOptions>,
) -> Tensor<2> {
    let data: Vec<f64> = values.collect();
    let n = data.len();
    Tensor::from_data(TensorData::new(data, [n, 1]), options)
}

impl Normalization {
    /// Normalised x `[batch, n_x]` of raw conditions (a graph leaf: reusable across backward
    /// passes).
    pub fn x(
        &self,
        conditions: &Conditions,
        options: impl Into<TensorCreationOptions>,
    ) -> Tensor<2> {
        let n = conditions.len();
        let efc = |i: usize| conditions.efc.get(i).copied().unwrap_or(0.0);
        let history = |i: usize| {
            let t = conditions.temperature_c[i];
            conditions.history_c.get(i).copied().unwrap_or(t)
        };
        let data: Vec<f64> = (0..n)
            .flat_map(|i| {
                self.x_row(
                    conditions.age_days[i],
                    conditions.temperature_c[i],
                    efc(i),
                    history(i),
                )
            })
            .collect();
        Tensor::from_data(TensorData::new(data, [n, self.n_x()]), options)
    }

    /// The calendar part's convex input `[batch, 1]` from a raw state-of-charge tensor
    /// (zeros when soc is not an input).
    pub fn soc_tensor(&self, soc: Tensor<2>) -> Tensor<2> {
        match &self.soc {
            Some(a) => (soc - a.mean) / a.std,
            None => soc.zeros_like(),
        }
    }

    /// The C-rate normalised.
    fn c_tensor(&self, c: Tensor<2>) -> Tensor<2> {
        (c - self.c_rate.mean) / self.c_rate.std
    }

    /// Normalised inputs from x (normalised) and raw state-of-charge and C-rate tensors
    /// `[batch, 1]`; differentiable in both (every row its own C-rate).
    pub fn input(&self, x: Tensor<2>, soc: Tensor<2>, c: Tensor<2>) -> NetInput {
        let batch = c.dims()[0];
        let index = Tensor::<1, Int>::arange(0..batch as i64, &c.device()).reshape([batch, 1]);
        let c_norm = self.c_tensor(c.clone());
        NetInput {
            x,
            soc: self.soc_tensor(soc),
            rates: DistinctRates {
                c: c_norm.clone(),
                c_raw: c.clone(),
                index,
            },
            c: c_norm,
            c_raw: c,
            c_zero: self.c_zero(),
            floor: self.floor(),
        }
    }

    /// Normalised inputs of raw conditions, with their distinct C-rates (as f32, the
    /// network's precision).
    pub fn input_of(&self, conditions: &Conditions, device: &Device) -> NetInput {
        let soc = (0..conditions.len()).map(|i| conditions.soc.get(i).copied().unwrap_or(0.0));
        let mut seen: HashMap<u32, i64> = HashMap::new();
        let mut distinct = Vec::new();
        let index: Vec<i64> = conditions
            .c_rate
            .iter()
            .map(|&c| {
                let c = c as f32;
                *seen.entry(c.to_bits()).or_insert_with(|| {
                    distinct.push(f64::from(c));
                    distinct.len() as i64 - 1
                })
            })
            .collect();
        let c_raw = column(distinct.into_iter(), device);
        let c = column(conditions.c_rate.iter().copied(), device);
        NetInput {
            x: self.x(conditions, device),
            soc: self.soc_tensor(column(soc, device)),
            rates: DistinctRates {
                c: self.c_tensor(c_raw.clone()),
                c_raw,
                index: Tensor::from_data(TensorData::new(index, [conditions.len(), 1]), device),
            },
            c: self.c_tensor(c.clone()),
            c_raw: c,
            c_zero: self.c_zero(),
            floor: self.floor(),
        }
    }
}

impl FadeModel<FadeNet> {
    /// The weights as plain numbers, with the cycling floor at the normalisation's c₀.
    pub fn weights(&self) -> Result<FadeWeights, TensorReadError> {
        Ok(self
            .net
            .weights()?
            .with_floor(self.norm.floor(), self.norm.c_zero()))
    }
}

impl<N: RateNet> FadeModel<N> {
    /// Fade rate `[batch, 1]` (fraction of Q₀ per hour).
    pub fn rate_of(&self, input: &NetInput) -> Tensor<2> {
        self.net.rate(input) * self.norm.rate_scale_per_h
    }

    /// The fade of windows `[windows, 1]` (fraction of Q₀ each) from their normalised x,
    /// depths and charge moved; None without a window term.
    pub fn window_fade_of(
        &self,
        x: Tensor<2>,
        depth: Tensor<2>,
        moved: Tensor<2>,
    ) -> Option<Tensor<2>> {
        Some(self.net.window_wear(x, depth, moved)? * self.norm.rate_scale_per_h)
    }

    /// The fade of each window of raw conditions (`c_rate` and `soc` unread) with its depth
    /// and charge moved (fraction of Q₀); zeros without a window term.
    pub fn window_fades(
        &self,
        conditions: &Conditions,
        depth: &[f64],
        moved: &[f64],
        device: &Device,
    ) -> Result<Vec<f64>, TensorReadError> {
        if conditions.is_empty() {
            return Ok(Vec::new());
        }
        let x = self.norm.x(conditions, device);
        let (depth, moved) = (
            column(depth.iter().copied(), device),
            column(moved.iter().copied(), device),
        );
        match self.window_fade_of(x, depth, moved) {
            Some(fade) => values(fade),
            None => Ok(vec![0.0; conditions.len()]),
        }
    }

    /// Fade rates of raw conditions (fraction of Q₀ per hour).
    pub fn rates(
        &self,
        conditions: &Conditions,
        device: &Device,
    ) -> Result<Vec<f64>, TensorReadError> {
        if conditions.is_empty() {
            return Ok(Vec::new());
        }
        values(self.rate_of(&self.norm.input_of(conditions, device)))
    }
}
