//! `simbus`: run a scenario (in one process or through the trio), fly a campaign, write the
//! reports, design a schedule. A thin shell over the [`simbus`] library; the exit code of `run`
//! says how the run ended ([`RunExit`], documented in docs/running.md).

use anyhow::{anyhow, Result};
use clap::{Parser, Subcommand};
use simbus::campaign::case::{self, CaseEnd, Host, Schedules};
use simbus::campaign::{self, spec::Campaign, Engine, EngineOptions, Flight, Mode};
use simbus::run::{run, Placement, RunOptions};
use simbus_shared::campaign::CampaignPlan;
use simbus_shared::scenario::{MonitorMode, Variant};
use simbus_shared::status::RunExit;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(name = "simbus", version, about = "The simbus test bench: X-15 scenarios through a plant, a controller and a monitor in lock-step")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly a scenario: the three processes over the bus (default) or one process; writes the run
    /// folder, prints summary.json; the exit code says how the run ended.
    Run(RunArgs),
    /// Plan a campaign into its folder, fly its unfinished cases on an engine (here, N at a time,
    /// or a Slurm job array), then gather campaign.csv, campaign.json and REPORT.md. Resumable.
    Campaign(CampaignArgs),
    /// List the cases a campaign expands to; with --out, plan them into that folder (every case
    /// validated, numbered and its scenario written) for `run-case` and `gather`.
    Plan(PlanArgs),
    /// Fly case INDEX of a planned folder (what each Slurm task runs); a finished case is not
    /// flown again. Exits 0 when the case is finished, 1 when it failed (its failure.json says
    /// why), 75 when another process is flying it (nothing done), 130 when stopped.
    RunCase(RunCaseArgs),
    /// Write a planned folder's campaign.csv, campaign.json and REPORT.md from the cases
    /// finished so far, whatever engine flew them, and list the cases failed or missing.
    Gather { dir: PathBuf },
    /// Figures and reports (the paper's, a schedule's, a campaign's).
    #[command(subcommand)]
    Report(simbus_report::cli::Command),
    /// Design the gain schedule for a scenario's aircraft (every design input in the file).
    Design {
        #[arg(long)]
        scenario: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// Check models against references: `check model FILE...` loads DAVE-ML models (a file that
    /// is not one is refused naming its element and line) and flies the check cases each file
    /// publishes (its checkData). Exits 0 when every case passes, 1 when one fails, 2 when a
    /// file is refused.
    #[command(subcommand)]
    Check(CheckCommand),
    /// Remove what runs left on the bus (their iceoryx2 folders and shared memory): for runs
    /// whose processes were started by hand and are gone.
    CleanBus {
        run_ids: Vec<String>,
        /// Every run whose id starts with this, too (not empty: that would be every run).
        #[arg(long)]
        prefix: Option<String>,
        /// Remove them even when a process still holds the run, or with an empty prefix.
        #[arg(long)]
        force: bool,
    },
    /// Run a controller command line as the launcher does for --controller-cmd: through
    /// /bin/sh, as a process group of its own held to its run, stopped and reaped as a whole.
    #[command(hide = true)]
    Guard {
        #[arg(long)]
        run_id: String,
        /// The command line.
        line: String,
    },
}

