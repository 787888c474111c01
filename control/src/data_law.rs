//! A control law given as DAVE-ML (NASA's F-16 control system and autopilot, TM-2003-212145),
//! flown as a controller of the open interface: the model is the law, this is its wiring.
//!
//! Every tick the law's inputs are given, the model evaluated, and its outputs become the
//! command:
//! - **fed** from the observation, by the input's standard name (ANSI/AIAA S-119 annex A) in
//!   its own unit: `angleOfAttack`, `angleOfSideslip`, `eulerAngle_Roll/Pitch/Yaw` (deg or rad),
//!   `bodyAngularRate_Roll/Pitch/Yaw` (rad_s or deg_s), `altitudeMsl` (ft or m),
//!   `trueAirspeed` and `equivalentAirspeed` (ft_s, m_s, kt or nmi_h), `mach`, `geLatitude`
//!   and `geLongitude` (deg or rad). The equivalent airspeed is V_e = V·√(ρ/ρ₀) = √(2 q̄/ρ₀),
//!   ρ₀ = 1.225 kg/m³, US 1976 at sea level;
//! - **set**, **trimmed** or **commanded** as the scenario's `[controller.daveml]` says
//!   (`shared::scenario::DataLawSection`). A trimmed input is solved once, from the scenario's
//!   start (its first tick's observation), so that its output equals the aircraft's trim (a
//!   secant iteration per input, sweeping until every residual is below 10⁻¹⁰ of its target;
//!   the solution is checked by one more evaluation). A commanded input starts at a number or at
//!   another input's value at the start, plus its steps; a cross-track command is
//!   y(t) = ∫ V_g sin(χ_g − χ_c) dt, χ_g = atan2(V_E, V_N), V_g = |(V_N, V_E)|, χ_c the course
//!   its input commands, integrated by the trapezoid rule tick to tick (ft, right of course);
//! - its **outputs** by their standard names and `sign` (`daveml::aiaa`): the surfaces, in the
//!   open interface's senses, and `powerLeverAngle` (pct: the throttle is PWR/100) or
//!   `throttle` (frac). Every output is telemetry (`law_<id>`), and so is every command.
//!
//! Its state (the start values, each cross-track's distance and last rate, the trims) is its
//! checkpoint: a warm restart continues it to the bit.

use daveml::aiaa::{self, SurfaceVariable};
use daveml::{Model, Role, Variable};
use flight::actuators::Controls;
use simbus_controller::{Channel, CheckpointError, Command, Controller, Observation, Reader, Surfaces, Writer};
use simbus_shared::scenario::{DataLawSection, LawCommand, LawStart};

/// Sea-level density of the US 1976 standard atmosphere, slug/ft³ (1.225 kg/m³).
const RHO0_SLUG_FT3: f64 = 1.225 * flight::units::SLUG_FT3_PER_KG_M3;
/// The checkpoint's layout tag.
const LAYOUT: u64 = u64::from_le_bytes(*b"dml-v001");

/// Why a law cannot fly as wired.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataLawError {
    #[error("{model}: input {input} (line {line}) is given nothing: it is no input the controller feeds (by its standard name), and controller.daveml neither sets, trims nor commands it")]
    Unwired { model: String, input: String, line: u32 },
    #[error("controller.daveml.{key}: {model} has no input or constant {id} (its inputs: {inputs})")]
    NoSuchInput { model: String, key: String, id: String, inputs: String },
    #[error("controller.daveml.{key}: {model} has no output {id} (its outputs: {outputs})")]
    NoSuchOutput { model: String, key: String, id: String, outputs: String },
    #[error("controller.daveml.{key}: {id} is fed from the observation (as {name}); give an input the controller does not feed")]
    Fed { key: String, id: String, name: &'static str },
    #[error("{model}: {id} (line {line}) is in {units:?}; the controller gives it in {allowed}")]
    Units { model: String, id: String, line: u32, units: String, allowed: &'static str },
    #[error("{model}: output {id} (line {line}): {why}")]
    Output { model: String, id: String, line: u32, why: String },
    #[error("{model}: no output the controller can fly (a surface by its standard name, powerLeverAngle or throttle)")]
    NoOutputs { model: String },
    #[error("controller.daveml.trim: the aircraft is not trimmed (start.trim = true): there is no trim to solve {input} for")]
    NoTrim { input: String },
    #[error("controller.daveml.trim.{input}: output {output}: not one to trim it for (a surface or the throttle, each for one input)")]
    TrimOutput { input: String, output: String },
    #[error("controller.daveml.trim.{input}: no value of it makes {output} = {target} (after {iterations} sweeps the residual is {residual:e})")]
    TrimUnsolved { input: String, output: String, target: f64, iterations: usize, residual: f64 },
    #[error("controller.daveml.command.{input}.{key}: {id} is {what}")]
    CommandInput { input: String, key: &'static str, id: String, what: &'static str },
}

/// A signal of the observation, in the interface's units (rad, rad/s, ft, ft/s).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Signal {
    Alpha,
    Beta,
    Roll,
    Pitch,
    Yaw,
    P,
    Q,
    R,
    Altitude,
    TrueAirspeed,
    EquivalentAirspeed,
    Mach,
    Latitude,
    Longitude,
}

