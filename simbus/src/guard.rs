//! A controller command run as one supervised whole: `simbus guard --run-id R -- LINE`, which
//! the launcher starts for `--controller-cmd LINE`.
//!
//! The line runs as a shell command line (`/bin/sh -c LINE`: `cd dir && python3 x.py` and
//! pipelines work as they do at a prompt) in the process group the launcher made for the guard
//! (the guard's pid is its id), so that the launcher can sweep the whole group even should the
//! guard itself be killed. The guard is a child subreaper (prctl(2) `PR_SET_CHILD_SUBREAPER`),
//! so every process the line starts stays its descendant, however it forks; it holds the run
//! ([`RunHold`]) for as long as any of them lives. When SIGTERM or SIGINT comes (the launcher
//! stopping the controller, or the launcher's death through its parent-death signal) it passes
//! SIGTERM to every descendant, then SIGKILL after a grace; when the shell ends, whatever it left
//! running is stopped the same way — or killed at once when the shell crashed (killed by
//! another signal than a stop's, or exited with a failure's code): what it left crashes with it. Every process is reaped before the guard exits — with the
//! shell's own status (its exit code, or the same signal), so the launcher reads the
//! controller's end as it would the controller's own — and its hold given up last, so the last
//! process out of the run removes its bus resources.

use simbus_shared::bus::{self, RunHold};
use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::time::{Duration, Instant};

/// How long the tree gets between SIGTERM and SIGKILL. Under the launcher's 5 s wait for a
/// stopped process, so that the guard, not the launcher, is the one to kill it.
const GRACE: Duration = Duration::from_secs(2);
/// How often the guard looks for ended children and signals.
const LOOK: Duration = Duration::from_millis(5);

/// The pids of every descendant of `root`, from `/proc`.
fn descendants(root: u32) -> Vec<i32> {
    let mut children: BTreeMap<i32, Vec<i32>> = BTreeMap::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|n| n.parse::<i32>().ok()) else { continue };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else { continue };
        // "pid (comm) state ppid …": the command may hold spaces and parentheses.
        let Some(ppid) = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)).and_then(|p| p.parse::<i32>().ok()) else { continue };
        children.entry(ppid).or_default().push(pid);
    }
    let mut out = Vec::new();
    let mut todo = vec![root as i32];
    while let Some(p) = todo.pop() {
        for &c in children.get(&p).into_iter().flatten() {
            out.push(c);
            todo.push(c);
        }
    }
    out
}

/// Signals every descendant (not the group: that holds the guard too).
fn signal_tree(sig: i32) {
    for pid in descendants(std::process::id()) {
        // SAFETY: kill(2) on our own descendants.
        unsafe { libc::kill(pid, sig) };
    }
}

/// Reaps every child that has ended; the shell's status when it is among them.
fn reap(shell: i32) -> (Option<i32>, bool) {
    let mut shell_status = None;
    loop {
        let mut status = 0;
        // SAFETY: waitpid(2) on our own children.
        let pid = unsafe { libc::waitpid(-1, &mut status, libc::WNOHANG) };
        if pid <= 0 {
            // 0: children left, none ended; −1 (ECHILD): no child at all.
            return (shell_status, pid < 0);
        }
        if pid == shell {
            shell_status = Some(status);
        }
    }
}

/// Runs `line` as described above; returns the shell's wait status (or an error before it
/// started).
pub fn run(run_id: &str, line: &str) -> Result<i32, String> {
    // SAFETY: prctl(2) on this process.
    if unsafe { libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1) } != 0 {
        return Err(format!("cannot become a child subreaper: {}", std::io::Error::last_os_error()));
    }
    let hold = RunHold::take(run_id)?;
    let mut cmd = std::process::Command::new("/bin/sh");
    // The launcher's pid is the guard's to check, not the command's (a controller-proc under
    // the shell would find its parent is not the launcher and leave).
    cmd.arg("-c").arg(line).env_remove(simbus_shared::status::LAUNCHER_PID);
    // SAFETY: between fork and exec only async-signal-safe calls (prctl).
    unsafe {
        cmd.pre_exec(|| {
            // Should the guard itself be killed outright, the shell goes with it.
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    let child = cmd.spawn().map_err(|e| format!("starting /bin/sh -c {line:?}: {e}"))?;
    let shell = child.id() as i32;
    let mut status = None;
    let mut stopping: Option<Instant> = None;
    let mut killed = false;
    loop {
        let (ended, none_left) = reap(shell);
        status = status.or(ended);
        if none_left {
            break;
        }
        if stopping.is_none() && (status.is_some() || bus::terminated()) {
            // A shell killed by another signal than a stop's (SIGKILL, SIGSEGV) is the line's
            // crash: what it left crashes with it, saying nothing (a controller stopped by
            // SIGTERM would tell the plant it leaves, ending the run the launcher is to restart).
            // A shell that failed (a nonzero exit: `pitch-hold & …; exit 3`) is the line's crash
            // too; one that ended 0 is the line done, and what it left is stopped.
            let killed_by = |s: i32| libc::WIFSIGNALED(s) && !matches!(libc::WTERMSIG(s), libc::SIGTERM | libc::SIGINT);
            let failed = |s: i32| libc::WIFEXITED(s) && !matches!(libc::WEXITSTATUS(s), 0 | 130 | 143);
            let crashed = status.is_some_and(|s| killed_by(s) || failed(s)) && !bus::terminated();
            signal_tree(if crashed { libc::SIGKILL } else { libc::SIGTERM });
            (stopping, killed) = (Some(Instant::now()), crashed);
        }
        if !killed && stopping.is_some_and(|t| t.elapsed() > GRACE) {
            signal_tree(libc::SIGKILL);
            killed = true;
        }
        std::thread::sleep(LOOK);
    }
    drop(hold);
    Ok(status.unwrap_or(libc::SIGKILL))
}

/// Ends this process as the shell ended: its exit code, or the same signal (its default action
/// restored first, so that it is not this process's own SIGTERM flag that catches it).
pub fn exit_as(status: i32) -> ! {
    if libc::WIFSIGNALED(status) {
        let sig = libc::WTERMSIG(status);
        // SAFETY: restoring the default action and raising the signal on this process.
        unsafe {
            libc::signal(sig, libc::SIG_DFL);
            libc::raise(sig);
        }
        std::process::exit(128 + sig);
    }
    std::process::exit(if libc::WIFEXITED(status) { libc::WEXITSTATUS(status) } else { 1 });
}
