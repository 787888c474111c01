//! Every fault kind shows its effect where it should and nowhere else. Plant faults are flown in
//! one process against the same scenario without the fault (the plant's fault injector is the
//! same code on the bus, which one trio run checks bit for bit); process faults run through
//! `scripts/run.sh`, which acts out their restarts.

use simbus_shared::summary::{ControllerEvent, Start};
use simbus_tests::{bin, bin_dir, bus as bus_account, root, summary_of, Summary, Trajectory};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn scratch(name: &str) -> PathBuf {
    let d = simbus_tests::scratch("simbus-faults", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper's command over its first 40 s (the climb from 50,000 ft), with `faults` appended.
/// Lost track is off: these tests look at what a fault does over the whole 40 s, and the severe
/// ones (a stuck or floating tail) take the aircraft more than 5,000 ft off its climb.
fn scenario(dir: &Path, faults: &str) -> PathBuf {
    let text = format!(
        r#"name = "fault-test"
duration_s = 40.0
dt_s = 0.01
[command]
waypoints = [
    {{ t_s = 0.0, velocity_fps = 2000.0, altitude_ft = 50000.0 }},
    {{ t_s = 10.0, velocity_fps = 2287.5, altitude_ft = 50561.5 }},
    {{ t_s = 20.0, velocity_fps = 2575.0, altitude_ft = 52148.4 }},
    {{ t_s = 30.0, velocity_fps = 2862.5, altitude_ft = 54614.3 }},
    {{ t_s = 40.0, velocity_fps = 3150.0, altitude_ft = 57812.5 }},
]
[divergence]
max_altitude_error_ft = 1000000.0
max_velocity_error_fps = 1000000.0
[controller]
variant = "adaptive"
{faults}"#
    );
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Flies `faults` in one process; returns the run folder.
fn fly(name: &str, faults: &str) -> PathBuf {
    let dir = scratch(name);
    let s = scenario(&dir, faults);
    let out = dir.join("run");
    let o = Command::new(bin("simbus")).arg("run").arg(&s).arg("--in-process").arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    out
}

/// The fault-free run, flown once for the whole binary: tests run in parallel, and a second
/// flight into the same folder would clear it under a test still reading it.
fn baseline() -> &'static Trajectory {
    static BASE: OnceLock<Trajectory> = OnceLock::new();
    BASE.get_or_init(|| Trajectory::read(&fly("baseline", "")))
}

/// Tick of time `t_s` at dt 0.01.
fn tick(t_s: f64) -> usize {
    (t_s / 0.01).round() as usize
}

/// Rows before tick `k` equal, and the state at `k` (the fault acts from there: the mask differs).
fn same_until(run: &Trajectory, base: &Trajectory, k: usize) {
    assert_eq!(&run.rows[..k], &base.rows[..k]);
    for c in ["alpha_deg", "q_dps", "left_deg", "right_deg", "altitude_ft"] {
        assert_eq!(run.column(c)[k], base.column(c)[k], "{c} at the fault's tick");
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn a_stuck_tail_holds_its_deflection_and_a_jammed_one_goes_to_its_angle() {
    let base = baseline();
    let stuck = Trajectory::read(&fly("stuck", "[[fault]]\nkind = \"stuck-surface\"\nstart_s = 10.0\nsurface = \"right-stabilizer\"\n"));
    let right = stuck.column("right_deg");
    let k = tick(10.0);
    // Before the fault the run is the baseline's, bit for bit (at its tick only the mask differs).
    same_until(&stuck, base, k);
    // From the fault on the right tail does not move; the left one keeps working.
    assert!(right[k + 1..].iter().all(|&r| r == right[k + 1]), "the stuck tail moved");
    assert!((right[k + 1] - right[k]).abs() < 0.05, "it stopped where it was");
    let left = stuck.column("left_deg");
    assert!(max_abs_diff(&left[k + 1..], &vec![left[k + 1]; left.len() - k - 1]) > 0.05, "the left tail stopped too");

    let jammed = Trajectory::read(&fly("jammed", "[[fault]]\nkind = \"stuck-surface\"\nstart_s = 10.0\nsurface = \"right-stabilizer\"\nat_deg = -8.0\n"));
    let right = jammed.column("right_deg");
    // It runs there at the 30°/s rate limit (well under a second from trim) and stays.
    assert!(right[tick(12.0)..].iter().all(|&r| (r + 8.0).abs() < 1e-9), "not jammed at −8°: {}", right[tick(12.0)]);
    let rate = right.windows(2).skip(k).map(|w| (w[1] - w[0]).abs() / 0.01).fold(0.0, f64::max);
    assert!(rate <= 30.0 + 1e-9, "moved at {rate}°/s");
}

#[test]
fn a_sensor_bias_moves_the_measured_alpha_by_the_bias_and_leaves_the_true_alpha_until_the_controller_reacts() {
    let base = baseline();
    let run = Trajectory::read(&fly("bias", "[[fault]]\nkind = \"sensor-bias\"\nstart_s = 10.0\nend_s = 20.0\nsignal = \"alpha\"\nbias = 0.5\n"));
    let (alpha, measured) = (run.column("alpha_deg"), run.column("alpha_measured_deg"));
    let (k0, k1) = (tick(10.0), tick(20.0));
    for k in 0..alpha.len() {
        let want = if (k0..k1).contains(&k) { alpha[k] + 0.5 } else { alpha[k] };
        assert!((measured[k] - want).abs() < 1e-9, "tick {k}: measured {} true {}", measured[k], alpha[k]);
    }
    // The true α is the baseline's up to and including the fault's first tick (the controller
    // answers that tick with the biased value; the aircraft can respond only after it).
    let base_alpha = base.column("alpha_deg");
    assert_eq!(&alpha[..=k0], &base_alpha[..=k0]);
    assert!(max_abs_diff(&alpha[k0 + 1..k1], &base_alpha[k0 + 1..k1]) > 0.01, "the controller did not react to the bias");
    // The other measured signals are the truth.
    assert_eq!(run.column("q_measured_dps"), run.column("q_dps"));
    assert_eq!(run.column("velocity_measured_fps"), run.column("velocity_fps"));
}

#[test]
fn delayed_frozen_and_noisy_sensors_show_what_they_should() {
    let faults = "[[fault]]\nkind = \"sensor-delay\"\nstart_s = 5.0\nend_s = 15.0\nsignal = \"q\"\nticks = 7\n\
                  [[fault]]\nkind = \"sensor-frozen\"\nstart_s = 10.0\nend_s = 12.0\nsignal = \"altitude\"\n\
                  [[fault]]\nkind = \"sensor-noise\"\nstart_s = 20.0\nsignal = \"beta\"\nsigma = 0.2\nseed = 11\n";
    let out = fly("sensors", faults);
    let run = Trajectory::read(&out);
    let (q, q_seen) = (run.column("q_dps"), run.column("q_measured_dps"));
    for k in tick(5.0)..tick(15.0) {
        assert_eq!(q_seen[k], q[k - 7], "q at tick {k} is not the value of 7 ticks before");
    }
    assert_eq!(q_seen[tick(15.0)], q[tick(15.0)]);
    let (h, h_seen) = (run.column("altitude_ft"), run.column("altitude_measured_ft"));
    assert!(h_seen[tick(10.0)..tick(12.0)].iter().all(|&v| v == h[tick(10.0)]));
    assert!((h[tick(12.0) - 1] - h[tick(10.0)]).abs() > 1.0, "the aircraft did not climb while h was frozen");
    assert_eq!(h_seen[tick(12.0)], h[tick(12.0)]);
    // The noise: its sample σ over 2,001 ticks within 8 % of 0.2° (3.2 standard errors), the same
    // again for the same seed.
    let (beta, beta_seen) = (run.column("beta_deg"), run.column("beta_measured_deg"));
    let noise: Vec<f64> = (tick(20.0)..beta.len()).map(|k| beta_seen[k] - beta[k]).collect();
    let sd = (noise.iter().map(|v| v * v).sum::<f64>() / noise.len() as f64).sqrt();
    assert!((sd - 0.2).abs() < 0.016, "noise σ {sd}");
    assert!(beta_seen[..tick(20.0)] == beta[..tick(20.0)]);
    let again = fly("sensors-again", faults);
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), std::fs::read(again.join("trajectory.csv")).unwrap());
}

#[test]
fn dropped_commands_are_held_and_delayed_ones_arrive_late() {
    // Every command lost from 10 s to 12 s: the plant holds the last one applied, so the
    // surfaces settle on it while the controller keeps asking for something else.
    let drop = fly("drop", "[[fault]]\nkind = \"command-drop\"\nstart_s = 10.0\nend_s = 12.0\nprobability = 1.0\nseed = 1\n");
    let run = Trajectory::read(&drop);
    let status = run.column("command_status");
    // Row k says how the command flown into tick k was obtained.
    for (k, &s) in status.iter().enumerate() {
        let dropped = (tick(10.0) + 1..=tick(12.0)).contains(&k);
        assert_eq!(s, if dropped { 1.0 } else { 0.0 }, "tick {k}");
    }
    let (left, elevator_cmd) = (run.column("left_deg"), run.column("elevator_cmd_deg"));
    let settled = &left[tick(11.0)..=tick(12.0)];
    assert!(max_abs_diff(settled, &vec![settled[0]; settled.len()]) < 1e-6, "the surfaces did not hold");
    let asked = &elevator_cmd[tick(11.0)..=tick(12.0)];
    assert!(max_abs_diff(asked, &vec![asked[0]; asked.len()]) > 0.01, "the controller's command did not change while held");
    assert_eq!(summary_of(&drop).commands_dropped, 200);

    // Delayed by 5 ticks: the trajectory is the baseline's until the fault, then not.
    let base = baseline();
    let late = Trajectory::read(&fly("delay", "[[fault]]\nkind = \"command-delay\"\nstart_s = 10.0\nticks = 5\n"));
    let k = tick(10.0);
    same_until(&late, base, k);
    assert!(late.column("command_status")[k + 1..].iter().all(|&s| s == 2.0));
    assert!(max_abs_diff(&late.column("q_dps")[k + 1..], &base.column("q_dps")[k + 1..]) > 1e-6);
}

#[test]
fn a_floating_tail_a_slow_actuator_and_reduced_travel_act_on_their_surface_only() {
    let base = baseline();
    let run = Trajectory::read(&fly(
        "actuators",
        "[[fault]]\nkind = \"rate-limit\"\nstart_s = 10.0\nsurface = \"left-stabilizer\"\nrate_dps = 0.5\n\
         [[fault]]\nkind = \"saturation\"\nstart_s = 10.0\nsurface = \"right-stabilizer\"\nlimit_deg = 2.0\n",
    ));
    let k = tick(10.0);
    let (left, right) = (run.column("left_deg"), run.column("right_deg"));
    let rate = left.windows(2).skip(k).map(|w| (w[1] - w[0]).abs() / 0.01).fold(0.0, f64::max);
    assert!(rate <= 0.5 + 1e-9, "left tail at {rate}°/s");
    assert!(right[k + 1..].iter().all(|r| r.abs() <= 2.0 + 1e-12), "right tail beyond ±2°");
    same_until(&run, base, k);
    // Each limit binds its own surface only: the right tail moves faster than 0.5°/s.
    let right_rate = right.windows(2).skip(k).map(|w| (w[1] - w[0]).abs() / 0.01).fold(0.0, f64::max);
    assert!(right_rate > 1.0, "right tail at most {right_rate}°/s");

    // A floating right tail makes no moment: half the pitch authority is gone, and a pure pitch
    // command now rolls the aircraft (the remaining left tail is a differential deflection).
    let float = Trajectory::read(&fly("floating", "[[fault]]\nkind = \"floating-surface\"\nstart_s = 10.0\nsurface = \"right-stabilizer\"\n"));
    same_until(&float, base, k);
    let p = float.column("p_dps");
    assert!(p[k + 1..].iter().any(|v| v.abs() > 1e-3), "no roll from a floating tail");
    assert!(base.column("p_dps").iter().all(|v| v.abs() < 1e-6));
}

/// Runs a scenario through scripts/run.sh with the tests' binaries.
fn launch(name: &str, faults: &str, bus: &str) -> (PathBuf, Summary, std::process::Output) {
    let dir = scratch(name);
    let s = scenario(&dir, &format!("{bus}\n{faults}"));
    let out = dir.join("run");
    let o = Command::new(root().join("scripts/run.sh")).arg(&s).args(["--viewer", "save", "--no-pin", "--out"]).arg(&out).env("SIMBUS_BIN", bin_dir()).current_dir(root()).output().unwrap();
    let summary = summary_of(&out);
    assert_bus_resources_removed(&out, &o);
    (out, summary, o)
}

/// The launcher removes the run's iceoryx2 folder and its shared-memory files once the trio has
/// exited — also after crashes and restarts — so that runs do not pile them up. The run's id is
/// its folder's marker's.
fn assert_bus_resources_removed(out: &Path, o: &std::process::Output) {
    let log = String::from_utf8_lossy(&o.stderr);
    let marker = simbus_shared::run_folder::RunMarker::read(out).unwrap().unwrap_or_else(|| panic!("{}: no run.json; the launcher said:\n{log}", out.display()));
    let left = simbus_shared::bus::run_resources(&marker.run_id);
    assert!(left.is_empty(), "bus resources left behind: {left:?}; the launcher said:\n{log}");
}

#[test]
fn plant_faults_on_the_bus_fly_bit_for_bit_as_in_one_process() {
    let faults = "[[fault]]\nkind = \"sensor-noise\"\nstart_s = 5.0\nsignal = \"q\"\nsigma = 0.05\nseed = 3\n\
                  [[fault]]\nkind = \"command-drop\"\nstart_s = 8.0\nend_s = 20.0\nprobability = 0.2\nseed = 9\n\
                  [[fault]]\nkind = \"surface-effectiveness\"\nstart_s = 10.0\nsurface = \"right-stabilizer\"\neffectiveness = 0.8\n";
    let one = fly("bus-reference", faults);
    let (out, summary, o) = launch("bus-plant-faults", faults, "");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(one.join("trajectory.csv")).unwrap(), std::fs::read(out.join("trajectory.csv")).unwrap());
    assert_eq!(summary.commands_dropped, summary_of(&one).commands_dropped);
    // Each fault on its own entity in the recording, with its start.
    let events = Command::new(bin("simbus-rrd")).arg("events").arg(&out).output().unwrap();
    let events = String::from_utf8_lossy(&events.stdout);
    for (i, kind) in [(0, "sensor-noise"), (1, "command-drop"), (2, "surface-effectiveness")] {
        assert!(events.lines().any(|l| l.contains(&format!("fault/each/{i}-{kind}")) && l.contains("fault starts")), "no start event for fault {i}:\n{events}");
    }
    assert!(events.lines().any(|l| l.contains("fault/each/1-command-drop") && l.contains("fault ends")), "{events}");
}

#[test]
fn turbulence_and_gusts_on_the_bus_fly_bit_for_bit_as_in_one_process() {
    // The Dryden field is drawn by the plant's loop (the same code in one process and on the
    // bus), so the trio flies the same air to the bit; the gusts are logged in both.
    let air = "[turbulence]\nexceedance = \"severe\"\nseed = 4\nstart_s = 2.0\n\
               [[gust]]\nstart_s = 12.0\naxis = \"v\"\namplitude_fps = 15.0\nlength_ft = 2000.0\nhold_ft = 1000.0\n";
    let one = fly("turbulence-reference", air);
    let (out, summary, o) = launch("bus-turbulence", air, "");
    assert!(o.status.success() && summary.completed, "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(one.join("trajectory.csv")).unwrap(), std::fs::read(out.join("trajectory.csv")).unwrap());
    let t = Trajectory::read(&out);
    let (u, v) = (t.column("gust_u_fps"), t.column("gust_v_fps"));
    assert!(u[..tick(2.0)].iter().all(|x| *x == 0.0) && u[tick(2.0)..].iter().any(|x| *x != 0.0), "the field starts at 2 s");
    // The side gust rides on the field: against the same field without it, v_g differs by the
    // 1 − cos profile, 15 ft/s at its hold (the field itself moves a little once the gust has
    // changed the aircraft's speed, which sets the filters' steps).
    let field = Trajectory::read(&fly("turbulence-field-only", &air[..air.find("[[gust]]").unwrap()]));
    let diff: Vec<f64> = v.iter().zip(field.column("gust_v_fps")).map(|(a, b)| a - b).collect();
    assert!(diff[..tick(12.0)].iter().all(|d| *d == 0.0));
    let peak = diff.iter().fold(0.0f64, |m, x| m.max(*x));
    assert!((peak - 15.0).abs() < 0.5, "the gust's peak {peak}");
}

#[test]
fn a_controller_crash_restarts_warm_cold_or_not_as_the_fault_says() {
    let crash = |restart: &str| format!("[[fault]]\nkind = \"controller-crash\"\nstart_s = 15.0\nrestart = \"{restart}\"\nrestart_after_s = 1.5\n");
    let reference = fly("crash-reference", "");
    // Warm: the trajectory goes on as if nothing happened.
    let (out, summary, o) = launch("crash-warm", &crash("warm"), "");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same flight; only the fault mask marks the crash's tick.
    let (a, b) = (Trajectory::read(&reference), Trajectory::read(&out));
    let mask = a.header.iter().position(|h| h == "fault_active").unwrap();
    let without_mask = |t: &Trajectory| t.rows.iter().map(|r| [&r[..mask], &r[mask + 1..]].concat()).collect::<Vec<_>>();
    assert_eq!(without_mask(&a), without_mask(&b));
    assert_eq!(b.column("fault_active").iter().filter(|&&m| m == 1.0).count(), 1);
    let events = &bus_account(&summary).controller_events;
    assert!(events.iter().any(|e| matches!(e, ControllerEvent::Restart { start: Start::Warm, tick: 1500, .. })), "{events:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("crashed as scheduled (fault[0], tick 1500); warm restart in 1.5 s"));
    // The plant waited the restart delay out (the 40 s flight alone takes ~0.2 s).
    assert!(summary.wall_time_s > 1.5, "{summary:?}");
    // Cold: recorded as cold at the fault's tick, and the trajectory changes after it.
    let (out, summary, o) = launch("crash-cold", &crash("cold"), "");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let events = &bus_account(&summary).controller_events;
    assert!(events.iter().any(|e| matches!(e, ControllerEvent::Restart { start: Start::Cold, tick: 1500, .. })), "{events:?}");
    let (a, b) = (Trajectory::read(&reference), Trajectory::read(&out));
    assert_eq!(&a.rows[..1500], &b.rows[..1500]);
    assert_ne!(a.rows[1501..], b.rows[1501..]);
    // None: the plant waits its bus.max_wait_s for a controller, then aborts, and says why.
    let (_, summary, o) = launch("crash-none", &crash("none"), "[bus]\nmax_wait_s = 1.0\n");
    assert_eq!(o.status.code(), Some(3), "aborted");
    assert!(!summary.completed);
    assert!(summary.aborted.as_deref().is_some_and(|a| a.contains("the controller is gone") && a.contains("for tick 1500")), "{summary:?}");
    assert_eq!(summary.ticks, 1500);
}

#[test]
fn a_hung_controller_under_the_hold_policy_and_a_crashed_monitor_are_survived_and_counted() {
    // The hang comes after the monitor's crash: the plant holds through it for ~1 s of wall
    // time, in which the monitor's restart (0.2 s) is due; without it the flight's last 20 s
    // (~0.1 s of wall time) could end before the monitor is back.
    let faults = "[[fault]]\nkind = \"controller-hang\"\nstart_s = 25.0\nduration_s = 1.0\n\
                  [[fault]]\nkind = \"monitor-crash\"\nstart_s = 20.0\nrestart_after_s = 0.2\n";
    let (out, summary, o) = launch("hang-and-monitor", faults, "[bus]\non_controller_silent = \"hold\"\ncontroller_deadline_s = 0.1\n");
    // Flown to the end, but what the crashed monitor had not written is lost: the run says so
    // (exit 5, not completed) and counts it.
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(5), "{e}");
    assert!(!summary.completed && summary.aborted.is_none() && !summary.diverged, "{summary:?}");
    assert!(bus_account(&summary).held_ticks > 0, "{summary:?}");
    // The monitor crashed and came back: every tick is either a row or counted as missed.
    let rows = Trajectory::read(&out).rows.len() as u64;
    assert_eq!(bus_account(&summary).monitor.processes, 2);
    assert_eq!(rows + bus_account(&summary).monitor.ticks_missed, 4001);
    let r = summary.recording.clone().expect("the launcher's count");
    assert_eq!((r.rows, r.lacking), (rows, 4001 - rows), "{summary:?}");
    assert!(e.contains(&format!("the recording lacks {} of the 4001 ticks", 4001 - rows)), "{e}");
    assert!(out.join("recording.1.rrd").exists());
    let log = std::fs::read_to_string(out.join("monitor.log")).unwrap();
    assert_eq!(log.matches("scheduled crash: fault[1] at tick 2000").count(), 1, "{log}");
}

/// A controller that refuses its input (here a stand-in that says why and exits with the
/// refusal code, as controller-proc does for a schedule of another aircraft) ends the run at
/// once with its reason and the refusal code; the plant does not wait out its controller wait,
/// and the run folder's summary says so.
#[test]
fn a_controller_that_refuses_ends_the_run_at_once_with_its_reason() {
    let dir = scratch("refusing-controller");
    let fake_bin = dir.join("bin");
    std::fs::create_dir_all(&fake_bin).unwrap();
    for b in ["plant-proc", "monitor-proc", "simbus"] {
        std::os::unix::fs::symlink(bin(b), fake_bin.join(b)).unwrap();
    }
    let stand_in = fake_bin.join("controller-proc");
    std::fs::write(
        &stand_in,
        "#!/bin/sh\n# writes a refusal to the file after --status, then exits 2\n\
         while [ $# -gt 0 ]; do [ \"$1\" = --status ] && f=$2; shift; done\n\
         printf '{\"state\":\"failed\",\"reason\":\"schedule.json: aircraft x15 expected, got f16\"}' > \"$f\"\nexit 2\n",
    )
    .unwrap();
    std::fs::set_permissions(&stand_in, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let s = scenario(&dir, "");
    let out = dir.join("run");
    let o = Command::new(fake_bin.join("simbus")).arg("run").arg(&s).args(["--viewer", "none", "--no-pin", "--out"]).arg(&out).env("SIMBUS_BIN", &fake_bin).output().unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{log}");
    assert!(log.contains("the controller refused") && log.contains("aircraft x15 expected, got f16"), "{log}");
    // The plant may or may not have written its summary when it was stopped (it starts beside
    // the controller): either way the folder's summary says that nothing flew, and why.
    let s = simbus_tests::summary_of(&out);
    assert_eq!((s.ticks, s.completed), (0, false));
    let end = s.end.expect("the summary says how the run ended");
    assert_eq!((end.exit, end.process.as_str()), (simbus_shared::status::RunExit::Refused, "controller"));
    assert!(end.reason.contains("aircraft x15 expected, got f16"), "{}", end.reason);
    assert_bus_resources_removed(&out, &o);
}
