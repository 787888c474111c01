#!/usr/bin/env python3
"""The paper's controller (Jang, Annaswamy & Lavretsky, sec. III and V) in numpy, on the bus:
the gain schedule read from the JSON that `controller-proc design` (or a run's
`schedule.json`) writes, then the same inner loop, reference model, adaptive law and outer-loop
PIDs as `control::controller` with its default gains. It stands beside the Rust controller as a
check that the law is what docs/controller.md says, written by someone else's hand.

    scripts/run.sh scenarios/paper-elevator-loss.toml --controller-cmd "python3 examples/python/paper_law.py"

(the launcher designs the schedule and names it in SIMBUS_SCHEDULE).

Its checkpoint is its own layout (tagged "jal-py01"), so a warm restart resumes it to the bit;
it cannot take over from the Rust controller's bytes (tagged "jal-v001").
"""

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import simbus  # noqa: E402

D = math.pi / 180.0
LAYOUT = int.from_bytes(b"jal-py01", "little")
# control::controller::ControllerConfig::defaults (docs/controller.md argues each).
GAMMA_X, GAMMA_D, THETA_MAX, CHANNEL_RATES = 1.0, 0.3, 10.0, np.array([0.1, 1.0, 0.1])
SPEED_PID = dict(kp=0.01, ki=0.002, kd=0.0, tau=0.5, lo=0.0, hi=1.0)
ALTITUDE_PID = dict(kp=1.6e-3, ki=1.6e-5, kd=4e-3, tau=0.5, lo=-10.0 * D, hi=10.0 * D)
LIMITS = np.array([30.0 * D, 30.0 * D, 15.0 * D])
THROTTLE_MIN, THROTTLE_MAX = 0.5, 1.0


