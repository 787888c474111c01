"""A Python controller on the bus: `run(controller)` joins a run's domain, declares the
controller, and answers every tick of the plant until the run ends — as the Rust SDK's
`simbus_controller::bus::run` does, step for step: the state awaited (an iceoryx2 WaitSet with
a deadline, never a busy spin), the checkpoint sent before the command, the plant's process
faults acted out, a restart resumed from the plant's echoed checkpoint, a takeover under a new
epoch."""

import ctypes
import fcntl
import hashlib
import json
import os
import re
import signal
import stat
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
SHM = "/dev/shm"
# This user's runs' domains (`simbus_shared::bus::root`): on tmpfs, one folder a user.
ROOT = f"{SHM}/simbus-{os.getuid()}"
# A duration's range, s (`simbus_shared::args::SECONDS_RANGE`).
SECONDS_RANGE = (1e-3, 1e6)
# The exits of a controller process (`simbus_shared::status::RunExit` codes).
EXIT_REFUSED, EXIT_FAILED, EXIT_PROTOCOL = 2, 4, 6


class Failure(Exception):
    """A controller's failure and the exit it means (EXIT_REFUSED before its first answer,
    EXIT_FAILED after it, EXIT_PROTOCOL for a plant of another protocol)."""

    def __init__(self, exit_code: int, message: str):
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class Options:
    run_id: str
    cold: bool = False
    takeover: bool = False
    plant_timeout_s: float = 5.0
    restarted: bool = False
    status: Optional[str] = None
    protocol: Optional[int] = None
    tag: Optional[int] = None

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
            lo, hi = SECONDS_RANGE
            v = env["SIMBUS_PLANT_TIMEOUT_S"]
            # A number as the Rust SDK reads one (`shared::args`: Rust's f64 syntax, the spaces
            # around it trimmed): Python's float() would also take "1_0", which Rust refuses.
            if not _RUST_FLOAT.fullmatch(v.strip()):
                raise ValueError(f"SIMBUS_PLANT_TIMEOUT_S = {v!r} is not a number")
            o.plant_timeout_s = float(v)
            if not lo <= o.plant_timeout_s <= hi:
                raise ValueError(f"SIMBUS_PLANT_TIMEOUT_S = {v}: a number of seconds from {lo} to at most {hi:g}")
        if "SIMBUS_PROTOCOL" in env:
            v = env["SIMBUS_PROTOCOL"]
            if not (v.isdigit() and v.isascii() and int(v) < 2**32):
                raise ValueError(f"SIMBUS_PROTOCOL = {v!r}: a protocol version number, 0 to {2**32 - 1}")
            o.protocol = int(v)
        # Set but empty is refused too: a command line that blanks the launcher's tag would fly
        # as an intruder, its commands ignored.
        if "SIMBUS_CONTROLLER_TAG" in env:
            v = env["SIMBUS_CONTROLLER_TAG"]
            if not (0 < len(v) <= 16 and all(c in "0123456789abcdefABCDEF" for c in v)) or int(v, 16) == 0:
                raise ValueError(f"SIMBUS_CONTROLLER_TAG = {v!r}: 1 to 16 hex digits, not all 0")
            o.tag = int(v, 16)
        return o


# Rust's f64 syntax (`str::parse::<f64>`): digits with an optional point and exponent, or
# inf/infinity/nan, with an optional sign; no underscores, no spaces.
_RUST_FLOAT = re.compile(r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|(?i:inf|infinity|nan))")


def schedule_text(path: Optional[str] = None) -> str:
    """The text of the run's gain schedule: `path`, else $SIMBUS_SCHEDULE (which the launcher
    sets). The run's own schedule is checked against $SIMBUS_SCHEDULE_SHA256, the SHA-256 the
    launcher checked it with: a controller (a restarted one above all) flies the schedule the run
    began with, or none — an edited file is refused naming it."""
    path = path or os.environ.get("SIMBUS_SCHEDULE")
    if not path:
        raise ValueError("no schedule given and SIMBUS_SCHEDULE is not set: which gain schedule?")
    # As the Rust side reads every input: a regular file only (opened without blocking, so that
    # a FIFO is refused, not waited on), at most the schedule's limit read.
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ValueError(f"{path}: is not a regular file (a FIFO, a device or a folder): a schedule is read from a regular file")
    with os.fdopen(fd, "rb") as f:
        data = f.read(wire.MAX_SCHEDULE_BYTES + 1)
    if len(data) > wire.MAX_SCHEDULE_BYTES:
        raise ValueError(f"{path}: larger than {wire.MAX_SCHEDULE_BYTES} bytes, the most a schedule file may hold")
    expected = os.environ.get("SIMBUS_SCHEDULE_SHA256")
    if expected and os.environ.get("SIMBUS_SCHEDULE") and os.path.abspath(path) == os.path.abspath(os.environ["SIMBUS_SCHEDULE"]):
        got = hashlib.sha256(data).hexdigest()
        if got != expected:
            raise ValueError(f"{path}: changed since the run began (its SHA-256 is {got}, the run's {expected}): every process of a run flies the files the launcher checked; restore the file or fly a new run")
    return data.decode("utf-8")


