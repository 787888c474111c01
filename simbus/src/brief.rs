//! The block a person reads when a run ends: how it ended, the faults and when they acted,
//! how well it tracked after them, the worst of the flight, what the bus counted, and where its
//! files are with the commands that open its recording. The whole summary is `summary.json`
//! (`simbus run --json` prints it instead).

use simbus_shared::status::RunExit;
use simbus_shared::summary::{ControllerEvent, Summary};
use std::fmt::Write as _;
use std::path::Path;

/// The end of a run in a few lines, for `simbus run` to print.
/// `saved` are the `--viewer save=FILE` recordings beside the run folder's.
pub fn run_block(s: &Summary, out: &Path, saved: &[std::path::PathBuf], exit: RunExit, message: Option<&str>) -> String {
    let mut b = String::new();
    let mode = match s.mode {
        simbus_shared::summary::RunMode::Bus => "through the trio",
        simbus_shared::summary::RunMode::InProcess => "in one process",
    };
    let controller = s.controller.as_deref().unwrap_or("no controller answered");
    let _ = writeln!(b, "{} · {controller} · {mode} · {:.1} s of flight in {:.1} s", s.scenario, s.sim_time_s, s.wall_time_s);
    let outcome = match exit {
        RunExit::Completed => "completed: flown to the end".to_owned(),
        RunExit::Lost => match (s.diverged_at_s, &s.divergence_reason) {
            (Some(t), Some(why)) => format!("LOST at {t:.1} s: {why}"),
            _ => "LOST".to_owned(),
        },
        _ => {
            // The exit's name once: the summary's own outcome begins with it.
            let why = match (message, &s.end) {
                (Some(m), _) => m.to_owned(),
                (None, Some(e)) => format!("the {}: {}", e.process, e.reason),
                (None, None) => s.outcome(),
            };
            let why = why.strip_prefix(&format!("{}: ", exit.name())).map(str::to_owned).unwrap_or(why);
            format!("{}: {why}", exit.name().to_uppercase())
        }
    };
    line(&mut b, "outcome", &outcome);
    for f in &s.faults {
        line(&mut b, if f.index == 0 { "faults" } else { "" }, &format!("fault[{}] {}", f.index, f.description));
    }
    if s.faults.is_empty() {
        line(&mut b, "faults", "none");
    }
    if s.ticks > 0 {
        let e = &s.rms_error_after_fault;
        let alpha = e.alpha_deg.map_or(String::new(), |a| format!(", α − α_m {a:.3}°"));
        if e.h_ft.is_nan() && e.v_fps.is_nan() && s.sim_time_s < e.from_s {
            line(&mut b, "tracking", &format!("none: the run ended at {:.1} s, before {:.1} s, where tracking is measured from", s.sim_time_s, e.from_s));
        } else if e.h_ft.is_nan() && e.v_fps.is_nan() {
            line(&mut b, "tracking", "none: the run flew under no command");
        } else {
            line(&mut b, "tracking", &format!("RMS from {:.1} s: altitude {:.1} ft, speed {:.2} ft/s{alpha}", e.from_s, e.h_ft, e.v_fps));
        }
        let (a, r) = (&s.max_abs_deg, &s.max_abs_dps);
        let theta = s.theta_norm_max.map_or(String::new(), |t| format!("; ‖θ‖ {t:.3}"));
        line(&mut b, "worst", &format!("|α| {:.2}°, |β| {:.2}°; |p| {:.2}, |q| {:.2}, |r| {:.2} °/s{theta}", a.alpha, a.beta, r.p, r.q, r.r));
    }
    line(&mut b, "counted", &counted(s));
    let trajectory = out.join("trajectory.csv");
    line(&mut b, "files", &format!("{}/", out.display()));
    if trajectory.is_file() {
        // The rows the file holds, read from its end: a run that failed writing it has fewer
        // than it flew. A monitor's own count is the exact one (a live monitor's gaps included).
        let on_disk = simbus_shared::trajectory_tail::rows(&trajectory);
        let empty = std::fs::metadata(&trajectory).is_ok_and(|m| m.len() == 0);
        let rows = match (on_disk, s.recording.as_ref().map(|r| r.rows)) {
            (None, _) if empty => "empty: nothing was written".to_owned(),
            (None, _) => "cut: not ending in a whole row".to_owned(),
            (Some(_), Some(1)) | (Some(1), None) if s.ticks == 1 => "1 row".to_owned(),
            (Some(_), Some(n)) | (Some(n), None) if n == s.ticks => format!("{n} rows"),
            (Some(_), Some(n)) | (Some(n), None) => format!("{n} rows of the {} ticks flown", s.ticks),
        };
        line(&mut b, "", &format!("trajectory.csv ({rows}), summary.json (all of it)"));
    } else {
        line(&mut b, "", "summary.json (all of it)");
    }
    // Whole when a monitor's report lists it as it is now (its size and SHA-256): a monitor
    // killed before its report, or one that failed writing it, left it cut. A monitor that
    // failed finished its other files first: only the file its failure names is cut then.
    let reports = crate::trio::monitor_reports(out);
    let same = |a: &Path, b: &Path| std::fs::canonicalize(a).ok().is_some_and(|a| std::fs::canonicalize(b).ok() == Some(a));
    let listed = |file: &Path| reports.iter().flat_map(|r| &r.files).any(|w| same(Path::new(&w.path), file) && w.differs().is_none());
    let monitor_failed = s.end.as_ref().is_some_and(|e| e.process == "monitor");
    let named = |f: &Path| message.is_some_and(|m| m.contains(&f.display().to_string()));
    // The run folder's recordings (a rejoined monitor writes recording.N.rrd), then the saved.
    let mut own: Vec<std::path::PathBuf> = std::fs::read_dir(out)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("recording") && n.ends_with(".rrd") && simbus_shared::run_folder::is_artefact(n)))
        .collect();
    own.sort_by_key(|p| (p.as_os_str().len(), p.clone()));
    // A rejoined monitor's successors of a saved file (`x.1.rrd`, `x.2.rrd`: its report names
    // them, and a monitor killed before its report left them beside the file), each once.
    let mut saved: Vec<std::path::PathBuf> = saved.to_vec();
    let given = saved.len();
    let successors: Vec<std::path::PathBuf> = saved.iter().flat_map(|p| numbered_beside(p)).collect();
    for p in reports.iter().flat_map(|r| &r.files).map(|w| std::path::PathBuf::from(&w.path)).filter(|p| p.extension().is_some_and(|e| e == "rrd")).chain(successors) {
        if !own.iter().chain(&saved).any(|f| same(f, &p) || *f == p) {
            saved.push(p);
        }
    }
    saved.dedup();
    // The given files first, then their successors in their numbers' order.
    let given = given.min(saved.len());
    saved[given..].sort_by_key(|p| (p.as_os_str().len(), p.clone()));
    let saved = &saved[..];
    // A monitor that failed writing one recording finished the others before it reported: they
    // are whole though its report is not there to list them.
    let failed_on_another = |file: &Path| monitor_failed && !named(file) && own.iter().chain(saved).any(|f| named(f));
    let whole = |file: &Path| (listed(file) && !(monitor_failed && named(file))) || failed_on_another(file);
    // An empty file holds nothing to open (a run refused before its monitor wrote).
    let mut listed_once: Vec<std::path::PathBuf> = Vec::new();
    for file in own.iter().chain(saved).filter(|f| f.is_file() && std::fs::metadata(f).is_ok_and(|m| m.len() > 0)) {
        let real = std::fs::canonicalize(file).unwrap_or_else(|_| file.clone());
        if listed_once.contains(&real) {
            continue;
        }
        listed_once.push(real);
        let bytes = std::fs::metadata(file).map_or(0, |m| m.len());
        let size = if bytes < 1_000_000 { format!("{:.0} kB", bytes as f64 / 1e3) } else { format!("{:.0} MB", bytes as f64 / 1e6) };
        let name = if file.parent() == Some(out) { file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()) } else { file.display().to_string() };
        // A run that flew no tick recorded no flight, only the recording's header.
        if s.ticks == 0 {
            line(&mut b, "", &format!("{name} ({size}): no flight in it, no tick was flown"));
            continue;
        }
        let state = if whole(file) { "" } else { ", not whole: see the outcome" };
        line(&mut b, "", &format!("{name} ({size}{state}), to open with"));
        line(&mut b, "open", &format!("rerun {}", file.display()));
        line(&mut b, "", &format!("rerun --web-viewer {}   (in a browser)", file.display()));
    }
    b
}

