//! `simbus`: run a scenario (in one process or through the trio), fly a campaign, write the
//! reports, design a schedule. A thin shell over the [`simbus`] library; the exit code of `run`
//! says how the run ended ([`RunExit`], documented in docs/running.md).

use anyhow::{anyhow, Result};
use clap::{Parser, Subcommand};
use simbus::campaign::{self, spec::Campaign, Mode};
use simbus::run::{run, Placement, RunOptions};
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
    /// Fly a campaign's cases N at a time (resumable), then write campaign.csv, campaign.json and
    /// REPORT.md with its figures.
    Campaign(CampaignArgs),
    /// List the cases a campaign expands to (nothing flies).
    Plan { campaign: PathBuf },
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
    /// Remove what runs left on the bus (their iceoryx2 folders and shared memory): for runs
    /// whose processes were started by hand and are gone.
    CleanBus {
        run_ids: Vec<String>,
        /// Every run whose id starts with this, too.
        #[arg(long)]
        prefix: Option<String>,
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
    #[arg(long, value_name = "COMMAND", conflicts_with_all = ["controller", "in_process"])]
    controller_cmd: Option<String>,
    /// The run folder (default runs/<scenario>-<UTC time>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Plant and controller in this one process (no monitor, no bus).
    #[arg(long)]
    in_process: bool,
    /// Where the monitor streams besides <out>/recording.rrd: spawn (a viewer), connect[=URL]
    /// (a running one), save[=FILE], or none (no recording at all). Repeatable.
    #[arg(long = "viewer", value_name = "SINK")]
    viewers: Vec<String>,
    /// record (the plant waits for the monitor: nothing lost) or live (it never waits).
    #[arg(long, value_enum)]
    monitor: Option<MonitorMode>,
    /// Pace simulation time against the wall clock (1 = real time).
    #[arg(long, value_parser = simbus_shared::args::positive, allow_hyphen_values = true)]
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
    /// Clear the run folder first when it holds files (another run's, or anything else);
    /// without it such a folder is refused.
    #[arg(long)]
    force: bool,
    /// The largest trajectory.csv the run may write, GB (the estimate is ~1.2 kB a tick); a
    /// run that would write more is refused before it flies.
    #[arg(long, default_value_t = 4.0, value_parser = simbus_shared::args::positive, allow_hyphen_values = true)]
    max_trajectory_gb: f64,
}

#[derive(clap::Args)]
struct CampaignArgs {
    campaign: PathBuf,
    /// Cases flown at once (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// The campaign folder (default runs/campaign-<name>).
    #[arg(long)]
    out: Option<PathBuf>,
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

fn main() -> ExitCode {
    match dispatch(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("simbus: error: {e:#}");
            ExitCode::from(RunExit::Refused.code())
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
        Command::Plan { campaign } => {
            let c = Campaign::load(&campaign)?;
            println!("{}: {} cases ({} controllers × {} parameter sets)", c.file.name, c.cases.len(), c.file.controllers.len(), c.cases.len() / c.file.controllers.len());
            for case in &c.cases {
                println!("{}", case.id);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Report(r) => simbus_report::cli::run(r).map(|()| ExitCode::SUCCESS),
        Command::Design { scenario, out } => {
            let p = sim::Prepared::load(&scenario)?;
            let d = simbus::design::design(&p);
            d.write(&out)?;
            println!("{} of {} points designed in {:.2} s; written to {}", d.points.len(), d.schedule.points.len(), d.design_time_s, out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::CleanBus { mut run_ids, prefix } => {
            if let Some(p) = prefix {
                run_ids.extend(simbus_shared::bus::runs_with_resources().into_iter().filter(|id| id.starts_with(&p)));
            }
            for id in &run_ids {
                simbus_shared::bus::remove_run_resources(id).map_err(anyhow::Error::msg)?;
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn run_command(a: RunArgs) -> Result<ExitCode> {
    let no_recording = a.viewers.iter().any(|v| v == "none");
    let viewers = a.viewers.into_iter().filter(|v| v != "none" && v != "save").collect();
    let o = RunOptions {
        scenario: a.scenario,
        controller: a.controller,
        controller_cmd: a.controller_cmd,
        out: a.out,
        in_process: a.in_process,
        viewers,
        no_recording,
        monitor_mode: a.monitor,
        pace: a.pace,
        max_restarts: a.max_restarts,
        placement: if a.no_pin { Placement::Os } else { Placement::Spread },
        schedule: a.schedule,
        bin: None,
        log: None,
        no_trajectory: false,
        force: a.force,
        max_trajectory_bytes: (a.max_trajectory_gb * 1e9) as u64,
    };
    let stop = stop_flag()?;
    let ended = run(&o, &stop)?;
    if let Some(s) = &ended.summary {
        println!("{}", serde_json::to_string_pretty(s)?);
    }
    // The last line is how the run went: its failure's message, or the summary's outcome.
    match (&ended.message, &ended.summary) {
        (Some(m), _) => eprintln!("simbus: {m}"),
        (None, Some(s)) => eprintln!("simbus: {}", s.outcome()),
        (None, None) => {}
    }
    Ok(ExitCode::from(ended.exit.code()))
}

fn campaign_command(a: CampaignArgs) -> Result<ExitCode> {
    let c = Campaign::load(&a.campaign)?;
    let jobs = match a.jobs {
        Some(0) => return Err(anyhow!("--jobs 0: at least 1")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("runs/campaign-{}", c.file.name)));
    let opt = campaign::Options { out: out.clone(), jobs, mode: a.mode, record: a.record, lean: a.lean, bin: None };
    if opt.mode == Mode::Trio {
        simbus::trio::check_bin_dir(&simbus::trio::bin_dir()?)?;
    }
    let stop = stop_flag()?;
    let done = campaign::run(&c, &opt, &stop)?;
    let m = &done.meta;
    eprintln!("{}: {}/{} cases finished ({} this run, {:.1} cases/min at {jobs} jobs); {}", m.name, done.rows, m.cases, m.flown_this_run, m.cases_per_minute, out.join("campaign.csv").display());
    // The report covers what finished, also after an interruption.
    if done.rows > 0 {
        simbus_report::cli::run(simbus_report::cli::Command::Campaign { dir: out.clone() })?;
        eprintln!("report: {}", out.join("REPORT.md").display());
    }
    if m.interrupted {
        return Ok(ExitCode::from(RunExit::Interrupted.code()));
    }
    if !m.failed.is_empty() {
        eprintln!("{} cases failed (see their launcher.log); run again to retry them", m.failed.len());
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
