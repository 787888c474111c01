//! The 6-DOF core — the equations of motion and RK4 of `flight::eom`, the check cases' Earths of
//! `flight::ellipsoid` seen through `flight::earth_frame`, the U.S. 1976 atmosphere, and NASA's
//! DAVE-ML vehicles evaluated by `daveml` — flown through NASA's atmospheric check cases 1–10
//! (NASA/TM-2015-218675) from their scenarios (`checkcases/NN.toml`, through `sim::fly` as every
//! run) and measured against the published outputs of the simulations that flew them
//! (`checkcases/reference`): on every case and compared variable, simbus is no farther from the
//! simulations' median trace than the farthest of them, or is one of the named exceptions
//! (`simbus::nesc::EXCEPTIONS`, each pinned to the one simulation it agrees with instead).
//!
//! The vehicles are the package's files, unchanged (`models/nesc`): the brick's and the
//! cannonball's inertia and aerodynamics, with the cases' own changes to them (case 1's sphere
//! and cases 2–3's brick have no drag; case 2's brick no damping either).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// `simbus run SCENARIO --out DIR/NAME --viewer none EXTRA…`, which must complete; its trajectory.
fn fly_to_the_end(dir: &Path, scenario: &Path, name: &str, extra: &[&str]) -> String {
    let bin = simbus_tests::bin("simbus");
    let o = Command::new(&bin).arg("run").arg(scenario).arg("--out").arg(dir.join(name)).args(["--viewer", "none"]).args(extra).env("SIMBUS_BIN", bin.parent().unwrap()).output().unwrap();
    assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(dir.join(name).join("trajectory.csv")).unwrap()
}

/// A trajectory's rows without its `fault_active` column (which marks a crash's tick).
fn without_fault_column(t: &str) -> Vec<String> {
    let at = t.lines().next().unwrap().split(',').position(|c| c == "fault_active").unwrap();
    t.lines().map(|l| l.split(',').enumerate().filter(|(i, _)| *i != at).map(|(_, v)| v).collect::<Vec<_>>().join(",")).collect()
}

#[test]
fn check_cases_1_to_10_fly_from_their_scenarios_no_farther_from_the_simulations_consensus_than_the_farthest_of_them() {
    let dir = root().join("checkcases");
    let mut checks = vec![];
    for case in simbus::nesc::CASES {
        let c = simbus::nesc::check_case(&dir, case).unwrap();
        assert!(c.distances.len() >= 15, "case {case}: only {} variables compared", c.distances.len());
        // 30 s on the published 0.1 s grid.
        assert!(c.trace.columns.values().all(|v| v.len() == 301), "case {case}");
        checks.push(c);
    }
    let table = simbus::nesc::table(&checks);
    eprintln!("{table}");
    let missed: Vec<String> = checks.iter().flat_map(|c| c.missed.iter().map(move |m| format!("{} {} ({})", c.case, m.variable, m.why))).collect();
    assert!(missed.is_empty(), "farther than the farthest simulation: {missed:?}\n{table}");
    let pairs: usize = checks.iter().map(|c| c.distances.len()).sum();
    let met: usize = checks.iter().map(|c| c.distances.iter().filter(|d| d.meets()).count()).sum();
    assert_eq!((pairs, met), (230, 225), "{table}");
}

/// A dropped sphere without drag over WGS-84 (case 1) falls as gravity alone says: after 30 s
/// its speed is ∫g dt with g from J2 gravitation at the equator, ~32.09 ft/s² at 30,000 ft
/// (NIMA TR8350.2), so ~963 ft/s down and nothing north; its longitude is 0 over the turning
/// Earth only because the case's body turns with it (dropped at rest relative to the ground).
#[test]
fn a_dropped_sphere_without_drag_falls_as_gravity_alone_says() {
    let t = simbus::nesc::fly(&root().join("checkcases/01.toml")).unwrap();
    let last = |name: &str| t.columns[name][300].unwrap();
    let g = &t.columns["localGravity_ft_s2"];
    let mean_g = g.iter().map(|v| v.unwrap()).sum::<f64>() / g.len() as f64;
    assert!((32.0..32.2).contains(&mean_g), "{mean_g}");
    // Down speed over the ground: the gravitation's integral, less the centripetal part of the
    // turning frame (ω² r ≈ 0.11 ft/s² at the equator), within a percent.
    let down = last("feVelocity_ft_s_Z");
    assert!((down - 30.0 * (mean_g - 0.1113)).abs() < 0.01 * down, "{down}");
    assert!(last("feVelocity_ft_s_X").abs() < 1e-6, "no north speed: {}", last("feVelocity_ft_s_X"));
}

