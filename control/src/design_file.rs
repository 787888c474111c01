//! `schedule.json`: a designed gain schedule with every design input, as `controller-proc design`
//! and the launcher write it and the controller, the report and the tests read it — one serde type
//! for all of them. It holds the [`Schedule`] itself, exactly, so a controller that loads it flies
//! as one that designed it (to the bit).

use crate::schedule::{Grid, Schedule, Weights};
use anyhow::{bail, Context, Result};
use flight::linearize::OperatingPoints;
use nalgebra::{Complex, SMatrix};
use serde::{Deserialize, Serialize};
use simbus_shared::scenario::{LimitSet, Scenario};
use std::path::Path;

/// What the schedule was designed for and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignInputs {
    pub weight_lb: f64,
    /// The X-15's limit set (its scenario's `aircraft.limits`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<LimitSet>,
    /// A DAVE-ML aircraft's: what it was designed for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub daveml: Option<DataDesign>,
    pub grid: GridRecord,
    pub weights: WeightsRecord,
    pub trim: String,
}

/// The DAVE-ML aircraft a schedule was designed for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataDesign {
    /// Its files' SHA-256, `<aero>,<inertia>[,<propulsion>]` (`sim::airframe::models_sha256`).
    pub models_sha256: String,
    /// [δa, δe, δr] travel, deg (Bryson's input bounds and the controller's limits).
    pub surface_limits_deg: [f64; 3],
    /// Everything else its design depends on ([`data_setup_sha256`]).
    pub setup_sha256: String,
}

/// What a DAVE-ML aircraft's schedule depends on, as one SHA-256: its files, the values the
/// scenario sets in them (`set`, `inertia_set`), its travel, the Earth and the place and heading
/// over it its trims are flown at, the mean wind, and the design grid. Two scenarios with the
/// same one design the same schedule.
pub fn data_setup_sha256(s: &Scenario, models_sha256: &str) -> String {
    let files = s.aircraft.daveml.as_ref();
    let start = s.start.map(|st| [st.latitude_deg, st.longitude_deg, st.heading_deg]);
    let setup = serde_json::json!({
        "models_sha256": models_sha256,
        "set": files.map(|f| &f.set),
        "inertia_set": files.map(|f| &f.inertia_set),
        "surface_limits_deg": files.and_then(|f| f.surface_limits_deg),
        "earth": s.earth,
        "start": start,
        "wind": s.wind,
        "grid": s.controller.schedule,
    });
    simbus_shared::files::sha256_hex(setup.to_string().as_bytes())
}

/// The aircraft a design is for, as its file records it: the X-15's weight and limit set, or a
/// DAVE-ML aircraft's weight and [`DataDesign`].
struct DesignedFor {
    weight_lb: f64,
    limits: Option<LimitSet>,
    daveml: Option<DataDesign>,
}

/// A DAVE-ML aircraft as a schedule is checked against: its files' SHA-256 and its weight.
#[derive(Debug, Clone, Copy)]
pub struct DataAircraft<'a> {
    pub models_sha256: &'a str,
    pub weight_lb: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridRecord {
    pub velocities_fps: Vec<f64>,
    pub altitudes_ft: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsRecord {
    pub state_max_rad: [f64; 5],
    pub input_max_rad: [f64; 3],
    pub lyapunov_q: [f64; 5],
    pub max_pole_rad_s: f64,
    pub rule: String,
}

/// The trim of an operating point, in the units people read (degrees).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrimRecord {
    pub alpha_deg: f64,
    pub theta_deg: f64,
    pub elevator_deg: f64,
    pub throttle: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    pub steady: bool,
    pub vdot_fps2: f64,
}

/// An eigenvalue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Eigenvalue {
    pub re: f64,
    pub im: f64,
}

/// One designed point, its matrices row-major in radians and seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRecord {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub trim: TrimRecord,
    pub x_star: Vec<f64>,
    pub u_star: Vec<f64>,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub q: Vec<Vec<f64>>,
    pub r: Vec<Vec<f64>>,
    pub input_scale: [f64; 3],
    pub k: Vec<Vec<f64>>,
    pub a_m: Vec<Vec<f64>>,
    pub p: Vec<Vec<f64>>,
    pub eig_a: Vec<Eigenvalue>,
    pub eig_a_m: Vec<Eigenvalue>,
    pub care_residual: f64,
    pub lyapunov_residual: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcludedRecord {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub reason: String,
}

