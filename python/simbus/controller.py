"""What a controller is to simbus: a class with `name`, `telemetry`, `step`, `save` and
`restore` — the Python form of the Rust SDK's `Controller` trait, with the same rules."""

import re
import struct
from dataclasses import dataclass
from typing import List, Tuple

from .wire import CHECKPOINT_BYTES, MAX_NAME_BYTES, MAX_TELEMETRY, MAX_UNIT_BYTES

# The trajectory's own columns: a telemetry value may not take one of these names (nor
# `events`, the Rerun event log `control/events`).
FIXED_COLUMNS = (
    "tick t_s velocity_fps altitude_ft velocity_cmd_fps altitude_cmd_ft mach qbar_psf alpha_deg beta_deg "
    "p_dps q_dps r_dps theta_deg phi_deg aileron_cmd_deg elevator_cmd_deg rudder_cmd_deg throttle speed_brake "
    "left_deg right_deg rudder_deg fault_active command_status alpha_measured_deg beta_measured_deg "
    "p_measured_dps q_measured_dps r_measured_dps velocity_measured_fps altitude_measured_ft gust_u_fps "
    "gust_v_fps gust_w_fps gust_p_dps gust_q_dps gust_r_dps psi_deg latitude_deg longitude_deg "
    "ecef_x_ft ecef_y_ft ecef_z_ft velocity_north_fps velocity_east_fps velocity_down_fps gravity_fps2 "
    "air_density_slug_ft3 sound_speed_fps air_pressure_psf air_temperature_degr"
).split()

_TELEMETRY_NAME = re.compile(r"[a-z][a-z0-9_]{0,%d}\Z" % (MAX_NAME_BYTES - 1))
_CONTROLLER_NAME = re.compile(r"[a-z][a-z0-9_-]{0,%d}\Z" % (MAX_NAME_BYTES - 1))


@dataclass
class Command:
    """The command for the step after a tick. Surfaces as channels (aileron, elevator, rudder:
    δa = (δL − δR)/2, δe = (δL + δR)/2) or, with `direct=True`, as the left and right
    stabilizers and the rudder; radians, positive trailing edge down, right aileron up, left
    rudder. Throttle 0 (the XLR-99's 50 % minimum) to 1; speed brake 0 to 1 (of 35°)."""

    aileron_rad: float = 0.0
    elevator_rad: float = 0.0
    rudder_rad: float = 0.0
    throttle: float = 0.0
    speed_brake: float = 0.0
    direct: bool = False
    left_stabilizer_rad: float = 0.0
    right_stabilizer_rad: float = 0.0


class Controller:
    """Subclass this. `step` must be a pure function of the observation and the state `save`
    writes (no clocks, no unseeded randomness) for a warm restart to be bit-identical."""

    def name(self) -> str:
        return "python-controller"

    def telemetry(self) -> List[Tuple[str, str]]:
        """The telemetry it reports, (name, unit), in the order `step` returns the values."""
        return []

    def step(self, obs) -> Tuple[Command, List[float]]:
        """The command for tick `obs.tick` and the telemetry values (one per declared name)."""
        raise NotImplementedError

    def save(self) -> bytes:
        """Its whole state, at most 16 KiB."""
        return b""

    def restore(self, data: bytes) -> None:
        """Takes back what `save` wrote; bytes it cannot read must raise, never be guessed."""
        if data:
            raise ValueError(f"{self.name()}: a checkpoint of {len(data)} bytes, and this controller keeps no state")


def check_declaration(name: str, telemetry) -> None:
    """The rules the plant and the monitor hold a declaration to (as the Rust SDK's
    `check_controller_name` and `check_telemetry`)."""
    if not _CONTROLLER_NAME.match(name):
        raise ValueError(f"controller name {name!r}: 1 to {MAX_NAME_BYTES} bytes of a-z, 0-9, _ and -, starting with a letter")
    if len(telemetry) > MAX_TELEMETRY:
        raise ValueError(f"{len(telemetry)} telemetry values declared: at most {MAX_TELEMETRY}")
    seen = set()
    for i, (n, unit) in enumerate(telemetry):
        if not _TELEMETRY_NAME.match(n):
            raise ValueError(f"telemetry[{i}] = {n!r}: a name is 1 to {MAX_NAME_BYTES} bytes of a-z, 0-9 and _, starting with a letter")
        if len(unit.encode()) > MAX_UNIT_BYTES or any(ord(ch) < 32 or ord(ch) == 127 for ch in unit):
            raise ValueError(f"telemetry[{i}] unit {unit!r}: at most {MAX_UNIT_BYTES} bytes of printable text")
        if n in FIXED_COLUMNS or n == "events":
            raise ValueError(f"telemetry {n!r} is a column trajectory.csv already has (the plant's or the command's) or the Rerun event log control/events: choose another name")
        if n in seen:
            raise ValueError(f"telemetry {n!r} declared twice")
        seen.add(n)


class Writer:
    """Little-endian numbers into a checkpoint, as the Rust SDK's `Writer` (floats keep their bits)."""

    def __init__(self):
        self._parts = []
        self._len = 0

    def _put(self, b: bytes):
        if self._len + len(b) > CHECKPOINT_BYTES:
            raise ValueError(f"checkpoint: {self._len + len(b)} bytes needed, at most {CHECKPOINT_BYTES}")
        self._parts.append(b)
        self._len += len(b)
        return self

    def f64(self, *values):
        return self._put(struct.pack("<%dd" % len(values), *values))

    def u64(self, v: int):
        return self._put(struct.pack("<Q", v))

    def bytes(self) -> bytes:
        return b"".join(self._parts)


class Reader:
    """Reads what a `Writer` wrote; short or trailing bytes raise."""

    def __init__(self, data: bytes):
        self._data, self._at = data, 0

    def _take(self, n: int) -> bytes:
        if self._at + n > len(self._data):
            raise ValueError(f"checkpoint: {n} bytes wanted at byte {self._at} of {len(self._data)}: shorter than the state it should hold")
        b = self._data[self._at : self._at + n]
        self._at += n
        return b

    def f64(self, count: int = 1):
        v = struct.unpack("<%dd" % count, self._take(8 * count))
        return v[0] if count == 1 else list(v)

    def u64(self) -> int:
        return struct.unpack("<Q", self._take(8))[0]

    def finish(self) -> None:
        if self._at != len(self._data):
            raise ValueError(f"checkpoint: {self._at} of {len(self._data)} bytes read, the rest left over: another layout")
