//! `simbus check nesc`: NASA's atmospheric 6-DOF check cases (NASA/TM-2015-218675) flown from
//! their scenarios (`checkcases/NN.toml`, through the one loop every run flies) and measured
//! against the published outputs of the simulations that flew them (`checkcases/reference/NN`):
//! on every case and compared variable, simbus's RMS distance from the simulations' median trace
//! beside the largest such distance among them ([`crate::consensus`]).
//!
//! The trajectory's columns become the check cases' own ([`nesc_columns`]), sampled at the
//! published data's 0.1 s; `--out DIR` keeps each case's as `DIR/NN.csv`, so that anyone can
//! plot simbus against the published outputs.

use crate::consensus::{compare, rms_distance, Distance, Trace, SAMPLES_PER_S};
use anyhow::{anyhow, bail, Context, Result};
use sim::sink::Sink;
use simbus_controller::Channel;
use simbus_shared::trajectory::{earth, ControlSample, PlantSample};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The atmospheric cases of the sphere and the brick this version flies (each meets the target).
pub const CASES: [&str; 10] = ["01", "02", "03", "04", "05", "06", "07", "08", "09", "10"];

/// The F-16's cases this version flies: 11 and 12, trimmed (subsonic, supersonic) and their trim
/// controls held; 13.1–13.4, under the package's autopilot (F16_control.dml: an altitude, a speed
/// and a heading step, a lateral offset); 15 and 16, under its navigator (F16_gnc.dml: circles
/// around the North Pole and around the Equator's crossing of the date line). Each meets the
/// target, the variables only two simulations published named exceptions (simbus agrees with
/// sim_05).
pub const F16_CASES: [&str; 8] = ["11", "12", "13p1", "13p2", "13p3", "13p4", "15", "16"];

/// Every case `simbus check nesc` flies, in order.
pub fn all_cases() -> impl Iterator<Item = &'static str> {
    CASES.into_iter().chain(F16_CASES)
}

