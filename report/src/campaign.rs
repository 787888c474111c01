//! The campaign report: `REPORT.md` and its figures from a campaign folder's `campaign.csv` and
//! `campaign.json` (written by `simbus campaign`).
//!
//! The first swept parameter is the fault's size (e.g. λe) and the second, if any, its time
//! (further parameters are aggregated over: a cell survives when all its cases do); a
//! larger value of the first is taken to be the milder fault (as for an effectiveness λ), which
//! the report says where it uses it. Survival means the run completed: no divergence and no abort.

use crate::plot::{self, Markers, Series};
use anyhow::{bail, Context, Result};
use plotters::style::RGBColor;
use simbus_shared::campaign::{columns, CampaignMeta};
use std::fmt::Write as _;
use std::path::Path;

const COLORS: [RGBColor; 3] = [RGBColor(200, 30, 30), RGBColor(20, 90, 200), RGBColor(20, 150, 60)];
/// Most distinct values of a parameter for which the report prints per-value tables.
const GRID_MAX: usize = 15;
const GREEN: RGBColor = RGBColor(30, 150, 60);
const RED: RGBColor = RGBColor(200, 30, 30);

/// One row of campaign.csv.
#[derive(Debug, Clone)]
pub struct CaseRow {
    pub controller: String,
    pub params: Vec<String>,
    pub survived: bool,
    pub diverged_at_s: Option<f64>,
    /// Which bound the run crossed (`summary.json`'s `divergence.kind`), when it was lost.
    pub loss: Option<String>,
    pub rms_alpha_deg: f64,
    pub rms_altitude_ft: f64,
    pub rms_velocity_fps: f64,
}

pub struct Table {
    pub name: String,
    pub description: String,
    pub parameters: Vec<String>,
    pub controllers: Vec<String>,
    pub rows: Vec<CaseRow>,
    pub cases: u64,
    pub cases_per_minute: Option<f64>,
    pub jobs: Option<u64>,
}

fn num(s: &str) -> Option<f64> {
    s.parse().ok()
}

pub fn read(dir: &Path) -> Result<Table> {
    let meta = CampaignMeta::read(dir).map_err(anyhow::Error::msg)?;
    let parameters: Vec<String> = meta.campaign.parameters.iter().map(|p| p.name.clone()).collect();
    let controllers: Vec<String> = meta.campaign.controllers.iter().map(|v| v.name().to_string()).collect();
    if parameters.is_empty() || controllers.is_empty() {
        bail!("{}: no `parameters` or `controllers`", dir.join("campaign.json").display());
    }
    let csv_path = dir.join("campaign.csv");
    // Read as any input is (a regular file, bounded): a FIFO in its place is refused, not waited on.
    let bytes = simbus_shared::files::read_input(&csv_path, "campaign table", 1 << 30)?;
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader.headers()?.clone();
    let col = |name: &str| header.iter().position(|h| h == name).with_context(|| format!("{}: no column `{name}`", csv_path.display()));
    let (c_controller, c_completed, c_div_at, c_kind) = (col(columns::CONTROLLER)?, col(columns::COMPLETED)?, col(columns::DIVERGED_AT_S)?, col(columns::DIVERGENCE_KIND)?);
    let (c_alpha, c_h, c_v) = (col(columns::RMS_ALPHA_ERROR_DEG)?, col(columns::RMS_ALTITUDE_ERROR_FT)?, col(columns::RMS_VELOCITY_ERROR_FPS)?);
    let c_params: Vec<usize> = parameters.iter().map(|p| col(p)).collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for (i, r) in reader.records().enumerate() {
        let r = r.with_context(|| format!("{}: row {}", csv_path.display(), i + 2))?;
        let at = |c: usize| format!("{}: row {} column `{}`", csv_path.display(), i + 2, &header[c]);
        // NaN is a number: a case that ended before the window its errors are measured over
        // (lost before its fault) has none, and is a result all the same.
        let number = |c: usize| num(&r[c]).with_context(|| format!("{}: {:?} is not a number", at(c), &r[c]));
        let controller = r[c_controller].to_owned();
        if !controllers.contains(&controller) {
            bail!("{}: {controller:?} is not one of campaign.json's controllers ({}): the table is of another campaign", at(c_controller), controllers.join(", "));
        }
        rows.push(CaseRow {
            controller,
            params: c_params.iter().map(|&c| r[c].to_owned()).collect(),
            survived: match &r[c_completed] {
                "true" => true,
                "false" => false,
                other => bail!("{}: {other:?}, expected true or false", at(c_completed)),
            },
            diverged_at_s: num(&r[c_div_at]),
            loss: Some(r[c_kind].to_owned()).filter(|k| !k.is_empty()),
            rms_alpha_deg: number(c_alpha)?,
            rms_altitude_ft: number(c_h)?,
            rms_velocity_fps: number(c_v)?,
        });
    }
    Ok(Table {
        name: meta.campaign.name,
        description: meta.campaign.description,
        parameters,
        controllers,
        rows,
        cases: meta.cases as u64,
        cases_per_minute: meta.last_run.as_ref().map(|r| r.cases_per_minute),
        jobs: meta.last_run.as_ref().and_then(|r| r.jobs).map(|j| j as u64),
    })
}

