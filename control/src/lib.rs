//! # control — the paper's controller
//!
//! Numerics first: [`riccati`] (CARE and LQR by the matrix sign function and Newton–Kleinman)
//! and [`lyapunov`], each checking its own answer. The [`schedule`] (trim, linearization, LQR,
//! reference model and Lyapunov matrix over a (V, h) grid, and its interpolation), the outer-loop
//! [`pid`]s, the reference model and the adaptive law ([`controller`]) build on them;
//! [`design_file`] is the designed schedule as a file. The only I/O is reading and writing that
//! file. Beside the paper's controller, [`data_law`] flies a control law given as DAVE-ML (NASA's
//! F-16 control system and autopilot) through the same open interface.

pub mod controller;
pub mod data_law;
pub mod design_file;
pub mod error;
mod linalg;
pub mod lyapunov;
pub mod pid;
pub mod riccati;
pub mod scenario;
pub mod schedule;
pub mod sdk;

pub use error::ControlError;
