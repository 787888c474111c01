//! The open controller interface: what any controller observes at a tick, what it commands,
//! and the telemetry it declares — the types a controller's author programs against (the
//! `simbus-controller` crate re-exports them) and the bus carries as they are (`#[repr(C)]`
//! plain data; the Python SDK mirrors these layouts field for field).
//!
//! Units are in the names: angles in radians, rates in rad/s, speeds in ft/s, altitudes in ft,
//! dynamic pressure in lbf/ft² (the model's US customary units; degrees only at the edges, in
//! files and plots). Signs as NASA TN D-1157: surfaces positive trailing edge down, right
//! aileron up and left rudder; body rates positive right-handed about x forward, y right, z down.

#[cfg(feature = "bus")]
use iceoryx2::prelude::ZeroCopySend;

use crate::wire::UnknownCode;

/// What a controller observes at a tick: the measured values (after the scenario's sensor
/// faults) a flight-control engineer may feed back, and the command to track.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::Observation"))]
pub struct Observation {
    pub tick: u64,
    pub t_s: f64,
    /// The step to the next tick, s.
    pub dt_s: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub p_rad_s: f64,
    pub q_rad_s: f64,
    pub r_rad_s: f64,
    pub phi_rad: f64,
    pub theta_rad: f64,
    pub psi_rad: f64,
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    /// γ, the flight-path angle.
    pub flight_path_rad: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    /// X_gc(t): the commanded speed and altitude, and their rates.
    pub velocity_cmd_fps: f64,
    pub altitude_cmd_ft: f64,
    pub velocity_cmd_rate_fps2: f64,
    pub altitude_cmd_rate_fps: f64,
    /// Where the vehicle is over its Earth (geodetic latitude, Earth-fixed longitude) and how it
    /// moves over the ground (north, east, down): what a navigator steers by.
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    pub velocity_north_fps: f64,
    pub velocity_east_fps: f64,
    pub velocity_down_fps: f64,
}

impl Observation {
    /// X_p = [α β p q r] (rad, rad/s).
    pub fn x_p(&self) -> [f64; 5] {
        [self.alpha_rad, self.beta_rad, self.p_rad_s, self.q_rad_s, self.r_rad_s]
    }
}

/// The surfaces a controller moves: the three channels (δa = (δL − δR)/2, δe = (δL + δR)/2, δr),
/// or the two horizontal stabilizers and the rudder directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surfaces {
    Channels { aileron_rad: f64, elevator_rad: f64, rudder_rad: f64 },
    Direct { left_stabilizer_rad: f64, right_stabilizer_rad: f64, rudder_rad: f64 },
}

impl Surfaces {
    /// As channels: [δa, δe, δr].
    pub fn channels_rad(&self) -> [f64; 3] {
        match *self {
            Surfaces::Channels { aileron_rad, elevator_rad, rudder_rad } => [aileron_rad, elevator_rad, rudder_rad],
            Surfaces::Direct { left_stabilizer_rad: l, right_stabilizer_rad: r, rudder_rad } => [(l - r) / 2.0, (l + r) / 2.0, rudder_rad],
        }
    }
}

/// What a controller commands for the step after its tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub surfaces: Surfaces,
    /// XLR-99 throttle, 0 (its 50 % minimum) to 1.
    pub throttle: f64,
    /// Speed-brake opening, 0 to 1 (of 35°).
    pub speed_brake: f64,
}

/// A [`Command`] as the bus carries it: the surfaces' form as a code
/// ([`WireCommand::CHANNELS`] or [`WireCommand::DIRECT`]) and its three angles in that form's
/// order. Converted to and from [`Command`] here and nowhere else.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::WireCommand"))]
pub struct WireCommand {
    pub surfaces: u32,
    pub _pad: u32,
    /// [δa, δe, δr] or [δ_left, δ_right, δr], rad.
    pub surface_rad: [f64; 3],
    pub throttle: f64,
    pub speed_brake: f64,
}

impl WireCommand {
    pub const CHANNELS: u32 = 0;
    pub const DIRECT: u32 = 1;

