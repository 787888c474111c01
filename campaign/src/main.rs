//! `simbus-campaign`: fault-injection campaigns.
//!
//! ```text
//! simbus-campaign run CAMPAIGN.toml [--jobs N] [--out DIR] [--record]   # fly every case, write campaign.csv
//! simbus-campaign plan CAMPAIGN.toml                                     # list the cases, fly nothing
//! ```
//!
//! `scripts/campaign.sh` builds the binaries, runs this and then `simbus-report campaign` for the
//! report. See [`spec`] for the campaign file.

mod runner;
mod spec;
mod table;

use anyhow::{anyhow, Result};
use clap::{Parser, Subcommand};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(name = "simbus-campaign", version, about = "Fault-injection campaigns over the simbus trio")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly every case not yet finished, N at a time, then write campaign.csv and campaign.json.
    Run {
        campaign: PathBuf,
        /// Cases flown at once (default: the machine's cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder (default: runs/campaign-<name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Keep each case's Rerun recording (≈17 MB per 160 s case).
        #[arg(long)]
        record: bool,
        /// Keep only each finished case's summary, scenario and logs (its trajectory.csv is ≈22 MB
        /// per 160 s case).
        #[arg(long, conflicts_with = "record")]
        lean: bool,
        /// Folder of plant-proc, controller-proc and monitor-proc (default: this binary's folder).
        #[arg(long)]
        bin: Option<PathBuf>,
        /// The trio launcher (default: scripts/run.sh beside this workspace).
        #[arg(long)]
        launcher: Option<PathBuf>,
    },
    /// List the cases a campaign expands to.
    Plan { campaign: PathBuf },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("simbus-campaign: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Plan { campaign } => {
            let c = spec::Campaign::load(&campaign)?;
            println!("{}: {} cases ({} controllers × {} parameter sets)", c.file.name, c.cases.len(), c.file.controllers.len(), c.cases.len() / c.file.controllers.len());
            for case in &c.cases {
                println!("{}", case.id);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Run { campaign, jobs, out, record, lean, bin, launcher } => {
            let c = spec::Campaign::load(&campaign)?;
            let jobs = match jobs {
                Some(0) => return Err(anyhow!("--jobs 0: at least 1")),
                Some(j) => j,
                None => std::thread::available_parallelism().map_or(1, |n| n.get()),
            };
            let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/campaign-{}", c.file.name)));
            let exe = std::env::current_exe()?;
            let bin = bin.unwrap_or_else(|| exe.parent().expect("the binary's folder").to_path_buf());
            for b in ["plant-proc", "controller-proc", "monitor-proc"] {
                if !bin.join(b).exists() {
                    return Err(anyhow!("{}: no {b} there (build the trio, or pass --bin)", bin.display()));
                }
            }
            let launcher = launcher.unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scripts/run.sh"));
            let stop = Arc::new(AtomicBool::new(false));
            let flag = stop.clone();
            ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).map_err(|e| anyhow!("installing the Ctrl-C handler: {e}"))?;
            let opt = runner::Options { out: out.clone(), jobs, record, lean, bin, launcher };
            let outcome = runner::run(&c, &opt, stop)?;
            let rows = table::write(&c, &out)?;
            let per_minute = if outcome.wall_s > 0.0 { outcome.flown as f64 / outcome.wall_s * 60.0 } else { 0.0 };
            let meta = json!({
                "name": c.file.name,
                "description": c.file.description,
                "campaign_file": c.path.display().to_string(),
                "base": c.base_path.display().to_string(),
                "controllers": c.file.controllers.iter().map(|v| v.name()).collect::<Vec<_>>(),
                "parameters": c.file.parameters.iter().map(|p| json!({"name": p.name, "set": p.set.list()})).collect::<Vec<_>>(),
                "sample": c.file.sample.as_ref().map(|s| json!({"cases": s.cases, "seed": s.seed})),
                "cases": c.cases.len(),
                "finished": rows,
                "finished_before_this_run": outcome.finished_before,
                "flown_this_run": outcome.flown,
                "failed": outcome.failed.iter().map(|(id, e)| json!({"case": id, "error": e})).collect::<Vec<_>>(),
                "interrupted": outcome.interrupted,
                "jobs": jobs,
                "wall_s": outcome.wall_s,
                "cases_per_minute": per_minute,
            });
            std::fs::write(out.join("campaign.json"), serde_json::to_string_pretty(&meta)? + "\n")?;
            eprintln!(
                "{}: {rows}/{} cases finished ({} this run, {:.1} cases/min at {jobs} jobs); {}",
                c.file.name,
                c.cases.len(),
                outcome.flown,
                per_minute,
                out.join("campaign.csv").display()
            );
            if outcome.interrupted {
                return Ok(ExitCode::from(130));
            }
            if !outcome.failed.is_empty() {
                eprintln!("{} cases failed (see their launcher.log); run again to retry them", outcome.failed.len());
                return Ok(ExitCode::from(1));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
