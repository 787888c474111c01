//! What the process-level tests of several packages share.

use std::collections::HashSet;
use std::path::PathBuf;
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
            let Some(pid) = file_name.to_str().and_then(|n| n.strip_prefix(&lead)).and_then(|p| p.parse::<u32>().ok()) else { continue };
            if pid != std::process::id() && !std::path::Path::new("/proc").join(pid.to_string()).exists() {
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
pub fn bin_dir() -> PathBuf {
    bin("plant-proc").parent().unwrap().to_path_buf()
}

/// A JSON file, parsed.
pub fn json_file(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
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
