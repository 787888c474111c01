//! Control surfaces: the left and right all-moving horizontal tails and the rudder, their
//! actuators (first-order lag with rate and position limits) and the fault hooks.
//!
//! The controller speaks in channels, as the paper does: δe (symmetric stabilizer), δa
//! (differential, the paper's half difference) and δr. The channels are saturated at the
//! channel limits, mixed into surface commands δL = δe + δa, δR = δe − δa, clamped at each
//! surface's own limits, and followed by the actuators. The aerodynamics see the *effective*
//! channels recombined from the surface positions after faults:
//!
//! ```text
//! δe_eff = λe·(ηL δL + ηR δR)/2     δa_eff = λa·(ηL δL − ηR δR)/2     δr_eff = λr·ηr δr
//! ```
//!
//! Λ = diag(λa, λe, λr) is the paper's loss of channel effectiveness; η is per surface (a
//! damaged right tail at 0.8 couples roll and pitch); a stuck surface holds its position.
//!
//! Actuator bandwidth and rate limits of the X-15 are not in the public reports at hand (the
//! MH-96 report, NASA TN D-6208, would have them); the defaults are assumptions, stated in
//! [`ActuatorConfig::default`], and every one is configurable.

use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

/// Surface index order used by every per-surface array.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;
pub const RUDDER: usize = 2;

/// Commands from the controller: channel deflections (rad) and throttle (fraction).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controls {
    /// δe, positive leading edge up (nose down).
    pub elevator_rad: f64,
    /// δa = (δL − δR)/2, positive left trailing edge down (roll right).
    pub aileron_rad: f64,
    /// δr, positive trailing edge left (nose left).
    pub rudder_rad: f64,
    /// XLR-99 throttle, fraction of rated flow; below 0.5 the engine is off.
    pub throttle: f64,
    /// Speed-brake opening, fraction of 35°. Applied as commanded (the brakes' own actuation
    /// time, seconds on the aircraft, is not modelled).
    pub speed_brake: f64,
}

/// Position limits, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Symmetric channel δe: (min, max).
    pub elevator_rad: (f64, f64),
    /// Differential channel |δa| ≤ this.
    pub aileron_rad: f64,
    /// |δr| ≤ this.
    pub rudder_rad: f64,
    /// Each horizontal tail's own travel: (min, max).
    pub stabilizer_rad: (f64, f64),
}

impl Limits {
    /// The paper's saturation: elevator ±30°, aileron ±30°, rudder ±15° (Jang et al., sec. V-B).
    /// The paper limits the channels only, so each tail may reach δe + δa (±60°).
    pub fn paper() -> Self {
        Self { elevator_rad: (-30.0 * DEG, 30.0 * DEG), aileron_rad: 30.0 * DEG, rudder_rad: 15.0 * DEG, stabilizer_rad: (-60.0 * DEG, 60.0 * DEG) }
    }

    /// The aircraft's own travel, NASA TN D-2532 table I: stabilizer leading edge up 15°, down
    /// 35° (δh ∈ [−35°, +15°]); differential ±15° (pilot authority; the autopilot had ±30°);
    /// upper and lower rudders ±7.5°.
    pub fn aircraft() -> Self {
        Self { elevator_rad: (-35.0 * DEG, 15.0 * DEG), aileron_rad: 15.0 * DEG, rudder_rad: 7.5 * DEG, stabilizer_rad: (-35.0 * DEG, 15.0 * DEG) }
    }

    /// Surface position limits (min, max) in [`LEFT`], [`RIGHT`], [`RUDDER`] order.
    pub fn surface_bounds(&self) -> [(f64, f64); 3] {
        [self.stabilizer_rad, self.stabilizer_rad, (-self.rudder_rad, self.rudder_rad)]
    }
}

/// Actuator dynamics and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorConfig {
    pub limits: Limits,
    /// First-order lag time constant of each actuator, s.
    pub time_constant_s: f64,
    /// Rate limit of each surface, rad/s, in surface order.
    pub rate_limit_rad_s: [f64; 3],
}

impl Default for ActuatorConfig {
    /// Paper limits; τ = 0.05 s (20 rad/s bandwidth, well above the short period's ≤ 8 rad/s) and
    /// 30°/s on every surface. Both are assumptions: no public X-15 actuator data at hand.
    fn default() -> Self {
        Self { limits: Limits::paper(), time_constant_s: 0.05, rate_limit_rad_s: [30.0 * DEG; 3] }
    }
}

