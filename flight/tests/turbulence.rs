//! The turbulence field against the Dryden spectra of MIL-F-8785C, written out here from the
//! specification (not from the generator's state-space form): sample variances against σ² and
//! ∫Φ, Welch power spectra against Φ (aliased to the sample rate, as any sampled record is), the
//! rotary gusts' signs against the velocity gusts' rates, and repeatability by seed.

use flight::turbulence::{Dryden, DrydenConfig, Exceedance, Intensity, HIGH_ALTITUDE_SCALE_FT};
use rustfft::{num_complex::Complex, FftPlanner};
use std::f64::consts::PI;

const SPAN_FT: f64 = 22.36;
const DT: f64 = 0.01;

/// The six components (u, v, w ft/s; p, q, r rad/s) of a record flown at constant V and h.
fn record(intensity: Intensity, seed: u64, velocity_fps: f64, altitude_ft: f64, n: usize) -> [Vec<f64>; 6] {
    let config = DrydenConfig { intensity, seed, span_ft: SPAN_FT, start_s: 0.0, end_s: None };
    let mut d = Dryden::new(config, altitude_ft);
    let mut out: [Vec<f64>; 6] = Default::default();
    for k in 0..n {
        let w = d.step(k as f64 * DT, velocity_fps, altitude_ft, DT);
        for (i, x) in w.velocity_body_fps.iter().chain(w.rates_body_rad_s.iter()).enumerate() {
            out[i].push(*x);
        }
    }
    out
}

/// MIL-F-8785C's Dryden spectra in temporal frequency ω (rad/s), one-sided (∫₀^∞ Φ dω = σ²), for
/// σ_u = σ_v = σ_w = `sigma` and L_u = L_v = L_w = `l`.
fn dryden(component: usize, omega: f64, sigma: f64, l: f64, v: f64) -> f64 {
    let b = SPAN_FT;
    let x = l * omega / v;
    let phi_u = sigma * sigma * 2.0 * l / (PI * v) / (1.0 + x * x);
    let phi_vw = sigma * sigma * l / (PI * v) * (1.0 + 3.0 * x * x) / (1.0 + x * x).powi(2);
    match component {
        0 => phi_u,
        1 | 2 => phi_vw,
        3 => sigma * sigma / (v * l) * 0.8 * (PI * l / (4.0 * b)).powf(1.0 / 3.0) / (1.0 + (4.0 * b * omega / (PI * v)).powi(2)),
        4 => (omega / v).powi(2) / (1.0 + (4.0 * b * omega / (PI * v)).powi(2)) * phi_vw,
        5 => (omega / v).powi(2) / (1.0 + (3.0 * b * omega / (PI * v)).powi(2)) * phi_vw,
        _ => unreachable!(),
    }
}

/// Φ as a record sampled every DT shows it: Σ_m Φ(|ω + m·2π/DT|).
fn aliased(component: usize, omega: f64, sigma: f64, l: f64, v: f64) -> f64 {
    let ws = 2.0 * PI / DT;
    (-20_000..=20_000).map(|m: i64| dryden(component, (omega + m as f64 * ws).abs(), sigma, l, v)).sum()
}

/// ∫₀^∞ Φ dω by the substitution ω = tan θ·s (trapezoid in θ, fine enough for 1e-6).
fn variance(component: usize, sigma: f64, l: f64, v: f64) -> f64 {
    let s = v / l;
    let n = 200_000;
    let h = (PI / 2.0) / n as f64;
    (1..n)
        .map(|i| {
            let th = i as f64 * h;
            let om = s * th.tan();
            dryden(component, om, sigma, l, v) * s / th.cos().powi(2)
        })
        .sum::<f64>()
        * h
}

/// Welch's estimate, one-sided per rad/s: Hann segments of `len`, half overlapping.
fn welch(x: &[f64], len: usize) -> Vec<f64> {
    let window: Vec<f64> = (0..len).map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / len as f64).cos()).collect();
    let power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(len);
    let mut sum = vec![0.0; len / 2 + 1];
    let mut segments = 0;
    let mut start = 0;
    while start + len <= x.len() {
        let mut buf: Vec<Complex<f64>> = x[start..start + len].iter().zip(&window).map(|(a, w)| Complex::new(a * w, 0.0)).collect();
        fft.process(&mut buf);
        for (s, c) in sum.iter_mut().zip(&buf) {
            *s += c.norm_sqr();
        }
        segments += 1;
        start += len / 2;
    }
    // |X|²/Σw² is the DTFT of the autocorrelation; one-sided per rad/s: ×DT/π.
    sum.iter().map(|s| s / (segments as f64 * power) * DT / PI).collect()
}

fn sample_variance(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    x.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n
}

const NAMES: [&str; 6] = ["u", "v", "w", "p", "q", "r"];