    pub fn of(c: &Command) -> Self {
        let (surfaces, surface_rad) = match c.surfaces {
            Surfaces::Channels { aileron_rad, elevator_rad, rudder_rad } => (Self::CHANNELS, [aileron_rad, elevator_rad, rudder_rad]),
            Surfaces::Direct { left_stabilizer_rad, right_stabilizer_rad, rudder_rad } => (Self::DIRECT, [left_stabilizer_rad, right_stabilizer_rad, rudder_rad]),
        };
        Self { surfaces, _pad: 0, surface_rad, throttle: c.throttle, speed_brake: c.speed_brake }
    }

    pub fn command(&self) -> Result<Command, UnknownCode> {
        let [a, b, r] = self.surface_rad;
        let surfaces = match self.surfaces {
            Self::CHANNELS => Surfaces::Channels { aileron_rad: a, elevator_rad: b, rudder_rad: r },
            Self::DIRECT => Surfaces::Direct { left_stabilizer_rad: a, right_stabilizer_rad: b, rudder_rad: r },
            code => return Err(UnknownCode { field: "ControlCommand.command.surfaces", code }),
        };
        Ok(Command { surfaces, throttle: self.throttle, speed_brake: self.speed_brake })
    }
}

/// One telemetry value a controller reports each tick: its name (the Rerun entity
/// `control/<name>` and the trajectory's column) and its unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    pub name: String,
    pub unit: String,
}

impl Channel {
    pub fn new(name: &str, unit: &str) -> Self {
        Self { name: name.into(), unit: unit.into() }
    }
}

/// Most telemetry values a controller may declare.
pub const MAX_TELEMETRY: usize = 64;
/// Longest telemetry (and controller) name, bytes.
pub const MAX_NAME_BYTES: usize = 31;
/// Longest unit, bytes.
pub const MAX_UNIT_BYTES: usize = 15;

/// Why a controller's declaration (its name, its telemetry) cannot travel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TelemetryError {
    TooMany { declared: usize },
    BadName { index: usize, name: String },
    BadUnit { index: usize, unit: String },
    Duplicate { name: String },
    Reserved { name: String },
    BadControllerName { name: String },
}

impl std::fmt::Display for TelemetryError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            TelemetryError::TooMany { declared } => write!(f, "{declared} telemetry values declared: at most {MAX_TELEMETRY}"),
            TelemetryError::BadName { index, name } => write!(f, "telemetry[{index}] = {name:?}: a name is 1 to {MAX_NAME_BYTES} bytes of a-z, 0-9 and _, starting with a letter"),
            TelemetryError::BadUnit { index, unit } => write!(f, "telemetry[{index}] unit {unit:?}: at most {MAX_UNIT_BYTES} bytes of printable text"),
            TelemetryError::Duplicate { name } => write!(f, "telemetry {name:?} declared twice"),
            TelemetryError::Reserved { name } => {
                write!(f, "telemetry {name:?} is a column trajectory.csv already has (the plant's or the command's) or the Rerun event log control/events: choose another name")
            }
            TelemetryError::BadControllerName { name } => write!(f, "controller name {name:?}: 1 to {MAX_NAME_BYTES} bytes of a-z, 0-9, _ and -, starting with a letter"),
        }
    }
}

impl std::error::Error for TelemetryError {}

fn is_name(n: &str, extra: u8) -> bool {
    let n = n.as_bytes();
    !n.is_empty() && n.len() <= MAX_NAME_BYTES && n[0].is_ascii_lowercase() && n.iter().all(|&b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == extra)
}

/// Checks a declaration: at most [`MAX_TELEMETRY`] values, names that are file columns and
/// Rerun paths as they stand and not already the trajectory's own columns, none twice.
pub fn check_telemetry(channels: &[Channel]) -> Result<(), TelemetryError> {
    if channels.len() > MAX_TELEMETRY {
        return Err(TelemetryError::TooMany { declared: channels.len() });
    }
    for (index, c) in channels.iter().enumerate() {
        if !is_name(&c.name, b'_') {
            return Err(TelemetryError::BadName { index, name: c.name.clone() });
        }
        if c.unit.len() > MAX_UNIT_BYTES || c.unit.bytes().any(|b| b.is_ascii_control()) {
            return Err(TelemetryError::BadUnit { index, unit: c.unit.clone() });
        }
        // `events` is the Rerun text log `control/events`.
        if crate::trajectory::FIXED_COLUMNS.contains(&c.name.as_str()) || c.name == "events" {
            return Err(TelemetryError::Reserved { name: c.name.clone() });
        }
        if channels[..index].iter().any(|o| o.name == c.name) {
            return Err(TelemetryError::Duplicate { name: c.name.clone() });
        }
    }
    Ok(())
}

