//! `campaign.csv`: one row a finished case, in the campaign's order, columns named for what they
//! hold. Only what the flight determines goes in (no wall-clock times), so the same cases give the
//! same file however many ran at once and on whichever engine; timings go to `campaign.json`.

use super::runner::finished;
use super::spec::Campaign;
use anyhow::{Context, Result};
use simbus_shared::campaign::columns;
use simbus_shared::summary::Summary;
use std::path::Path;

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// Columns taken from each case's summary: (column, its cell).
pub const SUMMARY_COLUMNS: &[(&str, fn(&Summary) -> String)] = &[
    (columns::COMPLETED, |s| s.completed.to_string()),
    ("diverged", |s| s.diverged.to_string()),
    (columns::DIVERGED_AT_S, |s| opt(s.diverged_at_s)),
    (columns::DIVERGENCE_KIND, |s| opt(s.divergence.as_ref().map(|l| l.kind()))),
    ("divergence_reason", |s| s.divergence_reason.clone().unwrap_or_default()),
    ("aborted", |s| s.aborted.clone().unwrap_or_default()),
    ("sim_time_s", |s| s.sim_time_s.to_string()),
    (columns::RMS_ALTITUDE_ERROR_FT, |s| s.rms_error_after_fault.h_ft.to_string()),
    (columns::RMS_VELOCITY_ERROR_FPS, |s| s.rms_error_after_fault.v_fps.to_string()),
    (columns::RMS_ALPHA_ERROR_DEG, |s| opt(s.rms_error_after_fault.alpha_deg)),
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

/// Writes `<out>/campaign.csv`; returns the number of rows.
pub fn write(campaign: &Campaign, out: &Path) -> Result<usize> {
    let path = out.join("campaign.csv");
    let tmp = out.join("campaign.csv.tmp");
    let mut w = csv::Writer::from_path(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut header = vec![columns::CASE.to_string(), columns::CONTROLLER.to_string()];
    header.extend(campaign.parameter_names().iter().map(|s| s.to_string()));
    header.extend(SUMMARY_COLUMNS.iter().map(|(c, _)| c.to_string()));
    w.write_record(&header)?;
    let mut rows = 0;
    for case in &campaign.cases {
        let Some(record) = finished(out, case) else { continue };
        let mut row = vec![case.id.clone(), case.controller.name().to_string()];
        row.extend(case.values.iter().map(|v| v.cell()));
        row.extend(SUMMARY_COLUMNS.iter().map(|(_, cell)| cell(&record.summary)));
        w.write_record(&row)?;
        rows += 1;
    }
    w.flush()?;
    drop(w);
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    Ok(rows)
}
