//! The feasible set Ω of a session and the energy it implies.
//!
//! A schedule is x = (P⁺₁…P⁺_T, P⁻₁…P⁻_T): the power bought and sold at the charger (kW).
//! With the gains k⁺ = η_c·dt/capacity and k⁻ = dt/(η_d·capacity) (both η·dt/capacity under
//! the paper's average efficiency), eₜ = e₀ + Σ_{j≤t} (k⁺·P⁺ⱼ − k⁻·P⁻ⱼ) (per unit) and
//!
//! ```text
//! P⁺ₜ ≥ 0,  0 ≤ P⁻ₜ ≤ d_maxₜ,  P⁺ₜ + P⁻ₜ ≤ p_max,  e_min ≤ eₜ ≤ e_max (t = 1…T),
//! e_T ∈ [max(e_min, e_des − ε), min(e_max, e_des + ε)].
//! ```
//!
//! with d_maxₜ = p_max, or 0 for a car that may not feed the grid (`allow_discharge = false`)
//! and in the intervals where buying and selling at once would earn money. All constraints
//! are linear, so Ω is a polytope and J stays convex over it.
//!
//! Why no selling where a round trip pays: a charger follows one set point per interval, the
//! net power P⁺ − P⁻, and buying and selling in the same interval is the polytope's
//! time-sharing of the two directions, executable only by cycling the cell within the
//! interval, which the energy path eₜ does not show. A round trip of δ kW bought and
//! δ·k⁺/k⁻ sold changes no energy and costs dt·δ·(α⁺ₜ − α⁻ₜ·k⁺/k⁻), so it pays only where
//! α⁺ₜ·k⁻ < α⁻ₜ·k⁺: the export price is negative, and the grid pays more for consumption
//! than the losses' share of it costs to export. There a schedule that only weighs money
//! would buy and sell at full power to burn energy in the losses while the cell cycles; with
//! d_maxₜ = 0 it buys what the cell can store, and selling at a negative export price, which
//! costs money, is never wanted there. Everywhere else a round trip costs money and wear, so
//! an optimum has none (ties, e.g. at ρ = 0, are replaced by the one flow,
//! [`Bounds::without_round_trips`]): every schedule is executable with its net power. Only
//! a car that must sell where a round trip pays to reach its target (above it through a
//! stretch of such prices) keeps selling there; a round trip left is then replaced too.

use super::session::Session;

/// The bounds that define Ω.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    pub steps: usize,
    pub p_max_kw: f64,
    /// Largest power sold in each interval: p_max, or 0 without V2G and where a round trip
    /// pays ([`round_trip_pays`]).
    pub discharge_max_kw: Vec<f64>,
    /// Energy stored per kW bought over one interval (per unit): k⁺.
    pub charge_gain: f64,
    /// Energy taken per kW sold over one interval (per unit): k⁻.
    pub discharge_gain: f64,
    /// The state of health: energies are per unit of today's capacity, the model's charge
    /// and C-rates per unit of the capacity when new, so an energy step Δe moves soh·Δe.
    pub soh: f64,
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

/// Whether buying δ kW and selling the δ·k⁺/k⁻ kW that leave the energy unchanged earns
/// money at the import and export prices (€/kWh): α⁺·k⁻ < α⁻·k⁺.
pub fn round_trip_pays(import: f64, export: f64, charge_gain: f64, discharge_gain: f64) -> bool {
    import * discharge_gain < export * charge_gain
}

