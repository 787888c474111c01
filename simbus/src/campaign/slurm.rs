//! The Slurm engine: a planned folder's unfinished cases as one `sbatch --array` job (several when
//! there are more than the cluster's `MaxArraySize`), a task a case, each task running
//! `simbus run-case DIR INDEX` — the code the local engine runs. This process waits, polling
//! `squeue` (faster than `sbatch --wait`, whose polls widen to a minute), shows the cases done,
//! running, pending and failed, and reports a task that ended without its case's record with the
//! case and the task's log. Ctrl-C cancels the jobs (`scancel`) and keeps the finished cases; a
//! rerun submits only what is missing.
//!
//! The folder and the binaries must be on a filesystem every node sees: the folder is given to
//! the tasks by its absolute path and the binaries by theirs (docs/cluster.md).

use super::progress::{self, Bar};
use super::Flown;
use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use simbus_shared::campaign::{CampaignPlan, CaseFailure, CaseRecord, Mode};
use simbus_shared::files::on_path;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What is passed to `sbatch`.
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub partition: Option<String>,
    /// `--time`, e.g. `10:00` (a task's limit: one case).
    pub time: Option<String>,
    pub account: Option<String>,
    /// The array's concurrency limit (`--array=…%N`); none: as many as the cluster gives.
    pub limit: Option<usize>,
    /// More `sbatch` arguments, as given.
    pub extra: Vec<String>,
}

/// How often `squeue` is asked.
const POLL: Duration = Duration::from_millis(250);
/// How long a task that Slurm says completed may take to show its `case.json` (a shared
/// filesystem's attribute cache can lag behind the node that wrote it).
const RECORD_GRACE: Duration = Duration::from_secs(30);
/// How long `squeue` may fail in a row before the wait gives up (the tasks fly on).
const SQUEUE_OUTAGE: Duration = Duration::from_secs(120);
/// How long the tasks of a cancelled job may take to stop.
const CANCEL_WAIT: Duration = Duration::from_secs(90);

/// `slurm/jobs.json`: the jobs a Slurm run of the folder submitted, kept until it saw every task
/// end (a runner killed, or one that lost squeue, leaves it for the next run to check).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Jobs {
    jobs: Vec<Submission>,
}

/// One `sbatch --array`: its tasks fly cases `offset + task`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Submission {
    job_id: String,
    offset: usize,
    array: String,
}

fn jobs_file(dir: &Path) -> PathBuf {
    dir.join("slurm").join("jobs.json")
}

/// A task's state as `squeue` names it, in the three kinds the wait tells apart.
#[derive(Debug, Clone, PartialEq, Eq)]
enum TaskState {
    Pending,
    Running,
    /// Ended: COMPLETED, FAILED, CANCELLED, TIMEOUT, … (Slurm's name).
    Ended(String),
}

impl TaskState {
    /// Slurm's job states (squeue(1), JOB STATE CODES). A state not listed there is taken as
    /// pending: the wait goes on until the task ends or leaves the queue.
    fn parse(name: &str) -> Self {
        match name {
            "RUNNING" | "COMPLETING" | "CONFIGURING" | "SIGNALING" | "STAGE_OUT" | "SUSPENDED" | "STOPPED" | "RESIZING" => TaskState::Running,
            "COMPLETED" | "FAILED" | "CANCELLED" | "TIMEOUT" | "NODE_FAIL" | "PREEMPTED" | "BOOT_FAIL" | "DEADLINE" | "OUT_OF_MEMORY" | "REVOKED" => TaskState::Ended(name.to_string()),
            _ => TaskState::Pending,
        }
    }
}

