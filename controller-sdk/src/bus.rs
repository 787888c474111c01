//! A controller on the bus (feature `bus`): [`run`] joins a run's domain, declares the
//! controller, and answers every tick of the plant until the run ends — waiting for each state,
//! sending the controller's checkpoint and then its command, acting out the process faults the
//! plant passes on, resuming from the plant's echoed checkpoint when restarted, taking over from
//! a running controller under a new epoch when asked.
//!
//! A binary of someone else's is three lines: build the controller, read [`Options::from_env`]
//! (what the launcher sets for a `--controller-cmd`), call [`main`].

use crate::{check_controller_name, check_telemetry, Controller, Reader, Writer};
use anyhow::{anyhow, bail, Context, Result};
use iceoryx2::port::update_connections::UpdateConnections;
use simbus_shared::bus::{self, Checkpoint, CommandFlags, ControlCommand, ControllerInfo, Header, PlantState, ProcessFault, Telemetry, WireCommand};
use simbus_shared::status::{ProcessStatus, RunExit};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How a controller process joins its run.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The run's id (its isolated bus domain).
    pub run_id: String,
    /// Start from a fresh state instead of the plant's last checkpoint.
    pub cold: bool,
    /// Take over from the running controller at the next tick, under a new epoch.
    pub takeover: bool,
    /// Give up when the plant has been silent and gone this long.
    pub plant_timeout: Duration,
    /// This process replaces one that crashed: the process faults up to the tick it joins at
    /// happened to its predecessor, and are not repeated.
    pub restarted: bool,
    /// Where to keep this process's status for its launcher.
    pub status: Option<PathBuf>,
    /// Speak another protocol version (to test that the plant refuses it).
    pub protocol: Option<u32>,
    /// The launcher's tag, declared with the controller (None: started by hand): see
    /// `simbus_shared::succession`.
    pub tag: Option<u64>,
}

pub use crate::env;

impl Options {
    pub fn new(run_id: &str) -> Self {
        Self { run_id: run_id.into(), cold: false, takeover: false, plant_timeout: Duration::from_secs(5), restarted: false, status: None, protocol: None, tag: None }
    }

    /// The options from the launcher's environment ([`env`]): `SIMBUS_RUN_ID` is required;
    /// the flags are `1` or absent.
    pub fn from_env() -> Result<Self> {
        Self::from_vars(|k| std::env::var(k).ok())
    }

    fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let run_id = var(env::RUN_ID).with_context(|| format!("{} is not set: a controller on the bus needs its run's id (the launcher sets it)", env::RUN_ID))?;
        bus::check_run_id(&run_id).map_err(|e| anyhow!("{}: {e}", env::RUN_ID))?;
        let flag = |k: &str| -> Result<bool> {
            match var(k).as_deref() {
                None | Some("") | Some("0") => Ok(false),
                Some("1") => Ok(true),
                Some(v) => bail!("{k} = {v:?}: 1 or 0"),
            }
        };
        let mut o = Self::new(&run_id);
        (o.cold, o.takeover, o.restarted) = (flag(env::COLD)?, flag(env::TAKEOVER)?, flag(env::RESTARTED)?);
        o.status = var(env::STATUS).filter(|s| !s.is_empty()).map(PathBuf::from);
        if let Some(v) = var(env::PLANT_TIMEOUT_S) {
            let s = simbus_shared::args::seconds(&v).map_err(|e| anyhow!("{} = {e}", env::PLANT_TIMEOUT_S))?;
            o.plant_timeout = simbus_shared::args::duration(s);
        }
        if let Some(v) = var(env::PROTOCOL) {
            o.protocol = Some(v.parse().with_context(|| format!("{} = {v:?}: a protocol version number", env::PROTOCOL))?);
        }
        // Set but empty is refused too: a command line that blanks the launcher's tag would fly
        // as an intruder, its commands ignored.
        if let Some(v) = var(env::CONTROLLER_TAG) {
            o.tag = Some(simbus_shared::args::tag(&v).map_err(|e| anyhow!("{} = {e}", env::CONTROLLER_TAG))?);
        }
        Ok(o)
    }
}

