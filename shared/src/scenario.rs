//! The scenario file (TOML): flight condition, command profile, controller, faults, and the
//! divergence criterion. Unknown keys are rejected; every number is range-checked before anything
//! runs, and errors name the file, the key and the allowed range.
//!
//! ```toml
//! name = "paper-elevator-loss"
//! duration_s = 160.0
//! dt_s = 0.01
//! [aircraft]
//! weight_lb = 15560.0
//! limits = "paper"
//! [command]
//! waypoints = [ { t_s = 0.0, velocity_fps = 2000.0, altitude_ft = 50000.0 }, ... ]
//! [controller]
//! variant = "adaptive"
//! [[fault]]
//! kind = "channel-effectiveness"
//! start_s = 30.0
//! lambda = [1.0, 0.8, 1.0]
//! ```

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("{path}: cannot read: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{key}` = {value} is out of range: {allowed}")]
    Range { path: PathBuf, key: String, value: String, allowed: String },
}

fn default_weight() -> f64 {
    15_560.0
}

/// Which surface limits the plant applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LimitSet {
    /// The paper's: elevator ±30°, aileron ±30°, rudder ±15°.
    #[default]
    Paper,
    /// NASA TN D-2532 table I.
    Aircraft,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aircraft {
    /// Constant gross weight, lb (the paper's case: constant mass).
    #[serde(default = "default_weight")]
    pub weight_lb: f64,
    #[serde(default)]
    pub limits: LimitSet,
}

impl Default for Aircraft {
    fn default() -> Self {
        Self { weight_lb: default_weight(), limits: LimitSet::Paper }
    }
}

/// One point of the command X_gc(t).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    pub t_s: f64,
    pub velocity_fps: f64,
    pub altitude_ft: f64,
}

/// The command profile: waypoints joined by a monotone C¹ cubic (PCHIP), so the command is
/// continuously differentiable as the paper's Assumption 1 asks, and held after the last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandProfile {
    pub waypoints: Vec<Waypoint>,
}

/// Which control law drives U1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The gain-scheduled LQR alone.
    Nominal,
    /// LQR plus the adaptive augmentation (the paper's controller).
    Adaptive,
    /// The adaptive law alone, around the scheduled trim.
    AdaptiveOnly,
}

impl Variant {
    pub fn name(&self) -> &'static str {
        match self {
            Variant::Nominal => "nominal",
            Variant::Adaptive => "adaptive",
            Variant::AdaptiveOnly => "adaptive-only",
        }
    }
}

/// A PID's gains (limits come from the plant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pid {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub derivative_filter_s: f64,
}

/// What drives the reference model besides its own state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceInput {
    /// ẋ_m = A_m x_m, the paper's eq. (17) exactly.
    None,
    /// ẋ_m = A_m x_m + B_p,e δe1 (the default): the reference model also answers the altitude
    /// loop's elevator, as the nominal closed loop would, so e measures only what the nominal
    /// design did not expect (a fault), not the climb the outer loop asked for.
    OuterLoop,
}

/// The controller section; every value has a documented default (see `control`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    #[serde(default)]
    pub variant: Option<Variant>,
    pub gamma_x: Option<f64>,
    pub gamma_d: Option<f64>,
    pub theta_max: Option<f64>,
    /// Per-channel adaptation rates [aileron, elevator, rudder]; [1, 1, 1] is the paper's law.
    pub channel_rates: Option<[f64; 3]>,
    /// "none" is the paper's reference model; "outer-loop" (default) also answers δe1.
    pub reference_input: Option<ReferenceInput>,
    pub speed_pid: Option<Pid>,
    pub altitude_pid: Option<Pid>,
}

/// Surfaces, for per-surface faults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Surface {
    LeftStabilizer,
    RightStabilizer,
    Rudder,
}

impl Surface {
    pub fn name(self) -> &'static str {
        match self {
            Surface::LeftStabilizer => "left-stabilizer",
            Surface::RightStabilizer => "right-stabilizer",
            Surface::Rudder => "rudder",
        }
    }
}

