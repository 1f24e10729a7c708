//! The rows of Ω in clarabel's form A·x + s = b, s ∈ K, shared by the projection QP and
//! the cone program. Variables hold Pₜ and eₜ at caller-chosen columns.

use super::feasible::Bounds;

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

    /// eₜ − eₜ₋₁ − k·Pₜ = 0 (e₀ given): T rows for a ZeroCone.
    pub fn energy_balance(
        &mut self,
        bounds: &Bounds,
        u: impl Fn(usize) -> usize,
        e: impl Fn(usize) -> usize,
    ) {
        for t in 0..bounds.steps {
            if t == 0 {
                self.push(&[(e(t), 1.0), (u(t), -bounds.k)], bounds.e0);
            } else {
                self.push(&[(e(t), 1.0), (e(t - 1), -1.0), (u(t), -bounds.k)], 0.0);
            }
        }
    }

    /// ±Pₜ ≤ p_max, eₜ ≤ hiₜ, −eₜ ≤ −loₜ: 4T rows for a NonnegativeCone.
    pub fn bounds(
        &mut self,
        bounds: &Bounds,
        u: impl Fn(usize) -> usize,
        e: impl Fn(usize) -> usize,
    ) {
        for t in 0..bounds.steps {
            let (lo, hi) = bounds.energy_bounds(t + 1);
            self.push(&[(u(t), 1.0)], bounds.p_max_kw);
            self.push(&[(u(t), -1.0)], bounds.p_max_kw);
            self.push(&[(e(t), 1.0)], hi);
            self.push(&[(e(t), -1.0)], -lo);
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
