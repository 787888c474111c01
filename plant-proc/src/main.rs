//! `plant-proc`: the X-15 plant. On the bus it owns simulation time (`run`: [`sim::fly`] over
//! the bus link); as a tool it trims, linearizes and maps the envelope of the flight model.

mod bus;
mod report;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use flight::mass::DEFAULT_WEIGHT_LB;
use flight::trim::{EngineTrim, TrimRequest};
use flight::X15;
use simbus_shared::scenario::{LimitSet, MonitorMode};
use simbus_shared::status::{ProcessStatus, RunExit};

#[derive(Parser)]
#[command(name = "plant-proc", version, about = "The X-15 plant: owner of simulation time on the bus; trim, linearize, envelope")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Engine {
    /// Lit, 50–100 % throttle (quasi-steady at the nearest bound when V̇ = 0 is impossible).
    Lit,
    /// Shut down (gliding, V̇ free).
    Off,
}

#[derive(clap::Args)]
struct Condition {
    /// True airspeed, ft/s.
    #[arg(long, allow_negative_numbers = true)]
    velocity_fps: f64,
    /// Geometric altitude, ft.
    #[arg(long, allow_negative_numbers = true)]
    altitude_ft: f64,
    /// Flight-path angle, degrees (positive climbing).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    gamma_deg: f64,
    #[command(flatten)]
    aircraft: AircraftArgs,
}

#[derive(clap::Args)]
struct AircraftArgs {
    /// Gross weight, lb (constant; inertia from NASA TN D-2532 fig. 3).
    #[arg(long, default_value_t = DEFAULT_WEIGHT_LB, allow_negative_numbers = true)]
    weight_lb: f64,
    /// Engine state in trim.
    #[arg(long, value_enum, default_value_t = Engine::Lit)]
    engine: Engine,
    /// Surface limits.
    #[arg(long, value_enum, default_value_t = LimitSet::Paper)]
    limits: LimitSet,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MonitorArg {
    Record,
    Live,
    None,
}

#[derive(Subcommand)]
enum Command {
    /// Own simulation time of a run on the bus: fly the scenario, one tick at a time, in
    /// lock-step with the run's controller (and within a recording monitor's window); writes
    /// summary.json into --out. (`simbus run --in-process` flies plant and controller in one
    /// process.)
    Run {
        /// The scenario file (TOML).
        scenario: std::path::PathBuf,
        /// The run's id on the bus (its isolated iceoryx2 domain).
        #[arg(long)]
        run_id: String,
        /// Longest the plant holds simulation time waiting for a controller, s (overrides the
        /// scenario's bus.max_wait_s).
        #[arg(long, value_parser = simbus_shared::args::seconds, allow_hyphen_values = true)]
        controller_wait_s: Option<f64>,
        /// How the plant treats the monitor: record (stay within its window, so every tick is
        /// recorded), live (never wait for it) or none (run without one). Default: the scenario's
        /// bus.monitor, record unless it says otherwise.
        #[arg(long, value_enum)]
        monitor: Option<MonitorArg>,
        /// Pace simulation time against the wall clock (1 = real time); default: as fast as possible.
        #[arg(long, value_parser = simbus_shared::args::pace, allow_hyphen_values = true)]
        pace: Option<f64>,
        /// Output folder.
        #[arg(long)]
        out: std::path::PathBuf,
        /// Where to keep this process's status for its launcher (a refusal's reason).
        #[arg(long)]
        status: Option<std::path::PathBuf>,
        /// The launcher's tag (hex): only a controller that declares it may answer under the
        /// running epoch, so that one started by hand never stands in for the launcher's.
        #[arg(long, value_parser = simbus_shared::args::tag, env = "SIMBUS_CONTROLLER_TAG", hide_env_values = true)]
        controller_tag: Option<u64>,
        /// The scenario's SHA-256 as the launcher checked it: a file that differs is refused.
        #[arg(long)]
        scenario_sha256: Option<String>,
        /// A DAVE-ML aircraft's files are the copies in this run folder (aircraft_aero.dml,
        /// aircraft_inertia.dml), not at the scenario's paths.
        #[arg(long, value_name = "DIR")]
        models: Option<std::path::PathBuf>,
        /// The model copies' SHA-256 as the launcher wrote them (aero, inertia, comma-separated):
        /// a copy that differs is refused.
        #[arg(long, requires = "models")]
        models_sha256: Option<String>,
    },
    /// Trim wings-level at (V, h, γ): α, pitch, elevator, throttle.
    Trim(Condition),
    /// Trim, then linearize x_p = [α β p q r] with inputs [δa δe δr]: A, B, eigenvalues, modes.
    Linearize(Condition),
    /// Trim every point of a (V, h) grid and say which trim and why the others do not.
    Envelope {
        /// Speeds, ft/s: start:stop:step.
        #[arg(long, default_value = "2000:7000:500")]
        velocity_fps: String,
        /// Altitudes, ft: start:stop:step.
        #[arg(long, default_value = "40000:120000:10000")]
        altitude_ft: String,
        #[command(flatten)]
        aircraft: AircraftArgs,
    },
}

impl AircraftArgs {
    fn model(&self) -> Result<X15> {
        sim::plant::model(self.weight_lb, self.limits)
    }

