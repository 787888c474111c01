//! The third hostile session's classes (issue 21), one test or more each: nothing outside the
//! folders the user named is written or removed; one scenario per run; only regular files are
//! read; a run's bus resources go with its last process whatever language its controller is
//! in; a controller command is a shell command line supervised as a whole; every end says why;
//! the launcher wins the races a hand-started process or a second `run-case` starts. Each was a
//! failure on the main of before; docs/reliability.md lists them.

use simbus_shared::status::RunExit;
use simbus_shared::summary::ControllerEvent;
use simbus_tests::{bin, bin_dir, root, summary_of};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = simbus_tests::scratch("simbus-hostile", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario cut to `duration_s` (its fault is at 30 s), with `extra` TOML after it,
/// written as `dir/<name>.toml`.
fn scenario(dir: &Path, name: &str, duration_s: f64, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/paper-elevator-loss.toml")).unwrap().replace("duration_s = 160.0", &format!("duration_s = {duration_s}"));
    let waypoint_t = |l: &str| l.trim().strip_prefix("{ t_s = ").and_then(|r| r.split(',').next()).and_then(|t| t.parse::<f64>().ok());
    let text: String = text.lines().filter(|l| waypoint_t(l).is_none_or(|t| t <= duration_s)).map(|l| format!("{l}\n")).collect();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text + extra).unwrap();
    path
}

fn simbus<S: AsRef<std::ffi::OsStr>>(args: impl IntoIterator<Item = S>, cwd: &Path) -> Command {
    let mut c = Command::new(bin("simbus"));
    c.args(args).env("SIMBUS_BIN", bin_dir()).current_dir(cwd);
    c
}

/// `simbus run SCENARIO --out OUT --no-pin EXTRA…`, from the workspace's root.
fn run_command(scenario: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = simbus(["run"], &root());
    c.arg(scenario).arg("--out").arg(out).arg("--no-pin").args(extra);
    c
}

fn run(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    run_command(scenario, out, extra).output().unwrap()
}

/// The same, started with its output kept (the brief a test reads): the child and the run's id.
fn launch_kept(scenario: &Path, out: &Path, extra: &[&str]) -> (Child, String) {
    let mut child = run_command(scenario, out, extra).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let run_id = simbus_tests::run_id_once_claimed(&mut child, out);
    (child, run_id)
}

/// The same, started: the child and the run's id once the launcher has marked the folder.
fn launch(scenario: &Path, out: &Path, extra: &[&str]) -> (Child, String) {
    let mut child = run_command(scenario, out, extra).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let run_id = simbus_tests::run_id_once_claimed(&mut child, out);
    (child, run_id)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn code(e: RunExit) -> Option<i32> {
    Some(e.code().into())
}

/// Every file under `dir` with its bytes, sorted: to see that nothing changed.
fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    out.sort();
    out
}

