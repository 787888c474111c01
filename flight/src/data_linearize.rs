//! Operating points of a vehicle given as data, for a gain schedule: trimmed wings level at an
//! airspeed V and height h over a place on its Earth, and its fast subsystem linearized there —
//! the same x_p = [α β p q r], u = [δa δe δr] and the same shared Jacobian code
//! ([`crate::linearize::linearize_by`]) as the X-15's, so one schedule design serves both.
//!
//! The trim is [`crate::data_trim`]'s, at the ground velocity that makes the airspeed V along the
//! heading in the mean wind there: v_NED = V (cos ψ, sin ψ, 0) + w(h).
//!
//! Perturbations move one fast variable at the trim, everything else held. α and β rotate the
//! velocity relative to the air in body axes at constant V; the body's motion with the air (the
//! Earth's turn ω × r and the wind) is added back in the body axes it then has, so that rolling
//! the body (φ, for the spiral mode) leaves α, β and V as they were:
//!
//! ```text
//! v_b' = v_air,b(α + dα, β + dβ) + (v_b − v_air,b)          (α, β)
//! q_ib' = q_ib ⊗ q_x(dφ),  v_b' = v_air,b + (v_b − v_air,b)|q_ib'    (φ)
//! ω_b' = ω_b + dω                                            (p, q, r: inertial, as measured)
//! ```
//!
//! The rates of the fast variables g(s) = [α β p q r φ] are their derivative along the state's
//! own, ṡ = f(s, u), by a central difference in time, which needs no kinematics written twice:
//!
//! ```text
//! ġ(s) = (g(s + ε ṡ) − g(s − ε ṡ)) / 2ε,   ε = 10⁻⁴ s
//! ```

use crate::actuators::Controls;
use crate::data_trim::{trim, TrimTarget};
use crate::data_vehicle::DataVehicle;
use crate::earth_frame::air_relative;
use crate::ellipsoid::Geodetic;
use crate::error::FlightError;
use crate::linearize::{linearize_by, Linearization, OperatingPoints, Var};
use crate::state::{body_velocity, State};
use crate::trim::{EngineTrim, SpeedHold, TrimPoint, TrimRequest};
use crate::turbulence::Wind;
use crate::vehicle::Vehicle;
use nalgebra::{Quaternion, Vector3};

/// A data vehicle flown level over one place: where its schedule is designed.
#[derive(Debug, Clone, Copy)]
pub struct LevelOver<'a> {
    pub vehicle: &'a DataVehicle,
    pub latitude_rad: f64,
    pub longitude_rad: f64,
    pub heading_rad: f64,
}

/// First guesses of (θ, throttle, δe), tried in turn: a cruise, a slow heavy point, a fast one.
const GUESSES: [[f64; 3]; 3] = [[0.052, 0.2, -0.052], [0.14, 0.5, -0.09], [0.017, 0.6, 0.0]];

/// The time step of the directional derivative, s.
const EPSILON_S: f64 = 1e-4;

