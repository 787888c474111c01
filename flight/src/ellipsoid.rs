//! The Earth as NASA's 6-DOF check cases model it: an oblate ellipsoid (WGS-84), rotating at a
//! constant rate, with J2 gravitation; and the check cases' round Earth (f = 0) with
//! inverse-square gravitation, rotating or not.
//!
//! Frames: Earth-centred Earth-fixed (ECEF: x through latitude 0, longitude 0, z through the
//! north pole), rotating at ω about z relative to the inertial frame it coincides with at t = 0.
//! Geodetic latitude φ, longitude λ, height h above the ellipsoid, with e² = f (2 − f) and the
//! prime-vertical radius N = a / √(1 − e² sin² φ):
//!
//! ```text
//! x = (N + h) cos φ cos λ,   y = (N + h) cos φ sin λ,   z = (N (1 − e²) + h) sin φ
//! ```
//!
//! and back by Bowring's iteration on φ (started from the sphere's answer; each step
//! tan φ = (z + e² N sin φ) / p with p = √(x² + y²)), run until φ moves less than 10⁻¹⁵ rad and
//! then checked by mapping the answer forward again (it must land within 10⁻⁶ ft).
//!
//! J2 gravitation at r = (x, y, z), |r| = r (the Earth's oblateness to first order):
//!
//! ```text
//! g = −μ/r³ · [ x (1 + k (1 − 5 z²/r²)),  y (1 + k (1 − 5 z²/r²)),  z (1 + k (3 − 5 z²/r²)) ],
//! k = 3/2 · J2 · (a/r)²
//! ```
//!
//! Constants: WGS-84's a = 6,378,137 m, 1/f = 298.257223563, ω = 7.292115·10⁻⁵ rad/s and
//! μ = GM = 3.986004418·10¹⁴ m³/s² (NIMA TR8350.2, 3rd ed., 2000, table 3.1); J2 =
//! 1.08262982·10⁻³ and the round Earth's radius 20,902,255.199 ft and μ = 1.407644311·10¹⁶ ft³/s²
//! as the check cases give them (NASA/TM-2015-218675, vol. I, the Earth models of its
//! atmospheric cases). Feet are 0.3048 m exactly.

use crate::units::FT_PER_M;
use nalgebra::{Matrix3, Vector3};

/// An Earth model: its shape, its rotation and its gravitation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthModel {
    pub equatorial_radius_ft: f64,
    /// 0 for a sphere.
    pub flattening: f64,
    /// About the polar axis, rad/s (0: the Earth does not rotate).
    pub rotation_rad_s: f64,
    /// GM, ft³/s².
    pub gm_ft3_s2: f64,
    /// The second zonal harmonic (0: inverse-square gravitation).
    pub j2: f64,
}

/// WGS-84 (NIMA TR8350.2 table 3.1), with the check cases' J2.
pub const WGS84: EarthModel = EarthModel {
    equatorial_radius_ft: 6_378_137.0 * FT_PER_M,
    flattening: 1.0 / 298.257_223_563,
    rotation_rad_s: 7.292_115e-5,
    gm_ft3_s2: 3.986_004_418e14 * FT_PER_M * FT_PER_M * FT_PER_M,
    j2: 1.082_629_82e-3,
};

/// The check cases' round Earth (cases 4 and 5): a sphere with inverse-square gravitation, not
/// rotating (case 5 sets `rotation_rad_s` to WGS-84's).
pub const ROUND: EarthModel = EarthModel { equatorial_radius_ft: 20_902_255.199, flattening: 0.0, rotation_rad_s: 0.0, gm_ft3_s2: 1.407_644_311e16, j2: 0.0 };

/// A point on or above the Earth: geodetic latitude and longitude (rad), height above the
/// ellipsoid (ft).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    pub altitude_ft: f64,
}

/// A conversion that did not settle (only for points near the Earth's centre, where geodetic
/// coordinates mean nothing).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("no geodetic point maps to ({x_ft:.3}, {y_ft:.3}, {z_ft:.3}) ft within 1e-6 ft (it is {miss_ft:.3e} ft off)")]
pub struct GeodeticError {
    pub x_ft: f64,
    pub y_ft: f64,
    pub z_ft: f64,
    pub miss_ft: f64,
}

