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
    /// Compare RUN_DIR/recording*.rrd with RUN_DIR/trajectory.csv: the run's own recording
    /// (its run id, from RUN_DIR/run.json), or the one --recording names.
    Check {
        run_dir: PathBuf,
        /// Print the comparison as JSON.
        #[arg(long)]
        json: bool,
        /// Read these files instead of RUN_DIR's recordings, e.g. a viewer's capture of a
        /// campaign's stream (repeatable).
        #[arg(long = "file", value_name = "RRD")]
        files: Vec<PathBuf>,
        /// The recording to compare (default: the run's id; a folder without run.json must
        /// hold only one).
        #[arg(long, value_name = "ID")]
        recording: Option<String>,
    },
    /// Print a recording's text events (faults, controller, monitor), in tick order.
    Events { run_dir: PathBuf },
    /// Print the recordings .rrd files hold (a campaign viewer's stream: one a case), one a
    /// line: its id, its ticks and its name.
    Recordings {
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::from(1),
        Err(e) => {
            simbus_shared::say!("simbus-rrd: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<bool> {
    match cli.command {
        Command::Check { run_dir, json, files, recording } => {
            let files = if files.is_empty() { Recording::files_in(&run_dir)? } else { files };
            let own = own_recording(&run_dir)?;
            let rec = Recording::read(&files, recording.as_deref().or(own.as_deref()))?;
            if let Some(id) = &recording {
                if !rec.recording_ids.contains(id) {
                    let there = if rec.recording_ids.is_empty() { "none".to_owned() } else { rec.recording_ids.iter().cloned().collect::<Vec<_>>().join(", ") };
                    anyhow::bail!("--recording {id}: no such recording in {} (there: {there})", files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
                }
            }
            if recording.is_none() && own.is_none() && rec.recording_ids.len() > 1 {
                anyhow::bail!("{}: {} recordings ({}); name one with --recording ID", files[0].display(), rec.recording_ids.len(), rec.recording_ids.iter().cloned().collect::<Vec<_>>().join(", "));
            }
            let c = compare(&rec, &run_dir.join("trajectory.csv"))?;
            if json {
                simbus_shared::tell!("{}", serde_json::to_string_pretty(&c)?);
            } else {
                let files: Vec<String> = rec.files.iter().map(|f| f.display().to_string()).collect();
                simbus_shared::tell!("recording     {}", files.join(", "));
                simbus_shared::tell!(
                    "signals       {} ({} missing{})",
                    c.signals,
                    c.missing_entities.len(),
                    if c.missing_entities.is_empty() { String::new() } else { format!(": {}", c.missing_entities.join(", ")) }
                );
                simbus_shared::tell!("rows          csv {}, recorded {}–{} per signal", c.csv_rows, c.recorded_rows_min, c.recorded_rows_max);
                simbus_shared::tell!(
                    "values        {} compared, {} different (worst relative {:.1e}{})",
                    c.values_compared,
                    c.values_different,
                    c.worst_relative_difference,
                    if c.worst_signal.is_empty() { String::new() } else { format!(", {}", c.worst_signal) }
                );
                simbus_shared::tell!("events        {}", c.events);
                simbus_shared::tell!("{}", if c.ok() { "OK: the recording equals trajectory.csv" } else { "DIFFERENT" });
            }
            Ok(c.ok())
        }
        Command::Recordings { files } => {
            for r in monitor_proc::readback::list(&files)? {
                simbus_shared::tell!("{} {} {}", r.id, r.ticks, r.name.as_deref().unwrap_or(""));
            }
            Ok(true)
        }
        Command::Events { run_dir } => {
            let rec = Recording::read(&Recording::files_in(&run_dir)?, own_recording(&run_dir)?.as_deref())?;
            for (entity, tick, text) in &rec.events {
                simbus_shared::tell!("{tick:>7}  {entity:<16} {text}");
            }
            Ok(true)
        }
    }
}

/// The recording id of the run in `run_dir` (its run id, from `run.json`), if the folder has one.
fn own_recording(run_dir: &std::path::Path) -> Result<Option<String>> {
    Ok(simbus_shared::run_folder::RunMarker::read(run_dir).map_err(anyhow::Error::msg)?.map(|m| m.run_id))
}
