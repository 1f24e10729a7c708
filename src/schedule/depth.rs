//! The window term of J: the wear of each 24-h window's charge moved and swing of the state
//! of charge.
//!
//! A session is cut into windows of 24 h from its start (the last one may be shorter); window
//! w holds intervals a … b−1 and the energies e_a … e_b at their boundaries, e₀ included in
//! the first. Its wear is the model's B_w·β·((Θ_w + κ·D_w + ε)^γ − ε^γ)
//! ([`crate::model::fade_net`]), B_w the cycling scale over the window's intervals,
//! Θ_w = Σₜ (k⁺·P⁺ₜ + k⁻·P⁻ₜ) the charge moved (linear in the schedule) and D_w the depth.
//! The model was fitted with D = max e − min e; a schedule uses the smooth, convex extremes
//!
//! ```text
//! max_τ(e) = τ·ln( (1/N)·Σᵢ exp(eᵢ/τ) ),   min_τ(e) = −max_τ(−e),   D = max_τ − min_τ
//! ```
//!
//! over the window's N points, τ = [`DEPTH_SOFTNESS`], so that J keeps a gradient and a
//! Hessian everywhere and the cone program can state it exactly (exponential cones). Each is
//! a log-mean-exp, convex, so D is convex in the schedule; D ≥ 0 (a log-mean-exp is at least
//! the mean) and max e − min e − 2·τ·ln N ≤ D ≤ max e − min e: 0 for a window at rest, and
//! within 0.008 of the swing for a day at 30 min. u = Θ + κ·D is convex, and so is the
//! convex, non-decreasing swing of u.
//!
//! Derivatives, with p = softmax(e/τ), q = softmax(−e/τ) and c the gains of Θ in the powers:
//! ∇u = c + κ·(p − q), ∇²u = κ·(diag(p) − ppᵀ + diag(q) − qqᵀ)/τ, so the term's Hessian is
//! h'·∇²u + h''·∇u∇uᵀ ([`WindowCurvature`]). It is dense in the window's energies and powers,
//! but vᵀ(diag(p) − ppᵀ)v = Σᵢ pᵢ·(vᵢ − pᵀv)² = min_m Σᵢ pᵢ·(vᵢ − m)², so the Newton step
//! states it with one free variable per extreme and window and one for Θ, and stays sparse
//! ([`super::newton_step`]).

use std::ops::Range;

use crate::model::weights::DepthWeights;

/// τ of the smooth extremes, per unit of state of charge.
pub const DEPTH_SOFTNESS: f64 = 1e-3;

/// Length of a window, h (as the training windows, [`crate::data::windows`]).
pub const WINDOW_H: f64 = 24.0;

/// The windows of one session and their scales.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthWindows {
    weights: DepthWeights,
    /// Indices into the energy path e₀ … e_T of each window's points (intervals
    /// start … end − 2 … : the points less the last).
    points: Vec<Range<usize>>,
    /// B_w, the cycling scale over each window's intervals (mean).
    scale: Vec<f64>,
}

/// One window's term at a schedule: its value and derivatives in u and its softmax weights.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowState {
    /// The smooth depth D.
    pub depth: f64,
    /// B·β·((u + ε)^γ − ε^γ), network output units.
    pub wear: f64,
    /// ∂wear/∂u and ∂²wear/∂u².
    pub slope: f64,
    pub bend: f64,
    /// softmax(e/τ) and softmax(−e/τ) over the window's energies.
    pub p: Vec<f64>,
    pub q: Vec<f64>,
}

/// τ·ln((1/N)·Σ exp(v/τ)) and softmax(v/τ), shifted by the max against overflow.
fn log_mean_exp(v: impl Iterator<Item = f64> + Clone) -> (f64, Vec<f64>) {
    let top = v.clone().fold(f64::NEG_INFINITY, f64::max);
    let weights: Vec<f64> = v.map(|x| ((x - top) / DEPTH_SOFTNESS).exp()).collect();
    let sum: f64 = weights.iter().sum();
    let n = weights.len() as f64;
    let value = top + DEPTH_SOFTNESS * (sum / n).ln();
    (value, weights.into_iter().map(|w| w / sum).collect())
}

