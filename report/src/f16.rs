//! The paper's method on a second aircraft, NASA's F-16: the schedule's envelope, the three
//! claims as measured in each fault size flown, the runs' table, the campaign over the loss's
//! size and time, and figures 4–7 in the paper's layout — `docs/f16.md` (`scripts/f16.sh`).

use crate::paper::{self, Reading, CLAIMS, TABLE_HEAD, VARIANTS};
use crate::trajectory::Run;
use anyhow::{bail, Context, Result};
use control::design_file::DesignFile;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `simbus-report f16` is given.
pub struct Inputs {
    /// READING/VARIANT = DIR: a fault size flown by a variant.
    pub runs: Vec<(String, PathBuf)>,
    /// The schedule the runs flew.
    pub schedule: PathBuf,
    /// A campaign folder over the loss's size and time (its campaign.csv).
    pub campaign: Option<PathBuf>,
}

/// What the runs flew, from the first run's own copy of its scenario: the aircraft's files and
/// centre of mass, the command's ends, the scenario.
fn flown(run: &Run) -> Result<String> {
    let path = run.dir.join(simbus_shared::run_folder::SCENARIO);
    let s = simbus_shared::scenario::Scenario::load(&path).with_context(|| format!("the run's scenario {}", path.display()))?;
    let w = &s.command.waypoints;
    let (Some(first), Some(last)) = (w.first(), w.last()) else { bail!("{}: no [command]: not a run of the paper's controller", path.display()) };
    let set: Vec<String> = s.aircraft.daveml.iter().flat_map(|f| f.inertia_set.iter().chain(&f.set)).map(|(k, v)| format!("{k} = {}", simbus_shared::args::shortest(*v))).collect();
    Ok(format!(
        "\n**What these runs flew** (scenario `{}`, from the first run's copy): the command from {} ft/s at {} ft to {} ft/s at {} ft over {} s of a {} s run{}.\n",
        s.name,
        first.velocity_fps,
        first.altitude_ft,
        last.velocity_fps,
        last.altitude_ft,
        last.t_s - first.t_s,
        s.duration_s,
        if set.is_empty() { String::new() } else { format!("; the models' values set: {}", set.join(", ")) }
    ))
}

fn readings(runs: &[(String, PathBuf)]) -> Result<Vec<Reading>> {
    let mut readings: Vec<Reading> = Vec::new();
    for (key, dir) in runs {
        let (reading, variant) = paper::split(key, "--run")?;
        if !VARIANTS.contains(&variant) {
            bail!("--run {key}: no variant {variant:?} (nominal, adaptive, adaptive-only)");
        }
        let run = Run::load(variant, dir)?;
        // The label is checked against the run: its controller, and in one reading one scenario.
        if run.summary.controller.as_deref() != Some(variant) {
            bail!("--run {key}: {} was flown by {:?}, not {variant}", dir.display(), run.summary.controller.as_deref().unwrap_or("no controller"));
        }
        // Named by its fault as the summary describes it; the key names its figures' files.
        if let Some(bad) = reading.chars().find(|c| !(c.is_ascii_alphanumeric() || "-_.".contains(*c))) {
            bail!("--run {key}: the reading {reading:?} names figure files: letters, digits, '-', '_', '.' (not {bad:?})");
        }
        let fault = run.summary.faults.iter().map(|f| f.description.split_once(": ").map_or(f.description.as_str(), |(_, d)| d).to_string()).collect::<Vec<_>>().join("; ");
        match readings.iter_mut().find(|r| r.key == reading) {
            Some(r) => {
                if r.run(variant).is_some() {
                    bail!("--run {key}: the reading {reading:?} has its {variant} run already");
                }
                if r.runs[0].summary.scenario_sha256 != run.summary.scenario_sha256 {
                    bail!("--run {key}: {} flew another scenario than the reading's other runs (its scenario_sha256): one reading is one scenario flown by each variant", dir.display());
                }
                r.runs.push(run)
            }
            None => readings.push(Reading { key: reading.to_string(), title: fault.clone(), short: fault, runs: vec![run] }),
        }
    }
    if readings.is_empty() {
        bail!("no --run READING/VARIANT=DIR given");
    }
    Ok(readings)
}

