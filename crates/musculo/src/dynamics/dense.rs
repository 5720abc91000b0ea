//! Dense symmetric positive-definite solves of the small joint-space systems (n ≈ 14), in place on
//! preallocated row-major storage: no allocation per step.

/// The matrix is not positive definite (a non-positive or non-finite pivot), e.g. a singular mass
/// matrix at an Euler-angle singularity of a free joint, or a non-finite state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotPositiveDefinite {
    /// Row of the failing pivot.
    pub row: usize,
}

/// Overwrites the lower triangle of the row-major `n × n` matrix `a` with its Cholesky factor L
/// (A = L Lᵀ); the strict upper triangle is left untouched and never read afterwards.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> Result<(), NotPositiveDefinite> {
    assert_eq!(a.len(), n * n, "cholesky_in_place: wrong matrix size");
    for j in 0..n {
        // Rows j and below; row j's first j entries are L's finished row.
        let (row_j, rest) = a[j * n..].split_at_mut(n);
        let diagonal = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !(diagonal > 0.0 && diagonal.is_finite()) {
            return Err(NotPositiveDefinite { row: j });
        }
        let pivot = diagonal.sqrt();
        row_j[j] = pivot;
        let l_j = &row_j[..j];
        for row_i in rest.chunks_exact_mut(n) {
            row_i[j] = (row_i[j] - dot(&row_i[..j], l_j)) / pivot;
        }
    }
    Ok(())
}

/// Solves L Lᵀ x = b in place (`factor` from [`cholesky_in_place`]).
pub fn cholesky_solve_in_place(factor: &[f64], n: usize, b: &mut [f64]) {
    assert!(
        b.len() == n && factor.len() == n * n,
        "cholesky_solve_in_place: wrong sizes"
    );
    for (i, row) in factor.chunks_exact(n).enumerate() {
        b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= factor[k * n + i] * b[k];
        }
        b[i] = s / factor[i * n + i];
    }
}

/// Σ xₖ yₖ in index order (the order the factorisation's round-off is defined by).
#[inline]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).fold(0.0, |s, (a, b)| s + a * b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_known_spd_system() {
        // A = B Bᵀ + I for a fixed B; x chosen, b = A x.
        let n = 5;
        let b_mat: Vec<f64> = (0..n * n)
            .map(|k| ((k * 7 % 11) as f64 - 5.0) / 3.0)
            .collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n)
                    .map(|k| b_mat[i * n + k] * b_mat[j * n + k])
                    .sum::<f64>()
                    + if i == j { 1.0 } else { 0.0 };
            }
        }
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let mut rhs: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum())
            .collect();
        cholesky_in_place(&mut a, n).expect("spd");
        cholesky_solve_in_place(&a, n, &mut rhs);
        for (got, want) in rhs.iter().zip(&x) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn singular_and_nan_matrices_are_reported() {
        let mut singular = vec![1.0, 1.0, 1.0, 1.0];
        assert_eq!(
            cholesky_in_place(&mut singular, 2),
            Err(NotPositiveDefinite { row: 1 })
        );
        let mut nan = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert_eq!(
            cholesky_in_place(&mut nan, 2),
            Err(NotPositiveDefinite { row: 0 })
        );
    }
}