/// The paper's Assumption 3 along a scenario's command: ‖Ṗ(t)‖₂ ≤ ε₃ < q₀ = min eig Q.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Assumption3 {
    pub max_p_dot_norm: f64,
    pub at_s: f64,
    pub q0: f64,
    pub margin: f64,
    pub holds: bool,
    pub sample_s: f64,
}

pub use simbus_shared::files::MAX_SCHEDULE_BYTES;

/// The whole file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    pub generator: String,
    pub design_inputs: DesignInputs,
    pub design_time_s: f64,
    pub points: Vec<PointRecord>,
    pub excluded: Vec<ExcludedRecord>,
    pub assumption3: Option<Assumption3>,
    /// The whole schedule, exactly, for a controller to load.
    pub schedule: Schedule,
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|i| (0..C).map(|j| m[(i, j)]).collect()).collect()
}

fn eigen(e: &[Complex<f64>]) -> Vec<Eigenvalue> {
    e.iter().map(|z| Eigenvalue { re: z.re, im: z.im }).collect()
}

/// The grid and weights a scenario's schedule is designed on: the X-15's own, or a DAVE-ML
/// aircraft's `[controller.schedule]` grid with its surfaces' travel as Bryson's input bounds
/// (everything else as the X-15's: the same state excursions, Lyapunov Q and pole cap).
pub fn grid_and_weights(s: &Scenario) -> (Grid, Weights) {
    match (&s.aircraft.daveml, &s.controller.schedule) {
        (Some(files), Some(g)) => {
            let mut w = Weights::default();
            if let Some(l) = files.surface_limits_deg {
                w.input_max = l.map(f64::to_radians);
            }
            (Grid { velocities_fps: g.velocities_fps.clone(), altitudes_ft: g.altitudes_ft.clone() }, w)
        }
        _ => (Grid::default(), Weights::default()),
    }
}

impl DesignFile {
    /// Designs the schedule of scenario `s` on `model` (its operating points; `weight_lb` its
    /// weight, `models_sha256` a DAVE-ML aircraft's files) and records it; `command` (t, V, h
    /// samples) checks Assumption 3 along the scenario's command.
    pub fn for_scenario(model: &dyn OperatingPoints, s: &Scenario, weight_lb: f64, models_sha256: Option<String>, command: Option<&[(f64, f64, f64)]>) -> Result<Self> {
        let (grid, weights) = grid_and_weights(s);
        let (limits, daveml) = match (&s.aircraft.daveml, models_sha256) {
            (Some(files), Some(sha)) => (None, Some(DataDesign { setup_sha256: data_setup_sha256(s, &sha), models_sha256: sha, surface_limits_deg: files.surface_limits_deg.unwrap_or([0.0; 3]) })),
            _ => (Some(s.aircraft.limits), None),
        };
        Self::design(model, grid, weights, DesignedFor { weight_lb, limits, daveml }, command)
    }

    /// The X-15's schedule at `weight_lb` under `limits`, on its own grid.
    pub fn for_x15(model: &flight::X15, weight_lb: f64, limits: LimitSet, command: Option<&[(f64, f64, f64)]>) -> Result<Self> {
        Self::design(model, Grid::default(), Weights::default(), DesignedFor { weight_lb, limits: Some(limits), daveml: None }, command)
    }

