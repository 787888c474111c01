//! A run's domain on the machine: its id, its iceoryx2 configuration (own prefix, own root
//! folder), the files iceoryx2 makes for it, the hold every process of it takes, and the
//! removal of what it leaves once its processes are gone — of what iceoryx2 made for it and
//! nothing else.

use super::Svc;
use iceoryx2::prelude::*;
use std::time::Duration;

/// Validates a run id: 1–24 characters of [a-z0-9-] (it names files and shared memory).
pub fn check_run_id(run_id: &str) -> Result<(), String> {
    if run_id.is_empty() || run_id.len() > 24 || !run_id.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-') {
        return Err(format!("--run-id {run_id:?}: use 1 to 24 characters of a-z, 0-9 and '-'"));
    }
    Ok(())
}

/// Where this user's runs' iceoryx2 domains live: `/dev/shm/simbus-<uid>/<run id>/`, beside the
/// shared memory itself. On tmpfs, because joining a run creates and opens dozens of small
/// files (service configurations, node and port tags) that iceoryx2 fsyncs: on a disk that is
/// 8–10 ms a process, on tmpfs 2 ms. One folder a user, so that two users' runs never share one.
pub fn root() -> std::path::PathBuf {
    crate::files::bus_root()
}
/// Where iceoryx2 keeps its shared-memory files (POSIX shm on Linux).
const SHM: &str = "/dev/shm";

/// The file-name prefix of a run's shared-memory files and other iceoryx2 resources.
fn resource_prefix(run_id: &str) -> String {
    format!("sb{run_id}_")
}

/// The iceoryx2 configuration of one run: its own prefix and root directory, built in code
/// (`Config::default()` reads no file; `Config::global_config()`, which would read
/// `./config/iceoryx2.toml`, is never used).
pub fn run_config(run_id: &str) -> Result<Config, String> {
    check_run_id(run_id)?;
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(resource_prefix(run_id).as_bytes()).map_err(|e| format!("prefix: {e:?}"))?;
    cfg.global.set_root_path(&Path::new(format!("{}/{run_id}/", root().display()).as_bytes()).map_err(|e| format!("root path: {e:?}"))?);
    Ok(cfg)
}

/// The name endings of the files iceoryx2 makes (its configuration's suffixes, read from it so
/// that they are written once, with the files an event and a node monitor add to theirs).
fn iceoryx2_suffixes(cfg: &Config) -> Vec<String> {
    let s = &cfg.global.service;
    let n = &cfg.global.node;
    let mut suffixes: Vec<String> = [
        &s.data_segment_suffix,
        &s.static_config_storage_suffix,
        &s.dynamic_config_storage_suffix,
        &s.connection_suffix,
        &s.event_connection_suffix,
        &s.blackboard_mgmt_suffix,
        &s.blackboard_data_suffix,
        &s.type_definition_suffix,
        &n.monitor_suffix,
        &n.static_config_suffix,
        &n.service_tag_suffix,
        &n.port_tag_suffix,
        &n.global_mgmt_suffix,
    ]
    .iter()
    .map(|f| String::from_utf8_lossy(f.as_bytes()).into_owned())
    .collect();
    suffixes.extend([".event_mgmt", ".node_monitor_owner_lock", ".node_monitor_context"].map(str::to_owned));
    suffixes
}

/// Whether `name` is a file iceoryx2 makes for the run of `prefix`, by the shapes its names
/// take: the prefix, then a service's or a node's id — 40 hex digits (a service's hash) or a
/// decimal number (a node's or a port's id) — then what iceoryx2 adds to it, ending in one of
/// its suffixes:
///
/// ```text
/// <hash>_<port>[_<port>].{data,dynamic,event_mgmt,connection,…}   (shared memory)
/// <hash>_node.<version>.global_mgmt                                (shared memory)
/// <hash>.{service,service_tag}   <id>.{event,port_tag,node_monitor…}   node.details
/// ```
///
/// A user's `sb<run id>_notes.txt`, `sb<run id>_mybackup.connection` or
/// `sb<run id>_photo.node_monitor` is none of them.
fn made_by_iceoryx2(name: &str, prefix: &str, suffixes: &[String]) -> bool {
    let Some(rest) = name.strip_prefix(prefix) else { return false };
    if rest == "node.details" {
        return true;
    }
    let Some(suffix) = suffixes.iter().filter(|s| rest.len() > s.len() && rest.ends_with(s.as_str())).max_by_key(|s| s.len()) else { return false };
    let stem = &rest[..rest.len() - suffix.len()];
    let hex40 = |t: &str| t.len() == 40 && t.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
    let decimal = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    let mut parts = stem.split('_');
    let first = parts.next().unwrap_or("");
    let tail: Vec<&str> = parts.collect();
    if hex40(first) {
        // `<hash>`, `<hash>_<port>…`, or the global management segment `<hash>_node.<version>`.
        let version = tail.first().and_then(|t| t.strip_prefix("node.")).is_some_and(|v| [v].into_iter().chain(tail[1..].iter().copied()).all(|t| t.split('.').all(decimal)));
        return tail.iter().all(|t| decimal(t)) || version;
    }
    decimal(first) && tail.is_empty()
}

