//! A vehicle given as data: its aerodynamics and its inertia as DAVE-ML models (ANSI/AIAA
//! S-119, read by `daveml`), flown over one of the check cases' Earths ([`crate::ellipsoid`]) in
//! a mean wind that varies with height.
//!
//! The state stays inertial ([`crate::earth_frame`]). The air the vehicle moves through turns
//! with the Earth and blows with the mean wind w(h) (north, east, down) and the gusts:
//!
//! ```text
//! v_air = C_bi (v_i − ω × r − C_in w(h)) − v_gust        (body axes)
//! ω_air = ω_b − C_bi ω − ω_gust                          (the rates the damping sees)
//! V = |v_air|,  α = atan2(w, u),  β = asin(v / V),  q̄ = ½ ρ(h) V²
//! F = q̄ S C_bw (−C_D, C_Y, −C_L),   M = q̄ S (b C_l, c̄ C_m, b C_n)
//! C_bw = [ cα cβ  −cα sβ  −sα ; sβ  cβ  0 ; sα cβ  −sα sβ  cα ]   (wind → body)
//! ```
//!
//! with the gravitation of the Earth model (the attraction alone: in the inertial frame there is
//! no centrifugal term), ρ(h) of the U.S. 1976 atmosphere at the geodetic height, and the
//! rigid-body equations of [`crate::eom`] integrated by RK4. Because both Earths are symmetric
//! about the pole, the gravitation, the local axes and ω × r at an inertial position are what
//! they are at the same Earth-fixed one turned by ω t: the loads need no clock.
//!
//! The models are read by their variables' ids or AIAA standard names: the aerodynamic model's
//! inputs the vehicle gives are the true airspeed (`VRW`, `trueAirspeed`, ft/s), the body rates
//! relative to the air (`PB`, `QB`, `RB` or `bodyAngularRate_Roll` …, rad/s), α and β (`ALPHA`,
//! `BETA`, `angleOfAttack`, `angleOfSideslip`, in the unit the file declares: rad or deg), Mach
//! (`XMACH`, `mach`) and the control surfaces (`elevatorDeflection`, `aileronDeflection`,
//! `rudderDeflection`, rad or deg, each in the sense its `sign` names, mapped onto the
//! controller's δe, δa, δr: NASA's F-16 gives its aileron positive for a left roll, the
//! opposite of δa); its outputs the reference area, span and chord (`SWING`, `BSPAN`, `CBAR` or
//! `referenceWingArea`, `referenceWingSpan`, `referenceWingChord`) and six coefficients: in
//! wind axes (`CD` `CY` `CL` `Cl` `Cm` `Cn`, each 0 when the file has none), or in body axes
//! when the file gives them so (`aeroBodyForceCoefficient_X` `_Y` `_Z`, forward, right, down;
//! `aeroBodyMomentCoefficient_Roll` `_Pitch` `_Yaw`), F = q̄ S (C_X, C_Y, C_Z). The moments are
//! about the moment reference centre and are moved to the centre of mass, which the inertia
//! model places at d = (`DXCG`, `DYCG`, `DZCG`) from it (forward, right, down):
//!
//! ```text
//! M_cm = M_mrc − d × F_aero
//! ```
//!
//! The inertia model gives `XMASS` (slug) and `XIXX` `XIYY` `XIZZ` `XIZX` (slug·ft², `XIZX` as
//! the file gives it, J_xz = −XIZX in the body's inertia matrix's off-diagonal); a product of
//! inertia out of the plane of symmetry (`XIXY`, `XIYZ`) other than 0 is refused; its inputs
//! (the F-16's `CG_PCT_MAC`) are set by the case. A propulsion model, when there is one, is
//! given the power lever (`PWR`, `powerLeverAngle`, percent: 100 × the controller's throttle),
//! the geodetic altitude (`ALT`, `altitudeMSL`, ft) and Mach (`RMACH`, `mach`), and adds its
//! body forces (`FEX` `FEY` `FEZ`, `thrustBodyForce_*`, lbf) and moments (`TEL` `TEM` `TEN`,
//! ft·lbf) at the centre of mass.

use crate::actuators::{Controls, SurfaceFaults};
use crate::airdata::FlightData;
use crate::atmosphere;
use crate::earth_frame::{air_relative, MeanWind};
use crate::ellipsoid::EarthModel;
use crate::eom::{rigid_body_derivative, rk4_step, BodyLoads};
use crate::error::{check_range, FlightError};
use crate::mass::MassProperties;
use crate::state::State;
use crate::turbulence::Wind;
use crate::units::G0_FPS2;
use crate::vehicle::Vehicle;
use nalgebra::{Matrix3, Vector3};

