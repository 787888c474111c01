//! `controller-proc design`: the schedule table contract scripts read.

use serde_json::Value;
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
    let printed: Value = serde_json::from_slice(&o.stdout).unwrap();
    let written: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(printed, written);
    let points = written["points"].as_array().unwrap();
    assert!(points.len() >= 44);
    for p in points {
        for key in ["velocity_fps", "altitude_ft"] {
            assert!(p[key].is_number());
        }
        for key in ["alpha_deg", "elevator_deg", "throttle", "mach"] {
            assert!(p["trim"][key].is_number(), "trim.{key}");
        }
        let dims = |k: &str| (p[k].as_array().unwrap().len(), p[k][0].as_array().unwrap().len());
        assert_eq!(dims("a"), (5, 5));
        assert_eq!(dims("b"), (5, 3));
        assert_eq!(dims("q"), (5, 5));
        assert_eq!(dims("r"), (3, 3));
        assert_eq!(dims("k"), (5, 3));
        assert_eq!(p["eig_a"].as_array().unwrap().len(), 5);
        assert!(p["eig_a_m"].as_array().unwrap().iter().all(|e| e["re"].as_f64().unwrap() < 0.0));
    }
    let inputs = &written["design_inputs"];
    assert!(inputs["weights"]["state_max_rad"].is_array() && inputs["grid"]["velocities_fps"].is_array());
    let a3 = &written["assumption3"];
    assert_eq!(a3["holds"], true);
    assert!(a3["max_p_dot_norm"].as_f64().unwrap() < a3["q0"].as_f64().unwrap());
    let _ = std::fs::remove_file(&out);
}
