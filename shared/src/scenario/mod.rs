//! The scenario file (TOML): flight condition, command profile, controller, faults ([`faults`]),
//! the air's motion ([`air`]), when a run is lost ([`divergence`]) and how the bus treats the
//! controller. Unknown keys are rejected; every number is range-checked before anything runs
//! ([`validate`]), and errors name the file, the key and the allowed range.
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

mod air;
mod divergence;
mod faults;
mod law;
mod validate;
mod vehicle;
pub use law::{DataLawSection, LawCommand, LawStart, LawStep};
pub use vehicle::{DaveMlFiles, EarthKind, EarthSection, StartSection, WindSection};

pub use air::*;
pub use divergence::*;
pub use faults::*;

/// The largest scenario file read, bytes: far above any real scenario (the paper's is 3 kB, and
/// [`MAX_WAYPOINTS`] waypoints take ~0.8 MB), far below what would strain the parser's memory.
pub const MAX_FILE_BYTES: u64 = 2 << 20;
/// Most waypoints of a command (one every 10 ms for 100 s, or every 3.6 s for ten hours).
pub const MAX_WAYPOINTS: usize = 10_000;
/// The integration step's range, s. RK4 stays stable and accurate well past the plant's fastest
/// mode at the upper end (the actuators' 50 ms lag: |λ·dt| = 1 against RK4's stability bound of
/// 2.79); below the lower end nothing in the model changes and a run only costs time and disk.
pub const DT_RANGE_S: (f64, f64) = (0.001, 0.05);
/// Most ticks a run may have after its first (duration_s / dt_s): ten hours at 10 ms, a
/// trajectory of ~4.3 GB (`trajectory::ROW_BYTES_ESTIMATE` a tick).
pub const MAX_TICKS: f64 = 3.6e6;

#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error(transparent)]
    Read(#[from] crate::files::InputError),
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
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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
    /// A vehicle given as DAVE-ML files instead of the X-15 (then `weight_lb` and `limits` are
    /// the files' and the X-15's, unused).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub daveml: Option<DaveMlFiles>,
}

impl LimitSet {
    pub fn name(self) -> &'static str {
        match self {
            LimitSet::Paper => "paper",
            LimitSet::Aircraft => "aircraft",
        }
    }
}

impl Default for Aircraft {
    fn default() -> Self {
        Self { weight_lb: default_weight(), limits: LimitSet::Paper, daveml: None }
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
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
    #[serde(default, deserialize_with = "three_or_none")]
    pub channel_rates: Option<[f64; 3]>,
    /// "none" is the paper's reference model; "outer-loop" (default) also answers δe1.
    pub reference_input: Option<ReferenceInput>,
    pub speed_pid: Option<Pid>,
    pub altitude_pid: Option<Pid>,
    /// A control law given as DAVE-ML, for a DAVE-ML aircraft: it flies instead of the held
    /// trim (law.rs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub daveml: Option<DataLawSection>,
    /// The gain schedule's design grid, for a DAVE-ML aircraft under `[command]` (the X-15's is
    /// its own: V 2,000–7,000 ft/s, h 40,000–120,000 ft).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<ScheduleGrid>,
}

/// Where a gain schedule is designed: every pair of these airspeeds and heights, ascending.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleGrid {
    pub velocities_fps: Vec<f64>,
    pub altitudes_ft: Vec<f64>,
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
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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
    /// The Earth, start and mean wind of a DAVE-ML aircraft (the X-15 flies its sphere, trimmed
    /// at the first waypoint, in still mean air).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub earth: Option<EarthSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<WindSection>,
    /// What the X-15 is commanded to fly (none for a DAVE-ML aircraft).
    #[serde(default)]
    pub command: CommandProfile,
    #[serde(default)]
    pub controller: ControllerSection,
    #[serde(default, rename = "fault")]
    pub faults: Vec<Fault>,
    /// Continuous turbulence (none when left out).
    pub turbulence: Option<Turbulence>,
    #[serde(default, rename = "gust")]
    pub gusts: Vec<Gust>,
    #[serde(default)]
    pub divergence: Divergence,
    #[serde(default)]
    pub bus: BusSection,
}

