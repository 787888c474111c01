//! `simbus run`: one scenario, in one process or through the trio, into a run folder; the
//! summary printed; the exit code says how the run ended ([`RunExit`]).

use crate::{design, in_process, trio};
use anyhow::Result;
use control::design_file::DesignFile;
use sim::airframe::{Airframe, Pilot};
use sim::fly::{write_summary, Prepared};
use sim::sink::{CsvFile, Discard, Sink};
use simbus_shared::files;
use simbus_shared::run_folder::{self, RunMarker};
use simbus_shared::scenario::{MonitorMode, Scenario, Variant};
use simbus_shared::status::RunExit;
use simbus_shared::summary::{RunMode, Summary};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// What `simbus run` is asked.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub scenario: PathBuf,
    pub controller: Option<Variant>,
    /// A command line serving the run as its controller instead of `controller-proc`.
    pub controller_cmd: Option<String>,
    /// Default `runs/<scenario name>-<UTC time>`.
    pub out: Option<PathBuf>,
    pub in_process: bool,
    /// The monitor's sinks besides `recording.rrd` (spawn, connect[=URL]); `save` is implied
    /// unless `no_recording`.
    pub viewers: Vec<String>,
    pub no_recording: bool,
    /// The recording's name in a viewer (default: the monitor's, "simbus run RUN_ID").
    pub recording_name: Option<String>,
    pub monitor_mode: Option<MonitorMode>,
    pub pace: Option<f64>,
    pub max_restarts: u32,
    /// Where the trio runs: plant and controller on core 0 and the monitor on core 1 (`Spread`,
    /// on a machine with two cores or more), all three on one core (a campaign's job), or as the
    /// OS places them.
    pub placement: Placement,
    /// A schedule already designed for the scenario's aircraft (a campaign designs it once).
    pub schedule: Option<PathBuf>,
    /// The schedule was checked against this scenario already (a campaign's plan checks every
    /// case's): through the trio it is only read, hashed and copied, not parsed again (the
    /// controller parses it, and refuses one that is not the plan's by its hash).
    pub schedule_checked: bool,
    /// The trio's binaries (default: `SIMBUS_BIN`, else this binary's folder).
    pub bin: Option<PathBuf>,
    /// The launcher's messages: this file, or stderr.
    pub log: Option<PathBuf>,
    /// Keep no trajectory (a lean campaign case).
    pub no_trajectory: bool,
    /// Clear a run folder that holds a run's files already (otherwise such a folder is
    /// refused; one holding anything else is refused even so).
    pub force: bool,
    /// Write over an existing `--viewer save=FILE` (or into another run's folder).
    pub replace_recording: bool,
    /// The largest trajectory a run may write, bytes: a run estimated to write more is refused
    /// before it flies (a lean run writes none).
    pub max_trajectory_bytes: u64,
}

/// The default of [`RunOptions::max_trajectory_bytes`]: 4 GB, some nine hours of flight at
/// 10 ms; a longer run says how much it needs.
pub const MAX_TRAJECTORY_BYTES: u64 = 4_000_000_000;

/// Refuses a run whose trajectory would be larger than `limit` or than the space left where it
/// goes.
fn check_trajectory_size(p: &Prepared, out: &Path, limit: u64) -> Result<()> {
    let s = &p.scenario;
    let ticks = s.ticks();
    let bytes = ticks * simbus_shared::trajectory::ROW_BYTES_ESTIMATE;
    let size = |b: u64| if b >= 1_000_000_000 { format!("{:.1} GB", b as f64 / 1e9) } else { format!("{:.1} MB", b as f64 / 1e6) };
    if bytes > limit {
        anyhow::bail!("{}: its trajectory would be ~{} ({ticks} ticks of ~1.2 kB): more than the {} allowed; pass --max-trajectory-gb to allow it", p.path.display(), size(bytes), size(limit));
    }
    if let Some(free) = free_bytes(out) {
        if bytes > free {
            anyhow::bail!("{}: its trajectory would be ~{} ({ticks} ticks), and {} has {} free", p.path.display(), size(bytes), out.display(), size(free));
        }
    }
    Ok(())
}

/// The space left on the file system of `path` (or of its nearest existing parent), bytes.
fn free_bytes(path: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let existing = path.ancestors().find(|a| a.exists()).unwrap_or(Path::new("."));
    let existing = if existing.as_os_str().is_empty() { Path::new(".") } else { existing };
    let c = std::ffi::CString::new(existing.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs(3) fills the struct we pass for a NUL-terminated path.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    (unsafe { libc::statvfs(c.as_ptr(), &mut st) } == 0).then(|| st.f_bavail as u64 * st.f_frsize as u64)
}

/// Where a trio's processes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Plant and controller alternate, so they share core 0 (an event round trip costs ~14 µs on
    /// one core against ~24 µs across, scripts/bench-bus.sh); the monitor takes core 1.
    Spread,
    /// The whole trio on this core: a campaign's job, one trio a core.
    Core(usize),
    /// Wherever the OS puts them.
    Os,
}

