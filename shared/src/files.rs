//! How simbus reads its inputs and writes the files other programs read.
//!
//! Inputs (scenarios, campaigns, schedules, models, the JSON files the programs leave each
//! other) are read by [`read_input`]: from regular files only — a FIFO, a device, a folder, a
//! socket or a file of `/proc` or `/sys` is refused by name before a byte is read, so that no
//! read can block past SIGTERM or run until memory is gone — and at most their limit plus one
//! byte, so that a file larger than its limit is refused without being read whole.
//!
//! The JSON files one program writes and others read (`summary.json`, `monitor.json`,
//! `campaign.json`, `case.json`) are read with the file named in every error, and written
//! atomically — to a file beside it, then renamed — so a reader never sees half a file, and a
//! process killed mid-write leaves the previous version or none, never a torn one. And whether
//! a program the runs need is on PATH.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The most bytes a JSON file one simbus program leaves another may hold (a summary with a
/// long bus log is a few hundred kB).
pub const MAX_JSON_BYTES: u64 = 64 << 20;

/// Why an input could not be read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: is {kind}, not a regular file: a {what} is read from a regular file only")]
    NotRegular { path: PathBuf, what: String, kind: &'static str },
    #[error("{path}: larger than {limit} bytes, the most a {what} may hold")]
    TooLarge { path: PathBuf, what: String, limit: u64 },
    #[error("{path}: not UTF-8 text")]
    NotText { path: PathBuf },
}

/// What a file is when it is not a regular one, for the refusal.
fn kind_of(t: &std::fs::FileType) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("a folder")
    } else if t.is_fifo() {
        Some("a FIFO (named pipe)")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        Some("not a regular file")
    }
}

/// File systems whose files say they are regular but are made as they are read, with a size
/// of 0 that tells nothing (statfs(2)'s magic numbers: proc, sysfs, debugfs, tracefs).
const GENERATED_FILE_SYSTEMS: [i64; 4] = [0x9fa0, 0x6265_6572, 0x6462_6720, 0x7472_6163];

/// Reads the input file `path` (a `what`: "scenario", "campaign", …) whole, if it is a regular
/// file of at most `limit` bytes.
/// The most bytes a schedule file may hold (the paper's 44-point schedule is 0.66 MB): every
/// reader of every language reads at most this (the Python SDK's copy is checked against the
/// wire fixture).
pub const MAX_SCHEDULE_BYTES: u64 = 64 << 20;

pub fn read_input(path: &Path, what: &str, limit: u64) -> Result<Vec<u8>, InputError> {
    let file = open_regular(path, what)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(|source| InputError::Io { path: path.into(), source })?;
    if bytes.len() as u64 > limit {
        return Err(InputError::TooLarge { path: path.into(), what: what.into(), limit });
    }
    Ok(bytes)
}

/// Opens the input file `path` for reading if it is a regular file (see [`read_input`]): for a
/// reader that streams it (a recording decoded as it is read).
pub fn open_regular(path: &Path, what: &str) -> Result<std::fs::File, InputError> {
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    let io = |source| InputError::Io { path: path.into(), source };
    let not_regular = |kind| InputError::NotRegular { path: path.into(), what: what.into(), kind };
    // stat(2) first: it opens nothing, so a FIFO or a device is refused before anything blocks
    // on it or acts on being opened.
    if let Some(kind) = kind_of(&std::fs::metadata(path).map_err(io)?.file_type()) {
        return Err(not_regular(kind));
    }
    // Non-blocking, and checked again on the open file (it may have been swapped since).
    let file = std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY).open(path).map_err(io)?;
    if let Some(kind) = kind_of(&file.metadata().map_err(io)?.file_type()) {
        return Err(not_regular(kind));
    }
    // SAFETY: fstatfs(2) fills the struct we pass for an open descriptor.
    let mut fs: libc::statfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::fstatfs(file.as_raw_fd(), &mut fs) } == 0 && GENERATED_FILE_SYSTEMS.contains(&(fs.f_type as i64)) {
        return Err(not_regular("a file of /proc or /sys (made as it is read)"));
    }
    Ok(file)
}

