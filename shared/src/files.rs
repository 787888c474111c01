//! The JSON files one program writes and others read (`summary.json`, `monitor.json`,
//! `campaign.json`, `case.json`): read with the file named in every error, and written
//! atomically — to a file beside it, then renamed — so a reader never sees half a file, and a
//! process killed mid-write leaves the previous version or none, never a torn one. And whether
//! a program the runs need is on PATH.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::Path;

/// Whether a program named `exe` is in one of PATH's folders.
pub fn on_path(exe: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(exe).is_file()))
}

/// Reads `path` as a `what` ("simbus summary", "campaign.json", …); the error names the file.
pub fn read_json<T: DeserializeOwned>(path: &Path, what: &str) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not a {what}: {e}", path.display()))
}

/// Writes `value` to `path` as pretty JSON with a final newline, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)? + "\n";
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` atomically: to `path` with a `.tmp` suffix added, then renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_file_reads_back_and_leaves_no_temporary_beside_it() {
        let dir = std::env::temp_dir().join(format!("simbus-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.json");
        write_json(&path, &vec![1.5, 2.0]).unwrap();
        let back: Vec<f64> = read_json(&path, "list").unwrap();
        assert_eq!(back, vec![1.5, 2.0]);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::write(&path, "{").unwrap();
        let e = read_json::<Vec<f64>>(&path, "list").unwrap_err();
        assert!(e.contains("x.json") && e.contains("not a list"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