impl Placement {
    /// The CPUs of (plant and controller, monitor), taken from the CPUs this process may run
    /// on (a Slurm job's or a `taskset`'s, not the machine's first ones).
    fn cores(self) -> Option<(usize, usize)> {
        let cpus = allowed_cpus();
        let n = cpus.len().max(1);
        match self {
            Placement::Spread if cpus.len() >= 2 => Some((cpus[0], cpus[1])),
            Placement::Core(c) if !cpus.is_empty() => Some((cpus[c % n], cpus[c % n])),
            _ => None,
        }
    }
}

/// The CPUs this process may run on (sched_getaffinity(2)), ascending.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: sched_getaffinity fills the set we pass; CPU_ISSET reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect()
    }
}

/// How a run ended.
pub struct Ended {
    pub exit: RunExit,
    pub out: PathBuf,
    pub summary: Option<Summary>,
    /// What to tell the user when the run did not end as a flight should.
    pub message: Option<String>,
}

/// A UTC time stamp, YYYYMMDD-HHMMSS (days to civil date: H. Hinnant's algorithm).
/// `runs/<name>-<time>`, made now (so that two runs of one scenario started in the same second
/// each get a folder of their own: the second is `…-2`).
fn default_out(name: &str) -> Result<PathBuf> {
    let base = format!("runs/{name}-{}", stamp());
    std::fs::create_dir_all("runs").map_err(|e| anyhow::anyhow!("creating runs/: {e}"))?;
    for n in 1..1000 {
        let path = PathBuf::from(if n == 1 { base.clone() } else { format!("{base}-{n}") });
        match std::fs::create_dir(&path) {
            Ok(()) => return Ok(path),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(anyhow::anyhow!("creating {}: {e}", path.display())),
        }
    }
    Err(anyhow::anyhow!("{base}: a thousand runs of this name in this second; give --out"))
}

