//! The schedule over the X-15's (V, h) envelope: which points it keeps, the reference models,
//! and the interpolation's consistency and continuity.

use control::schedule::{Grid, Schedule, Weights};
use flight::X15;
use std::sync::OnceLock;

fn schedule() -> &'static Schedule {
    static S: OnceLock<Schedule> = OnceLock::new();
    S.get_or_init(|| Schedule::design(&X15::default(), Grid::default(), Weights::default()))
}

#[test]
fn keeps_the_points_that_trim_with_hurwitz_reference_models() {
    let s = schedule();
    let kept = s.kept().count();
    eprintln!("kept {kept} of {} points; excluded: {:?}", s.points.len(), s.excluded.iter().map(|e| (e.velocity_fps, e.altitude_ft, &e.reason)).collect::<Vec<_>>());
    assert!(kept >= 44, "the paper has 44 operating points; this grid keeps {kept}");
    for p in s.kept() {
        assert!(p.eig_a_m.iter().all(|e| e.re < 0.0), "A_m not Hurwitz at {} / {}", p.velocity_fps, p.altitude_ft);
        assert!(p.eig_a_m.iter().all(|e| e.norm() <= s.weights.max_pole_rad_s * 1.0001), "pole cap broken");
        assert!(p.care_residual < 1e-10 && p.lyapunov_residual < 1e-10);
        // P > 0.
        assert!(p.p.symmetric_eigenvalues().min() > 0.0);
    }
}

#[test]
fn reference_model_poles_at_the_papers_three_points() {
    let s = schedule();
    for (v, h) in [(2_000.0, 40_000.0), (5_000.0, 60_000.0), (5_000.0, 120_000.0)] {
        let p = s.kept().find(|p| p.velocity_fps == v && p.altitude_ft == h).expect("point kept");
        let fmt = |e: &[nalgebra::Complex<f64>]| e.iter().map(|z| format!("{:.2}{:+.2}i", z.re, z.im)).collect::<Vec<_>>().join(" ");
        eprintln!("({v}, {h}): ρ {:.3?}\n  A_p: {}\n  A_m: {}", p.input_scale, fmt(&p.eig_a), fmt(&p.eig_a_m));
    }
}

#[test]
fn interpolation_reproduces_the_points_and_is_continuous() {
    let s = schedule();
    for p in s.kept() {
        let i = s.interpolate(p.velocity_fps, p.altitude_ft);
        assert!(!i.clamped);
        assert!((i.k - p.k).norm() < 1e-12 * p.k.norm().max(1.0));
        assert!((i.a_m - p.a_m).norm() < 1e-12 * p.a_m.norm());
        assert!((i.x_star - p.x_star).norm() < 1e-15);
    }
    // Continuity inside the covered region: inside a cell the interpolant is polynomial, so
    // what can break is the edges. Across every interior grid line, on a fine set of crossing
    // points, the limits from both sides agree. Not promised where X_g is clamped.
    let (vs, hs) = (&s.grid.velocities_fps, &s.grid.altitudes_ft);
    let mut checked = 0;
    let close = |a: &control::schedule::Scheduled, b: &control::schedule::Scheduled| {
        (a.k - b.k).norm() <= 1e-6 * a.k.norm() && (a.a_m - b.a_m).norm() <= 1e-6 * a.a_m.norm() && (a.p - b.p).norm() <= 1e-6 * a.p.norm()
    };
    let e = 1e-4;
    for &v in &vs[1..vs.len() - 1] {
        for k in 0..=400 {
            let h = hs[0] + (hs[hs.len() - 1] - hs[0]) * k as f64 / 400.0;
            let (l, r) = (s.interpolate(v - e, h), s.interpolate(v + e, h));
            if !l.clamped && !r.clamped {
                assert!(close(&l, &r), "jump across V = {v} at h = {h}");
                checked += 1;
            }
        }
    }
    for &h in &hs[1..hs.len() - 1] {
        for k in 0..=400 {
            let v = vs[0] + (vs[vs.len() - 1] - vs[0]) * k as f64 / 400.0;
            let (l, r) = (s.interpolate(v, h - e), s.interpolate(v, h + e));
            if !l.clamped && !r.clamped {
                assert!(close(&l, &r), "jump across h = {h} at V = {v}");
                checked += 1;
            }
        }
    }
    // The triangle cell's diagonal: (2500, 100000) → (3000, 120000).
    for k in 1..400 {
        let f = k as f64 / 400.0;
        let (v, h) = (2_500.0 + 500.0 * f, 100_000.0 + 20_000.0 * f);
        let (l, r) = (s.interpolate(v + e, h - 40.0 * e), s.interpolate(v - e, h + 40.0 * e));
        if !l.clamped && !r.clamped {
            assert!(close(&l, &r), "jump across the diagonal at ({v}, {h})");
        }
    }
    assert!(checked > 4_500, "{checked} edge crossings checked");
}

#[test]
fn outside_the_covered_region_is_clamped_and_said() {
    let s = schedule();
    // The top-left corner did not trim (elevator beyond ±30°): not covered.
    assert!(!s.covers(2_100.0, 115_000.0) && s.interpolate(2_100.0, 115_000.0).clamped);
    // The triangle cell next to it covers its lower-right half only.
    assert!(s.covers(2_900.0, 105_000.0) && !s.covers(2_600.0, 118_000.0));
    let far = s.interpolate(10_000.0, 200_000.0);
    assert!(far.clamped);
    let corner = s.interpolate(7_000.0, 120_000.0);
    let beyond = s.interpolate(8_000.0, 130_000.0);
    assert!((corner.k - beyond.k).norm() < 1e-9 * corner.k.norm());
}
