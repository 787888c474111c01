use flight::actuators::{Controls, SurfaceFaults};
use flight::aero::AeroInput;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::X15;
use std::hint::black_box;
use std::time::Instant;
fn time<F: FnMut(usize) -> f64>(name: &str, n: usize, mut f: F) {
    let mut acc = 0.0;
    let t = Instant::now();
    for i in 0..n { acc += f(i); }
    let ns = t.elapsed().as_secs_f64() * 1e9 / n as f64;
    black_box(acc);
    println!("{name:30} {ns:8.1} ns");
}
fn main() {
    let model = X15::default();
    let req = TrimRequest { velocity_fps: 1_936.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit };
    let t = trim(&model, &req).unwrap();
    let s = t.state;
    let c = t.controls;
    let f = SurfaceFaults::default();
    let n = 2_000_000;
    time("atmosphere", n, |i| flight::atmosphere::at_altitude_ft(black_box(60_000.0 + (i % 1000) as f64)).pressure_psf);



    time("airdata", n, |_| flight::airdata::AirData::of(black_box(&s)).mach);
    let x = AeroInput { mach: 1.9, alpha_rad: 0.07, beta_rad: 0.001, p_hat: 0.001, q_hat: 0.0001, r_hat: 0.0001, elevator_rad: -0.02, aileron_rad: 0.001, rudder_rad: 0.001, speed_brake: 0.0 };
    time("aero", n, |i| model.aero.coefficients_with_trig(black_box(&AeroInput{ mach: 1.9 + (i%100) as f64 * 1e-4, ..x}), 0.0699, 0.9975).pitch);
    time("evaluate", n, |_| model.evaluate(black_box(&s), &c, &f).derivative.weight_lb + model.evaluate(black_box(&s), &c, &f).derivative.rates_body_rad_s.x);
    time("step", n / 4, |_| model.step(black_box(&s), &c, &f, 1.0 / 120.0).weight_lb);
}
