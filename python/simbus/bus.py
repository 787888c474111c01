"""A Python controller on the bus: `run(controller)` joins a run's domain, declares the
controller, and answers every tick of the plant until the run ends — as the Rust SDK's
`simbus_controller::bus::run` does, step for step: the state awaited (an iceoryx2 WaitSet with
a deadline, never a busy spin), the checkpoint sent before the command, the plant's process
faults acted out, a restart resumed from the plant's echoed checkpoint, a takeover under a new
epoch."""

import ctypes
import json
import os
import sys
import time
from dataclasses import dataclass
from typing import Optional

import iceoryx2 as iox2

from . import wire
from .controller import Command, Controller, check_declaration

POLL = iox2.Duration.from_millis(20)
# How long a joining controller looks for the plant's echoed checkpoint (five poll periods).
ECHO_WAIT_S = 0.1
ROOT = "/tmp/simbus"


@dataclass
class Options:
    run_id: str
    cold: bool = False
    takeover: bool = False
    plant_timeout_s: float = 5.0
    restarted: bool = False
    status: Optional[str] = None
    protocol: Optional[int] = None

    @staticmethod
    def from_env(env=os.environ) -> "Options":
        """What a launcher's `--controller-cmd` is given (the Rust SDK's `Options::from_env`)."""
        run_id = env.get("SIMBUS_RUN_ID")
        if not run_id:
            raise ValueError("SIMBUS_RUN_ID is not set: a controller on the bus needs its run's id (the launcher sets it)")
        if not (0 < len(run_id) <= 24 and all(c.islower() or c.isdigit() or c == "-" for c in run_id)):
            raise ValueError(f"SIMBUS_RUN_ID = {run_id!r}: use 1 to 24 characters of a-z, 0-9 and '-'")

        def flag(k):
            v = env.get(k, "")
            if v not in ("", "0", "1"):
                raise ValueError(f"{k} = {v!r}: 1 or 0")
            return v == "1"

        o = Options(run_id, cold=flag("SIMBUS_COLD"), takeover=flag("SIMBUS_TAKEOVER"), restarted=flag("SIMBUS_RESTARTED"))
        o.status = env.get("SIMBUS_STATUS") or None
        if "SIMBUS_PLANT_TIMEOUT_S" in env:
            o.plant_timeout_s = float(env["SIMBUS_PLANT_TIMEOUT_S"])
            if not o.plant_timeout_s > 0:
                raise ValueError(f"SIMBUS_PLANT_TIMEOUT_S = {env['SIMBUS_PLANT_TIMEOUT_S']!r}: a number of seconds above 0")
        if "SIMBUS_PROTOCOL" in env:
            o.protocol = int(env["SIMBUS_PROTOCOL"])
        return o


def write_status(path: Optional[str], status: dict) -> None:
    """The process's status for its launcher (`simbus_shared::status::ProcessStatus`), replaced
    atomically."""
    if not path:
        return
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(status, f)
    os.replace(tmp, path)


def _config(run_id: str):
    cfg = iox2.config.default()
    cfg.global_cfg.prefix = iox2.FileName.new(f"sb{run_id}_")
    cfg.global_cfg.root_path = iox2.Path.new(f"{ROOT}/{run_id}/")
    return cfg


