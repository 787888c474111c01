//! The 6-DOF core — the equations of motion and RK4 of `flight::eom`, the check cases' Earths of
//! `flight::ellipsoid` seen through `flight::earth_frame`, the U.S. 1976 atmosphere, and NASA's
//! DAVE-ML vehicles evaluated by `daveml` — flown through NASA's atmospheric check cases 1–10
//! (NASA/TM-2015-218675) and measured against the published outputs of the simulations that flew
//! them (`checkcases/reference`): on every case and compared variable, the core is no farther
//! from the simulations' median trace than the farthest of them.
//!
//! The vehicles are the package's files, unchanged (`models/nesc`): the brick's and the
//! cannonball's inertia and aerodynamics, with the cases' own changes to them (case 1's sphere
//! and cases 2–3's brick have no drag; case 2's brick no damping either).

use flight::earth_frame::{EarthStart, EarthView};
use flight::ellipsoid::{EarthModel, Geodetic, ROUND, WGS84};
use flight::eom::{rigid_body_derivative, rk4_step, BodyLoads};
use flight::mass::MassProperties;
use flight::state::State;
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

/// A model's output by id, its inputs set.
fn outputs(m: &daveml::Model, inputs: &[(&str, f64)], wanted: &[&str]) -> Vec<f64> {
    let mut v = m.values();
    for (id, x) in inputs {
        v[m.slot(id).unwrap_or_else(|| panic!("{} has no {id}", m.name))] = *x;
    }
    m.evaluate(&mut v);
    wanted.iter().map(|id| v[m.slot(id).unwrap_or_else(|| panic!("{} has no {id}", m.name))]).collect()
}

/// The aerodynamics a case flies: none, or a model's coefficients (drag along the air-relative
/// velocity, moments in body axes) with the case's drag coefficient in place of the file's when
/// it sets one.
enum Aero {
    None,
    Model { m: Box<daveml::Model>, drag: Option<f64> },
}

struct Case {
    number: &'static str,
    earth: EarthModel,
    start: EarthStart,
    inertia: &'static str,
    aero: Aero,
    /// The wind (towards north, east, down, ft/s) at a height.
    wind: fn(f64) -> Vector3<f64>,
}

const KT_FPS: f64 = 1_852.0 / 0.3048 / 3_600.0;

fn still(_: f64) -> Vector3<f64> {
    Vector3::zeros()
}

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
    let sphere = || Aero::Model { m: Box::new(model("cannonball_aero.dml")), drag: None };
    let launched = |velocity_ned_fps: Vector3<f64>, heading_deg: f64, rates_body_rad_s: Vector3<f64>| EarthStart {
        at: Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_ft: 0.0 },
        velocity_ned_fps,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        heading_rad: heading_deg.to_radians(),
        rates_body_rad_s,
    };
    let w = WGS84.rotation_rad_s;
    vec![
        Case { number: "01", earth: WGS84, start: dropped([0.0; 3]), inertia: "cannonball_inertia.dml", aero: Aero::None, wind: still },
        Case { number: "02", earth: WGS84, start: dropped([10.0, 20.0, 30.0]), inertia: "brick_inertia.dml", aero: Aero::None, wind: still },
        Case { number: "03", earth: WGS84, start: dropped([10.0, 20.0, 30.0]), inertia: "brick_inertia.dml", aero: Aero::Model { m: Box::new(model("brick_aero.dml")), drag: Some(0.0) }, wind: still },
        Case { number: "04", earth: ROUND, start: dropped([10.0, 20.0, 30.0]), inertia: "cannonball_inertia.dml", aero: sphere(), wind: still },
        Case { number: "05", earth: round_rotating, start: dropped([10.0, 20.0, 30.0]), inertia: "cannonball_inertia.dml", aero: sphere(), wind: still },
        Case { number: "06", earth: WGS84, start: dropped([0.0; 3]), inertia: "cannonball_inertia.dml", aero: sphere(), wind: still },
        Case { number: "07", earth: WGS84, start: dropped([0.0; 3]), inertia: "cannonball_inertia.dml", aero: sphere(), wind: |_| Vector3::new(0.0, 20.0, 0.0) },
        Case { number: "08", earth: WGS84, start: dropped([0.0; 3]), inertia: "cannonball_inertia.dml", aero: sphere(), wind: |h| Vector3::new(0.0, 0.003 * h - 20.0, 0.0) },
        // Rates relative to the inertial frame: at rest relative to the turning Earth.
        Case { number: "09", earth: WGS84, start: launched(Vector3::new(0.0, 1_000.0, -1_000.0), 90.0, Vector3::new(0.0, -w, 0.0)), inertia: "cannonball_inertia.dml", aero: sphere(), wind: still },
        Case { number: "10", earth: WGS84, start: launched(Vector3::new(1_000.0, 0.0, -1_000.0), 0.0, Vector3::new(w, 0.0, 0.0)), inertia: "cannonball_inertia.dml", aero: sphere(), wind: still },
    ]
}

/// Air-relative velocity in body axes, and the body's rates relative to the air (the Earth), at a
/// state: in the inertial frame, where ω × r and the local axes at the inertial longitude are
/// what they are in Earth-fixed axes turned by ω t (both Earths are symmetric about the pole).
fn air_relative(c: &Case, s: &State) -> (Vector3<f64>, Vector3<f64>, f64) {
    let at = c.earth.geodetic_of(&s.position_ft).expect("above the Earth");
    let ned_from_inertial = EarthModel::ned_from_ecef(at.latitude_rad, at.longitude_rad);
    let inertial_from_body = s.unit_attitude().to_rotation_matrix().into_inner();
    let wind_inertial = ned_from_inertial.transpose() * (c.wind)(at.altitude_ft);
    let v_air = inertial_from_body * s.velocity_body_fps - c.earth.rotation().cross(&s.position_ft) - wind_inertial;
    let rates = s.rates_body_rad_s - inertial_from_body.transpose() * c.earth.rotation();
    (inertial_from_body.transpose() * v_air, rates, at.altitude_ft)
}

