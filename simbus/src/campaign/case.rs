//! One case of a planned folder, flown into `cases/<id>/`: the code every engine runs, the local
//! engine on its worker threads, a Slurm task through `simbus run-case DIR INDEX`.
//!
//! A case's folder holds `scenario.toml` (a copy of the plan's), the run folder `run/`, the
//! launcher's messages `launcher.log`, and — written last, by rename, once the run left its
//! summary — `case.json` ([`CaseRecord`]). A case with a `case.json` of this very case, whose
//! run's files are all there, is finished and never flown again; a record whose files are gone
//! is set aside (`<id>.incomplete`) and the case flown again; any other case folder is an
//! interrupted or failed one and is cleared and flown again. A flight that fails leaves
//! `failure.json` ([`CaseFailure`]).
//!
//! One process flies a case at a time: it holds `claims/<id>.lock` (flock(2)) while it clears,
//! flies and records the case, and a second process of the same case finds the claim taken and
//! leaves the folder untouched ([`CaseEnd::Busy`]).

use crate::run::{run, Placement, RunOptions};
use crate::{design, in_process};
use anyhow::{anyhow, bail, Context, Result};
use control::schedule::Schedule;
use sim::fly::{write_summary, Prepared};
use sim::sink::{CsvFile, Discard, Sink};
use simbus_shared::campaign::{CampaignPlan, CaseFailure, CaseRecord, Mode, PlannedCase};
use simbus_shared::files;
use simbus_shared::status::RunExit;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The record of a finished case whose run's files are all there and whole (see
/// [`recorded`] and [`missing_files`]): what resuming skips and what the table counts.
pub fn finished(dir: &Path, case: &PlannedCase, flight: simbus_shared::campaign::Flight) -> Option<CaseRecord> {
    recorded(dir, case).filter(|r| missing_files(&CampaignPlan::case_dir(dir, case), flight, r.summary.ticks).is_empty())
}

/// The record a finished case left, if it has one and it is of this very case: the plan's
/// scenario (an edited campaign or base scenario makes its cases new ones), controller and
/// schedule (a schedule designed anew, by another version, makes them new too).
fn recorded(dir: &Path, case: &PlannedCase) -> Option<CaseRecord> {
    let folder = CampaignPlan::case_dir(dir, case);
    let record = CaseRecord::read(&folder.join("case.json")).ok()?;
    let read = |p: &Path| files::read_input_text(p, "scenario", simbus_shared::scenario::MAX_FILE_BYTES).ok();
    let flown = read(&folder.join("scenario.toml"))?;
    let planned = read(&CampaignPlan::scenario_path(dir, case))?;
    let same_schedule = record.summary.schedule_sha256.as_deref() == Some(case.schedule_sha256.as_str());
    (flown == planned && record.controller == case.controller && same_schedule).then_some(record)
}

/// The files a finished case's run folder must still hold, as its plan flew it: the summary,
/// the trajectory unless lean (a regular file whose last row is the run's last tick, so that
/// one emptied or cut is not counted), the recording when recorded.
fn missing_files(folder: &Path, flight: simbus_shared::campaign::Flight, ticks: u64) -> Vec<String> {
    let run = folder.join("run");
    let mut need = vec!["summary.json"];
    if flight.record && flight.mode == Mode::Trio {
        need.push("recording.rrd");
    }
    let regular = |f: &str| std::fs::symlink_metadata(run.join(f)).is_ok_and(|m| m.file_type().is_file());
    let mut missing: Vec<String> = need.into_iter().filter(|f| !regular(f)).map(|f| format!("run/{f}")).collect();
    // The run's own summary, readable: one emptied or cut is not the record's.
    if regular("summary.json") {
        if let Err(e) = simbus_shared::summary::Summary::read(&run.join("summary.json")) {
            missing.push(format!("run/summary.json ({e})"));
        }
    }
    if !flight.lean {
        match trajectory_defect(&run.join("trajectory.csv"), ticks) {
            Some(why) if why.is_empty() => missing.push("run/trajectory.csv".into()),
            Some(why) => missing.push(format!("run/trajectory.csv ({why})")),
            None => {}
        }
    }
    missing
}

