//! A fade-rate model in raw units: a network plus its normalisation.
//!
//! r(age, T, c) = rate_scale · net(norm(age, T), norm(c)), in fraction of Q₀ per hour.

use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};

use super::mlp::Mlp;
use super::normalization::Normalization;
use super::picnn::Picnn;

/// A network mapping normalised (x, y) to a non-negative rate.
pub trait RateNet: Module + Clone + Send + 'static {
    /// x: `[batch, 2]`, y: `[batch, 1]` → `[batch, 1]`.
    fn rate(&self, x: Tensor<2>, y: Tensor<2>) -> Tensor<2>;
    /// Restores the network's constraints after an optimiser step.
    fn project(self) -> Self {
        self
    }
}

impl RateNet for Picnn {
    fn rate(&self, x: Tensor<2>, y: Tensor<2>) -> Tensor<2> {
        self.forward(x, y)
    }
    fn project(self) -> Self {
        self.clamp_convex_weights()
    }
}

impl RateNet for Mlp {
    fn rate(&self, x: Tensor<2>, y: Tensor<2>) -> Tensor<2> {
        self.forward(x, y)
    }
}

/// Raw model inputs of a batch, one entry per row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Conditions {
    pub age_days: Vec<f64>,
    pub temperature_c: Vec<f64>,
    pub c_rate: Vec<f64>,
}

impl Conditions {
    pub fn len(&self) -> usize {
        self.c_rate.len()
    }

    pub fn is_empty(&self) -> bool {
        self.c_rate.is_empty()
    }
}

/// A network with the normalisation it was trained with.
#[derive(Debug, Clone)]
pub struct FadeModel<N> {
    pub net: N,
    pub norm: Normalization,
}

pub(crate) fn column(values: impl Iterator<Item = f64>, device: &Device) -> Tensor<2> {
    let data: Vec<f32> = values.map(|v| v as f32).collect();
    let n = data.len();
    Tensor::from_data(TensorData::new(data, [n, 1]), device)
}

impl Normalization {
    /// Normalised x `[batch, 2]` of raw ages and temperatures (a graph leaf: reusable across
    /// backward passes).
    pub fn x(&self, conditions: &Conditions, device: &Device) -> Tensor<2> {
        let data: Vec<f32> = conditions
            .age_days
            .iter()
            .zip(&conditions.temperature_c)
            .flat_map(|(&a, &t)| {
                [
                    self.age_days.apply(a) as f32,
                    self.temperature_c.apply(t) as f32,
                ]
            })
            .collect();
        Tensor::from_data(TensorData::new(data, [conditions.len(), 2]), device)
    }
}

impl<N: RateNet> FadeModel<N> {
    /// Fade rate `[batch, 1]` (fraction of Q₀ per hour) for normalised x and a raw C-rate
    /// tensor `c` `[batch, 1]`; differentiable in `c`.
    pub fn rate_of(&self, x: Tensor<2>, c: Tensor<2>) -> Tensor<2> {
        let affine = self.norm.c_rate;
        let y = (c - affine.mean as f32) / affine.std as f32;
        self.net.rate(x, y) * self.norm.rate_scale_per_h as f32
    }

    /// Fade rates of raw conditions (fraction of Q₀ per hour).
    pub fn rates(&self, conditions: &Conditions, device: &Device) -> Vec<f64> {
        if conditions.is_empty() {
            return Vec::new();
        }
        let c = column(conditions.c_rate.iter().copied(), device);
        let rate = self.rate_of(self.norm.x(conditions, device), c);
        rate.into_data()
            .try_to_vec::<f32>()
            .unwrap_or_default()
            .into_iter()
            .map(f64::from)
            .collect()
    }
}
