//! Trimming a vehicle given as data: wings level, at a given ground velocity (north, east, down)
//! and heading over the Earth, the free variables the pitch attitude θ, the throttle and the
//! elevator, as NASA's check cases trim the F-16 (NESC cases 11 to 16; simupy-flight's
//! `eval_trim`).
//!
//! A trimmed flight holds its ground velocity in the local north-east-down axes and turns with
//! them: its body rates relative to those axes are zero, so its inertial rates are the axes'
//! own, the Earth's turn and the transport rate of moving over it (M, N the meridian and prime
//! vertical radii of curvature at the geodetic latitude φ, h the height):
//!
//! ```text
//! ω_n = ω_E (cos φ, 0, −sin φ) + (V_E/(N + h), −V_N/(M + h), −V_E tan φ/(N + h))
//! ω_b = C_bn ω_n
//! ```
//!
//! The residual is what a short step of the vehicle's own integrator changes of that flight:
//! the acceleration of the ground velocity along the track and down, and the pitch
//! acceleration,
//!
//! ```text
//! r = ( (ΔV_NED · (cos ψ, sin ψ, 0)) / Δt,  ΔV_D / Δt,  Δq / Δt · c̄/V )
//! ```
//!
//! solved for (θ, throttle, δe) by Newton's method with a finite-difference Jacobian; the
//! lateral controls stay at zero (NASA's trims leave the lateral residuals, a few ft·lbf). The
//! answer is checked: a residual that does not fall below the tolerance is an error, not a trim.

use crate::actuators::{Controls, SurfaceFaults};
use crate::data_vehicle::DataVehicle;
use crate::earth_frame::{air_relative, EarthStart};
use crate::ellipsoid::Geodetic;
use crate::error::FlightError;
use crate::state::State;
use crate::turbulence::Wind;
use crate::vehicle::Vehicle;
use nalgebra::{Matrix3, Vector3};

/// Where and how fast the vehicle is to fly level: over the Earth, its ground velocity, its
/// heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimTarget {
    pub at: Geodetic,
    /// North, east, down, relative to the ground, ft/s.
    pub velocity_ned_fps: Vector3<f64>,
    pub heading_rad: f64,
}

/// A trimmed flight: the free variables and the state they make.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataTrim {
    pub pitch_rad: f64,
    pub throttle: f64,
    pub elevator_rad: f64,
    /// The residual left: along-track and down accelerations (ft/s²), pitch acceleration
    /// scaled by c̄/V (1/s).
    pub residual: Vector3<f64>,
    pub iterations: usize,
    pub state: State,
}

/// The step the residual is measured over, s, and the residual a trim must reach.
const STEP_S: f64 = 1e-3;
const TOLERANCE: f64 = 1e-7;
const MAX_ITERATIONS: usize = 50;

