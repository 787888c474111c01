//! Errors of the control numerics: a failed self-check is an error, never a silently wrong gain.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// Matrix shapes do not fit the equation.
    #[error("dimensions: {0}")]
    Dimensions(String),

    /// An input or intermediate matrix has a NaN or infinite entry.
    #[error("non-finite entries in {0}")]
    NonFinite(&'static str),

    /// A matrix that must be inverted is singular (to working precision).
    #[error("{0} is singular")]
    Singular(&'static str),

    /// The matrix-sign iteration did not settle: the Hamiltonian has eigenvalues on or near the
    /// imaginary axis, i.e. (A, B) is not stabilizable or (Q, A) not detectable.
    #[error("matrix sign iteration did not converge in {iterations} iterations (change {change:.2e}): (A, B) not stabilizable or (Q, A) not detectable?")]
    SignNoConvergence { iterations: usize, change: f64 },

    /// The solution does not satisfy its equation to the required accuracy.
    #[error("{equation} residual {residual:.2e} exceeds {limit:.0e}")]
    Residual { equation: &'static str, residual: f64, limit: f64 },

    /// The computed solution is not symmetric.
    #[error("{what} not symmetric: relative asymmetry {asymmetry:.2e}")]
    NotSymmetric { what: &'static str, asymmetry: f64 },

    /// The closed loop of the computed gain is not stable.
    #[error("closed loop not stable: largest real part of an eigenvalue {max_real:.3e}")]
    Unstable { max_real: f64 },

    /// The Lyapunov equation needs a stable matrix for a unique positive solution.
    #[error("Lyapunov equation with a matrix that is not Hurwitz (largest real part {max_real:.3e})")]
    NotHurwitz { max_real: f64 },
}
