//! Runs a campaign's cases, N at a time, each a full trio through `scripts/run.sh`.
//!
//! A case's folder is `<out>/cases/<id>/`: `scenario.toml`, the run folder `run/`, the launcher's
//! log, and — written last, by rename, once the run left its summary — `case.json`. A case with a
//! `case.json` is finished and skipped on a rerun; any other case folder is an interrupted one and
//! is cleared and flown again. Each launcher runs in a process group of its own, which the runner
//! stops on Ctrl-C (SIGINT/SIGTERM to the runner) and which the kernel stops if the runner dies
//! (parent-death signal), so no trio outlives its campaign.

use crate::spec::{Campaign, Case};
use anyhow::{anyhow, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Value};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub struct Options {
    pub out: PathBuf,
    pub jobs: usize,
    /// Keep each case's Rerun recording (17 MB for the paper's 160 s); off by default.
    pub record: bool,
    /// Once a case is finished, delete its trajectory.csv and schedule.json (≈22 MB for the
    /// paper's 160 s): only the summary, the scenario and the logs stay.
    pub lean: bool,
    /// The folder of plant-proc, controller-proc and monitor-proc.
    pub bin: PathBuf,
    /// scripts/run.sh.
    pub launcher: PathBuf,
}

/// What became of the cases.
pub struct Outcome {
    pub finished_before: usize,
    pub flown: usize,
    pub failed: Vec<(String, String)>,
    pub interrupted: bool,
    pub wall_s: f64,
}

pub fn case_dir(out: &Path, case: &Case) -> PathBuf {
    out.join("cases").join(&case.id)
}

/// The record a finished case leaves, if it has one and it is of this very case: the same
/// scenario (an edited campaign or base scenario makes its cases new ones) and controller.
pub fn finished(out: &Path, case: &Case) -> Option<Value> {
    let dir = case_dir(out, case);
    let record: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("case.json")).ok()?).ok()?;
    let flown = std::fs::read_to_string(dir.join("scenario.toml")).ok()?;
    (flown == case.scenario_text && record["controller"] == case.controller.name()).then_some(record)
}