/// Checks a controller's name (`summary.json`'s `controller`, the Rerun events).
pub fn check_controller_name(name: &str) -> Result<(), TelemetryError> {
    if is_name(name, b'-') {
        Ok(())
    } else {
        Err(TelemetryError::BadControllerName { name: name.into() })
    }
}

/// The layout of a declaration: FNV-1a over its names and units, never 0 (0 marks "no
/// declaration"). A control sample carries it, so that its values are read by the names they
/// were filled under even when a swap brings a controller with other telemetry.
pub fn layout_of(channels: &[Channel]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for c in channels {
        for b in c.name.bytes().chain([0]).chain(c.unit.bytes()).chain([0]) {
            h = (h ^ u32::from(b)).wrapping_mul(0x0100_0193);
        }
    }
    h.max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_surfaces_are_the_channels_of_the_same_deflections() {
        let d = Surfaces::Direct { left_stabilizer_rad: 0.5, right_stabilizer_rad: -0.25, rudder_rad: 0.05 };
        assert_eq!(d.channels_rad(), [0.375, 0.125, 0.05]);
    }

    #[test]
    fn a_command_crosses_the_wire_unchanged_and_an_unknown_surface_code_is_refused() {
        for surfaces in [Surfaces::Channels { aileron_rad: 0.1, elevator_rad: -0.2, rudder_rad: 0.3 }, Surfaces::Direct { left_stabilizer_rad: 0.4, right_stabilizer_rad: 0.5, rudder_rad: -0.6 }] {
            let c = Command { surfaces, throttle: 0.7, speed_brake: 0.25 };
            assert_eq!(WireCommand::of(&c).command(), Ok(c));
        }
        let bad = WireCommand { surfaces: 2, ..Default::default() };
        let e = bad.command().unwrap_err().to_string();
        assert!(e.contains("surfaces = 2"), "{e}");
    }

    #[test]
    fn telemetry_names_are_checked_for_count_form_repeats_and_the_files_own_columns() {
        assert!(check_telemetry(&[Channel::new("theta_norm", ""), Channel::new("u_ad_a_deg", "deg")]).is_ok());
        let e = check_telemetry(&[Channel::new("Theta", "")]).unwrap_err().to_string();
        assert!(e.contains("telemetry[0]") && e.contains("Theta"), "{e}");
        assert!(check_telemetry(&[Channel::new("a", ""), Channel::new("a", "")]).unwrap_err().to_string().contains("twice"));
        assert!(check_telemetry(&vec![Channel::new("a", ""); 65]).unwrap_err().to_string().contains("at most 64"));
        assert!(check_telemetry(&[Channel::new(&"x".repeat(32), "")]).is_err());
        assert!(check_telemetry(&[Channel::new("alpha_deg", "deg")]).unwrap_err().to_string().contains("already has"));
        assert!(check_telemetry(&[Channel::new("x", "a\nb")]).is_err() && check_telemetry(&[Channel::new("x", "rad, rad/s")]).is_ok());
        assert!(check_controller_name("adaptive-only").is_ok() && check_controller_name("Pid").is_err());
    }

    #[test]
    fn a_layout_changes_with_any_name_or_unit_and_is_never_zero() {
        let a = [Channel::new("x", "deg"), Channel::new("y", "")];
        assert_eq!(layout_of(&a), layout_of(&a.clone()));
        assert_ne!(layout_of(&a), layout_of(&[Channel::new("x", "rad"), Channel::new("y", "")]));
        assert_ne!(layout_of(&a), layout_of(&[Channel::new("xy", "deg")]));
        assert_ne!(layout_of(&[]), 0);
    }
}
