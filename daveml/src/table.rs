//! Gridded tables: n-dimensional interpolation over breakpoint sets.
//!
//! DAVE-ML 2.0 (`griddedTableDef`, `independentVarRef`): the data are listed with the *last*
//! breakpoint set changing fastest; each independent variable may be limited to `[min, max]`
//! first, and is interpolated `linear`ly (the default), or takes the value at the breakpoint at
//! or below it (`floor`) or at or above it (`ceiling`). Beyond its breakpoints, an independent
//! variable holds the end value unless `extrapolate` allows that side (`min`, `max`, `both`:
//! linear extrapolation from the end interval; `neither`, the default, holds).
//!
//! With fractions f_d of each dimension's interval, the value is the multilinear blend of the
//! 2ⁿ corners, Σ Π_d (f_d or 1 − f_d)·v_corner, computed one dimension at a time.

use crate::error::ErrorKind;

/// How an independent variable is looked up between breakpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Floor,
    Ceiling,
}

/// Which sides of the breakpoints an independent variable extrapolates beyond.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extrapolate {
    Neither,
    Min,
    Max,
    Both,
}

impl Extrapolate {
    fn below(self) -> bool {
        matches!(self, Extrapolate::Min | Extrapolate::Both)
    }
    fn above(self) -> bool {
        matches!(self, Extrapolate::Max | Extrapolate::Both)
    }
}

/// How a function looks up one of its independent variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookup {
    pub interpolation: Interpolation,
    pub extrapolate: Extrapolate,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Default for Lookup {
    fn default() -> Self {
        Self { interpolation: Interpolation::Linear, extrapolate: Extrapolate::Neither, min: None, max: None }
    }
}

/// The most dimensions a table may have (DAVE-ML sets no bound; the F-16's largest has 3).
pub const MAX_DIMENSIONS: usize = 16;

/// A table on a rectangular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Gridded {
    breakpoints: Vec<Vec<f64>>,
    strides: Vec<usize>,
    values: Vec<f64>,
}

impl Gridded {
    /// A table of `values` (last dimension fastest) over `breakpoints`, checked: each set
    /// non-empty, finite and strictly increasing, and as many values as the sets' sizes make.
    pub fn new(breakpoints: Vec<Vec<f64>>, values: Vec<f64>) -> Result<Self, ErrorKind> {
        if breakpoints.is_empty() || breakpoints.len() > MAX_DIMENSIONS {
            return Err(ErrorKind::Invalid(format!("a table has 1 to {MAX_DIMENSIONS} breakpoint sets; this one {}", breakpoints.len())));
        }
        for (d, set) in breakpoints.iter().enumerate() {
            if set.is_empty() {
                return Err(ErrorKind::Breakpoints(format!("set {} is empty", d + 1)));
            }
            if let Some(w) = set.windows(2).find(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater)) {
                return Err(ErrorKind::Breakpoints(format!("set {} has {} then {}", d + 1, w[0], w[1])));
            }
        }
        // 8 sets of 256 points make 2⁶⁴: a size past any file's is refused, not multiplied out.
        let Some(expected) = breakpoints.iter().try_fold(1usize, |n, s| n.checked_mul(s.len())) else {
            let shape = breakpoints.iter().map(|s| s.len().to_string()).collect::<Vec<_>>().join(" × ");
            return Err(ErrorKind::Invalid(format!("the breakpoints ({shape}) make more values than any table can hold; it holds {}", values.len())));
        };
        if values.len() != expected {
            let shape = breakpoints.iter().map(|s| s.len().to_string()).collect::<Vec<_>>().join(" × ");
            return Err(ErrorKind::TableSize { found: values.len(), expected, shape });
        }
        let mut strides = vec![1; breakpoints.len()];
        for d in (0..breakpoints.len() - 1).rev() {
            strides[d] = strides[d + 1] * breakpoints[d + 1].len();
        }
        Ok(Self { breakpoints, strides, values })
    }

    pub fn dimensions(&self) -> usize {
        self.breakpoints.len()
    }

    pub fn breakpoints(&self) -> &[Vec<f64>] {
        &self.breakpoints
    }

    /// The value at `x` (one coordinate a dimension), each looked up as `lookups` says.
    #[inline]
    pub fn eval(&self, x: &[f64], lookups: &[Lookup]) -> f64 {
        let n = self.breakpoints.len();
        let mut at = [(0usize, 0.0f64); MAX_DIMENSIONS];
        for d in 0..n {
            at[d] = locate(&self.breakpoints[d], x[d], &lookups[d]);
        }
        self.blend(0, 0, &at[..n])
    }

    fn blend(&self, d: usize, offset: usize, at: &[(usize, f64)]) -> f64 {
        if d == at.len() {
            return self.values[offset];
        }
        let (i, f) = at[d];
        let low = self.blend(d + 1, offset + i * self.strides[d], at);
        if f == 0.0 {
            return low;
        }
        let high = self.blend(d + 1, offset + (i + 1) * self.strides[d], at);
        low + f * (high - low)
    }
}