/// `squeue` over the jobs: (job, task) → state, for the tasks working in `dir` (job ids are
/// reused when a cluster is set up again; the folder tells this campaign's apart).
fn squeue(ids: &[String], dir: &Path) -> Result<BTreeMap<(String, usize), TaskState>> {
    let out = Command::new("squeue").args(["-h", "-r", "-t", "all", "-o", "%F|%K|%T|%Z", "-j", &ids.join(",")]).output().context("running squeue")?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        // Jobs that ended long enough ago (MinJobAge) are no longer known: none is listed.
        if err.contains("Invalid job id") {
            return Ok(BTreeMap::new());
        }
        bail!("squeue: {}", err.trim());
    }
    let dir = dir.display().to_string();
    let mut tasks = BTreeMap::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split('|').collect();
        let [job, task, state, workdir] = f[..] else { bail!("squeue printed {line:?}, not JOB|TASK|STATE|WORKDIR") };
        let Ok(task) = task.parse::<usize>() else { continue };
        if workdir == dir {
            tasks.insert((job.to_string(), task), TaskState::parse(state));
        }
    }
    Ok(tasks)
}

/// Refuses to plan or fly a folder whose earlier Slurm jobs still have tasks queued or running:
/// they would fly cases of a plan being rewritten under them.
pub fn refuse_live_jobs(dir: &Path) -> Result<()> {
    let Ok(jobs) = simbus_shared::files::read_json::<Jobs>(&jobs_file(dir), "simbus Slurm job list") else { return Ok(()) };
    if jobs.jobs.is_empty() || !on_path("squeue") {
        return Ok(());
    }
    let ids: Vec<String> = jobs.jobs.iter().map(|j| j.job_id.clone()).collect();
    let live = squeue(&ids, dir)?;
    let running = live.values().filter(|s| **s == TaskState::Running).count();
    let pending = live.values().filter(|s| **s == TaskState::Pending).count();
    if running + pending > 0 {
        let list = ids.join(",");
        bail!("{}: Slurm job {list} still flies this campaign ({running} running, {pending} pending): wait for it (squeue -j {list}) or cancel it (scancel {list}), then run again", dir.display());
    }
    Ok(())
}

/// What is checked before anything is submitted: Slurm's commands, the binaries the tasks run.
fn check(plan: &CampaignPlan, bin: &Path) -> Result<PathBuf> {
    for tool in ["sbatch", "squeue", "scancel", "scontrol"] {
        if !on_path(tool) {
            bail!("{tool} is not on PATH: the Slurm engine submits from a machine with Slurm's commands (or fly with --engine local)");
        }
    }
    let exe = std::env::current_exe().context("finding this binary")?;
    if plan.flight.mode == Mode::Trio {
        crate::trio::check_bin_dir(bin)?;
    }
    Ok(exe)
}

/// The cluster's `MaxArraySize`: an array's task ids are below it.
fn max_array_size() -> usize {
    let out = Command::new("scontrol").args(["show", "config"]).output();
    let text = out.map(|o| String::from_utf8_lossy(&o.stdout).into_owned()).unwrap_or_default();
    text.lines().find_map(|l| l.strip_prefix("MaxArraySize").and_then(|v| v.trim().trim_start_matches('=').trim().parse().ok())).unwrap_or(1001)
}

/// Indices as an `--array` list: `0-3,7,9-12`.
fn array_spec(tasks: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < tasks.len() {
        let mut j = i;
        while j + 1 < tasks.len() && tasks[j + 1] == tasks[j] + 1 {
            j += 1;
        }
        parts.push(if i == j { tasks[i].to_string() } else { format!("{}-{}", tasks[i], tasks[j]) });
        i = j + 1;
    }
    parts.join(",")
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// The batch script every task runs.
fn write_task_script(dir: &Path, exe: &Path, bin: &Path) -> Result<PathBuf> {
    let path = dir.join("slurm").join("case.sh");
    let text = format!(
        "#!/bin/sh\n# A task of a simbus campaign on Slurm: case OFFSET + SLURM_ARRAY_TASK_ID of the plan in\n# {}, flown as the local engine flies it. Usage (by sbatch): case.sh OFFSET\nexport SIMBUS_BIN={}\nexec {} run-case {} \"$(($1 + SLURM_ARRAY_TASK_ID))\"\n",
        dir.display(),
        quote(bin),
        quote(exe),
        quote(dir)
    );
    simbus_shared::files::write_atomic(&path, text.as_bytes())?;
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))?;
    Ok(path)
}

