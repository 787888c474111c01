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
//! `BETA`, `angleOfAttack`, `angleOfSideslip`, in the unit the file declares: rad or deg) and
//! Mach (`XMACH`, `mach`); its outputs the reference area, span and chord (`SWING`, `BSPAN`,
//! `CBAR`) and the six coefficients (`CD` `CY` `CL` `Cl` `Cm` `Cn`, each 0 when the file has
//! none). The inertia model gives `XMASS` (slug) and `XIXX` `XIYY` `XIZZ` `XIZX` (slug·ft²); a
//! product of inertia out of the plane of symmetry (`XIXY`, `XIYZ`) other than 0 is refused.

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
}

/// An input the vehicle gives the aerodynamic model.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Given {
    Airspeed,
    Rate(usize),
    Alpha { degrees: bool },
    Beta { degrees: bool },
    Mach,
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
    /// CD, CY, CL, Cl, Cm, Cn: their slots (None: 0).
    coefficients: [Option<usize>; 6],
    area_ft2: f64,
    span_ft: f64,
    chord_ft: f64,
    pub mass: MassProperties,
}

const COEFFICIENTS: [&str; 6] = ["CD", "CY", "CL", "Cl", "Cm", "Cn"];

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
    is(&["XMACH", "mach"]).then_some(Given::Mach)
}

impl DataVehicle {
    /// The vehicle of an aerodynamic and an inertia model over `earth` in `wind`.
    pub fn new(aero: daveml::Model, inertia: &daveml::Model, earth: EarthModel, wind: MeanWind) -> Result<Self, DataVehicleError> {
        let model = aero.name.clone();
        let mut inputs = vec![];
        for (slot, v) in aero.variables().iter().enumerate().filter(|(_, v)| v.role == daveml::Role::Input) {
            let g = given(v).ok_or_else(|| DataVehicleError::UnknownInput { model: model.clone(), input: v.id.clone(), line: v.line })?;
            let unit = match g {
                Given::Airspeed => Some(Unit::FeetPerSecond),
                Given::Rate(_) => Some(Unit::RadiansPerSecond),
                Given::Mach => Some(Unit::None),
                Given::Alpha { .. } | Given::Beta { .. } => None,
            };
            if let Some(u) = unit {
                u.check(&model, v)?;
            }
            let rad_or_deg = matches!(g, Given::Alpha { .. } | Given::Beta { .. }) && !(v.units.starts_with("deg") || v.units.starts_with("rad"));
            if rad_or_deg {
                return Err(DataVehicleError::Units { model: model.clone(), what: v.id.clone(), units: v.units.clone(), allowed: "rad or deg" });
            }
            inputs.push((slot, g));
        }
        let base = aero.values();
        let coefficients = COEFFICIENTS.map(|id| aero.find(id));
        for (ids, unit) in [(&COEFFICIENTS[..], Unit::None), (&["SWING"][..], Unit::SquareFeet), (&["BSPAN", "CBAR"][..], Unit::Feet)] {
            for slot in ids.iter().filter_map(|id| aero.find(id)) {
                unit.check(&model, &aero.variables()[slot])?;
            }
        }
        let geometry = |id: &'static str| -> Result<f64, DataVehicleError> {
            let slot = aero.find(id).ok_or(DataVehicleError::Missing { model: model.clone(), what: id })?;
            let mut v = base.clone();
            aero.evaluate(&mut v);
            Ok(v[slot])
        };
        let area_ft2 = geometry("SWING")?;
        if !(area_ft2.is_finite() && area_ft2 > 0.0) {
            return Err(DataVehicleError::OutOfRange { model, what: "SWING", value: area_ft2, allowed: "a reference area above 0 ft²" });
        }
        // Span and chord scale only moments: a model without them has none to scale.
        let span_ft = geometry("BSPAN").unwrap_or(0.0);
        let chord_ft = geometry("CBAR").unwrap_or(0.0);
        let mass = inertia_of(inertia)?;
        Ok(Self { earth, wind, aero, base, inputs, coefficients, area_ft2, span_ft, chord_ft, mass })
    }

    /// Sets a constant of the aerodynamic model (a case's own value: no drag on a dragless
    /// sphere) by id or name.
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
        let geometry = match v.id.as_str() {
            "SWING" => Some(&mut self.area_ft2),
            "BSPAN" => Some(&mut self.span_ft),
            "CBAR" => Some(&mut self.chord_ft),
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

    /// The aerodynamic loads at a state.
    fn loads(&self, s: &State, gust: &Wind) -> BodyLoads {
        let rel = air_relative(&self.earth, &self.wind, s, gust);
        let (v, w, h) = (rel.velocity_body_fps, rel.rates_body_rad_s, rel.altitude_ft());
        let speed = v.norm();
        let air = atmosphere::exact_at_altitude_ft(h);
        let qbar = 0.5 * air.density_slug_ft3 * speed * speed;
        // At rest in the air the rate terms' ω b / 2V are 0/0 and their loads 0, as q̄ is.
        if qbar == 0.0 {
            return BodyLoads::default();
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
            };
        }
        self.aero.evaluate(&mut values);
        let [cd, cy, cl, roll, pitch, yaw] = self.coefficients.map(|slot| slot.map_or(0.0, |i| values[i]));
        let (sa, ca) = alpha.sin_cos();
        let (sb, cb) = beta.sin_cos();
        let body_from_wind = Matrix3::new(ca * cb, -ca * sb, -sa, sb, cb, 0.0, sa * cb, -sa * sb, ca);
        let qs = qbar * self.area_ft2;
        BodyLoads { force_lbf: body_from_wind * Vector3::new(-cd, cy, -cl) * qs, moment_ft_lbf: Vector3::new(roll * self.span_ft, pitch * self.chord_ft, yaw * self.span_ft) * qs }
    }
}

