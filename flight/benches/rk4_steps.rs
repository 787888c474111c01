//! Full-model RK4 steps per second, single thread (`cargo bench -p flight --bench rk4_steps`).
//!
//! Each step is four evaluations of the whole model: atmosphere, air data, every aerodynamic
//! table, thrust, mass, actuators and the rigid-body equations. The run is 160 s of simulated
//! flight at 1/120 s (19,200 steps, the same work as `scripts/bench/jsbsim_loop.py` asks of
//! JSBSim), flown with small elevator, aileron and rudder doublets so that every table — the
//! lateral ones too — is evaluated away from a single point, as in real flight.
//! Prints a table per variant and machine-readable lines: `simbus_steps_per_s <median>` for
//! `X15::step` (what the plant runs: the AVX2 + FMA copy where the CPU has them, see
//! `simbus_step_is_wide`) and `simbus_portable_steps_per_s` for the baseline x86-64 copy.

use flight::actuators::{Controls, SurfaceFaults};
use flight::state::State;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let model = X15::default();
    let req = TrimRequest { velocity_fps: 1_936.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit };
    let t = trim(&model, &req).expect("the benchmark point trims");
    // `X15::step` takes the AVX2 + FMA copy of the model where the CPU has them; the portable
    // copy is what any other x86-64 runs. Both are timed; the first is what the plant flies.
    let wide = X15::step_is_wide();
    let dispatched = median_rate(&t, "step", |s, c, f, dt| model.step(s, c, f, dt));
    let portable = median_rate(&t, "step_portable", |s, c, f, dt| model.step_portable(s, c, f, dt));
    println!("simbus_step_is_wide {wide}");
    println!("simbus_steps_per_s {dispatched:.0}");
    println!("simbus_portable_steps_per_s {portable:.0}");
}

/// Median steps/s over 25 runs of 19,200 steps (each run ~25 ms, so many runs: the median is
/// then steady to about 1 % on a machine with other work).
fn median_rate(t: &flight::trim::TrimPoint, name: &str, step: impl Fn(&State, &Controls, &SurfaceFaults, f64) -> State) -> f64 {
    let dt = 1.0 / 120.0;
    let steps = 19_200;
    let faults = SurfaceFaults::default();
    let mut rates = Vec::new();
    println!("{name}\n{:>4} {:>10} {:>14}", "run", "wall s", "steps/s");
    for run in 0..25 {
        let mut s = t.state;
        let start = Instant::now();
        for k in 0..steps {
            let time = k as f64 * dt;
            let doublet = |start: f64| {
                if (start..start + 1.0).contains(&time) {
                    0.01
                } else if (start + 1.0..start + 2.0).contains(&time) {
                    -0.01
                } else {
                    0.0
                }
            };
            let c = Controls { elevator_rad: t.controls.elevator_rad + doublet(1.0), aileron_rad: doublet(5.0), rudder_rad: doublet(9.0), ..t.controls };
            s = step(black_box(&s), &c, &faults, dt);
        }
        let wall = start.elapsed().as_secs_f64();
        black_box(&s);
        if run == 0 {
            let f = flight::airdata::FlightData::of(&s);
            eprintln!(
                "after 160 s: V {:.0} ft/s h {:.0} ft α {:.2}° β {:.3}° φ {:.1}° θ {:.1}°",
                f.velocity_fps,
                f.altitude_ft,
                f.alpha_rad.to_degrees(),
                f.beta_rad.to_degrees(),
                f.roll_rad.to_degrees(),
                f.pitch_rad.to_degrees()
            );
        }
        let rate = steps as f64 / wall;
        println!("{run:>4} {wall:>10.4} {rate:>14.0}");
        rates.push(rate);
    }
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}
