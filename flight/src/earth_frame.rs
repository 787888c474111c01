//! A body's inertial state seen from a rotating Earth ([`crate::ellipsoid`]'s models): where it
//! is over the ellipsoid, how fast it moves relative to the ground, its attitude relative to the
//! local horizon, and the gravitation that acts on it — and the inertial state of a body given in
//! those terms.
//!
//! The state stays inertial ([`crate::state`]): position in the inertial frame that coincides
//! with Earth-centred Earth-fixed (ECEF) axes at t = 0, velocity relative to that frame in body
//! axes, attitude body → inertial, rates relative to it. The Earth turns at ω about z, so at time
//! t, with θ = ω t:
//!
//! ```text
//! r_e = C_ei r_i,   C_ei = [ cos θ  sin θ  0 ; −sin θ  cos θ  0 ; 0  0  1 ]
//! v_e = C_ei (v_i − ω × r_i)                  (velocity relative to the ground, ECEF axes)
//! v_n = C_ne(φ, λ) v_e                        (north, east, down)
//! C_bn = (C_ne C_ei C_ib)ᵀ  → ψ, θ, φ (3-2-1)  (attitude relative to the local horizon)
//! g_i = C_eiᵀ g_e(r_e)                        (gravitation, the mass attraction alone)
//! ```
//!
//! The equations of motion ([`crate::eom`]) then hold as they are: in the inertial frame there is
//! no centrifugal or Coriolis term, and the gravitation is the attraction alone. Over a
//! non-rotating Earth (ω = 0) the inertial and Earth-fixed frames are one. This is the
//! formulation of NASA's 6-DOF check cases (NASA/TM-2015-218675, vol. I, §B: equations of
//! motion in the inertial frame, outputs relative to the rotating Earth).

use crate::airdata::FlightData;
use crate::atmosphere::Air;
use crate::ellipsoid::{EarthModel, Geodetic, GeodeticError};
use crate::error::FlightError;
use crate::state::{body_from_ned_euler, euler_of, State};
use crate::turbulence::Wind;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// The mean wind: towards north, east and down, ft/s, linear in the geodetic height
/// (`at_zero_fps + per_ft × h`): steady when `per_ft` is zero, the check cases' shear otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeanWind {
    pub at_zero_fps: Vector3<f64>,
    pub per_ft: Vector3<f64>,
}

impl MeanWind {
    /// No mean wind.
    pub const CALM: MeanWind = MeanWind { at_zero_fps: Vector3::new(0.0, 0.0, 0.0), per_ft: Vector3::new(0.0, 0.0, 0.0) };

    pub fn at(&self, altitude_ft: f64) -> Vector3<f64> {
        self.at_zero_fps + self.per_ft * altitude_ft
    }
}

/// A body's motion relative to the air that turns with the Earth, blows with a mean wind and
/// gusts ([`air_relative`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirRelative {
    /// Velocity relative to the air, body axes, ft/s.
    pub velocity_body_fps: Vector3<f64>,
    /// Body rates relative to the air (what rotary damping sees), rad/s.
    pub rates_body_rad_s: Vector3<f64>,
    /// Where the body is over the Earth (None near its centre, where nothing is).
    pub over: Option<Geodetic>,
    /// Rotation from the local north-east-down axes to body axes.
    pub body_from_ned: Matrix3<f64>,
}

impl AirRelative {
    /// The height above the Earth, ft (NaN where there is none).
    pub fn altitude_ft(&self) -> f64 {
        self.over.map_or(f64::NAN, |a| a.altitude_ft)
    }
}

/// The motion of `s` relative to the air over `earth` in the mean wind and the gusts:
///
/// ```text
/// v_air = C_bi (v_i − ω × r − C_in w(h)) − v_gust,   ω_air = ω_b − C_bi ω − ω_gust
/// ```
///
/// Because both of [`crate::ellipsoid`]'s Earths are symmetric about the pole, the local axes
/// and ω × r at an inertial position are what they are at the Earth-fixed one turned by ω t: no
/// clock is needed (only the longitude a trajectory shows is turned back by ω t).
#[inline]
pub fn air_relative(earth: &EarthModel, wind: &MeanWind, s: &State, gust: &Wind) -> AirRelative {
    let over = earth.geodetic_of(&s.position_ft).ok();
    let at = over.unwrap_or(Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: f64::NAN });
    let ned_from_inertial = EarthModel::ned_from_ecef(at.latitude_rad, at.longitude_rad);
    let inertial_from_body = s.unit_attitude().to_rotation_matrix().into_inner();
    let air_inertial = inertial_from_body * s.velocity_body_fps - earth.rotation().cross(&s.position_ft) - ned_from_inertial.transpose() * wind.at(at.altitude_ft);
    let body_from_inertial = inertial_from_body.transpose();
    AirRelative {
        velocity_body_fps: body_from_inertial * air_inertial - gust.velocity_body_fps,
        rates_body_rad_s: s.rates_body_rad_s - body_from_inertial * earth.rotation() - gust.rates_body_rad_s,
        over,
        body_from_ned: body_from_inertial * ned_from_inertial.transpose(),
    }
}

