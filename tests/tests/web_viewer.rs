//! Rerun's web viewer in a real browser: a paced run served with `--viewer web`, the printed URL
//! opened in headless Chromium (`scripts/web_viewer_shot.py`; `scripts/test.sh` installs
//! Debian's `chromium` and websocket-client). A test binary of its own: the software-rendered
//! browser takes both cores while it loads, which the trio tests' timing should not share.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use serde::Deserialize;
use simbus_shared::run_folder::RunMarker;
use simbus_tests::{bin, coloured_fraction, finished_cases, free_port, rerun_binary, root, rrd_check, rrd_check_with, short_campaign, summary_of};

const SCENARIO: &str = "scenarios/paper-elevator-loss.toml";

/// What `scripts/web_viewer_shot.py --result` writes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BrowserResult {
    seconds: f64,
    coloured: f64,
    /// The viewer's state when it first held data, and when the script stopped.
    first: Option<ViewerState>,
    last: Option<ViewerState>,
    /// The page's log says its gRPC stream connected.
    stream_connected: bool,
}

/// What the viewer says it holds (its WebHandle).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ViewerState {
    recording: Option<String>,
    panicked: bool,
    sim_time: Option<Span>,
}

/// A span of the `sim_time` timeline, ns.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Span {
    min: f64,
    max: f64,
}

/// A port whose next is free too (the viewer's and its stream's).
fn free_port_pair() -> u16 {
    loop {
        let p = free_port();
        if p < u16::MAX - 1 && std::net::TcpListener::bind(("127.0.0.1", p + 1)).is_ok() {
            return p;
        }
    }
}

/// `simbus` with `args`, started: the child, its stderr line by line as it prints them, and all
/// of it when it is done.
fn launch(args: &[&std::ffi::OsStr]) -> (std::process::Child, mpsc::Receiver<String>, std::thread::JoinHandle<String>) {
    let mut child = Command::new(bin("simbus")).args(args).current_dir(root()).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    let all = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            all.push_str(&line);
            all.push('\n');
            let _ = tx.send(line);
        }
        all
    });
    (child, rx, all)
}

/// The web viewer's address as the launcher printed it, checked to be on `port`.
fn printed_url(rx: &mpsc::Receiver<String>, port: u16) -> String {
    let url = line_after(rx, "web viewer: ", Duration::from_secs(60)).split_whitespace().next().unwrap().to_owned();
    assert!(url.starts_with(&format!("http://127.0.0.1:{port}/?url=")), "{url}");
    url
}

/// The first line starting with `lead`, its rest; a panic after `within`.
fn line_after(rx: &mpsc::Receiver<String>, lead: &str, within: Duration) -> String {
    let deadline = std::time::Instant::now() + within;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) if line.starts_with(lead) => return line[lead.len()..].to_owned(),
            Ok(_) => {}
            Err(e) => panic!("the launcher printed no line starting {lead:?} ({e})"),
        }
    }
}

fn open_in_chromium(url: &str, out: &Path) -> BrowserResult {
    let (shot, result) = (out.join("viewer-web.png"), out.join("browser.json"));
    let o = Command::new("python3")
        .arg(root().join("scripts/web_viewer_shot.py"))
        .args([url, shot.to_str().unwrap(), "--wait-s", "300", "--min-sim-s", "2", "--result"])
        .arg(&result)
        .arg("--log")
        .arg(out.join("browser.log"))
        .output()
        .expect("python3");
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_ne!(o.status.code(), Some(2), "no browser (scripts/test.sh installs chromium): {said}");
    let r: BrowserResult = serde_json::from_slice(&std::fs::read(&result).unwrap_or_else(|e| panic!("{}: {e}; {said}", result.display()))).unwrap_or_else(|e| panic!("{}: {e}", result.display()));
    assert!(o.status.success(), "the viewer showed no flight within 300 s: {r:?}; {said}");
    r
}

