//! The aircraft a scenario describes, where it starts, and the steps of a tick: the air, the
//! measurements, the divergence check, the applied command and the integration.

use crate::command::{Command, CommandProfile};
use crate::faults::{Injector, Signals};
use anyhow::{Context, Result};
use flight::actuators::{ActuatorConfig, Controls, Limits, LEFT, RIGHT, RUDDER};
use flight::airdata::FlightData;
use flight::mass::{MassModel, MassProperties};
use flight::state::State;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::turbulence::{self, DiscreteGust, Disturbance, Dryden, DrydenConfig, Exceedance, Intensity};
use flight::x15_earth::FlownEarth;
use flight::{Vehicle, Wind, X15Config, X15};
use simbus_controller::Observation;
use simbus_shared::scenario::{Divergence, Excursion, GustAxis, LimitSet, Loss, Scenario};
use simbus_shared::trajectory::{command, earth, PlantSample};
use std::path::Path;

/// The surface limits of a scenario's (or a tool's) limit set.
pub fn limits(set: LimitSet) -> Limits {
    match set {
        LimitSet::Paper => Limits::paper(),
        LimitSet::Aircraft => Limits::aircraft(),
    }
}

/// The X-15 of a given weight (constant mass) and limit set: what the plant flies and what the
/// controller's schedule is designed on.
pub fn model(weight_lb: f64, limit_set: LimitSet) -> Result<X15> {
    let mass = MassProperties::x15_checked(weight_lb)?;
    Ok(X15::new(X15Config { mass: MassModel::Constant(mass), actuators: ActuatorConfig { limits: limits(limit_set), ..ActuatorConfig::default() }, ..X15Config::default() }))
}

/// The plant as the scenario configures it: over its design sphere, or over the Earth its
/// `[earth]` names from where its `[start]` says (latitude 0, longitude 0, heading north when
/// it says nothing).
pub fn plant_model(s: &Scenario) -> Result<X15> {
    let mut m = model(s.aircraft.weight_lb, s.aircraft.limits)?;
    m.config.earth = s.earth.map(|e| {
        let d = f64::to_radians;
        let (latitude_deg, longitude_deg, heading_deg) = s.start.map_or((0.0, 0.0, 0.0), |st| (st.latitude_deg, st.longitude_deg, st.heading_deg));
        FlownEarth { model: crate::airframe::earth_model(e.model), latitude_rad: d(latitude_deg), longitude_rad: d(longitude_deg), heading_rad: d(heading_deg) }
    });
    Ok(m)
}

/// The air's motion the scenario asks for: its Dryden turbulence (started from the field's
/// stationary distribution at the first waypoint's altitude, its scales the vehicle's span)
/// and its discrete gusts.
pub fn disturbance(s: &Scenario, span_ft: f64) -> Disturbance {
    let dryden = s.turbulence.as_ref().map(|t| {
        let intensity = match (t.sigma_fps, t.exceedance) {
            (Some(sigma), _) => Intensity::Sigma(sigma.components()),
            (None, Some(level)) => {
                Intensity::Exceedance { level: Exceedance::of(level.probability()).expect("validated: a curve of the chart"), wind_20ft_fps: t.wind_20ft_kt.map(|kt| kt * flight::units::FPS_PER_KT) }
            }
            (None, None) => unreachable!("validated: one of sigma_fps and exceedance"),
        };
        let config = DrydenConfig { intensity, seed: t.seed, span_ft, start_s: t.start_s, end_s: t.end_s };
        Dryden::new(config, s.command.waypoints[0].altitude_ft)
    });
    let gusts = s
        .gusts
        .iter()
        .map(|g| DiscreteGust {
            start_s: g.start_s,
            axis: match g.axis {
                GustAxis::U => turbulence::Axis::U,
                GustAxis::V => turbulence::Axis::V,
                GustAxis::W => turbulence::Axis::W,
            },
            amplitude_fps: g.amplitude_fps,
            length_ft: g.length_ft,
            hold_ft: g.hold_ft,
        })
        .collect();
    Disturbance::new(dryden, gusts)
}

