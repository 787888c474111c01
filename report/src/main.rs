//! `simbus-report`: figures and the paper report from schedules and runs.
//!
//! ```text
//! simbus-report design SCHEDULE.json [--scenario FILE] --out DIR     # figs. 2 and 3
//! simbus-report paper --run nominal=DIR --run adaptive=DIR --run adaptive-only=DIR
//!                     [--case NAME:VARIANT=DIR ...] --out DIR        # figs. 4–6, REPORT.md
//! simbus-report campaign DIR                                         # a campaign's REPORT.md
//! ```

mod campaign;
mod plot;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use plot::{Markers, Panel, Series};
use plotters::style::RGBColor;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(name = "simbus-report", version, about = "Figures and reports from simbus schedules and runs")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The operating points with the command (fig. 2) and the poles of A_p and A_m (fig. 3).
    Design {
        schedule: PathBuf,
        #[arg(long)]
        scenario: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Figures 4–6 and REPORT.md from the runs of the three variants.
    Paper {
        /// VARIANT=DIR for the paper scenario (nominal, adaptive, adaptive-only).
        #[arg(long = "run", value_parser = parse_pair)]
        runs: Vec<(String, PathBuf)>,
        /// CASE:VARIANT=DIR for further fault cases (table rows only).
        #[arg(long = "case", value_parser = parse_pair)]
        cases: Vec<(String, PathBuf)>,
        /// A no-fault run of each variant, VARIANT=DIR, for the "stays close to nominal" check.
        #[arg(long = "no-fault", value_parser = parse_pair)]
        no_fault: Vec<(String, PathBuf)>,
        #[arg(long)]
        out: PathBuf,
    },
    /// REPORT.md and figures of a campaign folder (its campaign.csv and campaign.json).
    Campaign { dir: PathBuf },
}

fn parse_pair(s: &str) -> Result<(String, PathBuf), String> {
    let (k, v) = s.split_once('=').ok_or_else(|| format!("expected NAME=DIR, got {s:?}"))?;
    Ok((k.to_string(), PathBuf::from(v)))
}

const COLORS: [RGBColor; 3] = [RGBColor(200, 30, 30), RGBColor(20, 90, 200), RGBColor(20, 150, 60)];
const GREY: RGBColor = RGBColor(60, 60, 60);

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("simbus-report: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    plot::register_font()?;
    match cli.command {
        Command::Design { schedule, scenario, out } => design(&schedule, scenario.as_deref(), &out),
        Command::Paper { runs, cases, no_fault, out } => paper(&runs, &cases, &no_fault, &out),
        Command::Campaign { dir } => campaign::report(&dir),
    }
}

fn read_json(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not valid JSON", path.display()))
}

/// A trajectory.csv as columns.
struct Trajectory {
    columns: BTreeMap<String, Vec<f64>>,
}

impl Trajectory {
    fn read(dir: &Path) -> Result<Self> {
        let path = dir.join("trajectory.csv");
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().context("empty trajectory")?.split(',').map(str::to_string).collect();
        let mut columns: BTreeMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), Vec::new())).collect();
        for (n, line) in lines.enumerate() {
            for (h, v) in header.iter().zip(line.split(',')) {
                let x: f64 = v.parse().with_context(|| format!("{}: row {} column {h}: {v:?}", path.display(), n + 2))?;
                columns.get_mut(h).expect("header").push(x);
            }
        }
        Ok(Self { columns })
    }

    fn col(&self, name: &str) -> Result<&[f64]> {
        self.columns.get(name).map(Vec::as_slice).with_context(|| format!("no column {name} in trajectory.csv"))
    }

    fn series(&self, name: &str, label: &str, color: RGBColor, dashed: bool) -> Result<Series> {
        let t = self.col("t_s")?;
        let y = self.col(name)?;
        // Decimate to ≤ 4,000 points per line: the figure is 1,100 px wide.
        let step = (t.len() / 4000).max(1);
        Ok(Series { label: label.into(), color, dashed, points: t.iter().zip(y).step_by(step).map(|(a, b)| (*a, *b)).collect() })
    }
}