#[test]
fn a_browser_opening_the_printed_url_late_watches_the_paced_paper_run_from_its_start() {
    let port = free_port_pair();
    let out: PathBuf = simbus_tests::scratch("simbus-web", "paper");
    let web = format!("web={port}");
    let args = ["run", SCENARIO, "--pace", "1", "--viewer", &web, "--out"].map(std::ffi::OsStr::new);
    let (mut run, rx, all) = launch(&[&args[..], &[out.as_os_str()]].concat());
    let run_id = line_after(&rx, "run ", Duration::from_secs(60)).split_whitespace().next().unwrap().to_owned();
    let url = printed_url(&rx, port);

    // A late joiner: the browser opens 20 s into the 160 s run.
    std::thread::sleep(Duration::from_secs(20));
    let r = open_in_chromium(&url, &out);
    eprintln!("browser: {r:?}");
    assert!(r.stream_connected, "the page's log does not show its gRPC stream connected (see {})", out.join("browser.log").display());
    let first = r.first.as_ref().expect("the viewer never held data");
    assert_eq!(first.recording.as_deref(), Some(run_id.as_str()), "the viewer's recording is the run's");
    // It holds the run from its first tick although it joined 20 s in: the stream's history.
    assert_eq!(first.sim_time.as_ref().unwrap().min, 0.0, "{first:?}");
    let last = r.last.as_ref().unwrap();
    assert!(!last.panicked);
    let span = last.sim_time.as_ref().unwrap();
    assert!(span.max - span.min >= 2e9, "{last:?}");
    let (w, h, coloured) = coloured_fraction(&out.join("viewer-web.png"));
    // The share the native viewer's test asks of a screenshot with the flight plotted.
    assert!(coloured > 0.004 && r.coloured > 0.004, "{w}×{h}: {:.3} % plot colour", coloured * 100.0);

    // The browser, ingesting far slower than real time, held nothing back: the run flew at its
    // pace, and its recording is whole.
    let status = run.wait().unwrap();
    let said = all.join().unwrap();
    assert!(status.success(), "{said}");
    let summary = summary_of(&out);
    assert!(summary.completed, "{summary:?}");
    assert!(summary.wall_time_s < 1.5 * summary.sim_time_s, "paced at 1, the run took {} s for {} s", summary.wall_time_s, summary.sim_time_s);
    assert_eq!(summary.monitor_dropped, 0);
    let check = rrd_check(&out);
    assert_eq!((check.recorded_rows_min, check.values_different), (16_001, 0), "{check:?}");
    eprintln!("web viewer screenshot {} ({w}×{h}), {:.2} % plot colour after {} s; run wall time {:.1} s", out.join("viewer-web.png").display(), coloured * 100.0, r.seconds, summary.wall_time_s);
}

