//! When a run counts as lost: the bounds of `[divergence]`, the check a tick makes against them,
//! and the typed [`Loss`] the summary reports.

use serde::{Deserialize, Serialize};

/// When a run counts as lost. Keys left out take their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Divergence {
    pub max_abs_alpha_deg: f64,
    pub max_abs_beta_deg: f64,
    pub min_altitude_ft: f64,
    /// Lost track: |h_cmd − h| beyond this, ft.
    pub max_altitude_error_ft: f64,
    /// Lost track: |V_cmd − V| beyond this, ft/s.
    pub max_velocity_error_fps: f64,
}

/// The largest lost-track bound a scenario may set (in effect: never lost track).
pub const LOST_TRACK_OFF: f64 = 1e6;

impl Default for Divergence {
    /// |α| > 40° (far beyond the aerodynamic data, 25°), |β| > 30°, below 10,000 ft, or lost
    /// track: more than 5,000 ft off the commanded altitude (a tenth of the paper's 50,000 ft
    /// climb; without a fault every variant stays within ~100 ft of it) or 1,000 ft/s off the
    /// commanded speed (about a fifth of the paper's 4,600 ft/s of acceleration).
    fn default() -> Self {
        Self { max_abs_alpha_deg: 40.0, max_abs_beta_deg: 30.0, min_altitude_ft: 10_000.0, max_altitude_error_ft: 5_000.0, max_velocity_error_fps: 1_000.0 }
    }
}

impl Divergence {
    /// Only the altitude bound: what a vehicle other than the X-15 is held to (the α, β and
    /// tracking bounds are the X-15's flight envelope and the paper's command; a check case's
    /// sphere falls at α = 90° under no command).
    pub fn altitude_only(self) -> Self {
        Self { max_abs_alpha_deg: f64::INFINITY, max_abs_beta_deg: f64::INFINITY, max_altitude_error_ft: f64::INFINITY, max_velocity_error_fps: f64::INFINITY, ..self }
    }
}

/// Why a run was declared lost: which bound of [`Divergence`] it crossed, or the plant's refusal
/// of a step. Written into `summary.json` as `divergence` (tagged by `kind`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Loss {
    /// |α| beyond `divergence.max_abs_alpha_deg`.
    Alpha { value_deg: f64, limit_deg: f64 },
    /// |β| beyond `divergence.max_abs_beta_deg`.
    Beta { value_deg: f64, limit_deg: f64 },
    /// Below `divergence.min_altitude_ft`.
    Altitude { value_ft: f64, limit_ft: f64 },
    /// Lost track in altitude: |h_cmd − h| beyond `divergence.max_altitude_error_ft`.
    AltitudeError { value_ft: f64, limit_ft: f64 },
    /// Lost track in speed: |V_cmd − V| beyond `divergence.max_velocity_error_fps`.
    VelocityError { value_fps: f64, limit_fps: f64 },
    /// The plant refused the step (a non-finite state).
    Plant { message: String },
}

impl Loss {
    /// One line for people: what crossed which bound.
    pub fn describe(&self) -> String {
        match self {
            Loss::Alpha { value_deg, limit_deg } => format!("|α| = {value_deg:.1}° > {limit_deg}°"),
            Loss::Beta { value_deg, limit_deg } => format!("|β| = {value_deg:.1}° > {limit_deg}°"),
            Loss::Altitude { value_ft, limit_ft } => format!("altitude {value_ft:.0} ft < {limit_ft} ft"),
            Loss::AltitudeError { value_ft, limit_ft } => format!("altitude error {value_ft:.0} ft > {limit_ft} ft (lost track)"),
            Loss::VelocityError { value_fps, limit_fps } => format!("speed error {value_fps:.0} ft/s > {limit_fps} ft/s (lost track)"),
            Loss::Plant { message } => format!("plant: {message}"),
        }
    }

    /// Its `kind` in `summary.json` (the serde tag).
    pub fn kind(&self) -> &'static str {
        match self {
            Loss::Alpha { .. } => "alpha",
            Loss::Beta { .. } => "beta",
            Loss::Altitude { .. } => "altitude",
            Loss::AltitudeError { .. } => "altitude-error",
            Loss::VelocityError { .. } => "velocity-error",
            Loss::Plant { .. } => "plant",
        }
    }

    /// Whether the run was lost by leaving its command rather than by departing the envelope.
    pub fn is_lost_track(&self) -> bool {
        matches!(self, Loss::AltitudeError { .. } | Loss::VelocityError { .. })
    }
}

/// What [`Divergence::check`] looks at in a tick: the flown and the commanded values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excursion {
    pub alpha_deg: f64,
    pub beta_deg: f64,
    pub altitude_ft: f64,
    pub altitude_cmd_ft: f64,
    pub velocity_fps: f64,
    pub velocity_cmd_fps: f64,
}

impl Divergence {
    /// The first bound the tick crosses, in the order α, β, altitude floor, altitude error,
    /// speed error; None while the run is within all of them.
    pub fn check(&self, x: &Excursion) -> Option<Loss> {
        let (alpha, beta) = (x.alpha_deg.abs(), x.beta_deg.abs());
        let (dh, dv) = ((x.altitude_cmd_ft - x.altitude_ft).abs(), (x.velocity_cmd_fps - x.velocity_fps).abs());
        if alpha > self.max_abs_alpha_deg {
            Some(Loss::Alpha { value_deg: alpha, limit_deg: self.max_abs_alpha_deg })
        } else if beta > self.max_abs_beta_deg {
            Some(Loss::Beta { value_deg: beta, limit_deg: self.max_abs_beta_deg })
        } else if x.altitude_ft < self.min_altitude_ft {
            Some(Loss::Altitude { value_ft: x.altitude_ft, limit_ft: self.min_altitude_ft })
        } else if dh > self.max_altitude_error_ft {
            Some(Loss::AltitudeError { value_ft: dh, limit_ft: self.max_altitude_error_ft })
        } else if dv > self.max_velocity_error_fps {
            Some(Loss::VelocityError { value_fps: dv, limit_fps: self.max_velocity_error_fps })
        } else {
            None
        }
    }
}
