//! A run through the three processes: the launcher starts the monitor, the controller and the
//! plant, supervises them by their exit statuses and the typed status each writes
//! ([`ProcessStatus`]), restarts a crashed controller or monitor as the scenario's faults (or
//! `--max-restarts`) say, ends the run at once when a process ends it (a refusal, a failure, a
//! peer of another protocol, a controller that left) with that process's own reason, stops them
//! all on Ctrl-C, and holds the run until they are gone, so that its bus resources go with the
//! last of them. Every child dies with the launcher (a parent-death signal), so none outlives
//! it; a controller command runs under [`crate::guard`], which stops its whole process tree.
//!
//! How the processes' exits read (each process exits with the [`RunExit`] code of its end):
//!
//! | who | exit | the run |
//! |---|---|---|
//! | plant | any, with its summary | ends as the summary says |
//! | plant | a signal, or no summary | failed: the plant died |
//! | controller, monitor | 2 (refused), 4 (failed), 6 (other protocol) | ends at once with its reason (2 after ticks flew is a failure) |
//! | controller | 0, superseded or run over | goes on (a takeover) or is ending |
//! | controller | 0, otherwise | ends at once: the controller exited |
//! | controller, monitor | a crash (a signal, another code) | restarted, up to `--max-restarts`; then ends (failed) |

use anyhow::{anyhow, Context, Result};
use simbus_shared::bus;
use simbus_shared::scenario::{MonitorMode, Restart, Variant};
use simbus_shared::status::{ProcessStatus, RunExit};
use simbus_shared::summary::{MonitorReport, RecordingAccount, RunEnd, Summary};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How to launch a trio.
#[derive(Debug, Clone)]
pub struct TrioOptions {
    pub scenario: PathBuf,
    pub out: PathBuf,
    pub run_id: String,
    pub controller: Option<Variant>,
    /// A command line serving the run as its controller instead of `controller-proc` (told the
    /// run through the environment: [`simbus_controller::env`]).
    pub controller_cmd: Option<String>,
    /// The monitor's sinks (`--viewer` arguments): save[=FILE], spawn, connect[=URL], none.
    pub viewers: Vec<String>,
    /// The recording's name in a viewer (None: the monitor's default).
    pub recording_name: Option<String>,
    pub monitor_mode: Option<MonitorMode>,
    pub pace: Option<f64>,
    /// Restarts of a controller or monitor that crashed unasked, each.
    pub max_restarts: u32,
    /// The cores of (plant and controller, monitor), or None to leave placement to the OS.
    pub cores: Option<(usize, usize)>,
    /// The folder of plant-proc, controller-proc and monitor-proc.
    pub bin: PathBuf,
    /// The schedule file every controller of the run loads (None: the run flies no scheduled
    /// controller, a DAVE-ML aircraft's).
    pub schedule: Option<PathBuf>,
    /// The run folder holds the DAVE-ML aircraft's files the plant flies: their SHA-256
    /// (`sim::airframe::models_sha256`), which the plant checks.
    pub models: Option<String>,
    /// Where the launcher's own messages go (restarts, failures): this file, or stderr.
    pub log: Option<PathBuf>,
    /// The monitor writes no trajectory.csv (a lean campaign case).
    pub no_trajectory: bool,
    /// The monitor may write over an existing `--viewer save=FILE`.
    pub replace_recording: bool,
    /// The SHA-256 of the scenario and of the schedule as the launcher checked them: every
    /// process (a restarted one too) refuses a file that differs.
    pub scenario_sha256: String,
    pub schedule_sha256: String,
}

impl TrioOptions {
    /// A message of the launcher's, to its log or the terminal.
    pub fn note(&self, message: &str) {
        match &self.log {
            None => simbus_shared::say!("simbus: {message}"),
            Some(path) => {
                use std::io::Write;
                if let Ok(mut f) = simbus_shared::files::open_no_follow(std::fs::OpenOptions::new().create(true).append(true), path) {
                    let _ = writeln!(f, "simbus: {message}");
                }
            }
        }
    }
}

/// How often the launcher looks at its processes: a trio case of a campaign lasts a few tenths
/// of a second, and every look it waits for longer is the case's.
const LOOK: Duration = Duration::from_millis(1);

/// One process of the trio.
struct Proc {
    name: &'static str,
    child: Option<Child>,
    /// The process group to sweep once the child is gone (a controller command's guard leads
    /// one: what is left of its tree is killed before anything is restarted).
    group: Option<i32>,
    status_file: PathBuf,
    log: PathBuf,
    /// Crashes not asked for by the scenario, restarted so far.
    restarts: u32,
    /// A restart waiting for its time, with its extra arguments.
    pending: Option<(Instant, Vec<String>)>,
    /// No more restarts: finished, refused, or told not to come back.
    done: bool,
}

impl Proc {
    fn new(name: &'static str, out: &Path) -> Self {
        Self { name, child: None, group: None, status_file: out.join("status").join(format!("{name}.json")), log: out.join(format!("{name}.log")), restarts: 0, pending: None, done: false }
    }

    /// Its exit status, if it has exited since the last look.
    fn exited(&mut self) -> Result<Option<ExitStatus>> {
        let Some(c) = self.child.as_mut() else { return Ok(None) };
        let status = c.try_wait().with_context(|| format!("waiting for the {}", self.name))?;
        if status.is_some() {
            self.child = None;
            self.sweep();
        }
        Ok(status)
    }

