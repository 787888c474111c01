//! The plant's end of the bus: publishes each tick's state, waits (bounded) for the matching
//! command, and watches the controller's health while it waits; follows a recording monitor.
//! [`sim::fly`] runs the loop; this is its [`ControlLink`].

use anyhow::{anyhow, bail, Context, Result};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::header::payload_header::PayloadHeader;
use sim::fly::{ControlLink, Ending, LinkAccount, TickInput, TickOutput};
use simbus_shared::bus::{self, ControlCommand, ControlSample, Header, PlantState, ProcessFault, Rejection, Telemetry, TickKind};
use simbus_shared::interface::Command;
use simbus_shared::scenario::{Fault, MonitorMode, SilentPolicy};
use simbus_shared::status::RunExit;
use simbus_shared::succession::{Succession, Verdict};
use simbus_shared::summary::{BusAccount, ControllerEvent, MonitorAccount, RunMode, Start};
use simbus_shared::trajectory::outcome::Outcome;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use bus::Svc;

/// What the plant does while no controller answers.
#[derive(Debug, Clone, Copy)]
pub struct WaitPolicy {
    /// Longest the plant holds simulation time waiting for a command, s.
    pub max_wait_s: f64,
    /// A command later than this is a missed deadline, s.
    pub deadline_s: f64,
    pub on_silent: SilentPolicy,
    /// Simulation seconds per wall second (None: as fast as possible).
    pub pace: Option<f64>,
}

/// The plant's ports on a run. The membership (node and services) stays alive with them.
struct Ports<'w> {
    bus: bus::Membership,
    state_pub: iceoryx2::port::publisher::Publisher<Svc, PlantState, ()>,
    state_notify: iceoryx2::port::notifier::Notifier<Svc>,
    command_sub: iceoryx2::port::subscriber::Subscriber<Svc, ControlCommand, ()>,
    /// Sleeps until the controller notifies, at most [`bus::POLL`] without a notification.
    waiter: bus::Waiter<'w>,
    progress_sub: iceoryx2::port::subscriber::Subscriber<Svc, bus::MonitorProgress, ()>,
    /// The controllers' checkpoints, and the plant's echo of the applied one's.
    checkpoint_sub: bus::CheckpointSubscriber,
    checkpoint_pub: bus::CheckpointPublisher,
    /// The controllers' declarations (name, telemetry).
    info_sub: iceoryx2::port::subscriber::Subscriber<Svc, bus::ControllerInfo, ()>,
}

/// What the plant knows of its monitor(s).
#[derive(Default)]
struct MonitorWatch {
    /// How the monitor is treated (None: there is none).
    mode: Option<MonitorMode>,
    /// Record mode: the plant stays within the window of the monitor's last reported tick while
    /// it follows one; a monitor that falls silent or dies is let go until one reports again.
    following: bool,
    next: u64,
    /// Each monitor process's latest report, by publisher: the summary's account of what the
    /// monitors missed.
    reports: BTreeMap<bus::PublisherId, bus::MonitorProgress>,
    waits: u64,
}

/// What the plant knows of its controller(s).
#[derive(Default)]
struct ControllerWatch {
    /// Who the running controller is (its node, its epoch; restarts, swaps and intruders).
    succession: Succession,
    /// Commands of intruders (second controllers, or ones the launcher did not start): ignored.
    intruder_commands: u64,
    /// Why a controller's declaration was refused, if one was.
    refused_declaration: Option<String>,
    restarts: u64,
    seen_dead: u64,
    events: Vec<ControllerEvent>,
    /// The controller missed its deadline and has not answered since.
    hung: bool,
    /// The last accepted command, as checked when it came.
    last_command: Option<(Command, Telemetry)>,
    /// The control sample the tick just flown was flown on, for the next state to carry.
    applied_sample: Option<ControlSample>,
    held_ticks: u64,
    /// The declarations seen, by layout.
    declared: BTreeMap<u32, bus::Declaration>,
    /// The name each controller node declared: two controllers may declare one layout (the
    /// same telemetry), and the run is named by the one whose commands flew.
    names: BTreeMap<bus::NodeId, String>,
    /// The running controller said it leaves after its answer to this tick: the run ends when
    /// the next tick's command is awaited, that answer flown.
    left_after: Option<u64>,
}