/// [`read_input`] as UTF-8 text.
pub fn read_input_text(path: &Path, what: &str, limit: u64) -> Result<String, InputError> {
    String::from_utf8(read_input(path, what, limit)?).map_err(|_| InputError::NotText { path: path.into() })
}

/// The most bytes of a name that becomes a file or folder name (a case id, a scenario's name).
pub const MAX_NAME_BYTES: usize = 200;

/// Checks a name that becomes a file or folder name (a scenario's `name`, a campaign case's id,
/// a campaign's name): 1 to [`MAX_NAME_BYTES`] bytes of `A-Z a-z 0-9 . _ = -`, not starting with
/// `.` or `-`. So it is one path component, never `..`, never hidden, never a flag.
pub fn check_name(what: &str, name: &str) -> Result<(), String> {
    if !is_name(name) {
        return Err(format!("{what} {name:?}: {NAME_RULE}"));
    }
    Ok(())
}

/// What [`check_name`] allows, in words.
pub const NAME_RULE: &str = "1 to 200 characters of A-Z, a-z, 0-9, '.', '_', '=' and '-', not starting with '.' or '-' (it names a file or folder)";

fn is_name(name: &str) -> bool {
    let allowed = |b: u8| b.is_ascii_alphanumeric() || b"._=-".contains(&b);
    !name.is_empty() && name.len() <= MAX_NAME_BYTES && name.bytes().all(allowed) && !name.starts_with(['.', '-'])
}

/// `root` joined with `parts`, when no part is a symbolic link and each is one plain name (not
/// `..`, `.`, empty, nor holding a `/`): a path simbus writes into or removes inside a folder it
/// was given, which a link inside that folder could otherwise lead out of. The root itself may
/// be a link (the user named it). Every folder simbus clears or removes is checked with this.
pub fn inside(root: &Path, parts: &[&str]) -> Result<PathBuf, String> {
    let mut at = root.to_path_buf();
    for part in parts {
        if part.is_empty() || *part == "." || *part == ".." || part.contains('/') {
            return Err(format!("{}: {part:?} is not one name inside {}", at.join(part).display(), root.display()));
        }
        at.push(part);
        if at.symlink_metadata().is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(format!(
                "{} is a symbolic link: simbus writes and removes nothing through a link inside a folder it was given ({}), since it could lead outside; replace it by a folder",
                at.display(),
                root.display()
            ));
        }
    }
    Ok(at)
}

/// Where this user's runs' bus domains live, `/dev/shm/simbus-<uid>` (`bus::domain::root`, which
/// says why there): no file of a user's goes in it.
pub fn bus_root() -> PathBuf {
    // SAFETY: getuid(2) cannot fail.
    PathBuf::from(format!("/dev/shm/simbus-{}", unsafe { libc::getuid() }))
}

/// Where a path would be once made: its nearest existing ancestor's real path, with the rest
/// (a `..` in the rest undoes the name before it, which will then be a folder made for it).
pub fn resolved(p: &Path) -> Option<PathBuf> {
    let mut rest = Vec::new();
    let mut at = std::path::absolute(p).ok()?;
    loop {
        if let Ok(mut real) = std::fs::canonicalize(&at) {
            for part in rest.iter().rev() {
                match part {
                    c if c == std::ffi::OsStr::new("..") => {
                        real.pop();
                    }
                    c if c == std::ffi::OsStr::new(".") => {}
                    c => real.push(c),
                }
            }
            return Some(real);
        }
        rest.push(at.file_name().map_or_else(|| std::ffi::OsString::from(".."), std::ffi::OsStr::to_owned));
        at = at.parent()?.to_path_buf();
    }
}

/// Whether `p` is, or once made would be, inside the bus's folder ([`bus_root`]).
pub fn in_bus_root(p: &Path) -> bool {
    let root = bus_root();
    let root = std::fs::canonicalize(&root).unwrap_or(root);
    resolved(p).is_some_and(|r| r.starts_with(&root))
}

/// Writes `bytes` to `dir/name` atomically (the name a plain name, and the file replaced by a
/// rename: a symbolic link there is replaced, never followed).
pub fn write_inside(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    let path = inside(dir, &[name]).map_err(std::io::Error::other)?;
    write_atomic(&path, bytes)
}

