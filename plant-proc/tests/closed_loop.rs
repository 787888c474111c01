//! The paper's experiment in one process, through the `plant-proc run --in-process` command:
//! what the adaptive law does after a fault, how it compares with the nominal controller, and
//! the run contract (bit-identical reruns, clean divergence, bad scenarios refused first).

use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, Mutex, OnceLock};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    simbus_tests::scratch("simbus-closed-loop", name)
}

fn plant(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_plant-proc")).args(args).current_dir(root()).output().expect("plant-proc runs")
}

/// Runs a scenario once per (scenario, variant) for the whole test binary. Tests run in
/// parallel and share runs: each key has its own `OnceLock`, so the first test to ask flies it
/// and the others wait for that flight instead of flying it again into the same folder (which
/// would clear the folder under a reader).
fn run(scenario: &str, variant: &str) -> PathBuf {
    static RUNS: OnceLock<Mutex<HashMap<(String, String), Arc<OnceLock<PathBuf>>>>> = OnceLock::new();
    let key = (scenario.to_string(), variant.to_string());
    let once = RUNS.get_or_init(Default::default).lock().unwrap().entry(key).or_default().clone();
    once.get_or_init(|| {
        let out = scratch(&format!("{scenario}-{variant}"));
        let o = plant(&["run", &format!("scenarios/{scenario}.toml"), "--in-process", "--controller", variant, "--out", out.to_str().unwrap()]);
        assert!(o.status.code() == Some(0) || o.status.code() == Some(1), "{scenario}/{variant}: {}", String::from_utf8_lossy(&o.stderr));
        out
    })
    .clone()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn num(v: &Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |x, p| &x[*p]).as_f64().unwrap_or_else(|| panic!("{path:?} in {v}"))
}

