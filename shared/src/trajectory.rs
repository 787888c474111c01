//! One tick of a run as the engineer reads it: the plant's part and the controller's part of a
//! `trajectory.csv` row, and the statistics `summary.json` reports. Both the in-process loop and
//! the bus processes fill these same structs with the same arithmetic, so their files agree to
//! the bit; the structs are `#[repr(C)]` plain data so they also travel on the bus unchanged.

#[cfg(feature = "bus")]
use iceoryx2::prelude::ZeroCopySend;

use crate::interface::{Channel, Command, MAX_TELEMETRY};

/// The plant's side of a tick (US customary units, angles in degrees as the file shows them).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::PlantSample"))]
pub struct PlantSample {
    pub tick: u64,
    pub t_s: f64,
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub velocity_cmd_fps: f64,
    pub altitude_cmd_ft: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    pub alpha_deg: f64,
    pub beta_deg: f64,
    pub p_dps: f64,
    pub q_dps: f64,
    pub r_dps: f64,
    pub theta_deg: f64,
    pub phi_deg: f64,
    /// Surface positions.
    pub left_deg: f64,
    pub right_deg: f64,
    pub rudder_deg: f64,
    /// Bit i set while the scenario's `fault[i]` acts (0: no fault).
    pub fault_active: u32,
    /// How the command flown from the previous tick to this one was obtained: [`command::FRESH`]
    /// (the controller's answer), [`command::DROPPED`] (the answer lost, the last applied command
    /// held) or [`command::DELAYED`] (an older answer). It is known only once that answer has
    /// come, hence one tick late; 0 on the first tick.
    pub command_status: u32,
    /// What the controller was given (after sensor faults), in the same units as the truth:
    /// α, β (deg), p, q, r (deg/s), V (ft/s), h (ft).
    pub measured: [f64; 7],
    /// The air's motion at the aircraft this tick (turbulence and gusts, body axes): u_g, v_g,
    /// w_g (ft/s), p_g, q_g, r_g (deg/s). α, β and V above are relative to this moving air.
    pub gust: [f64; 6],
    /// Where the vehicle is over its Earth, how it moves over the ground and the air and gravity
    /// there, in [`EARTH_COLUMNS`]' order (indices in [`earth`]).
    pub earth: [f64; EARTH_COLUMNS.len()],
}

/// The trajectory's columns of [`PlantSample::earth`], in order: heading, geodetic latitude and
/// longitude, the position in Earth-centred Earth-fixed axes, the velocity relative to the
/// ground (north, east, down), the gravitation's magnitude, and the atmosphere's density, speed
/// of sound, pressure and temperature.
pub const EARTH_COLUMNS: [&str; 14] = [
    "psi_deg",
    "latitude_deg",
    "longitude_deg",
    "ecef_x_ft",
    "ecef_y_ft",
    "ecef_z_ft",
    "velocity_north_fps",
    "velocity_east_fps",
    "velocity_down_fps",
    "gravity_fps2",
    "air_density_slug_ft3",
    "sound_speed_fps",
    "air_pressure_psf",
    "air_temperature_degr",
];

/// Indices into [`PlantSample::earth`].
pub mod earth {
    pub const PSI_DEG: usize = 0;
    pub const LATITUDE_DEG: usize = 1;
    pub const LONGITUDE_DEG: usize = 2;
    pub const ECEF_FT: usize = 3;
    pub const VELOCITY_NED_FPS: usize = 6;
    pub const GRAVITY_FPS2: usize = 9;
    pub const DENSITY_SLUG_FT3: usize = 10;
    pub const SOUND_SPEED_FPS: usize = 11;
    pub const PRESSURE_PSF: usize = 12;
    pub const TEMPERATURE_DEGR: usize = 13;
}

/// Values of [`PlantSample::command_status`].
pub mod command {
    pub const FRESH: u32 = 0;
    pub const DROPPED: u32 = 1;
    pub const DELAYED: u32 = 2;
}

