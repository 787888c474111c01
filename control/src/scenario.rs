//! From a scenario to the controller it describes — shared by the in-process run and the
//! controller process, so both build the same controller.

use crate::controller::{ControllerConfig, Variant};
use flight::actuators::Limits;
use simbus_shared::scenario::Scenario;

/// The controller configuration: the code's defaults, the scenario's overrides, then the CLI's
/// variant if given.
pub fn controller_config(s: &Scenario, variant: Option<Variant>, limits: &Limits) -> ControllerConfig {
    let c = &s.controller;
    let v = variant.or(c.variant);
    let mut cfg = ControllerConfig::defaults(v.unwrap_or(Variant::Adaptive));
    if let Some(g) = c.gamma_x {
        cfg.adaptive.gamma_x = g;
    }
    if let Some(g) = c.gamma_d {
        cfg.adaptive.gamma_d = g;
    }
    if let Some(t) = c.theta_max {
        cfg.adaptive.theta_max = t;
    }
    if let Some(r) = c.channel_rates {
        cfg.adaptive.channel_rates = r;
    }
    if let Some(r) = c.reference_input {
        cfg.reference_input = r;
    }
    for (pid, over) in [(&mut cfg.speed_pid, c.speed_pid), (&mut cfg.altitude_pid, c.altitude_pid)] {
        if let Some(o) = over {
            (pid.kp, pid.ki, pid.kd, pid.derivative_filter_s) = (o.kp, o.ki, o.kd, o.derivative_filter_s);
        }
    }
    cfg.surface_limits_rad = [limits.aileron_rad, limits.elevator_rad.1.min(-limits.elevator_rad.0), limits.rudder_rad];
    // A DAVE-ML aircraft's engine runs from idle (its power lever 0–100 %) and it has no speed
    // brakes to take what the throttle cannot: the X-15's XLR-99 runs at 50 % or more.
    if s.aircraft.daveml.is_some() {
        cfg.throttle_min = 0.0;
    }
    cfg
}