/// A run's files as they are on the machine: what iceoryx2 made for it (removable once its
/// processes are gone) and what else is where it keeps them (never removed: a user's).
#[derive(Debug, Default)]
pub struct RunFiles {
    /// Shared-memory files and domain-folder files, then the folders they leave empty, deepest
    /// first, then the run's lock last (a process joining meanwhile finds it gone and makes it
    /// anew).
    pub made: Vec<std::path::PathBuf>,
    /// What is in the run's domain folder that iceoryx2 does not make.
    pub foreign: Vec<std::path::PathBuf>,
}

/// Looks at what the run `run_id` has on the machine (see [`RunFiles`]). The domain folder is
/// walked without following links: a link is foreign whatever its name.
pub fn run_files(run_id: &str) -> RunFiles {
    let mut files = RunFiles::default();
    let Ok(cfg) = run_config(run_id) else { return files };
    let prefix = resource_prefix(run_id);
    let suffixes = iceoryx2_suffixes(&cfg);
    if let Ok(entries) = std::fs::read_dir(SHM) {
        let mut shm: Vec<_> =
            entries.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_file()) && e.file_name().to_str().is_some_and(|n| made_by_iceoryx2(n, &prefix, &suffixes))).map(|e| e.path()).collect();
        shm.sort();
        files.made.extend(shm);
    }
    let folder = root().join(run_id);
    if std::fs::symlink_metadata(&folder).is_ok_and(|m| m.is_dir()) {
        let mut folders = Vec::new();
        walk_domain(&folder, 0, &prefix, &suffixes, &mut files, &mut folders);
        // Deepest first: each is removed only once what it held is gone.
        folders.reverse();
        files.made.extend(folders);
    } else if std::fs::symlink_metadata(&folder).is_ok() {
        files.foreign.push(folder);
    }
    let lock = lock_path(run_id);
    match std::fs::symlink_metadata(&lock) {
        Ok(m) if m.is_file() && m.len() == 0 => files.made.push(lock),
        Ok(_) => files.foreign.push(lock),
        Err(_) => {}
    }
    files
}

/// The domain folder's layout: `nodes/` (one folder per node id, of decimal digits) and
/// `services/` at depth 1, iceoryx2's files at any depth.
fn walk_domain(dir: &std::path::Path, depth: usize, prefix: &str, suffixes: &[String], files: &mut RunFiles, folders: &mut Vec<std::path::PathBuf>) {
    folders.push(dir.to_path_buf());
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.flatten().collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let name = e.file_name().to_string_lossy().into_owned();
        let Ok(kind) = e.file_type() else { continue };
        let ours_dir = match depth {
            0 => name == "nodes" || name == "services",
            1 => !name.is_empty() && name.bytes().all(|b| b.is_ascii_digit()) && dir.file_name().is_some_and(|d| d == "nodes"),
            _ => false,
        };
        if kind.is_dir() && ours_dir {
            walk_domain(&e.path(), depth + 1, prefix, suffixes, files, folders);
        } else if (kind.is_file() || (std::os::unix::fs::FileTypeExt::is_socket(&kind) && name.ends_with(".event"))) && made_by_iceoryx2(&name, prefix, suffixes) {
            // An event's `<id>.event` is a Unix socket iceoryx2 binds (its listener's), left
            // behind when the listener was killed.
            files.made.push(e.path());
        } else {
            files.foreign.push(e.path());
        }
    }
}

/// What a run leaves on the machine that iceoryx2 made for it (see [`run_files`]).
pub fn run_resources(run_id: &str) -> Vec<std::path::PathBuf> {
    run_files(run_id).made
}

