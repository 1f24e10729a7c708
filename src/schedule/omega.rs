//! The rows of Ω in clarabel's form A·x + s = b, s ∈ K, shared by the QPs over Ω and the
//! cone program. The first 3T variables hold P⁺ₜ, P⁻ₜ and eₜ (energy after interval t).

use super::feasible::Bounds;

/// Bound rows of Ω per interval (NonnegativeCone): five, plus P⁻ₜ ≤ d_maxₜ when discharging
/// is restricted below p_max in any interval.
pub fn bound_rows(bounds: &Bounds) -> usize {
    if restricted(bounds) { 6 } else { 5 }
}

/// Whether some interval sells less than p_max.
fn restricted(bounds: &Bounds) -> bool {
    bounds.discharge_max_kw.iter().any(|&d| d < bounds.p_max_kw)
}

/// Where P⁺ₜ, P⁻ₜ and eₜ (0-based t) sit among the variables: x = (P⁺, P⁻, e, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Columns {
    pub steps: usize,
}

impl Columns {
    pub fn plus(&self, t: usize) -> usize {
        t
    }
    pub fn minus(&self, t: usize) -> usize {
        self.steps + t
    }
    pub fn energy(&self, t: usize) -> usize {
        2 * self.steps + t
    }
    /// Number of these variables: 3T.
    pub fn len(&self) -> usize {
        3 * self.steps
    }
    pub fn is_empty(&self) -> bool {
        self.steps == 0
    }
}

/// Sparse constraint rows under construction (triplets) with their right-hand sides.
#[derive(Debug, Default)]
pub struct Rows {
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub vals: Vec<f64>,
    pub b: Vec<f64>,
}

impl Rows {
    /// Next free row index.
    pub fn len(&self) -> usize {
        self.b.len()
    }

    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }

    /// Appends one row Σ coefᵢ·x[colᵢ] (+ slack) = rhs.
    pub fn push(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let row = self.len();
        for &(col, val) in entries {
            self.rows.push(row);
            self.cols.push(col);
            self.vals.push(val);
        }
        self.b.push(rhs);
    }

    /// eₜ − eₜ₋₁ − k⁺·P⁺ₜ + k⁻·P⁻ₜ = 0 (e₀ given): T rows for a ZeroCone.
    pub fn energy_balance(&mut self, bounds: &Bounds, columns: &Columns) {
        let (k_plus, k_minus) = (bounds.charge_gain, bounds.discharge_gain);
        for t in 0..bounds.steps {
            let (plus, minus, e) = (columns.plus(t), columns.minus(t), columns.energy(t));
            if t == 0 {
                self.push(&[(e, 1.0), (plus, -k_plus), (minus, k_minus)], bounds.e0);
            } else {
                self.push(
                    &[
                        (e, 1.0),
                        (columns.energy(t - 1), -1.0),
                        (plus, -k_plus),
                        (minus, k_minus),
                    ],
                    0.0,
                );
            }
        }
    }

    /// −P⁺ₜ ≤ 0, −P⁻ₜ ≤ 0, (P⁻ₜ ≤ d_maxₜ,) P⁺ₜ + P⁻ₜ ≤ p_max, eₜ ≤ hiₜ, −eₜ ≤ −loₜ:
    /// [`bound_rows`]·T rows for a NonnegativeCone.
    pub fn bounds(&mut self, bounds: &Bounds, columns: &Columns) {
        // P⁻ ≤ d_max follows from P⁺ ≥ 0 and P⁺ + P⁻ ≤ p_max unless d_max < p_max. The row
        // is on every interval or on none, so that every restricted session of one length
        // has one layout, which a reused QP can rebind to whichever intervals it restricts.
        let restricted = restricted(bounds);
        for t in 0..bounds.steps {
            let (lo, hi) = bounds.energy_bounds(t + 1);
            let (plus, minus, e) = (columns.plus(t), columns.minus(t), columns.energy(t));
            self.push(&[(plus, -1.0)], 0.0);
            self.push(&[(minus, -1.0)], 0.0);
            if restricted {
                self.push(&[(minus, 1.0)], bounds.discharge_max_kw[t]);
            }
            self.push(&[(plus, 1.0), (minus, 1.0)], bounds.p_max_kw);
            self.push(&[(e, 1.0)], hi);
            self.push(&[(e, -1.0)], -lo);
        }
    }

    /// The matrix A with `n` columns.
    pub fn matrix(&self, n: usize) -> clarabel::algebra::CscMatrix<f64> {
        clarabel::algebra::CscMatrix::new_from_triplets(
            self.len(),
            n,
            self.rows.clone(),
            self.cols.clone(),
            self.vals.clone(),
        )
    }
}
