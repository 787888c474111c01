//! Flight-path, wings-level and speed hold: three PI loops and dampers, gains scaled by dynamic
//! pressure. Not the paper's controller, nor meant to be good; meant to be someone else's.

use simbus_controller::{Channel, CheckpointError, Command, Controller, Observation, Reader, Surfaces, Writer};

/// q̄ at which the gains below are the gains, lbf/ft²; elsewhere they scale by Q_REF / q̄.
const Q_REF: f64 = 1000.0;

#[derive(Default)]
pub struct PitchHold {
    /// Integrals: the pitch-rate error (elevator trim), the bank angle (a roll trim), the speed
    /// error (throttle trim).
    pitch_i: f64,
    roll_i: f64,
    speed_i: f64,
}

impl Controller for PitchHold {
    fn name(&self) -> String {
        "pitch-hold".into()
    }

    fn telemetry(&self) -> Vec<Channel> {
        vec![Channel::new("gamma_cmd_deg", "deg"), Channel::new("q_cmd_dps", "deg/s"), Channel::new("pitch_trim_deg", "deg"), Channel::new("lever", "")]
    }

    fn step(&mut self, o: &Observation, telemetry: &mut [f64]) -> Command {
        let (dt, scale) = (o.dt_s, (Q_REF / o.qbar_psf.max(50.0)).min(4.0));
        // Climb rate to close the altitude error in ~20 s, as a flight path; pitch rate to fly it.
        let climb_fps = o.altitude_cmd_rate_fps + 0.05 * (o.altitude_cmd_ft - o.altitude_ft);
        let gamma_cmd = (climb_fps / o.velocity_fps).clamp(-0.25, 0.25).asin();
        let q_cmd = (1.0 * (gamma_cmd - o.flight_path_rad)).clamp(-0.1, 0.1);
        let q_err = q_cmd - o.q_rad_s;
        self.pitch_i += dt * 2.0 * q_err * scale;
        // Trailing edge down pitches the nose down: a nose-up error asks for negative elevator.
        let elevator = (-(self.pitch_i + 1.5 * scale * q_err)).clamp(-0.5, 0.5);
        // Right aileron up (positive δa) rolls right: level the wings against the roll.
        self.roll_i += dt * o.phi_rad * scale;
        let aileron = (-(0.5 * o.phi_rad + 0.1 * self.roll_i + 0.3 * o.p_rad_s) * scale).clamp(-0.5, 0.5);
        let rudder = ((0.5 * o.r_rad_s - 0.5 * o.beta_rad) * scale).clamp(-0.25, 0.25);
        // Speed: one lever, the throttle above its 50 % minimum, the speed brakes below it.
        let v_err = o.velocity_cmd_fps - o.velocity_fps;
        self.speed_i = (self.speed_i + dt * 0.002 * v_err).clamp(-1.0, 1.0);
        let lever = (0.01 * v_err + self.speed_i).clamp(-1.0, 1.0);
        for (slot, v) in telemetry.iter_mut().zip([gamma_cmd.to_degrees(), q_cmd.to_degrees(), self.pitch_i.to_degrees(), lever]) {
            *slot = v;
        }
        Command { surfaces: Surfaces::Channels { aileron_rad: aileron, elevator_rad: elevator, rudder_rad: rudder }, throttle: lever.max(0.0), speed_brake: (-lever).max(0.0) }
    }

    fn save(&self, w: &mut Writer) -> Result<(), CheckpointError> {
        w.f64s(&[self.pitch_i, self.roll_i, self.speed_i])
    }

    fn restore(&mut self, r: &mut Reader) -> Result<(), CheckpointError> {
        (self.pitch_i, self.roll_i, self.speed_i) = (r.f64()?, r.f64()?, r.f64()?);
        Ok(())
    }
}
