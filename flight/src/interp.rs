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

    /// The interpolant's derivative at `x` (the cubic's own, continuous: PCHIP is C¹); 0 outside
    /// the data range, where the value is held.
    pub fn slope_at(&self, x: f64) -> f64 {
        let n = self.x.len();
        if n == 1 || !(self.x[0]..=self.x[n - 1]).contains(&x) {
            return 0.0;
        }
        let k = self.x[1..n - 1].partition_point(|&b| b <= x);
        let h = self.x[k + 1] - self.x[k];
        let t = (x - self.x[k]) / h;
        let t2 = t * t;
        // d/dx of the Hermite basis: the h00, h01 weights carry 1/h, h10, h11 multiply h·m.
        let d00 = (6.0 * t2 - 6.0 * t) / h;
        let d10 = 3.0 * t2 - 4.0 * t + 1.0;
        let d01 = (-6.0 * t2 + 6.0 * t) / h;
        let d11 = 3.0 * t2 - 2.0 * t;
        d00 * self.y[k] + d10 * self.slope[k] + d01 * self.y[k + 1] + d11 * self.slope[k + 1]
    }
}

/// Breakpoints shared by several tables, so that one evaluation locates the segment and builds
/// the Hermite basis once for all of them (the aerodynamics evaluate 58 Mach curves per call).
#[derive(Debug, Clone)]
pub struct Grid {
    x: Vec<f64>,
    /// 1/(x_k+1 − x_k) per segment: evaluation multiplies instead of dividing.
    inverse_width: Vec<f64>,
}

/// The cubic Hermite basis at one argument of a [`Grid`]: weights of y_k, m_k, y_k+1, m_k+1.
#[derive(Debug, Clone, Copy)]
pub struct Basis {
    k: usize,
    pub w: [f64; 4],
    /// Whether the argument was inside the grid (else it was clamped).
    pub inside: bool,
}

/// Values and PCHIP slopes of one table on a [`Grid`].
#[derive(Debug, Clone)]
pub struct Curve {
    y: Vec<f64>,
    m: Vec<f64>,
}

impl Grid {
    pub fn new(x: &[f64]) -> Self {
        assert!(x.len() >= 2 && x.windows(2).all(|w| w[1] > w[0]), "grid breakpoints not increasing: {x:?}");
        let inverse_width = x.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        Self { x: x.to_vec(), inverse_width }
    }

    pub fn points(&self) -> &[f64] {
        &self.x
    }

    /// The basis at `xq`, clamped to the grid.
    #[inline]
    pub fn basis(&self, xq: f64) -> Basis {
        let (k, t, h, inside) = self.locate(xq);
        // H00 = 2t³ − 3t² + 1, H10 = t(t − 1)², H01 = t²(3 − 2t), H11 = t²(t − 1), factored so
        // that each weight is three dependent operations from t: the whole table pass waits on them.
        let (t2, s) = (t * t, t - 1.0);
        let w2 = t2 * (3.0 - 2.0 * t);
        Basis { k, w: [1.0 - w2, (t * h) * (s * s), w2, t2 * (s * h)], inside }
    }

    /// Segment k, local coordinate t ∈ [0, 1], segment width, and whether `xq` was inside.
    ///
    /// The segment is found by a binary search with branches, not by computing an index from
    /// `xq`: the argument (Mach number, weight) moves little between evaluations, so the
    /// branches are predicted and everything that only needs the segment — the loads of its
    /// table rows — starts without waiting for `xq`. A computed index (a float-to-integer
    /// conversion and a dependent load) would sit on the evaluation's serial chain.
    #[inline(always)]
    fn locate(&self, xq: f64) -> (usize, f64, f64, bool) {
        let x = &self.x;
        let n = x.len();
        let (lo, hi) = (x[0], x[n - 1]);
        let inside = xq >= lo && xq <= hi;
        let xc = if xq < lo {
            lo
        } else if xq > hi {
            hi
        } else {
            xq
        };
        // The last k in 0..n−1 with x[k] ≤ xc (segment n−2 takes the upper end).
        let (mut k, mut top) = (0, n - 2);
        while k < top {
            let mid = (k + top).div_ceil(2);
            if xc >= x[mid] {
                k = mid;
            } else {
                top = mid - 1;
            }
        }
        (k, (xc - x[k]) * self.inverse_width[k], x[k + 1] - x[k], inside)
    }

