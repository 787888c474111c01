//! What the monitor makes of the bus: states and commands paired into rows in tick order, the
//! ticks it never saw counted as gaps, held commands put in the place of late answers, the
//! controller's restarts and swaps noticed, the end and its outcome. No I/O: the monitor feeds
//! it what it reads and writes what it gives back.

use simbus_shared::bus::{self, CommandFlags, ControlCommand, PlantState, TickKind};
use simbus_shared::succession::{Succession, Verdict};
use simbus_shared::trajectory::outcome::Outcome;
use simbus_shared::trajectory::{ControlSample, PlantSample};
use std::collections::BTreeMap;

/// Who answers the run, to log restarts, swaps and second controllers: decided as the plant
/// decides it ([`Succession`]).
#[derive(Default)]
struct ControllerSeen {
    succession: Succession,
    /// The running controller's declared name.
    name: Option<String>,
}

impl ControllerSeen {
    /// The event a command from `node` means, if any, and whether the command is the running
    /// controller's (false for a second controller's, or a superseded one's). `alive` tells
    /// whether a node is still there.
    fn note(&mut self, node: bus::NodeId, c: &ControlCommand, name: String, alive: &dyn Fn(&bus::NodeId) -> bool) -> (bool, Option<(&'static str, String)>) {
        let epoch = c.header.epoch;
        let verdict = self.succession.judge(node, epoch, alive);
        let e = match verdict {
            Verdict::First => Some(("INFO", format!("controller {name} answering (epoch {epoch})"))),
            Verdict::Swap { from } => Some(("WARN", format!("swap: controller {name} takes over under epoch {epoch} (was {} under {from})", self.name.as_deref().unwrap_or("?")))),
            Verdict::Intruder { first: true } => {
                Some(("WARN", format!("a second controller ({name}) answers under epoch {epoch} beside the running one, or not started by the run's launcher: the plant ignores it")))
            }
            Verdict::Restart => {
                let cold = CommandFlags::of(c.flags).is_ok_and(|f| f.cold_join);
                let start = if cold { "cold: its own fresh state, the trajectory changes" } else { "warm: from the checkpoint" };
                Some(("WARN", format!("controller restarted: a new {name} process answers (epoch {epoch}, {start})")))
            }
            Verdict::Running | Verdict::Stale | Verdict::Pending | Verdict::Intruder { first: false } => None,
        };
        if verdict.accepted() {
            self.name = Some(name);
        }
        (verdict.accepted(), e)
    }
}

/// A row ready to be written, and the gap of unseen ticks just before it, if any.
pub struct Ready {
    pub plant: PlantSample,
    pub control: ControlSample,
    /// First tick of a run of ticks not seen, ending at this row's.
    pub gap_from: Option<u64>,
}

/// The pairing of a run's states and commands.
pub struct Watch {
    run: u64,
    plant: BTreeMap<u64, PlantSample>,
    control: BTreeMap<u64, ControlSample>,
    /// The control sample each tick was flown on, as the next state says (the plant's word
    /// outranks the commands seen).
    applied: BTreeMap<u64, ControlSample>,
    /// The next tick to write.
    pub next: u64,
    pub written: u64,
    pub missed: u64,
    /// The first tick of a run of ticks not seen, until the next row is written.
    gap_from: Option<u64>,
    /// The end marker's tick and the run's outcome.
    pub end: Option<u64>,
    pub outcome: Option<Outcome>,
    controller: ControllerSeen,
}

impl Watch {
    /// A watch of run `run` from tick `next` (0, or where a previous monitor left off); `tag`:
    /// the launcher's, which its controllers declare.
    pub fn new(run: u64, next: u64, tag: Option<u64>) -> Self {
        Self {
            run,
            plant: BTreeMap::new(),
            control: BTreeMap::new(),
            applied: BTreeMap::new(),
            next,
            written: 0,
            missed: 0,
            gap_from: None,
            end: None,
            outcome: None,
            controller: ControllerSeen { succession: Succession::new(tag), name: None },
        }
    }

    /// The running controller's declared name, once one has answered.
    pub fn controller_name(&self) -> Option<&str> {
        self.controller.name.as_deref()
    }

    /// A controller's declaration came from `node` with the launcher's tag `tag` (0: none).
    pub fn declared(&mut self, node: bus::NodeId, tag: u64) {
        self.controller.succession.declared(node, tag);
    }

    /// Takes a state; false when it is not this run's (or of a code this protocol lacks).
    pub fn take_state(&mut self, st: &PlantState) -> bool {
        let Ok(kind) = TickKind::of(st.kind) else { return false };
        let outcome = if kind == TickKind::End {
            let Ok(o) = Outcome::from_code(st.outcome) else { return false };
            Some(o)
        } else {
            None
        };
        if st.header.check(self.run, 0, None).is_err() {
            return false;
        }
        if st.previous_applied == 1 && st.header.tick > 0 {
            self.applied.insert(st.header.tick - 1, st.applied);
        }
        if kind == TickKind::End {
            self.end = Some(st.header.tick);
            self.outcome = outcome;
        } else if st.header.tick >= self.next {
            self.plant.insert(st.header.tick, st.sample);
        }
        true
    }

