//! The example flown in one process on the paper's scenario (the right tail at 80 % from 30 s):
//! it must keep the aircraft on the climb, or it is no example of a controller.

use std::path::Path;

#[test]
fn the_pitch_hold_example_flies_the_papers_climb_to_the_end() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../scenarios/paper-elevator-loss.toml");
    let p = sim::Prepared::load(&path).unwrap();
    let mut c = pitch_hold::PitchHold::default();
    let mut link = simbus::in_process::InProcess::new(&mut c).unwrap();
    let s = sim::fly(&p, &mut link, &mut sim::sink::Discard).unwrap();
    eprintln!(
        "{}: RMS h {:.0} ft, V {:.0} ft/s; max |α| {:.1}°, |β| {:.2}°, |p| {:.1}°/s",
        s.outcome(),
        s.rms_error_after_fault.h_ft,
        s.rms_error_after_fault.v_fps,
        s.max_abs_deg.alpha,
        s.max_abs_deg.beta,
        s.max_abs_dps.p
    );
    assert!(s.completed, "{}", s.outcome());
    assert_eq!(s.controller.as_deref(), Some("pitch-hold"));
    assert!(s.rms_error_after_fault.h_ft < 1_000.0 && s.rms_error_after_fault.v_fps < 100.0, "{:?}", s.rms_error_after_fault);
    // It reports no θ nor α − α_m: the summary says so rather than inventing them.
    assert_eq!((s.theta_norm_max, s.rms_error_after_fault.alpha_deg, s.saturated_ticks), (None, None, None));
}
