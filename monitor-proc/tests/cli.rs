//! `monitor-proc` refuses bad input before touching the bus or the run folder: a bad run id, an
//! unknown sink, a viewer it cannot spawn or reach.

use std::process::Command;

#[test]
fn a_bad_run_id_is_refused_with_the_rule() {
    let o = Command::new(env!("CARGO_BIN_EXE_monitor-proc")).args(["--run-id", "Bad/Id", "--out", "/tmp/never"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--run-id") && e.contains("a-z, 0-9"), "{e}");
}

fn monitor(args: &[&str], path_env: Option<&str>) -> (Option<i32>, String) {
    let out = std::env::temp_dir().join(format!("simbus-monitor-cli-{}", std::process::id()));
    let mut c = Command::new(env!("CARGO_BIN_EXE_monitor-proc"));
    c.args(["--run-id", "cli-test", "--out"]).arg(&out).args(args);
    if let Some(p) = path_env {
        c.env("PATH", p);
    }
    let o = c.output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn spawning_a_viewer_that_is_not_installed_says_how_to_install_it() {
    let (code, e) = monitor(&["--viewer", "spawn"], Some("/nonexistent"));
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("pip install rerun-sdk==0.36.3"), "{e}");
}

#[test]
fn spawning_a_viewer_without_a_display_is_refused_with_what_to_do_instead() {
    let o = Command::new(env!("CARGO_BIN_EXE_monitor-proc"))
        .args(["--run-id", "cli-test", "--out", "/tmp/never", "--viewer", "spawn"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    // Which check speaks depends on whether a viewer is installed; both say what to do.
    assert!(e.contains("no display") || e.contains("pip install rerun-sdk==0.36.3"), "{e}");
}

#[test]
fn connecting_where_no_viewer_listens_is_refused_at_once() {
    // Port 9 (discard) is not a Rerun viewer; nothing listens there.
    let (code, e) = monitor(&["--viewer", "connect=rerun+http://127.0.0.1:9/proxy"], None);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("no Rerun viewer is listening at 127.0.0.1:9"), "{e}");
}

#[test]
fn an_unknown_sink_or_none_with_another_is_refused() {
    let (code, e) = monitor(&["--viewer", "screen"], None);
    assert_eq!(code, Some(2));
    assert!(e.contains("expected save[=FILE], spawn, connect[=URL], web[=PORT] or none"), "{e}");
    let (code, e) = monitor(&["--viewer", "web=80"], None);
    assert_eq!(code, Some(2));
    assert!(e.contains("--viewer web=80: a port from 1024 to 65534"), "{e}");
    let (code, e) = monitor(&["--viewer", "none", "--viewer", "save"], None);
    assert_eq!(code, Some(2));
    assert!(e.contains("cannot be combined"), "{e}");
}

/// A port held by a listener of this test, and the listener (the port stays taken while it lives).
fn taken_port() -> (u16, std::net::TcpListener) {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    (l.local_addr().unwrap().port(), l)
}

#[test]
fn a_web_viewer_on_a_taken_port_is_refused_naming_both_ports() {
    let (port, _held) = taken_port();
    let (code, e) = monitor(&["--viewer", &format!("web={port}")], None);
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains(&format!("port {port} is taken (the web viewer uses {port} and its stream {})", port + 1)), "{e}");
}

#[test]
fn the_campaign_web_viewer_refuses_a_taken_port_in_its_status_and_ends_with_its_stdin() {
    use simbus_shared::status::ProcessStatus;
    use std::process::Stdio;
    let dir = std::env::temp_dir().join(format!("simbus-web-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let status = dir.join("status.json");
    let (port, held) = taken_port();
    let o = Command::new(env!("CARGO_BIN_EXE_simbus-web")).args(["--port", &port.to_string(), "--status"]).arg(&status).stdin(Stdio::null()).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    match ProcessStatus::read(&status) {
        Some(ProcessStatus::Failed { reason }) => assert!(reason.contains(&format!("port {port} is taken")), "{reason}"),
        other => panic!("{other:?}"),
    }
    let o = Command::new(env!("CARGO_BIN_EXE_simbus-web")).args(["--port", "80"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--port 80: a port from 1024 to 65534"));
    // Free, it serves (ready) until its standard input closes, then says it finished.
    drop(held);
    let mut c = Command::new(env!("CARGO_BIN_EXE_simbus-web")).args(["--port", &port.to_string(), "--status"]).arg(&status).stdin(Stdio::piped()).stderr(Stdio::null()).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while ProcessStatus::read(&status) != Some(ProcessStatus::Ready) {
        assert!(t0.elapsed().as_secs() < 20 && c.try_wait().unwrap().is_none(), "simbus-web did not serve");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() && std::net::TcpStream::connect(("127.0.0.1", port + 1)).is_ok());
    drop(c.stdin.take());
    assert_eq!(c.wait().unwrap().code(), Some(0));
    assert!(matches!(ProcessStatus::read(&status), Some(ProcessStatus::Finished { .. })));
}
