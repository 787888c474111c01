//! Trim: the wings-level equilibrium at a speed, altitude and flight-path angle.
//!
//! Unknowns α, δe and throttle; β = p = r = 0 and bank zero; pitch attitude θ = γ + α; the
//! pitch rate is the one that keeps the flight path at a constant angle to the curving local
//! horizon, q = −V cos γ / r (−2.8·10⁻⁴ rad/s at 6,000 ft/s). Equations, scaled to be of order
//! one per g: V̇/g₀ = 0, α̇·V/g₀ = 0 (normal acceleration balance, including the centrifugal
//! relief V²/r), q̇ = 0.
//!
//! The XLR-99 cannot throttle below 50 %, and at most of the X-15's envelope even 50 % thrust
//! is several times the drag, so V̇ = 0 is often impossible. The solver therefore nests: for a
//! throttle τ it solves (α, δe) for α̇ = q̇ = 0 by Levenberg–Marquardt; V̇(τ) is monotone in τ, so
//! the outer level finds V̇(τ) = 0 on the lit range by bracketing, and when V̇ cannot vanish it
//! returns the quasi-steady point at the nearest lit throttle with V̇ ≠ 0 — and says so.

use crate::actuators::{surfaces_for, Controls, SurfaceFaults};
use crate::aero::ALPHA_DATA_DEG;
use crate::aircraft::{Evaluation, X15};
use crate::airdata::wind_rates;
use crate::atmosphere;
use crate::earth::RADIUS_FT;
use crate::error::{check_range, FlightError};
use crate::propulsion::MIN_LIT_THROTTLE;
use crate::state::{FlightCondition, State};
use crate::units::G0_FPS2;
use nalgebra::{Matrix2, Vector2, Vector3};

/// Largest trim speed accepted, ft/s (well beyond the X-15's 6,600 ft/s record).
pub const MAX_VELOCITY_FPS: f64 = 10_000.0;

/// What the engine does in trim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum EngineTrim {
    /// Lit, 50–100 %: V̇ = 0 if the lit range allows, else quasi-steady at the nearest bound.
    Lit,
    /// Shut down: a gliding, decelerating quasi-steady point.
    Off,
}

/// A trim request.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrimRequest {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub flight_path_rad: f64,
    pub engine: EngineTrim,
}

/// Whether V̇ = 0 was achieved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SpeedHold {
    /// V̇ = 0.
    Steady,
    /// Even 50 % thrust exceeds the drag: V̇ > 0 at the minimum lit throttle.
    QuasiSteadyMinThrottle,
    /// Full thrust is below the drag: V̇ < 0 at 100 %.
    QuasiSteadyMaxThrottle,
    /// Engine off by request: V̇ < 0 (or > 0 in a dive).
    QuasiSteadyEngineOff,
}

impl SpeedHold {
    pub fn is_steady(&self) -> bool {
        matches!(self, SpeedHold::Steady)
    }

    /// One-line explanation for reports.
    pub fn describe(&self) -> &'static str {
        match self {
            SpeedHold::Steady => "steady: V̇ = 0",
            SpeedHold::QuasiSteadyMinThrottle => "quasi-steady: 50 % (minimum lit) thrust exceeds drag, V̇ > 0",
            SpeedHold::QuasiSteadyMaxThrottle => "quasi-steady: full thrust below drag, V̇ < 0",
            SpeedHold::QuasiSteadyEngineOff => "quasi-steady: engine off, V̇ free",
        }
    }
}

/// A trimmed operating point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrimPoint {
    pub request: TrimRequest,
    pub state: State,
    pub controls: Controls,
    pub alpha_rad: f64,
    pub pitch_rad: f64,
    pub elevator_rad: f64,
    pub throttle: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    pub thrust_lbf: f64,
    /// Speed rate at the point, ft/s² (zero when steady).
    pub vdot_fps2: f64,
    pub speed_hold: SpeedHold,
    /// Largest scaled residual of the equations that were solved.
    pub residual: f64,
    pub iterations: usize,
    /// Mach beyond the flight data (derivatives held at the table's edge).
    pub mach_outside_data: bool,
}

const TOLERANCE: f64 = 1e-10;
const MAX_ITERATIONS: usize = 60;

