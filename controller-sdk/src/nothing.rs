//! The controllers that command nothing new: [`Nothing`] (surfaces at 0, throttle and speed
//! brake at 0), what flies a vehicle that has no controls to move (NASA's check-case sphere and
//! brick), and [`Held`], one command held through the run (a trimmed aircraft's trim controls:
//! NESC cases 11 and 12, the F-16 with no augmentation). No telemetry, no state: the loop, the
//! bus and the monitor run as for any other.

use crate::{Channel, CheckpointError, Command, Controller, Observation, Reader, Surfaces, Writer};

/// Its name in the summary and the events.
pub const NAME: &str = "none";

#[derive(Debug, Default, Clone, Copy)]
pub struct Nothing;

impl Controller for Nothing {
    fn name(&self) -> String {
        NAME.into()
    }

    fn telemetry(&self) -> Vec<Channel> {
        Vec::new()
    }

    fn step(&mut self, _obs: &Observation, _telemetry: &mut [f64]) -> Command {
        Command { surfaces: Surfaces::Channels { aileron_rad: 0.0, elevator_rad: 0.0, rudder_rad: 0.0 }, throttle: 0.0, speed_brake: 0.0 }
    }

    fn save(&self, _out: &mut Writer) -> Result<(), CheckpointError> {
        Ok(())
    }

    fn restore(&mut self, _bytes: &mut Reader) -> Result<(), CheckpointError> {
        Ok(())
    }
}

/// [`Held`]'s name in the summary and the events.
pub const HELD: &str = "held";

/// One command, held.
#[derive(Debug, Clone, Copy)]
pub struct Held(pub Command);

impl Controller for Held {
    fn name(&self) -> String {
        HELD.into()
    }

    fn telemetry(&self) -> Vec<Channel> {
        Vec::new()
    }

    fn step(&mut self, _obs: &Observation, _telemetry: &mut [f64]) -> Command {
        self.0
    }

    fn save(&self, _out: &mut Writer) -> Result<(), CheckpointError> {
        Ok(())
    }

    fn restore(&mut self, _bytes: &mut Reader) -> Result<(), CheckpointError> {
        Ok(())
    }
}