    /// Kills what is left of the child's process group, if it led one, and waits (a second at
    /// most) until it is gone: the run's clean-up must not find its nodes still alive.
    fn sweep(&mut self) {
        // The room a process kept for its last words (a full disk) is of no use once it is gone.
        let mut reserve = self.status_file.clone().into_os_string();
        reserve.push(".reserve");
        let _ = std::fs::remove_file(reserve);
        if let Some(g) = self.group.take() {
            // SAFETY: kill(2) on the group our own child led; its members are ours to stop.
            unsafe { libc::kill(-g, libc::SIGKILL) };
            let deadline = Instant::now() + Duration::from_secs(1);
            // SAFETY: kill(2) with signal 0 only asks whether the group still has members.
            while unsafe { libc::kill(-g, 0) } == 0 && Instant::now() < deadline {
                std::thread::sleep(LOOK);
            }
        }
    }

    fn status(&self) -> Option<ProcessStatus> {
        ProcessStatus::read(&self.status_file)
    }

    fn stop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            terminate(c);
        }
    }

    /// Waits `grace` for the process to leave on its own, then stops it (SIGTERM: it keeps
    /// what it has) and waits 5 s more before killing it, and what is left of its group.
    fn reap(&mut self, grace: Duration) {
        let Some(mut c) = self.child.take() else { return };
        let exited = |c: &mut Child, within: Duration| {
            let deadline = Instant::now() + within;
            loop {
                if let Ok(Some(_)) = c.try_wait() {
                    return true;
                }
                if Instant::now() >= deadline {
                    return false;
                }
                std::thread::sleep(LOOK);
            }
        };
        if !exited(&mut c, grace) {
            terminate(&c);
            if !exited(&mut c, Duration::from_secs(5)) {
                let _ = c.kill();
                let _ = c.wait();
            }
        }
        self.sweep();
    }
}

/// Asks a child to stop (SIGTERM: it keeps what it has), and continues it: a process stopped
/// (SIGSTOP, a debugger let go) handles the SIGTERM only once it runs again, and would otherwise
/// be killed outright, its summary unwritten.
fn terminate(c: &Child) {
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(c.id() as i32, libc::SIGTERM);
        libc::kill(c.id() as i32, libc::SIGCONT);
    }
}

/// Starts a process of the trio: its log appended to, its status file cleared, pinned to `core`,
/// and told to die with the launcher. The launcher's tag goes in its environment, not on its
/// command line, where every `ps` would show it.
fn spawn(bin: &Path, args: &[String], tag: u64, p: &Proc, core: Option<usize>) -> Result<Child> {
    let mut cmd = Command::new(bin);
    cmd.args(args).arg("--status").arg(&p.status_file).env(simbus_controller::env::CONTROLLER_TAG, simbus_shared::args::tag_text(tag));
    spawn_command(cmd, p, core).with_context(|| format!("starting {}", bin.display()))
}

/// Starts a controller of the user's: its command line through /bin/sh, under this binary's
/// guard ([`crate::guard`]: a process group of its own, stopped and reaped as a whole; the pid
/// the launcher watches and signals is the guard's), the run in its environment.
fn spawn_user_controller(line: &str, o: &TrioOptions, tag: u64, extra: &[String], p: &Proc, core: Option<usize>) -> Result<Child> {
    use simbus_controller::env;
    let mut cmd = Command::new(guard_exe(o)?);
    cmd.args(["guard", "--run-id", &o.run_id, "--", line]);
    // Absolute: the line may change its folder first (`cd dir && …`).
    let absolute = |f: &Path| std::path::absolute(f).unwrap_or_else(|_| f.to_path_buf());
    cmd.env(env::RUN_ID, &o.run_id).env(env::STATUS, absolute(&p.status_file)).env(env::CONTROLLER_TAG, simbus_shared::args::tag_text(tag));
    // A run with no schedule (a DAVE-ML aircraft's) gives none: the SDK's schedule_text() says so.
    match &o.schedule {
        Some(schedule) => cmd.env(env::SCHEDULE, absolute(schedule)).env(env::SCHEDULE_SHA256, &o.schedule_sha256),
        None => cmd.env_remove(env::SCHEDULE).env_remove(env::SCHEDULE_SHA256),
    };
    for (flag, var) in [("--restarted", env::RESTARTED), ("--cold", env::COLD), ("--takeover", env::TAKEOVER)] {
        if extra.iter().any(|e| e == flag) {
            cmd.env(var, "1");
        } else {
            cmd.env_remove(var);
        }
    }
    // A process group of its own, whose id is the guard's pid: swept whole once the guard is
    // gone (Proc::sweep), however it went.
    cmd.process_group(0);
    spawn_command(cmd, p, core).with_context(|| format!("starting the controller command {line:?}"))
}

/// The `simbus` binary that guards a controller command: the trio's folder's, else this one.
fn guard_exe(o: &TrioOptions) -> Result<PathBuf> {
    let beside = o.bin.join("simbus");
    if beside.is_file() {
        return Ok(beside);
    }
    std::env::current_exe().context("finding this binary (it guards the controller command)")
}

fn spawn_command(mut cmd: Command, p: &Proc, core: Option<usize>) -> Result<Child> {
    let _ = std::fs::remove_file(&p.status_file);
    let log = simbus_shared::files::open_no_follow(std::fs::OpenOptions::new().create(true).append(true), &p.log).context("opening a process's log")?;
    cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(log);
    // No code runs between fork and exec (std then uses posix_spawn, which copies none of the
    // launcher's memory maps): the process asks for its parent-death signal itself
    // (status::die_with_launcher), and is pinned from here once it exists.
    cmd.env(simbus_shared::status::LAUNCHER_PID, std::process::id().to_string());
    let child = cmd.spawn()?;
    if let Some(core) = core {
        // SAFETY: sched_setaffinity(2) on the child's pid with a set built here.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(core, &mut set);
            libc::sched_setaffinity(child.id() as libc::pid_t, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }
    Ok(child)
}

fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit status {c}"),
        (None, Some(s)) => format!(
            "signal {s}{}",
            if s == libc::SIGKILL {
                " (killed)"
            } else if s == libc::SIGABRT {
                " (aborted)"
            } else {
                ""
            }
        ),
        _ => "an unknown end".into(),
    }
}