impl TrimRequest {
    fn validate(&self, model: &X15) -> Result<(), FlightError> {
        check_range("velocity_fps", self.velocity_fps, 1.0, MAX_VELOCITY_FPS, "ft/s")?;
        check_range("altitude_ft", self.altitude_ft, 0.0, atmosphere::MAX_ALTITUDE_FT, "ft (USSA-1976 range)")?;
        check_range("gamma_deg", self.flight_path_rad.to_degrees(), -80.0, 80.0, "deg")?;
        let weight = model.config.mass.initial_weight_lb();
        if !model.config.mass.at(weight).is_physical() {
            return Err(FlightError::InvalidInput { field: "weight_lb", value: weight, allowed: "a positive weight with a physical inertia tensor".into() });
        }
        Ok(())
    }
}

/// The state and controls of a wings-level candidate (α, δe, τ).
fn candidate(model: &X15, req: &TrimRequest, alpha: f64, elevator: f64, throttle: f64) -> (State, Controls) {
    let weight_lb = model.config.mass.initial_weight_lb();
    let q_level = -req.velocity_fps * req.flight_path_rad.cos() / (RADIUS_FT + req.altitude_ft);
    let fc = FlightCondition {
        latitude_rad: 0.0,
        longitude_rad: 0.0,
        altitude_ft: req.altitude_ft,
        velocity_fps: req.velocity_fps,
        alpha_rad: alpha,
        beta_rad: 0.0,
        roll_rad: 0.0,
        pitch_rad: req.flight_path_rad + alpha,
        heading_rad: 0.0,
        rates_body_rad_s: Vector3::new(0.0, q_level, 0.0),
        surfaces_rad: surfaces_for(elevator, 0.0, 0.0),
        weight_lb,
    };
    let controls = Controls { elevator_rad: elevator, aileron_rad: 0.0, rudder_rad: 0.0, throttle, speed_brake: 0.0 };
    (State::from(&fc), controls)
}

/// Scaled residuals [V̇/g₀, α̇·V/g₀, q̇] of a candidate.
fn residuals(model: &X15, req: &TrimRequest, alpha: f64, elevator: f64, throttle: f64) -> ([f64; 3], Evaluation) {
    let (s, c) = candidate(model, req, alpha, elevator, throttle);
    let ev = model.evaluate(&s, &c, &SurfaceFaults::default());
    let (v_dot, alpha_dot, _) = wind_rates(&s.velocity_body_fps, &ev.derivative.velocity_body_fps);
    ([v_dot / G0_FPS2, alpha_dot * req.velocity_fps / G0_FPS2, ev.derivative.rates_body_rad_s.y], ev)
}

/// Result of the inner (α, δe) solve at a fixed throttle.
struct Inner {
    alpha: f64,
    elevator: f64,
    vdot_scaled: f64,
    iterations: usize,
}