/// Waits until `out/trajectory.csv` has more than `rows` rows.
fn wait_for_rows(out: &Path, rows: usize) {
    let t0 = Instant::now();
    while std::fs::read_to_string(out.join("trajectory.csv")).map_or(0, |t| t.lines().count()) <= rows {
        assert!(t0.elapsed() < Duration::from_secs(60), "the run did not get to {rows} rows");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits for a child, at most `limit`: a child still running then is killed and the test
/// fails (it hung).
fn wait_within(mut child: Child, limit: Duration, what: &str) -> Output {
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

extern "C" {
    fn kill(pid: i32, sig: i32) -> i32;
    fn mkfifo(path: *const std::ffi::c_char, mode: u32) -> i32;
}

/// A Python controller that misbehaves as `$BAD` says (`raise@K`: an exception at tick K,
/// `big@K`: a 20 kB checkpoint from tick K, `exit@K`: exits 0 at tick K without a word,
/// `term@K`: is sent SIGTERM at tick K (the SDK leaves the run), `layout`: a declaration
/// whose layout is not its telemetry's, `hang`: sleeps 100 s in its step at tick 100);
/// otherwise the pitch-hold example.
///
/// Every Python controller of these tests runs on this checkout's SDK (`python/`), as the
/// examples do, never on whatever `simbus` package is installed: an installed one of an older
/// checkout looks for the bus elsewhere and never meets the plant.
fn bad_controller(dir: &Path) -> String {
    let path = dir.join("bad_controller.py");
    std::fs::write(
        &path,
        format!(
            r#"import os, sys
sys.path.insert(0, {examples:?})
sys.path.insert(0, {sdk:?})
import simbus, simbus.bus
from pitch_hold import PitchHold

mode, _, at = os.environ.get("BAD", "").partition("@")
at = int(at or 0)
if mode == "layout":
    info = simbus.bus._info
    def corrupt(run, name, telemetry, tag):
        m = info(run, name, telemetry, tag)
        m.layout ^= 1
        return m
    simbus.bus._info = corrupt

class Bad(PitchHold):
    def step(self, o):
        self.k = o.tick
        if o.tick == at and mode == "raise":
            raise ValueError("boom at tick %d" % o.tick)
        if o.tick == at and mode == "exit":
            os._exit(0)
        if o.tick == at and mode == "term":
            import signal
            os.kill(os.getpid(), signal.SIGTERM)
        if o.tick == 100 and mode == "hang":
            import time
            time.sleep(100)
        return super().step(o)

    def save(self):
        data = super().save()
        return data + b"x" * 20000 if mode == "big" and self.k >= at else data

raise SystemExit(simbus.main(Bad()))
"#,
            examples = root().join("examples/python").display().to_string(),
            sdk = root().join("python").display().to_string()
        ),
    )
    .unwrap();
    format!("python3 {}", path.display())
}

/// The pitch-hold example under another file name (a marker in its processes' command lines),
/// run as the example itself, on this checkout's SDK.
fn pitch_hold_as(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(name);
    let example = root().join("examples/python/pitch_hold.py");
    std::fs::write(&path, format!("import runpy\nrunpy.run_path({:?}, run_name=\"__main__\")\n", example.display().to_string())).unwrap();
    path
}

// ---- 1. Nothing outside the folders the user named -------------------------------------------

/// Was: a plan.json whose case id climbs out of `cases/` (`../../victim`) made `run-case` clear
/// that folder; a scenario named `../escape` put its default run folder outside `runs/`.
#[test]
fn a_case_id_or_a_scenario_name_that_climbs_out_of_its_folder_is_refused_and_nothing_outside_is_touched() {
    let dir = scratch("climb");
    let campaign = simbus_tests::short_campaign(&dir, 1);
    let plan = dir.join("plan");
    let o = simbus(["plan"], &root()).arg(&campaign).arg("--out").arg(&plan).args(["--mode", "in-process"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let victim = dir.join("victim");
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("thesis.tex"), "three years of work").unwrap();
    let plan_json = plan.join("plan.json");
    let text = std::fs::read_to_string(&plan_json).unwrap();
    let id = serde_json::from_str::<serde_json::Value>(&text).unwrap()["cases"][0]["id"].as_str().unwrap().to_owned();
    std::fs::write(&plan_json, text.replace(&format!("\"{id}\""), "\"../../victim\"")).unwrap();
    let before = tree(&victim);
    let o = simbus(["run-case"], &root()).arg(&plan).arg("0").output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("cases[0].id") && e.contains("../../victim") && e.contains("A-Z"), "{e}");
    assert!(tree(&victim) == before, "run-case touched a folder outside its campaign");
    // A scenario whose name leaves runs/: refused before any folder is made.
    let cwd = scratch("climb-cwd");
    let s = scenario(&cwd, "escape", 30.0, "").to_path_buf();
    std::fs::write(&s, std::fs::read_to_string(&s).unwrap().replace("name = \"paper-elevator-loss\"", "name = \"../escape\"")).unwrap();
    let o = simbus(["run"], &cwd).arg(&s).arg("--in-process").output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("`name`") && e.contains("../escape"), "{e}");
    let made: Vec<_> = std::fs::read_dir(&cwd).unwrap().flatten().map(|e| e.file_name()).collect();
    assert_eq!(made, vec![std::ffi::OsString::from("escape.toml")], "the refused run made {made:?}");
    assert!(!dir.parent().unwrap().join("escape").exists());
}

/// Was: `--force` cleared a folder whatever it held: a user's own files, or the scenario file
/// the command was flying.
#[test]
fn force_clears_only_a_runs_own_files_and_never_the_commands_own_scenario() {
    let dir = scratch("force");
    let s = scenario(&dir, "s", 30.0, "");
    // A folder of the user's own.
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    let o = run(&s, &mine, &["--in-process", "--force"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("not a simbus run's") && e.contains("notes.txt"), "{e}");
    assert_eq!(std::fs::read_to_string(mine.join("notes.txt")).unwrap(), "mine");
    // A run's folder with a file of the user's in it.
    let used = dir.join("used");
    assert_eq!(run(&s, &used, &["--in-process"]).status.code(), code(RunExit::Completed));
    std::fs::write(used.join("notes.txt"), "mine").unwrap();
    let before = tree(&used);
    let o = run(&s, &used, &["--in-process", "--force"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("no run writes") && e.contains("notes.txt"), "{e}");
    assert!(tree(&used) == before);
    // The run folder's own copy of its scenario, flown again into the same folder.
    std::fs::remove_file(used.join("notes.txt")).unwrap();
    let own = used.join("scenario.toml");
    let o = run(&own, &used, &["--in-process", "--force"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("an input of this very command"), "{e}");
    assert!(own.is_file());
    // A run's own files alone: cleared, and the run flies.
    assert_eq!(run(&s, &used, &["--in-process", "--force"]).status.code(), code(RunExit::Completed));
}

/// Was: `--viewer save=FILE` wrote over any file without a word, another run's recording.rrd
/// included.
#[test]
fn a_recording_file_is_never_written_over_or_into_another_runs_folder_unless_asked() {
    let dir = scratch("save");
    let s = scenario(&dir, "s", 30.0, "");
    let other = dir.join("other.rrd");
    // A recording's first bytes, as Rerun writes them.
    std::fs::write(&other, "RRF2 someone's recording").unwrap();
    let flag = format!("save={}", other.display());
    let o = run(&s, &dir.join("a"), &["--viewer", &flag]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("exists") && e.contains("--replace-recording"), "{e}");
    assert!(!dir.join("a").exists(), "a refused run made its folder");
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "RRF2 someone's recording");
    let o = run(&s, &dir.join("b"), &["--viewer", &flag, "--replace-recording"]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    assert!(std::fs::metadata(&other).unwrap().len() > 1000, "the asked-for replacement was not written");
    // Was (the thirteenth session): the end-of-run account listed the run folder's recording only.
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains(&format!("{} (", other.display())) && printed.contains(&format!("rerun {}", other.display())), "{printed}");
    // Was (the eleventh session): --replace-recording wrote over another run's trajectory.csv.
    let theirs = dir.join("b").join("trajectory.csv");
    let before = std::fs::read(&theirs).unwrap();
    let o = run(&s, &dir.join("d"), &["--viewer", &format!("save={}", theirs.display()), "--replace-recording"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("is not a Rerun recording") && e.contains("writes over recordings only"), "{e}");
    assert!(std::fs::read(&theirs).unwrap() == before, "another run's trajectory was written over");
    // Into another run's folder, even as a new file.
    let into = format!("save={}", dir.join("b").join("mine.rrd").display());
    let o = run(&s, &dir.join("c"), &["--viewer", &into]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("is the folder of run"), "{e}");
}

// ---- 2. One scenario per run --------------------------------------------------------------------

/// Was: every restarted process re-read the scenario file: edited while the run flew, the rest
/// of the run after a controller crash was flown by the edited file's controller, and the run
/// reported `completed` under its name.
#[test]
fn a_scenario_edited_while_its_run_flies_changes_nothing_even_after_a_controller_restart() {
    let dir = scratch("edited");
    let crash = "[[fault]]\nkind = \"controller-crash\"\nstart_s = 20.0\nrestart = \"warm\"\nrestart_after_s = 0.5\n";
    let original = scenario(&dir, "original", 40.0, crash);
    let text = std::fs::read_to_string(&original).unwrap();
    let reference = dir.join("reference");
    let o = run(&original, &reference, &["--viewer", "none"]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    let edited = scenario(&dir, "edited", 40.0, crash);
    let out = dir.join("run");
    let (child, _) = launch(&edited, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 100);
    // Another controller, another fault, a shorter run: what a restart would read from the file.
    std::fs::write(&edited, text.replace("variant = \"adaptive\"", "variant = \"nominal\"").replace("duration_s = 40", "duration_s = 35").replace("lambda", "lambda_x")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "the edited run");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    let s = summary_of(&out);
    assert_eq!((s.controller_restarts, s.controller.as_deref()), (1, Some("adaptive")), "{s:?}");
    assert_eq!(s.scenario_sha256.as_deref(), Some(simbus_shared::files::sha256_hex(text.as_bytes()).as_str()));
    assert_eq!(std::fs::read_to_string(out.join("scenario.toml")).unwrap(), text);
    assert!(std::fs::read(out.join("trajectory.csv")).unwrap() == std::fs::read(reference.join("trajectory.csv")).unwrap(), "the run flew something else than its scenario as it was");
}

// ---- 3. Every number in range; 4. only regular files ---------------------------------------

/// Was: finite extremes panicked ("cannot convert float seconds to Duration") in four binaries
/// and the Rust SDK; a FIFO as scenario or schedule hung past SIGTERM; /dev/zero was read until
/// memory ran out.
#[test]
fn extreme_durations_and_inputs_that_are_not_regular_files_are_refused_at_once_by_name() {
    let dir = scratch("inputs");
    let s = scenario(&dir, "s", 30.0, "");
    let st = s.to_str().unwrap();
    let fifo = dir.join("fifo");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: mkfifo(3) on a NUL-terminated path.
    assert_eq!(unsafe { mkfifo(c.as_ptr(), 0o600) }, 0);
    let f = fifo.to_str().unwrap();
    let campaign = dir.join("campaign.toml");
    std::fs::write(&campaign, format!("name = \"c\"\nbase = \"{f}\"\ncontrollers = [\"adaptive\"]\n[[parameter]]\nname = \"x\"\nset = \"duration_s\"\nvalues = [30.0]\n")).unwrap();
    let c = campaign.to_str().unwrap();
    let cases: Vec<(&str, Vec<&str>, &str)> = vec![
        ("simbus", vec!["run", st, "--pace", "1e-300"], "--pace"),
        ("simbus", vec!["run", st, "--pace", "1e300"], "--pace"),
        ("simbus", vec!["run", st, "--max-trajectory-gb", "1e300"], "--max-trajectory-gb"),
        ("simbus", vec!["campaign", c, "--pace", "1e-300"], "--pace"),
        ("plant-proc", vec!["run", st, "--run-id", "t-x", "--out", "/tmp/x", "--controller-wait-s", "1e300"], "--controller-wait-s"),
        ("plant-proc", vec!["run", st, "--run-id", "t-x", "--out", "/tmp/x", "--pace", "1e-300"], "--pace"),
        ("controller-proc", vec!["run", "--run-id", "t-x", "--scenario", st, "--plant-timeout-s", "1e300"], "--plant-timeout-s"),
        ("monitor-proc", vec!["--run-id", "t-x", "--out", "/tmp/x", "--idle-timeout-s", "1e300"], "--idle-timeout-s"),
        ("simbus", vec!["run", f], "FIFO"),
        ("simbus", vec!["run", "/dev/zero"], "character device"),
        ("simbus", vec!["run", "/proc/self/status"], "/proc"),
        ("simbus", vec!["run", st, "--schedule", f], "FIFO"),
        ("simbus", vec!["run", st, "--schedule", "/dev/zero"], "character device"),
        ("simbus", vec!["plan", f], "FIFO"),
        ("simbus", vec!["plan", c], "FIFO"),
        ("plant-proc", vec!["run", f, "--run-id", "t-x", "--out", "/tmp/x"], "FIFO"),
        ("controller-proc", vec!["run", "--run-id", "t-x", "--scenario", st, "--schedule", "/dev/zero"], "character device"),
    ];
    for (b, args, word) in cases {
        let child = Command::new(bin(b)).args(&args).current_dir(&dir).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        let o = wait_within(child, Duration::from_secs(10), &format!("{b} {args:?}"));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{b} {args:?}: {e}");
        assert!(e.contains(word) && !e.contains("panicked"), "{b} {args:?}: {e}");
        if word.starts_with('-') {
            assert!(e.contains("at most"), "{b} {args:?}: no range in {e}");
        }
    }
    // Both SDKs' environment: the plant timeout out of range is named, not a panic.
    let rust = Command::new(bin("pitch-hold")).env("SIMBUS_RUN_ID", "t-x").env("SIMBUS_PLANT_TIMEOUT_S", "1e300").output().unwrap();
    let python = Command::new("python3").arg(root().join("examples/python/pitch_hold.py")).env("SIMBUS_RUN_ID", "t-x").env("SIMBUS_PLANT_TIMEOUT_S", "1e300").output().unwrap();
    for (who, o) in [("rust", rust), ("python", python)] {
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{who}: {e}");
        assert!(e.contains("SIMBUS_PLANT_TIMEOUT_S") && e.contains("at most") && !e.contains("panicked"), "{who}: {e}");
    }
}

/// Was: with a second controller of the launcher's own line alive beside it (an intruder), the
/// running controller killed was taken for alive and silent: the run waited and ended "no
/// command", its death never counted.
#[test]
fn a_killed_controller_is_dead_to_the_plant_though_an_intruder_from_its_line_lives() {
    let dir = scratch("killed-beside-intruder");
    let s = scenario(&dir, "s", 60.0, "[bus]\nmax_wait_s = 1.0\n");
    let pid_file = dir.join("first.pid");
    let ph = bin("pitch-hold").display().to_string();
    let line = format!("{ph} & echo $! > {}; sleep 0.5; {ph}; wait", pid_file.display());
    let out = dir.join("run");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
    wait_for_rows(&out, 500);
    let first: i32 = std::fs::read_to_string(&pid_file).unwrap().trim().parse().unwrap();
    assert!(Command::new("kill").args(["-KILL", &first.to_string()]).status().unwrap().success());
    let o = wait_within(child, Duration::from_secs(30), "the run whose controller was killed");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Aborted), "{e}");
    let sm = summary_of(&out);
    let bus = sm.bus.as_ref().expect("the bus account");
    assert_eq!(bus.controller_deaths_seen, 1, "{bus:?}");
    assert!(bus.intruder_commands > 0, "{bus:?}");
    assert!(sm.aborted.as_deref().is_some_and(|a| a.contains("the controller is gone")), "{sm:?}");
}

/// Was: the running controller of a line of two, stopped by SIGTERM while the other lived,
/// ended the run only after the plant's `bus.max_wait_s` ("the controller is gone"), aborted —
/// the launcher learns of a controller's leaving from its line's exit, which the second one
/// held off. Now the leaving controller tells the plant on the bus, in either SDK.
#[test]
fn the_running_controller_of_a_line_of_two_that_leaves_ends_the_run_at_once_in_either_language() {
    let dir = scratch("leaves-beside-intruder");
    let s = scenario(&dir, "s", 60.0, "[bus]\nmax_wait_s = 30.0\n");
    let ph = bin("pitch-hold").display().to_string();
    for (name, controller) in [("rust", ph.clone()), ("python", "python3 examples/python/pitch_hold.py".to_string())] {
        let pid_file = dir.join(format!("{name}.pid"));
        let line = format!("{controller} & echo $! > {}; sleep 2; {ph}; wait", pid_file.display());
        let out = dir.join(name);
        let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
        // Past the second controller's start (2 s, 10 s flown at pace 5).
        wait_for_rows(&out, 1500);
        let first: i32 = std::fs::read_to_string(&pid_file).unwrap().trim().parse().unwrap();
        let t0 = Instant::now();
        assert!(Command::new("kill").args(["-TERM", &first.to_string()]).status().unwrap().success());
        let o = wait_within(child, Duration::from_secs(25), "the run whose controller left");
        let e = stderr(&o);
        assert_eq!(o.status.code(), code(RunExit::ControllerExited), "{name}: {e}");
        assert!(t0.elapsed() < Duration::from_secs(10), "{name}: {:?}, not at once", t0.elapsed());
        let sm = summary_of(&out);
        let end = sm.end.as_ref().unwrap_or_else(|| panic!("{name}: no end in {sm:?}"));
        assert_eq!((end.exit, end.process.as_str()), (RunExit::ControllerExited, "controller"), "{name}: {end:?}");
        assert!(end.reason.contains("left before the run's end") && e.contains("left before the run's end"), "{name}: {end:?} / {e}");
        assert!(sm.bus.as_ref().is_some_and(|b| b.intruder_commands > 0), "{name}: the second controller never answered: {sm:?}");
    }
}

/// Was (the fourteenth session): the controller command's guard stopped by SIGTERM was taken
/// for a crash ("warm restart 1", `controller_restarts: 1`) though its controller left; the
/// line's shell killed outright ended the run as the controller's leaving, not as the line's
/// crash it is.
#[test]
fn a_stopped_guard_is_a_leaving_and_a_killed_shell_is_a_crash_restarted_warm() {
    let dir = scratch("guard-and-shell");
    let s = scenario(&dir, "s", 40.0, "[bus]\nmax_wait_s = 30.0\n");
    let ph = bin("pitch-hold").display().to_string();
    let reference = dir.join("reference");
    let o = run(&s, &reference, &["--viewer", "none", "--controller-cmd", &ph]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    for (name, target) in [("guard", "guard"), ("shell", "/bin/sh")] {
        let out = dir.join(name);
        // `; true` keeps the shell as the controller's parent (a lone command is exec'd).
        let line = format!("{ph}; true # marker-{name}");
        let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
        wait_for_rows(&out, 500);
        // The launcher's and the guard's command lines hold the line too: the process is found
        // by what it runs.
        let is = |c: &str| c.split_whitespace().nth(if target == "guard" { 1 } else { 0 }) == Some(target) && c.contains(&format!("marker-{name}")) && (target != "guard" || c.contains(&run_id));
        let pid = simbus_tests::processes().into_iter().find(|(_, c)| is(c)).unwrap_or_else(|| panic!("no {target}")).0;
        let signal = if name == "guard" { "-TERM" } else { "-KILL" };
        assert!(Command::new("kill").args([signal, &pid.to_string()]).status().unwrap().success());
        let o = wait_within(child, Duration::from_secs(60), name);
        let (e, sm) = (stderr(&o), summary_of(&out));
        if name == "guard" {
            assert_eq!(o.status.code(), code(RunExit::ControllerExited), "{e}");
            assert_eq!(sm.controller_restarts, 0, "{e}");
            assert!(!e.contains("crashed"), "{e}");
        } else {
            assert_eq!(o.status.code(), code(RunExit::Completed), "{e}");
            assert_eq!(sm.controller_restarts, 1, "{e}");
            assert!(std::fs::read(out.join("trajectory.csv")).unwrap() == std::fs::read(reference.join("trajectory.csv")).unwrap(), "a warm restart flies the flight unbroken");
        }
    }
}

/// Was (the fifteenth session): the intruder of a line of two stopped by SIGTERM, then the
/// running controller killed, ended the run as exit 7 — the intruder's leaving, written in the
/// line's one status file, was taken for the running one's; the crash was never restarted. And
/// a Python controller stopped at its start, before its SDK could say so, was restarted as a
/// crash.
#[test]
fn an_intruders_leaving_is_not_the_running_controllers_and_a_stop_before_the_sdk_is_a_leaving() {
    let dir = scratch("intruder-leaves-first");
    let s = scenario(&dir, "s", 40.0, "[bus]\nmax_wait_s = 30.0\n");
    let ph = bin("pitch-hold").display().to_string();
    let reference = dir.join("reference");
    let o = run(&s, &reference, &["--viewer", "none", "--controller-cmd", &ph]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    let (first, second) = (dir.join("first.pid"), dir.join("second.pid"));
    let line = format!("{ph} & echo $! > {}; sleep 2; {ph} & echo $! > {}; wait", first.display(), second.display());
    let out = dir.join("run");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
    wait_for_rows(&out, 1500);
    let pid = |f: &Path| std::fs::read_to_string(f).unwrap().trim().to_owned();
    assert!(Command::new("kill").args(["-TERM", &pid(&second)]).status().unwrap().success());
    std::thread::sleep(Duration::from_millis(500));
    assert!(Command::new("kill").args(["-KILL", &pid(&first)]).status().unwrap().success());
    let o = wait_within(child, Duration::from_secs(60), "the run whose running controller crashed");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{e}");
    assert_eq!(summary_of(&out).controller_restarts, 1, "{e}");
    assert!(std::fs::read(out.join("trajectory.csv")).unwrap() == std::fs::read(reference.join("trajectory.csv")).unwrap(), "the warm restart flew another flight");
    // Was (the sixteenth session): a Rust controller stopped in its first milliseconds said it
    // left, was taken for an intruder's leaving, and was restarted until "crashed 4 times".
    let out = dir.join("rust-at-start");
    let o = run(&s, &out, &["--viewer", "none", "--controller-cmd", &format!("(sleep 0.005; kill -TERM $$) & exec {ph}")]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ControllerExited), "{e}");
    assert_eq!(summary_of(&out).controller_restarts, 0, "{e}");
    // A Python controller stopped within its first moments.
    let out = dir.join("python-at-start");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", "python3 examples/python/pitch_hold.py"]);
    let t0 = Instant::now();
    let pid = loop {
        // The interpreter itself (python3 may be a shim that execs it by its full path): not
        // the launcher, the guard or the shell, whose command lines hold the line too.
        // Of this run: another test of this binary may run the same script at the same time.
        let interpreter = |c: &str| c.contains("examples/python/pitch_hold.py") && !c.contains("--controller-cmd") && !c.contains(" guard ") && !c.starts_with("/bin/sh");
        let of_this_run = |pid: i32| std::fs::read(format!("/proc/{pid}/environ")).is_ok_and(|env| env.split(|b| *b == 0).any(|v| v == format!("SIMBUS_RUN_ID={run_id}").as_bytes()));
        if let Some((p, _)) = simbus_tests::processes().into_iter().find(|(p, c)| interpreter(c) && of_this_run(*p)) {
            break p;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "no python controller of {run_id}");
        std::thread::sleep(Duration::from_millis(5));
    };
    assert!(Command::new("kill").args(["-TERM", &pid.to_string()]).status().unwrap().success());
    let o = wait_within(child, Duration::from_secs(60), "the run whose Python controller was stopped at its start");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ControllerExited), "{e}");
    assert_eq!(summary_of(&out).controller_restarts, 0, "{e}");
}

/// Was (the seventeenth session): a warm restart stopped at its start, the running controller
/// dead, was taken for an intruder's leaving and restarted until "crashed 4 times"; a line whose
/// shell failed (`… & sleep 0.5; exit 3`) had its controller stopped, not killed, so that it
/// left (exit 7) while the launcher counted a restart that never flew; a saved recording's
/// successors (`v.1.rrd`) of a monitor killed twice were not all listed.
#[test]
fn a_restart_stopped_at_its_start_leaves_a_failed_shell_crashes_and_every_saved_recording_is_listed() {
    let dir = scratch("seventeenth");
    let s = scenario(&dir, "s", 40.0, "[bus]\nmax_wait_s = 30.0\n");
    let ph = bin("pitch-hold").display().to_string();
    let flag = dir.join("restarted");
    let pid_file = dir.join("first.pid");
    // The restart stops itself 0.3 s in: within 5 ms (the session's) the plant may not yet have
    // connected to its publisher, and its leaving word is lost (docs/reliability.md, open).
    let line = format!("if [ -e {f} ]; then (sleep 0.3; kill -TERM $$) & exec {ph}; else touch {f}; {ph} & echo $! > {p}; wait; fi", f = flag.display(), p = pid_file.display());
    let out = dir.join("restart-stopped");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
    wait_for_rows(&out, 300);
    let first: i32 = std::fs::read_to_string(&pid_file).unwrap().trim().parse().unwrap();
    // SAFETY: kill(2) on the run's own controller.
    unsafe { kill(first, 9) };
    let o = wait_within(child, Duration::from_secs(60), "the run whose restart was stopped");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ControllerExited), "{e}");
    assert_eq!(summary_of(&out).controller_restarts, 1, "{e}");
    let out = dir.join("failed-shell");
    let o = run(&s, &out, &["--viewer", "none", "--pace", "20", "--controller-cmd", &format!("{ph} & sleep 0.3; exit 3")]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    let sm = summary_of(&out);
    assert!(sm.controller_restarts == 3 && sm.end.as_ref().is_some_and(|x| x.reason.contains("crashed 4 times")), "{sm:?}");
    // A saved recording, its monitor killed twice.
    let saved = dir.join("saved");
    std::fs::create_dir_all(&saved).unwrap();
    let out = dir.join("saved-run");
    let (child, run_id) = launch_kept(&s, &out, &["--pace", "5", "--viewer", &format!("save={}", saved.join("v.rrd").display())]);
    for rows in [300, 900] {
        wait_for_rows(&out, rows);
        unsafe { kill(pid_of("monitor-proc", &run_id), 9) };
    }
    let o = wait_within(child, Duration::from_secs(90), "the saved run");
    let printed = String::from_utf8_lossy(&o.stdout);
    for f in std::fs::read_dir(&saved).unwrap().flatten().filter(|f| f.metadata().is_ok_and(|m| m.len() > 0)) {
        let name = f.path().display().to_string();
        assert_eq!(printed.lines().filter(|l| l.contains(&format!("{name} ("))).count(), 1, "{name} listed once: {printed}");
    }
}

/// A run of `pitch-hold` in a line that ends with `then` (`pitch-hold & …; wait; then`), paced,
/// its controller sent `signal` 300 rows in; the launcher's output once it ends.
fn signalled_in_a_line(s: &Path, out: &Path, then: &str, signal: i32) -> Output {
    let pid_file = out.with_extension("pid");
    let line = format!("{} & echo $! > {}; wait; {then}", bin("pitch-hold").display(), pid_file.display());
    let (child, _) = launch(s, out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
    wait_for_rows(out, 300);
    let pid: i32 = std::fs::read_to_string(&pid_file).unwrap().trim().parse().unwrap();
    // SAFETY: kill(2) on the run's own controller.
    unsafe { kill(pid, signal) };
    wait_within(child, Duration::from_secs(60), "the run whose controller was signalled")
}

/// Was (the eighteenth session): a controller stopped by SIGTERM in a line whose shell then
/// exits 3 (`pitch-hold; exit 3`) ended the run as its leaving, yet the launcher also took the
/// shell's 3 for a crash and started (and counted) a restart after the run had ended. A run
/// refused before its first tick offered its recording's header as a recording to open.
#[test]
fn a_leaving_in_a_line_that_then_fails_ends_the_run_with_no_restart_and_a_flightless_recording_is_not_offered() {
    let dir = scratch("eighteenth");
    let s = scenario(&dir, "s", 40.0, "[bus]\nmax_wait_s = 30.0\n");
    let out = dir.join("left-then-failed");
    let o = signalled_in_a_line(&s, &out, "exit 3", 15);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ControllerExited), "{e}");
    assert!(!e.contains("warm restart"), "no restart after the leaving: {e}");
    assert_eq!(summary_of(&out).controller_restarts, 0, "{e}");
    let log = std::fs::read_to_string(out.join("controller.log")).unwrap();
    assert_eq!(log.matches("stopped by a signal").count(), 1, "one controller ran: {log}");
    // Refused at its start: the monitor wrote a recording's header, and no tick.
    let out = dir.join("refused");
    let o = run(&s, &out, &["--viewer", "save", "--controller-cmd", "cd /nonexistent-folder && true"]);
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "{printed}");
    assert!(!printed.contains("rerun "), "nothing to open: {printed}");
}