/// The run's lock file, beside its domain folder: every process of the run holds it shared.
fn lock_path(run_id: &str) -> std::path::PathBuf {
    root().join(format!("{run_id}.lock"))
}

/// The run ids that have resources on the machine (a domain folder, shared-memory files that
/// iceoryx2 made, a lock).
pub fn runs_with_resources() -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(root())
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .map(|n| n.strip_suffix(".lock").map_or(n.clone(), str::to_owned))
        .filter(|id| check_run_id(id).is_ok())
        .collect();
    if let Ok(entries) = std::fs::read_dir(SHM) {
        ids.extend(entries.flatten().filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let id = name.strip_prefix("sb")?.split('_').next()?.to_string();
            check_run_id(&id).is_ok().then_some(id)
        }));
    }
    ids.sort();
    ids.dedup();
    ids.retain(|id| !run_resources(id).is_empty());
    ids
}

/// Removes what [`run_resources`] finds: files one by one (never a folder with what is in it),
/// then the folders left empty. What is not iceoryx2's stays, and is named in the error. Call it
/// only when no process of the run is left: the resources belong to nobody then, and left
/// behind they pile up run after run.
pub fn remove_run_resources(run_id: &str) -> Result<(), String> {
    check_run_id(run_id)?;
    let files = run_files(run_id);
    let mut failed = Vec::new();
    for path in &files.made {
        let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
        let removed = if is_dir { std::fs::remove_dir(path) } else { std::fs::remove_file(path) };
        match removed {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            // A folder that still holds a user's file stays, named below.
            Err(_) if is_dir && !files.foreign.is_empty() => {}
            Err(e) => failed.push(format!("{}: {e}", path.display())),
            Ok(()) => {}
        }
    }
    if !files.foreign.is_empty() {
        let names: Vec<String> = files.foreign.iter().map(|p| p.display().to_string()).collect();
        failed.push(format!("left what iceoryx2 does not make: {}", names.join(", ")));
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!("could not remove all of run {run_id}'s bus resources: {}", failed.join("; ")))
    }
}

/// Removes run locks that nothing holds and that guard nothing: the lock of a run with no
/// other file left on the machine (its last process ended without giving up its hold: killed,
/// or gone before it could clean). Each is taken exclusively before it goes, as the last
/// process out takes it, so a process joining meanwhile finds it gone and makes it anew.
/// Returns how many went.
pub fn sweep_stale_locks() -> usize {
    let mut swept = 0;
    for e in std::fs::read_dir(root()).into_iter().flatten().flatten() {
        let Some(id) = e.file_name().to_str().and_then(|n| n.strip_suffix(".lock")).map(str::to_owned) else { continue };
        if check_run_id(&id).is_err() || !e.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        let Ok(file) = std::fs::OpenOptions::new().read(true).open(e.path()) else { continue };
        if !flock(&file, libc::LOCK_EX | libc::LOCK_NB) {
            continue; // held: a live run
        }
        // Ours are empty: a lock file with something in it is a user's.
        let files = run_files(&id);
        if e.metadata().is_ok_and(|m| m.len() == 0) && files.made.len() == 1 && files.foreign.is_empty() && std::fs::remove_file(e.path()).is_ok() {
            swept += 1;
        }
    }
    swept
}

/// Whether SIGTERM or SIGINT has come (the launcher stopping the trio, Ctrl-C, the launcher's
/// death through the parent-death signal). A process's loops look at it and end as they would
/// at the run's end — the plant aborting the run with its summary, the monitor flushing what it
/// has — so their iceoryx2 resources are released, never left in shared memory.
pub fn terminated() -> bool {
    termination_flag().load(std::sync::atomic::Ordering::Relaxed)
}

fn termination_flag() -> &'static std::sync::Arc<std::sync::atomic::AtomicBool> {
    static FLAG: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
            // A handler that cannot be installed leaves the default action (the process ends).
            let _ = signal_hook::flag::register(sig, flag.clone());
        }
        flag
    })
}

/// A process's hold on its run: a shared `flock(2)` on the run's lock file
/// (`<root>/<run id>.lock`, [`root`]), taken before it joins the bus and given up when it leaves (drop it
/// last). Whoever gives up the last hold — it then takes the lock exclusively, which only the
/// last can — removes the run's bus resources, once no live node of the run is left (a process
/// that takes no hold, started by hand, still counts by its node). So a run's resources go with
/// its last process however its processes end, whatever language they are written in (the
/// launcher holds the run for a controller command's whole process group, and for the run's
/// whole length), and no two of them can each leave thinking the other is still there.
pub struct RunHold {
    run_id: String,
    file: Option<std::fs::File>,
}

