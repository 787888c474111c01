//! The vehicle a scenario flies: the X-15 (native, trimmed at the first waypoint) or a vehicle
//! given as DAVE-ML files ([`DataAirframe`]: NASA's check-case models), built once when the
//! scenario is prepared, with the Earth, start and mean wind its sections give.

use anyhow::{anyhow, Result};
use flight::actuators::{Controls, Limits};
use flight::data_trim::TrimTarget;
use flight::data_vehicle::DataVehicle;
use flight::earth_frame::{EarthStart, MeanWind};
use flight::ellipsoid::{EarthModel, Geodetic, ROUND, WGS84};
use flight::state::State;
use flight::X15;
use nalgebra::Vector3;
use simbus_shared::run_folder;
use simbus_shared::scenario::{EarthKind, Scenario};
use std::path::Path;

/// The largest model file read (NASA's F-16 aerodynamics is 175 kB).
pub const MAX_MODEL_BYTES: u64 = 64 << 20;

/// A scenario's vehicle.
pub enum Airframe {
    X15(X15),
    Data(DataAirframe),
}

/// A DAVE-ML vehicle, over its Earth, and where it starts.
pub struct DataAirframe {
    pub vehicle: DataVehicle,
    pub start: EarthStart,
    /// Its trim at the start (`start.trim`): the state flown from and the controls held.
    pub trim: Option<(State, Controls)>,
    /// The files' text as read and checked, each under the name its run-folder copy has (aero,
    /// inertia, then propulsion if there is one, then the control law if there is one): what a
    /// run folder keeps, so that its plant and controllers fly what the launcher checked.
    pub texts: Vec<(&'static str, String)>,
    /// The control law given as DAVE-ML (`[controller.daveml]`), loaded (boxed: a model is
    /// large beside the rest of an airframe).
    pub law: Option<Box<daveml::Model>>,
}

/// Where a DAVE-ML aircraft's files are.
#[derive(Debug, Clone, Copy)]
pub enum ModelFiles<'a> {
    /// At the scenario's paths, relative to this folder (the scenario's own, as the user gave it).
    Beside(&'a Path),
    /// The copies in a run folder ([`run_folder::AERO_MODEL`], [`run_folder::INERTIA_MODEL`],
    /// [`run_folder::PROPULSION_MODEL`]).
    Copied(&'a Path),
}

impl<'a> ModelFiles<'a> {
    /// At the scenario's paths, relative to the folder of the scenario file `path`.
    pub fn beside(path: &'a Path) -> Self {
        ModelFiles::Beside(path.parent().unwrap_or(Path::new(".")))
    }
}

/// Who flies a scenario: one decision, made here, that the launcher, the in-process run and
/// the controller process all read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pilot {
    /// The paper's controller on a gain schedule designed for the aircraft: the X-15's, or a
    /// DAVE-ML aircraft's under `[command]`.
    Paper,
    /// A DAVE-ML aircraft's own: its law as data (`[controller.daveml]`), else its trim held,
    /// else nothing moved (`control::data_law::data_controller` chooses among them).
    Own,
}

impl DataAirframe {
    /// Where its schedule is designed: level over its start, on its heading.
    pub fn level_over(&self) -> flight::data_linearize::LevelOver<'_> {
        flight::data_linearize::LevelOver { vehicle: &self.vehicle, latitude_rad: self.start.at.latitude_rad, longitude_rad: self.start.at.longitude_rad, heading_rad: self.start.heading_rad }
    }

    /// What a controller observes at the scenario's first tick: what the plant will show it,
    /// for a control law to solve its trims and take its start values from before it flies.
    pub fn first_observation(&self, s: &Scenario) -> simbus_controller::Observation {
        crate::plant::Plant::at(&self.vehicle, self.state(), s).observe(0).observation
    }

    /// The inertial state it starts from: its trim's, or where `[start]` puts it.
    pub fn state(&self) -> State {
        self.trim.map_or_else(|| self.start.state(&self.vehicle.earth, self.vehicle.mass.weight_lb), |(s, _)| s)
    }
}

