//! Fault-injection campaigns: a grid or a seeded sample of scenario parameters × controller
//! variants ([`spec`]), planned into a folder of numbered cases ([`plan`]), flown case by case
//! ([`case`]) by an engine — worker threads here ([`local`]) or a Slurm job array ([`slurm`]) —
//! and gathered into `campaign.csv`, `campaign.json` and the report ([`gather`]).

pub mod case;
pub mod gather;
pub mod local;
pub mod plan;
pub mod progress;
pub mod slurm;
pub mod spec;
pub mod viewer;

use anyhow::{anyhow, Context, Result};
pub use simbus_shared::campaign::{CampaignMeta, Engine, Flight, Mode};
use simbus_shared::campaign::{CampaignPlan, EngineRun};
use spec::Campaign;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// The engine a campaign runs on, with its settings.
#[derive(Debug, Clone)]
pub enum EngineOptions {
    /// `jobs` cases at once on this machine.
    Local {
        jobs: usize,
    },
    Slurm(slurm::Options),
}

impl EngineOptions {
    pub fn engine(&self) -> Engine {
        match self {
            EngineOptions::Local { .. } => Engine::Local,
            EngineOptions::Slurm(_) => Engine::Slurm,
        }
    }
}

pub struct Options {
    pub out: PathBuf,
    pub flight: Flight,
    pub engine: EngineOptions,
    /// The trio's binaries (default: `SIMBUS_BIN`, else this binary's folder).
    pub bin: Option<PathBuf>,
    /// Serve one web viewer on this port for the cases flown (`--viewer web[=PORT]`).
    pub web_port: Option<u16>,
    /// Pace each trio case against the wall clock (`--pace`).
    pub pace: Option<f64>,
}

impl Options {
    /// Refuses what the engine or the mode cannot honour, before anything is planned.
    fn check(&self) -> Result<()> {
        if let Some(port) = self.web_port {
            viewer::check_possible(self.flight.mode, self.engine.engine())?;
            // Before the planning, which may take minutes: a taken port is known now.
            simbus_shared::viewer::check_web_ports_free(port, &format!("--viewer web={port}")).map_err(anyhow::Error::msg)?;
        }
        if self.pace.is_some() && self.engine.engine() == Engine::Slurm {
            return Err(anyhow!("--pace is for --engine local (a Slurm task flies its case unpaced)"));
        }
        if self.pace.is_some() && self.flight.mode == Mode::InProcess {
            return Err(anyhow!("--pace: in-process cases are flown unpaced; pace trio cases (--mode trio)"));
        }
        Ok(())
    }
}

/// What an engine's run flew: counts (each failure's record is its case's `failure.json`, which
/// the gathering reads).
#[derive(Debug, Default)]
pub struct Flown {
    done: AtomicUsize,
    failed: AtomicUsize,
    elsewhere: AtomicUsize,
    /// Why the engine stopped flying before its cases were done, the campaign's own folder
    /// unwritable (a case's end could not be recorded).
    halt: std::sync::Mutex<Option<String>>,
}

impl Flown {
    pub fn halted(&self, why: Option<String>) {
        if let Some(why) = why {
            self.halt.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(why);
        }
    }

