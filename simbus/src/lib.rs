//! # simbus — the launcher
//!
//! What `simbus` (and every script) does, as a library the binary is a thin shell over:
//! [`run`] a scenario in one process ([`in_process`]) or through the three processes
//! ([`trio`]: started, supervised by their exit statuses and typed status files, restarted as the
//! scenario's faults say, stopped on Ctrl-C, their bus resources removed), fly a [`campaign`],
//! [`design`] the gain schedule a run's controllers load, and [`check`] a model against the check
//! cases its file publishes; [`consensus`] measures a trace against NASA's check-case simulations,
//! and [`nesc`] flies those check cases from their scenarios and tables the measure.

pub mod brief;
pub mod campaign;
pub mod check;
pub mod consensus;
pub mod design;
pub mod guard;
pub mod in_process;
pub mod nesc;
pub mod run;
pub mod trio;
