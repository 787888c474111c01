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