/// The design's envelope: trim α and elevator at each grid point, the reference models' poles.
fn envelope(d: &DesignFile) -> Result<String> {
    let g = &d.schedule.grid;
    let mut md = String::new();
    writeln!(md, "| h (ft) \\ V (ft/s) | {} |", g.velocities_fps.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join(" | "))?;
    writeln!(md, "|---|{}", "---|".repeat(g.velocities_fps.len()))?;
    for (ih, h) in g.altitudes_ft.iter().enumerate() {
        let cells: Vec<String> = (0..g.velocities_fps.len())
            .map(|iv| match &d.schedule.points[ih * g.velocities_fps.len() + iv] {
                Some(p) => format!("α {:.1}°, δe {:.1}°, M {:.2}", p.trim.alpha_rad.to_degrees(), p.trim.elevator_rad.to_degrees(), p.trim.mach),
                None => "no trim".into(),
            })
            .collect();
        writeln!(md, "| {h:.0} | {} |", cells.join(" | "))?;
    }
    let slowest = d.points.iter().flat_map(|p| &p.eig_a_m).map(|e| -e.re).fold(f64::INFINITY, f64::min);
    let fastest = d.points.iter().flat_map(|p| &p.eig_a_m).map(|e| e.re.hypot(e.im)).fold(0.0, f64::max);
    let open = d.points.iter().flat_map(|p| &p.eig_a).map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
    let rho: Vec<f64> = d.points.iter().flat_map(|p| p.input_scale).collect();
    let (rho_lo, rho_hi) = (rho.iter().copied().fold(f64::INFINITY, f64::min), rho.iter().copied().fold(0.0, f64::max));
    writeln!(
        md,
        "\n{} of {} points trimmed. Open loop, the fast subsystem's slowest pole is at Re {open:.3} 1/s ({}); the reference models A_m = A_p + B_p Kᵀ have every pole between Re −{slowest:.3} and |λ| {fastest:.1} rad/s (the 12 rad/s cap), with the input weights raised by ρ = {rho_lo:.1} to {rho_hi:.0} over Bryson's. Assumption 3 along the climb: {}.\n",
        d.points.len(),
        d.schedule.points.len(),
        if open < 0.0 { "stable at every point" } else { "unstable at some points: the LQR stabilizes them" },
        d.assumption3.as_ref().map_or("not checked".into(), |a| format!("max ‖Ṗ‖ {:.4} against min eig Q {:.1} ({})", a.max_p_dot_norm, a.q0, if a.holds { "holds" } else { "violated" }))
    )?;
    Ok(md)
}

/// The campaign's survival by loss size and controller: how many of the fault times each flew
/// to the end, and the times it was lost at.
fn campaign_table(dir: &Path, design: &DesignFile) -> Result<String> {
    // The campaign flew the runs' aircraft on the runs' design (its schedules' gains theirs).
    let meta = simbus_shared::campaign::CampaignMeta::read(dir).map_err(anyhow::Error::msg)?;
    let same = std::fs::read_dir(dir.join("schedules"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| DesignFile::read(&e.path()).ok())
        .any(|d| d.schedule.grid == design.schedule.grid && d.schedule.points == design.schedule.points);
    if !same {
        bail!("--campaign {}: its schedules are not the runs' (another aircraft, set-up or design): a campaign beside the runs flies their aircraft on their schedule", dir.display());
    }
    let a = &meta.campaign;
    // By file name: the report is read elsewhere than where the campaign was planned.
    let name = |p: &str| Path::new(p).file_name().map_or_else(|| p.to_string(), |n| n.to_string_lossy().into_owned());
    let mut md =
        format!("The campaign `{}` (`{}`, on `{}`): {}. A cell is the cases flown to the end, with the fault times of those lost.\n\n", a.name, name(&a.campaign_file), name(&a.base), a.description);
    let path = dir.join("campaign.csv");
    let text = simbus_shared::files::read_input_text(&path, "campaign table", u64::MAX)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().with_context(|| format!("{}: empty", path.display()))?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).with_context(|| format!("{}: no column {name}", path.display()));
    let (c, l, t, lost) = (col("controller")?, col("lambda_e")?, col("fault_time_s")?, col("diverged")?);
    // λe (descending, as text) → controller → (flown, lost at fault times).
    let mut by: BTreeMap<String, BTreeMap<String, (u32, Vec<String>)>> = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let e = by.entry(f[l].to_string()).or_default().entry(f[c].to_string()).or_default();
        e.0 += 1;
        if f[lost] == "true" {
            e.1.push(f[t].to_string());
        }
    }
    md.push_str("| λe | nominal | adaptive | adaptive-only |\n|---|---|---|---|\n");
    let mut keys: Vec<&String> = by.keys().collect();
    keys.sort_by(|a, b| b.parse::<f64>().unwrap_or(0.0).total_cmp(&a.parse::<f64>().unwrap_or(0.0)));
    for k in keys {
        let cells: Vec<String> = VARIANTS
            .iter()
            .map(|v| match by[k].get(*v) {
                Some((n, lost)) if lost.is_empty() => format!("{n}/{n}"),
                Some((n, lost)) => format!("{}/{n} (lost with the fault at {} s)", *n as usize - lost.len(), lost.join(", ")),
                None => "–".into(),
            })
            .collect();
        writeln!(md, "| {k} | {} |", cells.join(" | "))?;
    }
    Ok(md)
}

