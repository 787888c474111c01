//! Air data and attitude derived from the state: α, β, Mach, q̄, altitude, Euler angles,
//! flight-path angle — the quantities an engineer reads and a controller feeds back.
//!
//! α, β, airspeed, Mach and q̄ are taken relative to the air: from v − w_g when the air moves
//! ([`Wind`]), as an air-data probe measures them; the flight path is the inertial one.

use crate::atmosphere::{self, Air};
use crate::earth;
use crate::state::{euler_of, State};
use crate::trig;
use crate::turbulence::Wind;
use nalgebra::Vector3;

/// What the forces depend on: altitude, the air there, speed and the aerodynamic angles.
/// Computed in every model evaluation, so it holds nothing else.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirData {
    pub altitude_ft: f64,
    pub velocity_fps: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    pub air: Air,
}

impl AirData {
    /// In still air.
    #[inline(always)]
    pub fn of(s: &State) -> Self {
        Self::relative(s, &s.velocity_body_fps)
    }

    /// In a wind: the angles and speed of the motion relative to the air.
    #[inline(always)]
    pub fn in_wind(s: &State, wind: &Wind) -> Self {
        Self::relative(s, &(s.velocity_body_fps - wind.velocity_body_fps))
    }

    /// From the body-axis velocity relative to the air, `v`.
    #[inline(always)]
    fn relative(s: &State, v: &Vector3<f64>) -> Self {
        Self::at(earth::altitude_ft(&s.position_ft), v)
    }

    /// At a height over whichever Earth, from the body-axis velocity relative to the air `v`.
    #[inline(always)]
    pub fn at(altitude_ft: f64, v: &Vector3<f64>) -> Self {
        let air = atmosphere::at_altitude_ft(altitude_ft);
        let velocity_fps = v.norm();
        let alpha_rad = trig::atan2(v.z, v.x);
        let beta_rad = if velocity_fps > 0.0 { (v.y / velocity_fps).clamp(-1.0, 1.0).asin() } else { 0.0 };
        AirData { altitude_ft, velocity_fps, alpha_rad, beta_rad, mach: velocity_fps * air.inverse_sound_speed_s_per_ft, qbar_psf: 0.5 * air.density_slug_ft3 * velocity_fps * velocity_fps, air }
    }
}

/// Everything observable about the flight at one instant: air data plus position, attitude
/// and flight path (the outputs an engineer reads; not needed to compute the forces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightData {
    pub altitude_ft: f64,
    /// Geodetic.
    pub latitude_rad: f64,
    /// Of the inertial position: over a turning Earth the Earth-fixed longitude is this less
    /// ω t (what a trajectory row shows).
    pub longitude_rad: f64,
    pub velocity_fps: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub heading_rad: f64,
    /// Flight-path angle above the local horizon.
    pub flight_path_rad: f64,
    /// Rate of climb, ft/s.
    pub climb_rate_fps: f64,
    /// The velocity relative to the ground, north-east-down, ft/s.
    pub velocity_ned_fps: Vector3<f64>,
    pub air: Air,
}

impl FlightData {
    /// In still air.
    pub fn of(s: &State) -> Self {
        Self::in_wind(s, &Wind::CALM)
    }

    /// In a wind: air data relative to the air, flight path and attitude inertial.
    pub fn in_wind(s: &State, wind: &Wind) -> Self {
        let AirData { altitude_ft, velocity_fps, alpha_rad, beta_rad, mach, qbar_psf, air } = AirData::in_wind(s, wind);
        let (latitude_rad, longitude_rad) = earth::latitude_longitude(&s.position_ft);
        let v = &s.velocity_body_fps;
        let body_from_ned = s.body_from_ned();
        let (roll_rad, pitch_rad, heading_rad) = euler_of(&body_from_ned);
        let v_ned = body_from_ned.transpose() * v;
        let climb_rate_fps = -v_ned.z;
        let ground_speed_fps = v.norm();
        let flight_path_rad = if ground_speed_fps > 0.0 { (climb_rate_fps / ground_speed_fps).clamp(-1.0, 1.0).asin() } else { 0.0 };
        FlightData {
            altitude_ft,
            latitude_rad,
            longitude_rad,
            velocity_fps,
            alpha_rad,
            beta_rad,
            mach,
            qbar_psf,
            roll_rad,
            pitch_rad,
            heading_rad,
            flight_path_rad,
            climb_rate_fps,
            velocity_ned_fps: v_ned,
            air,
        }
    }
}

/// Angle of attack and sideslip (rad) of body-axis velocity components.
pub fn alpha_beta(u: f64, v: f64, w: f64) -> (f64, f64) {
    let speed = (u * u + v * v + w * w).sqrt();
    let beta = if speed > 0.0 { (v / speed).clamp(-1.0, 1.0).asin() } else { 0.0 };
    (w.atan2(u), beta)
}

/// Time derivatives of V, α, β from body velocity and its derivative.
pub fn wind_rates(v: &nalgebra::Vector3<f64>, vdot: &nalgebra::Vector3<f64>) -> (f64, f64, f64) {
    let speed = v.norm();
    let v_dot = v.dot(vdot) / speed;
    let alpha_dot = (v.x * vdot.z - v.z * vdot.x) / (v.x * v.x + v.z * v.z);
    let beta_dot = (speed * vdot.y - v.y * v_dot) / (speed * speed * (1.0 - (v.y / speed).powi(2)).sqrt());
    (v_dot, alpha_dot, beta_dot)
}
