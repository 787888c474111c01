//! What a process of a run tells its launcher, and how a run ends in exit codes.
//!
//! Supervision is code, not log parsing: each process the launcher starts gets a status file
//! (`--status FILE`) and writes its state there as it changes — ready, a scheduled crash about
//! to happen and how to restart it, a refusal with its reason — as one JSON [`ProcessStatus`],
//! replaced atomically (written beside, then renamed). The launcher reads it when the process
//! exits or while it waits for it to be ready.

use crate::scenario::Restart;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The environment variable in which the launcher names itself (its pid) to the processes it
/// starts: see [`die_with_launcher`].
pub const LAUNCHER_PID: &str = "SIMBUS_LAUNCHER_PID";

/// A process the launcher started dies with it. The launcher starts its processes without
/// running code between fork and exec (a `posix_spawn`, which copies none of the launcher's
/// memory maps: a campaign starts three processes a case) and names itself in
/// [`LAUNCHER_PID`]; the process then asks for SIGTERM at its parent's death
/// (`PR_SET_PDEATHSIG`) and, should the launcher have died before that request, finds that its
/// parent is no longer the launcher and exits at once (1). Without the variable (a process
/// started by hand, or by a controller command) it does nothing.
pub fn die_with_launcher() {
    let Some(launcher) = std::env::var(LAUNCHER_PID).ok().and_then(|v| v.parse::<u32>().ok()) else { return };
    // SAFETY: prctl(2) and getppid(2) on this process.
    let parent = unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
        libc::getppid() as u32
    };
    if parent != launcher {
        crate::say!("the launcher that started this process (pid {launcher}, {LAUNCHER_PID}) is gone: leaving (its parent is now pid {parent})");
        std::process::exit(1);
    }
}

/// A process's latest state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "state", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ProcessStatus {
    /// Started; not yet able to serve the run.
    Starting,
    /// Able to serve the run (the monitor's sinks are open; the controller has joined).
    Ready,
    /// About to die as the scenario's `fault[fault]` asks, at `tick`: restart as `restart` says,
    /// `after_s` wall-clock seconds later.
    ScheduledCrash { fault: usize, tick: u64, restart: Restart, after_s: f64 },
    /// Refused to run or failed, with the reason a person needs (the file, the key, the range);
    /// the process's exit code says which ([`RunExit::Refused`] before it served the run,
    /// [`RunExit::ProcessFailed`] after, [`RunExit::ProtocolMismatch`]).
    Failed { reason: String },
    /// A controller replaced at `tick` by one that took over under `epoch`: the run goes on
    /// without it.
    Superseded { tick: u64, epoch: u32 },
    /// Left the run before its end without failing (stopped by a signal, or its own code
    /// returned): for a controller, the run ends at once ([`RunExit::ControllerExited`]).
    Left { why: String },
    /// The plant has decided how the run ends — its running controller said it leaves — and is
    /// finishing it (its summary follows): what tells the launcher, which sees only that a
    /// controller command line ended, whose leaving it was.
    Ending { exit: RunExit, reason: String },
    /// Done with the run.
    Finished { how: String },
}

impl ProcessStatus {
    /// Writes the status to `path` atomically; a process without a status file (run by hand)
    /// passes None and nothing is written. The first status a process writes (`Starting`) also
    /// puts its [`reserve`] beside it; a last one (a failure, a crash, an end) gives the reserve
    /// up first, so that a full disk still takes it.
    pub fn write(&self, path: Option<&Path>) -> std::io::Result<()> {
        let Some(path) = path else { return Ok(()) };
        check_folder(path)?;
        match self {
            ProcessStatus::Starting => reserve(path),
            ProcessStatus::Ready => {}
            _ => release_reserve(),
        }
        crate::files::write_atomic(path, &serde_json::to_vec(self).map_err(std::io::Error::other)?)
    }

    /// The status in `path`, if the process wrote one.
    pub fn read(path: &Path) -> Option<Self> {
        crate::files::read_json(path, "simbus process status").ok()
    }
}

/// The room a process keeps on its run folder's disk for its last words, bytes: its failure's
/// status, the line it logs, and (the plant) its summary.
pub const RESERVE_BYTES: usize = 64 << 10;

static RESERVE: std::sync::Mutex<Option<std::path::PathBuf>> = std::sync::Mutex::new(None);

/// The folder a status file goes in (the run folder's `status/`, which simbus makes) must be
/// one: a link planted in its place would have every process write where it leads.
fn check_folder(status: &Path) -> std::io::Result<()> {
    let Some(folder) = status.parent().filter(|f| !f.as_os_str().is_empty()) else { return Ok(()) };
    match std::fs::symlink_metadata(folder) {
        Ok(m) if m.file_type().is_symlink() => Err(std::io::Error::other(format!("{}: is a symbolic link; a process writes its status into no folder a link leads to (remove it)", folder.display()))),
        _ => Ok(()),
    }
}

/// Keeps [`RESERVE_BYTES`] of the disk for this process's last words: a file beside its status
/// (`<status>.reserve`), written now, removed by [`release_reserve`] just before the process
/// writes what it must write even on a full disk. A full disk then still gets the reason of the
/// process that found it full, and the plant's summary.
pub fn reserve(status: &Path) {
    if check_folder(status).is_err() {
        return;
    }
    let mut path = status.as_os_str().to_owned();
    path.push(".reserve");
    let path = std::path::PathBuf::from(path);
    let written =
        crate::files::open_no_follow(std::fs::OpenOptions::new().write(true).create(true).truncate(true), &path).and_then(|mut f| std::io::Write::write_all(&mut f, &vec![0u8; RESERVE_BYTES]));
    if written.is_ok() {
        if let Some(old) = RESERVE.lock().unwrap_or_else(|e| e.into_inner()).replace(path) {
            let _ = std::fs::remove_file(old);
        }
    }
}

