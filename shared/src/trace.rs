//! Where a run's time goes, for the benchmarks: with `SIMBUS_TRACE=DIR` in its environment,
//! every process of a run (the launcher, plant, controller and monitor) appends one line per
//! phase it passes — `<run id> <process> <phase> <CLOCK_MONOTONIC ns>` — to `DIR/<pid>.trace`. The
//! monotonic clock is the machine's, so the processes' lines make one timeline
//! (`scripts/bench-case.py` reads them). Without the variable a mark costs one look at a flag.

use std::io::Write;
use std::sync::OnceLock;

/// The variable that turns tracing on: the folder the trace files go to.
pub const ENV: &str = "SIMBUS_TRACE";

fn file() -> &'static Option<std::sync::Mutex<std::fs::File>> {
    static FILE: OnceLock<Option<std::sync::Mutex<std::fs::File>>> = OnceLock::new();
    FILE.get_or_init(|| {
        let dir = std::env::var_os(ENV)?;
        // An empty value would put the traces in the working folder.
        if dir.is_empty() {
            eprintln!("simbus: {ENV} is empty: not tracing (it names the folder the traces go to)");
            return None;
        }
        let path = std::path::Path::new(&dir).join(format!("{}.trace", std::process::id()));
        match open_trace(&path) {
            Ok(f) => Some(std::sync::Mutex::new(f)),
            Err(e) => {
                eprintln!("simbus: {ENV}: not tracing: {e}");
                None
            }
        }
    })
}

/// The trace file at `path`, appended to: never through a symbolic or hard link (it could lead
/// anywhere), never a FIFO or device (opened without blocking, then refused), only a regular
/// file of this process's own.
fn open_trace(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    crate::files::open_no_follow(std::fs::OpenOptions::new().create(true).append(true).mode(0o600), path)
}

/// The machine's monotonic clock, ns.
pub fn now_ns() -> u64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime(2) fills the struct we pass.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Marks that `process` of run `run` passed `phase` now, when tracing is on.
pub fn mark(run: &str, process: &str, phase: &str) {
    if on() {
        mark_at(run, process, phase, now_ns());
    }
}

/// Whether tracing is on.
pub fn on() -> bool {
    file().is_some()
}

/// Marks that `process` of run `run` passed `phase` at `ns` ([`now_ns`]), when tracing is on.
pub fn mark_at(run: &str, process: &str, phase: &str, ns: u64) {
    if let Some(f) = file() {
        let line = format!("{run} {process} {phase} {ns}\n");
        if let Ok(mut f) = f.lock() {
            let _ = f.write_all(line.as_bytes());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Was: a link planted at `DIR/<pid>.trace` had the trace appended to whatever it led to.
    #[test]
    fn a_trace_file_is_never_opened_through_a_link_or_a_fifo() {
        let dir = std::env::temp_dir().join(format!("simbus-trace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim");
        std::fs::write(&victim, "keep").unwrap();
        let link = dir.join("1.trace");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        assert!(open_trace(&link).unwrap_err().to_string().contains("symbolic link"));
        std::fs::remove_file(&link).unwrap();
        let fifo = dir.join("2.trace");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a path of the test's own folder.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert!(open_trace(&fifo).is_err(), "a FIFO with no reader is refused, not waited on");
        let hard = dir.join("4.trace");
        std::fs::hard_link(&victim, &hard).unwrap();
        assert!(open_trace(&hard).unwrap_err().to_string().contains("hard link"));
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        assert!(open_trace(&dir.join("3.trace")).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
