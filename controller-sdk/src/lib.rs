//! # simbus-controller — any controller on the simbus bus
//!
//! A controller is a type that implements [`Controller`]: it declares its telemetry once
//! ([`Controller::telemetry`]), turns each tick's [`Observation`] into a [`Command`]
//! ([`Controller::step`]), and can put its whole state into bytes and take it back
//! ([`Controller::save`], [`Controller::restore`]) — which is all the bus needs for warm
//! restarts: the plant echoes the last checkpoint, and a restarted process resumes from it.
//!
//! Units are in the names: angles in radians, rates in rad/s, speeds in ft/s, altitudes in ft,
//! dynamic pressure in lbf/ft² (the model's US customary units; degrees only at the edges, in
//! files and plots).
//!
//! Determinism: a warm restart is bit-identical to the uninterrupted run when `step` is a pure
//! function of the observation and the state `save` writes — no clocks, no unseeded randomness,
//! no state left out of the checkpoint.

#[cfg(feature = "bus")]
pub mod bus;
pub mod checkpoint;
pub mod nothing;

pub use checkpoint::{CheckpointError, Reader, Writer, CHECKPOINT_BYTES};

/// The environment a launcher gives a controller command (`simbus run --controller-cmd`).
pub mod env {
    pub const RUN_ID: &str = "SIMBUS_RUN_ID";
    pub const COLD: &str = "SIMBUS_COLD";
    pub const TAKEOVER: &str = "SIMBUS_TAKEOVER";
    pub const RESTARTED: &str = "SIMBUS_RESTARTED";
    pub const STATUS: &str = "SIMBUS_STATUS";
    pub const PLANT_TIMEOUT_S: &str = "SIMBUS_PLANT_TIMEOUT_S";
    pub const PROTOCOL: &str = "SIMBUS_PROTOCOL";
    /// The gain schedule the run designed for the paper's controller (JSON, as
    /// `controller-proc design` writes it), for a controller that uses it.
    pub const SCHEDULE: &str = "SIMBUS_SCHEDULE";
    /// The SHA-256 of that schedule as the launcher checked it (lowercase hex): a controller
    /// (a restarted one above all) refuses a schedule file that differs.
    pub const SCHEDULE_SHA256: &str = "SIMBUS_SCHEDULE_SHA256";
    /// The launcher's tag (hex), which the controller declares: in a launcher's run only a
    /// controller that declares it may answer under the running epoch.
    pub const CONTROLLER_TAG: &str = "SIMBUS_CONTROLLER_TAG";
}

pub use simbus_shared::interface::{check_controller_name, check_telemetry, layout_of, Channel, Command, Observation, Surfaces, TelemetryError, MAX_NAME_BYTES, MAX_TELEMETRY, MAX_UNIT_BYTES};

/// A controller on the bus.
pub trait Controller {
    /// Its name: what `summary.json` and the Rerun events call it (1 to 31 bytes of a-z, 0-9,
    /// `_` and `-`, starting with a letter).
    fn name(&self) -> String;

    /// The telemetry it reports, in the order `step` fills it (declared once, at its join).
    fn telemetry(&self) -> Vec<Channel>;

    /// The command for tick `obs.tick`; `telemetry` has one slot per declared channel.
    fn step(&mut self, obs: &Observation, telemetry: &mut [f64]) -> Command;

    /// Its whole state, so that [`Controller::restore`] continues it exactly.
    fn save(&self, out: &mut Writer) -> Result<(), CheckpointError>;

    /// Takes back a state `save` wrote; bytes it cannot read are an error, never a guess.
    fn restore(&mut self, bytes: &mut Reader) -> Result<(), CheckpointError>;
}
