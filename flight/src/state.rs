//! The plant's state, and its conversion from the flight condition a user describes.
//!
//! The state is inertial, as a rigid body's equations are simplest there: position from the
//! Earth's centre, velocity and angular rate in body axes, attitude as the unit quaternion that
//! rotates body vectors into the inertial frame. Altitude, α, β, Euler angles and flight-path
//! angle are *outputs* derived from it ([`crate::airdata`]), never integrated themselves.

use crate::earth;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Number of scalars in [`State`].
pub const STATE_LEN: usize = 17;

/// Everything the plant integrates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Position in the inertial frame, ft.
    pub position_ft: Vector3<f64>,
    /// Velocity relative to the (non-rotating) Earth, in body axes (u, v, w), ft/s; relative to
    /// the air once the wind ([`crate::Wind`]) is subtracted.
    pub velocity_body_fps: Vector3<f64>,
    /// Rotation body → inertial (kept at unit norm by the integrator).
    pub attitude: Quaternion<f64>,
    /// Angular rate relative to the inertial frame, body axes (p, q, r), rad/s.
    pub rates_body_rad_s: Vector3<f64>,
    /// Surface positions, rad: left tail, right tail, rudder.
    pub surfaces_rad: [f64; 3],
    /// Gross weight, lb (changes only with a burning mass model).
    pub weight_lb: f64,
}

impl State {
    /// `self + h·k`, componentwise: the RK4 stage update (k is a time derivative).
    #[inline(always)]
    pub fn axpy(&self, h: f64, k: &State) -> State {
        let mut surfaces_rad = self.surfaces_rad;
        for (s, d) in surfaces_rad.iter_mut().zip(&k.surfaces_rad) {
            *s += h * d;
        }
        State {
            position_ft: self.position_ft + k.position_ft * h,
            velocity_body_fps: self.velocity_body_fps + k.velocity_body_fps * h,
            attitude: self.attitude + k.attitude * h,
            rates_body_rad_s: self.rates_body_rad_s + k.rates_body_rad_s * h,
            surfaces_rad,
            weight_lb: self.weight_lb + h * k.weight_lb,
        }
    }

    /// The RK4 update s + dt/6·(k1 + 2 k2 + 2 k3 + k4) in one pass over the fields.
    #[inline(always)]
    pub fn rk4_combine(s: &State, dt: f64, k: [&State; 4]) -> State {
        let h = dt / 6.0;
        let mix = |a: f64, b: f64, c: f64, d: f64| a + 2.0 * b + 2.0 * c + d;
        let mut surfaces_rad = s.surfaces_rad;
        for (i, x) in surfaces_rad.iter_mut().enumerate() {
            *x += h * mix(k[0].surfaces_rad[i], k[1].surfaces_rad[i], k[2].surfaces_rad[i], k[3].surfaces_rad[i]);
        }
        State {
            position_ft: s.position_ft + (k[0].position_ft + (k[1].position_ft + k[2].position_ft) * 2.0 + k[3].position_ft) * h,
            velocity_body_fps: s.velocity_body_fps + (k[0].velocity_body_fps + (k[1].velocity_body_fps + k[2].velocity_body_fps) * 2.0 + k[3].velocity_body_fps) * h,
            attitude: s.attitude + (k[0].attitude + (k[1].attitude + k[2].attitude) * 2.0 + k[3].attitude) * h,
            rates_body_rad_s: s.rates_body_rad_s + (k[0].rates_body_rad_s + (k[1].rates_body_rad_s + k[2].rates_body_rad_s) * 2.0 + k[3].rates_body_rad_s) * h,
            surfaces_rad,
            weight_lb: s.weight_lb + h * mix(k[0].weight_lb, k[1].weight_lb, k[2].weight_lb, k[3].weight_lb),
        }
    }

    pub fn to_array(&self) -> [f64; STATE_LEN] {
        let (p, v, q, w, d) = (&self.position_ft, &self.velocity_body_fps, &self.attitude, &self.rates_body_rad_s, &self.surfaces_rad);
        [p.x, p.y, p.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k, w.x, w.y, w.z, d[0], d[1], d[2], self.weight_lb]
    }