/// The last lines of a log, for a failure that wrote no reason of its own: "its log FILE
/// ends:" and them, or "its log FILE is empty".
fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    if all.is_empty() {
        return format!("its log {} is empty", path.display());
    }
    format!("its log {} ends:\n{}", path.display(), all[all.len().saturating_sub(3)..].join("\n"))
}

/// What a crash was: its exit or signal, or — for an exit 0 — that it ended without saying how.
fn crash_reason(p: &Proc, status: ExitStatus) -> String {
    if status.success() {
        format!("it ended (exit status 0) without its SDK saying how — a pipeline's status is its last command's; {}", log_tail(&p.log))
    } else {
        reason(p, status)
    }
}

/// Why a process failed, for the terminal: its own reason when it wrote one.
fn reason(p: &Proc, status: ExitStatus) -> String {
    match p.status() {
        Some(ProcessStatus::Failed { reason }) => reason,
        _ => format!("{} ({}); {}", p.name, describe(status), log_tail(&p.log)),
    }
}

/// How supervision ended.
enum Supervised {
    /// The plant exited (it ends every run it starts).
    PlantEnded(ExitStatus),
    /// Ctrl-C.
    Stopped,
    /// The controller or monitor ended the run: how, and its reason.
    PeerEnded(Ended),
}

/// A peer's end of the run: the exit it means, the process, its reason.
struct Ended {
    exit: RunExit,
    process: &'static str,
    reason: String,
}

/// The end a peer's exit means when it ends the run (a refusal, a failure, another protocol):
/// None for a crash (restarted) or a clean exit (the caller decides).
fn ends_run(p: &Proc, status: ExitStatus) -> Option<Ended> {
    let exit = status.code().and_then(RunExit::of_code).filter(|e| matches!(e, RunExit::Refused | RunExit::ProcessFailed | RunExit::ProtocolMismatch))?;
    // Another protocol is the SDK's word (it says it failed, and why), never a line's 6 alone
    // (`pitch-hold; exit 6`, a tool's own 6): that is a crash like any other.
    if exit == RunExit::ProtocolMismatch && !matches!(p.status(), Some(ProcessStatus::Failed { .. })) {
        return None;
    }
    Some(Ended { exit, process: p.name, reason: reason(p, status) })
}

struct Trio<'a> {
    o: &'a TrioOptions,
    monitor: Proc,
    controller: Proc,
    plant: Proc,
    cores: [Option<usize>; 2],
    /// The tag every controller this launcher starts declares (see `simbus_shared::succession`).
    tag: u64,
    /// The tick of the monitor's last scheduled crash (a restarted monitor skips the faults up to it).
    monitor_faults_through: u64,
}

impl<'a> Trio<'a> {
    fn bin(&self, name: &str) -> PathBuf {
        self.o.bin.join(name)
    }

    fn start_monitor(&mut self, extra: &[String]) -> Result<()> {
        let o = self.o;
        let mut args: Vec<String> = vec!["--run-id".into(), o.run_id.clone(), "--out".into(), o.out.display().to_string(), "--scenario".into(), o.scenario.display().to_string()];
        for v in &o.viewers {
            args.extend(["--viewer".into(), v.clone()]);
        }
        if let Some(m) = o.monitor_mode {
            args.extend(["--mode".into(), m.name().into()]);
        }
        if o.no_trajectory {
            args.push("--no-trajectory".into());
        }
        if let Some(name) = &o.recording_name {
            args.extend(["--recording-name".into(), name.clone()]);
        }
        if o.replace_recording {
            args.push("--replace-recording".into());
        }
        args.extend(["--scenario-sha256".into(), o.scenario_sha256.clone()]);
        args.extend(extra.iter().cloned());
        self.monitor.child = Some(spawn(&self.bin("monitor-proc"), &args, self.tag, &self.monitor, self.cores[1])?);
        Ok(())
    }

    fn start_controller(&mut self, extra: &[String]) -> Result<()> {
        let o = self.o;
        if let Some(line) = &o.controller_cmd {
            let child = spawn_user_controller(line, o, self.tag, extra, &self.controller, self.cores[0])?;
            self.controller.group = Some(child.id() as i32);
            self.controller.child = Some(child);
            return Ok(());
        }
        let mut args: Vec<String> = vec!["run".into(), "--run-id".into(), o.run_id.clone(), "--scenario".into(), o.scenario.display().to_string()];
        args.extend(["--scenario-sha256".into(), o.scenario_sha256.clone()]);
        if let Some(schedule) = &o.schedule {
            args.extend(["--schedule".into(), schedule.display().to_string(), "--schedule-sha256".into(), o.schedule_sha256.clone()]);
        }
        if let Some(v) = o.controller {
            args.extend(["--controller".into(), v.name().into()]);
        }
        args.extend(extra.iter().cloned());
        self.controller.child = Some(spawn(&self.bin("controller-proc"), &args, self.tag, &self.controller, self.cores[0])?);
        Ok(())
    }

    fn start_plant(&mut self) -> Result<()> {
        let o = self.o;
        let mut args: Vec<String> = vec!["run".into(), o.scenario.display().to_string(), "--run-id".into(), o.run_id.clone(), "--out".into(), o.out.display().to_string()];
        if let Some(p) = o.pace {
            args.extend(["--pace".into(), p.to_string()]);
        }
        if let Some(m) = o.monitor_mode {
            args.extend(["--monitor".into(), m.name().into()]);
        }
        args.extend(["--scenario-sha256".into(), o.scenario_sha256.clone()]);
        if let Some(sha256) = &o.models {
            args.extend(["--models".into(), o.out.display().to_string(), "--models-sha256".into(), sha256.clone()]);
        }
        self.plant.child = Some(spawn(&self.bin("plant-proc"), &args, self.tag, &self.plant, self.cores[0])?);
        Ok(())
    }

