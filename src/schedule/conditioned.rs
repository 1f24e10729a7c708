//! J of one session in f64, with the network conditioned on the session's cell states.
//!
//! Per interval the state xₜ = (age, Tₜ, efc) is fixed, so log A(xₜ) and log B(xₜ) are
//! constants of the session and only the convex inputs move with the schedule
//! x = (P⁺, P⁻) (kW bought and sold):
//!
//! ```text
//! J(x) = ρ·dt·Σₜ (α⁺ₜ·P⁺ₜ − α⁻ₜ·P⁻ₜ) + w·Σₜ [Aₜ·exp(κ·yₜ) + Bₜ·g(cₜ)]
//! Δeₜ  = k⁺·P⁺ₜ − k⁻·P⁻ₜ,  cₜ = h·Δeₜ/dt (the cell's C-rate),  sₜ = (eₜ₋₁ + eₜ)/2,  yₜ = (sₜ − μ)/σ
//! w    = (1 − ρ)·γ·(capacity/h)·dt·scale    (€ per unit of network output and interval)
//! g(c) = a·(√(c² + δ²) − δ) + ½·(f(v₀ + c/σ_c) + f(v₀ − c/σ_c)) − f(v₀)
//! ```
//!
//! with α⁺ the import and α⁻ the export price and h the state of health (energies are per
//! unit of today's capacity, the model's charge and fade per unit of the capacity when new,
//! Q₀ = capacity/h). J depends on the energy path only through Δe and s, so with
//! calₜ = Aₜ·exp(κ·yₜ) the gradient is O(T):
//! ∂J/∂Δeⱼ = w·[Bⱼ·g'(cⱼ)·h/dt + (κ/σ)·(calⱼ/2 + Σ_{t>j} calₜ)], ∂J/∂P⁺ⱼ = ρ·dt·α⁺ⱼ + k⁺·∂J/∂Δeⱼ,
//! ∂J/∂P⁻ⱼ = −ρ·dt·α⁻ⱼ − k⁻·∂J/∂Δeⱼ. The Hessian is that of Σₜ [Dₜ·Δeₜ²/2 + hₜ·sₜ²/2] locally,
//! with Dₜ = w·Bₜ·g''(cₜ)·(h/dt)² and hₜ = w·κ²·calₜ/σ² ([`Curvature`]). f, f' and f'' come from
//! the PICNN's exact forward mode in f64, with its constant x path folded in once
//! ([`FixedInputPicnn`]), so
//! values carry no f32 noise. A model with a window term adds
//! w_D·Σ_w B_w·β·((Θ_w + κ·D_w + ε)^γ − ε^γ) over the session's 24-h windows,
//! w_D = (1 − ρ)·γ·capacity·scale ([`super::depth`]); its gradient in the energies eₜ enters
//! ∂J/∂Δeⱼ as Σ_{t>j} ∂/∂eₜ, the one in the charge moved Θ_w enters ∂J/∂P±ⱼ with the
//! charge moved per kW h·k±, and its Hessian is kept per window ([`Curvature::depth`]).

use num_dual::{Dual2_64, DualNum};

use super::depth::{DepthWindows, WindowCurvature, WindowState};
use super::feasible::Bounds;
use super::objective::{Costs, ObjectiveError};
use super::problem::{SecondOrder, SmoothObjective};
use super::session::Session;
use crate::model::evaluator::{CellState, RateEvaluator};
use crate::model::fixed_input::FixedInputPicnn;
use crate::model::floor::hinge;
use crate::model::normalization::Affine;
use crate::model::weights::FadeWeights;

/// The Hessian of J in the energy path: ∇²J = Eᵀ·(diag(`energy_step`) on Δe +
/// diag(`soc`) on s)·E, E the (linear) map from the schedule to the energy path, plus each
/// window's block of the window term (`depth`, in its energies and charge moved).
#[derive(Debug, Clone, PartialEq)]
pub struct Curvature {
    /// ∂²J/∂Δeₜ² of the cycling part, € per pu².
    pub energy_step: Vec<f64>,
    /// ∂²J/∂sₜ² of the calendar part in the mean state of charge sₜ, € per pu².
    pub soc: Vec<f64>,
    /// The window term's Hessian per window, € per pu² (empty without one).
    pub depth: Vec<WindowCurvature>,
}