/// Why a finished run's `trajectory.csv` is not whole, if it is not: gone, not a regular file,
/// or its last row not the run's last tick (`ticks` − 1) — read from its end, not the whole file.
fn trajectory_defect(path: &Path, ticks: u64) -> Option<String> {
    use simbus_shared::trajectory_tail::{tail, Tail};
    match tail(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Some(String::new()),
        Err(e) => Some(e.to_string()),
        Ok(Tail::Cut(why)) => Some(why),
        Ok(Tail::Rows { last }) if Some(last) == ticks.checked_sub(1) => None,
        Ok(Tail::HeaderOnly) if ticks == 0 => None,
        Ok(_) => Some(format!("its last row is not tick {} of {ticks}", ticks.saturating_sub(1))),
    }
}

/// A case's claim: an exclusive flock(2) on `claims/<id>.lock`, held while the case is
/// cleared, flown and recorded.
struct Claim {
    _file: std::fs::File,
}

impl Claim {
    /// The claim on `case`, or None when another process holds it.
    fn take(dir: &Path, case: &PlannedCase) -> Result<Option<Self>> {
        use std::os::unix::io::AsRawFd;
        let claims = files::inside(dir, &["claims"]).map_err(anyhow::Error::msg)?;
        std::fs::create_dir_all(&claims).with_context(|| format!("creating {}", claims.display()))?;
        let path = files::inside(dir, &["claims", &format!("{}.lock", case.id)]).map_err(anyhow::Error::msg)?;
        let file = simbus_shared::files::open_no_follow(std::fs::OpenOptions::new().create(true).truncate(false).write(true), &path)?;
        // SAFETY: flock(2) on a descriptor we own.
        let got = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
        Ok(got.then_some(Self { _file: file }))
    }
}

/// The plan's schedules, each read from `schedules/` once (in-process cases use them; trios
/// are given the file).
#[derive(Default)]
pub struct Schedules {
    loaded: Mutex<BTreeMap<String, Arc<Schedule>>>,
}

impl Schedules {
    fn get(&self, dir: &Path, case: &PlannedCase, p: &Prepared) -> Result<Arc<Schedule>> {
        if let Some(s) = self.loaded.lock().unwrap().get(&case.schedule) {
            return Ok(s.clone());
        }
        let s = Arc::new(design::load(p, &dir.join("schedules").join(&case.schedule))?);
        self.loaded.lock().unwrap().insert(case.schedule.clone(), s.clone());
        Ok(s)
    }
}

/// Where a case's processes run, which binaries they are, and where a trio's monitor streams.
#[derive(Debug, Clone)]
pub struct Host {
    pub placement: Placement,
    /// The trio's binaries (default: `SIMBUS_BIN`, else this binary's folder).
    pub bin: Option<PathBuf>,
    /// A `--viewer` sink every case's monitor streams to as well (the campaign's web viewer).
    pub viewer: Option<String>,
    /// Each trio's pace against the wall clock.
    pub pace: Option<f64>,
}

impl Host {
    /// Unpaced, streaming nowhere else, placed by the OS.
    pub fn binaries(bin: Option<PathBuf>) -> Self {
        Self { placement: Placement::Os, bin, viewer: None, pace: None }
    }

    pub fn on_core(&self, core: usize) -> Self {
        Self { placement: Placement::Core(core), ..self.clone() }
    }
}

/// How a case's flight ended.
#[derive(Debug)]
pub enum CaseEnd {
    /// Flown; its record written.
    Finished(Box<CaseRecord>),
    /// Finished before: not flown again.
    AlreadyFinished,
    /// Stopped (Ctrl-C, scancel) before it finished; nothing recorded.
    Stopped,
    /// Another process is flying it (it holds the case's claim): nothing done here.
    Busy,
    /// It did not finish; `failure.json` says why.
    Failed(CaseFailure),
}