def write_status(path: Optional[str], status: dict) -> None:
    """The process's status for its launcher (`simbus_shared::status::ProcessStatus`), replaced
    atomically."""
    if not path:
        return
    # Never through a link planted in the run folder: not at the status folder, not at the
    # temporary (it would write the user's file where it leads).
    folder = os.path.dirname(path)
    if folder and os.path.islink(folder):
        return
    tmp = f"{path}.tmp{os.getpid()}"
    if os.path.islink(tmp):
        os.unlink(tmp)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o644)
    with os.fdopen(fd, "w") as f:
        json.dump(status, f)
    os.replace(tmp, path)


# The endings of the files iceoryx2 0.10 makes (`simbus_shared::bus::domain`'s, read there from
# iceoryx2's configuration; tests/test_bus_names.py holds this list and the rule below to the
# fixture the Rust side writes).
IOX2_SUFFIXES = (
    ".data", ".service", ".dynamic", ".connection", ".event", ".blackboard_mgmt", ".blackboard_data",
    ".type_definition", ".node_monitor", ".details", ".service_tag", ".port_tag", ".global_mgmt",
    ".event_mgmt", ".node_monitor_owner_lock", ".node_monitor_context",
)
_HEX40 = re.compile(r"[0-9a-f]{40}\Z")
_DECIMAL = re.compile(r"[0-9]+\Z")


def made_by_iceoryx2(name: str, prefix: str) -> bool:
    """Whether `name` is a file iceoryx2 makes for the run of `prefix`
    (`simbus_shared::bus::domain::made_by_iceoryx2`): the prefix, a service's hash (40 hex
    digits) or a node's or port's id (decimal), what iceoryx2 adds, then one of its suffixes. A
    user's `sb<run>_notes.txt` is none of them."""
    if not name.startswith(prefix):
        return False
    rest = name[len(prefix):]
    if rest == "node.details":
        return True
    suffixes = [x for x in IOX2_SUFFIXES if len(rest) > len(x) and rest.endswith(x)]
    if not suffixes:
        return False
    stem = rest[: len(rest) - len(max(suffixes, key=len))]
    first, *tail = stem.split("_")
    if _HEX40.match(first):
        # `<hash>`, `<hash>_<port>…`, or the global management segment `<hash>_node.<version>`.
        if all(_DECIMAL.match(t) for t in tail):
            return True
        if tail and tail[0].startswith("node."):
            parts = [tail[0][len("node."):]] + tail[1:]
            return all(_DECIMAL.match(x) for part in parts for x in part.split("."))
        return False
    return bool(_DECIMAL.match(first)) and not tail


def _run_files(run_id: str):
    """What iceoryx2 made for the run (files, then the folders they leave, deepest first) and
    what else is there (never removed: a user's), as `simbus_shared::bus::domain::run_files`
    finds them; links are never followed."""
    import stat as st

    prefix = f"sb{run_id}_"
    made, foreign, folders = [], [], []
    for name in sorted(os.listdir(SHM)):
        path = f"{SHM}/{name}"
        if st.S_ISREG(os.lstat(path).st_mode) and made_by_iceoryx2(name, prefix):
            made.append(path)

    def walk(folder: str, depth: int) -> None:
        folders.append(folder)
        for name in sorted(os.listdir(folder)):
            path = f"{folder}/{name}"
            mode = os.lstat(path).st_mode
            ours_dir = (depth == 0 and name in ("nodes", "services")) or (
                depth == 1 and _DECIMAL.match(name) is not None and os.path.basename(folder) == "nodes"
            )
            if st.S_ISDIR(mode) and ours_dir:
                walk(path, depth + 1)
            elif (st.S_ISREG(mode) or (st.S_ISSOCK(mode) and name.endswith(".event"))) and made_by_iceoryx2(name, prefix):
                made.append(path)
            else:
                foreign.append(path)

    domain = f"{ROOT}/{run_id}"
    try:
        if st.S_ISDIR(os.lstat(domain).st_mode):
            walk(domain, 0)
        else:
            foreign.append(domain)
    except FileNotFoundError:
        pass
    return made + folders[::-1], foreign


