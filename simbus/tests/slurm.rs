//! Campaigns on a real Slurm: a one-node cluster from Debian's packages (scripts/slurm-node.sh,
//! started and stopped by each test), the same cases as the local engine gives, a killed task
//! reported with its case and log, a cancel and a resume that flies only what is missing.

use simbus_tests::{bin_dir, finished_cases, processes, read_text as read, root};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime};

/// One cluster at a time: the tests share slurmctld's port.
static CLUSTER: Mutex<()> = Mutex::new(());

/// A running one-node cluster; stopped (its daemons, by their PIDs) when dropped.
struct Cluster {
    dir: PathBuf,
    _turn: std::sync::MutexGuard<'static, ()>,
}

impl Cluster {
    fn start() -> Self {
        let turn = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
        // A fixed folder: daemons a killed test process left behind are stopped by their PIDs.
        let dir = std::env::temp_dir().join("simbus-slurm-test-cluster");
        node(&dir, "stop");
        let o = node(&dir, "start");
        assert!(o.status.success(), "the cluster did not start: {}", String::from_utf8_lossy(&o.stderr));
        Cluster { dir, _turn: turn }
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    fn squeue(&self, args: &[&str]) -> String {
        let o = Command::new("squeue").args(args).env("SLURM_CONF", self.conf()).output().unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        node(&self.dir, "stop");
    }
}

fn node(dir: &Path, action: &str) -> Output {
    Command::new(root().join("scripts/slurm-node.sh")).arg(action).arg(dir).output().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = simbus_tests::scratch("simbus-slurm", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn campaign_sh(cluster: &Cluster, campaign: &Path, out: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(root().join("scripts/campaign.sh"));
    c.arg(campaign).arg("--out").arg(out).args(args).env("SIMBUS_BIN", bin_dir()).env("SLURM_CONF", cluster.conf()).current_dir(root());
    c
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    err
}

fn campaign_json(out: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&out.join("campaign.json"))).unwrap()
}

#[test]
fn the_seeded_tail_damage_sample_flown_on_slurm_gives_the_local_engines_table() {
    let cluster = Cluster::start();
    let dir = scratch("sample");
    let c = root().join("campaigns/tail-damage-sample.toml");
    let (local, slurm) = (dir.join("local"), dir.join("slurm"));
    let flight = ["--mode", "in-process", "--lean"];
    ok(&campaign_sh(&cluster, &c, &local, &flight).args(["--jobs", "2"]).output().unwrap());
    // Slurm's options reach sbatch: the partition, each task's time limit, any other argument.
    let slurm_args = ["--engine", "slurm", "--partition", "debug", "--time", "10:00", "--sbatch-arg=--comment=simbus-test"];
    let log = ok(&campaign_sh(&cluster, &c, &slurm, &flight).args(slurm_args).output().unwrap());
    assert!(log.contains("submitted 90 cases as Slurm job"), "{log}");
    let done = read(&cluster.dir.join("jobcomp.txt"));
    let tasks: Vec<&str> = done.lines().filter(|l| l.contains(&format!("WorkDir={} ", slurm.display()))).collect();
    assert_eq!(tasks.len(), 90, "{done}");
    assert!(tasks.iter().all(|l| l.contains("Partition=debug") && l.contains("TimeLimit=10 ")), "{}", tasks[0]);
    let table = read(&slurm.join("campaign.csv"));
    assert_eq!(table.lines().count(), 91);
    assert_eq!(table, read(&local.join("campaign.csv")));
    let meta = campaign_json(&slurm);
    assert_eq!((meta["finished"].as_u64(), meta["last_run"]["engine"].as_str()), (Some(90), Some("slurm")), "{meta}");
    // Each task flew its case through run-case, its log beside the job list.
    let job = meta["last_run"]["slurm_jobs"][0].as_str().unwrap().to_string();
    let task_log = read(&slurm.join("slurm").join(format!("{job}_89.log")));
    assert!(task_log.contains("case adaptive-only__s00029: completed") || task_log.contains("case adaptive-only__s00029: lost"), "{task_log}");
    // A rerun of a finished campaign submits nothing.
    let log = ok(&campaign_sh(&cluster, &c, &slurm, &flight).args(slurm_args).output().unwrap());
    assert!(log.contains("all 90 cases finished before") && !log.contains("submitted"), "{log}");
}

/// The paper's 160 s climb with an elevator loss, `draws` seeded (λe, fault time) pairs × nominal
/// and adaptive: cases long enough (~1 s a trio) to be caught in flight.
fn paper_sample(dir: &Path, draws: usize) -> PathBuf {
    let base = root().join("scenarios/paper-elevator-channel-loss.toml");
    let path = dir.join("campaign.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"paper-sample\"\nbase = {base:?}\ncontrollers = [\"nominal\", \"adaptive\"]\n[sample]\ncases = {draws}\nseed = 11\n\
             [[parameter]]\nname = \"lambda_e\"\nset = \"fault[0].lambda[1]\"\nmin = 0.6\nmax = 1.0\n\
             [[parameter]]\nname = \"fault_time_s\"\nset = \"fault[0].start_s\"\nmin = 10.0\nmax = 60.0\n"
        ),
    )
    .unwrap();
    path
}