/// The survival boundary of one controller in the first parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// Smallest value at which the controller survived every case (all second-parameter values),
    /// and every larger value too.
    pub survives_all_from: Option<f64>,
    /// Smallest value at which it survived at least one case.
    pub survives_some_at: Option<f64>,
    /// Per second-parameter value: the smallest first-parameter value from which every larger
    /// one survives too.
    pub by_second: Vec<(String, Option<f64>)>,
}

impl Table {
    fn of(&self, controller: &str) -> impl Iterator<Item = &CaseRow> {
        let c = controller.to_owned();
        self.rows.iter().filter(move |r| r.controller == c)
    }

    /// The first parameter's distinct numeric values, descending (mildest first).
    fn first_values(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.rows.iter().filter_map(|r| num(&r.params[0])).collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v.dedup();
        v
    }

    fn second_values(&self) -> Vec<String> {
        if self.parameters.len() < 2 {
            return vec![String::new()];
        }
        let mut v: Vec<String> = self.rows.iter().map(|r| r.params[1].clone()).collect();
        v.sort_by(|a, b| match (num(a), num(b)) {
            (Some(x), Some(y)) => x.total_cmp(&y),
            _ => a.cmp(b),
        });
        v.dedup();
        v
    }

    fn second_of(&self, r: &CaseRow) -> String {
        if self.parameters.len() < 2 {
            String::new()
        } else {
            r.params[1].clone()
        }
    }

    pub fn boundary(&self, controller: &str) -> Boundary {
        let firsts = self.first_values();
        // Walking down from the mildest value, the last value before the first loss.
        let walk = |ok: &dyn Fn(f64) -> Option<bool>| {
            let mut last = None;
            for &v in &firsts {
                match ok(v) {
                    Some(true) => last = Some(v),
                    Some(false) => break,
                    None => {}
                }
            }
            last
        };
        let all = walk(&|v| {
            let cases: Vec<&CaseRow> = self.of(controller).filter(|r| num(&r.params[0]) == Some(v)).collect();
            (!cases.is_empty()).then(|| cases.iter().all(|r| r.survived))
        });
        let some = self.of(controller).filter(|r| r.survived).filter_map(|r| num(&r.params[0])).fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))));
        let by_second = self
            .second_values()
            .into_iter()
            .map(|s| {
                let b = walk(&|v| {
                    let cases: Vec<&CaseRow> = self.of(controller).filter(|r| num(&r.params[0]) == Some(v) && self.second_of(r) == s).collect();
                    (!cases.is_empty()).then(|| cases.iter().all(|r| r.survived))
                });
                (s, b)
            })
            .collect();
        Boundary { survives_all_from: all, survives_some_at: some, by_second }
    }

    /// Mean of a metric over the surviving cases of a controller at a first-parameter value.
    fn mean_at(&self, controller: &str, v: f64, metric: fn(&CaseRow) -> f64) -> Option<f64> {
        let xs: Vec<f64> = self.of(controller).filter(|r| r.survived && num(&r.params[0]) == Some(v)).map(metric).filter(|x| x.is_finite()).collect();
        (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
    }
}

/// Whether a `divergence.kind` is one of the lost-track bounds.
fn is_lost_track(kind: &str) -> bool {
    matches!(kind, "altitude-error" | "velocity-error")
}

/// A `divergence.kind` in one word for the map's cells.
fn loss_word(kind: &str) -> &str {
    match kind {
        "altitude-error" | "velocity-error" => "track",
        "alpha" => "α",
        "beta" => "β",
        "altitude" => "floor",
        "plant" => "plant",
        other => other,
    }
}

