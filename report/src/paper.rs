//! The paper report: the experiment of sec. V-B in both readings of its fault, the three claims
//! side by side, the mechanism behind the nominal controller's loss in numbers from the runs,
//! the experiment in turbulence, further cases, and figures 4–6 in the paper's panel layout.

use crate::plot::{self, Mark, Panel};
use crate::trajectory::{max_abs, mean, rms, Run};
use anyhow::{bail, Context, Result};
use plotters::style::RGBColor;
use simbus_shared::scenario::{Fault, Surface};
use simbus_shared::summary::Summary;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const COLORS: [RGBColor; 3] = [RGBColor(200, 30, 30), RGBColor(20, 90, 200), RGBColor(20, 150, 60)];
const GREY: RGBColor = RGBColor(60, 60, 60);
pub(crate) const VARIANTS: [&str; 3] = ["nominal", "adaptive", "adaptive-only"];

/// The two readings of the paper's Λ = diag(1, 0.8, 1), in the order the report gives them.
pub const READINGS: [(&str, &str, &str); 2] =
    [("right-flap", "the right flap at 80 % (the paper's words)", "right flap at 80 %"), ("elevator-channel", "Λ on the elevator channel (the paper's matrix)", "Λ on the elevator channel")];

/// What `simbus-report paper` is given.
pub struct Inputs {
    /// READING/VARIANT = DIR.
    pub runs: Vec<(String, PathBuf)>,
    /// VARIANT = DIR, the paper's command without a fault.
    pub no_fault: Vec<(String, PathBuf)>,
    /// NAME = DIR, table rows only.
    pub cases: Vec<(String, PathBuf)>,
    /// LEVEL/VARIANT = DIR: the right-flap scenario in turbulence.
    pub turbulence: Vec<(String, PathBuf)>,
    /// NAME = DIR: runs in turbulence shown for their lateral states (table rows).
    pub turbulence_cases: Vec<(String, PathBuf)>,
    /// The right-flap nominal run with lost track off: where it ends by the altitude floor.
    pub nominal_to_the_floor: Option<PathBuf>,
}

pub(crate) struct Reading {
    pub(crate) key: String,
    pub(crate) title: String,
    /// For figure titles.
    pub(crate) short: String,
    pub(crate) runs: Vec<Run>,
}

impl Reading {
    pub(crate) fn run(&self, variant: &str) -> Option<&Run> {
        self.runs.iter().find(|r| r.name == variant)
    }
}

/// "A/B" = DIR into (A, B, DIR).
pub(crate) fn split<'a>(key: &'a str, what: &str) -> Result<(&'a str, &'a str)> {
    key.split_once('/').with_context(|| format!("{what}: expected A/B=DIR, got {key:?}"))
}

fn load_readings(runs: &[(String, PathBuf)]) -> Result<Vec<Reading>> {
    let mut readings: Vec<Reading> = READINGS.iter().map(|&(key, title, short)| Reading { key: key.into(), title: title.into(), short: short.into(), runs: Vec::new() }).collect();
    for (key, dir) in runs {
        let (reading, variant) = split(key, "--run")?;
        let r = readings.iter_mut().find(|r| r.key == reading).with_context(|| format!("--run {key}: no reading {reading:?} (right-flap, elevator-channel)"))?;
        if !VARIANTS.contains(&variant) {
            bail!("--run {key}: no variant {variant:?} (nominal, adaptive, adaptive-only)");
        }
        r.runs.push(Run::load(variant, dir)?);
    }
    readings.retain(|r| !r.runs.is_empty());
    if readings.is_empty() {
        bail!("no --run READING/VARIANT=DIR given");
    }
    Ok(readings)
}

/// "completed", or when and why the run was lost (or aborted).
fn outcome(s: &Summary) -> String {
    s.outcome().replace("lost at", "**lost** at")
}

pub(crate) const TABLE_HEAD: &str = "| run | outcome | RMS h error (ft) | RMS V error (ft/s) | RMS α − α_m (deg) | max \\|α\\| (deg) | max \\|β\\| (deg) | max \\|p\\| (deg/s) | saturated ticks | max ‖θ‖ |\n|---|---|---|---|---|---|---|---|---|---|\n";

