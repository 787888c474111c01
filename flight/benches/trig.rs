//! The in-line arctangent against libm's (`cargo bench -p flight --bench trig`): time per call
//! when calls are independent (throughput) and when each waits on the one before (latency), over
//! the angles the X-15 flies (α from 4° to 5°). Prints a table.

use std::hint::black_box;
use std::time::Instant;

fn main() {
    let n = 1 << 20;
    let ys: Vec<f64> = (0..n).map(|i| 0.07 + (i % 1023) as f64 * 1e-5).collect();
    let xs: Vec<f64> = (0..n).map(|i| 1.0 + (i % 511) as f64 * 1e-6).collect();
    let mut out = vec![0.0; n];
    let throughput = |f: &dyn Fn(f64, f64) -> f64, out: &mut Vec<f64>| {
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let t0 = Instant::now();
            for i in 0..n {
                out[i] = f(ys[i], xs[i]);
            }
            black_box(&out);
            best = best.min(t0.elapsed().as_secs_f64() / n as f64 * 1e9);
        }
        best
    };
    let latency = |f: &dyn Fn(f64, f64) -> f64| {
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let t0 = Instant::now();
            let mut a = 0.07;
            for i in 0..n {
                a = f(a * 1e-3 + 0.07 + (i & 7) as f64 * 1e-4, black_box(1.0));
            }
            black_box(a);
            best = best.min(t0.elapsed().as_secs_f64() / n as f64 * 1e9);
        }
        best
    };
    let libm = |y: f64, x: f64| y.atan2(x);
    let inline = |y: f64, x: f64| flight::trig::atan2(y, x);
    println!("{:<22} {:>16} {:>14}", "atan2", "independent, ns", "chained, ns");
    println!("{:<22} {:>16.1} {:>14.1}", "libm (f64::atan2)", throughput(&libm, &mut out), latency(&libm));
    println!("{:<22} {:>16.1} {:>14.1}", "flight::trig::atan2", throughput(&inline, &mut out), latency(&inline));
}
