//! A QP over Ω solved on a guessed active set and accepted only if its KKT conditions hold.
//!
//! Projected Newton identifies the constraints active at the optimum within a step or two;
//! from then on each step's QP has the active set of the one before. Holding a set W of
//! inequality rows as equalities, with Ω's equality rows E, the QP
//! min ½·zᵀPz + qᵀz s.t. A_E·z = b_E, A_W·z = b_W is one linear system
//!
//! ```text
//! [ P     A_Hᵀ ] [z]   [ −q  ]
//! [ A_H   0    ] [y] = [ b_H ]        H = E ∪ W
//! ```
//!
//! Its solution is the minimiser of the full QP (min ½·zᵀPz + qᵀz s.t. A·z + s = b,
//! s_E = 0, s_I ≥ 0) exactly when the remaining KKT conditions hold: every row outside H is
//! feasible (A_i·z ≤ b_i) and every held inequality's multiplier is y_i ≥ 0 (stationarity
//! P·z + q + Aᵀy = 0 and complementarity hold by construction). Both are checked to
//! tolerances below the interior-point solver's; a guess that fails goes to clarabel.
//!
//! The system is factorised by clarabel's QDLDL with a static regularisation (+δ on the
//! primal diagonal, −δ on the dual one: quasi-definite, so any pivot order is stable) and
//! solved by refinement against the unregularised system, starting from the previous
//! solution's multipliers. Each refinement is then a step of the proximal method of
//! multipliers, and where held rows imply one another (an idle interval at an energy bound
//! holds P⁺ₜ = 0, P⁻ₜ = 0 and both energies' bounds, one row more than it needs), so that
//! the multipliers are not unique, it keeps the split near the previous one, which
//! clarabel's interior point left positive. A split from zero instead gives some of them
//! negative signs, and the check refuses the solution.

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};

/// A constraint row: (column, coefficient) pairs.
pub type Row = Vec<(usize, f64)>;

/// Static regularisation relative to P's largest entry.
const REGULARISATION: f64 = 1e-11;
/// Refinement steps against the unregularised system.
const REFINEMENTS: usize = 3;
/// Largest violation of a row outside H, relative to max(1, |b_i|).
const FEASIBILITY: f64 = 1e-10;
/// Most negative multiplier of a held inequality, and largest stationarity residual, both
/// relative to max(1, ‖q‖∞).
const OPTIMALITY: f64 = 1e-9;

/// The rows of `a` (m × n, column-compressed), each in column order.
pub fn rows_of(a: &CscMatrix<f64>) -> Vec<Row> {
    let mut rows = vec![Row::new(); a.m];
    for col in 0..a.n {
        for k in a.colptr[col]..a.colptr[col + 1] {
            rows[a.rowval[k]].push((col, a.nzval[k]));
        }
    }
    rows
}

/// Slack below which a row counts as tight whatever its multiplier, relative to max(1, |b_i|).
const NEAR_TIGHT: f64 = 1e-5;

/// The inequality rows (indices ≥ `equalities`) a solution holds tight: those whose
/// multiplier exceeds their slack, and those whose slack is below [`NEAR_TIGHT`]
/// (`s`, `z`: clarabel's slacks and duals of every row, `b`: the rows' right-hand sides).
/// The second kind are degenerate rows, tight with a multiplier near zero: at a price near
/// zero, charging and discharging at once along P⁺ + P⁻ = p_max is almost free, and
/// clarabel stops with both the slack and the multiplier of that row near 1e-6. Left out,
/// the held rows leave that direction free, the system is singular and its stationarity
/// residual cannot fall; held, the row's multiplier decides, as for any other guess.
pub fn active_rows(equalities: usize, s: &[f64], z: &[f64], b: &[f64]) -> Vec<usize> {
    (equalities..s.len())
        .filter(|&i| z[i] > s[i] || s[i] <= NEAR_TIGHT * b[i].abs().max(1.0))
        .collect()
}