/// The cases `todo` as arrays of task ids below `max_array_size`: (offset, task ids), case
/// `offset + task` for each.
fn blocks(todo: &[usize], max_array_size: usize) -> BTreeMap<usize, Vec<usize>> {
    let block = max_array_size.max(1);
    let mut by_block: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &i in todo {
        let offset = i / block * block;
        by_block.entry(offset).or_default().push(i - offset);
    }
    by_block
}

/// Submits the cases `todo`, one array per `MaxArraySize` block of indices; returns the tasks.
fn submit(dir: &Path, plan: &CampaignPlan, todo: &[usize], opt: &Options, script: &Path) -> Result<Vec<Task>> {
    let mut jobs = Jobs::default();
    let mut submitted = Vec::with_capacity(todo.len());
    for (offset, tasks) in blocks(todo, max_array_size()) {
        let array = array_spec(&tasks) + &opt.limit.map_or(String::new(), |n| format!("%{n}"));
        let mut cmd = Command::new("sbatch");
        cmd.args(["--parsable", "--job-name", &format!("simbus-{}", plan.campaign.name), "--array", &array]);
        cmd.arg("--output").arg(dir.join("slurm").join("%A_%a.log")).arg("--chdir").arg(dir);
        for (flag, value) in [("--partition", &opt.partition), ("--time", &opt.time), ("--account", &opt.account)] {
            if let Some(v) = value {
                cmd.args([flag, v]);
            }
        }
        // The block's offset is the script's argument: `--export=ALL,VAR=…` would do, but slows
        // Slurm's task launches sevenfold (40 tiny tasks: 16 s against 2.2 s, measured here).
        cmd.args(&opt.extra).arg(script).arg(offset.to_string());
        let out = cmd.output().context("running sbatch")?;
        if !out.status.success() {
            bail!("sbatch refused the array {array}: {}", String::from_utf8_lossy(&out.stderr).trim());
        }
        let stdout = String::from_utf8_lossy(&out.stdout);
        let job_id = stdout.trim().split(';').next().unwrap_or_default().to_string();
        if job_id.is_empty() || !job_id.chars().all(|c| c.is_ascii_digit()) {
            bail!("sbatch printed {:?}, not a job id", stdout.trim());
        }
        submitted.extend(tasks.iter().map(|&task| Task { index: offset + task, job: job_id.clone(), task, done: false, failed: false, ended_at: None }));
        jobs.jobs.push(Submission { job_id, offset, array });
        // Recorded at once: a runner killed now still lets the next run see the live job.
        simbus_shared::files::write_json(&jobs_file(dir), &jobs)?;
    }
    Ok(submitted)
}

/// One submitted case as the wait follows it.
struct Task {
    index: usize,
    job: String,
    task: usize,
    done: bool,
    failed: bool,
    /// When Slurm first said it ended (or it left the queue) without its record.
    ended_at: Option<Instant>,
}

impl Task {
    fn log(&self, dir: &Path) -> PathBuf {
        dir.join("slurm").join(format!("{}_{}.log", self.job, self.task))
    }
}

