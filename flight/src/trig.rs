//! The arctangent of the angle of attack, computed in line instead of by a libm call.
//!
//! Why: every model evaluation takes one, for α. glibc's `atan2` is accurate and general but
//! slow for that (it saves, sets and restores the rounding mode, and the call makes the compiler
//! store and reload every live vector register: the calling convention preserves none). This one
//! takes about half the time (`cargo bench -p flight --bench trig` compares them; docs/speed.md
//! has the figures), is within 2 ulp of libm (tested), and hands anything unusual — non-finite
//! input, both arguments zero, magnitudes beyond 1e±300 — to libm.
//!
//! Method: reduce to a ratio s = num/den ∈ [0, 1] (an octant), find the segment of [0, π/4]
//! whose centre angle θ_k = kπ/32 is nearest by comparing num with den·tan of the segment
//! ends — no division, and a branch that the flight's slowly varying α predicts, so the search
//! costs next to nothing — and use
//! atan(s) = θ_k + atan(r), r = (num − t_k·den)/(den + t_k·num), t_k = tan θ_k,
//! which needs one division and leaves |atan r| ≤ π/64, where the series
//! r − r³/3 + r⁵/5 − r⁷/7 + r⁹/9 − r¹¹/11 is exact to 1.5e-17 (relative; next term r¹³/13).
//! The first segment is centred on 0 (t₀ = 0), so small angles keep their relative accuracy.

use std::f64::consts::{FRAC_PI_2, PI};

// The segment table; `scripts/fixtures/atan_segments.py` computed it (mpmath, 50 digits).
/// t_k = tan(kπ/32), rounded: the reduction points.
const T: [f64; 9] = [0.0, 0.09849140335716425, 0.198912367379658, 0.3033466836073424, 0.41421356237309503, 0.5345111359507917, 0.6681786379192989, 0.8206787908286604, 1.0];
/// θ_k = atan(t_k) of the rounded t_k, correctly rounded: the identity above is then exact.
// The table lists kπ/32 as computed; two of its entries are π/8 and π/4.
#[allow(clippy::approx_constant)]
const THETA: [f64; 9] = [0.0, 0.09817477042468103, 0.19634954084936207, 0.2945243112740431, 0.39269908169872414, 0.49087385212340523, 0.5890486225480862, 0.6872233929727672, 0.7853981633974483];
/// tan((k + ½)π/32), rounded: where segment k ends and k + 1 begins.
const BOUNDS: [f64; 8] = [0.049126849769467254, 0.14833598753834742, 0.25048696019130545, 0.3578057213145241, 0.4729647758913199, 0.5993769336819238, 0.7416505462720354, 0.9063471690191471];

/// atan2(y, x) in [−π, π], as `f64::atan2` to 2 ulp. Non-finite input, both arguments zero,
/// and the larger magnitude outside [1e-300, 1e300] go to libm.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    if !(ax < f64::INFINITY && ay < f64::INFINITY) || (ax == 0.0 && ay == 0.0) {
        return libm_atan2(y, x);
    }
    // The octant: num ≤ den, den > 0.
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    // Magnitudes where den + t·num could overflow, or t·den lose bits to subnormals: libm's.
    if !(1e-300..=1e300).contains(&den) {
        return libm_atan2(y, x);
    }
    // A branch per boundary passed, not a branch-free count: predicted, it is off the chain.
    let mut k = 0;
    while k < BOUNDS.len() && num > BOUNDS[k] * den {
        k += 1;
    }
    let t = T[k];
    let r = (num - t * den) / (den + t * num);
    // atan(r) = r + r·z·p(z), z = r², p in Estrin's scheme (a short dependency chain).
    let z = r * r;
    let z2 = z * z;
    let p = (-1.0 / 3.0 + z * (1.0 / 5.0)) + z2 * ((-1.0 / 7.0 + z * (1.0 / 9.0)) + z2 * (-1.0 / 11.0));
    let mut a = THETA[k] + (r + r * z * p);
    if swap {
        a = FRAC_PI_2 - a;
    }
    if x.is_sign_negative() {
        a = PI - a;
    }
    a.copysign(y)
}

/// The rare cases, out of line so that the common path's code holds no call.
#[cold]
#[inline(never)]
fn libm_atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(got: f64, want: f64) -> f64 {
        (got - want).abs() / (f64::EPSILON * want.abs()).max(f64::MIN_POSITIVE)
    }

    /// Against libm over every octant: a sweep of angles at magnitudes from 1e-300 to 1e300,
    /// ratios at and around each segment end and reduction point, and tiny ratios.
    #[test]
    fn atan2_is_libm_within_2_ulp() {
        let mut worst: f64 = 0.0;
        let mut check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            let e = ulps(got, want);
            assert!(e <= 2.0, "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}: {e} ulp");
            worst = worst.max(e);
        };
        for i in 0..=400_000 {
            let angle = -PI + 2.0 * PI * i as f64 / 400_000.0;
            let (s, c) = angle.sin_cos();
            for scale in [1e-300, 1e-5, 1.0, 2_000.0, 1e300] {
                check(s * scale, c * scale);
            }
        }
        for &b in BOUNDS.iter().chain(&T) {
            for d in [-1e-15, -1e-9, 0.0, 1e-9, 1e-15] {
                let s = b * (1.0 + d);
                for (y, x) in [(s, 1.0), (1.0, s), (-s, 1.0), (s, -1.0), (-1.0, -s)] {
                    check(y, x);
                }
            }
        }
        for s in [1e-300, 1e-20, 1e-10, 1e-5, 0.01] {
            check(s, 1.0);
            check(-s, 1.0);
            check(1.0, s);
        }
        // Near overflow and among subnormals (libm's there).
        for (y, x) in [(1.6e308, 1.7e308), (-1.7e308, 1.6e308), (3e-320, 4e-320), (1e-308, 3e-308), (5e-324, -1e-310)] {
            check(y, x);
        }
        eprintln!("atan2, worst: {worst:.2} ulp");
    }

    #[test]
    fn atan2_edge_cases_are_libm_s() {
        for (y, x) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (1.0, -0.0),
            (-1.0, 0.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NEG_INFINITY),
            (f64::INFINITY, f64::INFINITY),
        ] {
            assert_eq!(atan2(y, x).to_bits(), y.atan2(x).to_bits(), "atan2({y}, {x})");
        }
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
    }
}
