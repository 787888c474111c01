//! `simbus-web`: serves Rerun's web viewer and its stream for the monitors of many runs — a
//! campaign's cases, which connect to the stream (`--viewer connect=rerun+http://127.0.0.1:PORT+1/proxy`),
//! each its own recording in the one viewer. Serves until its standard input closes (the
//! campaign runner holds it open, so the viewer goes with the runner however it ends) or it is
//! signalled. Exit 0 after serving, 2 when it could not serve (a port taken), the reason on
//! stderr and in `--status`.

use anyhow::Result;
use clap::Parser;
use monitor_proc::web::{WebViewer, HISTORY_BYTES};
use simbus_shared::status::{ProcessStatus, RunExit};
use simbus_shared::viewer;
use std::io::Read;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "simbus-web", version, about = "Serves Rerun's web viewer for the monitors of many runs")]
struct Cli {
    /// The viewer's port on localhost; its stream takes the next.
    #[arg(long, default_value_t = viewer::DEFAULT_WEB_PORT, value_parser = port)]
    port: u16,
    /// How much of the stream to keep for a browser that opens late, MB (past it the oldest goes).
    #[arg(long, default_value_t = HISTORY_BYTES / (1024 * 1024), value_parser = clap::value_parser!(u64).range(16..=65536))]
    history_mb: u64,
    /// Where to keep this process's status for its launcher (ready, or why it could not serve).
    #[arg(long)]
    status: Option<PathBuf>,
}

fn port(s: &str) -> Result<u16, String> {
    viewer::web_port(&format!("web={s}")).map(|p| p.expect("a web value")).map_err(|e| e.replace("--viewer web=", "--port "))
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let status = cli.status.as_deref();
    match serve(&cli) {
        Ok(()) => {
            let _ = ProcessStatus::Finished { how: "served".into() }.write(status);
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            simbus_shared::say!("simbus-web: error: {e:#}");
            let _ = ProcessStatus::Failed { reason: format!("simbus-web: {e:#}") }.write(status);
            std::process::ExitCode::from(RunExit::Refused.code())
        }
    }
}

fn serve(cli: &Cli) -> Result<()> {
    let what = format!("--port {}", cli.port);
    simbus_shared::viewer::check_web_ports_free(cli.port, &what).map_err(anyhow::Error::msg)?;
    let _web = WebViewer::serve(cli.port, cli.history_mb * 1024 * 1024, &what)?;
    simbus_shared::say!("simbus-web: web viewer at {} (the stream for monitors: {})", viewer::web_url(cli.port), viewer::web_stream_url(cli.port));
    ProcessStatus::Ready.write(cli.status.as_deref())?;
    // Until standard input closes; what comes on it is ignored.
    let mut sink = [0u8; 256];
    let mut stdin = std::io::stdin().lock();
    while stdin.read(&mut sink).is_ok_and(|n| n > 0) {}
    Ok(())
}
