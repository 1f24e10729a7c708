//! The degradation model's structure: calendar ageing plus cycling wear.
//!
//! ```text
//! r(x, s, c) = scale · ( r_cal(x, s) + r_cyc(x, c) )
//! r_cal(x, s) = A(age, T[, T_history]) · exp(κ·s)            > 0, convex and non-decreasing in s (κ ≥ 0)
//! r_cyc(x, c) = B(efc) · smax_τ( u(c), k·(√(c² + δ²) − δ) )   ≥ 0, convex and even in c, r_cyc(x, 0) = 0
//! u(c)        = a·(√(c² + δ²) − δ) + ½·(f(c) + f(−c)) − f(0)
//! ```
//!
//! smax_τ is the cycling floor ([`super::floor`]): below the C-rate c₀ under which the training
//! cells moved 1 % of their charge, the wear per charge does not keep falling with u but stays
//! near that of c₀ (k = u(c₀)/(√(c₀² + δ²) − δ)). Checkpoints without c₀ (older ones) price u.
//!
//! x is the cell's state (age, temperature and, if used, throughput in equivalent full
//! cycles and the mean temperature lived at so far), s the state of charge, c the C-rate.
//! A and B are positive and log-additive in their inputs ([`super::scale`]): age carries
//! calendar ageing and throughput carries use (without a throughput input, B reads age and
//! temperature through free terms); the history temperature tells a battery that has lost
//! more to a warmer climate, and ages slower now, from one of its age that has not. f is the paper's PICNN
//! ([`super::picnn`]) with the constant 1 as its non-convex input: convex in c. A positive
//! factor keeps convexity, so r is convex in (s, c), which are affine in the schedule.
//!
//! Why exp(κ·s): calendar ageing grows with the state of charge in lithium-ion cells (SEI
//! growth speeds up as the anode potential drops; Arrhenius/Tafel-like), and capacity data
//! alone pin the shape of that growth only weakly: a free convex shape confounds it with use
//! (cells that cycle more also sit lower) and lands on a different steepness from every start.
//! One exponent, κ = softplus(θ) ≥ 0 in the normalised state of charge, keeps the rate convex
//! in s; EV capacity records fix even that one only weakly (training ends near where it
//! starts), so it may be held from storage tests (`soc_slope`, the configuration's
//! `calendar_soc_exponent`).
//!
//! Why the even part ½·(f(c) + f(−c)) − f(0): between two reference discharges a cell ends
//! where it began, so every interval charges as much as it discharges. A term a(x)·c in the
//! rate therefore adds the same (zero) to every interval and cannot be identified, and how
//! the wear splits between charging and discharging is identified only as far as the two
//! directions' C-rates differ from one interval to the next. Left free, a fit puts the wear
//! on fast discharges (the drives) and prices slow discharging and all charging at a fraction
//! of the real cost; a schedule then cycles slowly, as if for free. The even part of f keeps
//! what the capacities can tell (the growth of wear with the rate) and drops the split that
//! they cannot. It is convex (a mean of two convex functions of affine maps of c), its slope
//! at c = 0 is zero (it is even), so minus f(0) it is ≥ 0 with its minimum 0 at c = 0:
//! cycling never heals the cell and resting costs calendar ageing only. In the normalised
//! input y = (c − mean)/std, −c is the mirror 2·y₀ − y of y about y₀ = y(c = 0).
//!
//! With a flat rate law (`flat_rate_law`, from cycle tests over C-rates whose wear per EFC
//! does not grow with the rate, [`crate::training::rate_law`]) the PICNN's last layer is held
//! independent of c ([`Picnn::without_rate_shape`]), so its even part is exactly 0 and the
//! throughput term below carries the rate terms' cycling: EV capacity records cannot tell a
//! growth with the rate from one with the depth (the days that cycle deeper run their V2G
//! steps faster), and a free PICNN takes up a rate dependence the cell need not have.
//!
//! Why the throughput term a·(√(c² + δ²) − δ), a ≥ 0, δ = [`THROUGHPUT_SMOOTHING`]: cycle fade
//! grows with charge throughput ∫|c| dt whatever the rate, so wear per kWh must not vanish at
//! low C-rates. The even PICNN part alone is flat at c = 0 (zero slope) and makes slow
//! cycling look free; |c|, smoothed over δ so that the gradient stays continuous, restores
//! the throughput law. It is even and convex too.
//!
//! Why a window term: cycle fade grows with the depth of the cycles, not only with the
//! charge moved and the rate. With `depth` among the inputs each 24-h window of use adds
//!
//! ```text
//! w(x, Θ, D) = B(efc) · β · ((Θ + κ·D + ε)^γ − ε^γ)      β, κ > 0, γ ≥ 1, ε = DEPTH_SMOOTHING
//! ```
//!
//! with Θ = ∫|c| dt the charge the window moved and D = max s − min s its swing of the state
//! of charge ([`crate::data::windows`]). γ and κ are trained, or held from a cell's
//! cycle-ageing tests ([`DepthLaw`]); so may be B's exponent in throughput. Θ is linear and
//! D convex in the schedule (a max minus a min of affine maps), (u + ε)^γ is convex and
//! non-decreasing for u ≥ 0, so w is convex in the schedule; it is 0 for a window at rest.
//!
//! Why this form: in lithium-ion cell models wear per equivalent full cycle grows with the
//! depth of the cycles (≈ Θ·g(D), g increasing: the generator of the shipped cells has
//! g ∝ (0.01 + D)^1.43, so wear per cycle grows 27-fold from a depth of 0.05 to 0.6 at any
//! rate). That product is not convex in (Θ, D) (no Θᵃ·Dᵇ with a, b > 0 is), so no convex
//! schedule problem can carry it; (Θ + κ·D)^γ is the convex form that scales like it along
//! every single excursion (Θ = D when charging only, 2·D for a cycle down and back, with
//! κ ≈ 3.6 and γ ≈ 2.4 both ratios match). Fitted by least squares to that generator's daily
//! wear over 1 564 EV days it is within 1.2 % (median; 3.6 % at the 90th percentile), where
//! wear linear in Θ plus a power of D is 18 % off (148 % at the 90th percentile): a cost
//! linear in Θ prices a shallow cycle like a deep one. Without a window term, the rate terms
//! above carry all cycling wear.
//!
//! The scales' terms, and why they are power laws and exponentials, are listed by
//! [`scale_terms`].

