//! The closed loop in one process, ticks per second (`cargo bench -p simbus --bench closed_loop`):
//! the paper scenario (160 s at dt 0.01 s, the right flap at 80 % from 30 s) flown by
//! [`sim::fly`] with the paper's adaptive controller called in-process — the loop every run
//! flies — into no file, and into `trajectory.csv` (the rows formatted and written on the sink's
//! own thread). Also the time to design the whole schedule. Prints a table and
//! `closed_loop_steps_per_s`, `closed_loop_csv_steps_per_s`, `schedule_design_s` and, for a
//! vehicle given as DAVE-ML (check case 2's brick), `data_vehicle_steps_per_s`, and for the
//! paper run over the rotating WGS-84 Earth (`paper-elevator-loss-wgs84.toml`),
//! `closed_loop_wgs84_steps_per_s`, and for the paper's controller on NASA's F-16
//! (`f16-climb-elevator-loss.toml`), `f16_closed_loop_steps_per_s` (medians of 5).

use control::schedule::{Grid, Schedule, Weights};
use sim::fly::Prepared;
use sim::sink::{CsvFile, Discard, Sink};
use simbus::in_process;
use simbus_shared::scenario::Variant;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Five flights of `fly`, each to the end: their ticks per second.
fn ticks_per_s(fly: impl Fn() -> simbus_shared::summary::Summary) -> Vec<f64> {
    (0..5)
        .map(|_| {
            let start = Instant::now();
            let s = fly();
            assert!(s.completed);
            s.ticks as f64 / start.elapsed().as_secs_f64()
        })
        .collect()
}

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-elevator-loss.toml");
    let p = Prepared::load(&path).expect("the paper scenario");
    let mut design = Vec::new();
    let mut schedule = None;
    for _ in 0..5 {
        let start = Instant::now();
        let s = Schedule::design(p.x15().unwrap(), Grid::default(), Weights::default());
        design.push(start.elapsed().as_secs_f64());
        schedule = Some(s);
    }
    let schedule = schedule.unwrap();
    let out = std::env::temp_dir().join(format!("simbus-bench-closed-loop-{}.csv", std::process::id()));
    let fly = |sink: &mut dyn Sink| {
        let start = Instant::now();
        let s = in_process::fly(&p, &schedule, Some(Variant::Adaptive), sink, &std::sync::atomic::AtomicBool::new(false)).expect("the paper run flies");
        assert!(s.completed);
        s.ticks as f64 / start.elapsed().as_secs_f64()
    };
    println!("{:>4} {:>16} {:>22}", "run", "ticks/s, no file", "ticks/s, trajectory.csv");
    let (mut bare, mut csv) = (Vec::new(), Vec::new());
    for run in 0..5 {
        let b = fly(&mut Discard);
        let c = fly(&mut CsvFile::create(&out).expect("a temporary file"));
        println!("{run:>4} {b:>16.0} {c:>22.0}");
        bare.push(b);
        csv.push(c);
    }
    let _ = std::fs::remove_file(&out);
    // The same run over the rotating ellipsoid (its schedule is the sphere's: the same design).
    let over = Prepared::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-elevator-loss-wgs84.toml")).expect("the paper scenario over WGS-84");
    let wgs84 = ticks_per_s(|| in_process::fly(&over, &schedule, Some(Variant::Adaptive), &mut Discard, &std::sync::atomic::AtomicBool::new(false)).expect("the paper run over WGS-84 flies"));
    println!("paper run over WGS-84, ticks/s: {wgs84:.0?}");
    println!("closed_loop_wgs84_steps_per_s {:.0}", median(wgs84));
    // A vehicle given as data, through the same loop: NASA's check case 2 (the tumbling brick,
    // its DAVE-ML aerodynamics evaluated four times a step, over the rotating WGS-84 Earth).
    let case = Prepared::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../checkcases/02.toml")).expect("check case 2");
    let data = ticks_per_s(|| in_process::fly_uncommanded(&case, &mut Discard, &std::sync::atomic::AtomicBool::new(false)).expect("check case 2 flies"));
    println!("check case 2 (DAVE-ML brick), ticks/s: {data:.0?}");
    println!("data_vehicle_steps_per_s {:.0}", median(data));
    // The paper's controller on NASA's F-16 (its DAVE-ML aerodynamics, inertia and engine), its
    // schedule designed once: the F-16 scenario's 120 s at 0.01 s, paired with JSBSim's own F-16.
    let f16 = Prepared::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/f16-climb-elevator-loss.toml")).expect("the F-16 scenario");
    let f16_schedule = simbus::design::design(&f16).expect("the F-16's schedule").schedule;
    let f16_rates = ticks_per_s(|| in_process::fly(&f16, &f16_schedule, Some(Variant::Adaptive), &mut Discard, &std::sync::atomic::AtomicBool::new(false)).expect("the F-16 flies"));
    println!("F-16 under the paper's controller, ticks/s: {f16_rates:.0?}");
    println!("f16_closed_loop_steps_per_s {:.0}", median(f16_rates));
    println!("schedule design ({} points): median {:.3} s", schedule.kept().count(), median(design.clone()));
    println!("closed_loop_steps_per_s {:.0}", median(bare));
    println!("closed_loop_csv_steps_per_s {:.0}", median(csv));
    println!("schedule_design_s {:.4}", median(design));
}
