//! The schedule problem solved exactly as an exponential-cone program (clarabel).
//!
//! For a fixed x per interval the model is A(x)·exp(κ·sₜ) + B(x)·[½·(f(cₜ) + f(−cₜ)) − f(0)] with
//! constant positive factors A, B, the state of charge sₜ = (eₜ₋₁ + eₜ)/2 and the PICNN f of
//! the cell's C-rate cₜ = (k⁺·P⁺ₜ − k⁻·P⁻ₜ)/dt. The calendar part is one exponential cone per interval,
//! (log A + κ·sₜ, 1, t) ∈ K_exp. f is a composition in its y of softplus units whose
//! z-inputs enter with non-negative weights W⁽ᶻ⁾ times non-negative gates relu(·), so
//! with epigraph variables sⱼ ≥ softplus(preⱼ) per unit and interval, J becomes linear and
//! the problem convex:
//!
//! ```text
//! softplus(a) ≤ s  ⇔  e^{a−s} + e^{−s} ≤ 1
//!                  ⇔  (a − s, 1, v) ∈ K_exp,  (−s, 1, 1 − v) ∈ K_exp
//! ```
//!
//! with K_exp = {(x, y, z) : y·e^{x/y} ≤ z}. preⱼ = Σₘ W⁽ᶻ⁾ₘⱼ·gateₘ·s_{prev,m} + aⱼ·Pₜ + bⱼ
//! is affine in the variables (the x path, the gates and the y scaling are constants of the
//! interval, and y is affine in P⁺, P⁻ or e). The even part takes two copies of f per
//! interval, one at y and one at its mirror 2y₀ − y (the C-rate −cₜ), each at half the
//! weight; B·f(y₀) is a constant computed in f64 from the weights, so the program stays
//! exact. Minimising
//! ρ·dt·Σ(α⁺ₜ·P⁺ₜ − α⁻ₜ·P⁻ₜ) + (1−ρ)·γ·capacity·dt·scale·Σₜ (Aₜ·s_cal,t + Bₜ·(s⁺_cyc,t + s⁻_cyc,t)/2 − Bₜ·f(y₀)) pushes every s onto
//! its softplus, since each output is non-decreasing in every s. clarabel returns the primal
//! objective and a dual bound (both shifted by J's constant part): their gap certifies
//! global optimality. A network with a negative W⁽ᶻ⁾ is refused: the program would bound a
//! different, relaxed problem.
//!
//! The cycling floor ([`crate::model::floor`]) bounds each interval's shape by
//! g ≥ τ·ln(e^{u/τ} + e^{v/τ}), u the bracket above (its nets' outputs and the throughput
//! epigraph w ≥ √(c² + δ²) enter affinely) and v = k·(w − δ) the chord:
//!
//! ```text
//! (u − g, τ, p_u) ∈ K_exp,  (v − g, τ, p_v) ∈ K_exp,  p_u + p_v ≤ τ
//! ```
//!
//! and B·(g − τ·ln 2) in the objective; g is non-decreasing in u and v, which are
//! non-decreasing in every epigraph variable, so the optimum is tight again.
//!
//! A window term ([`super::depth`]) adds per 24-h window of N energies eᵢ the smooth extremes
//! as epigraphs, hi ≥ max_τ(e) and lo ≤ min_τ(e), and the power of u = Θ + κ·(hi − lo),
//! Θ = Σₜ (k⁺·P⁺ₜ + k⁻·P⁻ₜ) the charge it moves:
//!
//! ```text
//! Σᵢ exp((eᵢ − hi)/τ) ≤ N:  (eᵢ − hi, τ, uᵢ) ∈ K_exp,  Σᵢ uᵢ ≤ N·τ       (and lo alike)
//! t ≥ (u + ε)^γ:             (t, 1, Θ + κ·(hi − lo) + ε) ∈ K_pow(1/γ)
//! ```
//!
//! with K_pow(α) = {(x, y, z) : x^α·y^(1−α) ≥ |z|}, and w_D·B_w·β·t in the objective. The
//! cost grows with hi − lo, so the optimum puts hi and lo on the extremes: exact again. The
//! perspective form (x, τ, u) keeps the cones' entries of the order of the energies: with
//! ((eᵢ − hi)/τ, 1, u) clarabel stalls (InsufficientProgress on the default session).

#![allow(non_snake_case)] // P, q, A, b: the names of clarabel's problem data

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::Serialize;

