//! The bus: message types, service names, run isolation and the ports each process holds.
//!
//! One tick k: the plant publishes [`PlantState`] k and notifies; the controller wakes, computes,
//! publishes its [`Checkpoint`] of tick k — its whole state after the tick, as the bytes its
//! `save` wrote (any controller's: the bus does not know what is in them) — then its
//! [`ControlCommand`] k, and notifies; the plant wakes, applies the command, takes the checkpoint
//! that came with it and echoes it on its own checkpoint service (history 1), then integrates to
//! k + 1. The plant outlives a crashed controller, so a restarted one finds there exactly the
//! checkpoint of k − 1 it must resume from (iceoryx2 history dies with its publisher, so the
//! controller's own would not survive the crash). Checkpoints travel on services of their own,
//! with small buffers: the state and command services hold thousands of samples for the
//! monitor, which never needs a checkpoint. Every payload carries
//! a [`Header`] — protocol version, run id, epoch, tick — and a receiver drops (and counts)
//! anything stale, foreign or of another version.
//!
//! Isolation: each run lives in its own iceoryx2 domain, made in code from the run id
//! ([`run_config`]): its own resource prefix and root directory. No config file is ever read.

use iceoryx2::prelude::*;
use std::time::Duration;

use crate::interface::{check_controller_name, check_telemetry, layout_of, Channel, MAX_NAME_BYTES, MAX_TELEMETRY, MAX_UNIT_BYTES};
pub use crate::interface::{Observation, WireCommand};
use crate::scenario::Restart;
pub use crate::trajectory::{ControlSample, PlantSample, Telemetry};
/// Which node (process) sent a sample (`sample.header().node_id()`, through
/// [`iceoryx2::service::header::payload_header::PayloadHeader`]).
pub use iceoryx2::identifiers::UniqueNodeId as NodeId;
/// Which publisher sent a sample: a new one means a new process (a restarted peer).
pub use iceoryx2::identifiers::UniquePublisherId as PublisherId;

pub use crate::wire::{UnknownCode, PROTOCOL_VERSION};

/// Every message starts with this.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("simbus::Header")]
pub struct Header {
    pub protocol: u32,
    /// Bumped by a controller that takes over (a swap): the plant then accepts only that epoch.
    pub epoch: u32,
    pub run_id: u64,
    pub tick: u64,
}

/// Why a message was not applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    Protocol { got: u32 },
    ForeignRun { got: u64 },
    StaleEpoch { got: u32, current: u32 },
    WrongTick { got: u64, expected: u64 },
}

impl Header {
    pub fn new(run_id: u64, epoch: u32, tick: u64) -> Self {
        Self { protocol: PROTOCOL_VERSION, epoch, run_id, tick }
    }

    /// Checks a received header against what the receiver expects.
    pub fn check(&self, run_id: u64, min_epoch: u32, tick: Option<u64>) -> Result<(), Rejection> {
        if self.protocol != PROTOCOL_VERSION {
            return Err(Rejection::Protocol { got: self.protocol });
        }
        if self.run_id != run_id {
            return Err(Rejection::ForeignRun { got: self.run_id });
        }
        if self.epoch < min_epoch {
            return Err(Rejection::StaleEpoch { got: self.epoch, current: min_epoch });
        }
        match tick {
            Some(t) if t != self.tick => Err(Rejection::WrongTick { got: self.tick, expected: t }),
            _ => Ok(()),
        }
    }
}

/// The plant at tick k: what the controller observes, and what the monitor logs.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("simbus::PlantState")]
pub struct PlantState {
    pub header: Header,
    /// [`TickKind`] code: a tick, the run's last tick, or the end marker after it.
    pub kind: u32,
    /// On the end marker: how the run ended ([`crate::trajectory::outcome::Outcome`] code).
    pub outcome: u32,
    /// 1 when `applied` is the control sample tick k − 1 was flown on (every tick after the
    /// first): its controller's answer, or the command held for a hung one (policy `hold`). The
    /// recording takes it rather than whatever answers to tick k − 1 it saw, so a late answer,
    /// or a second controller the plant ignored, never stands in for what was flown.
    pub previous_applied: u32,
    /// A process fault the controller acts out at this tick ([`ProcessFault`] code; 0: none):
    /// the plant knows the scenario, so that any controller's SDK can act it out unread.
    pub controller_fault: u32,
    /// Which of the scenario's faults it is (`fault[i]`); for a crash how the launcher is to
    /// restart it (a [`Restart`] code) and after how long, s; for a hang how long, s.
    pub controller_fault_index: u32,
    pub controller_fault_restart: u32,
    pub controller_fault_s: f64,
    /// What the controller observes (after sensor faults).
    pub observation: Observation,
    pub applied: ControlSample,
    /// The truth, for the monitor.
    pub sample: PlantSample,
}

