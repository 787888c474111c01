//! The XLR-99 rocket engine (LOX / anhydrous ammonia).
//!
//! Thrust = throttle · T_vac − p∞ · A_e: the momentum thrust scales with propellant flow (the
//! throttle), the pressure term with ambient pressure. The two constants are fixed by published
//! figures (data sheet section 4): maximum thrust 57,000 lbf at 45,000 ft, and specific impulse
//! 279 s in vacuum against 239 s at sea level. The Isp ratio gives A_e·p_SL = (1 − 239/279)·T_vac;
//! with the 45,000 ft point that fixes T_vac ≈ 58,200 lbf and A_e ≈ 3.9 ft². (JSBSim's nozzle,
//! A_e = 8.04 ft², loses twice as much at sea level; the published Isp pair is preferred.)
//!
//! The lit range is 50–100 % (Wikipedia / Astronautix XLR-99 pages); a command below 50 %
//! shuts the engine down, as the real engine could not hold thrust below its minimum.
//! The thrust line passes through the CG: NASA CR-2144's offsets (Lzp = −2.2 ft) are transcribed
//! second-hand with an unverified sign convention, and at full thrust they would move Cm by
//! ~0.14 — more than the whole trim range — so they are left out until verified.

use crate::atmosphere;

/// Specific impulse in vacuum, s.
pub const ISP_VACUUM_S: f64 = 279.0;
/// Specific impulse at sea level, s.
pub const ISP_SEA_LEVEL_S: f64 = 239.0;
/// Maximum thrust and the altitude it is quoted at.
pub const MAX_THRUST_LBF: f64 = 57_000.0;
pub const MAX_THRUST_ALTITUDE_FT: f64 = 45_000.0;
/// Lowest lit throttle setting (fraction of rated flow).
pub const MIN_LIT_THROTTLE: f64 = 0.5;

/// The engine model's two constants, derived from the published figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Xlr99 {
    /// Vacuum thrust at 100 % throttle, lbf.
    pub vacuum_thrust_lbf: f64,
    /// Nozzle exit area, ft².
    pub exit_area_ft2: f64,
}

impl Default for Xlr99 {
    fn default() -> Self {
        let p_sl = atmosphere::at_altitude_ft(0.0).pressure_psf;
        let p_max = atmosphere::at_altitude_ft(MAX_THRUST_ALTITUDE_FT).pressure_psf;
        let loss_fraction = 1.0 - ISP_SEA_LEVEL_S / ISP_VACUUM_S; // A_e p_SL / T_vac
        let vacuum_thrust_lbf = MAX_THRUST_LBF / (1.0 - loss_fraction * p_max / p_sl);
        Self { vacuum_thrust_lbf, exit_area_ft2: loss_fraction * vacuum_thrust_lbf / p_sl }
    }
}

impl Xlr99 {
    /// Whether a throttle command lights the engine.
    pub fn is_lit(throttle: f64) -> bool {
        throttle >= MIN_LIT_THROTTLE
    }

    /// Thrust along the body x axis, lbf, at a throttle command (fraction of rated flow) and
    /// ambient pressure. Commands above 1 are held at 1.
    pub fn thrust_lbf(&self, throttle: f64, ambient_pressure_psf: f64) -> f64 {
        if !Self::is_lit(throttle) {
            return 0.0;
        }
        (throttle.min(1.0) * self.vacuum_thrust_lbf - ambient_pressure_psf * self.exit_area_ft2).max(0.0)
    }

    /// Propellant weight flow, lb/s (momentum thrust / vacuum Isp).
    pub fn propellant_flow_lbps(&self, throttle: f64) -> f64 {
        if Self::is_lit(throttle) {
            throttle.min(1.0) * self.vacuum_thrust_lbf / ISP_VACUUM_S
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_the_published_figures() {
        let e = Xlr99::default();
        let p45 = atmosphere::at_altitude_ft(MAX_THRUST_ALTITUDE_FT).pressure_psf;
        assert!((e.thrust_lbf(1.0, p45) - 57_000.0).abs() < 1e-6);
        let p_sl = atmosphere::at_altitude_ft(0.0).pressure_psf;
        // Isp = T / ṁ reproduces both published values.
        let flow = e.propellant_flow_lbps(1.0);
        assert!((e.thrust_lbf(1.0, 0.0) / flow - 279.0).abs() < 1e-9);
        assert!((e.thrust_lbf(1.0, p_sl) / flow - 239.0).abs() < 1e-9);
        // ≈ 204–210 lb/s ("more than 10,000 lb/min"), A_e ≈ 3.9 ft².
        assert!(flow > 10_000.0 / 60.0 && flow < 215.0, "{flow}");
        assert!((e.exit_area_ft2 - 3.9).abs() < 0.1, "{}", e.exit_area_ft2);
        assert_eq!(e.thrust_lbf(0.49, 0.0), 0.0);
    }
}