impl LevelOver<'_> {
    /// Trimmed wings level (γ = 0) at airspeed `velocity_fps` and height `altitude_ft`.
    pub fn trim(&self, velocity_fps: f64, altitude_ft: f64) -> Result<TrimPoint, FlightError> {
        crate::error::check_range("velocity_fps", velocity_fps, 1.0, crate::trim::MAX_VELOCITY_FPS, "ft/s")?;
        crate::error::check_range("altitude_ft", altitude_ft, 0.0, crate::atmosphere::MAX_ALTITUDE_FT, "ft (USSA-1976 range)")?;
        let v = self.vehicle;
        let at = Geodetic { latitude_rad: self.latitude_rad, longitude_rad: self.longitude_rad, altitude_ft };
        let (s, c) = self.heading_rad.sin_cos();
        let target = TrimTarget { at, velocity_ned_fps: Vector3::new(c, s, 0.0) * velocity_fps + v.wind.at(altitude_ft), heading_rad: self.heading_rad };
        let mut last = None;
        for guess in GUESSES {
            match trim(v, &target, guess) {
                Ok(t) => {
                    let controls = Controls { elevator_rad: t.elevator_rad, throttle: t.throttle, ..Controls::default() };
                    let f = v.flight_data(&t.state, &Wind::CALM);
                    return Ok(TrimPoint {
                        request: TrimRequest { velocity_fps, altitude_ft, flight_path_rad: 0.0, engine: EngineTrim::Lit },
                        state: t.state,
                        controls,
                        alpha_rad: f.alpha_rad,
                        pitch_rad: t.pitch_rad,
                        elevator_rad: t.elevator_rad,
                        throttle: t.throttle,
                        mach: f.mach,
                        qbar_psf: f.qbar_psf,
                        thrust_lbf: v.propulsive_force_lbf(&t.state, t.throttle).x,
                        vdot_fps2: 0.0,
                        speed_hold: SpeedHold::Steady,
                        residual: t.residual.norm(),
                        iterations: t.iterations,
                        mach_outside_data: false,
                    });
                }
                Err(e) => last = Some(e),
            }
        }
        Err(last.expect("at least one guess"))
    }

    /// The fast subsystem's linear model at a trim of [`LevelOver::trim`].
    pub fn linearize(&self, t: &TrimPoint) -> Linearization {
        linearize_by(&|var, d| {
            let (s, controls) = self.perturbed(t, var, d);
            self.fast_rates(&s, &controls)
        })
    }

    /// The air-relative velocity in body axes.
    fn air_velocity(&self, s: &State) -> Vector3<f64> {
        air_relative(&self.vehicle.earth, &self.vehicle.wind, s, &Wind::CALM).velocity_body_fps
    }

    fn perturbed(&self, t: &TrimPoint, var: Var, d: f64) -> (State, Controls) {
        let (mut s, mut c) = (t.state, t.controls);
        let air = self.air_velocity(&s);
        let with_air = s.velocity_body_fps - air;
        match var {
            Var::Alpha | Var::Beta => {
                let (speed, (alpha, beta)) = (air.norm(), crate::airdata::alpha_beta(air.x, air.y, air.z));
                let (da, db) = if var == Var::Alpha { (d, 0.0) } else { (0.0, d) };
                s.velocity_body_fps = body_velocity(speed, alpha + da, beta + db) + with_air;
            }
            Var::P => s.rates_body_rad_s.x += d,
            Var::Q => s.rates_body_rad_s.y += d,
            Var::R => s.rates_body_rad_s.z += d,
            Var::Phi => {
                let (sh, ch) = (0.5 * d).sin_cos();
                s.attitude *= Quaternion::new(ch, sh, 0.0, 0.0);
                // The air's motion in the rolled body's axes, the air-relative velocity kept.
                let with_air_rolled = s.velocity_body_fps - self.air_velocity(&s);
                s.velocity_body_fps = air + with_air_rolled;
            }
            Var::Aileron => c.aileron_rad += d,
            Var::Elevator => c.elevator_rad += d,
            Var::Rudder => c.rudder_rad += d,
        }
        (s, c)
    }

    /// [α β p q r φ] of a state.
    fn fast(&self, s: &State) -> [f64; 6] {
        let f = self.vehicle.flight_data(s, &Wind::CALM);
        let w = s.rates_body_rad_s;
        [f.alpha_rad, f.beta_rad, w.x, w.y, w.z, f.roll_rad]
    }

    /// [α̇ β̇ ṗ q̇ ṙ φ̇] at a state under `controls`.
    fn fast_rates(&self, s: &State, controls: &Controls) -> [f64; 6] {
        let ds = self.vehicle.derivative(s, controls);
        let (plus, minus) = (self.fast(&s.axpy(EPSILON_S, &ds)), self.fast(&s.axpy(-EPSILON_S, &ds)));
        std::array::from_fn(|i| (plus[i] - minus[i]) / (2.0 * EPSILON_S))
    }
}