    /// Waits until the monitor says it is ready (its sinks open); one that cannot start ends
    /// the launch at once with its reason, before plant and controller start.
    fn await_monitor(&mut self, stop: &AtomicBool) -> Result<(), (RunExit, String)> {
        let deadline = Instant::now() + Duration::from_secs(15);
        loop {
            if stop.load(Ordering::SeqCst) {
                return Err((RunExit::Interrupted, "interrupted while the monitor started; stopping".into()));
            }
            if matches!(self.monitor.status(), Some(ProcessStatus::Ready)) {
                return Ok(());
            }
            match self.monitor.exited() {
                Ok(Some(status)) => return Err((RunExit::Refused, format!("the monitor did not start: {}", reason(&self.monitor, status)))),
                Err(e) => return Err((RunExit::ProcessFailed, format!("{e:#}"))),
                Ok(None) => {}
            }
            if Instant::now() > deadline {
                return Err((RunExit::ProcessFailed, format!("the monitor did not become ready within 15 s; {}", log_tail(&self.monitor.log))));
            }
            std::thread::sleep(LOOK);
        }
    }

    /// The monitor exited while the plant runs: restart it as its scheduled crash says, or once
    /// more after an unasked crash (up to the limit); a finished one stays down (a refusing one
    /// has ended the run).
    fn monitor_exited(&mut self, status: ExitStatus) {
        let m = &mut self.monitor;
        match m.status() {
            Some(ProcessStatus::ScheduledCrash { tick, restart, after_s, fault }) => {
                self.monitor_faults_through = tick;
                if restart == Restart::None {
                    self.o.note(&format!("monitor crashed as scheduled (fault[{fault}], tick {tick}); not restarting"));
                    m.done = true;
                } else {
                    self.o.note(&format!("monitor crashed as scheduled (fault[{fault}], tick {tick}); restart in {after_s} s"));
                    m.pending = Some((Instant::now() + simbus_shared::args::duration(after_s), vec!["--rejoin".into(), "--faults-done-through".into(), tick.to_string()]));
                }
            }
            // A monitor that left cleanly while the plant flies on, without having seen the
            // run's end (stopped by someone's SIGTERM), is restarted as a crashed one is: the
            // rest of the run is to be recorded.
            _ if status.success() && !left_early(&self.o.out) || m.restarts >= self.o.max_restarts => {
                if !status.success() {
                    self.o.note(&format!("the monitor ended ({}); not restarting", describe(status)));
                }
                m.done = true;
            }
            _ => {
                m.restarts += 1;
                let how = if status.success() { "left before the run's end" } else { "crashed" };
                self.o.note(&format!("monitor {how} ({}); restart {} (it rejoins and logs the gap)", describe(status), m.restarts));
                m.pending = Some((Instant::now(), vec!["--rejoin".into(), "--faults-done-through".into(), self.monitor_faults_through.to_string()]));
            }
        }
    }

    /// The controller exited while the plant runs: restart it as its scheduled crash says (warm,
    /// cold or not, after the delay), or warm after an unasked crash (up to the limit). A
    /// controller that leaves without failing (not superseded, and the run not over), or crashes
    /// past the limit, ends the run: its end is returned.
    fn controller_exited(&mut self, status: ExitStatus) -> Option<Ended> {
        let c = &mut self.controller;
        let st = c.status();
        match st {
            Some(ProcessStatus::ScheduledCrash { fault, tick, restart, after_s }) => {
                if restart == Restart::None {
                    self.o.note(&format!("controller crashed as scheduled (fault[{fault}], tick {tick}); not restarting (the plant's bus policy decides)"));
                    c.done = true;
                } else {
                    self.o.note(&format!("controller crashed as scheduled (fault[{fault}], tick {tick}); {} restart in {after_s} s", restart.name()));
                    let mut extra = vec!["--restarted".to_string()];
                    if restart == Restart::Cold {
                        extra.push("--cold".into());
                    }
                    c.pending = Some((Instant::now() + simbus_shared::args::duration(after_s), extra));
                }
                None
            }
            // Its end said, whatever the line's shell then exits with (`pitch-hold; exit 3`):
            // the run it served is over, or served by another.
            Some(ProcessStatus::Superseded { tick, epoch }) => {
                self.o.note(&format!("controller superseded at tick {tick} by a controller of epoch {epoch}; the run goes on"));
                c.done = true;
                None
            }
            Some(ProcessStatus::Finished { .. }) => {
                c.done = true;
                None
            }
            // Left, its command ending as it does then: 0, or the SIGTERM or SIGINT that stopped
            // it (a shell of its line stopped with it). Which controller of the line left, the
            // plant knows: the running one's leaving ends the run there at once (the plant says
            // so in its status); another's, with the running one gone without a word, is the
            // running one's crash.
            // Whatever the line's shell then exits with (`pitch-hold; exit 3`): the run ends at
            // the leaving the plant ended it for, never restarted past it.
            Some(ProcessStatus::Left { .. }) => {
                if plant_ending(&mut self.plant, Duration::from_secs(2)) {
                    self.controller.done = true;
                    return None;
                }
                // Nothing flown yet: no controller ran but the one of the line that left (stopped
                // before it could join and say so).
                if (status.success() || stopped_by_signal(status)) && csv_rows(&self.o.out.join("trajectory.csv")) == 0 && !self.o.no_trajectory {
                    self.controller.done = true;
                    return Some(Ended { exit: RunExit::ControllerExited, process: "controller", reason: "it left before its first answer: stopped by a signal (SIGTERM or SIGINT)".into() });
                }
                self.o.note("a controller of the line said it left, but the plant flies on: it was not the running one, whose end is a crash");
                self.controller_crashed(status)
            }
            // Stopped by SIGTERM or SIGINT before its SDK could say so (a Python controller at
            // its start): a leaving all the same, never a crash to restart. Once joined (`Ready`)
            // its SDK says a leaving itself: a line that then ends 143 without one crashed.
            Some(ProcessStatus::Starting) | None if stopped_by_signal(status) => {
                c.done = true;
                Some(Ended { exit: RunExit::ControllerExited, process: "controller", reason: format!("it left before the run's end: stopped by a signal ({})", describe(status)) })
            }
            // A line ending while the plant already ends the run: nothing to restart for.
            _ if plant_ending(&mut self.plant, Duration::ZERO) => {
                c.done = true;
                None
            }
            // Exit 0 with no end of its own said (a controller that never wrote one, or a
            // pipeline whose status is its last command's while the controller in it crashed):
            // a crash like any other.
            _ => self.controller_crashed(status),
        }
    }

