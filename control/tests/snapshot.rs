//! The controller's whole internal state is its snapshot: a controller restored from a
//! serialised snapshot continues exactly as the one that was never interrupted.

use control::controller::{Command, Controller, ControllerConfig, ControllerState, Measurement, Output, Variant};
use control::schedule::{Grid, Schedule, Vec5, Weights};
use flight::actuators::{Controls, SurfaceFaults};
use flight::airdata::FlightData;
use flight::state::State;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;

fn tick(model: &X15, c: &mut Controller, s: &State, k: usize) -> (State, Output) {
    let dt = 0.01;
    let f = FlightData::of(s);
    let w = s.rates_body_rad_s;
    let m = Measurement { x_p: Vec5::new(f.alpha_rad, f.beta_rad, w.x, w.y, w.z), velocity_fps: f.velocity_fps, altitude_ft: f.altitude_ft };
    let cmd = Command { velocity_fps: 3_000.0 + 20.0 * k as f64 * dt, altitude_ft: 60_000.0 + 100.0 * k as f64 * dt };
    let o = c.step(&m, &cmd, dt);
    let u = Controls { elevator_rad: o.elevator_rad, aileron_rad: o.aileron_rad + if k < 50 { 0.01 } else { 0.0 }, rudder_rad: o.rudder_rad, throttle: o.throttle, speed_brake: o.speed_brake };
    let faults = SurfaceFaults { channel_effectiveness: [1.0, 0.6, 1.0], ..SurfaceFaults::default() };
    (model.step(s, &u, &faults, dt), o)
}

#[test]
fn a_restored_controller_continues_bit_for_bit() {
    let model = X15::default();
    let schedule = Schedule::design(&model, Grid::default(), Weights::default());
    let t0 = trim(&model, &TrimRequest { velocity_fps: 3_000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
    let config = ControllerConfig::defaults(Variant::Adaptive);

    let mut straight = Controller::new(config, &schedule);
    let mut s = t0.state;
    let mut reference = Vec::new();
    let mut saved = None;
    for k in 0..600 {
        if k == 250 {
            saved = Some((serde_json::to_string(&straight.state).unwrap(), s));
        }
        let (next, o) = tick(&model, &mut straight, &s, k);
        if k >= 250 {
            reference.push(o);
        }
        s = next;
    }

    let (json, mut s) = saved.unwrap();
    let mut restored = Controller::new(config, &schedule);
    restored.state = serde_json::from_str::<ControllerState>(&json).unwrap();
    assert!(restored.state.theta.iter().flatten().any(|v| *v != 0.0), "θ should have adapted by tick 250");
    for (i, k) in (250..600).enumerate() {
        let (next, o) = tick(&model, &mut restored, &s, k);
        assert_eq!(o, reference[i], "tick {k} differs after restore");
        s = next;
    }
}
