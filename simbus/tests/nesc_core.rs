//! The 6-DOF core — the equations of motion and RK4 of `flight::eom`, the check cases' Earths of
//! `flight::ellipsoid` seen through `flight::earth_frame`, the U.S. 1976 atmosphere, and NASA's
//! DAVE-ML vehicles evaluated by `daveml` — flown through NASA's atmospheric check cases 1–10
//! (NASA/TM-2015-218675) and measured against the published outputs of the simulations that flew
//! them (`checkcases/reference`): on every case and compared variable, the core is no farther
//! from the simulations' median trace than the farthest of them.
//!
//! The vehicles are the package's files, unchanged (`models/nesc`), flown as
//! `flight::data_vehicle::DataVehicle`s through `flight::Vehicle`: the brick's and the
//! cannonball's inertia and aerodynamics, with the cases' own changes to them (case 1's sphere
//! and cases 2–3's brick have no drag; case 2's brick no damping either).

use flight::data_vehicle::{DataVehicle, MeanWind};
use flight::earth_frame::{EarthStart, EarthView};
use flight::ellipsoid::{EarthModel, Geodetic, ROUND, WGS84};
use flight::{Controls, SurfaceFaults, Vehicle, Wind};
use nalgebra::Vector3;
use simbus::consensus::{compare, Trace, SAMPLES_PER_S};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn model(file: &str) -> daveml::Model {
    let path = root().join("models/nesc").join(file);
    daveml::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

/// The case's vehicle: the package's brick or cannonball, over the case's Earth, in its wind,
/// with the case's own changes to the file's constants.
fn vehicle(vehicle: &str, earth: EarthModel, wind: MeanWind, set: &[(&str, f64)]) -> DataVehicle {
    let mut v = DataVehicle::new(model(&format!("{vehicle}_aero.dml")), &model(&format!("{vehicle}_inertia.dml")), earth, wind).unwrap();
    for (id, value) in set {
        v.set(id, *value).unwrap();
    }
    v
}

struct Case {
    number: &'static str,
    start: EarthStart,
    vehicle: DataVehicle,
}

const KT_FPS: f64 = 1_852.0 / 0.3048 / 3_600.0;

fn dropped(rates_dps: [f64; 3]) -> EarthStart {
    EarthStart {
        at: Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: 30_000.0 },
        velocity_ned_fps: Vector3::zeros(),
        roll_rad: 0.0,
        pitch_rad: 0.0,
        heading_rad: 0.0,
        rates_body_rad_s: Vector3::from(rates_dps.map(f64::to_radians)),
    }
}

/// The cases as NASA's package sets them up (TM-2015-218675 vol. I §§ on cases 1–10, and the
/// setups simupy-flight publishes beside the data).
fn cases() -> Vec<Case> {
    let round_rotating = EarthModel { rotation_rad_s: WGS84.rotation_rad_s, ..ROUND };
    let still = MeanWind::default();
    let no_drag = [("CD", 0.0)];
    let no_damping = [("CD", 0.0), ("CLP_DAMPING", 0.0), ("CMQ_DAMPING", 0.0), ("CNR_DAMPING", 0.0)];
    let launched = |velocity_ned_fps: Vector3<f64>, heading_deg: f64, rates_body_rad_s: Vector3<f64>| EarthStart {
        at: Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: 0.0 },
        velocity_ned_fps,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        heading_rad: heading_deg.to_radians(),
        rates_body_rad_s,
    };
    let w = WGS84.rotation_rad_s;
    let east = |at_zero: f64, per_ft: f64| MeanWind { at_zero_fps: Vector3::new(0.0, at_zero, 0.0), per_ft: Vector3::new(0.0, per_ft, 0.0) };
    let tumbling = [10.0, 20.0, 30.0];
    vec![
        Case { number: "01", start: dropped([0.0; 3]), vehicle: vehicle("cannonball", WGS84, still, &no_drag) },
        Case { number: "02", start: dropped(tumbling), vehicle: vehicle("brick", WGS84, still, &no_damping) },
        Case { number: "03", start: dropped(tumbling), vehicle: vehicle("brick", WGS84, still, &no_drag) },
        Case { number: "04", start: dropped(tumbling), vehicle: vehicle("cannonball", ROUND, still, &[]) },
        Case { number: "05", start: dropped(tumbling), vehicle: vehicle("cannonball", round_rotating, still, &[]) },
        Case { number: "06", start: dropped([0.0; 3]), vehicle: vehicle("cannonball", WGS84, still, &[]) },
        Case { number: "07", start: dropped([0.0; 3]), vehicle: vehicle("cannonball", WGS84, east(20.0, 0.0), &[]) },
        Case { number: "08", start: dropped([0.0; 3]), vehicle: vehicle("cannonball", WGS84, east(-20.0, 0.003), &[]) },
        // Rates relative to the inertial frame: at rest relative to the turning Earth.
        Case { number: "09", start: launched(Vector3::new(0.0, 1_000.0, -1_000.0), 90.0, Vector3::new(0.0, -w, 0.0)), vehicle: vehicle("cannonball", WGS84, still, &[]) },
        Case { number: "10", start: launched(Vector3::new(1_000.0, 0.0, -1_000.0), 0.0, Vector3::new(w, 0.0, 0.0)), vehicle: vehicle("cannonball", WGS84, still, &[]) },
    ]
}

