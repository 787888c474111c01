//! # sim — the simulation every simbus run flies
//!
//! One loop ([`fly::fly`]) for every entry point: the in-process run, the plant process on the
//! bus, the benchmarks and the tests. It owns simulation time and what happens within a tick;
//! the controller is reached through a [`fly::ControlLink`] (a function call in one process, the
//! bus between processes), and the rows go to a [`sink::Sink`]. Like JSBSim's FGFDMExec or
//! Drake's Simulator, it knows nothing of processes or files beyond that.
//!
//! A tick k at t = k·dt ([`plant::Plant`]):
//! 1. the air's motion at the aircraft is drawn (turbulence, gusts) and held over the step;
//! 2. the measurements are taken relative to the moving air, and the divergence bounds checked;
//! 3. the fault injector gives the controller what its sensors report (bias, noise, delay, …);
//! 4. the controller answers through the link;
//! 5. the injector decides which command is applied (delayed, dropped) and the actuator faults;
//! 6. the vehicle (the X-15, or a DAVE-ML model) is integrated to k + 1.
//!
//! | module | what |
//! |---|---|
//! | [`airframe`] | the vehicle a scenario flies: the X-15, or DAVE-ML files |
//! | [`command`] | the command X_gc(t) through the waypoints |
//! | [`faults`] | the plant's side of a scenario's faults |
//! | [`plant`] | the aircraft of a scenario, its start, and the steps of a tick |
//! | [`fly`] | the loop, the link to the controller, the summary |
//! | [`sink`] | `trajectory.csv`, written on a thread of its own |

pub mod airframe;
pub mod command;
pub mod faults;
pub mod fly;
pub mod plant;
pub mod sink;

pub use command::{Command, CommandProfile};
pub use fly::{fly, ControlLink, LinkAccount, Prepared, TickInput, TickOutput};
pub use plant::plant_model;