def _remove_run_resources(run_id: str) -> None:
    """Removes what iceoryx2 made for the run, and the folders that leaves empty; a user's files
    (and the folders that hold them) stay."""
    made, _foreign = _run_files(run_id)
    for path in made:
        try:
            if os.path.isdir(path) and not os.path.islink(path):
                os.rmdir(path)
            else:
                os.remove(path)
        except (FileNotFoundError, OSError):
            pass


def _bus_root() -> str:
    """This user's bus root, made owner-only (0700) whatever the umask; one that is a link, of
    another owner or writable by others is refused: another user could replace a run's files."""
    import stat as st

    try:
        os.mkdir(ROOT, 0o700)
    except FileExistsError:
        pass
    info = os.lstat(ROOT)
    if not st.S_ISDIR(info.st_mode):
        raise RuntimeError(f"{ROOT}: not a folder (a link?): the bus root must be this user's own folder; remove it")
    if info.st_uid != os.getuid():
        raise RuntimeError(f"{ROOT}: owned by uid {info.st_uid}, not this user ({os.getuid()}): remove it")
    if info.st_mode & 0o077:
        os.chmod(ROOT, 0o700)
    return ROOT


class _RunHold:
    """The process's hold on its run (`simbus_shared::bus::RunHold`): a shared flock(2) on the
    run's lock file for as long as it serves; whoever gives up the last hold removes the run's
    bus resources, once no live node is left."""

    def __init__(self, run_id: str):
        self.run_id = run_id
        path = f"{_bus_root()}/{run_id}.lock"
        started = time.monotonic()
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
            try:
                fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                if time.monotonic() - started > 10:
                    raise RuntimeError(f"{path}: held exclusively for 10 s") from None
                time.sleep(0.001)
                continue
            try:
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self.fd = fd
                return
            os.close(fd)

    def release(self, live_nodes) -> None:
        fd, self.fd = self.fd, None
        if fd is None:
            return
        try:
            fcntl.flock(fd, fcntl.LOCK_UN)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return
            if live_nodes() == 0:
                _remove_run_resources(self.run_id)
                try:
                    os.remove(f"{ROOT}/{self.run_id}.lock")
                except FileNotFoundError:
                    pass
        finally:
            os.close(fd)


def _live_nodes(run_id: str) -> int:
    """Alive nodes of a run, after removing what dead ones left."""
    cfg = _config(run_id)
    alive = 0
    for state in iox2.Node.list(iox2.ServiceType.Ipc, cfg):
        if isinstance(state, iox2.NodeState.Dead):
            try:
                state._0.try_remove_stale_resources()
            except Exception:  # noqa: BLE001 - what cannot be removed now is removed later
                pass
        else:
            alive += 1
    return alive


def _config(run_id: str):
    cfg = iox2.config.default()
    cfg.global_cfg.prefix = iox2.FileName.new(f"sb{run_id}_")
    cfg.global_cfg.root_path = iox2.Path.new(f"{ROOT}/{run_id}/")
    return cfg


class _Ports:
    """The controller's services and ports, opened with the settings the Rust processes open
    them with (`simbus_shared::bus::Membership::join`): iceoryx2 checks every opener's against
    the creator's."""

    def __init__(self, run_id: str, takeover: bool, tagged: bool):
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
        # The launcher's own (tagged) controller joins whatever else is there: the plant
        # ignores an untagged one in its run.
        if not takeover and not tagged and self.others_named("simbus-controller") > 0:
            raise RuntimeError(f"run {run_id} already has a live controller: not joining beside it (to replace it, take over: SIMBUS_TAKEOVER=1)")

        def service(name):
            return self.node.service_builder(iox2.ServiceName.new(name))

        def sized(name, builder):
            history, buffer, subscribers, publishers = wire.SIZINGS[name]
            return builder.history_size(history).subscriber_max_buffer_size(buffer).max_subscribers(subscribers).max_publishers(publishers).open_or_create()

        def pubsub(name, payload):
            return sized(name, service(name).publish_subscribe(payload))

        checkpoint = iox2.Slice[ctypes.c_uint8]
        self.state = pubsub("simbus/plant/state", wire.PlantState)
        self.command = pubsub("simbus/controller/command", wire.ControlCommand)
        self.state_event = service("simbus/plant/state").event().open_or_create()
        self.command_event = service("simbus/controller/command").event().open_or_create()
        name = "simbus/controller/checkpoint"
        self.controller_checkpoint = sized(name, service(name).publish_subscribe(checkpoint).user_header(wire.CheckpointHeader))
        name = "simbus/plant/checkpoint"
        self.plant_checkpoint = sized(name, service(name).publish_subscribe(checkpoint).user_header(wire.CheckpointHeader))
        self.info = pubsub("simbus/controller/info", wire.ControllerInfo)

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