impl ControllerWatch {
    /// The name the controller of a layout declared ("undeclared" for one never seen).
    fn name_of(&self, layout: u32) -> String {
        self.declared.get(&layout).map_or_else(|| format!("undeclared ({layout:#x})"), |d| d.name.clone())
    }
}

#[derive(Default)]
struct Waits {
    rejected: u64,
    over_deadline: u64,
    longest_s: f64,
    /// Pacing: when tick 0 went out, and the wall time spent frozen waiting for a controller
    /// (a paced run shifts its schedule by it).
    started: Option<Instant>,
    frozen_s: f64,
}

/// How one wait for a command went so far.
struct Silence {
    started: Instant,
    controller_alive: bool,
    reported: bool,
}

pub struct BusLink<'w> {
    run: u64,
    /// The run's id, for the trace's marks.
    run_id: String,
    epoch: u32,
    ports: Ports<'w>,
    policy: WaitPolicy,
    monitor: MonitorWatch,
    controller: ControllerWatch,
    waits: Waits,
    log: Vec<String>,
    /// Why the run cannot start (a peer that never came): its first tick is refused with this,
    /// so the run ends aborted with a summary, as one stopped later does.
    not_started: Option<String>,
    /// The scenario's controller-process faults (crash, hang) by index, passed on to the
    /// controller at the ticks they act.
    process_faults: Vec<(usize, Fault)>,
    /// The plant's status file, if the launcher gave it one: where it says at once that the
    /// running controller left.
    status: Option<std::path::PathBuf>,
}

impl<'w> BusLink<'w> {
    /// The plant's ports on a run it has joined as `m`; `waiter` watches the command event.
    pub fn connect(m: bus::Membership, run_id: &str, waiter: bus::Waiter<'w>, policy: WaitPolicy, tag: Option<u64>) -> Result<Self> {
        let state_pub = m.state.publisher_builder().create().map_err(|e| anyhow!("state publisher: {e:?}"))?;
        let state_notify = m.state_event.notifier_builder().create().map_err(|e| anyhow!("state notifier: {e:?}"))?;
        let command_sub = m.command.subscriber_builder().create().map_err(|e| anyhow!("command subscriber: {e:?}"))?;
        let progress_sub = m.progress.subscriber_builder().create().map_err(|e| anyhow!("progress subscriber: {e:?}"))?;
        let checkpoint_sub = m.controller_checkpoint.subscriber_builder().buffer_size(8).create().map_err(|e| anyhow!("checkpoint subscriber: {e:?}"))?;
        let checkpoint_pub = bus::checkpoint_publisher(&m.plant_checkpoint).map_err(|e| anyhow!(e))?;
        let info_sub = m.controller_info.subscriber_builder().buffer_size(4).create().map_err(|e| anyhow!("controller info subscriber: {e:?}"))?;
        Ok(Self {
            run: bus::run_number(run_id),
            run_id: run_id.to_owned(),
            epoch: 0,
            ports: Ports { bus: m, state_pub, state_notify, command_sub, waiter, progress_sub, checkpoint_sub, checkpoint_pub, info_sub },
            policy,
            monitor: MonitorWatch::default(),
            controller: ControllerWatch { succession: Succession::new(tag), ..ControllerWatch::default() },
            waits: Waits::default(),
            log: Vec::new(),
            not_started: None,
            process_faults: Vec::new(),
            status: None,
        })
    }

    /// The controller-process faults of the scenario, for the controller to act out.
    pub fn pass_on_faults(&mut self, faults: &[Fault]) {
        self.process_faults = faults.iter().cloned().enumerate().filter(|(_, f)| matches!(f, Fault::ControllerCrash { .. } | Fault::ControllerHang { .. })).collect();
    }

    /// The process fault acting at a tick whose fault mask is `mask`, if any.
    fn process_fault(&self, mask: u32) -> ProcessFault {
        let acting = self.process_faults.iter().find(|(i, _)| mask & (1 << i) != 0);
        match acting {
            Some(&(i, Fault::ControllerCrash { restart, restart_after_s, .. })) => ProcessFault::Crash { index: i as u32, restart, after_s: restart_after_s },
            Some(&(i, Fault::ControllerHang { duration_s, .. })) => ProcessFault::Hang { index: i as u32, duration_s },
            _ => ProcessFault::None,
        }
    }

