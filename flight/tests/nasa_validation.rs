//! The model against NASA's data: the CR-2144 linear point, the M 1.2 short period, and the
//! TM X-714 trim curves. References are the reports' numbers, not this model's output.

use flight::aero::data::TRIM_ALPHA_W62;
use flight::aero::CM_DATA_ALPHA_MAX_DEG;
use flight::linearize::linearize;
use flight::mass::MassModel;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::{X15Config, X15};
use serde_json::Value;

fn fixture(name: &str) -> Value {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64().unwrap_or_else(|| panic!("fixture field {path:?} is not a number"))
}

fn at_weight(weight_lb: f64) -> X15 {
    X15::new(X15Config { mass: MassModel::constant_x15(weight_lb), ..X15Config::default() })
}

fn within(got: f64, want: f64, rel: f64) -> bool {
    ((got - want) / want).abs() <= rel
}

/// NASA CR-2144: M 2.0, 60,000 ft, 15,560 lb, α = 4° (data sheet 5.7); modes from its
/// dimensional derivatives by scripts/fixtures/cr2144_modes.py.
#[test]
fn cr2144_point_trim_and_modes() {
    let reference = fixture("cr2144_modes.json");
    let model = at_weight(15_560.0);
    let req = TrimRequest { velocity_fps: 1_936.0, altitude_ft: 60_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit };
    let t = trim(&model, &req).expect("trims");
    let alpha = t.alpha_rad.to_degrees();
    assert!((alpha - 4.0).abs() <= 1.5, "trim α {alpha}° vs CR-2144's 4°");
    assert!((t.mach - 2.0).abs() < 0.01, "Mach {}", t.mach);
    assert!(t.residual < 1e-8);

    let lin = linearize(&model, &t);
    assert!(lin.step_check < 1e-6, "central differences disagree: {}", lin.step_check);
    let m = lin.modes;
    let sp = num(&reference, &["short_period", "omega_rad_s"]);
    let dr = num(&reference, &["dutch_roll", "omega_rad_s"]);
    let roll = num(&reference, &["roll", "tau_s"]);
    let dutch = m.dutch_roll.expect("Dutch roll oscillates");
    let roll_tau = m.roll.expect("a real roll root").tau_s;
    eprintln!("CR-2144: ω_sp {:.3} vs {sp:.3}; ω_dr {:.3} vs {dr:.3}; τ_roll {:.3} vs {roll:.3}", m.short_period.omega_rad_s, dutch.omega_rad_s, roll_tau);
    assert!(within(m.short_period.omega_rad_s, sp, 0.25), "short period ω {} vs {sp}", m.short_period.omega_rad_s);
    assert!(within(dutch.omega_rad_s, dr, 0.25), "Dutch roll ω {} vs {dr}", dutch.omega_rad_s);
    assert!(within(roll_tau, roll, 0.30), "roll τ {roll_tau} vs {roll}");
    // Both lightly damped, as in the reference (ζ 0.07 and 0.05).
    assert!(m.short_period.zeta > 0.0 && m.short_period.zeta < 0.2);
    assert!(dutch.zeta > 0.0 && dutch.zeta < 0.2);
}

/// M 1.2 at 40,000 ft (q̄ 395 psf): short-period ω = 3.855 rad/s (data sheet 5.7, [RO3]).
#[test]
fn mach_1_2_short_period() {
    let model = X15::default();
    // V for M 1.2 at 40,000 ft: a = 968.1 ft/s (USSA-1976).
    let req = TrimRequest { velocity_fps: 1.2 * 968.08, altitude_ft: 40_000.0, flight_path_rad: 0.0, engine: EngineTrim::Lit };
    let t = trim(&model, &req).expect("trims");
    assert!((t.qbar_psf - 395.0).abs() < 5.0, "q̄ {}", t.qbar_psf);
    let omega = linearize(&model, &t).modes.short_period.omega_rad_s;
    eprintln!("M 1.2 / 40,000 ft: ω_sp {omega:.3} vs 3.855 rad/s");
    assert!(within(omega, 3.855, 0.25), "ω_sp {omega}");
}

/// TM X-714 fig. 8: trim α for a fixed stabilizer, M 1.2–6, at every curve point where the
/// pitching-moment data are well determined (α ≤ 12°, TN D-2532 fig. 15); points above are
/// printed, not asserted: there the wind-tunnel curves and the flight-measured Cmα disagree
/// (at M 4, δh = −20° the flight derivatives put trim 4° higher than the tunnel).
#[test]
fn trim_alpha_for_fixed_stabilizer_matches_tm_x714_fig8() {
    let model = X15::default();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for (row, &dh) in TRIM_ALPHA_W62.alpha_deg.iter().zip(TRIM_ALPHA_W62.delta_h_deg) {
        for (&mach, &want) in TRIM_ALPHA_W62.mach.iter().zip(row.iter()) {
            let got = model.aero.alpha_for_zero_pitch(mach, dh.to_radians()).map(f64::to_degrees);
            if want > CM_DATA_ALPHA_MAX_DEG {
                eprintln!("M {mach:.1} δh {dh:>5.1}°: α_trim {got:6.2?}° vs {want:5.1}° (beyond the Cm data, not asserted)");
                continue;
            }
            let got = got.expect("a trim α");
            eprintln!("M {mach:.1} δh {dh:>5.1}°: α_trim {got:6.2}° vs {want:5.1}°");
            assert!((got - want).abs() <= 2.0, "M {mach} δh {dh}: {got}° vs {want}°");
            worst = worst.max((got - want).abs());
            checked += 1;
        }
    }
    assert!(checked >= 4);
    eprintln!("{checked} points, worst error {worst:.2}°");
}