/// Submits the cases `todo` of the plan in `dir` and waits for them. Returns what was flown and
/// the jobs submitted.
pub fn fly(dir: &Path, plan: &CampaignPlan, todo: &[usize], opt: &Options, bin: Option<&Path>, stop: &AtomicBool) -> Result<(Flown, Vec<String>)> {
    let bin = match bin {
        Some(b) => b.to_path_buf(),
        None => crate::trio::bin_dir()?,
    };
    let bin = std::fs::canonicalize(&bin).with_context(|| format!("the trio's binaries {}", bin.display()))?;
    let exe = check(plan, &bin)?;
    if dir.starts_with("/tmp") || dir.starts_with("/dev/shm") {
        simbus_shared::say!("note: {} is on a filesystem most clusters keep per node: put campaigns on one every node sees", dir.display());
    }
    std::fs::create_dir_all(dir.join("slurm"))?;
    let script = write_task_script(dir, &exe, &bin)?;
    let submitted_at = Instant::now();
    let mut tasks = submit(dir, plan, todo, opt, &script)?;
    let mut ids: Vec<String> = tasks.iter().map(|t| t.job.clone()).collect();
    ids.dedup();
    simbus_shared::say!("submitted {} cases as Slurm job {} (logs: {})", todo.len(), ids.join(", "), dir.join("slurm").display());
    let bar = progress::bar(plan, plan.cases.len() - todo.len());
    let flown = Flown::default();
    let result = Wait { dir, plan, ids: &ids, submitted_at, bar: &bar, flown: &flown }.run(&mut tasks, stop);
    bar.end(stop.load(Ordering::SeqCst));
    result?;
    // Every task has ended: no job of the folder is live any more (campaign.json keeps the ids).
    let _ = std::fs::remove_file(jobs_file(dir));
    Ok((flown, ids))
}

/// The wait for a submission's tasks.
struct Wait<'a> {
    dir: &'a Path,
    plan: &'a CampaignPlan,
    ids: &'a [String],
    submitted_at: Instant,
    bar: &'a Bar,
    flown: &'a Flown,
}

impl Wait<'_> {
    /// Polls until every task has ended, or the run is stopped (then the jobs are cancelled).
    fn run(&self, tasks: &mut [Task], stop: &AtomicBool) -> Result<()> {
        let mut outage: Option<Instant> = None;
        loop {
            if stop.load(Ordering::SeqCst) {
                cancel(self.dir, self.ids, self.bar)?;
                // What finished before the cancel is counted; the cancelled tasks are not failures.
                self.count_records(tasks);
                return Ok(());
            }
            match squeue(self.ids, self.dir) {
                Ok(listing) => {
                    outage = None;
                    if self.poll(tasks, &listing)? {
                        return Ok(());
                    }
                }
                Err(e) => {
                    let since = *outage.get_or_insert_with(Instant::now);
                    if since.elapsed() > SQUEUE_OUTAGE {
                        bail!("{e:#} for {:.0} s: stopped waiting; the submitted tasks fly on (squeue -j {}), run again to gather them", since.elapsed().as_secs_f64(), self.ids.join(","));
                    }
                }
            }
            std::thread::sleep(POLL);
        }
    }

    /// Marks the tasks whose case left its record done.
    fn count_records(&self, tasks: &mut [Task]) {
        for t in tasks.iter_mut().filter(|t| !t.done && !t.failed) {
            let case = &self.plan.cases[t.index];
            let record = CampaignPlan::case_dir(self.dir, case).join("case.json");
            if record.exists() {
                t.done = true;
                // Its own task's record, or one a `run-case` by hand (or another engine) wrote.
                match CaseRecord::read(&record) {
                    Ok(r) if r.slurm_task.as_deref() == Some(format!("{}_{}", t.job, t.task).as_str()) => self.flown.done(1),
                    _ => self.flown.finished_elsewhere(),
                }
                self.bar.case_done(&case.id);
            }
        }
    }

    /// One look at the tasks: those with a record are done, those Slurm says ended without one
    /// failed. Returns whether every task has ended.
    fn poll(&self, tasks: &mut [Task], listing: &BTreeMap<(String, usize), TaskState>) -> Result<bool> {
        self.count_records(tasks);
        let (mut running, mut pending) = (0, 0);
        for t in tasks.iter_mut().filter(|t| !t.done && !t.failed) {
            // Not listed: gone from the queue (ended long ago), unless it was just submitted.
            let unlisted = if self.submitted_at.elapsed() < Duration::from_secs(10) { TaskState::Pending } else { TaskState::Ended("no longer in squeue".into()) };
            match listing.get(&(t.job.clone(), t.task)).cloned().unwrap_or(unlisted) {
                TaskState::Pending => pending += 1,
                TaskState::Running => running += 1,
                TaskState::Ended(how) if how == "COMPLETED" && t.ended_at.get_or_insert_with(Instant::now).elapsed() < RECORD_GRACE => running += 1,
                TaskState::Ended(how) => {
                    t.failed = true;
                    let failure = task_failed(self.dir, self.plan, t, &how)?;
                    self.bar.note(&format!("case {} (index {}, Slurm task {}_{}) failed: {}; log: {}", failure.case, t.index, t.job, t.task, failure.error, t.log(self.dir).display()));
                    self.flown.failed();
                }
            }
        }
        self.bar.queue(running, pending, self.flown.failures());
        Ok(tasks.iter().all(|t| t.done || t.failed))
    }
}

