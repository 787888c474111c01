//! What the Dryden field costs a tick (`cargo bench -p flight --bench turbulence`): one
//! `Dryden::step` (scale lengths, intensities, four filters advanced by their exact discrete
//! equivalents, eight normal draws) against one RK4 step of the plant, which it accompanies.
//! Prints a table (the best of 7 passes over 100,000 ticks of the paper's climb).

use flight::actuators::{Controls, SurfaceFaults};
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::turbulence::{Dryden, DrydenConfig, Exceedance, Intensity};
use flight::X15;
use std::hint::black_box;
use std::time::Instant;

fn best_ns(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let t0 = Instant::now();
        for k in 0..n {
            f(k);
        }
        best = best.min(t0.elapsed().as_secs_f64() / n as f64 * 1e9);
    }
    best
}

fn main() {
    let n = 100_000;
    let dt = 0.01;
    let speed = |k: usize| 2000.0 + 28.75 * (k % 16_000) as f64 * dt;
    let altitude = |k: usize| 50_000.0 + 3.125 * (k % 16_000) as f64;
    let mut rows = Vec::new();
    for (name, intensity) in [("σ given (6 ft/s)", Intensity::Sigma([6.0; 3])), ("chart, moderate (10⁻³)", Intensity::Exceedance { level: Exceedance::MODERATE, wind_20ft_fps: None })] {
        let mut d = Dryden::new(DrydenConfig { intensity, seed: 1, span_ft: flight::aero::SPAN_FT, start_s: 0.0, end_s: None }, 50_000.0);
        rows.push((
            name,
            best_ns(n, |k| {
                black_box(d.step(k as f64 * dt, speed(k), altitude(k), dt));
            }),
        ));
    }
    let model = X15::default();
    let t = trim(&model, &TrimRequest { velocity_fps: 3000.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit }).expect("trims");
    let faults = SurfaceFaults::default();
    let controls: Controls = t.controls;
    let mut s = t.state;
    let rk4 = best_ns(n / 10, |_| s = black_box(model.step(&s, &controls, &faults, dt)));
    println!("{:<34} {:>10}", "per tick", "ns");
    for (name, ns) in rows {
        println!("{:<34} {:>10.0}", format!("Dryden::step, {name}"), ns);
    }
    println!("{:<34} {:>10.0}", "X15::step (RK4, for scale)", rk4);
}