/// The telemetry a controller filled at a tick: the first `len` of `values`, under the
/// declaration whose [`crate::interface::layout_of`] is `layout` (0: none declared).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::Telemetry"))]
pub struct Telemetry {
    pub layout: u32,
    pub len: u32,
    pub values: [f64; MAX_TELEMETRY],
}

impl Default for Telemetry {
    fn default() -> Self {
        Self { layout: 0, len: 0, values: [0.0; MAX_TELEMETRY] }
    }
}

impl Telemetry {
    /// The values of a declaration of layout `layout` (at most [`MAX_TELEMETRY`]; more are an
    /// error of the declaration, refused before any tick).
    pub fn new(layout: u32, values: &[f64]) -> Self {
        let mut t = Self { layout, len: values.len().min(MAX_TELEMETRY) as u32, ..Self::default() };
        t.values[..t.len as usize].copy_from_slice(&values[..t.len as usize]);
        t
    }

    /// The filled values (a corrupt `len` reads as at most [`MAX_TELEMETRY`]).
    pub fn values(&self) -> &[f64] {
        &self.values[..(self.len as usize).min(MAX_TELEMETRY)]
    }
}

/// The controller's side of a tick: the command as flown, as channels in degrees whatever form
/// the controller gave it in, and its telemetry.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::ControlSample"))]
pub struct ControlSample {
    pub aileron_cmd_deg: f64,
    pub elevator_cmd_deg: f64,
    pub rudder_cmd_deg: f64,
    pub throttle: f64,
    pub speed_brake: f64,
    pub telemetry: Telemetry,
}

impl ControlSample {
    pub fn of(c: &Command, telemetry: Telemetry) -> Self {
        let [a, e, r] = c.surfaces.channels_rad().map(f64::to_degrees);
        Self { aileron_cmd_deg: a, elevator_cmd_deg: e, rudder_cmd_deg: r, throttle: c.throttle, speed_brake: c.speed_brake, telemetry }
    }
}

/// What a row of `trajectory.csv` takes, about, bytes (0.9–1.4 kB measured on the paper's
/// runs: the numbers are written in their shortest round-trip form), for the size a run's
/// trajectory will have before it flies.
pub const ROW_BYTES_ESTIMATE: u64 = 1_200;

/// The plant's and the command's columns, before the Earth's.
const BASE_COLUMNS: [&str; 38] = [
    "tick",
    "t_s",
    "velocity_fps",
    "altitude_ft",
    "velocity_cmd_fps",
    "altitude_cmd_ft",
    "mach",
    "qbar_psf",
    "alpha_deg",
    "beta_deg",
    "p_dps",
    "q_dps",
    "r_dps",
    "theta_deg",
    "phi_deg",
    "aileron_cmd_deg",
    "elevator_cmd_deg",
    "rudder_cmd_deg",
    "throttle",
    "speed_brake",
    "left_deg",
    "right_deg",
    "rudder_deg",
    "fault_active",
    "command_status",
    "alpha_measured_deg",
    "beta_measured_deg",
    "p_measured_dps",
    "q_measured_dps",
    "r_measured_dps",
    "velocity_measured_fps",
    "altitude_measured_ft",
    "gust_u_fps",
    "gust_v_fps",
    "gust_w_fps",
    "gust_p_dps",
    "gust_q_dps",
    "gust_r_dps",
];

/// The columns every `trajectory.csv` has, in order: the plant's and the command's, then the
/// Earth's; the controller's telemetry follows them, one column a declared value, in the
/// declaration's order.
pub const FIXED_COLUMNS: [&str; 52] = concat(BASE_COLUMNS, EARTH_COLUMNS);

/// Two lists of names as one (a const array cannot be concatenated otherwise).
const fn concat<const A: usize, const B: usize, const C: usize>(a: [&'static str; A], b: [&'static str; B]) -> [&'static str; C] {
    assert!(A + B == C, "the lengths add up");
    let mut out = [""; C];
    let mut i = 0;
    while i < A {
        out[i] = a[i];
        i += 1;
    }
    while i < C {
        out[i] = b[i - A];
        i += 1;
    }
    out
}

