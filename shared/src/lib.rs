//! # simbus-shared — the contract between the simbus processes
//!
//! Will hold the `#[repr(C)]` message types, service names, the lock-step protocol, run
//! isolation and the scenario schema (issue 4). Empty until then: nothing here pretends to work.