    /// The controller crashed (or ended unsaid): restarted warm, up to the limit.
    fn controller_crashed(&mut self, status: ExitStatus) -> Option<Ended> {
        let c = &mut self.controller;
        match () {
            _ if c.restarts >= self.o.max_restarts => {
                c.done = true;
                Some(Ended {
                    exit: RunExit::ProcessFailed,
                    process: "controller",
                    reason: format!("it crashed {} (--max-restarts {}); the last time: {}", times(c.restarts + 1), self.o.max_restarts, crash_reason(c, status)),
                })
            }
            _ => {
                c.restarts += 1;
                self.o.note(&format!("controller crashed ({}); warm restart {}", crash_reason(c, status), c.restarts));
                c.pending = Some((Instant::now(), vec!["--restarted".into()]));
                None
            }
        }
    }

    /// Restarts that are due.
    /// Starts the restarts that are due; one that cannot start (its binary gone, its log a
    /// planted link) ends the run as that process's failure, with why.
    fn restart_due(&mut self) -> Option<Ended> {
        let failed = |process: &'static str, e: anyhow::Error| Ended { exit: RunExit::ProcessFailed, process, reason: format!("its restart could not start: {e:#}") };
        if let Some((at, extra)) = self.monitor.pending.clone() {
            if Instant::now() >= at {
                self.monitor.pending = None;
                if let Err(e) = self.start_monitor(&extra) {
                    return Some(failed("monitor", e));
                }
            }
        }
        if let Some((at, extra)) = self.controller.pending.clone() {
            if Instant::now() >= at {
                self.controller.pending = None;
                if let Err(e) = self.start_controller(&extra) {
                    return Some(failed("controller", e));
                }
            }
        }
        None
    }

    /// Until the plant exits: restarts as needed. A controller or monitor that ends the run (it
    /// refused its input, failed, speaks another protocol; a controller that left) ends it at
    /// once with its reason, rather than leaving the plant to wait out its controller timeout.
    fn supervise(&mut self, stop: &AtomicBool) -> Result<Supervised> {
        loop {
            if stop.load(Ordering::SeqCst) {
                return Ok(Supervised::Stopped);
            }
            if let Some(status) = self.plant.exited()? {
                return Ok(Supervised::PlantEnded(status));
            }
            if !self.monitor.done && self.monitor.pending.is_none() {
                if let Some(status) = self.monitor.exited()? {
                    if let Some(end) = ends_run(&self.monitor, status) {
                        return Ok(Supervised::PeerEnded(end));
                    }
                    self.monitor_exited(status);
                }
            }
            if !self.controller.done && self.controller.pending.is_none() {
                if let Some(status) = self.controller.exited()? {
                    if let Some(end) = ends_run(&self.controller, status).or_else(|| self.controller_exited(status)) {
                        return Ok(Supervised::PeerEnded(end));
                    }
                }
            }
            if let Some(end) = self.restart_due() {
                return Ok(Supervised::PeerEnded(end));
            }
            std::thread::sleep(LOOK);
        }
    }

    /// The plant first, and gone before the others are told: then nothing more flies, and the
    /// monitor's last look at the bus finds every tick the plant flew (the summary's ticks and the
    /// recording's rows agree).
    fn stop_all(&mut self) {
        self.plant.stop();
        self.plant.reap(Duration::from_secs(5));
        for p in [&mut self.controller, &mut self.monitor] {
            p.stop();
        }
        for p in [&mut self.controller, &mut self.monitor] {
            p.reap(Duration::ZERO);
        }
    }
}

/// How the run went: its exit, its summary when the plant wrote one, and a message for the
/// terminal when something failed.
pub struct TrioEnd {
    pub exit: RunExit,
    pub summary: Option<Summary>,
    pub message: Option<String>,
    /// Which process ended the run and why, when one did (its refusal, failure or leaving).
    pub ended: Option<RunEnd>,
    /// The controller restarts the launcher made: the summary's count when the plant's own
    /// (which counts those that joined it) died with it.
    pub controller_restarts: u32,
}