/// Corrections of a guessed active set before clarabel takes over. A round costs one
/// factorisation, a clarabel QP about ten: `v2g fleet` on the bench's 1000 sessions took
/// 1.38, 1.20, 1.18, 1.11 and 1.08 s with 1, 2, 3, 5 and 8 rounds (12: 1.08 s), and with 8
/// the default session's second step succeeds too (4 of 5 steps on the active set). With
/// [`NEAR_TIGHT`] rows held, 8 and 12 rounds take the same 0.94–0.97 s on that fleet, and
/// a week at 15 min (T = 672) solves 3 of its 5 steps on the set with 12 rounds, 2 with 8
/// (medians of 7 solves: 39.7 and 47.0 ms).
const ROUNDS: usize = 12;

/// The QP's minimiser (all n variables), its active set and the multipliers of every row.
pub struct Solved {
    pub z: Vec<f64>,
    pub active: Vec<usize>,
    pub duals: Vec<f64>,
}

/// Why a guess gave no minimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// No correction round met every KKT condition, or the held rows contradict one
    /// another: clarabel finds the set.
    WrongSet,
    /// The factorisation failed, or the refined solve did not reach stationarity: along a
    /// direction the held rows leave free the objective is nearly flat (moving charge
    /// between intervals of one hourly price where the cycling wear is linear in the
    /// C-rate), and the refinement converges too slowly there.
    Inaccurate,
}

/// One equality-constrained solve and the KKT conditions it misses.
struct Trial {
    z: Vec<f64>,
    /// Held inequality rows with a negative multiplier.
    released: Vec<usize>,
    /// Rows not held that z violates.
    violated: Vec<usize>,
    /// The multipliers of every row (0 where not held).
    duals: Vec<f64>,
}

/// The QP's data: P (upper triangle, n × n), q, A's rows and b; the first `equalities`
/// rows are equalities, the rest inequalities A_i·z ≤ b_i.
pub struct Qp<'a> {
    pub p: &'a CscMatrix<f64>,
    pub q: &'a [f64],
    pub rows: &'a [Row],
    pub b: &'a [f64],
    pub equalities: usize,
}

fn dot(row: &Row, z: &[f64]) -> f64 {
    row.iter().map(|&(c, v)| v * z[c]).sum()
}