/// How a controller's service of a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum End {
    /// The plant's end marker came after `last_tick`.
    RunOver { last_tick: u64 },
    /// A controller of a newer epoch took over at `tick`.
    Superseded { tick: u64, epoch: u32 },
    /// SIGTERM or SIGINT.
    Stopped,
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            End::RunOver { last_tick } => write!(f, "run over after tick {last_tick}"),
            End::Superseded { tick, epoch } => write!(f, "superseded at tick {tick} by a controller of epoch {epoch}"),
            End::Stopped => write!(f, "stopped by a signal (SIGTERM or SIGINT)"),
        }
    }
}

impl End {
    /// What the launcher is told of it.
    pub fn status(&self) -> ProcessStatus {
        match *self {
            End::RunOver { .. } => ProcessStatus::Finished { how: self.to_string() },
            End::Superseded { tick, epoch } => ProcessStatus::Superseded { tick, epoch },
            End::Stopped => ProcessStatus::Left { why: self.to_string() },
        }
    }
}

/// Why a controller could not serve its run, and the exit its process ends with: refused
/// before it answered a tick ([`RunExit::Refused`]: bad options, a join refused, a checkpoint it
/// cannot read), failed after ([`RunExit::ProcessFailed`]: its own code panicked, a checkpoint
/// too large), or a plant of another protocol ([`RunExit::ProtocolMismatch`]).
#[derive(Debug)]
pub struct Failure {
    pub exit: RunExit,
    pub error: anyhow::Error,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{:#}", self.error)
    }
}

impl std::error::Error for Failure {}

/// Runs a controller on the bus as a process's whole work: its status kept for the launcher,
/// its end or its error on stderr; the exit code says how ([`Failure`]; 0 when it served the
/// run to its end, was superseded or was stopped).
pub fn main(controller: &mut dyn Controller, options: Result<Options>) -> std::process::ExitCode {
    let tag = controller.name();
    let status = options.as_ref().ok().and_then(|o| o.status.clone());
    let _ = ProcessStatus::Starting.write(status.as_deref());
    let result = options.map_err(|error| Failure { exit: RunExit::Refused, error }).and_then(|o| run(controller, &o));
    match result {
        Ok(end) => {
            let _ = end.status().write(status.as_deref());
            simbus_shared::say!("{tag}: {end}");
            std::process::ExitCode::SUCCESS
        }
        Err(f) => {
            let _ = ProcessStatus::Failed { reason: format!("{tag}: {f}") }.write(status.as_deref());
            simbus_shared::say!("{tag}: error: {f}");
            std::process::ExitCode::from(f.exit.code())
        }
    }
}

/// A controller's ports in its run.
struct Ports {
    m: bus::Membership,
    echo: bus::CheckpointSubscriber,
    states: iceoryx2::port::subscriber::Subscriber<bus::Svc, PlantState, ()>,
    state_listen: iceoryx2::port::listener::Listener<bus::Svc>,
    command_pub: iceoryx2::port::publisher::Publisher<bus::Svc, ControlCommand, ()>,
    command_notify: iceoryx2::port::notifier::Notifier<bus::Svc>,
    checkpoint_pub: bus::CheckpointPublisher,
    info_pub: iceoryx2::port::publisher::Publisher<bus::Svc, ControllerInfo, ()>,
}

