//! # simbus-report — figures and reports from schedules, runs and campaigns
//!
//! ```text
//! design SCHEDULE.json [--scenario FILE] --out DIR     # figs. 2 and 3
//! paper --run READING/VARIANT=DIR ... [--no-fault VARIANT=DIR ...]
//!       [--case NAME=DIR ...] [--turbulence LEVEL/VARIANT=DIR ...] --out DIR
//!                                                      # figs. 4–8, REPORT.md
//! campaign DIR                                         # a campaign's REPORT.md
//! ```
//!
//! PNG figures with an embedded font ([`plot`]); kept out of the simulation processes.

pub mod campaign;
pub mod cli;
pub mod design;
pub mod f16;
pub mod paper;
mod plot;
mod trajectory;
