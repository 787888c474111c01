//! `simbus-rrd check RUN_DIR`: reads a run's Rerun recording back with Rerun's own decoder and
//! checks it against the run's `trajectory.csv` — every entity there, one row a tick, the same
//! numbers. Exit 0 when they agree, 1 when they do not, 2 on an error.

use anyhow::Result;
use clap::{Parser, Subcommand};
use monitor_proc::readback::{compare, Recording};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "simbus-rrd", version, about = "Checks a simbus run's Rerun recording")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compare RUN_DIR/recording*.rrd with RUN_DIR/trajectory.csv.
    Check {
        run_dir: PathBuf,
        /// Print the comparison as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Print a recording's text events (faults, controller, monitor), in tick order.
    Events { run_dir: PathBuf },
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::from(1),
        Err(e) => {
            eprintln!("simbus-rrd: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<bool> {
    match cli.command {
        Command::Check { run_dir, json } => {
            let rec = Recording::read(&Recording::files_in(&run_dir)?)?;
            let c = compare(&rec, &run_dir.join("trajectory.csv"))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&c)?);
            } else {
                let files: Vec<String> = rec.files.iter().map(|f| f.display().to_string()).collect();
                println!("recording     {}", files.join(", "));
                println!("signals       {} ({} missing{})", c.signals, c.missing_entities.len(), if c.missing_entities.is_empty() { String::new() } else { format!(": {}", c.missing_entities.join(", ")) });
                println!("rows          csv {}, recorded {}–{} per signal", c.csv_rows, c.recorded_rows_min, c.recorded_rows_max);
                println!("values        {} compared, {} different (worst relative {:.1e}{})", c.values_compared, c.values_different, c.worst_relative_difference, if c.worst_signal.is_empty() { String::new() } else { format!(", {}", c.worst_signal) });
                println!("events        {}", c.events);
                println!("{}", if c.ok() { "OK: the recording equals trajectory.csv" } else { "DIFFERENT" });
            }
            Ok(c.ok())
        }
        Command::Events { run_dir } => {
            let rec = Recording::read(&Recording::files_in(&run_dir)?)?;
            for (entity, tick, text) in &rec.events {
                println!("{tick:>7}  {entity:<16} {text}");
            }
            Ok(true)
        }
    }
}
