//! The paper's controller through the open controller interface: the same commands and
//! telemetry as called directly, and a controller restored from its checkpoint bytes continues
//! to the bit — what a warm restart on the bus relies on, for any controller.

use control::controller::{Controller, ControllerConfig, Measurement, Variant};
use control::schedule::{Grid, Schedule, Vec5, Weights};
use control::sdk::{Paper, TELEMETRY};
use flight::actuators::{Controls, SurfaceFaults};
use flight::airdata::FlightData;
use flight::state::State;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;
use simbus_controller::{Controller as _, Observation, Reader, Surfaces, Writer};

fn observe(s: &State, k: u64) -> Observation {
    let (f, w, dt) = (FlightData::of(s), s.rates_body_rad_s, 0.01);
    Observation {
        tick: k,
        t_s: k as f64 * dt,
        dt_s: dt,
        alpha_rad: f.alpha_rad,
        beta_rad: f.beta_rad,
        p_rad_s: w.x,
        q_rad_s: w.y,
        r_rad_s: w.z,
        velocity_fps: f.velocity_fps,
        altitude_ft: f.altitude_ft,
        velocity_cmd_fps: 3_000.0 + 20.0 * k as f64 * dt,
        altitude_cmd_ft: 60_000.0 + 100.0 * k as f64 * dt,
        ..Observation::default()
    }
}

fn fly(model: &X15, s: &State, c: &simbus_controller::Command, k: u64) -> State {
    let [a, e, r] = c.surfaces.channels_rad();
    let u = Controls { elevator_rad: e, aileron_rad: a + if k < 50 { 0.01 } else { 0.0 }, rudder_rad: r, throttle: c.throttle, speed_brake: c.speed_brake };
    let faults = SurfaceFaults { channel_effectiveness: [1.0, 0.6, 1.0], ..SurfaceFaults::default() };
    model.step(s, &u, &faults, 0.01)
}

#[test]
fn through_the_interface_the_paper_controller_answers_as_called_directly_and_restores_to_the_bit() {
    let model = X15::default();
    let schedule = Schedule::design(&model, Grid::default(), Weights::default());
    let t0 = trim(&model, &TrimRequest { velocity_fps: 3_000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
    let config = ControllerConfig::defaults(Variant::Adaptive);
    let mut direct = Controller::new(config, &schedule);
    let mut sdk = Paper::new(Controller::new(config, &schedule));
    assert_eq!(sdk.telemetry().len(), TELEMETRY.len());
    simbus_controller::check_telemetry(&sdk.telemetry()).unwrap();
    let mut tel = vec![0.0; TELEMETRY.len()];
    let (mut s, mut saved, mut reference) = (t0.state, None, Vec::new());
    for k in 0..600u64 {
        if k == 250 {
            let mut w = Writer::new();
            sdk.save(&mut w).unwrap();
            saved = Some((w.bytes().to_vec(), s));
        }
        let obs = observe(&s, k);
        let c = sdk.step(&obs, &mut tel);
        // The same as the controller called directly, surfaces and telemetry.
        let m = Measurement { x_p: Vec5::from_column_slice(&obs.x_p()), velocity_fps: obs.velocity_fps, altitude_ft: obs.altitude_ft };
        let o = direct.step(&m, &control::controller::Command { velocity_fps: obs.velocity_cmd_fps, altitude_ft: obs.altitude_cmd_ft }, obs.dt_s);
        assert_eq!(c.surfaces, Surfaces::Channels { aileron_rad: o.aileron_rad, elevator_rad: o.elevator_rad, rudder_rad: o.rudder_rad });
        assert_eq!(tel, o.telemetry(&m, config.surface_limits_rad));
        assert_eq!((tel[12], tel[9], tel[16]), (o.theta_norm, o.u_ad[0].to_degrees(), o.error[0].to_degrees()));
        if k >= 250 {
            reference.push((c, tel.clone()));
        }
        s = fly(&model, &s, &c, k);
    }
    let (bytes, mut s) = saved.unwrap();
    // The layout tag, ticks, x_m, θ (8 × 3), two PIDs (three numbers and a flag each), the flag.
    assert_eq!(bytes.len(), 8 + 8 + 5 * 8 + 24 * 8 + 2 * (3 * 8 + 1) + 1);
    let mut restored = Paper::new(Controller::new(config, &schedule));
    let mut r = Reader::new(&bytes);
    restored.restore(&mut r).unwrap();
    r.finish().unwrap();
    assert!(restored.inner.state.theta.iter().flatten().any(|v| *v != 0.0), "θ should have adapted by tick 250");
    for (i, k) in (250..600u64).enumerate() {
        let c = restored.step(&observe(&s, k), &mut tel);
        assert!(c == reference[i].0 && tel == reference[i].1, "tick {k} differs after restore");
        s = fly(&model, &s, &c, k);
    }
    // Bytes that are not its checkpoint are refused, never read as one.
    let mut other = Paper::new(Controller::new(config, &schedule));
    assert!(other.restore(&mut Reader::new(&bytes[..bytes.len() - 3])).is_err());
    let mut wrong = bytes.clone();
    wrong[0] ^= 1;
    let e = other.restore(&mut Reader::new(&wrong)).unwrap_err().to_string();
    assert!(e.contains("layout"), "{e}");
}
