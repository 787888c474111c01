//! A scenario's `[[fault]]` entries: actuators, sensors, the bus and the processes, and which of
//! them contradict each other.

use super::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};
use std::path::Path;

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

/// A measured signal, as the controller sees it. A sensor fault's size is in the signal's unit
/// at the user's edge: degrees for α and β, degrees per second for p, q and r, ft/s, ft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Signal {
    Alpha,
    Beta,
    P,
    Q,
    R,
    Velocity,
    Altitude,
}

impl Signal {
    pub const ALL: [Signal; 7] = [Signal::Alpha, Signal::Beta, Signal::P, Signal::Q, Signal::R, Signal::Velocity, Signal::Altitude];

    pub fn name(self) -> &'static str {
        match self {
            Signal::Alpha => "alpha",
            Signal::Beta => "beta",
            Signal::P => "p",
            Signal::Q => "q",
            Signal::R => "r",
            Signal::Velocity => "velocity",
            Signal::Altitude => "altitude",
        }
    }

    /// The unit a fault's size on this signal is given in.
    pub fn unit(self) -> &'static str {
        match self {
            Signal::Alpha | Signal::Beta => "deg",
            Signal::P | Signal::Q | Signal::R => "deg/s",
            Signal::Velocity => "ft/s",
            Signal::Altitude => "ft",
        }
    }

    /// Index in the measurement vector [α β p q r V h].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Factor from the user's unit to the model's (rad, rad/s, ft/s, ft).
    pub fn to_model(self) -> f64 {
        match self {
            Signal::Alpha | Signal::Beta | Signal::P | Signal::Q | Signal::R => std::f64::consts::PI / 180.0,
            Signal::Velocity | Signal::Altitude => 1.0,
        }
    }
}

/// How a crashed controller comes back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Restart {
    /// From the last checkpoint: the trajectory goes on as if nothing happened.
    Warm,
    /// From a fresh controller state at the current tick (adaptive gains lost).
    Cold,
    /// Not at all: the plant's `bus.on_controller_silent` policy and `bus.max_wait_s` decide.
    None,
}

impl Restart {
    pub fn name(self) -> &'static str {
        match self {
            Restart::Warm => "warm",
            Restart::Cold => "cold",
            Restart::None => "none",
        }
    }
}

/// A fault. Plant faults (actuators, sensors, bus) act from `start_s` until `end_s` (or the end
/// of the run); process faults happen once, at `start_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Fault {
    /// The paper's Λ = diag(λa, λe, λr).
    ChannelEffectiveness { start_s: f64, end_s: Option<f64>, lambda: [f64; 3] },
    /// One surface's effectiveness η.
    SurfaceEffectiveness { start_s: f64, end_s: Option<f64>, surface: Surface, effectiveness: f64 },
    /// A surface whose actuator stops where it is, or, with `at_deg`, runs to that angle (at its
    /// rate limit) and jams there.
    StuckSurface { start_s: f64, end_s: Option<f64>, surface: Surface, at_deg: Option<f64> },
    /// A surface that floats free: it makes no force or moment (effectiveness 0).
    FloatingSurface { start_s: f64, end_s: Option<f64>, surface: Surface },
    /// A slower actuator: rate limit `rate_dps` (if below the configured one).
    RateLimit { start_s: f64, end_s: Option<f64>, surface: Surface, rate_dps: f64 },
    /// Reduced travel: the surface is held within ±`limit_deg`.
    Saturation { start_s: f64, end_s: Option<f64>, surface: Surface, limit_deg: f64 },
    /// The controller sees the signal plus `bias` (the signal's unit).
    SensorBias { start_s: f64, end_s: Option<f64>, signal: Signal, bias: f64 },
    /// The controller sees the signal plus Gaussian noise of standard deviation `sigma`, drawn
    /// from a generator seeded with `seed` (the same seed gives the same noise).
    SensorNoise { start_s: f64, end_s: Option<f64>, signal: Signal, sigma: f64, seed: u64 },
    /// The controller sees the signal as it was `ticks` ticks earlier.
    SensorDelay { start_s: f64, end_s: Option<f64>, signal: Signal, ticks: u32 },
    /// The controller sees the signal's value at `start_s` until the fault ends.
    SensorFrozen { start_s: f64, end_s: Option<f64>, signal: Signal },
    /// The plant applies the command of `ticks` ticks earlier.
    CommandDelay { start_s: f64, end_s: Option<f64>, ticks: u32 },
    /// Each command is lost with `probability` (seeded); the plant holds the last one applied.
    CommandDrop { start_s: f64, end_s: Option<f64>, probability: f64, seed: u64 },
    /// The controller process dies at `start_s` (SIGABRT) and the launcher restarts it
    /// `restart_after_s` wall-clock seconds later, warm, cold or not at all.
    ControllerCrash {
        start_s: f64,
        restart: Restart,
        #[serde(default)]
        restart_after_s: f64,
    },
    /// The controller process stops answering at `start_s` for `duration_s` wall-clock seconds;
    /// the plant's `bus.on_controller_silent` policy decides what the aircraft does meanwhile.
    ControllerHang { start_s: f64, duration_s: f64 },
    /// The monitor process dies at `start_s`; restarted after `restart_after_s` wall-clock
    /// seconds (it rejoins and records the gap), or never when left out.
    MonitorCrash { start_s: f64, restart_after_s: Option<f64> },
}

