//! The continuous Lyapunov equation Aᵀ X + X A = −Q.
//!
//! Solved as the linear system (I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = −vec Q (column-major vec), by LU with
//! partial pivoting. That is O(n⁶) work, which is nothing at the sizes this project solves
//! (n = 5: a 25×25 system) and has no failure modes beyond singularity, which is exactly
//! "A has two eigenvalues summing to zero". Larger systems are refused rather than solved slowly.

use crate::error::ControlError;
use crate::linalg::{check_finite, frobenius, max_real_eigenvalue, relative_asymmetry, symmetrize};
use nalgebra::{DMatrix, DVector};

/// Largest n accepted (an n²×n² dense solve).
pub const MAX_ORDER: usize = 30;
/// Required relative residual.
pub const RESIDUAL_LIMIT: f64 = 1e-10;

/// A solved Lyapunov equation and its self-checks.
#[derive(Debug, Clone, PartialEq)]
pub struct Lyapunov {
    pub x: DMatrix<f64>,
    /// ‖AᵀX + XA + Q‖_F / (‖AᵀX‖_F + ‖XA‖_F + ‖Q‖_F).
    pub residual: f64,
}

/// Relative residual of Aᵀ X + X A + Q = 0.
pub fn residual(a: &DMatrix<f64>, x: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    let ax = a.transpose() * x;
    let xa = x * a;
    let r = &ax + &xa + q;
    frobenius(&r) / (frobenius(&ax) + frobenius(&xa) + frobenius(q)).max(f64::MIN_POSITIVE)
}

/// Relative asymmetry of a solution of a symmetric equation, before it is symmetrized, above
/// which a failing residual is reported as asymmetry (the likelier cause). It is not a test of
/// the answer by itself: the dense solve leaves round-off times the operator's condition
/// number (8.4e-8 seen in a random 6-state CARE's refinement, whose symmetrized P met the
/// Riccati equation to 4.4e-13), and the binding check is the residual of the symmetrized answer.
pub const ASYMMETRY_LIMIT: f64 = 1e-8;

/// Solves Aᵀ X + X A = −Q without checking stability of A or the answer (used inside
/// Newton–Kleinman, which checks its own result). Returns X as solved, not symmetrized.
pub fn solve_unchecked(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
    let n = a.nrows();
    if a.ncols() != n || q.shape() != (n, n) {
        return Err(ControlError::Dimensions(format!("A is {:?}, Q is {:?}; both must be n×n", a.shape(), q.shape())));
    }
    if n > MAX_ORDER {
        return Err(ControlError::Dimensions(format!("order {n} above the dense solver's limit {MAX_ORDER}")));
    }
    check_finite("A", a)?;
    check_finite("Q", q)?;
    let at = a.transpose();
    let mut l = DMatrix::<f64>::zeros(n * n, n * n);
    // Row/column index of vec(X) entry X[i, j] (column-major): j·n + i.
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i;
            // (AᵀX)[i, j] = Σ_k Aᵀ[i, k] X[k, j]
            for k in 0..n {
                l[(row, j * n + k)] += at[(i, k)];
            }
            // (XA)[i, j] = Σ_k X[i, k] A[k, j]
            for k in 0..n {
                l[(row, k * n + i)] += a[(k, j)];
            }
        }
    }
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let lu = l.lu();
    let vec_x = lu.solve(&rhs).ok_or(ControlError::Singular("I⊗Aᵀ + Aᵀ⊗I (A has eigenvalues λi + λj = 0)"))?;
    Ok(DMatrix::from_column_slice(n, n, vec_x.as_slice()))
}

/// Solves Aᵀ X + X A = −Q for a Hurwitz A, and checks the answer: for a symmetric Q, X is
/// symmetrized; the residual is below [`RESIDUAL_LIMIT`] (when it is not, and X was asymmetric
/// beyond [`ASYMMETRY_LIMIT`], the error says so).
pub fn solve(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<Lyapunov, ControlError> {
    check_finite("A", a)?;
    let max_real = max_real_eigenvalue(a);
    if max_real >= 0.0 {
        return Err(ControlError::NotHurwitz { max_real });
    }
    let mut x = solve_unchecked(a, q)?;
    let mut asymmetry = 0.0;
    if relative_asymmetry(q) <= 1e-14 {
        asymmetry = relative_asymmetry(&x);
        x = symmetrize(&x);
    }
    let residual = residual(a, &x, q);
    // A NaN residual fails too.
    if residual.is_nan() || residual >= RESIDUAL_LIMIT {
        if asymmetry > ASYMMETRY_LIMIT {
            return Err(ControlError::NotSymmetric { what: "X", asymmetry });
        }
        return Err(ControlError::Residual { equation: "Lyapunov", residual, limit: RESIDUAL_LIMIT });
    }
    Ok(Lyapunov { x, residual })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_and_diagonal_cases() {
        // a x + x a = −q → x = q / (−2a).
        let x = solve(&DMatrix::from_element(1, 1, -2.0), &DMatrix::from_element(1, 1, 3.0)).unwrap();
        assert!((x.x[(0, 0)] - 0.75).abs() < 1e-15);
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -3.0]);
        let x = solve(&a, &DMatrix::identity(2, 2)).unwrap();
        assert!((x.x[(0, 0)] - 0.5).abs() < 1e-15 && (x.x[(1, 1)] - 1.0 / 6.0).abs() < 1e-15 && x.x[(0, 1)].abs() < 1e-15);
    }

    #[test]
    fn non_hurwitz_is_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[0.1, 1.0, 0.0, -1.0]);
        assert!(matches!(solve(&a, &DMatrix::identity(2, 2)), Err(ControlError::NotHurwitz { .. })));
    }
}
