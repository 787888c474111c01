//! The Earth: a non-rotating sphere with inverse-square gravity.
//!
//! Why non-rotating and spherical: the X-15's flights last minutes, so Earth rotation adds only
//! Coriolis terms of order 2Ω·V ≈ 0.03 g, but at 6,000 ft/s the curvature of the flight path over
//! a sphere relieves V²/r ≈ 5 % of gravity, which moves trim α — so curvature stays, rotation
//! goes. The radius is the U.S. Standard Atmosphere's effective radius r₀, so that geometric
//! altitude, the standard's geopotential altitude and gravity g₀(r₀/r)² are one consistent set.
//!
//! Frames: the inertial frame has its origin at the Earth's centre, z through the north pole,
//! x through latitude 0, longitude 0. The local frame is north-east-down (NED) at the vehicle.

use crate::atmosphere::R0_M;
use crate::units::{FT_PER_M, G0_FPS2};
use nalgebra::{Matrix3, Vector3};

/// Earth radius, ft (USSA-1976 effective radius r₀ = 6,356,766 m).
pub const RADIUS_FT: f64 = R0_M * FT_PER_M;

/// This Earth in [`crate::ellipsoid`]'s terms (a sphere of radius r₀, not rotating, GM = g₀ r₀²,
/// no J2): what a trajectory's Earth columns are computed over for a vehicle that flies it.
pub const MODEL: crate::ellipsoid::EarthModel =
    crate::ellipsoid::EarthModel { equatorial_radius_ft: RADIUS_FT, flattening: 0.0, rotation_rad_s: 0.0, gm_ft3_s2: G0_FPS2 * RADIUS_FT * RADIUS_FT, j2: 0.0 };

/// Gravitational acceleration magnitude at a distance from the centre, ft/s².
pub fn gravity_fps2(radius_ft: f64) -> f64 {
    let ratio = RADIUS_FT / radius_ft;
    G0_FPS2 * ratio * ratio
}

/// Gravity vector in the inertial frame at an inertial position, ft/s².
pub fn gravity_inertial(position_ft: &Vector3<f64>) -> Vector3<f64> {
    gravity_at(position_ft, position_ft.norm())
}

/// [`gravity_inertial`] when |position| is already known.
pub fn gravity_at(position_ft: &Vector3<f64>, radius_ft: f64) -> Vector3<f64> {
    // g₀ (R/r)² along −r/r, with one division: the plant evaluates this four times a step.
    let inverse_radius = 1.0 / radius_ft;
    let ratio = RADIUS_FT * inverse_radius;
    -position_ft * (G0_FPS2 * ratio * ratio * inverse_radius)
}

/// Geometric altitude above the sphere, ft.
pub fn altitude_ft(position_ft: &Vector3<f64>) -> f64 {
    position_ft.norm() - RADIUS_FT
}

/// Latitude and longitude (rad) of an inertial position.
pub fn latitude_longitude(position_ft: &Vector3<f64>) -> (f64, f64) {
    let p = position_ft;
    (p.z.atan2((p.x * p.x + p.y * p.y).sqrt()), p.y.atan2(p.x))
}

/// Inertial position at a latitude, longitude (rad) and altitude (ft).
pub fn position_at(latitude_rad: f64, longitude_rad: f64, altitude_ft: f64) -> Vector3<f64> {
    let r = RADIUS_FT + altitude_ft;
    let (sl, cl) = latitude_rad.sin_cos();
    let (so, co) = longitude_rad.sin_cos();
    Vector3::new(r * cl * co, r * cl * so, r * sl)
}

/// Rotation from inertial to local north-east-down axes at an inertial position: its rows are
/// the north, east and down unit vectors in inertial coordinates.
pub fn ned_from_inertial(position_ft: &Vector3<f64>) -> Matrix3<f64> {
    let (lat, lon) = latitude_longitude(position_ft);
    // On the sphere the local axes at (latitude, longitude) are the ellipsoid's at f = 0.
    crate::ellipsoid::EarthModel::ned_from_ecef(lat, lon)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_is_standard_at_the_surface_and_falls_with_altitude() {
        assert!((gravity_fps2(RADIUS_FT) - G0_FPS2).abs() < 1e-12);
        // 100,000 ft: (r0/(r0+h))² = 0.99045
        let ratio = gravity_fps2(RADIUS_FT + 100_000.0) / G0_FPS2;
        assert!((ratio - (RADIUS_FT / (RADIUS_FT + 100_000.0)).powi(2)).abs() < 1e-15);
        assert!((ratio - 0.990_45).abs() < 1e-4);
    }

    #[test]
    fn ned_is_orthonormal_and_down_points_to_the_centre() {
        let p = position_at(0.3, -1.2, 50_000.0);
        let c = ned_from_inertial(&p);
        assert!((c * c.transpose() - Matrix3::identity()).norm() < 1e-14);
        let down = c.row(2).transpose();
        assert!((down + p.normalize()).norm() < 1e-14);
        assert!((altitude_ft(&p) - 50_000.0).abs() < 1e-6);
        let (lat, lon) = latitude_longitude(&p);
        assert!((lat - 0.3).abs() < 1e-14 && (lon + 1.2).abs() < 1e-14);
    }
}
