//! `controller-proc design`: the schedule file, typed as every reader reads it.

use control::design_file::DesignFile;
use simbus_shared::scenario::LimitSet;
use std::path::Path;
use std::process::Command;

#[test]
fn design_writes_the_table_with_every_design_input() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let out = std::env::temp_dir().join(format!("simbus-design-{}.json", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_controller-proc"))
        .args(["design", "--scenario", "scenarios/paper-elevator-loss.toml", "--out", out.to_str().unwrap(), "--json"])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = DesignFile::read(&out).unwrap();
    // What it prints is what it writes.
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, serde_json::to_value(&written).unwrap());
    assert!(written.points.len() >= 44);
    for p in &written.points {
        assert!(p.velocity_fps.is_finite() && p.altitude_ft.is_finite() && p.trim.mach > 0.0);
        let dims = |m: &Vec<Vec<f64>>| (m.len(), m[0].len());
        assert_eq!((dims(&p.a), dims(&p.b), dims(&p.q), dims(&p.r), dims(&p.k)), ((5, 5), (5, 3), (5, 5), (3, 3), (5, 3)));
        assert_eq!(p.eig_a.len(), 5);
        assert!(p.eig_a_m.iter().all(|e| e.re < 0.0));
    }
    assert_eq!((written.design_inputs.weight_lb, written.design_inputs.limits), (15_560.0, Some(LimitSet::Paper)));
    let a3 = written.assumption3.unwrap();
    assert!(a3.holds && a3.max_p_dot_norm < a3.q0);
    // The file's schedule is the one the design made, to the bit (a controller that loads it flies
    // as one that designed it).
    let model = sim::plant::model(15_560.0, LimitSet::Paper).unwrap();
    let fresh = control::schedule::Schedule::design(&model, control::schedule::Grid::default(), control::schedule::Weights::default());
    assert_eq!(serde_json::to_string(&written.schedule).unwrap(), serde_json::to_string(&fresh).unwrap());
    // Was: the record's gains edited without the schedule's were read, and reported gains that
    // did not fly.
    let mut edited: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    edited["points"][3]["k"][0][0] = serde_json::json!(1e300);
    let e = DesignFile::parse(&edited.to_string(), &out).unwrap_err().to_string();
    assert!(e.contains(&out.display().to_string()) && e.contains("points[3].k") && e.contains("edited in one place"), "{e}");
    let _ = std::fs::remove_file(&out);
}
