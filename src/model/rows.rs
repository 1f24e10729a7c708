//! Repeating a `[1, k]` tensor over a batch's rows as an outer product with ones.
//!
//! A broadcast `[n, k] ∘ [1, k]` is exact, but its gradient sums the n rows, and burn-ndarray
//! does that sum one row at a time (a view and a new array per row): on the training batch's
//! 28 000 rows those sums took a third of each epoch. As `1ₙ·p` the repetition's gradient is
//! the matrix product 1ₙᵀ·g, one pass.

use burn::tensor::Tensor;

/// `p` (`[1, k]`) on each of `n` rows, `[n, k]`; `p` itself if it already has `n` rows.
pub fn over_rows(p: Tensor<2>, n: usize) -> Tensor<2> {
    if p.dims()[0] == n {
        return p;
    }
    let ones = Tensor::<2>::ones([n, 1], (&p.device(), p.dtype()));
    ones.matmul(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fade::values;
    use burn::tensor::TensorData;

    #[test]
    fn a_row_is_repeated_over_the_batch_and_a_batch_is_kept() {
        let device = crate::device::cpu();
        let p = Tensor::<2>::from_data(TensorData::new(vec![1.5f32, -2.0], [1, 2]), &device);
        let repeated = values(over_rows(p.clone(), 3)).unwrap();
        assert_eq!(repeated, vec![1.5, -2.0, 1.5, -2.0, 1.5, -2.0]);
        let batch = values(over_rows(p, 1)).unwrap();
        assert_eq!(batch, vec![1.5, -2.0]);
    }

    #[test]
    fn the_gradient_sums_the_rows() {
        let device = crate::device::cpu_autodiff(1);
        let p = Tensor::<2>::from_data(TensorData::new(vec![0.5f32, 3.0], [1, 2]), &device)
            .require_grad();
        let g = Tensor::<2>::from_data(
            TensorData::new(vec![1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0], [3, 2]),
            &device,
        );
        let grads = (over_rows(p.clone(), 3) * g).sum().backward();
        let grad = values(p.grad(&grads).unwrap()).unwrap();
        assert_eq!(grad, vec![9.0, 12.0]);
    }
}
