//! `monitor-proc`: subscribes to a run on the bus and writes `trajectory.csv`, one row a tick,
//! pairing each tick's plant state with the controller's command. (Streaming to Rerun comes with
//! issue 5.) It reads from buffers large enough for a whole run's burst, so it never holds the
//! loop back; ticks it did not see are counted and reported.

use anyhow::{anyhow, Context, Result};
use clap::Parser;
use simbus_shared::bus;
use simbus_shared::trajectory::{csv_line, ControlSample, PlantSample, CSV_HEADER};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};


#[derive(Parser)]
#[command(name = "monitor-proc", version, about = "Watches a simbus run and writes its trajectory")]
struct Cli {
    #[arg(long)]
    run_id: String,
    #[arg(long)]
    out: PathBuf,
    /// Give up when nothing has arrived for this long, s.
    #[arg(long, default_value_t = 30.0)]
    idle_timeout_s: f64,
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("monitor-proc: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let m = bus::Membership::join(&cli.run_id, bus::node::MONITOR).map_err(|e| anyhow!(e))?;
    let (state, command, command_ev) = (&m.state, &m.command, &m.command_event);
    let state_sub = state.subscriber_builder().buffer_size(4096).create().map_err(|e| anyhow!("state subscriber: {e:?}"))?;
    let command_sub = command.subscriber_builder().buffer_size(4096).create().map_err(|e| anyhow!("command subscriber: {e:?}"))?;
    let progress = m.progress.publisher_builder().create().map_err(|e| anyhow!("progress publisher: {e:?}"))?;
    let listen = command_ev.listener_builder().create().map_err(|e| anyhow!("command listener: {e:?}"))?;

    std::fs::create_dir_all(&cli.out).with_context(|| format!("creating {}", cli.out.display()))?;
    let path = cli.out.join("trajectory.csv");
    let mut csv = std::io::BufWriter::new(std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?);
    writeln!(csv, "{CSV_HEADER}")?;

    let run = bus::run_number(&cli.run_id);
    let (mut plant, mut control): (BTreeMap<u64, PlantSample>, BTreeMap<u64, ControlSample>) = (BTreeMap::new(), BTreeMap::new());
    let (mut next, mut written, mut missed) = (0u64, 0u64, 0u64);
    // Ticks the plant flew on a held command, with that command's sample (from the next state).
    let mut held: BTreeMap<u64, ControlSample> = BTreeMap::new();
    let mut end: Option<u64> = None;
    let mut last_activity = Instant::now();
    // Whether the plant has been seen at all (a node, or its states): only then is its absence news.
    let mut plant_seen = false;
    loop {
        match listen.timed_wait(|_| {}, bus::POLL) {
                // SIGSTOP/SIGCONT (a debugger, a test, a pause) interrupt the wait: just wait again.
                Ok(_) | Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {}
                Err(e) => return Err(anyhow!("waiting: {e:?}")),
            }
        let mut got = false;
        while let Some(s) = state_sub.receive().map_err(|e| anyhow!("state receive: {e:?}"))? {
            let st = *s.payload();
            if st.header.check(run, 0, None).is_err() {
                continue;
            }
            got = true;
            if st.previous_held == 1 && st.header.tick > 0 {
                held.insert(st.header.tick - 1, st.held);
            }
            if st.last == 2 {
                end = Some(st.header.tick);
            } else {
                plant.insert(st.header.tick, st.sample);
            }
        }
        while let Some(s) = command_sub.receive().map_err(|e| anyhow!("command receive: {e:?}"))? {
            let c = *s.payload();
            // A late answer to a tick already written (a resumed controller) is not news.
            if c.header.check(run, 0, None).is_ok() && c.header.tick >= next {
                got = true;
                // A restarted controller may answer a tick twice; the plant applied the first.
                control.entry(c.header.tick).or_insert(c.sample);
            }
        }
        if got {
            last_activity = Instant::now();
        }
        // Write every complete row in order; a tick missing one side once both sides have moved
        // past it is lost and counted. A row waits for the next state (or the end), which says
        // whether the plant flew that tick on a held command instead of the controller's.
        loop {
            let settled = plant.contains_key(&(next + 1)) || end.is_some_and(|e| next + 1 >= e);
            let c = held.get(&next).or(control.get(&next));
            match (plant.get(&next), c) {
                (Some(p), Some(c)) if settled => {
                    writeln!(csv, "{}", csv_line(p, c))?;
                    plant.remove(&next);
                    control.remove(&next);
                    held.remove(&next);
                    written += 1;
                    next += 1;
                    if written % 256 == 0 {
                        let _ = progress.send_copy(bus::MonitorProgress { header: bus::Header::new(run, 0, next), written });
                    }
                }
                _ if end.is_some_and(|e| next >= e) => break,
                (Some(_), Some(_)) => break,
                _ if plant.keys().next().is_some_and(|&k| k > next) && control.keys().next().is_some_and(|&k| k > next) => {
                    missed += 1;
                    next += 1;
                }
                _ => break,
            }
        }
        if end.is_some_and(|e| next >= e) {
            break;
        }
        let idle = last_activity.elapsed();
        if got {
            plant_seen = true;
        }
        let quiet = idle > Duration::from_secs(2);
        let alive = quiet && m.present(bus::node::PLANT);
        plant_seen |= alive;
        if quiet && plant_seen && !alive {
            eprintln!("monitor-proc: the plant is gone (silent {:.1} s, no plant node); stopping after tick {}", idle.as_secs_f64(), next.saturating_sub(1));
            break;
        }
        if idle > Duration::from_secs_f64(cli.idle_timeout_s) {
            eprintln!("monitor-proc: nothing for {:.0} s; stopping", cli.idle_timeout_s);
            break;
        }
    }
    csv.flush()?;
    let report = format!("{{\n  \"rows_written\": {written},\n  \"ticks_missed\": {missed}\n}}\n");
    std::fs::write(cli.out.join("monitor.json"), report)?;
    eprintln!("monitor-proc: {written} rows written, {missed} ticks missed");
    Ok(())
}
