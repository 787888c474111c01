//! A live Rerun sink (a viewer over gRPC) behind a queue of its own, so that a viewer that stops
//! taking the stream never holds the recording files or the monitor.
//!
//! Rerun's stream hands every message to each of its sinks in turn on one thread, and its gRPC
//! sink blocks once 100 messages wait for the viewer: a viewer that hangs mid-run stalled the
//! file sink behind it (measured: 1,024 of 3,001 rows in `recording.rrd`) and the stream's drop
//! waited on it with no bound. Here `send` never blocks: a message that finds the queue full is
//! dropped and counted, the viewer's view is cut short, and the files get every message.

use crossbeam_channel::{bounded, Sender, TrySendError};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Messages held for a slow viewer before further ones are dropped: about 20 s of a run's
/// batches at the monitor's flush rate.
const QUEUE: usize = 4096;

enum Cmd {
    Msg(LogMsg),
    Flush(Duration, Sender<Result<(), SinkFlushError>>),
}

pub struct Detached {
    tx: Sender<Cmd>,
    dropped: Arc<AtomicU64>,
}

impl Detached {
    /// `inner` fed from a thread of its own; the thread ends when this sink is dropped and the
    /// inner sink returns (a hung viewer's never does: it ends with the process).
    pub fn new(inner: Box<dyn LogSink>) -> Self {
        let (tx, rx) = bounded::<Cmd>(QUEUE);
        std::thread::Builder::new()
            .name("simbus-live-sink".into())
            .spawn(move || {
                for cmd in rx {
                    match cmd {
                        Cmd::Msg(m) => inner.send(m),
                        Cmd::Flush(timeout, done) => {
                            let _ = done.send(inner.flush_blocking(timeout));
                        }
                    }
                }
            })
            .expect("a thread for the live sink");
        Self { tx, dropped: Arc::new(AtomicU64::new(0)) }
    }

    /// Messages the viewer never got.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

impl LogSink for Detached {
    fn send(&self, msg: LogMsg) {
        match self.tx.try_send(Cmd::Msg(msg)) {
            Ok(()) => {}
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        // Bounded whatever the caller asks: Rerun's sink thread flushes with no bound after a
        // bounded flush timed out, and the stream's drop joins that thread.
        let timeout = timeout.min(crate::recorder::FINAL_FLUSH);
        let deadline = Instant::now() + timeout;
        let (done_tx, done_rx) = bounded(1);
        self.tx.send_timeout(Cmd::Flush(timeout, done_tx), timeout).map_err(|_| SinkFlushError::Timeout)?;
        done_rx.recv_timeout(deadline.saturating_duration_since(Instant::now())).map_err(|_| SinkFlushError::Timeout)??;
        match self.dropped() {
            0 => Ok(()),
            n => Err(SinkFlushError::failed(format!("{n} messages dropped: the viewer did not keep up"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sink that never returns from `send`: a viewer hung mid-run.
    struct Hung;

    impl LogSink for Hung {
        fn send(&self, _msg: LogMsg) {
            loop {
                std::thread::park();
            }
        }

        fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
            Ok(())
        }
    }

    fn message() -> LogMsg {
        use rerun::external::re_log_types::{BlueprintActivationCommand, StoreId};
        LogMsg::BlueprintActivationCommand(BlueprintActivationCommand { blueprint_id: StoreId::recording("test", "r1"), make_active: false, make_default: false })
    }

    #[test]
    fn a_hung_viewer_never_blocks_the_sender_and_its_flush_is_bounded_and_counts_the_dropped() {
        let sink = Detached::new(Box::new(Hung));
        let t0 = Instant::now();
        for _ in 0..QUEUE + 10 {
            sink.send(message());
        }
        assert!(t0.elapsed() < Duration::from_secs(2), "send blocked: {:?}", t0.elapsed());
        // The thread took one and hangs in it; the queue holds QUEUE; the rest were dropped.
        assert!((9..=10).contains(&sink.dropped()), "{}", sink.dropped());
        let t0 = Instant::now();
        assert!(sink.flush_blocking(Duration::from_millis(200)).is_err());
        assert!(t0.elapsed() < Duration::from_secs(1), "{:?}", t0.elapsed());
        let t0 = Instant::now();
        assert!(sink.flush_blocking(Duration::MAX).is_err(), "as Rerun's sink thread asks");
        assert!(t0.elapsed() <= crate::recorder::FINAL_FLUSH + Duration::from_secs(1), "{:?}", t0.elapsed());
    }
}