#[derive(Subcommand)]
enum CheckCommand {
    /// DAVE-ML models against their own checkData.
    Model {
        #[arg(required = true, value_name = "FILE")]
        files: Vec<PathBuf>,
    },
    /// NASA's 6-DOF check cases (NASA/TM-2015-218675, atmospheric cases 1 to 12, 13.1 to 13.4, 15
    /// and 16): each flown
    /// from its scenario (CASES/NN.toml) and measured against the published simulations' outputs
    /// (CASES/reference/NN): a table of simbus's RMS distance from their median beside the
    /// farthest simulation's. Exits 0 when every case flown meets the target (or is a named
    /// exception), 1 when one does not, 2 when a case cannot be flown.
    Nesc {
        /// The cases to fly (01 to 12, 13p1 to 13p4, 15, 16; all when none is named).
        #[arg(value_name = "CASE")]
        cases: Vec<String>,
        /// Keep each case's trace as DIR/NN.csv, in the check cases' columns and units at 0.1 s
        /// (a file there that is not such a trace is refused, not written over).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// The folder of the cases' scenarios and reference data.
        #[arg(long, value_name = "DIR", default_value = "checkcases")]
        cases_dir: PathBuf,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Controller variant (overrides the scenario's).
    #[arg(long, value_enum)]
    controller: Option<Variant>,
    /// Fly a controller of your own instead of the paper's: a command line (run by /bin/sh)
    /// that serves the run on the bus, e.g. "python3 examples/python/pitch_hold.py". It is
    /// given SIMBUS_RUN_ID, SIMBUS_STATUS and, when restarted, SIMBUS_RESTARTED and SIMBUS_COLD
    /// (docs/writing-a-controller.md), and supervised as the paper's controller is.
    #[arg(long, value_name = "COMMAND", conflicts_with_all = ["controller", "in_process"], value_parser = command_line)]
    controller_cmd: Option<String>,
    /// The run folder (default runs/<scenario>-<UTC time>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Plant and controller in this one process (no monitor, no bus).
    #[arg(long)]
    in_process: bool,
    /// Where the monitor streams besides <out>/recording.rrd: spawn (a viewer), connect[=URL]
    /// (a running one), web[=PORT] (Rerun's web viewer served on localhost:PORT, default 9090,
    /// for a browser), save[=FILE], or none (no recording at all). Repeatable.
    #[arg(long = "viewer", value_name = "SINK")]
    viewers: Vec<String>,
    /// record (the plant waits for the monitor: nothing lost) or live (it never waits).
    #[arg(long, value_enum, conflicts_with = "in_process")]
    monitor: Option<MonitorMode>,
    /// Pace simulation time against the wall clock (1 = real time).
    #[arg(long, value_parser = simbus_shared::args::pace, allow_hyphen_values = true, conflicts_with = "in_process")]
    pace: Option<f64>,
    /// Restarts of a controller or monitor that crashed unasked, each.
    #[arg(long, default_value_t = 3)]
    max_restarts: u32,
    /// Leave the processes' placement to the OS (default: plant and controller on core 0, the
    /// monitor on core 1).
    #[arg(long)]
    no_pin: bool,
    /// A schedule designed for the scenario's aircraft (default: designed now, in well under a
    /// second).
    #[arg(long)]
    schedule: Option<PathBuf>,
    /// Clear the run folder first when it holds a run's files; without it such a folder is
    /// refused. A folder that holds anything a run does not write (your own files), or this
    /// command's scenario or schedule, is refused even so.
    #[arg(long)]
    force: bool,
    /// Write over an existing `--viewer save=FILE` (or into another run's folder); without it
    /// such a file is refused.
    #[arg(long)]
    replace_recording: bool,
    /// Print the whole summary (summary.json) instead of the short account of the run.
    #[arg(long)]
    json: bool,
    /// The largest trajectory.csv the run may write, GB (the estimate is ~1.2 kB a tick); a
    /// run that would write more is refused before it flies.
    #[arg(long, default_value_t = 4.0, value_parser = simbus_shared::args::gigabytes, allow_hyphen_values = true)]
    max_trajectory_gb: f64,
}

/// How a campaign's cases fly (the plan keeps it).
#[derive(clap::Args)]
struct FlightArgs {
    /// trio (each case three processes over the bus) or in-process (cases on threads of this
    /// process: faults that need no process only).
    #[arg(long, value_enum, default_value_t = Mode::Trio)]
    mode: Mode,
    /// Keep each case's Rerun recording (≈23 MB per 160 s case).
    #[arg(long)]
    record: bool,
    /// Keep only each finished case's summary, scenario and logs (its trajectory.csv is ≈22 MB
    /// per 160 s case).
    #[arg(long, conflicts_with = "record")]
    lean: bool,
}

impl FlightArgs {
    fn flight(&self) -> Result<Flight> {
        if self.record && self.mode == Mode::InProcess {
            return Err(anyhow!("--record: an in-process case has no monitor to record it (it writes trajectory.csv only); record trio cases (--mode trio)"));
        }
        Ok(Flight { mode: self.mode, record: self.record, lean: self.lean })
    }
}

#[derive(clap::Args)]
struct CampaignArgs {
    campaign: PathBuf,
    /// The campaign folder (default runs/campaign-<name>). On Slurm it must be on a filesystem
    /// every node sees.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    flight: FlightArgs,
    /// local (this machine, --jobs at once) or slurm (one sbatch --array, a task a case).
    #[arg(long, value_enum, default_value_t = Engine::Local)]
    engine: Engine,
    /// Cases flown at once, 1 to 1024: local workers (default: the machine's cores), or the
    /// Slurm array's limit (--array=…%N; default: none).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    jobs: Option<u16>,
    /// Slurm: the partition to submit to.
    #[arg(long)]
    partition: Option<String>,
    /// Slurm: each task's time limit (sbatch --time, e.g. 10:00): one case's.
    #[arg(long)]
    time: Option<String>,
    /// Slurm: the account to charge.
    #[arg(long)]
    account: Option<String>,
    /// Slurm: one more sbatch argument, as given (repeatable), e.g. --sbatch-arg=--qos=debug.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    sbatch_args: Vec<String>,
    /// web[=PORT]: serve Rerun's web viewer on localhost:PORT (default 9090) while the campaign
    /// runs, each case its own recording (local engine, trio cases).
    #[arg(long, value_name = "web[=PORT]")]
    viewer: Option<String>,
    /// Pace each trio case's simulation time against the wall clock (1 = real time), to watch
    /// the cases fly; it changes no result.
    #[arg(long, value_parser = simbus_shared::args::pace, allow_hyphen_values = true)]
    pace: Option<f64>,
}

#[derive(clap::Args)]
struct PlanArgs {
    campaign: PathBuf,
    /// Plan into this folder (without it the cases are listed, nothing written).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    flight: FlightArgs,
}

#[derive(clap::Args)]
struct RunCaseArgs {
    /// A folder planned by `simbus plan --out` or `simbus campaign`.
    dir: PathBuf,
    /// The case's index in plan.json (0 to cases − 1).
    index: usize,
}

/// A controller command line: not empty.
fn command_line(s: &str) -> Result<String, String> {
    if s.trim().is_empty() {
        return Err("an empty command line: give the command that starts your controller".into());
    }
    Ok(s.to_owned())
}

/// `run-case`'s exit when another process holds the case (sysexits' EX_TEMPFAIL).
const BUSY: u8 = 75;

fn main() -> ExitCode {
    match dispatch(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            simbus_shared::say!("simbus: error: {e:#}");
            // A command stopped before it flew (a campaign's planning) says so by its exit.
            ExitCode::from(e.downcast_ref::<sim::fly::Ending>().map_or(RunExit::Refused, |x| x.exit).code())
        }
    }
}

/// Ctrl-C (and SIGTERM) raise the flag every run and campaign watches.
fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).map_err(|e| anyhow!("installing the Ctrl-C handler: {e}"))?;
    Ok(stop)
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Run(a) => run_command(a),
        Command::Campaign(a) => campaign_command(a),
        Command::Plan(a) => plan_command(a),
        Command::RunCase(a) => run_case_command(a),
        Command::Gather { dir } => {
            let meta = campaign::gather_folder(&dir)?;
            Ok(report_gathered(&dir, &meta)?)
        }
        Command::Report(r) => simbus_report::cli::run(r).map(|()| ExitCode::SUCCESS),
        Command::Design { scenario, out } => {
            if std::fs::canonicalize(&out).ok().is_some_and(|o| std::fs::canonicalize(&scenario).is_ok_and(|s| s == o)) {
                return Err(anyhow!("--out {}: that is the scenario itself; write the schedule to another file", out.display()));
            }
            let p = sim::Prepared::load(&scenario)?;
            let d = simbus::design::design(&p)?;
            d.write(&out)?;
            simbus_shared::tell!("{} of {} points designed in {:.2} s; written to {}", d.points.len(), d.schedule.points.len(), d.design_time_s, out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Check(CheckCommand::Model { files }) => Ok(check_models(&files)),
        Command::Check(CheckCommand::Nesc { cases, out, cases_dir }) => check_nesc(&cases, out.as_deref(), &cases_dir),
        Command::CleanBus { run_ids, prefix, force } => clean_bus(run_ids, prefix, force),
        Command::Guard { run_id, line } => {
            simbus_shared::status::die_with_launcher();
            match simbus::guard::run(&run_id, &line) {
                Ok(status) => simbus::guard::exit_as(status),
                Err(e) => Err(anyhow!("guard: {e}")),
            }
        }
    }
}