/// The case's columns on the 0.1 s grid, as the check cases name them.
fn fly(c: &Case, dt_s: f64) -> Trace {
    let v = &c.vehicle;
    let mut s = c.start.state(&v.earth, v.mass.weight_lb);
    let per_sample = (1.0 / SAMPLES_PER_S / dt_s).round() as usize;
    let samples = (30.0 * SAMPLES_PER_S) as usize + 1;
    let mut columns: BTreeMap<String, Vec<Option<f64>>> = BTreeMap::new();
    let none = Controls { elevator_rad: 0.0, aileron_rad: 0.0, rudder_rad: 0.0, throttle: 0.0, speed_brake: 0.0 };
    for k in 0..samples {
        let t = k as f64 / SAMPLES_PER_S;
        let e = EarthView::of(&v.earth, &s, t).unwrap();
        let f = v.flight_data(&s, &Wind::CALM);
        let rates = s.rates_body_rad_s.map(f64::to_degrees);
        let row = [
            ("altitudeMsl_ft", e.at.altitude_ft),
            ("latitude_deg", e.at.latitude_rad.to_degrees()),
            ("longitude_deg", e.at.longitude_rad.to_degrees()),
            ("gePosition_ft_X", e.position_ecef_ft.x),
            ("gePosition_ft_Y", e.position_ecef_ft.y),
            ("gePosition_ft_Z", e.position_ecef_ft.z),
            ("feVelocity_ft_s_X", e.velocity_ned_fps.x),
            ("feVelocity_ft_s_Y", e.velocity_ned_fps.y),
            ("feVelocity_ft_s_Z", e.velocity_ned_fps.z),
            ("eulerAngle_deg_Yaw", e.heading_rad.to_degrees()),
            ("eulerAngle_deg_Pitch", e.pitch_rad.to_degrees()),
            ("eulerAngle_deg_Roll", e.roll_rad.to_degrees()),
            ("bodyAngularRateWrtEi_deg_s_Roll", rates.x),
            ("bodyAngularRateWrtEi_deg_s_Pitch", rates.y),
            ("bodyAngularRateWrtEi_deg_s_Yaw", rates.z),
            ("localGravity_ft_s2", e.gravitation_fps2),
            ("airDensity_slug_ft3", f.air.density_slug_ft3),
            ("speedOfSound_ft_s", f.air.sound_speed_fps),
            ("ambientPressure_lbf_ft2", f.air.pressure_psf),
            ("ambientTemperature_dgR", f.air.temperature_k * 1.8),
            ("mach", f.mach),
            ("dynamicPressure_lbf_ft2", f.qbar_psf),
            ("trueAirspeed_nmi_h", f.velocity_fps / KT_FPS),
        ];
        for (name, value) in row {
            columns.entry(name.to_string()).or_default().push(Some(value));
        }
        if k + 1 < samples {
            for _ in 0..per_sample {
                s = v.try_step(&s, &none, &SurfaceFaults::default(), &Wind::CALM, dt_s).unwrap();
            }
        }
    }
    Trace { name: "simbus".into(), columns }
}