    /// Designs the schedule on `model` over `grid` with `weights` and records it with what it
    /// was designed `for_`. A grid where no point trims is refused: there is nothing to fly on.
    fn design(model: &dyn OperatingPoints, grid: Grid, weights: Weights, for_: DesignedFor, command: Option<&[(f64, f64, f64)]>) -> Result<Self> {
        let started = std::time::Instant::now();
        let schedule = Schedule::design(model, grid, weights);
        if !schedule.covers_anything() {
            let g = &schedule.grid;
            let why = schedule.excluded.first().map_or(String::new(), |e| format!(" (at V {} ft/s, h {} ft: {})", e.velocity_fps, e.altitude_ft, e.reason));
            bail!(
                "{} of the design grid's points (V {}–{} ft/s, h {}–{} ft) trim{why}, and a schedule interpolates over cells of at least three that do: nothing to fly on",
                schedule.kept().count(),
                g.velocities_fps[0],
                g.velocities_fps[g.velocities_fps.len() - 1],
                g.altitudes_ft[0],
                g.altitudes_ft[g.altitudes_ft.len() - 1]
            );
        }
        let design_time_s = started.elapsed().as_secs_f64();
        let points = schedule
            .kept()
            .map(|p| {
                let (q, r) = schedule.lqr_weights(p);
                let t = &p.trim;
                PointRecord {
                    velocity_fps: p.velocity_fps,
                    altitude_ft: p.altitude_ft,
                    trim: TrimRecord {
                        alpha_deg: t.alpha_rad.to_degrees(),
                        theta_deg: t.pitch_rad.to_degrees(),
                        elevator_deg: t.elevator_rad.to_degrees(),
                        throttle: t.throttle,
                        mach: t.mach,
                        qbar_psf: t.qbar_psf,
                        steady: t.speed_hold.is_steady(),
                        vdot_fps2: t.vdot_fps2,
                    },
                    x_star: p.x_star.as_slice().to_vec(),
                    u_star: p.u_star.as_slice().to_vec(),
                    a: rows(&p.a),
                    b: rows(&p.b),
                    q: rows(&q),
                    r: rows(&r),
                    input_scale: p.input_scale,
                    k: rows(&p.k),
                    a_m: rows(&p.a_m),
                    p: rows(&p.p),
                    eig_a: eigen(&p.eig_a),
                    eig_a_m: eigen(&p.eig_a_m),
                    care_residual: p.care_residual,
                    lyapunov_residual: p.lyapunov_residual,
                }
            })
            .collect();
        let w = &schedule.weights;
        let trim = match for_.daveml {
            None => "wings level, γ = 0, engine lit (quasi-steady at 50 % where V̇ = 0 is impossible)",
            Some(_) => "wings level, γ = 0, over the scenario's start on its heading, in calm air: pitch, throttle and elevator solved (the check cases' trim)",
        };
        let design_inputs = DesignInputs {
            weight_lb: for_.weight_lb,
            limits: for_.limits,
            daveml: for_.daveml,
            grid: GridRecord { velocities_fps: schedule.grid.velocities_fps.clone(), altitudes_ft: schedule.grid.altitudes_ft.clone() },
            weights: WeightsRecord {
                state_max_rad: w.state_max,
                input_max_rad: w.input_max,
                lyapunov_q: w.lyapunov_q,
                max_pole_rad_s: w.max_pole_rad_s,
                rule: "Bryson: Q = diag(1/x_max²), R = diag(ρ)·diag(1/u_max²), ρ ≥ 1 per channel caps the reference-model poles".into(),
            },
            trim: trim.into(),
        };
        let excluded = schedule.excluded.iter().map(|e| ExcludedRecord { velocity_fps: e.velocity_fps, altitude_ft: e.altitude_ft, reason: e.reason.clone() }).collect();
        let assumption3 = command.map(|c| assumption3(c, &schedule));
        Ok(Self { generator: "controller-proc design".into(), design_inputs, design_time_s, points, excluded, assumption3, schedule })
    }

    /// Reads a file `controller-proc design` wrote, naming it in errors.
    pub fn read(path: &Path) -> Result<Self> {
        Self::parse(&Self::read_text(path)?, path)
    }

    /// A schedule file's text: a regular file of at most [`MAX_SCHEDULE_BYTES`], read once.
    pub fn read_text(path: &Path) -> Result<String> {
        Ok(simbus_shared::files::read_input_text(path, "schedule", MAX_SCHEDULE_BYTES)?)
    }