def _info(run: int, name: str, telemetry, tag: int) -> "wire.ControllerInfo":
    m = wire.ControllerInfo()
    m.header = wire.Header(wire.PROTOCOL_VERSION, 0, run, 0)
    m.layout, m.len, m.tag = wire.layout_of(telemetry), len(telemetry), tag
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


def _port(what, create):
    """Creates a port; one past a service's sizing is a run that has its most controllers at
    once, said in words (as shared::bus::port_error says it)."""
    try:
        return create()
    except Exception as e:  # noqa: BLE001 - iceoryx2's port errors have no common base
        text = repr(e)
        if "ExceedsMaxSupported" in text:
            raise RuntimeError(
                f"{what}: the run's bus already has the most processes of this kind it takes at once ({wire.CONTROLLERS_AT_ONCE} controllers and a monitor): this one is refused ({text})"
            ) from e
        raise


class _Runner:
    def __init__(self, controller: Controller, o: Options):
        self.c, self.o = controller, o
        self.tag = controller.name()
        self.telemetry = [(str(n), str(u)) for n, u in controller.telemetry()]
        check_declaration(self.tag, self.telemetry)
        self.layout = wire.layout_of(self.telemetry)
        self.run = wire.run_number(o.run_id)
        self.p = _Ports(o.run_id, o.takeover, o.tag is not None)
        p = self.p
        self.info_pub = _port("controller info publisher", lambda: p.info.publisher_builder().create())
        self.info_pub.send_copy(_info(self.run, self.tag, self.telemetry, o.tag or 0))
        # The echo's subscriber before the state's: the plant hands a newcomer both histories at
        # once, and the state (which wakes this process) must not come before the checkpoint.
        self.echo = _port("checkpoint echo subscriber", lambda: p.plant_checkpoint.subscriber_builder().buffer_size(2).history_request(1).create())
        self.states = _port("state subscriber", lambda: p.state.subscriber_builder().buffer_size(4).create())
        self.listener = _port("state listener", lambda: p.state_event.listener_builder().create())
        self.command_pub = _port("command publisher", lambda: p.command.publisher_builder().create())
        self.notifier = _port("command notifier", lambda: p.command_event.notifier_builder().create())
        self.checkpoint_pub = _port("checkpoint publisher", lambda: p.controller_checkpoint.publisher_builder().initial_max_slice_len(wire.CHECKPOINT_BYTES).create())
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
            if h.protocol != wire.PROTOCOL_VERSION:
                raise Failure(EXIT_PROTOCOL, f"the plant speaks protocol {h.protocol}, this controller protocol {wire.PROTOCOL_VERSION}: build them from one simbus")
            if h.run_id != self.run:
                self.log(f"refused a plant state: run {h.run_id:#x}")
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

    def join(self, k: int, epoch: int, followed: bool) -> bool:
        """The first tick: fresh at 0; from the running controller's checkpoint on a takeover;
        from the plant's echo when restarted; cold when asked or when there is none. False: wait
        for a later state (a takeover whose echo has not come). A warm takeover the plant does
        not follow yet starts every tick from the running controller's checkpoint of k - 1: it
        may run behind and miss states, and a missed tick must not leave it a step short."""
        o = self.o
        if o.takeover and not o.cold and not followed and k > 0:
            e = self.echo_of(k)
            if e is None:
                return False
            self.restore(e)
            if self.expected is None:
                self.log(f"taking over at tick {k} under epoch {epoch}, from the running controller's checkpoint of tick {e[0].tick}")
            return True
        if self.expected is not None or k == 0:
            if o.takeover and self.expected is None:
                self.log(f"taking over at tick {k} under epoch {epoch}")
            return True
        if o.cold:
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

    def leave(self) -> None:
        """Tells the plant this controller leaves (a command with only the leaving flag): it may
        be one of several processes of a command line, whose exit the launcher sees only when
        the last of them ends. Best effort: a plant already gone needs no word."""
        msg = wire.ControlCommand()
        # Before its first answer too: the plant, flying no controller yet, ends the run.
        header = wire.Header(wire.PROTOCOL_VERSION, self.epoch or 0, self.run, self.expected or 0)
        msg.header, msg.flags = header, wire.LEAVING
        try:
            self.command_pub.send_copy(msg)
            self.notifier.notify()
        except Exception:  # noqa: BLE001 - the run is being left either way
            pass

    def serve(self, stopped) -> dict:
        """Answers every tick until the run's end; the status that says how it ended."""
        silent_since = time.monotonic()
        while True:
            if stopped():
                self.leave()
                return {"state": "left", "why": "stopped by a signal (SIGTERM or SIGINT)"}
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
                return {"state": "finished", "how": f"run over after tick {max(st.header.tick - 1, 0)}"}
            if st.kind not in (wire.NORMAL, wire.LAST):
                raise RuntimeError(f"PlantState.kind = {st.kind} is not a code of this protocol (version {wire.PROTOCOL_VERSION})")
            k = st.header.tick
            if self.epoch is not None and st.header.epoch > self.epoch:
                return {"state": "superseded", "tick": k, "epoch": st.header.epoch}
            if self.expected is not None and k < self.expected:
                continue
            if self.epoch is None:
                self.epoch = st.header.epoch + (1 if self.o.takeover else 0)
            if not self.join(k, self.epoch, st.header.epoch >= self.epoch):
                continue
            if self.first_tick is None:
                self.first_tick = k
            self.act(st, k)
            self.answer(st, k, self.epoch)
            self.expected = k + 1

    def close(self) -> None:
        """Gives up the ports and the node (before the run's hold, which may clean up after)."""
        for name in ("guard", "waitset", "checkpoint_pub", "notifier", "command_pub", "listener", "states", "echo", "info_pub", "p"):
            setattr(self, name, None)
        import gc

        gc.collect()