/// J of one session, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Conditioned<'a> {
    weights: &'a FadeWeights,
    bounds: Bounds,
    rho: f64,
    /// h/dt: the C-rate of an energy step, cₜ = Δeₜ·h/dt.
    rate_per_step: f64,
    /// α⁺ₜ·dt and α⁻ₜ·dt, €/kW.
    import_dt: Vec<f64>,
    export_dt: Vec<f64>,
    /// γ·capacity: € per unit of relative fade.
    fade_price_eur: f64,
    /// scale·dt: relative fade per unit of network output in one interval.
    fade_per_output: f64,
    log_calendar: Vec<f64>,
    cycling_scale: Vec<f64>,
    /// Normalisation of the state of charge (absent: not an input, κ = 0).
    soc: Option<Affine>,
    kappa: f64,
    /// v − v₀ = dv·c: the normalised C-rate.
    dv: f64,
    v0: f64,
    /// f(v) = the cycling PICNN at its constant non-convex input.
    cycling: FixedInputPicnn,
    /// f(v₀): the even part's value at c = 0, removed from the cycling part.
    f0: f64,
    /// The window term's windows (absent: the model has none).
    depth: Option<DepthWindows>,
    /// scale: relative fade per unit of network output of a window's term.
    depth_fade_per_output: f64,
}