/// Levenberg–Marquardt on (α, δe) for α̇ = q̇ = 0 at a fixed throttle.
fn solve_inner(model: &X15, req: &TrimRequest, throttle: f64, start: (f64, f64)) -> Inner {
    let (mut alpha, mut elevator) = start;
    let eval = |a: f64, e: f64| {
        let (r, _) = residuals(model, req, a, e, throttle);
        (Vector2::new(r[1], r[2]), r[0])
    };
    let (mut r, mut vdot) = eval(alpha, elevator);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while r.amax() > TOLERANCE && iterations < MAX_ITERATIONS {
        iterations += 1;
        let h = 1e-7;
        let ja = (eval(alpha + h, elevator).0 - eval(alpha - h, elevator).0) / (2.0 * h);
        let je = (eval(alpha, elevator + h).0 - eval(alpha, elevator - h).0) / (2.0 * h);
        let j = Matrix2::from_columns(&[ja, je]);
        let jtj = j.transpose() * j;
        let g = j.transpose() * r;
        let mut improved = false;
        for _ in 0..20 {
            let damped = jtj + Matrix2::from_diagonal(&jtj.diagonal()) * lambda;
            let Some(step) = damped.lu().solve(&(-g)) else { break };
            // Keep iterates inside a sane box: the search must not leave the model's domain.
            let a_new = (alpha + step.x).clamp((-20f64).to_radians(), 60f64.to_radians());
            let e_new = (elevator + step.y).clamp((-80f64).to_radians(), 80f64.to_radians());
            let (r_new, vdot_new) = eval(a_new, e_new);
            if r_new.norm() < r.norm() {
                (alpha, elevator, r, vdot) = (a_new, e_new, r_new, vdot_new);
                lambda = (lambda * 0.1).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    Inner { alpha, elevator, vdot_scaled: vdot, iterations }
}

/// Trims the model at a request.
pub fn trim(model: &X15, req: &TrimRequest) -> Result<TrimPoint, FlightError> {
    req.validate(model)?;
    let start = (5f64.to_radians(), (-5f64).to_radians());
    let (inner, throttle, hold) = match req.engine {
        EngineTrim::Off => (solve_inner(model, req, 0.0, start), 0.0, SpeedHold::QuasiSteadyEngineOff),
        EngineTrim::Lit => {
            let lo = solve_inner(model, req, MIN_LIT_THROTTLE, start);
            if lo.vdot_scaled >= 0.0 {
                (lo, MIN_LIT_THROTTLE, SpeedHold::QuasiSteadyMinThrottle)
            } else {
                let hi = solve_inner(model, req, 1.0, (lo.alpha, lo.elevator));
                if hi.vdot_scaled <= 0.0 {
                    (hi, 1.0, SpeedHold::QuasiSteadyMaxThrottle)
                } else {
                    let (inner, tau) = bracket_throttle(model, req, lo, hi);
                    (inner, tau, SpeedHold::Steady)
                }
            }
        }
    };
    finish(model, req, inner, throttle, hold)
}

/// V̇(τ) = 0 on [0.5, 1] by regula falsi (Illinois variant); V̇ is nearly linear in τ.
fn bracket_throttle(model: &X15, req: &TrimRequest, lo: Inner, hi: Inner) -> (Inner, f64) {
    let (mut t_lo, mut f_lo, mut t_hi, mut f_hi) = (MIN_LIT_THROTTLE, lo.vdot_scaled, 1.0, hi.vdot_scaled);
    let mut best = (lo, MIN_LIT_THROTTLE);
    let mut side = 0;
    for _ in 0..60 {
        let t = (t_lo * f_hi - t_hi * f_lo) / (f_hi - f_lo);
        let inner = solve_inner(model, req, t, (best.0.alpha, best.0.elevator));
        let f = inner.vdot_scaled;
        let done = f.abs() < TOLERANCE;
        best = (inner, t);
        if done {
            break;
        }
        if f < 0.0 {
            (t_lo, f_lo) = (t, f);
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            (t_hi, f_hi) = (t, f);
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
    }
    best
}

fn finish(model: &X15, req: &TrimRequest, inner: Inner, throttle: f64, hold: SpeedHold) -> Result<TrimPoint, FlightError> {
    let (r, ev) = residuals(model, req, inner.alpha, inner.elevator, throttle);
    let alpha_deg = inner.alpha.to_degrees();
    if !(ALPHA_DATA_DEG.0..=ALPHA_DATA_DEG.1).contains(&alpha_deg) {
        return Err(FlightError::AlphaOutOfData { alpha_deg, min_deg: ALPHA_DATA_DEG.0, max_deg: ALPHA_DATA_DEG.1 });
    }
    let solved = if hold.is_steady() { r.iter().fold(0.0f64, |m, v| m.max(v.abs())) } else { r[1].abs().max(r[2].abs()) };
    // NaN residuals fail this test too.
    if solved.is_nan() || solved > 1e-8 {
        return Err(FlightError::NoConvergence { residual: solved, iterations: inner.iterations });
    }
    let limits = model.config.actuators.limits.elevator_rad;
    if inner.elevator < limits.0 || inner.elevator > limits.1 {
        return Err(FlightError::ElevatorOutOfRange { elevator_deg: inner.elevator.to_degrees(), min_deg: limits.0.to_degrees(), max_deg: limits.1.to_degrees() });
    }
    let (state, controls) = candidate(model, req, inner.alpha, inner.elevator, throttle);
    Ok(TrimPoint {
        request: *req,
        state,
        controls,
        alpha_rad: inner.alpha,
        pitch_rad: req.flight_path_rad + inner.alpha,
        elevator_rad: inner.elevator,
        throttle,
        mach: ev.air.mach,
        qbar_psf: ev.air.qbar_psf,
        thrust_lbf: ev.thrust_lbf,
        vdot_fps2: if hold.is_steady() { 0.0 } else { r[0] * G0_FPS2 },
        speed_hold: hold,
        residual: solved,
        iterations: inner.iterations,
        mach_outside_data: ev.aero.flags.mach_outside,
    })
}