/// The real paths of `root` and of every folder within it (links followed, each folder once),
/// four levels deep: the check cases' `reference/<case>/` is two.
fn real_folders(root: &std::path::Path) -> Vec<PathBuf> {
    let mut found = vec![root.to_path_buf()];
    let mut level = vec![root.to_path_buf()];
    for _ in 0..4 {
        let mut next = Vec::new();
        for folder in &level {
            for entry in std::fs::read_dir(folder).into_iter().flatten().flatten() {
                if let Ok(real) = std::fs::canonicalize(entry.path()) {
                    if real.is_dir() && !found.contains(&real) && found.len() < 10_000 {
                        found.push(real.clone());
                        next.push(real);
                    }
                }
            }
        }
        level = next;
    }
    found
}

/// Checks each model, going on after one is refused: 2 if any was refused, else 1 if any case
/// failed, else 0.
fn check_models(files: &[PathBuf]) -> ExitCode {
    let (mut refused, mut failed) = (false, false);
    for file in files {
        match simbus::check::model(file) {
            Ok(c) => {
                simbus_shared::tell!(raw "{}", c.text);
                failed |= !c.passed;
            }
            Err(e) => {
                simbus_shared::say!("simbus: error: {e}");
                refused = true;
            }
        }
    }
    ExitCode::from(if refused { 2 } else { u8::from(failed) })
}