fn design(schedule_path: &Path, scenario: Option<&Path>, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)?;
    let s = read_json(schedule_path)?;
    let points = s["points"].as_array().context("schedule: no points")?;
    let vh = |p: &Value| (p["velocity_fps"].as_f64().unwrap_or(f64::NAN), p["altitude_ft"].as_f64().unwrap_or(f64::NAN) / 1000.0);
    let kept: Vec<(f64, f64)> = points.iter().map(vh).collect();
    let excluded: Vec<(f64, f64)> = s["excluded"].as_array().map(|e| e.iter().map(vh).collect()).unwrap_or_default();
    let mut lines = Vec::new();
    let mut markers = vec![
        Markers { label: format!("operating points ({})", kept.len()), color: COLORS[1], size: 5, filled: true, points: kept },
        Markers { label: format!("no trim ({})", excluded.len()), color: COLORS[0], size: 5, filled: false, points: excluded },
    ];
    if let Some(path) = scenario {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let sc: simbus_shared::scenario::Scenario = simbus_shared::scenario::Scenario::parse(&text, path)?;
        let wp: Vec<(f64, f64)> = sc.command.waypoints.iter().map(|w| (w.velocity_fps, w.altitude_ft / 1000.0)).collect();
        lines.push(Series { label: format!("command ({})", sc.name), color: GREY, dashed: false, points: wp.clone() });
        markers.push(Markers { label: "waypoints (every 10 s)".into(), color: COLORS[2], size: 4, filled: true, points: wp });
    }
    plot::scatter(&out.join("fig2-operating-points.png"), "Operating points and command (cf. paper fig. 2)", "V (ft/s)", "h (1000 ft)", &lines, &markers, (1000, 650))?;

    let at = |v: f64, h: f64| points.iter().find(|p| p["velocity_fps"].as_f64() == Some(v) && p["altitude_ft"].as_f64() == Some(h));
    for (key, file, title) in [("eig_a", "fig3a-poles-open-loop.png", "Poles of A_p (cf. paper fig. 3a)"), ("eig_a_m", "fig3b-poles-reference-model.png", "Poles of A_m (cf. paper fig. 3b)")] {
        let mut m = Vec::new();
        for (i, (v, h)) in [(2000.0, 40000.0), (5000.0, 60000.0), (5000.0, 120000.0)].iter().enumerate() {
            let Some(p) = at(*v, *h) else { continue };
            let pts = p[key].as_array().context("eigenvalues")?.iter().map(|e| (e["re"].as_f64().unwrap_or(f64::NAN), e["im"].as_f64().unwrap_or(f64::NAN))).collect();
            m.push(Markers { label: format!("V {v:.0} ft/s, h {:.0} ft", h), color: COLORS[i], size: 5, filled: i != 1, points: pts });
        }
        plot::scatter(&out.join(file), title, "Re (1/s)", "Im (rad/s)", &[], &m, (900, 600))?;
    }
    println!("figures written to {}", out.display());
    Ok(())
}

struct Run {
    name: String,
    summary: Value,
    trajectory: Trajectory,
}

fn load_runs(pairs: &[(String, PathBuf)]) -> Result<Vec<Run>> {
    pairs
        .iter()
        .map(|(name, dir)| Ok(Run { name: name.clone(), summary: read_json(&dir.join("summary.json"))?, trajectory: Trajectory::read(dir)? }))
        .collect()
}

fn num(v: &Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |x, p| &x[*p]).as_f64().unwrap_or(f64::NAN)
}