/// Flies case `index` of the plan in `dir` unless it is finished.
pub fn fly(dir: &Path, plan: &CampaignPlan, index: usize, host: &Host, schedules: &Schedules, stop: &AtomicBool) -> Result<CaseEnd> {
    let case = plan.case(dir, index).map_err(anyhow::Error::msg)?;
    let started_ns = simbus_shared::trace::now_ns();
    let Some(_claim) = Claim::take(dir, case)? else { return Ok(CaseEnd::Busy) };
    // Everything the case writes or removes is under cases/<id>, reached through no link.
    files::inside(dir, &["cases"]).map_err(anyhow::Error::msg)?;
    let folder = files::inside(dir, &["cases", &case.id]).map_err(anyhow::Error::msg)?;
    if let Some(record) = recorded(dir, case) {
        let missing = missing_files(&folder, plan.flight, record.summary.ticks);
        if missing.is_empty() {
            return Ok(CaseEnd::AlreadyFinished);
        }
        let aside = set_aside(&folder, "incomplete")?;
        simbus_shared::say!("case {}: finished before, but {} missing or cut; its folder kept as {} and the case flown again", case.id, missing.join(", "), aside.display());
    }
    prepare_folder(dir, &folder)?;
    let started = Instant::now();
    match flight(dir, plan, case, host, schedules, stop) {
        // A flight stopped from outside can fail on its way down (its processes signalled too).
        Ok(None) => Ok(CaseEnd::Stopped),
        Err(_) if stop.load(Ordering::SeqCst) => Ok(CaseEnd::Stopped),
        Ok(Some((exit, summary))) => {
            let record = CaseRecord {
                case: case.id.clone(),
                controller: case.controller,
                values: case.values.clone(),
                mode: plan.flight.mode,
                exit,
                wall_s: started.elapsed().as_secs_f64(),
                summary,
                slurm_task: CaseRecord::this_slurm_task(),
            };
            files::write_json(&folder.join("case.json"), &record).with_context(|| format!("case {}: flown ({}), but its record could not be written", case.id, record.summary.outcome()))?;
            if simbus_shared::trace::on() {
                if let Ok(Some(m)) = simbus_shared::run_folder::RunMarker::read(&folder.join("run")) {
                    simbus_shared::trace::mark_at(&m.run_id, "launcher", "case", started_ns);
                    simbus_shared::trace::mark(&m.run_id, "launcher", "recorded");
                }
            }
            Ok(CaseEnd::Finished(Box::new(record)))
        }
        Err(e) => {
            let log = folder.join("launcher.log");
            let failure = CaseFailure { case: case.id.clone(), index, error: format!("{e:#}"), log: log.exists().then(|| log.display().to_string()) };
            files::write_json(&folder.join(CaseFailure::FILE), &failure).with_context(|| format!("{}; and its {} could not be written", failure.error, CaseFailure::FILE))?;
            Ok(CaseEnd::Failed(failure))
        }
    }
}

/// What a case's flight writes in its folder: an interrupted flight's folder holding only these
/// is cleared; one holding anything else (a file of the user's) is set aside whole.
const CASE_FILES: [&str; 5] = ["scenario.toml", "run", "launcher.log", "case.json", CaseFailure::FILE];

/// Clears what an interrupted or failed flight left (a record this version cannot read, or a
/// folder holding files no flight writes, is set aside, never deleted) — only ever a folder
/// inside the plan's `cases/`, reached through no link.
fn prepare_folder(_dir: &Path, folder: &Path) -> Result<()> {
    if folder.exists() {
        set_aside_unreadable(folder)?;
    }
    if folder.exists() {
        let foreign = std::fs::read_dir(folder)?.flatten().any(|e| !CASE_FILES.contains(&e.file_name().to_string_lossy().as_ref()) && !e.file_name().to_string_lossy().ends_with(".tmp"));
        if foreign {
            let aside = set_aside(folder, "kept")?;
            simbus_shared::say!("{}: holds files no flight writes; kept as {} and the case flown again", folder.display(), aside.display());
        } else {
            std::fs::remove_dir_all(folder).with_context(|| format!("clearing the interrupted case {}", folder.display()))?;
        }
    }
    std::fs::create_dir_all(folder).with_context(|| format!("creating {}", folder.display()))
}