use super::conditioned::Conditioned;
use super::depth::{DEPTH_SOFTNESS, DepthWindows};
use super::feasible::Bounds;
use super::omega::{Columns, Rows, bound_rows};
use super::session::Session;
use crate::model::evaluator::{CellState, RateEvaluator};
use crate::model::fade_net::DEPTH_SMOOTHING;
use crate::model::weights::PicnnWeights;
use crate::model::{FadeModel, FadeNet};

/// Why the cone program gave no certificate; clarabel's status is kept as data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConicError {
    #[error(transparent)]
    NotConvex(#[from] NotConvex),
    #[error(transparent)]
    Weights(#[from] crate::model::fade::TensorReadError),
    #[error("clarabel rejected the cone program: {0}")]
    Setup(String),
    #[error("the exponential-cone program ended with clarabel status {status:?}")]
    Failed { status: SolverStatus },
}

/// The cone rows of one window's term: its energies (a variable, or the constant e₀), its
/// intervals, the epigraph variables and the cost of t.
struct DepthCones {
    energies: Vec<Affine>,
    intervals: std::ops::Range<usize>,
    high: usize,
    low: usize,
    /// (uᵢ, vᵢ) per energy.
    weights: Vec<(usize, usize)>,
    power: usize,
    gamma: f64,
}

/// The cone rows of one interval's cycling floor: the bound g ≥ smax_τ(u, v) + τ·ln 2 of the
/// shape u and the chord v, with the exponential cones' third entries (p_u, p_v).
struct FloorCones {
    shape: Affine,
    chord: Affine,
    bound: usize,
    weights: (usize, usize),
    softness: f64,
}

/// The conic solve: a schedule, its certificate and clarabel's account of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConicResult {
    /// The schedule x = (P⁺, P⁻), kW.
    pub schedule: Vec<f64>,
    /// Primal objective J, €: the program's cost, whose epigraph variables may be slack.
    pub objective_eur: f64,
    /// J of `schedule` itself (the f64 evaluator), €: at most `objective_eur`.
    pub schedule_objective_eur: f64,
    /// Dual objective: a lower bound on J over Ω, €.
    pub lower_bound_eur: f64,
    /// The certified gap of `schedule`: (J(schedule) − dual)/max(|J|, ρ·|θ1| + (1 − ρ)·|θ2|),
    /// θ1 and θ2 of the schedule, the scale of every comparison of J (where V2G revenue
    /// cancels wear, |J| alone is near 0 and would ask for digits J does not have). J of
    /// the schedule rather than the primal objective: clarabel's `AlmostSolved` can leave
    /// the epigraphs up to 2e-6 of J above the schedule's own cost (1000-session fleet bench).
    pub gap_rel: f64,
    #[serde(serialize_with = "status_name")]
    pub status: SolverStatus,
    pub iterations: u32,
    pub solve_ms: f64,
    /// Size of the cone program.
    pub variables: usize,
    pub exponential_cones: usize,
}

fn status_name<S: serde::Serializer>(status: &SolverStatus, out: S) -> Result<S::Ok, S::Error> {
    out.serialize_str(&format!("{status:?}"))
}

/// An affine expression Σ coefficient·variable + constant.
#[derive(Debug, Clone, Default)]
struct Affine {
    terms: Vec<(usize, f64)>,
    constant: f64,
}

fn relu(v: f64) -> f64 {
    v.max(0.0)
}

/// The exponential-cone rows of the program under construction: one (pre, s, v) per
/// softplus unit; `next` is the next free variable.
struct Epigraphs {
    /// (pre, s, v) per unit: s ≥ softplus(pre) as (pre − s, 1, v), (−s, 1, 1 − v) ∈ K_exp.
    units: Vec<(Affine, usize, usize)>,
    next: usize,
}

