//! A run folder belongs to one run. The launcher claims it before anything is written — an
//! absent or empty folder, or one it was told to clear (`--force`) — and leaves `run.json`
//! ([`RunMarker`]) in it first, naming the run. The processes of a run check the marker before
//! they write (a monitor or plant of another run id is refused), a monitor continues an existing
//! trajectory only when told it rejoins this run, and a plant does not write over another
//! run's summary. So two runs never mix in one folder, and none is overwritten without a word.

use crate::summary::RunMode;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The marker's file name in a run folder.
pub const MARKER: &str = "run.json";

/// `run.json`: whose folder this is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunMarker {
    /// The run's id (its bus domain, on the bus).
    pub run_id: String,
    pub scenario_file: String,
    pub mode: RunMode,
    /// When the launcher claimed the folder, seconds since the Unix epoch.
    pub started_unix_s: u64,
}

impl RunMarker {
    pub fn new(run_id: &str, scenario_file: &Path, mode: RunMode) -> Self {
        let started_unix_s = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        Self { run_id: run_id.into(), scenario_file: scenario_file.display().to_string(), mode, started_unix_s }
    }

    /// The marker of `dir`, if it has one.
    pub fn read(dir: &Path) -> Result<Option<Self>, String> {
        let path = dir.join(MARKER);
        if !path.exists() {
            return Ok(None);
        }
        crate::files::read_json(&path, "simbus run marker").map(Some)
    }

    pub fn write(&self, dir: &Path) -> Result<(), String> {
        let path = dir.join(MARKER);
        crate::files::write_json(&path, self).map_err(|e| format!("writing {}: {e}", path.display()))
    }
}

/// Why a folder cannot be a run's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FolderError {
    /// It holds files already (another run's, or anything else).
    Occupied {
        dir: PathBuf,
        run: Option<String>,
        entries: Vec<String>,
    },
    /// `--force` on a folder that is not a run's (no marker): nothing is cleared.
    NotARun {
        dir: PathBuf,
        entries: Vec<String>,
    },
    /// `--force` on a run's folder that holds files no run writes: nothing is cleared.
    Foreign {
        dir: PathBuf,
        run: String,
        entries: Vec<String>,
    },
    /// `--force` on the folder that holds one of the command's own inputs.
    HoldsInput {
        dir: PathBuf,
        input: PathBuf,
    },
    /// Its marker names another run.
    OtherRun {
        dir: PathBuf,
        theirs: String,
        ours: String,
    },
    /// `--force` on the folder of a run that is still flying (its processes hold it).
    Live {
        dir: PathBuf,
        run: String,
    },
    /// Another launcher holds the folder (it is starting or flying a run there).
    Claimed {
        dir: PathBuf,
    },
    Io(String),
}

