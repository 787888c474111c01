//! Rerun's web viewer served from this machine, for a browser: the viewer's files (the prebuilt
//! Wasm of the `rerun` crate's `web_viewer` feature) on `127.0.0.1:PORT` and the stream they
//! read, a Rerun gRPC proxy, on `PORT + 1`. The monitor's `--viewer web` logs into the proxy
//! itself; `simbus-web` serves one for the monitors of a campaign's cases, which connect to it
//! (each case its own recording). The proxy keeps [`HISTORY_BYTES`] of what it was sent for a
//! browser that opens late (past it, the oldest goes) and only queues, so no browser, slow or
//! absent, holds a sender back.

use anyhow::{anyhow, Result};
use simbus_shared::viewer;

/// How much of the stream the proxy keeps for a browser that connects late: all of a 160 s
/// paper run (~25 MB of recording) many times over.
pub const HISTORY_BYTES: u64 = 512 * 1024 * 1024;

/// A served web viewer: it serves until dropped.
pub struct WebViewer {
    /// The proxy, as a sink a recording stream logs into.
    pub stream: rerun::grpc_server::GrpcServerSink,
    /// The file server (rerun does not name its type outside the crate).
    pub files: Box<dyn std::any::Any + Send>,
}

impl WebViewer {
    /// Serves the viewer on `port` and its stream on `port + 1`, keeping `history_bytes`.
    pub fn serve(port: u16, history_bytes: u64, what: &str) -> Result<Self> {
        let options = rerun::ServerOptions { memory_limit: rerun::MemoryLimit::from_bytes(history_bytes), ..Default::default() };
        let stream = rerun::grpc_server::GrpcServerSink::new("127.0.0.1", port + 1, options).map_err(|e| anyhow!("{what}: {e}"))?;
        let config =
            rerun::web_viewer::WebViewerConfig { bind_ip: "127.0.0.1".into(), web_port: port.into(), connect_to: vec![viewer::web_stream_url(port)], open_browser: false, ..Default::default() };
        let files = config.host_web_viewer().map_err(|e| anyhow!("{what}: serving the web viewer: {e}"))?;
        Ok(Self { stream, files: Box::new(files) })
    }
}