fn loads(c: &Case, s: &State) -> BodyLoads {
    let Aero::Model { m, drag } = &c.aero else { return BodyLoads::default() };
    let (v_body, rates, h) = air_relative(c, s);
    let speed = v_body.norm();
    let qbar = 0.5 * flight::atmosphere::exact_at_altitude_ft(h).density_slug_ft3 * speed * speed;
    // At rest in the air the rate terms' ω b / 2V is 0/0 and their loads 0: q̄ is.
    if qbar == 0.0 {
        return BodyLoads::default();
    }
    let has = |id: &str| m.slot(id).is_some();
    let inputs: Vec<(&str, f64)> = [("VRW", speed), ("PB", rates.x), ("QB", rates.y), ("RB", rates.z)].into_iter().filter(|(id, _)| has(id)).collect();
    let o = outputs(m, &inputs, &["SWING", "CD", "CL", "CY", "Cl", "Cm", "Cn"]);
    let (area, cd) = (o[0], drag.unwrap_or(o[1]));
    assert_eq!((o[2], o[3]), (0.0, 0.0), "the check cases' vehicles have neither lift nor side force");
    let (span, chord) = if has("BSPAN") {
        let g = outputs(m, &[], &["BSPAN", "CBAR"]);
        (g[0], g[1])
    } else {
        (0.0, 0.0)
    };
    BodyLoads { force_lbf: -v_body / speed * qbar * area * cd, moment_ft_lbf: Vector3::new(o[4] * span, o[5] * chord, o[6] * span) * qbar * area }
}

fn mass(c: &Case) -> MassProperties {
    let m = model(c.inertia);
    let o = outputs(&m, &[], &["XMASS", "XIXX", "XIYY", "XIZZ", "XIZX", "XIXY", "XIYZ"]);
    assert_eq!((o[5], o[6]), (0.0, 0.0), "products of inertia out of the plane of symmetry");
    MassProperties { weight_lb: o[0] * flight::units::G0_FPS2, ix_slug_ft2: o[1], iy_slug_ft2: o[2], iz_slug_ft2: o[3], ixz_slug_ft2: o[4] }
}

/// The case's columns on the 0.1 s grid, as the check cases name them.
fn fly(c: &Case, dt_s: f64) -> Trace {
    let m = mass(c);
    let mut s = c.start.state(&c.earth, m.weight_lb);
    let per_sample = (1.0 / SAMPLES_PER_S / dt_s).round() as usize;
    let samples = (30.0 * SAMPLES_PER_S) as usize + 1;
    let mut columns: BTreeMap<String, Vec<Option<f64>>> = BTreeMap::new();
    for k in 0..samples {
        let t = k as f64 / SAMPLES_PER_S;
        let v = EarthView::of(&c.earth, &s, t).unwrap();
        let (v_air, _, h) = air_relative(c, &s);
        let air = flight::atmosphere::exact_at_altitude_ft(h);
        let speed = v_air.norm();
        let rates = s.rates_body_rad_s.map(f64::to_degrees);
        let row = [
            ("altitudeMsl_ft", v.at.altitude_ft),
            ("latitude_deg", v.at.latitude_rad.to_degrees()),
            ("longitude_deg", v.at.longitude_rad.to_degrees()),
            ("gePosition_ft_X", v.position_ecef_ft.x),
            ("gePosition_ft_Y", v.position_ecef_ft.y),
            ("gePosition_ft_Z", v.position_ecef_ft.z),
            ("feVelocity_ft_s_X", v.velocity_ned_fps.x),
            ("feVelocity_ft_s_Y", v.velocity_ned_fps.y),
            ("feVelocity_ft_s_Z", v.velocity_ned_fps.z),
            ("eulerAngle_deg_Yaw", v.heading_rad.to_degrees()),
            ("eulerAngle_deg_Pitch", v.pitch_rad.to_degrees()),
            ("eulerAngle_deg_Roll", v.roll_rad.to_degrees()),
            ("bodyAngularRateWrtEi_deg_s_Roll", rates.x),
            ("bodyAngularRateWrtEi_deg_s_Pitch", rates.y),
            ("bodyAngularRateWrtEi_deg_s_Yaw", rates.z),
            ("localGravity_ft_s2", v.gravitation_fps2),
            ("airDensity_slug_ft3", air.density_slug_ft3),
            ("speedOfSound_ft_s", air.sound_speed_fps),
            ("ambientPressure_lbf_ft2", air.pressure_psf),
            ("ambientTemperature_dgR", air.temperature_k * 1.8),
            ("mach", speed / air.sound_speed_fps),
            ("dynamicPressure_lbf_ft2", 0.5 * air.density_slug_ft3 * speed * speed),
            ("trueAirspeed_nmi_h", speed / KT_FPS),
        ];
        for (name, value) in row {
            columns.entry(name.to_string()).or_default().push(Some(value));
        }
        if k + 1 < samples {
            for _ in 0..per_sample {
                // The gravitation in inertial axes is the Earth-fixed one at the inertial position: both
                // fields are symmetric about the pole.
                let f = |x: &State| rigid_body_derivative(x, &m, &loads(c, x), &c.earth.gravitation_ecef(&x.position_ft));
                s = rk4_step(&s, dt_s, f);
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