/// The point ranges in e₀ … e_T of the 24-h windows of `steps` intervals of `dt_h` hours.
pub fn window_points(steps: usize, dt_h: f64) -> Vec<Range<usize>> {
    let per_window = ((WINDOW_H / dt_h).round() as usize).max(1);
    (0..steps)
        .step_by(per_window)
        .map(|start| start..(start + per_window).min(steps) + 1)
        .collect()
}

impl DepthWindows {
    /// The windows of a session of `steps` intervals of `dt_h` hours with the cycling scale
    /// B of each interval; None for a model without a window term.
    pub fn new(weights: Option<DepthWeights>, cycling_scale: &[f64], dt_h: f64) -> Option<Self> {
        let weights = weights?;
        let points = window_points(cycling_scale.len(), dt_h);
        let scale = points
            .iter()
            .map(|r| {
                let b = &cycling_scale[r.start..r.end - 1];
                b.iter().sum::<f64>() / b.len() as f64
            })
            .collect();
        Some(Self {
            weights,
            points,
            scale,
        })
    }

    pub fn weights(&self) -> DepthWeights {
        self.weights
    }

    /// Each window's point indices into e₀ … e_T; its intervals are the same less the last.
    pub fn points(&self) -> &[Range<usize>] {
        &self.points
    }

    /// B_w of each window.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// The charge each window moves, from the charge moved in each interval (per unit).
    pub fn moved(&self, per_interval: &[f64]) -> Vec<f64> {
        self.points
            .iter()
            .map(|r| per_interval[r.start..r.end - 1].iter().sum())
            .collect()
    }

    /// Each window's term at the energy path e₀ … e_T with the charge moved per window.
    pub fn states(&self, energy: &[f64], moved: &[f64]) -> Vec<WindowState> {
        let d = self.weights;
        self.points
            .iter()
            .zip(&self.scale)
            .zip(moved)
            .map(|((r, b), theta)| {
                let window = &energy[r.clone()];
                let (high, p) = log_mean_exp(window.iter().copied());
                let (low, q) = log_mean_exp(window.iter().map(|v| -v));
                let depth = (high + low).max(0.0);
                let (value, slope, bend) = d.swing(theta + d.kappa * depth);
                WindowState {
                    depth,
                    wear: b * value,
                    slope: b * slope,
                    bend: b * bend,
                    p,
                    q,
                }
            })
            .collect()
    }

    /// The Hessian of each window's wear.
    pub fn curvature(&self, states: &[WindowState]) -> Vec<WindowCurvature> {
        self.points
            .iter()
            .zip(states)
            .map(|(r, s)| WindowCurvature {
                points: r.clone(),
                p: s.p.clone(),
                q: s.q.clone(),
                spread: s.slope * self.weights.kappa / DEPTH_SOFTNESS,
                bend: s.bend,
                kappa: self.weights.kappa,
            })
            .collect()
    }
}

/// The Hessian of one window's wear, s·(diag(p) − ppᵀ + diag(q) − qqᵀ) on its energies plus
/// k·∇u∇uᵀ with ∇u = (gains of Θ on its powers, κ·(p − q) on its energies).
#[derive(Debug, Clone, PartialEq)]
pub struct WindowCurvature {
    /// The window's energies in e₀ … e_T (its intervals: the same less the last).
    pub points: Range<usize>,
    /// softmax(e/τ) and softmax(−e/τ) over the window.
    pub p: Vec<f64>,
    pub q: Vec<f64>,
    /// s = B·h'(u)·κ/τ.
    pub spread: f64,
    /// k = B·h''(u).
    pub bend: f64,
    pub kappa: f64,
}

