//! The user-centric objective J(u) = ρ·θ1(u) + (1 − ρ)·θ2(u), u = P (kW, + = charging).
//!
//! - θ1 = Σₜ αₜ·Pₜ·dt: net charging cost, € (negative = V2G revenue).
//! - θ2 = γ·capacity·Σₜ r(age, Tₜ, Pₜ/capacity)·dt: the capacity lost over the session priced
//!   at γ €/kWh, with r the PICNN's relative fade rate (per hour). This is the paper's
//!   ζ·Σ Q_loss with ζ = γ·n_series·n_parallel and Q_loss per cell in kWh.
//!
//! Value and gradient come from one burn autodiff pass through the loaded network.

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::session::Session;
use crate::model::fade::column;
use crate::model::{Conditions, FadeModel, Picnn};

/// Both costs of a schedule, €.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Costs {
    pub v2g_cost_eur: f64,
    pub degradation_cost_eur: f64,
}

impl Costs {
    pub fn objective(&self, rho: f64) -> f64 {
        rho * self.v2g_cost_eur + (1.0 - rho) * self.degradation_cost_eur
    }
}

/// J of one session, ready to evaluate on the autodiff device.
pub struct Objective<'a> {
    model: &'a FadeModel<Picnn>,
    device: Device,
    rho: f64,
    /// `[T, 2]` normalised (age, temperature) per interval.
    x: Tensor<2>,
    /// `[T, 1]` αₜ·dt.
    price_dt: Tensor<2>,
    dt_h: f64,
    /// γ·capacity: € per unit of relative fade.
    fade_price_eur: f64,
    capacity_kwh: f64,
    steps: usize,
}

fn to_vec(t: Tensor<2>) -> Vec<f64> {
    t.into_data()
        .convert::<f64>()
        .try_to_vec::<f64>()
        .unwrap_or_default()
}

impl<'a> Objective<'a> {
    /// `model` must be in validation mode (constant weights) on the autodiff `device`.
    pub fn new(model: &'a FadeModel<Picnn>, session: &Session, device: &Device) -> Self {
        let s = &session.file;
        let conditions = Conditions {
            age_days: vec![s.age_days; session.steps],
            temperature_c: session.temperature_c.clone(),
            c_rate: vec![0.0; session.steps],
        };
        let price_dt: Vec<f64> = session
            .tariff_eur_per_kwh
            .iter()
            .map(|a| a * s.dt_h)
            .collect();
        Self {
            model,
            device: device.clone(),
            rho: s.rho,
            x: model.norm.x(&conditions, device),
            price_dt: column(price_dt.into_iter(), device),
            dt_h: s.dt_h,
            fade_price_eur: s.gamma_eur_per_kwh * s.capacity_kwh,
            capacity_kwh: s.capacity_kwh,
            steps: session.steps,
        }
    }

    /// θ1 and the fade of each interval (r·dt, `[T, 1]`) as tensors of `u` `[T, 1]`.
    fn terms(&self, u: Tensor<2>) -> (Tensor<1>, Tensor<2>) {
        let v2g = (u.clone() * self.price_dt.clone()).sum();
        let rate = self
            .model
            .rate_of(self.x.clone(), u / self.capacity_kwh as f32);
        (v2g, rate * self.dt_h as f32)
    }

    /// J(u) and ∇J(u) (€/kW) by reverse-mode autodiff.
    pub fn value_and_gradient(&self, power_kw: &[f64]) -> (f64, Vec<f64>) {
        let u = column(power_kw.iter().copied(), &self.device).require_grad();
        let (v2g, fade) = self.terms(u.clone());
        let j =
            v2g * self.rho as f32 + fade.sum() * ((1.0 - self.rho) * self.fade_price_eur) as f32;
        let value = j
            .clone()
            .into_data()
            .convert::<f64>()
            .try_to_vec::<f64>()
            .unwrap_or_default()[0];
        let grads = j.backward();
        let gradient = u
            .grad(&grads)
            .map(to_vec)
            .unwrap_or_else(|| vec![0.0; self.steps]);
        (value, gradient)
    }

    /// θ1, θ2 and the fade of each interval (fraction of Q₀), without a gradient.
    pub fn evaluate(&self, power_kw: &[f64]) -> (Costs, Vec<f64>) {
        let (v2g, fade) = self.terms(column(power_kw.iter().copied(), &self.device));
        let fade = to_vec(fade);
        let costs = Costs {
            v2g_cost_eur: v2g
                .into_data()
                .convert::<f64>()
                .try_to_vec::<f64>()
                .unwrap_or_default()[0],
            degradation_cost_eur: self.fade_price_eur * fade.iter().sum::<f64>(),
        };
        (costs, fade)
    }

    /// J(u) without a gradient.
    pub fn value(&self, power_kw: &[f64]) -> f64 {
        self.evaluate(power_kw).0.objective(self.rho)
    }
}