impl EarthModel {
    /// e² = f (2 − f).
    pub fn eccentricity_squared(&self) -> f64 {
        self.flattening * (2.0 - self.flattening)
    }

    /// The prime-vertical radius of curvature N at a latitude, ft.
    pub fn prime_vertical_radius_ft(&self, latitude_rad: f64) -> f64 {
        let s = latitude_rad.sin();
        self.equatorial_radius_ft / (1.0 - self.eccentricity_squared() * s * s).sqrt()
    }

    /// ECEF position of a geodetic point, ft.
    pub fn ecef_of(&self, g: &Geodetic) -> Vector3<f64> {
        let n = self.prime_vertical_radius_ft(g.latitude_rad);
        let (sl, cl) = g.latitude_rad.sin_cos();
        let (so, co) = g.longitude_rad.sin_cos();
        let horizontal = (n + g.altitude_ft) * cl;
        Vector3::new(horizontal * co, horizontal * so, (n * (1.0 - self.eccentricity_squared()) + g.altitude_ft) * sl)
    }

    /// The geodetic point of an ECEF position (Bowring's iteration, checked by mapping back).
    pub fn geodetic_of(&self, p: &Vector3<f64>) -> Result<Geodetic, GeodeticError> {
        let e2 = self.eccentricity_squared();
        let horizontal = (p.x * p.x + p.y * p.y).sqrt();
        let longitude_rad = p.y.atan2(p.x);
        let mut latitude_rad = p.z.atan2(horizontal * (1.0 - e2));
        for _ in 0..50 {
            let n = self.prime_vertical_radius_ft(latitude_rad);
            let next = (p.z + e2 * n * latitude_rad.sin()).atan2(horizontal);
            let settled = (next - latitude_rad).abs() < 1e-15;
            latitude_rad = next;
            if settled {
                break;
            }
        }
        let (sl, cl) = latitude_rad.sin_cos();
        let n = self.prime_vertical_radius_ft(latitude_rad);
        // Height from whichever of the two relations is well conditioned at this latitude.
        let altitude_ft = if cl.abs() > 0.5 { horizontal / cl - n } else { p.z / sl - n * (1.0 - e2) };
        let g = Geodetic { latitude_rad, longitude_rad, altitude_ft };
        let miss_ft = (self.ecef_of(&g) - p).norm();
        if miss_ft.is_nan() || miss_ft > 1e-6 {
            return Err(GeodeticError { x_ft: p.x, y_ft: p.y, z_ft: p.z, miss_ft });
        }
        Ok(g)
    }

    /// Gravitation (the mass attraction alone: no centrifugal term) at an ECEF position, ft/s²,
    /// in ECEF axes.
    #[inline]
    pub fn gravitation_ecef(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let r2 = p.norm_squared();
        let r = r2.sqrt();
        let mu_r3 = self.gm_ft3_s2 / (r2 * r);
        let k = 1.5 * self.j2 * self.equatorial_radius_ft * self.equatorial_radius_ft / r2;
        let z2 = p.z * p.z / r2;
        let horizontal = 1.0 + k * (1.0 - 5.0 * z2);
        Vector3::new(-mu_r3 * p.x * horizontal, -mu_r3 * p.y * horizontal, -mu_r3 * p.z * (1.0 + k * (3.0 - 5.0 * z2)))
    }

    /// Rotation from ECEF to the local north-east-down axes at a geodetic latitude and
    /// longitude (down along the ellipsoid's normal): its rows are north, east and down.
    #[inline]
    pub fn ned_from_ecef(latitude_rad: f64, longitude_rad: f64) -> Matrix3<f64> {
        let (sl, cl) = latitude_rad.sin_cos();
        let (so, co) = longitude_rad.sin_cos();
        Matrix3::new(
            -sl * co,
            -sl * so,
            cl, //
            -so,
            co,
            0.0, //
            -cl * co,
            -cl * so,
            -sl,
        )
    }