/// What an engineer reads of `s` over `earth`, its motion relative to the air `rel` and the air
/// `air` at its height: air data relative to the air, attitude relative to the local horizon,
/// flight path and velocity relative to the ground.
pub fn flight_data(earth: &EarthModel, s: &State, rel: &AirRelative, air: Air) -> FlightData {
    let v = &rel.velocity_body_fps;
    let velocity_fps = v.norm();
    let (alpha_rad, beta_rad) = crate::airdata::alpha_beta(v.x, v.y, v.z);
    let (roll_rad, pitch_rad, heading_rad) = euler_of(&rel.body_from_ned);
    let inertial_from_body = s.unit_attitude().to_rotation_matrix().into_inner();
    let ground = rel.body_from_ned.transpose() * inertial_from_body.transpose() * (inertial_from_body * s.velocity_body_fps - earth.rotation().cross(&s.position_ft));
    let climb_rate_fps = -ground.z;
    let ground_speed = ground.norm();
    let flight_path_rad = if ground_speed > 0.0 { (climb_rate_fps / ground_speed).clamp(-1.0, 1.0).asin() } else { 0.0 };
    FlightData {
        altitude_ft: rel.altitude_ft(),
        latitude_rad: rel.over.map_or(f64::NAN, |a| a.latitude_rad),
        longitude_rad: rel.over.map_or(f64::NAN, |a| a.longitude_rad),
        velocity_fps,
        alpha_rad,
        beta_rad,
        mach: velocity_fps / air.sound_speed_fps,
        qbar_psf: 0.5 * air.density_slug_ft3 * velocity_fps * velocity_fps,
        roll_rad,
        pitch_rad,
        heading_rad,
        flight_path_rad,
        climb_rate_fps,
        velocity_ned_fps: ground,
        air,
    }
}

/// The height of `s` above `earth`, ft (NaN near the Earth's centre, where there is none).
pub fn height_ft(earth: &EarthModel, s: &State) -> f64 {
    earth.geodetic_of(&s.position_ft).map_or(f64::NAN, |a| a.altitude_ft)
}

/// What a step over `earth` needs first: a point over it (a state near the Earth's centre has
/// none, and no step is taken from it).
pub fn check_over(earth: &EarthModel, s: &State) -> Result<(), FlightError> {
    match earth.geodetic_of(&s.position_ft) {
        Ok(_) => Ok(()),
        Err(_) => Err(FlightError::NonFinite { what: "geodetic position", context: format!("({:.1}, {:.1}, {:.1}) ft", s.position_ft.x, s.position_ft.y, s.position_ft.z) }),
    }
}

/// Rotation from inertial to ECEF axes `t_s` after the two coincided.
pub fn ecef_from_inertial(earth: &EarthModel, t_s: f64) -> Matrix3<f64> {
    let (s, c) = (earth.rotation_rad_s * t_s).sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Gravitation at an inertial position at time `t_s`, in inertial axes, ft/s².
#[inline]
pub fn gravitation_inertial(earth: &EarthModel, position_ft: &Vector3<f64>, t_s: f64) -> Vector3<f64> {
    let c_ei = ecef_from_inertial(earth, t_s);
    c_ei.transpose() * earth.gravitation_ecef(&(c_ei * position_ft))
}

/// A body as a check case starts it (at t = 0): where, its velocity relative to the ground, its
/// attitude relative to the local horizon, and its rates relative to the inertial frame (as the
/// cases specify them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthStart {
    pub at: Geodetic,
    /// North, east, down, relative to the ground, ft/s.
    pub velocity_ned_fps: Vector3<f64>,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub heading_rad: f64,
    /// Body axes, relative to the inertial frame, rad/s.
    pub rates_body_rad_s: Vector3<f64>,
}

/// What a body's state is over the Earth at time t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthView {
    pub at: Geodetic,
    pub position_ecef_ft: Vector3<f64>,
    /// Relative to the ground: north, east, down, ft/s.
    pub velocity_ned_fps: Vector3<f64>,
    /// Relative to the local north-east-down axes (3-2-1).
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub heading_rad: f64,
    /// Rotation from north-east-down to body axes.
    pub body_from_ned: Matrix3<f64>,
    /// The gravitation's magnitude, ft/s².
    pub gravitation_fps2: f64,
}

impl EarthStart {
    /// The inertial state of the body at t = 0 (surfaces 0, weight `weight_lb`).
    pub fn state(&self, earth: &EarthModel, weight_lb: f64) -> State {
        let position_ft = earth.ecef_of(&self.at);
        let ned_from_ecef = EarthModel::ned_from_ecef(self.at.latitude_rad, self.at.longitude_rad);
        let inertial_from_body = ned_from_ecef.transpose() * body_from_ned_euler(self.roll_rad, self.pitch_rad, self.heading_rad).transpose();
        let velocity_inertial = ned_from_ecef.transpose() * self.velocity_ned_fps + earth.rotation().cross(&position_ft);
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(inertial_from_body));
        State {
            position_ft,
            velocity_body_fps: inertial_from_body.transpose() * velocity_inertial,
            attitude: q.into_inner(),
            rates_body_rad_s: self.rates_body_rad_s,
            surfaces_rad: [0.0; 3],
            weight_lb,
        }
    }
}

