//! The loop: tick after tick of a [`Plant`], the controller reached through a [`ControlLink`],
//! each row handed to a [`Sink`], the run's account kept for `summary.json`.

use crate::airframe::{Airframe, ModelFiles};
use crate::plant::Plant;
use crate::sink::Sink;
use anyhow::{Context, Result};
use flight::actuators::Controls;
use flight::X15;
use simbus_controller::Channel;
use simbus_shared::scenario::{Loss, Scenario};
use simbus_shared::status::RunExit;
use simbus_shared::summary::{AngleMaxima, BusAccount, FaultRecord, RateMaxima, RunEnd, RunMode, Summary, TrackingErrors};
use simbus_shared::trajectory::outcome::Outcome;
use simbus_shared::trajectory::{ControlSample, PlantSample, RunStats, SummaryTelemetry, Telemetry};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the plant hands the controller at a tick.
pub struct TickInput {
    pub tick: u64,
    pub t_s: f64,
    pub dt_s: f64,
    /// What the controller observes: the measured α β p q r V h (after sensor faults), the
    /// attitude, the air data and the command with its rates.
    pub observation: simbus_controller::Observation,
    /// The run ends after this tick.
    pub last: bool,
    pub plant: PlantSample,
}

/// What comes back.
pub struct TickOutput {
    pub controls: Controls,
    pub sample: ControlSample,
}

impl TickOutput {
    /// A controller's answer as the plant flies it (channels: the direct surfaces converted) and
    /// records it.
    pub fn of(command: &simbus_controller::Command, telemetry: Telemetry) -> Self {
        let [aileron_rad, elevator_rad, rudder_rad] = command.surfaces.channels_rad();
        let controls = Controls { elevator_rad, aileron_rad, rudder_rad, throttle: command.throttle, speed_brake: command.speed_brake };
        Self { controls, sample: ControlSample::of(command, telemetry) }
    }
}

/// The summary's part that only the link knows.
pub struct LinkAccount {
    /// The controller that flew, by its declared name (on the bus the last to answer; None when
    /// none did).
    pub controller: Option<String>,
    pub controller_restarts: u64,
    pub monitor_dropped: u64,
    pub bus: Option<BusAccount>,
}

/// How the plant reaches its controller: a function call in one process, or the bus.
pub trait ControlLink {
    fn exchange(&mut self, input: &TickInput) -> Result<TickOutput>;
    /// The run is over after `ticks` ticks (0 to ticks − 1) with `outcome`: tell the peers.
    fn finish(&mut self, _ticks: u64, _outcome: Outcome) -> Result<()> {
        Ok(())
    }
    /// What the link adds to the summary (the controller, restarts, drops, waits).
    fn account(&self) -> LinkAccount;
    /// The telemetry a controller declared under `layout`, if the link has seen that declaration.
    fn telemetry(&self, layout: u32) -> Option<Vec<Channel>>;
    /// Why the link refused a controller's declaration, if it did.
    fn refused_declaration(&self) -> Option<String> {
        None
    }
    fn mode(&self) -> RunMode;
}

/// A scenario made ready to fly: read, validated, its aircraft built.
pub struct Prepared {
    pub path: PathBuf,
    pub scenario: Scenario,
    pub airframe: Airframe,
    /// The SHA-256 of the file's text, when it was read from one (`summary.json` records it).
    pub sha256: Option<String>,
}

impl Prepared {
    /// Loads and checks a scenario; nothing is written.
    pub fn load(path: &Path) -> Result<Self> {
        Self::parse(&Scenario::read(path)?, path)
    }