/// A fault, active from `start_s` until `end_s` (or the end of the run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Fault {
    /// The paper's Λ = diag(λa, λe, λr).
    ChannelEffectiveness { start_s: f64, end_s: Option<f64>, lambda: [f64; 3] },
    /// One surface's effectiveness η.
    SurfaceEffectiveness { start_s: f64, end_s: Option<f64>, surface: Surface, effectiveness: f64 },
    /// A surface whose actuator stops where it is.
    StuckSurface { start_s: f64, end_s: Option<f64>, surface: Surface },
}

impl Fault {
    pub fn window(&self) -> (f64, Option<f64>) {
        match *self {
            Fault::ChannelEffectiveness { start_s, end_s, .. }
            | Fault::SurfaceEffectiveness { start_s, end_s, .. }
            | Fault::StuckSurface { start_s, end_s, .. } => (start_s, end_s),
        }
    }

    pub fn is_active(&self, t_s: f64) -> bool {
        let (start, end) = self.window();
        t_s >= start && end.is_none_or(|e| t_s < e)
    }

    /// One line for an event log: the kind, its size and its window, in the scenario's terms.
    pub fn describe(&self) -> String {
        let (start, end) = self.window();
        let window = match end {
            Some(e) => format!("from {start} s to {e} s"),
            None => format!("from {start} s"),
        };
        let what = match self {
            Fault::ChannelEffectiveness { lambda, .. } => format!("Λ = diag({}, {}, {})", lambda[0], lambda[1], lambda[2]),
            Fault::SurfaceEffectiveness { surface, effectiveness, .. } => format!("{} effectiveness {effectiveness}", surface.name()),
            Fault::StuckSurface { surface, .. } => format!("{} stuck", surface.name()),
        };
        format!("{}: {what} {window}", self.name())
    }

    pub fn name(&self) -> &'static str {
        match self {
            Fault::ChannelEffectiveness { .. } => "channel-effectiveness",
            Fault::SurfaceEffectiveness { .. } => "surface-effectiveness",
            Fault::StuckSurface { .. } => "stuck-surface",
        }
    }
}

/// What the plant does when the controller is alive but silent past its deadline (a hang).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SilentPolicy {
    /// Freeze simulation time and keep waiting (up to `max_wait_s`).
    #[default]
    Wait,
    /// Keep flying on the last command (a fault experiment); the held ticks are counted.
    Hold,
    /// End the run, with the reason in the summary.
    Abort,
}

/// How the monitor relates to the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MonitorMode {
    /// The plant stays within a window of the monitor, so every tick is recorded.
    #[default]
    Record,
    /// The plant never waits for the monitor; what the monitor misses is counted.
    Live,
}

impl MonitorMode {
    pub fn name(self) -> &'static str {
        match self {
            MonitorMode::Record => "record",
            MonitorMode::Live => "live",
        }
    }
}

/// How the plant treats its controller (and its monitor) on the bus. Keys left out take their
/// defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BusSection {
    /// A command later than this after its state counts as a missed deadline, s.
    pub controller_deadline_s: f64,
    pub on_controller_silent: SilentPolicy,
    /// Longest the plant waits for any controller (dead or hung) before aborting, s.
    pub max_wait_s: f64,
    /// Record (default) or live; `plant-proc run --monitor` overrides it.
    pub monitor: MonitorMode,
}

impl Default for BusSection {
    fn default() -> Self {
        Self { controller_deadline_s: 0.5, on_controller_silent: SilentPolicy::Wait, max_wait_s: 10.0, monitor: MonitorMode::Record }
    }
}

/// When a run counts as lost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Divergence {
    pub max_abs_alpha_deg: f64,
    pub max_abs_beta_deg: f64,
    pub min_altitude_ft: f64,
}

