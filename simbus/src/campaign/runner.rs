//! Flies a campaign's cases, N at a time: each a full trio through the launcher's library, or
//! (`--mode in-process`, for campaigns whose faults need no process) the plant and the paper's
//! controller in this process, on worker threads.
//!
//! A case's folder is `<out>/cases/<id>/`: `scenario.toml`, the run folder `run/`, the
//! launcher's messages `launcher.log`, and — written last, by rename, once the run left its
//! summary — `case.json` ([`CaseRecord`]). A case with a `case.json` of this very case is finished
//! and skipped on a rerun; any other case folder is an interrupted one and is cleared and flown
//! again. Ctrl-C stops the running trios (each supervisor sees the stop) and keeps every
//! finished case. The gain schedule is designed once per aircraft (weight, limits) for the
//! whole campaign, into `<out>/schedules/`.

use super::spec::{Campaign, Case};
use crate::run::{run, Placement, RunOptions};
use crate::{design, in_process};
use anyhow::{anyhow, bail, Context, Result};
use control::schedule::Schedule;
use indicatif::{ProgressBar, ProgressStyle};
use simbus_shared::campaign::{CaseRecord, Mode};
use sim::fly::{write_summary, Prepared};
use sim::sink::{CsvFile, Discard, Sink};
use simbus_shared::scenario::Scenario;
use simbus_shared::status::RunExit;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

pub struct Options {
    pub out: PathBuf,
    pub jobs: usize,
    pub mode: Mode,
    /// Keep each case's Rerun recording (23 MB for the paper's 160 s); off by default.
    pub record: bool,
    /// Keep no trajectory (≈22 MB for the paper's 160 s): in-process cases write none, and the
    /// monitors of trio cases none; only the summary, the scenario and the logs stay.
    pub lean: bool,
    /// The trio's binaries (default: `SIMBUS_BIN`, else this binary's folder).
    pub bin: Option<PathBuf>,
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
pub fn finished(out: &Path, case: &Case) -> Option<CaseRecord> {
    let dir = case_dir(out, case);
    let record = CaseRecord::read(&dir.join("case.json")).ok()?;
    let flown = std::fs::read_to_string(dir.join("scenario.toml")).ok()?;
    (flown == case.scenario_text && record.controller == case.controller).then_some(record)
}

/// The schedules of a campaign's aircraft, designed once each.
pub struct Schedules {
    dir: PathBuf,
    by_aircraft: BTreeMap<String, (PathBuf, Schedule)>,
}

fn aircraft_key(s: &Scenario) -> String {
    format!("{}-{}", s.aircraft.weight_lb, s.aircraft.limits.name())
}

impl Schedules {
    /// Designs a schedule for every aircraft the cases fly, and checks every case's command
    /// against it: a case it does not cover is refused before anything flies.
    pub fn design(campaign: &Campaign, out: &Path) -> Result<Self> {
        let dir = out.join("schedules");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut by_aircraft = BTreeMap::new();
        for case in &campaign.cases {
            let p = case.prepared()?;
            let key = aircraft_key(&p.scenario);
            if !by_aircraft.contains_key(&key) {
                let d = design::design(&p);
                let file = dir.join(format!("{key}.json"));
                d.write(&file)?;
                by_aircraft.insert(key.clone(), (file, d.schedule));
            }
            design::check_coverage(&p, &by_aircraft[&key].1).with_context(|| format!("case {}", case.id))?;
        }
        Ok(Self { dir, by_aircraft })
    }