/// The header line of a trajectory whose telemetry columns are `telemetry` (no newline).
pub fn csv_header<'a>(telemetry: impl IntoIterator<Item = &'a str>) -> String {
    let mut h = FIXED_COLUMNS.join(",");
    for name in telemetry {
        h.push(',');
        h.push_str(name);
    }
    h
}

/// The telemetry columns of a header line, or why it is not a trajectory's header.
pub fn telemetry_columns(header: &str) -> Result<Vec<String>, String> {
    let cols: Vec<&str> = header.split(',').collect();
    if cols.len() < FIXED_COLUMNS.len() || cols[..FIXED_COLUMNS.len()] != FIXED_COLUMNS {
        return Err(format!("the header does not start with the trajectory's {} columns (tick,t_s,…,air_temperature_degr)", FIXED_COLUMNS.len()));
    }
    Ok(cols[FIXED_COLUMNS.len()..].iter().map(|c| c.to_string()).collect())
}

/// One `trajectory.csv` line (no newline), the telemetry columns from `telemetry`. Numbers in
/// their shortest round-trip form (zmij, as Ryū), so the file holds the exact f64 values.
pub fn csv_line(p: &PlantSample, c: &ControlSample, telemetry: &[f64]) -> String {
    let mut line = String::with_capacity(1024);
    write_csv_line(&mut line, p, c, telemetry);
    line
}

/// [`csv_line`] appended to `out`, with no allocation of its own: the in-process writer and the
/// monitor format a row a tick. `telemetry` is the row's telemetry in the header's column order
/// (the sample's own values when the header was made from its declaration).
pub fn write_csv_line(out: &mut String, p: &PlantSample, c: &ControlSample, telemetry: &[f64]) {
    let cols = [
        p.t_s,
        p.velocity_fps,
        p.altitude_ft,
        p.velocity_cmd_fps,
        p.altitude_cmd_ft,
        p.mach,
        p.qbar_psf,
        p.alpha_deg,
        p.beta_deg,
        p.p_dps,
        p.q_dps,
        p.r_dps,
        p.theta_deg,
        p.phi_deg,
        c.aileron_cmd_deg,
        c.elevator_cmd_deg,
        c.rudder_cmd_deg,
        c.throttle,
        c.speed_brake,
        p.left_deg,
        p.right_deg,
        p.rudder_deg,
    ];
    let mut ints = itoa::Buffer::new();
    let mut floats = zmij::Buffer::new();
    out.push_str(ints.format(p.tick));
    for v in &cols {
        out.push(',');
        out.push_str(floats.format(*v));
    }
    out.push(',');
    out.push_str(ints.format(p.fault_active));
    out.push(',');
    out.push_str(ints.format(p.command_status));
    for v in p.measured.iter().chain(&p.gust).chain(&p.earth).chain(telemetry) {
        out.push(',');
        out.push_str(floats.format(*v));
    }
}

