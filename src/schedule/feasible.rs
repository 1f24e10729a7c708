//! The feasible set Ω of a session and the energy it implies.
//!
//! A schedule is x = (P⁺₁…P⁺_T, P⁻₁…P⁻_T): the power bought and sold at the charger (kW).
//! With the gains k⁺ = η_c·dt/capacity and k⁻ = dt/(η_d·capacity) (both η·dt/capacity under
//! the paper's average efficiency), eₜ = e₀ + Σ_{j≤t} (k⁺·P⁺ⱼ − k⁻·P⁻ⱼ) (per unit) and
//!
//! ```text
//! P⁺ₜ ≥ 0,  0 ≤ P⁻ₜ ≤ d_max,  P⁺ₜ + P⁻ₜ ≤ p_max,  e_min ≤ eₜ ≤ e_max (t = 1…T),
//! e_T ∈ [max(e_min, e_des − ε), min(e_max, e_des + ε)].
//! ```
//!
//! with d_max = p_max, or 0 for a car that may not feed the grid (`allow_discharge = false`).
//! All constraints are linear, so Ω is a polytope and J stays convex over it. The net power
//! is P⁺ − P⁻; both are non-zero in one interval only where that earns money (see
//! [`Bounds::max_simultaneous_kw`]).

use super::session::Session;

/// The bounds that define Ω.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    pub steps: usize,
    pub p_max_kw: f64,
    /// Largest power sold: p_max, or 0 without V2G.
    pub discharge_max_kw: f64,
    /// Energy stored per kW bought over one interval (per unit): k⁺.
    pub charge_gain: f64,
    /// Energy taken per kW sold over one interval (per unit): k⁻.
    pub discharge_gain: f64,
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
    /// The final energies reachable from e₀, pu (the target window misses them).
    pub reachable: Option<(f64, f64)>,
}

impl Bounds {
    pub fn of(session: &Session) -> Self {
        let s = &session.file;
        Self {
            steps: session.steps,
            p_max_kw: s.p_max_kw,
            discharge_max_kw: if s.allow_discharge { s.p_max_kw } else { 0.0 },
            charge_gain: session.charge_gain(),
            discharge_gain: session.discharge_gain(),
            e0: s.e0,
            e_min: s.e_min,
            e_max: s.e_max,
            final_lo: s.e_min.max(s.e_des - s.eps),
            final_hi: s.e_max.min(s.e_des + s.eps),
        }
    }

    /// Length of a schedule x: 2T.
    pub fn variables(&self) -> usize {
        2 * self.steps
    }

