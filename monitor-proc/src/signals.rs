//! What the monitor logs: one Rerun entity a signal, named as `design.md` lays the tree out
//! (`flight/…` the aircraft, `command/…` what it is asked to fly and what the controller
//! commands, `control/<name>` each telemetry value the controller declared), each with its unit
//! in the series name and the `trajectory.csv` column it equals.
//!
//! One table serves the logger (what to send), the layout (which plot a signal goes in) and the
//! read-back check (which column a recorded series must equal), so the three cannot drift apart;
//! the controller's telemetry joins it, by name, once the controller has declared it.

use simbus_shared::interface::Channel;
use simbus_shared::trajectory::{earth, ControlSample, PlantSample};

/// The plot a signal belongs to in the default layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    Angles,
    Rates,
    ThetaNorms,
    Lyapunov,
    Speed,
    Altitude,
    Mach,
    Qbar,
    Attitude,
    Control,
    Surfaces,
    Engine,
    Errors,
    Gusts,
    /// Latitude and longitude over the vehicle's Earth.
    Position,
    /// The velocity relative to the ground, north-east-down.
    Ground,
    /// The gravitation and the air's speed of sound and temperature where the vehicle is.
    EarthModel,
    /// A controller's telemetry the default layout does not place by name.
    Telemetry,
}

impl Group {
    pub const ALL: [Group; 18] = [
        Group::Angles,
        Group::Rates,
        Group::ThetaNorms,
        Group::Errors,
        Group::Speed,
        Group::Altitude,
        Group::Mach,
        Group::Qbar,
        Group::Attitude,
        Group::Control,
        Group::Surfaces,
        Group::Engine,
        Group::Gusts,
        Group::Lyapunov,
        Group::Position,
        Group::Ground,
        Group::EarthModel,
        Group::Telemetry,
    ];

    /// The plot's title.
    pub fn title(self) -> &'static str {
        match self {
            Group::Angles => "α, β and reference model (deg)",
            Group::Rates => "p, q, r and reference model (deg/s)",
            Group::ThetaNorms => "adaptive gains ‖θ‖",
            Group::Lyapunov => "scheduled Lyapunov matrix ‖P(t)‖",
            Group::Speed => "V vs command (ft/s)",
            Group::Altitude => "h vs command (ft)",
            Group::Mach => "Mach",
            Group::Qbar => "dynamic pressure q̄ (lbf/ft²)",
            Group::Attitude => "θ, φ, ψ (deg)",
            Group::Control => "u_nom and u_ad (deg)",
            Group::Surfaces => "surfaces: commanded and actual (deg)",
            Group::Engine => "throttle, speed brake, saturation, faults, command status",
            Group::Errors => "tracking errors: ‖e‖, α − α_m (deg)",
            Group::Gusts => "turbulence and gusts: u_g v_g w_g (ft/s), p_g q_g r_g (deg/s)",
            Group::Position => "latitude, longitude (deg)",
            Group::Ground => "velocity over the ground: north, east, down (ft/s)",
            Group::EarthModel => "gravity (ft/s²), speed of sound (ft/s), air temperature (°R)",
            Group::Telemetry => "controller telemetry",
        }
    }
}

/// One logged signal.
pub struct Signal {
    /// Rerun entity path.
    pub path: &'static str,
    /// Series name shown in the plot's legend, with its unit.
    pub label: &'static str,
    pub group: Group,
    /// The `trajectory.csv` column holding the same number, if the file has it.
    pub csv: Option<&'static str>,
    /// Its value at a tick.
    pub value: fn(&PlantSample, &ControlSample) -> f64,
}

macro_rules! signal {
    ($path:literal, $label:literal, $group:ident, $csv:expr, |$p:ident, $c:ident| $e:expr) => {
        Signal { path: $path, label: $label, group: Group::$group, csv: $csv, value: |$p, $c| $e }
    };
}