/// A number the controller may not report: "–" when it does not.
fn shown<T: std::fmt::Display>(v: Option<T>, precision: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.precision$}"))
}

pub(crate) fn table_row(label: &str, s: &Summary) -> String {
    let e = &s.rms_error_after_fault;
    format!(
        "| {label} | {} | {:.1} | {:.1} | {} | {:.2} | {:.2} | {:.2} | {} | {} |\n",
        outcome(s),
        e.h_ft,
        e.v_fps,
        shown(e.alpha_deg, 3),
        s.max_abs_deg.alpha,
        s.max_abs_deg.beta,
        s.max_abs_dps.p,
        shown(s.saturated_ticks, 0),
        shown(s.theta_norm_max, 3)
    )
}

/// RMS α − α_m after the fault: the paper's controllers all report it.
fn alpha_error(s: &Summary) -> Result<f64> {
    s.rms_error_after_fault.alpha_deg.with_context(|| format!("{}: no RMS α − α_m (its controller reports no e_alpha_deg)", s.scenario_file))
}

/// The fault's start, where the run has one.
fn fault_time(s: &Summary) -> Option<f64> {
    s.faults.iter().filter(|f| !f.fault.is_process()).map(|f| f.fault.window().0).reduce(f64::min)
}

/// The event lines of a reading's figures: the fault, and each lost run where it was declared lost.
fn marks(runs: &[Run]) -> Vec<Mark> {
    let mut m = Vec::new();
    if let Some(t) = runs.first().and_then(|r| fault_time(&r.summary)) {
        m.push(Mark { x: t, label: format!("fault at {t:.0} s"), color: GREY, dashed: true });
    }
    for (i, r) in runs.iter().enumerate() {
        if let (Some(t), Some(l)) = (r.summary.diverged_at_s, &r.summary.divergence) {
            let why = if l.is_lost_track() { "lost track" } else { "diverged" };
            m.push(Mark { x: t, label: format!("{} declared lost at {t:.1} s ({why})", r.name), color: COLORS[i % 3], dashed: false });
        }
    }
    m
}

fn panels(runs: &[Run], cols: &[(&str, &str)]) -> Result<Vec<Panel>> {
    cols.iter()
        .map(|(col, label)| {
            let series = runs.iter().enumerate().map(|(i, r)| r.trajectory.series(col, &r.name, COLORS[i % 3], false)).collect::<Result<Vec<_>>>()?;
            Ok(Panel { y_label: label.to_string(), series })
        })
        .collect()
}

/// Figures 4–6 (and ‖θ‖, ‖e‖) of one reading; returns their files and captions.
pub(crate) fn figures(r: &Reading, out: &Path) -> Result<Vec<(String, String)>> {
    let runs = &r.runs;
    let marks = marks(runs);
    let name = |n: &str| format!("fig{n}-{}.png", r.key);
    let mut v = Panel { y_label: "V (ft/s)".into(), series: vec![runs[0].trajectory.series("velocity_cmd_fps", "command", GREY, true)?] };
    let mut h = Panel { y_label: "h (ft)".into(), series: vec![runs[0].trajectory.series("altitude_cmd_ft", "command", GREY, true)?] };
    for (i, run) in runs.iter().enumerate() {
        v.series.push(run.trajectory.series("velocity_fps", &run.name, COLORS[i % 3], false)?);
        h.series.push(run.trajectory.series("altitude_ft", &run.name, COLORS[i % 3], false)?);
    }
    let mut files = Vec::new();
    let mut figure = |n: &str, caption: String, panels: Vec<Panel>| -> Result<()> {
        plot::stacked(&out.join(name(n)), &caption, "t (s)", &panels, &marks)?;
        files.push((name(n), caption));
        Ok(())
    };
    figure("4", format!("V and h against the command (paper fig. 4): {}", r.short), vec![v, h])?;
    figure(
        "5",
        format!("α, β, p, q, r (paper fig. 5): {}", r.short),
        panels(runs, &[("alpha_deg", "α (deg)"), ("beta_deg", "β (deg)"), ("p_dps", "p (deg/s)"), ("q_dps", "q (deg/s)"), ("r_dps", "r (deg/s)")])?,
    )?;
    figure(
        "6",
        format!("Control inputs (paper fig. 6): {}", r.short),
        panels(runs, &[("aileron_cmd_deg", "δa (deg)"), ("elevator_cmd_deg", "δe (deg)"), ("rudder_cmd_deg", "δr (deg)"), ("throttle", "throttle")])?,
    )?;
    figure("7", format!("Adaptation, ‖θ‖ and ‖e‖: {}", r.short), panels(runs, &[("theta_norm", "‖θ‖"), ("e_norm", "‖e‖ (rad, rad/s)")])?)?;
    Ok(files)
}

