//! The degradation model's structure: calendar ageing plus cycling wear, each a positive
//! function of the cell's state times a convex function of what the schedule controls.
//!
//! ```text
//! r(x, s, c) = scale · ( r_cal(x, s) + r_cyc(x, c) )
//! r_cal(x, s) = A(age, T) · [ g(s) − (s − s₀) · min(g'(s₀), 0) ] ≥ 0, convex, non-decreasing in s
//! r_cyc(x, c) = B(T, efc) · [ f(c) − f(0) − c · f'(0) ]       ≥ 0, convex in c, r_cyc(x, 0) = 0
//! ```
//!
//! x is the cell's state (age, temperature and, if used, throughput in equivalent full
//! cycles), s the state of charge (s₀ = its value at 0), c the C-rate. A and B are positive
//! and log-additive in their inputs ([`super::scale`]): age carries calendar ageing and
//! throughput carries use (without a throughput input, B reads age and temperature). g and f
//! are input-convex networks: PICNNs ([`super::picnn`]) whose non-convex input is the
//! constant 1, so each is convex in its y, and g ≥ 0 (softplus). A positive factor keeps
//! convexity, so r is convex in (s, c), which are affine in the schedule.
//!
//! Why the calendar correction: capacity data confound the state of charge with use (cells
//! that cycle more also sit lower), and a free g learns that resting empty ages a cell
//! faster. Calendar ageing does not fall with the state of charge in lithium-ion cells
//! (SEI growth speeds up as the anode potential drops), so the part of g's slope at s₀ that
//! is negative is removed: g(s) − (s − s₀)·min(g'(s₀), 0) is convex (g minus an affine
//! term), has slope g'(s) − min(g'(s₀), 0) ≥ 0 for s ≥ s₀ (g' is non-decreasing), and is
//! ≥ g(s₀) > 0 there.
//!
//! Why the tangent: between two reference discharges a cell ends where it began, so the net
//! charge ∫c dt of every interval is the same (zero) and a term a(x)·c in the rate cannot be
//! identified from capacity data. Subtracting f's tangent at c = 0 removes exactly that term:
//! r_cyc has no linear part at c = 0. It stays convex (f is convex, the tangent affine), and a
//! convex function minus its tangent is ≥ 0 with its minimum 0 at the tangent point, so
//! cycling never heals the cell and resting costs calendar ageing only. In the normalised
//! input y = (c − mean)/std the same holds at y₀ = y(c = 0); the slope f'(y₀) is computed
//! by a forward-mode pass made of tensor operations, so training differentiates through it.
//!
//! When the state of charge is not an input, g sees s = 0: r_cal is then A(x)·g(0).
//! The scales' terms, and which of them are monotone, are listed by [`scale_terms`].

use burn::module::Module;
use burn::tensor::{Device, Tensor};

use super::picnn::{Picnn, PicnnConfig};
use super::scale::{AdditiveScale, TermSpec, Trend, additive_scale};
use super::weights::FadeWeights;

/// Architecture of a [`FadeNet`].
#[derive(Debug, Clone, PartialEq)]
pub struct FadeNetConfig {
    /// Number of non-convex inputs x.
    pub n_x: usize,
    /// Layer widths of each convex network; the last is 1.
    pub hidden: Vec<usize>,
    /// Hidden units of each input's term in the scales A and B.
    pub scale_width: usize,
}

/// The terms of the calendar and the cycling scale over x = (age, temperature, efc).
///
/// Calendar ageing decelerates with age as a power law (fade ∝ tᵖ, p ≤ 1: SEI growth slows
/// as the layer thickens) and speeds up with temperature (Arrhenius) in lithium-ion cells;
/// cycle fade grows as a power law of throughput (∝ efcᵖ). Age and throughput enter as
/// ln(1 + v), so those terms are linear with a slope ≤ 0 (the rate's exponent p − 1), and
/// the calendar's temperature term is non-decreasing. The cycling temperature term is free
/// (cycling wear can rise at low and at high temperature).
pub fn scale_terms(n_x: usize) -> ([TermSpec; 2], [TermSpec; 2]) {
    let term = |column, trend| TermSpec { column, trend };
    let calendar = [term(0, Trend::PowerLaw), term(1, Trend::Increasing)];
    let cycling = if n_x > 2 {
        [term(1, Trend::Free), term(2, Trend::PowerLaw)]
    } else {
        [term(0, Trend::Free), term(1, Trend::Free)]
    };
    (calendar, cycling)
}

/// The four parts of the model.
#[derive(Module, Debug)]
pub struct FadeNet {
    calendar_scale: AdditiveScale,
    calendar: Picnn,
    cycling_scale: AdditiveScale,
    cycling: Picnn,
}

/// Normalised inputs of a batch.
#[derive(Debug, Clone)]
pub struct NetInput {
    /// `[batch, n_x]` non-convex inputs.
    pub x: Tensor<2>,
    /// `[batch, 1]` state of charge (zeros when it is not an input).
    pub soc: Tensor<2>,
    /// `[batch, 1]` C-rate.
    pub c: Tensor<2>,
    /// The normalised C-rate of 0.
    pub c_zero: f32,
    /// The normalised state of charge of 0 (0 when soc is not an input).
    pub soc_zero: f32,
}

impl FadeNetConfig {
    pub fn init(&self, device: &Device) -> FadeNet {
        let convex = PicnnConfig {
            n_x: 1,
            hidden: self.hidden.clone(),
        };
        let (calendar_terms, cycling_terms) = scale_terms(self.n_x);
        FadeNet {
            calendar_scale: additive_scale(&calendar_terms, self.scale_width, device),
            calendar: convex.init(device),
            cycling_scale: additive_scale(&cycling_terms, self.scale_width, device),
            cycling: convex.init(device),
        }
    }
}

impl FadeNet {
    /// Calendar and cycling parts, `[batch, 1]` each, both ≥ 0 (before the rate scale).
    pub fn parts(&self, input: &NetInput) -> (Tensor<2>, Tensor<2>) {
        // The convex nets' non-convex input is the constant 1: their x path, gates and
        // y-gates are computed once ([1, ·]) and broadcast over the batch.
        let device = input.x.device();
        let one = Tensor::<2>::ones([1, 1], &device);
        let (_, g_slope) = self
            .calendar
            .forward_with_slope(one.clone(), one.clone() * input.soc_zero);
        let g = self.calendar.forward(one.clone(), input.soc.clone())
            - (input.soc.clone() - input.soc_zero) * g_slope.clamp_max(0.0);
        let calendar = self.calendar_scale.log_scale(input.x.clone()).exp() * g;
        let f = self.cycling.forward(one.clone(), input.c.clone());
        let (f0, slope) = self.cycling.forward_with_slope(one.clone(), one * input.c_zero);
        let shape = f - f0 - (input.c.clone() - input.c_zero) * slope;
        let cycling = self.cycling_scale.log_scale(input.x.clone()).exp() * shape;
        (calendar, cycling)
    }

    /// Projects every W⁽ᶻ⁾ of both convex nets onto the non-negative orthant.
    pub fn clamp_convex_weights(self) -> Self {
        Self {
            calendar: self.calendar.clamp_convex_weights(),
            cycling: self.cycling.clamp_convex_weights(),
            ..self
        }
    }

    /// The weights as plain numbers.
    pub fn weights(&self) -> FadeWeights {
        FadeWeights {
            calendar_scale: self.calendar_scale.weights(),
            calendar: self.calendar.weights(),
            cycling_scale: self.cycling_scale.weights(),
            cycling: self.cycling.weights(),
        }
    }
}