    fn engine(&self) -> EngineTrim {
        match self.engine {
            Engine::Lit => EngineTrim::Lit,
            Engine::Off => EngineTrim::Off,
        }
    }
}

impl Condition {
    fn request(&self) -> TrimRequest {
        TrimRequest { velocity_fps: self.velocity_fps, altitude_ft: self.altitude_ft, flight_path_rad: self.gamma_deg.to_radians(), engine: self.aircraft.engine() }
    }
}

/// Parses `start:stop:step` into the inclusive list of values.
fn parse_range(field: &str, text: &str) -> Result<Vec<f64>> {
    let parts: Vec<f64> = text.split(':').map(|p| p.trim().parse::<f64>()).collect::<Result<_, _>>().with_context(|| format!("--{field}: expected start:stop:step in numbers, got {text:?}"))?;
    let [start, stop, step] = parts[..] else {
        anyhow::bail!("--{field}: expected start:stop:step, got {text:?}");
    };
    if !(step > 0.0 && stop >= start && start.is_finite() && stop.is_finite()) || (stop - start) / step > 10_000.0 {
        anyhow::bail!("--{field}: need finite start ≤ stop and 0 < step with at most 10,000 points, got {text:?}");
    }
    let n = ((stop - start) / step + 1e-9).floor() as usize;
    Ok((0..=n).map(|i| start + i as f64 * step).collect())
}

fn main() -> std::process::ExitCode {
    let started = simbus_shared::trace::now_ns();
    simbus_shared::status::die_with_launcher();
    let cli = Cli::parse();
    let status = match &cli.command {
        Command::Run { status, run_id, .. } => {
            simbus_shared::trace::mark_at(run_id, "plant", "main", started);
            status.clone()
        }
        _ => None,
    };
    let _ = ProcessStatus::Starting.write(status.as_deref());
    match run(cli) {
        Ok(how) => {
            // Its last status (which gives up its disk reserve): how the run it flew ended.
            let _ = ProcessStatus::Finished { how: how.name().into() }.write(status.as_deref());
            std::process::ExitCode::from(how.code())
        }
        Err((how, e)) => {
            let _ = ProcessStatus::Failed { reason: format!("plant-proc: {e:#}") }.write(status.as_deref());
            simbus_shared::say!("plant-proc: error: {e:#}");
            std::process::ExitCode::from(how.code())
        }
    }
}

/// An error and the exit it means: a refusal before anything flew, or a failure after.
type Failure = (RunExit, anyhow::Error);

fn refused(e: anyhow::Error) -> Failure {
    (RunExit::Refused, e)
}

fn failed(e: anyhow::Error) -> Failure {
    (RunExit::ProcessFailed, e)
}

/// Flies a scenario on the bus; the exit code says how the run ended (docs/running.md).
#[allow(clippy::too_many_arguments)]
fn fly_on_bus(
    scenario: &std::path::Path,
    run_id: &str,
    controller_wait_s: Option<f64>,
    monitor: Option<MonitorArg>,
    pace: Option<f64>,
    out: &std::path::Path,
    tag: Option<u64>,
    sha256: Option<&str>,
    models: Option<(&std::path::Path, Option<&str>)>,
    status: Option<&std::path::Path>,
) -> Result<RunExit, Failure> {
    let monitor = monitor.map(|m| match m {
        MonitorArg::Record => Some(MonitorMode::Record),
        MonitorArg::Live => Some(MonitorMode::Live),
        MonitorArg::None => None,
    });
    // A run id the bus cannot take is a bad argument, refused before anything (exit 2).
    simbus_shared::bus::check_run_id(run_id).map_err(|e| refused(anyhow::anyhow!("--run-id: {e}")))?;
    let text = simbus_shared::scenario::Scenario::read(scenario).map_err(|e| refused(e.into()))?;
    simbus_shared::files::check_sha256(scenario, &text, sha256).map_err(|e| refused(anyhow::anyhow!(e)))?;
    let prepared = match models {
        Some((dir, _)) => sim::Prepared::parse_in(&text, scenario, sim::airframe::ModelFiles::Copied(dir)),
        None => sim::Prepared::parse(&text, scenario),
    }
    .map_err(refused)?;
    // The model files the launcher checked and copied, or none: an edit since is refused.
    if let (Some((dir, Some(expected))), sim::airframe::Airframe::Data(d)) = (models, &prepared.airframe) {
        let got = sim::airframe::models_sha256(&d.texts);
        if got != expected {
            return Err(refused(anyhow::anyhow!(
                "{}: the run's model copies changed since the run began (SHA-256 {got} is not the launcher's {expected}): the run flies the files the launcher checked",
                dir.display()
            )));
        }
    }
    simbus_shared::trace::mark(run_id, "plant", "loaded");
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display())).map_err(refused)?;
    simbus_shared::run_folder::check_owner(out, run_id).map_err(|e| refused(e.into()))?;
    let summary_file = out.join("summary.json");
    if summary_file.exists() {
        return Err(refused(anyhow::anyhow!("{}: exists; not writing over another run's summary (choose another --out)", summary_file.display())));
    }
    let summary = bus::run_on_bus(&prepared, run_id, controller_wait_s, pace, monitor, tag, status).map_err(failed)?;
    simbus_shared::trace::mark(run_id, "plant", "flown");
    if sim::fly::write_summary(out, &summary).is_err() {
        // A full disk: the room kept for last words takes the summary.
        simbus_shared::status::release_reserve();
        sim::fly::write_summary(out, &summary).map_err(failed)?;
    }
    simbus_shared::tell!("{}", serde_json::to_string_pretty(&summary).map_err(|e| failed(e.into()))?);
    Ok(RunExit::of(&summary))
}

