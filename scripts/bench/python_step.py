#!/usr/bin/env python3
"""The Python pitch-hold controller's own compute, per tick: `step` and `save` called as the SDK
calls them, on the observations of a paper-scenario climb (ctypes structures, as the bus hands
them over), 16,001 times, best of five. Prints `python_step_us <µs>`: what scripts/bench-bus.sh
takes off the Python controller's round trip to give the bus's own overhead."""

import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))
sys.path.insert(0, os.path.join(HERE, "..", "..", "examples", "python"))
from pitch_hold import PitchHold  # noqa: E402
from simbus import wire  # noqa: E402

TICKS = 16_001


def observations():
    out = []
    for k in range(TICKS):
        o = wire.Observation()
        t = k * 0.01
        o.tick, o.t_s, o.dt_s = k, t, 0.01
        o.alpha_rad, o.q_rad_s, o.phi_rad, o.p_rad_s = 0.05 + 0.01 * math.sin(t), 0.001 * math.cos(t), 0.002, 0.0
        o.velocity_fps, o.altitude_ft, o.flight_path_rad, o.qbar_psf = 2000 + 28.75 * t, 50_000 + 300 * t, 0.05, 800.0
        o.velocity_cmd_fps, o.altitude_cmd_ft, o.altitude_cmd_rate_fps = 2000 + 28.75 * t, 50_000 + 300 * t, 300.0
        out.append(o)
    return out


def main():
    obs = observations()
    best = math.inf
    for _ in range(5):
        c = PitchHold()
        t0 = time.perf_counter()
        for o in obs:
            c.step(o)
            c.save()
        best = min(best, time.perf_counter() - t0)
    print(f"python_step_us {best / TICKS * 1e6:.2f}")


if __name__ == "__main__":
    main()