/// Columns of a trajectory.csv by name.
fn columns(dir: &Path) -> HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut cols: HashMap<String, Vec<f64>> = header.iter().map(|h| (h.to_string(), vec![])).collect();
    for l in lines {
        for (h, v) in header.iter().zip(l.split(',')) {
            cols.get_mut(*h).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

fn rms_tracking(dir: &Path) -> f64 {
    num(&summary(dir), &["rms_error_after_fault", "alpha_deg"])
}

#[test]
fn after_the_fault_the_tracking_error_grows_and_theta_moves() {
    let (fault, clean) = (columns(&run("paper-elevator-loss", "adaptive")), columns(&run("paper-no-fault", "adaptive")));
    let t = &fault["t_s"];
    let window = |lo: f64, hi: f64| t.iter().enumerate().filter(move |(_, x)| **x >= lo && **x < hi).map(|(i, _)| i);
    // Before the fault the two runs are the same run, to the bit.
    for i in window(0.0, 30.0) {
        assert_eq!(fault["theta_norm"][i], clean["theta_norm"][i]);
        assert_eq!(fault["alpha_deg"][i], clean["alpha_deg"][i]);
    }
    // After it, e is larger than in the clean run and θ departs from the clean run's θ.
    let mean = |c: &[f64], lo, hi| window(lo, hi).map(|i| c[i]).sum::<f64>() / window(lo, hi).count() as f64;
    let (e_fault, e_clean) = (mean(&fault["e_norm"], 30.0, 40.0), mean(&clean["e_norm"], 30.0, 40.0));
    assert!(e_fault > 1.5 * e_clean, "‖e‖ after the fault {e_fault} vs without {e_clean}");
    let departure = window(30.0, 60.0).map(|i| (fault["theta_norm"][i] - clean["theta_norm"][i]).abs()).fold(0.0, f64::max);
    assert!(departure > 0.005, "θ barely moved: {departure}");
}

#[test]
fn adaptive_tracks_the_reference_model_better_than_nominal_after_faults() {
    for scenario in ["paper-elevator-loss", "elevator-loss-severe", "lateral-loss"] {
        let (nom, ad) = (rms_tracking(&run(scenario, "nominal")), rms_tracking(&run(scenario, "adaptive")));
        eprintln!("{scenario}: RMS α − α_m after the fault: nominal {nom:.3}°, adaptive {ad:.3}°");
        assert!(ad < nom, "{scenario}: adaptive {ad} not below nominal {nom}");
    }
    // At λe = 0.3, beyond the LQR gain margin, the nominal loop loses the command; the
    // augmented one holds it (within the report's 2,000 ft "lost" line, on a 50,000 ft climb).
    let h = |v| num(&summary(&run("elevator-loss-severe", v)), &["rms_error_after_fault", "h_ft"]);
    assert!(h("nominal") > 5_000.0 && h("adaptive") < 2_000.0, "RMS h: nominal {}, adaptive {}", h("nominal"), h("adaptive"));
    // The right stabilizer at half effectiveness rolls the aircraft with every pitch command:
    // the nominal loop (which regulates p, not bank) rolls over and falls; the adaptive one holds.
    let (nom, ad) = (summary(&run("right-tail-loss", "nominal")), summary(&run("right-tail-loss", "adaptive")));
    assert_eq!(nom["diverged"], true);
    assert_eq!(ad["diverged"], false);
    assert!(num(&ad, &["rms_error_after_fault", "h_ft"]) < 2_000.0);
}

#[test]
fn without_a_fault_adaptive_stays_close_to_nominal() {
    let (nom, ad) = (columns(&run("paper-no-fault", "nominal")), columns(&run("paper-no-fault", "adaptive")));
    let max_diff = |c: &str| nom[c].iter().zip(&ad[c]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let (dh, dv, da) = (max_diff("altitude_ft"), max_diff("velocity_fps"), max_diff("alpha_deg"));
    eprintln!("no fault, adaptive vs nominal: max |Δh| {dh:.1} ft, |ΔV| {dv:.2} ft/s, |Δα| {da:.3}°");
    assert!(dh < 300.0 && dv < 20.0 && da < 0.5, "Δh {dh}, ΔV {dv}, Δα {da}");
}

#[test]
fn same_scenario_same_binary_gives_a_bit_identical_trajectory() {
    let first = run("paper-elevator-loss", "adaptive");
    let again = scratch("paper-elevator-loss-adaptive-again");
    let o = plant(&["run", "scenarios/paper-elevator-loss.toml", "--in-process", "--controller", "adaptive", "--out", again.to_str().unwrap()]);
    assert!(o.status.success());
    let (a, b) = (std::fs::read(first.join("trajectory.csv")).unwrap(), std::fs::read(again.join("trajectory.csv")).unwrap());
    assert!(a.len() > 1_000_000 && a == b, "trajectories differ");
}

#[test]
fn a_diverging_run_ends_cleanly_with_everything_written() {
    let dir = run("right-tail-loss", "nominal");
    let s = summary(&dir);
    assert_eq!(s["diverged"], true);
    assert_eq!(s["completed"], false);
    let at = num(&s, &["diverged_at_s"]);
    assert!(at > 30.0 && at < 160.0);
    assert!(s["divergence_reason"].as_str().unwrap().contains("altitude"));
    let t = &columns(&dir)["t_s"];
    assert!((t[t.len() - 1] - at).abs() < 1e-9, "trajectory ends at {} not {at}", t[t.len() - 1]);
    assert_eq!(num(&s, &["ticks"]) as usize, t.len());
}

#[test]
fn bad_scenarios_are_refused_before_anything_runs() {
    let base = std::fs::read_to_string(root().join("scenarios/paper-elevator-loss.toml")).unwrap();
    let cases: [(&str, String, &[&str]); 5] = [
        ("unknown-key", base.replace("dt_s = 0.01", "dt_s = 0.01\nwind_kt = 5.0"), &["unknown field", "wind_kt"]),
        ("wrong-type", base.replace("duration_s = 160.0", "duration_s = \"long\""), &["duration_s"]),
        ("zero-dt", base.replace("dt_s = 0.01", "dt_s = 0.0"), &["`dt_s` = 0", "greater than 0"]),
        ("bad-limits", base.replace("limits = \"paper\"", "limits = \"fancy\""), &["fancy", "paper", "aircraft"]),
        ("outside-schedule", base.replace("altitude_ft = 100000.0 }", "altitude_ft = 130000.0 }"), &["command", "covered region"]),
    ];
    for (name, text, needles) in cases {
        let file = scratch(&format!("{name}.toml"));
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, text).unwrap();
        let out = scratch(&format!("{name}-out"));
        let o = plant(&["run", file.to_str().unwrap(), "--in-process", "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(file.to_str().unwrap()), "{name}: the file is not named: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err}");
        }
        assert!(!out.exists(), "{name}: the run folder was created before the scenario was accepted");
    }
}