impl WindowCurvature {
    /// vᵀ·H·v for a displacement v of the window's energies and δΘ of its charge moved.
    pub fn quadratic_form(&self, v: &[f64], moved: f64) -> f64 {
        let dot = |w: &[f64]| w.iter().zip(v).map(|(w, v)| w * v).sum::<f64>();
        let square = |w: &[f64]| w.iter().zip(v).map(|(w, v)| w * v * v).sum::<f64>();
        let (mp, mq) = (dot(&self.p), dot(&self.q));
        let du = moved + self.kappa * (mp - mq);
        self.spread * (square(&self.p) - mp * mp + square(&self.q) - mq * mq) + self.bend * du * du
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn windows() -> DepthWindows {
        let weights = DepthWeights {
            beta: 3.0,
            gamma: 1.8,
            kappa: 2.5,
        };
        DepthWindows::new(Some(weights), &[2.0; 6], 8.0).expect("a window term")
    }

    /// The total wear with each window moving `moved` plus the charge it moves.
    fn total(w: &DepthWindows, energy: &[f64], moved: &[f64]) -> f64 {
        w.states(energy, moved).iter().map(|s| s.wear).sum()
    }

    #[test]
    fn a_session_is_cut_into_days_that_share_their_boundary_energy() {
        let w = windows();
        assert_eq!(w.points(), &[0..4, 3..7]);
        assert_eq!(w.scale(), &[2.0, 2.0]);
        assert_eq!(w.moved(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), vec![6.0, 15.0]);
    }

    #[test]
    fn the_smooth_depth_is_zero_at_rest_and_within_its_bound_of_the_swing() {
        let w = windows();
        let rest = w.states(&[0.5; 7], &[0.0, 0.0]);
        assert!(
            rest.iter()
                .all(|s| s.depth.abs() < 1e-15 && s.wear.abs() < 1e-15)
        );
        let energy = [0.5, 0.9, 0.2, 0.4, 0.4, 0.6, 0.45];
        let bound = 2.0 * DEPTH_SOFTNESS * 4f64.ln();
        for (s, swing) in w.states(&energy, &[1.5, 0.35]).iter().zip([0.7, 0.2]) {
            assert!(
                s.depth <= swing + 1e-12 && s.depth >= swing - bound,
                "{} vs {swing}",
                s.depth
            );
        }
    }

    #[test]
    fn the_gradient_and_the_hessian_match_finite_differences() {
        let w = windows();
        let energy = [0.5, 0.5012, 0.4995, 0.52, 0.515, 0.6, 0.59];
        let moved = [0.04, 0.09];
        let states = w.states(&energy, &moved);
        let curvature = w.curvature(&states);
        let h = 1e-7;
        for i in 0..energy.len() {
            let (mut up, mut down) = (energy, energy);
            up[i] += h;
            down[i] -= h;
            let numeric = (total(&w, &up, &moved) - total(&w, &down, &moved)) / (2.0 * h);
            // ∂wear/∂eᵢ = slope·κ·(pᵢ − qᵢ), summed over the windows holding eᵢ.
            let analytic: f64 = w
                .points()
                .iter()
                .zip(&states)
                .filter(|(r, _)| r.contains(&i))
                .map(|(r, s)| s.slope * 2.5 * (s.p[i - r.start] - s.q[i - r.start]))
                .sum();
            assert!((numeric - analytic).abs() <= 1e-6 * (1.0 + numeric.abs()));
        }
        // vᵀ∇²v with the charge moved displaced too, by second differences.
        let h = 1e-5;
        for k in 0..20 {
            let v: Vec<f64> = (0..energy.len())
                .map(|i| (((k * 7 + i * 13) % 11) as f64 - 5.0) / 5.0)
                .collect();
            let dm = [((k % 5) as f64 - 2.0) / 3.0, ((k % 3) as f64 - 1.0) / 2.0];
            let at = |t: f64| {
                let e: Vec<f64> = energy.iter().zip(&v).map(|(e, v)| e + t * v).collect();
                let m: Vec<f64> = moved.iter().zip(&dm).map(|(m, d)| m + t * d).collect();
                total(&w, &e, &m)
            };
            let second = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
            let exact: f64 = curvature
                .iter()
                .zip(dm)
                .map(|(c, d)| c.quadratic_form(&v[c.points.clone()], d))
                .sum();
            assert!(
                (second - exact).abs() <= 1e-4 * exact.abs().max(1.0),
                "{second} vs {exact}"
            );
        }
    }
}