/// Faults acting on the surfaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceFaults {
    /// Λ = diag(λa, λe, λr): the paper's per-channel effectiveness, in channel order a, e, r.
    pub channel_effectiveness: [f64; 3],
    /// Per-surface effectiveness η in surface order.
    pub surface_effectiveness: [f64; 3],
    /// A stuck surface's actuator does not move (its position is held where it is).
    pub stuck: [bool; 3],
    /// A surface jammed at an angle (a runaway that stops there): its actuator drives it to the
    /// angle at its rate limit, whatever the command, and holds it, rad.
    pub jammed_at_rad: [Option<f64>; 3],
    /// A reduced actuator rate limit, rad/s (the lower of this and the configured one applies).
    pub rate_limit_rad_s: [Option<f64>; 3],
    /// A reduced travel: the surface is held within ±this, rad (inside its configured limits).
    pub travel_limit_rad: [Option<f64>; 3],
}

impl Default for SurfaceFaults {
    fn default() -> Self {
        Self { channel_effectiveness: [1.0; 3], surface_effectiveness: [1.0; 3], stuck: [false; 3], jammed_at_rad: [None; 3], rate_limit_rad_s: [None; 3], travel_limit_rad: [None; 3] }
    }
}

/// The effective channel deflections the aerodynamics see, rad.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EffectiveDeflections {
    pub elevator_rad: f64,
    pub aileron_rad: f64,
    pub rudder_rad: f64,
}

impl ActuatorConfig {
    /// Surface position commands from channel commands: channel saturation, mixing, surface limits.
    #[inline(always)]
    pub fn surface_commands(&self, c: &Controls) -> [f64; 3] {
        let l = &self.limits;
        let de = c.elevator_rad.clamp(l.elevator_rad.0, l.elevator_rad.1);
        let da = c.aileron_rad.clamp(-l.aileron_rad, l.aileron_rad);
        let dr = c.rudder_rad.clamp(-l.rudder_rad, l.rudder_rad);
        let b = l.surface_bounds();
        [(de + da).clamp(b[0].0, b[0].1), (de - da).clamp(b[1].0, b[1].1), dr.clamp(b[2].0, b[2].1)]
    }

    /// Surface rates, rad/s: first-order lag toward the command, rate-limited; zero if stuck.
    /// A jammed surface is driven to its angle instead of the command; a reduced travel limits
    /// the command the actuator follows.
    #[inline(always)]
    pub fn surface_rates(&self, positions: &[f64; 3], commands: &[f64; 3], faults: &SurfaceFaults) -> [f64; 3] {
        let mut rates = [0.0; 3];
        let bandwidth = 1.0 / self.time_constant_s;
        for i in 0..3 {
            if faults.stuck[i] {
                continue;
            }
            let target = match (faults.jammed_at_rad[i], faults.travel_limit_rad[i]) {
                (Some(angle), _) => angle,
                (None, Some(travel)) => commands[i].clamp(-travel, travel),
                (None, None) => commands[i],
            };
            let lim = faults.rate_limit_rad_s[i].map_or(self.rate_limit_rad_s[i], |f| f.min(self.rate_limit_rad_s[i]));
            rates[i] = ((target - positions[i]) * bandwidth).clamp(-lim, lim);
        }
        rates
    }

    /// Clamps positions into the surface limits (after an integration step), and into a
    /// reduced travel where a fault imposes one.
    #[inline(always)]
    pub fn clamp_positions(&self, positions: &mut [f64; 3], faults: &SurfaceFaults) {
        for (i, (p, (lo, hi))) in positions.iter_mut().zip(self.limits.surface_bounds()).enumerate() {
            *p = p.clamp(lo, hi);
            if let Some(travel) = faults.travel_limit_rad[i] {
                *p = p.clamp(-travel, travel);
            }
        }
    }
}