/// δ of the smoothed throughput term, 1/h: below it, |c| is rounded off quadratically.
pub const THROUGHPUT_SMOOTHING: f64 = 0.02;

/// ε of the window term, per unit of charge: keeps its curvature finite at u = 0 (for
/// γ < 2) and gives the smallest swings a slope γ·ε^(γ−1) > 0.
pub const DEPTH_SMOOTHING: f64 = 0.01;

/// β's unit: a window's wear is β·((u + ε)^γ − ε^γ) hours of the cycling scale B, and
/// β = DEPTH_HOURS·exp(θ) starts at one day's worth.
pub const DEPTH_HOURS: f64 = 24.0;

use burn::module::{Module, Param};
use burn::nn::Initializer;
use burn::tensor::activation::softplus;
use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::fade::{TensorReadError, scalar};
use super::floor::{FLOOR_SOFTNESS, hinge as hinge_at};
use super::normalization::FloorRate;
use super::picnn::{Picnn, PicnnConfig};
use super::precision::in_f64;
use super::rows::over_rows;
use super::scale::{AdditiveScale, TermSpec, Trend, additive_scale};
use super::weights::{DepthWeights, FadeWeights};

/// Architecture of a [`FadeNet`].
#[derive(Debug, Clone, PartialEq)]
pub struct FadeNetConfig {
    /// Number of non-convex inputs x.
    pub n_x: usize,
    /// Layer widths of each convex network; the last is 1.
    pub hidden: Vec<usize>,
    /// Hidden units of each input's term in the scales A and B.
    pub scale_width: usize,
    /// Whether the state of charge is an input (the calendar exponent κ).
    pub soc: bool,
    /// Whether x's last column is the history temperature, a term of the calendar scale
    /// with a slope ≤ 0 (only with a throughput input).
    pub history: bool,
    /// Whether each window's charge moved and depth add wear (β, γ, κ).
    pub depth: bool,
    /// γ and κ held at these values instead of trained (only with `depth`).
    pub depth_law: Option<DepthLaw>,
    /// The cycling scale's slope in normalised ln(1 + efc), held instead of trained.
    pub cycling_slope: Option<f64>,
    /// The cycling scale's slope in normalised temperature, held (only with a throughput
    /// input); None: the cycling scale has no temperature term.
    pub cycling_temperature_slope: Option<f64>,
    /// The calendar scale's slope in normalised ln(1 + age), held instead of trained.
    pub calendar_age_slope: Option<f64>,
    /// The calendar scale's slope in normalised temperature, held instead of trained.
    pub calendar_temperature_slope: Option<f64>,
    /// κ > 0 of the calendar rate's exp(κ·s) in the normalised state of charge, held
    /// instead of trained (only with `soc`).
    pub soc_slope: Option<f64>,
    /// The PICNN's rate shape held at zero: the wear per charge moved does not grow with the
    /// C-rate (a flat rate law, from cycle tests over C-rates).
    pub flat_rate_law: bool,
}

