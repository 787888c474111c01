//! The report's commands, for `simbus-report` and `simbus report` alike.

use crate::{campaign, design, f16, paper, plot};
use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum Command {
    /// The operating points with the command (fig. 2) and the poles of A_p and A_m (fig. 3).
    Design {
        schedule: PathBuf,
        #[arg(long)]
        scenario: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Figures 4–6 and REPORT.md from the paper scenario's runs in both readings of its fault.
    Paper {
        /// READING/VARIANT=DIR: the paper scenario in a reading (right-flap, elevator-channel)
        /// flown by a variant (nominal, adaptive, adaptive-only).
        #[arg(long = "run", value_parser = parse_pair)]
        runs: Vec<(String, PathBuf)>,
        /// NAME=DIR for further fault cases (table rows only).
        #[arg(long = "case", value_parser = parse_pair)]
        cases: Vec<(String, PathBuf)>,
        /// VARIANT=DIR: the paper's command without a fault.
        #[arg(long = "no-fault", value_parser = parse_pair)]
        no_fault: Vec<(String, PathBuf)>,
        /// LEVEL/VARIANT=DIR: the right-flap scenario in turbulence of a level (light, moderate,
        /// severe).
        #[arg(long = "turbulence", value_parser = parse_pair)]
        turbulence: Vec<(String, PathBuf)>,
        /// NAME=DIR: further runs in turbulence (table rows of the turbulence section).
        #[arg(long = "turbulence-case", value_parser = parse_pair)]
        turbulence_cases: Vec<(String, PathBuf)>,
        /// DIR: the right-flap nominal run with lost track turned off (where the floor ends it).
        #[arg(long)]
        nominal_to_the_floor: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// docs/f16.md and its figures: the paper's method on NASA's F-16.
    F16 {
        /// READING/VARIANT=DIR: the F-16's climb with a fault size (any name) flown by a variant.
        #[arg(long = "run", value_parser = parse_pair)]
        runs: Vec<(String, PathBuf)>,
        /// The schedule the runs flew (`simbus design`).
        #[arg(long)]
        schedule: PathBuf,
        /// A campaign folder over the loss's size and time.
        #[arg(long)]
        campaign: Option<PathBuf>,
        /// Where f16.md goes (its figures into f16/ beside it).
        #[arg(long)]
        out: PathBuf,
    },
    /// REPORT.md and figures of a campaign folder (its campaign.csv and campaign.json).
    Campaign { dir: PathBuf },
}

fn parse_pair(s: &str) -> Result<(String, PathBuf), String> {
    let (k, v) = s.split_once('=').ok_or_else(|| format!("expected NAME=DIR, got {s:?}"))?;
    Ok((k.to_string(), PathBuf::from(v)))
}

/// Runs a report command.
pub fn run(command: Command) -> Result<()> {
    plot::register_font()?;
    match command {
        Command::Design { schedule, scenario, out } => design::figures(&schedule, scenario.as_deref(), &out),
        Command::Paper { runs, cases, no_fault, turbulence, turbulence_cases, nominal_to_the_floor, out } => {
            paper::report(&paper::Inputs { runs, no_fault, cases, turbulence, turbulence_cases, nominal_to_the_floor }, &out)
        }
        Command::F16 { runs, schedule, campaign, out } => f16::report(&f16::Inputs { runs, schedule, campaign }, &out),
        Command::Campaign { dir } => campaign::report(&dir),
    }
}