impl Qp<'_> {
    /// The minimiser z (all n variables), its active set and its multipliers (of every
    /// row), found from the guess `guess` (inequality rows held tight) and the previous
    /// multipliers `duals` by at most [`ROUNDS`] corrections: held rows with a negative
    /// multiplier are released and violated rows held. Refused when no round satisfies
    /// every KKT condition ([`Refused::WrongSet`]) or a solve is inaccurate
    /// ([`Refused::Inaccurate`]).
    pub fn solve_near(&self, guess: &[usize], duals: &[f64]) -> Result<Solved, Refused> {
        let mut active = guess.to_vec();
        for _ in 0..ROUNDS {
            let trial = self.solve_on(&active, duals)?;
            if trial.released.is_empty() && trial.violated.is_empty() {
                return Ok(Solved {
                    z: trial.z,
                    active,
                    duals: trial.duals,
                });
            }
            // `released` is a subsequence of `active`, which stays sorted: a binary search,
            // not a scan per row (a week's active set has over a thousand rows).
            active.retain(|r| trial.released.binary_search(r).is_err());
            active.extend(trial.violated);
            active.sort_unstable();
        }
        Err(Refused::WrongSet)
    }

    /// The equality-constrained QP with the inequality rows `active` held tight: its
    /// solution, the held rows whose multiplier is negative and the other rows it violates.
    /// Refused as [`Refused::WrongSet`] when the held rows contradict one another (they
    /// cannot all hold: P⁺ₜ = 0, P⁻ₜ = 0 and P⁺ₜ + P⁻ₜ = p_max, once violated rows join
    /// held ones), as [`Refused::Inaccurate`] when the factorisation fails or stationarity
    /// is not reached.
    fn solve_on(&self, active: &[usize], prior: &[f64]) -> Result<Trial, Refused> {
        let n = self.p.n;
        let held: Vec<usize> = (0..self.equalities).chain(active.iter().copied()).collect();
        let scale = self.p.nzval.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let kkt = self.system(&held, REGULARISATION * scale);
        let signs = std::iter::repeat_n(1i8, n).chain(std::iter::repeat_n(-1i8, held.len()));
        let settings = QDLDLSettingsBuilder::default()
            .Dsigns(signs.collect())
            .build()
            .map_err(|_| Refused::Inaccurate)?;
        let mut factors =
            QDLDLFactorisation::new(&kkt, Some(settings)).map_err(|_| Refused::Inaccurate)?;
        let rhs: Vec<f64> = self
            .q
            .iter()
            .map(|q| -q)
            .chain(held.iter().map(|&r| self.b[r]))
            .collect();
        // From z = 0 and the prior multipliers, each refinement is a step of the proximal
        // method of multipliers: it converges to a solution whose multipliers lie near the
        // prior's along any direction the held rows leave free.
        let mut solution: Vec<f64> = std::iter::repeat_n(0.0, n)
            .chain(held.iter().map(|&r| prior.get(r).copied().unwrap_or(0.0)))
            .collect();
        let mut residual = self.residual(&held, &rhs, &solution);
        for _ in 0..REFINEMENTS {
            factors.solve(&mut residual);
            solution
                .iter_mut()
                .zip(&residual)
                .for_each(|(x, r)| *x += r);
            residual = self.residual(&held, &rhs, &solution);
        }
        let q_scale = self.q.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let tolerance = |r: usize| FEASIBILITY * self.b[r].abs().max(1.0);
        let stationary = residual[..n]
            .iter()
            .all(|r| r.abs() <= OPTIMALITY * q_scale);
        let tight = held
            .iter()
            .zip(&residual[n..])
            .all(|(&r, res)| res.abs() <= tolerance(r));
        if !tight {
            return Err(Refused::WrongSet);
        }
        if !stationary {
            return Err(Refused::Inaccurate);
        }
        let (z, y) = solution.split_at(n);
        let released = active
            .iter()
            .zip(&y[self.equalities..])
            .filter(|&(_, &y)| y < -OPTIMALITY * q_scale)
            .map(|(&r, _)| r)
            .collect();
        let mut is_held = vec![false; self.rows.len()];
        held.iter().for_each(|&r| is_held[r] = true);
        let violated = (self.equalities..self.rows.len())
            .filter(|&r| !is_held[r] && dot(&self.rows[r], z) > self.b[r] + tolerance(r))
            .collect();
        let mut duals = vec![0.0; self.rows.len()];
        held.iter().zip(y).for_each(|(&r, &y)| duals[r] = y);
        Ok(Trial {
            z: z.to_vec(),
            released,
            violated,
            duals,
        })
    }

    /// The regularised KKT matrix (upper triangle) for the rows `held`.
    fn system(&self, held: &[usize], delta: f64) -> CscMatrix<f64> {
        let (p, n) = (self.p, self.p.n);
        let size = n + held.len();
        let mut colptr = Vec::with_capacity(size + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for col in 0..n {
            let mut diagonal = delta;
            for k in p.colptr[col]..p.colptr[col + 1] {
                if p.rowval[k] == col {
                    diagonal += p.nzval[k];
                } else {
                    rowval.push(p.rowval[k]);
                    nzval.push(p.nzval[k]);
                }
            }
            rowval.push(col);
            nzval.push(diagonal);
            colptr.push(rowval.len());
        }
        for (k, &r) in held.iter().enumerate() {
            for &(c, v) in &self.rows[r] {
                rowval.push(c);
                nzval.push(v);
            }
            rowval.push(n + k);
            nzval.push(-delta);
            colptr.push(rowval.len());
        }
        CscMatrix::new(size, size, colptr, rowval, nzval)
    }

    /// rhs − K·solution for the unregularised KKT matrix K.
    fn residual(&self, held: &[usize], rhs: &[f64], solution: &[f64]) -> Vec<f64> {
        let (p, n) = (self.p, self.p.n);
        let (z, y) = solution.split_at(n);
        let mut out = rhs.to_vec();
        for col in 0..n {
            for k in p.colptr[col]..p.colptr[col + 1] {
                let (row, v) = (p.rowval[k], p.nzval[k]);
                out[row] -= v * z[col];
                if row != col {
                    out[col] -= v * z[row];
                }
            }
        }
        for (k, &r) in held.iter().enumerate() {
            for &(c, v) in &self.rows[r] {
                out[c] -= v * y[k];
            }
            out[n + k] -= dot(&self.rows[r], z);
        }
        out
    }
}