#[test]
fn simbus_check_nesc_prints_the_table_keeps_each_cases_trace_in_the_check_cases_columns_and_refuses_an_unknown_case() {
    let out = std::env::temp_dir().join(format!("simbus-nesc-{}", std::process::id()));
    let simbus = simbus_tests::bin("simbus");
    let o = Command::new(&simbus).args(["check", "nesc", "1", "08", "--out"]).arg(&out).current_dir(root()).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("01   altitudeMsl_ft") && text.contains("08   feVelocity_ft_s_Y"), "{text}");
    let csv = std::fs::read_to_string(out.join("08.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for c in [
        "time",
        "altitudeMsl_ft",
        "latitude_deg",
        "longitude_deg",
        "feVelocity_ft_s_X",
        "eulerAngle_deg_Yaw",
        "bodyAngularRateWrtEi_deg_s_Roll",
        "localGravity_ft_s2",
        "airDensity_slug_ft3",
        "speedOfSound_ft_s",
        "mach",
    ] {
        assert!(header.contains(&c), "{c} not in {header:?}");
    }
    assert_eq!(csv.lines().count(), 302);
    assert!(!out.join("02.csv").exists());
    let o = Command::new(&simbus).args(["check", "nesc", "14"]).current_dir(root()).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("\"14\"") && e.contains("01, 02, 03, 04, 05, 06, 07, 08, 09, 10, 11"), "{e}");
    // Was (the fourteenth session): a file of the user's under a case's name was written over.
    std::fs::write(out.join("01.csv"), "the user's own\n").unwrap();
    let o = Command::new(&simbus).args(["check", "nesc", "1", "--out"]).arg(&out).current_dir(root()).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("01.csv: exists and is not a check-case trace"), "{e}");
    assert_eq!(std::fs::read_to_string(out.join("01.csv")).unwrap(), "the user's own\n");
    // Its own trace it writes again.
    let o = Command::new(&simbus).args(["check", "nesc", "08", "--out"]).arg(&out).current_dir(root()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&out);
}

