//! The paper's controller behind the open controller interface ([`simbus_controller::Controller`]):
//! what any controller of a user's sees and answers, so that the paper's controller is one
//! controller among others rather than the protocol itself. Its telemetry keeps the names of
//! the trajectory's columns (θ's norms, u_nom, u_ad, the reference model, ‖e‖, ‖P‖), and its
//! checkpoint is its whole [`ControllerState`] as bytes.

use crate::controller::{Command, Controller, ControllerState, Measurement};
use crate::pid::PidState;
use crate::schedule::Vec5;
use simbus_controller::{Channel, CheckpointError, Observation, Reader, Surfaces, Writer};

/// The first eight bytes of the paper controller's checkpoint: its layout, so that another
/// controller's bytes (or another layout's) are refused, not misread.
const LAYOUT: u64 = u64::from_le_bytes(*b"jal-v001");

pub use crate::controller::TELEMETRY;

/// The paper's controller (any of its three variants) as an open-interface controller.
pub struct Paper<'s> {
    pub inner: Controller<'s>,
}

impl<'s> Paper<'s> {
    pub fn new(inner: Controller<'s>) -> Self {
        Self { inner }
    }
}

fn save_pid(w: &mut Writer, p: &PidState) -> Result<(), CheckpointError> {
    w.f64s(&[p.integral, p.derivative, p.last_error])?;
    w.bool(p.initialised)
}

fn restore_pid(r: &mut Reader) -> Result<PidState, CheckpointError> {
    Ok(PidState { integral: r.f64()?, derivative: r.f64()?, last_error: r.f64()?, initialised: r.bool()? })
}

impl simbus_controller::Controller for Paper<'_> {
    fn name(&self) -> String {
        self.inner.config.variant.name().into()
    }

    fn telemetry(&self) -> Vec<Channel> {
        TELEMETRY.iter().map(|(n, u)| Channel::new(n, u)).collect()
    }

    fn step(&mut self, obs: &Observation, telemetry: &mut [f64]) -> simbus_controller::Command {
        let m = Measurement { x_p: Vec5::from_column_slice(&obs.x_p()), velocity_fps: obs.velocity_fps, altitude_ft: obs.altitude_ft };
        let cmd = Command { velocity_fps: obs.velocity_cmd_fps, altitude_ft: obs.altitude_cmd_ft };
        let o = self.inner.step(&m, &cmd, obs.dt_s);
        let values = o.telemetry(&m, self.inner.config.surface_limits_rad);
        for (slot, v) in telemetry.iter_mut().zip(values) {
            *slot = v;
        }
        simbus_controller::Command {
            surfaces: Surfaces::Channels { aileron_rad: o.aileron_rad, elevator_rad: o.elevator_rad, rudder_rad: o.rudder_rad },
            throttle: o.throttle,
            speed_brake: o.speed_brake,
        }
    }

    fn save(&self, w: &mut Writer) -> Result<(), CheckpointError> {
        let s = &self.inner.state;
        w.u64(LAYOUT)?;
        w.u64(s.ticks)?;
        w.f64s(&s.x_m)?;
        for row in &s.theta {
            w.f64s(row)?;
        }
        save_pid(w, &s.speed)?;
        save_pid(w, &s.altitude)?;
        w.bool(s.initialised)
    }

    fn restore(&mut self, r: &mut Reader) -> Result<(), CheckpointError> {
        if r.u64()? != LAYOUT {
            return Err(CheckpointError::Invalid { at: 0, what: "the paper controller's checkpoint layout (jal-v001)" });
        }
        let mut s = ControllerState { ticks: r.u64()?, ..ControllerState::default() };
        r.f64s(&mut s.x_m)?;
        for row in &mut s.theta {
            r.f64s(row)?;
        }
        s.speed = restore_pid(r)?;
        s.altitude = restore_pid(r)?;
        s.initialised = r.bool()?;
        self.inner.state = s;
        Ok(())
    }
}
