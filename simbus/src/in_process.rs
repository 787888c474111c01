//! A controller called from the loop, in this one process: the same [`sim::fly`] the plant
//! process runs, with a function call where the bus would be.

use crate::design;
use anyhow::{anyhow, bail, Result};
use control::schedule::Schedule;
use control::sdk::Paper;
use sim::fly::{ControlLink, Ending, LinkAccount, Prepared, TickInput, TickOutput};
use sim::sink::Sink;
use simbus_controller::{Channel, Controller};
use simbus_shared::scenario::Variant;
use simbus_shared::status::RunExit;
use simbus_shared::summary::{RunMode, Summary};
use simbus_shared::trajectory::Telemetry;
use std::sync::atomic::{AtomicBool, Ordering};

/// A controller of the open interface as a [`ControlLink`]: called, not reached through the
/// bus, with the same conversions of its answer the plant process makes.
pub struct InProcess<'c> {
    controller: &'c mut dyn Controller,
    /// Raised by Ctrl-C or SIGTERM: the run stops at the next tick, its summary written.
    stop: Option<&'c AtomicBool>,
    name: String,
    telemetry: Vec<Channel>,
    layout: u32,
    values: Vec<f64>,
}

impl<'c> InProcess<'c> {
    pub fn new(controller: &'c mut dyn Controller) -> Result<Self> {
        let (name, telemetry) = (controller.name(), controller.telemetry());
        simbus_controller::check_controller_name(&name).map_err(|e| anyhow!("{e}"))?;
        simbus_controller::check_telemetry(&telemetry).map_err(|e| anyhow!("{name}: {e}"))?;
        let layout = simbus_controller::layout_of(&telemetry);
        let values = vec![f64::NAN; telemetry.len()];
        Ok(Self { controller, stop: None, name, telemetry, layout, values })
    }

    /// The run stops at the first tick after `stop` is raised (exit 130, as a trio's).
    pub fn stopped_by(self, stop: &'c AtomicBool) -> Self {
        Self { stop: Some(stop), ..self }
    }
}

impl ControlLink for InProcess<'_> {
    fn exchange(&mut self, i: &TickInput) -> Result<TickOutput> {
        if self.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return Err(Ending::new(RunExit::Interrupted, "launcher", format!("interrupted (Ctrl-C or SIGTERM) at tick {}", i.tick)).into());
        }
        self.values.fill(f64::NAN);
        let command = self.controller.step(&i.observation, &mut self.values);
        Ok(TickOutput::of(&command, Telemetry::new(self.layout, &self.values)))
    }

    fn account(&self) -> LinkAccount {
        LinkAccount { controller: Some(self.name.clone()), controller_restarts: 0, monitor_dropped: 0, bus: None }
    }

    fn telemetry(&self, layout: u32) -> Option<Vec<Channel>> {
        (layout == self.layout).then(|| self.telemetry.clone())
    }

    fn mode(&self) -> RunMode {
        RunMode::InProcess
    }
}

/// Process faults need the processes: a scenario with one cannot fly here.
pub fn refuse_process_faults(p: &Prepared) -> Result<()> {
    if let Some((i, f)) = p.scenario.faults.iter().enumerate().find(|(_, f)| f.is_process()) {
        bail!("{}: fault[{i}] ({}) is a process fault: it needs the three processes (run without --in-process)", p.path.display(), f.describe());
    }
    Ok(())
}

/// Flies a prepared DAVE-ML vehicle under its own controller (`control::data_law::data_controller`:
/// its law as data, its trim held, or nothing moved: the check cases), every row into `sink`.
pub fn fly_uncommanded(p: &Prepared, sink: &mut dyn Sink, stop: &AtomicBool) -> Result<Summary> {
    // A data vehicle flies its law, else holds its trim, else has nothing to move.
    if let sim::airframe::Airframe::Data(d) = &p.airframe {
        let law = d.law.clone().zip(p.scenario.controller.daveml.as_ref());
        let mut c = control::data_law::data_controller(law, d.trim.as_ref().map(|(_, c)| c), &d.first_observation(&p.scenario)).map_err(|e| anyhow!("{}: {e}", p.path.display()))?;
        return sim::fly(p, &mut InProcess::new(c.as_mut())?.stopped_by(stop), sink);
    }
    sim::fly(p, &mut InProcess::new(&mut simbus_controller::nothing::Nothing)?.stopped_by(stop), sink)
}

/// Flies a prepared scenario with the paper's controller (`variant` overriding the scenario's)
/// on `schedule`, every row into `sink`.
pub fn fly(p: &Prepared, schedule: &Schedule, variant: Option<Variant>, sink: &mut dyn Sink, stop: &AtomicBool) -> Result<Summary> {
    refuse_process_faults(p)?;
    design::check_coverage(p, schedule)?;
    let limits = p.airframe.surface_limits(&p.scenario)?;
    let config = control::scenario::controller_config(&p.scenario, variant, &limits);
    let mut paper = Paper::new(control::controller::Controller::new(config, schedule));
    sim::fly(p, &mut InProcess::new(&mut paper)?.stopped_by(stop), sink)
}