/// What a unit is measured in.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Angle,
    Rate,
    Length,
    Speed,
    None,
}

/// Each fed input's standard name, signal and kind of unit.
const FEEDS: [(&str, Signal, Kind); 14] = [
    ("angleOfAttack", Signal::Alpha, Kind::Angle),
    ("angleOfSideslip", Signal::Beta, Kind::Angle),
    ("eulerAngle_Roll", Signal::Roll, Kind::Angle),
    ("eulerAngle_Pitch", Signal::Pitch, Kind::Angle),
    ("eulerAngle_Yaw", Signal::Yaw, Kind::Angle),
    ("bodyAngularRate_Roll", Signal::P, Kind::Rate),
    ("bodyAngularRate_Pitch", Signal::Q, Kind::Rate),
    ("bodyAngularRate_Yaw", Signal::R, Kind::Rate),
    ("altitudeMsl", Signal::Altitude, Kind::Length),
    ("trueAirspeed", Signal::TrueAirspeed, Kind::Speed),
    ("equivalentAirspeed", Signal::EquivalentAirspeed, Kind::Speed),
    ("mach", Signal::Mach, Kind::None),
    ("geLatitude", Signal::Latitude, Kind::Angle),
    ("geLongitude", Signal::Longitude, Kind::Angle),
];

impl Signal {
    fn of(self, o: &Observation) -> f64 {
        match self {
            Signal::Alpha => o.alpha_rad,
            Signal::Beta => o.beta_rad,
            Signal::Roll => o.phi_rad,
            Signal::Pitch => o.theta_rad,
            Signal::Yaw => o.psi_rad,
            Signal::P => o.p_rad_s,
            Signal::Q => o.q_rad_s,
            Signal::R => o.r_rad_s,
            Signal::Altitude => o.altitude_ft,
            Signal::TrueAirspeed => o.velocity_fps,
            Signal::EquivalentAirspeed => (2.0 * o.qbar_psf / RHO0_SLUG_FT3).sqrt(),
            Signal::Mach => o.mach,
            Signal::Latitude => o.latitude_rad,
            Signal::Longitude => o.longitude_rad,
        }
    }
}

/// How a value in the interface's unit of `kind` becomes one in `units`: None when the unit is
/// not one of the kind's.
fn conversion(kind: Kind, units: &str) -> Option<Convert> {
    Some(match (kind, units) {
        (Kind::Angle, "deg") => f64::to_degrees,
        (Kind::Angle, "rad") => |x| x,
        (Kind::Rate, "rad_s" | "rad/s" | "rps") => |x| x,
        (Kind::Rate, "deg_s" | "deg/s" | "dps") => f64::to_degrees,
        (Kind::Length, "ft") => |x| x,
        (Kind::Length, "m") => |x| x * flight::units::M_PER_FT,
        (Kind::Speed, "ft_s" | "ft/s" | "fps") => |x| x,
        (Kind::Speed, "m_s" | "m/s") => |x| x * flight::units::M_PER_FT,
        (Kind::Speed, "kt" | "kts" | "nmi_h" | "knots") => |x| x / flight::units::FPS_PER_KT,
        (Kind::None, "" | "nd" | "none") => |x| x,
        _ => return None,
    })
}

fn allowed(kind: Kind) -> &'static str {
    match kind {
        Kind::Angle => "deg or rad",
        Kind::Rate => "rad_s or deg_s",
        Kind::Length => "ft or m",
        Kind::Speed => "ft_s, m_s, kt or nmi_h",
        Kind::None => "nd",
    }
}

/// What an output commands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Use {
    Surface(SurfaceVariable),
    /// The throttle (0 to 1) is the output times this.
    Throttle(f64),
}

