//! The paper's experiment in one process, through the `simbus run --in-process` command:
//! what the adaptive law does after a fault, how it compares with the nominal controller, and
//! the run contract (bit-identical reruns, clean divergence, bad scenarios refused first).

use simbus_shared::scenario::Loss;
use simbus_shared::summary::Summary;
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

fn simbus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simbus")).args(args).current_dir(root()).output().expect("simbus runs")
}

/// Runs a scenario once per (scenario, variant) for the whole test binary. Tests run in
/// parallel and share runs: each key has its own `OnceLock`, so the first test to ask flies it
/// and the others wait for that flight instead of flying it again into the same folder (which
/// would clear the folder under a reader).
type Runs = Mutex<HashMap<(String, String), Arc<OnceLock<PathBuf>>>>;

fn run(scenario: &str, variant: &str) -> PathBuf {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    let key = (scenario.to_string(), variant.to_string());
    let once = RUNS.get_or_init(Default::default).lock().unwrap().entry(key).or_default().clone();
    once.get_or_init(|| {
        let out = scratch(&format!("{scenario}-{variant}"));
        let o = simbus(&["run", &format!("scenarios/{scenario}.toml"), "--in-process", "--controller", variant, "--out", out.to_str().unwrap()]);
        assert!(o.status.code() == Some(0) || o.status.code() == Some(1), "{scenario}/{variant}: {}", String::from_utf8_lossy(&o.stderr));
        out
    })
    .clone()
}

fn summary(dir: &Path) -> Summary {
    Summary::read(dir).unwrap()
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

/// RMS α − α_m after the fault: the paper's controllers report it.
fn alpha_error(s: &Summary) -> f64 {
    s.rms_error_after_fault.alpha_deg.expect("the paper controller reports α − α_m")
}

fn rms_tracking(dir: &Path) -> f64 {
    alpha_error(&summary(dir))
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
    for scenario in ["paper-elevator-loss", "paper-elevator-channel-loss", "elevator-loss-severe", "lateral-loss"] {
        let (nom, ad) = (rms_tracking(&run(scenario, "nominal")), rms_tracking(&run(scenario, "adaptive")));
        eprintln!("{scenario}: RMS α − α_m after the fault: nominal {nom:.3}°, adaptive {ad:.3}°");
        assert!(ad < nom, "{scenario}: adaptive {ad} not below nominal {nom}");
    }
    // At λe = 0.3, beyond the LQR gain margin, the nominal loop loses the command: declared lost
    // when 5,000 ft off the climb (the default lost-track bound), while the augmented one holds
    // it.
    let (nom, ad) = (summary(&run("elevator-loss-severe", "nominal")), summary(&run("elevator-loss-severe", "adaptive")));
    assert!(matches!(nom.divergence, Some(Loss::AltitudeError { limit_ft, value_ft }) if limit_ft == 5_000.0 && value_ft > 5_000.0), "{nom:?}");
    assert!(ad.completed && ad.rms_error_after_fault.h_ft < 2_000.0, "{ad:?}");
    // The right stabilizer at half effectiveness rolls the aircraft with every pitch command:
    // the nominal loop (which regulates p, not bank) rolls over and loses the climb; the
    // adaptive one holds.
    let (nom, ad) = (summary(&run("right-tail-loss", "nominal")), summary(&run("right-tail-loss", "adaptive")));
    assert!(nom.diverged && ad.completed && ad.rms_error_after_fault.h_ft < 2_000.0, "{nom:?}\n{ad:?}");
}

#[test]
fn the_paper_scenario_as_the_paper_words_it_reproduces_its_three_claims() {
    // The right flap at 80 % from 30 s (sec. V-B). 1: the nominal controller alone loses the
    // aircraft — it rolls off (x_p has no bank angle) and is declared lost once 5,000 ft off the
    // climb; 2: the augmented one keeps tracking; 3: adaptive alone is stable but oscillates.
    let (nom, ad, ao) = (run("paper-elevator-loss", "nominal"), run("paper-elevator-loss", "adaptive"), run("paper-elevator-loss", "adaptive-only"));
    let (n, a, o) = (summary(&nom), summary(&ad), summary(&ao));
    assert!(matches!(n.divergence, Some(Loss::AltitudeError { .. })), "{n:?}");
    let lost_at = n.diverged_at_s.unwrap();
    assert!(lost_at > 35.0 && lost_at < 100.0, "lost at {lost_at} s");
    // It rolled: past 90° of bank before it was lost.
    assert!(columns(&nom)["phi_deg"].iter().any(|p| p.abs() > 90.0));
    assert!(a.completed && a.rms_error_after_fault.h_ft < 100.0 && alpha_error(&a) < 0.5 * alpha_error(&n), "{a:?}");
    assert!(o.completed && alpha_error(&o) > 10.0 * alpha_error(&a), "{o:?}");
    // In the symmetric reading (the elevator channel alone at 0.8) the nominal loop keeps the
    // aircraft: a 20 % loss is inside the LQR's gain margin.
    assert!(summary(&run("paper-elevator-channel-loss", "nominal")).completed);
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
    let o = simbus(&["run", "scenarios/paper-elevator-loss.toml", "--in-process", "--controller", "adaptive", "--out", again.to_str().unwrap()]);
    assert!(o.status.success());
    let (a, b) = (std::fs::read(first.join("trajectory.csv")).unwrap(), std::fs::read(again.join("trajectory.csv")).unwrap());
    assert!(a.len() > 1_000_000 && a == b, "trajectories differ");
}

#[test]
fn a_diverging_run_ends_cleanly_with_everything_written() {
    let dir = run("right-tail-loss", "nominal");
    let s = summary(&dir);
    assert!(s.diverged && !s.completed);
    let at = s.diverged_at_s.unwrap();
    assert!(at > 30.0 && at < 160.0);
    assert!(s.divergence_reason.as_deref().unwrap().contains("altitude"));
    let t = &columns(&dir)["t_s"];
    assert!((t[t.len() - 1] - at).abs() < 1e-9, "trajectory ends at {} not {at}", t[t.len() - 1]);
    assert_eq!(s.ticks as usize, t.len());
}

#[test]
fn bad_scenarios_are_refused_before_anything_runs() {
    let base = std::fs::read_to_string(root().join("scenarios/paper-elevator-loss.toml")).unwrap();
    let cases: [(&str, String, &[&str]); 5] = [
        ("unknown-key", base.replace("dt_s = 0.01", "dt_s = 0.01\nwind_kt = 5.0"), &["unknown field", "wind_kt"]),
        ("wrong-type", base.replace("duration_s = 160.0", "duration_s = \"long\""), &["duration_s"]),
        ("zero-dt", base.replace("dt_s = 0.01", "dt_s = 0.0"), &["`dt_s` = 0", "0.001 to 0.05 s"]),
        ("bad-limits", base.replace("limits = \"paper\"", "limits = \"fancy\""), &["fancy", "paper", "aircraft"]),
        ("outside-schedule", base.replace("altitude_ft = 100000.0 }", "altitude_ft = 130000.0 }"), &["command", "covered region"]),
    ];
    for (name, text, needles) in cases {
        let file = scratch(&format!("{name}.toml"));
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, text).unwrap();
        let out = scratch(&format!("{name}-out"));
        let o = simbus(&["run", file.to_str().unwrap(), "--in-process", "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(file.to_str().unwrap()), "{name}: the file is not named: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err}");
        }
        assert!(!out.exists(), "{name}: the run folder was created before the scenario was accepted");
    }
}