    /// P⁺ and P⁻ of a schedule.
    pub fn split<'a>(&self, x: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        x.split_at(self.steps)
    }

    /// The net power P⁺ₜ − P⁻ₜ, kW.
    pub fn net_power(&self, x: &[f64]) -> Vec<f64> {
        let (plus, minus) = self.split(x);
        plus.iter().zip(minus).map(|(p, m)| p - m).collect()
    }

    /// The energy change of each interval, k⁺·P⁺ₜ − k⁻·P⁻ₜ (per unit).
    pub fn energy_steps(&self, x: &[f64]) -> Vec<f64> {
        let (plus, minus) = self.split(x);
        plus.iter()
            .zip(minus)
            .map(|(p, m)| self.charge_gain * p - self.discharge_gain * m)
            .collect()
    }

    /// max over t of min(P⁺ₜ, P⁻ₜ): power bought and sold in the same interval, kW. Under
    /// split losses that burns energy, which only pays when the grid pays for consumption
    /// (negative import prices) or when average losses make it free.
    pub fn max_simultaneous_kw(&self, x: &[f64]) -> f64 {
        let (plus, minus) = self.split(x);
        plus.iter()
            .zip(minus)
            .map(|(p, m)| p.min(*m).max(0.0))
            .fold(0.0, f64::max)
    }

    /// x with each interval's simultaneous buying and selling replaced by the one flow of
    /// the same energy change, wherever that does not raise the interval's cost
    /// dt·(α⁺ₜ·P⁺ₜ − α⁻ₜ·P⁻ₜ) at the import and export prices `import`, `export` (€/kWh).
    /// The energies, hence the C-rates, states of charge and θ2, stay the same, so J does
    /// not rise: at ρ = 0 buying and selling at once is free and the solvers' choice among
    /// such optima is arbitrary; with negative import prices it can pay and is kept.
    pub fn without_round_trips(&self, x: &[f64], import: &[f64], export: &[f64]) -> Vec<f64> {
        let (plus, minus) = self.split(x);
        let (mut plus, mut minus) = (plus.to_vec(), minus.to_vec());
        for t in 0..self.steps {
            if plus[t] <= 0.0 || minus[t] <= 0.0 {
                continue;
            }
            let net =
                self.net_power_for(self.charge_gain * plus[t] - self.discharge_gain * minus[t]);
            let (p, m) = (net.max(0.0), (-net).max(0.0));
            if import[t] * (p - plus[t]) - export[t] * (m - minus[t]) <= 0.0 {
                (plus[t], minus[t]) = (p, m);
            }
        }
        plus.extend(minus);
        plus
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
    pub fn energy(&self, x: &[f64]) -> Vec<f64> {
        let mut e = Vec::with_capacity(self.steps + 1);
        e.push(self.e0);
        let mut level = self.e0;
        for step in self.energy_steps(x) {
            level += step;
            e.push(level);
        }
        e
    }

    /// Largest violation of any constraint of Ω by `x` (0 inside Ω).
    pub fn violation(&self, x: &[f64]) -> f64 {
        let energy = self.energy(x);
        let (plus, minus) = self.split(x);
        let mut worst: f64 = 0.0;
        for t in 0..self.steps {
            worst = worst
                .max(-plus[t])
                .max(-minus[t])
                .max(minus[t] - self.discharge_max_kw)
                .max(plus[t] + minus[t] - self.p_max_kw);
            let (lo, hi) = self.energy_bounds(t + 1);
            worst = worst.max(lo - energy[t + 1]).max(energy[t + 1] - hi);
        }
        worst
    }

    /// Decides whether Ω is empty by propagating the reachable energy interval.
    pub fn check(&self) -> Result<(), Infeasible> {
        let (up, down) = (
            self.charge_gain * self.p_max_kw,
            self.discharge_gain * self.discharge_max_kw,
        );
        let (mut lo, mut hi) = (self.e0, self.e0);
        for t in 1..=self.steps {
            let (bound_lo, bound_hi) = self.energy_bounds(t);
            let (reach_lo, reach_hi) = (lo - down, hi + up);
            lo = reach_lo.max(bound_lo);
            hi = reach_hi.min(bound_hi);
            if lo > hi + 1e-12 {
                return Err(if t == self.steps {
                    let reachable = (reach_lo.max(self.e_min), reach_hi.min(self.e_max));
                    Infeasible {
                        reason: format!(
                            "the final energy must lie in [{:.3}, {:.3}] pu (e_des ± eps within [e_min, e_max]) but from e0 = {:.3} with p_max_kw = {} the reachable range after {} intervals is [{:.3}, {:.3}] pu; lower e_des, raise eps, p_max_kw or horizon_h",
                            self.final_lo,
                            self.final_hi,
                            self.e0,
                            self.p_max_kw,
                            self.steps,
                            reachable.0,
                            reachable.1
                        ),
                        reachable: Some(reachable),
                    }
                } else {
                    Infeasible {
                        reason: format!(
                            "after interval {t} the energy must lie in [{:.3}, {:.3}] pu but from e0 = {:.3} with p_max_kw = {} only [{:.3}, {:.3}] pu is reachable; check e0 against e_min/e_max or raise p_max_kw",
                            bound_lo, bound_hi, self.e0, self.p_max_kw, reach_lo, reach_hi
                        ),
                        reachable: None,
                    }
                });
            }
        }
        Ok(())
    }

    /// A schedule x from a net power profile (kW): P⁺ = max(P, 0), P⁻ = max(−P, 0).
    pub fn from_net(&self, net_kw: &[f64]) -> Vec<f64> {
        let plus = net_kw.iter().map(|p| p.max(0.0));
        let minus = net_kw.iter().map(|p| (-p).max(0.0));
        plus.chain(minus).collect()
    }

    /// The constant net power that reaches `e_des` at the end: the solvers' default start,
    /// where J's curvature is that of moderate use (projected onto Ω when outside).
    pub fn even(&self, e_des: f64) -> Vec<f64> {
        let change = (e_des - self.e0) / self.steps as f64;
        self.from_net(&vec![self.net_power_for(change); self.steps])
    }

    /// The net power (kW, + = buying) that changes the energy by `step` (per unit) over one
    /// interval, bought or sold alone.
    fn net_power_for(&self, step: f64) -> f64 {
        if step >= 0.0 {
            step / self.charge_gain
        } else {
            step / self.discharge_gain
        }
    }

    /// Uncontrolled charging: full power from the start until the target e_des is met (the
    /// last interval at partial power), then idle; discharging at full power first when
    /// e₀ lies above e_des.
    pub fn uncontrolled(&self, e_des: f64) -> Vec<f64> {
        let mut e = self.e0;
        let net: Vec<f64> = (0..self.steps)
            .map(|_| {
                let p = if e_des >= e {
                    ((e_des - e) / self.charge_gain).min(self.p_max_kw)
                } else {
                    -((e - e_des) / self.discharge_gain).min(self.discharge_max_kw)
                };
                e += if p >= 0.0 {
                    self.charge_gain * p
                } else {
                    self.discharge_gain * p
                };
                p
            })
            .collect();
        self.from_net(&net)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> Bounds {
        Bounds {
            steps: 3,
            p_max_kw: 22.0,
            discharge_max_kw: 22.0,
            charge_gain: 0.9 * 0.25 / 50.0,
            discharge_gain: 0.25 / (0.9 * 50.0),
            e0: 0.5,
            e_min: 0.2,
            e_max: 0.9,
            final_lo: 0.2,
            final_hi: 0.9,
        }
    }

    #[test]
    fn round_trips_become_one_flow_of_the_same_energy_unless_they_pay() {
        let b = bounds();
        // Interval 0 nets a charge, 1 a discharge, 2 pays to consume (import −0.05 €/kWh).
        let x = vec![10.0, 3.0, 8.0, 4.0, 9.0, 5.0];
        let import = [0.10, 0.10, -0.05];
        let export = [0.08, 0.08, 0.02];
        let y = b.without_round_trips(&x, &import, &export);
        let (before, after) = (b.energy_steps(&x), b.energy_steps(&y));
        for t in 0..3 {
            assert!(
                (before[t] - after[t]).abs() < 1e-15,
                "interval {t}: {before:?} vs {after:?}"
            );
        }
        assert!(
            y[0] > 0.0 && y[3] == 0.0,
            "net charging keeps only P⁺: {y:?}"
        );
        assert!(
            y[1] == 0.0 && y[4] > 0.0,
            "net discharging keeps only P⁻: {y:?}"
        );
        assert_eq!((y[2], y[5]), (8.0, 5.0), "a paying round trip stays");
        let cost = |x: &[f64], t: usize| import[t] * x[t] - export[t] * x[3 + t];
        for t in 0..3 {
            assert!(
                cost(&y, t) <= cost(&x, t) + 1e-15,
                "interval {t} costs more"
            );
        }
    }
}