impl std::fmt::Display for FolderError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            FolderError::Occupied { dir, run, entries } => {
                let whose = run.as_ref().map_or("files".to_string(), |r| format!("the files of run {r}"));
                write!(f, "{}: holds {whose} ({}); choose another --out, or pass --force to clear it first", dir.display(), entries.join(", "))
            }
            FolderError::NotARun { dir, entries } => write!(
                f,
                "{}: holds files that are not a simbus run's ({}; no {MARKER}): --force clears only an empty folder or a run's; move them or choose another --out",
                dir.display(),
                entries.join(", ")
            ),
            FolderError::Foreign { dir, run, entries } => write!(
                f,
                "{}: the folder of run {run} also holds files no run writes ({}): --force clears only a run's own files; move them or choose another --out",
                dir.display(),
                entries.join(", ")
            ),
            FolderError::HoldsInput { dir, input } => {
                write!(f, "{}: holds {}, an input of this very command: --force would delete it; copy it elsewhere or choose another --out", dir.display(), input.display())
            }
            FolderError::OtherRun { dir, theirs, ours } => write!(f, "{}: belongs to run {theirs} ({MARKER}), not to this run {ours}", dir.display()),
            FolderError::Live { dir, run } => {
                write!(f, "{}: run {run} is still flying into it: --force clears only a finished run's folder; wait for it, stop it, or choose another --out", dir.display())
            }
            FolderError::Claimed { dir } => write!(f, "{}: another simbus is starting or flying a run in it; wait for it, or choose another --out", dir.display()),
            FolderError::Io(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for FolderError {}

/// A run's artefacts, named first when a folder holds them.
const ARTEFACTS: [&str; 4] = ["summary.json", "trajectory.csv", "recording.rrd", MARKER];

/// The copy of the scenario a run flies (every process of the run reads it, restarted ones
/// too), and of the schedule its controllers load.
pub const SCENARIO: &str = "scenario.toml";
pub const SCHEDULE: &str = "schedule.json";
/// A DAVE-ML aircraft's files as the launcher checked them: what the run's plant flies.
pub const AERO_MODEL: &str = "aircraft_aero.dml";
pub const INERTIA_MODEL: &str = "aircraft_inertia.dml";
pub const PROPULSION_MODEL: &str = "aircraft_propulsion.dml";
/// A control law given as DAVE-ML (`[controller.daveml]`), as the launcher checked it: what the
/// run's controllers fly.
pub const CONTROL_LAW: &str = "controller_law.dml";
/// The folder of the processes' status files.
pub const STATUS: &str = "status";

/// Whether a run writes a file of this name in its folder: what `--force` may clear. A
/// temporary of an atomic write (`….tmp`) counts as its file.
pub fn is_artefact(name: &str) -> bool {
    let name = name.strip_suffix(".tmp").unwrap_or(name);
    let numbered = |stem: &str, ext: &str| {
        name.strip_prefix(stem).and_then(|r| r.strip_suffix(ext)).is_some_and(|n| n.is_empty() || (n.len() > 1 && n.starts_with('.') && n[1..].bytes().all(|b| b.is_ascii_digit())))
    };
    [MARKER, "summary.json", "trajectory.csv", SCENARIO, SCHEDULE, AERO_MODEL, INERTIA_MODEL, PROPULSION_MODEL, CONTROL_LAW, "plant.log", "controller.log", "monitor.log"].contains(&name)
        || numbered("recording", ".rrd")
        || numbered("monitor", ".json")
}

/// The first entries of a folder — a run's artefacts first, then the rest sorted — at most `n`,
/// with "…" when there are more.
fn entries(dir: &Path, n: usize) -> Result<Vec<String>, FolderError> {
    let mut names = all_entries(dir)?;
    names.sort_by_key(|f| (ARTEFACTS.iter().position(|a| a == f).unwrap_or(ARTEFACTS.len()), f.clone()));
    Ok(shown(names, n))
}

fn shown(mut names: Vec<String>, n: usize) -> Vec<String> {
    if names.len() > n {
        names.truncate(n);
        names.push("…".into());
    }
    names
}

fn all_entries(dir: &Path) -> Result<Vec<String>, FolderError> {
    let read = std::fs::read_dir(dir).map_err(|e| FolderError::Io(format!("reading {}: {e}", dir.display())))?;
    Ok(read.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect())
}

/// The entries of a run's folder that no run writes (a status folder may hold only status
/// files), sorted.
fn foreign(dir: &Path) -> Result<Vec<String>, FolderError> {
    let mut out = Vec::new();
    for name in all_entries(dir)? {
        let path = dir.join(&name);
        let Ok(meta) = path.symlink_metadata() else { continue };
        let ok = if name == STATUS && meta.is_dir() {
            // The processes' status files (and their temporaries and disk reserves), regular
            // files each: a folder or a file of another name in there is a user's.
            let status = |f: &str| {
                let stem = f.strip_suffix(".reserve").or_else(|| f.rfind(".tmp").map(|i| &f[..i])).unwrap_or(f);
                ["plant.json", "controller.json", "monitor.json", "launcher.json"].contains(&stem) && path.join(f).symlink_metadata().is_ok_and(|m| m.is_file())
            };
            all_entries(&path)?.iter().all(|f| status(f))
        } else {
            meta.is_file() && is_artefact(&name)
        };
        if !ok {
            out.push(if meta.is_dir() { format!("{name}/") } else { name });
        }
    }
    out.sort();
    Ok(out)
}

/// A launcher's hold on the run folder it claimed: flock(2) on the folder itself, kept for as long
/// as the value lives and released when the launcher exits, however it exits. A second
/// launcher's claim of the folder is refused meanwhile — with `--force` too, which would
/// otherwise clear the files of a run whose processes have not yet started.
#[derive(Debug)]
pub struct FolderClaim {
    _folder: std::fs::File,
}

impl FolderClaim {
    fn take(dir: &Path) -> Result<Self, FolderError> {
        use std::os::unix::io::AsRawFd;
        let folder = std::fs::File::open(dir).map_err(|e| FolderError::Io(format!("opening {}: {e}", dir.display())))?;
        // SAFETY: flock(2) on a descriptor this function owns.
        if unsafe { libc::flock(folder.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            return Err(FolderError::Claimed { dir: dir.into() });
        }
        Ok(Self { _folder: folder })
    }
}

/// Makes `dir` this run's: creates it when absent; an empty one is taken as it is; one that
/// holds anything is refused — or, with `force`, cleared first when it is a run's folder
/// holding only a run's files and none of `inputs` (the command's own input files). The folder
/// is held ([`FolderClaim`]) before it is looked at, and for as long as the claim is kept.
///
/// `live` says whether a run (by id) is still flying: its folder is never cleared.
pub fn claim(dir: &Path, force: bool, inputs: &[&Path], live: impl Fn(&str) -> bool) -> Result<FolderClaim, FolderError> {
    std::fs::create_dir_all(dir).map_err(|e| FolderError::Io(format!("creating {}: {e}", dir.display())))?;
    let held = match FolderClaim::take(dir) {
        Ok(held) => held,
        // Held by the launcher of the run its marker names, if it names one.
        Err(e) => return Err(RunMarker::read(dir).ok().flatten().map_or(e, |m| FolderError::Live { dir: dir.into(), run: m.run_id })),
    };
    let found = entries(dir, 4)?;
    if !found.is_empty() {
        let marker = RunMarker::read(dir).ok().flatten();
        if !force {
            return Err(FolderError::Occupied { dir: dir.into(), run: marker.map(|m| m.run_id), entries: found });
        }
        let Some(marker) = marker else {
            return Err(FolderError::NotARun { dir: dir.into(), entries: found });
        };
        if live(&marker.run_id) {
            return Err(FolderError::Live { dir: dir.into(), run: marker.run_id });
        }
        let alien = foreign(dir)?;
        if !alien.is_empty() {
            return Err(FolderError::Foreign { dir: dir.into(), run: marker.run_id, entries: shown(alien, 8) });
        }
        let real = std::fs::canonicalize(dir).map_err(|e| FolderError::Io(format!("resolving {}: {e}", dir.display())))?;
        if let Some(input) = inputs.iter().find(|i| std::fs::canonicalize(i).is_ok_and(|i| i.starts_with(&real))) {
            return Err(FolderError::HoldsInput { dir: dir.into(), input: input.to_path_buf() });
        }
        for name in all_entries(dir)? {
            let path = dir.join(&name);
            let removed = if name == STATUS && path.is_dir() { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) };
            removed.map_err(|e| FolderError::Io(format!("clearing {} (--force): {e}", path.display())))?;
        }
    }
    Ok(held)
}

/// Refuses a recording file (`--viewer save=FILE`) inside the run's own folder `own` (the run
/// writes its own files there; its recording is already `recording.rrd`), and unless `replace`
/// one that exists or lies anywhere inside the folder of a run other than `run_id`: a recording
/// is never written over, or into another run's files, without being asked.
/// Whether `file` is a Rerun recording (or empty): it begins with an `.rrd` stream's magic,
/// `RRF` and a version (Rerun's `RRF2`, the `RRF0`/`RRF1` of older files).
fn is_recording(file: &Path) -> bool {
    use std::io::Read;
    let mut head = Vec::new();
    let Ok(f) = std::fs::File::open(file) else { return false };
    if f.take(4).read_to_end(&mut head).is_err() {
        return false;
    }
    head.is_empty() || (head.len() == 4 && head.starts_with(b"RRF"))
}

pub fn check_save_target(file: &Path, own: &Path, run_id: &str, replace: bool, inputs: &[&Path]) -> Result<(), String> {
    if crate::files::in_bus_root(file) {
        return Err(format!(
            "--viewer save={}: inside the bus's folder {} (its runs' shared-memory domains, which simbus removes); choose another file",
            file.display(),
            crate::files::bus_root().display()
        ));
    }
    // The command's own inputs are never written over, --replace-recording or not.
    let same = |input: &Path| std::fs::canonicalize(input).ok().zip(std::fs::canonicalize(file).ok()).is_some_and(|(a, b)| a == b);
    if let Some(input) = inputs.iter().find(|i| same(i)) {
        return Err(format!("--viewer save={}: is {}, an input of this run; a recording never writes over what the run reads", file.display(), input.display()));
    }
    // Only a regular file is ever replaced: a FIFO would block the monitor's open, a link would
    // write through to its target.
    if let Ok(m) = std::fs::symlink_metadata(file) {
        let t = m.file_type();
        if !t.is_file() {
            let kind = if t.is_symlink() {
                "a symbolic link"
            } else if t.is_dir() {
                "a folder"
            } else {
                "not a regular file (a FIFO, a socket or a device)"
            };
            return Err(format!("--viewer save={}: is {kind}; a recording is written to a regular file or a new one", file.display()));
        }
        // A hard link is the same file under another name — another run's trajectory, this
        // run's scenario — wherever that name is: replacing it would write there.
        if std::os::unix::fs::MetadataExt::nlink(&m) > 1 {
            return Err(format!("--viewer save={}: is a hard link (the file has other names, which a recording would write over); remove it or choose another file", file.display()));
        }
    }
    let resolved = |p: &Path| std::path::absolute(p).ok().map(|a| a.components().collect::<PathBuf>());
    if let (Some(f), Some(o)) = (resolved(file), resolved(own)) {
        let real = |p: &Path| p.ancestors().find_map(|a| std::fs::canonicalize(a).ok().map(|c| c.join(p.strip_prefix(a).unwrap_or(Path::new("")))));
        if f.starts_with(&o) || real(&f).zip(real(&o)).is_some_and(|(f, o)| f.starts_with(o)) {
            return Err(format!(
                "--viewer save={}: inside the run's own folder {}, where the run writes its own files (its recording is {}/recording.rrd already)",
                file.display(),
                own.display(),
                own.display()
            ));
        }
    }
    if replace {
        // Only a recording is replaced: another run's trajectory or summary is its result.
        if file.symlink_metadata().is_ok() && !is_recording(file) {
            return Err(format!("--viewer save={}: exists and is not a Rerun recording (it does not begin as an .rrd file does); --replace-recording writes over recordings only", file.display()));
        }
        return Ok(());
    }
    if file.symlink_metadata().is_ok() {
        return Err(format!("--viewer save={}: the file exists; pass --replace-recording to write over it, or choose another file", file.display()));
    }
    let start = file.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let start = std::path::absolute(start).unwrap_or_else(|_| start.to_path_buf());
    for folder in start.ancestors() {
        if let Ok(Some(m)) = RunMarker::read(folder) {
            if m.run_id != run_id {
                return Err(format!(
                    "--viewer save={}: {} is the folder of run {} ({MARKER}); pass --replace-recording to write into it anyway, or choose another file",
                    file.display(),
                    folder.display(),
                    m.run_id
                ));
            }
        }
    }
    Ok(())
}

/// Refuses a folder whose marker names another run (a folder without one is a process run by
/// hand, into a folder of its own).
pub fn check_owner(dir: &Path, run_id: &str) -> Result<(), FolderError> {
    match RunMarker::read(dir).map_err(FolderError::Io)? {
        Some(m) if m.run_id != run_id => Err(FolderError::OtherRun { dir: dir.into(), theirs: m.run_id, ours: run_id.into() }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("simbus-run-folder-{}", std::process::id())).join(name);
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn an_absent_or_empty_folder_is_claimed_and_an_occupied_one_refused_unless_forced() {
        let d = dir("claim");
        claim(&d, false, &[], |_| false).unwrap();
        claim(&d, false, &[], |_| false).unwrap();
        RunMarker::new("r1", Path::new("s.toml"), RunMode::Bus).write(&d).unwrap();
        std::fs::write(d.join("trajectory.csv"), "t_s\n").unwrap();
        std::fs::create_dir(d.join(STATUS)).unwrap();
        std::fs::write(d.join(STATUS).join("plant.json"), "{}").unwrap();
        std::fs::write(d.join(STATUS).join("controller.json.tmp4242"), "{}").unwrap();
        std::fs::write(d.join(STATUS).join("monitor.json.reserve"), "").unwrap();
        for f in ["recording.rrd", "recording.2.rrd", "monitor.1.json", "summary.json.tmp", SCENARIO, "controller.log"] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        let e = claim(&d, false, &[], |_| false).unwrap_err().to_string();
        assert!(e.contains("run r1") && e.contains("trajectory.csv") && e.contains("--force"), "{e}");
        // Not while the run still flies into it (the hostile session's two runs in one folder).
        let e = claim(&d, true, &[], |id| id == "r1").unwrap_err().to_string();
        assert!(e.contains("run r1 is still flying") && d.join("trajectory.csv").exists(), "{e}");
        // A user's file, or a folder named like a status file, in `status/` is not the run's.
        for users in ["notes.json", "photos.json/holiday.jpg"] {
            let f = d.join(STATUS).join(users);
            std::fs::create_dir_all(f.parent().unwrap()).unwrap();
            std::fs::write(&f, "mine").unwrap();
            let e = claim(&d, true, &[], |_| false).unwrap_err().to_string();
            assert!(e.contains("status/") && std::fs::read_to_string(&f).unwrap() == "mine", "{e}");
            std::fs::remove_file(&f).unwrap();
            if users.contains('/') {
                std::fs::remove_dir(f.parent().unwrap()).unwrap();
            }
        }
        claim(&d, true, &[], |_| false).unwrap();
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
    }

    #[test]
    fn force_clears_nothing_of_a_folder_that_is_not_a_runs_or_holds_other_files_or_the_commands_input() {
        let d = dir("force");
        claim(&d, false, &[], |_| false).unwrap();
        std::fs::write(d.join("thesis.tex"), "mine").unwrap();
        let e = claim(&d, true, &[], |_| false).unwrap_err().to_string();
        assert!(e.contains("not a simbus run's") && e.contains("thesis.tex"), "{e}");
        RunMarker::new("r1", Path::new("s.toml"), RunMode::Bus).write(&d).unwrap();
        std::fs::create_dir(d.join("notes")).unwrap();
        let e = claim(&d, true, &[], |_| false).unwrap_err().to_string();
        assert!(e.contains("run r1") && e.contains("notes/") && e.contains("thesis.tex") && !e.contains(MARKER), "{e}");
        assert!(d.join("thesis.tex").exists() && d.join(MARKER).exists());
        std::fs::remove_file(d.join("thesis.tex")).unwrap();
        std::fs::remove_dir(d.join("notes")).unwrap();
        std::fs::write(d.join(SCENARIO), "name = 'x'").unwrap();
        let input = d.join(".").join(SCENARIO);
        let e = claim(&d, true, &[&input], |_| false).unwrap_err().to_string();
        assert!(e.contains("an input of this very command"), "{e}");
        assert!(d.join(SCENARIO).exists());
        for name in ["recording.x.rrd", "recording..rrd", "monitor.1a.json", "run.json.bak"] {
            assert!(!is_artefact(name), "{name}");
        }
    }

    #[test]
    fn a_recording_is_not_written_over_into_another_runs_folder_or_its_own_unless_asked() {
        let d = dir("save");
        let own = d.join("own");
        claim(&d, false, &[], |_| false).unwrap();
        check_save_target(&d.join("x.rrd"), &own, "r2", false, &[]).unwrap();
        RunMarker::new("r1", Path::new("s.toml"), RunMode::Bus).write(&d).unwrap();
        let e = check_save_target(&d.join("x.rrd"), &own, "r2", false, &[]).unwrap_err();
        assert!(e.contains("run r1") && e.contains("--replace-recording"), "{e}");
        // Anywhere below another run's folder, too.
        let e = check_save_target(&d.join("status").join("x.rrd"), &own, "r2", false, &[]).unwrap_err();
        assert!(e.contains("run r1"), "{e}");
        check_save_target(&d.join("x.rrd"), &own, "r1", false, &[]).unwrap();
        std::fs::write(d.join("x.rrd"), "RRF2 data").unwrap();
        let e = check_save_target(&d.join("x.rrd"), &own, "r1", false, &[]).unwrap_err();
        assert!(e.contains("exists"), "{e}");
        check_save_target(&d.join("x.rrd"), &own, "r1", true, &[]).unwrap();
        // Only a recording is replaced: a file that does not begin as one is refused even then.
        std::fs::write(d.join("x.rrd"), "tick,t_s\n").unwrap();
        let e = check_save_target(&d.join("x.rrd"), &own, "r1", true, &[]).unwrap_err();
        assert!(e.contains("not a Rerun recording"), "{e}");
        // A FIFO (the hostile session's: the monitor blocked in its open) or a link: never, even
        // when told to replace.
        let fifo = d.join("f.rrd");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a path of the test's own folder.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert!(check_save_target(&fifo, &own, "r1", true, &[]).unwrap_err().contains("not a regular file"));
        std::os::unix::fs::symlink(d.join("x.rrd"), d.join("l.rrd")).unwrap();
        assert!(check_save_target(&d.join("l.rrd"), &own, "r1", true, &[]).unwrap_err().contains("symbolic link"));
        // Was (the eighth hostile session): a hard link to another run's trajectory, or to the
        // run's own scenario, written over with --replace-recording.
        std::fs::hard_link(d.join("x.rrd"), d.join("h.rrd")).unwrap();
        assert!(check_save_target(&d.join("h.rrd"), &own, "r1", true, &[]).unwrap_err().contains("hard link"));
        // Never into the run's own folder, asked or not.
        for f in ["trajectory.csv", "summary.json", "mine.rrd"] {
            let e = check_save_target(&own.join(f), &own, "r1", true, &[]).unwrap_err();
            assert!(e.contains("the run's own folder"), "{e}");
        }
    }

    #[test]
    fn a_process_of_another_run_is_refused_by_the_marker() {
        let d = dir("owner");
        claim(&d, false, &[], |_| false).unwrap();
        check_owner(&d, "anyone").unwrap();
        RunMarker::new("r1", Path::new("s.toml"), RunMode::Bus).write(&d).unwrap();
        check_owner(&d, "r1").unwrap();
        let e = check_owner(&d, "r2").unwrap_err().to_string();
        assert!(e.contains("run r1") && e.contains("r2"), "{e}");
    }
}