    pub fn halt(&self) -> Option<String> {
        self.halt.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn done(&self, n: usize) {
        self.done.fetch_add(n, Ordering::SeqCst);
    }

    /// A case to fly that another process finished first.
    pub fn finished_elsewhere(&self) {
        self.elsewhere.fetch_add(1, Ordering::SeqCst);
    }

    pub fn elsewhere(&self) -> usize {
        self.elsewhere.load(Ordering::SeqCst)
    }

    pub fn failed(&self) {
        self.failed.fetch_add(1, Ordering::SeqCst);
    }

    pub fn count(&self) -> usize {
        self.done.load(Ordering::SeqCst)
    }

    pub fn failures(&self) -> usize {
        self.failed.load(Ordering::SeqCst)
    }
}

/// How a campaign run went: the gathered `campaign.json`, and whether this run flew anything
/// (its `last_run` is then this run's).
pub struct Done {
    pub meta: CampaignMeta,
    pub flew: bool,
}

/// Plans `c` into `out` (`simbus plan --out`); returns the folder's absolute path.
pub fn plan_folder(c: &Campaign, out: &Path, flight: Flight, stop: &AtomicBool) -> Result<PathBuf> {
    let dir = absolute_folder(out)?;
    let _lock = Lock::hold(&dir)?;
    slurm::refuse_live_jobs(&dir)?;
    plan::plan(c, &dir, flight, stop)?;
    Ok(dir)
}

/// The folders simbus makes in a campaign folder: none may be a symbolic link (it would lead
/// the cases' writes and clean-ups outside).
const FOLDERS: [&str; 5] = ["plan", "schedules", "cases", "claims", "slurm"];

/// A campaign's folder, absolute: absent or empty (made), or a campaign's own (it holds a
/// `plan.json` this simbus reads) whose folders are folders. A folder of other files is refused,
/// listing them: planning into it would write over them.
fn absolute_folder(out: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let dir = std::fs::canonicalize(out).with_context(|| format!("{}", out.display()))?;
    let mut entries: Vec<String> = std::fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))?.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    entries.retain(|e| e != "campaign.lock");
    if !entries.is_empty() {
        entries.sort();
        if let Err(e) = CampaignPlan::read(&dir) {
            // Another runner planning into it (its plan not written yet) is that, not a stranger.
            if Lock::held_by_another(&dir) {
                return Err(Lock::busy(&dir));
            }
            let shown: Vec<&str> = entries.iter().take(8).map(String::as_str).collect();
            return Err(anyhow!(
                "{}: holds files ({}{}) but is not a campaign folder of this simbus ({e}); choose an empty or new --out",
                dir.display(),
                shown.join(", "),
                if entries.len() > 8 { ", …" } else { "" }
            ));
        }
    }
    for f in FOLDERS {
        simbus_shared::files::inside(&dir, &[f]).map_err(anyhow::Error::msg)?;
    }
    Ok(dir)
}

