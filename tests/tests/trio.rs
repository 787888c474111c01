//! The trio as real processes: plant, controller and monitor over iceoryx2, against the same
//! scenario flown in one process.

use simbus_shared::scenario::SilentPolicy;
use simbus_shared::summary::{ControllerEvent, RunMode, Start};
use simbus_tests::{bin, bus, coloured_fraction, free_port, missed_deadline, rerun_binary, root, rrd_check, summary_of, Summary};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = simbus_tests::scratch("simbus-trio", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn monitor_report(out: &Path) -> simbus_shared::summary::MonitorReport {
    simbus_shared::summary::MonitorReport::read(&out.join("monitor.json")).unwrap()
}

fn run_id(tag: &str) -> String {
    simbus_tests::bus_run_id(tag)
}

const SCENARIO: &str = "scenarios/paper-elevator-loss.toml";

fn in_process(out: &Path) {
    let o = Command::new(bin("simbus")).args(["run", SCENARIO, "--in-process", "--controller", "adaptive", "--out"]).arg(out).current_dir(root()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

struct Trio {
    plant: Child,
    controller: Child,
    monitor: Child,
    run_id: String,
    out: PathBuf,
}

fn controller(run_id: &str) -> Child {
    controller_for(run_id, Path::new(SCENARIO))
}

fn controller_for(run_id: &str, scenario: &Path) -> Child {
    Command::new(bin("controller-proc"))
        .args(["run", "--run-id", run_id, "--controller", "adaptive", "--scenario"])
        .arg(scenario)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn start(tag: &str, pace: Option<f64>) -> Trio {
    start_with(tag, Path::new(SCENARIO), pace)
}

fn monitor(run_id: &str, out: &Path, scenario: &Path, extra: &[&str]) -> Child {
    Command::new(bin("monitor-proc")).args(["--run-id", run_id, "--out"]).arg(out).arg("--scenario").arg(root().join(scenario)).args(extra).stderr(Stdio::null()).spawn().unwrap()
}

fn start_with(tag: &str, scenario: &Path, pace: Option<f64>) -> Trio {
    start_full(tag, scenario, pace, &[], &[])
}

/// A trio with extra arguments for the monitor and for `plant-proc run`.
fn start_full(tag: &str, scenario: &Path, pace: Option<f64>, monitor_args: &[&str], plant_args: &[&str]) -> Trio {
    let (run_id, out) = (run_id(tag), scratch(tag));
    let monitor = monitor(&run_id, &out, scenario, monitor_args);
    let controller = controller_for(&run_id, scenario);
    let mut plant = Command::new(bin("plant-proc"));
    plant.arg("run").arg(scenario).args(["--run-id", &run_id, "--out"]).arg(&out).current_dir(root()).stdout(Stdio::null()).stderr(Stdio::null());
    if let Some(p) = pace {
        plant.args(["--pace", &p.to_string()]);
    }
    plant.args(plant_args);
    Trio { plant: plant.spawn().unwrap(), controller, monitor, run_id, out }
}

impl Trio {
    fn wait(self) -> (PathBuf, Summary) {
        self.wait_for_exit(0)
    }

    /// Waits for the plant to exit with `code`, then for its peers; returns the run folder and summary.
    fn wait_for_exit(mut self, code: i32) -> (PathBuf, Summary) {
        assert_eq!(self.plant.wait().unwrap().code(), Some(code), "plant exit status");
        let deadline = Instant::now() + Duration::from_secs(20);
        while self.monitor.try_wait().unwrap().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.controller.wait();
        let summary = summary_of(&self.out);
        (self.out, summary)
    }
}

fn rrd_events(out: &Path) -> String {
    let o = Command::new(bin("simbus-rrd")).arg("events").arg(out).output().unwrap();
    assert!(o.status.success(), "simbus-rrd events: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

fn same_trajectory(a: &Path, b: &Path) -> bool {
    std::fs::read(a.join("trajectory.csv")).unwrap() == std::fs::read(b.join("trajectory.csv")).unwrap()
}

#[test]
fn the_paper_scenario_through_the_trio_is_bit_identical_to_in_process() {
    let reference = scratch("reference");
    in_process(&reference);
    let (out, summary) = start("plain", None).wait();
    assert!(summary.completed, "{summary:?}");
    assert_eq!(summary.mode, RunMode::Bus);
    assert!(same_trajectory(&reference, &out), "trajectories differ");
    // The monitor saw every tick.
    let monitor = monitor_report(&out);
    assert_eq!((monitor.ticks_missed, monitor.rows_written), (0, 16_001));
    assert_eq!((summary.monitor_dropped, bus(&summary).monitor.saw_end), (0, true), "{summary:?}");
    // The Rerun recording, read back with Rerun's own decoder: every entity, one row a tick,
    // the same numbers as trajectory.csv.
    let c = rrd_check(&out);
    assert!(c.missing_entities.is_empty(), "{c:?}");
    assert_eq!((c.csv_rows, c.recorded_rows_min, c.recorded_rows_max), (16_001, 16_001, 16_001), "{c:?}");
    assert_eq!(c.values_different, 0, "{c:?}");
    assert!(c.values_compared > 30 * 16_001, "{c:?}");
    assert!(c.truncated.is_empty(), "{c:?}");
    // The fault (the right tail at 80 % from 30 s, tick 3000) is an event at the tick it starts.
    let events = rrd_events(&out);
    let fault = events.lines().find(|l| l.contains("fault starts")).unwrap_or_else(|| panic!("no fault event in\n{events}"));
    assert!(fault.trim_start().starts_with("3000 ") && fault.contains("right-stabilizer effectiveness 0.8"), "{fault}");
    assert!(events.contains("controller adaptive answering"), "{events}");
    assert!(events.contains("the run ends after tick 16000: completed"), "{events}");
    assert_eq!(monitor.run_outcome, Some(simbus_shared::trajectory::outcome::Outcome::Completed));
}

#[test]
fn three_controller_kills_with_warm_restarts_leave_the_trajectory_unchanged() {
    let reference = scratch("reference-kills");
    in_process(&reference);
    // Paced (160 s at 20×: 8 s) so the kills land mid-run, at different ticks each time.
    let mut trio = start("kills", Some(20.0));
    for delay_ms in [1_300u64, 2_100, 1_700] {
        std::thread::sleep(Duration::from_millis(delay_ms));
        trio.controller.kill().unwrap(); // SIGKILL
        let _ = trio.controller.wait();
        trio.controller = controller(&trio.run_id);
    }
    let (out, summary) = trio.wait();
    assert!(summary.completed, "{summary:?}");
    assert_eq!(summary.controller_restarts, 3, "{summary:?}");
    let starts: Vec<Start> = bus(&summary).controller_events.iter().filter_map(|e| if let ControllerEvent::Restart { start, .. } = e { Some(*start) } else { None }).collect();
    assert_eq!(starts, vec![Start::Warm; 3], "{summary:?}");
    assert!(same_trajectory(&reference, &out), "trajectory changed by the restarts");
}

#[test]
fn two_trios_at_once_do_not_see_each_other() {
    let reference = scratch("reference-two");
    in_process(&reference);
    let (a, b) = (start("one", None), start("two", None));
    let ((out_a, sa), (out_b, sb)) = (a.wait(), b.wait());
    assert!(sa.completed && sb.completed);
    assert_eq!(bus(&sa).rejected_messages, 0);
    assert!(same_trajectory(&reference, &out_a) && same_trajectory(&reference, &out_b));
}

#[test]
fn after_all_three_are_killed_a_new_run_on_the_same_id_runs_cleanly() {
    let mut trio = start("crash", Some(20.0));
    std::thread::sleep(Duration::from_millis(1_500));
    for c in [&mut trio.plant, &mut trio.controller, &mut trio.monitor] {
        c.kill().unwrap();
        let _ = c.wait();
    }
    // Same run id, so the same domain with the dead nodes' leftovers.
    let reference = scratch("reference-crash");
    in_process(&reference);
    let (out, summary) = start("crash", None).wait();
    assert!(summary.completed, "{summary:?}");
    assert!(same_trajectory(&reference, &out));
}

#[test]
fn a_controller_of_another_protocol_version_ends_the_run_at_once_naming_both_versions() {
    let (run_id, out) = (run_id("old"), scratch("old"));
    let mut old = Command::new(bin("controller-proc")).args(["run", "--run-id", &run_id, "--scenario", SCENARIO, "--protocol-version", "0"]).current_dir(root()).stderr(Stdio::null()).spawn().unwrap();
    let o = Command::new(bin("plant-proc")).args(["run", SCENARIO, "--run-id", &run_id, "--monitor", "none", "--controller-wait-s", "1", "--out"]).arg(&out).current_dir(root()).output().unwrap();
    let _ = old.kill();
    let _ = old.wait();
    assert_eq!(o.status.code(), Some(6), "the run ends as a protocol mismatch");
    let summary = summary_of(&out);
    let end = summary.end.as_ref().expect("how it ended");
    assert!(end.process == "controller" && end.reason.contains("protocol 0") && end.reason.contains(&format!("protocol {}", simbus_shared::wire::PROTOCOL_VERSION)), "{end:?}");
    // At once: at its first command, not after the controller wait.
    assert!(!summary.completed && summary.ticks == 0 && summary.wall_time_s < 0.5, "{summary:?}");
    assert!(bus(&summary).rejected_messages >= 1);
}

#[test]
fn when_the_plant_is_killed_controller_and_monitor_exit_in_bounded_time() {
    let mut trio = start("plant-killed", Some(20.0));
    // Kill it mid-flight: once the monitor has written rows.
    wait_for_rows(&trio.out, 100_000);
    trio.plant.kill().unwrap();
    let _ = trio.plant.wait();
    let deadline = Instant::now() + Duration::from_secs(15);
    let (mut c_done, mut m_done) = (false, false);
    while Instant::now() < deadline && !(c_done && m_done) {
        c_done = c_done || trio.controller.try_wait().unwrap().is_some();
        m_done = m_done || trio.monitor.try_wait().unwrap().is_some();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(c_done, "the controller still runs 15 s after the plant died");
    assert!(m_done, "the monitor still runs 15 s after the plant died");
}

fn signal(child: &Child, sig: &str) {
    assert!(Command::new("kill").args([sig, &child.id().to_string()]).status().unwrap().success());
}

/// Asks a helper process to finish (SIGINT, as Ctrl-C would) and kills it if it has not within
/// 5 s: a process started in the background of a non-interactive shell — as a CI runner may
/// start the tests — inherits SIGINT ignored, and would never end on it.
fn stop(child: &mut Child) {
    signal(child, "-INT");
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.wait();
}

/// Stops a process (SIGSTOP) for `d`, then lets it go on (SIGCONT): a hang of that length.
fn pause(child: &Child, d: Duration) {
    signal(child, "-STOP");
    std::thread::sleep(d);
    signal(child, "-CONT");
}

#[test]
fn a_controller_stopped_for_two_seconds_is_detected_and_the_run_goes_on() {
    let reference = scratch("reference-stop");
    in_process(&reference);
    let trio = start("stopped", Some(20.0));
    wait_for_rows(&trio.out, 100_000);
    pause(&trio.controller, Duration::from_secs(2));
    let (out, summary) = trio.wait();
    assert!(summary.completed, "{summary:?}");
    let (tick, policy) = missed_deadline(&summary).expect("the hang was reported");
    assert!(tick > 0 && policy == SilentPolicy::Wait, "{summary:?}");
    let waited = bus(&summary).controller_events.iter().find_map(|e| if let ControllerEvent::Answered { waited_s, .. } = e { Some(*waited_s) } else { None }).expect("the answer after the hang");
    assert!(waited > 1.5, "{waited}");
    // Under the default policy the plant waited: nothing changed.
    assert!(same_trajectory(&reference, &out));
}

#[test]
fn a_swap_from_nominal_to_adaptive_at_20_s_is_recorded_and_the_aircraft_flies_on() {
    let (run_id, out) = (run_id("swap"), scratch("swap"));
    let spawn_controller = |variant: &str, takeover: bool| {
        let mut c = Command::new(bin("controller-proc"));
        c.args(["run", "--run-id", &run_id, "--scenario", SCENARIO, "--controller", variant]).current_dir(root()).stderr(Stdio::null());
        if takeover {
            c.arg("--takeover");
        }
        c.spawn().unwrap()
    };
    let mut monitor = monitor(&run_id, &out, Path::new(SCENARIO), &[]);
    let mut nominal = spawn_controller("nominal", false);
    let mut plant = Command::new(bin("plant-proc"))
        .args(["run", SCENARIO, "--run-id", &run_id, "--pace", "20", "--out"])
        .arg(&out)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // 20 s of simulation at 20× is 1 s after tick 0 (tick 0 comes once the plant has trimmed):
    // the swap lands before the right flap's fault at 30 s, which the adaptive controller then
    // flies through. (A swap long after the fault comes too late for any controller: by 37 s the
    // nominal has banked the aircraft past 60°, and x_p holds no bank angle to bring it back.)
    wait_for_rows(&out, 1);
    std::thread::sleep(Duration::from_millis(1_000));
    let mut adaptive = spawn_controller("adaptive", true);
    assert!(plant.wait().unwrap().success());
    let _ = nominal.wait();
    let _ = adaptive.wait();
    let _ = monitor.wait();
    let s = summary_of(&out);
    assert!(s.completed);
    assert_eq!(s.controller.as_deref(), Some("adaptive"));
    let (at, controller) =
        bus(&s).controller_events.iter().find_map(|e| if let ControllerEvent::Swap { t_s, controller, .. } = e { Some((*t_s, controller.clone())) } else { None }).expect("the swap is recorded");
    assert_eq!(controller, "adaptive");
    assert!(at > 15.0 && at < 30.0, "swap at {at} s");
    assert!(s.rms_error_after_fault.h_ft < 2_000.0, "{s:?}");
}

#[test]
fn recording_waits_for_a_stalled_monitor_and_loses_nothing() {
    let reference = scratch("reference-record");
    in_process(&reference);
    let trio = start("record", Some(20.0));
    wait_for_rows(&trio.out, 100_000);
    pause(&trio.monitor, Duration::from_secs(2));
    let (out, summary) = trio.wait();
    assert!(summary.completed, "{summary:?}");
    assert!(bus(&summary).monitor.waits >= 1, "{summary:?}");
    let monitor = monitor_report(&out);
    assert_eq!(monitor.ticks_missed, 0);
    assert!(same_trajectory(&reference, &out));
}

/// The paper scenario with a `[bus]` section of its own, written into `dir`.
fn scenario_with_bus(dir: &Path, bus: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join(SCENARIO)).unwrap() + "\n[bus]\n" + bus + "\n";
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Waits until the monitor has written `bytes` of trajectory (the run is well under way).
fn wait_for_rows(out: &Path, bytes: u64) {
    let csv = out.join("trajectory.csv");
    let t0 = Instant::now();
    while std::fs::metadata(&csv).map(|m| m.len()).unwrap_or(0) < bytes && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn under_the_abort_policy_a_hung_controller_ends_the_run_and_keeps_what_was_recorded() {
    let dir = scratch("abort-scenario");
    let scenario = scenario_with_bus(&dir, "controller_deadline_s = 0.3\non_controller_silent = \"abort\"");
    let trio = start_with("abort", &scenario, Some(20.0));
    wait_for_rows(&trio.out, 100_000);
    signal(&trio.controller, "-STOP");
    // The plant aborts after 0.3 s of silence; the controller is resumed afterwards so it can
    // see the end of the run and exit.
    std::thread::sleep(Duration::from_millis(1_500));
    signal(&trio.controller, "-CONT");
    let (out, summary) = trio.wait_for_exit(3);
    assert!(!summary.completed);
    let reason = summary.aborted.as_deref().unwrap();
    assert!(reason.contains("controller hung at tick"), "{reason}");
    let (_, policy) = missed_deadline(&summary).expect("the hang was reported");
    assert_eq!(policy, SilentPolicy::Abort);
    // Every tick flown before the abort is in the recording: the summary's count and the
    // monitor's rows agree (header line + one row per tick).
    let ticks = summary.ticks;
    // The hang came after the monitor had written 100,000 bytes (~73 rows of ~1.4 kB).
    assert!(ticks >= 50, "{summary:?}");
    let rows = std::fs::read_to_string(out.join("trajectory.csv")).unwrap().lines().count() as u64 - 1;
    assert_eq!(rows, ticks, "recorded rows vs ticks flown");
}

#[test]

fn under_the_hold_policy_the_plant_flies_on_the_last_command_and_counts_the_held_ticks() {
    let dir = scratch("hold-scenario");
    let scenario = scenario_with_bus(&dir, "controller_deadline_s = 0.2\non_controller_silent = \"hold\"");
    let trio = start_with("hold", &scenario, Some(20.0));
    wait_for_rows(&trio.out, 100_000);
    pause(&trio.controller, Duration::from_millis(700));
    let (out, summary) = trio.wait();
    let (from, policy) = missed_deadline(&summary).expect("the hang was reported");
    assert_eq!(policy, SilentPolicy::Hold);
    // 0.7 s stopped at 20x pace is 14 s of simulation, 1,400 ticks, plus the catch-up on the
    // 0.2 s waited before the deadline (not frozen time under hold): ~1,800 measured.
    let held = bus(&summary).held_ticks;
    assert!((300..=3_000).contains(&held), "held {held} ticks: {summary:?}");
    // The recording has every tick, held ones included, each with the command actually flown:
    // the last one applied before the hang, unchanged through the held ticks.
    let monitor = monitor_report(&out);
    assert_eq!(monitor.ticks_missed, 0);
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let col = lines.next().unwrap().split(',').position(|c| c == "elevator_cmd_deg").unwrap();
    let elevator: Vec<f64> = lines.map(|l| l.split(',').nth(col).unwrap().parse().unwrap()).collect();
    assert_eq!(elevator.len() as u64, summary.ticks);
    let from = from as usize;
    let flown = &elevator[from - 1..from + held as usize];
    assert!(flown.iter().all(|&e| e == flown[0]), "held ticks changed the elevator command");
    assert_ne!(elevator[from + held as usize], flown[0], "the resumed controller answers anew");
}

#[test]
fn a_live_monitor_never_holds_the_loop_back_and_counts_what_it_missed() {
    // Paced at 20×, the run takes 8 s. The monitor is stopped for 3 s (6,000 ticks, more than its
    // 4,096-sample buffers hold): live, the plant flies on at its pace, and the monitor, resumed,
    // counts the ticks that overflowed. (Recording, the plant would have waited: see
    // recording_waits_for_a_stalled_monitor_and_loses_nothing.)
    let trio = start_full("live-stop", Path::new(SCENARIO), Some(20.0), &["--mode", "live"], &["--monitor", "live"]);
    wait_for_rows(&trio.out, 100_000);
    pause(&trio.monitor, Duration::from_secs(3));
    let (out, summary) = trio.wait();
    assert!(summary.completed);
    assert_eq!(bus(&summary).monitor.mode, Some(simbus_shared::scenario::MonitorMode::Live));
    assert_eq!(bus(&summary).monitor.waits, 0);
    let wall = summary.wall_time_s;
    assert!(wall < 8.0 + 0.8, "the plant took {wall} s for an 8 s paced run with its live monitor stopped for 3 s");
    let m = monitor_report(&out);
    let (written, missed) = (m.rows_written, m.ticks_missed);
    // 6,000 ticks flown while stopped, 4,096 buffered: about 1,900 lost.
    assert!(missed > 1_000, "{m:?}");
    assert_eq!(written + missed, 16_001, "{m:?}");
    assert_eq!(bus(&summary).monitor.ticks_missed, missed, "the summary has the monitor's account: {summary:?}");
    // What it did record is the run's, row for row, and the gap is an event in the recording.
    let reference = scratch("reference-live");
    in_process(&reference);
    let all: std::collections::HashSet<String> = std::fs::read_to_string(reference.join("trajectory.csv")).unwrap().lines().map(str::to_owned).collect();
    let got = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(got.lines().all(|l| all.contains(l)), "a recorded row is not the run's");
    let events = rrd_events(&out);
    assert!(events.contains("lost from a full buffer (live mode)"), "{events}");
    let c = rrd_check(&out);
    assert_eq!((c.values_different as u64, c.recorded_rows_min as u64), (0, written), "{c:?}");
}

#[test]
fn a_killed_live_monitor_restarted_rejoins_and_the_summary_says_what_it_missed() {
    let reference = scratch("reference-rejoin");
    in_process(&reference);
    let scenario = Path::new(SCENARIO);
    let mut trio = start_full("rejoin", scenario, Some(20.0), &["--mode", "live"], &["--monitor", "live"]);
    wait_for_rows(&trio.out, 400_000);
    trio.monitor.kill().unwrap(); // SIGKILL
    let _ = trio.monitor.wait();
    std::thread::sleep(Duration::from_millis(700));
    trio.monitor = monitor(&trio.run_id, &trio.out, scenario, &["--mode", "live", "--rejoin"]);
    let (out, summary) = trio.wait();
    assert!(summary.completed, "the loop goes on without its monitor");
    assert_eq!(bus(&summary).monitor.processes, 2, "{summary:?}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let rows = csv.lines().count() as u64 - 1;
    let missed = bus(&summary).monitor.ticks_missed;
    // 0.7 s at 20× is 14 s of flight, 1,400 ticks, not seen by any monitor.
    assert!(missed >= 1_000, "{summary:?}");
    assert_eq!(rows + missed, 16_001, "rows {rows} + missed {missed}");
    // One file, both monitors' rows in tick order, each the run's own.
    let all: std::collections::HashSet<String> = std::fs::read_to_string(reference.join("trajectory.csv")).unwrap().lines().map(str::to_owned).collect();
    let ticks: Vec<u64> = csv.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert!(ticks.windows(2).all(|w| w[0] < w[1]), "rows out of order");
    assert!(csv.lines().all(|l| all.contains(l)), "a recorded row is not the run's");
    // Two recordings (the first monitor's and the rejoined one's), read together; the gap is
    // an event at the tick the second monitor starts.
    assert!(out.join("recording.rrd").exists() && out.join("recording.1.rrd").exists());
    let c = rrd_check(&out);
    assert_eq!(c.values_different, 0, "{c:?}");
    assert!(c.missing_entities.is_empty(), "{c:?}");
    // The killed monitor's recording ends within its last flush interval (100 ms: 200 ticks at
    // 20×, plus what the file sink had not written) of its trajectory.
    let lost = (c.csv_rows - c.recorded_rows_min) as u64;
    assert!(lost <= 400, "{lost} rows of the killed monitor's trajectory are not in its recording: {c:?}");
    let events = rrd_events(&out);
    assert!(events.contains("rejoined"), "{events}");
    assert!(events.contains("while no monitor was running"), "{events}");
}

#[test]
fn the_viewer_opens_the_paper_recording_under_xvfb_and_shows_the_flight() {
    let (out, summary) = start("viewer", None).wait();
    assert!(summary.completed, "{summary:?}");
    // The real viewer (pip rerun-sdk==0.36.3) under Xvfb with software Vulkan: scripts/test.sh
    // installs them; the screenshot stays in the run folder as the test's artefact.
    let shot = out.join("viewer.png");
    let o = Command::new(root().join("scripts/screenshot.sh")).arg(&out).arg(&shot).output().unwrap();
    assert!(o.status.success(), "scripts/screenshot.sh: {}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let (w, h, coloured) = coloured_fraction(&shot);
    assert!(w >= 1600 && h >= 1000, "{w}×{h}");
    // Measured here: the paper run's screenshot is 0.85 % plot colour, the same layout with no
    // data 0.08 %. Half the former is the bar.
    assert!(coloured > 0.004, "the viewer shows no flight: {:.4} % of pixels in plot colours ({})", coloured * 100.0, shot.display());
    eprintln!("viewer screenshot {} ({w}×{h}), {:.2} % plot colour", shot.display(), coloured * 100.0);
}

#[test]
fn the_live_stream_to_a_viewer_carries_the_same_flight_as_the_recording() {
    // `rerun --port P --save FILE` is a viewer-less gRPC server that writes what it receives:
    // the live path (--viewer connect), checked headless.
    let (port, cap) = (free_port(), scratch("live-viewer-capture"));
    let mut server = Command::new(rerun_binary())
        .args(["--port", &port.to_string(), "--save"])
        .arg(cap.join("recording.rrd"))
        .env("RERUN_ANALYTICS", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(20), "the Rerun server did not listen on {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
    let url = format!("connect=rerun+http://127.0.0.1:{port}/proxy");
    let (out, summary) = start_full("live-viewer", Path::new(SCENARIO), None, &["--viewer", &url, "--viewer", "save"], &[]).wait();
    assert!(summary.completed, "{summary:?}");
    std::fs::copy(out.join("trajectory.csv"), cap.join("trajectory.csv")).unwrap();
    // The server writes as it receives; give it a moment to have everything on disk.
    let t0 = Instant::now();
    let c = loop {
        let c = rrd_check(&cap);
        if c.recorded_rows_min == 16_001 || t0.elapsed() > Duration::from_secs(10) {
            break c;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    stop(&mut server);
    assert!(c.missing_entities.is_empty(), "{c:?}");
    assert_eq!((c.recorded_rows_min, c.values_different), (16_001, 0), "what the viewer received: {c:?}");
    // And the file the monitor saved beside it is the same flight.
    assert_eq!(rrd_check(&out).values_different, 0);
}

#[test]
fn a_controller_on_a_schedule_loaded_from_its_design_file_flies_the_same_trajectory() {
    let reference = scratch("reference-schedule");
    in_process(&reference);
    let (run_id, out) = (run_id("schedule"), scratch("schedule"));
    let file = out.join("schedule.json");
    let d = Command::new(bin("controller-proc")).args(["design", "--scenario", SCENARIO, "--out"]).arg(&file).current_dir(root()).output().unwrap();
    assert!(d.status.success(), "{}", String::from_utf8_lossy(&d.stderr));
    let mut monitor = monitor(&run_id, &out, Path::new(SCENARIO), &[]);
    let mut controller = Command::new(bin("controller-proc"))
        .args(["run", "--run-id", &run_id, "--controller", "adaptive", "--scenario", SCENARIO, "--schedule"])
        .arg(&file)
        .current_dir(root())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let plant = Command::new(bin("plant-proc")).args(["run", SCENARIO, "--run-id", &run_id, "--out"]).arg(&out).current_dir(root()).output().unwrap();
    assert!(plant.status.success(), "{}", String::from_utf8_lossy(&plant.stderr));
    let _ = controller.wait();
    let _ = monitor.wait();
    assert!(same_trajectory(&reference, &out), "the loaded schedule flies differently from a fresh design");
    // A schedule for another aircraft is refused, naming the file and the field.
    let other = out.join("other.toml");
    std::fs::write(&other, std::fs::read_to_string(root().join(SCENARIO)).unwrap().replace("weight_lb = 15560.0", "weight_lb = 14000.0")).unwrap();
    let o = Command::new(bin("controller-proc")).args(["run", "--run-id", "never", "--scenario"]).arg(&other).arg("--schedule").arg(&file).current_dir(root()).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("schedule.json") && e.contains("design_inputs.weight_lb = 15560"), "{e}");
}

#[test]
fn a_cold_restart_is_recorded_as_cold_and_changes_the_trajectory() {
    let reference = scratch("reference-cold");
    in_process(&reference);
    let mut trio = start("cold", Some(20.0));
    wait_for_rows(&trio.out, 2_000_000); // ~15 s of flight: the adaptive law has learnt something
    trio.controller.kill().unwrap();
    let _ = trio.controller.wait();
    trio.controller = Command::new(bin("controller-proc"))
        .args(["run", "--run-id", &trio.run_id, "--controller", "adaptive", "--cold", "--scenario", SCENARIO])
        .current_dir(root())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (out, summary) = trio.wait();
    assert!(summary.completed, "{summary:?}");
    assert_eq!(summary.controller_restarts, 1);
    let restart = bus(&summary).controller_events.iter().find(|e| matches!(e, ControllerEvent::Restart { .. })).expect("the restart is in the summary").clone();
    assert!(matches!(restart, ControllerEvent::Restart { start: Start::Cold, .. }), "{restart:?}");
    // Fresh θ, x_m and PID states: the trajectory is not the uninterrupted one from then on.
    assert!(!same_trajectory(&reference, &out), "a cold restart flew the uninterrupted trajectory");
    let events = rrd_events(&out);
    assert!(events.contains("controller restarted") && events.contains("cold"), "{events}");
}

/// What `simbus run` prints for a person (the short account), and for a script (`--json`: the
/// summary itself): the paper run's outcome, fault, tracking and files are read off the block,
/// and equal the summary's.
#[test]
fn the_paper_run_ends_with_a_block_a_person_reads_and_json_for_a_script() {
    let out = scratch("brief");
    let run = |extra: &[&str]| {
        Command::new(bin("simbus")).args(["run", SCENARIO, "--no-pin", "--out"]).arg(&out).args(extra).env("SIMBUS_BIN", simbus_tests::bin_dir()).current_dir(root()).output().unwrap()
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let block = String::from_utf8(o.stdout).unwrap();
    let s = summary_of(&out);
    assert!(block.lines().count() <= 14, "{block}");
    let rec = out.join("recording.rrd").display().to_string();
    for want in [
        "outcome   completed: flown to the end".to_owned(),
        "fault[0] surface-effectiveness: right-stabilizer effectiveness 0.8 from 30 s".to_owned(),
        format!("altitude {:.1} ft", s.rms_error_after_fault.h_ft),
        format!("|α| {:.2}°", s.max_abs_deg.alpha),
        "trajectory.csv (16001 rows)".to_owned(),
        format!("rerun {rec}"),
        format!("rerun --web-viewer {rec}"),
    ] {
        assert!(block.contains(&want), "no {want:?} in:\n{block}");
    }
    let o = run(&["--force", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed: Summary = serde_json::from_slice(&o.stdout).expect("--json prints summary.json");
    assert_eq!((printed.ticks, printed.completed), (16_001, true));
}

/// A DAVE-ML vehicle through the bus: NASA's check case 2 (a tumbling brick over the rotating
/// WGS-84 Earth) and case 9 (a cannonball launched east) fly through plant, the controller that
/// commands nothing and the monitor to the bit of one process, the run folder keeps the model
/// files its plant flew, and the recording holds the Earth's columns (latitude, longitude, the
/// ground velocity, gravity) equal to the trajectory's.
#[test]
fn a_check_case_flies_through_the_trio_to_the_bit_of_one_process_with_its_earth_columns_recorded() {
    let dir = scratch("nesc");
    for case in ["02", "09"] {
        let scenario = root().join(format!("checkcases/{case}.toml"));
        let (one, trio) = (dir.join(format!("one-{case}")), dir.join(format!("trio-{case}")));
        let o = Command::new(bin("simbus")).args(["run", "--in-process", "--out"]).arg(&one).arg(&scenario).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let o = Command::new(bin("simbus")).args(["run", "--out"]).arg(&trio).arg(&scenario).env("SIMBUS_BIN", simbus_tests::bin_dir()).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(same_trajectory(&one, &trio), "case {case}: the trio's trajectory differs from one process's");
        let s = summary_of(&trio);
        assert_eq!((s.controller.as_deref(), s.ticks, s.completed), (Some("none"), 6001, true), "{s:?}");
        assert!(s.rms_error_after_fault.h_ft.is_nan(), "no command, no tracking error: {:?}", s.rms_error_after_fault);
        for (copy, file) in [("aircraft_aero.dml", "aero"), ("aircraft_inertia.dml", "inertia")] {
            let vehicle = if case == "02" { "brick" } else { "cannonball" };
            assert_eq!(std::fs::read(trio.join(copy)).unwrap(), std::fs::read(root().join(format!("models/nesc/{vehicle}_{file}.dml"))).unwrap(), "{copy}");
        }
        let c = rrd_check(&trio);
        assert!(c.missing_entities.is_empty() && c.values_different == 0 && c.truncated.is_empty(), "{c:?}");
        let events = rrd_events(&trio);
        assert!(events.contains("controller none"), "{events}");
    }
    // What belongs to the X-15 only is refused for a data vehicle, naming why.
    let o = Command::new(bin("simbus")).args(["run", "--in-process", "--controller", "adaptive", "--out"]).arg(dir.join("refused")).arg(root().join("checkcases/01.toml")).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("flies under its own controller") && e.contains("the paper's fly one under [command]"), "{e}");
    let o = Command::new(bin("simbus"))
        .args(["run", "--viewer", "none", "--controller-cmd", "true", "--out"])
        .arg(dir.join("refused-cmd"))
        .arg(root().join("checkcases/01.toml"))
        .env("SIMBUS_BIN", simbus_tests::bin_dir())
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("--controller-cmd") && e.contains("not supported yet"), "{e}");
}
