//! Physics invariants of the equations of motion, against analytic solutions.

use flight::actuators::{Controls, SurfaceFaults};
use flight::aircraft::{Physics, X15Config};
use flight::earth::RADIUS_FT;
use flight::eom::angular_momentum;
use flight::mass::{MassModel, MassProperties};
use flight::state::{FlightCondition, State};
use flight::units::G0_FPS2;
use flight::X15;
use nalgebra::Vector3;

fn model(physics: Physics) -> X15 {
    X15::new(X15Config { physics, ..X15Config::default() })
}

fn launch(altitude_ft: f64, velocity_fps: f64, gamma_deg: f64, rates: Vector3<f64>) -> State {
    State::from(&FlightCondition {
        latitude_rad: 0.2,
        longitude_rad: 0.5,
        altitude_ft,
        velocity_fps,
        alpha_rad: 0.0,
        beta_rad: 0.0,
        roll_rad: 0.0,
        pitch_rad: gamma_deg.to_radians(),
        heading_rad: 0.7,
        rates_body_rad_s: rates,
        surfaces_rad: [0.0; 3],
        weight_lb: 15_560.0,
    })
}

fn run(m: &X15, s0: &State, dt: f64, t_end: f64) -> State {
    let n = (t_end / dt).round() as usize;
    let (c, f) = (Controls::default(), SurfaceFaults::default());
    (0..n).fold(*s0, |s, _| m.step(&s, &c, &f, dt))
}

/// Keplerian position after `t` seconds from (r0, v0), elliptic case: the analytic solution of
/// the two-body problem that a ballistic arc over a spherical Earth must follow.
fn kepler(r0: Vector3<f64>, v0: Vector3<f64>, t: f64) -> Vector3<f64> {
    let mu = G0_FPS2 * RADIUS_FT * RADIUS_FT;
    let r = r0.norm();
    let energy = v0.norm_squared() / 2.0 - mu / r;
    let a = -mu / (2.0 * energy);
    let h = r0.cross(&v0);
    let e_vec = ((v0.norm_squared() - mu / r) * r0 - r0.dot(&v0) * v0) / mu;
    let e = e_vec.norm();
    let (p_hat, w_hat) = (e_vec / e, h.normalize());
    let q_hat = w_hat.cross(&p_hat);
    let cos_e0 = (1.0 - r / a) / e;
    let sin_e0 = r0.dot(&v0) / (e * (mu * a).sqrt());
    let e0 = sin_e0.atan2(cos_e0);
    let mean = e0 - e * e0.sin() + (mu / a.powi(3)).sqrt() * t;
    let mut big_e = mean;
    for _ in 0..50 {
        big_e -= (big_e - e * big_e.sin() - mean) / (1.0 - e * big_e.cos());
    }
    a * (big_e.cos() - e) * p_hat + a * (1.0 - e * e).sqrt() * big_e.sin() * q_hat
}

#[test]
fn ballistic_arc_follows_kepler_and_rk4_is_fourth_order() {
    let m = model(Physics { aerodynamics: false, propulsion: false, gravity: true });
    let s0 = launch(100_000.0, 5_000.0, 30.0, Vector3::zeros());
    let v0_inertial = s0.unit_attitude().transform_vector(&s0.velocity_body_fps);
    let t_end = 200.0;
    let exact = kepler(s0.position_ft, v0_inertial, t_end);
    let err = |dt: f64| (run(&m, &s0, dt, t_end).position_ft - exact).norm();
    // Steps long enough that truncation, not round-off (~1e-9 of 2e7 ft), dominates.
    let (e1, e2) = (err(8.0), err(4.0));
    let ratio = e1 / e2;
    assert!((13.0..19.0).contains(&ratio), "error ratio {ratio} (e1 {e1}, e2 {e2}); RK4 should give ≈ 16");
    // At the plant's working step the 200 s arc (apogee ~ 200,000 ft) is exact to round-off.
    assert!(err(0.01) < 1e-5, "{}", err(0.01));
}