    /// A scenario file's text (read once, so that what is checked is what is flown and
    /// copied), named by `path` in errors; a DAVE-ML aircraft's files are found beside it.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        Self::parse_in(text, path, ModelFiles::beside(path))
    }

    /// [`Prepared::parse`], a DAVE-ML aircraft's files found where `models` says (a run
    /// folder's copies, for a process of the run).
    pub fn parse_in(text: &str, path: &Path, models: ModelFiles) -> Result<Self> {
        let scenario = Scenario::parse(text, path)?;
        let airframe = Airframe::of(&scenario, path, models)?;
        Ok(Self { path: path.into(), scenario, airframe, sha256: Some(simbus_shared::files::sha256_hex(text.as_bytes())) })
    }

    /// A scenario already parsed, named by `path` in errors.
    pub fn of(scenario: Scenario, path: &Path) -> Result<Self> {
        let airframe = Airframe::of(&scenario, path, ModelFiles::beside(path))?;
        Ok(Self { path: path.into(), scenario, airframe, sha256: None })
    }

    /// The X-15 the scenario flies, for what only the X-15 has.
    pub fn x15(&self) -> Result<&X15> {
        self.airframe.x15()
    }

    /// Who flies it ([`crate::airframe::Pilot`]).
    pub fn pilot(&self) -> crate::airframe::Pilot {
        self.airframe.pilot(&self.scenario)
    }
}

/// How a flight ended, before the summary is made of it.
struct End {
    /// Rows handed to the sink (ticks 0 to rows − 1): none when the first exchange failed.
    rows: u64,
    loss: Option<(f64, Loss)>,
    aborted: Option<String>,
    /// Which process ended the run and why, when it was not the flight itself.
    ended: Option<RunEnd>,
}

impl End {
    /// The run stops here for `e`: an [`Ending`] says how; any other error aborts it.
    fn stop(&mut self, e: &anyhow::Error) {
        self.loss = None;
        self.aborted = Some(format!("{e:#}"));
        self.ended = e.downcast_ref::<Ending>().map(|x| RunEnd { exit: x.exit, process: x.process.into(), reason: x.reason.clone() });
    }
}

/// A failure that says how the run ends and whose it is, for a link or a sink to return (as
/// an `anyhow` error) when the run cannot go on: a peer of another protocol, a controller's
/// own failure, a full disk. The run stops at once, with a summary that says so; any other
/// error of a link aborts the run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{reason}")]
pub struct Ending {
    pub exit: RunExit,
    /// "plant", "controller", "monitor" or "launcher".
    pub process: &'static str,
    pub reason: String,
}

impl Ending {
    pub fn new(exit: RunExit, process: &'static str, reason: impl Into<String>) -> Self {
        Self { exit, process, reason: reason.into() }
    }
}