/// RMS pitch rate from the fault on.
fn rms_q_after(r: &Run) -> Result<f64> {
    let from = r.summary.rms_error_after_fault.from_s;
    Ok(rms(&r.trajectory.window("q_dps", from, f64::INFINITY)?))
}

/// The three claims for one reading: (verdict, the numbers behind it).
pub(crate) fn claims(r: &Reading) -> Result<Option<[(String, String); 3]>> {
    let (Some(nom), Some(ad), Some(ao)) = (r.run("nominal"), r.run("adaptive"), r.run("adaptive-only")) else { return Ok(None) };
    let (n, a, o) = (&nom.summary, &ad.summary, &ao.summary);
    let (e_nom, e_ad, e_ao) = (alpha_error(n)?, alpha_error(a)?, alpha_error(o)?);
    let c1 = if n.diverged {
        ("reproduced".into(), format!("{} (RMS h error until then {:.0} ft).", n.outcome(), n.rms_error_after_fault.h_ft))
    } else {
        ("not reproduced".into(), format!("completes; RMS h error after the fault {:.0} ft, α − α_m {e_nom:.3}°.", n.rms_error_after_fault.h_ft))
    };
    let c2_verdict = match (a.completed, e_ad < e_nom) {
        (true, true) => "reproduced",
        (true, false) => "partly reproduced",
        (false, _) => "not reproduced",
    };
    let c2 = (
        c2_verdict.into(),
        format!(
            "{}; RMS h error {:.0} ft, V error {:.0} ft/s after the fault; α − α_m {:.3}° against the nominal's {:.3}°{}.",
            if a.completed { "completes".to_string() } else { a.outcome() },
            a.rms_error_after_fault.h_ft,
            a.rms_error_after_fault.v_fps,
            e_ad,
            e_nom,
            if n.diverged { " (over the nominal's flight until it was lost)" } else { "" }
        ),
    );
    let (q_ao, q_ad) = (rms_q_after(ao)?, rms_q_after(ad)?);
    let oscillates = q_ao > 3.0 * q_ad;
    let c3_verdict = match (o.completed, oscillates) {
        (true, true) => "reproduced",
        (false, true) => "oscillation reproduced, stability not",
        (_, false) => "not reproduced",
    };
    let c3 = (
        c3_verdict.into(),
        format!(
            "{}; RMS q after the fault {q_ao:.2}°/s against the augmented controller's {q_ad:.2}°/s; α − α_m {:.2}°, max |α| {:.1}°.",
            if o.completed { "completes".to_string() } else { o.outcome() },
            e_ao,
            o.max_abs_deg.alpha
        ),
    );
    Ok(Some([c1, c2, c3]))
}

/// The right stabilizer's effectiveness in a run's scenario, if its fault is that one.
fn right_tail_effectiveness(s: &Summary) -> Result<Option<(f64, f64)>> {
    Ok(s.faults.iter().find_map(|f| match f.fault {
        Fault::SurfaceEffectiveness { start_s, surface: Surface::RightStabilizer, effectiveness, .. } => Some((start_s, effectiveness)),
        _ => None,
    }))
}

