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
//! A model with a window term adds γ·capacity·Σ_w w(x, Θ_w, D_w) over the session's 24-h
//! windows, Θ_w the charge moved and D_w the smooth swing of the energy path in window w
//! ([`super::depth`]).
//!
//! Value and gradient come from one burn autodiff pass through the loaded network, in f64:
//! the trained f32 weights are cast once per session ([`crate::model::precision`]), so the
//! reference gradient carries no f32 rounding (~1e-7 of ‖∇J‖, enough to keep the stopping
//! test's certificate in [`super::pgd`] from resolving the optimum).

use burn::tensor::{DType, Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::depth::{DEPTH_SOFTNESS, window_points};
use super::session::Session;
use crate::model::fade::{TensorReadError, column, scalar, values};
use crate::model::precision::in_f64;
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

    /// The size of J's terms, max(|J|, ρ·|θ1| + (1 − ρ)·|θ2|), €: the scale every comparison
    /// of J is relative to (where V2G revenue cancels wear, |J| alone is near 0).
    pub fn scale(&self, rho: f64) -> f64 {
        let terms = rho * self.v2g_cost_eur.abs() + (1.0 - rho) * self.degradation_cost_eur.abs();
        self.objective(rho).abs().max(terms)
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

/// The float type of the reference path.
const PRECISION: DType = DType::F64;

/// J of one session, ready to evaluate on the autodiff device.
pub struct Objective {
    /// The session's network, its parameters in f64.
    model: FadeModel<FadeNet>,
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
    /// `[T, 2T]` eₜ − e₀ per kW (t = 1 … T), read by the depth term.
    energy_map: Tensor<2>,
    /// Each 24-h window's first interval and its points' range in e₀ … e_T (empty without
    /// a window term).
    windows: Vec<(usize, std::ops::Range<usize>)>,
    /// `[windows, 2T]` each window's charge moved Θ_w = Σₜ (k⁺·P⁺ₜ + k⁻·P⁻ₜ) per kW.
    moved_map: Tensor<2>,
    e0: f64,
    /// `[2T, 1]` α⁺ₜ·dt for P⁺, −α⁻ₜ·dt for P⁻.
    price_dt: Tensor<2>,
    dt_h: f64,
    /// γ·capacity: € per unit of relative fade.
    fade_price_eur: f64,
}

impl Objective {
    /// `model` must be in validation mode (constant weights) on the autodiff `device`.
    pub fn new(model: &FadeModel<FadeNet>, session: &Session, device: &Device) -> Self {
        let model = FadeModel {
            net: in_f64(model.net.clone()),
            norm: model.norm.clone(),
        };
        let f64s = (device, PRECISION);
        let s = &session.file;
        let steps = session.steps;
        let conditions = Conditions {
            age_days: vec![s.age_days; steps],
            temperature_c: session.temperature_c.clone(),
            efc: vec![s.efc.unwrap_or(0.0); steps],
            history_c: vec![session.history_temperature_c(); steps],
            soc: vec![0.0; steps],
            c_rate: vec![0.0; steps],
        };
        let import = session.import_eur_per_kwh.iter().map(|a| a * s.dt_h);
        let export = session.export_eur_per_kwh.iter().map(|a| -a * s.dt_h);
        let price_dt: Vec<f64> = import.chain(export).collect();
        // Δeⱼ = k⁺·P⁺ⱼ − k⁻·P⁻ⱼ; sₜ − e₀ = Σ_{j<t} Δeⱼ + Δeₜ/2; cₜ = h·Δeₜ/dt with h the
        // state of health (the model's C-rate and charge are per unit of the capacity when new).
        let gains = [session.charge_gain(), -session.discharge_gain()];
        let soh = session.state_of_health();
        let n = 2 * steps;
        let mut soc_map = vec![0.0; steps * n];
        let mut rate_map = vec![0.0; steps * n];
        let mut energy_map = vec![0.0; steps * n];
        for t in 0..steps {
            for (side, gain) in gains.iter().enumerate() {
                for j in 0..t {
                    soc_map[t * n + side * steps + j] = *gain;
                }
                for j in 0..=t {
                    energy_map[t * n + side * steps + j] = *gain;
                }
                soc_map[t * n + side * steps + t] = 0.5 * gain;
                rate_map[t * n + side * steps + t] = soh * gain / s.dt_h;
            }
        }
        let windows: Vec<(usize, std::ops::Range<usize>)> = if model.net.has_window_term() {
            let points = window_points(steps, s.dt_h);
            points.into_iter().map(|r| (r.start, r)).collect()
        } else {
            Vec::new()
        };
        let mut moved_map = vec![0.0; windows.len().max(1) * n];
        for (w, (_, points)) in windows.iter().enumerate() {
            for t in points.start..points.end - 1 {
                moved_map[w * n + t] = soh * gains[0];
                moved_map[w * n + steps + t] = -soh * gains[1];
            }
        }
        let x = model.norm.x(&conditions, f64s);
        Self {
            device: device.clone(),
            rho: s.rho,
            scales: model.net.state_scales(x.clone()),
            x,
            soc_map: Tensor::from_data(TensorData::new(soc_map, [steps, n]), f64s),
            rate_map: Tensor::from_data(TensorData::new(rate_map, [steps, n]), f64s),
            energy_map: Tensor::from_data(TensorData::new(energy_map, [steps, n]), f64s),
            moved_map: Tensor::from_data(
                TensorData::new(moved_map, [windows.len().max(1), n]),
                f64s,
            ),
            windows,
            e0: s.e0,
            price_dt: column(price_dt.into_iter(), f64s),
            model,
            dt_h: s.dt_h,
            fade_price_eur: session.fade_price_eur(),
        }
    }

    /// θ1, the fade of each interval (r·dt, `[T, 1]`) and the depth fade of the session
    /// (`[1]`, zero without a depth term) as tensors of the schedule x = (P⁺, P⁻) `[2T, 1]`.
    fn terms(&self, x: Tensor<2>) -> (Tensor<1>, Tensor<2>, Tensor<1>) {
        let v2g = (x.clone() * self.price_dt.clone()).sum();
        let soc = self.soc_map.clone().matmul(x.clone()) + self.e0;
        let c_rate = self.rate_map.clone().matmul(x.clone());
        let input = self.model.norm.input(self.x.clone(), soc, c_rate);
        let (calendar, cycling) = self.model.net.parts_at(&self.scales, &input);
        let rate = (calendar + cycling) * self.model.norm.rate_scale_per_h;
        let depth = self.depth_fade(x);
        (v2g, rate * self.dt_h, depth)
    }

    /// Σ_w of the window fade w(x_w, Θ_w, D_w), D_w = max_τ − min_τ of the window's energies.
    fn depth_fade(&self, x: Tensor<2>) -> Tensor<1> {
        let zero = Tensor::<1>::zeros([1], (&self.device, PRECISION));
        if self.windows.is_empty() {
            return zero;
        }
        let start = Tensor::<2>::ones([1, 1], (&self.device, PRECISION)) * self.e0;
        let energy = Tensor::cat(
            vec![start, self.energy_map.clone().matmul(x.clone()) + self.e0],
            0,
        );
        let moved = self.moved_map.clone().matmul(x);
        let tau = DEPTH_SOFTNESS;
        // τ·ln(mean(exp(v/τ))), shifted by the (constant) max against overflow.
        let log_mean_exp = |v: Tensor<2>| {
            let top = v.clone().max().detach();
            ((v - top.clone().reshape([1, 1])) / tau).exp().mean().log() * tau + top
        };
        let windows = self.windows.iter().enumerate();
        windows.fold(zero, |total, (w, (first, points))| {
            let e = energy.clone().narrow(0, points.start, points.len());
            let depth = (log_mean_exp(e.clone()) + log_mean_exp(e.neg())).reshape([1, 1]);
            let x = self.x.clone().narrow(0, *first, 1);
            let moved = moved.clone().narrow(0, w, 1);
            match self.model.window_fade_of(x, depth, moved) {
                Some(fade) => total + fade.reshape([1]),
                None => total,
            }
        })
    }

    /// θ1, θ2 and the fade of each interval (fraction of Q₀), without a gradient.
    pub fn evaluate(&self, power_kw: &[f64]) -> Result<(Costs, Vec<f64>), TensorReadError> {
        let power = column(power_kw.iter().copied(), (&self.device, PRECISION));
        let (v2g, fade, depth) = self.terms(power);
        let fade = values(fade)?;
        let costs = Costs {
            v2g_cost_eur: scalar(v2g)?,
            degradation_cost_eur: self.fade_price_eur * (fade.iter().sum::<f64>() + scalar(depth)?),
        };
        Ok((costs, fade))
    }
}

impl super::problem::SmoothObjective for Objective {
    fn value(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.evaluate(power_kw)?.0.objective(self.rho))
    }

    /// J(u) and ∇J(u) (€/kW) by reverse-mode autodiff.
    fn value_and_gradient(&self, power_kw: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let u = column(power_kw.iter().copied(), (&self.device, PRECISION)).require_grad();
        let (v2g, fade, depth) = self.terms(u.clone());
        let j = v2g * self.rho + (fade.sum() + depth) * ((1.0 - self.rho) * self.fade_price_eur);
        let value = scalar(j.clone())?;
        let grads = j.backward();
        let gradient = u.grad(&grads).ok_or(ObjectiveError::NoGradient)?;
        Ok((value, values(gradient)?))
    }
}
