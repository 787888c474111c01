use flight::aero::AeroInput;
use flight::actuators::{Controls, SurfaceFaults};
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;
use std::hint::black_box;
use std::time::Instant;
fn main() {
    let m = X15::default();
    let t = trim(&m, &TrimRequest { velocity_fps: 1936.0, altitude_ft: 60000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).unwrap();
    let n = 2_000_000;
    let time = |name: &str, f: &dyn Fn(usize) -> f64| {
        let s = Instant::now();
        let mut acc = 0.0;
        for i in 0..n { acc += f(i); }
        black_box(acc);
        println!("{name:>14}: {:6.1} ns", s.elapsed().as_secs_f64() * 1e9 / n as f64);
    };
    time("atmosphere", &|i| flight::atmosphere::at_altitude_ft(black_box(60000.0 + i as f64 * 1e-3)).pressure_psf);
    time("aero", &|i| m.aero.coefficients_with_trig(black_box(&AeroInput { mach: 2.0 + i as f64 * 1e-9, alpha_rad: 0.06, elevator_rad: -0.1, beta_rad: 0.001, ..Default::default() }), 0.06, 0.998).pitch);
    time("evaluate", &|i| { let mut s = t.state; s.velocity_body_fps.x += i as f64 * 1e-9; m.derivative(black_box(&s), &t.controls, &SurfaceFaults::default()).velocity_body_fps.x });
    time("airdata", &|i| { let mut s = t.state; s.velocity_body_fps.x += i as f64 * 1e-9; flight::airdata::AirData::of(black_box(&s)).mach });
    time("step", &|i| { let mut s = t.state; s.velocity_body_fps.x += i as f64 * 1e-9; m.step(black_box(&s), &t.controls, &SurfaceFaults::default(), 1.0/120.0).velocity_body_fps.x });
    let _ = Controls::default();
}
