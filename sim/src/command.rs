//! The command X_gc(t) = (V_cmd, h_cmd): a monotone C¹ cubic (PCHIP) through the scenario's
//! waypoints — continuously differentiable, as the paper's Assumption 1 asks — and held after
//! the last.

use flight::interp::Pchip;
use simbus_shared::scenario::Scenario;

/// The commanded speed and altitude at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
}

/// The command profile of a scenario.
pub struct CommandProfile {
    velocity: Pchip,
    altitude: Pchip,
}

impl CommandProfile {
    /// The scenario's command; a vehicle flown under none (a DAVE-ML aircraft) is commanded NaN,
    /// which the trajectory shows as no command.
    pub fn new(s: &Scenario) -> Self {
        if s.command.waypoints.is_empty() {
            return Self { velocity: Pchip::new(&[0.0], &[f64::NAN]), altitude: Pchip::new(&[0.0], &[f64::NAN]) };
        }
        let t: Vec<f64> = s.command.waypoints.iter().map(|w| w.t_s).collect();
        let v: Vec<f64> = s.command.waypoints.iter().map(|w| w.velocity_fps).collect();
        let h: Vec<f64> = s.command.waypoints.iter().map(|w| w.altitude_ft).collect();
        Self { velocity: Pchip::new(&t, &v), altitude: Pchip::new(&t, &h) }
    }

    pub fn at(&self, t_s: f64) -> Command {
        Command { velocity_fps: self.velocity.eval(t_s).0, altitude_ft: self.altitude.eval(t_s).0 }
    }

    /// The command's rates at `t_s`: (dV/dt ft/s², dh/dt ft/s); zero after the last waypoint,
    /// where the command is held.
    pub fn rate_at(&self, t_s: f64) -> (f64, f64) {
        (self.velocity.slope_at(t_s), self.altitude.slope_at(t_s))
    }

    /// The command every `step_s` from 0 to `duration_s` (both included): (t, V, h). What a
    /// controller checks its schedule's coverage against.
    pub fn samples(&self, duration_s: f64, step_s: f64) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        let n = (duration_s / step_s).ceil() as usize;
        (0..=n).map(move |k| {
            let t = (k as f64 * step_s).min(duration_s);
            let c = self.at(t);
            (t, c.velocity_fps, c.altitude_ft)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The paper's command: speed grows linearly at 28.75 ft/s² (PCHIP reproduces linear data,
    /// so its rate is that exactly); the altitude rate, integrated over each waypoint interval
    /// (Simpson, 200 panels), gives the waypoints' altitude difference (the fundamental theorem:
    /// an independent check of the derivative), and it is held at 0 after the last waypoint.
    #[test]
    fn the_paper_commands_rates_are_its_speed_ramp_and_integrate_to_its_waypoints() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-elevator-loss.toml");
        let s = Scenario::load(&path).unwrap();
        let c = CommandProfile::new(&s);
        for w in s.command.waypoints.windows(2) {
            let (a, b) = (w[0].t_s, w[1].t_s);
            let n = 200;
            let h = (b - a) / f64::from(n);
            let f = |i: i32| {
                c.rate_at(a + f64::from(i) * h).1
                    * if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    }
            };
            let integral = (0..=n).map(f).sum::<f64>() * h / 3.0;
            let dh = w[1].altitude_ft - w[0].altitude_ft;
            assert!((integral - dh).abs() < 1e-6 * dh.abs().max(1.0), "{a}–{b} s: ∫ dh/dt = {integral}, Δh = {dh}");
            assert!((c.rate_at(0.5 * (a + b)).0 - 28.75).abs() < 1e-9);
        }
        assert_eq!(c.rate_at(170.0), (0.0, 0.0));
    }
}