/// The failure of a task that ended without its case's record: the one `run-case` left, or
/// one written here from Slurm's word; its log is the task's.
fn task_failed(dir: &Path, plan: &CampaignPlan, t: &Task, how: &str) -> Result<CaseFailure> {
    let case = &plan.cases[t.index];
    let folder = CampaignPlan::case_dir(dir, case);
    let log = Some(t.log(dir).display().to_string());
    let failure = match CaseFailure::read(&folder) {
        Ok(f) => CaseFailure { log, ..f },
        Err(_) => CaseFailure { case: case.id.clone(), index: t.index, error: format!("the Slurm task ended {how} without the case's record"), log },
    };
    std::fs::create_dir_all(&folder)?;
    simbus_shared::files::write_json(&folder.join(CaseFailure::FILE), &failure)?;
    Ok(failure)
}

/// Cancels the jobs and waits until none of their tasks runs; the finished cases stay.
fn cancel(dir: &Path, ids: &[String], bar: &Bar) -> Result<()> {
    bar.note(&format!("cancelling Slurm job {} (scancel)", ids.join(",")));
    let out = Command::new("scancel").args(ids).output().context("running scancel")?;
    if !out.status.success() {
        return Err(anyhow!("scancel {}: {}", ids.join(" "), String::from_utf8_lossy(&out.stderr).trim()));
    }
    let deadline = Instant::now() + CANCEL_WAIT;
    while Instant::now() < deadline {
        let live = squeue(ids, dir)?;
        if !live.values().any(|s| matches!(s, TaskState::Running | TaskState::Pending)) {
            return Ok(());
        }
        std::thread::sleep(POLL);
    }
    bail!("the cancelled tasks of job {} still run after {} s (squeue -j {})", ids.join(","), CANCEL_WAIT.as_secs(), ids.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_written_as_slurm_array_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3, 7, 9, 10, 11, 12]), "0-3,7,9-12");
        assert_eq!(array_spec(&[5]), "5");
        assert_eq!(array_spec(&[]), "");
    }

    #[test]
    fn cases_beyond_max_array_size_go_in_further_arrays_with_their_offset() {
        let b = blocks(&[3, 1000, 1001, 2500], 1001);
        assert_eq!(b.into_iter().collect::<Vec<_>>(), [(0, vec![3, 1000]), (1001, vec![0]), (2002, vec![498])]);
    }

    #[test]
    fn slurm_states_fall_in_three_kinds() {
        assert_eq!(TaskState::parse("COMPLETING"), TaskState::Running);
        assert_eq!(TaskState::parse("TIMEOUT"), TaskState::Ended("TIMEOUT".into()));
        assert_eq!(TaskState::parse("PENDING"), TaskState::Pending);
        assert_eq!(TaskState::parse("REQUEUE_HOLD"), TaskState::Pending);
    }

    #[test]
    fn a_path_with_a_quote_is_quoted_for_the_shell() {
        assert_eq!(quote(Path::new("/a b/it's")), r"'/a b/it'\''s'");
    }
}