impl Default for Divergence {
    /// |α| > 40° (far beyond the aerodynamic data, 25°), |β| > 30°, or below 10,000 ft.
    fn default() -> Self {
        Self { max_abs_alpha_deg: 40.0, max_abs_beta_deg: 30.0, min_altitude_ft: 10_000.0 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub duration_s: f64,
    pub dt_s: f64,
    #[serde(default)]
    pub aircraft: Aircraft,
    pub command: CommandProfile,
    #[serde(default)]
    pub controller: ControllerSection,
    #[serde(default, rename = "fault")]
    pub faults: Vec<Fault>,
    #[serde(default)]
    pub divergence: Divergence,
    #[serde(default)]
    pub bus: BusSection,
}

impl Scenario {
    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read { path: path.into(), source })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse { path: path.into(), message: e.to_string() })?;
        s.validate(path)?;
        Ok(s)
    }

    fn validate(&self, path: &Path) -> Result<(), ScenarioError> {
        let range = |key: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(ScenarioError::Range { path: path.into(), key: key.into(), value: v.to_string(), allowed: format!("{lo} to {hi} {unit}") })
            }
        };
        let positive = |key: &str, v: f64, hi: f64, unit: &str| {
            if v.is_finite() && v > 0.0 && v <= hi {
                Ok(())
            } else {
                Err(ScenarioError::Range { path: path.into(), key: key.into(), value: v.to_string(), allowed: format!("greater than 0, at most {hi} {unit}") })
            }
        };
        positive("duration_s", self.duration_s, 36_000.0, "s")?;
        positive("dt_s", self.dt_s, 0.1, "s")?;
        range("aircraft.weight_lb", self.aircraft.weight_lb, 14_000.0, 33_500.0, "lb (inertia data of NASA TN D-2532 fig. 3)")?;
        let w = &self.command.waypoints;
        if w.len() < 2 {
            return Err(ScenarioError::Range { path: path.into(), key: "command.waypoints".into(), value: format!("{} waypoints", w.len()), allowed: "at least 2".into() });
        }
        for (i, p) in w.iter().enumerate() {
            range(&format!("command.waypoints[{i}].t_s"), p.t_s, 0.0, self.duration_s, "s (inside the run)")?;
            range(&format!("command.waypoints[{i}].velocity_fps"), p.velocity_fps, 500.0, 8_000.0, "ft/s")?;
            range(&format!("command.waypoints[{i}].altitude_ft"), p.altitude_ft, 10_000.0, 250_000.0, "ft")?;
            if i > 0 && p.t_s <= w[i - 1].t_s {
                return Err(ScenarioError::Range {
                    path: path.into(),
                    key: format!("command.waypoints[{i}].t_s"),
                    value: p.t_s.to_string(),
                    allowed: format!("greater than the previous waypoint's {} s", w[i - 1].t_s),
                });
            }
        }
        if w[0].t_s != 0.0 {
            return Err(ScenarioError::Range { path: path.into(), key: "command.waypoints[0].t_s".into(), value: w[0].t_s.to_string(), allowed: "0 (the run starts trimmed at the first waypoint)".into() });
        }
        let c = &self.controller;
        for (key, v) in [("controller.gamma_x", c.gamma_x), ("controller.gamma_d", c.gamma_d), ("controller.theta_max", c.theta_max)] {
            if let Some(v) = v {
                positive(key, v, 1e9, "")?;
            }
        }
        if let Some(rates) = c.channel_rates {
            for (j, r) in rates.iter().enumerate() {
                range(&format!("controller.channel_rates[{j}]"), *r, 0.0, 1e3, "")?;
            }
        }
        for (name, pid) in [("controller.speed_pid", c.speed_pid), ("controller.altitude_pid", c.altitude_pid)] {
            if let Some(p) = pid {
                for (k, v) in [("kp", p.kp), ("ki", p.ki), ("kd", p.kd)] {
                    range(&format!("{name}.{k}"), v, 0.0, 1e6, "")?;
                }
                positive(&format!("{name}.derivative_filter_s"), p.derivative_filter_s, 100.0, "s")?;
            }
        }
        for (i, f) in self.faults.iter().enumerate() {
            let (start, end) = f.window();
            range(&format!("fault[{i}].start_s"), start, 0.0, self.duration_s, "s (inside the run)")?;
            if let Some(e) = end {
                range(&format!("fault[{i}].end_s"), e, start, self.duration_s, "s (after start_s, inside the run)")?;
            }
            match f {
                Fault::ChannelEffectiveness { lambda, .. } => {
                    for (j, l) in lambda.iter().enumerate() {
                        range(&format!("fault[{i}].lambda[{j}]"), *l, 0.01, 2.0, "(effectiveness; sign changes are not modelled)")?;
                    }
                }
                Fault::SurfaceEffectiveness { effectiveness, .. } => range(&format!("fault[{i}].effectiveness"), *effectiveness, 0.0, 2.0, "")?,
                Fault::StuckSurface { .. } => {}
            }
        }
        positive("bus.controller_deadline_s", self.bus.controller_deadline_s, 60.0, "s")?;
        positive("bus.max_wait_s", self.bus.max_wait_s, 3_600.0, "s")?;
        let d = &self.divergence;
        range("divergence.max_abs_alpha_deg", d.max_abs_alpha_deg, 1.0, 90.0, "deg")?;
        range("divergence.max_abs_beta_deg", d.max_abs_beta_deg, 1.0, 90.0, "deg")?;
        range("divergence.min_altitude_ft", d.min_altitude_ft, 0.0, 200_000.0, "ft")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "t"