fn flock(file: &std::fs::File, op: i32) -> bool {
    use std::os::unix::io::AsRawFd;
    // SAFETY: flock(2) on a descriptor we own.
    unsafe { libc::flock(file.as_raw_fd(), op) == 0 }
}

/// This user's bus root, made owner-only (0700) whatever the umask; one that is a link, of
/// another owner, or not a folder is refused (another user able to write it could replace a
/// run's lock and domain); one of this user's with looser permissions is tightened.
pub fn ensure_root() -> Result<std::path::PathBuf, String> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let root = root();
    match std::fs::DirBuilder::new().mode(0o700).create(&root) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(format!("creating {}: {e}", root.display())),
    }
    let m = std::fs::symlink_metadata(&root).map_err(|e| format!("{}: {e}", root.display()))?;
    // SAFETY: getuid(2) cannot fail.
    let uid = unsafe { libc::getuid() };
    if !m.is_dir() {
        return Err(format!("{}: not a folder (a link?): the bus root must be this user's own folder; remove it", root.display()));
    }
    if m.uid() != uid {
        return Err(format!("{}: owned by uid {}, not this user ({uid}): the bus root must be this user's own folder; remove it", root.display(), m.uid()));
    }
    if m.mode() & 0o077 != 0 {
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o700)).map_err(|e| format!("{}: {e}", root.display()))?;
    }
    Ok(root)
}

impl RunHold {
    /// Holds the run `run_id` (and makes SIGTERM and SIGINT a flag its loops look at, so that
    /// it leaves the bus cleanly when stopped).
    pub fn take(run_id: &str) -> Result<Self, String> {
        use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
        check_run_id(run_id)?;
        let _ = termination_flag();
        ensure_root()?;
        let path = lock_path(run_id);
        let started = std::time::Instant::now();
        loop {
            let file = std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(false).mode(0o600).open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            // An exclusive hold lasts only while the last process out removes the resources.
            if !flock(&file, libc::LOCK_SH | libc::LOCK_NB) {
                if started.elapsed() > Duration::from_secs(10) {
                    return Err(format!("{}: held exclusively for 10 s (a process removing the run's resources is stuck?)", path.display()));
                }
                std::thread::sleep(Duration::from_millis(1));
                continue;
            }
            // Held — but the file may have been removed (by a last process out) since it was
            // opened: then its lock guards nothing, and the new file is the run's.
            let same = std::fs::metadata(&path).ok().zip(file.metadata().ok()).is_some_and(|(a, b)| a.ino() == b.ino() && a.dev() == b.dev());
            if same {
                return Ok(Self { run_id: run_id.into(), file: Some(file) });
            }
        }
    }

    /// Whether anyone holds the run `run_id` now (a live run's processes, its launcher).
    pub fn held(run_id: &str) -> bool {
        let Ok(file) = std::fs::OpenOptions::new().read(true).open(lock_path(run_id)) else { return false };
        let free = flock(&file, libc::LOCK_EX | libc::LOCK_NB);
        if free {
            flock(&file, libc::LOCK_UN);
        }
        !free
    }
}

impl Drop for RunHold {
    fn drop(&mut self) {
        let Some(file) = self.file.take() else { return };
        flock(&file, libc::LOCK_UN);
        if !flock(&file, libc::LOCK_EX | libc::LOCK_NB) {
            return; // another process still holds the run: the last one out cleans
        }
        if live_nodes(&self.run_id) == 0 {
            let _ = remove_run_resources(&self.run_id);
        }
    }
}

/// Alive nodes of a run (after removing what dead ones left): a process started by hand that
/// holds no lock still keeps its run's resources.
pub fn live_nodes(run_id: &str) -> usize {
    let Ok(cfg) = run_config(run_id) else { return 0 };
    clean_dead_nodes(&cfg);
    let mut alive = 0;
    let _ = Node::<Svc>::list(&cfg, |state| {
        alive += usize::from(!matches!(state, NodeState::Dead(_)));
        CallbackProgression::Continue
    });
    alive
}

