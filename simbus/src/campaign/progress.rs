//! The campaign's progress bar, the same for every engine: cases done of all, with what is
//! running, pending and failed when the engine knows it. Without a terminal the bar is hidden
//! and a line a finished case is printed instead, with the same ETA.

use indicatif::{ProgressBar, ProgressStyle};
use simbus_shared::campaign::CampaignPlan;

pub struct Bar {
    bar: ProgressBar,
    total: usize,
    lines: bool,
}

/// A bar over the plan's cases, `finished_before` of them already done.
pub fn bar(plan: &CampaignPlan, finished_before: usize) -> Bar {
    let total = plan.cases.len();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template("{prefix} [{bar:32}] {pos}/{len} cases  {elapsed_precise} elapsed, ETA {eta_precise}  {msg}").expect("a valid progress template").progress_chars("=> "));
    bar.set_prefix(plan.campaign.name.clone());
    bar.set_position(finished_before as u64);
    if finished_before > 0 {
        simbus_shared::say!("{finished_before} of {total} cases already finished: skipped");
    }
    bar.reset_eta();
    let lines = bar.is_hidden();
    Bar { bar, total, lines }
}

impl Bar {
    pub fn case_done(&self, id: &str) {
        self.bar.inc(1);
        if self.lines {
            simbus_shared::say!("[{}/{}] {id} done, ETA {:.0} s", self.bar.position(), self.total, self.bar.eta().as_secs_f64());
        }
    }

    pub fn case_failed(&self, id: &str, error: &str) {
        self.bar.suspend(|| simbus_shared::say!("case {id} failed: {error}"));
    }

    /// What an engine that queues its cases elsewhere (Slurm) reports besides the cases done.
    pub fn queue(&self, running: usize, pending: usize, failed: usize) {
        self.bar.set_message(format!("{running} running, {pending} pending, {failed} failed"));
    }

    /// A message above the bar.
    pub fn note(&self, line: &str) {
        self.bar.suspend(|| simbus_shared::say!("{line}"));
    }

    pub fn end(&self, interrupted: bool) {
        if interrupted {
            self.bar.abandon_with_message("interrupted: finished cases are kept; run again to finish");
        } else {
            self.bar.finish_with_message("done");
        }
    }
}