fn stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}{month:02}{day:02}-{:02}{:02}{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

fn refused(out: PathBuf, e: anyhow::Error) -> Ended {
    Ended { exit: RunExit::Refused, out, summary: None, message: Some(format!("{e:#}")) }
}

/// A run made ready: its scenario and schedule settled, its folder claimed and marked.
struct Ready {
    prepared: Prepared,
    out: PathBuf,
    run_id: String,
    /// Parsed when this process needs it (in one process), or when it was not checked before.
    schedule: Option<control::schedule::Schedule>,
    /// The file every controller of the run loads: the one given, or the one designed now,
    /// written into the run folder.
    /// None when the run flies no controller (a DAVE-ML aircraft).
    schedule_file: Option<PathBuf>,
    /// The trio's binaries, checked (None in one process).
    bin: Option<PathBuf>,
    /// The SHA-256 of the schedule's file as checked and copied.
    schedule_sha256: Option<String>,
    /// The run folder's copies of its inputs (file name, text), as checked: what the run flies,
    /// and what the folder holds again when it ends (see [`restore_inputs`]).
    inputs: Vec<(&'static str, String)>,
    /// The folder, held until the run has ended.
    _claim: run_folder::FolderClaim,
}

/// Puts back the run folder's copies of its inputs that were edited while the run flew: the
/// folder then says what flew, not what someone wrote into it (a restarted process would have
/// refused the edit; one that was not restarted flew the checked text). Returns the files put back.
fn restore_inputs(out: &Path, inputs: &[(&'static str, String)]) -> Vec<&'static str> {
    let mut restored = Vec::new();
    for (name, text) in inputs {
        let path = out.join(name);
        let same = files::read_input(&path, "run input", text.len() as u64 + 1).is_ok_and(|b| b == text.as_bytes());
        if !same && files::write_atomic(&path, text.as_bytes()).is_ok() {
            restored.push(*name);
        }
    }
    restored
}

/// Runs a scenario as asked; errors are only the launcher's own (I/O it cannot do).
pub fn run(o: &RunOptions, stop: &AtomicBool) -> Result<Ended> {
    let started = simbus_shared::trace::now_ns();
    let r = match prepare(o) {
        Ok(r) => r,
        Err((out, e)) => return Ok(refused(out, e)),
    };
    simbus_shared::trace::mark_at(&r.run_id, "launcher", "run", started);
    simbus_shared::trace::mark(&r.run_id, "launcher", "prepared");
    if o.in_process {
        // Room on the run folder's disk for the summary, kept as a trio's processes keep theirs:
        // a trajectory that fills the disk still leaves the summary saying so.
        let status = r.out.join(simbus_shared::run_folder::STATUS);
        if std::fs::create_dir_all(&status).is_ok() {
            simbus_shared::status::reserve(&status.join("launcher.json"));
        }
        let mut sink: Box<dyn Sink> = if o.no_trajectory { Box::new(Discard) } else { Box::new(CsvFile::create(&r.out.join("trajectory.csv"))?) };
        let mut summary = match (r.prepared.pilot(), r.schedule.as_ref()) {
            (Pilot::Own, _) => in_process::fly_uncommanded(&r.prepared, sink.as_mut(), stop)?,
            (Pilot::Paper, Some(schedule)) => in_process::fly(&r.prepared, schedule, o.controller, sink.as_mut(), stop)?,
            (Pilot::Paper, None) => unreachable!("an in-process run of the paper's controller parses its schedule"),
        };
        summary.schedule_sha256 = r.schedule_sha256.clone();
        if !o.no_trajectory {
            summary.recording = Some(trajectory_account(&r.out.join("trajectory.csv"), summary.ticks));
        }
        simbus_shared::status::release_reserve();
        if let Err(e) = write_summary(&r.out, &summary) {
            // What flew is known and ends the run as it ended; the folder lacks its summary,
            // which is the run's failure (the summary goes to standard output all the same).
            let why = format!("{e:#}");
            summary.end.get_or_insert_with(|| simbus_shared::summary::RunEnd { exit: RunExit::ProcessFailed, process: "launcher".into(), reason: why.clone() });
            summary.completed = false;
            let message = format!("{}; and the summary could not be written: {why}", summary.outcome());
            return Ok(Ended { exit: RunExit::ProcessFailed, out: r.out, summary: Some(summary), message: Some(message) });
        }
        let restored = restore_inputs(&r.out, &r.inputs);
        if !restored.is_empty() {
            simbus_shared::say!("simbus: warning: {} edited in the run folder while the run flew: put back as the run flew it", restored.join(", "));
        }
        return Ok(Ended { exit: RunExit::of(&summary), out: r.out, summary: Some(summary), message: None });
    }
    fly_trio(o, r, stop)
}

/// What an in-process run's one recording, its trajectory, holds against the ticks flown: the
/// rows on disk, read from its end (a run that failed writing it holds fewer, cut back to its
/// last whole row).
fn trajectory_account(path: &Path, ticks: u64) -> simbus_shared::summary::RecordingAccount {
    let on_disk = simbus_shared::trajectory_tail::rows(path);
    let rows = on_disk.unwrap_or(0);
    let defect = match on_disk {
        None => Some(format!("{}: does not end in a whole row", path.display())),
        Some(n) if n > ticks => Some(format!("{}: {n} rows for {ticks} ticks flown", path.display())),
        Some(_) => None,
    };
    simbus_shared::summary::RecordingAccount { asked: true, rows, lacking: ticks.saturating_sub(rows), defect, live_viewer_cut: false }
}

/// Everything that may refuse the run, before anything flies: the scenario, the schedule (and
/// the command against it), the trio's binaries, the recording's file, the run folder. A
/// refused run leaves nothing behind but what was in its folder before. The scenario and the
/// schedule are read once, and what was checked is copied into the folder: every process of
/// the run, a restarted one too, reads that copy, so editing the originals changes nothing.
fn prepare(o: &RunOptions) -> Result<Ready, (PathBuf, anyhow::Error)> {
    let ready = prepare_folder(o);
    // A default folder made for a run refused before it held anything goes again.
    if let (Err((out, _)), None) = (&ready, &o.out) {
        if !out.as_os_str().is_empty() {
            let _ = std::fs::remove_dir(out);
        }
    }
    ready
}

fn prepare_folder(o: &RunOptions) -> Result<Ready, (PathBuf, anyhow::Error)> {
    let given_out = || o.out.clone().unwrap_or_default();
    let text = Scenario::read(&o.scenario).map_err(|e| (given_out(), e.into()))?;
    let mut prepared = Prepared::parse(&text, &o.scenario).map_err(|e| (given_out(), e))?;
    let out = match &o.out {
        Some(out) => out.clone(),
        None => default_out(&prepared.scenario.name).map_err(|e| (given_out(), e))?,
    };
    let refuse = |e: anyhow::Error| (out.clone(), e);
    if files::in_bus_root(&out) {
        return Err((
            PathBuf::new(),
            anyhow::anyhow!("--out {}: inside the bus's folder {} (its runs' shared-memory domains, which simbus removes); choose another folder", out.display(), files::bus_root().display()),
        ));
    }
    if let (Pilot::Own, Some(c)) = (prepared.pilot(), o.controller) {
        return Err(refuse(anyhow::anyhow!(
            "--controller {}: this DAVE-ML aircraft flies under its own controller (its law, [controller.daveml]; its trim held; or nothing); the paper's fly one under [command]",
            c.name()
        )));
    }
    // A controller of the user's for a data vehicle is not offered yet: its observation and
    // commands are the X-15's interface.
    if let (Airframe::Data(_), Some(_)) = (&prepared.airframe, &o.controller_cmd) {
        return Err(refuse(anyhow::anyhow!(
            "--controller-cmd: a DAVE-ML aircraft flies under its own controller (its law as data, [controller.daveml]; its trim held; or nothing) or, under [command], the paper's (--controller VARIANT) in this version; a controller of your own for it is not supported yet"
        )));
    }
    // Its law is wired against its model now, before the folder is made: a key the law cannot
    // take is refused naming the user's scenario.
    if let (Airframe::Data(d), Pilot::Own) = (&prepared.airframe, prepared.pilot()) {
        let law = d.law.clone().zip(prepared.scenario.controller.daveml.as_ref());
        control::data_law::data_controller(law, d.trim.as_ref().map(|(_, c)| c), &d.first_observation(&prepared.scenario)).map_err(|e| refuse(anyhow::anyhow!("{}: {e}", o.scenario.display())))?;
    }
    let bin = if o.in_process {
        in_process::refuse_process_faults(&prepared).map_err(refuse)?;
        None
    } else {
        let bin = o.bin.clone().map_or_else(trio::bin_dir, Ok).map_err(refuse)?;
        trio::check_bin_dir(&bin).map_err(refuse)?;
        Some(bin)
    };
    if !o.no_trajectory {
        check_trajectory_size(&prepared, &out, o.max_trajectory_bytes).map_err(refuse)?;
    }
    let (schedule, schedule_text) = schedule_for(&prepared, o.schedule.as_deref(), o.in_process || !o.schedule_checked).map_err(refuse)?;
    let run_id = trio::run_id(&prepared.scenario.name);
    let inputs: Vec<&Path> = [Some(o.scenario.as_path()), o.schedule.as_deref()].into_iter().flatten().collect();
    // The sinks are the monitor's to open, but a value it would refuse is refused now, before
    // the folder is made.
    for spec in simbus_shared::viewer::parse_sinks(&o.viewers).map_err(|e| refuse(anyhow::anyhow!(e)))? {
        if let simbus_shared::viewer::SinkSpec::Save(Some(file)) = spec {
            run_folder::check_save_target(&file, &out, &run_id, o.replace_recording, &inputs).map_err(|e| refuse(anyhow::anyhow!(e)))?;
        }
    }
    let claim = run_folder::claim(&out, o.force, &inputs, simbus_shared::bus::RunHold::held).map_err(|e| refuse(e.into()))?;
    // The folder by its real path from here on: an --out that is a link, repointed while the run
    // flies, must not lead the run's files (or its summary) into another folder.
    let out = std::fs::canonicalize(&out).map_err(|e| refuse(anyhow::anyhow!("{}: {e}", out.display())))?;
    let refuse = |e: anyhow::Error| (out.clone(), e);
    let mode = if o.in_process { RunMode::InProcess } else { RunMode::Bus };
    RunMarker::new(&run_id, &o.scenario, mode).write(&out).map_err(|e| refuse(anyhow::anyhow!(e)))?;
    // The inputs as they were read and checked — the scenario, a DAVE-ML aircraft's files (the
    // run's plant flies these), the schedule — copied into the folder.
    let schedule_sha256 = schedule_text.as_deref().map(|t| files::sha256_hex(t.as_bytes()));
    let mut inputs = vec![(run_folder::SCENARIO, text)];
    if let Airframe::Data(d) = &prepared.airframe {
        inputs.extend(d.texts.iter().cloned());
    }
    let has_schedule = schedule_text.is_some();
    inputs.extend(schedule_text.map(|t| (run_folder::SCHEDULE, t)));
    for (name, text) in &inputs {
        files::write_atomic(&out.join(name), text.as_bytes()).map_err(|e| refuse(e.into()))?;
    }
    prepared.path = out.join(run_folder::SCENARIO);
    let schedule_file = has_schedule.then(|| out.join(run_folder::SCHEDULE));
    Ok(Ready { prepared, out, run_id, schedule, schedule_file, bin, schedule_sha256, inputs, _claim: claim })
}

/// Flies a ready run through the trio.
fn fly_trio(o: &RunOptions, r: Ready, stop: &AtomicBool) -> Result<Ended> {
    let mut viewers = o.viewers.clone();
    if !o.no_recording {
        viewers.push("save".into());
    }
    if viewers.is_empty() {
        viewers.push("none".into());
    }
    let t = trio::TrioOptions {
        scenario: r.prepared.path.clone(),
        out: r.out.clone(),
        run_id: r.run_id.clone(),
        controller: o.controller,
        controller_cmd: o.controller_cmd.clone(),
        viewers,
        recording_name: o.recording_name.clone(),
        monitor_mode: o.monitor_mode,
        pace: o.pace,
        max_restarts: o.max_restarts,
        cores: o.placement.cores(),
        bin: r.bin.expect("a trio run has its binaries"),
        schedule: r.schedule_file,
        models: r.prepared.airframe.models_sha256(),
        log: o.log.clone(),
        no_trajectory: o.no_trajectory,
        replace_recording: o.replace_recording,
        scenario_sha256: r.prepared.sha256.clone().unwrap_or_default(),
        schedule_sha256: r.schedule_sha256.clone().unwrap_or_default(),
    };
    // The first line a person (and a test) sees: which run, where.
    match &o.log {
        None => simbus_shared::say!("run {} → {}", r.run_id, r.out.display()),
        Some(_) => t.note(&format!("run {} → {}", r.run_id, r.out.display())),
    }
    let started = std::time::Instant::now();
    let mut end = trio::run(&t, stop)?;
    // A process that refused the run at its start may have done so before the plant wrote its
    // summary (they start together): the run folder says how the run ended all the same.
    // A plant killed outright wrote none: the summary is then the recording's.
    if let (None, Some(ended)) = (&end.summary, end.ended.take()) {
        let message = end.message.clone().unwrap_or_else(|| ended.reason.clone());
        let wall_s = started.elapsed().as_secs_f64();
        let mut s = match end.exit {
            RunExit::Refused | RunExit::ProtocolMismatch => sim::fly::unflown_summary(&r.prepared, RunMode::Bus, ended, &message, wall_s),
            _ => sim::fly::summary_of_recording(&r.prepared, RunMode::Bus, ended, &message, &r.out.join("trajectory.csv"), wall_s),
        };
        // The plant's account of its controller died with it; the monitor's names it, and the
        // launcher counted its restarts.
        s.controller = s.controller.or_else(|| trio::monitor_reports(&r.out).into_iter().rev().find_map(|m| m.controller));
        s.controller_restarts = s.controller_restarts.max(end.controller_restarts.into());
        if !matches!(end.exit, RunExit::Refused | RunExit::ProtocolMismatch) {
            trio::account_killed_plant(&mut s, &t, t.monitor_mode.unwrap_or(r.prepared.scenario.bus.monitor));
        }
        trio::rewrite_summary(&t, &mut s);
        end.summary = Some(s);
    }
    let restored = restore_inputs(&r.out, &r.inputs);
    if !restored.is_empty() {
        t.note(&format!("warning: {} edited in the run folder while the run flew: put back as the run flew it", restored.join(", ")));
    }
    Ok(Ended { exit: end.exit, out: r.out, summary: end.summary, message: end.message })
}

/// The run's schedule: the one given (read once, and checked against the aircraft and the
/// command when `check`), or one designed now; with the text of its file, for the run folder's
/// copy.
fn schedule_for(p: &Prepared, given: Option<&Path>, check: bool) -> Result<(Option<control::schedule::Schedule>, Option<String>)> {
    if p.pilot() == Pilot::Own {
        return match given {
            Some(path) => Err(anyhow::anyhow!("--schedule {}: this DAVE-ML aircraft flies under its own controller, on no gain schedule", path.display())),
            None => Ok((None, None)),
        };
    }
    match given {
        Some(path) => {
            let text = DesignFile::read_text(path)?;
            let schedule = if check { Some(design::checked(p, DesignFile::parse(&text, path)?, path)?) } else { None };
            Ok((schedule, Some(text)))
        }
        None => {
            let d = design::design(p)?;
            design::check_coverage(p, &d.schedule)?;
            let text = d.to_text()?;
            Ok((Some(d.schedule), Some(text)))
        }
    }
}