/// The measured signals as the controller takes them: α, β (rad), p, q, r (rad/s), V (ft/s),
/// h (ft), air data relative to the moving air.
fn signals(f: &FlightData, s: &State) -> Signals {
    let w = s.rates_body_rad_s;
    [f.alpha_rad, f.beta_rad, w.x, w.y, w.z, f.velocity_fps, f.altitude_ft]
}

/// The measured signals as a trajectory row shows them (degrees, deg/s, ft/s, ft).
fn shown(seen: &Signals) -> [f64; 7] {
    let d = f64::to_degrees;
    [d(seen[0]), d(seen[1]), d(seen[2]), d(seen[3]), d(seen[4]), seen[5], seen[6]]
}

/// The wind as a trajectory row shows it: u, v, w (ft/s), p, q, r (deg/s).
fn gust_sample(w: &Wind) -> [f64; 6] {
    let (v, r) = (w.velocity_body_fps, w.rates_body_rad_s);
    [v.x, v.y, v.z, r.x.to_degrees(), r.y.to_degrees(), r.z.to_degrees()]
}

/// The open interface's observation of a tick. Sensor faults act on α β p q r V h (as for the
/// paper's controller); the attitude, flight path, Mach and q̄ are the air data's.
fn observation(tick: u64, t_s: f64, dt_s: f64, m: &Signals, f: &FlightData, cmd: &Command, rate: (f64, f64)) -> Observation {
    Observation {
        tick,
        t_s,
        dt_s,
        alpha_rad: m[0],
        beta_rad: m[1],
        p_rad_s: m[2],
        q_rad_s: m[3],
        r_rad_s: m[4],
        velocity_fps: m[5],
        altitude_ft: m[6],
        phi_rad: f.roll_rad,
        theta_rad: f.pitch_rad,
        psi_rad: f.heading_rad,
        flight_path_rad: f.flight_path_rad,
        mach: f.mach,
        qbar_psf: f.qbar_psf,
        velocity_cmd_fps: cmd.velocity_fps,
        altitude_cmd_ft: cmd.altitude_ft,
        velocity_cmd_rate_fps2: rate.0,
        altitude_cmd_rate_fps: rate.1,
        ..Observation::default()
    }
}

/// The plant's part of a trajectory row.
fn plant_sample(tick: u64, t_s: f64, f: &FlightData, s: &State, cmd: &Command) -> PlantSample {
    let d = f64::to_degrees;
    let w = s.rates_body_rad_s;
    PlantSample {
        tick,
        t_s,
        velocity_fps: f.velocity_fps,
        altitude_ft: f.altitude_ft,
        velocity_cmd_fps: cmd.velocity_fps,
        altitude_cmd_ft: cmd.altitude_ft,
        mach: f.mach,
        qbar_psf: f.qbar_psf,
        alpha_deg: d(f.alpha_rad),
        beta_deg: d(f.beta_rad),
        p_dps: d(w.x),
        q_dps: d(w.y),
        r_dps: d(w.z),
        theta_deg: d(f.pitch_rad),
        phi_deg: d(f.roll_rad),
        left_deg: d(s.surfaces_rad[LEFT]),
        right_deg: d(s.surfaces_rad[RIGHT]),
        rudder_deg: d(s.surfaces_rad[RUDDER]),
        ..Default::default()
    }
}

/// Where the vehicle is over its Earth and the air there, as a trajectory row shows it
/// ([`simbus_shared::trajectory::EARTH_COLUMNS`]).
fn earth_sample(model: &dyn Vehicle, s: &State, t_s: f64, f: &FlightData) -> [f64; 14] {
    let earth = model.earth();
    // Over a non-rotating Earth the inertial frame is the Earth-fixed one: nothing to turn.
    let (p, longitude_rad) = if earth.rotation_rad_s == 0.0 {
        (s.position_ft, f.longitude_rad)
    } else {
        let p = flight::earth_frame::ecef_from_inertial(earth, t_s) * s.position_ft;
        (p, p.y.atan2(p.x))
    };
    let v = &f.velocity_ned_fps;
    let a = &f.air;
    let d = f64::to_degrees;
    [
        d(f.heading_rad),
        d(f.latitude_rad),
        d(longitude_rad),
        p.x,
        p.y,
        p.z,
        v.x,
        v.y,
        v.z,
        earth.gravitation_ecef(&p).norm(),
        a.density_slug_ft3,
        a.sound_speed_fps,
        a.pressure_psf,
        a.temperature_k * 1.8,
    ]
}

