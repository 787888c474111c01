//! Controllers written outside simbus's crates on the bus: the pitch-hold example in Python
//! (examples/python/pitch_hold.py, on the `simbus` Python package and iceoryx2's own) and in Rust
//! (examples/rust/pitch-hold, on the `simbus-controller` crate alone). The two are the same
//! arithmetic in two languages, so they must fly the same trajectory to the bit, through
//! crashes, kills and swaps between them.

use simbus_shared::summary::{ControllerEvent, RecordingCheck, Start, Summary};
use simbus_tests::{bin, bin_dir, bus, root, summary_of};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const SCENARIO: &str = "scenarios/paper-elevator-loss.toml";
const PYTHON: &str = "python3 examples/python/pitch_hold.py";

fn scratch(name: &str) -> PathBuf {
    simbus_tests::scratch("simbus-own-controller", name)
}

/// `simbus run SCENARIO --controller-cmd COMMAND` (the README's scripts/run.sh, on the test's
/// binaries).
fn launch(scenario: &Path, command: &str, out: &Path) -> Output {
    Command::new(root().join("scripts/run.sh")).arg(scenario).args(["--controller-cmd", command, "--out"]).arg(out).env("SIMBUS_BIN", bin_dir()).current_dir(root()).output().unwrap()
}

fn rust_pitch_hold() -> String {
    bin("pitch-hold").display().to_string()
}

fn trajectory(out: &Path) -> Vec<u8> {
    std::fs::read(out.join("trajectory.csv")).unwrap()
}

fn rrd_check(out: &Path) -> RecordingCheck {
    let o = Command::new(bin("simbus-rrd")).args(["check", "--json"]).arg(out).output().unwrap();
    assert!(o.status.code().is_some_and(|c| c <= 1), "simbus-rrd: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The Rust example through the trio, once for the test binary: the reference the others match.
fn reference() -> &'static (PathBuf, Summary) {
    static REF: std::sync::OnceLock<(PathBuf, Summary)> = std::sync::OnceLock::new();
    REF.get_or_init(|| {
        let out = scratch("rust-reference");
        let o = launch(Path::new(SCENARIO), &rust_pitch_hold(), &out);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = summary_of(&out);
        (out, s)
    })
}

#[test]
fn the_python_and_rust_pitch_hold_examples_fly_the_paper_scenario_to_the_same_bit_with_their_telemetry_recorded() {
    let (rust, rs) = reference();
    let out = scratch("python");
    let o = launch(Path::new(SCENARIO), PYTHON, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let py = summary_of(&out);
    assert!(py.completed && rs.completed, "{py:?}");
    assert_eq!((py.controller.as_deref(), rs.controller.as_deref()), (Some("pitch-hold-py"), Some("pitch-hold")));
    assert!(trajectory(rust) == trajectory(&out), "the two languages' trajectories differ");
    // On the paper's climb with the right tail at 80 %: tracking well inside the bounds.
    assert!(py.rms_error_after_fault.h_ft < 1_000.0 && py.rms_error_after_fault.v_fps < 100.0, "{:?}", py.rms_error_after_fault);
    // Its telemetry: columns after the fixed ones, and control/<name> in the recording,
    // equal to the file's; nothing of the paper's controller is claimed for it.
    let header = String::from_utf8(trajectory(&out)).unwrap().lines().next().unwrap().to_owned();
    assert!(header.ends_with(",air_temperature_degr,gamma_cmd_deg,q_cmd_dps,pitch_trim_deg,lever"), "{header}");
    assert_eq!((py.theta_norm_max, py.saturated_ticks, py.rms_error_after_fault.alpha_deg), (None, None, None));
    let c = rrd_check(&out);
    assert!(c.missing_entities.is_empty() && c.values_different == 0 && c.truncated.is_empty(), "{c:?}");
    assert_eq!((c.csv_rows, c.recorded_rows_min), (16_001, 16_001), "{c:?}");
}

/// The paper scenario with a controller crash at 50 s, restarted warm after 0.2 s.
fn crash_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join(SCENARIO)).unwrap();
    let path = dir.join("crash.toml");
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(&path, format!("{text}\n[[fault]]\nkind = \"controller-crash\"\nstart_s = 50.0\nrestart = \"warm\"\nrestart_after_s = 0.2\n")).unwrap();
    path
}