#[test]
fn torque_free_tumbling_conserves_momentum_and_energy() {
    let m = model(Physics { aerodynamics: false, propulsion: false, gravity: false });
    let s0 = launch(60_000.0, 2_000.0, 0.0, Vector3::new(0.8, -0.3, 0.5));
    let mass: MassProperties = m.mass_at(&s0);
    assert!(mass.ixz_slug_ft2 != 0.0, "the test needs a product of inertia");
    let invariants = |s: &State| {
        let h_body = angular_momentum(&mass, &s.rates_body_rad_s);
        let h_inertial = s.unit_attitude().transform_vector(&h_body);
        (h_inertial, 0.5 * s.rates_body_rad_s.dot(&h_body))
    };
    let (h0, e0) = invariants(&s0);
    let (mut s, dt) = (s0, 0.002);
    let (c, f) = (Controls::default(), SurfaceFaults::default());
    let mut worst_norm: f64 = 0.0;
    for _ in 0..50_000 {
        s = m.step(&s, &c, &f, dt);
        worst_norm = worst_norm.max((s.attitude.norm() - 1.0).abs());
    }
    let (h1, e1) = invariants(&s);
    assert!((h1 - h0).norm() / h0.norm() < 1e-9, "angular momentum drift {}", (h1 - h0).norm() / h0.norm());
    assert!(((e1 - e0) / e0).abs() < 1e-9, "kinetic energy drift {}", (e1 - e0) / e0);
    assert!(worst_norm < 1e-14, "quaternion norm off by {worst_norm}");
}

#[test]
fn burning_mass_falls_at_the_propellant_flow() {
    let config = X15Config { mass: MassModel::Burning { initial_weight_lb: 30_000.0, burnout_weight_lb: 15_000.0 }, ..X15Config::default() };
    let m = X15::new(config);
    let mut s0 = launch(60_000.0, 3_000.0, 0.0, Vector3::zeros());
    s0.weight_lb = 30_000.0;
    let c = Controls { throttle: 1.0, ..Controls::default() };
    let s1 = (0..100).fold(s0, |s, _| m.step(&s, &c, &SurfaceFaults::default(), 0.01));
    let flow = m.config.engine.propellant_flow_lbps(1.0);
    assert!((s0.weight_lb - s1.weight_lb - flow * 1.0).abs() < 1e-9);
    // Inertia follows the weight along TN D-2532 fig. 3.
    assert!(m.mass_at(&s1).iy_slug_ft2 < m.mass_at(&s0).iy_slug_ft2);
}

/// `X15::step` on an AVX2 + FMA processor runs a copy of the model compiled for those
/// instructions; it must be the portable step to the bit, or a run's trajectory would depend on
/// the machine. 60 s of a manoeuvre through every table: pitch, roll and yaw doublets, engine lit.
#[test]
fn the_wide_step_is_the_portable_step_to_the_bit() {
    use flight::trim::{trim, EngineTrim, TrimRequest};
    let m = X15::default();
    let t = trim(&m, &TrimRequest { velocity_fps: 1_936.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
    let faults = SurfaceFaults::default();
    let (mut wide, mut portable) = (t.state, t.state);
    for k in 0..6_000 {
        let time = k as f64 * 0.01;
        let doublet = |t0: f64| 0.02 * (((time - t0) / 2.0).clamp(0.0, 1.0) * std::f64::consts::TAU).sin();
        let c = Controls { elevator_rad: t.controls.elevator_rad + doublet(5.0), aileron_rad: doublet(20.0), rudder_rad: doublet(35.0), ..t.controls };
        wide = m.step(&wide, &c, &faults, 0.01);
        portable = m.step_portable(&portable, &c, &faults, 0.01);
        let (a, b) = (wide.to_array().map(f64::to_bits), portable.to_array().map(f64::to_bits));
        assert_eq!(a, b, "step {k}: {wide:?} vs {portable:?}");
    }
    let moved = (wide.rates_body_rad_s - t.state.rates_body_rad_s).norm();
    assert!(moved > 1e-3 && wide.is_finite(), "the manoeuvre did not excite the model: {moved}");
    // On a CPU without AVX2 both sides are the portable copy; say so rather than pass silently.
    // SIMBUS_REQUIRE_WIDE=1 (set it on a machine known to have AVX2) makes that a failure.
    if !X15::step_is_wide() {
        eprintln!("no AVX2 + FMA here: the wide copy was not exercised");
        assert!(std::env::var_os("SIMBUS_REQUIRE_WIDE").is_none(), "SIMBUS_REQUIRE_WIDE is set but this CPU has no AVX2 + FMA");
    }
}