/// Why a step ended the run: the aircraft was lost (a flight's result), or the vehicle's model
/// failed (a vehicle given as data computing what no state makes: the run's failure).
#[derive(Debug, Clone, PartialEq)]
pub enum Halt {
    Lost(Loss),
    ModelFailed(String),
}

/// What the plant knows at a tick.
pub struct Tick {
    pub tick: u64,
    pub t_s: f64,
    /// What the controller is given (after sensor faults).
    pub measured: Signals,
    pub command: Command,
    /// What any controller observes at this tick (the open interface's view: the measured α β
    /// p q r V h after sensor faults, attitude, flight path, Mach and q̄ as the air data give
    /// them, the command and its rates).
    pub observation: Observation,
    /// The plant's part of the row (the truth, the measured values, the gusts, the faults).
    pub sample: PlantSample,
    /// The bound this tick crossed, if any: the run ends with it.
    pub loss: Option<Loss>,
    wind: Wind,
}

/// A scenario's aircraft in flight: its state and everything that acts on it between ticks.
pub struct Plant<'m> {
    model: &'m dyn Vehicle,
    state: State,
    air: Disturbance,
    pub injector: Injector,
    profile: CommandProfile,
    divergence: Divergence,
    dt_s: f64,
    /// How the command flown into the next tick was obtained ([`command`] codes).
    command_status: u32,
}

impl<'m> Plant<'m> {
    /// Trimmed wings-level at the first waypoint, engine lit (over another Earth than the design
    /// sphere, the sphere's trim placed over it: [`X15::flown_start`]).
    pub fn start(model: &'m X15, s: &Scenario, path: &Path) -> Result<Self> {
        let first = CommandProfile::new(s).at(0.0);
        let req = TrimRequest { velocity_fps: first.velocity_fps, altitude_ft: first.altitude_ft, flight_path_rad: 0.0, engine: EngineTrim::Lit };
        let t0 = trim(model, &req).with_context(|| format!("{}: trimming at the first waypoint", path.display()))?;
        Ok(Self::at(model, model.flown_start(&t0.state), s))
    }

    /// Any vehicle from a given state, the scenario's air, faults, command and bounds acting on
    /// it.
    pub fn at(model: &'m dyn Vehicle, state: State, s: &Scenario) -> Self {
        Self { model, state, air: disturbance(s, model.span_ft()), injector: Injector::new(s), profile: CommandProfile::new(s), divergence: s.divergence, dt_s: s.dt_s, command_status: command::FRESH }
    }

    /// The same plant held to other bounds.
    pub fn bounded_by(self, divergence: Divergence) -> Self {
        Self { divergence, ..self }
    }

    /// Tick k: the air drawn at the aircraft's speed relative to the air's mean motion, the
    /// measurements, the divergence check, what the sensors report.
    pub fn observe(&mut self, tick: u64) -> Tick {
        let t_s = tick as f64 * self.dt_s;
        let s = &self.state;
        // Still air is calm at any speed and height: spared, they cost two geodetic conversions
        // a tick over an ellipsoid.
        let wind = if self.air.is_still() { Wind::CALM } else { self.air.step(t_s, self.model.mean_airspeed_fps(s), self.model.altitude_ft(s), self.dt_s) };
        let f = self.model.flight_data(s, &wind);
        let command = self.profile.at(t_s);
        let d = f64::to_degrees;
        let excursion = Excursion {
            alpha_deg: d(f.alpha_rad),
            beta_deg: d(f.beta_rad),
            altitude_ft: f.altitude_ft,
            altitude_cmd_ft: command.altitude_ft,
            velocity_fps: f.velocity_fps,
            velocity_cmd_fps: command.velocity_fps,
        };
        let loss = self.divergence.check(&excursion);
        let measured = self.injector.sense(t_s, &signals(&f, s));
        let rate = self.profile.rate_at(t_s);
        let mut observation = observation(tick, t_s, self.dt_s, &measured, &f, &command, rate);
        let mut sample = plant_sample(tick, t_s, &f, s, &command);
        sample.fault_active = self.injector.active_mask(t_s);
        sample.command_status = self.command_status;
        sample.measured = shown(&measured);
        sample.gust = gust_sample(&wind);
        sample.earth = earth_sample(self.model, s, t_s, &f);
        // Where it is, as the row shows it (the Earth-fixed longitude over a rotating Earth).
        let e = &sample.earth;
        (observation.latitude_rad, observation.longitude_rad) = (e[earth::LATITUDE_DEG].to_radians(), e[earth::LONGITUDE_DEG].to_radians());
        let v = earth::VELOCITY_NED_FPS;
        (observation.velocity_north_fps, observation.velocity_east_fps, observation.velocity_down_fps) = (e[v], e[v + 1], e[v + 2]);
        Tick { tick, t_s, measured, command, observation, sample, loss, wind }
    }