/// Flies the named check cases (all when none) and prints the table.
fn check_nesc(cases: &[String], out: Option<&std::path::Path>, dir: &std::path::Path) -> Result<ExitCode> {
    use anyhow::Context as _;
    let all: Vec<String> = simbus::nesc::all_cases().map(str::to_string).collect();
    let named = if cases.is_empty() { all.clone() } else { cases.iter().map(|c| if c.len() == 1 { format!("0{c}") } else { c.clone() }).collect() };
    if let Some(bad) = named.iter().find(|c| !all.contains(c)) {
        return Err(anyhow!("check case {bad:?}: not one this simbus flies ({})", all.join(", ")));
    }
    if let Some(out) = out {
        // What is compared is not written over: the cases and their published data are inputs.
        // Checked before anything is made, so that a refusal leaves no folder among them.
        // The folder and, through any link within it, where each of its folders really is (a
        // cases folder of links to the cases and their reference data, at any depth).
        let d = std::fs::canonicalize(dir).with_context(|| format!("{}", dir.display()))?;
        let inputs = real_folders(&d);
        if simbus_shared::files::resolved(out).is_some_and(|o| inputs.iter().any(|i| o.starts_with(i))) {
            return Err(anyhow!("--out {}: inside --cases-dir {} (the cases and their reference data are this check's inputs); choose another folder", out.display(), dir.display()));
        }
        if simbus_shared::files::in_bus_root(out) {
            return Err(anyhow!("--out {}: inside the bus's folder {} (its runs' shared-memory domains); choose another folder", out.display(), simbus_shared::files::bus_root().display()));
        }
        if std::fs::metadata(out).is_ok_and(|m| !m.is_dir()) || (std::fs::symlink_metadata(out).is_ok() && std::fs::metadata(out).is_err()) {
            return Err(anyhow!("--out {}: exists and is not a folder", out.display()));
        }
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    }
    let mut seen = std::collections::BTreeSet::new();
    let named: Vec<String> = named.into_iter().filter(|c| seen.insert(c.clone())).collect();
    if let Some(out) = out {
        for case in &named {
            simbus::nesc::check_trace_target(&out.join(format!("{case}.csv"))).map_err(anyhow::Error::msg)?;
        }
    }
    let mut checks = vec![];
    for case in &named {
        let c = simbus::nesc::check_case(dir, case).with_context(|| format!("check case {case}"))?;
        if let Some(dir) = out {
            simbus_shared::files::write_atomic(&dir.join(format!("{case}.csv")), simbus::nesc::csv(&c.trace).as_bytes()).with_context(|| format!("writing {}/{case}.csv", dir.display()))?;
        }
        checks.push(c);
    }
    simbus_shared::tell!(raw "{}", simbus::nesc::table(&checks));
    let missed: Vec<String> = checks.iter().flat_map(|c| c.missed.iter().map(move |m| format!("{} {} ({})", c.case, m.variable, m.why))).collect();
    if missed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        simbus_shared::say!("simbus: farther from the consensus than the farthest simulation: {}", missed.join("; "));
        Ok(ExitCode::from(1))
    }
}

