//! Every number of a scenario checked before anything runs; a refusal names the file, the key,
//! the value and the allowed range.

use super::{Fault, Restart, Scenario, ScenarioError, SilentPolicy, DT_RANGE_S, EXCEEDANCE_PROBABILITIES, LOST_TRACK_OFF, MAX_DELAY_TICKS, MAX_FAULTS, MAX_GUSTS, MAX_TICKS, MAX_WAYPOINTS};
use std::path::Path;

/// Refusals of one scenario file.
pub(super) struct Check<'a> {
    pub(super) path: &'a Path,
}

type Checked = Result<(), ScenarioError>;

impl Check<'_> {
    pub(super) fn refuse(&self, key: &str, value: String, allowed: String) -> Checked {
        Err(ScenarioError::Range { path: self.path.into(), key: key.into(), value, allowed })
    }

    /// `v` finite and in [lo, hi].
    pub(super) fn range(&self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Checked {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            self.refuse(key, crate::args::shortest(v), format!("{} to {} {unit}", crate::args::shortest(lo), crate::args::shortest(hi)))
        }
    }

    /// `v` finite, above 0 and at most `hi`.
    pub(super) fn positive(&self, key: &str, v: f64, hi: f64, unit: &str) -> Checked {
        if v.is_finite() && v > 0.0 && v <= hi {
            Ok(())
        } else {
            self.refuse(key, crate::args::shortest(v), format!("greater than 0, at most {} {unit}", crate::args::shortest(hi)))
        }
    }
}

impl Scenario {
    pub(super) fn validate(&self, path: &Path) -> Checked {
        let c = Check { path };
        self.validate_run(&c)?;
        self.validate_vehicle(&c)?;
        if self.aircraft.daveml.is_none() {
            self.validate_command(&c)?;
        }
        self.validate_controller(&c)?;
        self.validate_law(&c)?;
        self.validate_faults(&c)?;
        self.check_contradictions(path)?;
        self.validate_outages(&c)?;
        self.validate_bus_and_divergence(&c)?;
        self.validate_air(&c)
    }

    fn validate_run(&self, c: &Check) -> Checked {
        // The name makes the default run folder (runs/<name>-<time>): one folder, inside runs/.
        if crate::files::check_name("name", &self.name).is_err() {
            return c.refuse("name", format!("{:?}", self.name), crate::files::NAME_RULE.into());
        }
        c.positive("duration_s", self.duration_s, 36_000.0, "s")?;
        let (lo, hi) = DT_RANGE_S;
        c.range("dt_s", self.dt_s, lo, hi, "s (RK4 is stable and accurate on the plant's fastest mode, the 50 ms actuator lag, up to 0.05 s; below 0.001 s nothing in the model changes)")?;
        let ticks = self.ticks() - 1;
        if ticks as f64 > MAX_TICKS {
            return c.refuse(
                "duration_s / dt_s",
                format!("{ticks} ticks"),
                format!("at most {MAX_TICKS} ticks (ten hours at 10 ms; a trajectory of ~{} bytes a tick)", crate::trajectory::ROW_BYTES_ESTIMATE),
            );
        }
        c.range("aircraft.weight_lb", self.aircraft.weight_lb, 14_000.0, 33_500.0, "lb (inertia data of NASA TN D-2532 fig. 3)")
    }

    fn validate_command(&self, c: &Check) -> Checked {
        self.validate_waypoints(c, (500.0, 8_000.0), (10_000.0, 250_000.0))
    }

    /// The waypoints, speeds and heights within the aircraft's ranges (ft/s, ft).
    pub(super) fn validate_waypoints(&self, c: &Check, (v_lo, v_hi): (f64, f64), (h_lo, h_hi): (f64, f64)) -> Checked {
        let w = &self.command.waypoints;
        if w.len() < 2 || w.len() > MAX_WAYPOINTS {
            return c.refuse("command.waypoints", format!("{} waypoints", w.len()), format!("2 to {MAX_WAYPOINTS}"));
        }
        for (i, p) in w.iter().enumerate() {
            c.range(&format!("command.waypoints[{i}].t_s"), p.t_s, 0.0, self.duration_s, "s (inside the run)")?;
            c.range(&format!("command.waypoints[{i}].velocity_fps"), p.velocity_fps, v_lo, v_hi, "ft/s")?;
            c.range(&format!("command.waypoints[{i}].altitude_ft"), p.altitude_ft, h_lo, h_hi, "ft")?;
            if i > 0 && p.t_s <= w[i - 1].t_s {
                return c.refuse(&format!("command.waypoints[{i}].t_s"), p.t_s.to_string(), format!("greater than the previous waypoint's {} s", w[i - 1].t_s));
            }
        }
        if w[0].t_s != 0.0 {
            return c.refuse("command.waypoints[0].t_s", w[0].t_s.to_string(), "0 (the run starts trimmed at the first waypoint)".into());
        }
        Ok(())
    }