    /// Value and slope at `x` of a curve on this grid, taken from the cubic of the segment that
    /// contains `inside` (so the slope is one-sided where the curve has a break); outside the grid
    /// the curve is held, with zero slope.
    fn value_and_slope(&self, c: &Curve, x: f64, inside: f64) -> (f64, f64) {
        let p = &self.x;
        let n = p.len();
        if inside <= p[0] {
            return (c.y[0], 0.0);
        }
        if inside >= p[n - 1] {
            return (c.y[n - 1], 0.0);
        }
        let k = p[1..n - 1].iter().position(|&b| inside < b).unwrap_or(n - 2);
        let h = p[k + 1] - p[k];
        let t = (x - p[k]) / h;
        let (t2, t3) = (t * t, t * t * t);
        let value = (2.0 * t3 - 3.0 * t2 + 1.0) * c.y[k] + (t3 - 2.0 * t2 + t) * h * c.m[k] + (-2.0 * t3 + 3.0 * t2) * c.y[k + 1] + (t3 - t2) * h * c.m[k + 1];
        let slope = ((6.0 * t2 - 6.0 * t) * c.y[k] + (-6.0 * t2 + 6.0 * t) * c.y[k + 1]) / h + (3.0 * t2 - 4.0 * t + 1.0) * c.m[k] + (3.0 * t2 - 2.0 * t) * c.m[k + 1];
        (value, slope)
    }

    /// A curve of values and node slopes on this grid, all finite.
    pub fn curve_with_slopes(&self, y: &[f64], m: &[f64]) -> Curve {
        assert!(y.len() == self.x.len() && m.len() == y.len(), "curve does not fit its grid");
        assert!(y.iter().chain(m).all(|v| v.is_finite()), "non-finite curve data");
        Curve { y: y.to_vec(), m: m.to_vec() }
    }

    /// A curve of values on this grid (one per breakpoint, all finite).
    pub fn curve(&self, y: &[f64]) -> Curve {
        assert!(y.len() == self.x.len() && y.iter().all(|v| v.is_finite()), "curve does not fit its grid: {y:?}");
        let mut m = vec![0.0; y.len()];
        slopes(&self.x, y, &mut m);
        Curve { y: y.to_vec(), m }
    }
}

impl Basis {
    /// The segment the argument fell in (breakpoints k and k + 1).
    pub fn segment(&self) -> usize {
        self.k
    }
}

impl Curve {
    /// The curve's value at a basis of its grid.
    #[inline]
    pub fn at(&self, b: &Basis) -> f64 {
        let k = b.k;
        (b.w[0] * self.y[k] + b.w[1] * self.m[k]) + (b.w[2] * self.y[k + 1] + b.w[3] * self.m[k + 1])
    }
}

/// Most curves one [`CurveSet`] holds.
pub const MAX_CURVES: usize = 64;

/// Every curve tabulated on one grid, evaluated together: one segment search, one basis and one
/// fused pass over contiguous data per evaluation, however many tables share the grid.
#[derive(Debug, Clone)]
pub struct CurveSet {
    grid: Grid,
    n: usize,
    /// Segment-major, and within a segment four rows of n: y_k, m_k, y_k+1, m_k+1 of every
    /// curve. An evaluation is then four multiply-adds of whole rows (vectorised across curves,
    /// no horizontal sums) over one contiguous block.
    segments: Vec<f64>,
}