impl Use {
    /// The output's value that commands the trim's control.
    fn target(self, t: &Controls) -> f64 {
        match self {
            Use::Surface(s) => s.from_reader_rad([t.elevator_rad, t.aileron_rad, t.rudder_rad][s.channel as usize]),
            Use::Throttle(per) => t.throttle / per,
        }
    }
}

/// A unit conversion: a value in the interface's unit to the model's.
type Convert = fn(f64) -> f64;

/// A commanded input, resolved.
#[derive(Debug, Clone)]
struct Commanded {
    slot: usize,
    spec: LawCommand,
    /// The input whose start value it starts at.
    from: Option<usize>,
    /// The commanded input whose value is its course, and how to read it in radians.
    course: Option<(usize, Convert)>,
}

/// What changes as the law flies: its checkpoint.
#[derive(Debug, Clone, PartialEq)]
struct LawState {
    /// Each commanded input's start value.
    starts: Vec<f64>,
    /// Each command's cross-track distance (ft) and rate at the last tick (ft/s).
    cross: Vec<(f64, f64)>,
    /// The time of the last tick flown, NaN before the first.
    last_t_s: f64,
    /// Each trimmed input's solved value.
    trims: Vec<f64>,
}

/// A DAVE-ML control law as a controller.
#[derive(Debug, Clone)]
pub struct DataLaw {
    name: String,
    model: Model,
    /// The model's values with `set` applied: each tick starts from them.
    base: Vec<f64>,
    /// Each fed input, the signal it is fed and how, by its standard name.
    fed: Vec<(usize, Signal, Convert, &'static str)>,
    commanded: Vec<Commanded>,
    trimmed: Vec<usize>,
    outputs: Vec<(usize, Use)>,
    channels: Vec<(usize, Channel)>,
    state: LawState,
    fresh: LawState,
}

impl DataLaw {
    /// The law `model` wired as `spec` says, its trims solved to `trim` (the aircraft's, when it
    /// is trimmed) from `first`, the observation of the scenario's first tick.
    pub fn new(model: Model, spec: &DataLawSection, trim: Option<&Controls>, first: &Observation) -> Result<Self, DataLawError> {
        let name_of = |v: &Variable| v.id.clone();
        let m = model.name.clone();
        let inputs: Vec<usize> = model.variables().iter().enumerate().filter(|(_, v)| v.role == Role::Input).map(|(i, _)| i).collect();
        let list = |slots: &mut dyn Iterator<Item = usize>| slots.map(|i| name_of(model.variable(i))).collect::<Vec<_>>().join(", ");
        // What a key may give: an input, or a constant of the law's (its design point, set to the
        // aircraft's own trim); never a computed variable.
        let input = |key: &str, id: &str| -> Result<usize, DataLawError> {
            model.find(id).filter(|&s| inputs.contains(&s) || model.variable(s).role == Role::Constant).ok_or_else(|| DataLawError::NoSuchInput {
                model: m.clone(),
                key: key.into(),
                id: id.into(),
                inputs: list(&mut inputs.iter().copied()),
            })
        };
        // Fed: every input of a standard name the observation gives.
        let mut fed = Vec::new();
        for &slot in &inputs {
            let v = model.variable(slot);
            if let Some(&(name, signal, kind)) = FEEDS.iter().find(|(name, ..)| v.name == *name || v.id == *name) {
                let convert = conversion(kind, &v.units).ok_or_else(|| DataLawError::Units { model: m.clone(), id: v.id.clone(), line: v.line, units: v.units.clone(), allowed: allowed(kind) })?;
                fed.push((slot, signal, convert, name));
            }
        }
        let fed_as = |slot: usize| fed.iter().find(|(s, ..)| *s == slot).map(|f| f.3);
        let not_fed = |key: String, slot: usize| match fed_as(slot) {
            Some(name) => Err(DataLawError::Fed { key, id: model.variable(slot).id.clone(), name }),
            None => Ok(slot),
        };
        let mut base = model.values();
        let mut wired: Vec<usize> = fed.iter().map(|(s, ..)| *s).collect();
        for (id, v) in &spec.set {
            let slot = not_fed(format!("set.{id}"), input(&format!("set.{id}"), id)?)?;
            base[slot] = *v;
            wired.push(slot);
        }
        let mut trim_base = base.clone();
        for (id, v) in &spec.trim_set {
            let slot = not_fed(format!("trim_set.{id}"), input(&format!("trim_set.{id}"), id)?)?;
            trim_base[slot] = *v;
        }
        // Outputs: the surfaces and the throttle.
        let mut outputs = Vec::new();
        for (slot, v) in model.variables().iter().enumerate().filter(|(_, v)| v.is_output) {
            let bad = |why: String| DataLawError::Output { model: m.clone(), id: v.id.clone(), line: v.line, why };
            let surface = aiaa::surface(v).map_err(|e| match e {
                aiaa::SurfaceError::Units { allowed } => bad(format!("in {:?}; a surface is in {allowed}", v.units)),
                aiaa::SurfaceError::Sign { allowed } => bad(format!("positive {:?}; the open interface's sense is {allowed}", v.sign)),
            })?;
            let usage = match surface {
                Some(s) => Some(Use::Surface(s)),
                None if v.name == "powerLeverAngle" || v.id == "PWR" => match v.units.as_str() {
                    "pct" | "%" => Some(Use::Throttle(0.01)),
                    "frac" | "nd" | "" => Some(Use::Throttle(1.0)),
                    u => return Err(bad(format!("in {u:?}; a power lever is in pct or frac"))),
                },
                None if v.name == "throttle" => Some(Use::Throttle(1.0)),
                None => None,
            };
            if let Some(u) = usage {
                outputs.push((slot, u));
            }
        }
        if outputs.is_empty() {
            return Err(DataLawError::NoOutputs { model: m });
        }
        // Commands: the starts first (a course may be one), then the cross-tracks.
        let mut commanded = Vec::new();
        for (id, c) in &spec.command {
            let key = format!("command.{id}");
            let slot = not_fed(key.clone(), input(&key, id)?)?;
            wired.push(slot);
            commanded.push(Commanded { slot, spec: c.clone(), from: None, course: None });
        }
        commanded.sort_by_key(|c| c.spec.cross_track_of.is_some());
        let commanded_slots: Vec<usize> = commanded.iter().map(|c| c.slot).collect();
        let course_slots: Vec<usize> = commanded.iter().filter(|c| c.spec.cross_track_of.is_none()).map(|c| c.slot).collect();
        for c in &mut commanded {
            let id = model.variable(c.slot).id.clone();
            let refused = |key: &'static str, other: &str, what: &'static str| DataLawError::CommandInput { input: id.clone(), key, id: other.into(), what };
            if let Some(LawStart::Input(from)) = &c.spec.start {
                let slot = input(&format!("command.{id}.start"), from)?;
                if commanded_slots.contains(&slot) || spec.trim.keys().any(|t| model.find(t) == Some(slot)) {
                    return Err(refused("start", from, "commanded or trimmed itself: start at an input that is fed or set"));
                }
                c.from = Some(slot);
            }
            if let Some(course) = &c.spec.cross_track_of {
                let slot = input(&format!("command.{id}.cross_track_of"), course)?;
                if !course_slots.contains(&slot) {
                    return Err(refused("cross_track_of", course, "not a command that starts at a value: the course is one of the law's commanded inputs"));
                }
                let v = model.variable(slot);
                let to_rad: Convert = match v.units.as_str() {
                    "deg" => f64::to_radians,
                    "rad" => |x| x,
                    _ => return Err(DataLawError::Units { model: m.clone(), id: v.id.clone(), line: v.line, units: v.units.clone(), allowed: "deg or rad (a course)" }),
                };
                c.course = Some((slot, to_rad));
            }
        }
        // Trims: an input each, an output each.
        let mut trimmed = Vec::new();
        let mut targets = Vec::new();
        for (id, out) in &spec.trim {
            let slot = not_fed(format!("trim.{id}"), input(&format!("trim.{id}"), id)?)?;
            let Some(trim) = trim else { return Err(DataLawError::NoTrim { input: id.clone() }) };
            let o = model.find(out).filter(|s| model.variable(*s).is_output).ok_or_else(|| DataLawError::NoSuchOutput {
                model: m.clone(),
                key: format!("trim.{id}"),
                id: out.clone(),
                outputs: model.outputs().map(|v| v.id.clone()).collect::<Vec<_>>().join(", "),
            })?;
            let u = outputs.iter().find(|(s, _)| *s == o).map(|(_, u)| *u).ok_or_else(|| DataLawError::TrimOutput { input: id.clone(), output: out.clone() })?;
            // One output, one trim: two inputs solved for one output leave another untrimmed.
            if targets.iter().any(|(t, _)| *t == o) {
                return Err(DataLawError::TrimOutput { input: id.clone(), output: format!("{out}, which another input is trimmed for already (one output trims one input)") });
            }
            trimmed.push(slot);
            targets.push((o, u.target(trim)));
            wired.push(slot);
        }
        if let Some(&slot) = inputs.iter().find(|s| !wired.contains(s)) {
            let v = model.variable(slot);
            return Err(DataLawError::Unwired { model: m, input: v.id.clone(), line: v.line });
        }
        let channels = outputs
            .iter()
            .map(|(s, _)| *s)
            .chain(commanded.iter().map(|c| c.slot))
            .map(|s| (s, model.variable(s)))
            .map(|(s, v)| (s, Channel::new(&telemetry_name(&v.id), &v.units.chars().take(simbus_shared::interface::MAX_UNIT_BYTES).collect::<String>())))
            .collect::<Vec<_>>();
        let mut law = Self {
            name: controller_name(&model.name),
            model,
            base,
            fed,
            commanded,
            trimmed,
            outputs,
            channels: dedup(channels),
            state: LawState { starts: Vec::new(), cross: Vec::new(), last_t_s: f64::NAN, trims: Vec::new() },
            fresh: LawState { starts: Vec::new(), cross: Vec::new(), last_t_s: f64::NAN, trims: Vec::new() },
        };
        // The start values, from the first tick with the law's own values.
        let mut v = law.base.clone();
        law.feed(&mut v, first);
        let starts: Vec<f64> = law
            .commanded
            .iter()
            .map(|c| match (&c.spec.start, c.from) {
                (Some(LawStart::Value(x)), _) => *x,
                (_, Some(from)) => v[from],
                _ => 0.0,
            })
            .collect();
        let cross = vec![(0.0, 0.0); law.commanded.len()];
        let trims = law.solve_trims(trim_base, &targets, first, &starts, spec)?;
        law.fresh = LawState { starts, cross, last_t_s: f64::NAN, trims };
        law.state = law.fresh.clone();
        Ok(law)
    }