/// A parameter value as the campaign gave it (0.4), or to 3 decimals when drawn (0.193).
fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("none".to_owned(), |v| {
        let exact = format!("{v}");
        if exact.len() <= 6 {
            exact
        } else {
            format!("{v:.3}")
        }
    })
}

fn fmt_metric(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_owned(), |v| format!("{v:.digits$}"))
}

/// The table's headline, a line per controller, for the terminal when a campaign ends: its
/// cases and how they ended, where it survives every case in the first parameter, and the
/// median RMS altitude error of its survivors.
pub fn headline(dir: &Path) -> Result<String> {
    let t = read(dir)?;
    let p1 = &t.parameters[0];
    let width = t.controllers.iter().map(String::len).max().unwrap_or(0);
    let mut out = String::new();
    for c in &t.controllers {
        let n = t.of(c).count();
        let ok = t.of(c).filter(|r| r.survived).count();
        let track = t.of(c).filter(|r| r.loss.as_deref().is_some_and(is_lost_track)).count();
        let aborted = t.of(c).filter(|r| !r.survived && r.loss.is_none()).count();
        let mut h: Vec<f64> = t.of(c).filter(|r| r.survived).map(|r| r.rms_altitude_ft).filter(|x| x.is_finite()).collect();
        h.sort_by(f64::total_cmp);
        let median = (!h.is_empty()).then(|| if h.len() % 2 == 1 { h[h.len() / 2] } else { (h[h.len() / 2 - 1] + h[h.len() / 2]) / 2.0 });
        let boundary = if t.first_values().is_empty() { String::new() } else { format!("; survives every case from {p1} = {}", fmt_opt(t.boundary(c).survives_all_from)) };
        writeln!(
            out,
            "  {c:<width$}  {n} cases: {ok} survived, {track} lost track, {} diverged, {aborted} aborted{boundary}; median RMS altitude error {} ft",
            n - ok - track - aborted,
            fmt_metric(median, 1)
        )?;
    }
    Ok(out)
}