/// The masses and moments of inertia a model may give: bounds far beyond any flying vehicle
/// either way (a Saturn V is 2·10⁵ slug, the check cases' sphere 0.155), so that a typo of
/// 10³⁰⁰ or 10⁻³⁰⁰ is refused rather than flown into a non-finite state.
const MASS_SLUG: (f64, f64) = (1e-6, 1e9);
const INERTIA_SLUG_FT2: (f64, f64) = (1e-12, 1e13);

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

fn inertia_of(m: &daveml::Model) -> Result<MassProperties, DataVehicleError> {
    for (ids, unit) in [(&["XMASS"][..], Unit::Slug), (&["XIXX", "XIYY", "XIZZ", "XIZX", "XIXY", "XIYZ"][..], Unit::SlugSquareFeet), (&["DXCG", "DYCG", "DZCG"][..], Unit::Feet)] {
        for slot in ids.iter().filter_map(|id| m.find(id)) {
            unit.check(&m.name, &m.variables()[slot])?;
        }
    }
    let mut v = m.values();
    m.evaluate(&mut v);
    let get = |id: &'static str| m.find(id).map(|i| v[i]).ok_or(DataVehicleError::Missing { model: m.name.clone(), what: id });
    for id in ["XIXY", "XIYZ"] {
        let p = get(id).unwrap_or(0.0);
        if p != 0.0 {
            return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: id, value: p, allowed: "0 (a vehicle with a plane of symmetry)" });
        }
    }
    // The loads are taken about the centre of mass: a model whose reference point is elsewhere
    // would need its moments moved, which the vehicle does not do.
    for id in ["DXCG", "DYCG", "DZCG"] {
        let d = get(id).unwrap_or(0.0);
        if d != 0.0 {
            return Err(DataVehicleError::OutOfRange { model: m.name.clone(), what: id, value: d, allowed: "0 (the vehicle's loads are about its centre of mass)" });
        }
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
        return Err(DataVehicleError::OutOfRange {
            model: m.name.clone(),
            what: "XIXX, XIYY, XIZZ, XIZX",
            value: p.ix_slug_ft2,
            allowed: "moments of inertia above 0 that meet the triangle inequality",
        });
    }
    Ok(p)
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

    /// The controls move nothing: the check cases' vehicles have no surfaces.
    fn try_step(&self, s: &State, _: &Controls, _: &SurfaceFaults, wind: &Wind, dt_s: f64) -> Result<State, FlightError> {
        check_range("dt_s", dt_s, 1e-6, 1.0, "s")?;
        crate::earth_frame::check_over(&self.earth, s)?;
        let f = |x: &State| rigid_body_derivative(x, &self.mass, &self.loads(x, wind), &self.earth.gravitation_ecef(&x.position_ft));
        let next = rk4_step(s, dt_s, f);
        if next.is_finite() {
            return Ok(next);
        }
        // Whose failure: loads that are not finite at a finite state are the model's (an empty
        // <piecewise/>, a coefficient of 10³⁰⁰), not the flight's.
        let loads = self.loads(s, wind);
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
mod tests {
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
        assert_eq!(e, DataVehicleError::Missing { model: "t".into(), what: "SWING" });
        let e = DataVehicle::new(model(&swing), &inertia(-1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XMASS = -1") && e.to_string().contains("1e-6 to 1e9 slug"), "{e}");
        let e = DataVehicle::new(model(&swing), &inertia(1.0, 0.3), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("XIXY = 0.3"), "{e}");
        // Was (the seventh hostile session): a mass in kg, an area in m², an airspeed in knots or
        // a CG offset flew as if in slug, ft², ft/s, or none.
        let kg = model(&(constant("XMASS", "kg", 1.0) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 2.0) + &constant("XIZZ", "slugft2", 2.5)));
        let e = DataVehicle::new(model(&swing), &kg, WGS84, MeanWind::default()).unwrap_err();
        assert!(matches!(&e, DataVehicleError::UnitsRead { id, units, .. } if id == "XMASS" && units == "kg"), "{e}");
        let e = DataVehicle::new(model(&constant("SWING", "m2", 2.0)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("SWING (line 4) is in \"m2\"") && e.to_string().contains("ft2"), "{e}");
        let knots = "<variableDef name=\"trueAirspeed\" varID=\"VRW\" units=\"kts\"><isInput/></variableDef>\n";
        let e = DataVehicle::new(model(&(swing.clone() + knots)), &inertia(1.0, 0.0), WGS84, MeanWind::default()).unwrap_err();
        assert!(matches!(&e, DataVehicleError::UnitsRead { id, .. } if id == "VRW"), "{e}");
        let cg = model(&(constant("XMASS", "slug", 1.0) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 2.0) + &constant("XIZZ", "slugft2", 2.5) + &constant("DXCG", "ft", 0.5)));
        let e = DataVehicle::new(model(&swing), &cg, WGS84, MeanWind::default()).unwrap_err();
        assert!(e.to_string().contains("DXCG = 0.5"), "{e}");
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
            let loads = v.loads(&s, &Wind::CALM);
            let qs = 0.5 * atmosphere::exact_at_altitude_ft(10_000.0).density_slug_ft3 * 500.0 * 500.0 * 2.0;
            let u = s.velocity_body_fps / 500.0;
            // Drag against the motion; lift and side force across it.
            assert!((loads.force_lbf.dot(&u) + 0.5 * qs).abs() < 1e-9 * qs, "{alpha} {beta}: {}", loads.force_lbf);
            let lift_dir = Vector3::new(alpha.sin(), 0.0, -alpha.cos());
            assert!((loads.force_lbf.dot(&lift_dir) - qs).abs() < 1e-9 * qs, "lift {}", loads.force_lbf.dot(&lift_dir));
            assert!((loads.force_lbf.norm() - qs * (0.25f64 + 1.0 + 0.0625).sqrt()).abs() < 1e-9 * qs);
        }
    }
}
