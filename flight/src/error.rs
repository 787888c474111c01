//! Errors of the flight model: each names the offending quantity, its value and what is allowed.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum FlightError {
    /// An input is not finite or outside the range the model represents.
    #[error("{field} = {value} is not allowed: {allowed}")]
    InvalidInput { field: &'static str, value: f64, allowed: String },

    /// Trim needs an angle of attack outside the aerodynamic data.
    #[error("no trim: needs α = {alpha_deg:.2}°, outside the aerodynamic data [{min_deg}°, {max_deg}°]")]
    AlphaOutOfData { alpha_deg: f64, min_deg: f64, max_deg: f64 },

    /// Trim needs more elevator than the limits allow.
    #[error("no trim: needs elevator {elevator_deg:.2}°, outside the limits [{min_deg:.1}°, {max_deg:.1}°]")]
    ElevatorOutOfRange { elevator_deg: f64, min_deg: f64, max_deg: f64 },

    /// The trim solver did not reach its tolerance.
    #[error("trim did not converge: scaled residual {residual:.3e} after {iterations} iterations")]
    NoConvergence { residual: f64, iterations: usize },

    /// A computed quantity came out non-finite (never returned as a number).
    #[error("non-finite {what}: {context}")]
    NonFinite { what: &'static str, context: String },

    /// A vehicle given as data computed what no state makes: its failure, not the flight's.
    #[error("the model {model:?} failed: {why}")]
    ModelFailed { model: String, why: String },
}

/// Checks that a value is finite and inside `[min, max]`.
pub fn check_range(field: &'static str, value: f64, min: f64, max: f64, unit: &str) -> Result<f64, FlightError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(FlightError::InvalidInput { field, value, allowed: format!("a finite value in [{min}, {max}] {unit}") })
    }
}
