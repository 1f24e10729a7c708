//! J of one session in f64, with the network conditioned on the session's cell states.
//!
//! Per interval the state xₜ = (age, Tₜ, efc) is fixed, so log A(xₜ) and log B(xₜ) are
//! constants of the session and only the convex inputs move with the schedule u (kW):
//!
//! ```text
//! J(u) = ρ·Σₜ αₜ·dt·uₜ + w·Σₜ [Aₜ·exp(κ·yₜ) + Bₜ·g(uₜ)]
//! w    = (1 − ρ)·γ·capacity·dt·scale        (€ per unit of network output and interval)
//! yₜ   = (sₜ − μ)/σ,  sₜ = e₀ + k·(Σ_{j<t} uⱼ + uₜ/2)     (mean state of charge, affine in u)
//! g(u) = a·(√(c² + δ²) − δ) + f(v) − f(v₀) − (v − v₀)·f'(v₀),  c = u/capacity, v = v₀ + c/σ_c
//! ```
//!
//! The gradient is O(T): ∂J/∂uⱼ = ρ·αⱼ·dt + w·[Bⱼ·g'(uⱼ) + (κ·k/σ)·(calⱼ/2 + Σ_{t>j} calₜ)]
//! with calₜ = Aₜ·exp(κ·yₜ). The Hessian is diag(w·Bⱼ·g''(uⱼ)) + Mᵀ·diag(w·κ²·calₜ/σ²)·M
//! with M = ∂s/∂u; [`Curvature`] returns its two diagonal factors. f, f' and f'' come from
//! the PICNN's exact forward mode in f64 ([`crate::model::weights::PicnnWeights`]), so
//! values carry no f32 noise.

use super::objective::{Costs, ObjectiveError};
use super::problem::{SecondOrder, SmoothObjective};
use super::session::Session;
use crate::model::evaluator::{CellState, RateEvaluator};
use crate::model::fade_net::THROUGHPUT_SMOOTHING;
use crate::model::normalization::Affine;
use crate::model::weights::FadeWeights;

/// The Hessian of J in two diagonal factors: ∇²J = diag(`power`) + Mᵀ·diag(`soc`)·M.
#[derive(Debug, Clone, PartialEq)]
pub struct Curvature {
    /// ∂²J/∂uₜ² of the separable cycling part, €/kW².
    pub power: Vec<f64>,
    /// ∂²J/∂sₜ² of the calendar part in the mean state of charge sₜ, € per pu².
    pub soc: Vec<f64>,
}

/// J of one session, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Conditioned<'a> {
    weights: &'a FadeWeights,
    rho: f64,
    /// αₜ·dt, €/kW.
    price_dt: Vec<f64>,
    /// γ·capacity: € per unit of relative fade.
    fade_price_eur: f64,
    /// scale·dt: relative fade per unit of network output in one interval.
    fade_per_output: f64,
    log_calendar: Vec<f64>,
    cycling_scale: Vec<f64>,
    /// Normalisation of the state of charge (absent: not an input, κ = 0).
    soc: Option<Affine>,
    kappa: f64,
    e0: f64,
    /// Energy per kW and interval, pu.
    k: f64,
    capacity_kwh: f64,
    /// v = v₀ + dv·u: the normalised C-rate of a power.
    dv: f64,
    v0: f64,
    /// f(v₀) and f'(v₀): the tangent removed from the cycling part.
    tangent: (f64, f64),
}

/// Value, slope and curvature of a function at one point.
type Jet = (f64, f64, f64);

impl<'a> Conditioned<'a> {
    pub fn new(evaluator: &'a RateEvaluator, session: &Session) -> Self {
        let s = &session.file;
        let weights = &evaluator.weights;
        let norm = &evaluator.norm;
        let states = session.temperature_c.iter().map(|&temperature_c| {
            evaluator.x(&CellState {
                age_days: s.age_days,
                temperature_c,
                efc: s.efc.unwrap_or(0.0),
            })
        });
        let (log_calendar, cycling_scale) = states
            .map(|x| {
                (
                    weights.calendar_scale.log_scale(&x),
                    weights.cycling_scale.log_scale(&x).exp(),
                )
            })
            .unzip();
        let v0 = norm.c_zero();
        Self {
            weights,
            rho: s.rho,
            price_dt: session
                .tariff_eur_per_kwh
                .iter()
                .map(|a| a * s.dt_h)
                .collect(),
            fade_price_eur: s.gamma_eur_per_kwh * s.capacity_kwh,
            fade_per_output: norm.rate_scale_per_h * s.dt_h,
            log_calendar,
            cycling_scale,
            soc: norm.soc,
            kappa: weights.soc_exponent.unwrap_or(0.0),
            e0: s.e0,
            k: session.energy_per_kw(),
            capacity_kwh: s.capacity_kwh,
            dv: 1.0 / (s.capacity_kwh * norm.c_rate.std),
            v0,
            tangent: weights.cycling.forward_with_slope(&[1.0], v0),
        }
    }