    fn feed(&self, v: &mut [f64], o: &Observation) {
        for (slot, signal, convert, _) in &self.fed {
            v[*slot] = convert(signal.of(o));
        }
    }

    /// Each trimmed input, solved by secant sweeps so that its output equals its target, the
    /// commands at their first-tick values.
    fn solve_trims(&self, trim_base: Vec<f64>, targets: &[(usize, f64)], first: &Observation, starts: &[f64], spec: &DataLawSection) -> Result<Vec<f64>, DataLawError> {
        let mut x: Vec<f64> = self.trimmed.iter().map(|&s| trim_base[s]).map(|v| if v.is_finite() { v } else { 0.0 }).collect();
        let mut v0 = trim_base;
        self.feed(&mut v0, first);
        for (c, start) in self.commanded.iter().zip(starts) {
            v0[c.slot] = start + c.spec.stepped_by(first.t_s);
        }
        let residual = |x: &[f64], i: usize| {
            let mut v = v0.clone();
            for (slot, value) in self.trimmed.iter().zip(x) {
                v[*slot] = *value;
            }
            self.model.evaluate(&mut v);
            v[targets[i].0] - targets[i].1
        };
        let tolerance = |i: usize| 1e-10 * targets[i].1.abs().max(1.0);
        const SWEEPS: usize = 20;
        for _ in 0..SWEEPS {
            for i in 0..x.len() {
                let (mut a, mut fa) = (x[i], residual(&x, i));
                let mut b = a + 1e-3 * a.abs().max(1.0);
                for _ in 0..50 {
                    if fa.abs() <= tolerance(i) {
                        break;
                    }
                    x[i] = b;
                    let fb = residual(&x, i);
                    if fb == fa {
                        break;
                    }
                    let next = b - fb * (b - a) / (fb - fa);
                    (a, fa, b) = (b, fb, next);
                }
                x[i] = a;
            }
            if (0..x.len()).all(|i| residual(&x, i).abs() <= tolerance(i)) {
                return Ok(x);
            }
        }
        // The worst residual, a NaN (an output the model cannot compute there) worst of all.
        let worst = |r: f64| if r.is_nan() { f64::INFINITY } else { r.abs() };
        let (i, r) = (0..x.len()).map(|i| (i, residual(&x, i))).fold((0usize, 0.0f64), |best, (i, r)| if worst(r) > worst(best.1) { (i, r) } else { best });
        let input = spec.trim.keys().nth(i).cloned().unwrap_or_default();
        Err(DataLawError::TrimUnsolved { output: spec.trim.get(&input).cloned().unwrap_or_default(), input, target: targets[i].1, iterations: SWEEPS, residual: r })
    }
}

/// A telemetry name of an id: `law_` and the id in lower case, other bytes as `_`.
fn telemetry_name(id: &str) -> String {
    let body: String = id.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
    format!("law_{body}").chars().take(simbus_shared::interface::MAX_NAME_BYTES).collect()
}

/// Two ids that read alike (`El`, `el`) are told apart by their order.
fn dedup(channels: Vec<(usize, Channel)>) -> Vec<(usize, Channel)> {
    let mut seen: Vec<String> = Vec::new();
    channels
        .into_iter()
        .map(|(s, mut c)| {
            if seen.contains(&c.name) {
                let n = format!("_{}", seen.len());
                c.name = c.name.chars().take(simbus_shared::interface::MAX_NAME_BYTES - n.len()).collect::<String>() + &n;
            }
            seen.push(c.name.clone());
            (s, c)
        })
        .collect()
}

/// The controller's name of a model's: its words in lower case joined by `-`, at most 31 bytes.
fn controller_name(model: &str) -> String {
    let words: Vec<String> = model.split(|c: char| !c.is_ascii_alphanumeric()).filter(|w| !w.is_empty()).map(str::to_ascii_lowercase).collect();
    let mut name = words.join("-");
    if !name.starts_with(|c: char| c.is_ascii_lowercase()) {
        name = format!("law-{name}");
    }
    name.truncate(simbus_shared::interface::MAX_NAME_BYTES);
    name.trim_end_matches('-').to_owned()
}

impl Controller for DataLaw {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn telemetry(&self) -> Vec<Channel> {
        self.channels.iter().map(|(_, c)| c.clone()).collect()
    }

