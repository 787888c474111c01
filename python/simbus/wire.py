"""The bus's messages as ctypes structures, field for field the `#[repr(C)]` Rust types of
`simbus_shared::bus` and `simbus_shared::interface` (protocol 11), under the same iceoryx2
type names: iceoryx2 refuses a service whose type name, size or alignment differ, and
`python/tests/test_wire.py` checks every field's offset against the layout the Rust side
writes (`shared/tests/fixtures/wire_layout.json`)."""

import ctypes

PROTOCOL_VERSION = 14
MAX_TELEMETRY = 64
MAX_NAME_BYTES = 31
MAX_UNIT_BYTES = 15
CHECKPOINT_BYTES = 16 * 1024
# The most bytes a schedule file may hold (control::design_file::MAX_SCHEDULE_BYTES).
MAX_SCHEDULE_BYTES = 64 << 20
# How every service of a run is sized (shared::bus::SIZINGS): iceoryx2 refuses an opener that
# asks for more than the service's maker gave it. (service, history, buffer, subscribers,
# publishers); checked against the fixture the Rust tests write.
STREAM_BUFFER = 4096
STREAM_SUBSCRIBERS = 4
CONTROLLERS_AT_ONCE = STREAM_SUBSCRIBERS - 1
SIZINGS = {
    "simbus/plant/state": (1, STREAM_BUFFER, STREAM_SUBSCRIBERS, 1),
    "simbus/controller/command": (0, STREAM_BUFFER, STREAM_SUBSCRIBERS, CONTROLLERS_AT_ONCE),
    "simbus/monitor/progress": (1, 4, 8, 2),
    "simbus/controller/checkpoint": (0, 8, 2, CONTROLLERS_AT_ONCE),
    "simbus/plant/checkpoint": (1, 2, 1 + CONTROLLERS_AT_ONCE, 1),
    "simbus/controller/info": (1, 4, 4, CONTROLLERS_AT_ONCE),
}

f64 = ctypes.c_double
u32 = ctypes.c_uint32
u64 = ctypes.c_uint64


class _Named(ctypes.Structure):
    _type_name = ""

    @classmethod
    def type_name(cls):
        return cls._type_name


class Header(_Named):
    _type_name = "simbus::Header"
    _fields_ = [("protocol", u32), ("epoch", u32), ("run_id", u64), ("tick", u64)]


class Observation(_Named):
    """What a controller observes at a tick (radians, rad/s, ft, ft/s, lbf/ft²)."""

    _type_name = "simbus::Observation"
    _fields_ = [("tick", u64)] + [
        (n, f64)
        for n in (
            "t_s", "dt_s", "alpha_rad", "beta_rad", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad",
            "theta_rad", "psi_rad", "velocity_fps", "altitude_ft", "flight_path_rad", "mach",
            "qbar_psf", "velocity_cmd_fps", "altitude_cmd_ft", "velocity_cmd_rate_fps2",
            "altitude_cmd_rate_fps", "latitude_rad", "longitude_rad", "velocity_north_fps",
            "velocity_east_fps", "velocity_down_fps",
        )
    ]


class WireCommand(_Named):
    CHANNELS = 0
    DIRECT = 1
    _type_name = "simbus::WireCommand"
    _fields_ = [("surfaces", u32), ("_pad", u32), ("surface_rad", f64 * 3), ("throttle", f64), ("speed_brake", f64)]


class Telemetry(_Named):
    _type_name = "simbus::Telemetry"
    _fields_ = [("layout", u32), ("len", u32), ("values", f64 * MAX_TELEMETRY)]


class ControlSample(_Named):
    _type_name = "simbus::ControlSample"
    _fields_ = [(n, f64) for n in ("aileron_cmd_deg", "elevator_cmd_deg", "rudder_cmd_deg", "throttle", "speed_brake")] + [("telemetry", Telemetry)]


class PlantSample(_Named):
    _type_name = "simbus::PlantSample"
    _fields_ = (
        [("tick", u64)]
        + [
            (n, f64)
            for n in (
                "t_s", "velocity_fps", "altitude_ft", "velocity_cmd_fps", "altitude_cmd_ft", "mach",
                "qbar_psf", "alpha_deg", "beta_deg", "p_dps", "q_dps", "r_dps", "theta_deg",
                "phi_deg", "left_deg", "right_deg", "rudder_deg",
            )
        ]
        + [("fault_active", u32), ("command_status", u32), ("measured", f64 * 7), ("gust", f64 * 6), ("earth", f64 * 14)]
    )


class PlantState(_Named):
    _type_name = "simbus::PlantState"
    _fields_ = [
        ("header", Header),
        ("kind", u32),
        ("outcome", u32),
        ("previous_applied", u32),
        ("controller_fault", u32),
        ("controller_fault_index", u32),
        ("controller_fault_restart", u32),
        ("controller_fault_s", f64),
        ("observation", Observation),
        ("applied", ControlSample),
        ("sample", PlantSample),
    ]


class ControlCommand(_Named):
    _type_name = "simbus::ControlCommand"
    _fields_ = [("header", Header), ("flags", u32), ("_pad", u32), ("command", WireCommand), ("telemetry", Telemetry)]


class ControllerInfo(_Named):
    _type_name = "simbus::ControllerInfo"
    _fields_ = [
        ("header", Header),
        ("layout", u32),
        ("len", u32),
        ("tag", u64),
        ("name", ctypes.c_uint8 * (MAX_NAME_BYTES + 1)),
        ("names", (ctypes.c_uint8 * (MAX_NAME_BYTES + 1)) * MAX_TELEMETRY),
        ("units", (ctypes.c_uint8 * (MAX_UNIT_BYTES + 1)) * MAX_TELEMETRY),
    ]


class CheckpointHeader(_Named):
    _type_name = "simbus::CheckpointHeader"
    _fields_ = [("header", Header)]


# PlantState.kind
NORMAL, LAST, END = 0, 1, 2
# PlantState.controller_fault, and a crash's restart codes
FAULT_NONE, FAULT_CRASH, FAULT_HANG = 0, 1, 2
RESTARTS = ("warm", "cold", "none")
# ControlCommand.flags
COLD_JOIN, LEAVING = 1, 2

STRUCTS = [Header, Observation, WireCommand, Telemetry, ControlSample, PlantSample, PlantState, ControlCommand, ControllerInfo, CheckpointHeader]


def run_number(run_id: str) -> int:
    """A run id as headers carry it: FNV-1a (64 bit) of the run-id string."""
    h = 0xCBF29CE484222325
    for b in run_id.encode():
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def layout_of(telemetry) -> int:
    """A declaration's layout: FNV-1a (32 bit) over its names and units, never 0."""
    h = 0x811C9DC5
    for name, unit in telemetry:
        for b in name.encode() + b"\0" + unit.encode() + b"\0":
            h = ((h ^ b) * 0x01000193) & 0xFFFFFFFF
    return max(h, 1)