impl EarthView {
    /// The state `s` at time `t_s` seen from the Earth.
    pub fn of(earth: &EarthModel, s: &State, t_s: f64) -> Result<EarthView, GeodeticError> {
        let c_ei = ecef_from_inertial(earth, t_s);
        let inertial_from_body = s.unit_attitude().to_rotation_matrix().into_inner();
        let position_ecef_ft = c_ei * s.position_ft;
        let at = earth.geodetic_of(&position_ecef_ft)?;
        let ned_from_ecef = EarthModel::ned_from_ecef(at.latitude_rad, at.longitude_rad);
        let velocity_inertial = inertial_from_body * s.velocity_body_fps;
        let velocity_ecef = c_ei * (velocity_inertial - earth.rotation().cross(&s.position_ft));
        let body_from_ned = (ned_from_ecef * c_ei * inertial_from_body).transpose();
        let (roll_rad, pitch_rad, heading_rad) = euler_of(&body_from_ned);
        Ok(EarthView {
            at,
            position_ecef_ft,
            velocity_ned_fps: ned_from_ecef * velocity_ecef,
            roll_rad,
            pitch_rad,
            heading_rad,
            body_from_ned,
            gravitation_fps2: earth.gravitation_ecef(&position_ecef_ft).norm(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ellipsoid::WGS84;

    fn start() -> EarthStart {
        EarthStart {
            at: Geodetic { latitude_rad: 0.6, longitude_rad: -1.9, altitude_ft: 30_000.0 },
            velocity_ned_fps: Vector3::new(120.0, -340.0, 55.0),
            roll_rad: 0.4,
            pitch_rad: -0.2,
            heading_rad: 2.5,
            rates_body_rad_s: Vector3::new(0.1, -0.2, 0.3),
        }
    }

    #[test]
    fn a_start_seen_from_the_earth_is_the_start_given() {
        let st = start();
        let v = EarthView::of(&WGS84, &st.state(&WGS84, 1.0), 0.0).unwrap();
        assert!((v.at.latitude_rad - st.at.latitude_rad).abs() < 1e-13 && (v.at.longitude_rad - st.at.longitude_rad).abs() < 1e-13);
        assert!((v.at.altitude_ft - st.at.altitude_ft).abs() < 1e-6, "{}", v.at.altitude_ft);
        assert!((v.velocity_ned_fps - st.velocity_ned_fps).norm() < 1e-9, "{}", v.velocity_ned_fps);
        for (got, want) in [(v.roll_rad, st.roll_rad), (v.pitch_rad, st.pitch_rad), (v.heading_rad, st.heading_rad)] {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn a_body_at_rest_on_the_turning_earth_stays_over_its_point_and_the_frames_turn_by_omega_t() {
        // At rest relative to the ground: its inertial position turns with the Earth, so that
        // seen from the Earth it has not moved after a quarter of a day.
        let st = EarthStart { velocity_ned_fps: Vector3::zeros(), ..start() };
        let s0 = st.state(&WGS84, 1.0);
        let t = std::f64::consts::FRAC_PI_2 / WGS84.rotation_rad_s;
        let turned = Rotation3::from_axis_angle(&Vector3::z_axis(), WGS84.rotation_rad_s * t);
        let moved =
            State { position_ft: turned * s0.position_ft, attitude: (UnitQuaternion::from_rotation_matrix(&turned) * s0.unit_attitude()).into_inner(), velocity_body_fps: s0.velocity_body_fps, ..s0 };
        let v = EarthView::of(&WGS84, &moved, t).unwrap();
        assert!((v.at.longitude_rad - st.at.longitude_rad).abs() < 1e-12 && (v.at.altitude_ft - st.at.altitude_ft).abs() < 1e-6);
        assert!(v.velocity_ned_fps.norm() < 1e-9, "{}", v.velocity_ned_fps);
        assert!((v.heading_rad - st.heading_rad).abs() < 1e-12);
        // The inertial velocity of a point at rest is ω × r: |ω| (N + h) cos φ.
        let speed = (s0.velocity_body_fps).norm();
        let n = WGS84.prime_vertical_radius_ft(st.at.latitude_rad);
        assert!((speed - WGS84.rotation_rad_s * (n + st.at.altitude_ft) * st.at.latitude_rad.cos()).abs() < 1e-9);
        // And the gravitation turns with the Earth: the same magnitude, the same direction over it.
        let g0 = gravitation_inertial(&WGS84, &s0.position_ft, 0.0);
        let gt = gravitation_inertial(&WGS84, &moved.position_ft, t);
        assert!((turned * g0 - gt).norm() < 1e-12 * g0.norm());
    }
}
