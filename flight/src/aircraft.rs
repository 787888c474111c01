//! The X-15 assembled: the physics units wired into one state derivative.
//!
//! Like a Drake system, [`X15`] declares its state ([`State`]), its inputs ([`Controls`],
//! [`SurfaceFaults`] and the air's motion, [`Wind`]) and its outputs ([`Evaluation`]); it holds
//! no mutable state and does no I/O, so the in-process loop, the benchmarks and the plant process
//! all run the same code.

use crate::actuators::{effective_deflections, ActuatorConfig, Controls, EffectiveDeflections, SurfaceFaults};
use crate::aero::{AeroCoefficients, AeroInput, Aerodynamics, CHORD_FT, SPAN_FT, S_REF_FT2};
use crate::airdata::AirData;
use crate::earth;
use crate::eom::{rigid_body_derivative, rk4_step, BodyLoads};
use crate::error::{check_range, FlightError};
use crate::mass::{MassModel, MassProperties, DEFAULT_WEIGHT_LB};
use crate::propulsion::Xlr99;
use crate::state::State;
use crate::turbulence::Wind;
use crate::x15_earth::FlownEarth;
use nalgebra::Vector3;

/// Which physics are on. All on for flight; the invariance tests turn some off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Physics {
    pub aerodynamics: bool,
    pub propulsion: bool,
    pub gravity: bool,
}

impl Default for Physics {
    fn default() -> Self {
        Self { aerodynamics: true, propulsion: true, gravity: true }
    }
}

/// Configuration of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct X15Config {
    pub mass: MassModel,
    pub actuators: ActuatorConfig,
    pub engine: Xlr99,
    pub physics: Physics,
    /// The Earth the X-15 is flown over ([`crate::Vehicle`]) when not its design sphere (None):
    /// [`crate::x15_earth`]. Its trim, its linearisation and the gain schedule designed from
    /// them are the design sphere's whatever this says.
    pub earth: Option<FlownEarth>,
}

impl Default for X15Config {
    fn default() -> Self {
        Self { mass: MassModel::constant_x15(DEFAULT_WEIGHT_LB), actuators: ActuatorConfig::default(), engine: Xlr99::default(), physics: Physics::default(), earth: None }
    }
}

/// Everything computed on the way to a state derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    pub derivative: State,
    pub air: AirData,
    pub aero: AeroCoefficients,
    pub effective: EffectiveDeflections,
    pub thrust_lbf: f64,
    pub mass: MassProperties,
    pub loads: BodyLoads,
}

/// The nonlinear 6-DOF X-15.
pub struct X15 {
    pub aero: Aerodynamics,
    pub config: X15Config,
}

impl Default for X15 {
    fn default() -> Self {
        Self::new(X15Config::default())
    }
}

impl X15 {
    pub fn new(config: X15Config) -> Self {
        Self { aero: Aerodynamics::new(), config }
    }

    /// Mass properties at a state.
    pub fn mass_at(&self, s: &State) -> MassProperties {
        self.config.mass.at(s.weight_lb)
    }

    /// The full evaluation at a state and inputs, in still air.
    #[inline(always)]
    pub fn evaluate(&self, s: &State, controls: &Controls, faults: &SurfaceFaults) -> Evaluation {
        self.evaluate_in(s, controls, faults, &Wind::CALM)
    }

    /// The full evaluation in a wind: the aerodynamics see the motion relative to the air
    /// (α, β, airspeed from v − w_g; the rotary derivatives from the rates less p_g, q_g, r_g).
    #[inline(always)]
    pub fn evaluate_in(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind) -> Evaluation {
        let u = s.velocity_body_fps - wind.velocity_body_fps;
        let w = s.rates_body_rad_s - wind.rates_body_rad_s;
        let flight = AirData::in_wind(s, wind);
        let gravity = earth::gravity_at(&s.position_ft, flight.altitude_ft + earth::RADIUS_FT);
        self.evaluate_relative(s, controls, faults, (&u, &w), flight, &gravity)
    }