/// Plans `c` into the folder, flies its unfinished cases on the engine, and gathers the folder.
pub fn run(c: &Campaign, opt: &Options, stop: &AtomicBool) -> Result<Done> {
    opt.check()?;
    // Slurm's tasks find the folder from any node: by its absolute path.
    let dir = absolute_folder(&opt.out)?;
    let _lock = Lock::hold(&dir)?;
    slurm::refuse_live_jobs(&dir)?;
    let plan = plan::plan(c, &dir, opt.flight, stop)?;
    let todo: Vec<usize> = plan.cases.iter().filter(|k| case::finished(&dir, k, plan.flight).is_none()).map(|k| k.index).collect();
    let finished_before = plan.cases.len() - todo.len();
    if todo.is_empty() {
        simbus_shared::say!("all {} cases finished before: nothing to fly", plan.cases.len());
    }
    let web = match opt.web_port {
        Some(port) if !todo.is_empty() => Some(serve_web(opt, port, &dir)?),
        _ => None,
    };
    let started = Instant::now();
    let (flown, jobs, slurm_jobs) = match &opt.engine {
        _ if todo.is_empty() => (Flown::default(), None, Vec::new()),
        EngineOptions::Local { jobs } => {
            let sink = web.as_ref().map(viewer::WebViewer::monitor_sink);
            (local::fly(&dir, &plan, &todo, *jobs, case::Host { placement: crate::run::Placement::Os, bin: opt.bin.clone(), viewer: sink, pace: opt.pace }, stop)?, Some(*jobs), Vec::new())
        }
        EngineOptions::Slurm(s) => {
            let (flown, ids) = slurm::fly(&dir, &plan, &todo, s, opt.bin.as_deref(), stop)?;
            (flown, s.limit, ids)
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    drop(web);
    let run = EngineRun {
        engine: opt.engine.engine(),
        jobs,
        finished_before,
        flown: flown.count(),
        finished_elsewhere: flown.elsewhere(),
        failed: flown.failures(),
        interrupted: stop.load(Ordering::SeqCst),
        wall_s,
        cases_per_minute: if wall_s > 0.0 { flown.count() as f64 / wall_s * 60.0 } else { 0.0 },
        slurm_jobs,
    };
    // A run that flew nothing leaves the last engine run's record as it was.
    let gathered = gather::gather(&dir, &plan, (!todo.is_empty()).then_some(run));
    if let Some(why) = flown.halt() {
        let kept = gathered.as_ref().map_or_else(|_| "the finished cases' records are kept under cases/".to_owned(), |m| format!("{} of {} cases finished, kept", m.finished, m.cases));
        let why = format!("the campaign stopped: {why}; {kept}; run it again once the folder is writable to fly the rest");
        return Err(sim::fly::Ending::new(simbus_shared::status::RunExit::ProcessFailed, "launcher", why).into());
    }
    let meta = gathered?;
    Ok(Done { meta, flew: !todo.is_empty() })
}

/// The campaign's web viewer, started and announced.
fn serve_web(opt: &Options, port: u16, dir: &Path) -> Result<viewer::WebViewer> {
    let bin = match &opt.bin {
        Some(b) => b.clone(),
        None => crate::trio::bin_dir()?,
    };
    let web = viewer::WebViewer::start(&bin, port, dir)?;
    simbus_shared::say!(
        "web viewer: {} (one for the campaign, each case its own recording; served on localhost until the campaign ends; forward ports {port} and {} to watch from elsewhere)",
        web.url(),
        port + 1
    );
    Ok(web)
}

/// Gathers a planned folder on its own (`simbus gather DIR`).
pub fn gather_folder(dir: &Path) -> Result<CampaignMeta> {
    let read = || CampaignPlan::read(dir).map_err(|e| anyhow!("{e} (plan the campaign into the folder first: simbus plan CAMPAIGN --out DIR)"));
    // A campaign's folder before anything (its lock file) is written into it.
    read()?;
    let _lock = Lock::hold(dir)?;
    for f in FOLDERS {
        simbus_shared::files::inside(dir, &[f]).map_err(anyhow::Error::msg)?;
    }
    let plan = read()?;
    gather::gather(dir, &plan, None)
}

/// One campaign runner a folder at a time: an advisory lock on `<dir>/campaign.lock`, held while
/// it plans, flies and gathers (the cases' own flights take none).
struct Lock {
    _file: std::fs::File,
}

impl Lock {
    fn hold(dir: &Path) -> Result<Self> {
        use std::os::fd::AsRawFd;
        let path = simbus_shared::files::inside(dir, &["campaign.lock"]).map_err(anyhow::Error::msg)?;
        let file = simbus_shared::files::open_no_follow(std::fs::OpenOptions::new().create(true).truncate(false).write(true), &path)?;
        // SAFETY: flock on a descriptor we own; the lock goes with the file.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            return Err(Self::busy(dir));
        }
        Ok(Self { _file: file })
    }

    fn busy(dir: &Path) -> anyhow::Error {
        anyhow!("{}: another simbus campaign is running on this folder; wait for it or stop it first", dir.display())
    }

    /// Whether a runner holds the folder's lock now (looked at without making the lock file).
    fn held_by_another(dir: &Path) -> bool {
        use std::os::fd::AsRawFd;
        let Ok(path) = simbus_shared::files::inside(dir, &["campaign.lock"]) else { return false };
        let Ok(file) = simbus_shared::files::open_no_follow(std::fs::OpenOptions::new().read(true), &path) else { return false };
        // SAFETY: flock on a descriptor we own, given up at once.
        let free = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
        !free
    }
}
