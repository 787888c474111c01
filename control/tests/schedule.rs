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
        assert!(p.care_residual < 1e-10 && p.lyapunov_residual < 1e-10);
        // P > 0.
        assert!(p.p.symmetric_eigenvalues().min() > 0.0);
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
    // Continuity inside the covered region: along lines crossing every cell (full ones and the
    // triangle cell at the top left), steps of 0.5 ft/s change K by amounts that shrink with the
    // step, across cell edges too. Continuity is not promised where X_g is clamped.
    let mut checked = 0;
    for h in [45_000.0, 60_000.0, 77_777.0, 100_000.0, 110_000.0, 119_000.0] {
        let mut v = 2_000.0;
        let mut last = s.interpolate(v, h);
        while v < 7_000.0 {
            v += 0.5;
            let next = s.interpolate(v, h);
            if !next.clamped && !last.clamped {
                let jump = (next.k - last.k).norm() / last.k.norm();
                assert!(jump < 1e-3, "K jumps by {jump} at V {v}, h {h}");
                checked += 1;
            }
            last = next;
        }
    }
    assert!(checked > 55_000, "{checked} steps checked");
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