/// What a controller's process is to do at a tick, as [`PlantState::controller_fault`] says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProcessFault {
    None,
    /// Crash (SIGABRT) before answering, as the scenario's `fault[index]` asks; the launcher
    /// restarts it as `restart` says, `after_s` later.
    Crash {
        index: u32,
        restart: Restart,
        after_s: f64,
    },
    /// Sleep this long before answering.
    Hang {
        index: u32,
        duration_s: f64,
    },
}

const RESTARTS: [Restart; 3] = [Restart::Warm, Restart::Cold, Restart::None];

impl ProcessFault {
    pub fn of(st: &PlantState) -> Result<Self, UnknownCode> {
        let (index, s) = (st.controller_fault_index, st.controller_fault_s);
        match st.controller_fault {
            0 => Ok(ProcessFault::None),
            1 => {
                let code = st.controller_fault_restart;
                let restart = *RESTARTS.get(code as usize).ok_or(UnknownCode { field: "PlantState.controller_fault_restart", code })?;
                Ok(ProcessFault::Crash { index, restart, after_s: s })
            }
            2 => Ok(ProcessFault::Hang { index, duration_s: s }),
            code => Err(UnknownCode { field: "PlantState.controller_fault", code }),
        }
    }

    /// Writes itself into a state.
    pub fn put(self, st: &mut PlantState) {
        let restart_code = |r: Restart| RESTARTS.iter().position(|&x| x == r).unwrap_or(0) as u32;
        (st.controller_fault, st.controller_fault_index, st.controller_fault_restart, st.controller_fault_s) = match self {
            ProcessFault::None => (0, 0, 0, 0.0),
            ProcessFault::Crash { index, restart, after_s } => (1, index, restart_code(restart), after_s),
            ProcessFault::Hang { index, duration_s } => (2, index, 0, duration_s),
        };
    }
}

/// The controller's answer to tick k.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("simbus::ControlCommand")]
pub struct ControlCommand {
    pub header: Header,
    /// How the controller behind it joined, or that it leaves ([`CommandFlags`] bits).
    pub flags: u32,
    pub _pad: u32,
    pub command: WireCommand,
    pub telemetry: Telemetry,
}

/// Bytes of a name or unit on the wire: NUL-padded UTF-8.
pub type WireName = [u8; MAX_NAME_BYTES + 1];
pub type WireUnit = [u8; MAX_UNIT_BYTES + 1];

/// Who a controller is and what its telemetry means, sent once at its join (history 1, so a
/// monitor or plant that comes later still reads it): its name, and each telemetry value's
/// name and unit. Its `layout` is the one every command's telemetry of it carries.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("simbus::ControllerInfo")]
pub struct ControllerInfo {
    pub header: Header,
    pub layout: u32,
    pub len: u32,
    /// The launcher's tag for the controllers it starts (0: started by hand): see
    /// [`crate::succession`].
    pub tag: u64,
    pub name: WireName,
    pub names: [WireName; MAX_TELEMETRY],
    pub units: [WireUnit; MAX_TELEMETRY],
}

impl Default for ControllerInfo {
    fn default() -> Self {
        Self { header: Header::default(), layout: 0, len: 0, tag: 0, name: [0; MAX_NAME_BYTES + 1], names: [[0; MAX_NAME_BYTES + 1]; MAX_TELEMETRY], units: [[0; MAX_UNIT_BYTES + 1]; MAX_TELEMETRY] }
    }
}

/// A controller's declaration as a process holds it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Declaration {
    pub name: String,
    pub telemetry: Vec<Channel>,
    pub layout: u32,
}

fn put_text<const N: usize>(out: &mut [u8; N], text: &str) {
    out[..text.len()].copy_from_slice(text.as_bytes());
}

fn text_of<const N: usize>(bytes: &[u8; N], field: &'static str) -> Result<String, String> {
    let end = bytes.iter().position(|&b| b == 0).ok_or(format!("ControllerInfo.{field}: not NUL-terminated"))?;
    String::from_utf8(bytes[..end].to_vec()).map_err(|_| format!("ControllerInfo.{field}: not UTF-8"))
}