/// The interval index and the fraction into it of `x` over `set`.
#[inline]
fn locate(set: &[f64], x: f64, lookup: &Lookup) -> (usize, f64) {
    let mut x = x;
    if let Some(min) = lookup.min {
        x = x.max(min);
    }
    if let Some(max) = lookup.max {
        x = x.min(max);
    }
    let n = set.len();
    if n == 1 {
        return (0, 0.0);
    }
    // The interval [set[i], set[i+1]] holding x, the end intervals for x outside.
    let i = set.partition_point(|b| *b <= x).clamp(1, n - 1) - 1;
    let mut f = (x - set[i]) / (set[i + 1] - set[i]);
    if f < 0.0 && !lookup.extrapolate.below() {
        f = 0.0;
    }
    if f > 1.0 && !lookup.extrapolate.above() {
        f = 1.0;
    }
    match lookup.interpolation {
        Interpolation::Linear => (i, f),
        Interpolation::Floor => {
            if f >= 1.0 {
                (i + 1, 0.0)
            } else {
                (i, 0.0)
            }
        }
        Interpolation::Ceiling => {
            if f > 0.0 {
                (i + 1, 0.0)
            } else {
                (i, 0.0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINEAR: Lookup = Lookup { interpolation: Interpolation::Linear, extrapolate: Extrapolate::Neither, min: None, max: None };

    /// f(x, y) = 2x + 3y + xy is bilinear: the table reproduces it exactly between breakpoints.
    #[test]
    fn a_bilinear_function_is_reproduced_exactly_inside_the_grid() {
        let xs = vec![-1.0, 0.0, 2.0, 5.0];
        let ys = vec![0.0, 1.0, 4.0];
        let f = |x: f64, y: f64| 2.0 * x + 3.0 * y + x * y;
        let values = xs.iter().flat_map(|x| ys.iter().map(move |y| f(*x, *y))).collect();
        let t = Gridded::new(vec![xs, ys], values).unwrap();
        for (x, y) in [(-0.5, 0.3), (1.0, 2.5), (4.9, 3.99), (0.0, 1.0), (5.0, 4.0)] {
            assert!((t.eval(&[x, y], &[LINEAR; 2]) - f(x, y)).abs() < 1e-12, "({x}, {y})");
        }
    }

    #[test]
    fn outside_the_grid_the_end_value_holds_unless_that_side_extrapolates() {
        let t = Gridded::new(vec![vec![0.0, 1.0, 2.0]], vec![0.0, 10.0, 30.0]).unwrap();
        assert_eq!(t.eval(&[-1.0], &[LINEAR]), 0.0);
        assert_eq!(t.eval(&[3.0], &[LINEAR]), 30.0);
        let both = Lookup { extrapolate: Extrapolate::Both, ..LINEAR };
        assert_eq!(t.eval(&[-1.0], &[both]), -10.0);
        assert_eq!(t.eval(&[3.0], &[both]), 50.0);
        let max_only = Lookup { extrapolate: Extrapolate::Max, ..LINEAR };
        assert_eq!((t.eval(&[-1.0], &[max_only]), t.eval(&[3.0], &[max_only])), (0.0, 50.0));
        let limited = Lookup { extrapolate: Extrapolate::Both, max: Some(2.5), ..LINEAR };
        assert_eq!(t.eval(&[3.0], &[limited]), 40.0);
    }

    #[test]
    fn floor_and_ceiling_take_the_breakpoint_below_and_above() {
        let t = Gridded::new(vec![vec![0.0, 1.0, 2.0]], vec![0.0, 10.0, 30.0]).unwrap();
        let floor = Lookup { interpolation: Interpolation::Floor, ..LINEAR };
        let ceiling = Lookup { interpolation: Interpolation::Ceiling, ..LINEAR };
        assert_eq!((t.eval(&[1.5], &[floor]), t.eval(&[1.5], &[ceiling])), (10.0, 30.0));
        assert_eq!((t.eval(&[1.0], &[floor]), t.eval(&[1.0], &[ceiling])), (10.0, 10.0));
        assert_eq!((t.eval(&[2.0], &[floor]), t.eval(&[9.0], &[ceiling])), (30.0, 30.0));
    }

    #[test]
    fn a_table_whose_size_does_not_match_its_breakpoints_is_refused() {
        let e = Gridded::new(vec![vec![0.0, 1.0], vec![0.0, 1.0, 2.0]], vec![0.0; 5]).unwrap_err();
        assert_eq!(e, ErrorKind::TableSize { found: 5, expected: 6, shape: "2 × 3".into() });
        let e = Gridded::new(vec![vec![0.0, 1.0, 1.0]], vec![0.0; 3]).unwrap_err();
        assert_eq!(e, ErrorKind::Breakpoints("set 1 has 1 then 1".into()));
    }
}
