//! The depth term of J: the wear of each 24-h window's swing of the state of charge.
//!
//! A session is cut into windows of 24 h from its start (the last one may be shorter); window
//! w holds the energies e_a … e_b at its interval boundaries, e₀ included in the first. Its
//! wear is the model's B_w·β·((D_w + ε)^γ − ε^γ) ([`crate::model::fade_net`]), B_w the
//! cycling scale over the window's intervals. The model was fitted with D = max e − min e; a
//! schedule uses the smooth, convex extremes
//!
//! ```text
//! max_τ(e) = τ·ln( (1/N)·Σᵢ exp(eᵢ/τ) ),   min_τ(e) = −max_τ(−e),   D = max_τ − min_τ
//! ```
//!
//! over the window's N points, τ = [`DEPTH_SOFTNESS`], so that J keeps a gradient and a
//! Hessian everywhere and the cone program can state it exactly (exponential cones). Each is
//! a log-mean-exp, convex, so D is convex in the schedule; D ≥ 0 (a log-mean-exp is at least
//! the mean) and max e − min e − 2·τ·ln N ≤ D ≤ max e − min e: 0 for a window at rest, and
//! within 0.008 of the swing for a day at 30 min. Composed with the convex, non-decreasing
//! swing of D the term is convex.
//!
//! Derivatives, with p = softmax(e/τ), q = softmax(−e/τ): ∇D = p − q and
//! ∇²D = (diag(p) − ppᵀ + diag(q) − qqᵀ)/τ, so the term's Hessian is
//! h'·∇²D + h''·∇D∇Dᵀ ([`WindowCurvature`]). It is dense in the window's energies, but
//! vᵀ(diag(p) − ppᵀ)v = Σᵢ pᵢ·(vᵢ − pᵀv)² = min_m Σᵢ pᵢ·(vᵢ − m)², so the Newton step states
//! it with one free variable per extreme and window and stays sparse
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
    /// Indices into the energy path e₀ … e_T of each window's points.
    points: Vec<Range<usize>>,
    /// B_w, the cycling scale over each window's intervals (mean).
    scale: Vec<f64>,
}

/// The smooth extremes of a window and their softmax weights.
struct Extremes {
    depth: f64,
    /// p − q.
    slope: Vec<f64>,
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

fn extremes(e: &[f64]) -> Extremes {
    let (high, p) = log_mean_exp(e.iter().copied());
    let (low, q) = log_mean_exp(e.iter().map(|v| -v));
    Extremes {
        depth: (high + low).max(0.0),
        slope: p.iter().zip(&q).map(|(p, q)| p - q).collect(),
    }
}

impl DepthWindows {
    /// The windows of a session of `steps` intervals of `dt_h` hours with the cycling scale
    /// B of each interval; None for a model without a depth term.
    pub fn new(
        weights: Option<DepthWeights>,
        cycling_scale: &[f64],
        dt_h: f64,
    ) -> Option<Self> {
        let weights = weights?;
        let steps = cycling_scale.len();
        let per_window = ((WINDOW_H / dt_h).round() as usize).max(1);
        let (mut points, mut scale) = (Vec::new(), Vec::new());
        let mut start = 0;
        while start < steps {
            let end = (start + per_window).min(steps);
            points.push(start..end + 1);
            let b = &cycling_scale[start..end];
            scale.push(b.iter().sum::<f64>() / b.len() as f64);
            start = end;
        }
        Some(Self {
            weights,
            points,
            scale,
        })
    }

    pub fn weights(&self) -> DepthWeights {
        self.weights
    }

    /// Each window's point indices into e₀ … e_T.
    pub fn points(&self) -> &[Range<usize>] {
        &self.points
    }

    /// B_w of each window.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// The smooth depth D of each window of the energy path e₀ … e_T.
    pub fn depths(&self, energy: &[f64]) -> Vec<f64> {
        self.points
            .iter()
            .map(|r| extremes(&energy[r.clone()]).depth)
            .collect()
    }

    /// The wear of each window, network output units (before the rate scale).
    pub fn wear(&self, energy: &[f64]) -> Vec<f64> {
        self.depths(energy)
            .iter()
            .zip(&self.scale)
            .map(|(d, b)| b * self.weights.swing(*d).0)
            .collect()
    }

    /// Σ_w wear and its gradient in each energy e₀ … e_T.
    pub fn gradient(&self, energy: &[f64]) -> (f64, Vec<f64>) {
        let mut gradient = vec![0.0; energy.len()];
        let mut total = 0.0;
        for (r, b) in self.points.iter().zip(&self.scale) {
            let ex = extremes(&energy[r.clone()]);
            let (value, slope, _) = self.weights.swing(ex.depth);
            total += b * value;
            for (g, s) in gradient[r.clone()].iter_mut().zip(&ex.slope) {
                *g += b * slope * s;
            }
        }
        (total, gradient)
    }