#[test]
fn a_python_controller_that_crashes_as_scheduled_is_restarted_warm_from_its_own_bytes_to_the_bit() {
    let (rust, _) = reference();
    let dir = scratch("crash");
    let out = dir.join("run");
    let o = launch(&crash_scenario(&dir), PYTHON, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary_of(&out);
    assert_eq!(s.controller_restarts, 1, "{s:?}");
    assert!(bus(&s).controller_events.iter().any(|e| matches!(e, ControllerEvent::Restart { start: Start::Warm, tick: 5000, .. })), "{:?}", bus(&s).controller_events);
    // The crash is a fault of the scenario's: the fault mask differs, nothing else does.
    let mask = simbus_shared::trajectory::FIXED_COLUMNS.iter().position(|c| *c == "fault_active").unwrap();
    let strip = |t: Vec<u8>| -> Vec<String> {
        String::from_utf8(t).unwrap().lines().skip(1).map(|l| l.split(',').enumerate().filter(|(i, _)| *i != mask).map(|(_, v)| v).collect::<Vec<_>>().join(",")).collect()
    };
    assert!(strip(trajectory(rust)) == strip(trajectory(&out)), "the restarted run differs from the uninterrupted one");
}

/// A trio by hand: monitor and plant, and controllers started and killed by the test.
struct Trio {
    run_id: String,
    out: PathBuf,
    plant: Child,
    monitor: Child,
}

impl Trio {
    fn start(tag: &str, pace: f64) -> Self {
        let (run_id, out) = (simbus_tests::bus_run_id(tag), scratch(tag));
        std::fs::create_dir_all(&out).unwrap();
        let monitor = Command::new(bin("monitor-proc")).args(["--run-id", &run_id, "--viewer", "none", "--out"]).arg(&out).stderr(Stdio::null()).spawn().unwrap();
        let plant =
            Command::new(bin("plant-proc")).args(["run", SCENARIO, "--run-id", &run_id, "--pace", &pace.to_string(), "--out"]).arg(&out).current_dir(root()).stderr(Stdio::null()).spawn().unwrap();
        Self { run_id, out, plant, monitor }
    }

    /// A controller command with the launcher's environment (`flags`: SIMBUS_TAKEOVER and the like).
    fn controller(&self, command: &str, flags: &[&str]) -> Child {
        let mut c = Command::new("/bin/sh");
        c.arg("-c").arg(format!("exec {command}")).env("SIMBUS_RUN_ID", &self.run_id).current_dir(root()).stdout(Stdio::null()).stderr(Stdio::null());
        for f in flags {
            c.env(f, "1");
        }
        c.spawn().unwrap()
    }

    /// Simulation time reached, from the monitor's rows so far.
    fn sim_time_s(&self) -> f64 {
        let text = std::fs::read_to_string(self.out.join("trajectory.csv")).unwrap_or_default();
        let last = text.lines().rev().nth(1).unwrap_or("");
        last.split(',').nth(1).and_then(|t| t.parse().ok()).unwrap_or(0.0)
    }

    fn until(&self, t_s: f64) {
        let deadline = Instant::now() + Duration::from_secs(120);
        while self.sim_time_s() < t_s {
            assert!(Instant::now() < deadline, "the run did not reach {t_s} s");
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn wait(mut self) -> (PathBuf, Summary) {
        assert_eq!(self.plant.wait().unwrap().code(), Some(0), "plant exit status");
        let _ = self.monitor.wait();
        (self.out.clone(), summary_of(&self.out))
    }
}

/// Flies the paper scenario with `command` as the controller, SIGKILLs it at 40 s, starts it
/// again as a restart, and returns the run.
fn killed_and_resumed(tag: &str, command: &str) -> (PathBuf, Summary) {
    let trio = Trio::start(tag, 8.0);
    let mut first = trio.controller(command, &[]);
    trio.until(40.0);
    first.kill().unwrap(); // SIGKILL
    let _ = first.wait();
    let mut second = trio.controller(command, &["SIMBUS_RESTARTED"]);
    let run = trio.wait();
    let _ = second.wait();
    run
}

#[test]
fn a_python_controller_killed_mid_flight_and_started_again_resumes_warm_to_the_bit() {
    let (rust, _) = reference();
    let (out, s) = killed_and_resumed("kill-python", PYTHON);
    assert!(s.completed, "{s:?}");
    assert_eq!(s.controller_restarts, 1, "{s:?}");
    assert!(bus(&s).controller_events.iter().any(|e| matches!(e, ControllerEvent::Restart { start: Start::Warm, .. })), "{:?}", bus(&s).controller_events);
    assert!(trajectory(rust) == trajectory(&out), "the killed and resumed run differs from the uninterrupted one");
}

#[test]
fn the_rust_example_killed_mid_flight_and_started_again_resumes_warm_to_the_bit() {
    let (rust, _) = reference();
    let (out, s) = killed_and_resumed("kill-rust", &rust_pitch_hold());
    assert!(s.completed && s.controller_restarts == 1, "{s:?}");
    assert!(trajectory(rust) == trajectory(&out), "the killed and resumed run differs from the uninterrupted one");
}

#[test]
fn swapped_mid_flight_from_rust_to_python_and_back_the_flight_is_the_same_to_the_bit() {
    let (rust, _) = reference();
    let trio = Trio::start("swap", 8.0);
    let mut first = trio.controller(&rust_pitch_hold(), &[]);
    trio.until(30.0);
    let mut python = trio.controller(PYTHON, &["SIMBUS_TAKEOVER"]);
    trio.until(80.0);
    let mut back = trio.controller(&rust_pitch_hold(), &["SIMBUS_TAKEOVER"]);
    let (out, s) = trio.wait();
    for c in [&mut first, &mut python, &mut back] {
        let _ = c.wait();
    }
    assert!(s.completed, "{s:?}");
    let swaps: Vec<(u32, String)> =
        bus(&s).controller_events.iter().filter_map(|e| if let ControllerEvent::Swap { epoch, controller, .. } = e { Some((*epoch, controller.clone())) } else { None }).collect();
    assert_eq!(swaps, [(1, "pitch-hold-py".to_string()), (2, "pitch-hold".to_string())]);
    assert_eq!(s.controller.as_deref(), Some("pitch-hold"));
    assert!(trajectory(rust) == trajectory(&out), "the swapped run differs from the unswapped one");
}

/// Was: a second controller from the launcher's own command line (`a & b`: both carry its tag)
/// waited beside the running one uncounted, and when both declared one telemetry layout the run
/// was named by the second, whose commands never flew.
#[test]
fn a_second_controller_from_the_launchers_own_command_line_is_an_intruder_and_the_run_is_named_by_the_one_that_flew() {
    let (rust, _) = reference();
    let out = scratch("two-in-one-line");
    let line = format!("{} & (sleep 1; exec {PYTHON}); wait", rust_pitch_hold());
    let o = Command::new(root().join("scripts/run.sh"))
        .arg(SCENARIO)
        .args(["--controller-cmd", &line, "--pace", "20", "--out"])
        .arg(&out)
        .env("SIMBUS_BIN", bin_dir())
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary_of(&out);
    assert!(s.completed, "{s:?}");
    assert_eq!(s.controller.as_deref(), Some("pitch-hold"), "named by the controller whose commands flew");
    assert!(bus(&s).intruder_commands > 0, "{:?}", bus(&s));
    assert!(bus(&s).controller_events.iter().any(|e| matches!(e, ControllerEvent::SecondController { .. })), "{:?}", bus(&s).controller_events);
    assert!(trajectory(rust) == trajectory(&out), "the run differs from the Rust controller's alone");
}

/// Was (the thirteenth hostile session): a Python controller whose schedule could not be read
/// (SIMBUS_SCHEDULE=/dev/zero) died in a traceback, was restarted three times into it, and the
/// run ended "crashed 4 times"; now its setup runs inside the SDK's main: one refusal.
#[test]
fn a_python_controller_whose_schedule_cannot_be_read_is_refused_once_in_one_line() {
    let dir = scratch("schedule-refused");
    let o = launch(Path::new(SCENARIO), "env SIMBUS_SCHEDULE=/dev/zero python3 examples/python/paper_law.py", &dir);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(simbus_shared::status::RunExit::Refused.code().into()), "{e}");
    let log = std::fs::read_to_string(dir.join("controller.log")).unwrap();
    assert_eq!(log.matches("/dev/zero: is not a regular file").count(), 1, "{log}");
    assert!(!log.contains("Traceback"), "{log}");
}

#[test]
fn a_python_controller_of_another_protocol_version_is_refused_with_the_reason() {
    let dir = scratch("protocol");
    let o = launch(Path::new(SCENARIO), &format!("env SIMBUS_PROTOCOL=9 {PYTHON}"), &dir);
    assert_eq!(o.status.code(), Some(simbus_shared::status::RunExit::ProtocolMismatch.code().into()), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary_of(&dir);
    assert!(!s.completed && s.ticks == 0, "{s:?}");
    assert!(bus(&s).rejected_messages > 0, "{s:?}");
    let end = s.end.as_ref().expect("how it ended");
    assert!(end.process == "controller" && end.reason.contains("protocol 9"), "{end:?}");
}

#[test]
fn the_python_sdks_own_tests_pass() {
    let o = Command::new("python3").args(["-m", "unittest", "discover", "-s", "python/tests", "-v"]).current_dir(root()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The paper's controller of `control::controller` through the trio, once for the test binary.
fn paper_reference() -> &'static PathBuf {
    static REF: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    REF.get_or_init(|| {
        let out = scratch("paper-rust");
        let o = Command::new(root().join("scripts/run.sh")).args([SCENARIO, "--out"]).arg(&out).env("SIMBUS_BIN", bin_dir()).current_dir(root()).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
}

#[test]
fn the_papers_law_in_numpy_flies_the_paper_scenario_as_the_rust_controller_does_to_rounding() {
    let rust = paper_reference();
    let out = scratch("paper-numpy");
    // The launcher names the run's designed schedule in SIMBUS_SCHEDULE; the law reads it.
    let o = launch(Path::new(SCENARIO), "python3 examples/python/paper_law.py", &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (r, p) = (simbus_tests::Trajectory::read(rust), simbus_tests::Trajectory::read(&out));
    assert_eq!((r.rows.len(), p.rows.len()), (16_001, 16_001));
    assert_eq!(summary_of(&out).controller.as_deref(), Some("paper-py"));
    // Two implementations of one law, in other orders of floating-point operations: over the
    // 160 s climb they may part by rounding only — here within 1e-7 of each signal's largest
    // magnitude (measured: 1e-9 at worst, in q; the altitude within 3e-8 ft of 100,000).
    for name in [
        "altitude_ft",
        "velocity_fps",
        "alpha_deg",
        "beta_deg",
        "p_dps",
        "q_dps",
        "r_dps",
        "phi_deg",
        "theta_deg",
        "aileron_cmd_deg",
        "elevator_cmd_deg",
        "rudder_cmd_deg",
        "throttle",
        "speed_brake",
        "theta_norm",
        "theta_x_norm",
        "theta_d_norm",
        "e_norm",
        "e_alpha_deg",
        "u_ad_e_deg",
    ] {
        let (a, b) = (r.column(name), p.column(name));
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(worst <= 1e-7 * scale.max(1e-6), "{name}: the numpy law parts from the Rust controller by {worst:e} (largest |{name}| {scale:e})");
    }
}

/// The pid of a run's controller command, from /proc: the process whose command line names
/// `script` and whose environment holds the run folder `out` (its status file is in it).
fn controller_pid(script: &str, out: &Path) -> Option<i32> {
    let out = out.display().to_string();
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: i32 = e.file_name().to_str()?.parse().ok()?;
        let cmd = String::from_utf8_lossy(&std::fs::read(e.path().join("cmdline")).ok()?).replace('\0', " ");
        let env = String::from_utf8_lossy(&std::fs::read(e.path().join("environ")).ok()?).into_owned();
        // The controller itself: not the guard the launcher runs it under, nor a shell.
        (cmd.contains(script) && !cmd.starts_with("/bin/sh") && !cmd.contains(" guard ") && env.contains(&out)).then_some(pid)
    })
}

#[test]
fn a_python_controller_sigkilled_under_the_launcher_is_restarted_warm_and_the_flight_is_unchanged() {
    let (rust, _) = reference();
    let out = scratch("launcher-kill");
    let run = Command::new(root().join("scripts/run.sh"))
        .args([SCENARIO, "--pace", "8", "--controller-cmd", PYTHON, "--out"])
        .arg(&out)
        .env("SIMBUS_BIN", bin_dir())
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let rows = || std::fs::read_to_string(out.join("trajectory.csv")).map(|t| t.lines().count()).unwrap_or(0);
    while rows() < 4_000 {
        assert!(Instant::now() < deadline, "the run did not reach 40 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    let pid = controller_pid("pitch_hold.py", &out).expect("the Python controller's process");
    assert!(Command::new("kill").args(["-KILL", &pid.to_string()]).status().unwrap().success());
    let o = run.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary_of(&out);
    assert_eq!(s.controller_restarts, 1, "{s:?}");
    assert!(trajectory(rust) == trajectory(&out), "the killed and restarted run differs from the uninterrupted one");
}
