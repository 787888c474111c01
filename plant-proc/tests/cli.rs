//! The `plant-proc` command line as scripts use it: JSON contracts and error messages.

use serde_json::Value;
use std::process::{Command, Output};

fn plant(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_plant-proc")).args(args).output().expect("plant-proc runs")
}

fn json(args: &[&str]) -> Value {
    let out = plant(args);
    assert!(out.status.success(), "{args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn stderr_of_failure(args: &[&str]) -> String {
    let out = plant(args);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(out.stdout.is_empty(), "nothing on stdout when failing");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn trim_json_has_the_contract_fields() {
    let v = json(&["trim", "--velocity-fps", "1936", "--altitude-ft", "60000", "--json"]);
    for key in ["alpha_deg", "theta_deg", "elevator_deg", "throttle", "mach", "qbar_psf", "residual"] {
        assert!(v[key].is_number(), "missing {key}: {v}");
    }
    assert!((v["mach"].as_f64().unwrap() - 2.0).abs() < 0.01);
    assert!(v["residual"].as_f64().unwrap() < 1e-8);
    // Level flight: θ = α.
    assert!((v["theta_deg"].as_f64().unwrap() - v["alpha_deg"].as_f64().unwrap()).abs() < 1e-9);
}

#[test]
fn linearize_json_has_matrices_eigenvalues_and_modes() {
    let v = json(&["linearize", "--velocity-fps", "1936", "--altitude-ft", "60000", "--json"]);
    assert_eq!(v["states"], serde_json::json!(["alpha", "beta", "p", "q", "r"]));
    assert_eq!(v["inputs"], serde_json::json!(["da", "de", "dr"]));
    let a = v["a"].as_array().unwrap();
    assert!(a.len() == 5 && a.iter().all(|r| r.as_array().unwrap().len() == 5));
    let b = v["b"].as_array().unwrap();
    assert!(b.len() == 5 && b.iter().all(|r| r.as_array().unwrap().len() == 3));
    // α̇ = ... + q: the kinematic 1 in row α, column q (radians and seconds).
    assert!((a[0][3].as_f64().unwrap() - 1.0).abs() < 0.01);
    // Nose-down elevator gives negative pitch acceleration.
    assert!(b[3][1].as_f64().unwrap() < 0.0);
    let eig = v["eigenvalues"].as_array().unwrap();
    assert_eq!(eig.len(), 5);
    assert!(eig.iter().all(|e| e["re"].as_f64().unwrap() < 0.0), "stable airframe at this point: {eig:?}");
    let m = &v["modes"];
    assert!(m["short_period"]["omega_rad_s"].as_f64().unwrap() > 1.0);
    assert!(m["short_period"]["zeta"].is_number());
    assert!(m["dutch_roll"]["omega_rad_s"].is_number() && m["dutch_roll"]["zeta"].is_number());
    assert!(m["roll"]["tau_s"].as_f64().unwrap() > 0.0);
    assert!(m["spiral"]["tau_s"].is_number());
}

#[test]
fn envelope_json_says_which_points_trim_and_why_not() {
    let v = json(&["envelope", "--velocity-fps", "2000:3000:1000", "--altitude-ft", "60000:120000:60000", "--json"]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 4);
    assert_eq!(v["total"], 4);
    let at = |vel: f64, h: f64| pts.iter().find(|p| p["velocity_fps"] == vel && p["altitude_ft"] == h).unwrap();
    assert_eq!(at(2000.0, 60000.0)["trims"], true);
    let no = at(2000.0, 120000.0);
    assert_eq!(no["trims"], false);
    assert!(no["reason"].as_str().unwrap().contains("elevator"), "{no}");
}

#[test]
fn human_output_has_units() {
    let out = plant(&["linearize", "--velocity-fps", "1936", "--altitude-ft", "60000"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for unit in ["deg", "lbf/ft²", "rad/s", "ft/s²"] {
        assert!(text.contains(unit), "no {unit} in:\n{text}");
    }
}

#[test]
fn bad_input_names_the_field_and_the_allowed_range() {
    let e = stderr_of_failure(&["trim", "--velocity-fps", "nan", "--altitude-ft", "60000"]);
    assert!(e.contains("velocity_fps") && e.contains("NaN"), "{e}");
    let e = stderr_of_failure(&["trim", "--velocity-fps", "2000", "--altitude-ft", "inf"]);
    assert!(e.contains("altitude_ft") && e.contains("inf"), "{e}");
    let e = stderr_of_failure(&["trim", "--velocity-fps", "2000", "--altitude-ft", "60000", "--weight-lb", "-15000"]);
    assert!(e.contains("weight_lb") && e.contains("-15000") && e.contains("14000") && e.contains("33500"), "{e}");
    let e = stderr_of_failure(&["trim", "--velocity-fps", "2000", "--altitude-ft", "120000"]);
    assert!(e.contains("no trim") && e.contains("elevator"), "{e}");
    let e = stderr_of_failure(&["envelope", "--velocity-fps", "3000:2000:500"]);
    assert!(e.contains("--velocity-fps"), "{e}");
    assert!(!e.contains("panicked"));
}

/// A plant that no controller ever answers ends the run aborted after its wait, with a summary
/// that says so — no tick flown, no time simulated — and the abort's exit code.
#[test]
fn a_plant_no_controller_answers_aborts_with_no_tick_flown() {
    let out = simbus_tests::scratch("simbus-plant-cli", "no-controller");
    let run_id = simbus_tests::bus_run_id("plant-alone");
    let scenario = simbus_tests::root().join("scenarios/paper-elevator-loss.toml");
    let o =
        Command::new(env!("CARGO_BIN_EXE_plant-proc")).arg("run").arg(&scenario).args(["--run-id", &run_id, "--controller-wait-s", "0.3", "--monitor", "none", "--out"]).arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(simbus_shared::status::RunExit::Aborted.code().into()), "{}", String::from_utf8_lossy(&o.stderr));
    let s = simbus_shared::summary::Summary::read(&out).unwrap();
    assert_eq!((s.ticks, s.sim_time_s, s.completed), (0, 0.0, false));
    assert!(s.aborted.as_deref().is_some_and(|a| a.contains("controller")), "{s:?}");
    let e = stderr_of_failure(&["run", scenario.to_str().unwrap(), "--run-id", &run_id, "--pace=-1", "--out", out.to_str().unwrap()]);
    assert!(e.contains("--pace") && e.contains("-1"), "{e}");
}