impl ControllerInfo {
    /// The message of a declaration (names and units already checked by
    /// [`crate::interface::check_telemetry`] and [`crate::interface::check_controller_name`]).
    pub fn of(header: Header, name: &str, telemetry: &[Channel], tag: u64) -> Result<Self, String> {
        check_controller_name(name).map_err(|e| e.to_string())?;
        check_telemetry(telemetry).map_err(|e| e.to_string())?;
        let mut m = Self { header, layout: layout_of(telemetry), len: telemetry.len() as u32, tag, ..Self::default() };
        put_text(&mut m.name, name);
        for (i, c) in telemetry.iter().enumerate() {
            put_text(&mut m.names[i], &c.name);
            put_text(&mut m.units[i], &c.unit);
        }
        Ok(m)
    }

    /// The declaration back, checked as the sender had to check it.
    pub fn declaration(&self) -> Result<Declaration, String> {
        if self.len as usize > MAX_TELEMETRY {
            return Err(format!("ControllerInfo.len = {}: at most {MAX_TELEMETRY}", self.len));
        }
        let name = text_of(&self.name, "name")?;
        let telemetry = (0..self.len as usize).map(|i| Ok(Channel { name: text_of(&self.names[i], "names")?, unit: text_of(&self.units[i], "units")? })).collect::<Result<Vec<_>, String>>()?;
        check_controller_name(&name).map_err(|e| e.to_string())?;
        check_telemetry(&telemetry).map_err(|e| e.to_string())?;
        if layout_of(&telemetry) != self.layout {
            return Err(format!("ControllerInfo.layout = {:#x} is not its telemetry's ({:#x})", self.layout, layout_of(&telemetry)));
        }
        Ok(Declaration { name, telemetry, layout: self.layout })
    }
}

/// Most bytes a controller's checkpoint holds.
pub const CHECKPOINT_BYTES: usize = 16 * 1024;

/// The header of a checkpoint sample: a controller's whole state after tick `header.tick`, as the
/// bytes its `save` wrote, is the sample's payload (a byte slice of at most [`CHECKPOINT_BYTES`],
/// only as long as the state: the paper's controller's is 299 bytes), sent by the controller
/// before its command and echoed by the plant once it applied that command.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("simbus::CheckpointHeader")]
pub struct CheckpointHeader {
    pub header: Header,
}

/// A checkpoint as a process holds it: its header and its bytes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Checkpoint {
    pub header: Header,
    pub bytes: Vec<u8>,
}

/// What a [`PlantState`] is ([`PlantState::kind`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickKind {
    /// A tick; more follow.
    Normal,
    /// The run's last tick (completed or lost): answer it, then expect the end.
    Last,
    /// The end marker after the last tick, with the run's outcome; nothing to answer.
    End,
}

impl TickKind {
    pub fn code(self) -> u32 {
        match self {
            TickKind::Normal => 0,
            TickKind::Last => 1,
            TickKind::End => 2,
        }
    }

    pub fn of(code: u32) -> Result<Self, UnknownCode> {
        [TickKind::Normal, TickKind::Last, TickKind::End].into_iter().find(|k| k.code() == code).ok_or(UnknownCode { field: "PlantState.kind", code })
    }
}

/// What a command says of its controller beyond the command: how it joined (its state itself is
/// in its checkpoint), or that it is leaving.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandFlags {
    /// A controller that joined a run under way without resuming from its checkpoint (`--cold`,
    /// or none to resume from): its trajectory differs from then on.
    pub cold_join: bool,
    /// The controller leaves the run before its end without failing (stopped by SIGTERM or
    /// SIGINT): the message carries no command, and the plant, when it is the running
    /// controller's, ends the run at once ([`crate::status::RunExit::ControllerExited`]).
    /// Its process's exit alone cannot say so when it is one of several of a command line.
    pub leaving: bool,
}

impl CommandFlags {
    pub const COLD_JOIN: u32 = 1;
    pub const LEAVING: u32 = 2;

    pub fn bits(self) -> u32 {
        (if self.cold_join { Self::COLD_JOIN } else { 0 }) | (if self.leaving { Self::LEAVING } else { 0 })
    }

    pub fn of(bits: u32) -> Result<Self, UnknownCode> {
        if bits & !(Self::COLD_JOIN | Self::LEAVING) != 0 {
            return Err(UnknownCode { field: "ControlCommand.flags", code: bits });
        }
        Ok(Self { cold_join: bits & Self::COLD_JOIN != 0, leaving: bits & Self::LEAVING != 0 })
    }
}

