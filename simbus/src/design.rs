//! The gain schedule of a run: designed once for the scenario's aircraft (or read from a file),
//! checked to cover the scenario's command.

use anyhow::Result;
use control::design_file::{self, DesignFile, ASSUMPTION3_SAMPLE_S, COVERAGE_STEP_S};
use control::schedule::Schedule;
use sim::fly::Prepared;
use sim::CommandProfile;
use std::path::Path;

/// Designs the schedule for the scenario's aircraft, with Assumption 3 along its command; a
/// DAVE-ML aircraft under its own controller (no `[command]`) has none to design.
pub fn design(p: &Prepared) -> Result<DesignFile> {
    let s = &p.scenario;
    if p.pilot() == sim::airframe::Pilot::Own {
        anyhow::bail!(
            "{}: this DAVE-ML aircraft flies under its own controller, on no gain schedule (the paper's fly one under [command], with [controller.schedule] and aircraft.daveml.surface_limits_deg)",
            p.path.display()
        );
    }
    let samples: Vec<(f64, f64, f64)> = CommandProfile::new(s).samples(s.duration_s, ASSUMPTION3_SAMPLE_S).collect();
    let a = &p.airframe;
    DesignFile::for_scenario(a.operating_points().as_ref(), s, a.weight_lb(s), a.models_sha256(), Some(&samples)).map_err(|e| anyhow::anyhow!("{}: {e:#}", p.path.display()))
}

/// Refuses a scenario whose command leaves the schedule's covered region (every
/// [`COVERAGE_STEP_S`]).
pub fn check_coverage(p: &Prepared, schedule: &Schedule) -> Result<()> {
    let s = &p.scenario;
    design_file::check_coverage(schedule, CommandProfile::new(s).samples(s.duration_s, COVERAGE_STEP_S), &p.path)
}

/// The schedule in `file`, checked against the scenario's aircraft and command.
pub fn load(p: &Prepared, file: &Path) -> Result<Schedule> {
    checked(p, DesignFile::read(file)?, file)
}

/// A schedule read from `file`, checked against the scenario's aircraft and command.
pub fn checked(p: &Prepared, d: DesignFile, file: &Path) -> Result<Schedule> {
    let models = p.airframe.models_sha256();
    let aircraft = models.as_deref().map(|m| control::design_file::DataAircraft { models_sha256: m, weight_lb: p.airframe.weight_lb(&p.scenario) });
    let schedule = d.schedule_for(file, &p.scenario, aircraft)?;
    check_coverage(p, &schedule)?;
    Ok(schedule)
}