#[test]
fn sample_variances_and_spectra_match_the_dryden_forms() {
    let (sigma, v, h) = (6.0, 3000.0, 60_000.0);
    let l = HIGH_ALTITUDE_SCALE_FT;
    let n = 1 << 18;
    let rec = record(Intensity::Sigma([sigma; 3]), 11, v, h, n);
    for (c, x) in rec.iter().enumerate() {
        let want = variance(c, sigma, l, v);
        if c < 3 {
            assert!((want - sigma * sigma).abs() < 1e-4 * sigma * sigma, "∫Φ_{} = {want}", NAMES[c]);
        }
        let got = sample_variance(x);
        // 2,621 s of flight through a field of correlation L/V ≈ 0.6 s: the sample variance of a
        // velocity gust scatters by ~2 % (1σ); the rotary gusts decorrelate faster.
        let tol = if c < 3 { 0.08 } else { 0.05 };
        eprintln!("{}: sample variance {got:.6e}, Dryden {want:.6e} ({:+.2} %)", NAMES[c], 100.0 * (got / want - 1.0));
        assert!((got / want - 1.0).abs() < tol, "{}: variance {got} vs {want}", NAMES[c]);
    }

    let len = 2048;
    let resolution = 2.0 * PI / (len as f64 * DT);
    for (c, x) in rec.iter().enumerate() {
        let est = welch(x, len);
        let mut worst: f64 = 0.0;
        // Bands of 11 bins from 4 bins up (the Hann window's main lobe is 2 bins) to near Nyquist,
        // a factor 1.6 apart; each band's mean against the aliased specification's.
        let mut centre = 8usize;
        while centre + 5 < len / 2 {
            let bins = centre - 5..=centre + 5;
            let got: f64 = bins.clone().map(|k| est[k]).sum::<f64>() / 11.0;
            let want: f64 = bins.map(|k| aliased(c, k as f64 * resolution, sigma, l, v)).sum::<f64>() / 11.0;
            let e = got / want - 1.0;
            worst = worst.max(e.abs());
            // 255 half-overlapping segments and 11 bins: the band mean scatters by ~2 % (1σ).
            assert!(e.abs() < 0.12, "{} at {:.2} rad/s: Welch {got:.4e}, Dryden {want:.4e} ({:+.1} %)", NAMES[c], centre as f64 * resolution, 100.0 * e);
            centre = (centre as f64 * 1.6) as usize;
        }
        eprintln!("{}: worst band {:.1} % off the Dryden spectrum", NAMES[c], 100.0 * worst);
    }
}

#[test]
fn the_rotary_gusts_are_the_gradients_of_the_velocity_gusts() {
    // q_g = −∂w_g/∂x and r_g = ∂v_g/∂x (Etkin): in a frozen field flown at V, q_g follows
    // −ẇ_g/V and r_g follows v̇_g/V (filtered by the span's lag), so each correlates with the
    // velocity gust's finite difference with that sign.
    let v = 2500.0;
    let rec = record(Intensity::Sigma([8.0; 3]), 5, v, 70_000.0, 1 << 16);
    let corr = |a: &[f64], b: &[f64]| {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum::<f64>() / n;
        cov / (sample_variance(a) * sample_variance(b)).sqrt()
    };
    let rate = |x: &[f64]| x.windows(2).map(|w| (w[1] - w[0]) / (DT * v)).collect::<Vec<f64>>();
    let (dw, dv) = (rate(&rec[2]), rate(&rec[1]));
    let cq = corr(&rec[4][1..], &dw.iter().map(|x| -x).collect::<Vec<_>>());
    let cr = corr(&rec[5][1..], &dv);
    eprintln!("corr(q_g, −ẇ_g/V) = {cq:.3}, corr(r_g, v̇_g/V) = {cr:.3}");
    assert!(cq > 0.5 && cr > 0.5, "{cq} {cr}");
    // p_g is independent of the others.
    assert!(corr(&rec[3], &rec[2]).abs() < 0.05);
}

#[test]
fn the_chart_intensity_follows_altitude_and_a_seed_repeats() {
    let moderate = Intensity::Exceedance { level: Exceedance::MODERATE, wind_20ft_fps: None };
    let a = record(moderate, 9, 3000.0, 35_000.0, 1 << 17);
    // MIL-F-8785C fig. 7: moderate (10⁻³) is 5.0 ft/s at 35,000 ft.
    let s = sample_variance(&a[2]).sqrt();
    assert!((s / 5.0 - 1.0).abs() < 0.06, "σ_w {s}");
    assert_eq!(a, record(moderate, 9, 3000.0, 35_000.0, 1 << 17));
    assert_ne!(a[0], record(moderate, 10, 3000.0, 35_000.0, 1 << 17)[0]);
    // Above 65,000 ft moderate turbulence is still air by the chart.
    let high = record(moderate, 9, 3000.0, 70_000.0, 100);
    assert!(high.iter().all(|c| c.iter().all(|x| *x == 0.0)));
}