impl Ports {
    /// Joins the run and declares the controller (its info stays in the service's history for
    /// whoever subscribes later, for as long as this process lives).
    fn open(o: &Options, info: ControllerInfo) -> Result<Self> {
        let m = bus::Membership::join(&o.run_id, bus::node::CONTROLLER).map_err(|e| anyhow!(e))?;
        // One controller at a time: a second one beside a live controller would interleave its
        // commands with the first's. Replacing one is asked for (a takeover: a new epoch the
        // plant follows); a restart after a crash finds the old node dead. The launcher's own
        // (tagged) controller joins whatever else is there: it starts one only once the last is
        // gone, and the plant ignores an untagged one in its run.
        if !o.takeover && o.tag.is_none() && m.others_named(bus::node::CONTROLLER) > 0 {
            bail!("run {} already has a live controller: not joining beside it (to replace it, take over: controller-proc run --takeover, or SIMBUS_TAKEOVER=1)", o.run_id);
        }
        let info_pub = m.controller_info.publisher_builder().create().map_err(|e| anyhow!(bus::port_error("controller info publisher", e)))?;
        info_pub.send_copy(info).map_err(|e| anyhow!("controller info send: {e:?}"))?;
        // The echo's subscriber before the state's: the plant hands a newcomer both histories at
        // once, and the state (which wakes this process) must not come before the checkpoint.
        let echo = m.plant_checkpoint.subscriber_builder().buffer_size(2).history_request(1).create().map_err(|e| anyhow!(bus::port_error("checkpoint echo subscriber", e)))?;
        let states = m.state.subscriber_builder().buffer_size(4).create().map_err(|e| anyhow!(bus::port_error("state subscriber", e)))?;
        let state_listen = m.state_event.listener_builder().create().map_err(|e| anyhow!(bus::port_error("state listener", e)))?;
        let command_pub = m.command.publisher_builder().create().map_err(|e| anyhow!(bus::port_error("command publisher", e)))?;
        let command_notify = m.command_event.notifier_builder().create().map_err(|e| anyhow!(bus::port_error("command notifier", e)))?;
        let checkpoint_pub = bus::checkpoint_publisher(&m.controller_checkpoint).map_err(|e| anyhow!(e))?;
        Ok(Self { m, echo, states, state_listen, command_pub, command_notify, checkpoint_pub, info_pub })
    }

    /// The newest state of this run that has come, if any; a plant of another protocol is an
    /// error of its own kind.
    fn latest(&self, run: u64, tag: &str) -> Result<Option<PlantState>, Failure> {
        let mut latest = None;
        while let Some(s) = self.states.receive().map_err(|e| failed(anyhow!("state receive: {e:?}")))? {
            let st = *s.payload();
            match st.header.check(run, 0, None) {
                Ok(()) => latest = Some(st),
                Err(bus::Rejection::Protocol { got }) => {
                    return Err(Failure {
                        exit: RunExit::ProtocolMismatch,
                        error: anyhow!("the plant speaks protocol {got}, this controller protocol {}: build them from one simbus", bus::PROTOCOL_VERSION),
                    });
                }
                Err(r) => simbus_shared::say!("{tag}: refused a plant state: {r:?}"),
            }
        }
        Ok(latest)
    }
}

/// The plant's echoed checkpoints: the newest kept between looks.
struct Echo {
    last: Option<Checkpoint>,
}

impl Echo {
    /// The echoed checkpoint of tick `k − 1` of this run, if it has come.
    fn of(&mut self, echo: &bus::CheckpointSubscriber, run: u64, k: u64) -> Result<Option<&Checkpoint>> {
        while let Some(s) = echo.receive().map_err(|e| anyhow!("checkpoint receive: {e:?}"))? {
            self.last = Some(Checkpoint { header: s.user_header().header, bytes: s.payload().to_vec() });
        }
        Ok(self.last.as_ref().filter(|c| c.header.tick + 1 == k && c.header.run_id == run && c.header.protocol == bus::PROTOCOL_VERSION))
    }