def _describe(status: dict) -> str:
    if status["state"] == "superseded":
        return f"superseded at tick {status['tick']} by a controller of epoch {status['epoch']}"
    return status.get("how") or status.get("why", "")


def run(controller: Controller, options: Optional[Options] = None, stopped=lambda: False) -> str:
    """Serves a run until the plant says it is over; returns how it ended. A failure raises
    `Failure` with the exit it means."""
    return _describe(_serve(controller, options or Options.from_env(), stopped))


def _serve(controller: Controller, o: Options, stopped) -> dict:
    hold = _RunHold(o.run_id)
    runner = None
    try:
        try:
            runner = _Runner(controller, o)
        except Failure:
            raise
        except Exception as e:  # noqa: BLE001 - anything before the first answer is a refusal
            raise Failure(EXIT_REFUSED, str(e)) from e
        write_status(o.status, {"state": "ready"})
        try:
            return runner.serve(stopped)
        except Failure:
            raise
        except Exception as e:  # noqa: BLE001 - a refusal once it answered is a failure mid-run
            import traceback

            where = "".join(traceback.format_exception(type(e), e, e.__traceback__)[-3:]).strip()
            raise Failure(EXIT_FAILED if runner.expected is not None else EXIT_REFUSED, f"{type(e).__name__}: {e} ({where})") from e
    finally:
        if runner is not None:
            runner.close()
        hold.release(lambda: _live_nodes(o.run_id))


def main(controller, options: Optional[Options] = None) -> int:
    """A controller process's whole work (the Rust SDK's `bus::main`): its status kept for the
    launcher, its end or its error on stderr; the exit code says how (0: served the run to its
    end, superseded or stopped; 2 refused before its first answer; 4 failed after it; 6 a plant
    of another protocol). `controller` is a Controller, or a function that makes one: its setup
    (reading a schedule) is then part of the process's work, and an error there is a refusal
    said in one line, not a crash the launcher restarts into the same error."""
    tag = controller.name() if isinstance(controller, Controller) else "controller"
    status = None
    stop = []
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.append(1))
    try:
        try:
            o = options or Options.from_env()
        except Exception as e:  # noqa: BLE001 - bad options are a refusal
            raise Failure(EXIT_REFUSED, str(e)) from e
        status = o.status
        write_status(status, {"state": "starting"})
        if not isinstance(controller, Controller):
            try:
                controller = controller()
            except Exception as e:  # noqa: BLE001 - a setup that fails is a refusal of its input
                raise Failure(EXIT_REFUSED, f"{type(e).__name__}: {e}") from e
            tag = controller.name()
        end = _serve(controller, o, lambda: bool(stop))
    except Failure as e:
        write_status(status, {"state": "failed", "reason": f"{tag}: {e}"})
        print(f"{tag}: error: {e}", file=sys.stderr, flush=True)
        return e.exit_code
    write_status(status, end)
    print(f"{tag}: {_describe(end)}", file=sys.stderr, flush=True)
    return 0