class _Ports:
    """The controller's services and ports, opened with the settings the Rust processes open
    them with (`simbus_shared::bus::Membership::join`): iceoryx2 checks every opener's against
    the creator's."""

    def __init__(self, run_id: str, takeover: bool):
        self.cfg = _config(run_id)
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new("simbus-controller"))
            .config(self.cfg)
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        # What crashed nodes left behind (a controller restarted after a crash finds its
        # predecessor's ports there otherwise).
        self.node.try_cleanup_dead_nodes()
        if not takeover and self.others_named("simbus-controller") > 0:
            raise RuntimeError(f"run {run_id} already has a live controller: not joining beside it (to replace it, take over: SIMBUS_TAKEOVER=1)")

        def service(name):
            return self.node.service_builder(iox2.ServiceName.new(name))

        self.state = service("simbus/plant/state").publish_subscribe(wire.PlantState).history_size(1).subscriber_max_buffer_size(4096).max_subscribers(8).max_publishers(1).open_or_create()
        self.command = service("simbus/controller/command").publish_subscribe(wire.ControlCommand).subscriber_max_buffer_size(4096).max_subscribers(8).max_publishers(2).open_or_create()
        self.state_event = service("simbus/plant/state").event().open_or_create()
        self.command_event = service("simbus/controller/command").event().open_or_create()
        checkpoint = iox2.Slice[ctypes.c_uint8]
        self.controller_checkpoint = service("simbus/controller/checkpoint").publish_subscribe(checkpoint).user_header(wire.CheckpointHeader).subscriber_max_buffer_size(8).max_subscribers(2).max_publishers(2).open_or_create()
        self.plant_checkpoint = service("simbus/plant/checkpoint").publish_subscribe(checkpoint).user_header(wire.CheckpointHeader).history_size(1).subscriber_max_buffer_size(2).max_subscribers(3).max_publishers(1).open_or_create()
        self.info = service("simbus/controller/info").publish_subscribe(wire.ControllerInfo).history_size(1).subscriber_max_buffer_size(4).max_subscribers(4).max_publishers(2).open_or_create()

    def _nodes(self):
        """(alive, id, name) of each node in the domain; name None when it cannot be read."""
        for state in iox2.Node.list(iox2.ServiceType.Ipc, self.cfg):
            if isinstance(state, iox2.NodeState.Dead):
                yield False, None, None
                continue
            view = getattr(state, "_0", None)
            details = getattr(view, "details", None)
            name = details.name.as_str() if details is not None else None
            yield True, getattr(view, "id", None), name

    def others_named(self, name: str) -> int:
        """Alive nodes of that name besides this one."""
        me = self.node.id
        return sum(1 for alive, node_id, n in self._nodes() if alive and n == name and node_id != me)

    def present(self, name: str) -> bool:
        """Whether a node of that name is there and not known dead (one whose details cannot be
        read counts as there, as on the Rust side)."""
        return any(alive and (n is None or n == name) for alive, _, n in self._nodes())


def _info(run: int, name: str, telemetry) -> "wire.ControllerInfo":
    m = wire.ControllerInfo()
    m.header = wire.Header(wire.PROTOCOL_VERSION, 0, run, 0)
    m.layout, m.len = wire.layout_of(telemetry), len(telemetry)
    ctypes.memmove(m.name, name.encode(), len(name.encode()))
    for i, (n, u) in enumerate(telemetry):
        ctypes.memmove(m.names[i], n.encode(), len(n.encode()))
        ctypes.memmove(m.units[i], u.encode(), len(u.encode()))
    return m


def _wire_command(c: Command) -> "wire.WireCommand":
    w = wire.WireCommand()
    if c.direct:
        w.surfaces = wire.WireCommand.DIRECT
        w.surface_rad[:] = [c.left_stabilizer_rad, c.right_stabilizer_rad, c.rudder_rad]
    else:
        w.surfaces = wire.WireCommand.CHANNELS
        w.surface_rad[:] = [c.aileron_rad, c.elevator_rad, c.rudder_rad]
    w.throttle, w.speed_brake = c.throttle, c.speed_brake
    return w