    fn validate_controller(&self, c: &Check) -> Checked {
        let s = &self.controller;
        if self.aircraft.daveml.is_none() && s.schedule.is_some() {
            return c.refuse("controller.schedule", "given".into(), "only for a DAVE-ML aircraft: the X-15's schedule is designed on its own grid (V 2,000–7,000 ft/s, h 40,000–120,000 ft)".into());
        }
        // Where the law stays finite at the loop's steps: adaptation rates above 10³ and a
        // projection bound below 10⁻³ drive θ past any float within seconds (measured on the
        // paper's scenarios: 10⁴ gave a NaN command at tick 753, θ_max = 10⁻⁶ at tick 18), which is
        // a numerical failure, not an experiment's outcome; within them a run completes or is lost.
        for (key, v) in [("controller.gamma_x", s.gamma_x), ("controller.gamma_d", s.gamma_d)] {
            if let Some(v) = v {
                c.positive(key, v, 1e3, "")?;
            }
        }
        if let Some(v) = s.theta_max {
            c.range("controller.theta_max", v, 1e-3, 1e9, "")?;
        }
        if let Some(rates) = s.channel_rates {
            for (j, r) in rates.iter().enumerate() {
                c.range(&format!("controller.channel_rates[{j}]"), *r, 0.0, 1e3, "")?;
            }
        }
        for (name, pid) in [("controller.speed_pid", s.speed_pid), ("controller.altitude_pid", s.altitude_pid)] {
            if let Some(p) = pid {
                for (k, v) in [("kp", p.kp), ("ki", p.ki), ("kd", p.kd)] {
                    c.range(&format!("{name}.{k}"), v, 0.0, 1e6, "")?;
                }
                c.positive(&format!("{name}.derivative_filter_s"), p.derivative_filter_s, 100.0, "s")?;
            }
        }
        Ok(())
    }

    fn validate_faults(&self, c: &Check) -> Checked {
        if self.faults.len() > MAX_FAULTS {
            return c.refuse("fault", format!("{} faults", self.faults.len()), format!("at most {MAX_FAULTS}"));
        }
        for (i, f) in self.faults.iter().enumerate() {
            let (start, end) = f.window();
            let key = |field: &str| format!("fault[{i}].{field}");
            if f.is_process() {
                c.range(&key("start_s"), start, 0.0, self.duration_s - self.dt_s, "s (a tick inside the run)")?;
            } else {
                c.range(&key("start_s"), start, 0.0, self.duration_s, "s (inside the run)")?;
                if let Some(e) = end {
                    c.range(&key("end_s"), e, start, self.duration_s, "s (after start_s, inside the run)")?;
                }
            }
            fault_sizes(c, f, &key)?;
        }
        Ok(())
    }

    /// A dead or hung controller is waited for at most bus.max_wait_s: a restart or a hang
    /// (under the wait policy) that outlasts it could never be seen.
    fn validate_outages(&self, c: &Check) -> Checked {
        for (i, f) in self.faults.iter().enumerate() {
            let outlasts = match *f {
                Fault::ControllerCrash { restart, restart_after_s, .. } if restart != Restart::None => Some(("restart_after_s", restart_after_s)),
                Fault::ControllerHang { duration_s, .. } if self.bus.on_controller_silent == SilentPolicy::Wait => Some(("duration_s", duration_s)),
                _ => None,
            };
            if let Some((key, v)) = outlasts.filter(|&(_, v)| v >= self.bus.max_wait_s) {
                return c.refuse(
                    &format!("fault[{i}].{key}"),
                    v.to_string(),
                    format!("less than bus.max_wait_s = {} s (the plant gives up waiting for a controller after that; raise it to test a longer outage)", self.bus.max_wait_s),
                );
            }
        }
        Ok(())
    }

    fn validate_bus_and_divergence(&self, c: &Check) -> Checked {
        // From a millisecond, as every duration simbus takes: shorter is no wait a clock can keep.
        c.range("bus.controller_deadline_s", self.bus.controller_deadline_s, 0.001, 60.0, "s")?;
        c.range("bus.max_wait_s", self.bus.max_wait_s, 0.001, 3_600.0, "s")?;
        let d = &self.divergence;
        c.range("divergence.max_abs_alpha_deg", d.max_abs_alpha_deg, 1.0, 90.0, "deg")?;
        c.range("divergence.max_abs_beta_deg", d.max_abs_beta_deg, 1.0, 90.0, "deg")?;
        c.range("divergence.min_altitude_ft", d.min_altitude_ft, 0.0, 200_000.0, "ft")?;
        c.positive("divergence.max_altitude_error_ft", d.max_altitude_error_ft, LOST_TRACK_OFF, "ft (lost track; the largest turns it off)")?;
        c.positive("divergence.max_velocity_error_fps", d.max_velocity_error_fps, LOST_TRACK_OFF, "ft/s (lost track; the largest turns it off)")
    }