    fn step(&mut self, o: &Observation, telemetry: &mut [f64]) -> Command {
        let mut v = self.base.clone();
        self.feed(&mut v, o);
        for (slot, x) in self.trimmed.iter().zip(&self.state.trims) {
            v[*slot] = *x;
        }
        let dt = o.t_s - self.state.last_t_s;
        for (i, c) in self.commanded.iter().enumerate() {
            v[c.slot] = match c.course {
                None => self.state.starts[i],
                Some((course, to_rad)) => {
                    let chi_ground = o.velocity_east_fps.atan2(o.velocity_north_fps);
                    let rate = o.velocity_north_fps.hypot(o.velocity_east_fps) * (chi_ground - to_rad(v[course])).sin();
                    let (y, last) = &mut self.state.cross[i];
                    if dt > 0.0 {
                        *y += 0.5 * dt * (*last + rate);
                    }
                    *last = rate;
                    *y
                }
            } + c.spec.stepped_by(o.t_s);
        }
        self.state.last_t_s = o.t_s;
        self.model.evaluate(&mut v);
        let (mut surfaces, mut throttle) = ([0.0; 3], 0.0);
        for (slot, u) in &self.outputs {
            match u {
                Use::Surface(s) => surfaces[s.channel as usize] = s.to_reader_rad(v[*slot]),
                Use::Throttle(per) => throttle = v[*slot] * per,
            }
        }
        for (t, (slot, _)) in telemetry.iter_mut().zip(&self.channels) {
            *t = v[*slot];
        }
        Command { surfaces: Surfaces::Channels { elevator_rad: surfaces[0], aileron_rad: surfaces[1], rudder_rad: surfaces[2] }, throttle, speed_brake: 0.0 }
    }