/// What is wrong with a model as a vehicle's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataVehicleError {
    #[error(
        "{model}: input {input} (line {line}) is none the vehicle gives: VRW or trueAirspeed, PB/QB/RB or bodyAngularRate_*, ALPHA/BETA or angleOfAttack/angleOfSideslip (rad or deg), XMACH or mach"
    )]
    UnknownInput { model: String, input: String, line: u32 },
    #[error("{model}: {what} is {units:?}; the vehicle gives it in {allowed}")]
    Units { model: String, what: String, units: String, allowed: &'static str },
    #[error("{model}: has no {what}")]
    Missing { model: String, what: &'static str },
    #[error("{model}: {what} = {value:?} is out of range: {allowed}")]
    OutOfRange { model: String, what: &'static str, value: f64, allowed: &'static str },
    #[error("{model}: {id} (line {line}) is in {units:?}; the vehicle reads it in {allowed} (a model in other units is refused, not converted)")]
    UnitsRead { model: String, id: String, line: u32, units: String, allowed: &'static str },
    #[error("{model}: no variable {id} to set")]
    NoSuchVariable { model: String, id: String },
    #[error("{model}: {id} is {what}, not a constant: only a constant of the model can be set")]
    NotAConstant { model: String, id: String, what: &'static str },
    #[error("{model}: {id} (line {line}) is positive {sign:?}; the vehicle reads that surface positive {allowed}")]
    Sign { model: String, id: String, line: u32, sign: String, allowed: &'static str },
    #[error("{model}: no input {id} to set (its inputs: {inputs})")]
    NoSuchInput { model: String, id: String, inputs: String },
    #[error("{model}: input {input} (line {line}) is none a propulsion model is given: PWR or powerLeverAngle (pct), ALT or altitudeMSL (ft), RMACH or mach")]
    UnknownPropulsionInput { model: String, input: String, line: u32 },
    #[error("{model}: XIXX = {ix}, XIYY = {iy}, XIZZ = {iz}, XIZX = {ixz} slug·ft²: no body has them (each moment at most the sum of the other two, XIZX² below XIXX·XIZZ)")]
    NotPhysical { model: String, ix: f64, iy: f64, iz: f64, ixz: f64 },
    /// What is wrong with the inertia or propulsion model given beside the aerodynamic one
    /// (every other error is the aerodynamic model's).
    #[error("as its {part} model, {error}")]
    Of { part: &'static str, error: Box<DataVehicleError> },
}

impl DataVehicleError {
    /// Which of a vehicle's models the error is of: "aero", "inertia" or "propulsion".
    pub fn part(&self) -> &'static str {
        match self {
            DataVehicleError::Of { part, .. } => part,
            _ => "aero",
        }
    }
}

/// An input the vehicle gives the aerodynamic model.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Given {
    Airspeed,
    Rate(usize),
    Alpha {
        degrees: bool,
    },
    Beta {
        degrees: bool,
    },
    Mach,
    /// A control surface, in the file's unit and sense.
    Surface(daveml::aiaa::SurfaceVariable),
}

/// A vehicle of DAVE-ML models over an Earth, in a mean wind.
#[derive(Debug, Clone)]
pub struct DataVehicle {
    pub earth: EarthModel,
    pub wind: MeanWind,
    aero: daveml::Model,
    /// The aerodynamic model's values array with its constants (and what the case set) in place.
    base: Vec<f64>,
    inputs: Vec<(usize, Given)>,
    /// The six coefficients' slots (None: 0): CD, CY, CL, Cl, Cm, Cn in wind axes, or C_X, C_Y,
    /// C_Z, C_l, C_m, C_n in body axes.
    coefficients: [Option<usize>; 6],
    body_axes: bool,
    /// SWING, BSPAN, CBAR: the slots of the reference area, span and chord.
    geometry_slots: [Option<usize>; 3],
    area_ft2: f64,
    span_ft: f64,
    chord_ft: f64,
    pub mass: MassProperties,
    /// The centre of mass from the moment reference centre, body axes (forward, right, down), ft.
    pub cg_from_mrc_ft: Vector3<f64>,
    /// Boxed: most vehicles have none, and the model is large.
    propulsion: Option<Box<Propulsion>>,
}

const COEFFICIENTS: [&str; 6] = ["CD", "CY", "CL", "Cl", "Cm", "Cn"];
const BODY_COEFFICIENTS: [&str; 6] =
    ["aeroBodyForceCoefficient_X", "aeroBodyForceCoefficient_Y", "aeroBodyForceCoefficient_Z", "aeroBodyMomentCoefficient_Roll", "aeroBodyMomentCoefficient_Pitch", "aeroBodyMomentCoefficient_Yaw"];
const GEOMETRY: [(&str, &str); 3] = [("SWING", "referenceWingArea"), ("BSPAN", "referenceWingSpan"), ("CBAR", "referenceWingChord")];

/// What a propulsion model is given.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PropulsionInput {
    PowerPercent,
    AltitudeFt,
    Mach,
}

/// A propulsion model: its inputs' and its six outputs' slots (None: 0).
#[derive(Debug, Clone)]
struct Propulsion {
    model: daveml::Model,
    base: Vec<f64>,
    inputs: Vec<(usize, PropulsionInput)>,
    force: [Option<usize>; 3],
    moment: [Option<usize>; 3],
}

impl Propulsion {
    fn new(model: daveml::Model) -> Result<Self, DataVehicleError> {
        let name = model.name.clone();
        let mut inputs = vec![];
        for (slot, v) in model.variables().iter().enumerate().filter(|(_, v)| v.role == daveml::Role::Input) {
            let is = |names: &[&str]| names.iter().any(|n| v.id == *n || v.name == *n);
            let (input, unit) = if is(&["PWR", "powerLeverAngle"]) {
                (PropulsionInput::PowerPercent, Unit::Percent)
            } else if is(&["ALT", "altitudeMSL"]) {
                (PropulsionInput::AltitudeFt, Unit::Feet)
            } else if is(&["RMACH", "mach", "XMACH"]) {
                (PropulsionInput::Mach, Unit::None)
            } else {
                return Err(DataVehicleError::UnknownPropulsionInput { model: name, input: v.id.clone(), line: v.line });
            };
            unit.check(&name, v)?;
            inputs.push((slot, input));
        }
        let find = |ids: [(&str, &str); 3], unit: Unit| -> Result<[Option<usize>; 3], DataVehicleError> {
            let slots = ids.map(|(id, aiaa)| model.find(id).or_else(|| model.find(aiaa)));
            for slot in slots.iter().flatten() {
                unit.check(&name, &model.variables()[*slot])?;
            }
            Ok(slots)
        };
        let force = find([("FEX", "thrustBodyForce_X"), ("FEY", "thrustBodyForce_Y"), ("FEZ", "thrustBodyForce_Z")], Unit::PoundsForce)?;
        let moment = find([("TEL", "thrustBodyMoment_Roll"), ("TEM", "thrustBodyMoment_Pitch"), ("TEN", "thrustBodyMoment_Yaw")], Unit::FootPounds)?;
        if force.iter().chain(&moment).all(Option::is_none) {
            return Err(DataVehicleError::Missing { model: name, what: "FEX, FEY, FEZ, TEL, TEM or TEN (a propulsion model's body forces and moments)" });
        }
        Ok(Self { base: model.values(), model, inputs, force, moment })
    }

    /// The propulsive loads about the centre of mass.
    fn loads(&self, throttle: f64, altitude_ft: f64, mach: f64) -> BodyLoads {
        let mut v = self.base.clone();
        for &(slot, input) in &self.inputs {
            v[slot] = match input {
                PropulsionInput::PowerPercent => 100.0 * throttle,
                PropulsionInput::AltitudeFt => altitude_ft,
                PropulsionInput::Mach => mach,
            };
        }
        self.model.evaluate(&mut v);
        let get = |slots: [Option<usize>; 3]| Vector3::from(slots.map(|s| s.map_or(0.0, |i| v[i])));
        BodyLoads { force_lbf: get(self.force), moment_ft_lbf: get(self.moment) }
    }
}

fn given(v: &daveml::Variable) -> Option<Given> {
    let is = |names: &[&str]| names.iter().any(|n| v.id == *n || v.name == *n);
    if is(&["VRW", "trueAirspeed"]) {
        return Some(Given::Airspeed);
    }
    for (i, (id, name)) in [("PB", "bodyAngularRate_Roll"), ("QB", "bodyAngularRate_Pitch"), ("RB", "bodyAngularRate_Yaw")].iter().enumerate() {
        if is(&[id, name]) {
            return Some(Given::Rate(i));
        }
    }
    let degrees = v.units.starts_with("deg");
    if is(&["ALPHA", "angleOfAttack"]) {
        return Some(Given::Alpha { degrees });
    }
    if is(&["BETA", "angleOfSideslip"]) {
        return Some(Given::Beta { degrees });
    }
    if is(&["XMACH", "mach"]) {
        return Some(Given::Mach);
    }
    None
}

impl DataVehicle {
    /// The vehicle of an aerodynamic and an inertia model over `earth` in `wind`.
    pub fn new(aero: daveml::Model, inertia: &daveml::Model, earth: EarthModel, wind: MeanWind) -> Result<Self, DataVehicleError> {
        Self::build(aero, inertia, &[], None, earth, wind)
    }

    /// The vehicle of an aerodynamic model, an inertia model whose inputs are set to
    /// `inertia_inputs` (by id or name: the F-16's centre of mass in percent of its chord), and a
    /// propulsion model if it has one, over `earth` in `wind`.
    pub fn build(
        aero: daveml::Model,
        inertia: &daveml::Model,
        inertia_inputs: &[(String, f64)],
        propulsion: Option<daveml::Model>,
        earth: EarthModel,
        wind: MeanWind,
    ) -> Result<Self, DataVehicleError> {
        let model = aero.name.clone();
        let mut inputs = vec![];
        for (slot, v) in aero.variables().iter().enumerate().filter(|(_, v)| v.role == daveml::Role::Input) {
            let surface = daveml::aiaa::surface(v).map_err(|e| match e {
                daveml::aiaa::SurfaceError::Units { allowed } => DataVehicleError::Units { model: model.clone(), what: v.id.clone(), units: v.units.clone(), allowed },
                daveml::aiaa::SurfaceError::Sign { allowed } => DataVehicleError::Sign { model: model.clone(), id: v.id.clone(), line: v.line, sign: v.sign.clone(), allowed },
            })?;
            let g = surface.map(Given::Surface).or_else(|| given(v)).ok_or_else(|| DataVehicleError::UnknownInput { model: model.clone(), input: v.id.clone(), line: v.line })?;
            let unit = match g {
                Given::Airspeed => Some(Unit::FeetPerSecond),
                Given::Rate(_) => Some(Unit::RadiansPerSecond),
                Given::Mach => Some(Unit::None),
                Given::Alpha { .. } | Given::Beta { .. } | Given::Surface(_) => None,
            };
            if let Some(u) = unit {
                u.check(&model, v)?;
            }
            let angle = matches!(g, Given::Alpha { .. } | Given::Beta { .. });
            if angle && !(v.units.starts_with("deg") || v.units.starts_with("rad")) {
                return Err(DataVehicleError::Units { model: model.clone(), what: v.id.clone(), units: v.units.clone(), allowed: "rad or deg" });
            }
            inputs.push((slot, g));
        }
        let base = aero.values();
        // Body axes when the file gives its axial or normal force so (by the AIAA names; a side
        // force and moments are named alike in either axes), wind axes when it gives drag or
        // lift; both is no model to fly.
        let named = |n: &str| aero.find(n).is_some_and(|i| aero.variables()[i].name == n || aero.variables()[i].id == n);
        let body_axes = named(BODY_COEFFICIENTS[0]) || named(BODY_COEFFICIENTS[2]);
        if body_axes && (named("CD") || named("CL")) {
            return Err(DataVehicleError::Missing { model, what: "one set of force coefficients: it gives both body-axis (aeroBodyForceCoefficient_X or _Z) and wind-axis (CD or CL) ones" });
        }
        let coefficients = if body_axes { BODY_COEFFICIENTS.map(|n| aero.find(n)) } else { COEFFICIENTS.map(|id| aero.find(id)) };
        let geometry_slots = GEOMETRY.map(|(id, aiaa)| aero.find(id).or_else(|| aero.find(aiaa)));
        for slot in coefficients.iter().flatten() {
            Unit::None.check(&model, &aero.variables()[*slot])?;
        }
        for (slot, unit) in geometry_slots.iter().zip([Unit::SquareFeet, Unit::Feet, Unit::Feet]) {
            if let Some(slot) = slot {
                unit.check(&model, &aero.variables()[*slot])?;
            }
        }
        let mut evaluated = base.clone();
        aero.evaluate(&mut evaluated);
        let geometry = |k: usize| geometry_slots[k].map(|slot| evaluated[slot]);
        let area_ft2 = geometry(0).ok_or(DataVehicleError::Missing { model: model.clone(), what: "SWING (referenceWingArea)" })?;
        if !(area_ft2.is_finite() && area_ft2 > 0.0) {
            return Err(DataVehicleError::OutOfRange { model, what: "SWING", value: area_ft2, allowed: "a reference area above 0 ft²" });
        }
        // Span and chord scale only moments: a model without them has none to scale.
        let span_ft = geometry(1).unwrap_or(0.0);
        let chord_ft = geometry(2).unwrap_or(0.0);
        let of = |part| move |e| DataVehicleError::Of { part, error: Box::new(e) };
        let (mass, cg_from_mrc_ft) = inertia_of(inertia, inertia_inputs).map_err(of("inertia"))?;
        let propulsion = propulsion.map(Propulsion::new).transpose().map_err(of("propulsion"))?.map(Box::new);
        Ok(Self { earth, wind, aero, base, inputs, coefficients, body_axes, geometry_slots, area_ft2, span_ft, chord_ft, mass, cg_from_mrc_ft, propulsion })
    }

    /// The reference chord, ft (0 for a model without one).
    pub fn chord_ft(&self) -> f64 {
        self.chord_ft
    }

    /// The aerodynamic model's name, as its file gives it.
    pub fn name(&self) -> &str {
        &self.aero.name
    }

    /// Where the aerodynamic model keeps a variable (by id or name), if it has it.
    pub fn slot_of(&self, id: &str) -> Option<usize> {
        self.aero.find(id)
    }

    /// Sets a constant of the aerodynamic model (by id or name) to another value: a check
    /// case's own change (no drag, no damping), or the reference geometry. An input or a
    /// computed variable is refused (setting it would change nothing: the model writes it).
    pub fn set(&mut self, id: &str, value: f64) -> Result<(), DataVehicleError> {
        let slot = self.aero.find(id).ok_or_else(|| DataVehicleError::NoSuchVariable { model: self.aero.name.clone(), id: id.into() })?;
        let v = &self.aero.variables()[slot];
        if v.role != daveml::Role::Constant {
            let what = if v.role == daveml::Role::Input { "an input (the vehicle gives it every step)" } else { "computed by the model" };
            return Err(DataVehicleError::NotAConstant { model: self.aero.name.clone(), id: id.into(), what });
        }
        let geometry = match self.geometry_slots.iter().position(|g| *g == Some(slot)) {
            Some(0) => Some(&mut self.area_ft2),
            Some(1) => Some(&mut self.span_ft),
            Some(2) => Some(&mut self.chord_ft),
            _ => None,
        };
        if let Some(g) = geometry {
            if !(value.is_finite() && value > 0.0) {
                return Err(DataVehicleError::OutOfRange { model: self.aero.name.clone(), what: "a reference length or area", value, allowed: "above 0" });
            }
            *g = value;
        }
        self.base[slot] = value;
        Ok(())
    }

    /// The rate of the state under `controls` in the mean wind (what [`Vehicle::try_step`]
    /// integrates, no fault acting).
    pub fn derivative(&self, s: &State, controls: &Controls) -> State {
        rigid_body_derivative(s, &self.mass, &self.loads(s, controls, &Wind::CALM), &self.earth.gravitation_ecef(&s.position_ft))
    }

    /// The engine's force at a state under `throttle`, body axes, lbf (zero without one).
    pub fn propulsive_force_lbf(&self, s: &State, throttle: f64) -> Vector3<f64> {
        let Some(p) = &self.propulsion else { return Vector3::zeros() };
        let rel = air_relative(&self.earth, &self.wind, s, &Wind::CALM);
        let h = rel.altitude_ft();
        p.loads(throttle, h, rel.velocity_body_fps.norm() / atmosphere::exact_at_altitude_ft(h).sound_speed_fps).force_lbf
    }

    /// The loads at a state under `controls`, about the centre of mass: the aerodynamic ones
    /// moved from the moment reference centre, and the propulsive ones.
    fn loads(&self, s: &State, controls: &Controls, gust: &Wind) -> BodyLoads {
        let rel = air_relative(&self.earth, &self.wind, s, gust);
        let (v, w, h) = (rel.velocity_body_fps, rel.rates_body_rad_s, rel.altitude_ft());
        let speed = v.norm();
        let air = atmosphere::exact_at_altitude_ft(h);
        let qbar = 0.5 * air.density_slug_ft3 * speed * speed;
        // At rest in the air the rate terms' ω b / 2V are 0/0 and their loads 0, as q̄ is; an
        // engine still pushes.
        if qbar == 0.0 {
            return self.propulsion.as_ref().map_or_else(BodyLoads::default, |p| p.loads(controls.throttle, h, 0.0));
        }
        let (alpha, beta) = crate::airdata::alpha_beta(v.x, v.y, v.z);
        let mut values = self.base.clone();
        for &(slot, g) in &self.inputs {
            values[slot] = match g {
                Given::Airspeed => speed,
                Given::Rate(i) => w[i],
                Given::Alpha { degrees } => {
                    if degrees {
                        alpha.to_degrees()
                    } else {
                        alpha
                    }
                }
                Given::Beta { degrees } => {
                    if degrees {
                        beta.to_degrees()
                    } else {
                        beta
                    }
                }
                Given::Mach => speed / air.sound_speed_fps,
                Given::Surface(surface) => surface.from_reader_rad([controls.elevator_rad, controls.aileron_rad, controls.rudder_rad][surface.channel as usize]),
            };
        }
        self.aero.evaluate(&mut values);
        let [c0, c1, c2, roll, pitch, yaw] = self.coefficients.map(|slot| slot.map_or(0.0, |i| values[i]));
        let qs = qbar * self.area_ft2;
        let force_lbf = if self.body_axes {
            Vector3::new(c0, c1, c2) * qs
        } else {
            let (sa, ca) = alpha.sin_cos();
            let (sb, cb) = beta.sin_cos();
            let body_from_wind = Matrix3::new(ca * cb, -ca * sb, -sa, sb, cb, 0.0, sa * cb, -sa * sb, ca);
            // CD, CY, CL: drag against the air, side force right, lift up.
            body_from_wind * Vector3::new(-c0, c1, -c2) * qs
        };
        let moment_mrc = Vector3::new(roll * self.span_ft, pitch * self.chord_ft, yaw * self.span_ft) * qs;
        let mut loads = BodyLoads { force_lbf, moment_ft_lbf: moment_mrc - self.cg_from_mrc_ft.cross(&force_lbf) };
        if let Some(p) = &self.propulsion {
            let thrust = p.loads(controls.throttle, h, speed / air.sound_speed_fps);
            loads.force_lbf += thrust.force_lbf;
            loads.moment_ft_lbf += thrust.moment_ft_lbf;
        }
        loads
    }
}

/// The masses and moments of inertia a model may give: bounds far beyond any flying vehicle
/// either way (a Saturn V is 2·10⁵ slug, the check cases' sphere 0.155), so that a typo of
/// 10³⁰⁰ or 10⁻³⁰⁰ is refused rather than flown into a non-finite state.
const MASS_SLUG: (f64, f64) = (1e-6, 1e9);
const INERTIA_SLUG_FT2: (f64, f64) = (1e-12, 1e13);
/// The farthest a centre of mass may be from the moment reference centre, ft.
const CG_OFFSET_FT: f64 = 1_000.0;

/// A unit the vehicle reads a model's variable in, with the spellings DAVE-ML files use for it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unit {
    None,
    Feet,
    SquareFeet,
    FeetPerSecond,
    RadiansPerSecond,
    Slug,
    SlugSquareFeet,
    Percent,
    PoundsForce,
    FootPounds,
}

impl Unit {
    /// The name an error gives, and the spellings DAVE-ML files use for it.
    fn spellings(self) -> (&'static str, &'static [&'static str]) {
        match self {
            Unit::None => ("nd (no dimension)", &["nd", "ND", ""]),
            Unit::Feet => ("ft", &["ft"]),
            Unit::SquareFeet => ("ft2", &["ft2", "ft^2"]),
            Unit::FeetPerSecond => ("ft_s", &["ft_s", "f_s", "ft/s", "fps"]),
            Unit::RadiansPerSecond => ("rad_s", &["rad_s", "rad/s"]),
            Unit::Slug => ("slug", &["slug"]),
            Unit::SlugSquareFeet => ("slugft2", &["slugft2", "slug_ft2", "slug*ft2", "slug-ft2"]),
            Unit::Percent => ("pct", &["pct", "%", "percent"]),
            Unit::PoundsForce => ("lbf", &["lbf", "lb"]),
            Unit::FootPounds => ("ftlbf", &["ftlbf", "ft_lbf", "ft*lbf", "lbf_ft", "lbfft", "ftlb"]),
        }
    }

    fn check(self, model: &str, v: &daveml::Variable) -> Result<(), DataVehicleError> {
        let (allowed, spellings) = self.spellings();
        if spellings.contains(&v.units.as_str()) {
            Ok(())
        } else {
            Err(DataVehicleError::UnitsRead { model: model.into(), id: v.id.clone(), line: v.line, units: v.units.clone(), allowed })
        }
    }
}

/// The mass properties an inertia model gives with its inputs set to `inputs`, and where it
/// puts the centre of mass from the moment reference centre.
fn inertia_of(m: &daveml::Model, inputs: &[(String, f64)]) -> Result<(MassProperties, Vector3<f64>), DataVehicleError> {
    for (ids, unit) in [(&["XMASS"][..], Unit::Slug), (&["XIXX", "XIYY", "XIZZ", "XIZX", "XIXY", "XIYZ"][..], Unit::SlugSquareFeet), (&["DXCG", "DYCG", "DZCG"][..], Unit::Feet)] {
        for slot in ids.iter().filter_map(|id| m.find(id)) {
            unit.check(&m.name, &m.variables()[slot])?;
        }
    }
    let mut v = m.values();
    for (id, value) in inputs {
        let slot = m.find(id).filter(|&i| m.variables()[i].role == daveml::Role::Input).ok_or_else(|| {
            let names: Vec<&str> = m.variables().iter().filter(|v| v.role == daveml::Role::Input).map(|v| v.id.as_str()).collect();
            DataVehicleError::NoSuchInput { model: m.name.clone(), id: id.clone(), inputs: if names.is_empty() { "none".into() } else { names.join(", ") } }
        })?;
        v[slot] = *value;
    }
    m.evaluate(&mut v);
    let get = |id: &'static str| m.find(id).map(|i| v[i]).ok_or(DataVehicleError::Missing { model: m.name.clone(), what: id });
    for id in ["XIXY", "XIYZ"] {
        let p = get(id).unwrap_or(0.0);
        if p != 0.0 {
            return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: id, value: p, allowed: "0 (a vehicle with a plane of symmetry)" });
        }
    }
    // The centre of mass from the moment reference centre: within a vehicle's size (a typo of
    // 10³⁰⁰ ft is refused, not flown).
    let mut cg = Vector3::zeros();
    for (k, id) in ["DXCG", "DYCG", "DZCG"].into_iter().enumerate() {
        let d = get(id).unwrap_or(0.0);
        if !(d.is_finite() && d.abs() <= CG_OFFSET_FT) {
            return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: id, value: d, allowed: "an offset of at most 1,000 ft from the moment reference centre" });
        }
        cg[k] = d;
    }
    let mass = get("XMASS")?;
    if !(MASS_SLUG.0..=MASS_SLUG.1).contains(&mass) {
        return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: "XMASS", value: mass, allowed: "a mass of 1e-6 to 1e9 slug" });
    }
    for id in ["XIXX", "XIYY", "XIZZ"] {
        let i = get(id).unwrap_or(0.0);
        if !(INERTIA_SLUG_FT2.0..=INERTIA_SLUG_FT2.1).contains(&i) {
            return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: id, value: i, allowed: "a moment of inertia of 1e-12 to 1e13 slug·ft²" });
        }
    }
    let ixz = get("XIZX").unwrap_or(0.0);
    if !ixz.is_finite() || ixz.abs() > INERTIA_SLUG_FT2.1 {
        return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: "XIZX", value: ixz, allowed: "a product of inertia of at most 1e13 slug·ft² in size" });
    }
    let p = MassProperties { weight_lb: mass * G0_FPS2, ix_slug_ft2: get("XIXX")?, iy_slug_ft2: get("XIYY")?, iz_slug_ft2: get("XIZZ")?, ixz_slug_ft2: get("XIZX").unwrap_or(0.0) };
    if !p.is_physical() {
        return Err(DataVehicleError::NotPhysical { model: m.name.clone(), ix: p.ix_slug_ft2, iy: p.iy_slug_ft2, iz: p.iz_slug_ft2, ixz: p.ixz_slug_ft2 });
    }
    Ok((p, cg))
}