/// The SHA-256 of `bytes`, in lowercase hex (what a summary records of the scenario it flew).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// A SHA-256 taken as the bytes go by: a writer hashes what it writes, so that a file changed
/// under it (swapped, cut and written on, edited in place) no longer matches what it says it wrote.
#[derive(Default, Clone)]
pub struct Sha256Stream(sha2::Sha256);

impl Sha256Stream {
    pub fn update(&mut self, bytes: &[u8]) {
        use sha2::Digest;
        self.0.update(bytes);
    }

    /// The hash of everything so far, in lowercase hex.
    pub fn hex(&self) -> String {
        use sha2::Digest;
        self.0.clone().finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// The size and SHA-256 of a regular file's contents, read in pieces (a recording may be large).
pub fn sha256_of_file(path: &Path, what: &str) -> Result<(u64, String), InputError> {
    use std::io::Read;
    let mut file = open_regular(path, what)?;
    let mut hash = Sha256Stream::default();
    let mut bytes = 0u64;
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf).map_err(|source| InputError::Io { path: path.into(), source })?;
        if n == 0 {
            return Ok((bytes, hash.hex()));
        }
        bytes += n as u64;
        hash.update(&buf[..n]);
    }
}

/// The device and inode a path names now (not following a link): what a writer compares with
/// its open file's to notice the path was given to another file while it wrote.
pub fn identity(path: &Path) -> std::io::Result<(u64, u64)> {
    Ok(identity_of(&std::fs::symlink_metadata(path)?))
}

/// The device and inode of a file's metadata (an open file's: `file.metadata()`).
pub fn identity_of(m: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (m.dev(), m.ino())
}

/// Refuses an input whose SHA-256 is not the one its run was begun with: a process of a run (a
/// restarted one above all) flies the scenario and schedule the launcher checked, or none.
pub fn check_sha256(path: &Path, text: &str, expected: Option<&str>) -> Result<(), String> {
    let Some(expected) = expected else { return Ok(()) };
    let got = sha256_hex(text.as_bytes());
    if got != expected {
        return Err(format!(
            "{}: changed since the run began (its SHA-256 is {got}, the run's {expected}): every process of a run flies the files the launcher checked; restore the file or fly a new run",
            path.display()
        ));
    }
    Ok(())
}

/// Whether a program named `exe` is in one of PATH's folders.
pub fn on_path(exe: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(exe).is_file()))
}

/// Reads `path` as a `what` ("simbus summary", "campaign.json", …); the error names the file.
pub fn read_json<T: DeserializeOwned>(path: &Path, what: &str) -> Result<T, String> {
    let text = read_input_text(path, what, MAX_JSON_BYTES).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not a {what}: {e}", path.display()))
}