class _Runner:
    def __init__(self, controller: Controller, o: Options):
        self.c, self.o = controller, o
        self.tag = controller.name()
        self.telemetry = [(str(n), str(u)) for n, u in controller.telemetry()]
        check_declaration(self.tag, self.telemetry)
        self.layout = wire.layout_of(self.telemetry)
        self.run = wire.run_number(o.run_id)
        self.p = _Ports(o.run_id, o.takeover)
        p = self.p
        self.info_pub = p.info.publisher_builder().create()
        self.info_pub.send_copy(_info(self.run, self.tag, self.telemetry))
        # The echo's subscriber before the state's: the plant hands a newcomer both histories at
        # once, and the state (which wakes this process) must not come before the checkpoint.
        self.echo = p.plant_checkpoint.subscriber_builder().buffer_size(2).history_request(1).create()
        self.states = p.state.subscriber_builder().buffer_size(4).create()
        self.listener = p.state_event.listener_builder().create()
        self.command_pub = p.command.publisher_builder().create()
        self.notifier = p.command_event.notifier_builder().create()
        self.checkpoint_pub = p.controller_checkpoint.publisher_builder().initial_max_slice_len(wire.CHECKPOINT_BYTES).create()
        self.waitset = iox2.WaitSetBuilder.new().signal_handling_mode(iox2.SignalHandlingMode.Disabled).create(iox2.ServiceType.Ipc)
        self.guard = self.waitset.attach_deadline(self.listener, POLL)
        self.last_echo = None  # (header, bytes)
        self.expected = None
        self.epoch = None
        self.joined_cold = False
        self.first_tick = None

    def log(self, text: str) -> None:
        print(f"{self.tag}: {text}", file=sys.stderr, flush=True)

    def wait(self) -> None:
        self.waitset.wait_and_process()
        while self.listener.try_wait():
            pass

    def latest(self):
        latest = None
        while True:
            s = self.states.receive()
            if s is None:
                return latest
            st = wire.PlantState.from_buffer_copy(s.payload().contents)
            s.delete()
            h = st.header
            if h.protocol != wire.PROTOCOL_VERSION or h.run_id != self.run:
                self.log(f"refused a plant state: protocol {h.protocol}, run {h.run_id:#x}")
                continue
            latest = st

    def echo_of(self, k: int):
        while True:
            s = self.echo.receive()
            if s is None:
                break
            h = wire.Header.from_buffer_copy(s.user_header().contents.header)
            self.last_echo = (h, bytes(s.payload().as_memory_view()))
            s.delete()
        if self.last_echo is None:
            return None
        h, data = self.last_echo
        ok = h.tick + 1 == k and h.run_id == self.run and h.protocol == wire.PROTOCOL_VERSION
        return self.last_echo if ok else None

    def restore(self, echo) -> None:
        h, data = echo
        try:
            self.c.restore(data)
        except Exception as e:
            raise RuntimeError(f"the checkpoint of tick {h.tick}: {e}") from e

    def join(self, k: int, epoch: int) -> bool:
        """The first tick: fresh at 0; from the running controller's checkpoint on a takeover;
        from the plant's echo when restarted; cold when asked or when there is none. False: wait
        for a later state (a takeover whose echo has not come)."""
        o = self.o
        if self.expected is not None or k == 0:
            if o.takeover and self.expected is None:
                self.log(f"taking over at tick {k} under epoch {epoch}")
            return True
        if o.takeover and not o.cold:
            e = self.echo_of(k)
            if e is None:
                return False
            self.restore(e)
            self.log(f"taking over at tick {k} under epoch {epoch}, from the running controller's checkpoint of tick {e[0].tick}")
        elif o.cold:
            self.log(f"joined at tick {k} cold (as asked)")
            self.joined_cold = True
        else:
            started = time.monotonic()
            e = self.echo_of(k)
            while e is None and time.monotonic() - started < ECHO_WAIT_S:
                time.sleep(0.001)
                e = self.echo_of(k)
            if e is not None:
                self.restore(e)
                self.log(f"resumed at tick {k} from the checkpoint of tick {e[0].tick}")
            else:
                self.log(f"joined at tick {k} cold (the plant holds no checkpoint for tick {k - 1})")
                self.joined_cold = True
        return True

    def act(self, st, k: int) -> None:
        """The process fault the plant passes on at tick k (a restarted process skips the one at
        its first tick: its predecessor acted it)."""
        if st.controller_fault == wire.FAULT_NONE or (self.o.restarted and k <= self.first_tick):
            return
        i = st.controller_fault_index
        if st.controller_fault == wire.FAULT_CRASH:
            restart = wire.RESTARTS[st.controller_fault_restart]
            self.log(f"scheduled crash: fault[{i}] at tick {k}; {restart} restart after {st.controller_fault_s} s")
            write_status(self.o.status, {"state": "scheduled-crash", "fault": i, "tick": k, "restart": restart, "after_s": st.controller_fault_s})
            os.abort()
        elif st.controller_fault == wire.FAULT_HANG:
            self.log(f"scheduled hang: fault[{i}] tick {k} for {st.controller_fault_s} s")
            time.sleep(st.controller_fault_s)
            self.log(f"hang over (fault[{i}])")
        else:
            raise RuntimeError(f"PlantState.controller_fault = {st.controller_fault} is not a code of this protocol (version {wire.PROTOCOL_VERSION})")

    def answer(self, st, k: int, epoch: int) -> None:
        command, values = self.c.step(st.observation)
        values = list(values)
        if len(values) != len(self.telemetry):
            raise RuntimeError(f"step returned {len(values)} telemetry values for {len(self.telemetry)} declared")
        header = wire.Header(self.o.protocol if self.o.protocol is not None else wire.PROTOCOL_VERSION, epoch, self.run, k)
        data = self.c.save()
        if len(data) > wire.CHECKPOINT_BYTES:
            raise RuntimeError(f"checkpoint of {len(data)} bytes: at most {wire.CHECKPOINT_BYTES}")
        # The checkpoint first: the plant takes it when the command comes.
        sample = self.checkpoint_pub.loan_slice_uninit(len(data))
        sample.user_header().contents.header = header
        if data:
            ctypes.memmove(sample.payload_ptr, data, len(data))
        sample.assume_init().send()
        msg = wire.ControlCommand()
        msg.header, msg.flags, msg.command = header, wire.COLD_JOIN if self.joined_cold else 0, _wire_command(command)
        msg.telemetry.layout, msg.telemetry.len = self.layout, len(values)
        msg.telemetry.values[: len(values)] = values
        self.command_pub.send_copy(msg)
        self.notifier.notify()

    def serve(self) -> str:
        silent_since = time.monotonic()
        while True:
            self.wait()
            # A monitor or plant that subscribed since gets the declaration from the history now.
            self.info_pub.update_connections()
            st = self.latest()
            if st is None:
                if time.monotonic() - silent_since > self.o.plant_timeout_s and not self.p.present("simbus-plant"):
                    raise RuntimeError(f"the plant is gone (no state for {self.o.plant_timeout_s:.1f} s and no plant node)")
                continue
            silent_since = time.monotonic()
            if st.kind == wire.END:
                return f"run over after tick {max(st.header.tick - 1, 0)}"
            if st.kind not in (wire.NORMAL, wire.LAST):
                raise RuntimeError(f"PlantState.kind = {st.kind} is not a code of this protocol (version {wire.PROTOCOL_VERSION})")
            k = st.header.tick
            if self.epoch is not None and st.header.epoch > self.epoch:
                return f"superseded at tick {k} by a controller of epoch {st.header.epoch}"
            if self.expected is not None and k < self.expected:
                continue
            if self.epoch is None:
                self.epoch = st.header.epoch + (1 if self.o.takeover else 0)
            if not self.join(k, self.epoch):
                continue
            if self.first_tick is None:
                self.first_tick = k
            self.act(st, k)
            self.answer(st, k, self.epoch)
            self.expected = k + 1


def run(controller: Controller, options: Optional[Options] = None) -> str:
    """Serves a run until the plant says it is over; returns how it ended."""
    return _Runner(controller, options or Options.from_env()).serve()


def main(controller: Controller, options: Optional[Options] = None) -> int:
    """A controller process's whole work (the Rust SDK's `bus::main`): its status kept for the
    launcher, its end or its error on stderr; 0 when it served the run, 2 when it could not."""
    tag = controller.name()
    status = None
    try:
        o = options or Options.from_env()
        status = o.status
        write_status(status, {"state": "starting"})
        how = run(controller, o)
    except Exception as e:  # noqa: BLE001 - every failure is reported the same way
        write_status(status, {"state": "failed", "reason": f"{tag}: {e}"})
        print(f"{tag}: error: {e}", file=sys.stderr, flush=True)
        return 2
    write_status(status, {"state": "finished", "how": how})
    print(f"{tag}: {how}", file=sys.stderr, flush=True)
    return 0