/// Makes a run's files owner-only: its domain folder (0700, so nothing inside is reachable by
/// another user) and its shared-memory files (0600; iceoryx2 makes its per-domain node counter
/// world-writable on purpose, for domains shared between users, which a run never is).
pub(crate) fn restrict_permissions(run_id: &str) {
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::set_permissions(root().join(run_id), std::fs::Permissions::from_mode(0o700));
    let Ok(cfg) = run_config(run_id) else { return };
    let (prefix, suffixes) = (resource_prefix(run_id), iceoryx2_suffixes(&cfg));
    for e in std::fs::read_dir(SHM).into_iter().flatten().flatten() {
        if e.file_type().is_ok_and(|t| t.is_file())
            && e.file_name().to_str().is_some_and(|n| made_by_iceoryx2(n, &prefix, &suffixes))
            && e.metadata().is_ok_and(|m| m.permissions().mode() & 0o077 != 0)
        {
            let _ = std::fs::set_permissions(e.path(), std::fs::Permissions::from_mode(0o600));
        }
    }
}

/// Removes what crashed nodes of a run's domain left behind; returns how many were cleaned.
pub fn clean_dead_nodes(cfg: &Config) -> usize {
    let mut cleaned = 0;
    let _ = Node::<Svc>::list(cfg, |state| {
        if let NodeState::Dead(view) = state {
            if view.try_remove_stale_resources().is_ok() {
                cleaned += 1;
            }
        }
        CallbackProgression::Continue
    });
    cleaned
}