    /// The turbulence section and the discrete gusts.
    fn validate_air(&self, c: &Check) -> Checked {
        if let Some(t) = &self.turbulence {
            match (t.sigma_fps, t.exceedance) {
                (Some(_), Some(_)) | (None, None) => {
                    return c.refuse("turbulence", "sigma_fps and exceedance".into(), "exactly one of sigma_fps (ft/s) and exceedance (light, moderate, severe or a probability)".into());
                }
                (Some(sigma), None) => {
                    for (j, v) in sigma.components().iter().enumerate() {
                        c.range(&format!("turbulence.sigma_fps[{j}]"), *v, 0.0, 200.0, "ft/s")?;
                    }
                }
                (None, Some(level)) => {
                    let p = level.probability();
                    if !EXCEEDANCE_PROBABILITIES.contains(&p) {
                        return c.refuse("turbulence.exceedance", p.to_string(), "light, moderate, severe, or one of the chart's probabilities 0.2, 0.1, 0.01, 0.001, 1e-4, 1e-5, 1e-6".into());
                    }
                    if !level.has_low_altitude_wind() && t.wind_20ft_kt.is_none() && self.divergence.min_altitude_ft < 2_000.0 {
                        return c.refuse(
                            "turbulence.wind_20ft_kt",
                            "missing".into(),
                            format!("a wind at 20 ft (kt) for the low-altitude model: this run may fly below 2,000 ft (divergence.min_altitude_ft = {}) and the chart level {p} has no low-altitude pairing", self.divergence.min_altitude_ft),
                        );
                    }
                }
            }
            if let Some(w) = t.wind_20ft_kt {
                c.range("turbulence.wind_20ft_kt", w, 0.0, 150.0, "kt")?;
            }
            c.range("turbulence.start_s", t.start_s, 0.0, self.duration_s, "s (inside the run)")?;
            if let Some(e) = t.end_s {
                c.range("turbulence.end_s", e, t.start_s, self.duration_s, "s (after start_s, inside the run)")?;
            }
        }
        if self.gusts.len() > MAX_GUSTS {
            return c.refuse("gust", format!("{} gusts", self.gusts.len()), format!("at most {MAX_GUSTS}"));
        }
        for (i, g) in self.gusts.iter().enumerate() {
            c.range(&format!("gust[{i}].start_s"), g.start_s, 0.0, self.duration_s, "s (inside the run)")?;
            c.range(&format!("gust[{i}].amplitude_fps"), g.amplitude_fps, -300.0, 300.0, "ft/s")?;
            c.range(&format!("gust[{i}].length_ft"), g.length_ft, 10.0, 100_000.0, "ft (the build-up length d_m)")?;
            c.range(&format!("gust[{i}].hold_ft"), g.hold_ft, 0.0, 10_000_000.0, "ft")?;
        }
        Ok(())
    }
}

/// A fault's own sizes, in their allowed ranges.
fn fault_sizes(c: &Check, f: &Fault, key: &dyn Fn(&str) -> String) -> Checked {
    match f {
        Fault::ChannelEffectiveness { lambda, .. } => {
            for (j, l) in lambda.iter().enumerate() {
                c.range(&key(&format!("lambda[{j}]")), *l, 0.01, 2.0, "(effectiveness; sign changes are not modelled)")?;
            }
            Ok(())
        }
        Fault::SurfaceEffectiveness { effectiveness, .. } => c.range(&key("effectiveness"), *effectiveness, 0.0, 2.0, ""),
        Fault::StuckSurface { at_deg: Some(a), .. } => c.range(&key("at_deg"), *a, -60.0, 60.0, "deg (inside the surface's travel)"),
        Fault::StuckSurface { at_deg: None, .. } | Fault::FloatingSurface { .. } | Fault::SensorFrozen { .. } => Ok(()),
        Fault::RateLimit { rate_dps, .. } => c.positive(&key("rate_dps"), *rate_dps, 1_000.0, "deg/s"),
        Fault::Saturation { limit_deg, .. } => c.range(&key("limit_deg"), *limit_deg, 0.0, 60.0, "deg"),
        Fault::SensorBias { signal, bias, .. } => c.range(&key("bias"), *bias, -1e5, 1e5, signal.unit()),
        Fault::SensorNoise { signal, sigma, .. } => c.range(&key("sigma"), *sigma, 0.0, 1e5, signal.unit()),
        Fault::SensorDelay { ticks, .. } | Fault::CommandDelay { ticks, .. } => c.range(&key("ticks"), f64::from(*ticks), 1.0, MAX_DELAY_TICKS as f64, "ticks"),
        Fault::CommandDrop { probability, .. } => c.range(&key("probability"), *probability, 0.0, 1.0, ""),
        Fault::ControllerCrash { restart_after_s, .. } => c.range(&key("restart_after_s"), *restart_after_s, 0.0, 3_600.0, "s (wall clock)"),
        Fault::ControllerHang { duration_s, .. } => c.positive(&key("duration_s"), *duration_s, 3_600.0, "s (wall clock)"),
        Fault::MonitorCrash { restart_after_s: Some(d), .. } => c.range(&key("restart_after_s"), *d, 0.0, 3_600.0, "s (wall clock)"),
        Fault::MonitorCrash { restart_after_s: None, .. } => Ok(()),
    }
}