/// Channel deflections the aerodynamics see, after per-surface and per-channel effectiveness.
#[inline(always)]
pub fn effective_deflections(positions: &[f64; 3], faults: &SurfaceFaults) -> EffectiveDeflections {
    let [la, le, lr] = faults.channel_effectiveness;
    let eta = faults.surface_effectiveness;
    let (l, r) = (eta[LEFT] * positions[LEFT], eta[RIGHT] * positions[RIGHT]);
    EffectiveDeflections { elevator_rad: le * 0.5 * (l + r), aileron_rad: la * 0.5 * (l - r), rudder_rad: lr * eta[RUDDER] * positions[RUDDER] }
}

/// Surface positions that realise channel deflections exactly (no faults): δL = δe + δa, δR = δe − δa.
pub fn surfaces_for(elevator_rad: f64, aileron_rad: f64, rudder_rad: f64) -> [f64; 3] {
    [elevator_rad + aileron_rad, elevator_rad - aileron_rad, rudder_rad]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_round_trips_and_saturates_channels() {
        let cfg = ActuatorConfig::default();
        let c = Controls { elevator_rad: 0.1, aileron_rad: -0.05, rudder_rad: 0.02, throttle: 1.0, speed_brake: 0.0 };
        let s = cfg.surface_commands(&c);
        let e = effective_deflections(&s, &SurfaceFaults::default());
        assert!((e.elevator_rad - 0.1).abs() < 1e-15 && (e.aileron_rad + 0.05).abs() < 1e-15);
        let big = Controls { elevator_rad: 1.0, aileron_rad: 0.0, rudder_rad: -1.0, throttle: 1.0, speed_brake: 0.0 };
        let s = cfg.surface_commands(&big);
        assert!((s[LEFT] - 30.0 * DEG).abs() < 1e-15 && (s[RUDDER] + 15.0 * DEG).abs() < 1e-15);
    }

    #[test]
    fn right_tail_loss_couples_roll_and_pitch() {
        let f = SurfaceFaults { surface_effectiveness: [1.0, 0.8, 1.0], ..Default::default() };
        let e = effective_deflections(&surfaces_for(-0.1, 0.0, 0.0), &f);
        assert!((e.elevator_rad + 0.09).abs() < 1e-15);
        assert!((e.aileron_rad + 0.01).abs() < 1e-15); // pure pitch command now rolls
    }

    #[test]
    fn rate_limited_and_stuck() {
        let cfg = ActuatorConfig::default();
        let f = SurfaceFaults { stuck: [false, true, false], ..Default::default() };
        let r = cfg.surface_rates(&[0.0; 3], &[1.0, 1.0, 1e-4], &f);
        assert_eq!(r[LEFT], 30.0 * DEG);
        assert_eq!(r[RIGHT], 0.0);
        assert!((r[RUDDER] - 1e-4 / 0.05).abs() < 1e-15);
    }

    #[test]
    fn jam_rate_and_travel_faults_act_on_their_surface_only() {
        let cfg = ActuatorConfig::default();
        let f = SurfaceFaults { jammed_at_rad: [Some(-0.1), None, None], rate_limit_rad_s: [None, Some(5.0 * DEG), None], travel_limit_rad: [None, None, Some(2.0 * DEG)], ..Default::default() };
        // The jammed left tail runs to −0.1 rad whatever the command; the right tail moves at 5°/s
        // at most; the rudder's command is cut to ±2°.
        let r = cfg.surface_rates(&[0.0, 0.0, 1.5 * DEG], &[0.2, 0.2, 0.2], &f);
        assert_eq!(r[LEFT], -30.0 * DEG);
        assert_eq!(r[RIGHT], 5.0 * DEG);
        assert!((r[RUDDER] - 0.5 * DEG / 0.05).abs() < 1e-12);
        let near = cfg.surface_rates(&[-0.1, 0.0, 2.0 * DEG], &[0.2, 0.0, 0.2], &f);
        assert_eq!((near[LEFT], near[RUDDER]), (0.0, 0.0));
        let mut p = [0.5, 0.5, 0.1];
        cfg.clamp_positions(&mut p, &f);
        assert_eq!(p, [0.5, 0.5, 2.0 * DEG]);
        // Without faults nothing changes.
        let none = cfg.surface_rates(&[0.0; 3], &[0.2, 0.2, 0.2], &SurfaceFaults::default());
        assert_eq!(none, [30.0 * DEG, 30.0 * DEG, 30.0 * DEG]);
    }
}