/// Flies the trio; the caller has designed `o.schedule`. `stop` is raised by Ctrl-C.
pub fn run(o: &TrioOptions, stop: &AtomicBool) -> Result<TrioEnd> {
    std::fs::create_dir_all(o.out.join("status")).with_context(|| format!("creating {}", o.out.display()))?;
    // Locks that runs killed outright left behind go first: they guard nothing and pile up.
    bus::sweep_stale_locks();
    // Held until every process is gone: whoever of the run leaves last removes its resources.
    let hold = bus::RunHold::take(&o.run_id).map_err(|e| anyhow!(e))?;
    let mut t = Trio {
        o,
        monitor: Proc::new("monitor", &o.out),
        controller: Proc::new("controller", &o.out),
        plant: Proc::new("plant", &o.out),
        cores: o.cores.map_or([None, None], |(a, b)| [Some(a), Some(b)]),
        tag: new_tag(&o.run_id),
        monitor_faults_through: 0,
    };
    let end = fly(&mut t, stop).map(|e| TrioEnd { controller_restarts: t.controller.restarts, ..e });
    t.stop_all();
    drop(hold);
    simbus_shared::trace::mark(&o.run_id, "launcher", "released");
    end
}

/// Whether a process ended by SIGTERM or SIGINT, or a shell said one of its commands did (its
/// exit code 128 + the signal).
fn stopped_by_signal(status: ExitStatus) -> bool {
    matches!(status.signal(), Some(libc::SIGTERM | libc::SIGINT)) || matches!(status.code(), Some(c) if c == 128 + libc::SIGTERM || c == 128 + libc::SIGINT)
}

/// "once", "4 times".
fn times(n: u32) -> String {
    if n == 1 {
        "once".into()
    } else {
        format!("{n} times")
    }
}