/// The window term's depth law held from outside the capacity data: γ, the growth of a
/// cycle's wear with its depth (one cycle down by D and back wears ∝ ((2 + κ)·D + ε)^γ,
/// ∝ D^(γ − 1) per equivalent full cycle, ε aside), and κ, the weight of the depth
/// beside the charge moved (it sets what charging alone costs against a cycle).
///
/// Why: capacity records of EV use tell the depth of the days' cycling apart from their
/// charge moved and rate only weakly (README, "The window term"); a cell's cycle-ageing
/// tests over depths of discharge fix it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthLaw {
    /// γ ≥ 1.
    pub exponent: f64,
    /// κ > 0.
    pub depth_weight: f64,
}

/// The terms of the calendar and the cycling scale over x = (age, temperature, efc).
///
/// Calendar ageing decelerates with age as a power law (fade ∝ tᵖ, p ≤ 1: SEI growth slows
/// as the layer thickens) and speeds up exponentially with temperature (Arrhenius) in
/// lithium-ion cells; cycle fade grows as a power law of throughput (∝ efcᵖ). Age and
/// throughput enter as ln(1 + v), so those terms are linear with a slope ≤ 0 (the rate's
/// exponent p − 1), and temperature enters linearly with a slope ≥ 0, which keeps growing
/// beyond the training range instead of saturating. Each slope may be held from the cell's
/// tests instead of trained (storage tests' p − 1 for age, cycle tests' for throughput):
/// two years of records, in which age, throughput and the seasons grow together, fix the
/// exponents only loosely, and an old car's price follows them.
///
/// With a throughput input these are the only terms: A = exp(b + p·ln(1 + age) + q·T),
/// B = exp(b′ + p′·ln(1 + efc)), and B·e^(c·T) with `cycling_temperature` (c held, from cycle
/// tests at several temperatures: a trained c is not identified, below). Within an EV cell age and throughput grow together, so
/// free shapes in them (a tanh term on temperature in A, one on temperature beside the
/// throughput power law in B) are only weakly identified: they landed on fits of R² 0.96 to
/// 0.98 on the held-out cell depending on the initial weights, and gave cycling wear a
/// seven-fold decline from 5 to 35 °C that the generating cell model does not have. Without
/// a throughput input (the paper's setup) B keeps free terms in age and temperature, its
/// only view of use.
///
/// With the history temperature (x's last column, [`crate::data::history`]) A gains
/// e^(h·T_history), h ≤ 0: of two cells of one age at one temperature now, the one that
/// lived warmer has lost more and ages slower (calendar ageing slows with its loss so far).
pub fn scale_terms(
    n_x: usize,
    cycling_temperature: bool,
    history: bool,
) -> (Vec<TermSpec>, Vec<TermSpec>) {
    let term = |column, trend| TermSpec { column, trend };
    let mut calendar = vec![term(0, Trend::PowerLaw), term(1, Trend::LinearIncreasing)];
    if history {
        calendar.push(term(n_x - 1, Trend::LinearDecreasing));
    }
    let cycling = if n_x > 2 {
        let mut terms = vec![term(2, Trend::PowerLaw)];
        if cycling_temperature {
            // Held, so its sign is the tests' (the trend only sets a trained slope's sign).
            terms.push(term(1, Trend::LinearIncreasing));
        }
        terms
    } else {
        vec![term(0, Trend::Free), term(1, Trend::Free)]
    };
    (calendar, cycling)
}