/// Was (the nineteenth session): a line whose controller finished the run and whose shell then
/// exited 3 was restarted (a restart started after the run's end, and counted) when the plant
/// had not yet exited; a controller SIGKILLed in a line that then exits 143 was taken for a
/// leaving; a web viewer's address was printed for a port the monitor then could not take.
#[test]
fn a_line_that_fails_after_its_run_is_over_is_not_restarted_a_kill_is_a_crash_whatever_the_shell_says_and_no_address_is_offered_unserved() {
    let dir = scratch("nineteenth");
    let s = scenario(&dir, "s", 40.0, "[bus]\nmax_wait_s = 30.0\n");
    let ph = bin("pitch-hold").display().to_string();
    for k in 0..3 {
        let out = dir.join(format!("finished-then-failed-{k}"));
        let o = run(&s, &out, &["--viewer", "none", "--controller-cmd", &format!("{ph}; exit 3")]);
        let e = stderr(&o);
        assert!(o.status.success(), "{e}");
        assert!(!e.contains("warm restart"), "{e}");
        assert_eq!(summary_of(&out).controller_restarts, 0, "{e}");
    }
    // And (the twenty-third) a line that then exits 6: another protocol is the SDK's word only.
    for (name, then) in [("killed-in-a-143-line", "exit 143"), ("killed-in-a-6-line", "exit 6")] {
        let out = dir.join(name);
        let o = signalled_in_a_line(&s, &out, then, 9);
        let e = stderr(&o);
        assert!(o.status.success(), "{then}: restarted warm and flown to the end: {e}");
        assert_eq!(summary_of(&out).controller_restarts, 1, "{then}: {e}");
    }
    // A port another program holds: the monitor refuses it, and no address is offered.
    let held = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = held.local_addr().unwrap().port();
    let out = dir.join("port-taken");
    let o = run(&s, &out, &["--viewer", &format!("web={port}"), "--controller-cmd", &ph]);
    let printed = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{printed}");
    assert!(!printed.contains("web viewer:"), "{printed}");
}

