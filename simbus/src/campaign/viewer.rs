//! `--viewer web` on a campaign: one web viewer for the whole campaign, served by `simbus-web`
//! (a `monitor-proc` binary: this one links no Rerun), which every case's monitor streams to
//! as a client (`--viewer connect=…`), each case its own recording, named by the case. The
//! viewer serves while the campaign runs: it reads the runner's held-open standard input and
//! ends when the runner does, however the runner ends.
//!
//! Local engine, trio cases only: an in-process case has no monitor to stream, and a Slurm
//! case runs on a node that cannot reach this machine's localhost.

use anyhow::{anyhow, bail, Context, Result};
use simbus_shared::status::ProcessStatus;
use simbus_shared::viewer;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::time::{Duration, Instant};

/// How long the viewer has to start serving.
const START_WITHIN: Duration = Duration::from_secs(20);

/// The campaign's web viewer, serving until dropped.
pub struct WebViewer {
    port: u16,
    child: Child,
    /// Held open: the viewer ends when it closes.
    stdin: Option<ChildStdin>,
    status: PathBuf,
}

impl WebViewer {
    /// Starts `simbus-web` from `bin` on `port` and waits until it serves (or says why not);
    /// its status file is `<dir>/web-viewer.json` while it runs.
    pub fn start(bin: &Path, port: u16, dir: &Path) -> Result<Self> {
        let exe = bin.join("simbus-web");
        let status = dir.join("web-viewer.json");
        let _ = std::fs::remove_file(&status);
        let mut child = Command::new(&exe)
            .args(["--port", &port.to_string(), "--status"])
            .arg(&status)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .with_context(|| format!("starting {} (build it: cargo build --release -p monitor-proc)", exe.display()))?;
        let stdin = child.stdin.take();
        let mut web = Self { port, child, stdin, status };
        web.wait_ready()?;
        Ok(web)
    }

    fn wait_ready(&mut self) -> Result<()> {
        let started = Instant::now();
        loop {
            match ProcessStatus::read(&self.status) {
                Some(ProcessStatus::Ready) => return Ok(()),
                Some(ProcessStatus::Failed { reason }) => bail!("--viewer web={}: {reason}", self.port),
                _ => {}
            }
            if let Some(exit) = self.child.try_wait()? {
                bail!("--viewer web={}: simbus-web ended before it served ({exit})", self.port);
            }
            if started.elapsed() > START_WITHIN {
                bail!("--viewer web={}: simbus-web did not serve within {} s", self.port, START_WITHIN.as_secs());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The address a browser opens.
    pub fn url(&self) -> String {
        viewer::web_url(self.port)
    }

    /// The `--viewer` value a case's monitor streams to it with.
    pub fn monitor_sink(&self) -> String {
        format!("connect={}", viewer::web_stream_url(self.port))
    }
}

impl Drop for WebViewer {
    fn drop(&mut self) {
        drop(self.stdin.take());
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.child.try_wait().ok().flatten().is_none() {
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = std::fs::remove_file(&self.status);
    }
}

/// Refuses `--viewer web` where it cannot serve, saying what to do instead.
pub fn check_possible(mode: super::Mode, engine: super::Engine) -> Result<()> {
    if mode == super::Mode::InProcess {
        return Err(anyhow!("--viewer web: in-process cases have no monitor to stream from; fly the campaign's cases as trios (--mode trio) to watch them, or keep their recordings (--record) and open them afterwards"));
    }
    if engine == super::Engine::Slurm {
        return Err(anyhow!("--viewer web: Slurm's cases run on the cluster's nodes, and the viewer serves on this machine's localhost, which they cannot reach; keep the cases' recordings (--record) and open them afterwards (rerun --web-viewer DIR/cases/*/run/recording.rrd), or watch a case with simbus run --viewer web"));
    }
    Ok(())
}