/// Whether the plant says, within `grace`, that it is ending the run (its status `Ending`), or
/// has ended it.
fn plant_ending(plant: &mut Proc, grace: Duration) -> bool {
    let deadline = Instant::now() + grace;
    loop {
        let ended = plant.child.as_mut().is_none_or(|c| matches!(c.try_wait(), Ok(Some(_))));
        if ended || matches!(plant.status(), Some(ProcessStatus::Ending { .. })) {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(LOOK);
    }
}

/// A launcher's tag for its run's controllers: any nonzero number another launcher would not
/// pick (the run id, the time and this process, hashed).
fn new_tag(run_id: &str) -> u64 {
    let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    bus::run_number(&format!("tag-{run_id}-{stamp}-{}", std::process::id())).max(1)
}

fn fly(t: &mut Trio, stop: &AtomicBool) -> Result<TrioEnd> {
    t.start_monitor(&[])?;
    simbus_shared::trace::mark(&t.o.run_id, "launcher", "monitor-spawned");
    // A monitor that streams to a viewer may take seconds to open it: the others start once it
    // is ready, so that the plant's wait for its peers does not run out meanwhile. One that only
    // writes files is ready in milliseconds, and starts with them (should it refuse, the run
    // ends before anything flies all the same: the plant waits for it).
    if t.o.viewers.iter().flat_map(|v| v.split(',')).any(|v| !(v == "none" || v == "save" || v.starts_with("save="))) {
        if let Err((exit, message)) = t.await_monitor(stop) {
            let ended = Some(RunEnd { exit, process: "monitor".into(), reason: message.clone() });
            return Ok(TrioEnd { controller_restarts: 0, exit, summary: None, message: Some(message), ended });
        }
        // Its address once the monitor serves it (a port it could not take is its refusal).
        for v in t.o.viewers.iter().flat_map(|v| v.split(',')) {
            if let Ok(Some(port)) = simbus_shared::viewer::web_port(v) {
                simbus_shared::say!("web viewer: {} (served by the monitor on localhost; forward ports {port} and {} to watch from elsewhere)", simbus_shared::viewer::web_url(port), port + 1);
            }
        }
    }
    simbus_shared::trace::mark(&t.o.run_id, "launcher", "monitor-ready");
    t.start_controller(&[])?;
    t.start_plant()?;
    simbus_shared::trace::mark(&t.o.run_id, "launcher", "spawned");
    let status = match t.supervise(stop)? {
        Supervised::PlantEnded(status) => status,
        Supervised::Stopped => {
            // The plant's summary (it aborts the run at the signal), with what was recorded of it.
            t.stop_all();
            let mut summary = Summary::read(&t.o.out).ok();
            if let Some(s) = summary.as_mut() {
                // Who ended the run, as one process says it of a run it was stopped in.
                s.end.get_or_insert_with(|| RunEnd { exit: RunExit::Interrupted, process: "launcher".into(), reason: format!("interrupted (Ctrl-C or SIGTERM) at tick {}", s.ticks) });
                s.controller_restarts = s.controller_restarts.max(t.controller.restarts.into());
                account_recording(s, t.o);
                rewrite_summary(t.o, s);
            }
            // A plant that wrote none (killed at last, its summary unwritten): the launcher's
            // caller makes one from the recording, saying who stopped the run.
            let ended = summary.is_none().then(|| RunEnd {
                exit: RunExit::Interrupted,
                process: "launcher".into(),
                reason: "interrupted (Ctrl-C or SIGTERM) while the plant could not write its summary".into(),
            });
            return Ok(TrioEnd { controller_restarts: 0, exit: RunExit::Interrupted, summary, message: Some("interrupted; stopping the trio".into()), ended });
        }
        Supervised::PeerEnded(end) => return ended_by_peer(t, end),
    };
    simbus_shared::trace::mark(&t.o.run_id, "launcher", "plant-exited");
    // The plant has ended the run: its peers see the end marker and leave — the controller at
    // once, the monitor once its files are written (a long recording takes seconds). A plant
    // that died sent no end marker: they are stopped at once, and keep what they have.
    let ended = status.code().is_some();
    t.controller.reap(Duration::from_secs(if ended { 2 } else { 0 }));
    t.monitor.reap(Duration::from_secs(if ended { 20 } else { 0 }));
    simbus_shared::trace::mark(&t.o.run_id, "launcher", "reaped");
    let code = status.code().and_then(RunExit::of_code);
    Ok(match (Summary::read(&t.o.out).ok(), code) {
        (Some(mut s), Some(_)) => {
            // The plant counts the restarts it saw join; one that crashed before joining it did not.
            s.controller_restarts = s.controller_restarts.max(t.controller.restarts.into());
            let message = account_recording(&mut s, t.o).or_else(|| s.end.as_ref().map(|_| s.outcome()));
            rewrite_summary(t.o, &mut s);
            TrioEnd { controller_restarts: 0, exit: RunExit::of(&s), summary: Some(s), message, ended: None }
        }
        (None, Some(exit @ (RunExit::Refused | RunExit::ProtocolMismatch))) => {
            let why = reason(&t.plant, status);
            TrioEnd { controller_restarts: 0, exit, summary: None, message: Some(why.clone()), ended: Some(RunEnd { exit, process: "plant".into(), reason: why }) }
        }
        (None, Some(RunExit::ProcessFailed)) => {
            let why = reason(&t.plant, status);
            TrioEnd {
                controller_restarts: 0,
                exit: RunExit::ProcessFailed,
                summary: None,
                message: Some(format!("the plant failed: {why}")),
                ended: Some(RunEnd { exit: RunExit::ProcessFailed, process: "plant".into(), reason: why }),
            }
        }
        (s, _) => {
            let rows = csv_rows(&t.o.out.join("trajectory.csv"));
            let message = format!("the plant died ({}) with {rows} ticks recorded; {}", describe(status), reason(&t.plant, status));
            // With no summary of the plant's, the caller makes one of the recording.
            let ended = s.is_none().then(|| RunEnd { exit: RunExit::ProcessFailed, process: "plant".into(), reason: message.clone() });
            TrioEnd { controller_restarts: 0, exit: RunExit::ProcessFailed, summary: s, message: Some(message), ended }
        }
    })
}

/// A peer ended the run: the plant is stopped (it writes its summary, as at any end), and the
/// summary then says who ended the run and why — not the plant's "stopped by a signal". A
/// refusal after ticks flew is a failure mid-run.
fn ended_by_peer(t: &mut Trio, end: Ended) -> Result<TrioEnd> {
    t.stop_all();
    let mut summary = Summary::read(&t.o.out).ok();
    let flew = summary.as_ref().is_some_and(|s| s.ticks > 0);
    let exit = if end.exit == RunExit::Refused && flew { RunExit::ProcessFailed } else { end.exit };
    let verb = match exit {
        RunExit::Refused => "refused",
        RunExit::ProtocolMismatch => "speaks another protocol",
        RunExit::ControllerExited => "exited",
        _ => "failed",
    };
    let message = format!("the {} {verb}: {}", end.process, end.reason);
    let ended = RunEnd { exit, process: end.process.into(), reason: end.reason };
    if let Some(s) = summary.as_mut() {
        // The plant was stopped by the launcher's signal; why it was stopped is the news.
        s.aborted = Some(format!("aborted: {message}"));
        s.end = Some(ended.clone());
        s.completed = false;
        // The plant counts the restarts it saw join; one that crashed before joining it did not.
        s.controller_restarts = s.controller_restarts.max(t.controller.restarts.into());
        account_recording(s, t.o);
        rewrite_summary(t.o, s);
    }
    Ok(TrioEnd { controller_restarts: 0, exit, summary, message: Some(message), ended: Some(ended) })
}

/// Writes the summary the launcher completed (or made, for a run refused before the plant wrote
/// one) into the run folder, with the schedule's hash. One that cannot be written (a full disk)
/// is said so, and the run still ends as it did: the summary is printed.
pub(crate) fn rewrite_summary(o: &TrioOptions, s: &mut Summary) {
    s.schedule_sha256 = Some(o.schedule_sha256.clone());
    let path = o.out.join("summary.json");
    if let Err(e) = simbus_shared::files::write_json(&path, s) {
        o.note(&format!("warning: cannot write {}: {e} (the summary is printed instead)", path.display()));
    }
}

/// Whether the last monitor to report left before the run's end (its report says it never saw
/// the end marker).
fn left_early(out: &Path) -> bool {
    let last = MonitorReport::file_names().map(|f| out.join(f)).take_while(|p| p.exists()).last();
    last.and_then(|p| MonitorReport::read(&p).ok()).is_some_and(|r| !r.saw_end)
}

/// The reports of the run's monitors (`monitor.json`, `monitor.N.json`), in order; one that
/// cannot be read is left out.
pub(crate) fn monitor_reports(out: &Path) -> Vec<MonitorReport> {
    MonitorReport::file_names().map(|f| out.join(f)).take_while(|p| p.exists()).filter_map(|p| MonitorReport::read(&p).ok()).collect()
}

/// Rows of a trajectory.csv (its lines but the header; none when there is no file).
fn csv_rows(path: &Path) -> u64 {
    use std::io::Read;
    // A regular file only: a FIFO planted in its place would block the launcher past SIGTERM.
    // Counted in pieces: a trajectory may be gigabytes (or a sparse file planted as one).
    let Ok(mut file) = simbus_shared::files::open_regular(path, "trajectory") else { return 0 };
    let (mut lines, mut buf) = (0u64, vec![0u8; 1 << 16]);
    while let Ok(n) = file.read(&mut buf) {
        if n == 0 {
            break;
        }
        lines += buf[..n].iter().filter(|&&c| c == b'\n').count() as u64;
    }
    lines.saturating_sub(1)
}

/// Counts what the recording holds against the ticks flown into the summary, and writes it
/// back: a run flown to the end whose recording lacks ticks it was to record is not completed
/// (exit 5), and the message says how many.
fn account_recording(s: &mut Summary, o: &TrioOptions) -> Option<String> {
    let mode = s.bus.as_ref().and_then(|b| b.monitor.mode)?;
    account_recording_as(s, o, mode)
}

/// The same for a summary that holds no bus account (the plant was killed and its summary is
/// the recording's): `mode` is the monitor mode the run was flown under. A run whose monitor
/// wrote nothing (none asked) has no recording to account.
pub(crate) fn account_killed_plant(s: &mut Summary, o: &TrioOptions, mode: MonitorMode) -> Option<String> {
    if monitor_reports(&o.out).is_empty() && !o.out.join("trajectory.csv").exists() {
        return None;
    }
    account_recording_as(s, o, mode)
}

fn account_recording_as(s: &mut Summary, o: &TrioOptions, mode: MonitorMode) -> Option<String> {
    // A monitor that failed as it finished (the plant's summary already written) ended the run
    // as a failure all the same, whichever of the two the launcher saw end first.
    let failed_monitor = match (&s.end, ProcessStatus::read(&o.out.join("status").join("monitor.json"))) {
        (None, Some(ProcessStatus::Failed { reason })) => {
            s.end = Some(RunEnd { exit: RunExit::ProcessFailed, process: "monitor".into(), reason: reason.clone() });
            s.completed = false;
            Some(format!("the monitor failed: {reason}"))
        }
        _ => None,
    };
    let reports = monitor_reports(&o.out);
    // A run that keeps no trajectory counts the rows its monitors reported writing; a monitor
    // that died wrote no report, and its rows count as lacking.
    let rows = if o.no_trajectory { reports.iter().map(|r| r.rows_written).sum() } else { csv_rows(&o.out.join("trajectory.csv")) };
    let lacking = s.ticks.saturating_sub(rows);
    let asked = mode == MonitorMode::Record;
    let defect = recording_defect(&o.out, &reports, rows, s.ticks, o.no_trajectory);
    let live_viewer_cut = reports.iter().any(|r| r.rerun_live_flush_failed == Some(true));
    if live_viewer_cut {
        o.note("warning: the live viewer did not take the end of the stream (it closed or stopped answering mid-run): what it shows is cut short; the run's files are whole (summary.json: recording.live_viewer_cut)");
    }
    s.recording = Some(RecordingAccount { asked, rows, lacking, defect: defect.clone(), live_viewer_cut });
    let rerun_dropped = s.bus.as_ref().map_or(0, |b| b.monitor.rerun_dropped);
    s.monitor_dropped = s.monitor_dropped.max(lacking + rerun_dropped);
    let incomplete = asked && lacking > 0;
    if incomplete || defect.is_some() {
        s.completed = false;
    }
    if failed_monitor.is_some() {
        return failed_monitor;
    }
    if let Some(d) = defect {
        return Some(format!("the recording is not the run's: {d}"));
    }
    (incomplete && s.aborted.is_none() && !s.diverged)
        .then(|| format!("flown to the end, but the recording lacks {lacking} of the {} ticks flown (a monitor died or fell behind; see monitor.log and summary.json's bus.monitor)", s.ticks))
}

/// What makes a run's recording not the run's: more rows than ticks flown (another run's rows),
/// or a file its monitors wrote that is gone or of another size now (removed, cut, replaced).
fn recording_defect(out: &Path, reports: &[MonitorReport], rows: u64, ticks: u64, no_trajectory: bool) -> Option<String> {
    if rows > ticks && !no_trajectory {
        return Some(format!("trajectory.csv holds {rows} rows for the {ticks} ticks flown"));
    }
    // A monitor that failed at the end writes no report: a recording whole by its count is then
    // vouched for by nobody. (One that died mid-run is short of rows: counted as lacking.)
    if reports.is_empty() && rows >= ticks {
        let why = match ProcessStatus::read(&out.join("status").join("monitor.json")) {
            Some(ProcessStatus::Failed { reason }) => reason,
            _ => "see monitor.log".into(),
        };
        return Some(format!("no monitor wrote its report (monitor.json): {why}"));
    }
    let trajectory = out.join("trajectory.csv").display().to_string();
    if let Ok(m) = std::fs::symlink_metadata(out.join("trajectory.csv")) {
        if !m.is_file() {
            return Some(format!("{trajectory} is not a regular file"));
        }
    }
    for (i, r) in reports.iter().enumerate() {
        for f in &r.files {
            // The trajectory grows with each monitor that rejoins it: the last one's size is its own.
            let later = reports[i + 1..].iter().any(|l| l.files.iter().any(|g| g.path == f.path));
            if f.path == trajectory && later {
                continue;
            }
            if let Some(why) = f.differs() {
                return Some(why);
            }
        }
    }
    None
}

/// A run id for a run folder: `r` and a checksum of its name, the time and this process.
pub fn run_id(name: &str) -> String {
    let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    format!("r{:x}", bus::run_number(&format!("{name}-{stamp}-{}", std::process::id())) & 0xffff_ffff_ffff)
}

/// The folder with plant-proc, controller-proc and monitor-proc: `SIMBUS_BIN`, else this
/// binary's own folder.
pub fn bin_dir() -> Result<PathBuf> {
    if let Some(d) = std::env::var_os("SIMBUS_BIN") {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("finding this binary")?;
    exe.parent().map(Path::to_path_buf).ok_or_else(|| anyhow!("{}: no folder", exe.display()))
}

/// Checks that the folder has the trio's binaries.
pub fn check_bin_dir(bin: &Path) -> Result<()> {
    for b in ["plant-proc", "controller-proc", "monitor-proc"] {
        if !bin.join(b).is_file() {
            return Err(anyhow!("{}: no {b} there (build the trio: cargo build --release -p plant-proc -p controller-proc -p monitor-proc, or set SIMBUS_BIN)", bin.display()));
        }
    }
    Ok(())
}
