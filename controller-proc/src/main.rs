//! `controller-proc`: the paper's controller. Today: `design`, which builds the gain schedule
//! and writes it with every design input; behind the bus later (issue 4).

mod bus;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use control::schedule::{Grid, Schedule, Weights};
use flight::actuators::{ActuatorConfig, Limits};
use flight::mass::{MassModel, MassProperties, DEFAULT_WEIGHT_LB};
use flight::{X15Config, X15};
use nalgebra::{Complex, SMatrix};
use serde_json::{json, Value};
use simbus_shared::scenario::{LimitSet, Scenario};
use std::path::PathBuf;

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
        #[arg(long, default_value_t = 5.0)]
        plant_timeout_s: f64,
        /// The gain schedule from `controller-proc design --out FILE`, instead of designing it at
        /// start (0.08 s): a restarted controller then answers sooner. It must have been designed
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

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("controller-proc: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn matrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    Value::Array((0..R).map(|i| json!((0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())).collect())
}

fn eigen(e: &[Complex<f64>]) -> Value {
    json!(e.iter().map(|z| json!({"re": z.re, "im": z.im})).collect::<Vec<_>>())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run { run_id, scenario, controller, cold, takeover, plant_timeout_s, schedule, restarted, protocol_version } => {
            let sc = Scenario::load(&scenario)?;
            let model = control::scenario::plant_model(&sc)?;
            let schedule = match schedule {
                Some(path) => load_schedule(&path, &sc)?,
                None => Schedule::design(&model, Grid::default(), Weights::default()),
            };
            let config = control::scenario::controller_config(&sc, controller, &model.config.actuators.limits);
            let mut c = control::controller::Controller::new(config, &schedule);
            let faults = bus::ProcessFaults::of(&sc.faults, restarted);
            let how = bus::serve(&run_id, &mut c, cold, takeover, std::time::Duration::from_secs_f64(plant_timeout_s), protocol_version, &faults)?;
            eprintln!("controller-proc: {how}");
            Ok(())
        }
        Command::Design { scenario, out, json: print } => {
            let scenario = scenario.as_ref().map(|p| Scenario::load(p)).transpose()?;
            let (weight, limit_set) = scenario.as_ref().map_or((DEFAULT_WEIGHT_LB, LimitSet::Paper), |s| (s.aircraft.weight_lb, s.aircraft.limits));
            let limits = match limit_set {
                LimitSet::Paper => Limits::paper(),
                LimitSet::Aircraft => Limits::aircraft(),
            };
            let mass = MassProperties::x15_checked(weight)?;
            let config = X15Config { mass: MassModel::Constant(mass), actuators: ActuatorConfig { limits, ..ActuatorConfig::default() }, ..X15Config::default() };
            let model = X15::new(config);
            let started = std::time::Instant::now();
            let schedule = Schedule::design(&model, Grid::default(), Weights::default());
            let design_s = started.elapsed().as_secs_f64();
            let points: Vec<Value> = schedule
                .kept()
                .map(|p| {
                    let (q, r) = schedule.lqr_weights(p);
                    let t = &p.trim;
                    json!({
                        "velocity_fps": p.velocity_fps,
                        "altitude_ft": p.altitude_ft,
                        "trim": {
                            "alpha_deg": t.alpha_rad.to_degrees(), "theta_deg": t.pitch_rad.to_degrees(),
                            "elevator_deg": t.elevator_rad.to_degrees(), "throttle": t.throttle,
                            "mach": t.mach, "qbar_psf": t.qbar_psf, "steady": t.speed_hold.is_steady(), "vdot_fps2": t.vdot_fps2,
                        },
                        "x_star": p.x_star.as_slice(), "u_star": p.u_star.as_slice(),
                        "a": matrix(&p.a), "b": matrix(&p.b), "q": matrix(&q), "r": matrix(&r),
                        "input_scale": p.input_scale,
                        "k": matrix(&p.k), "a_m": matrix(&p.a_m), "p": matrix(&p.p),
                        "eig_a": eigen(&p.eig_a), "eig_a_m": eigen(&p.eig_a_m),
                        "care_residual": p.care_residual, "lyapunov_residual": p.lyapunov_residual,
                    })
                })
                .collect();
            let assumption3 = scenario.as_ref().map(|s| assumption3(s, &schedule));
            let table = json!({
                "generator": "controller-proc design",
                "design_inputs": {
                    "weight_lb": weight,
                    "limits": format!("{limit_set:?}").to_lowercase(),
                    "grid": {"velocities_fps": schedule.grid.velocities_fps, "altitudes_ft": schedule.grid.altitudes_ft},
                    "weights": {
                        "state_max_rad": schedule.weights.state_max, "input_max_rad": schedule.weights.input_max,
                        "lyapunov_q": schedule.weights.lyapunov_q, "max_pole_rad_s": schedule.weights.max_pole_rad_s,
                        "rule": "Bryson: Q = diag(1/x_max²), R = diag(ρ)·diag(1/u_max²), ρ ≥ 1 per channel caps the reference-model poles",
                    },
                    "trim": "wings level, γ = 0, engine lit (quasi-steady at 50 % where V̇ = 0 is impossible)",
                },
                "design_time_s": design_s,
                "points": points,
                "excluded": schedule.excluded.iter().map(|e| json!({"velocity_fps": e.velocity_fps, "altitude_ft": e.altitude_ft, "reason": e.reason})).collect::<Vec<_>>(),
                "assumption3": assumption3,
                // The whole schedule, exactly, for `controller-proc run --schedule`.
                "schedule": schedule,
            });
            let text = serde_json::to_string_pretty(&table)? + "\n";
            std::fs::write(&out, &text).with_context(|| format!("writing {}", out.display()))?;
            if print {
                print!("{text}");
            } else {
                println!("{} of {} points designed in {:.2} s; written to {}", schedule.kept().count(), schedule.points.len(), design_s, out.display());
                for e in &schedule.excluded {
                    println!("  excluded V {:.0} ft/s, h {:.0} ft: {}", e.velocity_fps, e.altitude_ft, e.reason);
                }
                if let Some(a) = &table["assumption3"].as_object() {
                    println!("  Assumption 3 along the command: max ‖Ṗ‖ = {:.4} at t = {:.1} s, min eig Q = {:.4}, margin {:.4} ({})",
                        a["max_p_dot_norm"].as_f64().unwrap_or(f64::NAN), a["at_s"].as_f64().unwrap_or(f64::NAN), a["q0"].as_f64().unwrap_or(f64::NAN),
                        a["margin"].as_f64().unwrap_or(f64::NAN), if a["holds"] == true { "holds" } else { "VIOLATED" });
                }
            }
            Ok(())
        }
    }
}