/// Was (the twentieth session): a recording saved into the bus's folder (beside every run's
/// domain, or inside a live run's, which it then kept from being removed) and a run folder
/// there flew.
#[test]
fn nothing_of_a_users_goes_into_the_buss_folder() {
    let dir = scratch("twentieth");
    let s = scenario(&dir, "s", 40.0, "");
    let root = simbus_shared::files::bus_root();
    let saved = root.join(format!("x-{}.rrd", std::process::id()));
    let o = run(&s, &dir.join("saved"), &["--viewer", &format!("save={}", saved.display()), "--controller-cmd", &bin("pitch-hold").display().to_string()]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains("inside the bus's folder") && !saved.exists(), "{}", stderr(&o));
    let out = root.join(format!("run-{}", std::process::id()));
    let o = run(&s, &out, &["--in-process"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains("inside the bus's folder") && !out.exists(), "{}", stderr(&o));
}

/// Was: a third controller of the launcher's own line failed at its join with iceoryx2's
/// `ExceedsMaxSupportedPublishers`, the run never counting it; now three controllers fit (the
/// running one, a restart or takeover, an intruder) and one past them is refused in words.
#[test]
fn three_controllers_of_one_line_fly_as_one_with_intruders_counted_and_a_fourth_is_refused_in_words() {
    let dir = scratch("four-in-one-line");
    let s = scenario(&dir, "s", 40.0, "");
    let ph = bin("pitch-hold").display().to_string();
    let out = dir.join("run");
    // Paced, so that every controller has joined long before the end.
    let o = run(&s, &out, &["--viewer", "none", "--pace", "20", "--controller-cmd", &format!("{ph} & {ph} & {ph} & {ph}; wait")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let sm = summary_of(&out);
    assert!(sm.completed && sm.controller.as_deref() == Some("pitch-hold"), "{sm:?}");
    let bus = sm.bus.as_ref().expect("the bus account");
    let seconds = bus.controller_events.iter().filter(|e| matches!(e, simbus_shared::summary::ControllerEvent::SecondController { .. })).count();
    assert_eq!(seconds, 2, "{:?}", bus.controller_events);
    let log = std::fs::read_to_string(out.join("controller.log")).unwrap();
    assert_eq!(log.matches("the most processes of this kind it takes at once (3 controllers and a monitor)").count(), 1, "{log}");
}

// ---- 5. Clean-up for every controller; 6. --controller-cmd as a shell line --------------------

/// The pid of the run's process of that program (found by its command line).
fn pid_of(program: &str, run_id: &str) -> i32 {
    simbus_tests::processes().into_iter().find(|(_, c)| c.contains(program) && c.contains(run_id)).unwrap_or_else(|| panic!("no {program} of run {run_id}")).0
}

/// The processes whose command line holds `marker`.
fn with_marker(marker: &str) -> Vec<i32> {
    simbus_tests::processes().into_iter().filter(|(_, cmd)| cmd.contains(marker)).map(|(pid, _)| pid).collect()
}

/// Was: a killed launcher of a Python-controller run sometimes left its ~57 MB of shared memory
/// behind, and a run's iceoryx2 node counter was world-writable (0666).
#[test]
fn twenty_killed_launchers_of_python_controller_runs_leave_nothing_behind_and_a_runs_files_are_owner_only() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("kills");
    let s = scenario(&dir, "s", 60.0, "");
    // A name of its own, so that its processes are told from other tests' by their command line.
    let script = pitch_hold_as(&dir, "pitch_hold_killed.py");
    let python = format!("python3 {}", script.display());
    let piped = format!("{python} | cat");
    for i in 0..20 {
        let out = dir.join(format!("run{i}"));
        let command = if i % 2 == 0 { &python } else { &piped };
        let (mut child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", command]);
        // From the start of the run to well into it.
        std::thread::sleep(Duration::from_millis(100 + 130 * i as u64));
        if i == 10 {
            wait_for_rows(&out, 10);
            let shm: Vec<(String, u32)> = std::fs::read_dir("/dev/shm")
                .unwrap()
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with(&format!("sb{run_id}_")))
                .map(|e| (e.file_name().to_string_lossy().into_owned(), e.metadata().unwrap().permissions().mode() & 0o777))
                .collect();
            assert!(!shm.is_empty() && shm.iter().all(|(_, m)| m & 0o077 == 0), "{shm:?}");
            let domain = std::fs::metadata(simbus_shared::bus::root().join(&run_id)).unwrap().permissions().mode() & 0o777;
            assert_eq!(domain, 0o700);
        }
        child.kill().unwrap();
        let _ = child.wait();
        let t0 = Instant::now();
        while !with_marker(&run_id).is_empty() || !with_marker("pitch_hold_killed").is_empty() || !simbus_shared::bus::run_resources(&run_id).is_empty() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "kill {i}: left behind: processes {:?} {:?}, resources {:?}",
                with_marker(&run_id),
                with_marker("pitch_hold_killed"),
                simbus_shared::bus::run_resources(&run_id)
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// Was: `--controller-cmd` ran as `exec LINE`, so `cd dir && python3 x.py` failed, and the
/// controller of a pipeline was a grandchild outside supervision.
#[test]
fn a_controller_command_is_a_shell_line_and_everything_it_starts_goes_with_it() {
    let dir = scratch("shell-line");
    let s = scenario(&dir, "s", 40.0, "");
    let plain = dir.join("plain");
    let o = run(&s, &plain, &["--viewer", "none", "--controller-cmd", "python3 examples/python/pitch_hold.py"]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    let reference = std::fs::read(plain.join("trajectory.csv")).unwrap();
    let pipeline = format!("python3 examples/python/pitch_hold.py 2>&1 | tee {} >&2", dir.join("copy.log").display());
    for (name, line) in [("cd", "cd examples/python && python3 pitch_hold.py"), ("pipeline", pipeline.as_str()), ("background", "sleep 271828 & python3 examples/python/pitch_hold.py")] {
        let out = dir.join(name);
        let o = run(&s, &out, &["--viewer", "none", "--controller-cmd", line]);
        assert_eq!(o.status.code(), code(RunExit::Completed), "{name}: {}", stderr(&o));
        assert!(std::fs::read(out.join("trajectory.csv")).unwrap() == reference, "{name}: another trajectory");
        assert!(with_marker("sleep 271828").is_empty(), "{name}: a process the command started outlived the run");
    }
    assert!(std::fs::read_to_string(dir.join("copy.log")).unwrap().contains("run over"), "the pipeline's second command saw nothing");
}

// ---- 7. Every end says why --------------------------------------------------------------------

/// Was: a controller's exception, an oversized checkpoint or a refused declaration ended the run
/// as "refused before anything flew" (exit 2) or "the plant died", and summary.json said
/// "stopped by a signal"; a controller that exited left the plant waiting its full deadline; a
/// controller of another protocol was reported as a silent one.
#[test]
fn every_end_of_a_run_has_its_own_exit_and_the_failing_processs_own_reason() {
    let dir = scratch("ends");
    let s = scenario(&dir, "s", 40.0, "[bus]\nmax_wait_s = 30.0\n");
    let bad = bad_controller(&dir);
    for (name, bad_as, exit, process, words, ticks) in [
        ("raise", "raise@100", RunExit::ProcessFailed, "controller", "ValueError: boom at tick 100", 100),
        ("big", "big@50", RunExit::ProcessFailed, "controller", "checkpoint of 20", 50),
        ("term", "term@70", RunExit::ControllerExited, "controller", "left before the run's end", 71),
        // Exit 0 without the SDK's word is a crash: restarted, it does it again, and again.
        ("exit", "exit@70", RunExit::ProcessFailed, "controller", "without its SDK saying how", 70),
        ("layout", "layout", RunExit::Refused, "controller", "its declaration was refused", 0),
    ] {
        let out = dir.join(name);
        let t0 = Instant::now();
        let o = run_command(&s, &out, &["--viewer", "none", "--controller-cmd", &bad]).env("BAD", bad_as).output().unwrap();
        let wall = t0.elapsed();
        let e = stderr(&o);
        assert_eq!(o.status.code(), code(exit), "{name}: {e}");
        // Was (the sixteenth session): an empty trajectory of a run refused at its start called
        // "cut", an empty recording offered to open.
        let printed = String::from_utf8_lossy(&o.stdout);
        assert!(!printed.contains("cut: not ending") && !printed.contains("(0 kB"), "{name}: {printed}");
        // At once: not after the plant's 30 s wait for a controller.
        assert!(wall < Duration::from_secs(15), "{name}: {wall:?}");
        let sm = summary_of(&out);
        let end = sm.end.as_ref().unwrap_or_else(|| panic!("{name}: no end in {sm:?}"));
        assert_eq!((end.exit, end.process.as_str(), sm.ticks), (exit, process, ticks), "{name}: {end:?}");
        assert!(end.reason.contains(words) && e.contains(words), "{name}: {end:?} / {e}");
        // Said as the failing process's end, never as the plant's "stopped by a signal".
        assert!(!sm.completed && !sm.aborted.as_deref().unwrap_or("").contains("waiting for the command"), "{name}: {sm:?}");
        // And what was recorded of it is counted, whoever ended it.
        if ticks > 0 {
            let recording = sm.recording.as_ref().unwrap_or_else(|| panic!("{name}: no recording account in {sm:?}"));
            assert_eq!(recording.rows + recording.lacking, sm.ticks, "{name}: {recording:?}");
        }
    }
    // A controller of another protocol, in Python and in Rust.
    for (name, extra) in [("python", vec!["--controller-cmd", &bad]), ("rust", vec!["--controller", "adaptive"])] {
        let out = dir.join(format!("protocol-{name}"));
        let mut cmd = run_command(&s, &out, &[&["--viewer", "none"][..], &extra].concat());
        cmd.env("SIMBUS_PROTOCOL", "9");
        if name == "rust" {
            // controller-proc takes it as a flag; the launcher passes the environment on.
            cmd.env("SIMBUS_BIN", protocol_nine_bin(&dir));
        }
        let o = cmd.output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), code(RunExit::ProtocolMismatch), "{name}: {e}");
        assert!(e.contains("protocol 9") && e.contains(&format!("protocol {}", simbus_shared::wire::PROTOCOL_VERSION)), "{name}: {e}");
    }
}

/// A folder of the trio's binaries whose controller-proc speaks protocol 9 (a wrapper script
/// passing the hidden flag): a controller of another version.
fn protocol_nine_bin(dir: &Path) -> PathBuf {
    let d = dir.join("bin-protocol-9");
    std::fs::create_dir_all(&d).unwrap();
    for b in ["plant-proc", "monitor-proc", "simbus"] {
        let _ = std::fs::remove_file(d.join(b));
        std::os::unix::fs::symlink(bin(b), d.join(b)).unwrap();
    }
    let wrapper = d.join("controller-proc");
    std::fs::write(&wrapper, format!("#!/bin/sh\nexec {} \"$@\" --protocol-version 9\n", bin("controller-proc").display())).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    d
}

/// A tmpfs of a few megabytes in a test's folder, unmounted when it goes (a test that fails
/// leaves no mount behind).
struct SmallDisk(PathBuf);

impl SmallDisk {
    fn mount(dir: &Path, size: &str) -> Self {
        assert_eq!(unsafe { libc_geteuid() }, 0, "this test mounts a small tmpfs: run it as root (CI does)");
        let path = dir.join("disk");
        std::fs::create_dir_all(&path).unwrap();
        let ok = Command::new("mount").args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"]).arg(&path).status().unwrap();
        assert!(ok.success(), "mount -t tmpfs failed");
        Self(path)
    }

    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    fn free_bytes(&self) -> u64 {
        let df = Command::new("df").args(["--output=avail", "-B1"]).arg(&self.0).output().unwrap();
        String::from_utf8_lossy(&df.stdout).lines().nth(1).unwrap().trim().parse().unwrap()
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

/// Was: a monitor that could not write (a full disk) was restarted over and over, and the run
/// ended "completed" with an incomplete recording, or as "the plant died".
#[test]
fn a_full_disk_ends_the_run_as_a_failure_of_the_process_that_wrote() {
    let dir = scratch("full");
    let s = scenario(&dir, "s", 60.0, "");
    let disk = SmallDisk::mount(&dir, "12m");
    let out = disk.join("run");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 200);
    // The disk fills while the run flies.
    let _ = std::fs::write(disk.join("filler"), vec![0u8; 12 << 20]);
    let o = wait_within(child, Duration::from_secs(60), "the run on a full disk");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("the monitor failed") && e.contains("No space left on device"), "{e}");
    // Was (the eleventh session): the trajectory ended in part of a row.
    assert!(std::fs::read(out.join("trajectory.csv")).unwrap().ends_with(b"\n"), "the trajectory ends in a cut row");
}

/// Was: a recording (`--viewer save=FILE`) on a disk that filled was cut, and the run ended
/// "completed", its files said whole and a live viewer cut; with the run folder on that disk
/// it ended 5 ("no monitor wrote its report"), the full disk named nowhere.
#[test]
fn a_recording_on_a_full_disk_fails_the_monitor_naming_the_file_and_the_disk() {
    let dir = scratch("full-recording");
    let s = scenario(&dir, "s", 40.0, "");
    // 40 s of recording is ~6 MB.
    let disk = SmallDisk::mount(&dir, "2m");
    let file = disk.join("x.rrd");
    let o = simbus(["run"], &root()).arg(&s).arg("--out").arg(dir.join("run")).arg("--viewer").arg(format!("save={}", file.display())).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("the monitor failed") && e.contains("x.rrd") && e.contains("No space left on device"), "{e}");
    let sm = summary_of(&dir.join("run"));
    assert!(!sm.completed && !sm.recording.as_ref().is_some_and(|r| r.live_viewer_cut), "{sm:?}");
    // Was (the eleventh session): the run folder's own recording, whole, was called not whole.
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.lines().any(|l| l.contains("recording.rrd (") && !l.contains("not whole")), "{printed}");
    // And the cut one is listed as such (was, the thirteenth session: not listed at all).
    assert!(printed.lines().any(|l| l.contains("x.rrd (") && l.contains("not whole")), "{printed}");
}

/// Was: a run whose folder filled while the monitor wrote `recording.rrd` ended 5 ("no monitor
/// wrote its report"), the monitor hung at its end on Rerun's file writer (stopped at the failed
/// write, its flush never answered) and its log called the files whole.
#[test]
fn a_run_folder_that_fills_with_its_recording_fails_the_monitor_naming_the_file() {
    let dir = scratch("full-folder-recording");
    let s = scenario(&dir, "s", 160.0, "");
    std::fs::write(&s, std::fs::read_to_string(&s).unwrap().replace("dt_s = 0.01", "dt_s = 0.025")).unwrap();
    // 160 s at 40 Hz: ~7 MB of recording and ~4.4 MB of trajectory.
    let disk = SmallDisk::mount(&dir, "12m");
    let out = disk.join("run");
    let (child, _) = launch(&s, &out, &["--controller-cmd", bin("pitch-hold").to_str().unwrap()]);
    let o = wait_within(child, Duration::from_secs(60), "the run whose folder fills");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("failed") && e.contains("No space left on device") && !e.contains("no monitor wrote its report"), "{e}");
}

/// Was: an in-process run that filled its disk exited 2 ("refused before anything flew") with
/// no summary, its trajectory cut mid-row and the write's failure never said.
#[test]
fn a_full_disk_under_an_in_process_run_ends_it_as_a_failure_with_its_summary() {
    let dir = scratch("full-in-process");
    let s = scenario(&dir, "s", 60.0, "");
    let disk = SmallDisk::mount(&dir, "12m");
    // Left free: a little more than the launcher's estimate of the trajectory (so that it flies),
    // less than the trajectory (~1.4 kB a row against the estimate's 1.2 kB).
    let estimate = 6001 * simbus_shared::trajectory::ROW_BYTES_ESTIMATE;
    std::fs::write(disk.join("filler"), vec![0u8; (disk.free_bytes() - estimate - (200 << 10)) as usize]).unwrap();
    let out = disk.join("run");
    let o = simbus(["run"], &root()).arg(&s).arg("--in-process").arg("--out").arg(&out).output().unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json"));
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("writing the trajectory") && e.contains("No space left on device"), "{e}");
    let sm: simbus_shared::summary::Summary = serde_json::from_str(&summary.expect("the summary, in the room kept for it")).unwrap();
    let end = sm.end.expect("how it ended");
    assert!(end.exit == RunExit::ProcessFailed && end.reason.contains("trajectory.csv") && end.reason.contains("No space left"), "{end:?}");
    assert!(!sm.completed);
    // Was (the eleventh session): the file ended in part of a row, and the account said it held
    // every tick's row.
    let rows = simbus_shared::trajectory_tail::rows(&out.join("trajectory.csv")).expect("whole rows only");
    assert!(rows < 6001, "{rows}");
    // Was (the thirteenth session): no recording account in a failed in-process run's summary.
    let recording = sm.recording.as_ref().expect("the recording account");
    assert_eq!((recording.rows, recording.lacking, sm.ticks), (rows, sm.ticks - rows, 6001), "{recording:?}");
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains(&format!("trajectory.csv ({rows} rows of the 6001 ticks flown)")), "{printed}");
    // Was (the twelfth session): "PROCESS-FAILED: process-failed: the launcher: …".
    assert!(printed.contains("PROCESS-FAILED: the launcher: ") && !printed.contains("PROCESS-FAILED: process-failed"), "{printed}");
}