impl Bounds {
    /// Ω of a session: no selling where a round trip pays, unless the target can then not be
    /// reached (a car above its target through a stretch of such prices); then every
    /// interval may sell, as the car must.
    pub fn of(session: &Session) -> Self {
        let s = &session.file;
        let (charge_gain, discharge_gain) = (session.charge_gain(), session.discharge_gain());
        let d_max = if s.allow_discharge { s.p_max_kw } else { 0.0 };
        let open = Self {
            steps: session.steps,
            p_max_kw: s.p_max_kw,
            discharge_max_kw: vec![d_max; session.steps],
            charge_gain,
            discharge_gain,
            soh: session.state_of_health(),
            e0: s.e0,
            e_min: s.e_min,
            e_max: s.e_max,
            final_lo: s.e_min.max(s.e_des - s.eps),
            final_hi: s.e_max.min(s.e_des + s.eps),
        };
        let restricted = Self {
            discharge_max_kw: session
                .import_eur_per_kwh
                .iter()
                .zip(&session.export_eur_per_kwh)
                .map(|(&import, &export)| {
                    if round_trip_pays(import, export, charge_gain, discharge_gain) {
                        0.0
                    } else {
                        d_max
                    }
                })
                .collect(),
            ..open.clone()
        };
        // The open Ω's emptiness, if it is empty, is the one to report.
        if restricted.check().is_ok() {
            restricted
        } else {
            open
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

    /// Charge moved per kW bought over one interval, in units of the capacity when new: soh·k⁺.
    pub fn charge_moved(&self) -> f64 {
        self.soh * self.charge_gain
    }

    /// Charge moved per kW sold over one interval, in units of the capacity when new: soh·k⁻.
    pub fn discharge_moved(&self) -> f64 {
        self.soh * self.discharge_gain
    }

    /// The energy change of each interval, k⁺·P⁺ₜ − k⁻·P⁻ₜ (per unit).
    pub fn energy_steps(&self, x: &[f64]) -> Vec<f64> {
        let (plus, minus) = self.split(x);
        plus.iter()
            .zip(minus)
            .map(|(p, m)| self.charge_gain * p - self.discharge_gain * m)
            .collect()
    }

    /// x with each interval's buying and selling at once replaced by the one flow of the
    /// same energy change. The energies, hence the C-rates and states of charge, stay the
    /// same; the window term's charge moved falls, and so does the money wherever a round
    /// trip does not pay (it costs dt·δ·(α⁺ₜ − α⁻ₜ·k⁺/k⁻) ≥ 0 there, [`round_trip_pays`]), so
    /// J does not rise. The solvers may end on such a face of optima (at ρ = 0 a round trip
    /// costs a model without a window term nothing). Where it pays, which only the open Ω of
    /// [`Bounds::of`] allows, the one flow gives up what the round trip earned. The schedule
    /// reported buys or sells in each interval, never both.
    pub fn without_round_trips(&self, x: &[f64]) -> Vec<f64> {
        let (plus, minus) = self.split(x);
        let (mut plus, mut minus) = (plus.to_vec(), minus.to_vec());
        for t in 0..self.steps {
            if plus[t] > 0.0 && minus[t] > 0.0 {
                let net =
                    self.net_power_for(self.charge_gain * plus[t] - self.discharge_gain * minus[t]);
                (plus[t], minus[t]) = (net.max(0.0), (-net).max(0.0));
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
                .max(minus[t] - self.discharge_max_kw[t])
                .max(plus[t] + minus[t] - self.p_max_kw);
            let (lo, hi) = self.energy_bounds(t + 1);
            worst = worst.max(lo - energy[t + 1]).max(energy[t + 1] - hi);
        }
        worst
    }

    /// Decides whether Ω is empty by propagating the reachable energy interval.
    pub fn check(&self) -> Result<(), Infeasible> {
        let up = self.charge_gain * self.p_max_kw;
        let (mut lo, mut hi) = (self.e0, self.e0);
        for t in 1..=self.steps {
            let down = self.discharge_gain * self.discharge_max_kw[t - 1];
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
            .map(|t| {
                let p = if e_des >= e {
                    ((e_des - e) / self.charge_gain).min(self.p_max_kw)
                } else {
                    -((e - e_des) / self.discharge_gain).min(self.discharge_max_kw[t])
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
            discharge_max_kw: vec![22.0; 3],
            charge_gain: 0.9 * 0.25 / 50.0,
            discharge_gain: 0.25 / (0.9 * 50.0),
            soh: 1.0,
            e0: 0.5,
            e_min: 0.2,
            e_max: 0.9,
            final_lo: 0.2,
            final_hi: 0.9,
        }
    }

    #[test]
    fn round_trips_become_one_flow_of_the_same_energy() {
        let b = bounds();
        // Interval 0 nets a charge, 1 a discharge, 2 sells alone.
        let x = vec![10.0, 3.0, 0.0, 4.0, 9.0, 5.0];
        let y = b.without_round_trips(&x);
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
        assert_eq!((y[2], y[5]), (0.0, 5.0), "a single flow stays");
        // At prices where Ω lets every interval sell, no replacement costs more.
        let (import, export) = ([0.10, 0.10, 0.05], [0.08, 0.08, -0.01]);
        let cost = |x: &[f64], t: usize| import[t] * x[t] - export[t] * x[3 + t];
        for t in 0..3 {
            assert!(!round_trip_pays(
                import[t],
                export[t],
                b.charge_gain,
                b.discharge_gain
            ));
            assert!(
                cost(&y, t) <= cost(&x, t) + 1e-15,
                "interval {t} costs more"
            );
        }
    }

    #[test]
    fn a_round_trip_pays_only_where_consumption_is_paid_beyond_the_losses() {
        let b = bounds();
        let pays =
            |import, export| round_trip_pays(import, export, b.charge_gain, b.discharge_gain);
        // k⁺/k⁻ = 0.81: a kWh bought returns 0.81 kWh sold.
        assert!(!pays(0.10, 0.08), "positive prices");
        assert!(!pays(0.05, -0.01), "exporting costs, but so does buying");
        assert!(pays(-0.05, -0.02), "0.05 earned, 0.81·0.02 paid");
        assert!(pays(-0.041, -0.05), "0.041 earned, 0.0405 paid");
        assert!(!pays(-0.04, -0.05), "0.04 earned, 0.0405 paid");
        // Without losses a round trip never pays (import ≥ export).
        assert!(!round_trip_pays(-0.05, -0.05, 0.01, 0.01));
    }
}