/// The mechanism of the nominal's loss under the right-flap fault, in the runs' numbers.
fn mechanism(r: &Reading, to_the_floor: Option<&Run>) -> Result<Option<String>> {
    let (Some(nom), Some(ad)) = (r.run("nominal"), r.run("adaptive")) else { return Ok(None) };
    let Some((t_f, eta)) = right_tail_effectiveness(&nom.summary)? else { return Ok(None) };
    let (nt, at) = (&nom.trajectory, &ad.trajectory);
    let right = nt.at("right_deg", t_f)?;
    let d = (1.0 - eta) / 2.0 * right;
    let p_steady = mean(&nt.window("p_dps", t_f + 1.0, t_f + 6.0)?);
    let phi = nt.unwrapped_roll_deg()?;
    let t = nt.col("t_s")?;
    let i_f = t.partition_point(|x| *x < t_f);
    let past_90 = t.iter().zip(&phi).skip(i_f).find(|(_, p)| p.abs() > 90.0).map(|(x, _)| *x);
    let turns = nt.roll_turns_from(t_f)?;
    let h = nt.col("altitude_ft")?;
    let peak = t.iter().zip(h).skip(i_f).fold((t_f, f64::NEG_INFINITY), |m, (x, y)| if *y > m.1 { (*x, *y) } else { m });
    let mut md = String::new();
    writeln!(md, "## Why the nominal controller loses the aircraft, in numbers\n")?;
    writeln!(
        md,
        "At {t_f:.0} s the right stabilizer stands at δR = {right:.2}° (the trim elevator of the climb). Keeping {:.0} % of its effectiveness, it now makes a differential deflection of (1 − η)/2 · δR = {d:+.3}° that nobody commanded: with δa = (δL − δR)/2, the aileron channel carries a constant input disturbance d(t) ≈ {d:+.3}° as long as the tail holds its trim, and the elevator loses {:.0} % of its effectiveness besides.",
        100.0 * eta,
        100.0 * (1.0 - eta) / 2.0
    )?;
    let lost = nom.summary.diverged_at_s.map_or("it ends".to_string(), |t| format!("it is declared lost at {t:.1} s"));
    writeln!(
        md,
        "\nThe LQR regulates x_p = [α β p q r], which holds no bank angle: against a constant roll moment, state feedback settles at a steady roll *rate*, not at a bank. The nominal run rolls at {p_steady:+.2}°/s on average over {:.0}–{:.0} s; φ passes 90° at {}, and by the time {lost} ({}) it has rolled through {turns:.1} turns; its altitude peaked at {:.0} ft at {:.1} s and falls from there.{}",
        t_f + 1.0,
        t_f + 6.0,
        past_90.map_or("no time".into(), |x| format!("{x:.1} s")),
        nom.summary.divergence_reason.as_deref().unwrap_or("completed"),
        peak.1,
        peak.0,
        match to_the_floor {
            Some(f) => floor_sentence(f, t_f)?,
            None => String::new(),
        }
    )?;
    let (u_ad_a, d_mean) = (mean(&at.window("u_ad_a_deg", t_f + 10.0, f64::INFINITY)?), mean(&at.window("right_deg", t_f + 10.0, f64::INFINITY)?) * (1.0 - eta) / 2.0);
    let phi_ad_max = max_abs(&at.unwrapped_roll_deg()?[at.col("t_s")?.partition_point(|x| *x < t_f)..]);
    writeln!(
        md,
        "\nThe adaptive law's constant term is the paper's θ_d* = −d(t) (ω ends in ones, so θ_dᵀ·1 is a learned input bias): in the augmented run the aileron channel of u_ad settles at {u_ad_a:+.3}° against −d = {:+.3}° (means over {:.0}–160 s), the roll rate returns to {:+.3}°/s on average and φ stays within {phi_ad_max:.1}°.\n",
        -d_mean,
        t_f + 10.0,
        mean(&at.window("p_dps", t_f + 10.0, f64::INFINITY)?)
    )?;
    Ok(Some(md))
}

/// Where the nominal run ends when lost track is off: its fall and its turns.
fn floor_sentence(f: &Run, t_f: f64) -> Result<String> {
    let turns = f.trajectory.roll_turns_from(t_f)?;
    Ok(match (f.summary.diverged_at_s, &f.summary.divergence_reason) {
        (Some(t), Some(why)) => format!(" Flown on with lost track turned off, it rolls over and over — {turns:.1} turns in all — and falls, lost at {t:.1} s ({why})."),
        _ => format!(" Flown on with lost track turned off, it rolls through {turns:.1} turns and {}.", f.summary.outcome()),
    })
}