fn run(cli: Cli) -> Result<RunExit, Failure> {
    let done = match cli.command {
        Command::Run { scenario, run_id, controller_wait_s, monitor, pace, out, status, controller_tag, scenario_sha256, models, models_sha256 } => {
            let models = models.as_deref().map(|m| (m, models_sha256.as_deref()));
            return fly_on_bus(&scenario, &run_id, controller_wait_s, monitor, pace, &out, controller_tag, scenario_sha256.as_deref(), models, status.as_deref());
        }
        Command::Trim(c) => trim(&c),
        Command::Linearize(c) => linearize(&c),
        Command::Envelope { velocity_fps, altitude_ft, aircraft } => envelope(&velocity_fps, &altitude_ft, &aircraft),
    };
    done.map(|()| RunExit::Completed).map_err(refused)
}

fn trim(c: &Condition) -> Result<()> {
    let model = c.aircraft.model()?;
    let t = flight::trim::trim(&model, &c.request())?;
    report::trim(&t, c.aircraft.json)
}

fn linearize(c: &Condition) -> Result<()> {
    let model = c.aircraft.model()?;
    let t = flight::trim::trim(&model, &c.request())?;
    let lin = flight::linearize::linearize(&model, &t);
    report::linearization(&t, &lin, c.aircraft.json)
}

/// Most trims one envelope asks for.
const MAX_ENVELOPE_POINTS: usize = 100_000;

fn envelope(velocity_fps: &str, altitude_ft: &str, aircraft: &AircraftArgs) -> Result<()> {
    let model = aircraft.model()?;
    let speeds = parse_range("velocity-fps", velocity_fps)?;
    let altitudes = parse_range("altitude-ft", altitude_ft)?;
    if speeds.len() * altitudes.len() > MAX_ENVELOPE_POINTS {
        anyhow::bail!("--velocity-fps {velocity_fps} × --altitude-ft {altitude_ft}: {} × {} = {} trims, at most {MAX_ENVELOPE_POINTS}", speeds.len(), altitudes.len(), speeds.len() * altitudes.len());
    }
    let mut rows = Vec::new();
    for &h in &altitudes {
        for &v in &speeds {
            let req = TrimRequest { velocity_fps: v, altitude_ft: h, flight_path_rad: 0.0, engine: aircraft.engine() };
            rows.push((req, flight::trim::trim(&model, &req)));
        }
    }
    report::envelope(&rows, aircraft.json)
}