/// A schedule written by `controller-proc design`, checked against the scenario's aircraft.
fn load_schedule(path: &std::path::Path, sc: &Scenario) -> Result<Schedule> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading the schedule {}", path.display()))?;
    let table: Value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let inputs = &table["design_inputs"];
    let weight = inputs["weight_lb"].as_f64().ok_or_else(|| anyhow::anyhow!("{}: no design_inputs.weight_lb (not a `controller-proc design` file?)", path.display()))?;
    if weight != sc.aircraft.weight_lb {
        anyhow::bail!("{}: design_inputs.weight_lb = {weight}, but the scenario's aircraft weighs {} lb; design a schedule for it (controller-proc design --scenario …)", path.display(), sc.aircraft.weight_lb);
    }
    let limits = format!("{:?}", sc.aircraft.limits).to_lowercase();
    if inputs["limits"].as_str() != Some(limits.as_str()) {
        anyhow::bail!("{}: design_inputs.limits = {}, but the scenario's are {limits:?}", path.display(), inputs["limits"]);
    }
    let schedule = table.get("schedule").ok_or_else(|| anyhow::anyhow!("{}: no `schedule` (written by an older controller-proc design?)", path.display()))?;
    serde_json::from_value(schedule.clone()).with_context(|| format!("{}: schedule", path.display()))
}

/// Assumption 3 of the paper along the scenario's command: ‖Ṗ(t)‖₂ ≤ ε₃ < q₀ = min eig Q, with
/// Ṗ by finite differences of the interpolated P over the command sampled every 0.05 s.
fn assumption3(s: &Scenario, schedule: &Schedule) -> Value {
    let t: Vec<f64> = s.command.waypoints.iter().map(|w| w.t_s).collect();
    let v = flight::interp::Pchip::new(&t, &s.command.waypoints.iter().map(|w| w.velocity_fps).collect::<Vec<_>>());
    let h = flight::interp::Pchip::new(&t, &s.command.waypoints.iter().map(|w| w.altitude_ft).collect::<Vec<_>>());
    let dt = 0.05;
    let n = (s.duration_s / dt).floor() as usize;
    let p_at = |time: f64| schedule.interpolate(v.eval(time).0, h.eval(time).0).p;
    let (mut worst, mut at) = (0.0f64, 0.0);
    for k in 0..n {
        let time = k as f64 * dt;
        let dp = (p_at(time + dt) - p_at(time)) / dt;
        let norm = dp.symmetric_eigenvalues().iter().fold(0.0f64, |m, e| m.max(e.abs()));
        if norm > worst {
            (worst, at) = (norm, time);
        }
    }
    let q0 = schedule.weights.lyapunov().symmetric_eigenvalues().min();
    json!({"max_p_dot_norm": worst, "at_s": at, "q0": q0, "margin": q0 - worst, "holds": worst < q0, "sample_s": dt})
}