/// θ_β of the window term's first step: β = DEPTH_HOURS·e⁻⁴ ≈ 0.44 h. From θ_β = 0
/// (β = 24 h) the first epochs put the wear of the whole fit on the reference days' full
/// cycles and training stalls: 5.0e-3 training loss against 6.6e-4 on the default data.
const DEPTH_START: f32 = -4.0;

/// The initial (θ_β, θ_γ, θ_κ): β ≈ 0.44 h and, unless the law is held, γ = 1 + ln 2, κ = 1.
fn depth_start(law: Option<DepthLaw>, device: &Device) -> Param<Tensor<1>> {
    let (theta_gamma, theta_kappa) = law.map_or((0.0, 0.0), |law| {
        // γ = 1 + softplus(θ).
        let theta_gamma = inverse_softplus(law.exponent - 1.0);
        (theta_gamma as f32, law.depth_weight.ln() as f32)
    });
    let start = TensorData::new(vec![DEPTH_START, theta_gamma, theta_kappa], [3]);
    Param::from_tensor(Tensor::from_data(start, device))
}

/// The θ with softplus(θ) = y > 0: ln(e^y − 1).
fn inverse_softplus(y: f64) -> f64 {
    y.exp_m1().ln()
}

/// θ of κ = softplus(θ): 0 (κ = ln 2) unless κ is held.
fn soc_start(held: Option<f64>, device: &Device) -> Param<Tensor<1>> {
    let theta = held.map_or(0.0, inverse_softplus);
    Param::from_tensor(Tensor::from_data(
        TensorData::new(vec![theta as f32], [1]),
        device,
    ))
}

/// The parts of the model.
#[derive(Module, Debug)]
pub struct FadeNet {
    calendar_scale: AdditiveScale,
    /// θ of κ = softplus(θ), present when the state of charge is an input.
    soc_exponent: Option<Param<Tensor<1>>>,
    /// Whether κ is held (`calendar_soc_exponent` in the configuration): no gradient reaches it.
    soc_exponent_held: bool,
    cycling_scale: AdditiveScale,
    /// θ of a = softplus(θ), the wear per unit of |c|.
    throughput: Param<Tensor<1>>,
    cycling: Picnn,
    /// Whether the PICNN's rate shape is held at zero ([`Picnn::without_rate_shape`]).
    flat_rate_law: bool,
    /// (θ_β, θ_γ, θ_κ) of β = DEPTH_HOURS·exp(θ_β), γ = 1 + softplus(θ_γ) and κ = exp(θ_κ),
    /// present when the depth of cycling is an input.
    depth: Option<Param<Tensor<1>>>,
    /// Whether θ_γ and θ_κ are held ([`DepthLaw`]): no gradient reaches them.
    depth_law_held: bool,
}

/// Normalised inputs of a batch.
#[derive(Debug, Clone)]
pub struct NetInput {
    /// `[batch, n_x]` non-convex inputs.
    pub x: Tensor<2>,
    /// `[batch, 1]` state of charge (zeros when it is not an input).
    pub soc: Tensor<2>,
    /// `[batch, 1]` C-rate, normalised.
    pub c: Tensor<2>,
    /// `[batch, 1]` C-rate in 1/h.
    pub c_raw: Tensor<2>,
    /// The batch's C-rates without repeats, where the cycling part is evaluated.
    pub rates: DistinctRates,
    /// The normalised C-rate of 0.
    pub c_zero: f64,
    /// The cycling floor's C-rate c₀ (None: no floor).
    pub floor: Option<FloorRate>,
}

/// The distinct C-rates of a batch and each row's place among them. The cycling shape depends
/// on the C-rate alone, so it is evaluated once per distinct value and gathered for the rows:
/// a lab cell's table of 15 000 rows has fewer than a hundred distinct C-rates (its steps run
/// at a few fixed currents), an EV cell's about half as many as rows.
#[derive(Debug, Clone)]
pub struct DistinctRates {
    /// `[n, 1]` normalised C-rates.
    pub c: Tensor<2>,
    /// `[n, 1]` the same in 1/h.
    pub c_raw: Tensor<2>,
    /// `[batch, 1]` each row's index into `c` (a gather index: unlike a select, whose
    /// backend copies row by row, it reads and, backwards, adds in one pass, in the same order).
    pub index: Tensor<2, Int>,
}