/// Writes `value` to `path` as pretty JSON with a final newline, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)? + "\n";
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` atomically: to `path` with a `.tmp` suffix added, then renamed. A
/// link planted at either name is replaced, never followed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let named = |e: std::io::Error, p: &Path| std::io::Error::new(e.kind(), format!("{}: {e}", p.display()));
    // What is there is replaced only when it is a file (or a link, which is replaced, never
    // followed): a device, a FIFO, a socket or a folder at an output's path is the user's
    // mistake, and replacing it would destroy it (`--out /dev/full`).
    if let Ok(m) = path.symlink_metadata() {
        if let Some(kind) = kind_of(&m.file_type()).filter(|_| !m.file_type().is_symlink()) {
            return Err(std::io::Error::new(std::io::ErrorKind::AlreadyExists, format!("{}: is {kind}, not a regular file: not replacing it", path.display())));
        }
    }
    // The temporary name is this write's own: a link of either kind planted there (a hard link
    // shares another file) is removed, so that the write goes to a new file of its own.
    if tmp.symlink_metadata().is_ok_and(|m| m.file_type().is_symlink() || (m.is_file() && std::os::unix::fs::MetadataExt::nlink(&m) > 1)) {
        std::fs::remove_file(&tmp).map_err(|e| named(e, &tmp))?;
    }
    let mut file = open_no_follow(std::fs::OpenOptions::new().write(true).create(true).truncate(true), &tmp)?;
    let written = file.write_all(bytes).map_err(|e| named(e, &tmp));
    drop(file);
    // Nothing half-made is left behind: a temporary that cannot become the file is removed.
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path).map_err(|e| named(e, path))) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(())
}

/// Opens `path` with `options`, never through a symbolic link at `path` itself: a file simbus
/// writes into a run's folder (a log, a trajectory it continues, a lock) is the one there, not
/// whatever a link planted in its place leads to. The error names the file, and says so of a
/// link.
pub fn open_no_follow(options: &mut std::fs::OpenOptions, path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    // A hard link is another name of a file that may be anywhere on the file system: looked at
    // before opening (a truncating open would cut it first) and after (it may be planted
    // between).
    let shared = |m: &std::fs::Metadata| m.is_file() && m.nlink() > 1;
    let hard_link = || std::io::Error::other(format!("{}: is a hard link (the file has other names); simbus writes nothing another name shares: remove it", path.display()));
    if std::fs::symlink_metadata(path).is_ok_and(|m| shared(&m)) {
        return Err(hard_link());
    }
    // Without blocking: a FIFO planted at the path is refused below, not waited on.
    let file = options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_NOCTTY).open(path).map_err(|e| {
        if e.raw_os_error() == Some(libc::ELOOP) {
            std::io::Error::new(e.kind(), format!("{}: is a symbolic link; simbus writes nothing through a link in a folder it writes (it could lead anywhere): remove it", path.display()))
        } else {
            std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
        }
    })?;
    let m = file.metadata()?;
    if !m.is_file() {
        return Err(std::io::Error::other(format!("{}: not a regular file; simbus writes only regular files of its own", path.display())));
    }
    if shared(&m) {
        return Err(hard_link());
    }
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Was: `simbus design --out /dev/full` (and a status at `/dev/zero`) replaced the device
    /// node by a regular file; an output at a folder left a `.tmp` beside it.
    #[test]
    fn an_atomic_write_never_replaces_a_device_a_fifo_or_a_folder_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("simbus-write-atomic-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("folder")).unwrap();
        let fifo = dir.join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a path of the test's own folder.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        for (target, kind) in [(Path::new("/dev/null"), "a character device"), (fifo.as_path(), "a FIFO"), (dir.join("folder").as_path(), "a folder")] {
            let e = write_atomic(target, b"x").unwrap_err().to_string();
            assert!(e.contains(kind) && e.contains("not replacing it"), "{e}");
        }
        assert!(std::os::unix::fs::FileTypeExt::is_fifo(&std::fs::symlink_metadata(&fifo).unwrap().file_type()), "the FIFO is still one");
        assert!(std::fs::read_dir(&dir).unwrap().flatten().all(|e| !e.file_name().to_string_lossy().ends_with(".tmp")));
        write_atomic(&dir.join("plain.json"), b"{}").unwrap();
        assert_eq!(std::fs::read(dir.join("plain.json")).unwrap(), b"{}");
        let _ = std::fs::remove_dir_all(&dir);
    }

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

    #[test]
    fn the_hash_is_sha_256() {
        // FIPS 180-4's example "abc".
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[test]
    fn names_that_would_leave_their_folder_or_hide_are_refused() {
        assert!(NAME_RULE.contains(&MAX_NAME_BYTES.to_string()));
        for good in ["paper-elevator-loss", "adaptive__lambda_e=0.8", "s00001", "A.b_c"] {
            check_name("case id", good).unwrap();
        }
        for bad in ["", "..", "../x", "a/b", ".hidden", "-flag", "a b", "é", &"x".repeat(MAX_NAME_BYTES + 1)] {
            let e = check_name("case id", bad).unwrap_err();
            assert!(e.contains("case id") && e.contains("A-Z"), "{e}");
        }
    }

    #[test]
    fn a_path_inside_a_folder_goes_through_no_link_and_no_dot_dot() {
        let dir = std::env::temp_dir().join(format!("simbus-inside-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("cases")).unwrap();
        assert_eq!(inside(&dir, &["cases", "a"]).unwrap(), dir.join("cases/a"));
        assert!(inside(&dir, &["cases", "new"]).is_ok());
        for bad in [&["cases", ".."][..], &["..", "x"], &["cases", "a/b"], &[""]] {
            assert!(inside(&dir, bad).unwrap_err().contains("not one name"), "{bad:?}");
        }
        std::os::unix::fs::symlink("/", dir.join("cases/link")).unwrap();
        let e = inside(&dir, &["cases", "link", "etc"]).unwrap_err();
        assert!(e.contains("symbolic link"), "{e}");
        std::fs::remove_file(dir.join("cases/link")).unwrap();
        std::fs::remove_dir(dir.join("cases")).unwrap();
        std::os::unix::fs::symlink(std::env::temp_dir(), dir.join("cases")).unwrap();
        assert!(inside(&dir, &["cases", "a"]).is_err(), "a linked cases/ is refused");
        // A link where a file is written is replaced, not followed.
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "mine").unwrap();
        std::os::unix::fs::symlink(&victim, dir.join("REPORT.md")).unwrap();
        assert!(write_inside(&dir, "REPORT.md", b"report").is_err());
        std::fs::remove_file(dir.join("REPORT.md")).unwrap();
        write_inside(&dir, "REPORT.md", b"report").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
        // Nor is one planted at the temporary name a write goes through first.
        std::os::unix::fs::symlink(&victim, dir.join("status.json.tmp")).unwrap();
        write_atomic(&dir.join("status.json"), b"{}").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
        assert_eq!(std::fs::read_to_string(dir.join("status.json")).unwrap(), "{}");
        // Was (the eighth session): hard links planted at both names made the plant refuse its
        // summary and left the planted file as the folder's. The write goes through, to a new
        // file; the file the links share is untouched.
        std::fs::hard_link(&victim, dir.join("summary.json")).unwrap();
        std::fs::hard_link(&victim, dir.join("summary.json.tmp")).unwrap();
        write_atomic(&dir.join("summary.json"), b"{\"ticks\": 1}").unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("summary.json")).unwrap(), "{\"ticks\": 1}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
        assert!(!dir.join("summary.json.tmp").exists());
        std::os::unix::fs::symlink(&victim, dir.join("plant.log")).unwrap();
        let e = open_no_follow(std::fs::OpenOptions::new().append(true), &dir.join("plant.log")).unwrap_err();
        assert!(e.to_string().contains("symbolic link") && e.to_string().contains("plant.log"), "{e}");
        // Was (the seventh session): a hard link planted as a log or a trace had the run's lines
        // appended to the file it shares; a truncating open would cut it.
        std::fs::hard_link(&victim, dir.join("controller.log")).unwrap();
        for options in [std::fs::OpenOptions::new().append(true), std::fs::OpenOptions::new().write(true).create(true).truncate(true)] {
            let e = open_no_follow(options, &dir.join("controller.log")).unwrap_err();
            assert!(e.to_string().contains("hard link"), "{e}");
        }
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_fifo_a_device_a_folder_and_a_proc_file_are_refused_by_name_and_a_large_file_by_its_limit() {
        let dir = std::env::temp_dir().join(format!("simbus-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: mkfifo(3) on a NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        for (path, kind) in [(fifo.as_path(), "FIFO"), (Path::new("/dev/zero"), "character device"), (dir.as_path(), "folder"), (Path::new("/proc/self/status"), "/proc")] {
            let e = read_input(path, "scenario", 1 << 20).unwrap_err().to_string();
            assert!(e.contains(&path.display().to_string()) && e.contains(kind) && e.contains("regular file"), "{e}");
        }
        let big = dir.join("big");
        std::fs::write(&big, vec![b'x'; 1001]).unwrap();
        let e = read_input(&big, "scenario", 1000).unwrap_err().to_string();
        assert!(e.contains("larger than 1000 bytes") && e.contains("scenario"), "{e}");
        assert_eq!(read_input(&big, "scenario", 1001).unwrap().len(), 1001);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
