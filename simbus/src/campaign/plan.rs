//! Planning: a campaign expanded into a folder that any engine flies case by case.
//!
//! ```text
//! <dir>/plan.json            the cases, numbered 0…N−1 (CampaignPlan), written last
//! <dir>/plan/<id>.toml       each case's scenario
//! <dir>/schedules/<key>.json one schedule per aircraft (weight, limits), designed here
//! ```
//!
//! Every case is validated, and its command checked against its aircraft's schedule, before the
//! plan is written: a folder with a `plan.json` holds only cases that can fly.

use super::spec::{Campaign, Case};
use crate::{design, in_process};
use anyhow::{anyhow, Context, Result};
use simbus_shared::campaign::{CampaignAbout, CampaignPlan, Flight, Mode, ParameterMeta, PlannedCase, SampleMeta, PLAN_FORMAT};
use simbus_shared::files;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// The schedule file (under `schedules/`) of a scenario's aircraft.
/// The schedule's file among a campaign's: one for each aircraft its cases fly — the X-15 by its
/// weight and limits, a DAVE-ML aircraft by everything its design depends on.
fn schedule_name(p: &sim::fly::Prepared) -> String {
    let s = &p.scenario;
    match p.airframe.models_sha256() {
        None => format!("{}-{}.json", s.aircraft.weight_lb, s.aircraft.limits.name()),
        Some(models) => format!("daveml-{}.json", &control::design_file::data_setup_sha256(s, &models)[..16]),
    }
}

/// What the campaign is, as the plan and `campaign.json` state it.
pub fn about(c: &Campaign) -> CampaignAbout {
    CampaignAbout {
        name: c.file.name.clone(),
        description: c.file.description.clone(),
        campaign_file: absolute(&c.path),
        base: absolute(&c.base_path),
        controllers: c.file.controllers.clone(),
        parameters: c.file.parameters.iter().map(|p| ParameterMeta { name: p.name.clone(), set: p.set.list().iter().map(|s| s.to_string()).collect() }).collect(),
        sample: c.file.sample.as_ref().map(|s| SampleMeta { cases: s.cases, seed: s.seed }),
    }
}

fn absolute(p: &Path) -> String {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()).display().to_string()
}

/// Plans `campaign` into `dir`: designs each aircraft's schedule, checks every case against it
/// (and, in-process, that no case needs a process), writes the scenarios, then `plan.json`.
/// A folder planned before is planned again: cases whose scenario changed are new cases. A
/// stop (Ctrl-C, SIGTERM) is seen between two cases' designs. A folder never planned that this
/// refuses or that is stopped keeps nothing of the attempt: what it wrote is removed, so that
/// the folder is as it was (a new or empty one) for the next.
pub fn plan(campaign: &Campaign, dir: &Path, flight: Flight, stop: &AtomicBool) -> Result<CampaignPlan> {
    let fresh = !dir.join(CampaignPlan::FILE).exists();
    let planned = plan_into(campaign, dir, flight, stop);
    if planned.is_err() && fresh {
        // `absolute_folder` checked that neither is a link: these are the folder's own.
        for d in ["schedules", "plan"] {
            let _ = std::fs::remove_dir_all(dir.join(d));
        }
        // Its lock too (the runner holds it still: unlinked, it locks nothing another runner
        // opens after): a folder never planned is left as it was.
        let _ = std::fs::remove_file(dir.join("campaign.lock"));
    }
    planned
}

/// A case as planning checks it before designing its schedule: its scenario valid, and no
/// process fault in a campaign flown in one process.
pub fn check_case(case: &Case, flight: Flight) -> Result<sim::fly::Prepared> {
    let p = case.prepared()?;
    // A campaign flies the paper's controllers, on the schedule it designs for the aircraft.
    if p.pilot() != sim::airframe::Pilot::Paper {
        anyhow::bail!("case {}: a campaign flies the paper's controllers, and this DAVE-ML aircraft flies under its own (no [command])", case.id);
    }
    if flight.mode == Mode::InProcess {
        in_process::refuse_process_faults(&p).with_context(|| format!("case {}: fly the campaign with --mode trio", case.id))?;
    }
    Ok(p)
}

