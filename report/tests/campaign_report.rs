//! `simbus-report campaign` on a hand-made campaign table whose answers are known.

use simbus_shared::campaign::{CampaignAbout, CampaignMeta, Engine, EngineRun, Mode, ParameterMeta};
use simbus_shared::scenario::Variant;
use std::path::PathBuf;
use std::process::Command;

/// A campaign.json of two controllers and two parameters, written into `dir`.
fn write_meta(dir: &std::path::Path) {
    let param = |name: &str| ParameterMeta { name: name.into(), set: vec![] };
    let meta = CampaignMeta {
        campaign: CampaignAbout {
            name: "hand".into(),
            description: String::new(),
            campaign_file: "hand.toml".into(),
            base: "base.toml".into(),
            controllers: vec![Variant::Nominal, Variant::Adaptive],
            parameters: vec![param("lambda_e"), param("fault_time_s")],
            sample: None,
        },
        mode: Mode::Trio,
        cases: 8,
        finished: 8,
        failed: vec![],
        missing: vec![],
        last_run: Some(EngineRun {
            engine: Engine::Local,
            jobs: Some(2),
            finished_before: 0,
            flown: 8,
            finished_elsewhere: 0,
            failed: 0,
            interrupted: false,
            wall_s: 8.0,
            cases_per_minute: 60.0,
            slurm_jobs: vec![],
        }),
    };
    std::fs::write(dir.join("campaign.json"), serde_json::to_string(&meta).unwrap()).unwrap();
}

const HEADER: &str = "case,controller,lambda_e,fault_time_s,completed,diverged,diverged_at_s,divergence_kind,rms_altitude_error_ft,rms_velocity_error_fps,rms_alpha_error_deg\n";

#[test]
fn the_report_states_each_controllers_smallest_surviving_size_and_its_cost() {
    let dir: PathBuf = simbus_tests::scratch("simbus-report-campaign", "hand");
    std::fs::create_dir_all(&dir).unwrap();
    write_meta(&dir);
    // nominal survives λe = 0.8 only; adaptive survives down to 0.4 at both times.
    let mut csv = String::from(HEADER);
    for (c, l, t, ok, rms) in [
        ("nominal", 0.8, 10, true, 0.3),
        ("nominal", 0.8, 30, true, 0.5),
        ("nominal", 0.4, 10, false, 0.0),
        ("nominal", 0.4, 30, false, 0.0),
        ("adaptive", 0.8, 10, true, 0.1),
        ("adaptive", 0.8, 30, true, 0.2),
        ("adaptive", 0.4, 10, true, 0.6),
        ("adaptive", 0.4, 30, true, 1.0),
    ] {
        // The early loss is lost track, the later one a divergence in β.
        let (at, kind) = match (ok, t) {
            (true, _) => (String::new(), ""),
            (false, 10) => (format!("{}", t + 7), "altitude-error"),
            (false, _) => (format!("{}", t + 7), "beta"),
        };
        csv += &format!("{c}__{l}__{t},{c},{l},{t},{ok},{},{at},{kind},{},1.0,{rms}\n", !ok, rms * 100.0);
    }
    std::fs::write(dir.join("campaign.csv"), csv).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_simbus-report")).arg("campaign").arg(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    // Boundary rows: nominal from 0.8 (mean RMS α 0.4, h 40), adaptive from 0.4 (mean 0.8, 80).
    assert!(md.contains("| nominal | 0.8 | 0.8 | 0.400 | 40.0 | 1.0 |"), "{md}");
    assert!(md.contains("| adaptive | 0.4 | 0.4 | 0.800 | 80.0 | 1.0 |"), "{md}");
    assert!(md.contains("| 0.4 | ✗ 17 (track) | ✗ 37 (β) |"), "{md}");
    // The outcome table tells lost track from divergence.
    assert!(md.contains("| nominal | 4 | 2 | 1 | 1 | 0 |"), "{md}");
    for f in ["boundary.png", "rms_alpha.png", "rms_altitude.png", "map_nominal.png", "map_adaptive.png"] {
        assert!(dir.join(f).metadata().map(|m| m.len() > 1000).unwrap_or(false), "{f}");
    }
}

/// A table that is not the campaign's (a controller campaign.json does not list), or with a
/// cell that is not what its column holds, is refused with the file, the row and the column —
/// never drawn as if the case had been lost.
#[test]
fn a_table_of_another_campaign_or_with_a_bad_cell_is_refused_naming_row_and_column() {
    let dir: PathBuf = simbus_tests::scratch("simbus-report-campaign", "bad");
    std::fs::create_dir_all(&dir).unwrap();
    write_meta(&dir);
    let report = |rows: &str| {
        std::fs::write(dir.join("campaign.csv"), format!("{HEADER}{rows}")).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_simbus-report")).arg("campaign").arg(&dir).output().unwrap();
        assert!(!o.status.success(), "{rows}: accepted");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = report("x,adaptive-only,0.8,10,true,false,,,1,1,1\n");
    assert!(e.contains("campaign.csv: row 2 column `controller`") && e.contains("adaptive-only") && e.contains("nominal, adaptive"), "{e}");
    let e = report("x,nominal,0.8,10,yes,false,,,1,1,1\n");
    assert!(e.contains("row 2 column `completed`") && e.contains("\"yes\", expected true or false"), "{e}");
    let e = report("x,nominal,0.8,10,true,false,,,1,1,1\nx,nominal,0.4,10,true,false,,,1,1,\n");
    assert!(e.contains("row 3 column `rms_alpha_error_deg`") && e.contains("not a number"), "{e}");
}
