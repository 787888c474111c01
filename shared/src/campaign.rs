//! The files a campaign leaves that other programs read: each case's `case.json` and the
//! campaign's `campaign.json`, one serde type each for the runner that writes them and the
//! table and report that read them.

use crate::scenario::Variant;
use crate::status::RunExit;
use crate::summary::Summary;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a campaign's cases fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Each case a full trio: plant, controller and monitor processes over the bus.
    Trio,
    /// Each case in the runner's process (plant and controller on a worker thread): for
    /// campaigns whose faults need no process; the same flights to the bit.
    InProcess,
}

/// What a finished case leaves (`case.json`): the case, how it ended and its summary.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseRecord {
    pub case: String,
    pub controller: Variant,
    pub values: Vec<String>,
    pub mode: Mode,
    /// How the run ended (its exit code's meaning).
    pub exit: RunExit,
    pub wall_s: f64,
    pub summary: Summary,
    /// The Slurm array task that flew it (`JOB_TASK`, from `SLURM_ARRAY_JOB_ID` and
    /// `SLURM_ARRAY_TASK_ID`), when one did: an engine counts as its own only the cases its
    /// tasks flew, not one a `run-case` by hand finished meanwhile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm_task: Option<String>,
}

impl CaseRecord {
    /// The Slurm array task this process is, if it is one.
    pub fn this_slurm_task() -> Option<String> {
        let job = std::env::var("SLURM_ARRAY_JOB_ID").ok()?;
        let task = std::env::var("SLURM_ARRAY_TASK_ID").ok()?;
        Some(format!("{job}_{task}"))
    }

    /// Reads a case's `case.json`, naming the file in errors.
    pub fn read(path: &Path) -> Result<Self, String> {
        crate::files::read_json(path, "simbus case record")
    }
}

/// A parameter as `plan.json` and `campaign.json` list it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterMeta {
    pub name: String,
    pub set: Vec<String>,
}

/// A seeded sample's size and seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleMeta {
    pub cases: usize,
    pub seed: u64,
}

/// What a campaign is: its name, files, controllers and parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignAbout {
    pub name: String,
    pub description: String,
    pub campaign_file: String,
    pub base: String,
    pub controllers: Vec<Variant>,
    pub parameters: Vec<ParameterMeta>,
    pub sample: Option<SampleMeta>,
}

/// How every case of a plan flies, whichever engine flies it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flight {
    pub mode: Mode,
    /// Keep each case's Rerun recording.
    pub record: bool,
    /// Keep no trajectory.
    pub lean: bool,
}

/// One case of a plan: case *index* of the folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannedCase {
    pub index: usize,
    /// Its folder's name under `cases/`, and its scenario's under `plan/` (`<id>.toml`).
    pub id: String,
    pub controller: Variant,
    /// The parameters' values as `campaign.csv` writes them.
    pub values: Vec<String>,
    /// Its aircraft's schedule, a file under `schedules/`.
    pub schedule: String,
    /// The SHA-256 of its scenario (`plan/<id>.toml`) and of its schedule as planned: a case
    /// whose files were edited since is refused, not flown and tabled under its planned values.
    pub scenario_sha256: String,
    pub schedule_sha256: String,
}

/// The version of `plan.json` this build writes and reads.
pub const PLAN_FORMAT: u32 = 2;

/// `plan.json`: a campaign planned into a folder, every case validated and numbered, its
/// scenario written to `plan/<id>.toml` and its schedule designed. Any engine flies case *i*
/// from this file alone (`simbus run-case DIR i`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignPlan {
    pub format: u32,
    pub campaign: CampaignAbout,
    pub flight: Flight,
    pub cases: Vec<PlannedCase>,
}

impl CampaignPlan {
    pub const FILE: &'static str = "plan.json";

    /// Reads `<dir>/plan.json`, refusing another format's.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let path = dir.join(Self::FILE);
        let plan: Self = crate::files::read_json(&path, "simbus campaign plan")?;
        if plan.format != PLAN_FORMAT {
            return Err(format!("{}: `format` = {}: this simbus reads plans of format {PLAN_FORMAT}; plan the campaign again", path.display(), plan.format));
        }
        crate::files::check_name("`campaign.name`", &plan.campaign.name).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut ids = std::collections::HashMap::with_capacity(plan.cases.len());
        for (i, c) in plan.cases.iter().enumerate() {
            if c.index != i {
                return Err(format!("{}: `cases[{i}].index` = {}: cases are numbered 0 to {} in order", path.display(), c.index, plan.cases.len().saturating_sub(1)));
            }
            // Ids and schedules name files and folders of the plan: each must stay one name
            // inside it (a case's folder is cleared before it flies).
            crate::files::check_name(&format!("`cases[{i}].id`"), &c.id).map_err(|e| format!("{}: {e}", path.display()))?;
            if let Some(j) = ids.insert(c.id.as_str(), i) {
                return Err(format!("{}: `cases[{i}].id` = {:?} is also `cases[{j}].id`: every case has a folder of its own", path.display(), c.id));
            }
            crate::files::check_name(&format!("`cases[{i}].schedule`"), &c.schedule).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        Ok(plan)
    }