fn reference(case: &str) -> Vec<Trace> {
    let dir = root().join("checkcases/reference").join(case);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).collect();
    files.sort();
    files.iter().map(|f| Trace::parse(&f.file_stem().unwrap().to_string_lossy(), &std::fs::read_to_string(f).unwrap(), f, 301).unwrap()).collect()
}

/// Where the core is farther from the consensus than the farthest simulation, why, and the
/// simulation it agrees with instead (the RMS distance from it within the bound).
const EXCEPTIONS: [(&str, &str, &str, f64, f64); 5] = [
    // The two simulations that published it start 0.6685 ft short of the case's round Earth's
    // radius (20,902,255.199 ft) + 30,000 ft while their altitude is the case's: a smaller radius
    // in their Earth-fixed position. simbus's altitude meets against all four.
    ("04", "gePosition_ft_X", "sim_05", 0.6685, 0.01),
    ("05", "gePosition_ft_X", "sim_05", 0.6685, 0.01),
    // Four published it and split two and two (sim_05 and sim_06 within 0.33 ft of simbus at
    // 30 s, sim_01 and sim_03 4 ft below); simbus is within 0.02 ft of sim_05, and its
    // altitude — the same distance, at the equator — meets against all six.
    ("09", "gePosition_ft_X", "sim_05", 0.0, 0.02),
    ("10", "gePosition_ft_X", "sim_05", 0.0, 0.02),
    // Split three and two (0.0617° and 0.0621° at 30 s): simbus agrees with sim_04 and sim_05
    // to 10⁻⁸°; the median is one of the other three.
    ("10", "eulerAngle_deg_Pitch", "sim_04", 0.0, 1e-7),
];

#[test]
fn the_core_flies_check_cases_1_to_10_no_farther_from_the_simulations_consensus_than_the_farthest_of_them() {
    let mut table = String::new();
    let mut missed = vec![];
    for c in cases() {
        let reference = reference(c.number);
        let ours = fly(&c, 0.005);
        if let Some(dir) = std::env::var_os("NESC_CORE_OUT") {
            let names: Vec<&String> = ours.columns.keys().collect();
            let mut text = format!("time,{}\n", names.iter().map(|n| n.as_str()).collect::<Vec<_>>().join(","));
            for k in 0..301 {
                let row: Vec<String> = names.iter().map(|n| format!("{:?}", ours.columns[*n][k].unwrap())).collect();
                text += &format!("{:?},{}\n", k as f64 / 10.0, row.join(","));
            }
            std::fs::write(Path::new(&dir).join(format!("{}.csv", c.number)), text).unwrap();
        }
        let variables: Vec<&str> = ours.columns.keys().map(String::as_str).collect();
        let distances = compare(&reference, &ours, &variables);
        assert!(distances.len() >= 15, "case {}: only {} variables compared", c.number, distances.len());
        for d in &distances {
            let mark = if d.meets() { "" } else { "  ← farther" };
            table += &format!("{} {:34} ours {:11.4e}  farthest {:11.4e} ({}, of {}){mark}\n", c.number, d.variable, d.ours, d.farthest, d.farthest_name, d.simulations);
            if let Some(&(_, _, sim, offset, bound)) = EXCEPTIONS.iter().find(|e| (e.0, e.1) == (c.number, d.variable.as_str())) {
                let theirs = reference.iter().find(|t| t.name == sim).unwrap();
                let apart = simbus::consensus::rms_distance(&ours.columns[&d.variable], &theirs.columns[&d.variable], false).unwrap();
                assert!((apart - offset).abs() < bound, "case {} {}: {apart} from {sim}, expected {offset} ± {bound}", c.number, d.variable);
            } else if !d.meets() {
                missed.push(format!("{} {}", c.number, d.variable));
            }
        }
    }
    eprintln!("{table}");
    assert!(missed.is_empty(), "farther than the farthest simulation: {missed:?}\n{table}");
}
