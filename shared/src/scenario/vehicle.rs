//! A scenario's vehicle when it is not the X-15: DAVE-ML files (`[aircraft.daveml]`), the Earth
//! it flies over (`[earth]`), where and how it starts (`[start]`) and the mean wind (`[wind]`) —
//! what NASA's 6-DOF check cases (NASA/TM-2015-218675) set up for each case.

use super::validate::Check;
use super::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

type Checked = Result<(), ScenarioError>;

/// A vehicle given as DAVE-ML 2.0 files, paths relative to the scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaveMlFiles {
    /// The aerodynamic model: the six coefficients (wind or body axes) and the reference area,
    /// span and chord.
    pub aero: PathBuf,
    /// The mass and inertia model.
    pub inertia: PathBuf,
    /// The propulsion model, if the vehicle has an engine: its thrust from the power lever (the
    /// controller's throttle), the altitude and Mach.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub propulsion: Option<PathBuf>,
    /// Inputs of the inertia model set, by id or name (the F-16's centre of mass:
    /// `CG_PCT_MAC = 25.0`, the check cases'; its file's default is 35).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inertia_set: BTreeMap<String, f64>,
    /// Constants of the aerodynamic model set to other values (a check case's own changes, such
    /// as case 1's sphere without drag: `CD = 0.0`), by variable id.
    #[serde(default)]
    pub set: BTreeMap<String, f64>,
    /// The surfaces' travel the paper's controller keeps to, [δa, δe, δr], deg, each ± (the
    /// models carry no actuators, so nothing else limits them): needed when it flies the
    /// aircraft (`[command]`), and its design's Bryson input weights.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "super::three_or_none")]
    pub surface_limits_deg: Option<[f64; 3]>,
}

/// Which Earth a vehicle flies over: one of these for a data vehicle (WGS-84 when `[earth]` is
/// not given); the X-15 flies its design sphere unless `[earth]` names one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EarthKind {
    /// WGS-84, rotating, with J2 gravitation (the check cases' default).
    #[default]
    Wgs84,
    /// The check cases' round Earth, not rotating, inverse-square gravitation (case 4).
    Round,
    /// The round Earth turning at WGS-84's rate (case 5).
    RoundRotating,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct EarthSection {
    #[serde(default)]
    pub model: EarthKind,
}

/// Where and how a data vehicle starts, as a check case gives it: over the Earth, its velocity
/// relative to the ground, its attitude relative to the local horizon (3-2-1), its body rates
/// relative to the inertial frame. The X-15 (with `[earth]`) takes only where and the heading:
/// its height, speed and attitude are its trim's at the first waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSection {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    /// Above the ellipsoid, ft (a data vehicle's; the X-15's is its first waypoint's).
    #[serde(default)]
    pub altitude_ft: Option<f64>,
    /// North, east, down, ft/s.
    #[serde(default, deserialize_with = "super::three")]
    pub velocity_ned_fps: [f64; 3],
    #[serde(default)]
    pub roll_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
    #[serde(default)]
    pub heading_deg: f64,
    /// p, q, r relative to the inertial frame, deg/s.
    #[serde(default, deserialize_with = "super::three")]
    pub rates_dps: [f64; 3],
    /// Trimmed here (a data vehicle with controls: NASA's F-16): wings level at this ground
    /// velocity and heading, its pitch, throttle and elevator solved, its rates turning with the
    /// local axes; the trimmed controls are held through the run (NESC cases 11 and 12).
    /// `pitch_deg`, `roll_deg` and `rates_dps` are then the trim's and must not be given.
    #[serde(default)]
    pub trim: bool,
}

/// The mean wind: north, east, down, ft/s, at the ellipsoid and its change with altitude (a
/// linear shear, case 8's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct WindSection {
    #[serde(default, deserialize_with = "super::three")]
    pub at_zero_fps: [f64; 3],
    /// Change per foot of altitude, (ft/s)/ft.
    #[serde(default, deserialize_with = "super::three")]
    pub per_ft: [f64; 3],
}