/// The pids and command lines of running `simbus run-case` processes of `out`.
fn run_cases(out: &Path) -> Vec<(i32, String)> {
    processes().into_iter().filter(|(_, c)| c.contains("run-case") && c.contains(&out.display().to_string())).collect()
}

fn wait_for(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !done() {
        assert!(Instant::now() < deadline, "{what}: not within {} s", limit.as_secs());
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn stderr_to(c: &mut Command, file: &Path) -> Child {
    c.stdout(Stdio::null()).stderr(std::fs::File::create(file).unwrap()).spawn().unwrap()
}

#[test]
fn a_trio_campaign_on_slurm_reports_a_killed_task_survives_a_cancel_and_resumes_only_the_missing_cases() {
    let cluster = Cluster::start();
    let dir = scratch("cancel");
    let c = paper_sample(&dir, 6);
    let (local, out) = (dir.join("local"), dir.join("out"));
    let lean = ["--lean"];
    ok(&campaign_sh(&cluster, &c, &local, &lean).args(["--jobs", "2"]).output().unwrap());

    let log = dir.join("first.log");
    let mut child = stderr_to(campaign_sh(&cluster, &c, &out, &lean).args(["--engine", "slurm", "--jobs", "2"]), &log);
    // A task killed under Slurm (as the OOM killer or a node's failure would) is reported with
    // its case and its task's log.
    let mut victim = None;
    wait_for("a running case", Duration::from_secs(60), || {
        victim = run_cases(&out).into_iter().next();
        victim.is_some()
    });
    let (pid, cmdline) = victim.unwrap();
    assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
    let index: usize = cmdline.split_whitespace().last().unwrap().parse().unwrap();
    wait_for("the killed task reported", Duration::from_secs(60), || read(&log).contains(&format!("(index {index}, Slurm task")));
    let text = read(&log);
    let line = text.lines().find(|l| l.contains(&format!("(index {index}, Slurm task"))).unwrap();
    assert!(line.contains("failed") && line.contains("log: ") && line.contains("/slurm/"), "{line}");
    let task_log = PathBuf::from(line.rsplit("log: ").next().unwrap().trim());
    assert!(task_log.exists(), "{}", task_log.display());

    // Ctrl-C once two cases are finished: the array is cancelled, the finished cases stay.
    wait_for("two finished cases", Duration::from_secs(120), || finished_cases(&out).len() >= 2);
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{}", read(&log));
    assert!(read(&log).contains("scancel"), "{}", read(&log));
    let before = finished_cases(&out);
    assert!((2..12).contains(&before.len()), "{} finished", before.len());
    let stamps: Vec<SystemTime> = before.iter().map(|p| std::fs::metadata(p).unwrap().modified().unwrap()).collect();
    let live = cluster.squeue(&["-h", "-t", "pending,running"]);
    assert!(live.trim().is_empty(), "tasks left in the queue: {live}");
    assert!(run_cases(&out).is_empty(), "run-case processes left: {:?}", run_cases(&out));
    let meta = campaign_json(&out);
    assert_eq!(meta["last_run"]["interrupted"], true);
    assert!(meta["failed"].as_array().unwrap().iter().any(|f| f["log"].as_str().is_some_and(|l| l.contains("/slurm/"))), "{meta}");

    // The rerun submits only the cases not finished (the killed one among them), leaves the
    // finished ones untouched, and ends with the local engine's table.
    let log = ok(&campaign_sh(&cluster, &c, &out, &lean).args(["--engine", "slurm", "--jobs", "2"]).output().unwrap());
    let missing = 12 - before.len();
    assert!(log.contains(&format!("{} of 12 cases already finished: skipped", before.len())), "{log}");
    assert!(log.contains(&format!("submitted {missing} cases as Slurm job")), "{log}");
    for (p, t) in before.iter().zip(stamps) {
        assert_eq!(std::fs::metadata(p).unwrap().modified().unwrap(), t, "{} was flown again", p.display());
    }
    assert_eq!(read(&out.join("campaign.csv")), read(&local.join("campaign.csv")));
    let meta = campaign_json(&out);
    assert_eq!((meta["finished"].as_u64(), meta["failed"].as_array().map(Vec::len)), (Some(12), Some(0)), "{meta}");
}