/// One `trajectory.csv` line back as the samples [`write_csv_line`] wrote it from, to the bit;
/// its telemetry (the columns after the fixed ones, `telemetry_len` of them) under `layout`.
/// The error says which field is not what.
pub fn read_csv_line(line: &str, telemetry_len: usize, layout: u32) -> Result<(PlantSample, ControlSample), String> {
    let fields: Vec<&str> = line.split(',').collect();
    if fields.len() != FIXED_COLUMNS.len() + telemetry_len {
        return Err(format!("{} fields where the header has {}", fields.len(), FIXED_COLUMNS.len() + telemetry_len));
    }
    let int = |i: usize| fields[i].parse::<u64>().map_err(|_| format!("{} = {:?} is not a whole number", FIXED_COLUMNS[i], fields[i]));
    let float = |i: usize| fields[i].parse::<f64>().map_err(|_| format!("{} = {:?} is not a number", FIXED_COLUMNS.get(i).copied().unwrap_or("telemetry"), fields[i]));
    let narrow = |i: usize| int(i).and_then(|v| u32::try_from(v).map_err(|_| format!("{} = {v} is out of range", FIXED_COLUMNS[i])));
    let mut p = PlantSample { tick: int(0)?, fault_active: narrow(23)?, command_status: narrow(24)?, ..Default::default() };
    for (i, v) in [
        &mut p.t_s,
        &mut p.velocity_fps,
        &mut p.altitude_ft,
        &mut p.velocity_cmd_fps,
        &mut p.altitude_cmd_ft,
        &mut p.mach,
        &mut p.qbar_psf,
        &mut p.alpha_deg,
        &mut p.beta_deg,
        &mut p.p_dps,
        &mut p.q_dps,
        &mut p.r_dps,
        &mut p.theta_deg,
        &mut p.phi_deg,
    ]
    .into_iter()
    .enumerate()
    {
        *v = float(1 + i)?;
    }
    for (i, v) in [&mut p.left_deg, &mut p.right_deg, &mut p.rudder_deg].into_iter().enumerate() {
        *v = float(20 + i)?;
    }
    for (i, v) in p.measured.iter_mut().chain(&mut p.gust).chain(&mut p.earth).enumerate() {
        *v = float(25 + i)?;
    }
    let telemetry = (FIXED_COLUMNS.len()..fields.len()).map(float).collect::<Result<Vec<f64>, String>>()?;
    if telemetry.len() > MAX_TELEMETRY {
        return Err(format!("{} telemetry columns, at most {MAX_TELEMETRY}", telemetry.len()));
    }
    let c = ControlSample {
        aileron_cmd_deg: float(15)?,
        elevator_cmd_deg: float(16)?,
        rudder_cmd_deg: float(17)?,
        throttle: float(18)?,
        speed_brake: float(19)?,
        telemetry: Telemetry::new(layout, &telemetry),
    };
    Ok((p, c))
}

/// How a run ended, as the plant's end marker tells its peers.
pub mod outcome {
    use crate::wire::UnknownCode;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "kebab-case")]
    #[repr(u32)]
    pub enum Outcome {
        Completed = 0,
        Diverged = 1,
        Aborted = 2,
    }

    impl Outcome {
        pub fn code(self) -> u32 {
            self as u32
        }

        pub fn from_code(code: u32) -> Result<Self, UnknownCode> {
            [Outcome::Completed, Outcome::Diverged, Outcome::Aborted].into_iter().find(|o| o.code() == code).ok_or(UnknownCode { field: "PlantState.outcome", code })
        }

        pub fn name(self) -> &'static str {
            match self {
                Outcome::Completed => "completed",
                Outcome::Diverged => "diverged",
                Outcome::Aborted => "aborted",
            }
        }
    }
}

/// Where a declaration puts the telemetry `summary.json` reports on, when it has it: the
/// paper's ‖θ‖ (`theta_norm`), α − α_m (`e_alpha_deg`) and its saturation flag (`saturated`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SummaryTelemetry {
    pub layout: u32,
    pub theta_norm: Option<usize>,
    pub e_alpha_deg: Option<usize>,
    pub saturated: Option<usize>,
}

impl SummaryTelemetry {
    pub fn of(channels: &[Channel]) -> Self {
        let at = |name: &str| channels.iter().position(|c| c.name == name);
        Self { layout: crate::interface::layout_of(channels), theta_norm: at("theta_norm"), e_alpha_deg: at("e_alpha_deg"), saturated: at("saturated") }
    }
}

/// The run statistics of `summary.json`, accumulated tick by tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunStats {
    pub max_abs_alpha_deg: f64,
    pub max_abs_beta_deg: f64,
    pub max_abs_p_dps: f64,
    pub max_abs_q_dps: f64,
    pub max_abs_r_dps: f64,
    /// None while no tick's telemetry had the value.
    pub theta_norm_max: Option<f64>,
    pub saturated_ticks: Option<u64>,
    sum_h2: f64,
    sum_v2: f64,
    sum_a2: Option<f64>,
    n_after: u64,
}

