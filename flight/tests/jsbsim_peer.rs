//! A peer: JSBSim 1.3.3's X-15 at M 2 / 60,000 ft, bare airframe, 1° elevator step
//! (fixture from scripts/fixtures/jsbsim_peer.py).
//!
//! Both models integrate a rigid body of the same mass and inertia from the same flight
//! condition; they differ in their aerodynamic data. JSBSim holds the CR-2144 derivatives
//! (Cmα −1.20/rad, Cmδe −1.07/rad); this model uses the flight-measured TN D-2532 values
//! (Cmα ≈ −1.55/rad, Cmδe ≈ −0.69/rad at M 2). So the tolerances are set from the data, not
//! from the outputs:
//! - the short-period period must agree within 25 %: ω ∝ √(−Cmα) predicts ~13 %, and the
//!   derivatives were read by eye (±10 %);
//! - the initial pitch acceleration ratio must equal the Cmδe ratio within 5 % (it is set by the
//!   control derivative alone at t = 0⁺);
//! - the quasi-steady α change ratio must equal the ratio of Cmδe/Cmα within 20 % (the static
//!   gain of the short period; the remainder is Mq, Zα and the speed decay). JSBSim's X-15 adds
//!   a non-physical pitching moment proportional to Mach (its `CmM` table, data sheet §6 item 2)
//!   that grows nose-down as the speed decays; its α-equivalent, from the fixture's values of
//!   that term at 0 and 3 s (linear in between, as the Mach decay is), is removed first.

use flight::actuators::{surfaces_for, Controls, SurfaceFaults};
use flight::aero::AeroInput;
use flight::airdata::FlightData;
use flight::mass::{MassModel, MassProperties};
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::{X15Config, X15};
use serde_json::Value;

struct Response {
    t: Vec<f64>,
    alpha_deg: Vec<f64>,
    q_dps: Vec<f64>,
}

impl Response {
    /// Local minima of q: (time, value).
    fn q_minima(&self) -> Vec<(f64, f64)> {
        (1..self.q_dps.len() - 1).filter(|&i| self.q_dps[i] < self.q_dps[i - 1] && self.q_dps[i] <= self.q_dps[i + 1]).map(|i| (self.t[i], self.q_dps[i])).collect()
    }

    fn period_s(&self) -> f64 {
        let m = self.q_minima();
        assert!(m.len() >= 2, "need two q minima in 3 s");
        m[1].0 - m[0].0
    }

    /// Mean α change over 1–3 s: the quasi-steady response around which the short period rings.
    fn mean_alpha_change_deg(&self) -> f64 {
        let a0 = self.alpha_deg[0];
        let tail: Vec<f64> = self.t.iter().zip(&self.alpha_deg).filter(|(t, _)| **t >= 1.0).map(|(_, a)| a - a0).collect();
        tail.iter().sum::<f64>() / tail.len() as f64
    }

    /// Initial pitch acceleration from the first sample after the step, deg/s².
    fn initial_qdot(&self) -> f64 {
        (self.q_dps[1] - self.q_dps[0]) / (self.t[1] - self.t[0])
    }
}

fn series(v: &Value, key: &str) -> Vec<f64> {
    v["series"][key].as_array().unwrap_or_else(|| panic!("series {key}")).iter().map(|x| x.as_f64().expect("number")).collect()
}

fn num(v: &Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |x, p| &x[*p]).as_f64().unwrap_or_else(|| panic!("{path:?}"))
}

