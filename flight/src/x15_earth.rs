//! The X-15 flown over one of [`crate::ellipsoid`]'s Earths — WGS-84 turning with J2
//! gravitation, or the round Earth turning or not — instead of its design sphere
//! ([`crate::earth`]).
//!
//! The aircraft is the same; what changes is where the air data and the gravity come from
//! ([`crate::earth_frame`]):
//!
//! ```text
//! v_air = C_bi (v_i − ω × r) − v_gust,   ω_air = ω_b − C_bi ω − ω_gust
//! h = the height above the ellipsoid (geodetic),   g = the model's gravitation (J2 on WGS-84)
//! ```
//!
//! and the loads are the sphere's own code ([`X15::evaluate_relative`]) integrated by the same
//! RK4. The trim, the linearisation and so the gain schedule stay the design sphere's — the
//! designer's model, as the paper's was — so a flight over another Earth starts from the
//! sphere's trim placed over it ([`X15::flown_start`]): at the given latitude, longitude and
//! heading, at the trim's height, with its velocity and attitude relative to the air and the
//! local horizon and its rates relative to the turning Earth. What the sphere leaves out then
//! acts on the flight: the Coriolis and centrifugal terms (2ΩV ≈ 0.03 g at 6,000 ft/s), the
//! ellipsoid's radius of curvature and J2's pull toward the equator (docs/plant.md measures
//! what that does to the paper's run).
//!
//! This path runs the portable code only (the sphere's step has an AVX2 copy); a geodetic
//! conversion per evaluation is its other cost.

use crate::actuators::{Controls, SurfaceFaults};
use crate::aircraft::{checked_step, Evaluation, X15};
use crate::airdata::{AirData, FlightData};
use crate::atmosphere;
use crate::earth_frame::{air_relative, EarthStart, MeanWind};
use crate::ellipsoid::{EarthModel, Geodetic};
use crate::error::FlightError;
use crate::state::{body_from_ned_euler, State};
use crate::turbulence::Wind;

/// The Earth the X-15 is flown over when it is not its design sphere, and where over it the
/// flight starts (the height is the first waypoint's: the trim's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlownEarth {
    pub model: EarthModel,
    /// Geodetic.
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    /// The heading the trimmed flight starts on, from true north.
    pub heading_rad: f64,
}

impl X15 {
    /// The full evaluation over `earth` in the gusts `gust` (no mean wind).
    #[inline(always)]
    pub fn evaluate_over(&self, earth: &EarthModel, s: &State, controls: &Controls, faults: &SurfaceFaults, gust: &Wind) -> Evaluation {
        let rel = air_relative(earth, &MeanWind::CALM, s, gust);
        let flight = AirData::at(rel.altitude_ft(), &rel.velocity_body_fps);
        self.evaluate_relative(s, controls, faults, (&rel.velocity_body_fps, &rel.rates_body_rad_s), flight, &earth.gravitation_ecef(&s.position_ft))
    }

    /// One RK4 step over `earth`, inputs held, surfaces kept inside their limits.
    pub fn step_over(&self, earth: &EarthModel, s: &State, controls: &Controls, faults: &SurfaceFaults, gust: &Wind, dt: f64) -> State {
        self.step_with(s, faults, dt, |x| self.evaluate_over(earth, x, controls, faults, gust).derivative)
    }

    /// [`X15::step_over`] for inputs from outside: refuses a non-finite control, wind or step,
    /// a state with no point over the Earth, and a step whose result is not finite.
    pub fn try_step_over(&self, earth: &EarthModel, s: &State, controls: &Controls, faults: &SurfaceFaults, gust: &Wind, dt: f64) -> Result<State, FlightError> {
        crate::earth_frame::check_over(earth, s)?;
        checked_step(controls, gust, dt, || self.step_over(earth, s, controls, faults, gust, dt))
    }

    /// What an engineer reads of the flight over `earth`.
    pub fn flight_data_over(&self, earth: &EarthModel, s: &State, gust: &Wind) -> FlightData {
        let rel = air_relative(earth, &MeanWind::CALM, s, gust);
        crate::earth_frame::flight_data(earth, s, &rel, atmosphere::at_altitude_ft(rel.altitude_ft()))
    }

