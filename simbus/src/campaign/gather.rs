//! Gathering a planned folder, whichever engine flew it: `campaign.csv` — one row a finished
//! case, in the plan's order, columns named for what they hold — and `campaign.json`
//! ([`CampaignMeta`]): what finished, what failed (each case's `failure.json`) and what is
//! missing. Only what the flight determines goes in the table (no wall-clock times), so the same
//! cases give the same file however many ran at once and on whichever engine.

use super::case::finished;
use anyhow::{Context, Result};
use simbus_shared::campaign::{columns, CampaignMeta, CampaignPlan, CaseFailure, EngineRun, FailedCase};
use simbus_shared::summary::Summary;
use std::path::Path;

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// How a column's cell is read from a case's summary.
pub type Cell = fn(&Summary) -> String;

/// Columns taken from each case's summary: (column, its cell).
pub const SUMMARY_COLUMNS: &[(&str, Cell)] = &[
    (columns::COMPLETED, |s| s.completed.to_string()),
    ("diverged", |s| s.diverged.to_string()),
    (columns::DIVERGED_AT_S, |s| opt(s.diverged_at_s)),
    (columns::DIVERGENCE_KIND, |s| opt(s.divergence.as_ref().map(|l| l.kind()))),
    ("divergence_reason", |s| s.divergence_reason.clone().unwrap_or_default()),
    ("aborted", |s| s.aborted.clone().unwrap_or_default()),
    ("sim_time_s", |s| s.sim_time_s.to_string()),
    (columns::RMS_ALTITUDE_ERROR_FT, |s| s.rms_error_after_fault.h_ft.to_string()),
    (columns::RMS_VELOCITY_ERROR_FPS, |s| s.rms_error_after_fault.v_fps.to_string()),
    // NaN, as the altitude's and speed's, where none was measured (a case lost before its
    // fault, a controller that reports no α − α_m).
    (columns::RMS_ALPHA_ERROR_DEG, |s| s.rms_error_after_fault.alpha_deg.unwrap_or(f64::NAN).to_string()),
    ("rms_from_s", |s| s.rms_error_after_fault.from_s.to_string()),
    ("max_abs_alpha_deg", |s| s.max_abs_deg.alpha.to_string()),
    ("max_abs_beta_deg", |s| s.max_abs_deg.beta.to_string()),
    ("max_abs_p_dps", |s| s.max_abs_dps.p.to_string()),
    ("max_abs_q_dps", |s| s.max_abs_dps.q.to_string()),
    ("max_abs_r_dps", |s| s.max_abs_dps.r.to_string()),
    ("theta_norm_max", |s| opt(s.theta_norm_max)),
    ("saturated_ticks", |s| opt(s.saturated_ticks)),
    ("controller_restarts", |s| s.controller_restarts.to_string()),
    ("commands_dropped", |s| s.commands_dropped.to_string()),
    ("commands_delayed", |s| s.commands_delayed.to_string()),
];

/// Writes `campaign.csv` and `campaign.json` of the plan in `dir`. `last_run` is the engine run
/// that just ended; without one (a gathering on its own) the previous `campaign.json`'s is kept.
pub fn gather(dir: &Path, plan: &CampaignPlan, last_run: Option<EngineRun>) -> Result<CampaignMeta> {
    let written = write(dir, plan, last_run);
    // A table that could not be written (a full disk) leaves no half of itself; every case's own
    // record stays, so the gathering is done again once there is room.
    let _ = std::fs::remove_file(dir.join("campaign.csv.tmp"));
    written.map_err(|e| {
        let why = format!("{e:#}: the cases' records are kept under cases/; gather them once there is room: simbus gather {}", dir.display());
        sim::fly::Ending::new(simbus_shared::status::RunExit::ProcessFailed, "launcher", why).into()
    })
}

fn write(dir: &Path, plan: &CampaignPlan, last_run: Option<EngineRun>) -> Result<CampaignMeta> {
    let path = dir.join("campaign.csv");
    let tmp = simbus_shared::files::inside(dir, &["campaign.csv.tmp"]).map_err(anyhow::Error::msg)?;
    let _ = std::fs::remove_file(&tmp);
    let mut w = csv::Writer::from_path(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut header = vec![columns::CASE.to_string(), columns::CONTROLLER.to_string()];
    header.extend(plan.campaign.parameters.iter().map(|p| p.name.clone()));
    header.extend(SUMMARY_COLUMNS.iter().map(|(c, _)| c.to_string()));
    w.write_record(&header).with_context(|| format!("writing {}", tmp.display()))?;
    let (mut rows, mut failed, mut missing) = (0, Vec::new(), Vec::new());
    for case in &plan.cases {
        let Some(record) = finished(dir, case, plan.flight).filter(|_| simbus_shared::files::inside(dir, &["cases", &case.id]).is_ok()) else {
            match CaseFailure::read(&CampaignPlan::case_dir(dir, case)) {
                Ok(f) => failed.push(FailedCase { case: case.id.clone(), error: f.error, log: f.log }),
                Err(_) => missing.push(case.id.clone()),
            }
            continue;
        };
        let mut row = vec![case.id.clone(), case.controller.name().to_string()];
        row.extend(case.values.iter().cloned());
        row.extend(SUMMARY_COLUMNS.iter().map(|(_, cell)| cell(&record.summary)));
        w.write_record(&row).with_context(|| format!("writing {}", tmp.display()))?;
        rows += 1;
    }
    w.flush().with_context(|| format!("writing {}", tmp.display()))?;
    drop(w);
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    let last_run = last_run.or_else(|| CampaignMeta::read(dir).ok().and_then(|m| m.last_run));
    let meta = CampaignMeta { campaign: plan.campaign.clone(), mode: plan.flight.mode, cases: plan.cases.len(), finished: rows, failed, missing, last_run };
    simbus_shared::files::write_json(&dir.join("campaign.json"), &meta).with_context(|| format!("writing {}", dir.join("campaign.json").display()))?;
    Ok(meta)
}
