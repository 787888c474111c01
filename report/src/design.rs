//! Figures 2 and 3 of the paper from a designed schedule: the operating points with the command,
//! and the poles of A_p and A_m at three points.

use crate::plot::{self, Markers, Series};
use anyhow::{Context, Result};
use control::design_file::DesignFile;
use plotters::style::RGBColor;
use simbus_shared::scenario::Scenario;
use std::path::Path;

const COLORS: [RGBColor; 3] = [RGBColor(200, 30, 30), RGBColor(20, 90, 200), RGBColor(20, 150, 60)];
const GREY: RGBColor = RGBColor(60, 60, 60);

pub fn figures(schedule_path: &Path, scenario: Option<&Path>, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating the figures' folder {}", out.display()))?;
    let s = DesignFile::read(schedule_path)?;
    let kept: Vec<(f64, f64)> = s.points.iter().map(|p| (p.velocity_fps, p.altitude_ft / 1000.0)).collect();
    let excluded: Vec<(f64, f64)> = s.excluded.iter().map(|p| (p.velocity_fps, p.altitude_ft / 1000.0)).collect();
    let mut lines = Vec::new();
    let mut markers = vec![
        Markers { label: format!("operating points ({})", kept.len()), color: COLORS[1], size: 5, filled: true, points: kept },
        Markers { label: format!("no trim ({})", excluded.len()), color: COLORS[0], size: 5, filled: false, points: excluded },
    ];
    let mut command: Option<Vec<(f64, f64)>> = None;
    if let Some(path) = scenario {
        let sc = Scenario::load(path).with_context(|| format!("reading {}", path.display()))?;
        command = Some(sc.command.waypoints.iter().map(|w| (w.velocity_fps, w.altitude_ft)).collect());
        let wp: Vec<(f64, f64)> = sc.command.waypoints.iter().map(|w| (w.velocity_fps, w.altitude_ft / 1000.0)).collect();
        lines.push(Series { label: format!("command ({})", sc.name), color: GREY, dashed: false, points: wp.clone() });
        markers.push(Markers { label: "waypoints (every 10 s)".into(), color: COLORS[2], size: 4, filled: true, points: wp });
    }
    plot::scatter(&out.join("fig2-operating-points.png"), "Operating points and command (cf. paper fig. 2)", "V (ft/s)", "h (1000 ft)", &lines, &markers, (1000, 650))?;

    let at = |v: f64, h: f64| s.points.iter().find(|p| p.velocity_fps == v && p.altitude_ft == h);
    // The paper's three points where the schedule has them (the X-15's), else the kept points
    // nearest the command's start, middle and end (in grid units), else the grid's corners.
    let paper_points = [(2000.0, 40000.0), (5000.0, 60000.0), (5000.0, 120000.0)];
    let at_three: Vec<(f64, f64)> = if paper_points.iter().all(|(v, h)| at(*v, *h).is_some()) {
        paper_points.to_vec()
    } else {
        let g = &s.schedule.grid;
        let span = |a: &[f64]| (a[a.len() - 1] - a[0]).max(1.0);
        let (sv, sh) = (span(&g.velocities_fps), span(&g.altitudes_ft));
        let nearest = |v: f64, h: f64| {
            s.points.iter().min_by(|a, b| {
                let d = |p: &&control::design_file::PointRecord| ((p.velocity_fps - v) / sv).powi(2) + ((p.altitude_ft - h) / sh).powi(2);
                d(a).total_cmp(&d(b))
            })
        };
        let targets: Vec<(f64, f64)> = match &command {
            Some(w) if !w.is_empty() => [0, w.len() / 2, w.len() - 1].iter().map(|&i| w[i]).collect(),
            _ => vec![
                (g.velocities_fps[0], g.altitudes_ft[0]),
                (g.velocities_fps[g.velocities_fps.len() - 1], g.altitudes_ft[0]),
                (g.velocities_fps[g.velocities_fps.len() - 1], g.altitudes_ft[g.altitudes_ft.len() - 1]),
            ],
        };
        let mut chosen: Vec<(f64, f64)> = Vec::new();
        for (v, h) in targets {
            if let Some(p) = nearest(v, h) {
                if !chosen.contains(&(p.velocity_fps, p.altitude_ft)) {
                    chosen.push((p.velocity_fps, p.altitude_ft));
                }
            }
        }
        chosen
    };
    type Poles = fn(&control::design_file::PointRecord) -> &[control::design_file::Eigenvalue];
    let figures: [(Poles, &str, &str); 2] =
        [(|p| &p.eig_a, "fig3a-poles-open-loop.png", "Poles of A_p (cf. paper fig. 3a)"), (|p| &p.eig_a_m, "fig3b-poles-reference-model.png", "Poles of A_m (cf. paper fig. 3b)")];
    for (poles, file, title) in figures {
        let mut m = Vec::new();
        for (i, (v, h)) in at_three.iter().enumerate() {
            let Some(p) = at(*v, *h) else { continue };
            let pts = poles(p).iter().map(|e| (e.re, e.im)).collect();
            m.push(Markers { label: format!("V {v:.0} ft/s, h {:.0} ft", h), color: COLORS[i], size: 5, filled: i != 1, points: pts });
        }
        plot::scatter(&out.join(file), title, "Re (1/s)", "Im (rad/s)", &[], &m, (900, 600))?;
    }
    simbus_shared::tell!("figures written to {}", out.display());
    Ok(())
}