    /// A schedule from the text of the file `path`, its grid checked: at least two breakpoints
    /// on each axis, finite and increasing, and one point (or a gap) for each of their pairs.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let d: Self = serde_json::from_str(text).with_context(|| format!("{}: not a schedule written by `controller-proc design` of this version", path.display()))?;
        let g = &d.schedule.grid;
        for (field, points) in [("schedule.grid.velocities_fps", &g.velocities_fps), ("schedule.grid.altitudes_ft", &g.altitudes_ft)] {
            if points.len() < 2 {
                bail!("{}: {field} has {} breakpoints; a schedule interpolates between at least 2", path.display(), points.len());
            }
            if let Some(w) = points.windows(2).find(|w| !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0])) {
                bail!("{}: {field} = [… {}, {} …]: the breakpoints must be finite and increasing", path.display(), w[0], w[1]);
            }
        }
        let cells = g.velocities_fps.len() * g.altitudes_ft.len();
        if d.schedule.points.len() != cells {
            bail!("{}: schedule.points has {} entries for a grid of {} × {} = {cells} operating points", path.display(), d.schedule.points.len(), g.velocities_fps.len(), g.altitudes_ft.len());
        }
        if !d.schedule.covers_anything() {
            bail!("{}: schedule.points covers no cell of its grid (at least three of a cell's corners): nothing to fly on", path.display());
        }
        // `points` is the design's record, `schedule` what flies: one edited without the other
        // would report gains that are not flown.
        let kept: Vec<_> = d.schedule.kept().collect();
        if kept.len() != d.points.len() {
            bail!(
                "{}: points has {} entries and schedule.points {} kept operating points: the file was edited in one place (the schedule flown is `schedule`); edit both, or design again",
                path.display(),
                d.points.len(),
                kept.len()
            );
        }
        for (i, (record, flown)) in d.points.iter().zip(&kept).enumerate() {
            for (field, ours, theirs) in [("velocity_fps", record.velocity_fps, flown.velocity_fps), ("altitude_ft", record.altitude_ft, flown.altitude_ft)] {
                if ours != theirs {
                    bail!("{}: points[{i}].{field} = {ours}, but the schedule's kept point {i} is at {theirs}: the file was edited in one place; edit both, or design again", path.display());
                }
            }
            if record.k != rows(&flown.k) {
                bail!(
                    "{}: points[{i}].k (V {} ft/s, h {} ft) differs from the gains the schedule flies there (schedule.points): the file was edited in one place; edit both, or design again",
                    path.display(),
                    record.velocity_fps,
                    record.altitude_ft
                );
            }
        }
        Ok(d)
    }

    /// Writes the file at `path` — never into the bus's folder, nor into a run's folder (whose
    /// schedule is the one its run flew).
    pub fn write(&self, path: &Path) -> Result<()> {
        if simbus_shared::files::in_bus_root(path) {
            bail!("{}: inside the bus's folder {}; choose another file", path.display(), simbus_shared::files::bus_root().display());
        }
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if simbus_shared::run_folder::RunMarker::read(folder).is_ok_and(|m| m.is_some()) {
            bail!("{}: in a run's folder (its run.json), whose files are what its run flew; choose another file", path.display());
        }
        // Only a schedule is written over: a file of the user's (notes, a scenario) is not one.
        if std::fs::symlink_metadata(path).is_ok() && Self::read(path).is_err() {
            bail!("{}: exists and is not a schedule of this version; a schedule writes over nothing else (remove it or choose another file)", path.display());
        }
        simbus_shared::files::write_atomic(path, self.to_text()?.as_bytes()).with_context(|| format!("writing {}", path.display()))
    }

    /// The file's text, as [`DesignFile::write`] writes it.
    pub fn to_text(&self) -> Result<String> {
        Ok(serde_json::to_string_pretty(self)? + "\n")
    }

    /// The schedule, if it was designed for the scenario's aircraft: the X-15's weight and
    /// limits, or a DAVE-ML aircraft's files (`models_sha256`), travel and grid.
    pub fn schedule_for(self, path: &Path, s: &Scenario, aircraft: Option<DataAircraft>) -> Result<Schedule> {
        let d = &self.design_inputs;
        if let (Some(files), Some(a)) = (&s.aircraft.daveml, aircraft) {
            let again = "design a schedule for it (simbus design --scenario …)";
            let Some(data) = &d.daveml else { bail!("{}: designed for the X-15, but the scenario's aircraft is a DAVE-ML model; {again}", path.display()) };
            if data.models_sha256 != a.models_sha256 {
                bail!("{}: design_inputs.daveml.models_sha256 differs from the scenario's aircraft files' (another aircraft, or its files changed since); {again}", path.display());
            }
            let deg = |l: [f64; 3]| format!("[{}]", l.map(simbus_shared::args::shortest).join(", "));
            if Some(data.surface_limits_deg) != files.surface_limits_deg {
                bail!("{}: design_inputs.daveml.surface_limits_deg = {}, but the scenario's are {}", path.display(), deg(data.surface_limits_deg), files.surface_limits_deg.map_or("none".into(), deg));
            }
            if d.weight_lb != a.weight_lb {
                bail!("{}: design_inputs.weight_lb = {}, but the scenario's aircraft weighs {} lb; {again}", path.display(), d.weight_lb, a.weight_lb);
            }
            if data.setup_sha256 != data_setup_sha256(s, a.models_sha256) {
                bail!(
                    "{}: designed for another set-up of this aircraft (what the scenario sets in its files, its Earth, where and on which heading it starts, its wind or the design grid differ: design_inputs.daveml.setup_sha256); {again}",
                    path.display()
                );
            }
            let (grid, _) = grid_and_weights(s);
            if self.schedule.grid != grid {
                bail!("{}: its grid differs from the scenario's controller.schedule; {again}", path.display());
            }
            return Ok(self.schedule);
        }
        if d.daveml.is_some() {
            bail!("{}: designed for a DAVE-ML aircraft, but the scenario's is the X-15", path.display());
        }
        if d.weight_lb != s.aircraft.weight_lb {
            bail!(
                "{}: design_inputs.weight_lb = {}, but the scenario's aircraft weighs {} lb; design a schedule for it (controller-proc design --scenario …)",
                path.display(),
                d.weight_lb,
                s.aircraft.weight_lb
            );
        }
        if d.limits != Some(s.aircraft.limits) {
            bail!("{}: design_inputs.limits = {}, but the scenario's are {}", path.display(), d.limits.map_or("none", LimitSet::name), s.aircraft.limits.name());
        }
        Ok(self.schedule)
    }
}