/// The SHA-256 of a DAVE-ML aircraft's files (aero, inertia, propulsion and control law if
/// any), as the launcher gives it to the plant: `<aero>,<inertia>[,<propulsion>][,<law>]`.
pub fn models_sha256(texts: &[(&'static str, String)]) -> String {
    texts.iter().map(|(_, t)| simbus_shared::files::sha256_hex(t.as_bytes())).collect::<Vec<_>>().join(",")
}

/// The Earth of a check case.
pub fn earth_model(kind: EarthKind) -> EarthModel {
    match kind {
        EarthKind::Wgs84 => WGS84,
        EarthKind::Round => ROUND,
        EarthKind::RoundRotating => EarthModel { rotation_rad_s: WGS84.rotation_rad_s, ..ROUND },
    }
}

/// A DAVE-ML model file, read as an input (a regular file of at most [`MAX_MODEL_BYTES`]), with
/// its text.
pub fn read_model(path: &Path) -> Result<(daveml::Model, String)> {
    let text = simbus_shared::files::read_input_text(path, "DAVE-ML model", MAX_MODEL_BYTES)?;
    Ok((daveml::parse(&text, path)?, text))
}

impl Airframe {
    /// The scenario's vehicle; a DAVE-ML aircraft's files found where `models` says.
    pub fn of(s: &Scenario, path: &Path, models: ModelFiles) -> Result<Self> {
        let Some(files) = &s.aircraft.daveml else { return Ok(Airframe::X15(crate::plant::plant_model(s)?)) };
        let at = |given: &Path, copy: &str| match models {
            ModelFiles::Beside(base) => base.join(given),
            ModelFiles::Copied(run) => run.join(copy),
        };
        let (aero, aero_text) = read_model(&at(&files.aero, run_folder::AERO_MODEL))?;
        let (inertia, inertia_text) = read_model(&at(&files.inertia, run_folder::INERTIA_MODEL))?;
        let mut texts = vec![(run_folder::AERO_MODEL, aero_text), (run_folder::INERTIA_MODEL, inertia_text)];
        let propulsion = match &files.propulsion {
            Some(p) => {
                let (model, text) = read_model(&at(p, run_folder::PROPULSION_MODEL))?;
                texts.push((run_folder::PROPULSION_MODEL, text));
                Some(model)
            }
            None => None,
        };
        let law = match &s.controller.daveml {
            Some(l) => {
                let (model, text) = read_model(&at(&l.law, run_folder::CONTROL_LAW)).map_err(|e| anyhow!("controller.daveml.law: {e:#}"))?;
                texts.push((run_folder::CONTROL_LAW, text));
                Some(Box::new(model))
            }
            None => None,
        };
        let inertia_set: Vec<(String, f64)> = files.inertia_set.iter().map(|(k, v)| (k.clone(), *v)).collect();
        let earth = earth_model(s.earth.unwrap_or_default().model);
        let w = s.wind.unwrap_or_default();
        let wind = MeanWind { at_zero_fps: Vector3::from(w.at_zero_fps), per_ft: Vector3::from(w.per_ft) };
        let mut vehicle = DataVehicle::build(aero, &inertia, &inertia_set, propulsion, earth, wind).map_err(|e| {
            // Named by the key that gave the file: a file given as another model's (the aero
            // model as `propulsion`) is refused as that key's.
            let part = e.part();
            let file = match part {
                "inertia" => Some(&files.inertia),
                "propulsion" => files.propulsion.as_ref(),
                _ => Some(&files.aero),
            };
            let file = file.map_or(String::new(), |f| format!(" = {:?}", f.display().to_string()));
            anyhow!("{}: aircraft.daveml.{part}{file}: {e}", path.display())
        })?;
        let mut set_by: std::collections::BTreeMap<usize, &str> = std::collections::BTreeMap::new();
        for (id, value) in &files.set {
            // One variable named twice (its id and its standard name) with two values: which?
            if let Some(slot) = vehicle.slot_of(id) {
                if let Some(first) = set_by.insert(slot, id) {
                    return Err(anyhow!("{}: aircraft.daveml.set: {first} and {id} are one variable; set it once", path.display()));
                }
            }
            vehicle.set(id, *value).map_err(|e| anyhow!("{}: aircraft.daveml.set.{id}: {e}", path.display()))?;
        }
        let st = s.start.ok_or_else(|| anyhow!("{}: a DAVE-ML aircraft needs [start]", path.display()))?;
        let altitude_ft = st.altitude_ft.ok_or_else(|| anyhow!("{}: a DAVE-ML aircraft needs start.altitude_ft", path.display()))?;
        let d = f64::to_radians;
        let start = EarthStart {
            at: Geodetic { latitude_rad: d(st.latitude_deg), longitude_rad: d(st.longitude_deg), altitude_ft },
            velocity_ned_fps: Vector3::from(st.velocity_ned_fps),
            roll_rad: d(st.roll_deg),
            pitch_rad: d(st.pitch_deg),
            heading_rad: d(st.heading_deg),
            rates_body_rad_s: Vector3::from(st.rates_dps.map(d)),
        };
        let trim = if st.trim {
            let target = TrimTarget { at: start.at, velocity_ned_fps: start.velocity_ned_fps, heading_rad: start.heading_rad };
            // From a light aircraft's cruise: a few degrees up, a fifth of the throttle.
            let t = flight::data_trim::trim(&vehicle, &target, [3f64.to_radians(), 0.2, (-3f64).to_radians()]).map_err(|e| anyhow!("{}: start.trim: {e}", path.display()))?;
            Some((t.state, Controls { elevator_rad: t.elevator_rad, throttle: t.throttle, ..Controls::default() }))
        } else {
            None
        };
        Ok(Airframe::Data(DataAirframe { vehicle, start, trim, texts, law }))
    }

    /// The X-15, for what only it has.
    pub fn x15(&self) -> Result<&X15> {
        match self {
            Airframe::X15(m) => Ok(m),
            Airframe::Data(d) => Err(anyhow!("this scenario's aircraft is the DAVE-ML model {:?}, not the X-15", d.vehicle.name())),
        }
    }

    /// Who flies it in scenario `s`.
    pub fn pilot(&self, s: &Scenario) -> Pilot {
        match self {
            Airframe::X15(_) => Pilot::Paper,
            Airframe::Data(_) if !s.command.waypoints.is_empty() => Pilot::Paper,
            Airframe::Data(_) => Pilot::Own,
        }
    }

    /// Its operating points, for a gain schedule: the X-15's trims, or a DAVE-ML aircraft's
    /// level over its start.
    pub fn operating_points(&self) -> Box<dyn flight::linearize::OperatingPoints + '_> {
        match self {
            Airframe::X15(m) => Box::new(m),
            Airframe::Data(d) => Box::new(d.level_over()),
        }
    }

    /// The surfaces' travel the paper's controller keeps to: the X-15's limit set, or a DAVE-ML
    /// aircraft's `surface_limits_deg` (validated: given whenever the paper's controller flies it).
    pub fn surface_limits(&self, s: &Scenario) -> Result<Limits> {
        match self {
            Airframe::X15(m) => Ok(m.config.actuators.limits),
            Airframe::Data(d) => {
                let [a, e, r] = s
                    .aircraft
                    .daveml
                    .as_ref()
                    .and_then(|f| f.surface_limits_deg)
                    .ok_or_else(|| anyhow!("aircraft.daveml.surface_limits_deg: missing: the paper's controller needs the travel of {:?}'s surfaces", d.vehicle.name()))?
                    .map(f64::to_radians);
                Ok(Limits { elevator_rad: (-e, e), aileron_rad: a, rudder_rad: r, stabilizer_rad: (-e, e) })
            }
        }
    }

    /// The weight the schedule is designed at, lb: the scenario's X-15, or the inertia model's.
    pub fn weight_lb(&self, s: &Scenario) -> f64 {
        match self {
            Airframe::X15(_) => s.aircraft.weight_lb,
            Airframe::Data(d) => d.vehicle.mass.weight_lb,
        }
    }

    /// A DAVE-ML aircraft's files' SHA-256 ([`models_sha256`]); None for the X-15.
    pub fn models_sha256(&self) -> Option<String> {
        match self {
            Airframe::X15(_) => None,
            Airframe::Data(d) => Some(models_sha256(&d.texts)),
        }
    }
}