class Schedule:
    """The operating points on the (V, h) grid and their interpolation: bilinear on full cells,
    barycentric on cells with one corner missing, the nearest covered point outside."""

    def __init__(self, path):
        # Through the SDK: the run's schedule is checked against the one the run began with.
        s = json.loads(simbus.schedule_text(path))["schedule"]
        self.v, self.h = s["grid"]["velocities_fps"], s["grid"]["altitudes_ft"]
        self.points = []
        for p in s["points"]:
            if p is None:
                self.points.append(None)
                continue
            m = lambda key, r, c: np.array(p[key], dtype=float).reshape((r, c), order="F")  # noqa: E731
            self.points.append(dict(x_star=np.array(p["x_star"]), u_star=np.array(p["u_star"]), k=m("k", 5, 3), a_m=m("a_m", 5, 5), p=m("p", 5, 5), b=m("b", 5, 3), throttle=p["trim"]["throttle"]))

    def at(self, iv, ih):
        return self.points[ih * len(self.v) + iv]

    @staticmethod
    def fractional(points, x):
        n = len(points)
        k = next((i for i, p in enumerate(points[1 : n - 1]) if x < p), n - 2)
        return k + (x - points[k]) / (points[k + 1] - points[k])

    def cell_weights(self, i, j, u, w):
        corners = [(i, j, (1.0 - u) * (1.0 - w)), (i + 1, j, u * (1.0 - w)), (i, j + 1, (1.0 - u) * w), (i + 1, j + 1, u * w)]
        present = [self.at(a, b) is not None for a, b, _ in corners]
        if sum(present) == 4:
            return corners
        if sum(present) == 3:
            tri = [(a, b, float(a - i), float(b - j)) for (a, b, _), ok in zip(corners, present) if ok]
            (x1, y1), (x2, y2), (x3, y3) = [(t[2], t[3]) for t in tri]
            det = (y2 - y3) * (x1 - x3) + (x3 - x2) * (y1 - y3)
            l1 = ((y2 - y3) * (u - x3) + (x3 - x2) * (w - y3)) / det
            l2 = ((y3 - y1) * (u - x3) + (x1 - x3) * (w - y3)) / det
            lam = [l1, l2, 1.0 - l1 - l2]
            if all(c >= -1e-12 for c in lam):
                return [(t[0], t[1], max(c, 0.0)) for t, c in zip(tri, lam)]
        return None

    def weights_at(self, x, y):
        nv, nh = len(self.v), len(self.h)
        if not (0.0 <= x <= nv - 1 and 0.0 <= y <= nh - 1):
            return None

        def cells(c, n):
            i = min(int(math.floor(c)), n - 2)
            return [i, i - 1] if c == i and i > 0 else [i]

        for i in cells(x, nv):
            for j in cells(y, nh):
                w = self.cell_weights(i, j, x - i, y - j)
                if w is not None:
                    return w
        return None

    def nearest_covered(self, x, y):
        nv, nh = len(self.v), len(self.h)
        best = [math.inf, 0.0, 0.0]

        def consider(px, py):
            d = (px - x) ** 2 + (py - y) ** 2
            if d < best[0] and self.weights_at(px, py) is not None:
                best[:] = [d, px, py]

        for ih in range(nh):
            for iv in range(nv):
                if self.at(iv, ih) is None:
                    continue
                consider(float(iv), float(ih))
                for dv, dh in ((1, 0), (0, 1), (1, 1), (1, -1)):
                    jv, jh = iv + dv, ih + dh
                    if not (0 <= jv < nv and 0 <= jh < nh) or self.at(jv, jh) is None:
                        continue
                    ax, ay, bx, by = float(iv), float(ih), float(jv), float(jh)
                    t = min(max(((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / ((bx - ax) ** 2 + (by - ay) ** 2), 0.0), 1.0)
                    consider(ax + t * (bx - ax), ay + t * (by - ay))
        return best[1], best[2]

    def interpolate(self, velocity_fps, altitude_ft):
        x, y = self.fractional(self.v, velocity_fps), self.fractional(self.h, altitude_ft)
        w = self.weights_at(x, y)
        if w is None:
            w = self.weights_at(*self.nearest_covered(x, y))
        out = {key: 0.0 for key in ("x_star", "u_star", "k", "a_m", "p", "b", "throttle")}
        for iv, ih, c in w:
            pt = self.at(iv, ih)
            for key in out:
                out[key] = out[key] + pt[key] * c
        return out


def pid_step(g, s, command, measurement, offset, dt):
    """control::pid::step: filtered derivative, conditional-integration anti-windup."""
    error = command - measurement
    if not s["initialised"]:
        s["last_error"], s["initialised"] = error, True
    raw_rate = (error - s["last_error"]) / dt
    s["derivative"] = (g["tau"] * s["derivative"] + dt * raw_rate) / (g["tau"] + dt)
    s["last_error"] = error
    unsaturated = offset + g["kp"] * error + g["ki"] * (s["integral"] + error * dt) + g["kd"] * s["derivative"]
    saturated = min(max(unsaturated, g["lo"]), g["hi"])
    pushing_out = (unsaturated > g["hi"] and error * g["ki"] > 0.0) or (unsaturated < g["lo"] and error * g["ki"] < 0.0)
    if not pushing_out:
        s["integral"] += error * dt
    return saturated


def new_pid():
    return dict(integral=0.0, derivative=0.0, last_error=0.0, initialised=False)


class PaperLaw(simbus.Controller):
    TELEMETRY = [("theta_norm", ""), ("theta_x_norm", ""), ("theta_d_norm", ""), ("e_norm", "rad, rad/s"), ("e_alpha_deg", "deg"), ("u_ad_e_deg", "deg"), ("saturated", "0/1")]

    def __init__(self, schedule, variant="adaptive"):
        self.s, self.variant = schedule, variant
        self.x_m, self.theta = np.zeros(5), np.zeros((8, 3))
        self.speed, self.altitude = new_pid(), new_pid()
        self.initialised = False

    def name(self):
        return {"adaptive": "paper-py", "nominal": "paper-py-nominal", "adaptive-only": "paper-py-adaptive-only"}[self.variant]

    def telemetry(self):
        return self.TELEMETRY

    def step(self, o):
        dt = o.dt_s
        x_meas = np.array([o.alpha_rad, o.beta_rad, o.p_rad_s, o.q_rad_s, o.r_rad_s])
        s = self.s.interpolate(o.velocity_fps, o.altitude_ft)
        x_p = x_meas - s["x_star"]
        if not self.initialised:
            self.x_m, self.initialised = x_p.copy(), True
        e = x_p - self.x_m
        omega = np.concatenate([x_p, np.ones(3)])
        u_nom = s["k"].T @ x_p
        u_ad = self.theta.T @ omega
        u = {"nominal": u_nom, "adaptive": u_nom + u_ad, "adaptive-only": u_ad}[self.variant]
        # Outer loop: a speed lever around the trim throttle (speed brakes below the 50 %
        # minimum), and δe1 from the altitude PID (positive error pitches up: δe1 negative).
        lever = pid_step(SPEED_PID, self.speed, o.velocity_cmd_fps, o.velocity_fps, s["throttle"], dt)
        throttle = min(max(lever, THROTTLE_MIN), THROTTLE_MAX)
        speed_brake = min(max((THROTTLE_MIN - lever) / THROTTLE_MIN, 0.0), 1.0)
        elevator_outer = -pid_step(ALTITUDE_PID, self.altitude, o.altitude_cmd_ft, o.altitude_ft, 0.0, dt)
        u1 = s["u_star"] + u
        aileron = min(max(u1[0], -LIMITS[0]), LIMITS[0])
        elevator = min(max(elevator_outer + u1[1], -LIMITS[1]), LIMITS[1])
        rudder = min(max(u1[2], -LIMITS[2]), LIMITS[2])
        # The adaptive law, with projection beyond θ_max (frozen for the nominal variant).
        theta_norm = np.linalg.norm(self.theta)
        if self.variant != "nominal":
            gamma = np.array([GAMMA_X] * 5 + [GAMMA_D] * 3)
            epb = (e @ s["p"] @ s["b"]) * CHANNEL_RATES
            theta_dot = -np.outer(gamma * omega, epb)
            if theta_norm > THETA_MAX:
                theta_dot -= self.theta * (1.0 - theta_norm / THETA_MAX) ** 2
            self.theta = self.theta + theta_dot * dt
        # The reference model answers the altitude loop's elevator; RK4 with A_m held.
        forcing = s["b"][:, 1] * elevator_outer

        def f(x):
            return s["a_m"] @ x + forcing

        k1 = f(self.x_m)
        k2 = f(self.x_m + k1 * (0.5 * dt))
        k3 = f(self.x_m + k2 * (0.5 * dt))
        k4 = f(self.x_m + k3 * dt)
        self.x_m = self.x_m + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
        saturated = abs(aileron) >= LIMITS[0] - 1e-12 or abs(elevator) >= LIMITS[1] - 1e-12 or abs(rudder) >= LIMITS[2] - 1e-12
        u_ad_e = u_ad[1] if self.variant != "nominal" else 0.0
        values = [np.linalg.norm(self.theta), np.linalg.norm(self.theta[:5]), np.linalg.norm(self.theta[5:]), np.linalg.norm(e), math.degrees(e[0]), math.degrees(u_ad_e), 1.0 if saturated else 0.0]
        command = simbus.Command(aileron_rad=float(aileron), elevator_rad=float(elevator), rudder_rad=float(rudder), throttle=float(throttle), speed_brake=float(speed_brake))
        return command, [float(v) for v in values]

    def save(self):
        w = simbus.Writer().u64(LAYOUT).f64(*self.x_m).f64(*self.theta.ravel())
        for p in (self.speed, self.altitude):
            w.f64(p["integral"], p["derivative"], p["last_error"], 1.0 if p["initialised"] else 0.0)
        return w.f64(1.0 if self.initialised else 0.0).bytes()

    def restore(self, data):
        r = simbus.Reader(data)
        if r.u64() != LAYOUT:
            raise ValueError("not this controller's checkpoint layout (jal-py01)")
        self.x_m, self.theta = np.array(r.f64(5)), np.array(r.f64(24)).reshape(8, 3)
        for p in (self.speed, self.altitude):
            p["integral"], p["derivative"], p["last_error"], init = r.f64(4)
            p["initialised"] = init == 1.0
        self.initialised = r.f64() == 1.0
        r.finish()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--schedule", default=os.environ.get("SIMBUS_SCHEDULE"), help="the gain schedule JSON (controller-proc design --out, or a run's schedule.json; default $SIMBUS_SCHEDULE, which the launcher sets)")
    ap.add_argument("--variant", choices=["adaptive", "nominal", "adaptive-only"], default="adaptive")
    a = ap.parse_args()
    if not a.schedule:
        ap.error("no --schedule and no SIMBUS_SCHEDULE: which gain schedule?")
    # Made inside the SDK's main: a schedule it cannot read is a refusal, said in one line.
    return simbus.main(lambda: PaperLaw(Schedule(a.schedule), a.variant))


if __name__ == "__main__":
    raise SystemExit(main())
