//! How far a trace is from the consensus of NASA's check-case simulations.
//!
//! The check cases' reference is several independent simulations' outputs, not one answer. On
//! the data's 0.1 s grid, for each compared variable: the consensus is the median of the
//! simulations that published it at that time; each simulation's distance is the RMS over time
//! of its difference from the consensus; a trace meets the target when its own RMS distance is
//! no larger than the farthest simulation's. Angles that wrap (heading, roll) are compared on
//! the circle: each value is taken within ±180° of the first simulation's, the median of those,
//! the differences wrapped into (−180°, 180°].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Samples a second on the reference's grid.
pub const SAMPLES_PER_S: f64 = 10.0;

/// The columns compared on the circle.
pub const WRAPPED: [&str; 2] = ["eulerAngle_deg_Yaw", "eulerAngle_deg_Roll"];

/// One simulation's (or simbus's) trace: each column's values on the grid (None where the trace
/// has no row at that time).
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub name: String,
    pub columns: BTreeMap<String, Vec<Option<f64>>>,
    /// The time of its last row, s (a reference's may run past the grid it is read on).
    pub span_s: f64,
}

/// A reference file that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}: {why}")]
pub struct TraceError {
    pub file: PathBuf,
    pub line: usize,
    pub why: String,
}

impl Trace {
    /// A CSV of a header (with `time`) and rows of numbers, on a grid of `samples` points from 0 s.
    pub fn parse(name: &str, text: &str, file: &Path, samples: usize) -> Result<Trace, TraceError> {
        let err = |line: usize, why: String| TraceError { file: file.to_path_buf(), line, why };
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().ok_or_else(|| err(1, "empty".into()))?.split(',').map(str::trim).collect();
        let time = header.iter().position(|h| *h == "time").ok_or_else(|| err(1, "no `time` column".into()))?;
        let mut columns: BTreeMap<String, Vec<Option<f64>>> = header.iter().map(|h| (h.to_string(), vec![None; samples])).collect();
        if columns.len() != header.len() {
            return Err(err(1, "a column is named twice".into()));
        }
        // A reference is a trace: times finite and increasing, every value finite, and it covers
        // the grid it is measured on (a file that does not is not the published data).
        let mut last_t = f64::NEG_INFINITY;
        let mut on_grid = vec![false; samples];
        for (i, line) in lines.enumerate() {
            let row = i + 2;
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != header.len() {
                return Err(err(row, format!("{} values, the header names {}", cells.len(), header.len())));
            }
            let value = |c: &str| match c.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(err(row, format!("{v} is not a finite number"))),
                Err(_) => Err(err(row, format!("{c:?} is not a number"))),
            };
            let t = value(cells[time])?;
            if t <= last_t {
                return Err(err(row, format!("time {t} s does not follow the previous row's {last_t} s")));
            }
            last_t = t;
            let k = (t * SAMPLES_PER_S).round();
            // Single-precision times (29.899999618530273) still land on their tenth.
            if (t * SAMPLES_PER_S - k).abs() > 1e-4 || k < 0.0 || k as usize >= samples {
                continue;
            }
            for (h, c) in header.iter().zip(&cells) {
                columns.get_mut(*h).expect("every header has a column")[k as usize] = Some(value(c)?);
            }
            on_grid[k as usize] = true;
        }
        if let Some(missing) = on_grid.iter().position(|&b| !b) {
            return Err(err(
                1,
                format!(
                    "no row at {:.1} s: a reference covers the whole grid, 0 to {:.1} s every {} s",
                    missing as f64 / SAMPLES_PER_S,
                    (samples.max(1) - 1) as f64 / SAMPLES_PER_S,
                    1.0 / SAMPLES_PER_S
                ),
            ));
        }
        Ok(Trace { name: name.to_string(), columns, span_s: last_t })
    }
}

/// One variable compared.
#[derive(Debug, Clone, PartialEq)]
pub struct Distance {
    pub variable: String,
    /// simbus's RMS distance from the consensus.
    pub ours: f64,
    /// The farthest simulation's, and which it is.
    pub farthest: f64,
    pub farthest_name: String,
    /// Simulations that published the variable.
    pub simulations: usize,
}

/// A distance that meets the target whatever the farthest simulation's: ten millionths of the
/// variable's unit (ft, ft/s, deg, deg/s, …), below anything these variables mean physically.
/// Where every simulation keeps a quantity at an exact zero (the north velocity of a body
/// dropped on the equator), a state integrated in body axes keeps it at 10⁻⁸.
pub const FLOOR: f64 = 1e-5;

impl Distance {
    /// No farther from the consensus than the farthest simulation (a hair of rounding allowed:
    /// the published text carries 10 to 17 digits), or under [`FLOOR`].
    pub fn meets(&self) -> bool {
        self.ours <= (self.farthest * (1.0 + 1e-9) + 1e-12).max(FLOOR)
    }
}