/// How far the monitor has got, in its header's tick: the next tick it needs. The plant,
/// recording, stays within [`RECORD_WINDOW`] ticks of it, so the monitor's buffers never
/// overflow and nothing is lost; the last report (`finished` = 1, after the end marker) gives
/// the plant's summary what the monitor missed.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("simbus::MonitorProgress")]
pub struct MonitorProgress {
    pub header: Header,
    /// Rows this monitor process wrote (a rejoined monitor counts from its own start).
    pub written: u64,
    /// Ticks it never saw (before it joined, or lost from a full buffer in live mode).
    pub missed: u64,
    /// Rows written to `trajectory.csv` but dropped from the Rerun stream (live mode, logger behind).
    pub dropped: u64,
    /// 1 for the last report of a monitor that saw the run's end.
    pub finished: u32,
    /// 1 in record mode (the plant may wait for it), 0 live.
    pub record: u32,
}

/// Most ticks the plant runs ahead of a recording monitor (its buffers hold [`STREAM_BUFFER`]).
pub const RECORD_WINDOW: u64 = 2048;

/// A monitor reports its progress at least every so many ticks (and every 50 ms): a recording
/// plant waits on the reports, so they come well within [`RECORD_WINDOW`].
pub const PROGRESS_EVERY: u64 = 256;

/// The most states (and commands) a subscriber's buffer holds: the monitor's, twice the
/// [`RECORD_WINDOW`] the plant keeps it within, with room for its progress reports' lag (every
/// [`PROGRESS_EVERY`] ticks). Each case of a campaign pays for the size (its publishers' shared
/// memory is made and zeroed at every start: 1,024 saved a trio case ~4 ms of its ~45 ms), but
/// with 1,024 (a window of 512) a monitor SIGTERMed mid-run and restarted lacked 273–511 ticks
/// at pace 10, where 4,096 lacks fewer than 100 (`tests/tests/hostile.rs`' planted FIFOs and
/// stopped monitors).
pub const STREAM_BUFFER: usize = 4096;

/// The most subscribers of the state and command services: the running controller, one taking
/// over from it, the monitor, and one more (a monitor rejoining before its dead predecessor's
/// port is cleaned, a tool). iceoryx2 sizes a publisher's shared memory for all of them —
/// subscribers × [`STREAM_BUFFER`] samples, 18 MB for the plant's states — and zeroes it when
/// the publisher is made, the largest part of a process's start: 8 would double it.
pub const STREAM_SUBSCRIBERS: usize = 4;

/// Service names inside a run's domain.
pub mod service {
    pub const PROGRESS: &str = "simbus/monitor/progress";
    pub const STATE: &str = "simbus/plant/state";
    pub const COMMAND: &str = "simbus/controller/command";
    /// The controller's checkpoint of each tick, to the plant.
    pub const CONTROLLER_CHECKPOINT: &str = "simbus/controller/checkpoint";
    /// The plant's echo of the last applied command's checkpoint, for a restarted controller.
    pub const PLANT_CHECKPOINT: &str = "simbus/plant/checkpoint";
    /// Each controller's declaration (name, telemetry), sent at its join.
    pub const CONTROLLER_INFO: &str = "simbus/controller/info";
}

/// The most controller processes a run's bus takes at once: the running one, one taking over
/// or restarted while its predecessor's node is still there, and an intruder (a controller
/// started by hand, a second one of the launcher's own line), which the plant counts and
/// ignores. With the monitor they are the state's [`STREAM_SUBSCRIBERS`]. One more is refused
/// at its join, and says why ([`port_error`]).
pub const CONTROLLERS_AT_ONCE: usize = STREAM_SUBSCRIBERS - 1;

/// A port's creation error, in words: one past a service's sizing is a run that has its most
/// controllers (or monitors) at once.
pub fn port_error(port: &str, e: impl std::fmt::Debug) -> String {
    let text = format!("{e:?}");
    if text.contains("ExceedsMaxSupported") {
        format!("{port}: the run's bus already has the most processes of this kind it takes at once ({CONTROLLERS_AT_ONCE} controllers and a monitor): this one is refused ({text})")
    } else {
        format!("{port}: {text}")
    }
}

/// How a publish-subscribe service of a run is sized. iceoryx2 refuses a process that opens a
/// service asking for more than its maker gave it, so every process of every language opens
/// each service with the one sizing of [`SIZINGS`] (the Python SDK's copy is checked against
/// the wire fixture, which the Rust tests write from this table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Sizing {
    pub service: &'static str,
    /// Samples kept for a subscriber that joins later.
    pub history: usize,
    /// Samples each subscriber's buffer holds.
    pub buffer: usize,
    pub subscribers: usize,
    pub publishers: usize,
}

