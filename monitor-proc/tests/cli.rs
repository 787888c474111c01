//! `monitor-proc` refuses a bad run id before touching the bus.

use std::process::Command;

#[test]
fn a_bad_run_id_is_refused_with_the_rule() {
    let o = Command::new(env!("CARGO_BIN_EXE_monitor-proc")).args(["--run-id", "Bad/Id", "--out", "/tmp/never"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--run-id") && e.contains("a-z, 0-9"), "{e}");
}