    /// Takes a command from node `node`; true when it counts, with an event to log (a
    /// controller answering, restarted, swapped, a second one beside it). A late answer to a
    /// tick already written (a resumed controller) is not news.
    /// `name` is the controller's declared name. A command the plant would refuse (an unknown
    /// code) is not news either: the plant's next state says what was flown instead.
    pub fn take_command(&mut self, node: bus::NodeId, c: &ControlCommand, name: String, alive: &dyn Fn(&bus::NodeId) -> bool) -> (bool, Option<(&'static str, String)>) {
        if c.header.check(self.run, 0, None).is_err() || c.header.tick < self.next {
            return (false, None);
        }
        let Ok(command) = c.command.command() else { return (false, None) };
        let (counts, event) = self.controller.note(node, c, name, alive);
        if !counts {
            return (false, event);
        }
        // A restarted controller may answer a tick twice; the plant applied the first.
        self.control.entry(c.header.tick).or_insert(ControlSample::of(&command, c.telemetry));
        (true, event)
    }

    /// The time of a tick whose state is here (0 otherwise), for an event's place on the timeline.
    pub fn t_s(&self, tick: u64) -> f64 {
        self.plant.get(&tick).map_or(0.0, |p| p.t_s)
    }

    /// The next complete row, in order. A row waits for a later state (or the end): the next one
    /// says what the plant flew that tick on (if the next one was lost, the controller's answer
    /// is taken). Once a later state is
    /// here, whatever of a tick is missing never comes (the plant publishes state k + 1 only after
    /// command k, and commands are read after states): the tick is lost and counted.
    pub fn next_row(&mut self) -> Option<Ready> {
        loop {
            let settled = self.end.is_some() || self.plant.range(self.next + 1..).next().is_some();
            let c = self.applied.get(&self.next).or(self.control.get(&self.next)).copied();
            match (self.plant.get(&self.next).copied(), c) {
                // The end marker's tick is the number of ticks flown: a tick at or past it was
                // not flown (a run stopped while it waited for that tick's command, which came).
                _ if self.is_over() => return None,
                (Some(plant), Some(control)) if settled => {
                    self.plant.remove(&self.next);
                    self.control.remove(&self.next);
                    self.written += 1;
                    self.next += 1;
                    self.applied.retain(|&k, _| k >= self.next);
                    return Some(Ready { plant, control, gap_from: self.gap_from.take() });
                }
                (Some(_), Some(_)) => return None,
                _ if settled => {
                    self.gap_from.get_or_insert(self.next);
                    self.missed += 1;
                    self.next += 1;
                }
                _ => {
                    // Applied samples of ticks lost are of no use any more.
                    self.applied.retain(|&k, _| k >= self.next);
                    return None;
                }
            }
        }
    }

    /// Every tick up to the end marker is written or counted.
    pub fn is_over(&self) -> bool {
        self.end.is_some_and(|e| self.next >= e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use simbus_shared::bus::{Header, WireCommand};

    fn state(run: u64, tick: u64, kind: TickKind) -> PlantState {
        PlantState { header: Header::new(run, 0, tick), kind: kind.code(), sample: PlantSample { tick, ..PlantSample::default() }, ..PlantState::default() }
    }

    /// A run stopped while the plant waited for a tick's command, which came: the end marker
    /// says how many ticks flew, and the tick it waited on is not a row.
    #[test]
    fn no_row_is_written_for_a_tick_at_or_past_the_end_marker() {
        let (_keep, nodes) = {
            use iceoryx2::prelude::*;
            let cfg = bus::run_config("watch-test").unwrap();
            let n = NodeBuilder::new().config(&cfg).create::<bus::Svc>().unwrap();
            let id = *n.id();
            (n, id)
        };
        let run = bus::run_number("watch-test");
        let mut w = Watch::new(run, 0, None);
        for k in 0..3 {
            assert!(w.take_state(&state(run, k, TickKind::Normal)));
            let c = ControlCommand { header: Header::new(run, 0, k), command: WireCommand::default(), ..ControlCommand::default() };
            assert!(w.take_command(nodes, &c, "t".into(), &|_| true).0);
        }
        assert!(w.take_state(&PlantState { outcome: Outcome::Aborted.code(), ..state(run, 2, TickKind::End) }));
        let rows: Vec<u64> = std::iter::from_fn(|| w.next_row()).map(|r| r.plant.tick).collect();
        assert_eq!(rows, vec![0, 1]);
        assert!(w.is_over());
        drop(_keep);
        let _ = bus::remove_run_resources("watch-test");
    }
}