impl Sizing {
    /// The sizing of `service` in [`SIZINGS`].
    pub fn of(service: &str) -> &'static Sizing {
        SIZINGS.iter().find(|s| s.service == service).unwrap_or_else(|| panic!("{service} is not a sized service of the run"))
    }
}

/// Every publish-subscribe service of a run, with its sizing.
pub const SIZINGS: [Sizing; 6] = [
    // The plant's state: one publisher; the controllers and the monitor subscribe.
    Sizing { service: service::STATE, history: 1, buffer: STREAM_BUFFER, subscribers: STREAM_SUBSCRIBERS, publishers: 1 },
    Sizing { service: service::COMMAND, history: 0, buffer: STREAM_BUFFER, subscribers: STREAM_SUBSCRIBERS, publishers: CONTROLLERS_AT_ONCE },
    // A monitor's progress; a rejoining monitor may be there before its predecessor is cleaned.
    Sizing { service: service::PROGRESS, history: 1, buffer: 4, subscribers: 8, publishers: 2 },
    // The controller's checkpoints to the plant alone, a few in flight.
    Sizing { service: service::CONTROLLER_CHECKPOINT, history: 0, buffer: 8, subscribers: 2, publishers: CONTROLLERS_AT_ONCE },
    // The plant's echo, with a history of one for whichever controller joins next.
    Sizing { service: service::PLANT_CHECKPOINT, history: 1, buffer: 2, subscribers: 1 + CONTROLLERS_AT_ONCE, publishers: 1 },
    // Each controller's declaration, kept by its own publisher (history 1) for later subscribers.
    Sizing { service: service::CONTROLLER_INFO, history: 1, buffer: 4, subscribers: 4, publishers: CONTROLLERS_AT_ONCE },
];

/// Node names.
pub mod node {
    pub const PLANT: &str = "simbus-plant";
    pub const CONTROLLER: &str = "simbus-controller";
    pub const MONITOR: &str = "simbus-monitor";
}