/// Removes what runs left on the bus; a run still held by a process (or with live nodes), and
/// an empty prefix, are refused unless forced.
fn clean_bus(mut run_ids: Vec<String>, prefix: Option<String>, force: bool) -> Result<ExitCode> {
    use simbus_shared::bus;
    if let Some(p) = &prefix {
        if p.is_empty() && !force {
            return Err(anyhow!("--prefix \"\": matches every run on this machine; name the runs, give a prefix, or pass --force"));
        }
        run_ids.extend(bus::runs_with_resources().into_iter().filter(|id| id.starts_with(p.as_str())));
    }
    if run_ids.is_empty() {
        // Said, not silent: nothing named, or a prefix that matched nothing.
        match &prefix {
            Some(p) => simbus_shared::say!("no run on this machine with bus resources has an id starting {p:?}: nothing to remove"),
            None => simbus_shared::say!("no run named (give run ids, or --prefix): nothing to remove"),
        }
    }
    run_ids.sort();
    run_ids.dedup();
    for id in &run_ids {
        bus::check_run_id(id).map_err(anyhow::Error::msg)?;
        if !force && (bus::RunHold::held(id) || bus::live_nodes(id) > 0) {
            return Err(anyhow!("run {id} is live (a process of it still holds it): not removing its resources; stop it first, or pass --force"));
        }
    }
    let mut left = false;
    for id in &run_ids {
        if bus::run_resources(id).is_empty() {
            simbus_shared::say!("run {id}: nothing on the bus to remove");
            continue;
        }
        match bus::remove_run_resources(id) {
            Ok(()) => simbus_shared::say!("removed the bus resources of run {id}"),
            Err(e) => {
                simbus_shared::say!("simbus clean-bus: {e}");
                left = true;
            }
        }
    }
    let swept = bus::sweep_stale_locks();
    if swept > 0 {
        simbus_shared::say!("removed {swept} lock file(s) of runs long gone");
    }
    Ok(if left { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

fn run_command(a: RunArgs) -> Result<ExitCode> {
    // One process has no monitor: it records nothing but its trajectory, so `none` is all a
    // sink can be there.
    if let (true, Some(v)) = (a.in_process, a.viewers.iter().find(|v| *v != "none")) {
        return Err(anyhow!("--viewer {v}: an --in-process run has no monitor to stream from (it writes trajectory.csv only); fly it through the trio to record or watch it"));
    }
    let no_recording = a.viewers.iter().any(|v| v == "none");
    // `none` records nothing: beside a sink that records or shows, one of the two is a mistake.
    if let (true, Some(v)) = (no_recording, a.viewers.iter().flat_map(|v| v.split(',')).find(|v| *v != "none")) {
        return Err(anyhow!("--viewer none records and shows nothing, yet --viewer {v} asks for a sink: give one or the other"));
    }
    // The recordings saved elsewhere, for the end-of-run account to list (a bad value is
    // refused by the run itself, in its words).
    let saved: Vec<PathBuf> = simbus_shared::viewer::parse_sinks(&a.viewers)
        .unwrap_or_default()
        .into_iter()
        .filter_map(|v| match v {
            simbus_shared::viewer::SinkSpec::Save(Some(p)) => Some(p),
            _ => None,
        })
        .collect();
    let viewers = a.viewers.into_iter().filter(|v| v != "none" && v != "save").collect();
    let o = RunOptions {
        scenario: a.scenario,
        controller: a.controller,
        controller_cmd: a.controller_cmd,
        out: a.out,
        in_process: a.in_process,
        viewers,
        no_recording,
        recording_name: None,
        monitor_mode: a.monitor,
        pace: a.pace,
        max_restarts: a.max_restarts,
        placement: if a.no_pin { Placement::Os } else { Placement::Spread },
        schedule: a.schedule,
        schedule_checked: false,
        bin: None,
        log: None,
        no_trajectory: false,
        force: a.force,
        replace_recording: a.replace_recording,
        max_trajectory_bytes: (a.max_trajectory_gb * 1e9) as u64,
    };
    let stop = stop_flag()?;
    let ended = run(&o, &stop)?;
    match (&ended.summary, a.json) {
        (Some(s), true) => simbus_shared::tell!("{}", serde_json::to_string_pretty(s)?),
        (Some(s), false) => simbus_shared::tell!(raw "{}", simbus::brief::run_block(s, &ended.out, &saved, ended.exit, ended.message.as_deref())),
        (None, _) => {}
    }
    // The last line is how the run went: its failure's message, or the summary's outcome.
    match (&ended.message, &ended.summary) {
        (Some(m), _) => simbus_shared::say!("simbus: {m}"),
        (None, Some(s)) => simbus_shared::say!("simbus: {}", s.outcome()),
        (None, None) => {}
    }
    Ok(ExitCode::from(ended.exit.code()))
}

fn plan_command(a: PlanArgs) -> Result<ExitCode> {
    let c = Campaign::load(&a.campaign)?;
    let flight = a.flight.flight()?;
    let Some(out) = a.out else {
        // Each case's scenario is checked as planning checks it; its schedule is designed (and
        // its command's coverage checked) only when planned into a folder.
        for case in &c.cases {
            campaign::plan::check_case(case, flight)?;
        }
        simbus_shared::tell!(
            "{}: {} cases ({} controllers × {} parameter sets), each scenario valid; the schedules are designed, and each command checked against its schedule, when planned with --out",
            c.file.name,
            c.cases.len(),
            c.file.controllers.len(),
            c.cases.len() / c.file.controllers.len()
        );
        for (i, case) in c.cases.iter().enumerate() {
            simbus_shared::tell!("{i} {}", case.id);
        }
        return Ok(ExitCode::SUCCESS);
    };
    let stop = stop_flag()?;
    let dir = campaign::plan_folder(&c, &out, flight, &stop)?;
    simbus_shared::tell!("{}: {} cases planned into {} (fly case i with: simbus run-case {} i)", c.file.name, c.cases.len(), dir.display(), dir.display());
    Ok(ExitCode::SUCCESS)
}

fn run_case_command(a: RunCaseArgs) -> Result<ExitCode> {
    let dir = std::fs::canonicalize(&a.dir).map_err(|e| anyhow!("{}: {e}", a.dir.display()))?;
    let plan = CampaignPlan::read(&dir).map_err(|e| anyhow!("{e} (plan the campaign into the folder first: simbus plan CAMPAIGN --out DIR)"))?;
    let id = plan.case(&dir, a.index).map_err(anyhow::Error::msg)?.id.clone();
    let stop = stop_flag()?;
    let host = Host::binaries(None);
    match case::fly(&dir, &plan, a.index, &host, &Schedules::default(), &stop)? {
        CaseEnd::Finished(r) => {
            simbus_shared::say!("case {id}: {} ({})", r.exit.name(), CampaignPlan::case_dir(&dir, &plan.cases[a.index]).display());
            Ok(ExitCode::SUCCESS)
        }
        CaseEnd::AlreadyFinished => {
            simbus_shared::say!("case {id}: finished before, not flown again");
            Ok(ExitCode::SUCCESS)
        }
        CaseEnd::Stopped => {
            simbus_shared::say!("case {id}: stopped before it finished");
            Ok(ExitCode::from(RunExit::Interrupted.code()))
        }
        CaseEnd::Busy => {
            simbus_shared::say!("case {id}: another process is flying it (it holds {}); nothing done here", dir.join("claims").join(format!("{id}.lock")).display());
            Ok(ExitCode::from(BUSY))
        }
        CaseEnd::Failed(f) => {
            simbus_shared::say!("case {id} failed: {}{}", f.error, f.log.map_or(String::new(), |l| format!("; log: {l}")));
            Ok(ExitCode::from(1))
        }
    }
}

fn campaign_command(a: CampaignArgs) -> Result<ExitCode> {
    let c = Campaign::load(&a.campaign)?;
    let slurm_only = [("--partition", a.partition.is_some()), ("--time", a.time.is_some()), ("--account", a.account.is_some()), ("--sbatch-arg", !a.sbatch_args.is_empty())];
    if let (Engine::Local, Some((flag, _))) = (a.engine, slurm_only.iter().find(|(_, given)| *given)) {
        return Err(anyhow!("{flag} is for --engine slurm"));
    }
    let engine = match a.engine {
        Engine::Local => EngineOptions::Local { jobs: a.jobs.map_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()), usize::from) },
        Engine::Slurm => EngineOptions::Slurm(campaign::slurm::Options { partition: a.partition, time: a.time, account: a.account, limit: a.jobs.map(usize::from), extra: a.sbatch_args }),
    };
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("runs/campaign-{}", c.file.name)));
    let web_port = match a.viewer.as_deref().map(simbus_shared::viewer::web_port) {
        None => None,
        Some(Ok(Some(port))) => Some(port),
        Some(Ok(None)) => {
            return Err(anyhow!(
                "--viewer {}: a campaign serves only web[=PORT] (one web viewer, each case its own recording); keep the cases' recordings with --record to open them in a viewer afterwards",
                a.viewer.unwrap_or_default()
            ))
        }
        Some(Err(e)) => return Err(anyhow!(e)),
    };
    let opt = campaign::Options { out: out.clone(), flight: a.flight.flight()?, engine, bin: None, web_port, pace: a.pace };
    if opt.flight.mode == Mode::Trio {
        simbus::trio::check_bin_dir(&simbus::trio::bin_dir()?)?;
    }
    let stop = stop_flag()?;
    let done = campaign::run(&c, &opt, &stop)?;
    let m = &done.meta;
    if let (true, Some(r)) = (done.flew, &m.last_run) {
        let at = r.jobs.map_or(String::new(), |j| format!(" at {j} jobs"));
        simbus_shared::say!(
            "{}: {}/{} cases finished ({} this run{}, {:.1} cases/min{at}, {} engine); {}",
            m.campaign.name,
            m.finished,
            m.cases,
            r.flown,
            if r.finished_elsewhere > 0 { format!(", {} by another process meanwhile", r.finished_elsewhere) } else { String::new() },
            r.cases_per_minute,
            r.engine.name(),
            out.join("campaign.csv").display()
        );
    }
    let code = report_gathered(&out, m)?;
    if done.flew && m.last_run.as_ref().is_some_and(|r| r.interrupted) {
        return Ok(ExitCode::from(RunExit::Interrupted.code()));
    }
    Ok(code)
}