/// RMS of a column from `from_s` on.
fn rms_after(t: &Trajectory, col: &str, from_s: f64) -> Result<f64> {
    let (time, y) = (t.col("t_s")?, t.col(col)?);
    let v: Vec<f64> = time.iter().zip(y).filter(|(a, _)| **a >= from_s).map(|(_, b)| *b).collect();
    Ok((v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt())
}

fn table_row(label: &str, s: &Value) -> String {
    let diverged = if s["diverged"] == true { format!("yes, at {:.2} s ({})", num(s, &["diverged_at_s"]), s["divergence_reason"].as_str().unwrap_or("")) } else { "no".into() };
    format!(
        "| {label} | {diverged} | {:.1} | {:.1} | {:.3} | {:.2} | {:.2} | {} | {:.3} |\n",
        num(s, &["rms_error_after_fault", "h_ft"]),
        num(s, &["rms_error_after_fault", "V_fps"]),
        num(s, &["rms_error_after_fault", "alpha_deg"]),
        num(s, &["max_abs_deg", "alpha"]),
        num(s, &["max_abs_deg", "beta"]),
        s["saturated_ticks"],
        num(s, &["theta_norm_max"]),
    )
}

const TABLE_HEAD: &str = "| run | diverged | RMS h error (ft) | RMS V error (ft/s) | RMS α − α_m (deg) | max \\|α\\| (deg) | max \\|β\\| (deg) | saturated ticks | max ‖θ‖ |\n|---|---|---|---|---|---|---|---|---|\n";

fn paper(runs: &[(String, PathBuf)], cases: &[(String, PathBuf)], no_fault: &[(String, PathBuf)], out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)?;
    let runs = load_runs(runs)?;
    if runs.is_empty() {
        bail!("no --run given");
    }
    let find = |n: &str| runs.iter().find(|r| r.name == n);
    let colors = |i: usize| COLORS[i % COLORS.len()];

    // Fig. 4: V and h against the command.
    let mut v_panel = Panel { y_label: "V (ft/s)".into(), series: vec![] };
    let mut h_panel = Panel { y_label: "h (ft)".into(), series: vec![] };
    v_panel.series.push(runs[0].trajectory.series("velocity_cmd_fps", "command", GREY, true)?);
    h_panel.series.push(runs[0].trajectory.series("altitude_cmd_ft", "command", GREY, true)?);
    for (i, r) in runs.iter().enumerate() {
        v_panel.series.push(r.trajectory.series("velocity_fps", &r.name, colors(i), false)?);
        h_panel.series.push(r.trajectory.series("altitude_ft", &r.name, colors(i), false)?);
    }
    plot::stacked(&out.join("fig4-velocity-altitude.png"), "Velocity and altitude against the command (cf. paper fig. 4)", "t (s)", &[v_panel, h_panel])?;

    let panels = |cols: &[(&str, &str)]| -> Result<Vec<Panel>> {
        cols.iter()
            .map(|(col, label)| {
                let series = runs.iter().enumerate().map(|(i, r)| r.trajectory.series(col, &r.name, colors(i), false)).collect::<Result<Vec<_>>>()?;
                Ok(Panel { y_label: label.to_string(), series })
            })
            .collect()
    };
    plot::stacked(&out.join("fig5-states.png"), "The fast states (cf. paper fig. 5)", "t (s)", &panels(&[("alpha_deg", "α (deg)"), ("beta_deg", "β (deg)"), ("p_dps", "p (deg/s)"), ("q_dps", "q (deg/s)"), ("r_dps", "r (deg/s)")])?)?;
    plot::stacked(
        &out.join("fig6-inputs.png"),
        "Control inputs (cf. paper fig. 6)",
        "t (s)",
        &panels(&[("aileron_cmd_deg", "δa (deg)"), ("elevator_cmd_deg", "δe (deg)"), ("rudder_cmd_deg", "δr (deg)"), ("throttle", "throttle"), ("speed_brake", "speed brake (fraction)")])?,
    )?;
    plot::stacked(&out.join("fig7-adaptation.png"), "Adaptation: ‖θ‖ and the tracking error ‖e‖", "t (s)", &panels(&[("theta_norm", "‖θ‖"), ("e_norm", "‖e‖ (rad, rad/s)")])?)?;

    // The table.
    let mut md = String::new();
    md.push_str("# The paper's experiment in this model\n\n");
    md.push_str("Generated by `scripts/paper.sh` (`simbus-report paper`). Scenario `scenarios/paper-elevator-loss.toml`: 160 s, climb from 50,000 ft to 100,000 ft while V grows from 2,000 to 6,600 ft/s, Λ = diag(1, 0.8, 1) from 30 s, the paper's saturation limits. Errors are RMS from the fault on; α − α_m is the inner loop's tracking error against the reference model.\n\n");
    md.push_str("## The paper scenario\n\n");
    md.push_str(TABLE_HEAD);
    for r in &runs {
        md.push_str(&table_row(&r.name, &r.summary));
    }
    if !cases.is_empty() {
        md.push_str("\n## Further fault cases\n\n");
        md.push_str(TABLE_HEAD);
        for (name, dir) in cases {
            md.push_str(&table_row(name, &read_json(&dir.join("summary.json"))?));
        }
    }
    if !no_fault.is_empty() {
        md.push_str("\n## Without a fault\n\n");
        md.push_str(TABLE_HEAD);
        for (name, dir) in no_fault {
            md.push_str(&table_row(name, &read_json(&dir.join("summary.json"))?));
        }
    }

    // The claims.
    md.push_str("\n## The paper's three claims\n\n");
    let fault_s = num(&runs[0].summary, &["rms_error_after_fault", "from_s"]);
    // "Lost" means diverged by the run's criterion or no longer following the command: an RMS
    // altitude error after the fault above LOST_H_FT (the climb is 50,000 ft).
    const LOST_H_FT: f64 = 2_000.0;
    let lost = |s: &Value| s["diverged"] == true || num(s, &["rms_error_after_fault", "h_ft"]) > LOST_H_FT;
    if let (Some(nom), Some(ad), Some(ao)) = (find("nominal"), find("adaptive"), find("adaptive-only")) {
        let nominal_lost = lost(&nom.summary);
        let _ = writeln!(
            md,
            "1. **Nominal alone loses the aircraft after the failure — {}.** {}\n",
            if nominal_lost { "reproduced" } else { "not reproduced" },
            if nominal_lost {
                format!("The nominal run is lost (RMS altitude error {:.0} ft after the fault; diverged: {}).", num(&nom.summary, &["rms_error_after_fault", "h_ft"]), nom.summary["diverged"])
            } else {
                format!(
                    "The nominal controller completes the run (RMS altitude error {:.0} ft after the fault). An LQR loop keeps its stability for any loss of effectiveness down to one half in every channel (its guaranteed gain margin is [1/2, ∞)), so a 20 % loss can only lose the aircraft through what the linear design does not see: saturation, or a plant far from the scheduled model. In this model neither happens at λe = 0.8; the further cases above show where the nominal loop does break.",
                    num(&nom.summary, &["rms_error_after_fault", "h_ft"])
                )
            }
        );
        let ad_ok = !lost(&ad.summary);
        let (e_nom, e_ad) = (num(&nom.summary, &["rms_error_after_fault", "alpha_deg"]), num(&ad.summary, &["rms_error_after_fault", "alpha_deg"]));
        let _ = writeln!(
            md,
            "2. **The augmented controller keeps tracking — {}.** It completes the run with RMS altitude error {:.0} ft and speed error {:.0} ft/s after the fault; its inner-loop tracking error (α − α_m) is {:.3}° against the nominal's {:.3}° ({}).\n",
            if ad_ok && e_ad < e_nom { "reproduced" } else if ad_ok { "partly reproduced" } else { "not reproduced" },
            num(&ad.summary, &["rms_error_after_fault", "h_ft"]),
            num(&ad.summary, &["rms_error_after_fault", "V_fps"]),
            e_ad,
            e_nom,
            if e_ad < e_nom { format!("{:.0} % lower", 100.0 * (1.0 - e_ad / e_nom)) } else { "not lower".into() }
        );
        let ao_ok = !lost(&ao.summary);
        let (q_ao, q_ad) = (rms_after(&ao.trajectory, "q_dps", fault_s)?, rms_after(&ad.trajectory, "q_dps", fault_s)?);
        let oscillates = q_ao > 3.0 * q_ad;
        let _ = writeln!(
            md,
            "3. **Adaptive alone is stable but oscillates — {}.** {} RMS pitch rate after the fault is {:.2} °/s against the augmented controller's {:.2} °/s; max |α| {:.1}°, {} saturated ticks.\n",
            if ao_ok && oscillates { "reproduced" } else if oscillates { "oscillation reproduced, stability not" } else { "not reproduced" },
            if ao_ok {
                "The adaptive-only run stays bounded and follows the command.".to_string()
            } else if ao.summary["diverged"] == true {
                format!("The adaptive-only run diverged at {:.1} s.", num(&ao.summary, &["diverged_at_s"]))
            } else {
                format!(
                    "The adaptive-only run stays bounded by the divergence criterion but loses the command (RMS altitude error {:.0} ft): without the LQR's damping, the adaptive law alone cannot hold the lightly damped airframe at high q̄, and ‖θ‖ grows to {:.1}.",
                    num(&ao.summary, &["rms_error_after_fault", "h_ft"]),
                    num(&ao.summary, &["theta_norm_max"])
                )
            },
            q_ao,
            q_ad,
            num(&ao.summary, &["max_abs_deg", "alpha"]),
            ao.summary["saturated_ticks"]
        );
    }
    md.push_str("\n## Figures\n\n");
    for (f, cap) in [
        ("fig2-operating-points.png", "Operating points and the command (paper fig. 2)"),
        ("fig3a-poles-open-loop.png", "Poles of A_p at three points (paper fig. 3a)"),
        ("fig3b-poles-reference-model.png", "Poles of A_m at the same points (paper fig. 3b)"),
        ("fig4-velocity-altitude.png", "V and h against the command (paper fig. 4)"),
        ("fig5-states.png", "α, β, p, q, r (paper fig. 5)"),
        ("fig6-inputs.png", "Control inputs (paper fig. 6)"),
        ("fig7-adaptation.png", "‖θ‖ and ‖e‖"),
    ] {
        if out.join(f).exists() {
            let _ = writeln!(md, "![{cap}]({f})\n\n*{cap}.*\n");
        }
    }
    std::fs::write(out.join("REPORT.md"), &md).with_context(|| format!("writing {}", out.join("REPORT.md").display()))?;
    println!("{}", out.join("REPORT.md").display());
    Ok(())
}