/// The roll figure of the mechanism: φ unwrapped, p, and u_ad's aileron channel against −d.
fn roll_figure(r: &Reading, floor: Option<&Run>, out: &Path) -> Result<Option<(String, String)>> {
    let Some(nom) = r.run("nominal") else { return Ok(None) };
    let Some((t_f, eta)) = right_tail_effectiveness(&nom.summary)? else { return Ok(None) };
    let mut phi = Panel { y_label: "φ unwrapped (deg)".into(), series: vec![] };
    let roll = |run: &Run, label: String, color, dashed| -> Result<plot::Series> {
        let unwrapped = run.trajectory.unwrapped_roll_deg()?;
        let t = run.trajectory.col("t_s")?;
        let step = (t.len() / 4000).max(1);
        Ok(plot::Series { label, color, dashed, points: t.iter().zip(&unwrapped).step_by(step).map(|(a, b)| (*a, *b)).collect() })
    };
    if let Some(f) = floor {
        phi.series.push(roll(f, "nominal, flown on with lost track off".into(), GREY, true)?);
    }
    for (i, run) in r.runs.iter().enumerate() {
        phi.series.push(roll(run, run.name.clone(), COLORS[i % 3], false)?);
    }
    let mut input = Panel { y_label: "aileron channel (deg)".into(), series: vec![] };
    if let Some(ad) = r.run("adaptive") {
        input.series.push(ad.trajectory.series("u_ad_a_deg", "adaptive: u_ad aileron", COLORS[1], false)?);
        let mut minus_d = ad.trajectory.series_of("right_deg", "adaptive: −d = −(1 − η)/2·δR", GREY, true, |x| -(1.0 - eta) / 2.0 * x)?;
        minus_d.points.retain(|(t, _)| *t >= t_f);
        input.series.push(minus_d);
    }
    let panels = vec![phi, panels(&r.runs, &[("p_dps", "p (deg/s)")])?.remove(0), input];
    let file = format!("fig8-roll-{}.png", r.key);
    let caption = format!("Bank angle, roll rate, the adaptive input against −d(t): {}", r.short);
    plot::stacked(&out.join(&file), &caption, "t (s)", &panels, &marks(&r.runs))?;
    Ok(Some((file, caption)))
}

/// The turbulence section: the right-flap scenario at each level, and runs shown for their
/// lateral states.
fn turbulence_section(levels: &[(String, Vec<Run>)], cases: &[(String, Summary)], still: Option<&Reading>) -> Result<String> {
    let mut md = String::new();
    if levels.is_empty() && cases.is_empty() {
        return Ok(md);
    }
    writeln!(md, "## The experiment in turbulence\n")?;
    use flight::turbulence::{high_altitude_sigma_fps, Exceedance};
    writeln!(
        md,
        "Continuous turbulence is the Dryden form of MIL-F-8785C (`[turbulence]` in a scenario; `flight/src/turbulence.rs`): u, v, w and the rotary p, q, r gusts, scale lengths 1,750 ft above 2,000 ft, acting on the airflow the aerodynamics see. The specification's high-altitude chart has little turbulence where the X-15 climbs: light (10⁻²) is still air above 45,000 ft; moderate (10⁻³) is {:.2} ft/s at 50,000 ft and still air above 65,000 ft; severe (10⁻⁵) is {:.1} ft/s at 50,000 ft and {:.1} ft/s above 80,000 ft. So *light* and *moderate* below are the specification's low-altitude intensities, σ = 0.1·W20 with W20 = 15 and 30 kt, held at every altitude (more than the chart gives up here), and *severe* is the chart's own 10⁻⁵ curve at the aircraft's altitude. Each level is one seeded field (seed 1); the campaign `paper-right-flap-sweep` flies three seeds per level and stronger fields.\n",
        high_altitude_sigma_fps(Exceedance::MODERATE, 50_000.0),
        high_altitude_sigma_fps(Exceedance::SEVERE, 50_000.0),
        high_altitude_sigma_fps(Exceedance::SEVERE, 80_000.0)
    )?;
    md.push_str(TABLE_HEAD);
    if let Some(r) = still {
        for run in &r.runs {
            md.push_str(&table_row(&format!("still air, {}", run.name), &run.summary));
        }
    }
    for (level, runs) in levels {
        for run in runs {
            md.push_str(&table_row(&format!("{level} ({}), {}", intensity(&run.summary), run.name), &run.summary));
        }
    }
    for (name, s) in cases {
        md.push_str(&table_row(name, s));
    }
    writeln!(md)?;
    Ok(md)
}