impl Epigraphs {
    /// Adds the epigraph of one PICNN at the fixed normalised `x`, with its convex input the
    /// affine expression `y`; returns the variable that bounds the network's output.
    fn network(&mut self, weights: &PicnnWeights, x: &[f64], y: &Affine) -> usize {
        let mut u_path = x.to_vec();
        let mut previous: Vec<usize> = Vec::new();
        for (i, layer) in weights.layers.iter().enumerate() {
            let y_gate = layer.y_gate.apply(&u_path)[0];
            let u_term = layer.u.apply(&u_path);
            let gate: Vec<f64> = layer
                .gate
                .as_ref()
                .map(|g| g.apply(&u_path).into_iter().map(relu).collect())
                .unwrap_or_default();
            let mut units = Vec::with_capacity(layer.u.d_out);
            for (j, &u_j) in u_term.iter().enumerate() {
                let a = layer.y.weight[j] * y_gate; // W⁽ʸ⁾ is [1][d_out]
                let mut terms: Vec<(usize, f64)> =
                    y.terms.iter().map(|&(v, c)| (v, a * c)).collect();
                if let Some(wz) = &layer.z {
                    for (m, &s_prev) in previous.iter().enumerate() {
                        let c = wz.weight[m * wz.d_out + j] * gate[m];
                        if c != 0.0 {
                            terms.push((s_prev, c));
                        }
                    }
                }
                let pre = Affine {
                    terms,
                    constant: u_j + a * y.constant,
                };
                let (sv, v) = (self.next, self.next + 1);
                self.next += 2;
                self.units.push((pre, sv, v));
                units.push(sv);
            }
            previous = units;
            if let Some(step) = weights.x_path.get(i) {
                u_path = step.apply(&u_path).into_iter().map(f64::tanh).collect();
            }
        }
        previous[0]
    }
}

/// The program refuses a network that is not convex in its y input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the checkpoint's network has a negative W(z) entry ({min_weight:e}): it is not convex, so no cone program can certify it; train it again"
)]
pub struct NotConvex {
    pub min_weight: f64,
}