/// Gives the reserve up (removes its file), if this process keeps one.
pub fn release_reserve() {
    if let Some(path) = RESERVE.lock().unwrap_or_else(|e| e.into_inner()).take() {
        let _ = std::fs::remove_file(path);
    }
}

/// How a run ended, as the launcher's (and the plant's) exit code. Documented in docs/running.md.
/// In files (a campaign's `case.json`) it is its kebab-case name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunExit {
    /// Flown to the end (and recorded, where recording was asked).
    Completed,
    /// Lost: a divergence bound was crossed; the flight up to it is written (a result).
    Lost,
    /// Refused before anything flew: a bad scenario, flag or run folder, or a process that
    /// refused its input; the reason is printed.
    Refused,
    /// Stopped before its end: no controller within the wait, a hung controller under `abort`, …
    Aborted,
    /// A process of the run failed after it had started flying (the plant died, a controller's
    /// exception, a checkpoint too large, a telemetry declaration refused, a full disk), with
    /// its own reason; what was flown is kept.
    ProcessFailed,
    /// Flown to the end, but the recording lacks ticks (a monitor died or dropped rows).
    RecordingIncomplete,
    /// A peer speaks another version of the bus protocol.
    ProtocolMismatch,
    /// The controller left the run before its end (its process exited without failing); the run
    /// ended at once.
    ControllerExited,
    /// Stopped by Ctrl-C or a signal.
    Interrupted,
}

impl RunExit {
    pub fn code(self) -> u8 {
        match self {
            RunExit::Completed => 0,
            RunExit::Lost => 1,
            RunExit::Refused => 2,
            RunExit::Aborted => 3,
            RunExit::ProcessFailed => 4,
            RunExit::RecordingIncomplete => 5,
            RunExit::ProtocolMismatch => 6,
            RunExit::ControllerExited => 7,
            RunExit::Interrupted => 130,
        }
    }

    /// Whether a run that ended so flew its scenario to an outcome of the scenario's own — to
    /// its end, lost, or stopped by its own policy (a hung controller under `abort`), its
    /// recording short or not — rather than ended by a process's failure, a peer, a controller
    /// that left, a refusal or a signal. A campaign counts only these as its cases' results.
    pub fn is_result(self) -> bool {
        matches!(self, RunExit::Completed | RunExit::Lost | RunExit::Aborted | RunExit::RecordingIncomplete)
    }

    /// Its name in files and messages: completed, lost, refused, …
    pub fn name(self) -> &'static str {
        match self {
            RunExit::Completed => "completed",
            RunExit::Lost => "lost",
            RunExit::Refused => "refused",
            RunExit::Aborted => "aborted",
            RunExit::ProcessFailed => "process-failed",
            RunExit::RecordingIncomplete => "recording-incomplete",
            RunExit::ProtocolMismatch => "protocol-mismatch",
            RunExit::ControllerExited => "controller-exited",
            RunExit::Interrupted => "interrupted",
        }
    }

    pub const ALL: [RunExit; 9] = [
        RunExit::Completed,
        RunExit::Lost,
        RunExit::Refused,
        RunExit::Aborted,
        RunExit::ProcessFailed,
        RunExit::RecordingIncomplete,
        RunExit::ProtocolMismatch,
        RunExit::ControllerExited,
        RunExit::Interrupted,
    ];

    /// The exit of a code, for a launcher reading a process's status.
    pub fn of_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|e| i32::from(e.code()) == code)
    }

    /// How a summary's run ended.
    pub fn of(summary: &crate::summary::Summary) -> Self {
        if let Some(end) = &summary.end {
            end.exit
        } else if summary.aborted.is_some() {
            RunExit::Aborted
        } else if summary.diverged {
            RunExit::Lost
        } else if summary.recording.as_ref().is_some_and(|r| (r.asked && r.lacking > 0) || r.defect.is_some()) {
            RunExit::RecordingIncomplete
        } else {
            RunExit::Completed
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reserve_is_kept_from_the_first_status_to_the_last() {
        let dir = std::env::temp_dir().join(format!("simbus-reserve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let status = dir.join("p.json");
        let reserve = dir.join("p.json.reserve");
        ProcessStatus::Starting.write(Some(&status)).unwrap();
        assert_eq!(std::fs::metadata(&reserve).unwrap().len(), RESERVE_BYTES as u64);
        ProcessStatus::Ready.write(Some(&status)).unwrap();
        assert!(reserve.exists());
        ProcessStatus::Failed { reason: "x".into() }.write(Some(&status)).unwrap();
        assert!(!reserve.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_exit_has_its_own_code_and_name_and_reads_back_from_its_code() {
        let mut codes: Vec<u8> = RunExit::ALL.iter().map(|e| e.code()).collect();
        let mut names: Vec<&str> = RunExit::ALL.iter().map(|e| e.name()).collect();
        codes.dedup();
        names.sort();
        names.dedup();
        assert_eq!((codes.len(), names.len()), (RunExit::ALL.len(), RunExit::ALL.len()));
        for e in RunExit::ALL {
            assert_eq!(RunExit::of_code(e.code().into()), Some(e));
            assert_eq!(serde_json::to_string(&e).unwrap(), format!("\"{}\"", e.name()));
        }
    }
}