    pub fn from_array(a: &[f64; STATE_LEN]) -> State {
        State {
            position_ft: Vector3::new(a[0], a[1], a[2]),
            velocity_body_fps: Vector3::new(a[3], a[4], a[5]),
            attitude: Quaternion::new(a[6], a[7], a[8], a[9]),
            rates_body_rad_s: Vector3::new(a[10], a[11], a[12]),
            surfaces_rad: [a[13], a[14], a[15]],
            weight_lb: a[16],
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// The attitude as a unit quaternion (normalising any integration drift).
    #[inline(always)]
    pub fn unit_attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(self.attitude)
    }

    /// Rotation from the local north-east-down frame to body axes.
    pub fn body_from_ned(&self) -> Matrix3<f64> {
        let body_from_inertial = self.unit_attitude().to_rotation_matrix().into_inner().transpose();
        body_from_inertial * earth::ned_from_inertial(&self.position_ft).transpose()
    }
}

/// A flight condition in the terms a user gives it: where, how fast, in what attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightCondition {
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    pub altitude_ft: f64,
    /// True airspeed (= inertial speed: the air is still over a non-rotating Earth), ft/s.
    pub velocity_fps: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    /// Euler angles relative to local north-east-down (3-2-1: heading, pitch, roll).
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub heading_rad: f64,
    /// Body rates relative to the inertial frame, rad/s.
    pub rates_body_rad_s: Vector3<f64>,
    pub surfaces_rad: [f64; 3],
    pub weight_lb: f64,
}

/// Body ← NED rotation for 3-2-1 Euler angles.
pub fn body_from_ned_euler(roll: f64, pitch: f64, heading: f64) -> Matrix3<f64> {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = heading.sin_cos();
    Matrix3::new(
        ct * cp,
        ct * sp,
        -st, //
        sf * st * cp - cf * sp,
        sf * st * sp + cf * cp,
        sf * ct, //
        cf * st * cp + sf * sp,
        cf * st * sp - sf * cp,
        cf * ct,
    )
}

/// Euler angles (roll, pitch, heading) of a body ← NED rotation.
pub fn euler_of(body_from_ned: &Matrix3<f64>) -> (f64, f64, f64) {
    let c = body_from_ned;
    let pitch = (-c[(0, 2)]).clamp(-1.0, 1.0).asin();
    (c[(1, 2)].atan2(c[(2, 2)]), pitch, c[(0, 1)].atan2(c[(0, 0)]))
}

/// Body-axis velocity components of a speed at (α, β).
pub fn body_velocity(velocity_fps: f64, alpha_rad: f64, beta_rad: f64) -> Vector3<f64> {
    let (sa, ca) = alpha_rad.sin_cos();
    let (sb, cb) = beta_rad.sin_cos();
    Vector3::new(velocity_fps * ca * cb, velocity_fps * sb, velocity_fps * sa * cb)
}

impl From<&FlightCondition> for State {
    fn from(fc: &FlightCondition) -> State {
        let position_ft = earth::position_at(fc.latitude_rad, fc.longitude_rad, fc.altitude_ft);
        let inertial_from_ned = earth::ned_from_inertial(&position_ft).transpose();
        let inertial_from_body = inertial_from_ned * body_from_ned_euler(fc.roll_rad, fc.pitch_rad, fc.heading_rad).transpose();
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(inertial_from_body));
        State {
            position_ft,
            velocity_body_fps: body_velocity(fc.velocity_fps, fc.alpha_rad, fc.beta_rad),
            attitude: q.into_inner(),
            rates_body_rad_s: fc.rates_body_rad_s,
            surfaces_rad: fc.surfaces_rad,
            weight_lb: fc.weight_lb,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airdata::FlightData;

    #[test]
    fn flight_condition_round_trips_through_the_state() {
        let fc = FlightCondition {
            latitude_rad: 0.4,
            longitude_rad: -2.0,
            altitude_ft: 60_000.0,
            velocity_fps: 1_936.0,
            alpha_rad: 0.07,
            beta_rad: -0.02,
            roll_rad: 0.3,
            pitch_rad: 0.15,
            heading_rad: 1.1,
            rates_body_rad_s: Vector3::new(0.01, 0.02, 0.03),
            surfaces_rad: [0.1, -0.1, 0.0],
            weight_lb: 15_560.0,
        };
        let s = State::from(&fc);
        let d = FlightData::of(&s);
        for (got, want) in [
            (d.altitude_ft, fc.altitude_ft),
            (d.velocity_fps, fc.velocity_fps),
            (d.alpha_rad, fc.alpha_rad),
            (d.beta_rad, fc.beta_rad),
            (d.roll_rad, fc.roll_rad),
            (d.pitch_rad, fc.pitch_rad),
            (d.heading_rad, fc.heading_rad),
            (d.latitude_rad, fc.latitude_rad),
            (d.longitude_rad, fc.longitude_rad),
        ] {
            assert!((got - want).abs() < 1e-9 * want.abs().max(1.0), "{got} vs {want}");
        }
        assert_eq!(State::from_array(&s.to_array()), s);
    }
}