fn plan_into(campaign: &Campaign, dir: &Path, flight: Flight, stop: &AtomicBool) -> Result<CampaignPlan> {
    let schedules = dir.join("schedules");
    let scenarios = dir.join("plan");
    for d in [&schedules, &scenarios] {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    // Each aircraft's schedule, its file's text and that text's hash (hashed once: a schedule
    // is ~660 kB, and hashing it for each case was most of a large plan's time).
    let mut designed: BTreeMap<String, (control::schedule::Schedule, String, String)> = BTreeMap::new();
    let mut covered = std::collections::HashSet::new();
    let mut cases = Vec::with_capacity(campaign.cases.len());
    for (index, case) in campaign.cases.iter().enumerate() {
        if stop.load(Ordering::SeqCst) {
            let why = format!("interrupted (Ctrl-C or SIGTERM) while planning: {index} of {} cases planned, nothing flown", campaign.cases.len());
            return Err(sim::fly::Ending::new(simbus_shared::status::RunExit::Interrupted, "launcher", why).into());
        }
        let p = check_case(case, flight)?;
        let name = schedule_name(&p);
        if !designed.contains_key(&name) {
            let mut d = design::design(&p)?;
            // A schedule planned before and designed the same again keeps its file (its design
            // time aside): its hash is what the finished cases flew, and they stay finished.
            let before =
                control::design_file::DesignFile::read_text(&schedules.join(&name)).ok().and_then(|t| control::design_file::DesignFile::parse(&t, &schedules.join(&name)).ok().map(|d| (d, t)));
            if let Some((old, _)) = &before {
                d.design_time_s = old.design_time_s;
            }
            let new_text = d.to_text()?;
            let text = match before {
                Some((_, old_text)) if old_text == new_text => old_text,
                _ => new_text,
            };
            let sha256 = files::sha256_hex(text.as_bytes());
            designed.insert(name.clone(), (d.schedule, text, sha256));
        }
        let (schedule, _, sha256) = &designed[&name];
        // Coverage is the command's and the schedule's alone: checked once for each pair (a
        // sweep's cases share both; Debug's floats are exact).
        if covered.insert(format!("{name}\n{:?}\n{:?}", p.scenario.command, p.scenario.duration_s)) {
            design::check_coverage(&p, schedule).with_context(|| format!("case {}", case.id))?;
        }
        let schedule_sha256 = sha256.clone();
        cases.push(planned(index, case, name, schedule_sha256));
    }
    // Nothing is written until every case is planned: a refused or stopped re-plan leaves the
    // folder's plan, its schedules and their hashes as they were. A write that fails here (a
    // full disk) is the campaign's own failure (exit 4), not a refusal of its input.
    let unwritable = |e: anyhow::Error| -> anyhow::Error { sim::fly::Ending::new(simbus_shared::status::RunExit::ProcessFailed, "launcher", format!("{e:#}; nothing was flown")).into() };
    for (name, (_, text, _)) in &designed {
        files::write_atomic(&schedules.join(name), text.as_bytes()).with_context(|| format!("writing {}", schedules.join(name).display())).map_err(unwritable)?;
    }
    for (case, planned) in campaign.cases.iter().zip(&cases) {
        write_if_changed(&CampaignPlan::scenario_path(dir, planned), &case.scenario_text).map_err(unwritable)?;
    }
    let plan = CampaignPlan { format: PLAN_FORMAT, campaign: about(campaign), flight, cases };
    files::write_json(&dir.join(CampaignPlan::FILE), &plan).with_context(|| format!("writing the plan into {}", dir.display())).map_err(unwritable)?;
    // A case planned before and no longer in the plan: its scenario goes (its results, if it
    // flew, stay under cases/).
    let kept: std::collections::BTreeSet<std::path::PathBuf> = plan.cases.iter().map(|c| CampaignPlan::scenario_path(dir, c)).collect();
    if let Ok(entries) = std::fs::read_dir(&scenarios) {
        for e in entries.flatten() {
            let path = e.path();
            if path.extension().is_some_and(|x| x == "toml") && !kept.contains(&path) && e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    Ok(plan)
}

fn planned(index: usize, case: &Case, schedule: String, schedule_sha256: String) -> PlannedCase {
    PlannedCase {
        index,
        id: case.id.clone(),
        controller: case.controller,
        values: case.values.iter().map(|v| v.cell()).collect(),
        schedule,
        scenario_sha256: files::sha256_hex(case.scenario_text.as_bytes()),
        schedule_sha256,
    }
}

/// A scenario file is rewritten only when it changed: a Slurm task may be reading it.
fn write_if_changed(path: &Path, text: &str) -> Result<()> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    files::write_atomic(path, text.as_bytes()).map_err(|e| anyhow!("writing a case's scenario: {e}"))
}