impl Vehicle for DataVehicle {
    fn flight_data(&self, s: &State, wind: &Wind) -> FlightData {
        let rel = air_relative(&self.earth, &self.wind, s, wind);
        crate::earth_frame::flight_data(&self.earth, s, &rel, atmosphere::exact_at_altitude_ft(rel.altitude_ft()))
    }

    fn altitude_ft(&self, s: &State) -> f64 {
        crate::earth_frame::height_ft(&self.earth, s)
    }

    fn mean_airspeed_fps(&self, s: &State) -> f64 {
        air_relative(&self.earth, &self.wind, s, &Wind::CALM).velocity_body_fps.norm()
    }

    /// The controls act as commanded (the models carry no actuators), each channel scaled by
    /// its effectiveness, the paper's Λ (`channel_effectiveness`: u_applied = Λ u); the X-15's
    /// per-surface faults act on none of these vehicles (the scenario refuses them).
    fn try_step(&self, s: &State, controls: &Controls, faults: &SurfaceFaults, wind: &Wind, dt_s: f64) -> Result<State, FlightError> {
        check_range("dt_s", dt_s, 1e-6, 1.0, "s")?;
        crate::earth_frame::check_over(&self.earth, s)?;
        let [la, le, lr] = faults.channel_effectiveness;
        let controls = &Controls { aileron_rad: la * controls.aileron_rad, elevator_rad: le * controls.elevator_rad, rudder_rad: lr * controls.rudder_rad, ..*controls };
        let f = |x: &State| rigid_body_derivative(x, &self.mass, &self.loads(x, controls, wind), &self.earth.gravitation_ecef(&x.position_ft));
        let next = rk4_step(s, dt_s, f);
        if next.is_finite() {
            return Ok(next);
        }
        // Whose failure: loads that are not finite at a finite state are the model's (an empty
        // <piecewise/>, a coefficient of 10³⁰⁰), not the flight's.
        let loads = self.loads(s, controls, wind);
        if !(loads.force_lbf.iter().chain(loads.moment_ft_lbf.iter()).all(|v| v.is_finite())) {
            return Err(FlightError::ModelFailed {
                model: self.aero.name.clone(),
                why: format!("its loads at this state are not finite (force {:?} lbf, moment {:?} ft·lbf)", loads.force_lbf.as_slice(), loads.moment_ft_lbf.as_slice()),
            });
        }
        Err(FlightError::NonFinite { what: "state", context: format!("after a step of {dt_s} s") })
    }