impl CurveSet {
    /// One curve per entry of `curves`, each with one finite value per breakpoint.
    pub fn new(grid: Grid, curves: &[Vec<f64>]) -> Self {
        let n = curves.len();
        assert!(n <= MAX_CURVES, "at most {MAX_CURVES} curves per set");
        let nk = grid.points().len();
        let built: Vec<Curve> = curves.iter().map(|v| grid.curve(v)).collect();
        let mut segments = Vec::with_capacity((nk - 1) * n);
        for k in 0..nk - 1 {
            for c in &built {
                segments.push([c.y[k], c.m[k], c.y[k + 1], c.m[k + 1]]);
            }
        }
        Self::from_segments(grid, n, &segments)
    }

    /// Curves tabulated on different grids, represented *exactly* on the union of their
    /// breakpoints: between two union breakpoints each curve is a single cubic of its own grid
    /// (or a held constant outside it), and a cubic is reproduced exactly by Hermite data at its
    /// ends. Segment-wise end slopes keep the slope break where a curve starts being held.
    pub fn union(curves: &[(&Grid, &Curve)]) -> Self {
        let n = curves.len();
        assert!(n <= MAX_CURVES, "at most {MAX_CURVES} curves per set");
        let mut points: Vec<f64> = curves.iter().flat_map(|(g, _)| g.points().iter().copied()).collect();
        points.sort_by(f64::total_cmp);
        points.dedup();
        let grid = Grid::new(&points);
        let mut segments = Vec::with_capacity((points.len() - 1) * n);
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            for (g, c) in curves {
                let (ya, ma) = g.value_and_slope(c, a, 0.5 * (a + b));
                let (yb, mb) = g.value_and_slope(c, b, 0.5 * (a + b));
                segments.push([ya, ma, yb, mb]);
            }
        }
        Self::from_segments(grid, n, &segments)
    }

    /// The set from per-(segment, curve) Hermite data `[y_k, m_k, y_k+1, m_k+1]`, segment-major.
    fn from_segments(grid: Grid, n: usize, data: &[[f64; 4]]) -> Self {
        let mut segments = Vec::with_capacity(data.len() * 4);
        for block in data.chunks(n) {
            for row in 0..4 {
                segments.extend(block.iter().map(|d| d[row]));
            }
        }
        Self { grid, n, segments }
    }

    /// The four rows (y_k, m_k, y_k+1, m_k+1 of every curve) of segment `k`.
    #[inline(always)]
    fn rows(&self, k: usize) -> (&[f64], &[f64], &[f64], &[f64]) {
        let n = self.n;
        let block = &self.segments[4 * n * k..4 * n * (k + 1)];
        let (y0, rest) = block.split_at(n);
        let (m0, rest) = rest.split_at(n);
        let (y1, m1) = rest.split_at(n);
        (y0, m0, y1, m1)
    }

    /// `out[c]` for the first `out.len()` curves at a basis.
    #[inline(always)]
    fn fill(&self, b: &Basis, out: &mut [f64]) {
        let (y0, m0, y1, m1) = self.rows(b.k);
        let [w0, w1, w2, w3] = b.w;
        for ((((o, &a), &b), &c), &d) in out.iter_mut().zip(y0).zip(m0).zip(y1).zip(m1) {
            // Paired sums: two dependent additions after the products, not three.
            *o = (w0 * a + w1 * b) + (w2 * c + w3 * d);
        }
    }

    /// Number of curves.
    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// All curves at `x` (clamped to the grid) into `out` (at least [`CurveSet::len`] long),
    /// and whether `x` was inside the grid. Writing into the caller's buffer spares a copy of
    /// the whole array per call.
    #[inline]
    pub fn eval_into(&self, x: f64, out: &mut [f64]) -> bool {
        let b = self.grid.basis(x);
        self.fill(&b, out);
        b.inside
    }

    /// The basis at `x`, for [`CurveSet::eval_first`] and [`CurveSet::value`].
    #[inline]
    pub fn basis(&self, x: f64) -> Basis {
        self.grid.basis(x)
    }

    /// The first `out.len()` curves at a basis.
    #[inline]
    pub fn eval_first(&self, b: &Basis, out: &mut [f64]) {
        self.fill(b, out);
    }

    /// All curves at `x`, as an array (see [`CurveSet::eval_into`]).
    pub fn eval(&self, x: f64) -> ([f64; MAX_CURVES], bool) {
        let mut out = [0.0; MAX_CURVES];
        let inside = self.eval_into(x, &mut out);
        (out, inside)
    }
}

