//! `controller-proc`: the paper's controller on the bus (`run`: the open interface's runner,
//! `simbus_controller::bus`, with the paper's controller), and the design of its gain schedule
//! into a file with every design input (`design`).

use anyhow::Result;
use clap::{Parser, Subcommand};
use control::design_file::{check_coverage, DesignFile, ASSUMPTION3_SAMPLE_S, COVERAGE_STEP_S};
use flight::mass::DEFAULT_WEIGHT_LB;
use sim::airframe::Pilot;
use simbus_controller::bus::Options;
use simbus_shared::scenario::{LimitSet, Variant};
use simbus_shared::status::{ProcessStatus, RunExit};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "controller-proc", version, about = "The paper's adaptive gain-scheduled controller")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve a run on the bus: answer each tick of the plant with the controller's command.
    Run {
        /// The run's id (its isolated bus domain).
        #[arg(long)]
        run_id: String,
        /// The scenario (aircraft, gains) the plant flies.
        #[arg(long)]
        scenario: PathBuf,
        /// Controller variant (overrides the scenario's).
        #[arg(long, value_enum)]
        controller: Option<simbus_shared::scenario::Variant>,
        /// Start from a fresh state instead of the last checkpoint.
        #[arg(long)]
        cold: bool,
        /// Take over from the running controller at the next tick, under a new epoch (a swap:
        /// usually with another --controller variant); the plant then ignores the old one.
        #[arg(long)]
        takeover: bool,
        /// Give up when the plant has been silent and gone this long, s.
        #[arg(long, default_value_t = 5.0, value_parser = simbus_shared::args::seconds, allow_hyphen_values = true)]
        plant_timeout_s: f64,
        /// The gain schedule from `controller-proc design --out FILE`, instead of designing it at
        /// start: a restarted controller then answers sooner. It must have been designed
        /// for the scenario's aircraft (weight, limits).
        #[arg(long)]
        schedule: Option<PathBuf>,
        /// This process replaces one that crashed (the launcher says so): the scenario's process
        /// faults up to the tick it joins at happened to its predecessor, and are not repeated.
        #[arg(long)]
        restarted: bool,
        /// Speak another protocol version (to test that the plant refuses it).
        #[arg(long, hide = true)]
        protocol_version: Option<u32>,
        /// Where to keep this process's status for its launcher (ready, a scheduled crash, a
        /// refusal's reason).
        #[arg(long)]
        status: Option<PathBuf>,
        /// The launcher's tag (hex), declared with the controller (the launcher passes it).
        #[arg(long, value_parser = simbus_shared::args::tag, env = "SIMBUS_CONTROLLER_TAG", hide_env_values = true)]
        tag: Option<u64>,
        /// The scenario's SHA-256 as the launcher checked it: a file that differs is refused.
        #[arg(long)]
        scenario_sha256: Option<String>,
        /// The schedule's SHA-256 as the launcher checked it: a file that differs is refused.
        #[arg(long, requires = "schedule")]
        schedule_sha256: Option<String>,
    },
    /// Design the gain schedule over the (V, h) grid: trim, linearize, LQR, reference model and
    /// Lyapunov matrix at every point that trims. With --scenario, the aircraft comes from it and
    /// Assumption 3 (‖Ṗ‖ < min eig Q) is checked along its command.
    Design {
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Where to write the schedule (JSON, every design input included).
        #[arg(long)]
        out: PathBuf,
        /// Also print the table as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    simbus_shared::status::die_with_launcher();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            simbus_shared::say!("controller-proc: error: {e:#}");
            ExitCode::from(RunExit::Refused.code())
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    let started = simbus_shared::trace::now_ns();
    match cli.command {
        Command::Run { run_id, scenario, controller, cold, takeover, plant_timeout_s, schedule, restarted, protocol_version, status, tag, scenario_sha256, schedule_sha256 } => {
            let options =
                Options { cold, takeover, plant_timeout: simbus_shared::args::duration(plant_timeout_s), restarted, status: status.clone(), protocol: protocol_version, tag, ..Options::new(&run_id) };
            let _ = ProcessStatus::Starting.write(status.as_deref());
            match paper(&scenario, controller, schedule.as_deref(), [scenario_sha256.as_deref(), schedule_sha256.as_deref()]) {
                // Its bus work: the SDK's runner, which says how it ended in its exit code.
                Ok(Some((config, schedule))) => {
                    simbus_shared::trace::mark_at(&run_id, "controller", "main", started);
                    simbus_shared::trace::mark(&run_id, "controller", "prepared");
                    let mut c = control::sdk::Paper::new(control::controller::Controller::new(config, &schedule));
                    Ok(simbus_controller::bus::main(&mut c, Ok(options)))
                }
                // A DAVE-ML aircraft: its law, its trim held, or nothing to command.
                Ok(None) => match data_controller(&scenario) {
                    Ok(mut c) => Ok(simbus_controller::bus::main(c.as_mut(), Ok(options))),
                    Err(e) => {
                        let _ = ProcessStatus::Failed { reason: format!("controller-proc: {e:#}") }.write(status.as_deref());
                        Err(e)
                    }
                },
                Err(e) => {
                    let _ = ProcessStatus::Failed { reason: format!("controller-proc: {e:#}") }.write(status.as_deref());
                    Err(e)
                }
            }
        }
        Command::Design { scenario, out, json: print } => {
            let d = match &scenario {
                Some(path) => {
                    let p = sim::Prepared::load(path)?;
                    if p.pilot() == Pilot::Own {
                        anyhow::bail!("{}: this DAVE-ML aircraft flies under its own controller, on no gain schedule (the paper's fly one under [command])", path.display());
                    }
                    let s = &p.scenario;
                    let samples: Vec<(f64, f64, f64)> = sim::CommandProfile::new(s).samples(s.duration_s, ASSUMPTION3_SAMPLE_S).collect();
                    let a = &p.airframe;
                    let d = DesignFile::for_scenario(a.operating_points().as_ref(), s, a.weight_lb(s), a.models_sha256(), Some(&samples)).map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
                    d
                }
                None => DesignFile::for_x15(&sim::plant::model(DEFAULT_WEIGHT_LB, LimitSet::Paper)?, DEFAULT_WEIGHT_LB, LimitSet::Paper, None)?,
            };
            d.write(&out)?;
            if print {
                simbus_shared::tell!("{}", serde_json::to_string_pretty(&d)?);
            } else {
                simbus_shared::tell!("{} of {} points designed in {:.2} s; written to {}", d.points.len(), d.schedule.points.len(), d.design_time_s, out.display());
                for e in &d.excluded {
                    simbus_shared::tell!("  excluded V {:.0} ft/s, h {:.0} ft: {}", e.velocity_fps, e.altitude_ft, e.reason);
                }
                if let Some(a) = &d.assumption3 {
                    simbus_shared::tell!(
                        "  Assumption 3 along the command: max ‖Ṗ‖ = {:.4} at t = {:.1} s, min eig Q = {:.4}, margin {:.4} ({})",
                        a.max_p_dot_norm,
                        a.at_s,
                        a.q0,
                        a.margin,
                        if a.holds { "holds" } else { "VIOLATED" }
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The paper's controller for a scenario, as its configuration and its schedule: the schedule
/// loaded (or designed), the command checked to stay inside it; None for a scenario whose
/// aircraft is a DAVE-ML model (it flies under the controller that commands nothing).
/// The controller of a DAVE-ML aircraft (`control::data_law::data_controller`: its law, its trim
/// held, or nothing), its trim solved as the launcher and the plant solve it (`sim::airframe`),
/// from the models of the run folder the scenario is in (the launcher's copies, which the plant
/// checked), else beside the scenario.
fn data_controller(scenario: &Path) -> Result<Box<dyn simbus_controller::Controller>> {
    let text = simbus_shared::scenario::Scenario::read(scenario)?;
    let p = sim::Prepared::parse_in(&text, scenario, models_of(scenario))?;
    let sim::airframe::Airframe::Data(d) = &p.airframe else { anyhow::bail!("{}: not a DAVE-ML aircraft", scenario.display()) };
    let law = d.law.clone().zip(p.scenario.controller.daveml.as_ref());
    control::data_law::data_controller(law, d.trim.as_ref().map(|(_, c)| c), &d.first_observation(&p.scenario)).map_err(|e| anyhow::anyhow!("{}: {e}", scenario.display()))
}

fn paper(
    scenario: &Path,
    variant: Option<Variant>,
    schedule: Option<&Path>,
    [scenario_sha256, schedule_sha256]: [Option<&str>; 2],
) -> Result<Option<(control::controller::ControllerConfig, control::schedule::Schedule)>> {
    let text = simbus_shared::scenario::Scenario::read(scenario)?;
    simbus_shared::files::check_sha256(scenario, &text, scenario_sha256).map_err(anyhow::Error::msg)?;
    let p = sim::Prepared::parse_in(&text, scenario, models_of(scenario))?;
    if p.pilot() == Pilot::Own {
        if let Some(v) = variant {
            anyhow::bail!("--controller {}: the scenario's DAVE-ML aircraft flies under its own controller", v.name());
        }
        return Ok(None);
    }
    let schedule = match schedule {
        Some(path) => {
            let text = DesignFile::read_text(path)?;
            simbus_shared::files::check_sha256(path, &text, schedule_sha256).map_err(anyhow::Error::msg)?;
            let models = p.airframe.models_sha256();
            let aircraft = models.as_deref().map(|m| control::design_file::DataAircraft { models_sha256: m, weight_lb: p.airframe.weight_lb(&p.scenario) });
            DesignFile::parse(&text, path)?.schedule_for(path, &p.scenario, aircraft)?
        }
        None => {
            let a = &p.airframe;
            DesignFile::for_scenario(a.operating_points().as_ref(), &p.scenario, a.weight_lb(&p.scenario), a.models_sha256(), None)
                .map_err(|e| anyhow::anyhow!("{}: {e:#}", scenario.display()))?
                .schedule
        }
    };
    let s = &p.scenario;
    check_coverage(&schedule, sim::CommandProfile::new(s).samples(s.duration_s, COVERAGE_STEP_S), &p.path)?;
    Ok(Some((control::scenario::controller_config(s, variant, &p.airframe.surface_limits(s)?), schedule)))
}

/// Where a scenario's DAVE-ML files are: the launcher's copies in the run folder the scenario is
/// in (which the plant checked), else beside it.
fn models_of(scenario: &Path) -> sim::airframe::ModelFiles<'_> {
    let folder = scenario.parent().unwrap_or(Path::new("."));
    if folder.join(simbus_shared::run_folder::AERO_MODEL).is_file() {
        sim::airframe::ModelFiles::Copied(folder)
    } else {
        sim::airframe::ModelFiles::beside(scenario)
    }
}