    fn of(&self, s: &Scenario) -> Result<&(PathBuf, Schedule)> {
        self.by_aircraft.get(&aircraft_key(s)).ok_or_else(|| anyhow!("{}: no schedule for this aircraft", self.dir.display()))
    }
}

/// Flies every unfinished case.
pub fn run_cases(campaign: &Campaign, opt: &Options, stop: &AtomicBool) -> Result<Outcome> {
    std::fs::create_dir_all(opt.out.join("cases")).with_context(|| format!("creating {}", opt.out.display()))?;
    let todo: Vec<&Case> = campaign.cases.iter().filter(|c| finished(&opt.out, c).is_none()).collect();
    let finished_before = campaign.cases.len() - todo.len();
    let schedules = if todo.is_empty() { None } else { Some(Schedules::design(campaign, &opt.out)?) };
    let started = Instant::now();
    let bar = progress(campaign, finished_before);
    // Without a terminal the bar is hidden: a line a case instead, with the same ETA.
    let lines = bar.is_hidden();
    let queue = Mutex::new(todo.into_iter());
    let failed = Mutex::new(Vec::new());
    let flown = Mutex::new(0usize);
    std::thread::scope(|scope| {
        for job in 0..opt.jobs.max(1) {
            let (queue, failed, flown, bar, schedules) = (&queue, &failed, &flown, &bar, &schedules);
            scope.spawn(move || loop {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                let Some(case) = queue.lock().unwrap().next() else { break };
                let schedules = schedules.as_ref().expect("designed when there are cases to fly");
                match fly_case(case, opt, schedules, job, stop) {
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
            });
        }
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

fn progress(campaign: &Campaign, finished_before: usize) -> ProgressBar {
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
    bar.reset_eta();
    bar
}

/// Flies one case into its folder; Ok(false) when it was stopped before it finished.
/// `job` is the worker's number: its trios run on a core of their own.
pub fn fly_case(case: &Case, opt: &Options, schedules: &Schedules, job: usize, stop: &AtomicBool) -> Result<bool> {
    let dir = case_dir(&opt.out, case);
    if dir.exists() {
        set_aside_unreadable(&dir)?;
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("clearing the interrupted case {}", dir.display()))?;
    }
    std::fs::create_dir_all(&dir)?;
    let scenario = dir.join("scenario.toml");
    std::fs::write(&scenario, &case.scenario_text)?;
    let run_dir = dir.join("run");
    let started = Instant::now();
    let (exit, summary) = match opt.mode {
        Mode::InProcess => {
            let p = Prepared::load(&scenario)?;
            std::fs::create_dir_all(&run_dir)?;
            let mut sink: Box<dyn Sink> = if opt.lean { Box::new(Discard) } else { Box::new(CsvFile::create(&run_dir.join("trajectory.csv"))?) };
            let summary = in_process::fly(&p, &schedules.of(&p.scenario)?.1, Some(case.controller), sink.as_mut())?;
            write_summary(&run_dir, &summary)?;
            (RunExit::of(&summary), summary)
        }
        Mode::Trio => {
            let file = schedules.of(&Scenario::load(&scenario)?)?.0.clone();
            let o = RunOptions {
                controller_cmd: None,
                scenario,
                controller: Some(case.controller),
                out: Some(run_dir.clone()),
                in_process: false,
                viewers: Vec::new(),
                no_recording: !opt.record,
                monitor_mode: None,
                pace: None,
                max_restarts: 3,
                placement: Placement::Core(job),
                schedule: Some(file),
                bin: opt.bin.clone(),
                log: Some(dir.join("launcher.log")),
                no_trajectory: opt.lean,
                // The case's folder was cleared above: its run folder is new.
                force: false,
                max_trajectory_bytes: crate::run::MAX_TRAJECTORY_BYTES,
            };
            let ended = run(&o, stop)?;
            if stop.load(Ordering::SeqCst) {
                return Ok(false);
            }
            match ended.summary {
                Some(s) => (ended.exit, s),
                None => bail!("no summary (the run {}): {}", ended.exit.name(), ended.message.unwrap_or_default()),
            }
        }
    };
    let record = CaseRecord { case: case.id.clone(), controller: case.controller, values: case.values.iter().map(|v| v.cell()).collect(), mode: opt.mode, exit, wall_s: started.elapsed().as_secs_f64(), summary };
    simbus_shared::files::write_json(&dir.join("case.json"), &record)?;
    Ok(true)
}

/// A case folder whose `case.json` is there but not this version's (or damaged) holds a
/// finished flight this runner cannot read: it is moved aside (`<id>.unreadable`, `.unreadable.2`,
/// …) and said so, never deleted, before the case is flown again.
fn set_aside_unreadable(dir: &Path) -> Result<()> {
    let record = dir.join("case.json");
    if !record.exists() {
        return Ok(());
    }
    let Err(why) = CaseRecord::read(&record) else { return Ok(()) };
    let name = dir.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let aside = (1..).map(|n| dir.with_file_name(if n == 1 { format!("{name}.unreadable") } else { format!("{name}.unreadable.{n}") })).find(|p| !p.exists()).expect("a free name");
    std::fs::rename(dir, &aside).with_context(|| format!("setting aside {}", dir.display()))?;
    eprintln!("unreadable case record: {why}; kept as {} and the case flown again", aside.display());
    Ok(())
}

/// Whether every case of the campaign can fly in one process (no process faults).
pub fn in_process_possible(campaign: &Campaign) -> Result<()> {
    for case in &campaign.cases {
        in_process::refuse_process_faults(&case.prepared()?).with_context(|| format!("case {}: fly the campaign with --mode trio", case.id))?;
    }
    Ok(())
}
