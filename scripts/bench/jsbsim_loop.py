#!/usr/bin/env python3
"""Wall-clock cost of JSBSim's X-15 through its Python module, for comparison.

160 s of simulated time at dt = 1/120 s (19,200 frames), the length and rate of
the paper's scenario (reference design.md). Model: JSBSim (`pip install
jsbsim`), aircraft/X15/X15.xml with its FCS (pitch/roll/yaw dampers) and the
X15ap.xml autopilot, engine/XLR99.xml.

Initial condition: like JSBSim's scripts/x153.xml, i.e. aircraft/X15/reset01.xml
(40,000 ft, u 750 ft/s, w 100 ft/s, lat 33, lon -110, heading 260) with the
tanks that script loads (LOX 9,400 lb, NH3 8,236 lb, H2O2 12 lb).
Engine: ON at full throttle from t = 0 (so propulsion, propellant burn and the
moving CG are exercised; the XLR-99 burns out after about 90 s and the rest is
a coast). FCS: normal, with the autopilot holding pitch 10 deg and wings level,
so the flight stays in the air for the whole 160 s.

With --aircraft f16, JSBSim's own F-16 (aircraft/f16, its FCS: the stability augmentation and
the g/roll-rate command laws) instead, paired with simbus's F-16 closed loop: 120 s at
dt = 0.01 s (12,000 frames, scenarios/f16-climb-elevator-loss.toml's length and rate), trimmed
level (simulation/do_simple_trim = 1) at 10,000 ft and 600 ft/s over Kitty Hawk heading 45°,
its engine running at the trim's throttle, the stick centred.

With --bare the autopilot stays off (the FCS dampers of the model still run): JSBSim's bare
X-15 loop, the reference of simbus's in-process speed target.

Only the 19,200 fdm.run() calls are timed: loading the model and run_ic are
outside the timer. Five runs, each on a freshly loaded model. Output: a table,
then `jsbsim_version <v>` and `jsbsim_steps_per_s <median>`.

The machine has 2 cores and other work (a cargo build) may be running: the
load average is printed with the result so the number can be judged.
"""

import argparse
import os
import statistics
import time

# JSBSim prints a start-up banner on stdout unless this is set before the
# first FGFDMExec is created (set_debug_level comes too late for it).
os.environ.setdefault("JSBSIM_DEBUG", "0")

import jsbsim  # noqa: E402

DT = 1.0 / 120.0
SIM_TIME_S = 160.0
N_STEPS = int(round(SIM_TIME_S / DT))  # 19,200
RUNS = 5


F16_DT = 0.01
F16_STEPS = 12_000


def prepared_f16():
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    if not fdm.load_model("f16"):
        raise SystemExit("could not load f16")
    fdm.set_dt(F16_DT)
    for prop, value in [("ic/h-sl-ft", 10000.0), ("ic/vt-fps", 600.0), ("ic/gamma-deg", 0.0), ("ic/psi-true-deg", 45.0), ("ic/lat-geod-deg", 36.01916667), ("ic/long-gc-deg", -75.67444444)]:
        fdm[prop] = value
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["simulation/do_simple_trim"] = 1
    return fdm


def prepared_model(bare):
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    if not fdm.load_model("X15"):
        raise SystemExit("could not load X15")
    fdm.set_dt(DT)
    fdm.load_ic("reset01", True)  # aircraft/X15/reset01.xml
    fdm["propulsion/tank[0]/contents-lbs"] = 9400.0
    fdm["propulsion/tank[1]/contents-lbs"] = 8236.0
    fdm["propulsion/tank[2]/contents-lbs"] = 12.0
    fdm["simulation/gravitational-torque"] = 1  # as x153.xml sets it
    fdm.run_ic()
    fdm["fcs/throttle-cmd-norm"] = 1.0
    if not bare:
        fdm["ap/pitch-target-deg"] = 10.0
        fdm["ap/pitch-hold"] = 1
        fdm["ap/roll-hold"] = 1
    return fdm


def timed_run(bare, f16=False):
    fdm = prepared_f16() if f16 else prepared_model(bare)
    run = fdm.run
    t0 = time.perf_counter()
    for _ in range(F16_STEPS if f16 else N_STEPS):
        run()
    wall = time.perf_counter() - t0
    state = {
        "sim_time_s": fdm["simulation/sim-time-sec"],
        "h_ft": fdm["position/h-sl-ft"],
        "mach": fdm["velocities/mach"],
        "thrust_lb": fdm["propulsion/engine/thrust-lbs"],
        "weight_lb": fdm["inertia/weight-lbs"],
    }
    return wall, state


def main():
    parser = argparse.ArgumentParser(description="JSBSim's X-15 through its Python module, timed")
    parser.add_argument("--bare", action="store_true", help="no autopilot: the model's own FCS only")
    parser.add_argument("--aircraft", choices=["X15", "f16"], default="X15", help="JSBSim's X-15 (default) or its F-16")
    args = parser.parse_args()
    bare = args.bare
    if args.aircraft == "f16":
        return main_f16()
    what = "FCS only (bare)" if bare else "FCS + autopilot (pitch 10 deg, wings level)"
    print(f"JSBSim {jsbsim.__version__}: X15, {N_STEPS} steps of {DT:.6f} s ({SIM_TIME_S:.0f} s simulated), "
          f"engine on (full throttle), {what}")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  (cores: {os.cpu_count()})")
    print(f"{'run':>3} {'wall s':>9} {'steps/s':>10} {'x real time':>11}  end state")
    rates = []
    for i in range(1, RUNS + 1):
        wall, st = timed_run(bare)
        rate = N_STEPS / wall
        rates.append(rate)
        print(f"{i:>3} {wall:>9.4f} {rate:>10.0f} {SIM_TIME_S / wall:>11.1f}  "
              f"t {st['sim_time_s']:.2f} s, h {st['h_ft']:.0f} ft, M {st['mach']:.2f}, "
              f"thrust {st['thrust_lb']:.0f} lb, W {st['weight_lb']:.0f} lb")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"jsbsim_version {jsbsim.__version__}")
    print(f"jsbsim_steps_per_s {statistics.median(rates):.0f}")


def main_f16():
    print(f"JSBSim {jsbsim.__version__}: f16, {F16_STEPS} steps of {F16_DT} s ({F16_STEPS * F16_DT:.0f} s simulated), trimmed level at 10,000 ft, 600 ft/s, its FCS")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  (cores: {os.cpu_count()})")
    print(f"{'run':>3} {'wall s':>9} {'steps/s':>10} {'x real time':>11}  end state")
    rates = []
    for i in range(1, RUNS + 1):
        wall, st = timed_run(False, f16=True)
        rate = F16_STEPS / wall
        rates.append(rate)
        print(f"{i:>3} {wall:>9.4f} {rate:>10.0f} {F16_STEPS * F16_DT / wall:>11.1f}  t {st['sim_time_s']:.2f} s, h {st['h_ft']:.0f} ft, M {st['mach']:.2f}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"jsbsim_version {jsbsim.__version__}")
    print(f"jsbsim_f16_steps_per_s {statistics.median(rates):.0f}")


if __name__ == "__main__":
    main()
