//! The feasible set Ω of a session and the energy it implies.
//!
//! With k = η·dt/capacity and eₜ = e₀ + k·Σ_{j≤t} Pⱼ (per unit):
//! −p_max ≤ Pₜ ≤ p_max, e_min ≤ eₜ ≤ e_max for t = 1…T, and |e_des − e_T| ≤ ε, i.e.
//! e_T ∈ [max(e_min, e_des − ε), min(e_max, e_des + ε)].

use super::session::Session;

/// The bounds that define Ω.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    pub steps: usize,
    pub p_max_kw: f64,
    /// Energy gained per kW over one interval (per unit).
    pub k: f64,
    pub e0: f64,
    pub e_min: f64,
    pub e_max: f64,
    /// Window of the final energy.
    pub final_lo: f64,
    pub final_hi: f64,
}

/// Ω is empty; the message shows why with the numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("infeasible session: {reason}")]
pub struct Infeasible {
    pub reason: String,
}

impl Bounds {
    pub fn of(session: &Session) -> Self {
        let s = &session.file;
        Self {
            steps: session.steps,
            p_max_kw: s.p_max_kw,
            k: session.energy_per_kw(),
            e0: s.e0,
            e_min: s.e_min,
            e_max: s.e_max,
            final_lo: s.e_min.max(s.e_des - s.eps),
            final_hi: s.e_max.min(s.e_des + s.eps),
        }
    }

    /// Lower and upper bound of eₜ for t = 1…T (the final window at T).
    pub fn energy_bounds(&self, t: usize) -> (f64, f64) {
        if t == self.steps {
            (self.final_lo, self.final_hi)
        } else {
            (self.e_min, self.e_max)
        }
    }

    /// Energy trajectory e₀ … e_T of a schedule (T + 1 values).
    pub fn energy(&self, power_kw: &[f64]) -> Vec<f64> {
        let mut e = Vec::with_capacity(power_kw.len() + 1);
        e.push(self.e0);
        for p in power_kw {
            e.push(e.last().copied().unwrap_or(self.e0) + self.k * p);
        }
        e
    }

    /// Largest violation of any constraint of Ω by `power_kw` (0 inside Ω).
    pub fn violation(&self, power_kw: &[f64]) -> f64 {
        let energy = self.energy(power_kw);
        let mut worst: f64 = 0.0;
        for (t, p) in power_kw.iter().enumerate() {
            worst = worst.max(p.abs() - self.p_max_kw);
            let (lo, hi) = self.energy_bounds(t + 1);
            worst = worst.max(lo - energy[t + 1]).max(energy[t + 1] - hi);
        }
        worst
    }

    /// Decides whether Ω is empty by propagating the reachable energy interval.
    pub fn check(&self) -> Result<(), Infeasible> {
        let step = self.k * self.p_max_kw;
        let (mut lo, mut hi) = (self.e0, self.e0);
        for t in 1..=self.steps {
            let (bound_lo, bound_hi) = self.energy_bounds(t);
            let (reach_lo, reach_hi) = (lo - step, hi + step);
            lo = reach_lo.max(bound_lo);
            hi = reach_hi.min(bound_hi);
            if lo > hi + 1e-12 {
                let reason = if t == self.steps {
                    format!(
                        "the final energy must lie in [{:.3}, {:.3}] pu (e_des ± eps within [e_min, e_max]) but from e0 = {:.3} with p_max_kw = {} the reachable range after {} intervals is [{:.3}, {:.3}] pu; lower e_des, raise eps, p_max_kw or horizon_h",
                        self.final_lo,
                        self.final_hi,
                        self.e0,
                        self.p_max_kw,
                        self.steps,
                        reach_lo.max(self.e_min),
                        reach_hi.min(self.e_max)
                    )
                } else {
                    format!(
                        "after interval {t} the energy must lie in [{:.3}, {:.3}] pu but from e0 = {:.3} with p_max_kw = {} only [{:.3}, {:.3}] pu is reachable; check e0 against e_min/e_max or raise p_max_kw",
                        bound_lo, bound_hi, self.e0, self.p_max_kw, reach_lo, reach_hi
                    )
                };
                return Err(Infeasible { reason });
            }
        }
        Ok(())
    }

    /// The constant power that reaches `e_des` at the end: the solvers' default start, where
    /// J's curvature is that of moderate use (it is projected onto Ω when outside).
    pub fn even(&self, e_des: f64) -> Vec<f64> {
        vec![(e_des - self.e0) / (self.k * self.steps as f64); self.steps]
    }

    /// Uncontrolled charging: full power from the start until the target e_des is met (the
    /// last interval at partial power), then idle.
    pub fn uncontrolled(&self, e_des: f64) -> Vec<f64> {
        let mut e = self.e0;
        (0..self.steps)
            .map(|_| {
                let p = ((e_des - e) / self.k).clamp(-self.p_max_kw, self.p_max_kw);
                e += self.k * p;
                p
            })
            .collect()
    }
}