/// A trajectory row in the check cases' names and units (NASA/TM-2015-218675 vol. II's
/// variable list).
pub fn nesc_columns(p: &PlantSample) -> [(&'static str, f64); 23] {
    let e = &p.earth;
    [
        ("altitudeMsl_ft", p.altitude_ft),
        ("latitude_deg", e[earth::LATITUDE_DEG]),
        ("longitude_deg", e[earth::LONGITUDE_DEG]),
        ("gePosition_ft_X", e[earth::ECEF_FT]),
        ("gePosition_ft_Y", e[earth::ECEF_FT + 1]),
        ("gePosition_ft_Z", e[earth::ECEF_FT + 2]),
        ("feVelocity_ft_s_X", e[earth::VELOCITY_NED_FPS]),
        ("feVelocity_ft_s_Y", e[earth::VELOCITY_NED_FPS + 1]),
        ("feVelocity_ft_s_Z", e[earth::VELOCITY_NED_FPS + 2]),
        ("eulerAngle_deg_Yaw", e[earth::PSI_DEG]),
        ("eulerAngle_deg_Pitch", p.theta_deg),
        ("eulerAngle_deg_Roll", p.phi_deg),
        ("bodyAngularRateWrtEi_deg_s_Roll", p.p_dps),
        ("bodyAngularRateWrtEi_deg_s_Pitch", p.q_dps),
        ("bodyAngularRateWrtEi_deg_s_Yaw", p.r_dps),
        ("localGravity_ft_s2", e[earth::GRAVITY_FPS2]),
        ("airDensity_slug_ft3", e[earth::DENSITY_SLUG_FT3]),
        ("speedOfSound_ft_s", e[earth::SOUND_SPEED_FPS]),
        ("ambientPressure_lbf_ft2", e[earth::PRESSURE_PSF]),
        ("ambientTemperature_dgR", e[earth::TEMPERATURE_DEGR]),
        ("mach", p.mach),
        ("dynamicPressure_lbf_ft2", p.qbar_psf),
        ("trueAirspeed_nmi_h", p.velocity_fps / flight::units::FPS_PER_KT),
    ]
}

/// The rows on the published grid (every 0.1 s), in the check cases' columns.
struct OnTheGrid {
    every: u64,
    trace: Trace,
}

impl Sink for OnTheGrid {
    fn declare(&mut self, _: &[Channel]) -> Result<()> {
        Ok(())
    }

    fn row(&mut self, p: &PlantSample, _: &ControlSample) -> Result<()> {
        if p.tick % self.every == 0 {
            for (name, value) in nesc_columns(p) {
                self.trace.columns.entry(name.to_string()).or_default().push(Some(value));
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// Flies a check case's scenario in one process; its trace on the 0.1 s grid.
pub fn fly(scenario: &Path) -> Result<Trace> {
    let p = sim::Prepared::load(scenario)?;
    let every = (1.0 / SAMPLES_PER_S / p.scenario.dt_s).round();
    if (every * p.scenario.dt_s * SAMPLES_PER_S - 1.0).abs() > 1e-9 {
        bail!("{}: dt_s = {} does not divide the published data's 0.1 s", scenario.display(), p.scenario.dt_s);
    }
    let mut sink = OnTheGrid { every: every as u64, trace: Trace { name: "simbus".into(), columns: BTreeMap::new(), span_s: 0.0 } };
    let s = crate::in_process::fly_uncommanded(&p, &mut sink, &std::sync::atomic::AtomicBool::new(false))?;
    if !s.completed {
        bail!("{}: {}", scenario.display(), s.outcome());
    }
    let mut trace = sink.trace;
    trace.span_s = (trace.columns.values().map(Vec::len).max().unwrap_or(1).max(1) - 1) as f64 / SAMPLES_PER_S;
    Ok(trace)
}

/// The published outputs of a case: every `sim_*.csv` of `dir`, on the grid of `samples`.
pub fn reference(dir: &Path, samples: usize) -> Result<Vec<Trace>> {
    // The published simulations' files only: another CSV in the folder (a trace of simbus's own
    // kept there by `--out`) is no simulation.
    let published = |p: &Path| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("sim_") && n.ends_with(".csv"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?.flatten().map(|e| e.path()).filter(|p| published(p)).collect();
    files.sort();
    if files.len() < 2 {
        bail!("{}: {} published traces; a consensus needs at least two", dir.display(), files.len());
    }
    files
        .iter()
        .map(|f| {
            let text = simbus_shared::files::read_input_text(f, "check-case reference", 64 << 20)?;
            Trace::parse(&f.file_stem().unwrap_or_default().to_string_lossy(), &text, f, samples).map_err(|e| anyhow!("{e}"))
        })
        .collect()
}

/// Where simbus is farther from the consensus than the farthest simulation, why, and the one
/// simulation it agrees with instead: case, variable, that simulation, the RMS distance from it
/// and its bound.
pub struct Exception {
    pub case: &'static str,
    pub variable: &'static str,
    pub agrees_with: &'static str,
    pub apart: f64,
    pub within: f64,
    pub why: &'static str,
}

pub const EXCEPTIONS: [Exception; 16] = [
    Exception {
        case: "04",
        variable: "gePosition_ft_X",
        agrees_with: "sim_05",
        apart: 0.6685,
        within: 0.01,
        why: "the two simulations that published it start 0.6685 ft short of the round Earth's radius + 30,000 ft while their altitude is the case's; simbus's altitude meets against all four",
    },
    Exception { case: "05", variable: "gePosition_ft_X", agrees_with: "sim_05", apart: 0.6685, within: 0.01, why: "as case 04: the publishing simulations' Earth-fixed position is 0.6685 ft short" },
    Exception {
        case: "09",
        variable: "gePosition_ft_X",
        agrees_with: "sim_05",
        apart: 0.0,
        within: 0.02,
        why: "four published it and split two and two (4 ft apart at 30 s); simbus is with sim_05 and sim_06, and its altitude (the same distance, at the equator) meets against all six",
    },
    Exception { case: "10", variable: "gePosition_ft_X", agrees_with: "sim_05", apart: 0.0, within: 0.02, why: "as case 09: the publishing simulations split two and two" },
    Exception {
        case: "10",
        variable: "eulerAngle_deg_Pitch",
        agrees_with: "sim_04",
        apart: 0.0,
        within: 1e-7,
        why: "the simulations split three and two (0.0617° and 0.0621° at 30 s); simbus agrees with sim_04 and sim_05 to 1e-8°, the median is one of the other three",
    },
    Exception {
        case: "11",
        variable: "dynamicPressure_lbf_ft2",
        agrees_with: "sim_05",
        apart: 0.0,
        within: 0.002,
        why: "two simulations published it (sim_04 and sim_05, 0.015 psf RMS apart), so the consensus is halfway between them; simbus agrees with sim_05 to 8.7e-4 psf RMS, and with its true airspeed to 1.6e-5 kt",
    },
    Exception {
        case: "12",
        variable: "dynamicPressure_lbf_ft2",
        agrees_with: "sim_05",
        apart: 0.0,
        within: 0.004,
        why: "as case 11: two published it (0.05 psf RMS apart); simbus agrees with sim_05 to 1.7e-3 psf RMS, and with its true airspeed to 5e-5 kt",
    },
    // Cases 13.1–13.4: the F-16 under its autopilot. The dynamic pressure and the true airspeed
    // were published by two simulations each, so the consensus is halfway between them; simbus
    // flies with sim_05 on both.
    Exception { case: "13p1", variable: "dynamicPressure_lbf_ft2", agrees_with: "sim_05", apart: 0.0, within: 0.02, why: TWO_PUBLISHED },
    Exception { case: "13p1", variable: "trueAirspeed_nmi_h", agrees_with: "sim_05", apart: 0.0, within: 0.012, why: TWO_PUBLISHED },
    Exception {
        case: "13p1",
        variable: "feVelocity_ft_s_X",
        agrees_with: "sim_05",
        apart: 0.0,
        within: 0.013,
        why: "sim_05 is itself the farthest of the three (0.076 ft/s RMS from their median); simbus agrees with it to 0.008 ft/s RMS, and its other velocities meet against all three",
    },
    Exception { case: "13p2", variable: "dynamicPressure_lbf_ft2", agrees_with: "sim_05", apart: 0.0, within: 0.013, why: TWO_PUBLISHED },
    Exception {
        case: "13p2",
        variable: "trueAirspeed_nmi_h",
        agrees_with: "sim_05",
        apart: 0.0,
        within: 0.008,
        why: "two published it, 5.1 kt RMS apart: sim_02 slows by 10 KEAS (the package's README's step), sim_05 by the case's 5; simbus, commanded 5, agrees with sim_05 to 0.005 kt RMS",
    },
    Exception { case: "13p3", variable: "dynamicPressure_lbf_ft2", agrees_with: "sim_05", apart: 0.0, within: 0.006, why: TWO_PUBLISHED },
    Exception { case: "13p3", variable: "trueAirspeed_nmi_h", agrees_with: "sim_05", apart: 0.0, within: 0.004, why: TWO_PUBLISHED },
    Exception { case: "13p4", variable: "dynamicPressure_lbf_ft2", agrees_with: "sim_05", apart: 0.0, within: 0.005, why: TWO_PUBLISHED },
    Exception { case: "13p4", variable: "trueAirspeed_nmi_h", agrees_with: "sim_05", apart: 0.0, within: 0.004, why: TWO_PUBLISHED },
];

/// Why a variable two simulations published is an exception where simbus flies with one.
const TWO_PUBLISHED: &str = "two simulations published it, so the consensus is halfway between them and a simulation with either is as far from it; simbus flies with sim_05";

/// One case flown and compared.
pub struct CaseCheck {
    pub case: String,
    pub trace: Trace,
    pub distances: Vec<Distance>,
    /// The variables that miss the target and are no named exception (or are one no longer:
    /// simbus is not where the exception says), each with why.
    pub missed: Vec<Missed>,
}

/// A variable of a case that misses the target.
pub struct Missed {
    pub variable: String,
    pub why: String,
}

/// Flies case `case` of `dir` (`dir/NN.toml`, `dir/reference/NN/`) and measures it.
pub fn check_case(dir: &Path, case: &str) -> Result<CaseCheck> {
    let trace = fly(&dir.join(format!("{case}.toml")))?;
    let samples = trace.columns.values().map(Vec::len).max().unwrap_or(0);
    let reference = reference(&dir.join("reference").join(case), samples)?;
    // A case flown shorter than the published data is not the case: it would be compared over
    // the part it flew only.
    let published_s = reference.iter().map(|r| r.span_s).fold(f64::INFINITY, f64::min);
    if trace.span_s + 0.5 / SAMPLES_PER_S < published_s {
        bail!("{case}.toml flies {:.1} s; the published simulations run {published_s:.1} s: a check case flies their whole span (its duration_s)", trace.span_s);
    }
    let variables: Vec<&str> = trace.columns.keys().map(String::as_str).collect();
    let distances = compare(&reference, &trace, &variables);
    let mut missed = vec![];
    for d in distances.iter().filter(|d| !d.meets()) {
        match EXCEPTIONS.iter().find(|e| (e.case, e.variable) == (case, d.variable.as_str())) {
            Some(e) => {
                let theirs = reference.iter().find(|t| t.name == e.agrees_with).and_then(|t| t.columns.get(&d.variable));
                let apart = theirs.and_then(|t| rms_distance(&trace.columns[&d.variable], t, false));
                if !apart.is_some_and(|a| (a - e.apart).abs() < e.within) {
                    missed.push(Missed { variable: d.variable.clone(), why: format!("an exception only while {} ± {} from {}; it is {apart:?}", e.apart, e.within, e.agrees_with) });
                }
            }
            None => missed.push(Missed { variable: d.variable.clone(), why: "farther than the farthest simulation".into() }),
        }
    }
    Ok(CaseCheck { case: case.into(), trace, distances, missed })
}

/// Whether `path` may take a case's trace: it is not there, or it is one simbus wrote (a
/// regular file whose first line is the traces' `time,…`). Anything else is the user's, and is
/// refused by name before a case flies.
pub fn check_trace_target(path: &Path) -> Result<(), String> {
    use std::io::Read as _;
    let Ok(meta) = std::fs::symlink_metadata(path) else { return Ok(()) };
    let ours = meta.is_file() && {
        let mut head = [0u8; 5];
        std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut head)).is_ok() && &head == b"time,"
    };
    if ours {
        Ok(())
    } else {
        Err(format!("{}: exists and is not a check-case trace simbus wrote (a file beginning \"time,\"): not written over; choose another --out, or remove it", path.display()))
    }
}

/// A case's trace as `NN.csv`: `time` and the check cases' columns.
pub fn csv(t: &Trace) -> String {
    let names: Vec<&String> = t.columns.keys().collect();
    let samples = t.columns.values().map(Vec::len).max().unwrap_or(0);
    let mut text = format!("time,{}\n", names.iter().map(|n| n.as_str()).collect::<Vec<_>>().join(","));
    for k in 0..samples {
        let row: Vec<String> = names.iter().map(|n| t.columns[*n].get(k).copied().flatten().map_or_else(String::new, |v| format!("{v:?}"))).collect();
        let _ = writeln!(text, "{:?},{}", k as f64 / SAMPLES_PER_S, row.join(","));
    }
    text
}

/// The table for people: a line a case and variable, and the exceptions with their reasons.
pub fn table(checks: &[CaseCheck]) -> String {
    let mut t = format!("{:4} {:34} {:>11} {:>11}  {}\n", "case", "variable", "simbus", "farthest", "(of the simulations: which, how many)");
    for c in checks {
        for d in &c.distances {
            let mark = if d.meets() {
                ""
            } else if c.missed.iter().any(|m| m.variable == d.variable) {
                "  ← FARTHER"
            } else {
                "  ← exception (below)"
            };
            let _ = writeln!(t, "{:4} {:34} {:11.4e} {:11.4e}  ({}, of {}){mark}", c.case, d.variable, d.ours, d.farthest, d.farthest_name, d.simulations);
        }
    }
    let flown: Vec<&str> = checks.iter().map(|c| c.case.as_str()).collect();
    for e in EXCEPTIONS.iter().filter(|e| flown.contains(&e.case)) {
        let _ = writeln!(t, "exception {} {}: {} (simbus within {} of {})", e.case, e.variable, e.why, e.within, e.agrees_with);
    }
    let met: usize = checks.iter().map(|c| c.distances.iter().filter(|d| d.meets()).count()).sum();
    let all: usize = checks.iter().map(|c| c.distances.len()).sum();
    let missed: usize = checks.iter().map(|c| c.missed.len()).sum();
    let _ = writeln!(t, "{met} of {all} case-variable pairs no farther from the consensus than the farthest simulation; {} named exceptions; {missed} missed", all - met - missed);
    t
}
