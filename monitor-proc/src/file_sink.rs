//! A recording file's sink that knows when its file is not whole.
//!
//! Rerun's own file sink writes on a thread of its own that stops at its first failed write (a
//! full disk) and says so only in Rerun's log; a flush sent to it after that waits for an answer
//! that never comes (the message stays queued), and the monitor hung at its end, then failed to
//! write its report on the same full disk, so that the run ended "no monitor wrote its report".
//! This sink encodes and writes on the stream's forwarding thread itself (the monitor's logger
//! already runs off the bus loop), keeps the first failure, and stops writing at it; the monitor
//! then fails for its recording (exit 4, the file and the disk's free space named). The footer
//! (the file's index) is written by [`RecordingFile::finish`] before the monitor reports, so that
//! its failure is seen too.

use rerun::external::re_log_encoding::{CrateVersion, Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

struct State {
    /// `None` once finished or failed: nothing more is written.
    encoder: Option<Encoder<File>>,
    /// Why the recording is not whole, once it is not.
    failure: Option<String>,
    /// Flushes the stream has asked of this sink: it asks in order, after every message sent
    /// before the flush, so a flush counted is every earlier message written.
    flushes: u64,
}

/// The monitor's handle on one recording file, shared with its sink.
#[derive(Clone)]
pub struct RecordingFile {
    state: Arc<Mutex<State>>,
    path: PathBuf,
}

impl RecordingFile {
    /// Creates the file (its stream header written) and the sink that writes it.
    pub fn create(path: &Path) -> std::io::Result<(Self, WatchedFile)> {
        let file = File::create(path)?;
        let encoder = Encoder::new_eager(CrateVersion::LOCAL, EncodingOptions::PROTOBUF_COMPRESSED, file).map_err(std::io::Error::other)?;
        let handle = Self { state: Arc::new(Mutex::new(State { encoder: Some(encoder), failure: None, flushes: 0 })), path: path.to_path_buf() };
        Ok((handle.clone(), WatchedFile(handle)))
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Why the recording is not whole, if it is not.
    pub fn failure(&self) -> Option<String> {
        self.lock().failure.clone()
    }

    /// Flushes asked of the sink so far.
    pub fn flushes(&self) -> u64 {
        self.lock().flushes
    }

    /// Waits (up to `bound`) until the stream has flushed this file after its flush number
    /// `before`, that is, written every message sent before it; a file the stream did not reach
    /// in time is not whole (its failure says so).
    pub fn await_flush_after(&self, before: u64, bound: Duration) {
        let t0 = std::time::Instant::now();
        while self.flushes() <= before {
            if t0.elapsed() >= bound {
                let why = format!("the recording {} was not written whole within {} s of the run's end (its writer is behind)", self.path.display(), bound.as_secs());
                self.lock().failure.get_or_insert(why);
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Writes the footer and closes the file; messages after it are not written. Returns why
    /// the recording is not whole, if it is not (an earlier failure included).
    pub fn finish(&self) -> Option<String> {
        let mut s = self.lock();
        if let Some(mut encoder) = s.encoder.take() {
            if let Err(e) = encoder.finish().and_then(|()| encoder.flush_blocking()) {
                let why = self.why(&e);
                s.failure.get_or_insert(why);
            }
        }
        s.failure.clone()
    }

    fn why(&self, e: &dyn std::fmt::Display) -> String {
        format!("writing the recording {} failed ({e}){}", self.path.display(), free_space(&self.path))
    }

    fn append(&self, msg: &LogMsg) {
        let mut s = self.lock();
        let Some(encoder) = s.encoder.as_mut() else { return };
        if let Err(e) = encoder.append(msg) {
            let why = self.why(&e);
            // Dropped without its footer: the stream it holds is cut; a footer after a cut
            // message would index bytes that are not there.
            if let Some(encoder) = s.encoder.take() {
                drop(encoder.into_inner());
            }
            s.failure.get_or_insert(why);
        }
    }
}

/// The sink half of a [`RecordingFile`].
pub struct WatchedFile(RecordingFile);

impl LogSink for WatchedFile {
    fn send(&self, msg: LogMsg) {
        self.0.append(&msg);
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        // Every message is written when it is sent: there is nothing queued to wait for.
        let mut s = self.0.lock();
        s.flushes += 1;
        match &s.failure {
            Some(why) => Err(SinkFlushError::failed(why.clone())),
            None => Ok(()),
        }
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

impl Drop for WatchedFile {
    fn drop(&mut self) {
        // A stream shut down without the monitor's finish (an error path) still gets its footer.
        self.0.finish();
    }
}

/// The free space of the file system `path` is on, as a hint of why a write failed.
fn free_space(path: &Path) -> String {
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match rustix::fs::statvfs(folder) {
        Ok(s) if s.f_bavail == 0 => format!("; {} has 0 bytes free", folder.display()),
        Ok(s) => format!("; {} has {} bytes free", folder.display(), s.f_bavail * s.f_frsize),
        Err(_) => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_whose_first_write_fails_is_refused_at_creation() {
        // /dev/full takes the open and fails every write with ENOSPC, as a full disk does; the
        // stream header is written at creation.
        let e = RecordingFile::create(Path::new("/dev/full")).err().expect("refused");
        assert!(e.to_string().contains("No space left on device"), "{e}");
    }
}
