//! A run folder as the report reads it: its typed summary and its `trajectory.csv` by column.

use crate::plot::Series;
use anyhow::{bail, Context, Result};
use plotters::style::RGBColor;
use simbus_shared::summary::Summary;
use std::collections::BTreeMap;
use std::path::Path;

/// A trajectory.csv as columns.
pub struct Trajectory {
    columns: BTreeMap<String, Vec<f64>>,
    rows: usize,
    /// The file read, for the errors of what it lacks.
    path: std::path::PathBuf,
}

impl Trajectory {
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join("trajectory.csv");
        let text = simbus_shared::files::read_input_text(&path, "trajectory", u64::MAX)?;
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().with_context(|| format!("{}: empty", path.display()))?.split(',').map(str::to_string).collect();
        let mut columns: BTreeMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), Vec::new())).collect();
        let mut rows = 0;
        for (n, line) in lines.enumerate() {
            let fields = line.split(',').count();
            if fields != header.len() {
                bail!("{}: row {} has {fields} fields, the header {}", path.display(), n + 2, header.len());
            }
            rows += 1;
            for (h, v) in header.iter().zip(line.split(',')) {
                let x: f64 = v.parse().with_context(|| format!("{}: row {} column {h}: {v:?}", path.display(), n + 2))?;
                columns.get_mut(h).expect("header").push(x);
            }
        }
        if rows == 0 {
            bail!("{}: a header and no rows (nothing was recorded)", path.display());
        }
        Ok(Self { columns, rows, path })
    }

    /// Rows (ticks recorded), at least one.
    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn col(&self, name: &str) -> Result<&[f64]> {
        self.columns.get(name).map(Vec::as_slice).with_context(|| format!("{}: no column {name}", self.path.display()))
    }

    /// A column as a plotted line, decimated to ≤ 4,000 points (the figure is 1,100 px wide).
    pub fn series(&self, name: &str, label: &str, color: RGBColor, dashed: bool) -> Result<Series> {
        self.series_of(name, label, color, dashed, |y| y)
    }

    /// A column transformed point by point (`f`), as a plotted line.
    pub fn series_of(&self, name: &str, label: &str, color: RGBColor, dashed: bool, f: impl Fn(f64) -> f64) -> Result<Series> {
        let t = self.col("t_s")?;
        let y = self.col(name)?;
        let step = (t.len() / 4000).max(1);
        Ok(Series { label: label.into(), color, dashed, points: t.iter().zip(y).step_by(step).map(|(a, b)| (*a, f(*b))).collect() })
    }

    /// The values of a column at t ∈ [from, to).
    pub fn window(&self, name: &str, from_s: f64, to_s: f64) -> Result<Vec<f64>> {
        let (t, y) = (self.col("t_s")?, self.col(name)?);
        Ok(t.iter().zip(y).filter(|(a, _)| **a >= from_s && **a < to_s).map(|(_, b)| *b).collect())
    }

    /// The value of a column at the first tick at or after `t_s`.
    pub fn at(&self, name: &str, t_s: f64) -> Result<f64> {
        let (t, y) = (self.col("t_s")?, self.col(name)?);
        t.iter().position(|a| *a >= t_s).map(|i| y[i]).with_context(|| format!("no tick at or after {t_s} s"))
    }

    /// Whole turns of roll (|Δφ unwrapped| / 360°) from the first tick at or after `t_s` to the
    /// last; none when the run ended before `t_s`.
    pub fn roll_turns_from(&self, t_s: f64) -> Result<f64> {
        let (t, phi) = (self.col("t_s")?, self.unwrapped_roll_deg()?);
        let from = t.partition_point(|a| *a < t_s);
        Ok(match (phi.get(from), phi.last()) {
            (Some(a), Some(b)) => (b - a).abs() / 360.0,
            _ => 0.0,
        })
    }

    /// The bank angle unwrapped (φ continued past ±180° as the aircraft rolls on), deg.
    pub fn unwrapped_roll_deg(&self) -> Result<Vec<f64>> {
        let phi = self.col("phi_deg")?;
        let mut out = Vec::with_capacity(phi.len());
        let mut offset = 0.0;
        for (i, &p) in phi.iter().enumerate() {
            if i > 0 {
                let jump = p - phi[i - 1];
                if jump > 180.0 {
                    offset -= 360.0;
                } else if jump < -180.0 {
                    offset += 360.0;
                }
            }
            out.push(p + offset);
        }
        Ok(out)
    }
}

/// One run: what it is called in the report, its summary and its trajectory.
pub struct Run {
    pub name: String,
    /// Its run folder.
    pub dir: std::path::PathBuf,
    pub summary: Summary,
    pub trajectory: Trajectory,
}

impl Run {
    /// A run folder whose recording is whole: every tick the summary counts is a row (a run
    /// recorded by a live monitor with gaps, or a folder of two runs, is refused, not drawn).
    pub fn load(name: &str, dir: &Path) -> Result<Self> {
        let summary = Summary::read(dir).map_err(anyhow::Error::msg)?;
        // Only a result is evidence: a run interrupted, left by its controller or failed flew
        // part of its scenario, and its errors are of that part.
        let exit = simbus_shared::status::RunExit::of(&summary);
        if !exit.is_result() {
            bail!("{}: {} — not a result of its scenario (a run that completed or was lost is); fly it again", dir.display(), summary.outcome());
        }
        let trajectory = Trajectory::read(dir)?;
        if trajectory.rows() as u64 != summary.ticks {
            bail!("{}: trajectory.csv has {} rows, summary.json counts {} ticks: the recording is incomplete or of another run", dir.display(), trajectory.rows(), summary.ticks);
        }
        Ok(Self { name: name.into(), dir: dir.to_path_buf(), summary, trajectory })
    }
}

pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

pub fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_column_the_run_did_not_record_is_named_with_the_runs_file() {
        let dir = std::env::temp_dir().join(format!("simbus-report-trajectory-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("trajectory.csv"), "t_s,alpha_deg\n0,1.5\n0.01,1.6\n").unwrap();
        let t = Trajectory::read(&dir).unwrap();
        assert_eq!(t.col("alpha_deg").unwrap(), [1.5, 1.6]);
        let e = t.col("theta_norm").unwrap_err().to_string();
        assert!(e.contains(&dir.join("trajectory.csv").display().to_string()) && e.contains("no column theta_norm"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
