//! # control — the paper's controller, without I/O
//!
//! Will hold the CARE and Lyapunov solvers, the operating-point schedule and its interpolation,
//! the outer-loop PIDs, the reference model and the adaptive law (issue 3). Empty until then.