impl<'a> Conditioned<'a> {
    pub fn new(evaluator: &'a RateEvaluator, session: &Session) -> Self {
        let s = &session.file;
        let weights = &evaluator.weights;
        let norm = &evaluator.norm;
        let history_c = session.history_temperature_c();
        let states = session.temperature_c.iter().map(|&temperature_c| {
            evaluator.x(&CellState {
                age_days: s.age_days,
                temperature_c,
                efc: s.efc.unwrap_or(0.0),
                history_temperature_c: Some(history_c),
            })
        });
        let (log_calendar, cycling_scale): (Vec<f64>, Vec<f64>) = states
            .map(|x| {
                (
                    weights.calendar_scale.log_scale(&x),
                    weights.cycling_scale.log_scale(&x).exp(),
                )
            })
            .unzip();
        let v0 = norm.c_zero();
        let cycling = FixedInputPicnn::new(&weights.cycling, &[1.0]);
        let f0 = cycling.forward(v0);
        let per_interval = |prices: &[f64]| prices.iter().map(|a| a * s.dt_h).collect();
        let depth = DepthWindows::new(weights.depth, &cycling_scale, s.dt_h);
        let bounds = Bounds::of(session);
        Self {
            weights,
            rho: s.rho,
            rate_per_step: bounds.soh / s.dt_h,
            bounds,
            import_dt: per_interval(&session.import_eur_per_kwh),
            export_dt: per_interval(&session.export_eur_per_kwh),
            fade_price_eur: session.fade_price_eur(),
            fade_per_output: norm.rate_scale_per_h * s.dt_h,
            log_calendar,
            cycling_scale,
            soc: norm.soc,
            kappa: weights.soc_exponent.unwrap_or(0.0),
            dv: 1.0 / norm.c_rate.std,
            v0,
            cycling,
            f0,
            depth,
            depth_fade_per_output: norm.rate_scale_per_h,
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

    /// € per unit of network output of a window's term in J: w_D.
    fn depth_weight(&self) -> f64 {
        (1.0 - self.rho) * self.fade_price_eur * self.depth_fade_per_output
    }

    /// The window term of each 24-h window at `x` (None without one).
    fn window_states(&self, x: &[f64]) -> Option<Vec<WindowState>> {
        let windows = self.depth.as_ref()?;
        let (plus, minus) = self.bounds.split(x);
        let per_interval: Vec<f64> = plus
            .iter()
            .zip(minus)
            .map(|(p, m)| self.bounds.charge_moved() * p + self.bounds.discharge_moved() * m)
            .collect();
        Some(windows.states(&self.bounds.energy(x), &windows.moved(&per_interval)))
    }

    /// The fade (fraction of Q₀) and the smooth depth of each 24-h window (both empty without
    /// a window term).
    pub fn windows(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        self.window_states(x)
            .map_or_else(Default::default, |states| {
                states
                    .iter()
                    .map(|s| (s.wear * self.depth_fade_per_output, s.depth))
                    .unzip()
            })
    }

    /// g(c) for a plain or dual C-rate c (1/h): dual numbers carry g' and g''.
    fn shape<D: DualNum<Primitive = f64> + Copy>(&self, c: D) -> D {
        let dv = c * self.dv;
        let u = hinge(c) * self.weights.throughput
            + (self.cycling.forward(dv + self.v0) + self.cycling.forward(-dv + self.v0)) * 0.5
            - self.f0;
        match &self.weights.floor {
            Some(floor) => floor.apply(u, c),
            None => u,
        }
    }

    /// g(c), g'(c) and g''(c).
    fn shape_jet(&self, c: f64) -> (f64, f64, f64) {
        let out = self.shape(Dual2_64::from_re(c).derivative());
        (out.re, out.v1, out.v2)
    }

    /// The C-rate cₜ = Δeₜ·h/dt and calₜ = Aₜ·exp(κ·yₜ) (network output units) per interval.
    fn path(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let steps = self.bounds.energy_steps(x);
        let mut previous = self.bounds.e0;
        let calendar = steps
            .iter()
            .zip(&self.log_calendar)
            .map(|(step, log_a)| {
                let next = previous + step;
                let y = self.soc.map_or(0.0, |a| a.apply(0.5 * (previous + next)));
                previous = next;
                (log_a + self.kappa * y).exp()
            })
            .collect();
        let c_rate = steps.iter().map(|d| d * self.rate_per_step).collect();
        (c_rate, calendar)
    }

    /// dyₜ/dsₜ: 1/σ of the state-of-charge normalisation (0 without that input).
    fn soc_slope(&self) -> f64 {
        self.soc.map_or(0.0, |a| 1.0 / a.std)
    }

    /// θ1, θ2 and the rate fade of each interval (fraction of Q₀); θ2 includes the window
    /// fade ([`Self::windows`]).
    pub fn evaluate(&self, x: &[f64]) -> (Costs, Vec<f64>) {
        let (c_rate, calendar) = self.path(x);
        let cycling: Vec<f64> = c_rate.iter().map(|&c| self.shape(c)).collect();
        let depth: f64 = self.windows(x).0.iter().sum();
        self.costs(x, &calendar, &cycling, depth)
    }

    /// The calendar part of each interval's fade, A·exp(κ·s)·dt (fraction of Q₀), and its
    /// share of θ2 (€): the ageing the schedule's states of charge and temperatures cause
    /// whatever the current. The rest of θ2 is the cycling part (and the window fade).
    pub fn calendar(&self, x: &[f64]) -> (Vec<f64>, f64) {
        let fade: Vec<f64> = self
            .path(x)
            .1
            .iter()
            .map(|cal| self.fade_per_output * cal)
            .collect();
        let eur = self.fade_price_eur * fade.iter().sum::<f64>();
        (fade, eur)
    }

    /// θ1, θ2 and the fade per interval from calₜ, g(cₜ) and the total depth fade.
    fn costs(
        &self,
        x: &[f64],
        calendar: &[f64],
        cycling: &[f64],
        depth_fade: f64,
    ) -> (Costs, Vec<f64>) {
        let fade: Vec<f64> = calendar
            .iter()
            .zip(cycling)
            .zip(&self.cycling_scale)
            .map(|((cal, g), b)| self.fade_per_output * (cal + b * g))
            .collect();
        let (plus, minus) = self.bounds.split(x);
        let bought: f64 = plus.iter().zip(&self.import_dt).map(|(p, a)| p * a).sum();
        let sold: f64 = minus.iter().zip(&self.export_dt).map(|(p, a)| p * a).sum();
        let costs = Costs {
            v2g_cost_eur: bought - sold,
            degradation_cost_eur: self.fade_price_eur * (fade.iter().sum::<f64>() + depth_fade),
        };
        (costs, fade)
    }
}

impl SmoothObjective for Conditioned<'_> {
    fn value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.evaluate(x).0.objective(self.rho))
    }

    fn scale(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.evaluate(x).0.scale(self.rho))
    }

    fn value_and_gradient(&self, x: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let (value, gradient, _) = self.second_order(x)?;
        Ok((value, gradient))
    }
}