impl Scenario {
    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::parse(&Self::read(path)?, path)
    }

    /// A scenario file's text: a regular file of at most [`MAX_FILE_BYTES`] (a scenario is a
    /// page of TOML; at most [`MAX_WAYPOINTS`] waypoints), read once.
    pub fn read(path: &Path) -> Result<String, ScenarioError> {
        Ok(crate::files::read_input_text(path, "scenario", MAX_FILE_BYTES)?)
    }

    /// The ticks a run flies, 0 to duration_s / dt_s (rounded) both included.
    pub fn ticks(&self) -> u64 {
        (self.duration_s / self.dt_s).round() as u64 + 1
    }

    /// Parses and validates scenario text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(ScenarioError::Range { path: path.into(), key: "(the file)".into(), value: format!("{} bytes", text.len()), allowed: format!("at most {MAX_FILE_BYTES} bytes") });
        }
        let s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse { path: path.into(), message: e.to_string() })?;
        s.validate(path)?;
        Ok(s)
    }
}

/// Three numbers, no more and no fewer (serde takes an array's first three and drops the rest).
pub(crate) fn three<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| serde::de::Error::invalid_length(v.len(), &"three numbers"))
}

fn three_or_none<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    three(d).map(Some)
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
        assert!(s.faults[0].is_active(5.0, 0.01) && !s.faults[0].is_active(4.99, 0.01));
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
        assert!(e.contains("`dt_s` = 0") && e.contains("0.001 to 0.05 s"), "{e}");
        let e = err(&GOOD.replace("lambda = [1.0, 0.8, 1.0]", "lambda = [1.0, 3.0, 1.0]"));
        assert!(e.contains("fault[0].lambda[1]") && e.contains("0.01 to 2"), "{e}");
        let e = err(&GOOD.replace("lambda = [1.0, 0.8, 1.0]", "lambda = [1.0, 0.8, 1.0]\nsize = 2"));
        assert!(e.contains("unknown field") && e.contains("size"), "{e}");
        let e = err(&GOOD.replace("kind = \"channel-effectiveness\"", "kind = \"gremlins\""));
        assert!(e.contains("gremlins"), "{e}");
        let e = err(&GOOD.replace("start_s = 5.0", "start_s = 50.0"));
        assert!(e.contains("fault[0].start_s") && e.contains("inside the run"), "{e}");
    }

    fn with_faults(faults: &str) -> Result<Scenario, ScenarioError> {
        let base = GOOD.split("[[fault]]").next().unwrap();
        Scenario::parse(&format!("{base}{faults}"), Path::new("s.toml"))
    }

    #[test]
    fn every_fault_kind_parses() {
        let s = with_faults(
            r#"
[[fault]]
kind = "stuck-surface"
start_s = 1.0
surface = "right-stabilizer"
at_deg = -5.0
[[fault]]
kind = "floating-surface"
start_s = 1.0
surface = "rudder"
[[fault]]
kind = "rate-limit"
start_s = 1.0
surface = "left-stabilizer"
rate_dps = 5.0
[[fault]]
kind = "saturation"
start_s = 1.0
end_s = 2.0
surface = "left-stabilizer"
limit_deg = 4.0
[[fault]]
kind = "sensor-bias"
start_s = 1.0
signal = "alpha"
bias = 2.0
[[fault]]
kind = "sensor-noise"
start_s = 1.0
signal = "q"
sigma = 0.1
seed = 7
[[fault]]
kind = "sensor-delay"
start_s = 1.0
signal = "alpha"
ticks = 5
[[fault]]
kind = "sensor-frozen"
start_s = 1.0
signal = "altitude"
[[fault]]
kind = "command-delay"
start_s = 1.0
ticks = 3
[[fault]]
kind = "command-drop"
start_s = 1.0
probability = 0.2
seed = 1
[[fault]]
kind = "controller-crash"
start_s = 4.0
restart = "cold"
restart_after_s = 0.5
[[fault]]
kind = "controller-hang"
start_s = 8.0
duration_s = 1.0
[[fault]]
kind = "monitor-crash"
start_s = 3.0
"#,
        )
        .unwrap();
        assert_eq!(s.faults.len(), 13);
        assert!(s.has_process_faults());
        assert_eq!(s.faults[0].describe(), "stuck-surface: right-stabilizer jammed at -5° from 1 s");
        // A process fault is an instant: active on its own tick only.
        let crash = &s.faults[10];
        assert!(crash.is_active(4.0, 0.01) && !crash.is_active(4.01, 0.01) && !crash.is_active(3.99, 0.01));
        // One tick exactly, also where k·dt rounds near the start (16.1 s: ticks 1610 and 1611
        // both lie within dt of it in floating point).
        let at = |start: f64| Fault::ControllerHang { start_s: start, duration_s: 1.0 };
        for start in (1..1600).map(|k| k as f64 * 0.1) {
            let ticks: Vec<u64> = (0..16_001u64).filter(|&k| at(start).is_active(k as f64 * 0.01, 0.01)).collect();
            assert_eq!(ticks.len(), 1, "{start} s active at ticks {ticks:?}");
        }
    }

    #[test]
    fn contradictory_faults_are_refused_before_the_run() {
        let stuck = |start: f64, end: &str| format!("[[fault]]\nkind = \"stuck-surface\"\nstart_s = {start}\n{end}surface = \"rudder\"\n");
        let e = with_faults(&(stuck(1.0, "") + &stuck(5.0, ""))).unwrap_err().to_string();
        assert!(e.contains("fault[1]") && e.contains("fault[0]") && e.contains("same thing"), "{e}");
        // Back to back is fine.
        assert!(with_faults(&(stuck(1.0, "end_s = 5.0\n") + &stuck(5.0, ""))).is_ok());
        let e =
            with_faults("[[fault]]\nkind = \"controller-crash\"\nstart_s = 2.0\nrestart = \"none\"\n[[fault]]\nkind = \"controller-hang\"\nstart_s = 4.0\nduration_s = 1.0\n").unwrap_err().to_string();
        assert!(e.contains("no restart"), "{e}");
        let e = with_faults("[[fault]]\nkind = \"sensor-delay\"\nstart_s = 2.0\nsignal = \"beta\"\nticks = 0\n").unwrap_err().to_string();
        assert!(e.contains("fault[0].ticks") && e.contains("1 to 10000"), "{e}");
        let e = with_faults("[[fault]]\nkind = \"sensor-bias\"\nstart_s = 2.0\nsignal = \"gamma\"\nbias = 1.0\n").unwrap_err().to_string();
        assert!(e.contains("gamma"), "{e}");
        let e = with_faults("[[fault]]\nkind = \"controller-crash\"\nstart_s = 20.0\nrestart = \"warm\"\n").unwrap_err().to_string();
        assert!(e.contains("fault[0].start_s") && e.contains("a tick inside the run"), "{e}");
        let e = with_faults("[[fault]]\nkind = \"controller-crash\"\nstart_s = 2.0\nrestart = \"warm\"\nrestart_after_s = 12.0\n").unwrap_err().to_string();
        assert!(e.contains("fault[0].restart_after_s") && e.contains("bus.max_wait_s = 10"), "{e}");
        let e = with_faults("[[fault]]\nkind = \"command-drop\"\nstart_s = 2.0\nprobability = 1.5\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("fault[0].probability") && e.contains("0 to 1"), "{e}");
    }

    #[test]
    fn turbulence_and_gusts_parse_and_bad_ones_are_named() {
        let s = with_faults("[turbulence]\nexceedance = \"moderate\"\nseed = 3\n[[gust]]\nstart_s = 4.0\naxis = \"w\"\namplitude_fps = -20.0\nlength_ft = 500.0\n").unwrap();
        let t = s.turbulence.unwrap();
        assert_eq!((t.exceedance.map(ExceedanceLevel::probability), t.seed, t.start_s), (Some(1e-3), 3, 0.0));
        assert_eq!(s.gusts[0].axis, GustAxis::W);
        let s = with_faults("[turbulence]\nsigma_fps = [3.0, 2.0, 4]\nseed = 1\n").unwrap();
        assert_eq!(s.turbulence.unwrap().sigma_fps.unwrap().components(), [3.0, 2.0, 4.0]);
        let e = with_faults("[turbulence]\nsigma_fps = 3.0\nexceedance = 1e-3\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("`turbulence`") && e.contains("exactly one"), "{e}");
        let e = with_faults("[turbulence]\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("exactly one"), "{e}");
        let e = with_faults("[turbulence]\nsigma_fps = 500.0\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("turbulence.sigma_fps[0]") && e.contains("0 to 200 ft/s"), "{e}");
        let e = with_faults("[turbulence]\nexceedance = 3e-3\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("turbulence.exceedance") && e.contains("1e-4"), "{e}");
        let e = with_faults("[turbulence]\nexceedance = \"bumpy\"\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("bumpy") && e.contains("moderate"), "{e}");
        let e = with_faults("[turbulence]\nsigma_fps = [1.0, 2.0]\nseed = 1\n").unwrap_err().to_string();
        assert!(e.contains("sigma_fps") && e.contains("three"), "{e}");
        let e = with_faults("[turbulence]\nsigma_fps = 1.0\nseed = 1\nstart_s = 30.0\n").unwrap_err().to_string();
        assert!(e.contains("turbulence.start_s") && e.contains("inside the run"), "{e}");
        let e = with_faults("[turbulence]\nsigma_fps = 1.0\nseed = 1\nscale_ft = 9.0\n").unwrap_err().to_string();
        assert!(e.contains("unknown field") && e.contains("scale_ft"), "{e}");
        // A chart level with no low-altitude pairing needs a wind at 20 ft if the run may fly low.
        let low = "[divergence]\nmin_altitude_ft = 500.0\n[turbulence]\nexceedance = 1e-4\nseed = 1\n";
        let e = with_faults(low).unwrap_err().to_string();
        assert!(e.contains("turbulence.wind_20ft_kt") && e.contains("below 2,000 ft"), "{e}");
        assert!(with_faults(&format!("{low}wind_20ft_kt = 20.0\n")).is_ok());
        let e = with_faults("[[gust]]\nstart_s = 4.0\naxis = \"x\"\namplitude_fps = 2.0\nlength_ft = 500.0\n").unwrap_err().to_string();
        assert!(e.contains("`x`") || e.contains("\"x\""), "{e}");
        let e = with_faults("[[gust]]\nstart_s = 4.0\naxis = \"u\"\namplitude_fps = 2.0\nlength_ft = 1.0\n").unwrap_err().to_string();
        assert!(e.contains("gust[0].length_ft") && e.contains("10 to 100000"), "{e}");
    }

    #[test]
    fn a_run_off_its_command_is_lost_track_by_default_and_the_bound_says_which() {
        let d = Divergence::default();
        let x = Excursion { alpha_deg: 3.0, beta_deg: 0.0, altitude_ft: 60_000.0, altitude_cmd_ft: 60_100.0, velocity_fps: 3_000.0, velocity_cmd_fps: 3_010.0 };
        assert_eq!(d.check(&x), None);
        let off = Excursion { altitude_ft: 30_000.0, altitude_cmd_ft: 60_400.0, ..x };
        assert_eq!(d.check(&off), Some(Loss::AltitudeError { value_ft: 30_400.0, limit_ft: 5_000.0 }));
        assert!(d.check(&off).unwrap().is_lost_track());
        // The kind names the serde tag the summary carries.
        let l = d.check(&off).unwrap();
        assert_eq!(serde_json::to_value(&l).unwrap()["kind"], l.kind());
        let slow = Excursion { velocity_fps: 1_900.0, ..x };
        assert_eq!(d.check(&slow), Some(Loss::VelocityError { value_fps: 1_110.0, limit_fps: 1_000.0 }));
        // The envelope bounds come first.
        let spin = Excursion { alpha_deg: -45.0, ..off };
        assert_eq!(d.check(&spin), Some(Loss::Alpha { value_deg: 45.0, limit_deg: 40.0 }));
        assert_eq!(d.check(&spin).unwrap().describe(), "|α| = 45.0° > 40°");
        // The largest bound turns lost track off.
        let off_track = Divergence { max_altitude_error_ft: LOST_TRACK_OFF, ..d };
        assert_eq!(off_track.check(&off), None);
        let e = err(&format!("{GOOD}\n[divergence]\nmax_velocity_error_fps = 0.0\n"));
        assert!(e.contains("divergence.max_velocity_error_fps") && e.contains("1000000"), "{e}");
    }
}