impl RunStats {
    /// Adds a tick; the RMS errors count ticks at or after `rms_from_s`. `names` says where the
    /// sample's telemetry holds what the summary reports (it is ignored for another layout's).
    pub fn observe(&mut self, p: &PlantSample, c: &ControlSample, names: &SummaryTelemetry, rms_from_s: f64) {
        self.max_abs_alpha_deg = self.max_abs_alpha_deg.max(p.alpha_deg.abs());
        self.max_abs_beta_deg = self.max_abs_beta_deg.max(p.beta_deg.abs());
        self.max_abs_p_dps = self.max_abs_p_dps.max(p.p_dps.abs());
        self.max_abs_q_dps = self.max_abs_q_dps.max(p.q_dps.abs());
        self.max_abs_r_dps = self.max_abs_r_dps.max(p.r_dps.abs());
        let t = c.telemetry.values();
        let value = |at: Option<usize>| if c.telemetry.layout == names.layout { at.and_then(|i| t.get(i).copied()) } else { None };
        if let Some(v) = value(names.theta_norm) {
            self.theta_norm_max = Some(self.theta_norm_max.map_or(v, |m| m.max(v)));
        }
        if let Some(v) = value(names.saturated) {
            *self.saturated_ticks.get_or_insert(0) += u64::from(v != 0.0);
        }
        if p.t_s >= rms_from_s {
            self.sum_h2 += (p.altitude_cmd_ft - p.altitude_ft).powi(2);
            self.sum_v2 += (p.velocity_cmd_fps - p.velocity_fps).powi(2);
            if let Some(v) = value(names.e_alpha_deg) {
                *self.sum_a2.get_or_insert(0.0) += v.powi(2);
            }
            self.n_after += 1;
        }
    }