impl SecondOrder for Conditioned<'_> {
    fn second_order(&self, x: &[f64]) -> Result<(f64, Vec<f64>, Curvature), ObjectiveError> {
        // One pass over the intervals (second-order dual numbers carry g, g' and g'' at
        // once) and one over the windows.
        let w = self.wear_weight();
        let (c_rate, calendar) = self.path(x);
        let soc_gain = self.kappa * self.soc_slope();
        let steps = c_rate.len();
        let wd = self.depth_weight();
        let states = self.window_states(x);
        // The window term's ∂/∂eₜ (points) and ∂/∂Θ (intervals), €.
        let mut depth_gradient = vec![0.0; steps + 1];
        let mut moved_gradient = vec![0.0; steps];
        let mut depth_units = 0.0;
        if let (Some(windows), Some(states)) = (&self.depth, &states) {
            let kappa = windows.weights().kappa;
            for (r, state) in windows.points().iter().zip(states) {
                depth_units += state.wear;
                for (k, i) in r.clone().enumerate() {
                    depth_gradient[i] += wd * state.slope * kappa * (state.p[k] - state.q[k]);
                }
                for g in &mut moved_gradient[r.start..r.end - 1] {
                    *g = wd * state.slope;
                }
            }
        }
        let per_step = self.rate_per_step * self.rate_per_step;
        let mut energy_step = vec![0.0; steps];
        let mut later_depth = 0.0; // Σ_{t>j} ∂(depth term)/∂eₜ
        let mut later = 0.0; // Σ_{t>j} calₜ
        let mut gradient = vec![0.0; 2 * steps];
        let mut cycling = vec![0.0; steps];
        for j in (0..steps).rev() {
            let (g, dg, d2g) = self.shape_jet(c_rate[j]);
            energy_step[j] = w * self.cycling_scale[j] * d2g * per_step;
            cycling[j] = g;
            later_depth += depth_gradient[j + 1];
            let step = w
                * (self.cycling_scale[j] * dg * self.rate_per_step
                    + soc_gain * (0.5 * calendar[j] + later))
                + later_depth;
            let (k_plus, k_minus) = (self.bounds.charge_gain, self.bounds.discharge_gain);
            let (m_plus, m_minus) = (self.bounds.charge_moved(), self.bounds.discharge_moved());
            gradient[j] = self.rho * self.import_dt[j] + k_plus * step + m_plus * moved_gradient[j];
            gradient[steps + j] =
                -self.rho * self.export_dt[j] - k_minus * step + m_minus * moved_gradient[j];
            later += calendar[j];
        }
        let depth_fade = depth_units * self.depth_fade_per_output;
        let value = self
            .costs(x, &calendar, &cycling, depth_fade)
            .0
            .objective(self.rho);
        let depth = match (&self.depth, &states) {
            (Some(d), Some(states)) => d
                .curvature(states)
                .into_iter()
                .map(|c| WindowCurvature {
                    spread: wd * c.spread,
                    bend: wd * c.bend,
                    ..c
                })
                .collect(),
            _ => Vec::new(),
        };
        let curvature = Curvature {
            energy_step,
            soc: calendar
                .iter()
                .map(|cal| w * cal * soc_gain * soc_gain)
                .collect(),
            depth,
        };
        Ok((value, gradient, curvature))
    }
}
