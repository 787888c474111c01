//! What a simulation needs of a vehicle, whatever it is made of: the air data of a state, a step
//! of its equations of motion under the controls, and the length its turbulence scales with.
//!
//! The loop (`sim::fly`), the fault injector, the turbulence and the sensors see a vehicle only
//! through [`Vehicle`]; the X-15 ([`crate::X15`]) is one, written natively for speed (its step is
//! called once a tick through the trait, a cost the bench's closed-loop row measures). The
//! state is the rigid body's of [`crate::state`] whatever the vehicle; what the vehicle adds is
//! its forces and moments, its Earth (where altitude and the air come from) and its limits.

use crate::actuators::{Controls, SurfaceFaults};
use crate::airdata::FlightData;
use crate::ellipsoid::EarthModel;
use crate::error::FlightError;
use crate::state::State;
use crate::turbulence::Wind;

/// A vehicle the loop can fly.
pub trait Vehicle {
    /// The air data of a state in a wind: altitude, the motion relative to the air (V, α, β),
    /// Mach, q̄, attitude and flight path, over this vehicle's Earth.
    fn flight_data(&self, s: &State, wind: &Wind) -> FlightData;

    /// Height above this vehicle's Earth, ft (what the turbulence field is drawn at).
    fn altitude_ft(&self, s: &State) -> f64;

    /// The speed relative to the air's mean motion — the air turning with the Earth and
    /// blowing with its mean wind, not the gusts — ft/s: what the turbulence field is carried
    /// past the vehicle at (over a turning Earth the inertial speed is ω (N + h) cos φ more or
    /// less).
    fn mean_airspeed_fps(&self, s: &State) -> f64;

    /// The state `dt_s` later with `controls` applied through `faults` and the wind held over
    /// the step; an error, never a state, for inputs out of range or a step the model cannot
    /// take (a non-finite result).
    fn try_step(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt_s: f64) -> Result<State, FlightError>;

    /// The span the turbulence's scale lengths and rotary gusts take, ft.
    fn span_ft(&self) -> f64;

    /// The Earth this vehicle flies over: its shape, rotation and gravitation.
    fn earth(&self) -> &EarthModel;
}

/// The X-15 as flown: over its design sphere, the native fast path; over another Earth
/// ([`crate::X15Config::earth`]), [`crate::x15_earth`]'s.
impl Vehicle for crate::X15 {
    #[inline]
    fn flight_data(&self, s: &State, wind: &Wind) -> FlightData {
        match &self.config.earth {
            None => FlightData::in_wind(s, wind),
            Some(e) => self.flight_data_over(&e.model, s, wind),
        }
    }

    #[inline]
    fn altitude_ft(&self, s: &State) -> f64 {
        match &self.config.earth {
            None => crate::earth::altitude_ft(&s.position_ft),
            Some(e) => crate::earth_frame::height_ft(&e.model, s),
        }
    }

    #[inline]
    fn mean_airspeed_fps(&self, s: &State) -> f64 {
        match &self.config.earth {
            None => s.velocity_body_fps.norm(),
            Some(e) => (s.unit_attitude().transform_vector(&s.velocity_body_fps) - e.model.rotation().cross(&s.position_ft)).norm(),
        }
    }

    #[inline]
    fn try_step(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt_s: f64) -> Result<State, FlightError> {
        crate::X15::try_step(self, s, controls, faults, wind, dt_s)
    }

    fn span_ft(&self) -> f64 {
        crate::aero::SPAN_FT
    }

    fn earth(&self) -> &EarthModel {
        match &self.config.earth {
            None => &crate::earth::MODEL,
            Some(e) => &e.model,
        }
    }
}