    /// RMS (h error ft, V error ft/s, α − α_m deg when reported) over the counted ticks.
    pub fn rms(&self) -> (f64, f64, Option<f64>) {
        if self.n_after == 0 {
            return (f64::NAN, f64::NAN, None);
        }
        let n = self.n_after as f64;
        ((self.sum_h2 / n).sqrt(), (self.sum_v2 / n).sqrt(), self.sum_a2.map(|a| (a / n).sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interface::Surfaces;

    /// Was (the thirteenth hostile session): a run that ended before its fault reported an RMS
    /// tracking error of 0 "after the fault".
    #[test]
    fn a_run_that_ends_before_its_tracking_window_has_no_tracking_error() {
        let mut s = RunStats::default();
        let (h, v, a) = s.rms();
        assert!(h.is_nan() && v.is_nan() && a.is_none());
        let p = PlantSample { t_s: 1.0, altitude_cmd_ft: 10.0, altitude_ft: 7.0, ..Default::default() };
        s.observe(&p, &ControlSample::default(), &SummaryTelemetry::default(), 5.0);
        assert!(s.rms().0.is_nan(), "a tick before the window counts for nothing");
        s.observe(&PlantSample { t_s: 5.0, ..p }, &ControlSample::default(), &SummaryTelemetry::default(), 5.0);
        assert_eq!(s.rms().0, 3.0);
    }

    #[test]
    fn every_number_of_a_csv_line_reads_back_to_the_same_bits() {
        let awkward = [0.1, -0.0, 1e21, -3e-7, 5e-324, f64::MAX, 1.0 / 3.0, 123456.789e10, 2.5e-308];
        let mut p = PlantSample { tick: 16_000, t_s: 160.0, fault_active: 5, command_status: command::DELAYED, ..Default::default() };
        let mut k = 0;
        let mut next = || {
            k += 1;
            awkward[k % awkward.len()] * (k as f64).sqrt()
        };
        for v in [&mut p.velocity_fps, &mut p.altitude_ft, &mut p.alpha_deg, &mut p.q_dps, &mut p.left_deg].into_iter().chain(&mut p.measured).chain(&mut p.gust).chain(&mut p.earth) {
            *v = next();
        }
        let cmd = Command { surfaces: Surfaces::Channels { aileron_rad: next(), elevator_rad: next(), rudder_rad: next() }, throttle: next(), speed_brake: next() };
        let values = [next(), next(), next()];
        let c = ControlSample::of(&cmd, Telemetry::new(7, &values));
        let header = csv_header(["theta_norm", "u_ad_r_deg", "saturated"]);
        let line = csv_line(&p, &c, c.telemetry.values());
        let fields: Vec<&str> = line.split(',').collect();
        let names: Vec<&str> = header.split(',').collect();
        assert_eq!(fields.len(), names.len(), "one field per header column");
        let col = |name: &str| fields[names.iter().position(|n| *n == name).unwrap()];
        let bits = |name: &str| col(name).parse::<f64>().unwrap().to_bits();
        assert_eq!(col("tick"), "16000");
        assert_eq!((col("fault_active"), col("command_status")), ("5", "2"));
        assert_eq!(bits("velocity_fps"), p.velocity_fps.to_bits());
        assert_eq!(bits("left_deg"), p.left_deg.to_bits());
        assert_eq!(bits("throttle"), cmd.throttle.to_bits());
        assert_eq!(bits("theta_norm"), values[0].to_bits());
        assert_eq!(bits("saturated"), values[2].to_bits());
        assert_eq!(bits("altitude_measured_ft"), p.measured[6].to_bits());
        assert_eq!(bits("gust_r_dps"), p.gust[5].to_bits());
        assert_eq!(bits("latitude_deg"), p.earth[earth::LATITUDE_DEG].to_bits());
        assert_eq!(bits("air_temperature_degr"), p.earth[earth::TEMPERATURE_DEGR].to_bits());
        assert_eq!(FIXED_COLUMNS[FIXED_COLUMNS.len() - EARTH_COLUMNS.len()..], EARTH_COLUMNS, "the Earth's columns end the fixed ones");
        for (field, name) in fields.iter().zip(&names) {
            assert!(field.parse::<f64>().is_ok(), "{name} = {field:?} is a number");
        }
        // And the whole line reads back into the samples it came from, to the bit.
        let (p2, c2) = read_csv_line(&line, 3, 7).unwrap();
        assert_eq!(format!("{p2:?}"), format!("{p:?}"));
        assert_eq!(format!("{c2:?}"), format!("{c:?}"));
        assert_eq!(csv_line(&p2, &c2, c2.telemetry.values()), line);
        assert!(read_csv_line(&line, 2, 7).unwrap_err().contains("fields"));
        assert!(read_csv_line(&line.replacen("16000", "x", 1), 3, 7).unwrap_err().contains("tick"));
    }

    #[test]
    fn a_header_gives_back_its_telemetry_columns_and_another_file_is_refused() {
        assert_eq!(telemetry_columns(&csv_header(["a", "b_deg"])).unwrap(), ["a", "b_deg"]);
        assert!(telemetry_columns(&csv_header([])).unwrap().is_empty());
        assert!(telemetry_columns("tick,t_s,x").is_err());
    }

    #[test]
    fn direct_surfaces_are_recorded_as_the_channels_they_make() {
        let cmd = Command { surfaces: Surfaces::Direct { left_stabilizer_rad: 0.2, right_stabilizer_rad: 0.1, rudder_rad: -0.05 }, throttle: 1.0, speed_brake: 0.0 };
        let c = ControlSample::of(&cmd, Telemetry::default());
        assert!((c.aileron_cmd_deg - 0.05f64.to_degrees()).abs() < 1e-12 && (c.elevator_cmd_deg - 0.15f64.to_degrees()).abs() < 1e-12);
    }

    #[test]
    fn the_summary_reads_its_telemetry_by_name_and_only_under_its_layout() {
        let decl = [Channel::new("saturated", "0/1"), Channel::new("theta_norm", "")];
        let names = SummaryTelemetry::of(&decl);
        let mut stats = RunStats::default();
        let p = PlantSample::default();
        let c = |layout, v: [f64; 2]| ControlSample { telemetry: Telemetry::new(layout, &v), ..Default::default() };
        stats.observe(&p, &c(names.layout, [1.0, 2.5]), &names, 0.0);
        stats.observe(&p, &c(names.layout, [0.0, 1.5]), &names, 0.0);
        stats.observe(&p, &c(names.layout.wrapping_add(1), [1.0, 9.0]), &names, 0.0);
        assert_eq!((stats.theta_norm_max, stats.saturated_ticks, stats.rms().2), (Some(2.5), Some(1), None));
    }
}
