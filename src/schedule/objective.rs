//! The user-centric objective J(x) = ρ·θ1(x) + (1 − ρ)·θ2(x) through burn's autodiff: the
//! reference path (the fast path is [`super::conditioned`], the same J in f64).
//!
//! - x = (P⁺, P⁻), kW bought and sold; θ1 = dt·Σₜ (α⁺ₜ·P⁺ₜ − α⁻ₜ·P⁻ₜ): net charging cost, €
//!   (negative = V2G revenue), with the import and export prices α⁺ ≥ α⁻.
//! - θ2 = γ·capacity·Σₜ r(xₜ, sₜ, cₜ)·dt: the capacity lost over the session priced at γ €/kWh,
//!   with r the model's relative fade rate (per hour), xₜ = (age, Tₜ, efc), the cell's C-rate
//!   cₜ = (k⁺·P⁺ₜ − k⁻·P⁻ₜ)/dt and sₜ = (eₜ₋₁ + eₜ)/2 the interval's mean state of charge, both
//!   affine in x, so J stays convex. This is the paper's ζ·Σ Q_loss with
//!   ζ = γ·n_series·n_parallel and Q_loss per cell in kWh.
//!
//! Value and gradient come from one burn autodiff pass through the loaded network.

use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::session::Session;
use crate::model::fade::{TensorReadError, column, scalar, values};
use crate::model::{Conditions, FadeModel, FadeNet, StateScales};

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

/// ∇J could not be formed: the autodiff graph gave no gradient for the power.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjectiveError {
    #[error(transparent)]
    Read(#[from] TensorReadError),
    #[error("the autodiff pass produced no gradient for the power profile")]
    NoGradient,
}

/// J of one session, ready to evaluate on the autodiff device.
pub struct Objective<'a> {
    model: &'a FadeModel<FadeNet>,
    device: Device,
    rho: f64,
    /// `[T, n_x]` normalised non-convex inputs per interval.
    x: Tensor<2>,
    /// log A(x), log B(x) per interval: constant over the session.
    scales: StateScales,
    /// `[T, 2T]` sₜ − e₀ per kW of P⁺ⱼ and P⁻ⱼ: ±k for j < t, ±k/2 for j = t.
    soc_map: Tensor<2>,
    /// `[T, 2T]` the C-rate cₜ = Δeₜ/dt per kW.
    rate_map: Tensor<2>,
    e0: f32,
    /// `[2T, 1]` α⁺ₜ·dt for P⁺, −α⁻ₜ·dt for P⁻.
    price_dt: Tensor<2>,
    dt_h: f64,
    /// γ·capacity: € per unit of relative fade.
    fade_price_eur: f64,
}

impl<'a> Objective<'a> {
    /// `model` must be in validation mode (constant weights) on the autodiff `device`.
    pub fn new(model: &'a FadeModel<FadeNet>, session: &Session, device: &Device) -> Self {
        let s = &session.file;
        let steps = session.steps;
        let conditions = Conditions {
            age_days: vec![s.age_days; steps],
            temperature_c: session.temperature_c.clone(),
            efc: vec![s.efc.unwrap_or(0.0); steps],
            soc: vec![0.0; steps],
            c_rate: vec![0.0; steps],
        };
        let import = session.import_eur_per_kwh.iter().map(|a| a * s.dt_h);
        let export = session.export_eur_per_kwh.iter().map(|a| -a * s.dt_h);
        let price_dt: Vec<f64> = import.chain(export).collect();
        // Δeⱼ = k⁺·P⁺ⱼ − k⁻·P⁻ⱼ; sₜ − e₀ = Σ_{j<t} Δeⱼ + Δeₜ/2; cₜ = Δeₜ/dt.
        let gains = [
            session.charge_gain() as f32,
            -session.discharge_gain() as f32,
        ];
        let n = 2 * steps;
        let mut soc_map = vec![0.0f32; steps * n];
        let mut rate_map = vec![0.0f32; steps * n];
        for t in 0..steps {
            for (side, gain) in gains.iter().enumerate() {
                for j in 0..t {
                    soc_map[t * n + side * steps + j] = *gain;
                }
                soc_map[t * n + side * steps + t] = 0.5 * gain;
                rate_map[t * n + side * steps + t] = gain / s.dt_h as f32;
            }
        }
        Self {
            model,
            device: device.clone(),
            rho: s.rho,
            x: model.norm.x(&conditions, device),
            scales: model.net.state_scales(model.norm.x(&conditions, device)),
            soc_map: Tensor::from_data(TensorData::new(soc_map, [steps, n]), device),
            rate_map: Tensor::from_data(TensorData::new(rate_map, [steps, n]), device),
            e0: s.e0 as f32,
            price_dt: column(price_dt.into_iter(), device),
            dt_h: s.dt_h,
            fade_price_eur: s.gamma_eur_per_kwh * s.capacity_kwh,
        }
    }

    /// θ1 and the fade of each interval (r·dt, `[T, 1]`) as tensors of the schedule
    /// x = (P⁺, P⁻) `[2T, 1]`.
    fn terms(&self, x: Tensor<2>) -> (Tensor<1>, Tensor<2>) {
        let v2g = (x.clone() * self.price_dt.clone()).sum();
        let soc = self.soc_map.clone().matmul(x.clone()) + self.e0;
        let c_rate = self.rate_map.clone().matmul(x);
        let input = self.model.norm.input(self.x.clone(), soc, c_rate);
        let (calendar, cycling) = self.model.net.parts_at(&self.scales, &input);
        let rate = (calendar + cycling) * self.model.norm.rate_scale_per_h as f32;
        (v2g, rate * self.dt_h as f32)
    }

    /// θ1, θ2 and the fade of each interval (fraction of Q₀), without a gradient.
    pub fn evaluate(&self, power_kw: &[f64]) -> Result<(Costs, Vec<f64>), TensorReadError> {
        let (v2g, fade) = self.terms(column(power_kw.iter().copied(), &self.device));
        let fade = values(fade)?;
        let costs = Costs {
            v2g_cost_eur: scalar(v2g)?,
            degradation_cost_eur: self.fade_price_eur * fade.iter().sum::<f64>(),
        };
        Ok((costs, fade))
    }
}

impl super::problem::SmoothObjective for Objective<'_> {
    fn value(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.evaluate(power_kw)?.0.objective(self.rho))
    }

    /// J(u) and ∇J(u) (€/kW) by reverse-mode autodiff.
    fn value_and_gradient(&self, power_kw: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let u = column(power_kw.iter().copied(), &self.device).require_grad();
        let (v2g, fade) = self.terms(u.clone());
        let j =
            v2g * self.rho as f32 + fade.sum() * ((1.0 - self.rho) * self.fade_price_eur) as f32;
        let value = scalar(j.clone())?;
        let grads = j.backward();
        let gradient = u.grad(&grads).ok_or(ObjectiveError::NoGradient)?;
        Ok((value, values(gradient)?))
    }
}