    fn span_ft(&self) -> f64 {
        self.span_ft.max(1.0)
    }

    fn earth(&self) -> &EarthModel {
        &self.earth
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ellipsoid::WGS84;
    use std::path::Path;

    fn model(body: &str) -> daveml::Model {
        let text = format!("<?xml version=\"1.0\"?>\n<DAVEfunc xmlns=\"http://daveml.org/2010/DAVEML\">\n<fileHeader name=\"t\"/>\n{body}\n</DAVEfunc>\n");
        daveml::parse(&text, Path::new("t.dml")).unwrap()
    }

    fn constant(id: &str, units: &str, value: f64) -> String {
        format!("<variableDef name=\"{id}\" varID=\"{id}\" units=\"{units}\" initialValue=\"{value}\"/>\n")
    }

    fn inertia(mass: f64, ixy: f64) -> daveml::Model {
        model(&(constant("XMASS", "slug", mass) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 2.0) + &constant("XIZZ", "slugft2", 2.5) + &constant("XIXY", "slugft2", ixy)))
    }

    #[test]
    fn a_model_the_vehicle_cannot_fly_is_refused_naming_what_and_where() {
        let swing = constant("SWING", "ft2", 2.0);
        let unknown = "<variableDef name=\"flapDeflection\" varID=\"DF\" units=\"deg\"><isInput/></variableDef>\n";
        let e = DataVehicle::new(model(&(swing.clone() + unknown)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(matches!(&e, DataVehicleError::UnknownInput { input, line: 5, .. } if input == "DF"), "{e}");
        let e = DataVehicle::new(model(&constant("CD", "nd", 0.1)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert_eq!(e, DataVehicleError::Missing { model: "t".into(), what: "SWING (referenceWingArea)" });
        let e = DataVehicle::new(model(&swing), &inertia(-1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XMASS = -1") && e.to_string().contains("1e-6 to 1e9 slug"), "{e}");
        let e = DataVehicle::new(model(&swing), &inertia(1.0, 0.3), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XIXY = 0.3"), "{e}");
        // Was (the seventh hostile session): a mass in kg, an area in m², an airspeed in knots or
        // a CG offset flew as if in slug, ft², ft/s, or none.
        let kg = model(&(constant("XMASS", "kg", 1.0) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 2.0) + &constant("XIZZ", "slugft2", 2.5)));
        let e = DataVehicle::new(model(&swing), &kg, WGS84, MeanWind::default()).unwrap_err();
        assert!(matches!(&e, DataVehicleError::Of { part: "inertia", error } if matches!(&**error, DataVehicleError::UnitsRead { id, units, .. } if id == "XMASS" && units == "kg")), "{e}");
        // Was (the fourteenth session): moments no body has were named by XIXX's value alone.
        let flat = model(&(constant("XMASS", "slug", 1.0) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 1.0) + &constant("XIZZ", "slugft2", 5.0)));
        let e = DataVehicle::new(model(&swing), &flat, WGS84, MeanWind::default()).unwrap_err().to_string();
        assert!(e.contains("XIXX = 1, XIYY = 1, XIZZ = 5, XIZX = 0") && e.contains("no body has them"), "{e}");
        let e = DataVehicle::new(model(&constant("SWING", "m2", 2.0)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("SWING (line 4) is in \"m2\"") && e.to_string().contains("ft2"), "{e}");
        let knots = "<variableDef name=\"trueAirspeed\" varID=\"VRW\" units=\"kts\"><isInput/></variableDef>\n";
        let e = DataVehicle::new(model(&(swing.clone() + knots)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(matches!(&e, DataVehicleError::UnitsRead { id, .. } if id == "VRW"), "{e}");
        let cg = model(&(constant("XMASS", "slug", 1.0) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 2.0) + &constant("XIZZ", "slugft2", 2.5) + &constant("DXCG", "ft", 1e300)));
        let e = DataVehicle::new(model(&swing), &cg, WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("DXCG = 1e300"), "{e}");
        // Was (the sixth hostile session): a mass of 10³⁰⁰ slug flew.
        let e = DataVehicle::new(model(&swing), &inertia(1e300, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XMASS = 1e300") && e.to_string().contains("1e-6 to 1e9"), "{e}");
        let e = DataVehicle::new(model(&swing), &inertia(1e-300, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XMASS = 1e-300"), "{e}");
        let huge = model(&(constant("XMASS", "slug", 1.0) + &constant("XIXX", "slugft2", 1e300) + &constant("XIYY", "slugft2", 1e300) + &constant("XIZZ", "slugft2", 1e300)));
        let e = DataVehicle::new(model(&swing), &huge, WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XIXX = 1e300"), "{e}");
        let alpha_in_grads = "<variableDef name=\"angleOfAttack\" varID=\"A\" units=\"grad\"><isInput/></variableDef>\n";
        let e = DataVehicle::new(model(&(swing + alpha_in_grads)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("rad or deg"), "{e}");
    }

    /// Lift, drag and side force are wind-axis forces turned into body axes at (α, β): at
    /// α = 30°, β = 0 and at α = 0, β = 30°, drag is against the air-relative velocity, lift
    /// across it in the plane of symmetry, and the three add up to their magnitude.
    #[test]
    fn only_a_constant_can_be_set_and_the_reference_area_set_is_the_one_flown() {
        let v = &mut DataVehicle::new(model(&(constant("SWING", "ft2", 2.0) + &constant("CD", "nd", 0.5))), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap();
        v.set("SWING", 4.0).unwrap();
        assert_eq!(v.area_ft2, 4.0, "was: SWING set and ignored");
        assert!(matches!(v.set("SWING", 0.0), Err(DataVehicleError::OutOfRange { .. })));
        assert!(matches!(v.set("XMACH", 2.0), Err(DataVehicleError::NoSuchVariable { .. })));
    }

    /// Was (the seventh hostile session): a drag coefficient the model computes as NaN (an
    /// empty `<piecewise/>`, 0/0) ended the run as the vehicle lost; it is the model's failure,
    /// said as such.
    #[test]
    fn a_model_whose_loads_are_not_finite_fails_as_the_model_not_as_the_flight() {
        let nan = "<variableDef name=\"CD\" varID=\"CD\" units=\"nd\"><calculation><math><apply><divide/><cn>0</cn><cn>0</cn></apply></math></calculation></variableDef>\n";
        let aero = model(&(constant("SWING", "ft2", 2.0) + nan));
        let v = DataVehicle::new(aero, &inertia(1.0, 0.0), crate::ellipsoid::ROUND, MeanWind::default()).unwrap();
        let at = crate::ellipsoid::Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: 10_000.0 };
        let start = crate::earth_frame::EarthStart { at, velocity_ned_fps: Vector3::new(500.0, 0.0, 0.0), roll_rad: 0.0, pitch_rad: 0.0, heading_rad: 0.0, rates_body_rad_s: Vector3::zeros() };
        let s = start.state(&v.earth, v.mass.weight_lb);
        let e = v.try_step(&s, &Controls::default(), &SurfaceFaults::default(), &Wind::CALM, 0.01).unwrap_err();
        assert!(matches!(&e, FlightError::ModelFailed { model, .. } if model == "t"), "{e}");
    }

    #[test]
    fn wind_axis_coefficients_act_along_and_across_the_air_relative_velocity() {
        let aero = model(&(constant("SWING", "ft2", 2.0) + &constant("CD", "nd", 0.5) + &constant("CL", "nd", 1.0) + &constant("CY", "nd", 0.25)));
        let v = DataVehicle::new(aero, &inertia(1.0, 0.0), crate::ellipsoid::ROUND, MeanWind::default()).unwrap();
        let at = crate::ellipsoid::Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: 10_000.0 };
        for (alpha, beta) in [(30f64.to_radians(), 0.0), (0.0, 30f64.to_radians())] {
            let start = crate::earth_frame::EarthStart { at, velocity_ned_fps: Vector3::zeros(), roll_rad: 0.0, pitch_rad: 0.0, heading_rad: 0.0, rates_body_rad_s: Vector3::zeros() };
            let mut s = start.state(&v.earth, v.mass.weight_lb);
            s.velocity_body_fps = crate::state::body_velocity(500.0, alpha, beta);
            let loads = v.loads(&s, &Controls::default(), &Wind::CALM);
            let qs = 0.5 * atmosphere::exact_at_altitude_ft(10_000.0).density_slug_ft3 * 500.0 * 500.0 * 2.0;
            let u = s.velocity_body_fps / 500.0;
            // Drag against the motion; lift and side force across it.
            assert!((loads.force_lbf.dot(&u) + 0.5 * qs).abs() < 1e-9 * qs, "{alpha} {beta}: {}", loads.force_lbf);
            let lift_dir = Vector3::new(alpha.sin(), 0.0, -alpha.cos());
            assert!((loads.force_lbf.dot(&lift_dir) - qs).abs() < 1e-9 * qs, "lift {}", loads.force_lbf.dot(&lift_dir));
            assert!((loads.force_lbf.norm() - qs * (0.25f64 + 1.0 + 0.0625).sqrt()).abs() < 1e-9 * qs);
        }
    }

    /// NASA's F-16 as the check cases fly it.
    pub(crate) fn nasa_f16() -> DataVehicle {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/nesc/f16");
        let read = |f: &str| {
            let path = dir.join(f);
            daveml::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
        };
        // The check cases' centre of mass, 25 % of the chord (the file's default is its 35 %).
        DataVehicle::build(read("F16_aero.dml"), &read("F16_inertia.dml"), &[("CG_PCT_MAC".into(), 25.0)], Some(read("F16_prop.dml")), WGS84, MeanWind::default()).unwrap()
    }

    /// NASA's F-16 (TM-2003-212145's DAVE-ML package) at simupy-flight's trim of NESC check case
    /// 11 (10,013 ft over 36.019° N 75.674° W, 400 ft/s north and east: θ = α = 2.635085°,
    /// elevator −3.230904° trailing edge down, power 13.756119 %): the aerodynamic, propulsive
    /// and gravitational loads balance. The pitching moment about the centre of mass — moved
    /// there from the moment reference centre, 1.132 ft behind it — is zero to the trim's
    /// printed digits; the forces leave only the rotating Earth's accelerations (~0.1 ft/s²).
    /// A wrong elevator sense, a moment left at the reference centre or a thrust not added
    /// would each leave loads a hundred times larger.
    #[test]
    fn the_nasa_f16_at_simupys_case_11_trim_is_in_balance() {
        let v = nasa_f16();
        assert!((v.cg_from_mrc_ft.x - 1.132).abs() < 1e-12 && v.cg_from_mrc_ft.y == 0.0, "{}", v.cg_from_mrc_ft);
        assert!(v.body_axes);
        let at = crate::ellipsoid::Geodetic { latitude_rad: 36.01916667f64.to_radians(), longitude_rad: (-75.67444444f64).to_radians(), altitude_ft: 10_013.0 };
        let start = crate::earth_frame::EarthStart {
            at,
            velocity_ned_fps: Vector3::new(400.0, 400.0, 0.0),
            roll_rad: 0.0,
            pitch_rad: 2.635085f64.to_radians(),
            heading_rad: 45f64.to_radians(),
            rates_body_rad_s: Vector3::zeros(),
        };
        let s = start.state(&v.earth, v.mass.weight_lb);
        let controls = Controls { elevator_rad: (-3.230904f64).to_radians(), throttle: 0.13756119, ..Controls::default() };
        let loads = v.loads(&s, &controls, &Wind::CALM);
        let qbar = 0.5 * atmosphere::exact_at_altitude_ft(10_013.0).density_slug_ft3 * 565.685_f64.powi(2);
        let cm = loads.moment_ft_lbf.y / (qbar * 300.0 * 11.32);
        assert!(cm.abs() < 2e-5, "C_m about the centre of mass {cm:e}");
        let d = rigid_body_derivative(&s, &v.mass, &loads, &v.earth.gravitation_ecef(&s.position_ft));
        assert!(d.velocity_body_fps.x.abs() < 0.3 && d.velocity_body_fps.z.abs() < 0.3, "u̇, ẇ = {} ft/s²", d.velocity_body_fps);
        // Without the engine the aircraft decelerates by its drag, ~2,000 lbf over 20,500 lb.
        let idle = v.loads(&s, &Controls { throttle: 0.0, ..controls }, &Wind::CALM);
        assert!(loads.force_lbf.x - idle.force_lbf.x > 1_000.0, "{} against {}", loads.force_lbf.x, idle.force_lbf.x);
    }

    /// The F-16's aileron is positive for a left roll, the controller's δa for a right one: a
    /// right-roll command rolls it right.
    #[test]
    fn a_right_roll_command_rolls_the_nasa_f16_right() {
        let v = nasa_f16();
        let at = crate::ellipsoid::Geodetic { latitude_rad: 0.6, longitude_rad: -1.3, altitude_ft: 10_000.0 };
        let start = crate::earth_frame::EarthStart { at, velocity_ned_fps: Vector3::new(565.0, 0.0, 0.0), roll_rad: 0.0, pitch_rad: 0.046, heading_rad: 0.0, rates_body_rad_s: Vector3::zeros() };
        let s = start.state(&v.earth, v.mass.weight_lb);
        let neutral = v.loads(&s, &Controls::default(), &Wind::CALM).moment_ft_lbf.x;
        let right = v.loads(&s, &Controls { aileron_rad: 5f64.to_radians(), ..Controls::default() }, &Wind::CALM).moment_ft_lbf.x;
        assert!(right - neutral > 1_000.0, "rolling moment {neutral} → {right} ft·lbf");
    }
}
