//! The adaptive controller against lateral excitation: a small aileron pulse at M 3 /
//! 60,000 ft must die out, with and without an elevator fault (the paper's scenario never
//! excites the lateral axes, so this is what guards the lateral adaptation).

use control::controller::{Command, Controller, ControllerConfig, Measurement, Variant};
use control::schedule::{Grid, Schedule, Vec5, Weights};
use flight::actuators::{Controls, SurfaceFaults};
use flight::airdata::FlightData;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;

#[test]
fn a_lateral_pulse_dies_out_under_every_variant() {
    let model = X15::default();
    let schedule = Schedule::design(&model, Grid::default(), Weights::default());
    let t0 = trim(&model, &TrimRequest { velocity_fps: 3_000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
    let mut nominal_peak = f64::NAN;
    for (variant, lambda_e) in [(Variant::Nominal, 1.0), (Variant::Adaptive, 1.0), (Variant::Adaptive, 0.6)] {
        let mut c = Controller::new(ControllerConfig::defaults(variant), &schedule);
        let (mut s, dt) = (t0.state, 0.01);
        let faults = SurfaceFaults { channel_effectiveness: [1.0, lambda_e, 1.0], ..SurfaceFaults::default() };
        let (mut peak, mut late) = (0.0f64, 0.0f64);
        for k in 0..1500 {
            let f = FlightData::of(&s);
            let w = s.rates_body_rad_s;
            let m = Measurement { x_p: Vec5::new(f.alpha_rad, f.beta_rad, w.x, w.y, w.z), velocity_fps: f.velocity_fps, altitude_ft: f.altitude_ft };
            let o = c.step(&m, &Command { velocity_fps: 3_000.0 + 0.2 * k as f64, altitude_ft: 60_000.0 + k as f64 }, dt);
            let pulse = if k < 50 { 0.01 } else { 0.0 };
            let u = Controls { elevator_rad: o.elevator_rad, aileron_rad: o.aileron_rad + pulse, rudder_rad: o.rudder_rad, throttle: o.throttle, speed_brake: o.speed_brake };
            s = model.step(&s, &u, &faults, dt);
            peak = peak.max(w.x.to_degrees().abs());
            if k >= 1000 {
                late = late.max(w.x.to_degrees().abs());
            }
        }
        eprintln!("{variant:?} λe {lambda_e}: peak |p| {peak:.2} °/s, after 10 s {late:.4} °/s");
        if variant == Variant::Nominal {
            nominal_peak = peak;
        }
        // The pulse itself rolls the aircraft at ~5°/s; adaptation may not amplify that by more
        // than half, and the motion must be gone 10 s later.
        assert!(peak < 1.5 * nominal_peak && late < 0.05, "{variant:?} λe {lambda_e}: peak {peak} (nominal {nominal_peak}), late {late}");
    }
}
