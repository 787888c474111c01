//! The scenario parser and validator under arbitrary input: any byte string, and the committed
//! scenarios mutated line by line with hostile numbers, gives a valid scenario or an error that
//! names the file — never a panic — in bounded time and memory (the file cap keeps the parser's
//! memory bounded; proptest's case count keeps the test's time bounded). A scenario that passes
//! is checked to satisfy what the rest of the code relies on, and flown: its aircraft built, its
//! first second flown in one process with the paper's controller, without a panic.

use proptest::prelude::*;
use simbus_shared::scenario::{Scenario, DT_RANGE_S, MAX_TICKS, MAX_WAYPOINTS};
use std::path::Path;

fn seeds() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut v: Vec<String> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| std::fs::read_to_string(e.path()).unwrap()).collect();
    v.sort();
    v
}

/// Numbers that break naive code: NaN, infinities, huge, tiny, negative zero, integers past
/// f64's mantissa, and the edges of the ranges.
const HOSTILE: &[&str] =
    &["nan", "inf", "-inf", "1e308", "-1e308", "5e-324", "-0.0", "0", "-1", "9007199254740993", "18446744073709551616", "1e-9", "0.001", "0.05", "36000", "1e6", "\"x\"", "[]", "{}", "true"];

/// A valid scenario's promises to its users (sim's loop and command profile, the launcher).
fn holds_its_promises(s: &Scenario) -> Result<(), String> {
    let (lo, hi) = DT_RANGE_S;
    let ok = s.dt_s >= lo && s.dt_s <= hi && s.duration_s > 0.0 && (s.duration_s / s.dt_s) <= MAX_TICKS + 1.0;
    let w = &s.command.waypoints;
    let sorted = w.windows(2).all(|p| p[0].t_s < p[1].t_s) && w.len() >= 2 && w.len() <= MAX_WAYPOINTS && w[0].t_s == 0.0;
    let finite = w.iter().all(|p| p.velocity_fps.is_finite() && p.altitude_ft.is_finite());
    let faults = s.faults.iter().all(|f| {
        let (start, end) = f.window();
        start.is_finite() && end.is_none_or(|e| e >= start) && !f.describe().is_empty()
    });
    if ok && sorted && finite && faults {
        Ok(())
    } else {
        Err(format!("accepted a scenario that breaks a promise: {s:?}"))
    }
}

/// A valid scenario's first second, flown in one process: an error is fine (an aircraft that
/// cannot be built, a command the schedule does not cover), a panic is not.
fn flies(mut s: Scenario) {
    s.duration_s = s.duration_s.min(1.0);
    let Ok(p) = sim::fly::Prepared::of(s, Path::new("fuzz.toml")) else { return };
    let schedule = schedule();
    let _ = simbus::in_process::fly(&p, schedule, None, &mut sim::sink::Discard, &std::sync::atomic::AtomicBool::new(false));
}

/// The paper aircraft's schedule, designed once for every case.
fn schedule() -> &'static control::schedule::Schedule {
    static S: std::sync::OnceLock<control::schedule::Schedule> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        let p = sim::fly::Prepared::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-elevator-loss.toml")).unwrap();
        simbus::design::design(&p).unwrap().schedule
    })
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match Scenario::parse(text, Path::new("fuzz.toml")) {
        Ok(s) => {
            holds_its_promises(&s).map_err(TestCaseError::fail)?;
            flies(s);
            Ok(())
        }
        Err(e) => {
            prop_assert!(e.to_string().contains("fuzz.toml"), "an error that names no file: {e}");
            Ok(())
        }
    }
}

/// One edit of a scenario's lines.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the n-th number of line `line` with a hostile value.
    Number {
        line: usize,
        nth: usize,
        value: usize,
    },
    Drop(usize),
    Duplicate(usize),
    Swap(usize, usize),
    /// Cut the line at a byte.
    Truncate(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0usize..4, 0..HOSTILE.len()).prop_map(|(line, nth, value)| Edit::Number { line, nth, value }),
        any::<usize>().prop_map(Edit::Drop),
        any::<usize>().prop_map(Edit::Duplicate),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::Swap(a, b)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::Truncate(a, b)),
    ]
}

/// The byte ranges of the numbers in a line.
fn numbers(line: &str) -> Vec<(usize, usize)> {
    let b = line.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_') {
            let j = (i + 1..b.len()).find(|&j| !(b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'E' | b'-' | b'+' | b'_'))).unwrap_or(b.len());
            v.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    v
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for e in edits {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match *e {
            Edit::Number { line, nth, value } => {
                let l = &mut lines[line % n];
                let found = numbers(l);
                if let Some(&(a, b)) = found.get(nth % found.len().max(1)) {
                    l.replace_range(a..b, HOSTILE[value]);
                }
            }
            Edit::Drop(i) => {
                lines.remove(i % n);
            }
            Edit::Duplicate(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Edit::Swap(a, b) => lines.swap(a % n, b % n),
            Edit::Truncate(i, at) => {
                let l = &mut lines[i % n];
                let cut = l.char_indices().map(|(k, _)| k).nth(at % (l.chars().count() + 1)).unwrap_or(l.len());
                l.truncate(cut);
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct("tests/scenario_fuzz.proptest-regressions"))), ..ProptestConfig::default() })]

    #[test]
    fn any_byte_string_is_an_error_or_a_valid_scenario(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        check(&String::from_utf8_lossy(&bytes))?;
    }

    #[test]
    fn the_committed_scenarios_mutated_are_errors_or_valid_scenarios(seed in 0usize..64, edits in proptest::collection::vec(edit(), 1..6)) {
        let seeds = seeds();
        let text = apply(&seeds[seed % seeds.len()], &edits);
        check(&text)?;
    }
}

#[test]
fn the_committed_scenarios_themselves_keep_their_promises() {
    for text in seeds() {
        let s = Scenario::parse(&text, Path::new("fuzz.toml")).unwrap();
        holds_its_promises(&s).unwrap();
    }
}

/// Every number of every committed scenario replaced, one at a time, by every hostile value:
/// each gives a valid scenario (which flies its first second) or an error naming the file. Prints how many of each, for the
/// reliability figures in docs/running.md.
#[test]
fn every_number_of_every_scenario_replaced_by_every_hostile_value_is_handled() {
    let (mut accepted, mut refused) = (0, 0);
    for text in seeds() {
        for (i, line) in text.lines().enumerate() {
            for nth in 0..numbers(line).len() {
                for value in 0..HOSTILE.len() {
                    let t = apply(&text, &[Edit::Number { line: i, nth, value }]);
                    match Scenario::parse(&t, Path::new("fuzz.toml")) {
                        Ok(s) => {
                            holds_its_promises(&s).unwrap();
                            flies(s);
                            accepted += 1;
                        }
                        Err(e) => {
                            assert!(e.to_string().contains("fuzz.toml"), "{e}");
                            refused += 1;
                        }
                    }
                }
            }
        }
    }
    eprintln!("hostile single-number edits: {} tried, {accepted} accepted (still valid), {refused} refused with the file named", accepted + refused);
    assert!(accepted > 0 && refused > accepted);
}