    /// Takes the declarations that came; a malformed one is logged and left unknown (its
    /// controller's telemetry then counts for nothing in the summary, and a first command under
    /// it ends the run saying why). A declaration of another protocol is the controller's
    /// protocol.
    fn read_declarations(&mut self) -> Result<()> {
        while let Some(s) = self.ports.info_sub.receive().map_err(|e| anyhow!("controller info receive: {e:?}"))? {
            let info = *s.payload();
            match info.header.check(self.run, 0, None) {
                Err(Rejection::Protocol { got }) => self.other_protocol(s.header().node_id(), got)?,
                Err(_) => continue,
                Ok(()) => {}
            }
            self.controller.succession.declared(s.header().node_id(), info.tag);
            match info.declaration() {
                Ok(d) => {
                    self.controller.names.insert(s.header().node_id(), d.name.clone());
                    if !self.controller.declared.contains_key(&d.layout) {
                        self.log(format!("controller {} declared {} telemetry values", d.name, d.telemetry.len()));
                    }
                    self.controller.declared.insert(d.layout, d);
                }
                Err(e) => {
                    self.log(format!("refused a controller's declaration: {e}"));
                    self.controller.refused_declaration = Some(e);
                }
            }
        }
        Ok(())
    }

    /// A message of protocol `got` from `node`: the run cannot go on with a controller that
    /// speaks another protocol — unless a live controller of this one runs, and this is a second
    /// process beside it (then it is an intruder like any other).
    fn other_protocol(&mut self, node: bus::NodeId, got: u32) -> Result<()> {
        let running = self.controller.succession.bound().filter(|b| *b != node && self.ports.bus.node_alive(b));
        if running.is_some() {
            self.controller.intruder_commands += 1;
            return Ok(());
        }
        Err(Ending::new(RunExit::ProtocolMismatch, "controller", format!("the controller speaks protocol {got}, this plant protocol {}: build them from one simbus", bus::PROTOCOL_VERSION)).into())
    }