/// Was (the thirteenth session): `simbus plan` without `--out` listed the cases of a campaign
/// that planning refuses: its cases were never checked.
#[test]
fn a_plan_listed_without_a_folder_checks_every_case_as_planning_does() {
    let dir = scratch("plan-list");
    let crash = "[[fault]]\nkind = \"controller-crash\"\nstart_s = 20.0\nrestart = \"warm\"\nrestart_after_s = 0.5\n";
    let base = scenario(&dir, "base", 40.0, crash);
    let campaign = dir.join("c.toml");
    std::fs::write(&campaign, format!("name = \"c\"\nbase = \"{}\"\ncontrollers = [\"adaptive\"]\n[[parameter]]\nname = \"t\"\nset = \"fault[0].start_s\"\nvalues = [10.0, 12.0]\n", base.display()))
        .unwrap();
    let o = simbus(["plan"], &root()).arg(&campaign).output().unwrap();
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("2 cases"), "{}", stderr(&o));
    let o = simbus(["plan"], &root()).arg(&campaign).args(["--mode", "in-process"]).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("process fault") && e.contains("--mode trio"), "{e}");
    assert!(o.stdout.is_empty(), "listed: {}", String::from_utf8_lossy(&o.stdout));
    // Was (the fourteenth session): `--record` in one process was accepted, and recorded nothing.
    let o = simbus(["plan"], &root()).arg(&campaign).args(["--mode", "in-process", "--record"]).output().unwrap();
    let e = stderr(&o);
    assert!(o.status.code() == Some(2) && e.contains("--record: an in-process case has no monitor"), "{e}");
}

/// Was: an in-process campaign whose disk filled tried every later case (a failure line each),
/// then exited 2 ("refused before anything flew") and left `campaign.csv.tmp` behind.
#[test]
fn a_campaign_whose_disk_fills_stops_at_the_first_case_it_cannot_record_and_keeps_the_finished() {
    let dir = scratch("full-campaign");
    let disk = SmallDisk::mount(&dir, "12m");
    let base = scenario(&disk.0, "base", 40.0, "");
    let campaign = disk.join("c.toml");
    std::fs::write(
        &campaign,
        format!("name = \"c\"\nbase = \"{}\"\ncontrollers = [\"adaptive\"]\n[[parameter]]\nname = \"t\"\nset = \"fault[0].start_s\"\nvalues = [10.0, 12.0, 14.0, 16.0, 18.0, 20.0]\n", base.display()),
    )
    .unwrap();
    // Each case's trajectory is ~5.6 MB: the first fits, the second fills the disk.
    let out = disk.join("out");
    let o = simbus(["campaign"], &root()).arg(&campaign).args(["--mode", "in-process", "--jobs", "1", "--out"]).arg(&out).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("the campaign stopped") && e.contains("No space left on device"), "{e}");
    assert_eq!(e.matches(" failed: ").count(), 1, "one case failed, and the campaign stopped at it: {e}");
    assert!(!out.join("campaign.csv.tmp").exists());
    let finished = std::fs::read_dir(out.join("cases")).unwrap().flatten().filter(|c| c.path().join("case.json").is_file()).count();
    assert!(finished >= 1, "{e}");
}

/// Was (the eleventh session): trio cases whose monitor failed on a full disk mid-flight were
/// printed "done", then listed as missing, the full disk named nowhere; their trajectories
/// ended in part of a row.
#[test]
fn trio_cases_that_fail_on_a_full_disk_are_failed_cases_with_the_reason() {
    let dir = scratch("full-trio-campaign");
    let disk = SmallDisk::mount(&dir, "12m");
    let base = scenario(&disk.0, "base", 40.0, "");
    let campaign = disk.join("c.toml");
    let values = "[15000.0, 15100.0, 15200.0, 15300.0]";
    std::fs::write(&campaign, format!("name = \"c\"\nbase = \"{}\"\ncontrollers = [\"adaptive\"]\n[[parameter]]\nname = \"w\"\nset = \"aircraft.weight_lb\"\nvalues = {values}\n", base.display()))
        .unwrap();
    // Two at once, each recorded: both pass the room check at their start and fill the disk.
    let out = disk.join("out");
    let o = simbus(["campaign"], &root()).arg(&campaign).args(["--jobs", "2", "--record", "--out"]).arg(&out).output().unwrap();
    let e = stderr(&o);
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap_or_else(|_| panic!("no campaign.json: {e}"))).unwrap();
    // A case whose failure could not even be recorded (the disk full by then) stops the
    // campaign and is missing from the table, but it was said to have failed, with why.
    for id in meta["missing"].as_array().unwrap().iter().filter_map(|m| m.as_str()) {
        assert!(e.contains(&format!("case {id} failed: ")) && e.contains("the campaign stopped"), "{id} missing unsaid: {e}");
    }
    let failed = meta["failed"].as_array().unwrap();
    assert!(failed.iter().any(|f| f["error"].as_str().is_some_and(|r| r.contains("process-failed") && r.contains("No space left on device"))), "{failed:?}");
    for f in failed {
        let id = f["case"].as_str().unwrap();
        assert!(!e.contains(&format!("{id} done")), "{id} printed done: {e}");
        let trajectory = out.join("cases").join(id).join("run").join("trajectory.csv");
        if let Ok(bytes) = std::fs::read(&trajectory) {
            assert!(bytes.is_empty() || bytes.ends_with(b"\n"), "{id}: the trajectory ends in a cut row");
        }
    }
}

/// Was (the thirteenth session): a plan whose disk was full ended exit 2, "refused before
/// anything flew", as if its input were wrong.
#[test]
fn a_plan_onto_a_full_disk_is_the_campaigns_failure_not_a_refusal() {
    let dir = scratch("full-plan");
    let disk = SmallDisk::mount(&dir, "2m");
    std::fs::write(disk.join("filler"), vec![0u8; (disk.free_bytes() - (100 << 10)) as usize]).unwrap();
    let out = disk.join("p");
    let o = simbus(["plan"], &root()).arg(root().join("campaigns/paper-elevator-sweep.toml")).arg("--out").arg(&out).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("No space left on device") && e.contains("nothing was flown"), "{e}");
    // A folder never planned keeps nothing of the attempt (was: its campaign.lock).
    assert!(!out.join("plan").exists() && !out.join("schedules").exists() && !out.join("plan.json").exists() && !out.join("campaign.lock").exists());
}

extern "C" {
    #[link_name = "geteuid"]
    fn libc_geteuid() -> u32;
}

/// Was: a plant waiting for its peers ignored SIGTERM until its wait ran out.
#[test]
fn a_plant_waiting_for_its_peers_leaves_on_sigterm_with_its_summary() {
    let dir = scratch("peer-wait");
    let s = scenario(&dir, "s", 30.0, "[bus]\nmax_wait_s = 60.0\n");
    let out = dir.join("run");
    let run_id = simbus_tests::bus_run_id("peer-wait");
    let child = Command::new(bin("plant-proc")).arg("run").arg(&s).args(["--run-id", &run_id, "--out"]).arg(&out).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let t0 = Instant::now();
    // SAFETY: kill(2) on our own child.
    unsafe { kill(child.id() as i32, 15) };
    let o = wait_within(child, Duration::from_secs(5), "the plant after SIGTERM");
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    assert_eq!(o.status.code(), code(RunExit::Aborted), "{}", stderr(&o));
    let sm = summary_of(&out);
    assert!(sm.ticks == 0 && sm.aborted.as_deref().is_some_and(|a| a.contains("waiting for its peers")), "{sm:?}");
}

// ---- 8. Races -----------------------------------------------------------------------------------

/// Was: two `--force` runs into one folder at once could each clear the other's files, leaving a
/// folder of two runs (one's run.json beside the other's summary), both refused halfway.
#[test]
fn two_forced_runs_into_one_folder_at_once_leave_it_one_runs_whole() {
    let dir = scratch("two-forced");
    let s = scenario(&dir, "s", 40.0, "");
    let out = dir.join("run");
    for round in 0..10 {
        let racers: Vec<Child> =
            (0..2).map(|_| simbus(["run"], &root()).arg(&s).arg("--out").arg(&out).args(["--viewer", "none", "--force"]).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()).collect();
        let ends: Vec<Output> = racers.into_iter().map(|c| wait_within(c, Duration::from_secs(60), "a forced run")).collect();
        let mut flown = Vec::new();
        for o in &ends {
            let e = stderr(o);
            match o.status.code() {
                Some(0) => flown.push(e.lines().find_map(|l| l.strip_prefix("run ").and_then(|r| r.split(' ').next())).expect("its run id").to_owned()),
                Some(2) => assert!(e.contains("another simbus is starting or flying a run in it") || e.contains("still flying into it"), "round {round}: refused for another reason: {e}"),
                c => panic!("round {round}: exit {c:?}: {e}"),
            }
        }
        assert!(!flown.is_empty(), "round {round}: neither flew");
        // The folder is the run that flew last, whole: its marker, its summary, its rows.
        let marker = simbus_shared::run_folder::RunMarker::read(&out).unwrap().unwrap();
        assert!(flown.contains(&marker.run_id), "round {round}: the folder is run {} of {flown:?}", marker.run_id);
        let sm = summary_of(&out);
        let rows = std::fs::read_to_string(out.join("trajectory.csv")).unwrap().lines().count() as u64 - 1;
        assert!(sm.completed && sm.ticks == rows, "round {round}: {rows} rows, {sm:?}");
    }
}