/// Trims `v` to fly level at `target`, from a first guess of (θ, throttle, δe).
pub fn trim(v: &DataVehicle, target: &TrimTarget, guess: [f64; 3]) -> Result<DataTrim, FlightError> {
    // Wings level with no sideslip flies along its heading through the air: a heading off the
    // track (a crab, a velocity given east with a heading north) has no such trim.
    let air = target.velocity_ned_fps - v.wind.at(target.at.altitude_ft);
    if air.x.hypot(air.y) > 1.0 {
        let track = air.y.atan2(air.x);
        let off = (target.heading_rad - track + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        if off.abs() > 0.01f64.to_radians() {
            return Err(FlightError::InvalidInput {
                field: "heading_deg",
                value: target.heading_rad.to_degrees(),
                allowed: format!("the track of the velocity through the air, {:.4}° (a trim flies wings level along its heading, without sideslip)", track.to_degrees()),
            });
        }
    }
    let residual = |x: &Vector3<f64>| -> Result<(Vector3<f64>, State), FlightError> {
        let s = start_state(v, target, x[0]);
        let controls = Controls { elevator_rad: x[2], throttle: x[1], ..Controls::default() };
        let next = v.try_step(&s, &controls, &SurfaceFaults::default(), &Wind::CALM, STEP_S)?;
        let (a, b) = (v.flight_data(&s, &Wind::CALM), v.flight_data(&next, &Wind::CALM));
        let dv = (b.velocity_ned_fps - a.velocity_ned_fps) / STEP_S;
        let track = Vector3::new(target.heading_rad.cos(), target.heading_rad.sin(), 0.0);
        let chord_over_v = v.chord_ft() / a.velocity_fps.max(1.0);
        let r = Vector3::new(dv.dot(&track), dv.z, (next.rates_body_rad_s.y - s.rates_body_rad_s.y) / STEP_S * chord_over_v);
        Ok((r, s))
    };
    let mut x = Vector3::from(guess);
    for iterations in 0..MAX_ITERATIONS {
        let (r, state) = residual(&x)?;
        if r.norm() < TOLERANCE {
            return Ok(DataTrim { pitch_rad: x[0], throttle: x[1], elevator_rad: x[2], residual: r, iterations, state });
        }
        let mut jacobian = Matrix3::zeros();
        for k in 0..3 {
            let mut xp = x;
            let h = 1e-6 * (1.0 + x[k].abs());
            xp[k] += h;
            jacobian.set_column(k, &((residual(&xp)?.0 - r) / h));
        }
        // A singular Jacobian (no free variable moves the residual) ends the search unconverged.
        let Some(dx) = jacobian.lu().solve(&(-r)) else { return Err(FlightError::NoConvergence { residual: r.norm(), iterations }) };
        x += dx;
        x[1] = x[1].clamp(0.0, 1.0);
    }
    let (r, _) = residual(&x)?;
    Err(FlightError::NoConvergence { residual: r.norm(), iterations: MAX_ITERATIONS })
}

/// The state of level flight at `target` with pitch `pitch_rad`: wings level, turning with the
/// local axes (body rates relative to them zero).
pub fn start_state(v: &DataVehicle, target: &TrimTarget, pitch_rad: f64) -> State {
    let start = EarthStart { at: target.at, velocity_ned_fps: target.velocity_ned_fps, roll_rad: 0.0, pitch_rad, heading_rad: target.heading_rad, rates_body_rad_s: Vector3::zeros() };
    let mut s = start.state(&v.earth, v.mass.weight_lb);
    let body_from_ned = air_relative(&v.earth, &v.wind, &s, &Wind::CALM).body_from_ned;
    s.rates_body_rad_s = body_from_ned * ned_rate(v, &target.at, &target.velocity_ned_fps);
    s
}

/// The inertial rate of the local north-east-down axes of a body at `at` moving at
/// `velocity_ned_fps` over the ground, in those axes.
pub fn ned_rate(v: &DataVehicle, at: &Geodetic, velocity_ned_fps: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = at.latitude_rad.sin_cos();
    let e2 = v.earth.eccentricity_squared();
    let n = v.earth.prime_vertical_radius_ft(at.latitude_rad);
    let m = n * (1.0 - e2) / (1.0 - e2 * s * s);
    let (h, w) = (at.altitude_ft, v.earth.rotation_rad_s);
    let earth = Vector3::new(w * c, 0.0, -w * s);
    let transport = Vector3::new(velocity_ned_fps.y / (n + h), -velocity_ned_fps.x / (m + h), -velocity_ned_fps.y * (s / c) / (n + h));
    earth + transport
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data_vehicle::tests::nasa_f16;

    /// NASA's F-16 trimmed at NESC check case 11's start (10,013 ft over 36.019° N 75.674° W,
    /// 400 ft/s north and east, heading 45°), against the NESC simulations' pitch at t = 0
    /// (2.63873° sim_04, 2.63893° sim_05; `checkcases` reference data) and simupy-flight's trim
    /// of the same models (θ 2.635085°, elevator −3.230904°, power 13.756119 %; its mass is
    /// 637.26 slug against the file's 637.1595). Measured: θ 2.638938°, throttle 0.1387382,
    /// δe −3.232758°, residual 8.5·10⁻¹⁰ after 3 iterations — within 0.0002° of the NESC
    /// simulations, 0.004° from simupy's.
    #[test]
    fn the_nasa_f16_trims_at_case_11_where_simupy_and_the_nesc_simulations_do() {
        let v = nasa_f16();
        let at = Geodetic { latitude_rad: 36.01916667f64.to_radians(), longitude_rad: (-75.67444444f64).to_radians(), altitude_ft: 10_013.0 };
        let target = TrimTarget { at, velocity_ned_fps: Vector3::new(400.0, 400.0, 0.0), heading_rad: 45f64.to_radians() };
        let t = trim(&v, &target, [3f64.to_radians(), 0.2, (-3f64).to_radians()]).unwrap();
        let (theta, el) = (t.pitch_rad.to_degrees(), t.elevator_rad.to_degrees());
        eprintln!("θ {theta:.6}°, throttle {:.7}, δe {el:.6}°, residual {:.1e}, {} iterations", t.throttle, t.residual.norm(), t.iterations);
        assert!((theta - 2.63883).abs() < 0.0005, "θ {theta}: the NESC simulations' 2.63873–2.63893");
        assert!((el - -3.230904).abs() < 0.02, "δe {el}");
        assert!((t.throttle - 0.13756119).abs() < 0.002, "throttle {}", t.throttle);
    }
}