/// Builds and solves the cone program of `session` with `model`.
pub fn solve(model: &FadeModel<FadeNet>, session: &Session) -> Result<ConicResult, ConicError> {
    let clock = Instant::now();
    let evaluator = RateEvaluator::new(model)?;
    let min_weight = evaluator.weights.min_convex_weight();
    if min_weight < 0.0 {
        return Err(NotConvex { min_weight }.into());
    }
    // The state of health as the scheduler prices it (given, or the model's estimate).
    let (session, _) = super::health::resolve(&evaluator, session);
    let session = &session;
    let weights = &evaluator.weights;
    let norm = &model.norm;
    let s = &session.file;
    let bounds = Bounds::of(session);
    let steps = session.steps;
    let (c_mean, c_std) = (norm.c_rate.mean, norm.c_rate.std);
    // y = (c − mean)/std with the C-rate c = h·(k⁺·P⁺ − k⁻·P⁻)/dt (h the state of health):
    // y − y₀ = dy⁺·P⁺ − dy⁻·P⁻.
    let y0 = -c_mean / c_std;
    let (dy_plus, dy_minus) = (
        bounds.charge_moved() / (s.dt_h * c_std),
        bounds.discharge_moved() / (s.dt_h * c_std),
    );
    // € per unit of network output in one interval.
    let price = (1.0 - s.rho) * session.fade_price_eur() * s.dt_h * norm.rate_scale_per_h;

    // Variables: P⁺ (T), P⁻ (T), e (T), then (s, v) per unit and interval.
    let columns = Columns { steps };
    let e = |t: usize| columns.energy(t);
    let mut epigraphs = Epigraphs {
        units: Vec::new(),
        next: columns.len(),
    };
    let mut outputs = Vec::with_capacity(2 * steps);
    // J's constant part.
    let mut constant = 0.0;
    let f0 = weights.cycling.forward(&[1.0], y0);
    let kappa = weights.soc_exponent.unwrap_or(0.0);
    // Throughput epigraphs: (w, cₜ, δ) ∈ SOC, i.e. w ≥ √(c² + δ²), with w's cost.
    let delta = crate::model::fade_net::THROUGHPUT_SMOOTHING;
    let mut throughput_cones: Vec<(usize, usize, f64)> = Vec::new();
    // Floor epigraphs: g ≥ τ·ln(e^{u/τ} + e^{v/τ}) per interval.
    let mut floor_cones: Vec<FloorCones> = Vec::new();
    // Calendar epigraphs: (log A + κ·y_soc, 1, t_cal) ∈ K_exp, with t_cal's cost.
    let mut calendar_cones: Vec<(Affine, usize, f64)> = Vec::new();
    // B(xₜ) per interval, read again by the window term.
    let mut cycling_scale = Vec::with_capacity(steps);
    for t in 0..steps {
        let x = evaluator.x(&CellState {
            age_days: s.age_days,
            temperature_c: session.temperature_c[t],
            efc: s.efc.unwrap_or(0.0),
            history_temperature_c: Some(session.history_temperature_c()),
        });
        // Calendar part: A(x)·exp(κ·y), y = (sₜ − mean)/std, sₜ = (eₜ₋₁ + eₜ)/2, e₋₁ = e₀.
        let soc_y = match &norm.soc {
            Some(a) => {
                let half = 0.5 / a.std;
                let mut y = Affine {
                    terms: vec![(e(t), half)],
                    constant: -a.mean / a.std,
                };
                if t == 0 {
                    y.constant += half * s.e0;
                } else {
                    y.terms.push((e(t - 1), half));
                }
                y
            }
            None => Affine::default(),
        };
        let log_a = weights.calendar_scale.log_scale(&x);
        if norm.soc.is_some() {
            let exponent = Affine {
                terms: soc_y.terms.iter().map(|&(v, c)| (v, kappa * c)).collect(),
                constant: log_a + kappa * soc_y.constant,
            };
            let t_cal = epigraphs.next;
            epigraphs.next += 1;
            calendar_cones.push((exponent, t_cal, price));
        } else {
            constant += price * log_a.exp();
        }
        // Cycling part: B(x)·[a·(w − δ) + ½·(f(y) + f(2y₀ − y)) − f(y₀)], under the floor
        // B(x)·smax_τ(that bracket, k·(w − δ)).
        let b = weights.cycling_scale.log_scale(&x).exp();
        cycling_scale.push(b);
        let nets = [1.0, -1.0].map(|sign| {
            let c_y = Affine {
                terms: vec![
                    (columns.plus(t), sign * dy_plus),
                    (columns.minus(t), -sign * dy_minus),
                ],
                constant: y0,
            };
            epigraphs.network(&weights.cycling, &[1.0], &c_y)
        });
        let throughput = (weights.throughput > 0.0 || weights.floor.is_some()).then(|| {
            let w = epigraphs.next;
            epigraphs.next += 1;
            w
        });
        match (weights.floor, throughput) {
            (Some(floor), Some(w)) => {
                let a = weights.throughput;
                let (g, p_shape, p_chord) =
                    (epigraphs.next, epigraphs.next + 1, epigraphs.next + 2);
                epigraphs.next += 3;
                throughput_cones.push((w, t, 0.0));
                floor_cones.push(FloorCones {
                    shape: Affine {
                        terms: vec![(nets[0], 0.5), (nets[1], 0.5), (w, a)],
                        constant: -f0 - a * delta,
                    },
                    chord: Affine {
                        terms: vec![(w, floor.slope)],
                        constant: -floor.slope * delta,
                    },
                    bound: g,
                    weights: (p_shape, p_chord),
                    softness: floor.softness,
                });
                outputs.push((g, price * b));
                constant -= price * b * floor.softness * std::f64::consts::LN_2;
            }
            _ => {
                for net in nets {
                    outputs.push((net, 0.5 * price * b));
                }
                constant -= price * b * f0;
                if let Some(w) = throughput {
                    let cost = price * b * weights.throughput;
                    throughput_cones.push((w, t, cost));
                    constant -= cost * delta;
                }
            }
        }
    }
    // Window term: per window hi, lo, (u, v) per energy and t, with t's cost.
    let mut depth_cones: Vec<DepthCones> = Vec::new();
    let mut depth_costs: Vec<(usize, f64)> = Vec::new();
    if let Some(windows) = DepthWindows::new(weights.depth, &cycling_scale, s.dt_h) {
        let depth_price = (1.0 - s.rho) * session.fade_price_eur() * norm.rate_scale_per_h;
        let d = windows.weights();
        for (points, b) in windows.points().iter().zip(windows.scale()) {
            let energies: Vec<Affine> = points
                .clone()
                .map(|i| match i {
                    0 => Affine {
                        terms: Vec::new(),
                        constant: s.e0,
                    },
                    i => Affine {
                        terms: vec![(e(i - 1), 1.0)],
                        constant: 0.0,
                    },
                })
                .collect();
            let first = epigraphs.next;
            let weights_uv = (0..energies.len())
                .map(|i| (first + 2 + 2 * i, first + 3 + 2 * i))
                .collect();
            let power = first + 2 + 2 * energies.len();
            epigraphs.next = power + 1;
            let cost = depth_price * b * d.beta;
            depth_costs.push((power, cost));
            constant -= cost * DEPTH_SMOOTHING.powf(d.gamma);
            depth_cones.push(DepthCones {
                energies,
                intervals: points.start..points.end - 1,
                high: first,
                low: first + 1,
                weights: weights_uv,
                power,
                gamma: d.gamma,
            });
        }
    }
    let Epigraphs {
        units: exp_rows,
        next: n,
    } = epigraphs;

    let mut q = vec![0.0; n];
    for t in 0..steps {
        q[columns.plus(t)] = s.rho * session.import_eur_per_kwh[t] * s.dt_h;
        q[columns.minus(t)] = -s.rho * session.export_eur_per_kwh[t] * s.dt_h;
    }
    for &(output, cost) in &outputs {
        q[output] = cost;
    }
    for &(_, t_cal, cost) in &calendar_cones {
        q[t_cal] = cost;
    }
    for &(w, _, cost) in &throughput_cones {
        q[w] = cost;
    }
    for &(t, cost) in &depth_costs {
        q[t] = cost;
    }

    let mut rows = Rows::default();
    rows.energy_balance(&bounds, &columns);
    rows.bounds(&bounds, &columns);
    // (pre − s, 1, v) and (−s, 1, 1 − v) ∈ K_exp, as slack = b − A·x.
    for (pre, sv, v) in &exp_rows {
        let mut first: Vec<(usize, f64)> =
            pre.terms.iter().map(|&(col, coef)| (col, -coef)).collect();
        first.push((*sv, 1.0));
        rows.push(&first, pre.constant);
        rows.push(&[], 1.0);
        rows.push(&[(*v, -1.0)], 0.0);
        rows.push(&[(*sv, 1.0)], 0.0);
        rows.push(&[], 1.0);
        rows.push(&[(*v, 1.0)], 1.0);
    }
    for (exponent, t_cal, _) in &calendar_cones {
        let negated: Vec<(usize, f64)> = exponent
            .terms
            .iter()
            .map(|&(col, coef)| (col, -coef))
            .collect();
        rows.push(&negated, exponent.constant);
        rows.push(&[], 1.0);
        rows.push(&[(*t_cal, -1.0)], 0.0);
    }
    for &(w, t, _) in &throughput_cones {
        rows.push(&[(w, -1.0)], 0.0);
        // c = h·(k⁺·P⁺ − k⁻·P⁻)/dt
        rows.push(
            &[
                (columns.plus(t), -bounds.charge_moved() / s.dt_h),
                (columns.minus(t), bounds.discharge_moved() / s.dt_h),
            ],
            0.0,
        );
        rows.push(&[], delta);
    }
    // (u − g, τ, p_u) and (v − g, τ, p_v) ∈ K_exp, then p_u + p_v ≤ τ: e^{(u−g)/τ} + e^{(v−g)/τ} ≤ 1.
    for cone in &floor_cones {
        for (expression, weight) in [(&cone.shape, cone.weights.0), (&cone.chord, cone.weights.1)] {
            let mut first: Vec<(usize, f64)> = expression
                .terms
                .iter()
                .map(|&(col, coef)| (col, -coef))
                .collect();
            first.push((cone.bound, 1.0));
            rows.push(&first, expression.constant);
            rows.push(&[], cone.softness);
            rows.push(&[(weight, -1.0)], 0.0);
        }
    }
    for cone in &floor_cones {
        rows.push(
            &[(cone.weights.0, 1.0), (cone.weights.1, 1.0)],
            cone.softness,
        );
    }
    let tau = DEPTH_SOFTNESS;
    let kappa = weights.depth.map_or(0.0, |d| d.kappa);
    for window in &depth_cones {
        // (eᵢ − hi, τ, uᵢ) and (lo − eᵢ, τ, vᵢ) ∈ K_exp.
        for (energy, &(u, v)) in window.energies.iter().zip(&window.weights) {
            for (extreme, sign, weight) in [(window.high, 1.0, u), (window.low, -1.0, v)] {
                let mut first: Vec<(usize, f64)> = energy
                    .terms
                    .iter()
                    .map(|&(col, coef)| (col, -sign * coef))
                    .collect();
                first.push((extreme, sign));
                rows.push(&first, sign * energy.constant);
                rows.push(&[], tau);
                rows.push(&[(weight, -1.0)], 0.0);
            }
        }
        let n_points = window.energies.len() as f64;
        let us: Vec<(usize, f64)> = window.weights.iter().map(|&(u, _)| (u, 1.0)).collect();
        let vs: Vec<(usize, f64)> = window.weights.iter().map(|&(_, v)| (v, 1.0)).collect();
        rows.push(&us, n_points * tau);
        rows.push(&vs, n_points * tau);
        // (t, 1, Θ + κ·(hi − lo) + ε) ∈ K_pow(1/γ).
        rows.push(&[(window.power, -1.0)], 0.0);
        rows.push(&[], 1.0);
        let mut u = vec![(window.high, -kappa), (window.low, kappa)];
        for t in window.intervals.clone() {
            u.push((columns.plus(t), -bounds.charge_moved()));
            u.push((columns.minus(t), -bounds.discharge_moved()));
        }
        rows.push(&u, DEPTH_SMOOTHING);
    }
    let A = rows.matrix(n);
    let P = CscMatrix::zeros((n, n));
    let units = exp_rows.len();
    let mut cones = vec![
        SupportedConeT::ZeroConeT(steps),
        SupportedConeT::NonnegativeConeT(bound_rows(&bounds) * steps),
    ];
    cones.extend(std::iter::repeat_n(
        SupportedConeT::ExponentialConeT(),
        2 * units + calendar_cones.len(),
    ));
    cones.extend(std::iter::repeat_n(
        SupportedConeT::SecondOrderConeT(3),
        throughput_cones.len(),
    ));
    if !floor_cones.is_empty() {
        cones.extend(std::iter::repeat_n(
            SupportedConeT::ExponentialConeT(),
            2 * floor_cones.len(),
        ));
        cones.push(SupportedConeT::NonnegativeConeT(floor_cones.len()));
    }
    let mut depth_exponential = 0;
    for window in &depth_cones {
        let n_exp = 2 * window.energies.len();
        depth_exponential += n_exp;
        cones.extend(std::iter::repeat_n(
            SupportedConeT::ExponentialConeT(),
            n_exp,
        ));
        cones.push(SupportedConeT::NonnegativeConeT(2));
        cones.push(SupportedConeT::PowerConeT(1.0 / window.gamma));
    }
    let solve = |max_step_fraction: f64| -> Result<DefaultSolver<f64>, ConicError> {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            // Iterative refinement off: the default session's program takes 35 instead of
            // 80 ms at the same tolerances (gap 5.9e-8 against 2.4e-8, Newton's J within
            // 6e-10 of it either way); on the 1000-session fleet bench the gap is ≤ 1e-6 on
            // 991 sessions instead of 989, and at most 1.3e-5 of |J| instead of 1.8e-4.
            .iterative_refinement_enable(false)
            .max_step_fraction(max_step_fraction)
            .build()
            .expect("valid clarabel settings");
        let mut solver = DefaultSolver::new(&P, &q, &A, &rows.b, &cones, settings)
            .map_err(|e| ConicError::Setup(e.to_string()))?;
        solver.solve();
        Ok(solver)
    };
    let mut solver = solve(0.99)?;
    if matches!(
        solver.solution.status,
        SolverStatus::AlmostSolved | SolverStatus::InsufficientProgress
    ) {
        // Stalled at clarabel's reduced accuracy (on the fleet bench with gaps up to 1.3e-6
        // of J's scale). Shorter steps (0.9 of the way to the cones' boundaries instead of
        // clarabel's 0.99) keep the iterates better centred: the five largest of those gaps
        // then end `Solved`, and the largest gap of the fleet is 1.9e-8. A program that
        // stalls outright (`InsufficientProgress`: ev-724 of that bench with the cycling
        // floor) gets the same second try; it ends `Solved` with a gap of 2.3e-9.
        let retry = solve(0.9)?;
        if matches!(
            retry.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            solver = retry;
        }
    }
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(ConicError::Failed { status });
    }
    let info = &solver.info;
    let (primal, dual) = (info.cost_primal + constant, info.cost_dual + constant);
    let schedule = solver.solution.x[..2 * steps].to_vec();
    let costs = Conditioned::new(&evaluator, session).evaluate(&schedule).0;
    let (value, scale) = (costs.objective(s.rho), costs.scale(s.rho));
    Ok(ConicResult {
        schedule,
        objective_eur: primal,
        schedule_objective_eur: value,
        lower_bound_eur: dual,
        gap_rel: (value - dual).max(0.0) / scale.max(1e-12),
        status,
        iterations: info.iterations,
        solve_ms: clock.elapsed().as_secs_f64() * 1e3,
        variables: n,
        exponential_cones: 2 * units
            + calendar_cones.len()
            + 2 * floor_cones.len()
            + depth_exponential,
    })
}