/// A run's turbulence intensity as the scenario gave it.
fn intensity(s: &Summary) -> String {
    match s.turbulence.as_ref().map(|t| (t.sigma_fps, t.exceedance)) {
        Some((Some(sigma), _)) => format!("σ {} ft/s", sigma.components()[0]),
        Some((None, Some(level))) => format!("chart, exceedance {}", level.probability()),
        _ => "still air".into(),
    }
}

/// Writes REPORT.md and the figures.
pub fn report(inputs: &Inputs, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)?;
    let readings = load_readings(&inputs.runs)?;
    let load_all = |pairs: &[(String, PathBuf)]| pairs.iter().map(|(n, d)| Run::load(n, d)).collect::<Result<Vec<_>>>();
    let no_fault = load_all(&inputs.no_fault)?;
    let mut levels: Vec<(String, Vec<Run>)> = Vec::new();
    for (key, dir) in &inputs.turbulence {
        let (level, variant) = split(key, "--turbulence")?;
        let run = Run::load(variant, dir)?;
        match levels.iter_mut().find(|(l, _)| l == level) {
            Some((_, runs)) => runs.push(run),
            None => levels.push((level.to_string(), vec![run])),
        }
    }
    let summaries = |pairs: &[(String, PathBuf)]| pairs.iter().map(|(n, d)| Ok((n.clone(), Summary::read(d).map_err(anyhow::Error::msg)?))).collect::<Result<Vec<_>>>();
    let (cases, turbulence_cases) = (summaries(&inputs.cases)?, summaries(&inputs.turbulence_cases)?);
    let floor = inputs.nominal_to_the_floor.as_deref().map(|d| Run::load("nominal, lost track off", d)).transpose()?;

    let mut md = String::new();
    md.push_str(INTRO);
    writeln!(md, "\n## The three claims, side by side\n")?;
    let all: Vec<Option<[(String, String); 3]>> = readings.iter().map(claims).collect::<Result<_>>()?;
    writeln!(md, "| the paper's claim | {} |\n|---|{}", readings.iter().map(|r| r.title.as_str()).collect::<Vec<_>>().join(" | "), "---|".repeat(readings.len()))?;
    for (i, claim) in CLAIMS.iter().enumerate() {
        let cells: Vec<String> = all.iter().map(|c| c.as_ref().map_or("–".into(), |c| format!("**{}**: {}", c[i].0, c[i].1))).collect();
        writeln!(md, "| {claim} | {} |", cells.join(" | "))?;
    }
    writeln!(md, "\n{}", which_reading(&readings))?;
    for r in &readings {
        if let Some(m) = mechanism(r, floor.as_ref())? {
            md.push_str(&m);
        }
    }
    for r in &readings {
        writeln!(md, "## {} — the runs\n", capitalize(&r.title))?;
        writeln!(md, "Scenario `{}`: {}.\n", r.runs[0].summary.scenario_file, r.runs[0].summary.faults.iter().map(|f| f.description.as_str()).collect::<Vec<_>>().join("; "))?;
        md.push_str(TABLE_HEAD);
        for run in &r.runs {
            md.push_str(&table_row(&run.name, &run.summary));
        }
        writeln!(md)?;
    }
    md.push_str(&turbulence_section(&levels, &turbulence_cases, readings.iter().find(|r| r.key == "right-flap"))?);
    if !cases.is_empty() {
        md.push_str("## Further fault cases\n\n");
        md.push_str(TABLE_HEAD);
        for (name, s) in &cases {
            md.push_str(&table_row(name, s));
        }
        writeln!(md)?;
    }
    if !no_fault.is_empty() {
        md.push_str("## Without a fault\n\n");
        md.push_str(TABLE_HEAD);
        for run in &no_fault {
            md.push_str(&table_row(&run.name, &run.summary));
        }
        writeln!(md)?;
    }
    writeln!(md, "## Figures\n")?;
    md.push_str(&design_figures(out, "", "paper fig."));
    for r in &readings {
        let mut files = figures(r, out)?;
        files.extend(roll_figure(r, floor.as_ref(), out)?);
        for (file, caption) in files {
            writeln!(md, "![{caption}]({file})\n\n*{caption}.*\n")?;
        }
    }
    let path = out.join("REPORT.md");
    simbus_shared::files::write_atomic(&path, md.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    simbus_shared::tell!("{}", path.display());
    Ok(())
}