impl FadeNetConfig {
    pub fn init(&self, device: &Device) -> FadeNet {
        let convex = PicnnConfig {
            n_x: 1,
            hidden: self.hidden.clone(),
        };
        let (calendar_terms, cycling_terms) = scale_terms(
            self.n_x,
            self.cycling_temperature_slope.is_some(),
            self.history,
        );
        // The held slopes in the order of each scale's linear terms: calendar age, then
        // temperature; cycling throughput (with a throughput input), then temperature.
        let mut calendar_slopes = vec![self.calendar_age_slope, self.calendar_temperature_slope];
        if self.history {
            calendar_slopes.push(None);
        }
        let cycling_slopes = if self.n_x > 2 {
            vec![self.cycling_slope, self.cycling_temperature_slope]
        } else {
            vec![]
        };
        FadeNet {
            calendar_scale: additive_scale(&calendar_terms, self.scale_width, device)
                .with_held_slopes(calendar_slopes),
            soc_exponent: self.soc.then(|| soc_start(self.soc_slope, device)),
            soc_exponent_held: self.soc_slope.is_some(),
            cycling_scale: additive_scale(&cycling_terms, self.scale_width, device)
                .with_held_slopes(cycling_slopes),
            throughput: Initializer::Zeros.init_with([1], Some(1), Some(1), device),
            cycling: if self.flat_rate_law {
                convex.init(device).without_rate_shape()
            } else {
                convex.init(device)
            },
            flat_rate_law: self.flat_rate_law,
            depth: self.depth.then(|| depth_start(self.depth_law, device)),
            depth_law_held: self.depth_law.is_some(),
        }
    }
}

/// log A(x) and log B(x) of a batch, `[batch, 1]` each: they depend on the cell's state only,
/// so a schedule computes them once per session.
#[derive(Debug, Clone)]
pub struct StateScales {
    log_calendar: Tensor<2>,
    log_cycling: Tensor<2>,
}

impl FadeNet {
    /// The state-dependent factors at normalised x `[batch, n_x]`.
    pub fn state_scales(&self, x: Tensor<2>) -> StateScales {
        StateScales {
            log_calendar: self.calendar_scale.log_scale(x.clone()),
            log_cycling: self.cycling_scale.log_scale(x),
        }
    }

    /// Calendar and cycling parts, `[batch, 1]` each, both ≥ 0 (before the rate scale).
    pub fn parts(&self, input: &NetInput) -> (Tensor<2>, Tensor<2>) {
        self.parts_at(&self.state_scales(input.x.clone()), input)
    }

    /// [`Self::parts`] with the state-dependent factors given (`input.x` is not read).
    pub fn parts_at(&self, scales: &StateScales, input: &NetInput) -> (Tensor<2>, Tensor<2>) {
        // The convex nets' non-convex input is the constant 1: their x path, gates and
        // y-gates are computed once ([1, ·]) and broadcast over the batch.
        let one = Tensor::<2>::ones([1, 1], (&input.c.device(), input.c.dtype()));
        let mut log_calendar = scales.log_calendar.clone();
        if let Some(theta) = &self.soc_exponent {
            let theta = if self.soc_exponent_held {
                theta.val().detach()
            } else {
                theta.val()
            };
            let kappa = softplus(theta, 1.0).reshape([1, 1]);
            let rows = input.soc.dims()[0];
            log_calendar = log_calendar + input.soc.clone() * over_rows(kappa, rows);
        }
        let calendar = log_calendar.exp();
        // Both directions of every distinct C-rate in one pass: [c; mirror of c] ([2n, 1]).
        let rates = &input.rates;
        let n = rates.c.dims()[0];
        let mirrored = rates.c.clone().neg() + 2.0 * input.c_zero;
        let both = self
            .cycling
            .forward(one.clone(), Tensor::cat(vec![rates.c.clone(), mirrored], 0));
        let even = (both.clone().narrow(0, 0, n) + both.narrow(0, n, n)) * 0.5;
        let f0 = self
            .cycling
            .forward(one.clone(), one.clone() * input.c_zero);
        let a = softplus(self.throughput.val(), 1.0).reshape([1, 1]);
        let delta = THROUGHPUT_SMOOTHING;
        let hinge = (rates.c_raw.clone().powi_scalar(2) + delta * delta).sqrt() - delta;
        let mut shape = even - over_rows(f0.clone(), n) + hinge.clone() * over_rows(a.clone(), n);
        if let Some(floor) = input.floor {
            // u(c₀) from the same network, then smax_τ(u, k·h) ([`super::floor`]).
            let at = |y: f64| self.cycling.forward(one.clone(), one.clone() * y);
            let h0 = hinge_at(floor.c_rate);
            let u0 = (at(floor.y) + at(2.0 * input.c_zero - floor.y)) * 0.5 - f0 + a * h0;
            let chord = hinge * over_rows(u0.clone() / h0, n);
            let tau = over_rows(u0 * FLOOR_SOFTNESS, n);
            let gap = (shape.clone() - chord.clone()).abs();
            let soft = (gap.clone().neg() / tau.clone()).exp().log1p() - std::f64::consts::LN_2;
            shape = (shape + chord + gap) * 0.5 + soft * tau;
        }
        let cycling = scales.log_cycling.clone().exp() * shape.gather(0, rates.index.clone());
        (calendar, cycling)
    }