/// Whether a node of that name is in the domain and not known dead. Only a node iceoryx2 knows
/// to be dead is gone: one it cannot inspect right now (busy, stopped, racing its own creation)
/// counts as there.
pub fn node_present(cfg: &Config, name: &str) -> bool {
    use iceoryx2::node::NodeView;
    let mut present = false;
    let _ = Node::<Svc>::list(cfg, |state| {
        match &state {
            // An alive node whose details cannot be read right now (busy, being written) may be
            // the one asked for: it counts as there, as the inaccessible ones do.
            NodeState::Alive(v) => present |= v.details().as_ref().is_none_or(|d| d.name().as_str() == name),
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => present = true,
            NodeState::Dead(_) => {}
        }
        CallbackProgression::Continue
    });
    present
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removing_a_runs_resources_takes_what_iceoryx2_made_and_leaves_a_users_files_named() {
        let run_id = "domain-test-users-files";
        let cfg = run_config(run_id).unwrap();
        let node = NodeBuilder::new().config(&cfg).create::<Svc>().unwrap();
        let service = node.service_builder(&"domain-test".try_into().unwrap()).publish_subscribe::<u64>().open_or_create().unwrap();
        let publisher = service.publisher_builder().create().unwrap();
        assert!(run_files(run_id).made.iter().any(|p| p.starts_with(SHM) && p.extension().is_some_and(|e| e == "data")), "{:?}", run_files(run_id));
        // A user's files that carry the run's prefix or sit in its domain folder.
        let shm_note = std::path::PathBuf::from(format!("{SHM}/sb{run_id}_notes.txt"));
        let folder_note = root().join(run_id).join("notes.txt");
        let planted_link = root().join(run_id).join("services").join(format!("sb{run_id}_0123456789abcdef0123456789abcdef01234567.service_link"));
        std::fs::write(&shm_note, "mine").unwrap();
        std::fs::write(&folder_note, "mine").unwrap();
        std::os::unix::fs::symlink(&shm_note, &planted_link).unwrap();
        drop(publisher);
        drop(service);
        drop(node);

        let err = remove_run_resources(run_id).unwrap_err();
        assert!(err.contains("notes.txt") && err.contains("service_link"), "{err}");
        assert_eq!(std::fs::read_to_string(&shm_note).unwrap(), "mine");
        assert_eq!(std::fs::read_to_string(&folder_note).unwrap(), "mine");
        let left = run_files(run_id);
        assert!(left.made.iter().all(|p| p.is_dir()), "only folders that still hold a user's file are left: {left:?}");
        assert_eq!(left.foreign.len(), 2, "{left:?}");
        let ours = |n: &str| n.starts_with(&format!("sb{run_id}_")) && n != format!("sb{run_id}_notes.txt");
        assert!(!std::fs::read_dir(SHM).unwrap().flatten().any(|e| ours(&e.file_name().to_string_lossy())));

        std::fs::remove_file(&shm_note).unwrap();
        std::fs::remove_dir_all(root().join(run_id)).unwrap();
        assert!(run_resources(run_id).is_empty());
    }

    #[test]
    fn a_lock_that_guards_nothing_is_swept_and_a_held_one_stays() {
        std::fs::create_dir_all(root()).unwrap();
        let stale = root().join("domain-test-stale.lock");
        std::fs::write(&stale, "").unwrap();
        let users = root().join("domain-test-users.lock");
        std::fs::write(&users, "my notes").unwrap();
        let held = RunHold::take("domain-test-held").unwrap();
        sweep_stale_locks();
        assert!(!stale.exists());
        assert_eq!(std::fs::read_to_string(&users).unwrap(), "my notes", "a lock file with something in it is not ours");
        std::fs::remove_file(&users).unwrap();
        assert!(root().join("domain-test-held.lock").exists());
        assert!(RunHold::held("domain-test-held"));
        drop(held);
        assert!(!root().join("domain-test-held.lock").exists(), "the last hold out removes the run's lock");
    }

    /// Was: a listener killed outright left its `<id>.event` socket, which `clean-bus` called a
    /// user's (it took only regular files for iceoryx2's).
    #[test]
    fn an_event_socket_a_killed_listener_left_is_iceoryx2s_and_is_removed() {
        let id = format!("domain-test-sock-{}", std::process::id());
        let folder = root().join(&id);
        std::fs::create_dir_all(&folder).unwrap();
        let socket = folder.join(format!("{}316913088628797824819624159401.event", resource_prefix(&id)));
        drop(std::os::unix::net::UnixListener::bind(&socket).unwrap());
        assert!(socket.exists(), "the socket outlives its listener");
        let mine = folder.join("mine.sock");
        drop(std::os::unix::net::UnixListener::bind(&mine).unwrap());
        let files = run_files(&id);
        assert!(files.made.contains(&socket) && files.foreign == vec![mine.clone()], "{files:?}");
        std::fs::remove_file(&mine).unwrap();
        remove_run_resources(&id).unwrap();
        assert!(!socket.exists() && !folder.exists());
    }

    #[test]
    fn iceoryx2_names_are_told_from_a_users() {
        let cfg = run_config("r1").unwrap();
        let s = iceoryx2_suffixes(&cfg);
        let (mut made, mut users_seen) = (Vec::new(), Vec::new());
        for ours in [
            "sbr1_0354a209029e7d094a819e2d4030ea331e6caaf0_158456763618682140202511640745.data",
            "sbr1_9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt",
            "sbr1_node.details",
            "sbr1_79228601104394575541795039401.node_monitor_owner_lock",
        ] {
            assert!(made_by_iceoryx2(ours, "sbr1_", &s), "{ours}");
            made.push(ours);
        }
        for ours in [
            "sbr1_316913088628797824819624159401.event",
            "sbr1_775328b64722b7f65c9f8309970488a6beebdd45.service",
            "sbr1_b9fc73e5c1f646968758453273c6c65cb372831b_158456763618682140202511640745_237684926114531339158316656809.connection",
        ] {
            assert!(made_by_iceoryx2(ours, "sbr1_", &s), "{ours}");
            made.push(ours);
        }
        for users in [
            "sbr1_notes.txt",
            "sbr1_.data",
            "sbr1_My.data",
            "sbr2_0354.data",
            "sbr1_x.data.bak",
            "sbr1_a b.data",
            "sbr1_mybackup.connection",
            "sbr1_photo.node_monitor",
            "sbr1_mydata.service_tag",
            "sbr1_0354a209029e7d094a819e2d4030ea331e6caaf0_x.data",
        ] {
            assert!(!made_by_iceoryx2(users, "sbr1_", &s), "{users}");
            users_seen.push(users);
        }
        // The Python SDK removes what its runs leave by the same rule: the suffixes and these
        // names, as its test reads them (`SIMBUS_WRITE_FIXTURES=1` rewrites the file).
        let doc = serde_json::json!({ "prefix": "sbr1_", "suffixes": s, "made": made, "users": users_seen });
        let text = serde_json::to_string_pretty(&doc).unwrap() + "\n";
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/iceoryx2_names.json");
        if std::env::var_os("SIMBUS_WRITE_FIXTURES").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap_or_default(), text, "{} is not the rule's; rewrite it with SIMBUS_WRITE_FIXTURES=1 and bring python/simbus/bus.py into line", path.display());
    }
}