    /// Applies the controller's answer to tick `at` (through the command faults) and integrates
    /// to the next tick; a step the model refuses ends the run as a loss.
    pub fn advance(&mut self, at: &Tick, answer: Controls) -> Result<(), Halt> {
        let (applied, status) = self.injector.command(at.t_s, answer);
        self.command_status = status;
        match self.model.try_step(&self.state, &applied, &self.injector.surfaces(at.t_s), &at.wind, self.dt_s) {
            Ok(next) => {
                self.state = next;
                Ok(())
            }
            Err(e @ flight::FlightError::ModelFailed { .. }) => Err(Halt::ModelFailed(e.to_string())),
            Err(e) => Err(Halt::Lost(Loss::Plant { message: e.to_string() })),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use simbus_shared::scenario::{ExceedanceLevel, NamedLevel, EXCEEDANCE_PROBABILITIES};
    use std::path::Path;

    /// The observation any controller gets is the measured signals the paper's controller gets
    /// (after a sensor bias, here), the air data's attitude and the command with its rates.
    #[test]
    fn a_ticks_observation_holds_the_measured_signals_the_attitude_and_the_command_rates() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-elevator-loss.toml");
        let text = std::fs::read_to_string(&path).unwrap() + "\n[[fault]]\nkind = \"sensor-bias\"\nstart_s = 0.0\nsignal = \"alpha\"\nbias = 0.01\n";
        let s = Scenario::parse(&text, &path).unwrap();
        let model = plant_model(&s).unwrap();
        let mut plant = Plant::start(&model, &s, &path).unwrap();
        let t = plant.observe(0);
        let o = t.observation;
        assert_eq!(o.x_p(), [t.measured[0], t.measured[1], t.measured[2], t.measured[3], t.measured[4]]);
        assert_eq!((o.velocity_fps, o.altitude_ft), (t.measured[5], t.measured[6]));
        assert!((o.alpha_rad.to_degrees() - t.sample.alpha_deg - 0.01).abs() < 1e-9, "the 0.01° bias is in the observation");
        assert_eq!((o.phi_rad.to_degrees(), o.theta_rad.to_degrees()), (t.sample.phi_deg, t.sample.theta_deg));
        assert_eq!((o.velocity_cmd_fps, o.altitude_cmd_ft), (t.command.velocity_fps, t.command.altitude_ft));
        assert!((o.velocity_cmd_rate_fps2 - 28.75).abs() < 1e-9 && o.dt_s == 0.01 && o.tick == 0);
    }

    /// A body with no aerodynamics: only gravity acts on it.
    struct Stone;

    impl Vehicle for Stone {
        fn flight_data(&self, s: &State, wind: &Wind) -> FlightData {
            FlightData::in_wind(s, wind)
        }
        fn altitude_ft(&self, s: &State) -> f64 {
            flight::earth::altitude_ft(&s.position_ft)
        }
        fn mean_airspeed_fps(&self, s: &State) -> f64 {
            s.velocity_body_fps.norm()
        }
        fn try_step(&self, s: &State, _: &Controls, _: &flight::SurfaceFaults, _: &Wind, dt_s: f64) -> Result<State, flight::FlightError> {
            let m = MassProperties { weight_lb: 1.0, ix_slug_ft2: 1.0, iy_slug_ft2: 1.0, iz_slug_ft2: 1.0, ixz_slug_ft2: 0.0 };
            let f = |x: &State| flight::eom::rigid_body_derivative(x, &m, &flight::eom::BodyLoads::default(), &flight::earth::gravity_inertial(&x.position_ft));
            Ok(flight::eom::rk4_step(s, dt_s, f))
        }
        fn span_ft(&self) -> f64 {
            1.0
        }
        fn earth(&self) -> &flight::ellipsoid::EarthModel {
            &flight::earth::MODEL
        }
    }

    /// The loop's plant flies whatever vehicle it is given: a stone let go at rest over a
    /// non-rotating Earth falls ½ g t² (g at its height), its tick's sample says so.
    #[test]
    fn the_plant_flies_any_vehicle_a_dropped_stone_falls_half_g_t_squared() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-no-fault.toml");
        let s = Scenario::parse(&Scenario::read(&path).unwrap(), &path).unwrap();
        let h0 = 30_000.0;
        let start = State::from(&flight::FlightCondition {
            latitude_rad: 0.0,
            longitude_rad: 0.0,
            altitude_ft: h0,
            velocity_fps: 0.0,
            alpha_rad: 0.0,
            beta_rad: 0.0,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            heading_rad: 0.0,
            rates_body_rad_s: nalgebra::Vector3::zeros(),
            surfaces_rad: [0.0; 3],
            weight_lb: 1.0,
        });
        let mut plant = Plant::at(&Stone, start, &s);
        let still = Controls { elevator_rad: 0.0, aileron_rad: 0.0, rudder_rad: 0.0, throttle: 0.0, speed_brake: 0.0 };
        for k in 0..100 {
            let t = plant.observe(k);
            plant.advance(&t, still).unwrap();
        }
        let t = plant.observe(100);
        let g = flight::earth::gravity_fps2(flight::earth::RADIUS_FT + h0);
        let fallen = h0 - t.sample.altitude_ft;
        assert!((fallen - 0.5 * g).abs() < 1e-3, "fell {fallen} ft in 1 s, ½ g = {}", 0.5 * g);
        assert!((t.sample.velocity_fps - g).abs() < 1e-3, "{}", t.sample.velocity_fps);
        // Its Earth columns: straight down over 0° N 0° E, at g₀ (r₀/r)² and the 1976 air there.
        use simbus_shared::trajectory::earth;
        let e = &t.sample.earth;
        assert!((e[earth::VELOCITY_NED_FPS + 2] - g).abs() < 1e-3 && e[earth::VELOCITY_NED_FPS].abs() < 1e-9, "{e:?}");
        assert!(e[earth::LATITUDE_DEG].abs() < 1e-9 && e[earth::LONGITUDE_DEG].abs() < 1e-9, "{e:?}");
        let g_there = flight::earth::gravity_fps2(flight::earth::RADIUS_FT + t.sample.altitude_ft);
        assert!((e[earth::GRAVITY_FPS2] - g_there).abs() < 1e-9 * g_there, "{} vs {g_there}", e[earth::GRAVITY_FPS2]);
        assert!((e[earth::ECEF_FT] - (flight::earth::RADIUS_FT + t.sample.altitude_ft)).abs() < 1e-6, "{e:?}");
    }

    /// The scenario validates exceedance levels against its list of the chart's curves and the
    /// plant builds the field from flight's: the two lists (two crates that do not depend on each
    /// other) must be the same curves, and the names the same levels.
    #[test]
    fn the_scenario_and_the_turbulence_model_know_the_same_chart_curves() {
        let flight: Vec<f64> = Exceedance::ALL.iter().map(|e| e.probability()).collect();
        assert_eq!(flight, EXCEEDANCE_PROBABILITIES.to_vec());
        for (name, e) in [(NamedLevel::Light, Exceedance::LIGHT), (NamedLevel::Moderate, Exceedance::MODERATE), (NamedLevel::Severe, Exceedance::SEVERE)] {
            assert_eq!(Exceedance::of(ExceedanceLevel::Named(name).probability()), Some(e));
            assert_eq!(ExceedanceLevel::Named(name).has_low_altitude_wind(), e.wind_20ft_fps().is_some());
        }
    }
}