/// Assumption 3 of the paper along a command sampled every `sample_s` (`command`: t, V, h), with
/// Ṗ by finite differences of the interpolated P.
fn assumption3(command: &[(f64, f64, f64)], schedule: &Schedule) -> Assumption3 {
    let (mut worst, mut at) = (0.0f64, 0.0);
    for w in command.windows(2) {
        let ((t0, v0, h0), (t1, v1, h1)) = (w[0], w[1]);
        let dp = (schedule.interpolate(v1, h1).p - schedule.interpolate(v0, h0).p) / (t1 - t0);
        let norm = dp.symmetric_eigenvalues().iter().fold(0.0f64, |m, e| m.max(e.abs()));
        if norm > worst {
            (worst, at) = (norm, t0);
        }
    }
    let q0 = schedule.weights.lyapunov().symmetric_eigenvalues().min();
    let sample_s = command.get(1).map_or(0.0, |s| s.0) - command.first().map_or(0.0, |s| s.0);
    Assumption3 { max_p_dot_norm: worst, at_s: at, q0, margin: q0 - worst, holds: worst < q0, sample_s }
}

/// The step of the command samples along which a scenario's design checks Assumption 3, s.
pub const ASSUMPTION3_SAMPLE_S: f64 = 0.05;
/// The step at which a run's command is checked to stay inside the schedule's covered region, s.
pub const COVERAGE_STEP_S: f64 = 0.1;

/// Checks that a command (t, V, h samples) stays inside the schedule's covered region; the
/// refusal names the scenario file, the first time it leaves, and the region.
pub fn check_coverage(schedule: &Schedule, command: impl Iterator<Item = (f64, f64, f64)>, path: &Path) -> Result<()> {
    for (t, v, h) in command {
        if !schedule.covers(v, h) {
            let g = &schedule.grid;
            bail!(
                "{}: command.waypoints: at t = {t:.1} s the command (V {v:.0} ft/s, h {h:.0} ft) leaves the gain schedule's covered region (V {}–{} ft/s, h {}–{} ft, less the points that do not trim)",
                path.display(),
                g.velocities_fps[0],
                g.velocities_fps[g.velocities_fps.len() - 1],
                g.altitudes_ft[0],
                g.altitudes_ft[g.altitudes_ft.len() - 1]
            );
        }
    }
    Ok(())
}