/// Where a fault acts: faults with the same target that overlap in time contradict each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Target {
    SurfacePosition(Surface),
    SurfaceRate(Surface),
    SurfaceTravel(Surface),
    SensorSource(Signal),
    CommandDelay,
    CommandDrop,
    ControllerProcess,
    MonitorProcess,
}

impl Fault {
    /// Start and end in simulation time; process faults are instants (end = start).
    pub fn window(&self) -> (f64, Option<f64>) {
        use Fault::*;
        match *self {
            ChannelEffectiveness { start_s, end_s, .. }
            | SurfaceEffectiveness { start_s, end_s, .. }
            | StuckSurface { start_s, end_s, .. }
            | FloatingSurface { start_s, end_s, .. }
            | RateLimit { start_s, end_s, .. }
            | Saturation { start_s, end_s, .. }
            | SensorBias { start_s, end_s, .. }
            | SensorNoise { start_s, end_s, .. }
            | SensorDelay { start_s, end_s, .. }
            | SensorFrozen { start_s, end_s, .. }
            | CommandDelay { start_s, end_s, .. }
            | CommandDrop { start_s, end_s, .. } => (start_s, end_s),
            ControllerCrash { start_s, .. } | ControllerHang { start_s, .. } | MonitorCrash { start_s, .. } => (start_s, Some(start_s)),
        }
    }

    /// Whether the fault is one of the processes (acted out by the processes themselves and the
    /// launcher, so only on the bus).
    pub fn is_process(&self) -> bool {
        matches!(self, Fault::ControllerCrash { .. } | Fault::ControllerHang { .. } | Fault::MonitorCrash { .. })
    }

    /// Whether the fault acts at `t_s` (a tick's time, k·dt). A plant fault acts over
    /// [start, end); a process fault on exactly one tick, the nearest to its start.
    pub fn is_active(&self, t_s: f64, dt_s: f64) -> bool {
        let (start, end) = self.window();
        if self.is_process() {
            return (t_s / dt_s).round() == (start / dt_s).round();
        }
        t_s >= start && end.is_none_or(|e| t_s < e)
    }

    /// One line for an event log: the kind, its size and its window, in the scenario's terms.
    pub fn describe(&self) -> String {
        use Fault::*;
        let (start, end) = self.window();
        let window = match (self.is_process(), end) {
            (true, _) => format!("at {start} s"),
            (false, Some(e)) => format!("from {start} s to {e} s"),
            (false, None) => format!("from {start} s"),
        };
        let what = match self {
            ChannelEffectiveness { lambda, .. } => format!("Λ = diag({}, {}, {})", lambda[0], lambda[1], lambda[2]),
            SurfaceEffectiveness { surface, effectiveness, .. } => format!("{} effectiveness {effectiveness}", surface.name()),
            StuckSurface { surface, at_deg: None, .. } => format!("{} stuck where it is", surface.name()),
            StuckSurface { surface, at_deg: Some(a), .. } => format!("{} jammed at {a}°", surface.name()),
            FloatingSurface { surface, .. } => format!("{} floating (no moment)", surface.name()),
            RateLimit { surface, rate_dps, .. } => format!("{} rate limit {rate_dps}°/s", surface.name()),
            Saturation { surface, limit_deg, .. } => format!("{} travel ±{limit_deg}°", surface.name()),
            SensorBias { signal, bias, .. } => format!("{} sensor bias {bias} {}", signal.name(), signal.unit()),
            SensorNoise { signal, sigma, seed, .. } => format!("{} sensor noise σ = {sigma} {} (seed {seed})", signal.name(), signal.unit()),
            SensorDelay { signal, ticks, .. } => format!("{} sensor delayed {ticks} ticks", signal.name()),
            SensorFrozen { signal, .. } => format!("{} sensor frozen", signal.name()),
            CommandDelay { ticks, .. } => format!("commands delayed {ticks} ticks"),
            CommandDrop { probability, seed, .. } => format!("commands dropped with probability {probability} (seed {seed})"),
            ControllerCrash { restart, restart_after_s, .. } => match restart {
                Restart::None => "controller crash, no restart".to_string(),
                r => format!("controller crash, {} restart after {restart_after_s} s", r.name()),
            },
            ControllerHang { duration_s, .. } => format!("controller hangs for {duration_s} s"),
            MonitorCrash { restart_after_s: Some(d), .. } => format!("monitor crash, restart after {d} s"),
            MonitorCrash { restart_after_s: None, .. } => "monitor crash, no restart".to_string(),
        };
        format!("{}: {what} {window}", self.name())
    }