    /// A restarted controller's resume: the plant, frozen while it waits, hands over the
    /// checkpoint of tick `k − 1` with its next look at its connections (before its next state,
    /// or within its poll period), so a controller that attached just after one looks for up to
    /// [`ECHO_WAIT`].
    fn wait_for(&mut self, echo: &bus::CheckpointSubscriber, run: u64, k: u64) -> Result<Option<Checkpoint>> {
        let started = Instant::now();
        loop {
            if let Some(c) = self.of(echo, run, k)? {
                return Ok(Some(c.clone()));
            }
            if started.elapsed() > ECHO_WAIT {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// How long a joining controller looks for the plant's echoed checkpoint: five of the plant's
/// poll periods.
const ECHO_WAIT: Duration = Duration::from_millis(100);

/// Restores a controller from a checkpoint's bytes; bytes it cannot read are an error, never a
/// guess.
fn restore(controller: &mut dyn Controller, c: &Checkpoint) -> Result<()> {
    let mut r = Reader::new(&c.bytes);
    guarded(|| "restore".into(), || controller.restore(&mut r))?.and_then(|()| r.finish()).map_err(|e| anyhow!("the checkpoint of tick {}: {e}", c.header.tick))
}

/// Acts out the process fault the plant passes on at tick `k` (a restarted process skips the
/// one at its first tick: its predecessor acted it).
fn act(fault: ProcessFault, k: u64, first: u64, o: &Options, tag: &str) {
    if o.restarted && k <= first {
        return;
    }
    match fault {
        ProcessFault::None => {}
        ProcessFault::Crash { index, restart, after_s } => {
            // The launcher reads how to restart from the status; then a real crash (SIGABRT).
            simbus_shared::say!("{tag}: scheduled crash: fault[{index}] at tick {k}; {} restart after {after_s} s", restart.name());
            let _ = ProcessStatus::ScheduledCrash { fault: index as usize, tick: k, restart, after_s }.write(o.status.as_deref());
            std::process::abort();
        }
        ProcessFault::Hang { index, duration_s } => {
            simbus_shared::say!("{tag}: scheduled hang: fault[{index}] tick {k} for {duration_s} s");
            std::thread::sleep(simbus_shared::args::duration(duration_s));
            simbus_shared::say!("{tag}: hang over (fault[{index}])");
        }
    }
}

/// Where a controller stands in its run.
struct Progress {
    run: u64,
    /// The next tick to answer (None before the first).
    expected: Option<u64>,
    /// The epoch this controller answers under: the plant's when it joins, one more when it
    /// takes over from a running controller (the plant then follows the new epoch).
    epoch: Option<u32>,
    /// Joined a run under way without resuming its checkpoint: said in every command.
    joined_cold: bool,
    first_tick: Option<u64>,
    echo: Echo,
}

fn failed(error: anyhow::Error) -> Failure {
    Failure { exit: RunExit::ProcessFailed, error }
}

/// Calls the controller's own code, turning a panic into an error that names the call (the
/// panic's message is on stderr too, from the default hook).
/// `f`, a panic in it an error naming `what` — made only then: the loop calls this twice a tick.
fn guarded<T>(what: impl FnOnce() -> String, f: impl FnOnce() -> T) -> Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let msg = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_else(|| "a panic".into());
        anyhow!("{} panicked: {msg}", what())
    })
}

/// Serves a run until the plant says it is over (or disappears for `o.plant_timeout`).
pub fn run(controller: &mut dyn Controller, o: &Options) -> Result<End, Failure> {
    let mut answered = false;
    serve(controller, o, &mut answered).map_err(|f| match f {
        // A refusal after the first answer is a failure mid-run.
        Failure { exit: RunExit::Refused, error } if answered => failed(error),
        f => f,
    })
}

fn serve(controller: &mut dyn Controller, o: &Options, answered: &mut bool) -> Result<End, Failure> {
    let refused = |error: anyhow::Error| {
        let exit = if error.downcast_ref::<bus::JoinError>().is_some_and(|e| matches!(e, bus::JoinError::OtherProtocol { .. })) { RunExit::ProtocolMismatch } else { RunExit::Refused };
        Failure { exit, error }
    };
    let tag = guarded(|| "name".into(), || controller.name()).map_err(refused)?;
    let telemetry = guarded(|| "telemetry".into(), || controller.telemetry()).map_err(refused)?;
    check_controller_name(&tag).map_err(|e| refused(anyhow!("{e}")))?;
    check_telemetry(&telemetry).map_err(|e| refused(anyhow!("{tag}: {e}")))?;
    let run = bus::run_number(&o.run_id);
    let info = ControllerInfo::of(Header::new(run, 0, 0), &tag, &telemetry, o.tag.unwrap_or(0)).map_err(|e| refused(anyhow!(e)))?;
    let layout = info.layout;
    let _hold = bus::RunHold::take(&o.run_id).map_err(|e| refused(anyhow!(e)))?;
    // A SIGTERM while iceoryx2 makes the services interrupts it (`…CreateError(Interrupt)`):
    // that is the signal's leaving, not a refusal of the run.
    let ports = match Ports::open(o, info) {
        Ok(p) => p,
        Err(_) if bus::terminated() => return Ok(End::Stopped),
        Err(e) => return Err(refused(e)),
    };
    let _ = ProcessStatus::Ready.write(o.status.as_deref());
    simbus_shared::trace::mark(&o.run_id, "controller", "joined");
    let waitset = bus::Waiter::waitset().map_err(|e| refused(anyhow!(e)))?;
    let waiter = bus::Waiter::new(&waitset, &ports.state_listen, bus::POLL).map_err(|e| refused(anyhow!(e)))?;
    let mut at = Progress { run, expected: None, epoch: None, joined_cold: false, first_tick: None, echo: Echo { last: None } };
    let mut values = vec![f64::NAN; telemetry.len()];
    let mut silent_since = Instant::now();
    // Before the first answer a failure is a refusal (nothing of this controller flew).
    let stage = |answered: bool| if answered { RunExit::ProcessFailed } else { RunExit::Refused };
    loop {
        if bus::terminated() {
            // Before its first answer too: the plant, flying no controller yet, ends the run
            // (a controller that has not answered is nobody's running one but the run's).
            leave(&ports, Header::new(run, at.epoch.unwrap_or(0), at.expected.unwrap_or(0)));
            return Ok(End::Stopped);
        }
        waiter.wait_unless(|| ports.states.has_samples().unwrap_or(true)).map_err(|e| Failure { exit: stage(*answered), error: anyhow!("waiting for the plant: {e}") })?;
        // A monitor or plant that subscribed since gets the declaration from the history now.
        let _ = ports.info_pub.update_connections();
        let Some(st) = ports.latest(run, &tag)? else {
            if silent_since.elapsed() > o.plant_timeout && !ports.m.present(bus::node::PLANT) {
                return Err(Failure { exit: stage(*answered), error: anyhow!("the plant is gone (no state for {:.1} s and no plant node)", o.plant_timeout.as_secs_f64()) });
            }
            continue;
        };
        silent_since = Instant::now();
        let fail = |error: anyhow::Error, answered: bool| Failure { exit: stage(answered), error };
        if bus::TickKind::of(st.kind).map_err(|e| fail(e.into(), *answered))? == bus::TickKind::End {
            simbus_shared::trace::mark(&o.run_id, "controller", "end");
            return Ok(End::RunOver { last_tick: st.header.tick.saturating_sub(1) });
        }
        let k = st.header.tick;
        if at.epoch.is_some_and(|e| st.header.epoch > e) {
            return Ok(End::Superseded { tick: k, epoch: st.header.epoch });
        }
        if at.expected.is_some_and(|e| k < e) {
            continue; // already answered
        }
        let my_epoch = *at.epoch.get_or_insert(st.header.epoch + u32::from(o.takeover));
        let followed = st.header.epoch >= my_epoch;
        if !join(controller, &ports, &mut at, o, k, my_epoch, followed, &tag).map_err(|e| fail(e, *answered))? {
            continue;
        }
        let first = *at.first_tick.get_or_insert(k);
        act(ProcessFault::of(&st).map_err(|e| fail(e.into(), *answered))?, k, first, o, &tag);
        values.fill(f64::NAN);
        let command = guarded(|| format!("step (tick {k})"), || controller.step(&st.observation, &mut values)).map_err(failed)?;
        let mut header = Header::new(run, my_epoch, k);
        if let Some(p) = o.protocol {
            header.protocol = p;
        }
        // The checkpoint first: the plant takes it when the command comes.
        let mut w = Writer::new();
        guarded(|| format!("save (tick {k})"), || controller.save(&mut w)).and_then(|r| r.map_err(|e| anyhow!("{tag}: saving its state at tick {k}: {e}"))).map_err(failed)?;
        bus::send_checkpoint(&ports.checkpoint_pub, header, w.bytes()).map_err(|e| failed(anyhow!("tick {k}: {e}")))?;
        let flags = CommandFlags { cold_join: at.joined_cold, leaving: false }.bits();
        let msg = ControlCommand { header, flags, _pad: 0, command: WireCommand::of(&command), telemetry: Telemetry::new(layout, &values) };
        ports.command_pub.send_copy(msg).map_err(|e| failed(anyhow!("command send: {e:?}")))?;
        let _ = ports.command_notify.notify();
        at.expected = Some(k + 1);
        if !*answered {
            simbus_shared::trace::mark(&o.run_id, "controller", "first-answer");
        }
        *answered = true;
    }
}

/// Tells the plant this controller leaves (a command with only [`CommandFlags::leaving`]): it
/// may be one of several processes of a command line, whose exit the launcher sees only when
/// the last of them ends. Best effort: a plant already gone needs no word.
fn leave(ports: &Ports, header: Header) {
    let msg = ControlCommand { header, flags: CommandFlags { cold_join: false, leaving: true }.bits(), _pad: 0, command: WireCommand::default(), telemetry: Telemetry::default() };
    if ports.command_pub.send_copy(msg).is_ok() {
        let _ = ports.command_notify.notify();
    }
}

/// A controller's first tick: how it starts (fresh at tick 0; from the running controller's
/// checkpoint when taking over; from the plant's echo when restarted; cold when asked or when
/// there is none). False when it must wait for a later state (a takeover whose echo has not
/// come: the running controller keeps the plant going meanwhile).
#[allow(clippy::too_many_arguments)]
fn join(controller: &mut dyn Controller, ports: &Ports, at: &mut Progress, o: &Options, k: u64, epoch: u32, followed: bool, tag: &str) -> Result<bool> {
    // A warm takeover the plant does not follow yet (its states still carry the old epoch)
    // starts every tick from the running controller's checkpoint of k − 1: it may run behind the
    // plant and miss states, and a tick it missed must not leave its own state one step short.
    if o.takeover && !o.cold && !followed && k > 0 {
        let Some(c) = at.echo.of(&ports.echo, at.run, k)? else { return Ok(false) };
        restore(controller, c)?;
        if at.expected.is_none() {
            simbus_shared::say!("{tag}: taking over at tick {k} under epoch {epoch}, from the running controller's checkpoint of tick {}", c.header.tick);
        }
        return Ok(true);
    }
    if at.expected.is_some() || k == 0 {
        if o.takeover && at.expected.is_none() {
            simbus_shared::say!("{tag}: taking over at tick {k} under epoch {epoch}");
        }
        return Ok(true);
    }
    if o.cold {
        simbus_shared::say!("{tag}: joined at tick {k} cold (as asked)");
        at.joined_cold = true;
    } else if let Some(c) = at.echo.wait_for(&ports.echo, at.run, k)? {
        restore(controller, &c)?;
        simbus_shared::say!("{tag}: resumed at tick {k} from the checkpoint of tick {}", c.header.tick);
    } else {
        simbus_shared::say!("{tag}: joined at tick {k} cold (the plant holds no checkpoint for tick {})", k - 1);
        at.joined_cold = true;
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn the_launchers_environment_gives_the_options_and_a_bad_value_is_named() {
        let o = Options::from_vars(vars(&[(env::RUN_ID, "r-1"), (env::TAKEOVER, "1"), (env::STATUS, "/x/s.json"), (env::PLANT_TIMEOUT_S, "2.5")])).unwrap();
        assert_eq!((o.run_id.as_str(), o.takeover, o.cold, o.restarted), ("r-1", true, false, false));
        assert_eq!((o.status, o.plant_timeout), (Some(PathBuf::from("/x/s.json")), Duration::from_secs_f64(2.5)));
        assert!(Options::from_vars(vars(&[])).unwrap_err().to_string().contains("SIMBUS_RUN_ID"));
        assert!(Options::from_vars(vars(&[(env::RUN_ID, "Bad Id")])).is_err());
        let e = Options::from_vars(vars(&[(env::RUN_ID, "r"), (env::COLD, "yes")])).unwrap_err().to_string();
        assert!(e.contains("SIMBUS_COLD") && e.contains("yes"), "{e}");
        for extreme in ["-1", "0", "nan", "inf", "1e300", "5e-324"] {
            let e = Options::from_vars(vars(&[(env::RUN_ID, "r"), (env::PLANT_TIMEOUT_S, extreme)])).unwrap_err().to_string();
            assert!(e.contains("SIMBUS_PLANT_TIMEOUT_S") && e.contains("at most"), "{e}");
        }
    }

    /// A controller may save as much as the SDK allows, and the wire holds all of it.
    #[test]
    fn the_wire_checkpoint_holds_what_the_sdk_lets_a_controller_save() {
        assert_eq!(crate::CHECKPOINT_BYTES, bus::CHECKPOINT_BYTES);
    }
}
