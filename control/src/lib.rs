//! # control — the paper's controller, without I/O
//!
//! Numerics first: [`riccati`] (CARE and LQR by the matrix sign function and Newton–Kleinman)
//! and [`lyapunov`], each checking its own answer. The schedule, the outer-loop PIDs, the
//! reference model and the adaptive law build on them (issue 3).

pub mod controller;
pub mod error;
mod linalg;
pub mod lyapunov;
pub mod pid;
pub mod riccati;
pub mod scenario;
pub mod schedule;

pub use error::ControlError;