    /// The evaluation given the motion relative to the air — velocity `u` and rates `w` in body
    /// axes, the air data `flight` of them — and the gravity at the state: what the
    /// X-15 over its design sphere ([`X15::evaluate_in`]) and over another Earth
    /// ([`X15::evaluate_over`]) share.
    #[inline(always)]
    pub(crate) fn evaluate_relative(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, (u, w): (&Vector3<f64>, &Vector3<f64>), flight: AirData, gravity: &Vector3<f64>) -> Evaluation {
        let mass = self.mass_at(s);
        let effective = effective_deflections(&s.surfaces_rad, faults);
        let physics = self.config.physics;

        let mut aero = AeroCoefficients::default();
        let mut loads = BodyLoads::default();
        let v = flight.velocity_fps;
        if physics.aerodynamics && v > 0.0 {
            let half_inv_v = 0.5 / v;
            let uw = (u.x * u.x + u.z * u.z).sqrt();
            let input = AeroInput {
                mach: flight.mach,
                alpha_rad: flight.alpha_rad,
                beta_rad: flight.beta_rad,
                p_hat: w.x * SPAN_FT * half_inv_v,
                q_hat: w.y * CHORD_FT * half_inv_v,
                r_hat: w.z * SPAN_FT * half_inv_v,
                elevator_rad: effective.elevator_rad,
                aileron_rad: effective.aileron_rad,
                rudder_rad: effective.rudder_rad,
                speed_brake: controls.speed_brake,
            };
            let inverse_uw = 1.0 / uw;
            aero = self.aero.coefficients_with_trig(&input, u.z * inverse_uw, u.x * inverse_uw);
            let qs = flight.qbar_psf * S_REF_FT2;
            loads.force_lbf = Vector3::new(-aero.axial * qs, aero.side * qs, -aero.normal * qs);
            loads.moment_ft_lbf = Vector3::new(aero.roll * qs * SPAN_FT, aero.pitch * qs * CHORD_FT, aero.yaw * qs * SPAN_FT);
        }

        let burning = physics.propulsion && self.config.mass.has_propellant(s.weight_lb);
        let thrust_lbf = if burning { self.config.engine.thrust_lbf(controls.throttle, flight.air.pressure_psf) } else { 0.0 };
        loads.force_lbf.x += thrust_lbf;

        let gravity = if physics.gravity { *gravity } else { Vector3::zeros() };
        let mut derivative = rigid_body_derivative(s, &mass, &loads, &gravity);

        let commands = self.config.actuators.surface_commands(controls);
        derivative.surfaces_rad = self.config.actuators.surface_rates(&s.surfaces_rad, &commands, faults);
        if self.config.mass.burns() && burning {
            derivative.weight_lb = -self.config.engine.propellant_flow_lbps(controls.throttle);
        }

        Evaluation { derivative, air: flight, aero, effective, thrust_lbf, mass, loads }
    }

    /// The state derivative alone.
    pub fn derivative(&self, s: &State, controls: &Controls, faults: &SurfaceFaults) -> State {
        self.evaluate(s, controls, faults).derivative
    }

    /// One step as flown, for inputs that come from outside (a controller, a user, a turbulence
    /// field): over the Earth [`X15Config::earth`] names ([`X15::try_step_over`]) or the design
    /// sphere ([`X15::step_in`]); rejects a non-finite control, wind or step, and reports a step
    /// that produced a non-finite state rather than returning it.
    pub fn try_step(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt: f64) -> Result<State, FlightError> {
        match &self.config.earth {
            None => checked_step(controls, wind, dt, || self.step_in(s, controls, faults, wind, dt)),
            Some(e) => self.try_step_over(&e.model, s, controls, faults, wind, dt),
        }
    }

    /// One RK4 step of `dt` seconds with the inputs held, surfaces kept inside their limits, over
    /// the design sphere whatever [`X15Config::earth`] says (the trim's and the linearisation's
    /// Earth; what is flown is [`X15::try_step`]).
    ///
    /// On an x86-64 processor with AVX2 and FMA (checked at run time; std caches the answer)
    /// the step runs code compiled for them, about 12 % faster (`cargo bench -p flight --bench
    /// rk4_steps` times both): the 58 Mach curves are interpolated four at a time instead of
    /// two, and the three-operand encoding spares register copies. The result is the same to
    /// the bit — Rust never fuses a multiply and an add on its own, so the wider instructions do
    /// the same arithmetic in the same order (a test checks it) — and a build runs on any x86-64.
    pub fn step(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, dt: f64) -> State {
        self.step_in(s, controls, faults, &Wind::CALM, dt)
    }