/// Fills `NAN` cells of a row by holding the nearest finite value (tables whose bands stop
/// short of the full Mach range are held constant beyond their last datum).
pub fn hold_missing(y: &[f64]) -> Vec<f64> {
    let first = y.iter().position(|v| v.is_finite()).expect("a row with no data");
    let mut out = y.to_vec();
    let mut last = y[first];
    for v in out.iter_mut() {
        if v.is_finite() {
            last = *v;
        } else {
            *v = last;
        }
    }
    for v in out[..first].iter_mut() {
        *v = y[first];
    }
    out
}

/// PCHIP node slopes: weighted harmonic mean of adjacent secants (Fritsch & Butland 1984),
/// zero at local extrema, limited one-sided three-point formula at the ends.
pub fn slopes(x: &[f64], y: &[f64], slope: &mut [f64]) {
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
            slope[n - 1] = end_slope(x[n - 1] - x[n - 2], x[n - 2] - x[n - 3], secant(n - 2), secant(n - 3));
        }
    }
}

/// Cubic Hermite evaluation with the argument clamped to the breakpoints' range.
pub fn hermite(x: &[f64], y: &[f64], slope: &[f64], xq: f64) -> (f64, bool) {
    let n = x.len();
    let (lo, hi) = (x[0], x[n - 1]);
    let inside = (lo..=hi).contains(&xq);
    if n == 1 {
        return (y[0], inside);
    }
    let xc = xq.clamp(lo, hi);
    // Binary search: a command may have thousands of waypoints (the same segment as a linear
    // scan's first breakpoint above xc).
    let k = x[1..n - 1].partition_point(|&b| b <= xc);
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
    fn the_slope_is_the_derivative_of_the_value_and_matches_the_data_slopes_at_breakpoints() {
        let x = [0.0, 1.0, 2.5, 4.0, 7.0];
        let y = [0.0, 2.0, 2.2, 6.0, 6.5];
        let p = Pchip::new(&x, &y);
        for q in (1..699).map(|i| f64::from(i) * 0.01) {
            let h = 1e-6;
            let fd = (p.eval(q + h).0 - p.eval(q - h).0) / (2.0 * h);
            // At a breakpoint the second derivative jumps, so the difference is first order there.
            assert!((p.slope_at(q) - fd).abs() < 1e-5, "x = {q}: {} vs {fd}", p.slope_at(q));
        }
        for (k, &b) in x.iter().enumerate() {
            assert!((p.slope_at(b) - p.slope[k]).abs() < 1e-12, "at breakpoint {b}");
        }
        assert_eq!((p.slope_at(-1.0), p.slope_at(8.0)), (0.0, 0.0));
    }

    /// The segment by binary search is the linear scan's (the first breakpoint above x), at
    /// every breakpoint, between them and outside, on 10,000 uneven breakpoints.
    #[test]
    fn the_binary_search_finds_the_same_segment_as_a_linear_scan() {
        let x: Vec<f64> = (0..10_000).map(|i| f64::from(i) + 0.3 * (f64::from(i) * 0.7).sin()).collect();
        let y: Vec<f64> = x.iter().map(|v| (v * 0.01).sin()).collect();
        let p = Pchip::new(&x, &y);
        let linear = |xq: f64| {
            let xc = xq.clamp(x[0], x[x.len() - 1]);
            x[1..x.len() - 1].iter().position(|&b| xc < b).unwrap_or(x.len() - 2)
        };
        for q in (-20..200_020).map(|i| f64::from(i) * 0.05) {
            let k = linear(q);
            let xc = q.clamp(x[0], x[x.len() - 1]);
            assert_eq!(x[1..x.len() - 1].partition_point(|&b| b <= xc), k, "x = {q}");
            assert!(p.eval(q).0.is_finite());
        }
        for &b in &x {
            assert!((p.eval(b).0 - (b * 0.01).sin()).abs() < 1e-12);
        }
    }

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
    fn shared_grid_matches_the_one_table_interpolant() {
        let x = [0.6, 0.8, 1.0, 1.2, 1.5, 2.0];
        let y = [-11.0, -13.0, -20.0, -14.0, -9.0, -6.5];
        let (p, g) = (Pchip::new(&x, &y), Grid::new(&x));
        let c = g.curve(&y);
        for i in 0..60 {
            let q = 0.5 + i as f64 * 0.03;
            assert!((p.eval(q).0 - c.at(&g.basis(q))).abs() < 1e-12);
        }
        assert_eq!(hold_missing(&[f64::NAN, 1.0, 2.0, f64::NAN]), vec![1.0, 1.0, 2.0, 2.0]);
    }

    #[test]
    fn lookup_finds_the_segment_of_every_point() {
        let x = [0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 5.8, 6.0, 8.0];
        let g = Grid::new(&x);
        for i in 0..=10_000 {
            let q = 0.5 + i as f64 * 8e-4;
            let qc = q.clamp(0.6, 8.0);
            let k = g.basis(q).segment();
            assert!(x[k] <= qc && (qc < x[k + 1] || k == x.len() - 2), "{q} in segment {k}");
        }
    }

    #[test]
    fn union_set_reproduces_each_curve_exactly() {
        let (xa, xb) = ([0.6, 0.8, 1.0, 1.5, 2.0, 6.0], [0.8, 2.0, 3.0, 8.0]);
        let (ya, yb) = ([1.0, 3.0, 2.0, 2.5, 4.0, 1.0], [-0.3, -0.2, -0.16, -0.08]);
        let (ga, gb) = (Grid::new(&xa), Grid::new(&xb));
        let (ca, cb) = (ga.curve(&ya), gb.curve(&yb));
        let set = CurveSet::union(&[(&ga, &ca), (&gb, &cb)]);
        let (pa, pb) = (Pchip::new(&xa, &ya), Pchip::new(&xb, &yb));
        for i in 0..200 {
            let q = 0.4 + i as f64 * 0.043;
            let (v, _) = set.eval(q);
            assert!((v[0] - pa.eval(q).0).abs() < 1e-12, "a at {q}: {} vs {}", v[0], pa.eval(q).0);
            assert!((v[1] - pb.eval(q).0).abs() < 1e-12, "b at {q}: {} vs {}", v[1], pb.eval(q).0);
        }
    }

    #[test]
    fn curve_set_matches_separate_curves() {
        let x = [2.0, 3.0, 4.0, 5.0, 6.0, 8.0];
        let a = vec![-0.290, -0.207, -0.160, -0.128, -0.107, -0.077];
        let b = vec![-0.85, -1.34, -1.49, -1.52, -1.52, -1.46];
        let set = CurveSet::new(Grid::new(&x), &[a.clone(), b.clone()]);
        let (pa, pb) = (Pchip::new(&x, &a), Pchip::new(&x, &b));
        for i in 0..80 {
            let q = 1.5 + i as f64 * 0.1;
            let (v, inside) = set.eval(q);
            assert_eq!(inside, (2.0..=8.0).contains(&q));
            assert!((v[0] - pa.eval(q).0).abs() < 1e-12 && (v[1] - pb.eval(q).0).abs() < 1e-12);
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
