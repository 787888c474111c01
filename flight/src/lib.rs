//! # flight — a nonlinear 6-DOF X-15 from public NASA data
//!
//! Split by physics, as JSBSim splits its models, one file a job:
//!
//! | module | physics |
//! |---|---|
//! | [`atmosphere`] | U.S. Standard Atmosphere 1976 to 86 km |
//! | [`earth`] | non-rotating spherical Earth, inverse-square gravity, local frames |
//! | [`ellipsoid`] | the check cases' Earths: WGS-84 rotating with J2 gravitation, the round Earth; geodetic coordinates |
//! | [`earth_frame`] | the inertial state seen from a rotating Earth: ground-relative velocity, attitude over the horizon, gravitation |
//! | [`aero`] | coefficient build-up from NASA TN D-2532, TM X-714, TN D-3343 (tables in [`aero::data`]) |
//! | [`propulsion`] | XLR-99 thrust, Isp and pressure thrust |
//! | [`mass`] | weight and inertia (TN D-2532 fig. 3), constant or burning |
//! | [`airdata`] | α, β, Mach, q̄, Euler and flight-path angles from the state |
//! | [`turbulence`] | Dryden continuous turbulence (MIL-F-8785C) and discrete 1 − cos gusts: the air's motion |
//! | [`actuators`] | surfaces, mixing, lag, rate and position limits, surface faults |
//! | [`eom`] | rigid-body equations and the RK4 integrator |
//! | [`trig`] | the arctangent for α, in line rather than a libm call |
//! | [`aircraft`] | the X-15 assembled from the above |
//! | [`x15_earth`] | the X-15 flown over a rotating ellipsoid or round Earth instead of its design sphere |
//! | [`vehicle`] | what the loop needs of any vehicle (the X-15 is one) |
//! | [`data_vehicle`] | a vehicle given as DAVE-ML models, over a check case's Earth, in a mean wind |
//! | [`trim`], [`linearize`] | operating points and the fast subsystem's (A, B) and modes |
//! | [`data_trim`], [`data_linearize`] | a data vehicle's trims (the check cases', and level at (V, h) for a schedule) and its linear model |
//!
//! Units: US customary (ft, slug, lbf, s) and radians everywhere inside; degrees only at user
//! edges (see [`units`]). The crate does no I/O.

pub mod actuators;
pub mod aero;
pub mod aircraft;
pub mod airdata;
pub mod atmosphere;
pub mod data_linearize;
pub mod data_trim;
pub mod data_vehicle;
pub mod earth;
pub mod earth_frame;
pub mod ellipsoid;
pub mod eom;
pub mod error;
pub mod interp;
pub mod linearize;
pub mod mass;
pub mod propulsion;
pub mod state;
pub mod trig;
pub mod trim;
pub mod turbulence;
pub mod units;
pub mod vehicle;
pub mod x15_earth;

pub use actuators::{Controls, SurfaceFaults};
pub use aircraft::{X15Config, X15};
pub use error::FlightError;
pub use state::{FlightCondition, State};
pub use turbulence::Wind;
pub use vehicle::Vehicle;