/// Writes REPORT.md and the figures into `dir`.
pub fn report(dir: &Path) -> Result<()> {
    let t = read(dir)?;
    let p1 = &t.parameters[0];
    let p2 = t.parameters.get(1);
    let firsts = t.first_values();
    let seconds = t.second_values();
    let mut md = String::new();
    writeln!(md, "# Campaign {}\n", t.name)?;
    if !t.description.is_empty() {
        writeln!(md, "{}\n", t.description)?;
    }
    writeln!(md, "{} of {} cases finished (`campaign.csv`); survival = the run completed (no divergence, no abort).", t.rows.len(), t.cases)?;
    if let (Some(rate), Some(jobs)) = (t.cases_per_minute, t.jobs) {
        writeln!(md, "Throughput of the last run: {rate:.1} cases/min at {jobs} jobs.")?;
    }
    writeln!(md, "\n## Outcome by controller\n\nA lost run either *lost track* (more than the scenario's `divergence.max_altitude_error_ft` or `max_velocity_error_fps` off its command) or *diverged* (α, β or the altitude floor).\n\n| controller | cases | survived | lost track | diverged | aborted |\n|---|---|---|---|---|---|")?;
    for c in &t.controllers {
        let n = t.of(c).count();
        let ok = t.of(c).filter(|r| r.survived).count();
        let track = t.of(c).filter(|r| r.loss.as_deref().is_some_and(is_lost_track)).count();
        let aborted = t.of(c).filter(|r| !r.survived && r.loss.is_none()).count();
        writeln!(md, "| {c} | {n} | {ok} | {track} | {} | {aborted} |", n - ok - track - aborted)?;
    }

    if firsts.is_empty() {
        writeln!(md, "\n(The first parameter, `{p1}`, is not numeric: no boundary or plots.)")?;
    } else {
        writeln!(md, "\n## Survival boundary in `{p1}` and its cost\n")?;
        writeln!(md, "Larger `{p1}` is taken as the milder fault. *Survives every case from*: the smallest `{p1}` at which the controller survived every case{}, and every larger value too. RMS errors are after the fault, averaged over the surviving cases at that value.\n", p2.map(|p| format!(" (every `{p}`)")).unwrap_or_default())?;
        writeln!(md, "| controller | survives every case from `{p1}` = | survives some case down to `{p1}` = | RMS α − α_m there (deg) | RMS h error there (ft) | RMS V error there (ft/s) |\n|---|---|---|---|---|---|")?;
        for c in &t.controllers {
            let b = t.boundary(c);
            let at = b.survives_all_from;
            let m = |f: fn(&CaseRow) -> f64, d| fmt_metric(at.and_then(|v| t.mean_at(c, v, f)), d);
            writeln!(md, "| {c} | {} | {} | {} | {} | {} |", fmt_opt(at), fmt_opt(b.survives_some_at), m(|r| r.rms_alpha_deg, 3), m(|r| r.rms_altitude_ft, 1), m(|r| r.rms_velocity_fps, 1))?;
        }
        // Per-value tables only for a grid (a sample's values are all different: the figures show it).
        let grid = firsts.len() <= GRID_MAX && seconds.len() <= GRID_MAX;
        if let (Some(p2), true) = (p2, grid) {
            writeln!(md, "\nThe boundary at each `{p2}` (the smallest `{p1}` from which every milder case survived):\n")?;
            writeln!(md, "| `{p2}` | {} |\n|---|{}", t.controllers.join(" | "), "---|".repeat(t.controllers.len()))?;
            let bounds: Vec<Boundary> = t.controllers.iter().map(|c| t.boundary(c)).collect();
            for (i, s) in seconds.iter().enumerate() {
                writeln!(md, "| {s} | {} |", bounds.iter().map(|b| fmt_opt(b.by_second[i].1)).collect::<Vec<_>>().join(" | "))?;
            }
            // The boundary figure.
            if seconds.iter().all(|s| num(s).is_some()) {
                let lines: Vec<Series> = t
                    .controllers
                    .iter()
                    .zip(&bounds)
                    .enumerate()
                    .map(|(i, (c, b))| Series { label: c.clone(), color: COLORS[i % 3], dashed: false, points: b.by_second.iter().filter_map(|(s, v)| Some((num(s)?, (*v)?))).collect() })
                    .collect();
                let markers: Vec<Markers> = lines.iter().map(|s| Markers { label: String::new(), color: s.color, size: 4, filled: true, points: s.points.clone() }).collect();
                plot::scatter(&dir.join("boundary.png"), &format!("survival boundary: smallest {p1} survived, by {p2}"), p2, p1, &lines, &markers, (900, 560))?;
                writeln!(md, "\n![survival boundary](boundary.png)")?;
            }
        }

        writeln!(md, "\n## Tracking error vs `{p1}`\n\nMean over the surviving cases at each value (– where none survived).\n")?;
        if grid {
            writeln!(md, "| `{p1}` | {} |\n|---|{}", t.controllers.iter().map(|c| format!("{c}: RMS α − α_m (deg) / h (ft)")).collect::<Vec<_>>().join(" | "), "---|".repeat(t.controllers.len()))?;
        }
        for &v in firsts.iter().take(if grid { usize::MAX } else { 0 }) {
            let cells: Vec<String> =
                t.controllers.iter().map(|c| format!("{} / {}", fmt_metric(t.mean_at(c, v, |r| r.rms_alpha_deg), 3), fmt_metric(t.mean_at(c, v, |r| r.rms_altitude_ft), 1))).collect();
            writeln!(md, "| {v} | {} |", cells.join(" | "))?;
        }
        for (file, metric, label) in [
            ("rms_alpha.png", (|r: &CaseRow| r.rms_alpha_deg) as fn(&CaseRow) -> f64, "RMS α − α_m after the fault (deg)"),
            ("rms_altitude.png", |r: &CaseRow| r.rms_altitude_ft, "RMS altitude error after the fault (ft)"),
        ] {
            let lines: Vec<Series> = t
                .controllers
                .iter()
                .enumerate()
                .map(|(i, c)| Series { label: c.clone(), color: COLORS[i % 3], dashed: false, points: firsts.iter().filter_map(|&v| Some((v, t.mean_at(c, v, metric)?))).collect() })
                .collect();
            let markers: Vec<Markers> = lines.iter().map(|s| Markers { label: String::new(), color: s.color, size: 4, filled: true, points: s.points.clone() }).collect();
            plot::scatter(&dir.join(file), &format!("{label} vs {p1} (surviving cases)"), p1, label, &lines, &markers, (900, 560))?;
            writeln!(md, "\n![{label}]({file})")?;
        }

        if let Some(p2) = p2 {
            writeln!(md, "\n## Divergence map: `{p1}` × `{p2}`\n")?;
            if grid {
                writeln!(md, "✓ survived; ✗ t (why): lost at t s — track: lost track; α, β, floor: the envelope bound crossed; ✗ aborted. A cell with several cases (further parameters) shows its earliest loss.\n")?;
            }
            for c in &t.controllers {
                if grid {
                    writeln!(md, "**{c}**\n\n| `{p1}` \\ `{p2}` | {} |\n|---|{}", seconds.join(" | "), "---|".repeat(seconds.len()))?;
                    for &v in &firsts {
                        let cells: Vec<String> = seconds
                            .iter()
                            .map(|s| {
                                // Every case in the cell (more than one with further parameters): ✓ only if all survived.
                                let cell: Vec<&CaseRow> = t.of(c).filter(|r| num(&r.params[0]) == Some(v) && &r.params[1] == s).collect();
                                let lost: Vec<&&CaseRow> = cell.iter().filter(|r| !r.survived).collect();
                                match (cell.is_empty(), lost.first()) {
                                    (true, _) => " ".to_owned(),
                                    (false, None) => "✓".to_owned(),
                                    (false, Some(_)) => lost
                                        .iter()
                                        .filter_map(|r| Some((r.diverged_at_s?, r.loss.as_deref().unwrap_or(""))))
                                        .min_by(|a, b| a.0.total_cmp(&b.0))
                                        .map_or("✗ aborted".to_owned(), |(d, kind)| format!("✗ {d:.0} ({})", loss_word(kind))),
                                }
                            })
                            .collect();
                        writeln!(md, "| {v} | {} |", cells.join(" | "))?;
                    }
                    writeln!(md)?;
                }
                if seconds.iter().all(|s| num(s).is_some()) {
                    let pts = |ok: bool| t.of(c).filter(|r| r.survived == ok).filter_map(|r| Some((num(&r.params[1])?, num(&r.params[0])?))).collect::<Vec<_>>();
                    let markers = [
                        Markers { label: "survived".into(), color: GREEN, size: 7, filled: true, points: pts(true) },
                        Markers { label: "lost".into(), color: RED, size: 7, filled: false, points: pts(false) },
                    ];
                    let file = format!("map_{}.png", c.replace(|ch: char| !ch.is_ascii_alphanumeric(), "_"));
                    plot::scatter(&dir.join(&file), &format!("{c}: survived (filled) and lost (open), {p1} × {p2}"), p2, p1, &[], &markers, (800, 560))?;
                    writeln!(md, "![{c} divergence map]({file})\n")?;
                }
            }
        }
    }
    let path = dir.join("REPORT.md");
    simbus_shared::files::write_atomic(&path, md.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(controller: &str, l: f64, t: f64, survived: bool) -> CaseRow {
        CaseRow {
            controller: controller.into(),
            params: vec![l.to_string(), t.to_string()],
            survived,
            diverged_at_s: (!survived).then_some(t + 5.0),
            loss: (!survived).then(|| "altitude-error".to_string()),
            rms_alpha_deg: l,
            rms_altitude_ft: 10.0 * l,
            rms_velocity_fps: 1.0,
        }
    }

    #[test]
    fn the_boundary_is_the_last_value_before_the_first_loss() {
        // Survives λ ≥ 0.6 at t = 10 (and, by luck, 0.2 there too), λ ≥ 0.4 at t = 20.
        let mut rows = Vec::new();
        for &l in &[1.0, 0.8, 0.6, 0.4, 0.2] {
            rows.push(row("a", l, 10.0, l >= 0.6 || l == 0.2));
            rows.push(row("a", l, 20.0, l >= 0.4));
        }
        let t = Table { name: "x".into(), description: String::new(), parameters: vec!["l".into(), "t".into()], controllers: vec!["a".into()], rows, cases: 10, cases_per_minute: None, jobs: None };
        let b = t.boundary("a");
        assert_eq!(b.survives_all_from, Some(0.6));
        assert_eq!(b.survives_some_at, Some(0.2));
        assert_eq!(b.by_second, vec![("10".into(), Some(0.6)), ("20".into(), Some(0.4))]);
        assert_eq!(t.mean_at("a", 0.6, |r| r.rms_alpha_deg), Some(0.6));
        assert_eq!(t.mean_at("a", 0.4, |r| r.rms_altitude_ft), Some(4.0));
    }
}