impl OperatingPoints for LevelOver<'_> {
    fn trim_level(&self, velocity_fps: f64, altitude_ft: f64) -> Result<TrimPoint, FlightError> {
        self.trim(velocity_fps, altitude_ft)
    }

    fn linearize(&self, t: &TrimPoint) -> Linearization {
        LevelOver::linearize(self, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuators::SurfaceFaults;
    use crate::data_vehicle::tests::nasa_f16;

    /// The linear model predicts the nonlinear vehicle: NASA's F-16 trimmed at 600 ft/s and
    /// 15,000 ft over Kitty Hawk, disturbed by 0.1° of α and 0.1° of β and flown for 1 s by the
    /// vehicle's own RK4 at 5 ms beside the undisturbed trim, the difference against
    /// x(t) = e^{At} x(0) of the linearization (α, q) and of its lateral model (β, p, r with φ).
    /// Measured: each variable's largest difference 0.2–0.6 % of its largest excursion (at 0.5°
    /// the tables' curvature makes it 3 %); 1 s covers half a short-period and half a Dutch-roll
    /// cycle. The blocks decouple at wings level (cross terms below 10⁻³ of the diagonal ones);
    /// the two step sizes agree to 10⁻⁸.
    #[test]
    fn the_f16s_linear_model_predicts_its_nonlinear_response_to_a_small_disturbance() {
        let v = nasa_f16();
        let site = LevelOver { vehicle: &v, latitude_rad: 36.01916667f64.to_radians(), longitude_rad: (-75.67444444f64).to_radians(), heading_rad: 45f64.to_radians() };
        let t = site.trim(600.0, 15_000.0).unwrap();
        let lin = site.linearize(&t);
        eprintln!("α {:.3}°, δe {:.3}°, throttle {:.4}; step check {:.1e}", t.alpha_rad.to_degrees(), t.elevator_rad.to_degrees(), t.throttle, lin.step_check);
        eprintln!("A = {:.4}", lin.a);
        eprintln!("modes {:?}", lin.modes);
        assert!(lin.step_check < 1e-6, "step check {}", lin.step_check);
        assert!(lin.a[(0, 1)].abs() < 1e-3 * lin.a[(0, 0)].abs() && lin.a[(1, 0)].abs() < 1e-3 * lin.a[(1, 1)].abs(), "decoupled at wings level");
        assert!(lin.b[(3, 1)] < 0.0, "trailing edge down (δe > 0) pitches nose down: {}", lin.b[(3, 1)]);
        assert!(lin.b[(2, 0)] > 0.0, "δa > 0 rolls right: {}", lin.b[(2, 0)]);

        let d = 0.1f64.to_radians();
        let (start, _) = site.perturbed(&t, Var::Alpha, d);
        let air = site.air_velocity(&start);
        let (speed, (alpha, beta)) = (air.norm(), crate::airdata::alpha_beta(air.x, air.y, air.z));
        let with_air = start.velocity_body_fps - air;
        let mut s = start;
        s.velocity_body_fps = body_velocity(speed, alpha, beta + d) + with_air;
        // The trim flown beside it: NASA's trims leave lateral residuals of a few ft·lbf, whose
        // slow drift is the trim's, not the disturbance's.
        let mut undisturbed = t.state;
        let x0 = nalgebra::SVector::<f64, 5>::new(d, d, 0.0, 0.0, 0.0);
        let (dt, steps) = (0.005, 200);
        let (mut worst, mut size) = ([0.0f64; 5], [0.0f64; 5]);
        for k in 1..=steps {
            s = v.try_step(&s, &t.controls, &SurfaceFaults::default(), &Wind::CALM, dt).unwrap();
            undisturbed = v.try_step(&undisturbed, &t.controls, &SurfaceFaults::default(), &Wind::CALM, dt).unwrap();
            let g = site.fast(&s);
            let trim = site.fast(&undisturbed);
            let nonlinear = nalgebra::SVector::<f64, 5>::from_fn(|i, _| g[i] - trim[i]);
            // α and q from A; β, p, r from the lateral model, which carries the bank angle
            // that gravity turns into sideslip (without it β drifts 3 % off in a second).
            let longitudinal = (lin.a * (k as f64 * dt)).exp() * x0;
            let lateral = (lin.lateral * (k as f64 * dt)).exp() * nalgebra::SVector::<f64, 4>::new(d, 0.0, 0.0, 0.0);
            let linear = nalgebra::SVector::<f64, 5>::new(longitudinal[0], lateral[0], lateral[1], longitudinal[3], lateral[2]);
            for i in 0..5 {
                worst[i] = worst[i].max((nonlinear[i] - linear[i]).abs());
                size[i] = size[i].max(linear[i].abs());
            }
        }
        let relative: [f64; 5] = std::array::from_fn(|i| worst[i] / size[i]);
        eprintln!("largest differences over 1 s, deg and deg/s: {:.4?} of excursions {:.4?}: {relative:.4?}", worst.map(f64::to_degrees), size.map(f64::to_degrees));
        assert!(relative.iter().all(|r| *r < 0.01), "linear and nonlinear responses differ: {relative:?}");
    }
}