/// Flies a prepared scenario through a link, every row into `sink`; returns the summary (the
/// caller writes it where it belongs).
pub fn fly(p: &Prepared, link: &mut dyn ControlLink, sink: &mut dyn Sink) -> Result<Summary> {
    let scenario = &p.scenario;
    let mut plant = match &p.airframe {
        Airframe::X15(model) => Plant::start(model, scenario, &p.path)?,
        // Under the paper's controller a data vehicle is held to the whole of `[divergence]`
        // (its bounds and the command's tracking); under its own, to the altitude bound only.
        Airframe::Data(d) => {
            let bounds = if p.pilot() == crate::airframe::Pilot::Paper { scenario.divergence } else { scenario.divergence.altitude_only() };
            Plant::at(&d.vehicle, d.state(), scenario).bounded_by(bounds)
        }
    };
    let dt = scenario.dt_s;
    let last_tick = scenario.ticks() - 1;
    let rms_from = rms_from_s(scenario);
    let started = Instant::now();
    let mut stats = RunStats::default();
    let mut names = SummaryTelemetry::default();
    let mut end = End { rows: 0, loss: None, aborted: None, ended: None };
    for k in 0..=last_tick {
        let tick = plant.observe(k);
        if let Some(l) = tick.loss.clone() {
            end.loss = Some((tick.t_s, l));
        }
        let last = end.loss.is_some() || k == last_tick;
        let input = TickInput { tick: k, t_s: tick.t_s, dt_s: dt, observation: tick.observation, last, plant: tick.sample };
        let output = match link.exchange(&input) {
            Ok(o) => o,
            Err(e) => {
                end.stop(&e);
                break;
            }
        };
        // A command of NaN or infinity is the controller's failure, not the aircraft's loss.
        let c = &output.controls;
        if let Some((what, v)) =
            [("aileron", c.aileron_rad), ("elevator", c.elevator_rad), ("rudder", c.rudder_rad), ("throttle", c.throttle), ("speed brake", c.speed_brake)].into_iter().find(|(_, v)| !v.is_finite())
        {
            end.stop(&Ending::new(RunExit::ProcessFailed, "controller", format!("it commanded {what} = {v} at tick {k}: a command must be finite")).into());
            break;
        }
        let layout = output.sample.telemetry.layout;
        if layout != names.layout {
            if let Some(declared) = link.telemetry(layout) {
                names = SummaryTelemetry::of(&declared);
                if k == 0 {
                    if let Err(e) = sink.declare(&declared) {
                        end.stop(&sink_failed(e, link.mode()));
                        break;
                    }
                }
            }
        }
        if k == 0 && names.layout != layout {
            // Nothing has flown: the controller's declaration is what was wrong.
            let why = link.refused_declaration().map_or(String::new(), |r| format!(": its declaration was refused: {r}"));
            end.stop(&Ending::new(RunExit::Refused, "controller", format!("the controller's telemetry of tick 0 (layout {layout:#x}) was never declared{why}")).into());
            break;
        }
        if let Err(e) = sink.row(&tick.sample, &output.sample) {
            end.stop(&sink_failed(e, link.mode()));
            break;
        }
        stats.observe(&tick.sample, &output.sample, &names, rms_from);
        end.rows = k + 1;
        if last {
            break;
        }
        match plant.advance(&tick, output.controls) {
            Ok(()) => {}
            Err(crate::plant::Halt::Lost(loss)) => {
                end.loss = Some((tick.t_s + dt, loss));
                break;
            }
            Err(crate::plant::Halt::ModelFailed(why)) => {
                end.stop(&Ending::new(RunExit::ProcessFailed, "plant", format!("at {:.3} s: {why}", tick.t_s)).into());
                break;
            }
        }
    }
    let outcome = match (&end.aborted, &end.loss) {
        (Some(_), _) => Outcome::Aborted,
        (None, Some(_)) => Outcome::Diverged,
        (None, None) => Outcome::Completed,
    };
    link.finish(end.rows, outcome)?;
    if let Err(e) = sink.finish() {
        if end.ended.is_none() {
            end.stop(&sink_failed(e, link.mode()));
        }
    }
    let counted = (plant.injector.dropped_commands, plant.injector.delayed_commands);
    Ok(summary(p, link.account(), link.mode(), counted, &stats, end, rms_from, started.elapsed().as_secs_f64()))
}

/// Where the summary's RMS tracking errors start: the first fault's start, or 0 without one.
fn rms_from_s(scenario: &Scenario) -> f64 {
    let from = scenario.faults.iter().map(|f| f.window().0).fold(f64::INFINITY, f64::min);
    if from.is_finite() {
        from
    } else {
        0.0
    }
}

/// The summary of a run that ended before its first tick, in the terms of a flown one (no
/// ticks, nothing counted, `end` saying how and `aborted` in the launcher's `message`): what the
/// launcher writes when a process refused the run at its start before the plant wrote its own.
pub fn unflown_summary(p: &Prepared, mode: RunMode, ended: RunEnd, message: &str, wall_s: f64) -> Summary {
    let account = LinkAccount { controller: None, controller_restarts: 0, monitor_dropped: 0, bus: None };
    let end = End { rows: 0, loss: None, aborted: Some(message.to_string()), ended: Some(ended) };
    summary(p, account, mode, (0, 0), &RunStats::default(), end, rms_from_s(&p.scenario), wall_s)
}

