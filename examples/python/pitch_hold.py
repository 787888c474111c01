#!/usr/bin/env python3
"""Flight-path, wings-level and speed hold on the simbus bus, in Python: the same loops and gains
as the Rust example (examples/rust/pitch-hold), three PI loops and dampers scaled by dynamic
pressure. Run it as a trio's controller:

    scripts/run.sh scenarios/paper-elevator-loss.toml --controller-cmd "python3 examples/python/pitch_hold.py"
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import simbus  # noqa: E402

Q_REF = 1000.0  # lbf/ft²: the gains below are the gains at this q̄, and scale by Q_REF / q̄


def clamp(x, lo, hi):
    return min(max(x, lo), hi)


class PitchHold(simbus.Controller):
    def __init__(self):
        self.pitch_i = self.roll_i = self.speed_i = 0.0

    def name(self):
        return "pitch-hold-py"

    def telemetry(self):
        return [("gamma_cmd_deg", "deg"), ("q_cmd_dps", "deg/s"), ("pitch_trim_deg", "deg"), ("lever", "")]

    def step(self, o):
        dt, scale = o.dt_s, min(Q_REF / max(o.qbar_psf, 50.0), 4.0)
        # Climb rate to close the altitude error in ~20 s, as a flight path; pitch rate to fly it.
        climb_fps = o.altitude_cmd_rate_fps + 0.05 * (o.altitude_cmd_ft - o.altitude_ft)
        gamma_cmd = math.asin(clamp(climb_fps / o.velocity_fps, -0.25, 0.25))
        q_cmd = clamp(1.0 * (gamma_cmd - o.flight_path_rad), -0.1, 0.1)
        q_err = q_cmd - o.q_rad_s
        self.pitch_i += dt * 2.0 * q_err * scale
        # Trailing edge down pitches the nose down: a nose-up error asks for negative elevator.
        elevator = clamp(-(self.pitch_i + 1.5 * scale * q_err), -0.5, 0.5)
        # Right aileron up (positive δa) rolls right: level the wings against the roll.
        self.roll_i += dt * o.phi_rad * scale
        aileron = clamp(-(0.5 * o.phi_rad + 0.1 * self.roll_i + 0.3 * o.p_rad_s) * scale, -0.5, 0.5)
        rudder = clamp((0.5 * o.r_rad_s - 0.5 * o.beta_rad) * scale, -0.25, 0.25)
        # Speed: one lever, the throttle above its 50 % minimum, the speed brakes below it.
        v_err = o.velocity_cmd_fps - o.velocity_fps
        self.speed_i = clamp(self.speed_i + dt * 0.002 * v_err, -1.0, 1.0)
        lever = clamp(0.01 * v_err + self.speed_i, -1.0, 1.0)
        command = simbus.Command(aileron_rad=aileron, elevator_rad=elevator, rudder_rad=rudder, throttle=max(lever, 0.0), speed_brake=max(-lever, 0.0))
        return command, [math.degrees(gamma_cmd), math.degrees(q_cmd), math.degrees(self.pitch_i), lever]

    def save(self):
        return simbus.Writer().f64(self.pitch_i, self.roll_i, self.speed_i).bytes()

    def restore(self, data):
        r = simbus.Reader(data)
        self.pitch_i, self.roll_i, self.speed_i = r.f64(3)
        r.finish()


if __name__ == "__main__":
    raise SystemExit(simbus.main(PitchHold()))