    /// Waits until a controller and (`need_monitor`) a monitor are attached, so that no tick is
    /// missed; SIGTERM or SIGINT ends the wait (the run then ends aborted, with its summary).
    pub fn wait_for_peers(&mut self, need_monitor: bool, timeout: Duration) -> Result<()> {
        let start = Instant::now();
        loop {
            if bus::terminated() {
                bail!("stopped by a signal (SIGTERM or SIGINT) waiting for its peers");
            }
            // The controller subscribes to states and publishes commands; the monitor subscribes
            // to both. Counting ports (not just nodes) closes the window in which a node exists
            // but has not yet opened its subscriber.
            let b = &self.ports.bus;
            let subscribers = b.state.dynamic_config().number_of_subscribers();
            let controller = b.command.dynamic_config().number_of_publishers() >= 1;
            let monitor = !need_monitor || (subscribers >= 2 && b.command.dynamic_config().number_of_subscribers() >= 2);
            let _ = self.ports.state_pub.update_connections();
            if controller && monitor && subscribers >= 1 {
                return Ok(());
            }
            if start.elapsed() > timeout {
                bail!("no {} after {:.0} s", if controller { "monitor" } else { "controller" }, timeout.as_secs_f64());
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// From now on, treat the monitor this way.
    pub fn follow_monitor(&mut self, mode: Option<MonitorMode>) {
        self.monitor.mode = mode;
        self.monitor.following = mode == Some(MonitorMode::Record);
    }

    /// Takes the monitors' progress reports; a record-mode monitor reporting again (a rejoined
    /// one) is followed again.
    fn read_progress(&mut self) -> Result<()> {
        while let Some(p) = self.ports.progress_sub.receive().map_err(|e| anyhow!("progress receive: {e:?}"))? {
            let r = *p.payload();
            if r.header.check(self.run, 0, None).is_err() {
                continue;
            }
            let port = p.header().publisher_id();
            if !self.monitor.reports.contains_key(&port) && !self.monitor.reports.is_empty() {
                self.log(format!("a monitor (re)joined; it needs tick {} next", r.header.tick));
            }
            self.monitor.reports.insert(port, r);
            self.monitor.next = r.header.tick;
            if self.monitor.mode == Some(MonitorMode::Record) && r.record == 1 && r.finished == 0 {
                self.monitor.following = true;
            }
        }
        Ok(())
    }

    /// Recording: wait until the monitor is within the window of `tick`, bounded by max_wait_s.
    /// A monitor that is gone or not catching up is logged and let go: the loop goes on.
    fn keep_within_monitor(&mut self, tick: u64) -> Result<()> {
        self.read_progress()?;
        if !self.monitor.following {
            return Ok(());
        }
        let started = Instant::now();
        let mut waited = false;
        loop {
            if tick < self.monitor.next + bus::RECORD_WINDOW {
                self.monitor.waits += u64::from(waited);
                return Ok(());
            }
            waited = true;
            let gone = !self.ports.bus.present(bus::node::MONITOR);
            if gone || started.elapsed().as_secs_f64() > self.policy.max_wait_s {
                let why = if gone { "is gone" } else { "is not catching up" };
                let behind = tick - self.monitor.next;
                self.log(format!("tick {tick}: the monitor {why} ({behind} ticks behind); the loop goes on without waiting for it until a monitor reports again"));
                self.monitor.following = false;
                return Ok(());
            }
            std::thread::sleep(Duration::from_micros(200));
            self.read_progress()?;
        }
    }

    /// After the end marker: give the monitor a moment to send its last report, for the summary.
    fn await_monitor_account(&mut self) -> Result<()> {
        let Some(mode) = self.monitor.mode else { return Ok(()) };
        let limit = Duration::from_secs(if mode == MonitorMode::Record { 5 } else { 1 });
        let started = Instant::now();
        while started.elapsed() < limit {
            self.read_progress()?;
            if self.monitor.reports.values().any(|r| r.finished == 1) || !self.ports.bus.present(bus::node::MONITOR) {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    }

    fn publish(&self, msg: PlantState) -> Result<()> {
        // A controller that has just attached (a restart, a takeover) gets the echoed checkpoint
        // from the history now, before the state that wakes it (cheap when nobody new came).
        let _ = self.ports.checkpoint_pub.update_connections();
        let sample = self.ports.state_pub.loan_uninit().map_err(|e| anyhow!("loan: {e:?}"))?;
        sample.write_payload(msg).send().map_err(|e| anyhow!("send state: {e:?}"))?;
        let _ = self.ports.state_notify.notify();
        Ok(())
    }

    fn log(&mut self, line: String) {
        simbus_shared::say!("plant-proc: {line}");
        self.log.push(line);
    }

    /// A paced run sleeps until tick `t_s` is due on the wall clock — in slices of at most
    /// [`bus::POLL`], so that SIGTERM is seen at once however slow the pace (a tick can be due
    /// minutes later), and the run ends with its summary.
    fn pace(&mut self, t_s: f64) {
        let Some(pace) = self.policy.pace else { return };
        let start = *self.waits.started.get_or_insert_with(Instant::now);
        let due = simbus_shared::args::duration(t_s / pace + self.waits.frozen_s);
        while let Some(rest) = due.checked_sub(start.elapsed()).filter(|r| !r.is_zero()) {
            if bus::terminated() {
                return;
            }
            std::thread::sleep(rest.min(bus::POLL));
        }
    }

    fn state_message(&mut self, i: &TickInput) -> PlantState {
        let applied = self.controller.applied_sample.take();
        let mut st = PlantState {
            header: Header::new(self.run, self.epoch, i.tick),
            kind: if i.last { TickKind::Last } else { TickKind::Normal }.code(),
            previous_applied: u32::from(applied.is_some()),
            applied: applied.unwrap_or_default(),
            observation: i.observation,
            sample: i.plant,
            ..PlantState::default()
        };
        self.process_fault(i.plant.fault_active).put(&mut st);
        st
    }

    /// The commands that came for tick `i`: the newest epoch's valid one from the running
    /// controller, if any (who that is, [`Succession`] decides: restarts, swaps and intruders
    /// are noted as it judges them).
    fn take_command(&mut self, i: &TickInput) -> Result<Option<ControlCommand>> {
        // Declarations first: a newcomer is judged by the tag it declared.
        self.read_declarations()?;
        if let Some(tick) = self.controller.left_after {
            return Err(left(Some(tick)));
        }
        let mut found: Option<ControlCommand> = None;
        while let Some(sample) = self.ports.command_sub.receive().map_err(|e| anyhow!("receive: {e:?}"))? {
            let c = *sample.payload();
            let node = sample.header().node_id();
            if c.flags & bus::CommandFlags::LEAVING != 0 && c.header.check(self.run, 0, None).is_ok() {
                if self.is_running_controller_leaving(i, node) {
                    // Its last answer: this tick's, the one before, or none yet.
                    let last = if found.is_some() { Some(i.tick) } else { self.controller.succession.bound().and(i.tick.checked_sub(1)) };
                    let _ = simbus_shared::status::ProcessStatus::Ending { exit: RunExit::ControllerExited, reason: left_reason(last) }.write(self.status.as_deref());
                    if found.is_some() {
                        self.controller.left_after = Some(i.tick);
                        break;
                    }
                    return Err(left(last));
                }
                continue;
            }
            match c.header.check(self.run, 0, Some(i.tick)) {
                Ok(()) => {}
                Err(Rejection::Protocol { got }) => {
                    self.waits.rejected += 1;
                    self.other_protocol(node, got)?;
                    continue;
                }
                Err(Rejection::WrongTick { .. } | Rejection::StaleEpoch { .. }) => {
                    self.waits.rejected += 1;
                    continue;
                }
                Err(r) => {
                    self.waits.rejected += 1;
                    self.log(format!("tick {}: refused a command: {r:?}", i.tick));
                    continue;
                }
            }
            let flags = bus::CommandFlags::of(c.flags);
            if let Err(e) = flags.and_then(|_| c.command.command()) {
                self.waits.rejected += 1;
                self.log(format!("tick {}: refused a command: {e}", i.tick));
                continue;
            }
            let b = &self.ports.bus;
            let verdict = self.controller.succession.judge(node, c.header.epoch, |n| b.node_alive(n));
            match verdict {
                Verdict::Running | Verdict::First => {}
                Verdict::Restart => self.restarted(i, flags.is_ok_and(|f| f.cold_join)),
                Verdict::Swap { from } => {
                    self.read_declarations()?;
                    let controller = self.controller.name_of(c.telemetry.layout);
                    self.log(format!("tick {}: controller swapped: epoch {from} → {} ({controller})", i.tick, c.header.epoch));
                    self.controller.events.push(ControllerEvent::Swap { tick: i.tick, t_s: i.t_s, epoch: c.header.epoch, controller });
                }
                Verdict::Stale | Verdict::Pending => {
                    self.waits.rejected += 1;
                    continue;
                }
                Verdict::Intruder { first } => {
                    self.controller.intruder_commands += 1;
                    self.waits.rejected += 1;
                    if first {
                        self.controller.events.push(ControllerEvent::SecondController { tick: i.tick, t_s: i.t_s });
                        self.log(format!("tick {}: a second controller answers under epoch {} while the run's is alive, or was not started by the run's launcher: its commands are ignored (a controller that replaces another joins with --takeover)", i.tick, c.header.epoch));
                    }
                    continue;
                }
            }
            self.epoch = self.controller.succession.epoch();
            found = Some(c);
        }
        Ok(found)
    }

    /// A controller says it leaves the run (stopped by a signal): the running one's leaving ends
    /// the run at once, whatever else of its command line lives on; another's (an intruder, one
    /// that never answered) changes nothing. A signal to the plant too (Ctrl-C to the whole run)
    /// is the run's end, not the controller's.
    fn is_running_controller_leaving(&mut self, i: &TickInput, node: bus::NodeId) -> bool {
        if bus::terminated() {
            return false;
        }
        // Before any controller answered, or once the running one is dead (a restart stopped at
        // its start), the one that leaves is the run's: nobody else is flying it.
        let b = &self.ports.bus;
        let running = self.controller.succession.bound().is_none_or(|bound| bound == node || !b.node_alive(&bound));
        if !running {
            self.log(format!("tick {}: a controller that is not the running one left", i.tick));
        }
        running
    }

    fn restarted(&mut self, i: &TickInput, cold: bool) {
        self.controller.restarts += 1;
        let start = if cold { Start::Cold } else { Start::Warm };
        self.controller.events.push(ControllerEvent::Restart { tick: i.tick, t_s: i.t_s, start });
        self.log(format!("tick {}: a new controller process answers ({} start)", i.tick, if start == Start::Cold { "cold" } else { "warm" }));
    }

    /// Nothing came for a poll period: is the controller there at all?
    fn check_alive(&mut self, i: &TickInput, w: &mut Silence) {
        // The running controller's own node: an intruder beside it (a second controller of the
        // launcher's own line, one started by hand) does not keep a dead controller alive.
        let alive = match self.controller.succession.bound() {
            Some(node) => self.ports.bus.node_alive(&node),
            None => self.ports.bus.present(bus::node::CONTROLLER),
        };
        if !alive && w.controller_alive {
            self.controller.seen_dead += 1;
            self.controller.events.push(ControllerEvent::ControllerDead { tick: i.tick, t_s: i.t_s });
            bus::clean_dead_nodes(&self.ports.bus.cfg);
            self.log(format!("tick {}: controller gone; simulation time frozen at {:.2} s", i.tick, i.t_s));
        }
        w.controller_alive = alive;
        // A newcomer gets the checkpoint to resume from, then the current state, from the
        // histories (in that order: the state wakes it, and the checkpoint must be there by then).
        let _ = self.ports.checkpoint_pub.update_connections();
        let _ = self.ports.state_pub.update_connections();
    }

    /// Holding a hung controller: the tick is flown on the last command.
    fn hold(&mut self, w: &Silence) -> Option<TickOutput> {
        if !(self.controller.hung && self.policy.on_silent == SilentPolicy::Hold && w.controller_alive) {
            return None;
        }
        let (command, telemetry) = self.controller.last_command?;
        self.controller.held_ticks += 1;
        let out = TickOutput::of(&command, telemetry);
        self.controller.applied_sample = Some(out.sample);
        Some(out)
    }

    /// Alive but silent past the deadline is a hung controller; silent past max_wait_s ends the
    /// run.
    fn check_silence(&mut self, i: &TickInput, w: &mut Silence) -> Result<()> {
        let waited = w.started.elapsed().as_secs_f64();
        if waited > self.policy.deadline_s && w.controller_alive && !w.reported && !self.controller.hung {
            w.reported = true;
            self.controller.hung = true;
            self.log(format!("tick {}: controller alive but silent for {:.2} s (deadline {:.2} s); policy {:?}", i.tick, waited, self.policy.deadline_s, self.policy.on_silent));
            self.controller.events.push(ControllerEvent::MissedDeadline { tick: i.tick, t_s: i.t_s, policy: self.policy.on_silent });
            if self.policy.on_silent == SilentPolicy::Abort {
                bail!("controller hung at tick {} (silent {:.2} s past its {:.2} s deadline)", i.tick, waited, self.policy.deadline_s);
            }
        }
        if waited > self.policy.max_wait_s {
            if !w.controller_alive {
                bail!("the controller is gone and no controller answered in its place for tick {} within {:.1} s", i.tick, self.policy.max_wait_s);
            }
            bail!("no command for tick {} within {:.1} s", i.tick, self.policy.max_wait_s);
        }
        Ok(())
    }

    /// Waits for tick `i`'s command: looks for it for up to [`bus::HANDOFF`] (yielding between
    /// looks), then sleeps until the controller notifies or one poll period passes without,
    /// watching its health; holding, a tick is flown at once
    /// on the last command unless an answer is already here.
    fn await_command(&mut self, i: &TickInput) -> Result<Result<ControlCommand, TickOutput>> {
        let mut w = Silence { started: Instant::now(), controller_alive: true, reported: false };
        loop {
            if bus::terminated() {
                bail!("stopped by a signal (SIGTERM or SIGINT) waiting for the command of tick {}", i.tick);
            }
            let woke = if self.controller.hung && self.policy.on_silent == SilentPolicy::Hold {
                self.ports.waiter.drain().map_err(|e| anyhow!("reading the command event: {e}"))?
            } else {
                let commands = &self.ports.command_sub;
                self.ports.waiter.wait_unless(|| commands.has_samples().unwrap_or(true)).map_err(|e| anyhow!("waiting for a command: {e}"))?
            };
            if let Some(c) = self.take_command(i)? {
                return Ok(Ok(c));
            }
            if !woke {
                self.check_alive(i, &mut w);
            }
            if let Some(out) = self.hold(&w) {
                return Ok(Err(out));
            }
            self.check_silence(i, &mut w)?;
        }
    }

    /// A command has come after `waited_s`: the controller answers again, perhaps under a new
    /// epoch (a swap).
    fn accept(&mut self, i: &TickInput, found: ControlCommand, waited_s: f64) -> Result<TickOutput> {
        if self.controller.hung {
            self.controller.events.push(ControllerEvent::Answered { tick: i.tick, t_s: i.t_s, waited_s });
            self.controller.hung = false;
        }
        self.read_declarations()?;
        let layout = found.telemetry.layout;
        if !self.controller.declared.contains_key(&layout) {
            self.log(format!("tick {}: the command's telemetry (layout {layout:#x}) was never declared: it counts for nothing in the summary", i.tick));
        }
        let command = found.command.command().map_err(|e| anyhow!("tick {}: {e}", i.tick))?;
        let out = TickOutput::of(&command, found.telemetry);
        self.controller.last_command = Some((command, found.telemetry));
        self.controller.applied_sample = Some(out.sample);
        self.waits.longest_s = self.waits.longest_s.max(waited_s);
        if waited_s > self.policy.deadline_s {
            self.waits.over_deadline += 1;
        }
        // Paced runs shift their schedule by the time spent frozen (a wait longer than a tick's
        // worth of pacing would otherwise be caught up at full speed).
        if waited_s > 0.1 {
            self.waits.frozen_s += waited_s;
        }
        self.echo_checkpoint(i.tick)?;
        Ok(out)
    }

    /// Takes the checkpoints that came and echoes the one the bound controller sent with its
    /// answer to `tick` (it sends it before the command): what a restarted controller resumes
    /// from. Another node's, or another tick's, is dropped.
    fn echo_checkpoint(&mut self, tick: u64) -> Result<()> {
        while let Some(s) = self.ports.checkpoint_sub.receive().map_err(|e| anyhow!("checkpoint receive: {e:?}"))? {
            let h = s.user_header().header;
            if Some(s.header().node_id()) == self.controller.succession.bound() && h.tick == tick && h.run_id == self.run && h.epoch == self.epoch {
                bus::send_checkpoint(&self.ports.checkpoint_pub, h, s.payload()).map_err(|e| anyhow!("echo: {e}"))?;
            }
        }
        Ok(())
    }
}

impl ControlLink for BusLink<'_> {
    fn exchange(&mut self, i: &TickInput) -> Result<TickOutput> {
        if let Some(why) = &self.not_started {
            bail!("{why}");
        }
        if bus::terminated() {
            bail!("stopped by a signal (SIGTERM or SIGINT) before tick {}", i.tick);
        }
        self.pace(i.t_s);
        self.keep_within_monitor(i.tick)?;
        let msg = self.state_message(i);
        self.publish(msg)?;
        let started = Instant::now();
        let out = match self.await_command(i)? {
            Ok(found) => self.accept(i, found, started.elapsed().as_secs_f64()),
            Err(held) => Ok(held),
        };
        if i.tick == 0 {
            simbus_shared::trace::mark(&self.run_id, "plant", "first-answer");
        }
        out
    }

    fn finish(&mut self, ticks: u64, outcome: Outcome) -> Result<()> {
        simbus_shared::trace::mark(&self.run_id, "plant", "last-tick");
        // An end marker past the last tick (at 0 when none was flown): peers stop waiting.
        let applied = self.controller.applied_sample.take();
        let msg = PlantState {
            header: Header::new(self.run, self.epoch, ticks),
            kind: TickKind::End.code(),
            outcome: outcome.code(),
            previous_applied: u32::from(applied.is_some()),
            applied: applied.unwrap_or_default(),
            ..PlantState::default()
        };
        self.publish(msg)?;
        let r = self.await_monitor_account();
        simbus_shared::trace::mark(&self.run_id, "plant", "monitor-account");
        r
    }

    fn account(&self) -> LinkAccount {
        let m = &self.monitor;
        let (missed, dropped): (u64, u64) = m.reports.values().fold((0, 0), |(a, b), r| (a + r.missed, b + r.dropped));
        let monitor = MonitorAccount { mode: m.mode, processes: m.reports.len(), ticks_missed: missed, rerun_dropped: dropped, waits: m.waits, saw_end: m.reports.values().any(|r| r.finished == 1) };
        let c = &self.controller;
        LinkAccount {
            // The controller that answered last, by the name its node declared (none before a
            // first answer).
            controller: c.last_command.map(|(_, t)| c.succession.bound().and_then(|n| c.names.get(&n).cloned()).unwrap_or_else(|| c.name_of(t.layout))),
            controller_restarts: c.restarts,
            monitor_dropped: missed + dropped,
            bus: Some(BusAccount {
                controller_deaths_seen: c.seen_dead,
                rejected_messages: self.waits.rejected,
                waits_over_deadline: self.waits.over_deadline,
                longest_wait_s: self.waits.longest_s,
                held_ticks: c.held_ticks,
                intruder_commands: c.intruder_commands,
                controller_events: c.events.clone(),
                monitor,
                log: self.log.clone(),
            }),
        }
    }

    fn telemetry(&self, layout: u32) -> Option<Vec<simbus_shared::interface::Channel>> {
        self.controller.declared.get(&layout).map(|d| d.telemetry.clone())
    }

    fn refused_declaration(&self) -> Option<String> {
        self.controller.refused_declaration.clone()
    }

    fn mode(&self) -> RunMode {
        RunMode::Bus
    }
}

/// Joins the run as its plant, waits for its peers as the monitor mode asks, and flies the
/// scenario. `monitor`: None for the scenario's choice, Some(None) to run without a monitor;
/// `tag`: the launcher's, which its controllers declare (see [`Succession`]).
pub fn run_on_bus(
    prepared: &sim::Prepared,
    run_id: &str,
    max_wait_s: Option<f64>,
    pace: Option<f64>,
    monitor: Option<Option<MonitorMode>>,
    tag: Option<u64>,
    status: Option<&std::path::Path>,
) -> Result<simbus_shared::summary::Summary> {
    let _hold = bus::RunHold::take(run_id).map_err(|e| anyhow!(e))?;
    let b = prepared.scenario.bus;
    let policy = WaitPolicy { max_wait_s: max_wait_s.unwrap_or(b.max_wait_s), deadline_s: b.controller_deadline_s, on_silent: b.on_controller_silent, pace };
    let m = bus::Membership::join(run_id, bus::node::PLANT).map_err(|e| anyhow!(e)).context("joining the bus")?;
    let listener = m.command_event.listener_builder().create().map_err(|e| anyhow!("command listener: {e:?}"))?;
    let waitset = bus::Waiter::waitset().map_err(|e| anyhow!(e))?;
    let waiter = bus::Waiter::new(&waitset, &listener, bus::POLL).map_err(|e| anyhow!(e))?;
    let mut link = BusLink::connect(m, run_id, waiter, policy, tag)?;
    link.status = status.map(std::path::Path::to_path_buf);
    simbus_shared::trace::mark(run_id, "plant", "joined");
    let monitor = monitor.unwrap_or(Some(b.monitor));
    let peers = simbus_shared::args::duration(policy.max_wait_s.max(5.0));
    let joined = match monitor {
        Some(MonitorMode::Record) => link.wait_for_peers(true, peers),
        // Live: a monitor launched with the plant gets a moment to attach; the run starts anyway.
        Some(MonitorMode::Live) => link.wait_for_peers(false, peers).map(|()| {
            if link.wait_for_peers(true, Duration::from_secs(1)).is_err() {
                link.log("no monitor attached within 1 s; flying live without one (a monitor may join later)".into());
            }
        }),
        None => link.wait_for_peers(false, peers),
    };
    if let Err(e) = joined {
        link.not_started = Some(format!("{e:#}"));
    }
    simbus_shared::trace::mark(run_id, "plant", "peers");
    link.follow_monitor(monitor);
    link.pass_on_faults(&prepared.scenario.faults);
    sim::fly(prepared, &mut link, &mut sim::sink::Discard)
}

/// The running controller's leaving, its last answer to `tick` (none: before its first), as
/// the run's end.
fn left(tick: Option<u64>) -> anyhow::Error {
    Ending::new(RunExit::ControllerExited, "controller", left_reason(tick)).into()
}

fn left_reason(tick: Option<u64>) -> String {
    let when = tick.map_or_else(|| "before its first answer".to_owned(), |t| format!("after its answer to tick {t}"));
    format!("it left before the run's end, {when}: stopped by a signal (SIGTERM or SIGINT)")
}
