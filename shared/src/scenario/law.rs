//! A control law given as DAVE-ML (`[controller.daveml]`): the model file, and what each of its
//! inputs is given that the controller does not feed from the observation by the input's
//! standard name (angle of attack, attitude, rates, altitude, airspeeds, position).
//!
//! ```toml
//! [controller.daveml]
//! law = "../models/nesc/f16/F16_control.dml"
//! set = { sasOn = 1.0, apOn = 1.0 }                  # constants
//! trim = { longStkTrim = "el", throttleTrim = "PWR" } # solved: the output equals the trim's
//! trim_set = { sasOn = 0.0, apOn = 0.0 }             # the inputs as the trim is solved
//! [controller.daveml.command]
//! altCmd = { start = "altMsl", steps = [{ t_s = 5.0, by = 100.0 }] }
//! latOffset = { cross_track_of = "baseChiCmd" }
//! ```
//!
//! A command starts at a number or at another input's value at the controller's first tick
//! (the altitude it started at), and each step adds `by` from `t_s` on. A cross-track command is
//! the distance flown to the right of the course the named input commands (deg), integrated
//! from the ground velocity since the first tick: zero where it started.

use super::validate::Check;
use super::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The most steps one command takes.
pub const MAX_STEPS: usize = 1_000;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataLawSection {
    /// The DAVE-ML file of the law, relative to the scenario.
    pub law: PathBuf,
    /// Inputs held at a value, by id or name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub set: BTreeMap<String, f64>,
    /// Inputs solved at the first tick so that an output (by id or name) equals the aircraft's
    /// trim: a surface its trim's deflection, a throttle or power lever its trim's setting.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub trim: BTreeMap<String, String>,
    /// Inputs as the trim is solved, instead of `set`'s (the augmentation off).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub trim_set: BTreeMap<String, f64>,
    /// Inputs commanded through the run.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub command: BTreeMap<String, LawCommand>,
}

/// One commanded input: from a start, stepped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawCommand {
    /// Where it starts: a number, or another input whose first-tick value it takes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<LawStart>,
    /// The distance right of the course this input commands (deg), ft, from the first tick.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cross_track_of: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub steps: Vec<LawStep>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LawStart {
    Value(f64),
    Input(String),
}

/// From `t_s` on, the command is `by` more (in the input's unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawStep {
    pub t_s: f64,
    pub by: f64,
}

impl LawCommand {
    /// The sum of the steps taken by `t_s`.
    pub fn stepped_by(&self, t_s: f64) -> f64 {
        self.steps.iter().filter(|s| t_s >= s.t_s).map(|s| s.by).sum()
    }
}

impl Scenario {
    pub(super) fn validate_law(&self, c: &Check) -> Result<(), ScenarioError> {
        let Some(law) = &self.controller.daveml else { return Ok(()) };
        if self.aircraft.daveml.is_none() {
            return c.refuse("controller.daveml", "given".into(), "a control law as data flies a DAVE-ML aircraft ([aircraft.daveml]); the X-15 flies the paper's controllers".into());
        }
        if law.law.as_os_str().is_empty() {
            return c.refuse("controller.daveml.law", "\"\"".into(), "a DAVE-ML file's path, relative to the scenario".into());
        }
        for (table, values) in [("set", &law.set), ("trim_set", &law.trim_set)] {
            for (id, v) in values {
                c.range(&format!("controller.daveml.{table}.{id}"), *v, -1e9, 1e9, "(an input of the law)")?;
            }
        }
        // One input, one source: a trimmed or commanded input is not also set.
        for id in law.trim.keys().chain(law.command.keys()) {
            if law.set.contains_key(id) {
                return c.refuse(&format!("controller.daveml.set.{id}"), "given".into(), format!("not also trimmed or commanded: {id} has one source"));
            }
        }
        for id in law.command.keys() {
            if law.trim.contains_key(id) {
                return c.refuse(&format!("controller.daveml.trim.{id}"), "given".into(), format!("not also commanded: {id} has one source"));
            }
        }
        for (id, cmd) in &law.command {
            let key = format!("controller.daveml.command.{id}");
            match (&cmd.start, &cmd.cross_track_of) {
                (Some(_), Some(_)) | (None, None) => return c.refuse(&key, "{ … }".into(), "one of start (a number or an input) or cross_track_of (the input that commands the course)".into()),
                (Some(LawStart::Value(v)), None) => c.range(&format!("{key}.start"), *v, -1e9, 1e9, "(in the input's unit)")?,
                _ => {}
            }
            if cmd.steps.len() > MAX_STEPS {
                return c.refuse(&format!("{key}.steps"), format!("{} steps", cmd.steps.len()), format!("at most {MAX_STEPS}"));
            }
            let mut last = f64::NEG_INFINITY;
            for (i, s) in cmd.steps.iter().enumerate() {
                c.range(&format!("{key}.steps[{i}].t_s"), s.t_s, 0.0, self.duration_s, "s (within the run)")?;
                c.range(&format!("{key}.steps[{i}].by"), s.by, -1e9, 1e9, "(in the input's unit)")?;
                if s.t_s < last {
                    return c.refuse(&format!("{key}.steps[{i}].t_s"), crate::args::shortest(s.t_s), format!("at least the step before's {} s: steps in time order", crate::args::shortest(last)));
                }
                last = s.t_s;
            }
        }
        Ok(())
    }
}