/// The summary of a run whose plant died before it wrote one (killed outright): what its
/// recording holds, read back from `trajectory` (its rows to the first that is not whole: a
/// row being written when the plant died), with `ended` saying who ended it and why. Its
/// ticks are the rows recorded — the ticks known to have flown — and its statistics theirs.
pub fn summary_of_recording(p: &Prepared, mode: RunMode, ended: RunEnd, message: &str, trajectory: &Path, wall_s: f64) -> Summary {
    let mut stats = RunStats::default();
    let (mut rows, mut last_tick) = (0, None);
    let rms_from = rms_from_s(&p.scenario);
    if let Ok(text) = std::fs::read_to_string(trajectory) {
        let mut lines = text.lines();
        if let Some(Ok(columns)) = lines.next().map(simbus_shared::trajectory::telemetry_columns) {
            let at = |name: &str| columns.iter().position(|c| c == name);
            let names = SummaryTelemetry { layout: 1, theta_norm: at("theta_norm"), e_alpha_deg: at("e_alpha_deg"), saturated: at("saturated") };
            // Rows are whole when a newline ends them: the last, unended, may be cut short.
            let whole = text.matches('\n').count().saturating_sub(1);
            for line in lines.take(whole) {
                let Ok((ps, cs)) = simbus_shared::trajectory::read_csv_line(line, columns.len(), 1) else { break };
                stats.observe(&ps, &cs, &names, rms_from);
                rows += 1;
                last_tick = last_tick.max(Some(ps.tick));
            }
        }
    }
    let account = LinkAccount { controller: None, controller_restarts: 0, monitor_dropped: 0, bus: None };
    // The ticks flown reach the last one recorded: a rejoined monitor's gap is ticks flown that
    // the recording lacks, not ticks that never flew.
    let ticks = last_tick.map_or(rows, |t| t + 1).max(rows);
    let end = End { rows: ticks, loss: None, aborted: Some(message.to_string()), ended: Some(ended) };
    summary(p, account, mode, (0, 0), &stats, end, rms_from, wall_s)
}

#[allow(clippy::too_many_arguments)]
fn summary(p: &Prepared, account: LinkAccount, mode: RunMode, (dropped, delayed): (u64, u64), stats: &RunStats, end: End, rms_from: f64, wall_s: f64) -> Summary {
    let scenario = &p.scenario;
    let (h_ft, v_fps, alpha_deg) = stats.rms();
    Summary {
        scenario: scenario.name.clone(),
        scenario_file: p.path.display().to_string(),
        scenario_sha256: p.sha256.clone(),
        schedule_sha256: None,
        controller: account.controller,
        mode,
        dt_s: scenario.dt_s,
        ticks: end.rows,
        sim_time_s: end.rows.saturating_sub(1) as f64 * scenario.dt_s,
        wall_time_s: wall_s,
        completed: end.loss.is_none() && end.aborted.is_none(),
        diverged: end.loss.is_some(),
        diverged_at_s: end.loss.as_ref().map(|(t, _)| *t),
        divergence_reason: end.loss.as_ref().map(|(_, l)| l.describe()),
        divergence: end.loss.map(|(_, l)| l),
        aborted: end.aborted.map(|r| format!("aborted: {r}")),
        controller_restarts: account.controller_restarts,
        monitor_dropped: account.monitor_dropped,
        max_abs_deg: AngleMaxima { alpha: stats.max_abs_alpha_deg, beta: stats.max_abs_beta_deg },
        max_abs_dps: RateMaxima { p: stats.max_abs_p_dps, q: stats.max_abs_q_dps, r: stats.max_abs_r_dps },
        rms_error_after_fault: TrackingErrors { h_ft, v_fps, alpha_deg, from_s: rms_from },
        theta_norm_max: stats.theta_norm_max,
        saturated_ticks: stats.saturated_ticks,
        faults: scenario.faults.iter().enumerate().map(|(index, f)| FaultRecord { index, fault: f.clone(), description: f.describe() }).collect(),
        turbulence: scenario.turbulence.clone(),
        gusts: scenario.gusts.clone(),
        commands_dropped: dropped,
        commands_delayed: delayed,
        bus: account.bus,
        recording: None,
        end: end.ended,
    }
}

/// A sink that cannot write (a full disk, a folder removed) ends the run as a failure of the
/// process that writes it, with its own reason.
fn sink_failed(e: anyhow::Error, mode: RunMode) -> anyhow::Error {
    let process = if mode == RunMode::Bus { "plant" } else { "launcher" };
    Ending::new(RunExit::ProcessFailed, process, format!("writing the trajectory: {e:#}")).into()
}

/// Writes `summary.json` into `out`.
pub fn write_summary(out: &Path, s: &Summary) -> Result<()> {
    let path = out.join("summary.json");
    simbus_shared::files::write_json(&path, s).with_context(|| format!("writing {}", path.display()))
}