/// A run id as carried in headers: FNV-1a of the run-id string.
pub fn run_number(run_id: &str) -> u64 {
    run_id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

pub mod domain;
pub use domain::*;

/// How long one wait for a peer lasts before the waiter looks at the peer's health.
pub const POLL: Duration = Duration::from_millis(20);

pub type Svc = ipc::Service;
pub type StateService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, PlantState, ()>;
pub type CommandService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, ControlCommand, ()>;
pub type EventService = iceoryx2::service::port_factory::event::PortFactory<Svc>;
pub type InfoService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, ControllerInfo, ()>;
pub type ProgressService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, MonitorProgress, ()>;
pub type CheckpointService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, [u8], CheckpointHeader>;
pub type CheckpointPublisher = iceoryx2::port::publisher::Publisher<Svc, [u8], CheckpointHeader>;
pub type CheckpointSubscriber = iceoryx2::port::subscriber::Subscriber<Svc, [u8], CheckpointHeader>;

/// A publisher of checkpoints of up to [`CHECKPOINT_BYTES`].
pub fn checkpoint_publisher(service: &CheckpointService) -> Result<CheckpointPublisher, String> {
    service.publisher_builder().initial_max_slice_len(CHECKPOINT_BYTES).create().map_err(|e| port_error("checkpoint publisher", e))
}

/// Sends a checkpoint: `bytes` (at most [`CHECKPOINT_BYTES`]) under `header`.
pub fn send_checkpoint(publisher: &CheckpointPublisher, header: Header, bytes: &[u8]) -> Result<(), String> {
    if bytes.len() > CHECKPOINT_BYTES {
        return Err(format!("checkpoint of {} bytes: at most {CHECKPOINT_BYTES}", bytes.len()));
    }
    let mut sample = publisher.loan_slice_uninit(bytes.len()).map_err(|e| format!("checkpoint loan: {e:?}"))?;
    sample.user_header_mut().header = header;
    sample.write_from_slice(bytes).send().map(|_| ()).map_err(|e| format!("checkpoint send: {e:?}"))
}

/// A process's place in a run: its node and the run's services. Every process opens the services
/// with this one builder chain, because iceoryx2 checks each opener's settings against the
/// creator's: a second copy of the chain would be a second contract to keep in step.
pub struct Membership {
    pub cfg: Config,
    pub node: Node<Svc>,
    pub state: StateService,
    pub command: CommandService,
    pub state_event: EventService,
    pub command_event: EventService,
    pub progress: ProgressService,
    pub controller_checkpoint: CheckpointService,
    pub plant_checkpoint: CheckpointService,
    pub controller_info: InfoService,
}

/// Why a process could not take its place in a run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JoinError {
    /// A service of the run carries another message type than this build's: the run's other
    /// processes speak another version of the protocol.
    #[error("the run's {service} service carries another message type than this build's (protocol {PROTOCOL_VERSION}): the run's other processes speak another version of the protocol; build them all from one simbus")]
    OtherProtocol { service: &'static str },
    #[error("{0}")]
    Setup(String),
}

impl From<String> for JoinError {
    fn from(s: String) -> Self {
        JoinError::Setup(s)
    }
}

/// A service's open-or-create error: another message type under the same name is another
/// protocol's (iceoryx2 compares the type's name, size and alignment with the creator's).
fn open_error(service: &'static str, e: impl std::fmt::Debug) -> JoinError {
    let text = format!("{e:?}");
    if text.contains("IncompatibleTypes") {
        JoinError::OtherProtocol { service }
    } else {
        JoinError::Setup(format!("{service} service: {text}"))
    }
}

impl Membership {
    /// Joins the run's domain as `node_name`, after removing what crashed nodes left there.
    /// Signal handling stays the operating system's (SIGINT and SIGTERM end the process).
    pub fn join(run_id: &str, node_name: &str) -> Result<Self, JoinError> {
        let cfg = run_config(run_id)?;
        clean_dead_nodes(&cfg);
        let node = NodeBuilder::new()
            .name(&node_name.try_into().map_err(|e| format!("node name {node_name}: {e:?}"))?)
            .config(&cfg)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| format!("creating node {node_name}: {e:?}"))?;
        restrict_permissions(run_id);
        let name = |s: &str| -> Result<ServiceName, String> { s.try_into().map_err(|e| format!("service name {s}: {e:?}")) };
        // Every service opened with its one sizing (see [`SIZINGS`]).
        macro_rules! sized {
            ($builder:expr, $service:expr) => {{
                let z = Sizing::of($service);
                $builder.history_size(z.history).subscriber_max_buffer_size(z.buffer).max_subscribers(z.subscribers).max_publishers(z.publishers).open_or_create()
            }};
        }
        let pubsub = |s: &str| -> Result<_, String> { Ok(node.service_builder(&name(s)?)) };
        let state = sized!(pubsub(service::STATE)?.publish_subscribe::<PlantState>(), service::STATE).map_err(|e| open_error("state", e))?;
        let command = sized!(pubsub(service::COMMAND)?.publish_subscribe::<ControlCommand>(), service::COMMAND).map_err(|e| open_error("command", e))?;
        let state_event = node.service_builder(&name(service::STATE)?).event().open_or_create().map_err(|e| open_error("state event", e))?;
        let command_event = node.service_builder(&name(service::COMMAND)?).event().open_or_create().map_err(|e| open_error("command event", e))?;
        let progress = sized!(pubsub(service::PROGRESS)?.publish_subscribe::<MonitorProgress>(), service::PROGRESS).map_err(|e| open_error("progress", e))?;
        let controller_checkpoint = sized!(pubsub(service::CONTROLLER_CHECKPOINT)?.publish_subscribe::<[u8]>().user_header::<CheckpointHeader>(), service::CONTROLLER_CHECKPOINT)
            .map_err(|e| open_error("controller checkpoint", e))?;
        let plant_checkpoint =
            sized!(pubsub(service::PLANT_CHECKPOINT)?.publish_subscribe::<[u8]>().user_header::<CheckpointHeader>(), service::PLANT_CHECKPOINT).map_err(|e| open_error("plant checkpoint", e))?;
        let controller_info = sized!(pubsub(service::CONTROLLER_INFO)?.publish_subscribe::<ControllerInfo>(), service::CONTROLLER_INFO).map_err(|e| open_error("controller info", e))?;
        Ok(Self { cfg, node, state, command, state_event, command_event, progress, controller_checkpoint, plant_checkpoint, controller_info })
    }

    /// Whether a node of that name is in the domain and not known dead.
    pub fn present(&self, name: &str) -> bool {
        node_present(&self.cfg, name)
    }

    /// Alive nodes of that name in the domain besides this one.
    pub fn others_named(&self, name: &str) -> usize {
        use iceoryx2::node::NodeView;
        let me = *self.node.id();
        let mut n = 0;
        let _ = Node::<Svc>::list(&self.cfg, |state| {
            if let NodeState::Alive(v) = &state {
                if *v.id() != me && v.details().as_ref().is_some_and(|d| d.name().as_str() == name) {
                    n += 1;
                }
            }
            CallbackProgression::Continue
        });
        n
    }

    /// Whether the node `id` is in the domain and not known dead (one iceoryx2 cannot inspect
    /// right now counts as alive).
    pub fn node_alive(&self, id: &NodeId) -> bool {
        use iceoryx2::node::NodeView;
        let mut alive = false;
        let _ = Node::<Svc>::list(&self.cfg, |state| {
            alive |= match &state {
                NodeState::Alive(v) => v.id() == id,
                NodeState::Inaccessible(n) | NodeState::Undefined(n) => n == id,
                NodeState::Dead(_) => false,
            };
            CallbackProgression::Continue
        });
        alive
    }
}