/// Figures 2 and 3 (`simbus report design`'s) where they are in `folder`, linked as `prefix` +
/// their file, captioned "cf. paper fig. N" or "paper fig. N" (`cf`).
pub(crate) fn design_figures(folder: &Path, prefix: &str, cf: &str) -> String {
    let mut md = String::new();
    for (file, what, n) in [
        ("fig2-operating-points.png", "Operating points and the command", "2"),
        ("fig3a-poles-open-loop.png", "Poles of A_p at three points", "3a"),
        ("fig3b-poles-reference-model.png", "Poles of A_m at the same points", "3b"),
    ] {
        if folder.join(file).exists() {
            let caption = format!("{what} ({cf} {n})");
            let _ = writeln!(md, "![{caption}]({prefix}{file})\n\n*{caption}.*\n");
        }
    }
    md
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| f.to_uppercase().collect::<String>() + c.as_str())
}

pub(crate) const CLAIMS: [&str; 3] = [
    "1. The nominal controller alone loses the aircraft after the failure (\"fails to stabilize the plant\", \"the control inputs grow unbounded\")",
    "2. The augmented (nominal + adaptive) controller keeps tracking the command",
    "3. The adaptive controller alone is stable but oscillates",
];

const INTRO: &str = "# The paper's experiment in this model

Generated by `scripts/paper.sh` (`simbus-report paper`). The paper's case (Jang, Annaswamy & Lavretsky, sec. V-B): a 160 s climb from 50,000 ft to 100,000 ft while V grows from 2,000 to 6,600 ft/s, the paper's saturation limits (±30° elevator and aileron, ±15° rudder), and a control failure at 30 s that the paper writes as Λ = diag(1, 0.8, 1) and describes in words: \"This failure implies 20% loss of the right flap effectiveness.\" The two are not the same fault in a 6-DOF model, so the experiment is flown in both readings:

- **the right flap at 80 %** (`scenarios/paper-elevator-loss.toml`, the headline scenario): the X-15's pitch \"flaps\" are its all-moving horizontal tails; the right one keeps 80 % of its effectiveness. The elevator channel loses 10 %, and the asymmetry makes every elevator deflection roll the aircraft;
- **Λ on the elevator channel** (`scenarios/paper-elevator-channel-loss.toml`): the matrix of eq. (2) taken literally, both tails at 80 %, symmetrically.

A run is *lost* when it crosses a bound of the scenario's `[divergence]` (defaults: |α| > 40°, |β| > 30°, below 10,000 ft, or lost track — more than 5,000 ft off the commanded altitude or 1,000 ft/s off the commanded speed); the tables say which. Errors are RMS from the fault on; α − α_m is the inner loop's tracking error against its reference model.
";

/// Which reading the paper's text supports, and whether the runs bear it out.
fn which_reading(readings: &[Reading]) -> String {
    let nominal_lost = |key: &str| readings.iter().find(|r| r.key == key).and_then(|r| r.run("nominal")).map(|n| n.summary.diverged);
    let text = "**Which reading the paper supports.** Its text names the failure — the right flap — and its results describe what that failure does: the nominal controller \"fails to stabilize the plant\" and its \"control inputs grow unbounded\". Λ = diag(1, 0.8, 1) is how the paper's linear model writes a loss of effectiveness on U1; on the aircraft it stands for a physical failure, and the right-flap reading is that failure.";
    match (nominal_lost("right-flap"), nominal_lost("elevator-channel")) {
        (Some(true), Some(false)) => format!("{text} The runs agree: only in the right-flap reading does the nominal controller lose the aircraft. In the symmetric reading a 20 % loss on one channel is well inside the LQR's guaranteed gain margin [1/2, ∞), and the nominal loop completes the climb.\n"),
        (Some(a), Some(b)) => format!("{text} In this model the nominal controller is {} in the right-flap reading and {} in the symmetric one.\n", if a { "lost" } else { "not lost" }, if b { "lost" } else { "not lost" }),
        _ => format!("{text}\n"),
    }
}
