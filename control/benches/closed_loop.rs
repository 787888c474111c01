//! The closed loop in one process, steps per second (`cargo bench -p control --bench closed_loop`):
//! the X-15 (RK4) and the paper's adaptive controller (schedule interpolation, LQR, reference
//! model, adaptive law, outer PIDs) on the paper scenario — 160 s at dt 0.01 s with the
//! elevator fault at 30 s — without file output. Also the time to design the whole schedule.
//! Prints a table and `closed_loop_steps_per_s <median>`, `schedule_design_s <median>`.

use control::controller::{Command, Controller, ControllerConfig, Measurement, Variant};
use control::schedule::{Grid, Schedule, Vec5, Weights};
use flight::actuators::{Controls, SurfaceFaults};
use flight::airdata::FlightData;
use flight::interp::Pchip;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;
use simbus_shared::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-elevator-loss.toml");
    let scenario = Scenario::load(&path).expect("the paper scenario");
    let model = X15::default();

    let mut design = Vec::new();
    let mut schedule = None;
    for _ in 0..5 {
        let start = Instant::now();
        let s = Schedule::design(&model, Grid::default(), Weights::default());
        design.push(start.elapsed().as_secs_f64());
        schedule = Some(s);
    }
    let schedule = schedule.unwrap();

    let t: Vec<f64> = scenario.command.waypoints.iter().map(|w| w.t_s).collect();
    let v = Pchip::new(&t, &scenario.command.waypoints.iter().map(|w| w.velocity_fps).collect::<Vec<_>>());
    let h = Pchip::new(&t, &scenario.command.waypoints.iter().map(|w| w.altitude_ft).collect::<Vec<_>>());
    let t0 = trim(&model, &TrimRequest { velocity_fps: v.eval(0.0).0, altitude_ft: h.eval(0.0).0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
    let dt = scenario.dt_s;
    let ticks = (scenario.duration_s / dt).round() as usize;
    let fault = SurfaceFaults { channel_effectiveness: [1.0, 0.8, 1.0], ..SurfaceFaults::default() };

    println!("{:>4} {:>10} {:>14}", "run", "wall s", "steps/s");
    let mut rates = Vec::new();
    for run in 0..5 {
        let mut c = Controller::new(ControllerConfig::defaults(Variant::Adaptive), &schedule);
        let mut s = t0.state;
        let start = Instant::now();
        for k in 0..ticks {
            let time = k as f64 * dt;
            let f = FlightData::of(&s);
            let w = s.rates_body_rad_s;
            let m = Measurement { x_p: Vec5::new(f.alpha_rad, f.beta_rad, w.x, w.y, w.z), velocity_fps: f.velocity_fps, altitude_ft: f.altitude_ft };
            let o = c.step(&m, &Command { velocity_fps: v.eval(time).0, altitude_ft: h.eval(time).0 }, dt);
            let u = Controls { elevator_rad: o.elevator_rad, aileron_rad: o.aileron_rad, rudder_rad: o.rudder_rad, throttle: o.throttle, speed_brake: o.speed_brake };
            let faults = if time >= 30.0 { fault } else { SurfaceFaults::default() };
            s = model.step(black_box(&s), &u, &faults, dt);
        }
        let wall = start.elapsed().as_secs_f64();
        black_box(&s);
        println!("{run:>4} {wall:>10.4} {:>14.0}", ticks as f64 / wall);
        rates.push(ticks as f64 / wall);
    }
    rates.sort_by(f64::total_cmp);
    design.sort_by(f64::total_cmp);
    println!("schedule design ({} points): median {:.3} s", schedule.kept().count(), design[2]);
    println!("closed_loop_steps_per_s {:.0}", rates[2]);
    println!("schedule_design_s {:.4}", design[2]);
}