/// How long a waiter looks for its peer's answer before it sleeps ([`Waiter::wait_unless`]).
pub const HANDOFF: Duration = Duration::from_micros(100);

/// Sleeping until a peer notifies, bounded: an iceoryx2 `WaitSet` with the peer's event
/// listener attached under a deadline (iceoryx2's `health_monitoring` pattern). The wait ends
/// on a notification or when the deadline passes without one — never an unbounded sleep, and
/// no spin but [`Waiter::wait_unless`]'s bounded look ([`HANDOFF`], yielding the core between
/// looks) before it sleeps. The waitset and the listener are borrowed, so that a process keeps them
/// (and the node) alive for as long as it waits on them.
pub struct Waiter<'w> {
    waitset: &'w WaitSet<Svc>,
    listener: &'w iceoryx2::port::listener::Listener<Svc>,
    guard: WaitSetGuard<'w, 'w, Svc>,
}

impl<'w> Waiter<'w> {
    /// A waitset for [`Waiter::new`]. Signals stay the operating system's (as for the node).
    pub fn waitset() -> Result<WaitSet<Svc>, String> {
        WaitSetBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<Svc>().map_err(|e| format!("creating a waitset: {e:?}"))
    }

    pub fn new(waitset: &'w WaitSet<Svc>, listener: &'w iceoryx2::port::listener::Listener<Svc>, deadline: Duration) -> Result<Self, String> {
        let guard = waitset.attach_deadline(listener, deadline).map_err(|e| format!("attaching a listener to the waitset: {e:?}"))?;
        Ok(Self { waitset, listener, guard })
    }

    /// Sleeps until the listener is notified or the deadline passes; true when notified. False
    /// means nothing came within the deadline — or a signal (SIGSTOP/SIGCONT from a debugger, a
    /// test, a pause) interrupted the wait: either way the caller looks at its peer's health and
    /// waits again.
    pub fn wait(&self) -> Result<bool, String> {
        let mut notified = false;
        self.waitset
            .wait_and_process_once(|id| {
                notified |= id.has_event_from(&self.guard);
                CallbackProgression::Continue
            })
            .map_err(|e| format!("waiting: {e:?}"))?;
        // Take the notifications, or the (level-triggered) waitset would wake at once again.
        self.drain()?;
        Ok(notified)
    }

    /// As [`Waiter::wait`], but first looks whether `ready` (the peer's sample is here: a look at
    /// shared memory, no system call), for up to [`HANDOFF`], yielding the core between looks.
    /// In lock-step the peer answers within microseconds: a sleep and a wake-up by notification
    /// cost more than the answer itself, and two processes yielding to each other on one core hand
    /// it over as coroutines would. Past [`HANDOFF`] (a slow peer, a paced run) it sleeps.
    ///
    /// A notification that came with the sample is left pending: while one is, iceoryx2 sends
    /// the peer's next ones no datagram (its notifier sees the listener already notified), so a
    /// tick handed over within the look costs neither side a system call but the yield. What
    /// is pending is taken just before this waiter sleeps, and the sample looked for once more
    /// after it: an answer that came with a notification already taken is seen then, and one
    /// that comes later notifies afresh.
    pub fn wait_unless(&self, mut ready: impl FnMut() -> bool) -> Result<bool, String> {
        let t0 = std::time::Instant::now();
        loop {
            if ready() {
                return Ok(true);
            }
            if t0.elapsed() >= HANDOFF {
                self.drain()?;
                if ready() {
                    return Ok(true);
                }
                return self.wait();
            }
            std::thread::yield_now();
        }
    }