/// Every signal, in plot order.
#[rustfmt::skip]
pub const SIGNALS: &[Signal] = &[
    signal!("flight/state/alpha", "α (deg)", Angles, Some("alpha_deg"), |p, _c| p.alpha_deg),
    signal!("flight/state/beta", "β (deg)", Angles, Some("beta_deg"), |p, _c| p.beta_deg),
    signal!("flight/state/p", "p (deg/s)", Rates, Some("p_dps"), |p, _c| p.p_dps),
    signal!("flight/state/q", "q (deg/s)", Rates, Some("q_dps"), |p, _c| p.q_dps),
    signal!("flight/state/r", "r (deg/s)", Rates, Some("r_dps"), |p, _c| p.r_dps),
    signal!("flight/state/velocity", "V (ft/s)", Speed, Some("velocity_fps"), |p, _c| p.velocity_fps),
    signal!("command/velocity", "V_cmd (ft/s)", Speed, Some("velocity_cmd_fps"), |p, _c| p.velocity_cmd_fps),
    signal!("flight/state/altitude", "h (ft)", Altitude, Some("altitude_ft"), |p, _c| p.altitude_ft),
    signal!("command/altitude", "h_cmd (ft)", Altitude, Some("altitude_cmd_ft"), |p, _c| p.altitude_cmd_ft),
    signal!("flight/state/mach", "Mach", Mach, Some("mach"), |p, _c| p.mach),
    signal!("flight/state/qbar", "q̄ (lbf/ft²)", Qbar, Some("qbar_psf"), |p, _c| p.qbar_psf),
    signal!("flight/state/theta", "θ pitch (deg)", Attitude, Some("theta_deg"), |p, _c| p.theta_deg),
    signal!("flight/state/phi", "φ roll (deg)", Attitude, Some("phi_deg"), |p, _c| p.phi_deg),
    signal!("flight/state/psi", "ψ heading (deg)", Attitude, Some("psi_deg"), |p, _c| p.earth[earth::PSI_DEG]),
    signal!("flight/position/latitude", "geodetic latitude (deg)", Position, Some("latitude_deg"), |p, _c| p.earth[earth::LATITUDE_DEG]),
    signal!("flight/position/longitude", "longitude (deg)", Position, Some("longitude_deg"), |p, _c| p.earth[earth::LONGITUDE_DEG]),
    signal!("flight/ground/north", "north (ft/s)", Ground, Some("velocity_north_fps"), |p, _c| p.earth[earth::VELOCITY_NED_FPS]),
    signal!("flight/ground/east", "east (ft/s)", Ground, Some("velocity_east_fps"), |p, _c| p.earth[earth::VELOCITY_NED_FPS + 1]),
    signal!("flight/ground/down", "down (ft/s)", Ground, Some("velocity_down_fps"), |p, _c| p.earth[earth::VELOCITY_NED_FPS + 2]),
    signal!("atmosphere/gravity", "g (ft/s²)", EarthModel, Some("gravity_fps2"), |p, _c| p.earth[earth::GRAVITY_FPS2]),
    signal!("atmosphere/sound_speed", "a (ft/s)", EarthModel, Some("sound_speed_fps"), |p, _c| p.earth[earth::SOUND_SPEED_FPS]),
    signal!("atmosphere/temperature", "T (°R)", EarthModel, Some("air_temperature_degr"), |p, _c| p.earth[earth::TEMPERATURE_DEGR]),
    signal!("command/surface/aileron", "δa cmd (deg)", Surfaces, Some("aileron_cmd_deg"), |_p, c| c.aileron_cmd_deg),
    signal!("command/surface/elevator", "δe cmd (deg)", Surfaces, Some("elevator_cmd_deg"), |_p, c| c.elevator_cmd_deg),
    signal!("command/surface/rudder", "δr cmd (deg)", Surfaces, Some("rudder_cmd_deg"), |_p, c| c.rudder_cmd_deg),
    signal!("flight/surface/left", "left stabilizer (deg)", Surfaces, Some("left_deg"), |p, _c| p.left_deg),
    signal!("flight/surface/right", "right stabilizer (deg)", Surfaces, Some("right_deg"), |p, _c| p.right_deg),
    signal!("flight/surface/rudder", "rudder (deg)", Surfaces, Some("rudder_deg"), |p, _c| p.rudder_deg),
    signal!("command/throttle", "throttle (0–1)", Engine, Some("throttle"), |_p, c| c.throttle),
    signal!("command/speed_brake", "speed brake (0–1)", Engine, Some("speed_brake"), |_p, c| c.speed_brake),
    signal!("fault/active", "active faults (bit i: fault[i])", Engine, Some("fault_active"), |p, _c| f64::from(p.fault_active)),
    signal!("command/status", "command flown: 0 fresh, 1 dropped (held), 2 delayed", Engine, Some("command_status"), |p, _c| f64::from(p.command_status)),
    signal!("flight/measured/alpha", "α measured (deg)", Angles, Some("alpha_measured_deg"), |p, _c| p.measured[0]),
    signal!("flight/measured/beta", "β measured (deg)", Angles, Some("beta_measured_deg"), |p, _c| p.measured[1]),
    signal!("flight/measured/p", "p measured (deg/s)", Rates, Some("p_measured_dps"), |p, _c| p.measured[2]),
    signal!("flight/measured/q", "q measured (deg/s)", Rates, Some("q_measured_dps"), |p, _c| p.measured[3]),
    signal!("flight/measured/r", "r measured (deg/s)", Rates, Some("r_measured_dps"), |p, _c| p.measured[4]),
    signal!("flight/measured/velocity", "V measured (ft/s)", Speed, Some("velocity_measured_fps"), |p, _c| p.measured[5]),
    signal!("flight/measured/altitude", "h measured (ft)", Altitude, Some("altitude_measured_ft"), |p, _c| p.measured[6]),
    signal!("atmosphere/gust/u", "u_g (ft/s)", Gusts, Some("gust_u_fps"), |p, _c| p.gust[0]),
    signal!("atmosphere/gust/v", "v_g (ft/s)", Gusts, Some("gust_v_fps"), |p, _c| p.gust[1]),
    signal!("atmosphere/gust/w", "w_g (ft/s)", Gusts, Some("gust_w_fps"), |p, _c| p.gust[2]),
    signal!("atmosphere/gust/p", "p_g (deg/s)", Gusts, Some("gust_p_dps"), |p, _c| p.gust[3]),
    signal!("atmosphere/gust/q", "q_g (deg/s)", Gusts, Some("gust_q_dps"), |p, _c| p.gust[4]),
    signal!("atmosphere/gust/r", "r_g (deg/s)", Gusts, Some("gust_r_dps"), |p, _c| p.gust[5]),
];