    /// The same session at another ρ.
    pub fn with_rho(&self, rho: f64) -> Self {
        Self {
            rho,
            ..self.clone()
        }
    }

    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// € per unit of network output in one interval in J: w.
    fn wear_weight(&self) -> f64 {
        (1.0 - self.rho) * self.fade_price_eur * self.fade_per_output
    }

    /// g(u) with its first and second derivative in u (kW).
    fn shape(&self, u: f64) -> Jet {
        let delta = THROUGHPUT_SMOOTHING;
        let a = self.weights.throughput;
        let c = u / self.capacity_kwh;
        let root = (c * c + delta * delta).sqrt();
        let (f0, slope0) = self.tangent;
        let v = self.v0 + self.dv * u;
        let (f, df, d2f) = self.weights.cycling.forward_with_curvature(&[1.0], v);
        let cap = self.capacity_kwh;
        (
            a * (root - delta) + f - f0 - (v - self.v0) * slope0,
            a * c / root / cap + (df - slope0) * self.dv,
            a * delta * delta / (root * root * root) / (cap * cap) + d2f * self.dv * self.dv,
        )
    }

    /// calₜ = Aₜ·exp(κ·yₜ) per interval (network output units).
    fn calendar(&self, power_kw: &[f64]) -> Vec<f64> {
        let mut previous = self.e0;
        power_kw
            .iter()
            .zip(&self.log_calendar)
            .map(|(p, log_a)| {
                let next = previous + self.k * p;
                let y = self.soc.map_or(0.0, |a| a.apply(0.5 * (previous + next)));
                previous = next;
                (log_a + self.kappa * y).exp()
            })
            .collect()
    }

    /// dyₜ/dsₜ: 1/σ of the state-of-charge normalisation (0 without that input).
    fn soc_slope(&self) -> f64 {
        self.soc.map_or(0.0, |a| 1.0 / a.std)
    }

    /// θ1, θ2 and the fade of each interval (fraction of Q₀).
    pub fn evaluate(&self, power_kw: &[f64]) -> (Costs, Vec<f64>) {
        let calendar = self.calendar(power_kw);
        let fade: Vec<f64> = power_kw
            .iter()
            .zip(&calendar)
            .zip(&self.cycling_scale)
            .map(|((&u, cal), b)| self.fade_per_output * (cal + b * self.shape(u).0))
            .collect();
        let costs = Costs {
            v2g_cost_eur: power_kw
                .iter()
                .zip(&self.price_dt)
                .map(|(u, a)| u * a)
                .sum(),
            degradation_cost_eur: self.fade_price_eur * fade.iter().sum::<f64>(),
        };
        (costs, fade)
    }

    /// The Hessian's diagonal factors at `power_kw`.
    pub fn curvature(&self, power_kw: &[f64]) -> Curvature {
        let w = self.wear_weight();
        let slope = self.kappa * self.soc_slope();
        Curvature {
            power: power_kw
                .iter()
                .zip(&self.cycling_scale)
                .map(|(&u, b)| w * b * self.shape(u).2)
                .collect(),
            soc: self
                .calendar(power_kw)
                .iter()
                .map(|cal| w * cal * slope * slope)
                .collect(),
        }
    }
}

impl SmoothObjective for Conditioned<'_> {
    fn value(&self, power_kw: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.evaluate(power_kw).0.objective(self.rho))
    }

    fn value_and_gradient(&self, power_kw: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let w = self.wear_weight();
        let calendar = self.calendar(power_kw);
        let soc_gain = self.kappa * self.soc_slope() * self.k;
        let mut later = 0.0; // Σ_{t>j} calₜ
        let mut gradient = vec![0.0; power_kw.len()];
        for j in (0..power_kw.len()).rev() {
            let (_, dg, _) = self.shape(power_kw[j]);
            gradient[j] = self.rho * self.price_dt[j]
                + w * (self.cycling_scale[j] * dg + soc_gain * (0.5 * calendar[j] + later));
            later += calendar[j];
        }
        Ok((self.value(power_kw)?, gradient))
    }
}

impl SecondOrder for Conditioned<'_> {
    fn curvature(&self, power_kw: &[f64]) -> Curvature {
        Conditioned::curvature(self, power_kw)
    }
}