/// Flies the paper scenario with `extra` appended (a section of its own) in one process.
fn fly_with(name: &str, base: &str, extra: &str, variant: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join(format!("scenarios/{base}.toml"))).unwrap() + "\n" + extra;
    let file = scratch(&format!("{name}.toml"));
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    std::fs::write(&file, text).unwrap();
    let out = scratch(&format!("{name}-out"));
    let o = simbus(&["run", file.to_str().unwrap(), "--in-process", "--controller", variant, "--out", out.to_str().unwrap()]);
    assert!(o.status.code() == Some(0) || o.status.code() == Some(1), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn turbulence_of_zero_intensity_flies_the_still_air_run_to_the_bit() {
    let still = run("paper-elevator-loss", "adaptive");
    let zero = fly_with("zero-turbulence", "paper-elevator-loss", "[turbulence]\nsigma_fps = 0.0\nseed = 7\n", "adaptive");
    assert_eq!(std::fs::read(still.join("trajectory.csv")).unwrap(), std::fs::read(zero.join("trajectory.csv")).unwrap());
}

#[test]
fn turbulence_moves_the_lateral_states_that_still_air_leaves_at_zero() {
    // Symmetric flight in still air has β = p = r = 0 to rounding (1e-15°); a Dryden field of
    // 5 ft/s makes them move (σ_v/V ≈ 0.1° of β at 3,000 ft/s), and the gusts are in the
    // trajectory.
    let still = columns(&run("paper-no-fault", "adaptive"));
    let rough_dir = fly_with("moderate-no-fault", "paper-no-fault", "[turbulence]\nsigma_fps = 5.0\nseed = 1\n", "adaptive");
    let rough = columns(&rough_dir);
    let max = |c: &HashMap<String, Vec<f64>>, k: &str| c[k].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for k in ["beta_deg", "p_dps", "r_dps"] {
        assert!(max(&still, k) < 1e-9, "{k} in still air: {}", max(&still, k));
        assert!(max(&rough, k) > 0.01, "{k} in turbulence: {}", max(&rough, k));
    }
    let sd = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let v_g = sd(&rough["gust_v_fps"]);
    assert!((v_g - 5.0).abs() < 1.0, "σ of v_g over the run {v_g}");
    assert!(summary(&rough_dir).completed);
    // A discrete gust: an up-gust (negative w_g) of 30 ft/s raises α while it acts.
    let gust = columns(&fly_with("up-gust", "paper-no-fault", "[[gust]]\nstart_s = 40.0\naxis = \"w\"\namplitude_fps = -30.0\nlength_ft = 3000.0\n", "adaptive"));
    let i = gust["t_s"].iter().position(|t| *t >= 40.0).unwrap();
    let (before, during) = (still["alpha_deg"][i], gust["alpha_deg"][i..i + 150].iter().fold(f64::MIN, |m, x| m.max(*x)));
    assert!(during - before > 0.2, "α {before} → {during}");
}