    /// The Hessian of each window's wear in its energies.
    pub fn curvature(&self, energy: &[f64]) -> Vec<WindowCurvature> {
        self.points
            .iter()
            .zip(&self.scale)
            .map(|(r, b)| {
                let window = &energy[r.clone()];
                let (_, p) = log_mean_exp(window.iter().copied());
                let (_, q) = log_mean_exp(window.iter().map(|v| -v));
                let (_, slope, bend) = self.weights.swing(extremes(window).depth);
                WindowCurvature {
                    points: r.clone(),
                    p,
                    q,
                    spread: b * slope / DEPTH_SOFTNESS,
                    bend: b * bend,
                }
            })
            .collect()
    }
}

/// The Hessian of one window's wear, s·(diag(p) − ppᵀ + diag(q) − qqᵀ) + k·(p − q)(p − q)ᵀ,
/// in the energies `points` of e₀ … e_T.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowCurvature {
    pub points: Range<usize>,
    /// softmax(e/τ) and softmax(−e/τ) over the window.
    pub p: Vec<f64>,
    pub q: Vec<f64>,
    /// s = B·h'(D)/τ.
    pub spread: f64,
    /// k = B·h''(D).
    pub bend: f64,
}

impl WindowCurvature {
    /// vᵀ·H·v for a displacement v of the window's energies.
    pub fn quadratic_form(&self, v: &[f64]) -> f64 {
        let dot = |w: &[f64]| w.iter().zip(v).map(|(w, v)| w * v).sum::<f64>();
        let square = |w: &[f64]| w.iter().zip(v).map(|(w, v)| w * v * v).sum::<f64>();
        let (mp, mq) = (dot(&self.p), dot(&self.q));
        self.spread * (square(&self.p) - mp * mp + square(&self.q) - mq * mq)
            + self.bend * (mp - mq) * (mp - mq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn windows() -> DepthWindows {
        let weights = DepthWeights {
            beta: 3.0,
            gamma: 1.8,
        };
        DepthWindows::new(Some(weights), &[2.0; 6], 8.0).expect("a depth term")
    }

    #[test]
    fn a_session_is_cut_into_days_that_share_their_boundary_energy() {
        let w = windows();
        assert_eq!(w.points(), &[0..4, 3..7]);
        assert_eq!(w.scale(), &[2.0, 2.0]);
    }

    #[test]
    fn the_smooth_depth_is_zero_at_rest_and_within_its_bound_of_the_swing() {
        let w = windows();
        assert!(w.depths(&[0.5; 7]).iter().all(|d| d.abs() < 1e-15));
        let energy = [0.5, 0.9, 0.2, 0.4, 0.4, 0.6, 0.45];
        let depths = w.depths(&energy);
        let bound = 2.0 * DEPTH_SOFTNESS * 4f64.ln();
        for (d, swing) in depths.iter().zip([0.7, 0.2]) {
            assert!(*d <= swing + 1e-12 && *d >= swing - bound, "{d} vs {swing}");
        }
    }

    #[test]
    fn the_gradient_and_the_hessian_match_finite_differences() {
        let w = windows();
        let energy = [0.5, 0.5012, 0.4995, 0.52, 0.515, 0.6, 0.59];
        let (_, gradient) = w.gradient(&energy);
        let curvature = w.curvature(&energy);
        let total = |e: &[f64]| w.gradient(e).0;
        let h = 1e-7;
        for i in 0..energy.len() {
            let mut up = energy;
            up[i] += h;
            let mut down = energy;
            down[i] -= h;
            let numeric = (total(&up) - total(&down)) / (2.0 * h);
            assert!((numeric - gradient[i]).abs() <= 1e-6 * (1.0 + numeric.abs()));
        }
        // vᵀ∇²v along spread directions, by second differences.
        let h = 1e-5;
        for k in 0..20 {
            let v: Vec<f64> = (0..energy.len())
                .map(|i| (((k * 7 + i * 13) % 11) as f64 - 5.0) / 5.0)
                .collect();
            let at = |s: f64| {
                let e: Vec<f64> = energy.iter().zip(&v).map(|(e, v)| e + s * v).collect();
                total(&e)
            };
            let second = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
            let exact: f64 = curvature
                .iter()
                .map(|c| c.quadratic_form(&v[c.points.clone()]))
                .sum();
            assert!(
                (second - exact).abs() <= 1e-4 * exact.abs().max(1.0),
                "{second} vs {exact}"
            );
        }
    }
}