/// Where the default layout puts a telemetry value the paper's controller reports, with the
/// legend it gets there: (name, legend, plot).
#[rustfmt::skip]
const KNOWN_TELEMETRY: &[(&str, &str, Group)] = &[
    ("alpha_m_deg", "α_m (deg)", Group::Angles),
    ("beta_m_deg", "β_m (deg)", Group::Angles),
    ("p_m_dps", "p_m (deg/s)", Group::Rates),
    ("q_m_dps", "q_m (deg/s)", Group::Rates),
    ("r_m_dps", "r_m (deg/s)", Group::Rates),
    ("theta_norm", "‖θ‖", Group::ThetaNorms),
    ("theta_x_norm", "‖θ_x‖", Group::ThetaNorms),
    ("theta_d_norm", "‖θ_d‖", Group::ThetaNorms),
    ("e_norm", "‖e‖ (rad, rad/s)", Group::Errors),
    ("e_alpha_deg", "α − α_m (deg)", Group::Errors),
    ("p_norm", "‖P‖ Frobenius", Group::Lyapunov),
    ("u_nom_a_deg", "u_nom δa (deg)", Group::Control),
    ("u_nom_e_deg", "u_nom δe2 (deg)", Group::Control),
    ("u_nom_r_deg", "u_nom δr (deg)", Group::Control),
    ("u_ad_a_deg", "u_ad δa (deg)", Group::Control),
    ("u_ad_e_deg", "u_ad δe2 (deg)", Group::Control),
    ("u_ad_r_deg", "u_ad δr (deg)", Group::Control),
    ("elevator_outer_deg", "δe1 outer loop (deg)", Group::Control),
    ("saturated", "a surface command saturated (0/1)", Group::Engine),
];