duration_s = 20.0
dt_s = 0.01
[command]
waypoints = [ { t_s = 0.0, velocity_fps = 3000.0, altitude_ft = 60000.0 }, { t_s = 20.0, velocity_fps = 3200.0, altitude_ft = 61000.0 } ]
[[fault]]
kind = "channel-effectiveness"
start_s = 5.0
lambda = [1.0, 0.8, 1.0]
"#;

    fn err(text: &str) -> String {
        Scenario::parse(text, Path::new("s.toml")).unwrap_err().to_string()
    }

    #[test]
    fn parses_a_good_scenario_with_defaults() {
        let s = Scenario::parse(GOOD, Path::new("s.toml")).unwrap();
        assert_eq!(s.aircraft.weight_lb, 15_560.0);
        assert!(s.faults[0].is_active(5.0) && !s.faults[0].is_active(4.99));
    }

    #[test]
    fn a_partial_bus_section_keeps_the_other_defaults() {
        let s = Scenario::parse(&format!("{GOOD}\n[bus]\non_controller_silent = \"abort\"\n"), Path::new("s.toml")).unwrap();
        assert_eq!(s.bus.on_controller_silent, SilentPolicy::Abort);
        assert_eq!((s.bus.controller_deadline_s, s.bus.max_wait_s, s.bus.monitor), (0.5, 10.0, MonitorMode::Record));
        let e = err(&format!("{GOOD}\n[bus]\nmax_wait_s = -1.0\n"));
        assert!(e.contains("bus.max_wait_s"), "{e}");
    }

    #[test]
    fn unknown_keys_wrong_types_and_ranges_are_named() {
        let e = err(&GOOD.replace("dt_s = 0.01", "dt_s = 0.01\nspeed = 3"));
        assert!(e.contains("s.toml") && e.contains("unknown field") && e.contains("speed"), "{e}");
        let e = err(&GOOD.replace("dt_s = 0.01", "dt_s = \"fast\""));
        assert!(e.contains("dt_s") && e.contains("s.toml"), "{e}");
        let e = err(&GOOD.replace("dt_s = 0.01", "dt_s = 0.0"));
        assert!(e.contains("`dt_s` = 0") && e.contains("greater than 0"), "{e}");
        let e = err(&GOOD.replace("lambda = [1.0, 0.8, 1.0]", "lambda = [1.0, 3.0, 1.0]"));
        assert!(e.contains("fault[0].lambda[1]") && e.contains("0.01 to 2"), "{e}");
        let e = err(&GOOD.replace("lambda = [1.0, 0.8, 1.0]", "lambda = [1.0, 0.8, 1.0]\nsize = 2"));
        assert!(e.contains("unknown field") && e.contains("size"), "{e}");
        let e = err(&GOOD.replace("kind = \"channel-effectiveness\"", "kind = \"gremlins\""));
        assert!(e.contains("gremlins"), "{e}");
        let e = err(&GOOD.replace("start_s = 5.0", "start_s = 50.0"));
        assert!(e.contains("fault[0].start_s") && e.contains("inside the run"), "{e}");
    }
}