impl Scenario {
    /// The checks of a data vehicle's sections, or the refusal of those sections for the X-15.
    pub(super) fn validate_vehicle(&self, c: &Check) -> Checked {
        let Some(files) = &self.aircraft.daveml else { return self.validate_x15_earth(c) };
        for (key, path) in [("aircraft.daveml.aero", &files.aero), ("aircraft.daveml.inertia", &files.inertia)].into_iter().chain(files.propulsion.as_ref().map(|p| ("aircraft.daveml.propulsion", p)))
        {
            if path.as_os_str().is_empty() {
                return c.refuse(key, "\"\"".into(), "a DAVE-ML file's path, relative to the scenario".into());
            }
        }
        for (id, v) in &files.set {
            c.range(&format!("aircraft.daveml.set.{id}"), *v, -1e9, 1e9, "(a model constant)")?;
        }
        for (id, v) in &files.inertia_set {
            c.range(&format!("aircraft.daveml.inertia_set.{id}"), *v, -1e9, 1e9, "(an input of the inertia model)")?;
        }
        let Some(s) = &self.start else {
            return c.refuse("[start]", "missing".into(), "where a DAVE-ML aircraft starts: latitude_deg, longitude_deg, altitude_ft (and velocity_ned_fps, roll/pitch/heading_deg, rates_dps)".into());
        };
        c.range("start.latitude_deg", s.latitude_deg, -90.0, 90.0, "deg")?;
        c.range("start.longitude_deg", s.longitude_deg, -180.0, 180.0, "deg")?;
        let Some(altitude_ft) = s.altitude_ft else {
            return c.refuse("start.altitude_ft", "missing".into(), "the height a DAVE-ML aircraft starts at above the ellipsoid, ft".into());
        };
        c.range("start.altitude_ft", altitude_ft, -1_000.0, 1_000_000.0, "ft")?;
        for (i, v) in s.velocity_ned_fps.iter().enumerate() {
            c.range(&format!("start.velocity_ned_fps[{i}]"), *v, -30_000.0, 30_000.0, "ft/s")?;
        }
        if s.trim {
            for (key, given) in [("start.pitch_deg", s.pitch_deg != 0.0), ("start.roll_deg", s.roll_deg != 0.0), ("start.rates_dps", s.rates_dps != [0.0; 3])] {
                if given {
                    return c.refuse(key, "given".into(), "none with start.trim: the trim solves the pitch and flies wings level, turning with the local axes".into());
                }
            }
        }
        c.range("start.roll_deg", s.roll_deg, -180.0, 180.0, "deg")?;
        c.range("start.pitch_deg", s.pitch_deg, -90.0, 90.0, "deg")?;
        c.range("start.heading_deg", s.heading_deg, -360.0, 360.0, "deg")?;
        for (i, v) in s.rates_dps.iter().enumerate() {
            c.range(&format!("start.rates_dps[{i}]"), *v, -3_600.0, 3_600.0, "deg/s")?;
        }
        if let Some(w) = &self.wind {
            for i in 0..3 {
                c.range(&format!("wind.at_zero_fps[{i}]"), w.at_zero_fps[i], -1_000.0, 1_000.0, "ft/s")?;
                c.range(&format!("wind.per_ft[{i}]"), w.per_ft[i], -1.0, 1.0, "(ft/s)/ft")?;
            }
        }
        // What acts on the X-15's own surfaces, sensors and air has no meaning for a vehicle
        // without them, yet; a process's crash or hang is the bus's, whatever the aircraft; the
        // paper's Λ scales any aircraft's three channels.
        if let Some((i, f)) = self.faults.iter().enumerate().find(|(_, f)| !(f.is_process() || matches!(f, super::Fault::ChannelEffectiveness { .. }))) {
            return c.refuse(
                &format!("fault[{i}]"),
                f.describe(),
                "with a DAVE-ML aircraft, a process fault (controller-crash, controller-hang, monitor-crash) or channel-effectiveness: the others act on the X-15's surfaces and sensors".into(),
            );
        }
        if let Some(limits) = files.surface_limits_deg {
            for (i, l) in limits.iter().enumerate() {
                c.range(&format!("aircraft.daveml.surface_limits_deg[{i}]"), *l, 0.1, 90.0, "deg (δa, δe, δr, each ±)")?;
            }
        }
        if self.turbulence.is_some() || !self.gusts.is_empty() {
            return c.refuse("[turbulence] / [[gust]]", "given".into(), "none with a DAVE-ML aircraft (its mean wind is [wind])".into());
        }
        if self.command.waypoints.is_empty() {
            if let Some((key, _)) =
                [("controller.schedule", self.controller.schedule.is_some()), ("aircraft.daveml.surface_limits_deg", files.surface_limits_deg.is_some())].iter().find(|(_, given)| *given)
            {
                return c.refuse(key, "given".into(), "only with [command]: the paper's controller and its schedule fly a DAVE-ML aircraft that is commanded".into());
            }
            return Ok(());
        }
        self.validate_commanded_data_vehicle(c, s, altitude_ft)
    }