/// The report of what finished (also after an interruption), the failed and missing cases
/// named; exit 0 when every case finished, else 1.
fn report_gathered(dir: &std::path::Path, m: &campaign::CampaignMeta) -> Result<ExitCode> {
    // A report that cannot be drawn (a full disk) does not hide the cases: they are listed, and
    // the run ends as a failure of its own, saying how to draw it again.
    let report = if m.finished > 0 { simbus_report::cli::run(simbus_report::cli::Command::Campaign { dir: dir.to_path_buf() }) } else { Ok(()) };
    if m.finished > 0 && report.is_ok() {
        simbus_shared::tell!("{}: {} of {} cases finished", m.campaign.name, m.finished, m.cases);
        simbus_shared::tell!(raw "{}", simbus_report::campaign::headline(dir)?);
        simbus_shared::tell!(
            "  table     {}
  report    {}",
            dir.join("campaign.csv").display(),
            dir.join("REPORT.md").display()
        );
    }
    for f in &m.failed {
        simbus_shared::say!("failed: {}: {}{}", f.case, f.error, f.log.as_ref().map_or(String::new(), |l| format!("; log: {l}")));
    }
    if !m.missing.is_empty() {
        let shown: Vec<&str> = m.missing.iter().take(10).map(String::as_str).collect();
        let more = if m.missing.len() > shown.len() { format!(" and {} more", m.missing.len() - shown.len()) } else { String::new() };
        simbus_shared::say!("missing (not flown or stopped): {}{more}", shown.join(", "));
    }
    if let Err(e) = report {
        let why = format!(
            "{} of {} cases finished, {} failed, {} missing, but the report could not be written ({e:#}); campaign.csv, campaign.json and every case's record are kept: draw it again with simbus report campaign {}",
            m.finished,
            m.cases,
            m.failed.len(),
            m.missing.len(),
            dir.display()
        );
        return Err(sim::fly::Ending::new(RunExit::ProcessFailed, "launcher", why).into());
    }
    if m.finished == m.cases {
        return Ok(ExitCode::SUCCESS);
    }
    simbus_shared::say!("{} of {} cases finished, {} failed, {} missing; run the campaign again to fly the rest", m.finished, m.cases, m.failed.len(), m.missing.len());
    Ok(ExitCode::from(1))
}
