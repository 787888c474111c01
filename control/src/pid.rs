//! A PID with filtered derivative and anti-windup, discretised for a fixed controller step.
//!
//! u = Kp e + Ki ∫e + Kd·ė_f with the derivative low-passed, ė_f = s/(τ_d s + 1) e, discretised
//! by backward Euler (stable for every τ_d, dt). The derivative acts on the error: the commands
//! here are smooth ramps (C¹ waypoint profiles), and a derivative on the measurement would
//! oppose the very climb rate the ramp asks for. Anti-windup by conditional integration: while
//! the output is saturated and the error would drive it further, the integrator holds.

use serde::{Deserialize, Serialize};

/// Gains and limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Derivative filter time constant, s.
    pub derivative_filter_s: f64,
    /// Output limits (min, max).
    pub output_min: f64,
    pub output_max: f64,
}

/// The controller's state: everything needed to resume exactly.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PidState {
    pub integral: f64,
    /// Filtered derivative of the error.
    pub derivative: f64,
    pub last_error: f64,
    pub initialised: bool,
}

/// One step of the PID: command, measurement, an output offset (the trim the PID works around,
/// counted in the saturation), and dt. Returns the saturated output (offset included).
pub fn step(g: &PidGains, s: &mut PidState, command: f64, measurement: f64, offset: f64, dt: f64) -> f64 {
    let error = command - measurement;
    if !s.initialised {
        s.last_error = error;
        s.initialised = true;
    }
    let raw_rate = (error - s.last_error) / dt;
    // Backward Euler of τ ḋ + d = raw: d_k = (τ d_{k−1} + dt raw) / (τ + dt).
    s.derivative = (g.derivative_filter_s * s.derivative + dt * raw_rate) / (g.derivative_filter_s + dt);
    s.last_error = error;
    let unsaturated = offset + g.kp * error + g.ki * (s.integral + error * dt) + g.kd * s.derivative;
    let saturated = unsaturated.clamp(g.output_min, g.output_max);
    let pushing_out = (unsaturated > g.output_max && error * g.ki > 0.0) || (unsaturated < g.output_min && error * g.ki < 0.0);
    if !pushing_out {
        s.integral += error * dt;
    }
    saturated
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_holds_when_saturated_and_filters_the_derivative() {
        let g = PidGains { kp: 1.0, ki: 0.5, kd: 0.0, derivative_filter_s: 0.1, output_min: -1.0, output_max: 1.0 };
        let mut s = PidState::default();
        // Small error: proportional + integral.
        let u = step(&g, &mut s, 0.1, 0.0, 0.0, 0.1);
        assert!((u - (0.1 + 0.5 * 0.01)).abs() < 1e-15);
        // Large error saturates: the integrator does not grow.
        let before = s.integral;
        let u = step(&g, &mut s, 10.0, 0.0, 0.0, 0.1);
        assert_eq!(u, 1.0);
        assert_eq!(s.integral, before);
        // Derivative on the error, first-order filtered: a unit ramp's rate tends to 1 (its sign
        // is the error's: a measurement running away from a fixed command gives −1).
        let gd = PidGains { kp: 0.0, ki: 0.0, kd: 1.0, derivative_filter_s: 0.05, output_min: -10.0, output_max: 10.0 };
        let mut sd = PidState::default();
        let mut out = 0.0;
        for k in 0..200 {
            out = step(&gd, &mut sd, 0.0, k as f64 * 0.01, 0.0, 0.01);
        }
        assert!((out + 1.0).abs() < 1e-9, "{out}");
    }
}
