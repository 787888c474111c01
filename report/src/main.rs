//! `simbus-report`: the report's commands ([`simbus_report::cli`]) as a binary of their own.

use clap::Parser;

#[derive(Parser)]
#[command(name = "simbus-report", version, about = "Figures and reports from simbus schedules, runs and campaigns")]
struct Cli {
    #[command(subcommand)]
    command: simbus_report::cli::Command,
}

fn main() -> std::process::ExitCode {
    match simbus_report::cli::run(Cli::parse().command) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            simbus_shared::say!("simbus-report: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