/// The files a rejoined monitor numbers after `path` (`x.rrd`: `x.1.rrd`, `x.2.rrd`, …).
fn numbered_beside(path: &Path) -> Vec<std::path::PathBuf> {
    let (Some(stem), Some(ext)) = (path.file_stem().and_then(|s| s.to_str()), path.extension().and_then(|e| e.to_str())) else { return Vec::new() };
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut found: Vec<(u64, std::path::PathBuf)> = std::fs::read_dir(folder)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let n = name.strip_prefix(stem)?.strip_prefix('.')?.strip_suffix(ext)?.strip_suffix('.')?;
            n.parse::<u64>().ok().filter(|_| n.bytes().all(|b| b.is_ascii_digit())).map(|k| (k, folder.join(&name)))
        })
        .collect();
    found.sort();
    found.into_iter().map(|(_, p)| p).collect()
}

fn line(b: &mut String, label: &str, text: &str) {
    let _ = writeln!(b, "  {label:<9} {text}");
}

/// What the bus and the fault injector counted, the nonzero figures only.
fn counted(s: &Summary) -> String {
    let mut parts = Vec::new();
    // (one, many): "1 controller restart", "2 controller restarts".
    let mut add = |n: u64, (one, many): (&str, &str)| {
        if n > 0 {
            parts.push(format!("{n} {}", if n == 1 { one } else { many }));
        }
    };
    add(s.controller_restarts, ("controller restart", "controller restarts"));
    add(s.monitor_dropped, ("row missing from the recording", "rows missing from the recording"));
    add(s.commands_dropped, ("command dropped", "commands dropped"));
    add(s.commands_delayed, ("command delayed", "commands delayed"));
    if let Some(b) = &s.bus {
        let swaps = b.controller_events.iter().filter(|e| matches!(e, ControllerEvent::Swap { .. })).count() as u64;
        add(swaps, ("swap", "swaps"));
        add(b.waits_over_deadline, ("late answer", "late answers"));
        add(b.held_ticks, ("tick held", "ticks held"));
        add(b.intruder_commands, ("intruder command ignored", "intruder commands ignored"));
        add(b.rejected_messages.saturating_sub(b.intruder_commands), ("message rejected", "messages rejected"));
    }
    if let Some(n) = s.saturated_ticks {
        add(n, ("tick saturated", "ticks saturated"));
    }
    if parts.is_empty() {
        "nothing (no restart, no drop, no late answer)".into()
    } else {
        parts.join(", ")
    }
}