/// The flight itself: Ok(None) when it was stopped.
fn flight(dir: &Path, plan: &CampaignPlan, case: &PlannedCase, host: &Host, schedules: &Schedules, stop: &AtomicBool) -> Result<Option<(RunExit, simbus_shared::summary::Summary)>> {
    let folder = CampaignPlan::case_dir(dir, case);
    let scenario = folder.join("scenario.toml");
    let planned = CampaignPlan::scenario_path(dir, case);
    // Read as any input is (a regular file, bounded): a FIFO in the plan is refused, not waited on.
    let text = simbus_shared::scenario::Scenario::read(&planned)?;
    // The case flies what was planned, or not at all: its table row names the planned values.
    files::check_sha256(&planned, &text, Some(&case.scenario_sha256)).map_err(|e| anyhow::anyhow!("{e} (plan the campaign again)"))?;
    let schedule_file = dir.join("schedules").join(&case.schedule);
    let schedule_text = control::design_file::DesignFile::read_text(&schedule_file)?;
    files::check_sha256(&schedule_file, &schedule_text, Some(&case.schedule_sha256)).map_err(|e| anyhow::anyhow!("{e} (plan the campaign again)"))?;
    files::write_atomic(&scenario, text.as_bytes()).with_context(|| format!("copying the planned scenario {}", planned.display()))?;
    let run_dir = folder.join("run");
    let lean = plan.flight.lean;
    match plan.flight.mode {
        Mode::InProcess => {
            let p = Prepared::load(&scenario)?;
            let schedule = schedules.get(dir, case, &p)?;
            std::fs::create_dir_all(&run_dir)?;
            let mut sink: Box<dyn Sink> = if lean { Box::new(Discard) } else { Box::new(CsvFile::create(&run_dir.join("trajectory.csv"))?) };
            let mut summary = in_process::fly(&p, &schedule, Some(case.controller), sink.as_mut(), stop)?;
            summary.schedule_sha256 = Some(case.schedule_sha256.clone());
            // Stopped mid-flight: not finished, nothing recorded (the case flies again).
            if stop.load(Ordering::SeqCst) {
                return Ok(None);
            }
            write_summary(&run_dir, &summary)?;
            Ok(Some((RunExit::of(&summary), summary)))
        }
        Mode::Trio => {
            let o = RunOptions {
                controller_cmd: None,
                scenario,
                controller: Some(case.controller),
                out: Some(run_dir),
                in_process: false,
                viewers: host.viewer.iter().cloned().collect(),
                no_recording: !plan.flight.record,
                recording_name: Some(format!("{} {}", plan.campaign.name, case.id)),
                monitor_mode: None,
                pace: host.pace,
                max_restarts: 3,
                placement: host.placement,
                schedule: Some(dir.join("schedules").join(&case.schedule)),
                schedule_checked: true,
                bin: host.bin.clone(),
                log: Some(folder.join("launcher.log")),
                no_trajectory: lean,
                // The case's folder was cleared: its run folder is new.
                force: false,
                replace_recording: false,
                max_trajectory_bytes: crate::run::MAX_TRAJECTORY_BYTES,
            };
            let ended = run(&o, stop)?;
            if stop.load(Ordering::SeqCst) {
                return Ok(None);
            }
            match ended.summary {
                // A run that a process failed, or that ended before flying, is no result of the
                // case's scenario: the case failed, for the reason the run gives.
                Some(_) if !ended.exit.is_result() => bail!("the run {}: {}", ended.exit.name(), ended.message.unwrap_or_default()),
                Some(s) => Ok(Some((ended.exit, s))),
                None => bail!("no summary (the run {}): {}", ended.exit.name(), ended.message.unwrap_or_default()),
            }
        }
    }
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
    let aside = set_aside(dir, "unreadable")?;
    simbus_shared::say!("unreadable case record: {why}; kept as {} and the case flown again", aside.display());
    Ok(())
}

/// Moves a case's folder aside, to the first free `<id>.<why>`, `<id>.<why>.2`, …
fn set_aside(dir: &Path, why: &str) -> Result<PathBuf> {
    let name = dir.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let aside = (1..)
        .map(|n| dir.with_file_name(if n == 1 { format!("{name}.{why}") } else { format!("{name}.{why}.{n}") }))
        .find(|p| !p.exists())
        .ok_or_else(|| anyhow!("no free name beside {}", dir.display()))?;
    std::fs::rename(dir, &aside).with_context(|| format!("setting aside {}", dir.display()))?;
    Ok(aside)
}