    fn save(&self, out: &mut Writer) -> Result<(), CheckpointError> {
        out.u64(LAYOUT)?;
        let s = &self.state;
        out.u64(s.starts.len() as u64)?;
        out.f64s(&s.starts)?;
        for (y, rate) in &s.cross {
            out.f64(*y)?;
            out.f64(*rate)?;
        }
        out.f64(s.last_t_s)?;
        out.u64(s.trims.len() as u64)?;
        out.f64s(&s.trims)
    }

    fn restore(&mut self, bytes: &mut Reader) -> Result<(), CheckpointError> {
        if bytes.u64()? != LAYOUT {
            return Err(CheckpointError::Invalid { at: 0, what: "a DAVE-ML law's checkpoint layout (dml-v001)" });
        }
        let mut s = self.fresh.clone();
        if bytes.u64()? != s.starts.len() as u64 {
            return Err(CheckpointError::Invalid { at: 8, what: "the count of this law's commands" });
        }
        bytes.f64s(&mut s.starts)?;
        for c in &mut s.cross {
            *c = (bytes.f64()?, bytes.f64()?);
        }
        s.last_t_s = bytes.f64()?;
        if bytes.u64()? != s.trims.len() as u64 {
            return Err(CheckpointError::Invalid { at: 0, what: "the count of this law's trims" });
        }
        bytes.f64s(&mut s.trims)?;
        self.state = s;
        Ok(())
    }
}

/// The controller of a DAVE-ML aircraft: its law when the scenario gives one, else its trim
/// held when it is trimmed, else nothing moved. One decision for the launcher's process and the
/// controller process alike; `first` is the scenario's first tick's observation.
pub fn data_controller(law: Option<(Box<Model>, &DataLawSection)>, trim: Option<&Controls>, first: &Observation) -> Result<Box<dyn Controller>, DataLawError> {
    use simbus_controller::nothing::{Held, Nothing};
    Ok(match (law, trim) {
        (Some((model, spec)), trim) => Box::new(DataLaw::new(*model, spec, trim, first)?),
        (None, Some(c)) => {
            Box::new(Held(Command { surfaces: Surfaces::Channels { aileron_rad: c.aileron_rad, elevator_rad: c.elevator_rad, rudder_rad: c.rudder_rad }, throttle: c.throttle, speed_brake: 0.0 }))
        }
        (None, None) => Box::new(Nothing),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn law() -> Model {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/nesc/f16/F16_control.dml");
        daveml::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
    }

    /// The scenario's section as a scenario reads it.
    fn spec(toml: &str) -> DataLawSection {
        let text = format!("law = \"x.dml\"\n{toml}");
        let full = format!(
            "name = \"t\"\nduration_s = 10.0\ndt_s = 0.01\n[aircraft.daveml]\naero = \"a\"\ninertia = \"i\"\n[start]\nlatitude_deg = 0.0\nlongitude_deg = 0.0\naltitude_ft = 10000.0\ntrim = true\n[controller.daveml]\n{text}"
        );
        simbus_shared::scenario::Scenario::parse(&full, Path::new("t.toml")).unwrap().controller.daveml.unwrap()
    }

    const WIRED: &str = "set = { throttle = 0.0, longStk = 0.0, latStk = 0.0, pedal = 0.0, sasOn = 0.0, apOn = 0.0, latOffset = 0.0 }\ntrim = { throttleTrim = \"PWR\", longStkTrim = \"el\" }\n[controller.daveml.command]\naltCmd = { start = \"altMsl\" }\nkeasCmd = { start = \"Vequiv\" }\nbaseChiCmd = { start = \"psi\" }\n";

    fn first() -> Observation {
        Observation { alpha_rad: 0.046, theta_rad: 0.046, velocity_fps: 565.7, altitude_ft: 10_013.0, qbar_psf: 280.8, psi_rad: 0.785, mach: 0.525, ..Observation::default() }
    }

    /// With the augmentation off the law is the mixer: el = −25·longStkTrim, PWR = 100·throttle;
    /// the trims solved make the outputs the aircraft's trim, in the open interface's senses.
    #[test]
    fn the_trims_are_solved_so_that_the_outputs_are_the_aircrafts_trim() {
        let trim = Controls { elevator_rad: (-3.232758f64).to_radians(), throttle: 0.1387382, ..Controls::default() };
        let mut l = DataLaw::new(law(), &spec(WIRED), Some(&trim), &first()).unwrap();
        let mut t = vec![0.0; l.telemetry().len()];
        let c = l.step(&first(), &mut t);
        let Surfaces::Channels { elevator_rad, .. } = c.surfaces else { panic!("channels") };
        assert!((elevator_rad - trim.elevator_rad).abs() < 1e-12 && (c.throttle - trim.throttle).abs() < 1e-12, "{c:?}");
        assert!((l.state.trims[0] - 0.1387382).abs() < 1e-12 || (l.state.trims[1] - 0.1387382).abs() < 1e-12, "{:?}", l.state.trims);
        assert_eq!(l.name(), "f-16-simple-control-system");
        assert!(l.telemetry().iter().any(|c| c.name == "law_el" && c.unit == "deg"));
    }

    /// The section itself is checked where the scenario is read: one source for an input, steps
    /// in time order within the run, a start or a course.
    #[test]
    fn a_law_section_is_checked_with_its_scenario() {
        let refused = |section: &str| {
            let full = format!("name = \"t\"\nduration_s = 10.0\ndt_s = 0.01\n[aircraft.daveml]\naero = \"a\"\ninertia = \"i\"\n[start]\nlatitude_deg = 0.0\nlongitude_deg = 0.0\naltitude_ft = 10000.0\n[controller.daveml]\nlaw = \"x.dml\"\n{section}");
            simbus_shared::scenario::Scenario::parse(&full, Path::new("t.toml")).unwrap_err().to_string()
        };
        assert!(refused("set = { altCmd = 1.0 }\n[controller.daveml.command]\naltCmd = { start = 1.0 }\n").contains("has one source"));
        let e = refused("[controller.daveml.command]\naltCmd = { start = 1.0, steps = [{ t_s = 5.0, by = 1.0 }, { t_s = 4.0, by = 1.0 }] }\n");
        assert!(e.contains("steps[1].t_s") && e.contains("time order"), "{e}");
        assert!(refused("[controller.daveml.command]\naltCmd = { start = 1.0, steps = [{ t_s = 11.0, by = 1.0 }] }\n").contains("within the run"));
        assert!(refused("[controller.daveml.command]\naltCmd = { steps = [] }\n").contains("one of start"));
        assert!(refused("set = { x = nan }\n").contains("controller.daveml.set.x"));
    }

    #[test]
    fn a_law_wired_wrong_is_refused_naming_the_input_and_the_key() {
        let trim = Controls::default();
        let e = DataLaw::new(law(), &spec(&WIRED.replace("latOffset = 0.0 ", "")), Some(&trim), &first()).unwrap_err().to_string();
        assert!(e.contains("input latOffset") && e.contains("is given nothing"), "{e}");
        let e = DataLaw::new(law(), &spec(&WIRED.replace("pedal = 0.0,", "pedal = 0.0, alpha = 1.0,")), Some(&trim), &first()).unwrap_err().to_string();
        assert!(e.contains("controller.daveml.set.alpha") && e.contains("fed from the observation"), "{e}");
        let e = DataLaw::new(law(), &spec(&WIRED.replace("pedal = 0.0,", "pedal = 0.0, nope = 1.0,")), Some(&trim), &first()).unwrap_err().to_string();
        assert!(e.contains("set.nope") && e.contains("no input or constant nope"), "{e}");
        let e = DataLaw::new(law(), &spec(WIRED), None, &first()).unwrap_err().to_string();
        assert!(e.contains("not trimmed"), "{e}");
        // Was (the sixteenth session): two inputs trimmed for one output, the other untrimmed.
        let e = DataLaw::new(law(), &spec(&WIRED.replace("throttleTrim = \"PWR\"", "throttleTrim = \"el\"")), Some(&trim), &first()).unwrap_err().to_string();
        assert!(e.contains("one output trims one input"), "{e}");
        let e = DataLaw::new(
            law(),
            &spec(&WIRED.replace("latOffset = 0.0 ", "").replace("[controller.daveml.command]\n", "[controller.daveml.command]\nlatOffset = { cross_track_of = \"altMsl\" }\n")),
            Some(&trim),
            &first(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("cross_track_of") && e.contains("the course is one of the law's commanded inputs"), "{e}");
    }

    /// A warm restart continues the law exactly: its checkpoint holds the cross-track distance.
    #[test]
    fn a_restored_law_continues_to_the_bit() {
        let trim = Controls::default();
        let wired = WIRED.replace("latOffset = 0.0 ", "").replace("[controller.daveml.command]\n", "[controller.daveml.command]\nlatOffset = { cross_track_of = \"baseChiCmd\" }\n");
        let mut a = DataLaw::new(law(), &spec(&wired), Some(&trim), &first()).unwrap();
        let mut b = a.clone();
        let mut t = vec![0.0; a.telemetry().len()];
        let at = |k: u64| Observation { tick: k, t_s: k as f64 * 0.01, velocity_north_fps: 400.0, velocity_east_fps: 410.0 + k as f64, ..first() };
        for k in 0..50 {
            a.step(&at(k), &mut t);
        }
        let mut w = Writer::new();
        a.save(&mut w).unwrap();
        b.restore(&mut Reader::new(w.bytes())).unwrap();
        let (ca, cb) = (a.step(&at(50), &mut t), b.step(&at(50), &mut t));
        assert_eq!(format!("{ca:?}"), format!("{cb:?}"));
        assert!(a.state.cross.last().unwrap().0 > 0.0, "flying right of the course: {:?}", a.state.cross);
        let mut other = Writer::new();
        other.u64(7).unwrap();
        assert!(b.restore(&mut Reader::new(other.bytes())).is_err());
    }
}