/// Was: a controller started by hand while the launcher restarted its own was taken as the
/// restart, and the launcher's restarted controller then refused to join, ending the run (exit
/// 2).
#[test]
fn the_launchers_restart_wins_against_a_controller_started_by_hand_in_the_gap() {
    let dir = scratch("gap");
    let crash = "[[fault]]\nkind = \"controller-crash\"\nstart_s = 20.0\nrestart = \"warm\"\nrestart_after_s = 2.0\n";
    let s = scenario(&dir, "s", 40.0, crash);
    let reference = dir.join("reference");
    assert_eq!(run(&s, &reference, &["--viewer", "none"]).status.code(), code(RunExit::Completed));
    let out = dir.join("run");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none"]);
    let status = out.join("status/controller.json");
    let t0 = Instant::now();
    while !std::fs::read_to_string(&status).is_ok_and(|t| t.contains("scheduled-crash")) {
        assert!(t0.elapsed() < Duration::from_secs(30), "no scheduled crash");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(200));
    // As the launcher would start it (a restart: the crash is behind it), but by hand, untagged.
    let hand = Command::new(bin("controller-proc"))
        .args(["run", "--restarted", "--run-id", &run_id, "--scenario"])
        .arg(&s)
        .arg("--schedule")
        .arg(out.join("schedule.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = wait_within(child, Duration::from_secs(60), "the run");
    let h = wait_within(hand, Duration::from_secs(30), "the hand-started controller");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}\nthe hand one: {}", stderr(&o), stderr(&h));
    let sm = summary_of(&out);
    let b = simbus_tests::bus(&sm);
    assert_eq!(sm.controller_restarts, 1, "{b:?}");
    assert!(b.intruder_commands > 0 && b.controller_events.iter().filter(|e| matches!(e, ControllerEvent::SecondController { .. })).count() == 1, "{b:?}\nthe hand-started controller: {}", stderr(&h));
    assert!(std::fs::read(out.join("trajectory.csv")).unwrap() == std::fs::read(reference.join("trajectory.csv")).unwrap(), "the hand-started controller flew part of the run");
}

/// Was: two `run-case` of one index left the loser's failure.json beside the winner's
/// case.json; a finished case whose trajectory was deleted still counted as finished; `clean-bus`
/// removed a live run's resources, and `--prefix ""` every run's.
#[test]
fn a_case_is_flown_by_one_process_a_finished_case_without_its_files_is_flown_again_and_clean_bus_spares_live_runs() {
    let dir = scratch("cases");
    let campaign = simbus_tests::short_campaign(&dir, 2);
    let plan = dir.join("plan");
    let o = simbus(["plan"], &root()).arg(&campaign).arg("--out").arg(&plan).args(["--mode", "in-process"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let id = serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(plan.join("plan.json")).unwrap()).unwrap()["cases"][0]["id"].as_str().unwrap().to_owned();
    let case = plan.join("cases").join(&id);
    // Another process holds the case: nothing is done, nothing written into its folder.
    std::fs::create_dir_all(plan.join("claims")).unwrap();
    let lock = std::fs::File::create(plan.join("claims").join(format!("{id}.lock"))).unwrap();
    let held = Command::new("flock").arg("-x").arg(plan.join("claims").join(format!("{id}.lock"))).args(["sleep", "3"]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let o = simbus(["run-case"], &root()).arg(&plan).arg("0").output().unwrap();
    assert_eq!(o.status.code(), Some(75), "{}", stderr(&o));
    assert!(!case.exists(), "the loser of the claim wrote into the case's folder");
    drop(lock);
    let _ = wait_within(held, Duration::from_secs(10), "flock");
    // Two at once: one flies it, the other finds it taken or finished; one record, no failure.
    let racers: Vec<Child> = (0..2).map(|_| simbus(["run-case"], &root()).arg(&plan).arg("0").stderr(Stdio::piped()).spawn().unwrap()).collect();
    let codes: Vec<Option<i32>> = racers.into_iter().map(|c| wait_within(c, Duration::from_secs(60), "run-case").status.code()).collect();
    assert!(codes.iter().all(|c| matches!(c, Some(0) | Some(75))) && codes.contains(&Some(0)), "{codes:?}");
    assert!(case.join("case.json").is_file() && !case.join("failure.json").exists());
    // Its trajectory deleted: flown again, the old folder kept aside.
    std::fs::remove_file(case.join("run/trajectory.csv")).unwrap();
    let o = simbus(["run-case"], &root()).arg(&plan).arg("0").output().unwrap();
    let e = stderr(&o);
    assert!(o.status.success() && e.contains("run/trajectory.csv missing or cut"), "{e}");
    assert!(case.join("run/trajectory.csv").is_file() && plan.join("cases").join(format!("{id}.incomplete")).join("case.json").is_file());
    // Emptied, or cut mid-row, the campaign's resume flies it again too (it counted it finished);
    // so does a summary emptied or cut.
    for (k, file, cut) in [(2, "trajectory.csv", 0u64), (3, "trajectory.csv", 1000), (4, "summary.json", 0), (5, "summary.json", 100)] {
        let t = case.join("run").join(file);
        std::fs::OpenOptions::new().write(true).open(&t).unwrap().set_len(cut).unwrap();
        let o = simbus(["campaign"], &root()).arg(&campaign).arg("--out").arg(&plan).args(["--mode", "in-process"]).output().unwrap();
        let e = stderr(&o);
        assert!(o.status.success() && e.contains(&format!("run/{file} (")) && e.contains("missing or cut"), "{e}");
        assert!(plan.join("cases").join(format!("{id}.incomplete.{k}")).join("case.json").is_file(), "{e}");
        let table = std::fs::read_to_string(plan.join("campaign.csv")).unwrap();
        assert!(table.lines().any(|l| l.starts_with(&format!("{id},"))), "{table}");
    }
    // clean-bus: a live run is refused, so is an empty prefix.
    let s = scenario(&dir, "s", 30.0, "");
    let out = dir.join("live");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5"]);
    wait_for_rows(&out, 20);
    let o = simbus(["clean-bus", &run_id], &root()).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is live"), "{}", stderr(&o));
    let o = simbus(["clean-bus", "--prefix", ""], &root()).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!simbus_shared::bus::run_resources(&run_id).is_empty());
    let o = wait_within(child, Duration::from_secs(60), "the live run");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
}

// ---- The second hostile session (on the first fixes) -----------------------------------------

/// Was: a `cases/` folder that is a link led `run-case` to delete files outside its campaign;
/// `gather` wrote its report through a linked REPORT.md and figures; a FIFO in `plan/` hung
/// `run-case` past SIGTERM; `campaign --out` into a folder of the user's wrote over its files.
#[test]
fn links_fifos_and_foreign_folders_inside_a_campaign_lead_nothing_outside_it() {
    let dir = scratch("campaign-links");
    let campaign = simbus_tests::short_campaign(&dir, 1);
    let plan_into = |out: &Path| simbus(["plan"], &root()).arg(&campaign).arg("--out").arg(out).args(["--mode", "in-process"]).output().unwrap();
    let plan = dir.join("plan");
    assert!(plan_into(&plan).status.success());
    // cases/ a link to a folder of the user's.
    let victim = dir.join("victim");
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("mine.txt"), "mine").unwrap();
    let before = tree(&victim);
    std::os::unix::fs::symlink(&victim, plan.join("cases")).unwrap();
    let o = simbus(["run-case"], &root()).arg(&plan).arg("0").output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("symbolic link"), "{e}");
    assert!(tree(&victim) == before, "run-case wrote through the link");
    std::fs::remove_file(plan.join("cases")).unwrap();
    // The report through links: the links are replaced, their targets untouched.
    assert!(simbus(["run-case"], &root()).arg(&plan).arg("0").output().unwrap().status.success());
    std::os::unix::fs::symlink(victim.join("mine.txt"), plan.join("REPORT.md")).unwrap();
    let o = simbus(["gather"], &root()).arg(&plan).output().unwrap();
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    assert!(tree(&victim) == before, "gather wrote through a link");
    assert!(!plan.join("REPORT.md").symlink_metadata().unwrap().file_type().is_symlink());
    // A FIFO for a case's planned scenario: refused at once by name.
    let planned = std::fs::read_dir(plan.join("plan")).unwrap().flatten().next().unwrap().path();
    let fifo_plan = dir.join("fifo-plan");
    assert!(plan_into(&fifo_plan).status.success());
    let planned = fifo_plan.join("plan").join(planned.file_name().unwrap());
    std::fs::remove_file(&planned).unwrap();
    let c = std::ffi::CString::new(planned.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: mkfifo(3) on a NUL-terminated path.
    assert_eq!(unsafe { mkfifo(c.as_ptr(), 0o600) }, 0);
    let index = if planned.file_name().unwrap().to_string_lossy().starts_with("nominal") { "0" } else { "1" };
    let child = simbus(["run-case"], &root()).arg(&fifo_plan).arg(index).stderr(Stdio::piped()).spawn().unwrap();
    let o = wait_within(child, Duration::from_secs(10), "run-case of a FIFO");
    assert!(stderr(&o).contains("FIFO"), "{}", stderr(&o));
    // A folder of the user's own as a campaign's --out: refused, nothing written.
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("REPORT.md"), "my report").unwrap();
    let o = plan_into(&mine);
    assert!(!o.status.success() && stderr(&o).contains("not a campaign folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(&mine).unwrap().count(), 1);
    // Two cases of one id in a hand-edited plan: refused.
    let text = std::fs::read_to_string(plan.join("plan.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let (a, b) = (v["cases"][0]["id"].as_str().unwrap(), v["cases"][1]["id"].as_str().unwrap());
    std::fs::write(plan.join("plan.json"), text.replace(&format!("\"{b}\""), &format!("\"{a}\""))).unwrap();
    let o = simbus(["run-case"], &root()).arg(&plan).arg("1").output().unwrap();
    assert!(o.status.code() == Some(2) && stderr(&o).contains("is also"), "{}", stderr(&o));
}

/// Was: `--viewer save=` into the run's own folder interleaved the recording with its
/// trajectory and reported success; two runs given one file both wrote it; editing the run
/// folder's own scenario copy mid-run was flown by the restarted controller.
#[test]
fn a_run_never_flies_or_records_into_what_it_has_already_written() {
    let dir = scratch("own-files");
    let s = scenario(&dir, "s", 30.0, "");
    let out = dir.join("own");
    let into = format!("save={}", out.join("trajectory.csv").display());
    let o = run(&s, &out, &["--viewer", &into, "--replace-recording"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{e}");
    assert!(e.contains("the run's own folder") && !out.exists(), "{e}");
    // Two runs, one file: at most one writes it.
    let shared = format!("save={}", dir.join("shared.rrd").display());
    let runs: Vec<Child> = (0..2).map(|i| run_command(&s, &dir.join(format!("both{i}")), &["--viewer", &shared]).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()).collect();
    let codes: Vec<Option<i32>> = runs.into_iter().map(|c| wait_within(c, Duration::from_secs(60), "a run").status.code()).collect();
    assert_eq!(codes.iter().filter(|c| **c == code(RunExit::Completed)).count(), 1, "{codes:?}");
    // The run folder's copy edited while the run flies: the restarted controller refuses it.
    let crash = "[[fault]]\nkind = \"controller-crash\"\nstart_s = 10.0\nrestart = \"warm\"\nrestart_after_s = 1.0\n";
    let s = scenario(&dir, "crash", 30.0, crash);
    let out = dir.join("edited");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 50);
    let copy = out.join("scenario.toml");
    std::fs::write(&copy, std::fs::read_to_string(&copy).unwrap().replace("variant = \"adaptive\"", "variant = \"nominal\"")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "the edited run");
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{e}");
    assert!(e.contains("changed since the run began"), "{e}");
    assert_eq!(summary_of(&out).ticks, 1000, "the run stopped at the crash, where the edited copy would have been flown");
}

/// Was: a pipeline's controller that crashed was reported as a clean exit (the shell's status is
/// its last command's); `cd dir && …` failed with a relative --out (the status and schedule
/// paths were relative); a Python controller hung in its own code left the run's shared memory
/// behind and the run ended 20 s after the plant.
#[test]
fn a_controller_command_crashing_inside_a_pipeline_or_hanging_is_supervised_as_any_other() {
    let dir = scratch("pipeline");
    let s = scenario(&dir, "s", 30.0, "[bus]\non_controller_silent = \"abort\"\nmax_wait_s = 3.0\ncontroller_deadline_s = 0.5\n");
    let plain = dir.join("plain");
    assert_eq!(run(&s, &plain, &["--viewer", "none", "--controller-cmd", "python3 examples/python/pitch_hold.py"]).status.code(), code(RunExit::Completed));
    let script = pitch_hold_as(&dir, "pitch_hold_piped.py");
    let out = dir.join("piped");
    let line = format!("python3 {} | cat", script.display());
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "5", "--controller-cmd", &line]);
    wait_for_rows(&out, 300);
    let pid = with_marker("pitch_hold_piped").into_iter().find(|&p| std::fs::read_to_string(format!("/proc/{p}/comm")).is_ok_and(|c| c.starts_with("python"))).expect("the piped controller");
    // SAFETY: kill(2) on the test's own controller process.
    unsafe { kill(pid, 9) };
    let o = wait_within(child, Duration::from_secs(60), "the piped run");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    assert_eq!(summary_of(&out).controller_restarts, 1);
    assert!(std::fs::read(out.join("trajectory.csv")).unwrap() == std::fs::read(plain.join("trajectory.csv")).unwrap(), "the warm restart changed the flight");
    // `cd` first, with the default (relative) run folder.
    let cwd = scratch("pipeline-cwd");
    let o = simbus(["run"], &cwd).arg(&s).args(["--viewer", "none", "--controller-cmd", &format!("cd {} && python3 pitch_hold.py", root().join("examples/python").display())]).output().unwrap();
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    // Hung in its own code under `abort`: the run ends within seconds of the abort, and leaves
    // nothing on the bus.
    let out = dir.join("hung");
    let t0 = Instant::now();
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--controller-cmd", &format!("BAD=hang {}", bad_controller(&dir))]);
    let o = wait_within(child, Duration::from_secs(60), "the hung run");
    assert_eq!(o.status.code(), code(RunExit::Aborted), "{}", stderr(&o));
    assert!(t0.elapsed() < Duration::from_secs(15), "{:?}", t0.elapsed());
    let t0 = Instant::now();
    while !simbus_shared::bus::run_resources(&run_id).is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(5), "left on the bus: {:?}", simbus_shared::bus::run_resources(&run_id));
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Was: `--jobs` had no bound (a million worker threads after the cases were done, Ctrl-C
/// ignored); a plant stopped by SIGTERM left one row more than the ticks it flew.
#[test]
fn jobs_are_bounded_and_a_stopped_plant_leaves_exactly_the_rows_it_flew() {
    let dir = scratch("bounds-2");
    let campaign = simbus_tests::short_campaign(&dir, 1);
    let o = simbus(["campaign"], &root()).arg(&campaign).arg("--out").arg(dir.join("c")).args(["--jobs", "1000000"]).output().unwrap();
    assert!(o.status.code() == Some(2) && stderr(&o).contains("--jobs"), "{}", stderr(&o));
    let s = scenario(&dir, "s", 60.0, "");
    for i in 0..3 {
        let out = dir.join(format!("stopped{i}"));
        let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
        wait_for_rows(&out, 500 + 200 * i);
        let plant = pid_of("plant-proc", &run_id);
        // SAFETY: kill(2) on the run's plant.
        unsafe { kill(plant, 15) };
        let o = wait_within(child, Duration::from_secs(30), "the stopped run");
        assert_eq!(o.status.code(), code(RunExit::Aborted), "{}", stderr(&o));
        let sm = summary_of(&out);
        let rows = std::fs::read_to_string(out.join("trajectory.csv")).unwrap().lines().count() as u64 - 1;
        assert_eq!(rows, sm.ticks, "{sm:?}");
    }
}

// ---- The third hostile session -----------------------------------------------------------------

/// Was: `--force` cleared the folder of a run still flying into it, and the folder then held two
/// runs' files (the first run's summary over the second's trajectory); a `--viewer save=` FIFO
/// blocked the monitor's open while the plant flew unrecorded; `gather` wrote its lock file into
/// any folder before finding it was no campaign's.
#[test]
fn force_never_clears_a_flying_run_a_fifo_is_no_recording_and_gather_writes_nothing_into_a_foreign_folder() {
    let dir = scratch("third");
    let s = scenario(&dir, "s", 30.0, "");
    let out = dir.join("live");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5"]);
    wait_for_rows(&out, 20);
    let o = run(&s, &out, &["--viewer", "none", "--force"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("run {run_id} is still flying")), "{}", stderr(&o));
    let o = wait_within(child, Duration::from_secs(60), "the live run");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    assert_eq!(simbus_shared::run_folder::RunMarker::read(&out).unwrap().unwrap().run_id, run_id);
    assert_eq!(summary_of(&out).ticks, 3001);

    let fifo = dir.join("f.rrd");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo(3) on a path of the test's own folder.
    assert_eq!(unsafe { mkfifo(c.as_ptr(), 0o600) }, 0);
    let t0 = Instant::now();
    let o = run(&s, &dir.join("fifo"), &["--viewer", &format!("save={}", fifo.display()), "--replace-recording"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a regular file") && t0.elapsed() < Duration::from_secs(10), "{}", stderr(&o));

    let foreign = dir.join("mine");
    std::fs::create_dir_all(&foreign).unwrap();
    let o = simbus(["gather"], &root()).arg(&foreign).output().unwrap();
    assert!(!o.status.success());
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 0, "gather wrote into a folder that is no campaign's");
}

// ---- The fourth hostile session ----------------------------------------------------------------

/// Was: a launcher stopped by SIGTERM or killed left a summary one tick ahead of its recording
/// (the monitor stopped before the plant's last tick reached it) and with no account of the
/// recording; a plant killed outright left no summary at all; a controller command that crashed
/// before joining, restarted three times, read `controller_restarts: 0`.
#[test]
fn every_end_leaves_a_summary_whose_ticks_are_the_rows_recorded_and_whose_restarts_are_the_launchers() {
    let dir = scratch("fourth");
    let s = scenario(&dir, "s", 60.0, "");
    for (name, signal) in [("launcher-term", 15), ("launcher-kill", 9), ("plant-kill", 9)] {
        let out = dir.join(name);
        let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5"]);
        wait_for_rows(&out, 300);
        let target = if name.starts_with("plant") { pid_of("plant-proc", &run_id) } else { child.id() as i32 };
        // SAFETY: kill(2) on the run's own launcher or plant.
        unsafe { kill(target, signal) };
        let o = wait_within(child, Duration::from_secs(30), name);
        let t0 = Instant::now();
        // A killed launcher's processes end on their own (the parent-death signal).
        while !with_marker(&run_id).is_empty() {
            assert!(t0.elapsed() < Duration::from_secs(20), "{name}: processes left {:?}", with_marker(&run_id));
            std::thread::sleep(Duration::from_millis(50));
        }
        let sm = summary_of(&out);
        let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        let rows = text.lines().count() as u64 - 1;
        assert_eq!(sm.ticks, rows, "{name}: {sm:?}");
        assert!(!sm.completed && sm.aborted.is_some(), "{name}: {sm:?}");
        match name {
            "launcher-term" => {
                assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
                // As one process says of a run it was stopped in (was: `aborted` with no `end`).
                let end = sm.end.as_ref().unwrap();
                assert_eq!((end.exit, end.process.as_str()), (RunExit::Interrupted, "launcher"), "{end:?}");
                assert_eq!(sm.recording.as_ref().map(|r| (r.rows, r.lacking)), Some((rows, 0)), "{sm:?}");
            }
            "plant-kill" => {
                assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
                let end = sm.end.as_ref().unwrap();
                assert_eq!((end.exit, end.process.as_str()), (RunExit::ProcessFailed, "plant"), "{end:?}");
                // Was (the fourteenth session): no recording account.
                assert_eq!(sm.recording.as_ref().map(|r| (r.rows, r.lacking, r.defect.is_none())), Some((rows, 0, true)), "{sm:?}");
                // Its statistics are the recording's: the largest |α| of its rows, to the bit.
                let alpha = text.lines().skip(1).map(|l| l.split(',').nth(8).unwrap().parse::<f64>().unwrap().abs()).fold(0.0, f64::max);
                assert_eq!(sm.max_abs_deg.alpha.to_bits(), alpha.to_bits(), "{sm:?}");
            }
            _ => {}
        }
    }
    let out = dir.join("crash-before-join");
    let o = run(&s, &out, &["--viewer", "none", "--controller-cmd", "exit 3", "--max-restarts", "3"]);
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    let sm = summary_of(&out);
    assert_eq!((sm.ticks, sm.controller_restarts), (0, 3), "{sm:?}");
    assert!(sm.end.as_ref().unwrap().reason.contains("crashed 4 times"), "{sm:?}");
}

/// Was (the fifteenth session): a plant killed after a controller's warm restart left a summary
/// with `controller_restarts: 0`; a monitor killed and rejoined left its cut `recording.rrd`
/// called whole and its successor's `recording.1.rrd` unlisted.
#[test]
fn a_killed_plants_summary_counts_the_launchers_restarts_and_a_rejoined_monitors_recordings_are_listed_as_they_are() {
    let dir = scratch("fifteenth");
    let s = scenario(&dir, "s", 60.0, "");
    let out = dir.join("restarted");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "5"]);
    wait_for_rows(&out, 300);
    // SAFETY: kill(2) on the run's own controller, then its plant.
    unsafe { kill(pid_of("controller-proc", &run_id), 9) };
    wait_for_rows(&out, 900);
    unsafe { kill(pid_of("plant-proc", &run_id), 9) };
    let o = wait_within(child, Duration::from_secs(30), "the killed plant's run");
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    assert_eq!(summary_of(&out).controller_restarts, 1, "{}", stderr(&o));
    let short = scenario(&dir, "short", 40.0, "");
    let out = dir.join("rejoined");
    // Recording (the default sink), its brief read: launched by hand, its output kept.
    let (child, run_id) = launch_kept(&short, &out, &["--pace", "5"]);
    wait_for_rows(&out, 300);
    unsafe { kill(pid_of("monitor-proc", &run_id), 9) };
    let o = wait_within(child, Duration::from_secs(60), "the rejoined monitor's run");
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.lines().any(|l| l.contains("recording.rrd (") && l.contains("not whole")), "{printed}");
    assert!(printed.lines().any(|l| l.contains("recording.1.rrd (") && !l.contains("not whole")), "{printed}");
}

/// Was: `bus.controller_deadline_s = 5e-324` was accepted (every other duration starts at a
/// millisecond); `--viewer none` beside `--viewer save=FILE` was accepted (and recorded
/// nothing); a second `simbus plan` racing the first into one folder said "not a campaign
/// folder" of the folder the first was planning into.
#[test]
fn a_denormal_deadline_none_beside_a_sink_and_a_second_planner_are_each_refused_for_what_they_are() {
    let dir = scratch("fourth-inputs");
    let s = scenario(&dir, "s", 40.0, "[bus]\ncontroller_deadline_s = 5e-324\n");
    let o = run(&s, &dir.join("deadline"), &["--viewer", "none"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains("bus.controller_deadline_s") && stderr(&o).contains("0.001 to 60"), "{}", stderr(&o));
    let s = scenario(&dir, "ok", 40.0, "");
    let o = run(&s, &dir.join("none-and-save"), &["--viewer", "none", "--viewer", "save=x.rrd"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains("--viewer none") && stderr(&o).contains("save=x.rrd"), "{}", stderr(&o));
    assert!(!dir.join("none-and-save").exists(), "nothing flew");
    // Gains where the law overflows to a NaN command within seconds are refused by range.
    for (line, key) in [("gamma_x = 1e4\n", "controller.gamma_x"), ("theta_max = 1e-6\n", "controller.theta_max")] {
        let g = scenario(&dir, "gains", 40.0, "");
        std::fs::write(&g, std::fs::read_to_string(&g).unwrap().replacen("[controller]\n", &format!("[controller]\n{line}"), 1)).unwrap();
        let o = run(&g, &dir.join("gains"), &["--viewer", "none"]);
        assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
        assert!(stderr(&o).contains(key), "{}", stderr(&o));
    }
    // A recording never goes over the run's own scenario, --replace-recording or not.
    let before = std::fs::read(&s).unwrap();
    let o = run(&s, &dir.join("over-input"), &["--viewer", &format!("save={}", s.display()), "--replace-recording"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(stderr(&o).contains("an input of this run"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&s).unwrap(), before);
    // The first planner holds the folder's lock and has written a file, not yet its plan.
    let folder = dir.join("racing");
    std::fs::create_dir_all(folder.join("plan")).unwrap();
    let mut first = Command::new("flock").arg(folder.join("campaign.lock")).args(["sleep", "30"]).spawn().unwrap();
    let t0 = Instant::now();
    while !folder.join("campaign.lock").exists() {
        assert!(t0.elapsed() < Duration::from_secs(5));
        std::thread::sleep(Duration::from_millis(10));
    }
    let campaign = simbus_tests::short_campaign(&dir, 1);
    let o = simbus(["plan"], &root()).arg(&campaign).arg("--out").arg(&folder).output().unwrap();
    let _ = first.kill();
    let _ = first.wait();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another simbus campaign is running on this folder"), "{}", stderr(&o));
}

/// Was (the fourth session): a FIFO planted as a live run's `trajectory.csv` hung the launcher in
/// its `open()` past SIGTERM; a launcher whose stderr was closed (`| head -1`) panicked mid-run;
/// a monitor stopped by SIGTERM was not restarted and the rest flew unrecorded; a recording
/// deleted mid-run was reported complete; a controller whose restart could not start was
/// reported as refused before anything flew.
#[test]
fn planted_fifos_closed_pipes_stopped_monitors_lost_recordings_and_failed_restarts_each_end_as_what_they_are() {
    let dir = scratch("fourth-ends");
    let s = scenario(&dir, "s", 40.0, "");

    let out = dir.join("fifo");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 100);
    std::fs::rename(out.join("trajectory.csv"), dir.join("moved.csv")).unwrap();
    let c = std::ffi::CString::new(out.join("trajectory.csv").to_str().unwrap()).unwrap();
    // SAFETY: mkfifo(3) on a path of the test's own folder.
    assert_eq!(unsafe { mkfifo(c.as_ptr(), 0o600) }, 0);
    let o = wait_within(child, Duration::from_secs(60), "a run whose trajectory became a FIFO");
    // The monitor sees it first (exit 4); were it to pass, the launcher's own look refuses it.
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    assert!(stderr(&o).contains("another file at the run's end"), "{}", stderr(&o));

    // Its stderr read for one line, then closed: the run flies on to its end.
    let out = dir.join("closed-stderr");
    let mut child = run_command(&s, &out, &["--viewer", "none", "--pace", "10"]).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let mut first = [0u8; 16];
    std::io::Read::read_exact(child.stderr.as_mut().unwrap(), &mut first).unwrap();
    drop(child.stderr.take());
    let o = wait_within(child, Duration::from_secs(60), "a run whose stderr closed");
    assert_eq!(o.status.code(), code(RunExit::Completed));
    assert!(summary_of(&out).completed);

    // The monitor stopped by SIGTERM 2 s in: restarted, a few ticks lacking, not the rest.
    let out = dir.join("monitor-term");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 200);
    let monitor = pid_of("monitor-proc", &run_id);
    // SAFETY: kill(2) on the run's monitor.
    unsafe { kill(monitor, 15) };
    let o = wait_within(child, Duration::from_secs(60), "a run whose monitor was stopped");
    let r = summary_of(&out).recording.unwrap();
    assert!(o.status.code() == code(RunExit::RecordingIncomplete) || o.status.code() == code(RunExit::Completed), "{}", stderr(&o));
    assert!(r.lacking < 100 && r.rows + r.lacking == 4001, "{r:?}: the monitor was restarted");

    // The recording deleted while the run flies.
    let out = dir.join("rrd-gone");
    let (child, _) = launch(&s, &out, &["--pace", "10"]);
    wait_for_rows(&out, 100);
    std::fs::remove_file(out.join("recording.rrd")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose recording was deleted");
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    assert!(stderr(&o).contains("recording.rrd: gone"), "{}", stderr(&o));

    // A controller whose restart cannot start: its binary gone from the folder the run uses.
    let bins = dir.join("bin");
    std::fs::create_dir_all(&bins).unwrap();
    for b in ["simbus", "plant-proc", "controller-proc", "monitor-proc"] {
        std::fs::copy(bin_dir().join(b), bins.join(b)).unwrap();
    }
    let crash = scenario(&dir, "crash", 40.0, "\n[[fault]]\nkind = \"controller-crash\"\nstart_s = 4.0\nrestart = \"warm\"\nrestart_after_s = 0.5\n");
    let out = dir.join("restart-fails");
    let child = run_command(&crash, &out, &["--viewer", "none", "--pace", "10"]).env("SIMBUS_BIN", &bins).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    wait_for_rows(&out, 100);
    std::fs::remove_file(bins.join("controller-proc")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose controller could not restart");
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    let end = summary_of(&out).end.unwrap();
    assert!(end.process == "controller" && end.reason.contains("its restart could not start"), "{end:?}");
}

/// Was: only a recording's size was compared, so a trajectory swapped for a copy of the same
/// rows, or cut to nothing and written on (a sparse file of the same length), passed as the run's.
/// Now the monitor hashes what it writes and refuses at the end a file that is not it: the
/// monitor failed (exit 4), with its reason.
#[test]
fn a_recording_swapped_for_its_copy_or_cut_and_written_on_mid_run_is_not_taken_for_the_runs() {
    let dir = scratch("fifth-recordings");
    let s = scenario(&dir, "s", 30.0, "");

    // The trajectory replaced by a copy of itself (another file, the same rows so far).
    let out = dir.join("swapped");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 100);
    std::fs::copy(out.join("trajectory.csv"), dir.join("copy.csv")).unwrap();
    std::fs::rename(dir.join("copy.csv"), out.join("trajectory.csv")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose trajectory was swapped");
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    assert!(stderr(&o).contains("replaced while the run flew"), "{}", stderr(&o));
    assert!(!summary_of(&out).completed);

    // The trajectory cut to nothing: the monitor writes on at its offset, the file is as long as
    // the rows it wrote, and holds zeros where the first rows were.
    let out = dir.join("cut");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 100);
    std::fs::OpenOptions::new().write(true).open(out.join("trajectory.csv")).unwrap().set_len(0).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose trajectory was cut");
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    assert!(stderr(&o).contains("changed while the run flew"), "{}", stderr(&o));

    // The Rerun recording swapped for a copy of itself.
    let out = dir.join("rrd-swapped");
    let (child, _) = launch(&s, &out, &["--pace", "10"]);
    wait_for_rows(&out, 100);
    std::fs::copy(out.join("recording.rrd"), dir.join("copy.rrd")).unwrap();
    std::fs::rename(dir.join("copy.rrd"), out.join("recording.rrd")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose recording was swapped");
    assert_eq!(o.status.code(), code(RunExit::ProcessFailed), "{}", stderr(&o));
    assert!(stderr(&o).contains("recording.rrd: another file"), "{}", stderr(&o));
}

/// Was: a live viewer that stopped taking the stream left only a warning in monitor.log.
#[test]
fn a_live_viewer_that_stops_answering_mid_run_is_said_at_the_end_and_in_the_summary() {
    use std::io::{Read, Write};
    let dir = scratch("fifth-viewer");
    let s = scenario(&dir, "s", 30.0, "");
    // Answers HTTP/2's connection preface with a SETTINGS frame (so the monitor takes it for a
    // viewer), then reads and never answers: a viewer hung mid-run.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for conn in listener.incoming().flatten() {
            std::thread::spawn(move || {
                let mut conn = conn;
                let mut buf = [0u8; 4096];
                let _ = conn.read(&mut buf);
                let _ = conn.write_all(&[0, 0, 0, 4, 0, 0, 0, 0, 0]);
                while conn.read(&mut buf).is_ok_and(|n| n > 0) {}
            });
        }
    });
    let out = dir.join("hung-viewer");
    let o = run(&s, &out, &["--viewer", &format!("connect=rerun+http://127.0.0.1:{port}/proxy"), "--viewer", "save"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{e}");
    assert!(e.contains("the live viewer did not take the end of the stream"), "{e}");
    let r = summary_of(&out).recording.unwrap();
    assert!(r.live_viewer_cut && r.lacking == 0 && r.defect.is_none(), "{r:?}");
    // The recording file holds every row whatever the viewer did.
    let check = Command::new(bin_dir().join("simbus-rrd")).arg("check").arg(&out).output().unwrap();
    assert!(check.status.success(), "{}{}", String::from_utf8_lossy(&check.stdout), String::from_utf8_lossy(&check.stderr));
    // Was: a recording id the files do not hold was compared as an empty recording, "DIFFERENT".
    let check = Command::new(bin_dir().join("simbus-rrd")).args(["check", "--recording", "r000000000000"]).arg(&out).output().unwrap();
    let e = String::from_utf8_lossy(&check.stderr);
    assert_eq!(check.status.code(), Some(2), "{e}");
    assert!(e.contains("--recording r000000000000: no such recording") && e.contains("recording.rrd"), "{e}");
}

/// Findings of the fifth hostile session, each failing on the main before its fix.
#[test]
fn stops_restarts_claims_links_and_edited_plans_each_end_as_what_they_are() {
    let dir = scratch("fifth-ends");
    let s = scenario(&dir, "s", 40.0, "");

    // An in-process run stopped by SIGINT: exit 130 at once, its summary written.
    // 2,000 s at 1 ms: some seconds of flight, whatever the machine.
    let long = scenario(&dir, "long", 2000.0, "").to_string_lossy().into_owned();
    let text = std::fs::read_to_string(&long).unwrap().replace("dt_s = 0.01", "dt_s = 0.001");
    std::fs::write(&long, text).unwrap();
    let out = dir.join("in-process-int");
    let child = run_command(Path::new(&long), &out, &["--in-process"]).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    wait_for_rows(&out, 1000);
    // SAFETY: kill(2) on our own child.
    unsafe { kill(child.id() as i32, 2) };
    let t0 = Instant::now();
    let o = wait_within(child, Duration::from_secs(30), "an in-process run given SIGINT");
    assert_eq!(o.status.code(), code(RunExit::Interrupted), "{}", stderr(&o));
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    let summary = summary_of(&out);
    assert!(summary.ticks > 0 && summary.ticks < 2_000_001 && !summary.completed, "{summary:?}");
    assert_eq!(summary.end.as_ref().map(|e| (e.exit, e.process.as_str())), Some((RunExit::Interrupted, "launcher")), "{summary:?}");

    // A stopped plant (SIGSTOP), then SIGTERM to the launcher: a summary all the same, no reserve.
    let out = dir.join("stopped-plant");
    let (child, run_id) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 50);
    let plant = pid_of("plant-proc", &run_id);
    // SAFETY: kill(2) on the run's plant, then on our own child.
    unsafe {
        kill(plant, 19);
        kill(child.id() as i32, 15);
    }
    let o = wait_within(child, Duration::from_secs(30), "a run whose plant was stopped");
    assert_eq!(o.status.code(), code(RunExit::Interrupted), "{}", stderr(&o));
    let summary = summary_of(&out);
    assert!(summary.ticks >= 50 && !summary.completed, "{summary:?}");
    assert!(!out.join("status").join("plant.json.reserve").exists(), "the plant's reserve is gone with it");

    // A controller command that crashes once before it joins, then flies: one restart counted.
    let once = dir.join("once");
    let line = format!("if [ ! -f {0} ]; then touch {0}; exit 3; fi; exec python3 {1}", once.display(), root().join("examples/python/pitch_hold.py").display());
    let out = dir.join("restart-once");
    let o = run(&s, &out, &["--viewer", "none", "--controller-cmd", &line]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    assert_eq!(summary_of(&out).controller_restarts, 1);

    // A refused run leaves no claimed recording behind: the next may take the name.
    let rrd = dir.join("z.rrd");
    let o = run(&s, &dir.join("refused-sinks"), &["--viewer", &format!("save={}", rrd.display()), "--viewer", "connect=rerun+http://127.0.0.1:1/proxy"]);
    assert_eq!(o.status.code(), code(RunExit::Refused), "{}", stderr(&o));
    assert!(!rrd.exists(), "a refused run left {}", rrd.display());
    // One file named twice is one sink.
    let o = run(&s, &dir.join("twice"), &["--viewer", &format!("save={}", rrd.display()), "--viewer", &format!("save={}", rrd.display()), "--pace", "100"]);
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));

    // --out a link, repointed mid-run: the run's files stay in the folder it claimed.
    let (a, b) = (dir.join("a"), dir.join("b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let link = dir.join("lnk");
    std::os::unix::fs::symlink(&a, &link).unwrap();
    let (child, _) = launch(&s, &link, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&a, 50);
    std::fs::remove_file(&link).unwrap();
    std::os::unix::fs::symlink(&b, &link).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose --out link was repointed");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    assert!(a.join("summary.json").exists() && std::fs::read_dir(&b).unwrap().count() == 0, "b holds {:?}", std::fs::read_dir(&b).unwrap().flatten().map(|e| e.file_name()).collect::<Vec<_>>());

    // The run folder's scenario edited mid-run, no process restarted: the run flew the checked
    // one, and the folder holds it again at the end, said so.
    let out = dir.join("edited-copy");
    let (child, _) = launch(&s, &out, &["--viewer", "none", "--pace", "10"]);
    wait_for_rows(&out, 50);
    let copy = out.join("scenario.toml");
    std::fs::write(&copy, std::fs::read_to_string(&copy).unwrap().replace("variant = \"adaptive\"", "variant = \"nominal\"")).unwrap();
    let o = wait_within(child, Duration::from_secs(60), "a run whose folder's scenario was edited");
    assert_eq!(o.status.code(), code(RunExit::Completed), "{}", stderr(&o));
    assert!(stderr(&o).contains("scenario.toml edited in the run folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), std::fs::read_to_string(&s).unwrap());
}

/// Was: a planned case's scenario edited after planning flew and was tabled under its planned
/// values; a FIFO as `campaign.csv` held `simbus report campaign` in open().
#[test]
fn an_edited_planned_case_is_refused_and_a_fifo_table_is_not_waited_on() {
    let dir = scratch("fifth-plan");
    let c = simbus_tests::short_campaign(&dir, 1);
    let out = dir.join("planned");
    let o = simbus(["plan"], &root()).arg(&c).arg("--out").arg(&out).args(["--mode", "in-process"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let id = plan["cases"][0]["id"].as_str().unwrap().to_owned();
    let file = out.join("plan").join(format!("{id}.toml"));
    std::fs::write(&file, std::fs::read_to_string(&file).unwrap().replace("sigma = 0.05", "sigma = 0.5")).unwrap();
    let o = simbus(["run-case"], &root()).arg(&out).arg("0").output().unwrap();
    let e = stderr(&o);
    assert!(!o.status.success() && e.contains("changed since") && e.contains("plan the campaign again"), "{e}");
    assert!(!out.join("cases").join(&id).join("case.json").exists());

    let table = dir.join("table");
    std::fs::create_dir_all(&table).unwrap();
    std::fs::copy(out.join("plan.json"), table.join("plan.json")).unwrap();
    let o = simbus(["gather"], &root()).arg(&table).output().unwrap();
    assert!(table.join("campaign.json").exists(), "{}", stderr(&o));
    let _ = std::fs::remove_file(table.join("campaign.csv"));
    let c = std::ffi::CString::new(table.join("campaign.csv").to_str().unwrap()).unwrap();
    // SAFETY: mkfifo(3) on a path of the test's own folder.
    assert_eq!(unsafe { mkfifo(c.as_ptr(), 0o600) }, 0);
    let child = simbus(["report", "campaign"], &root()).arg(&table).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let o = wait_within(child, Duration::from_secs(20), "a report of a FIFO table");
    assert!(!o.status.success() && stderr(&o).contains("FIFO"), "{}", stderr(&o));
}