    pub fn name(&self) -> &'static str {
        use Fault::*;
        match self {
            ChannelEffectiveness { .. } => "channel-effectiveness",
            SurfaceEffectiveness { .. } => "surface-effectiveness",
            StuckSurface { .. } => "stuck-surface",
            FloatingSurface { .. } => "floating-surface",
            RateLimit { .. } => "rate-limit",
            Saturation { .. } => "saturation",
            SensorBias { .. } => "sensor-bias",
            SensorNoise { .. } => "sensor-noise",
            SensorDelay { .. } => "sensor-delay",
            SensorFrozen { .. } => "sensor-frozen",
            CommandDelay { .. } => "command-delay",
            CommandDrop { .. } => "command-drop",
            ControllerCrash { .. } => "controller-crash",
            ControllerHang { .. } => "controller-hang",
            MonitorCrash { .. } => "monitor-crash",
        }
    }

    /// What the fault sets, for the contradiction check (effectiveness, bias and noise compose:
    /// they multiply or add, so any number may overlap).
    pub(super) fn target(&self) -> Option<Target> {
        use Fault::*;
        match *self {
            StuckSurface { surface, .. } | FloatingSurface { surface, .. } => Some(Target::SurfacePosition(surface)),
            RateLimit { surface, .. } => Some(Target::SurfaceRate(surface)),
            Saturation { surface, .. } => Some(Target::SurfaceTravel(surface)),
            SensorDelay { signal, .. } | SensorFrozen { signal, .. } => Some(Target::SensorSource(signal)),
            CommandDelay { .. } => Some(Target::CommandDelay),
            CommandDrop { .. } => Some(Target::CommandDrop),
            ControllerCrash { .. } | ControllerHang { .. } => Some(Target::ControllerProcess),
            MonitorCrash { .. } => Some(Target::MonitorProcess),
            ChannelEffectiveness { .. } | SurfaceEffectiveness { .. } | SensorBias { .. } | SensorNoise { .. } => None,
        }
    }
}

impl Scenario {
    /// Faults that set the same thing (a surface's position, a signal's source, the command
    /// path, a process) must not overlap in time; a process that crashed with no restart can
    /// take no later fault.
    pub(super) fn check_contradictions(&self, path: &Path) -> Result<(), ScenarioError> {
        let end_of = |f: &Fault| f.window().1.unwrap_or(f64::INFINITY);
        for (i, a) in self.faults.iter().enumerate() {
            for (j, b) in self.faults.iter().enumerate().skip(i + 1) {
                let (Some(ta), Some(tb)) = (a.target(), b.target()) else { continue };
                if ta != tb {
                    continue;
                }
                let (sa, sb) = (a.window().0, b.window().0);
                let overlap = if a.is_process() { sa == sb } else { sa < end_of(b) && sb < end_of(a) };
                let dead = |f: &Fault| matches!(f, Fault::ControllerCrash { restart: Restart::None, .. } | Fault::MonitorCrash { restart_after_s: None, .. });
                let (first, later) = if sa <= sb { (a, b) } else { (b, a) };
                let after_death = a.is_process() && dead(first) && later.window().0 > first.window().0;
                if overlap || after_death {
                    let why = if after_death { format!("the process is gone after the {} (no restart)", first.describe()) } else { "they act on the same thing at the same time".to_string() };
                    return Err(ScenarioError::Range { path: path.into(), key: format!("fault[{j}]"), value: b.describe(), allowed: format!("no overlap with fault[{i}] ({}): {why}", a.describe()) });
                }
            }
        }
        Ok(())
    }

    /// Whether any fault needs the three processes (process faults cannot be acted out in one).
    pub fn has_process_faults(&self) -> bool {
        self.faults.iter().any(Fault::is_process)
    }
}

/// Most faults in one scenario (the trajectory's `fault_active` column is a bit mask of them).
pub const MAX_FAULTS: usize = 32;
/// Longest sensor or command delay, ticks.
pub const MAX_DELAY_TICKS: u32 = 10_000;
