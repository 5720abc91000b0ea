//! Regression losses, each returning the loss and writing `∂loss/∂prediction`.

use crate::Matrix;

/// Mean squared error over all elements, `L = (1/n)·Σ (p − t)²`; `grad ← 2(p − t)/n`.
/// `pred` and `target` must have the same shape (panics otherwise: a programming error).
pub fn mse(pred: &Matrix, target: &Matrix, grad: &mut Matrix) -> f32 {
    elementwise_mean(pred, target, grad, "mse", |d| (d * d, 2.0 * d))
}

/// Mean absolute error over all elements, `L = (1/n)·Σ |p − t|`; `grad ← sign(p − t)/n`
/// (subgradient 0 where `p = t`).
pub fn mae(pred: &Matrix, target: &Matrix, grad: &mut Matrix) -> f32 {
    elementwise_mean(pred, target, grad, "mae", |d| {
        let slope = if d > 0.0 {
            1.0
        } else if d < 0.0 {
            -1.0
        } else {
            0.0
        };
        (d.abs(), slope)
    })
}

/// `L = (1/n)·Σ ℓ(p − t)` with `term(d) = (ℓ(d), ℓ'(d))`; `grad ← ℓ'(p − t)/n`. The sum is
/// accumulated in f64.
fn elementwise_mean(
    pred: &Matrix,
    target: &Matrix,
    grad: &mut Matrix,
    name: &str,
    term: impl Fn(f32) -> (f32, f32),
) -> f32 {
    assert_eq!(
        (pred.rows(), pred.cols()),
        (target.rows(), target.cols()),
        "{name}: shapes differ"
    );
    grad.resize(pred.rows(), pred.cols());
    let n = pred.as_slice().len().max(1) as f32;
    let mut sum = 0.0f64;
    for ((g, p), t) in grad
        .as_mut_slice()
        .iter_mut()
        .zip(pred.as_slice())
        .zip(target.as_slice())
    {
        let (loss, slope) = term(p - t);
        sum += loss as f64;
        *g = slope / n;
    }
    (sum / n as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_losses() {
        // p = [1, 2, 4], t = [1, 0, 5]: d = [0, 2, −1]; MSE = 5/3, MAE = 1.
        let p = Matrix::from_vec(1, 3, vec![1., 2., 4.]).unwrap();
        let t = Matrix::from_vec(1, 3, vec![1., 0., 5.]).unwrap();
        let mut g = Matrix::default();
        assert!((mse(&p, &t, &mut g) - 5.0 / 3.0).abs() < 1e-6);
        assert_eq!(g.as_slice(), &[0.0, 4.0 / 3.0, -2.0 / 3.0]);
        assert!((mae(&p, &t, &mut g) - 1.0).abs() < 1e-6);
        assert_eq!(g.as_slice(), &[0.0, 1.0 / 3.0, -1.0 / 3.0]);
    }
}