/// Runs every unfinished case.
pub fn run(campaign: &Campaign, opt: &Options, stop: Arc<AtomicBool>) -> Result<Outcome> {
    std::fs::create_dir_all(opt.out.join("cases")).with_context(|| format!("creating {}", opt.out.display()))?;
    let todo: Vec<&Case> = campaign.cases.iter().filter(|c| finished(&opt.out, c).is_none()).collect();
    let finished_before = campaign.cases.len() - todo.len();
    let started = Instant::now();
    let bar = ProgressBar::new(campaign.cases.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:32}] {pos}/{len} cases  {elapsed_precise} elapsed, ETA {eta_precise}  {msg}")
            .expect("a valid progress template")
            .progress_chars("=> "),
    );
    bar.set_prefix(campaign.file.name.clone());
    bar.set_position(finished_before as u64);
    if finished_before > 0 {
        eprintln!("{finished_before} of {} cases already finished: skipped", campaign.cases.len());
    }
    // Without a terminal the bar is hidden: a line a case instead, with the same ETA.
    let lines = bar.is_hidden();
    bar.reset_eta();

    let queue = Mutex::new(todo.into_iter());
    let failed = Mutex::new(Vec::new());
    let flown = Mutex::new(0usize);
    let running: Mutex<Vec<i32>> = Mutex::new(Vec::new());
    let workers_left = AtomicUsize::new(opt.jobs.max(1));
    std::thread::scope(|scope| {
        for _ in 0..opt.jobs.max(1) {
            scope.spawn(|| {
                loop {
                    if stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let Some(case) = queue.lock().unwrap().next() else { break };
                    match fly(case, opt, &running, &stop) {
                        Ok(true) => {
                            *flown.lock().unwrap() += 1;
                            bar.inc(1);
                            if lines {
                                eprintln!("[{}/{}] {} done, ETA {:.0} s", bar.position(), campaign.cases.len(), case.id, bar.eta().as_secs_f64());
                            }
                        }
                        Ok(false) => {} // stopped
                        Err(e) => {
                            bar.suspend(|| eprintln!("case {} failed: {e:#}", case.id));
                            failed.lock().unwrap().push((case.id.clone(), format!("{e:#}")));
                        }
                    }
                }
                workers_left.fetch_sub(1, Ordering::SeqCst);
            });
        }
        // Once a stop is asked for, stop every launcher's process group (again each round, for
        // one that was starting just then); SIGTERM: run.sh's trap stops its trio.
        scope.spawn(|| {
            while workers_left.load(Ordering::SeqCst) > 0 {
                if stop.load(Ordering::SeqCst) {
                    for &pgid in running.lock().unwrap().iter() {
                        unsafe { libc::kill(-pgid, libc::SIGTERM) };
                    }
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        });
    });
    let interrupted = stop.load(Ordering::SeqCst);
    if interrupted {
        bar.abandon_with_message("interrupted: finished cases are kept; run again to finish");
    } else {
        bar.finish_with_message("done");
    }
    let flown = flown.into_inner().unwrap();
    Ok(Outcome { finished_before, flown, failed: failed.into_inner().unwrap(), interrupted, wall_s: started.elapsed().as_secs_f64() })
}

/// Flies one case; Ok(false) when it was stopped before it finished.
fn fly(case: &Case, opt: &Options, running: &Mutex<Vec<i32>>, stop: &AtomicBool) -> Result<bool> {
    let dir = case_dir(&opt.out, case);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("clearing the interrupted case {}", dir.display()))?;
    }
    std::fs::create_dir_all(&dir)?;
    let scenario = dir.join("scenario.toml");
    std::fs::write(&scenario, &case.scenario_text)?;
    let log = std::fs::File::create(dir.join("launcher.log"))?;
    let started = Instant::now();
    let mut cmd = Command::new(&opt.launcher);
    cmd.arg(&scenario)
        .args(["--controller", case.controller.name(), "--no-pin", "--out"])
        .arg(dir.join("run"))
        .args(["--viewer", if opt.record { "save" } else { "none" }])
        .env("SIMBUS_BIN", &opt.bin)
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .process_group(0);
    // If the runner dies, the launcher is told to stop (it stops its trio).
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    let mut child = cmd.spawn().with_context(|| format!("starting {}", opt.launcher.display()))?;
    let pgid = child.id() as i32;
    running.lock().unwrap().push(pgid);
    let status = child.wait();
    running.lock().unwrap().retain(|&p| p != pgid);
    let status = status?;
    if stop.load(Ordering::SeqCst) {
        return Ok(false);
    }
    let summary_path = dir.join("run/summary.json");
    let summary: Value = match std::fs::read_to_string(&summary_path) {
        Ok(t) => serde_json::from_str(&t).with_context(|| format!("{}", summary_path.display()))?,
        Err(_) => {
            let tail = std::fs::read_to_string(dir.join("launcher.log")).unwrap_or_default();
            let tail: Vec<&str> = tail.lines().rev().take(3).collect();
            return Err(anyhow!("no summary.json (launcher {status}): {}", tail.into_iter().rev().collect::<Vec<_>>().join(" | ")));
        }
    };
    let record = json!({
        "case": case.id,
        "controller": case.controller.name(),
        "values": case.values.iter().map(|v| v.cell()).collect::<Vec<_>>(),
        "launcher_status": status.code(),
        "wall_s": started.elapsed().as_secs_f64(),
        "summary": summary,
    });
    let tmp = dir.join("case.json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(&record)? + "\n")?;
    std::fs::rename(&tmp, dir.join("case.json"))?;
    if opt.lean {
        for f in ["trajectory.csv", "schedule.json"] {
            let _ = std::fs::remove_file(dir.join("run").join(f));
        }
    }
    Ok(true)
}