    /// A DAVE-ML aircraft under `[command]` is flown by the paper's controller on a gain
    /// schedule designed for it: trimmed at its start, which is the command's first point, with
    /// its surfaces' travel and the schedule's grid given, and no law of its own.
    fn validate_commanded_data_vehicle(&self, c: &Check, s: &StartSection, altitude_ft: f64) -> Checked {
        let files = self.aircraft.daveml.as_ref().expect("a data vehicle");
        if self.controller.daveml.is_some() {
            return c.refuse("controller.daveml", "given with [command]".into(), "one controller: its own law ([controller.daveml], no [command]) or the paper's under [command]".into());
        }
        if !s.trim {
            return c.refuse("start.trim", "false or missing".into(), "true with [command]: the paper's controller starts from the trim at the command's first point".into());
        }
        if files.surface_limits_deg.is_none() {
            return c.refuse("aircraft.daveml.surface_limits_deg", "missing".into(), "[δa, δe, δr] travel, deg, with [command]: the paper's controller keeps to it".into());
        }
        let Some(grid) = &self.controller.schedule else {
            return c.refuse("controller.schedule", "missing".into(), "the design grid (velocities_fps, altitudes_ft) with [command]: a DAVE-ML aircraft's envelope is its own".into());
        };
        for (key, axis, lo, hi, unit) in
            [("controller.schedule.velocities_fps", &grid.velocities_fps, 50.0, 5_000.0, "ft/s"), ("controller.schedule.altitudes_ft", &grid.altitudes_ft, 0.0, 100_000.0, "ft")]
        {
            if axis.len() < 2 || axis.len() > 64 {
                return c.refuse(key, format!("{} breakpoints", axis.len()), "2 to 64".into());
            }
            for (i, v) in axis.iter().enumerate() {
                c.range(&format!("{key}[{i}]"), *v, lo, hi, unit)?;
                if i > 0 && *v <= axis[i - 1] {
                    return c.refuse(&format!("{key}[{i}]"), crate::args::shortest(*v), format!("greater than the previous breakpoint's {}", crate::args::shortest(axis[i - 1])));
                }
            }
        }
        self.validate_waypoints(c, (50.0, 5_000.0), (0.0, 100_000.0))?;
        if self.wind.is_some_and(|w| w.at_zero_fps != [0.0; 3] || w.per_ft != [0.0; 3]) {
            return c.refuse("[wind]", "given with [command]".into(), "calm air: the paper's controller's schedule is designed and its command flown in still air".into());
        }
        if s.velocity_ned_fps[2] != 0.0 {
            return c.refuse("start.velocity_ned_fps[2]", crate::args::shortest(s.velocity_ned_fps[2]), "0 with [command]: the command starts level, where the run is trimmed".into());
        }
        let first = self.command.waypoints[0];
        let speed = (s.velocity_ned_fps[0].powi(2) + s.velocity_ned_fps[1].powi(2) + s.velocity_ned_fps[2].powi(2)).sqrt();
        if (first.velocity_fps - speed).abs() > 0.5 || (first.altitude_ft - altitude_ft).abs() > 1.0 {
            return c.refuse(
                "command.waypoints[0]",
                format!("V {} ft/s, h {} ft", crate::args::shortest(first.velocity_fps), crate::args::shortest(first.altitude_ft)),
                format!(
                    "where [start] is: its speed {} ft/s (|start.velocity_ned_fps|) and start.altitude_ft {} (the run starts trimmed at the command's first point)",
                    crate::args::shortest(speed),
                    crate::args::shortest(altitude_ft)
                ),
            );
        }
        Ok(())
    }
}