#[test]
fn a_campaign_served_on_the_web_streams_every_case_as_its_own_recording_while_it_runs() {
    let dir = simbus_tests::scratch("simbus-web", "campaign");
    std::fs::create_dir_all(&dir).unwrap();
    let campaign = short_campaign(&dir, 2);
    let (port, out) = (free_port_pair(), dir.join("out"));
    // Paced (a 30 s case takes 10 s), so the campaign outlasts the reader's start by far.
    let web = format!("web={port}");
    let flags = ["--jobs", "2", "--pace", "3", "--record", "--viewer", &web].map(std::ffi::OsStr::new);
    let (mut c, rx, all) = launch(&[&["campaign".as_ref(), campaign.as_os_str(), "--out".as_ref(), out.as_os_str()][..], &flags[..]].concat());
    printed_url(&rx, port);
    // A reader of the viewer's stream as a browser reads it (Rerun's own client, saving what
    // it receives); it stops when the stream ends.
    let capture = dir.join("stream.rrd");
    let mut reader = Command::new(rerun_binary())
        .arg(simbus_shared::viewer::web_stream_url(port))
        .args(["--port", "0", "--save"])
        .arg(&capture)
        .env("RERUN_ANALYTICS", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let status = c.wait().unwrap();
    let said = all.join().unwrap();
    assert!(status.success(), "{said}");
    let t0 = std::time::Instant::now();
    while reader.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(30), "the stream did not end with the campaign");
        std::thread::sleep(Duration::from_millis(100));
    }
    // Served only while the campaign ran: nothing listens on the ports now, no status is left.
    for p in [port, port + 1] {
        assert!(std::net::TcpStream::connect(("127.0.0.1", p)).is_err(), "port {p} still served");
    }
    assert!(!out.join("web-viewer.json").exists());

    // Every case is a recording of its own in the stream: its run's id, the case's 3,001
    // ticks, the very values of its trajectory.csv.
    let cases = finished_cases(&out);
    assert_eq!(cases.len(), 4, "{said}");
    let o = Command::new(bin("simbus-rrd")).arg("recordings").arg(&capture).output().unwrap();
    assert!(o.status.success(), "simbus-rrd recordings: {}", String::from_utf8_lossy(&o.stderr));
    let listed = String::from_utf8(o.stdout).unwrap();
    let mut streamed: Vec<(String, usize, String)> = listed
        .lines()
        .map(|l| {
            let mut words = l.splitn(3, ' ');
            let (id, ticks, name) = (words.next().unwrap(), words.next().unwrap(), words.next().unwrap_or(""));
            (id.to_owned(), ticks.parse().unwrap(), name.to_owned())
        })
        .collect();
    streamed.sort();
    let mut ids = Vec::new();
    for case in &cases {
        let run = case.parent().unwrap().join("run");
        let id = RunMarker::read(&run).unwrap().expect("run.json").run_id;
        let check = rrd_check_with(&run, &["--file".as_ref(), capture.as_os_str(), "--recording".as_ref(), id.as_ref()]);
        assert_eq!((check.csv_rows, check.recorded_rows_min, check.values_different), (3_001, 3_001, 0), "case {}: {check:?}", run.display());
        // And the case's own recording, saved beside it, is the same flight.
        assert!(rrd_check(&run).ok(), "{}", run.display());
        // Named in the viewer by the campaign and the case.
        let case_id = case.parent().unwrap().file_name().unwrap().to_string_lossy().into_owned();
        ids.push((id, 3_001, format!("short-sample {case_id}")));
    }
    ids.sort();
    assert_eq!(streamed, ids, "the stream's recordings are the cases'");
}

#[test]
fn a_campaign_viewer_where_it_cannot_serve_is_refused_saying_what_to_do() {
    let dir = simbus_tests::scratch("simbus-web", "refused");
    std::fs::create_dir_all(&dir).unwrap();
    let campaign = short_campaign(&dir, 1);
    let refused = |extra: &[&str]| {
        let o = Command::new(bin("simbus")).arg("campaign").arg(&campaign).arg("--out").arg(dir.join("out")).args(extra).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    assert!(refused(&["--viewer", "web", "--mode", "in-process"]).contains("in-process cases have no monitor to stream from; fly the campaign's cases as trios"));
    assert!(refused(&["--viewer", "web", "--engine", "slurm"]).contains("cannot reach; keep the cases' recordings (--record)"));
    assert!(refused(&["--viewer", "spawn"]).contains("a campaign serves only web[=PORT]"));
    assert!(refused(&["--viewer", "web=80"]).contains("a port from 1024 to 65534"));
    assert!(refused(&["--pace", "1", "--engine", "slurm"]).contains("--pace is for --engine local"));
    // Was: a taken port was found only once the campaign had planned (minutes, for a large one).
    let port = free_port_pair();
    let _taken = std::net::TcpListener::bind(("127.0.0.1", port + 1)).unwrap();
    assert!(refused(&["--viewer", &format!("web={port}")]).contains(&format!("--viewer web={port}: port {} is taken", port + 1)));
    // Refused before anything was planned.
    assert!(!dir.join("out").join("plan.json").exists());
}

#[test]
fn an_in_process_run_refuses_the_trios_viewer_and_pace_instead_of_ignoring_them() {
    let out = simbus_tests::scratch("simbus-web", "in-process");
    let refused = |extra: &[&str]| {
        let o = Command::new(bin("simbus")).args(["run", SCENARIO, "--in-process", "--out"]).arg(&out).args(extra).current_dir(root()).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    assert!(refused(&["--viewer", "web"]).contains("--viewer web: an --in-process run has no monitor to stream from"));
    assert!(refused(&["--pace", "1"]).contains("'--in-process' cannot be used with '--pace <PACE>'"));
    assert!(refused(&["--monitor", "live"]).contains("'--in-process' cannot be used with '--monitor <MONITOR>'"));
    assert!(!out.exists(), "a refused run leaves no folder");
}