    /// Whether the model has a window term.
    pub fn has_window_term(&self) -> bool {
        self.depth.is_some()
    }

    /// The window wear w(x, Θ, D) (before the rate scale), `[windows, 1]`, from the
    /// windows' normalised x `[windows, n_x]`, depths D and charge moved Θ `[windows, 1]`;
    /// None without a window term.
    pub fn window_wear(
        &self,
        x: Tensor<2>,
        depth: Tensor<2>,
        moved: Tensor<2>,
    ) -> Option<Tensor<2>> {
        let theta = self.depth.as_ref()?.val();
        let windows = depth.dims()[0];
        let beta = (theta.clone().narrow(0, 0, 1).exp() * DEPTH_HOURS).reshape([1, 1]);
        let mut law = theta.narrow(0, 1, 2);
        if self.depth_law_held {
            law = law.detach();
        }
        let gamma = (softplus(law.clone().narrow(0, 0, 1), 1.0) + 1.0).reshape([1, 1]);
        let kappa = law.narrow(0, 1, 1).exp().reshape([1, 1]);
        let eps = DEPTH_SMOOTHING;
        let u = moved + depth * over_rows(kappa, windows) + eps;
        // (u + ε)^γ − ε^γ as exp(γ·ln(u + ε)) − exp(γ·ln ε): differentiable in γ.
        let swing = (u.log() * over_rows(gamma.clone(), windows)).exp()
            - over_rows((gamma * eps.ln()).exp(), windows);
        Some(self.cycling_scale.log_scale(x).exp() * swing * over_rows(beta, windows))
    }

    /// Projects every W⁽ᶻ⁾ of the cycling PICNN onto the non-negative orthant and, with a
    /// flat rate law, its rate shape back to zero.
    pub fn clamp_convex_weights(self) -> Self {
        let cycling = self.cycling.clamp_convex_weights();
        Self {
            cycling: if self.flat_rate_law {
                cycling.without_rate_shape()
            } else {
                cycling
            },
            ..self
        }
    }

    /// The weights as plain numbers, without the cycling floor ([`super::FadeModel::weights`]
    /// adds it); the values derived from parameters (softplus(θ) and
    /// the like) are computed in f64, so the f64 evaluator and burn's f64 reference path
    /// evaluate the same function.
    pub fn weights(&self) -> Result<FadeWeights, TensorReadError> {
        let net = in_f64(self.clone());
        let positive = |theta: &Param<Tensor<1>>| scalar(softplus(theta.val(), 1.0));
        Ok(FadeWeights {
            calendar_scale: net.calendar_scale.weights()?,
            soc_exponent: net.soc_exponent.as_ref().map(positive).transpose()?,
            cycling_scale: net.cycling_scale.weights()?,
            throughput: positive(&net.throughput)?,
            cycling: net.cycling.weights()?,
            depth: net
                .depth
                .as_ref()
                .map(|theta| -> Result<DepthWeights, TensorReadError> {
                    let theta = super::fade::values(theta.val())?;
                    Ok(DepthWeights {
                        beta: DEPTH_HOURS * theta[0].exp(),
                        gamma: 1.0 + super::weights::softplus(theta[1]),
                        kappa: theta[2].exp(),
                    })
                })
                .transpose()?,
            // c₀ lives in the normalisation: FadeModel::weights adds the floor.
            floor: None,
        })
    }
}