fn wrap_deg(x: f64) -> f64 {
    let y = (x + 180.0).rem_euclid(360.0) - 180.0;
    if y == -180.0 {
        180.0
    } else {
        y
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The consensus of `reference` for `variable` at each sample (None where fewer than two
/// simulations published it).
pub fn consensus(reference: &[Trace], variable: &str) -> Vec<Option<f64>> {
    let wrapped = WRAPPED.contains(&variable);
    let samples = reference.iter().filter_map(|t| t.columns.get(variable)).map(Vec::len).max().unwrap_or(0);
    (0..samples)
        .map(|k| {
            let mut at: Vec<f64> = reference.iter().filter_map(|t| t.columns.get(variable).and_then(|c| c.get(k).copied().flatten())).collect();
            if at.len() < 2 {
                return None;
            }
            if wrapped {
                let first = at[0];
                for v in &mut at {
                    *v = first + wrap_deg(*v - first);
                }
            }
            Some(median(&mut at))
        })
        .collect()
}

/// The RMS over the samples where both exist of `trace`'s difference from `centre`, or None
/// when they share no sample.
pub fn rms_distance(trace: &[Option<f64>], centre: &[Option<f64>], wrapped: bool) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (x, c) in trace.iter().zip(centre) {
        if let (Some(x), Some(c)) = (x, c) {
            let d = if wrapped { wrap_deg(x - c) } else { x - c };
            sum += d * d;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// `ours` against the reference's consensus, variable by variable (those that at least two
/// simulations published and `ours` has).
pub fn compare(reference: &[Trace], ours: &Trace, variables: &[&str]) -> Vec<Distance> {
    let mut out = vec![];
    for v in variables {
        let Some(mine) = ours.columns.get(*v) else { continue };
        let centre = consensus(reference, v);
        let wrapped = WRAPPED.contains(v);
        let Some(ours_rms) = rms_distance(mine, &centre, wrapped) else { continue };
        let mut farthest: Option<(f64, &str)> = None;
        let mut simulations = 0;
        for t in reference {
            if let Some(d) = t.columns.get(*v).and_then(|c| rms_distance(c, &centre, wrapped)) {
                simulations += 1;
                if farthest.is_none_or(|(f, _)| d > f) {
                    farthest = Some((d, &t.name));
                }
            }
        }
        if let (Some((farthest, name)), true) = (farthest, simulations >= 2) {
            out.push(Distance { variable: v.to_string(), ours: ours_rms, farthest, farthest_name: name.to_string(), simulations });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(name: &str, column: &str, values: &[f64]) -> Trace {
        Trace { name: name.into(), columns: [(column.to_string(), values.iter().map(|v| Some(*v)).collect())].into(), span_s: (values.len().max(1) - 1) as f64 / SAMPLES_PER_S }
    }

    /// Three simulations 0, 1 and 3 off a line: the median is the middle one, its distances
    /// are 1, 0 and 2 at every sample, so a trace 1.5 off meets the target and one 2.5 off not.
    #[test]
    fn a_trace_meets_the_target_when_no_farther_than_the_farthest_simulation() {
        let base = [10.0, 20.0, 30.0];
        let shifted = |d: f64| base.iter().map(|b| b + d).collect::<Vec<_>>();
        let reference = vec![trace("sim_01", "x", &shifted(0.0)), trace("sim_02", "x", &shifted(1.0)), trace("sim_03", "x", &shifted(3.0))];
        assert_eq!(consensus(&reference, "x"), vec![Some(11.0), Some(21.0), Some(31.0)]);
        let close = compare(&reference, &trace("simbus", "x", &shifted(2.5)), &["x"]);
        assert_eq!((close[0].ours, close[0].farthest, close[0].farthest_name.as_str(), close[0].simulations), (1.5, 2.0, "sim_03", 3));
        assert!(close[0].meets());
        assert!(!compare(&reference, &trace("simbus", "x", &shifted(3.5)), &["x"])[0].meets());
    }

    /// Headings of 179° and −179° are 2° apart, not 358°: the consensus of 179, −179 and 178 is
    /// 179, and a trace at −178 is 3° from it.
    #[test]
    fn headings_are_compared_on_the_circle() {
        let yaw = "eulerAngle_deg_Yaw";
        let reference = vec![trace("a", yaw, &[179.0]), trace("b", yaw, &[-179.0]), trace("c", yaw, &[178.0])];
        assert_eq!(consensus(&reference, yaw), vec![Some(179.0)]);
        let d = compare(&reference, &trace("simbus", yaw, &[-178.0]), &[yaw]);
        assert!((d[0].ours - 3.0).abs() < 1e-12 && (d[0].farthest - 2.0).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn a_reference_file_lands_on_its_grid_and_a_bad_row_is_named() {
        let text = "time,x\n0.0,1\n0.05,9\n0.10000000149011612,2\n0.2,3\n";
        let t = Trace::parse("sim_05", text, Path::new("r.csv"), 3).unwrap();
        assert_eq!(t.columns["x"], vec![Some(1.0), Some(2.0), Some(3.0)]);
        let e = Trace::parse("s", "time,x\n0.0,1\n0.1,oops\n", Path::new("r.csv"), 3).unwrap_err();
        assert_eq!((e.line, e.why.as_str()), (3, "\"oops\" is not a number"));
        // Was: NaN or reversed times, infinite values, a twice-named column and a header alone
        // were taken as a simulation's trace (a wrong vehicle then "met" the target).
        for (bad, line, words) in [
            ("time,x\nNaN,1\nNaN,2\nNaN,3\n", 2, "not a finite number"),
            ("time,x\n0.2,1\n0.1,2\n0.0,3\n", 3, "does not follow"),
            ("time,x\n0.0,1\n0.1,1e309\n0.2,3\n", 3, "not a finite number"),
            ("time,x,x\n0.0,1,1\n", 1, "named twice"),
            ("time,x\n", 1, "no row at 0.0 s"),
            ("time,x\n0.0,1\n0.2,3\n", 1, "no row at 0.1 s"),
        ] {
            let e = Trace::parse("s", bad, Path::new("r.csv"), 3).unwrap_err();
            assert!(e.line == line && e.why.contains(words), "{bad:?}: {e:?}");
        }
    }
}