impl Scenario {
    /// The X-15 takes `[earth]` and, with it, where over that Earth and on which heading it
    /// starts; its height, speed, attitude and rates are its trim's at the first waypoint, and
    /// its air is `[turbulence]` and `[[gust]]`.
    fn validate_x15_earth(&self, c: &Check) -> Checked {
        if self.wind.is_some() {
            return c.refuse("[wind]", "given".into(), "only with a DAVE-ML aircraft; the X-15's air is [turbulence] and [[gust]]".into());
        }
        let Some(s) = &self.start else { return Ok(()) };
        if self.earth.is_none() {
            return c.refuse("[start]", "given without [earth]".into(), "with the X-15, only beside [earth] (over its design sphere it starts at latitude 0, longitude 0, heading north)".into());
        }
        c.range("start.latitude_deg", s.latitude_deg, -89.0, 89.0, "deg (the X-15's start; its trim assumes a heading, which the poles have not)")?;
        c.range("start.longitude_deg", s.longitude_deg, -180.0, 180.0, "deg")?;
        c.range("start.heading_deg", s.heading_deg, -360.0, 360.0, "deg")?;
        // Serde's defaults are zeros: a zero given is one not given.
        let trimmed = [
            ("start.altitude_ft", s.altitude_ft.is_some()),
            ("start.velocity_ned_fps", s.velocity_ned_fps != [0.0; 3]),
            ("start.roll_deg", s.roll_deg != 0.0),
            ("start.pitch_deg", s.pitch_deg != 0.0),
            ("start.rates_dps", s.rates_dps != [0.0; 3]),
        ];
        if let Some((key, _)) = trimmed.iter().find(|(_, given)| *given) {
            return c.refuse(
                key,
                "given".into(),
                "not for the X-15: its height, speed, attitude and rates are its trim's at the first waypoint ([start] gives latitude_deg, longitude_deg, heading_deg)".into(),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::Scenario;
    use std::path::Path;

    const CASE: &str =
        "name = \"c\"\nduration_s = 1.0\ndt_s = 0.005\n[aircraft.daveml]\naero = \"a.dml\"\ninertia = \"i.dml\"\n[start]\nlatitude_deg = 0.0\nlongitude_deg = 0.0\naltitude_ft = 30000.0\n";

    /// Was: `rates_dps = [0, 0, 0, 99999]` flew, the fourth number dropped (serde takes an
    /// array's first three); a fourth that was not a number too.
    #[test]
    fn a_vector_of_the_start_and_the_wind_is_three_numbers_exactly() {
        let path = Path::new("c.toml");
        assert!(Scenario::parse(&format!("{CASE}rates_dps = [10.0, 20.0, 30.0]\n"), path).is_ok());
        for bad in ["rates_dps = [0.0, 0.0, 0.0, 99999.0]", "velocity_ned_fps = [0.0, 0.0, 0.0, \"junk\"]", "rates_dps = [0.0, 0.0]", "velocity_ned_fps = [0.0, 0.0, 0.0, 1.0]"] {
            let e = Scenario::parse(&format!("{CASE}{bad}\n"), path).unwrap_err().to_string();
            assert!(e.contains("c.toml") && (e.contains("three numbers") || e.contains("invalid type")), "{bad}: {e}");
        }
        let e = Scenario::parse(&format!("{CASE}[wind]\nat_zero_fps = [0.0, 20.0, 0.0, 5.0]\n"), path).unwrap_err().to_string();
        assert!(e.contains("three numbers"), "{e}");
        // The X-15's per-channel rates alike.
        let x15 = "name = \"x\"\nduration_s = 10.0\ndt_s = 0.01\n[command]\nwaypoints = [ { t_s = 0.0, velocity_fps = 3000.0, altitude_ft = 60000.0 }, { t_s = 10.0, velocity_fps = 3100.0, altitude_ft = 60500.0 } ]\n[controller]\nchannel_rates = [1.0, 1.0, 1.0, 1.0]\n";
        assert!(Scenario::parse(x15, path).unwrap_err().to_string().contains("three numbers"));
    }

    /// The X-15 flies the rotating ellipsoid when a scenario asks, from where its `[start]`
    /// says; what its trim decides (height, speed, attitude, rates) and a data vehicle's mean
    /// wind are refused, naming the key.
    #[test]
    fn the_x15_takes_an_earth_and_where_over_it_but_not_what_its_trim_decides() {
        let path = Path::new("x.toml");
        let x15 = "name = \"x\"\nduration_s = 10.0\ndt_s = 0.01\n[command]\nwaypoints = [ { t_s = 0.0, velocity_fps = 3000.0, altitude_ft = 60000.0 }, { t_s = 10.0, velocity_fps = 3000.0, altitude_ft = 60000.0 } ]\n";
        let edwards = "[start]\nlatitude_deg = 34.9\nlongitude_deg = -117.9\nheading_deg = 90.0\n";
        let s = Scenario::parse(&format!("{x15}[earth]\nmodel = \"wgs84\"\n{edwards}"), path).unwrap();
        assert_eq!(s.earth.unwrap().model, super::EarthKind::Wgs84);
        assert_eq!(s.start.unwrap().heading_deg, 90.0);
        for (extra, key) in [
            (edwards.to_string(), "[start]"),
            (format!("[earth]\nmodel = \"wgs84\"\n{edwards}altitude_ft = 60000.0\n"), "start.altitude_ft"),
            (format!("[earth]\nmodel = \"wgs84\"\n{edwards}pitch_deg = 3.0\n"), "start.pitch_deg"),
            (format!("[earth]\nmodel = \"wgs84\"\n{edwards}velocity_ned_fps = [3000.0, 0.0, 0.0]\n"), "start.velocity_ned_fps"),
            ("[earth]\nmodel = \"wgs84\"\n[start]\nlatitude_deg = 90.0\nlongitude_deg = 0.0\n".to_string(), "start.latitude_deg"),
            ("[wind]\nat_zero_fps = [0.0, 20.0, 0.0]\n".to_string(), "[wind]"),
        ] {
            let e = Scenario::parse(&format!("{x15}{extra}"), path).unwrap_err().to_string();
            assert!(e.contains("x.toml") && e.contains(key), "{key}: {e}");
        }
    }
}
