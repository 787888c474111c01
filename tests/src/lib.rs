//! What the process-level tests of several packages share.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// A scratch folder for one test, `<tmp>/<prefix>-<pid>/<name>`, emptied. The first call of a
/// test process for a prefix removes that prefix's folders of earlier test processes that are
/// no longer running: a run keeps its artefacts (the viewer screenshot, the recordings) for
/// inspection until the next one, and repeated runs do not fill the disk (a trio test run
/// leaves ~0.8 GB).
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    static CLEANED: Mutex<Option<HashSet<String>>> = Mutex::new(None);
    let tmp = std::env::temp_dir();
    let first = CLEANED.lock().unwrap().get_or_insert_with(HashSet::new).insert(prefix.to_owned());
    if first {
        let lead = format!("{prefix}-");
        for entry in std::fs::read_dir(&tmp).into_iter().flatten().flatten() {
            let file_name = entry.file_name();
            let pid = file_name.to_str().and_then(|n| n.strip_prefix(&lead)).and_then(|p| p.parse::<u32>().ok());
            if pid.is_some_and(finished) {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
    }
    let d = tmp.join(format!("{prefix}-{}", std::process::id())).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The workspace's root folder.
pub fn root() -> PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The workspace's binaries, next to the running test's own executable (cargo builds them for
/// the integration tests of their packages).
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap();
    let p = dir.join(name);
    assert!(p.exists(), "{} not built; run the tests with `cargo test --workspace`", p.display());
    p
}

/// The folder of [`bin`]'s binaries, for `SIMBUS_BIN` (scripts/run.sh then uses them as built).
/// The run id of the launcher `child` flies into `out`, once it has claimed the folder (its
/// marker written); a launcher that claims nothing in 30 s is killed and reaped, and the test
/// fails.
pub fn run_id_once_claimed(child: &mut std::process::Child, out: &Path) -> String {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < std::time::Duration::from_secs(30) {
        if let Ok(Some(m)) = simbus_shared::run_folder::RunMarker::read(out) {
            return m.run_id;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let _ = child.kill();
    let _ = child.wait();
    panic!("no run marker in {} after 30 s", out.display());
}

pub fn bin_dir() -> PathBuf {
    bin("plant-proc").parent().unwrap().to_path_buf()
}

/// A run's `trajectory.csv`, as numbers by column name.
pub struct Trajectory {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Trajectory {
    pub fn read(run: &std::path::Path) -> Self {
        let path = run.join("trajectory.csv");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let header = lines.next().expect("a header").split(',').map(str::to_owned).collect();
        let rows = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        Self { header, rows }
    }

    /// A column's values, one a tick.
    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// A bus run id for a test, `t<pid>-<tag>`. The first call of a test process removes the bus
/// resources (`shared::bus::run_resources`) that test processes no longer running left behind:
/// tests start their processes directly, not through the launcher, which cleans up itself.
pub fn bus_run_id(tag: &str) -> String {
    static CLEANED: std::sync::Once = std::sync::Once::new();
    CLEANED.call_once(|| {
        let dead = |id: &str| id.strip_prefix('t').and_then(|r| r.split('-').next()).and_then(|p| p.parse::<u32>().ok()).is_some_and(finished);
        for id in simbus_shared::bus::runs_with_resources().iter().filter(|id| dead(id)) {
            let _ = simbus_shared::bus::remove_run_resources(id);
        }
    });
    format!("t{}-{tag}", std::process::id())
}

/// Whether `pid` is another test process that is no longer running (its leftovers may go).
fn finished(pid: u32) -> bool {
    pid != std::process::id() && !std::path::Path::new("/proc").join(pid.to_string()).exists()
}

use simbus_shared::scenario::SilentPolicy;
pub use simbus_shared::summary::Summary;
use simbus_shared::summary::{BusAccount, ControllerEvent};

/// A run folder's `summary.json`, typed.
pub fn summary_of(dir: &std::path::Path) -> Summary {
    Summary::read(dir).unwrap_or_else(|e| panic!("{e}"))
}

/// The bus's account of a run flown through the trio.
pub fn bus(s: &Summary) -> &BusAccount {
    s.bus.as_ref().unwrap_or_else(|| panic!("no bus account in a summary of mode {:?}", s.mode))
}

/// The first missed deadline the plant reported: its tick and the policy that handled it.
pub fn missed_deadline(s: &Summary) -> Option<(u64, SilentPolicy)> {
    bus(s).controller_events.iter().find_map(|e| if let ControllerEvent::MissedDeadline { tick, policy, .. } = e { Some((*tick, *policy)) } else { None })
}

/// A campaign for the tests: a 30 s climb with an elevator loss and a seeded noisy q sensor, and a campaign over it: a
/// seeded sample of `draws` (λe, fault time) pairs × nominal and adaptive.
pub fn short_campaign(dir: &Path, draws: usize) -> PathBuf {
    std::fs::write(
        dir.join("base.toml"),
        r#"name = "short"
duration_s = 30.0
dt_s = 0.01
[command]
waypoints = [
    { t_s = 0.0, velocity_fps = 2000.0, altitude_ft = 50000.0 },
    { t_s = 10.0, velocity_fps = 2287.5, altitude_ft = 50561.5 },
    { t_s = 20.0, velocity_fps = 2575.0, altitude_ft = 52148.4 },
    { t_s = 30.0, velocity_fps = 2862.5, altitude_ft = 54614.3 },
]
[[fault]]
kind = "channel-effectiveness"
start_s = 10.0
lambda = [1.0, 0.8, 1.0]
[[fault]]
kind = "sensor-noise"
start_s = 5.0
signal = "q"
sigma = 0.05
seed = 21
"#,
    )
    .unwrap();
    let path = dir.join("campaign.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"short-sample\"\nbase = \"base.toml\"\ncontrollers = [\"nominal\", \"adaptive\"]\n[sample]\ncases = {draws}\nseed = 5\n\
             [[parameter]]\nname = \"lambda_e\"\nset = \"fault[0].lambda[1]\"\nmin = 0.2\nmax = 1.0\n\
             [[parameter]]\nname = \"fault_time_s\"\nset = \"fault[0].start_s\"\nmin = 5.0\nmax = 20.0\n"
        ),
    )
    .unwrap();
    path
}

/// The running processes but this one, from /proc: (pid, command line with spaces between the
/// arguments).
pub fn processes() -> Vec<(i32, String)> {
    let mut v = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else { continue };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else { continue };
        if pid != std::process::id() as i32 {
            v.push((pid, String::from_utf8_lossy(&cmdline).replace('\0', " ")));
        }
    }
    v
}

/// The `case.json` of every finished case of a campaign folder, sorted (cases set aside as
/// `.unreadable` left out).
pub fn finished_cases(out: &Path) -> Vec<PathBuf> {
    let cases = std::fs::read_dir(out.join("cases")).into_iter().flatten().flatten().filter(|e| !e.file_name().to_string_lossy().contains(".unreadable"));
    let mut v: Vec<PathBuf> = cases.map(|e| e.path().join("case.json")).filter(|p| p.exists()).collect();
    v.sort();
    v
}

/// A text file's contents; a panic naming the file when it cannot be read.
pub fn read_text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The share of a PNG's pixels in plot colours (saturated: max − min channel > 80 of 255). The
/// viewer's own chrome is grey; plotted lines are coloured.
pub fn coloured_fraction(png_path: &Path) -> (u32, u32, f64) {
    let decoder = png::Decoder::new(std::fs::File::open(png_path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3 && info.bit_depth == png::BitDepth::Eight, "{:?} {:?}", info.color_type, info.bit_depth);
    let pixels = buf[..info.buffer_size()].chunks(channels);
    let n = (info.width * info.height) as f64;
    let coloured = pixels.filter(|p| p[..3].iter().max().unwrap() - p[..3].iter().min().unwrap() > 80).count() as f64;
    (info.width, info.height, coloured / n)
}

/// A port on 127.0.0.1 free when asked.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// `simbus-rrd check`: the run's recording read back with Rerun's decoder against its CSV.
pub fn rrd_check(out: &Path) -> simbus_shared::summary::RecordingCheck {
    rrd_check_with(out, &[])
}

/// [`rrd_check`] with more arguments (`--file RRD --recording ID`: another file's recording).
pub fn rrd_check_with(out: &Path, extra: &[&std::ffi::OsStr]) -> simbus_shared::summary::RecordingCheck {
    let o = Command::new(bin("simbus-rrd")).args(["check", "--json"]).arg(out).args(extra).output().unwrap();
    assert!(o.status.code().is_some_and(|c| c <= 1), "simbus-rrd: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The Rerun binary itself (the `rerun` on PATH is a Python wrapper that runs it as a child, so
/// a signal to the wrapper would not reach it).
pub fn rerun_binary() -> PathBuf {
    let o = Command::new("python3").args(["-c", "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))"]).output().expect("python3");
    assert!(o.status.success(), "the Rerun viewer is not installed (pip install rerun-sdk==0.36.3; scripts/test.sh does it)");
    PathBuf::from(String::from_utf8(o.stdout).unwrap().trim())
}