pub fn report(inputs: &Inputs, out: &Path) -> Result<()> {
    // Everything read and checked before anything is made.
    let readings = readings(&inputs.runs)?;
    let text = DesignFile::read_text(&inputs.schedule)?;
    let design = DesignFile::parse(&text, &inputs.schedule)?;
    let sha256 = simbus_shared::files::sha256_hex(text.as_bytes());
    for run in readings.iter().flat_map(|r| &r.runs) {
        if run.summary.schedule_sha256.as_deref() != Some(sha256.as_str()) {
            bail!("--schedule {}: not the schedule the run {:?} ({}) flew (its summary's schedule_sha256); give the runs' own", inputs.schedule.display(), run.name, run.summary.scenario_file);
        }
    }
    if simbus_shared::files::in_bus_root(out) {
        bail!("--out {}: inside the bus's folder {}; choose another folder", out.display(), simbus_shared::files::bus_root().display());
    }
    if simbus_shared::run_folder::RunMarker::read(out).is_ok_and(|m| m.is_some()) {
        bail!("--out {}: a run's folder (its run.json): a report goes beside runs, not into one", out.display());
    }
    let campaign = inputs.campaign.as_deref().map(|d| campaign_table(d, &design)).transpose()?;
    let figures = out.join("f16");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    let mut md = String::from(INTRO);
    md.push_str(&flown(&readings[0].runs[0])?);
    writeln!(md, "\n## The schedule's envelope\n")?;
    md.push_str(&envelope(&design)?);
    writeln!(md, "\n## The three claims on the F-16\n")?;
    let all: Vec<Option<[(String, String); 3]>> = readings.iter().map(paper::claims).collect::<Result<_>>()?;
    writeln!(md, "| the paper's claim | {} |\n|---|{}", readings.iter().map(|r| r.title.as_str()).collect::<Vec<_>>().join(" | "), "---|".repeat(readings.len()))?;
    for (i, claim) in CLAIMS.iter().enumerate() {
        let cells: Vec<String> = all.iter().map(|c| c.as_ref().map_or("–".into(), |c| format!("**{}**: {}", c[i].0, c[i].1))).collect();
        writeln!(md, "| {claim} | {} |", cells.join(" | "))?;
    }
    writeln!(md, "\n{}", READING)?;
    for r in &readings {
        writeln!(md, "\n## {} — the runs\n", r.title)?;
        md.push_str(TABLE_HEAD);
        for run in &r.runs {
            md.push_str(&paper::table_row(&run.name, &run.summary));
        }
    }
    if let Some(table) = &campaign {
        writeln!(md, "\n## Over the loss's size and time\n")?;
        md.push_str(table);
    }
    writeln!(md, "\n## Figures\n")?;
    md.push_str(&paper::design_figures(&figures, "f16/", "cf. paper fig."));
    for r in &readings {
        for (file, caption) in paper::figures(r, &figures)? {
            writeln!(md, "![{caption}](f16/{file})\n\n*{caption}.*\n")?;
        }
    }
    let path = out.join("f16.md");
    simbus_shared::files::write_atomic(&path, md.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    simbus_shared::tell!("{}", path.display());
    Ok(())
}

const INTRO: &str = "# The paper's method on the F-16

Generated by `scripts/f16.sh` (`simbus-report f16`). Does the method of Jang, Annaswamy & Lavretsky — an LQR gain schedule over (V, h) augmented by a direct adaptive law — and do its three claims carry over to a second airframe? The airframe is NASA's F-16 of the NESC check cases (`models/nesc/f16`, DAVE-ML after NASA TM-2003-212145: aerodynamics, inertia, engine; the same files that meet check cases 11–16), flown by the paper's controller, unchanged, on a schedule the same `control` code designs for it: trimmed wings level at every point of a grid over its subsonic envelope, linearized (x_p = [α β p q r], u = [δa δe δr]), LQR with Bryson's weights (the inputs' bounds the F-16's travel, ±21.5°, ±25°, ±30°) and the X-15's 12 rad/s pole cap. The experiment mirrors the paper's (`scenarios/f16-climb-elevator-loss.toml`, as committed: a 100 s climbing acceleration from 600 ft/s at 10,000 ft to 800 ft/s at 20,000 ft, M 0.55 to 0.77, the centre of mass at 25 % MAC): a loss of control effectiveness on the elevator channel, Λ = diag(1, λe, 1) (the F-16's model has one symmetric elevator: there is no right flap to lose alone), each variant through the same loop. A run is lost when it crosses the scenario's `[divergence]` (the X-15's bounds, the floor at 1,000 ft); errors are RMS from the fault on.
";

const READING: &str = "**How to read it.** A loss of effectiveness on one channel of an LQR loop is within the linear design's guaranteed gain margin, [1/2, ∞) in each channel, down to λe = 0.5, and the F-16's nominal controller holds the climb well past that: as the X-15's does under the same symmetric fault (`docs/paper/REPORT.md`, \"Λ on the elevator channel\"), it survives the paper's 20 % loss, so the first claim needs a larger loss (the campaign below finds where). Where the loss is large and early enough to lose the nominal controller, the augmented one keeps tracking: the second claim carries over. The third — the adaptive law alone stable but oscillating — is measured as RMS q after the fault at least three times the augmented controller's; the table says at which loss it holds. The adaptive law's constants (Γ, θ_max, the reference model's pole cap) are the X-15's, not tuned for the F-16.";
