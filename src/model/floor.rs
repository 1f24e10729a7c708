//! The cycling floor: below the slowest C-rates of the training data, a charge costs at least
//! what it costs at c₀.
//!
//! ```text
//! g(c) = smax_τ( u(c), k·h(c) ),   k = u(c₀)/h(c₀),   τ = FLOOR_SOFTNESS·u(c₀)
//! smax_τ(u, v) = τ·ln(e^{u/τ} + e^{v/τ}) − τ·ln 2
//! ```
//!
//! u is the cycling shape without the floor (throughput term plus the even PICNN part,
//! [`super::fade_net`]), h(c) = √(c² + δ²) − δ the smoothed |c| and c₀ the C-rate below which
//! the training cells moved [`super::normalization::FLOOR_THROUGHPUT_SHARE`] of their charge.
//!
//! Why: capacities measured every two weeks fix the total wear of the rates a cell used, not
//! how the wear per charge behaves below the slowest of them. There the convex shape keeps
//! falling toward its flat minimum at c = 0, and a schedule that spreads its charging over a
//! whole night at 0.02 /h was priced at a fraction of what the same charge costs at c₀. In
//! neither cell model that made the simulated data does an interval's wear per charge fall
//! with that interval's rate (the NCA model's does not depend on the rate, the NMC811
//! model's on the mean discharge rate of a whole day), so below the data the floor keeps
//! the wear per charge near that of c₀ instead of extrapolating the fall.
//!
//! Why it stays convex with its minimum 0 at c = 0: u is convex with u(0) = 0, so u(c)/|c|
//! does not decrease with |c| and the chord k·h lies above u below c₀ and below it beyond;
//! k·h is convex (k ≥ 0); smax_τ is convex and non-decreasing in both arguments (a
//! log-sum-exp), so g is convex; g(0) = smax_τ(0, 0) = 0 and g ≥ smax_τ(0, 0) = 0 since both
//! arguments are ≥ 0. It is smooth (J keeps its gradient and Hessian), lies between the mean
//! of u and k·h and their maximum (within τ·ln 2 of the latter), and equals u(c₀) at c₀. The
//! cone program states it with two exponential cones per interval.

use num_dual::DualNum;
use serde::{Deserialize, Serialize};

/// τ of the smooth maximum, relative to u(c₀). A sharper corner (0.05) prices the same
/// (`blast_check.py`: 5/5 named, 26/30 random either way) but costs Newton 6.8 steps per
/// session on the 1000-session fleet instead of 4.6 (0.2: 5.0).
pub const FLOOR_SOFTNESS: f64 = 0.5;

/// The floor of one model: the chord's slope k per unit of h and the softness τ, both in
/// units of the cycling shape.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CyclingFloor {
    /// c₀, 1/h.
    pub c_rate: f64,
    /// k = u(c₀)/h(c₀).
    pub slope: f64,
    /// τ = FLOOR_SOFTNESS·u(c₀).
    pub softness: f64,
}

/// h(c) = √(c² + δ²) − δ, δ = [`super::fade_net::THROUGHPUT_SMOOTHING`].
pub fn hinge<D: DualNum<Primitive = f64> + Copy>(c: D) -> D {
    let delta = super::fade_net::THROUGHPUT_SMOOTHING;
    (c * c + delta * delta).sqrt() - delta
}

/// smax_τ(u, v) = τ·ln(e^{u/τ} + e^{v/τ}) − τ·ln 2, evaluated as
/// max(u, v) + τ·(ln(1 + e^{−|u − v|/τ}) − ln 2) (no overflow).
pub fn smooth_max<D: DualNum<Primitive = f64> + Copy>(u: D, v: D, tau: f64) -> D {
    let gap = (u - v).abs();
    (u + v + gap) * 0.5 + ((-gap / tau).exp().ln_1p() - std::f64::consts::LN_2) * tau
}

impl CyclingFloor {
    /// The floor of a shape u whose value at c₀ is `u_at_c0` (None when it is not positive:
    /// a shape that is 0 up to c₀ has no wear per charge to keep).
    pub fn new(c_rate: f64, u_at_c0: f64) -> Option<Self> {
        (c_rate > 0.0 && u_at_c0 > 0.0).then(|| Self {
            c_rate,
            slope: u_at_c0 / hinge(c_rate),
            softness: FLOOR_SOFTNESS * u_at_c0,
        })
    }

    /// g(c) from u(c) (plain or dual numbers).
    pub fn apply<D: DualNum<Primitive = f64> + Copy>(&self, u: D, c: D) -> D {
        smooth_max(u, hinge(c) * self.slope, self.softness)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_max_is_within_its_softness_of_the_max_and_zero_at_zero() {
        assert_eq!(smooth_max(0.0, 0.0, 0.1), 0.0);
        for (u, v) in [(1.0f64, 0.0f64), (0.0, 1.0), (0.3, 0.31), (5.0, 5.0)] {
            let s = smooth_max(u, v, 0.1);
            assert!(s <= u.max(v) + 1e-15 && s >= u.max(v) - 0.1 * std::f64::consts::LN_2);
        }
        // Far apart it is the maximum to rounding, with no overflow of e^{u/τ}.
        assert!((smooth_max(1e3, 0.0, 1e-3) - 1e3 + 1e-3 * std::f64::consts::LN_2).abs() < 1e-9);
    }

    #[test]
    fn the_floor_keeps_the_wear_per_charge_of_c0_below_it() {
        // u(c) = c²: convex, 0 at 0, falling wear per charge below c₀ = 0.2.
        let floor = CyclingFloor::new(0.2, 0.04).unwrap();
        for c in [0.01, 0.05, 0.1, 0.15] {
            let g = floor.apply(c * c, c);
            let chord = floor.slope * hinge(c);
            assert!(g >= chord - floor.softness * std::f64::consts::LN_2);
            assert!(g > c * c, "c = {c}: the floor must lift the shape");
        }
        // Well above c₀ the shape itself, less τ·ln 2.
        let above: f64 = floor.apply(1.0, 1.0);
        assert!((above - (1.0 - floor.softness * std::f64::consts::LN_2)).abs() < 1e-12);
        assert!(CyclingFloor::new(0.2, 0.0).is_none());
    }
}