    /// The state a flight starts from, given the design sphere's trimmed state (wings level,
    /// heading north over latitude 0, longitude 0): itself over the sphere; over another Earth
    /// ([`X15Config::earth`](crate::X15Config)) the same flight relative to the air and the
    /// local horizon, placed where that Earth's [`FlownEarth`] says.
    pub fn flown_start(&self, trimmed: &State) -> State {
        let Some(flown) = &self.config.earth else { return *trimmed };
        let f = FlightData::of(trimmed);
        let earth = &flown.model;
        // On the still sphere the trim's velocity is relative to the air; over the turning Earth
        // the air turns with the ground, so it is the velocity relative to the ground.
        let body_from_ned = body_from_ned_euler(f.roll_rad, f.pitch_rad, flown.heading_rad);
        let start = EarthStart {
            at: Geodetic { latitude_rad: flown.latitude_rad, longitude_rad: flown.longitude_rad, altitude_ft: f.altitude_ft },
            velocity_ned_fps: body_from_ned.transpose() * trimmed.velocity_body_fps,
            roll_rad: f.roll_rad,
            pitch_rad: f.pitch_rad,
            heading_rad: flown.heading_rad,
            rates_body_rad_s: trimmed.rates_body_rad_s,
        };
        let mut s = start.state(earth, trimmed.weight_lb);
        // The trim's rates are relative to the Earth (on the still sphere, the same as to the
        // inertial frame); over the turning Earth the inertial rates carry its ω.
        s.rates_body_rad_s += s.unit_attitude().inverse_transform_vector(&earth.rotation());
        s.surfaces_rad = trimmed.surfaces_rad;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ellipsoid::WGS84;
    use crate::trim::{trim, EngineTrim, TrimRequest};
    use crate::X15Config;

    fn trimmed(model: &X15) -> State {
        trim(model, &TrimRequest { velocity_fps: 4_000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap().state
    }

    /// Over the design sphere written as an Earth model (f = 0, ω = 0, GM = g₀ r₀², no J2), the
    /// general path flies what the sphere's own fast path flies: 10 s of trimmed flight end
    /// within a millionth of a foot and 10⁻¹² degree of α (the two differ only in rounding: the
    /// geodetic conversion against |r| − r₀, the Earth model's GM/r² against g₀ (r₀/r)²; measured
    /// 1.5·10⁻¹¹ ft).
    #[test]
    fn over_its_own_sphere_as_an_earth_model_the_x15_flies_as_on_the_sphere() {
        let model = X15::default();
        let s0 = trimmed(&model);
        let c = trim(&model, &TrimRequest { velocity_fps: 4_000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap().controls;
        let (mut a, mut b) = (s0, s0);
        let none = SurfaceFaults::default();
        for _ in 0..1_000 {
            a = model.step(&a, &c, &none, 0.01);
            b = model.step_over(&crate::earth::MODEL, &b, &c, &none, &Wind::CALM, 0.01);
        }
        assert!((a.position_ft - b.position_ft).norm() < 1e-6, "{}", (a.position_ft - b.position_ft).norm());
        let (fa, fb) = (FlightData::of(&a), model.flight_data_over(&crate::earth::MODEL, &b, &Wind::CALM));
        assert!((fa.alpha_rad - fb.alpha_rad).abs().to_degrees() < 1e-12, "{} {}", fa.alpha_rad, fb.alpha_rad);
        assert!((fa.altitude_ft - fb.altitude_ft).abs() < 1e-6 && (fa.velocity_fps - fb.velocity_fps).abs() < 1e-9);
    }

    /// The placed start, read back over the turning ellipsoid, is the trim's flight where it was
    /// asked for: height, airspeed, α, pitch and heading, and rates relative to the Earth equal
    /// to the trim's (so relative to the inertial frame they carry ω's body components).
    #[test]
    fn a_trimmed_start_placed_over_wgs84_is_the_trims_flight_where_it_was_asked() {
        let flown = FlownEarth { model: WGS84, latitude_rad: 34.9f64.to_radians(), longitude_rad: (-117.9f64).to_radians(), heading_rad: 90f64.to_radians() };
        let model = X15::new(X15Config { earth: Some(flown), ..X15Config::default() });
        let t = trimmed(&model);
        let ft = FlightData::of(&t);
        let s = model.flown_start(&t);
        let f = model.flight_data_over(&WGS84, &s, &Wind::CALM);
        assert!((f.altitude_ft - 60_000.0).abs() < 1e-6, "{}", f.altitude_ft);
        assert!((f.latitude_rad - flown.latitude_rad).abs() < 1e-12 && (f.longitude_rad - flown.longitude_rad).abs() < 1e-12);
        assert!((f.velocity_fps - 4_000.0).abs() < 1e-9 && (f.alpha_rad - ft.alpha_rad).abs() < 1e-12 && f.beta_rad.abs() < 1e-12);
        assert!((f.pitch_rad - ft.pitch_rad).abs() < 1e-12 && (f.heading_rad - flown.heading_rad).abs() < 1e-12 && f.roll_rad.abs() < 1e-12);
        let rel = air_relative(&WGS84, &MeanWind::CALM, &s, &Wind::CALM);
        assert!((rel.rates_body_rad_s - t.rates_body_rad_s).norm() < 1e-15, "{}", rel.rates_body_rad_s);
        // The turbulence is carried past at the airspeed, not at the inertial speed.
        assert!((crate::Vehicle::mean_airspeed_fps(&model, &s) - 4_000.0).abs() < 1e-6);
        // Heading east at 4,000 ft/s relative to the ground, the inertial speed is that plus the
        // ground's own, ω (N + h) cos φ, eastward.
        let n = WGS84.prime_vertical_radius_ft(flown.latitude_rad);
        let ground_east = WGS84.rotation_rad_s * (n + 60_000.0) * flown.latitude_rad.cos();
        let ned = f.velocity_ned_fps;
        assert!((ned.y - 4_000.0 * ft.flight_path_rad.cos()).abs() < 1e-6, "{ned}");
        assert!((s.velocity_body_fps.norm() - (4_000.0 + ground_east)).abs() < 1e-6, "{}", s.velocity_body_fps.norm());
    }

    /// The Eötvös effect: flying east over the turning Earth the aircraft goes round faster than
    /// the ground, and the centrifugal relief of its weight grows by (2ΩV cos φ + …) — so
    /// from the same trim, the eastbound flight climbs against the westbound one. Over one
    /// second from level flight at the equator the difference of their vertical accelerations
    /// is 4 Ω V (2Ω V each way), 4 × 7.292 × 10⁻⁵ × 4,000 = 1.167 ft/s².
    #[test]
    fn eastbound_the_turning_earth_lightens_the_aircraft_by_twice_omega_v_and_westbound_weighs_it() {
        let climb_acceleration = |heading_deg: f64| {
            let flown = FlownEarth { model: EarthModel { flattening: 0.0, j2: 0.0, ..WGS84 }, latitude_rad: 0.0, longitude_rad: 0.0, heading_rad: heading_deg.to_radians() };
            let model = X15::new(X15Config { earth: Some(flown), ..X15Config::default() });
            let tp = trim(&model, &TrimRequest { velocity_fps: 4_000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
            let mut s = model.flown_start(&tp.state);
            let climb0 = model.flight_data_over(&flown.model, &s, &Wind::CALM).climb_rate_fps;
            for _ in 0..100 {
                s = model.step_over(&flown.model, &s, &tp.controls, &SurfaceFaults::default(), &Wind::CALM, 0.01);
            }
            model.flight_data_over(&flown.model, &s, &Wind::CALM).climb_rate_fps - climb0
        };
        let (east, west) = (climb_acceleration(90.0), climb_acceleration(270.0));
        let want = 4.0 * WGS84.rotation_rad_s * 4_000.0;
        assert!((east - west - want).abs() < 0.05 * want, "east {east} west {west}: difference {} against {want}", east - west);
    }
}