    /// Case `index`, or an error naming the plan and the allowed range.
    pub fn case(&self, dir: &Path, index: usize) -> Result<&PlannedCase, String> {
        self.cases.get(index).ok_or_else(|| match self.cases.len() {
            0 => format!("{}: case index {index}: the plan has no cases", dir.join(Self::FILE).display()),
            n => format!("{}: case index {index}: the plan's cases are 0 to {}", dir.join(Self::FILE).display(), n - 1),
        })
    }

    pub fn scenario_path(dir: &Path, case: &PlannedCase) -> PathBuf {
        dir.join("plan").join(format!("{}.toml", case.id))
    }

    pub fn case_dir(dir: &Path, case: &PlannedCase) -> PathBuf {
        dir.join("cases").join(&case.id)
    }
}

/// `failure.json`, left in the folder of a case that was flown and did not finish (a failed
/// run, a Slurm task that ended without a record): why, and where its log is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFailure {
    pub case: String,
    pub index: usize,
    pub error: String,
    pub log: Option<String>,
}

impl CaseFailure {
    pub const FILE: &'static str = "failure.json";

    pub fn read(case_dir: &Path) -> Result<Self, String> {
        crate::files::read_json(&case_dir.join(Self::FILE), "simbus case failure")
    }
}

/// The engine that flew a campaign's cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// Worker threads of the runner, N cases at once.
    Local,
    /// A Slurm job array, a task a case.
    Slurm,
}

impl Engine {
    /// Its name in messages, as on the command line: local, slurm.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Local => "local",
            Engine::Slurm => "slurm",
        }
    }
}

/// A case that did not finish, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailedCase {
    pub case: String,
    pub error: String,
    /// Its log: the launcher's, or the Slurm task's.
    pub log: Option<String>,
}

/// How the last run of an engine over the folder went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineRun {
    pub engine: Engine,
    /// Cases flown at once: the local engine's workers, the Slurm array's limit (None: the
    /// cluster's choice).
    pub jobs: Option<usize>,
    pub finished_before: usize,
    pub flown: usize,
    /// Cases it was to fly that another process (a `run-case` by hand) finished meanwhile:
    /// finished, not flown by this run.
    #[serde(default)]
    pub finished_elsewhere: usize,
    pub failed: usize,
    pub interrupted: bool,
    pub wall_s: f64,
    pub cases_per_minute: f64,
    /// The Slurm jobs it submitted.
    pub slurm_jobs: Vec<String>,
}

/// `campaign.json`: the campaign, what of it is finished, failed or missing, and how its last
/// engine run went. Written by the gathering, whichever engine flew the cases.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignMeta {
    pub campaign: CampaignAbout,
    pub mode: Mode,
    pub cases: usize,
    pub finished: usize,
    /// Cases flown that did not finish (their `failure.json`).
    pub failed: Vec<FailedCase>,
    /// Cases neither finished nor failed: not flown yet, or stopped.
    pub missing: Vec<String>,
    pub last_run: Option<EngineRun>,
}

impl CampaignMeta {
    pub fn read(dir: &Path) -> Result<Self, String> {
        crate::files::read_json(&dir.join("campaign.json"), "simbus campaign.json")
    }
}

/// The names of `campaign.csv`'s columns that readers look up (the table writes them; the
/// campaign report reads them): one spelling for both.
pub mod columns {
    pub const CASE: &str = "case";
    pub const CONTROLLER: &str = "controller";
    pub const COMPLETED: &str = "completed";
    pub const DIVERGED_AT_S: &str = "diverged_at_s";
    pub const DIVERGENCE_KIND: &str = "divergence_kind";
    pub const RMS_ALTITUDE_ERROR_FT: &str = "rms_altitude_error_ft";
    pub const RMS_VELOCITY_ERROR_FPS: &str = "rms_velocity_error_fps";
    pub const RMS_ALPHA_ERROR_DEG: &str = "rms_alpha_error_deg";
}