#[test]
fn elevator_step_matches_jsbsim_up_to_the_derivative_differences() {
    let path = format!("{}/tests/fixtures/jsbsim_x15_elevator_step.json", env!("CARGO_MANIFEST_DIR"));
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json");
    let jsb = Response { t: series(&fx, "t_s"), alpha_deg: series(&fx, "alpha_deg"), q_dps: series(&fx, "q_dps") };

    // This model with JSBSim's mass properties, at JSBSim's flight condition, engine off.
    let c = &fx["condition"];
    let mass = MassProperties { weight_lb: num(c, &["weight_lb"]), ix_slug_ft2: num(c, &["ixx_slug_ft2"]), iy_slug_ft2: num(c, &["iyy"]), iz_slug_ft2: num(c, &["izz"]), ixz_slug_ft2: 590.0 };
    let model = X15::new(X15Config { mass: MassModel::Constant(mass), ..X15Config::default() });
    let req = TrimRequest { velocity_fps: num(c, &["velocity_fps"]), altitude_ft: num(c, &["altitude_ft"]), flight_path_rad: 0.0, engine: EngineTrim::Off };
    let t = trim(&model, &req).expect("trims");
    let step = num(&fx, &["step_deg"]).to_radians();
    let de = t.elevator_rad + step;
    let mut s = t.state;
    s.surfaces_rad = surfaces_for(de, 0.0, 0.0); // an ideal step, as JSBSim's bypassed FCS
    let controls = Controls { elevator_rad: de, ..t.controls };
    let dt = 1.0 / 120.0;
    let mut ours = Response { t: vec![], alpha_deg: vec![], q_dps: vec![] };
    for k in 0..jsb.t.len() {
        let f = FlightData::of(&s);
        ours.t.push(k as f64 * dt);
        ours.alpha_deg.push(f.alpha_rad.to_degrees());
        ours.q_dps.push(s.rates_body_rad_s.y.to_degrees());
        s = model.step(&s, &controls, &SurfaceFaults::default(), dt);
    }

    // This model's derivatives at the trim point, per rad, by central differences.
    let at = |alpha: f64, elevator: f64| model.aero.coefficients(&AeroInput { mach: t.mach, alpha_rad: alpha, elevator_rad: elevator, ..Default::default() }).pitch;
    let h = 1e-5;
    let cm_alpha = (at(t.alpha_rad + h, t.elevator_rad) - at(t.alpha_rad - h, t.elevator_rad)) / (2.0 * h);
    let cm_de = (at(t.alpha_rad, t.elevator_rad + h) - at(t.alpha_rad, t.elevator_rad - h)) / (2.0 * h);
    let d = &fx["jsbsim_derivatives_at_trim"];
    let (jsb_cm_alpha, jsb_cm_de) = (num(d, &["Cmalpha"]), num(d, &["Cmde"]));

    let period = (ours.period_s(), jsb.period_s());
    let qdot = (ours.initial_qdot(), jsb.initial_qdot());
    let dalpha = (ours.mean_alpha_change_deg(), jsb.mean_alpha_change_deg());
    eprintln!("trim: α {:.3}° vs JSBSim {:.3}°; δe {:.3}° vs {:.3}°", t.alpha_rad.to_degrees(), num(&fx, &["trim", "alpha_deg"]), t.elevator_rad.to_degrees(), num(&fx, &["trim", "elevator_deg"]));
    eprintln!("Cmα {cm_alpha:.3} vs {jsb_cm_alpha:.3} /rad; Cmδe {cm_de:.3} vs {jsb_cm_de:.3} /rad");
    eprintln!("period {:.3} s vs {:.3} s; q̇(0+) {:.2} vs {:.2} deg/s²; mean Δα {:.3}° vs {:.3}°", period.0, period.1, qdot.0, qdot.1, dalpha.0, dalpha.1);

    // Same shape: nose-down first, α falls.
    assert!(qdot.0 < 0.0 && qdot.1 < 0.0 && dalpha.0 < 0.0 && dalpha.1 < 0.0);
    let period_ratio = period.0 / period.1;
    assert!((period_ratio - 1.0).abs() <= 0.25, "period ratio {period_ratio}");
    let qdot_ratio = (qdot.0 / qdot.1) / (cm_de / jsb_cm_de);
    assert!((qdot_ratio - 1.0).abs() <= 0.05, "q̇(0+) ratio / Cmδe ratio = {qdot_ratio}");
    let cmm_growth = num(d, &["Cm_from_CmM_term_at_3s"]) - num(d, &["Cm_from_CmM_term"]);
    let cmm_mean_over_1_to_3_s = cmm_growth * (2.0 / 3.0);
    let jsb_dalpha_physical = dalpha.1 - (cmm_mean_over_1_to_3_s / -jsb_cm_alpha).to_degrees();
    eprintln!("JSBSim mean Δα without its CmM drift: {jsb_dalpha_physical:.3}°");
    let gain_ratio = (dalpha.0 / jsb_dalpha_physical) / ((cm_de / cm_alpha) / (jsb_cm_de / jsb_cm_alpha));
    assert!((gain_ratio - 1.0).abs() <= 0.20, "Δα ratio / (Cmδe/Cmα) ratio = {gain_ratio}");
}