/// One telemetry value of the controller's as the monitor logs it: `control/<name>`, its legend
/// with its unit, its plot; its `trajectory.csv` column is its name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TelemetrySignal {
    pub name: String,
    pub path: String,
    pub label: String,
    pub group: Group,
}

impl TelemetrySignal {
    pub fn of(c: &Channel) -> Self {
        let (label, group) = match KNOWN_TELEMETRY.iter().find(|(n, _, _)| *n == c.name) {
            Some(&(_, label, group)) => (label.to_string(), group),
            None if c.unit.is_empty() => (c.name.clone(), Group::Telemetry),
            None => (format!("{} ({})", c.name, c.unit), Group::Telemetry),
        };
        Self { name: c.name.clone(), path: format!("control/{}", c.name), label, group }
    }
}

/// Text-log entities: events at the tick they happen.
pub mod events {
    /// Faults starting and ending.
    pub const FAULT: &str = "fault/events";
    /// Controller restarts, swaps (epochs), variants.
    pub const CONTROLLER: &str = "control/events";
    /// The monitor itself: joins, rejoins, gaps, drops.
    pub const MONITOR: &str = "monitor/events";
    pub const ALL: [&str; 3] = [FAULT, CONTROLLER, MONITOR];
    /// Each scenario fault's own entity, `fault/<i>-<kind>` under this: its start and end.
    pub const FAULT_ENTITIES: &str = "fault/each";

    /// The entity of the scenario's `fault[index]`.
    pub fn fault_entity(index: usize, kind: &str) -> String {
        format!("{FAULT_ENTITIES}/{index}-{kind}")
    }
}

/// The two timelines every sample is logged on.
pub mod timeline {
    /// Simulation time, s (a duration timeline).
    pub const SIM_TIME: &str = "sim_time";
    /// The plant's tick number (a sequence timeline).
    pub const TICK: &str = "tick";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_unique_and_every_csv_column_named_exists() {
        use simbus_shared::trajectory::FIXED_COLUMNS;
        let mut paths: Vec<_> = SIGNALS.iter().map(|s| s.path).collect();
        paths.sort();
        let n = paths.len();
        paths.dedup();
        assert_eq!(paths.len(), n, "duplicate entity paths");
        for s in SIGNALS {
            if let Some(c) = s.csv {
                assert!(FIXED_COLUMNS.contains(&c), "{}: no column {c} in trajectory.csv", s.path);
            }
        }
    }

    #[test]
    fn with_the_paper_controllers_telemetry_every_group_has_a_signal_and_the_design_entities_are_there() {
        let paper: Vec<TelemetrySignal> = control::controller::TELEMETRY.iter().map(|(n, u)| TelemetrySignal::of(&Channel::new(n, u))).collect();
        for g in Group::ALL.into_iter().filter(|&g| g != Group::Telemetry) {
            assert!(SIGNALS.iter().any(|s| s.group == g) || paper.iter().any(|s| s.group == g), "{g:?} is empty");
        }
        assert!(paper.iter().all(|s| s.group != Group::Telemetry), "every paper value has its plot");
        // design.md: flight/state/alpha, control/theta_norm, control/u_ad_e_deg, command/, fault/.
        for p in ["flight/state/alpha", "command/altitude", "fault/active"] {
            assert!(SIGNALS.iter().any(|s| s.path == p), "{p} missing");
        }
        for p in ["control/theta_norm", "control/u_ad_e_deg"] {
            assert!(paper.iter().any(|s| s.path == p), "{p} missing");
        }
    }

    #[test]
    fn a_value_the_layout_does_not_know_goes_to_the_telemetry_plot_with_its_unit() {
        let s = TelemetrySignal::of(&Channel::new("pitch_error", "deg"));
        assert_eq!((s.path.as_str(), s.label.as_str(), s.group), ("control/pitch_error", "pitch_error (deg)", Group::Telemetry));
    }
}