    /// [`X15::step`] in a wind held over the step (the aerodynamics see the motion relative to
    /// the air, [`X15::evaluate_in`]). In [`Wind::CALM`] it is [`X15::step`] to the bit.
    pub fn step_in(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt: f64) -> State {
        #[cfg(target_arch = "x86_64")]
        if wide::available() {
            // SAFETY: `wide::available` has just checked that this CPU has AVX2 and FMA.
            return unsafe { wide::step(self, s, controls, faults, wind, dt) };
        }
        self.step_portable_in(s, controls, faults, wind, dt)
    }

    /// Whether [`X15::step`] runs the copy compiled for AVX2 + FMA on this processor.
    pub fn step_is_wide() -> bool {
        #[cfg(target_arch = "x86_64")]
        return wide::available();
        #[cfg(not(target_arch = "x86_64"))]
        false
    }

    /// [`X15::step`] compiled for the baseline instruction set, whatever the CPU.
    pub fn step_portable(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, dt: f64) -> State {
        self.step_portable_in(s, controls, faults, &Wind::CALM, dt)
    }

    /// [`X15::step_in`] compiled for the baseline instruction set.
    pub fn step_portable_in(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt: f64) -> State {
        self.step_with(s, faults, dt, |x| self.evaluate_in(x, controls, faults, wind).derivative)
    }

    /// RK4 over the derivative `f`, then the surfaces clamped to their limits.
    #[inline(always)]
    pub(crate) fn step_with(&self, s: &State, faults: &SurfaceFaults, dt: f64, f: impl Fn(&State) -> State) -> State {
        let mut next = rk4_step(s, dt, f);
        self.config.actuators.clamp_positions(&mut next.surfaces_rad, faults);
        next
    }
}

/// `step` for inputs that come from outside: a non-finite control, wind or step refused, a
/// non-finite result reported rather than returned.
pub(crate) fn checked_step(controls: &Controls, wind: &Wind, dt: f64, step: impl FnOnce() -> State) -> Result<State, FlightError> {
    check_range("dt_s", dt, 1e-6, 1.0, "s")?;
    for (field, v) in
        [("elevator_rad", controls.elevator_rad), ("aileron_rad", controls.aileron_rad), ("rudder_rad", controls.rudder_rad), ("throttle", controls.throttle), ("speed_brake", controls.speed_brake)]
    {
        if !v.is_finite() {
            return Err(FlightError::InvalidInput { field, value: v, allowed: "a finite number".into() });
        }
    }
    for (field, v) in [("wind.velocity_body_fps", wind.velocity_body_fps.norm()), ("wind.rates_body_rad_s", wind.rates_body_rad_s.norm())] {
        if !v.is_finite() {
            return Err(FlightError::InvalidInput { field, value: v, allowed: "finite components".into() });
        }
    }
    let next = step();
    if next.is_finite() {
        Ok(next)
    } else {
        Err(FlightError::NonFinite { what: "state", context: format!("after a step of {dt} s") })
    }
}

/// The model compiled for AVX2 + FMA: the same source. What [`X15::evaluate`] calls is
/// `#[inline(always)]` or small enough that the compiler inlines it, so it is compiled again
/// inside these functions for the wider instruction set — all but the atmosphere lookup, which
/// is only `#[inline]` and stays a call (forcing it in measured slower).
#[cfg(target_arch = "x86_64")]
mod wide {
    use super::*;

    /// Whether this CPU can run [`step`] (std caches the CPUID answer).
    #[inline]
    pub(super) fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn step(model: &X15, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt: f64) -> State {
        model.step_with(s, faults, dt, |x| derivative(model, x, controls, faults, wind))
    }

    /// Not inlined: RK4 calls it four times, and one copy of the model is what fits the
    /// instruction cache.
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    fn derivative(model: &X15, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind) -> State {
        model.evaluate_in(s, controls, faults, wind).derivative
    }
}