    /// The Earth's angular velocity in ECEF (and inertial) axes, rad/s.
    pub fn rotation(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.rotation_rad_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// WGS-84's derived constants (NIMA TR8350.2 table 3.3): the polar radius b = a (1 − f)
    /// = 6,356,752.3142 m and e² = 6.69437999014·10⁻³.
    #[test]
    fn the_ellipsoid_has_wgs84s_derived_constants() {
        let b_m = WGS84.equatorial_radius_ft * (1.0 - WGS84.flattening) / FT_PER_M;
        assert!((b_m - 6_356_752.314_2).abs() < 1e-4, "{b_m}");
        assert!((WGS84.eccentricity_squared() - 6.694_379_990_14e-3).abs() < 1e-14);
        let pole = WGS84.ecef_of(&Geodetic { latitude_rad: std::f64::consts::FRAC_PI_2, longitude_rad: 0.0, altitude_ft: 0.0 });
        assert!((pole.z / FT_PER_M - 6_356_752.314_2).abs() < 1e-4);
    }

    #[test]
    fn geodetic_points_round_trip_through_ecef_from_the_equator_to_the_poles() {
        for lat_deg in [-90.0, -89.999, -60.0, -1e-9, 0.0, 30.0, 45.0, 89.0, 90.0] {
            for h in [-1_000.0, 0.0, 30_000.0, 1e6] {
                let g = Geodetic { latitude_rad: f64::to_radians(lat_deg), longitude_rad: 2.0, altitude_ft: h };
                let back = WGS84.geodetic_of(&WGS84.ecef_of(&g)).unwrap();
                assert!((back.latitude_rad - g.latitude_rad).abs() < 1e-13, "{lat_deg} {h}: {back:?}");
                assert!((back.altitude_ft - h).abs() < 1e-6, "{lat_deg} {h}: {back:?}");
                if lat_deg.abs() < 90.0 {
                    assert!((back.longitude_rad - 2.0).abs() < 1e-13);
                }
            }
        }
    }

    /// NASA's check case 1 at t = 0 (30,000 ft over latitude 0, longitude 0): its simulations'
    /// position 2.09556463253·10⁷ ft from the centre and local gravity 32.1065360 ft/s²
    /// (sim 3: 32.1065359518; sims 1 and 2 agree to 5·10⁻⁷).
    #[test]
    fn j2_gravitation_at_check_case_1s_start_is_what_nasas_simulations_give() {
        let p = WGS84.ecef_of(&Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: 30_000.0 });
        assert!((p.x - 2.095_564_632_54e7).abs() < 0.01 && p.y == 0.0 && p.z.abs() < 1e-9, "{p}");
        let g = WGS84.gravitation_ecef(&p);
        assert!((g.norm() - 32.106_535_951_8).abs() < 1e-9, "{}", g.norm());
        assert!(g.y == 0.0 && g.z.abs() < 1e-12);
    }

    /// Off the equator J2 pulls toward the equatorial plane: the gravitation is not radial; over
    /// a pole it is weaker than μ/r² by 3 J2 (a/r)², over the equator stronger by 3/2 J2 (a/r)².
    #[test]
    fn j2_gravitation_bends_toward_the_equator_and_is_weaker_over_the_poles() {
        let p = WGS84.ecef_of(&Geodetic { latitude_rad: 45f64.to_radians(), longitude_rad: 0.0, altitude_ft: 0.0 });
        let g = WGS84.gravitation_ecef(&p);
        let radial = -p.normalize();
        assert!(g.normalize().dot(&radial) < 1.0 - 1e-8, "not radial");
        let pole = Vector3::new(0.0, 0.0, 2.1e7);
        let gp = WGS84.gravitation_ecef(&pole);
        let ratio = gp.norm() / (WGS84.gm_ft3_s2 / (2.1e7 * 2.1e7));
        let a_r = WGS84.equatorial_radius_ft / 2.1e7;
        assert!((ratio - (1.0 - 1.5 * WGS84.j2 * a_r * a_r * 2.0)).abs() < 1e-15, "{ratio}");
    }

    #[test]
    fn the_round_earth_is_a_sphere_with_inverse_square_gravitation() {
        let p = ROUND.ecef_of(&Geodetic { latitude_rad: 0.3, longitude_rad: -1.0, altitude_ft: 30_000.0 });
        assert!((p.norm() - (20_902_255.199 + 30_000.0)).abs() < 1e-6);
        let g = ROUND.gravitation_ecef(&p);
        assert!((g.norm() - 1.407_644_311e16 / p.norm_squared()).abs() < 1e-12);
        assert!((g.normalize() + p.normalize()).norm() < 1e-15);
    }
}
