//! Small dense-matrix helpers shared by the solvers.

use crate::error::ControlError;
use nalgebra::DMatrix;

pub fn frobenius(m: &DMatrix<f64>) -> f64 {
    m.norm()
}

pub fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), ControlError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite(what))
    }
}

/// ‖M − Mᵀ‖_F / ‖M‖_F (0 for the zero matrix).
pub fn relative_asymmetry(m: &DMatrix<f64>) -> f64 {
    let n = frobenius(m);
    if n == 0.0 {
        0.0
    } else {
        frobenius(&(m - m.transpose())) / n
    }
}

pub fn symmetrize(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Largest real part of the eigenvalues of a square matrix.
pub fn max_real_eigenvalue(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max)
}
