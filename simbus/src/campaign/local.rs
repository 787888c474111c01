//! The local engine: a planned folder's unfinished cases on N worker threads of this process,
//! each flying [`case::fly`] — a trio pinned to the worker's core, or the case in-process.
//! Ctrl-C stops the running cases (each supervisor sees the stop) and keeps every finished one.

use super::case::{self, CaseEnd, Host, Schedules};
use super::{progress, Flown};
use anyhow::Result;
use simbus_shared::campaign::CampaignPlan;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Flies the cases `todo` (indices of the plan) `jobs` at a time.
pub fn fly(dir: &Path, plan: &CampaignPlan, todo: &[usize], jobs: usize, host: Host, stop: &AtomicBool) -> Result<Flown> {
    let bar = progress::bar(plan, plan.cases.len() - todo.len());
    let queue = Mutex::new(todo.iter().copied());
    // A case whose end could not be recorded (the campaign's folder unwritable: a full disk)
    // halts the campaign: every later case would fail the same way, and say so a line each.
    let halted: Mutex<Option<String>> = Mutex::new(None);
    let flown = Flown::default();
    let schedules = Schedules::default();
    std::thread::scope(|scope| {
        // No more workers than cases: each is a thread that would only find the queue empty.
        for job in 0..jobs.clamp(1, todo.len().max(1)) {
            let (queue, flown, bar, schedules, host, halted) = (&queue, &flown, &bar, &schedules, host.on_core(job), &halted);
            scope.spawn(move || {
                loop {
                    if stop.load(Ordering::SeqCst) || halted.lock().unwrap().is_some() {
                        break;
                    }
                    let Some(index) = queue.lock().unwrap().next() else { break };
                    let id = &plan.cases[index].id;
                    match case::fly(dir, plan, index, &host, schedules, stop) {
                        Ok(CaseEnd::Finished(_)) => {
                            flown.done(1);
                            bar.case_done(id);
                        }
                        // A `run-case` by hand finished it after this run planned it: finished,
                        // not this run's.
                        Ok(CaseEnd::AlreadyFinished) => {
                            flown.finished_elsewhere();
                            bar.case_done(id);
                        }
                        // Another process (a `run-case` by hand) flies it; gathering counts it
                        // once it has finished.
                        Ok(CaseEnd::Stopped | CaseEnd::Busy) => {}
                        Ok(CaseEnd::Failed(f)) => {
                            bar.case_failed(id, &f.error);
                            flown.failed();
                        }
                        Err(e) => {
                            bar.case_failed(id, &format!("{e:#}"));
                            flown.failed();
                            halted.lock().unwrap().get_or_insert(format!("case {id}: {e:#}"));
                        }
                    }
                }
            });
        }
    });
    bar.end(stop.load(Ordering::SeqCst));
    flown.halted(halted.into_inner().unwrap());
    Ok(flown)
}
