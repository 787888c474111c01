//! Monotone piecewise-cubic Hermite interpolation (Fritsch–Carlson / PCHIP).
//!
//! The aerodynamic data are sparse tables read off NASA figures. Linear interpolation would put
//! a slope kink at every Mach breakpoint, which numerical linearization would see as a jump in the
//! derivatives; a natural cubic spline would overshoot between points. PCHIP is C¹, passes
//! through every datum and never overshoots, so it is the interpolant used for all Mach tables.
//! Outside the data the argument is clamped to the nearest end (the value is held) and the caller
//! is told, so extrapolation is never silent.

/// A 1-D monotone cubic interpolant over strictly increasing breakpoints.
#[derive(Debug, Clone)]
pub struct Pchip {
    x: Vec<f64>,
    y: Vec<f64>,
    slope: Vec<f64>,
}

impl Pchip {
    /// Builds the interpolant. `x` must be strictly increasing and `x`, `y` of equal length ≥ 1;
    /// these are the model's own compiled-in tables, so a violation is a programming error.
    pub fn new(x: &[f64], y: &[f64]) -> Self {
        assert_eq!(x.len(), y.len(), "table x/y lengths differ");
        assert!(!x.is_empty(), "empty table");
        assert!(x.windows(2).all(|w| w[1] > w[0]), "table breakpoints not increasing: {x:?}");
        let mut slope = vec![0.0; x.len()];
        slopes(x, y, &mut slope);
        Self { x: x.to_vec(), y: y.to_vec(), slope }
    }

    /// The breakpoints' range.
    pub fn range(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// Value at `x`, clamped to the data range, and whether `x` was inside it.
    pub fn eval(&self, x: f64) -> (f64, bool) {
        hermite(&self.x, &self.y, &self.slope, x)
    }
}

/// Maximum table length [`eval_unprepared`] handles without allocating.
pub const MAX_UNPREPARED: usize = 16;

/// PCHIP value at `xq` of data whose slopes are not precomputed (a column assembled on the fly,
/// e.g. one value per Mach row of a 2-D table). Allocation-free for up to [`MAX_UNPREPARED`] points.
pub fn eval_unprepared(x: &[f64], y: &[f64], xq: f64) -> (f64, bool) {
    let n = x.len();
    assert!(n <= MAX_UNPREPARED && n == y.len() && n > 0, "bad unprepared table");
    let mut slope = [0.0; MAX_UNPREPARED];
    slopes(x, y, &mut slope[..n]);
    hermite(x, y, &slope[..n], xq)
}

/// PCHIP node slopes: weighted harmonic mean of adjacent secants (Fritsch & Butland 1984),
/// zero at local extrema, limited one-sided three-point formula at the ends.
fn slopes(x: &[f64], y: &[f64], slope: &mut [f64]) {
    let n = x.len();
    let secant = |k: usize| (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
    match n {
        1 => slope[0] = 0.0,
        2 => {
            let d = secant(0);
            slope[0] = d;
            slope[1] = d;
        }
        _ => {
            for k in 1..n - 1 {
                let (d0, d1) = (secant(k - 1), secant(k));
                slope[k] = if d0 * d1 <= 0.0 {
                    0.0
                } else {
                    let (h0, h1) = (x[k] - x[k - 1], x[k + 1] - x[k]);
                    let w1 = 2.0 * h1 + h0;
                    let w2 = h1 + 2.0 * h0;
                    (w1 + w2) / (w1 / d0 + w2 / d1)
                };
            }
            slope[0] = end_slope(x[1] - x[0], x[2] - x[1], secant(0), secant(1));
            slope[n - 1] =
                end_slope(x[n - 1] - x[n - 2], x[n - 2] - x[n - 3], secant(n - 2), secant(n - 3));
        }
    }
}

/// Cubic Hermite evaluation with the argument clamped to the breakpoints' range.
fn hermite(x: &[f64], y: &[f64], slope: &[f64], xq: f64) -> (f64, bool) {
    let n = x.len();
    let (lo, hi) = (x[0], x[n - 1]);
    let inside = (lo..=hi).contains(&xq);
    if n == 1 {
        return (y[0], inside);
    }
    let xc = xq.clamp(lo, hi);
    let k = x[1..n - 1].iter().position(|&b| xc < b).unwrap_or(n - 2);
    let h = x[k + 1] - x[k];
    let t = (xc - x[k]) / h;
    let (t2, t3) = (t * t, t * t * t);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    (h00 * y[k] + h10 * h * slope[k] + h01 * y[k + 1] + h11 * h * slope[k + 1], inside)
}

/// One-sided three-point end slope, limited to keep monotonicity (the PCHIP end rule).
fn end_slope(h0: f64, h1: f64, d0: f64, d1: f64) -> f64 {
    let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if s * d0 <= 0.0 {
        0.0
    } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
        3.0 * d0
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_data_and_clamps() {
        let p = Pchip::new(&[0.0, 1.0, 3.0, 4.0], &[0.0, 2.0, 2.5, 10.0]);
        for (x, y) in [(0.0, 0.0), (1.0, 2.0), (3.0, 2.5), (4.0, 10.0)] {
            assert!((p.eval(x).0 - y).abs() < 1e-12);
        }
        assert_eq!(p.eval(-1.0), (0.0, false));
        assert_eq!(p.eval(5.0), (10.0, false));
    }

    #[test]
    fn unprepared_matches_prepared() {
        let (x, y) = ([0.6, 0.9, 1.1, 1.4, 2.0, 3.0], [0.07, 0.08, 0.13, 0.11, 0.09, 0.07]);
        let p = Pchip::new(&x, &y);
        for i in 0..50 {
            let q = 0.5 + i as f64 * 0.06;
            assert_eq!(p.eval(q), eval_unprepared(&x, &y, q));
        }
    }

    #[test]
    fn is_monotone_between_monotone_data() {
        let p = Pchip::new(&[0.0, 1.0, 2.0, 3.0], &[0.0, 0.1, 5.0, 5.1]);
        let mut last = f64::NEG_INFINITY;
        for i in 0..=300 {
            let v = p.eval(i as f64 * 0.01).0;
            assert!(v >= last - 1e-12);
            last = v;
        }
    }

    #[test]
    fn reproduces_linear_data_exactly_and_is_c1() {
        let p = Pchip::new(&[0.0, 1.0, 2.5, 4.0], &[1.0, 3.0, 6.0, 9.0]);
        assert!((p.eval(1.7).0 - 4.4).abs() < 1e-12);
        // C¹ at an interior breakpoint: one-sided difference quotients agree.
        let q = Pchip::new(&[0.0, 1.0, 2.0, 4.0], &[0.0, 1.0, 0.5, 3.0]);
        let e = 1e-6;
        let left = (q.eval(2.0).0 - q.eval(2.0 - e).0) / e;
        let right = (q.eval(2.0 + e).0 - q.eval(2.0).0) / e;
        assert!((left - right).abs() < 1e-4);
    }
}