/// Was (the seventh hostile session): case 1 given drag and then `--out` its own reference folder
/// passed on the second check (simbus's trace read as a seventh simulation), and so did the drag
/// case flown 0.1 s (compared over what it flew). The check's inputs are not its outputs, only
/// the published `sim_*.csv` are simulations, and a case flies the published span.
#[test]
fn check_nesc_never_compares_simbus_with_itself_nor_over_less_than_the_published_span() {
    let cases = std::env::temp_dir().join(format!("simbus-nesc-cases-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cases);
    std::fs::create_dir_all(cases.join("reference/01")).unwrap();
    for f in std::fs::read_dir(root().join("checkcases/reference/01")).unwrap().flatten() {
        std::fs::copy(f.path(), cases.join("reference/01").join(f.file_name())).unwrap();
    }
    let case = std::fs::read_to_string(root().join("checkcases/01.toml")).unwrap().replace("../models", &root().join("models").display().to_string());
    let with_drag = case.replace("CD = 0.0", "");
    assert_ne!(with_drag, case, "case 1 sets CD = 0.0");
    std::fs::write(cases.join("01.toml"), &with_drag).unwrap();
    let simbus = simbus_tests::bin("simbus");
    // `check nesc 01 --cases-dir CASES --out OUT`, which must be refused as inside the cases.
    let refused_inside = |cases_dir: &Path, out: &Path| {
        let o = Command::new(&simbus).args(["check", "nesc", "01", "--cases-dir"]).arg(cases_dir).arg("--out").arg(out).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(2) && e.contains("inside --cases-dir"), "{}: {e}", out.display());
    };
    refused_inside(&cases, &cases.join("reference/01"));
    assert!(!cases.join("reference/01/01.csv").exists());
    // Was (the fifteenth session): a refused --out not yet made was made first, a folder among
    // the reference data that broke every later check.
    refused_inside(&cases, &cases.join("reference/01/sim_07.csv"));
    assert!(!cases.join("reference/01/sim_07.csv").exists(), "the refused --out was made");
    // Was (the eighteenth session): a cases folder of links to the cases and their reference
    // data let --out land among the data the links lead to.
    let linked = std::env::temp_dir().join(format!("simbus-nesc-linked-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&linked);
    std::fs::create_dir_all(&linked).unwrap();
    for name in ["01.toml", "reference"] {
        std::os::unix::fs::symlink(cases.join(name), linked.join(name)).unwrap();
    }
    refused_inside(&linked, &cases.join("reference/01"));
    assert!(!cases.join("reference/01/01.csv").exists());
    // And (the nineteenth session) a link one level down: the case's own reference folder.
    std::fs::remove_file(linked.join("reference")).unwrap();
    std::fs::create_dir_all(linked.join("reference")).unwrap();
    std::os::unix::fs::symlink(cases.join("reference/01"), linked.join("reference/01")).unwrap();
    refused_inside(&linked, &cases.join("reference/01"));
    assert!(!cases.join("reference/01/01.csv").exists());
    let _ = std::fs::remove_dir_all(&linked);
    // And (the twentieth) through a name not yet made and back: nothing made, nothing written.
    refused_inside(&cases, &cases.join("reference/zz/../01"));
    assert!(!cases.join("reference/zz").exists() && !cases.join("reference/01/01.csv").exists());
    // Planted by hand: not a simulation either.
    let drag = simbus::nesc::fly(&cases.join("01.toml")).unwrap();
    std::fs::write(cases.join("reference/01/01.csv"), simbus::nesc::csv(&drag)).unwrap();
    let c = simbus::nesc::check_case(&cases, "01").unwrap();
    assert!(!c.missed.is_empty(), "the drag case meets the target against itself");
    std::fs::write(cases.join("01.toml"), with_drag.replace("duration_s = 30.0", "duration_s = 0.1")).unwrap();
    let e = simbus::nesc::check_case(&cases, "01").err().expect("a case flown 0.1 s of 30 is refused").to_string();
    assert!(e.contains("flies 0.1 s") && e.contains("30.0 s"), "{e}");
    let _ = std::fs::remove_dir_all(&cases);
}

/// A model that computes NaN in flight fails the run as the plant's model (exit 4, `failed`),
/// not as the aircraft lost (was: "lost at 0.01 s: plant: non-finite state").
#[test]
fn a_dave_ml_model_computing_nan_fails_the_run_as_the_model_not_as_a_lost_flight() {
    let dir = std::env::temp_dir().join(format!("simbus-nan-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let doc = |body: &str| format!("<?xml version=\"1.0\"?>\n<DAVEfunc xmlns=\"http://daveml.org/2010/DAVEML\">\n<fileHeader name=\"nan\"/>\n{body}\n</DAVEfunc>\n");
    let constant = |id: &str, units: &str, v: f64| format!("<variableDef name=\"{id}\" varID=\"{id}\" units=\"{units}\" initialValue=\"{v}\"/>\n");
    let nan = "<variableDef name=\"CD\" varID=\"CD\" units=\"nd\"><calculation><math><apply><divide/><cn>0</cn><cn>0</cn></apply></math></calculation></variableDef>\n";
    std::fs::write(dir.join("aero.dml"), doc(&(constant("SWING", "ft2", 2.0) + nan))).unwrap();
    std::fs::write(dir.join("inertia.dml"), doc(&(constant("XMASS", "slug", 1.0) + &constant("XIXX", "slugft2", 1.0) + &constant("XIYY", "slugft2", 1.0) + &constant("XIZZ", "slugft2", 1.0))))
        .unwrap();
    let scenario = dir.join("nan.toml");
    std::fs::write(
        &scenario,
        "name = \"nan\"\nduration_s = 1.0\ndt_s = 0.01\n[aircraft.daveml]\naero = \"aero.dml\"\ninertia = \"inertia.dml\"\n[start]\nlatitude_deg = 0.0\nlongitude_deg = 0.0\naltitude_ft = 30000.0\nvelocity_ned_fps = [500.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let p = sim::Prepared::load(&scenario).unwrap();
    let s = simbus::in_process::fly_uncommanded(&p, &mut sim::sink::Discard, &std::sync::atomic::AtomicBool::new(false)).unwrap();
    let end = s.end.as_ref().expect("the run says who ended it");
    assert_eq!((end.exit, end.process.as_str()), (simbus_shared::status::RunExit::ProcessFailed, "plant"), "{end:?}");
    assert!(end.reason.contains("the model \"nan\" failed") && !s.diverged, "{s:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// NASA's F-16 flown by the package's own control laws, given as data (F16_control.dml,
/// F16_gnc.dml, unchanged): cases 13.1–13.4 under the autopilot (an altitude, a speed and a
/// heading step, a 2,000 ft lateral offset) and 15–16 under the navigator (circles round the
/// North Pole and round the Equator's crossing of the date line), each over its whole published
/// span against sims 02, 04 and 05: every variable within the farthest simulation's distance
/// from their median, but the named exceptions (the variables only two published, where simbus
/// flies with sim_05).
#[test]
fn the_f16_under_its_own_autopilot_and_navigator_meets_cases_13_15_and_16() {
    for (case, seconds) in [("13p1", 20), ("13p2", 20), ("13p3", 30), ("13p4", 60), ("15", 180), ("16", 180)] {
        let c = simbus::nesc::check_case(&root().join("checkcases"), case).unwrap();
        assert!(c.trace.columns.values().all(|v| v.len() == 10 * seconds + 1), "case {case}: {seconds} s on the 0.1 s grid");
        assert_eq!(c.distances.len(), 20, "case {case}");
        assert!(c.missed.is_empty(), "case {case}: {}", simbus::nesc::table(std::slice::from_ref(&c)));
        let excepted: Vec<&str> = simbus::nesc::EXCEPTIONS.iter().filter(|e| e.case == case).map(|e| e.variable).collect();
        for d in c.distances.iter().filter(|d| !d.meets()) {
            assert!(excepted.contains(&d.variable.as_str()), "case {case}: {} misses and is no named exception", d.variable);
        }
    }
    // The step flew: 13.1 climbs its 100 ft.
    let c = simbus::nesc::check_case(&root().join("checkcases"), "13p1").unwrap();
    let h = &c.trace.columns["altitudeMsl_ft"];
    let last = h.last().copied().flatten().unwrap();
    assert!((last - 10_113.0).abs() < 2.0, "13.1 ends at {last} ft");
}

/// The autopilot as data flies through the trio as in one process, to the bit, and a crashed
/// controller process restarted warm from its checkpoint (the law's start values, its
/// cross-track distance, its trims) flies on as if it had not crashed: case 13.4's lateral
/// offset, cut to 25 s, its crash at 22 s, after the step.
#[test]
fn the_autopilot_as_data_flies_the_trio_to_the_bit_and_survives_a_warm_restart() {
    let dir = std::env::temp_dir().join(format!("simbus-nesc-13p4-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(root().join("checkcases/13p4.toml")).unwrap().replace("../models", &root().join("models").display().to_string()).replace("duration_s = 60.0", "duration_s = 25.0");
    std::fs::write(dir.join("short.toml"), &text).unwrap();
    let crash = "\n[[fault]]\nkind = \"controller-crash\"\nstart_s = 22.0\nrestart = \"warm\"\nrestart_after_s = 0.2\n";
    std::fs::write(dir.join("crash.toml"), text + crash).unwrap();
    let alone = fly_to_the_end(&dir, &dir.join("short.toml"), "alone", &["--in-process"]);
    assert!(alone.lines().next().unwrap().contains("law_latoffset"), "the law's telemetry");
    assert!(alone == fly_to_the_end(&dir, &dir.join("short.toml"), "trio", &[]), "the trio's autopilot flew another flight");
    let crashed = fly_to_the_end(&dir, &dir.join("crash.toml"), "crashed", &[]);
    let sm = simbus_shared::summary::Summary::read(&dir.join("crashed")).unwrap();
    assert_eq!(sm.controller_restarts, 1, "{sm:?}");
    // Every column to the bit but `fault_active`, which marks the crash's tick.
    assert!(without_fault_column(&crashed) == without_fault_column(&alone), "the warm restart flew another flight");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Was (the sixteenth session): a law the scenario wires wrong was refused only once the run's
/// folder was made (its copies, an empty trajectory, no summary left in it), naming the copy.
#[test]
fn a_law_wired_wrong_is_refused_before_the_run_folder_is_made_naming_the_users_file() {
    let dir = std::env::temp_dir().join(format!("simbus-law-wiring-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("checkcases/13p1.toml")).unwrap().replace("../models", &root().join("models").display().to_string());
    let scenario = dir.join("wrong.toml");
    std::fs::write(&scenario, text.replace("pedal = 0.0,", "pedal = 0.0, nope = 1.0,")).unwrap();
    let bin = simbus_tests::bin("simbus");
    for extra in [&["--in-process"][..], &[]] {
        let out = dir.join(format!("run{}", extra.len()));
        let o = Command::new(&bin).arg("run").arg(&scenario).arg("--out").arg(&out).args(["--viewer", "none"]).args(extra).env("SIMBUS_BIN", bin.parent().unwrap()).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(&scenario.display().to_string()) && e.contains("controller.daveml.set.nope"), "{e}");
        assert!(!out.exists(), "the refused run made its folder");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A model file given under the wrong key (the aerodynamics as the engine, the engine as the
/// inertia) is refused naming that key and its file (was: the model's name and an input only).
#[test]
fn a_model_file_given_as_another_part_is_refused_naming_its_key_and_file() {
    let dir = std::env::temp_dir().join(format!("simbus-wrong-part-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("checkcases/11.toml")).unwrap().replace("../models", &root().join("models").display().to_string());
    for (key, from, to, words) in [("propulsion", "F16_prop.dml", "F16_aero.dml", "input vt"), ("inertia", "F16_inertia.dml", "F16_prop.dml", "no input CG_PCT_MAC")] {
        let scenario = dir.join(format!("{key}.toml"));
        std::fs::write(&scenario, text.replace(from, to)).unwrap();
        let e = format!("{:#}", sim::Prepared::load(&scenario).err().unwrap_or_else(|| panic!("{key}: flown")));
        assert!(e.contains(&format!("aircraft.daveml.{key} = ")) && e.contains(to) && e.contains(&format!("as its {key} model")) && e.contains(words), "{key}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// NASA's F-16 (its aerodynamics, inertia with the check cases' centre of mass, and engine, the
/// package's files unchanged) flies from a scenario, in one process and through the trio to
/// the bit, and its run folder keeps the three models it flew.
#[test]
fn the_nasa_f16_flies_from_a_scenario_in_one_process_and_through_the_trio_alike() {
    let dir = std::env::temp_dir().join(format!("simbus-f16-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let models = root().join("models/nesc/f16");
    let scenario = dir.join("f16.toml");
    std::fs::write(
        &scenario,
        format!(
            "name = \"f16\"\nduration_s = 2.0\ndt_s = 0.005\n[aircraft.daveml]\naero = \"{m}/F16_aero.dml\"\ninertia = \"{m}/F16_inertia.dml\"\npropulsion = \"{m}/F16_prop.dml\"\n\
             inertia_set = {{ CG_PCT_MAC = 25.0 }}\n[start]\nlatitude_deg = 36.01916667\nlongitude_deg = -75.67444444\naltitude_ft = 10013.0\nvelocity_ned_fps = [400.0, 400.0, 0.0]\n\
             pitch_deg = 2.635085\nheading_deg = 45.0\n[divergence]\nmin_altitude_ft = 0.0\n",
            m = models.display()
        ),
    )
    .unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_simbus"));
    let fly = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let o = Command::new(bin).arg("run").arg(&scenario).arg("--out").arg(&out).args(["--viewer", "none"]).args(extra).env("SIMBUS_BIN", bin.parent().unwrap()).output().unwrap();
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        for copy in ["aircraft_aero.dml", "aircraft_inertia.dml", "aircraft_propulsion.dml"] {
            assert!(out.join(copy).is_file(), "{name}: no {copy}");
        }
        std::fs::read_to_string(out.join("trajectory.csv")).unwrap()
    };
    let alone = fly("in-process", &["--in-process"]);
    let trio = fly("trio", &[]);
    assert_eq!(alone.lines().count(), 402);
    assert!(alone == trio, "the trio's F-16 flew another flight than the one process's");
    let _ = std::fs::remove_dir_all(&dir);
}

/// NASA's F-16 (its package's aerodynamics, engine and inertia with the cases' centre of mass)
/// flown through check cases 11 and 12 from their scenarios: trimmed where it starts
/// (`start.trim`; subsonic at 10,013 ft, Mach 2 at 30,013 ft), its trim controls held for 180 s
/// over the rotating WGS-84 Earth, measured against the three simulations that published them
/// (sims 02, 04, 05): every compared variable no farther from the consensus than the farthest
/// simulation, but for the dynamic pressure, which two published (04 and 05): simbus is with
/// sim_05 (8.7e-4 and 1.7e-3 psf RMS), a named exception.
#[test]
fn check_cases_11_and_12_fly_the_f16_trimmed_and_held_within_the_simulations_spread() {
    for case in ["11", "12"] {
        let c = simbus::nesc::check_case(&root().join("checkcases"), case).unwrap();
        assert!(c.trace.columns.values().all(|v| v.len() == 1801), "case {case}: 180 s on the 0.1 s grid");
        assert_eq!(c.distances.len(), 20);
        assert!(c.missed.is_empty(), "case {case}: {}", simbus::nesc::table(std::slice::from_ref(&c)));
        let unmet: Vec<&str> = c.distances.iter().filter(|d| !d.meets()).map(|d| d.variable.as_str()).collect();
        assert_eq!(unmet, ["dynamicPressure_lbf_ft2"], "case {case}: only the named exception");
    }
    // A trimmed start is the trim's attitude and rates: given ones are refused; through the trio
    // (the controller process trims as the launcher does) it flies the one process's flight to
    // the bit.
    let dir = std::env::temp_dir().join(format!("simbus-nesc-11-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("checkcases/11.toml")).unwrap().replace("../models", &root().join("models").display().to_string());
    std::fs::write(dir.join("pitched.toml"), text.replace("trim = true", "trim = true\npitch_deg = 2.0")).unwrap();
    let e = simbus_shared::scenario::Scenario::read(&dir.join("pitched.toml")).and_then(|t| simbus_shared::scenario::Scenario::parse(&t, &dir.join("pitched.toml")).map(|_| ()));
    assert!(e.is_err_and(|e| e.to_string().contains("start.pitch_deg")));
    let bin = simbus_tests::bin("simbus");
    let short = text.replace("duration_s = 180.0", "duration_s = 5.0");
    std::fs::write(dir.join("short.toml"), short).unwrap();
    let fly = |name: &str, extra: &[&str]| {
        let o = Command::new(&bin)
            .arg("run")
            .arg(dir.join("short.toml"))
            .arg("--out")
            .arg(dir.join(name))
            .args(["--viewer", "none"])
            .args(extra)
            .env("SIMBUS_BIN", bin.parent().unwrap())
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.join(name).join("trajectory.csv")).unwrap()
    };
    assert!(fly("alone", &["--in-process"]) == fly("trio", &[]), "the trio's trimmed F-16 flew another flight");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The F-16 scenario's text cut to 40 s, the waypoints past it dropped.
fn cut_to_40_s(text: &str) -> String {
    let waypoint_t = |l: &str| l.trim().strip_prefix("{ t_s = ").and_then(|r| r.split(',').next()).and_then(|t| t.parse::<f64>().ok());
    text.replace("duration_s = 120.0", "duration_s = 40.0").lines().filter(|l| waypoint_t(l).is_none_or(|t| t <= 40.0)).map(|l| format!("{l}\n")).collect()
}

/// `simbus report f16 --run RUN --schedule SCHEDULE --out OUT`, which must be refused: its error.
fn refused_report(run: &str, schedule: &Path, out: &Path) -> String {
    let o = Command::new(simbus_tests::bin("simbus")).args(["report", "f16", "--run", run]).arg("--schedule").arg(schedule).arg("--out").arg(out).output().unwrap();
    assert!(!o.status.success(), "{run}: a report drawn");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The F-16 scenario of the paper's experiment, its model paths made absolute, in `dir`.
fn f16_paper_scenario(dir: &Path, extra: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let text = std::fs::read_to_string(root().join("scenarios/f16-climb-elevator-loss.toml")).unwrap().replace("../models", &root().join("models").display().to_string());
    let path = dir.join("f16.toml");
    std::fs::write(&path, text + extra).unwrap();
    path
}

/// The paper's method on a second aircraft: the gain schedule designed for NASA's F-16 by the
/// X-15's code (trim, linearize, LQR with the pole cap, Lyapunov) over its subsonic envelope,
/// 400–900 ft/s and 0–30,000 ft. Every point trims — each an equilibrium of the vehicle itself,
/// its α and q̇ still after 2 s flown from it under the trim controls — and every reference
/// model is stable with its poles within the 12 rad/s cap; Assumption 3 holds along the climb.
#[test]
fn the_f16s_gain_schedule_covers_its_subsonic_envelope_with_trims_that_hold_and_stable_reference_models() {
    let dir = std::env::temp_dir().join(format!("simbus-f16-schedule-{}", std::process::id()));
    let p = sim::Prepared::load(&f16_paper_scenario(&dir, "")).unwrap();
    assert_eq!(p.pilot(), sim::airframe::Pilot::Paper);
    let d = simbus::design::design(&p).unwrap();
    assert_eq!((d.points.len(), d.excluded.len()), (24, 0), "{:?}", d.excluded);
    assert!(d.assumption3.as_ref().is_some_and(|a| a.holds), "{:?}", d.assumption3);
    for point in &d.points {
        let fastest = point.eig_a_m.iter().map(|e| e.re.hypot(e.im)).fold(0.0, f64::max);
        assert!(point.eig_a_m.iter().all(|e| e.re < 0.0) && fastest <= 12.0 * 1.0001, "V {} h {}: {:?}", point.velocity_fps, point.altitude_ft, point.eig_a_m);
        assert!(point.care_residual < 1e-8 && point.lyapunov_residual < 1e-8, "V {} h {}", point.velocity_fps, point.altitude_ft);
    }
    // The trims are the vehicle's equilibria: flown 2 s from each under its trim controls.
    let sim::airframe::Airframe::Data(f16) = &p.airframe else { panic!("the F-16") };
    use flight::Vehicle as _;
    for op in d.schedule.kept() {
        let t = &op.trim;
        let mut s = t.state;
        for _ in 0..200 {
            s = f16.vehicle.try_step(&s, &t.controls, &flight::SurfaceFaults::default(), &flight::Wind::CALM, 0.01).unwrap();
        }
        let f = f16.vehicle.flight_data(&s, &flight::Wind::CALM);
        assert!((f.alpha_rad - t.alpha_rad).abs().to_degrees() < 0.01, "V {} h {}: α moved {:.4}°", op.velocity_fps, op.altitude_ft, (f.alpha_rad - t.alpha_rad).to_degrees());
        assert!(
            (f.velocity_fps - op.velocity_fps).abs() < 0.05 && (f.altitude_ft - op.altitude_ft).abs() < 0.5,
            "V {} h {}: {} ft/s, {} ft",
            op.velocity_fps,
            op.altitude_ft,
            f.velocity_fps,
            f.altitude_ft
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The paper's controller flies the F-16 through the trio as in one process, to the bit, and a
/// controller process crashed at 35 s and restarted warm (its θ, reference model and PIDs from
/// its checkpoint) flies on as if it had not crashed.
#[test]
fn the_papers_controller_flies_the_f16_through_the_trio_to_the_bit_and_survives_a_warm_restart() {
    let dir = std::env::temp_dir().join(format!("simbus-f16-trio-{}", std::process::id()));
    let short = f16_paper_scenario(&dir, "").display().to_string();
    let text = cut_to_40_s(&std::fs::read_to_string(&short).unwrap());
    std::fs::write(&short, &text).unwrap();
    let crash = dir.join("crash.toml");
    std::fs::write(&crash, text + "\n[[fault]]\nkind = \"controller-crash\"\nstart_s = 35.0\nrestart = \"warm\"\nrestart_after_s = 0.2\n").unwrap();
    let alone = fly_to_the_end(&dir, Path::new(&short), "alone", &["--in-process"]);
    assert!(alone.lines().next().unwrap().contains("theta_norm"), "the paper's controller's telemetry");
    assert!(alone == fly_to_the_end(&dir, Path::new(&short), "trio", &[]), "the trio flew another flight");
    let crashed = fly_to_the_end(&dir, &crash, "crashed", &[]);
    assert_eq!(simbus_shared::summary::Summary::read(&dir.join("crashed")).unwrap().controller_restarts, 1);
    assert!(without_fault_column(&crashed) == without_fault_column(&alone), "the warm restart flew another flight");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Was (the twenty-first hostile session): a schedule designed for another set-up of the F-16
/// (its centre of mass, its place, its Earth) was flown; a start whose velocity is not along its
/// heading was "trimmed" at β = 45°; a refused first waypoint was shown at the start's height;
/// `simbus report f16` drew an envelope from a schedule the runs had not flown, and made its
/// folder before refusing.
#[test]
fn a_schedule_or_a_start_of_another_f16_set_up_is_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("simbus-f16-setup-{}", std::process::id()));
    let base = f16_paper_scenario(&dir, "");
    let text = std::fs::read_to_string(&base).unwrap();
    let aft = dir.join("aft.toml");
    std::fs::write(&aft, text.replace("CG_PCT_MAC = 25.0", "CG_PCT_MAC = 35.0")).unwrap();
    let d = simbus::design::design(&sim::Prepared::load(&aft).unwrap()).unwrap();
    let schedule = dir.join("aft-schedule.json");
    d.write(&schedule).unwrap();
    let p = sim::Prepared::load(&base).unwrap();
    let e = format!("{:#}", simbus::design::load(&p, &schedule).unwrap_err());
    assert!(e.contains("another set-up of this aircraft") && e.contains("setup_sha256"), "{e}");
    let crabbed = dir.join("crabbed.toml");
    std::fs::write(&crabbed, text.replace("heading_deg = 45.0", "heading_deg = 90.0")).unwrap();
    let e = format!("{:#}", sim::Prepared::load(&crabbed).err().expect("a start off its heading"));
    assert!(e.contains("start.trim") && e.contains("heading_deg = 90") && e.contains("track of the velocity through the air, 45.0000°"), "{e}");
    let off = dir.join("off.toml");
    std::fs::write(&off, text.replace("{ t_s = 0.0, velocity_fps = 600.0, altitude_ft = 10000.0 }", "{ t_s = 0.0, velocity_fps = 600.0, altitude_ft = 10100.0 }")).unwrap();
    let e = format!("{:#}", sim::Prepared::load(&off).err().expect("a first waypoint off the start"));
    assert!(e.contains("command.waypoints[0]") && e.contains("h 10100 ft"), "{e}");
    // The report: a run of 40 s, and the aft schedule it did not fly.
    let short = dir.join("short.toml");
    std::fs::write(&short, cut_to_40_s(&text)).unwrap();
    fly_to_the_end(&dir, &short, "run", &["--in-process"]);
    let out = dir.join("report");
    let e = refused_report(&format!("x/adaptive={}", dir.join("run").display()), &schedule, &out);
    assert!(e.contains("not the schedule the run"), "{e}");
    assert!(!out.exists(), "the refused report made its folder");
    // Was (the twenty-second): a run taken for another variant's; a schedule written into a
    // run's folder; a design of a check case (the X-15's grid and travel) or of a grid where no
    // point trims (a panic).
    let own = dir.join("run").join("schedule.json");
    let e = refused_report(&format!("x/nominal={}", dir.join("run").display()), &own, &out);
    assert!(e.contains("was flown by \"adaptive\", not nominal"), "{e}");
    // And (the twenty-third) a run that is no result of its scenario (here: its controller left).
    let left = dir.join("left");
    fly_to_the_end(&dir, &short, "left", &["--in-process"]);
    let mut sm: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(left.join("summary.json")).unwrap()).unwrap();
    sm["completed"] = serde_json::Value::Bool(false);
    sm["end"] = serde_json::json!({"exit": "controller-exited", "process": "controller", "reason": "it left before the run's end"});
    std::fs::write(left.join("summary.json"), sm.to_string()).unwrap();
    let e = refused_report(&format!("x/adaptive={}", left.display()), &own, &out);
    assert!(e.contains("not a result of its scenario"), "{e}");
    // A schedule writes over nothing but a schedule.
    let notes = dir.join("notes.txt");
    std::fs::write(&notes, "notes\n").unwrap();
    let o = Command::new(simbus_tests::bin("simbus")).args(["design", "--scenario"]).arg(&short).arg("--out").arg(&notes).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("is not a schedule"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "notes\n");
    let before = std::fs::read(&own).unwrap();
    let o = Command::new(simbus_tests::bin("simbus")).args(["design", "--scenario"]).arg(&short).arg("--out").arg(&own).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("in a run's folder"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&own).unwrap(), before);
    let o = Command::new(simbus_tests::bin("simbus")).args(["design", "--scenario"]).arg(root().join("checkcases/11.toml")).arg("--out").arg(dir.join("c11.json")).output().unwrap();
    assert!(o.status.code() == Some(2) && String::from_utf8_lossy(&o.stderr).contains("flies under its own controller"), "{}", String::from_utf8_lossy(&o.stderr));
    let slow = dir.join("slow.toml");
    std::fs::write(
        &slow,
        text.replace("velocities_fps = [400.0, 500.0, 600.0, 700.0, 800.0, 900.0]", "velocities_fps = [50.0, 60.0]")
            .replace("altitudes_ft = [0.0, 10000.0, 20000.0, 30000.0]", "altitudes_ft = [0.0, 10000.0]"),
    )
    .unwrap();
    let e = format!("{:#}", simbus::design::design(&sim::Prepared::load(&slow).unwrap()).expect_err("a grid where nothing trims"));
    assert!(e.contains("of the design grid's points (V 50–60 ft/s, h 0–10000 ft) trim") && e.contains("nothing to fly on"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