    /// Takes the notifications already there without sleeping; true when there were any.
    pub fn drain(&self) -> Result<bool, String> {
        let mut any = false;
        self.listener.try_wait(|_| any = true).map_err(|e| format!("reading notifications: {e:?}"))?;
        Ok(any)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::outcome::Outcome;

    #[test]
    fn every_wire_code_converts_both_ways_and_an_unknown_one_is_an_error() {
        for k in [TickKind::Normal, TickKind::Last, TickKind::End] {
            assert_eq!(TickKind::of(k.code()), Ok(k));
        }
        assert_eq!(TickKind::of(3), Err(UnknownCode { field: "PlantState.kind", code: 3 }));
        for f in [
            ProcessFault::None,
            ProcessFault::Crash { index: 3, restart: Restart::Cold, after_s: 0.2 },
            ProcessFault::Crash { index: 0, restart: Restart::None, after_s: 0.0 },
            ProcessFault::Hang { index: 1, duration_s: 0.5 },
        ] {
            let mut st = PlantState::default();
            f.put(&mut st);
            assert_eq!(ProcessFault::of(&st), Ok(f));
        }
        assert!(ProcessFault::of(&PlantState { controller_fault: 3, ..Default::default() }).is_err());
        assert!(ProcessFault::of(&PlantState { controller_fault: 1, controller_fault_restart: 3, ..Default::default() }).is_err());
        for bits in 0..4 {
            assert_eq!(CommandFlags::of(bits).unwrap().bits(), bits);
        }
        assert_eq!(CommandFlags::of(4).unwrap_err().to_string(), format!("ControlCommand.flags = 4 is not a code of this protocol (version {PROTOCOL_VERSION})"));

        for o in [Outcome::Completed, Outcome::Diverged, Outcome::Aborted] {
            assert_eq!(Outcome::from_code(o.code()), Ok(o));
        }
        assert_eq!(Outcome::from_code(9), Err(UnknownCode { field: "PlantState.outcome", code: 9 }));
    }

    #[test]
    fn a_declaration_crosses_the_wire_unchanged_and_a_corrupt_one_is_refused() {
        let telemetry = vec![Channel::new("theta_norm", ""), Channel::new("u_ad_e_deg", "deg")];
        let m = ControllerInfo::of(Header::new(1, 0, 0), "adaptive-only", &telemetry, 9).unwrap();
        assert_eq!(m.declaration().unwrap(), Declaration { name: "adaptive-only".into(), layout: layout_of(&telemetry), telemetry: telemetry.clone() });
        assert!(ControllerInfo { layout: 5, ..m }.declaration().unwrap_err().contains("layout"));
        assert!(ControllerInfo { len: 65, ..m }.declaration().is_err());
        let mut bad = m;
        bad.names[0] = [b'x'; MAX_NAME_BYTES + 1];
        assert!(bad.declaration().unwrap_err().contains("NUL"));
        assert!(ControllerInfo::of(Header::default(), "Bad Name", &telemetry, 0).is_err());
        assert_eq!(m.tag, 9);
    }

    #[test]
    fn run_numbers_are_fnv1a_64() {
        // FNV-1a test vectors (Fowler, Noll, Vo: draft-eastlake-fnv, 64-bit, "" and "a").
        assert_eq!(run_number(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(run_number("a"), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(run_number("run-1"), run_number("run-2"));
    }

    #[test]
    fn a_header_from_another_run_version_epoch_or_tick_is_refused_for_that_reason() {
        let (run, other) = (run_number("alpha"), run_number("beta"));
        let h = Header::new(run, 1, 7);
        assert_eq!(h.check(run, 1, Some(7)), Ok(()));
        assert_eq!(Header::new(other, 1, 7).check(run, 1, Some(7)), Err(Rejection::ForeignRun { got: other }));
        assert_eq!(Header { protocol: 0, ..h }.check(run, 1, Some(7)), Err(Rejection::Protocol { got: 0 }));
        assert_eq!(h.check(run, 2, Some(7)), Err(Rejection::StaleEpoch { got: 1, current: 2 }));
        assert_eq!(h.check(run, 1, Some(8)), Err(Rejection::WrongTick { got: 7, expected: 8 }));
        // A newer epoch is accepted (a takeover), any tick when none is expected.
        assert_eq!(Header::new(run, 3, 9).check(run, 1, None), Ok(()));
    }
}
