//! The Rerun side of the monitor: a logger thread fed by a channel, so that the bus reader never
//! waits on Rerun (a gRPC sink with no viewer yet blocks its `log` calls; a file sink flushes at
//! its own pace). Rows are batched into columns and sent with `send_columns` — about 100× cheaper
//! than one `log` call a signal a tick — every [`BATCH_ROWS`] rows, and at least every
//! [`FLUSH_EVERY`], so that a viewer stays current and a monitor killed mid-run leaves a
//! recording that ends where its trajectory does (give or take that interval).

use crate::detached::Detached;
use crate::file_sink::RecordingFile;
use crate::signals::{events, timeline, Group, TelemetrySignal, SIGNALS};
use anyhow::{anyhow, bail, Context, Result};
use crossbeam_channel::{bounded, Receiver, RecvTimeoutError, Sender, TrySendError};
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{Blueprint, BlueprintActivation, BlueprintPanel, Grid, SelectionPanel, TextLogView, TimePanel, TimeSeriesView, Vertical};
use rerun::external::re_log_types::BlueprintActivationCommand;
use rerun::external::re_sdk_types::blueprint::archetypes::{TimeAxis, ViewBlueprint};
use rerun::external::re_sdk_types::blueprint::components::TimeRange;
use rerun::external::re_sdk_types::datatypes::TimeRangeBoundary;
use rerun::log::{Chunk, LogMsg, RowId};
use rerun::sink::{GrpcSink, LogSink};
use rerun::{Clear, RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, StoreKind, TextLog, TimeColumn, TimePoint, Timeline};
use simbus_shared::interface::Channel;
use simbus_shared::trajectory::{ControlSample, PlantSample};
use simbus_shared::viewer::listening;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Rows sent per `send_columns` call at most.
pub const BATCH_ROWS: usize = 1024;
/// Rows are sent at least this often: a viewer lags the flight by no more.
pub const FLUSH_EVERY: Duration = Duration::from_millis(100);
/// Rows the channel between reader and logger holds (a whole 160 s run is 16,000).
pub const CHANNEL_ROWS: usize = 32_768;
/// Longest the monitor waits at the end for its sinks to take the rest of the stream.
pub const FINAL_FLUSH: Duration = Duration::from_secs(10);
/// Longest the monitor waits at the end for its recording files to be written (the stream's
/// backlog of a long record-mode run on a slow disk), from the start of the final flush.
pub const FILE_WRITE_WAIT: Duration = Duration::from_secs(60);
/// The Rerun viewer's own default gRPC port.
pub const DEFAULT_PORT: u16 = 9876;

/// Where the recording goes. Several may be combined (a live viewer and a file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sink {
    /// An `.rrd` file.
    Save(PathBuf),
    /// Start a viewer (`rerun` on PATH) and stream to it.
    Spawn,
    /// Stream to a viewer already listening at this `rerun+http://…/proxy` URL.
    Connect(String),
    /// Serve Rerun's web viewer on this port of localhost and the stream beside it (the next
    /// port), for a browser.
    Web(u16),
}

#[cfg(feature = "web")]
use crate::web::WebViewer;
pub use simbus_shared::viewer::local_url;

/// One tick as the monitor records it.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub plant: PlantSample,
    pub control: ControlSample,
}

/// A text event at a tick.
#[derive(Debug, Clone)]
pub struct Event {
    pub tick: u64,
    pub t_s: f64,
    pub entity: String,
    pub level: &'static str,
    pub text: String,
}

enum Message {
    /// A controller's declaration: its telemetry joins the logged signals and the layout.
    Declare {
        layout: u32,
        telemetry: Vec<Channel>,
    },
    Row(Box<Row>),
    Event(Event),
    /// Ticks from here on were not seen: break every plotted line (a `Clear`), so that the plot
    /// shows the gap instead of a straight line across it.
    Gap {
        tick: u64,
        t_s: f64,
    },
}

/// What the logger did, for `monitor.json`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Report {
    pub rows_logged: u64,
    pub batches: u64,
    pub events: u64,
    /// A live sink did not take the end of the stream within [`FINAL_FLUSH`].
    pub live_flush_failed: bool,
}

/// Handle of the logger thread.
pub struct Recorder {
    tx: Sender<Message>,
    thread: JoinHandle<Result<Report>>,
    /// The web viewers' file servers, serving while the monitor runs.
    _web: Vec<Box<dyn std::any::Any + Send>>,
}

impl Recorder {
    /// Opens the sinks, sends the default layout and the series names, and starts the logger
    /// thread. The sinks are to have passed [`preflight`] (the monitor checks them before it
    /// touches the bus or the run folder); an unwritable file is an error here.
    pub fn start(run_id: &str, name: Option<&str>, sinks: &[Sink]) -> Result<Self> {
        let mut web = Vec::new();
        let mut files = Vec::new();
        let rec = open(run_id, name, sinks, &mut web, &mut files)?;
        announce(&rec)?;
        let (tx, rx) = bounded(CHANNEL_ROWS);
        let thread = std::thread::Builder::new().name("rerun-logger".into()).spawn(move || log_loop(rec, rx, &files)).context("starting the logger thread")?;
        Ok(Self { tx, thread, _web: web })
    }

    /// Hands a row to the logger. `wait`: block while the logger is behind (record mode, where
    /// nothing may be lost); otherwise a row that does not fit is dropped (live mode, where the
    /// loop must not be held back). Returns whether the row was taken; the caller counts drops.
    pub fn row(&self, row: Row, wait: bool) -> Result<bool> {
        let msg = Message::Row(Box::new(row));
        if wait {
            self.send(msg)?;
            return Ok(true);
        }
        match self.tx.try_send(msg) {
            Ok(()) => Ok(true),
            Err(TrySendError::Full(_)) => Ok(false),
            Err(TrySendError::Disconnected(_)) => bail!("the Rerun logger thread has stopped"),
        }
    }

    /// Logs a text event (never dropped: events are rare).
    /// A controller's declaration, before the first row of its layout.
    pub fn declare(&self, layout: u32, telemetry: Vec<Channel>) -> Result<()> {
        self.send(Message::Declare { layout, telemetry })
    }

    pub fn event(&self, e: Event) -> Result<()> {
        self.send(Message::Event(e))
    }

    /// Marks the start of ticks not recorded (never dropped).
    pub fn gap(&self, tick: u64, t_s: f64) -> Result<()> {
        self.send(Message::Gap { tick, t_s })
    }

    fn send(&self, msg: Message) -> Result<()> {
        self.tx.send(msg).map_err(|_| anyhow!("the Rerun logger thread has stopped"))
    }

    /// Sends what is left, flushes every sink and reports.
    pub fn finish(self) -> Result<Report> {
        drop(self.tx);
        self.thread.join().map_err(|_| anyhow!("the Rerun logger thread panicked"))?
    }
}

/// The recording stream over the requested sinks. Every monitor of one run uses the same
/// recording id (the run id), so that the viewer merges a rejoined monitor's file with the
/// first one's; the name is what the viewer lists it by.
#[cfg_attr(not(feature = "web"), allow(unused_variables))]
fn open(run_id: &str, name: Option<&str>, sinks: &[Sink], servers: &mut Vec<Box<dyn std::any::Any + Send>>, files: &mut Vec<RecordingFile>) -> Result<RecordingStream> {
    if sinks.is_empty() {
        bail!("no Rerun sink (use --viewer none to log nothing)");
    }
    let mut boxed: Vec<Box<dyn LogSink>> = Vec::new();
    // Files first: whatever a live viewer does, the recording on disk is written.
    let mut ordered: Vec<&Sink> = sinks.iter().filter(|s| matches!(s, Sink::Save(_))).collect();
    ordered.extend(sinks.iter().filter(|s| !matches!(s, Sink::Save(_))));
    for s in ordered {
        match s {
            Sink::Save(path) => {
                let (file, sink) = RecordingFile::create(path).with_context(|| format!("opening the recording {}", path.display()))?;
                files.push(file);
                boxed.push(Box::new(sink));
            }
            Sink::Spawn => {
                spawn_viewer(DEFAULT_PORT)?;
                boxed.push(Box::new(Detached::new(Box::new(GrpcSink::new(local_url(DEFAULT_PORT).parse().map_err(|e| anyhow!("viewer URL: {e}"))?)))));
            }
            Sink::Connect(url) => {
                let grpc = GrpcSink::new(url.parse().map_err(|e| anyhow!("--viewer connect={url}: not a Rerun proxy URL ({e}); expected e.g. {}", local_url(DEFAULT_PORT)))?);
                boxed.push(Box::new(Detached::new(Box::new(grpc))));
            }
            #[cfg(not(feature = "web"))]
            Sink::Web(port) => bail!("--viewer web={port}: this monitor-proc was built without the web viewer (cargo feature `web`)"),
            #[cfg(feature = "web")]
            Sink::Web(port) => {
                let web = WebViewer::serve(*port, crate::web::HISTORY_BYTES, &format!("--viewer web={port}"))?;
                simbus_shared::say!("monitor: web viewer at {}", simbus_shared::viewer::web_url(*port));
                boxed.push(Box::new(web.stream));
                servers.push(web.files);
            }
        }
    }
    RecordingStreamBuilder::new("simbus")
        .recording_id(run_id)
        .recording_name(name.map_or_else(|| format!("simbus run {run_id}"), str::to_owned))
        // An explicit id leaves the properties (name, start time) unsent unless asked; without
        // them a viewer lists every run as "<unknown>" (a rejoined monitor sends the same name).
        .send_properties(true)
        .set_sinks(boxed)
        .map_err(|e| anyhow!("opening the Rerun stream: {e}"))
}

/// Checks what the sinks need before anything is opened or written: a viewer to spawn on PATH,
/// a viewer listening where the stream is to connect.
pub fn preflight(sinks: &[Sink]) -> Result<()> {
    for s in sinks {
        match s {
            Sink::Spawn if !listening(&format!("127.0.0.1:{DEFAULT_PORT}")) => {
                if !simbus_shared::files::on_path("rerun") {
                    bail!("--viewer spawn: no `rerun` viewer on PATH; install the one matching this SDK with `pip install rerun-sdk==0.36.3`");
                }
                if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
                    bail!("--viewer spawn: no display (neither DISPLAY nor WAYLAND_DISPLAY is set), so a viewer cannot open; record with --viewer save and open the file later with `rerun <out>/recording.rrd`");
                }
            }
            Sink::Connect(url) => check_listening(url)?,
            #[cfg(feature = "web")]
            Sink::Web(port) => simbus_shared::viewer::check_web_ports_free(*port, &format!("--viewer web={port}")).map_err(anyhow::Error::msg)?,
            _ => {}
        }
    }
    Ok(())
}

/// Starts a viewer from PATH unless one already listens on `port`.
fn spawn_viewer(port: u16) -> Result<()> {
    if listening(&format!("127.0.0.1:{port}")) {
        return Ok(());
    }
    let opts = rerun::SpawnOptions { port, wait_for_bind: true, ..Default::default() };
    rerun::spawn(&opts).map_err(|e| anyhow!("--viewer spawn: starting `rerun`: {e}"))?;
    // A viewer that dies on start (no usable display, no GPU driver) must not leave the stream
    // waiting for it: the gRPC sink would block the logger, and the run's end, forever.
    let started = Instant::now();
    while !listening(&format!("127.0.0.1:{port}")) {
        if started.elapsed() > Duration::from_secs(10) {
            bail!("--viewer spawn: `rerun` started but is not listening on port {port} after 10 s (did it fail to open a window?); record with --viewer save instead");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// Whether what listens at `host` speaks HTTP/2, as a Rerun viewer's gRPC server does: sent the
/// client's connection preface (RFC 9113 §3.4: the 24-byte magic, then a SETTINGS frame), an
/// HTTP/2 server answers with a SETTINGS frame of its own (frame type 4, §6.5) before anything
/// else. Anything that accepts the connection and stays silent, or answers otherwise, is not one.
pub fn speaks_http2(host: &str, within: Duration) -> bool {
    use std::io::{Read, Write};
    use std::net::ToSocketAddrs;
    const PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";
    // An empty SETTINGS frame: length 0, type 4, no flags, stream 0.
    const SETTINGS: [u8; 9] = [0, 0, 0, 4, 0, 0, 0, 0, 0];
    let Some(addr) = host.to_socket_addrs().ok().into_iter().flatten().next() else { return false };
    let Ok(mut s) = std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(300)) else { return false };
    if s.set_read_timeout(Some(within)).is_err() || s.write_all(PREFACE).and_then(|()| s.write_all(&SETTINGS)).is_err() {
        return false;
    }
    let mut frame = [0u8; 9];
    s.read_exact(&mut frame).is_ok() && frame[3] == 4
}

/// A gRPC sink with nobody listening, or with something listening that is no gRPC server,
/// accepts everything and then blocks (the run's end waited out its final flush); say so at
/// once instead.
fn check_listening(url: &str) -> Result<()> {
    let host = url.split("://").nth(1).and_then(|rest| rest.split('/').next()).unwrap_or("");
    if host.is_empty() {
        bail!("--viewer connect={url}: expected a URL like {}", local_url(DEFAULT_PORT));
    }
    if !listening(host) {
        bail!("--viewer connect={url}: no Rerun viewer is listening at {host} (start one with `rerun`, or use --viewer spawn)");
    }
    if !speaks_http2(host, Duration::from_secs(2)) {
        bail!("--viewer connect={url}: what listens at {host} is no Rerun viewer (it did not answer as a gRPC server within 2 s); start one with `rerun`, or use --viewer spawn");
    }
    Ok(())
}

/// The default layout: one time-series plot a group, events beside them.
pub fn layout(telemetry: &[TelemetrySignal]) -> Blueprint {
    let plots = Group::ALL.iter().filter(|&&g| g != Group::Telemetry || telemetry.iter().any(|t| t.group == g)).map(|&g| {
        let fixed = SIGNALS.iter().filter(|s| s.group == g).map(|s| format!("+ /{}", s.path));
        let declared = telemetry.iter().filter(|s| s.group == g).map(|s| format!("+ /{}", s.path));
        let contents: Vec<String> = fixed.chain(declared).collect();
        TimeSeriesView::new(g.title()).with_contents(contents).into()
    });
    // The log shows each event once: a fault's start and end are on `fault/events` (and on the
    // fault's own entity under `fault/each`, for selecting one fault, left out here).
    let events_view = TextLogView::new("events: faults, controller, monitor").with_contents(events::ALL.iter().map(|e| format!("+ /{e}"))).into();
    let grid = Grid::new(plots).with_grid_columns(3).into();
    // Following: the time cursor stays on the newest tick, so a live viewer shows the flight as
    // it happens and a finished recording opens on the whole run. The side panels start
    // collapsed: the plots are the point.
    Blueprint::new(Vertical::new([grid, events_view]).with_row_shares([5.0, 1.0]))
        .with_time_panel(TimePanel::new().with_timeline(timeline::SIM_TIME).with_play_state(PlayState::Following).with_state(PanelState::Collapsed))
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
}

/// The layout as blueprint messages, with every time-series plot's X axis set to the whole run.
///
/// The viewer's default X range for a plot is a window of about a minute around the time
/// cursor; for a 160 s flight the engineer wants all of it. Rerun 0.36's Rust blueprint API has
/// no setter for a time-series view's `TimeAxis` property (Python has `axis_x`), so the layout
/// is rendered into memory, and a `TimeAxis` with an infinite view range is added under each
/// time-series view's blueprint path — where the API itself logs view properties.
fn layout_messages(telemetry: &[TelemetrySignal]) -> Result<(Vec<LogMsg>, Option<BlueprintActivationCommand>)> {
    let (scratch, storage) = RecordingStreamBuilder::new("simbus").memory().map_err(|e| anyhow!("layout: {e}"))?;
    layout(telemetry).send(&scratch, BlueprintActivation { make_active: true, make_default: true }).map_err(|e| anyhow!("layout: {e}"))?;
    scratch.flush_blocking().map_err(|e| anyhow!("layout: {e}"))?;
    let class = ViewBlueprint::descriptor_class_identifier().component;
    let (mut msgs, mut activation, mut views) = (Vec::new(), None, Vec::new());
    for msg in storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(c) => activation = Some(c),
            LogMsg::ArrowMsg(ref store, ref arrow) if store.kind() == StoreKind::Blueprint => {
                let chunk = Chunk::from_arrow_msg(arrow).map_err(|e| anyhow!("layout: {e}"))?;
                if chunk.iter_slices::<String>(class).any(|c| c.first().is_some_and(|c| c.as_str() == "TimeSeries")) {
                    views.push((store.clone(), chunk.entity_path().clone()));
                }
                msgs.push(msg);
            }
            LogMsg::SetStoreInfo(ref info) if info.info.store_id.kind() == StoreKind::Blueprint => msgs.push(msg),
            _ => {}
        }
    }
    let whole_run = TimeAxis::new().with_view_range(TimeRange(rerun::datatypes::TimeRange { start: TimeRangeBoundary::Infinite, end: TimeRangeBoundary::Infinite }));
    for (store, view) in views {
        let chunk = Chunk::builder(view.join(&"TimeAxis".into()))
            .with_archetype(RowId::new(), TimePoint::default().with(Timeline::new_sequence("blueprint"), 0), &whole_run)
            .build()
            .map_err(|e| anyhow!("layout: {e}"))?;
        msgs.push(LogMsg::ArrowMsg(store, chunk.to_arrow_msg().map_err(|e| anyhow!("layout: {e}"))?));
    }
    Ok((msgs, activation))
}

/// The layout and the static series names, sent once at the start.
fn announce(rec: &RecordingStream) -> Result<()> {
    send_layout(rec, &[])?;
    for s in SIGNALS {
        rec.log_static(s.path, &SeriesLines::new().with_names([s.label])).map_err(|e| anyhow!("{}: {e}", s.path))?;
    }
    Ok(())
}

/// The default layout with the telemetry declared so far (sent again at each new declaration:
/// the viewer takes the newest).
fn send_layout(rec: &RecordingStream, telemetry: &[TelemetrySignal]) -> Result<()> {
    match layout_messages(telemetry)? {
        (msgs, Some(activation)) => rec.send_blueprint(msgs, activation),
        _ => bail!("the layout produced no blueprint activation"),
    }
    Ok(())
}

/// The telemetry signals declared so far, and where each declaration's values go among them.
#[derive(Default)]
struct Declared {
    signals: Vec<TelemetrySignal>,
    /// By layout: the signal index of each of its values.
    slots: BTreeMap<u32, Vec<usize>>,
}

impl Declared {
    /// Takes a declaration; true when it brought signals not logged before.
    fn take(&mut self, rec: &RecordingStream, layout: u32, telemetry: &[Channel]) -> Result<bool> {
        let before = self.signals.len();
        let mut slots = Vec::with_capacity(telemetry.len());
        for c in telemetry {
            let s = TelemetrySignal::of(c);
            let at = match self.signals.iter().position(|t| t.path == s.path) {
                Some(i) => i,
                None => {
                    rec.log_static(s.path.as_str(), &SeriesLines::new().with_names([s.label.as_str()])).map_err(|e| anyhow!("{}: {e}", s.path))?;
                    self.signals.push(s);
                    self.signals.len() - 1
                }
            };
            slots.push(at);
        }
        self.slots.insert(layout, slots);
        Ok(self.signals.len() > before)
    }
}

/// Column buffers for one batch: the fixed signals', then the telemetry's (NaN where a row's
/// controller did not declare that value).
struct Batch {
    ticks: Vec<i64>,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
    telemetry: Vec<Vec<f64>>,
}

impl Batch {
    fn new() -> Self {
        Self { ticks: Vec::with_capacity(BATCH_ROWS), times: Vec::with_capacity(BATCH_ROWS), values: SIGNALS.iter().map(|_| Vec::with_capacity(BATCH_ROWS)).collect(), telemetry: Vec::new() }
    }

    fn push(&mut self, r: &Row, declared: &Declared) {
        self.ticks.push(r.plant.tick as i64);
        self.times.push(r.plant.t_s);
        for (v, s) in self.values.iter_mut().zip(SIGNALS) {
            v.push((s.value)(&r.plant, &r.control));
        }
        let rows = self.ticks.len();
        self.telemetry.resize_with(declared.signals.len(), || vec![f64::NAN; rows - 1]);
        for column in &mut self.telemetry {
            column.push(f64::NAN);
        }
        if let Some(slots) = declared.slots.get(&r.control.telemetry.layout) {
            for (&at, &v) in slots.iter().zip(r.control.telemetry.values()) {
                self.telemetry[at][rows - 1] = v;
            }
        }
    }

    fn len(&self) -> usize {
        self.ticks.len()
    }

    fn send(&mut self, rec: &RecordingStream, telemetry: &[TelemetrySignal]) -> Result<()> {
        if self.ticks.is_empty() {
            return Ok(());
        }
        let tick = TimeColumn::new_sequence(timeline::TICK, self.ticks.drain(..));
        let time = TimeColumn::new_duration_secs(timeline::SIM_TIME, self.times.drain(..));
        let fixed = self.values.iter_mut().zip(SIGNALS.iter().map(|s| s.path));
        let declared = self.telemetry.iter_mut().zip(telemetry.iter().map(|s| s.path.as_str()));
        for (v, path) in fixed.chain(declared) {
            let columns = Scalars::new(v.drain(..)).columns_of_unit_batches().map_err(|e| anyhow!("{path}: {e}"))?;
            rec.send_columns(path, [tick.clone(), time.clone()], columns).map_err(|e| anyhow!("{path}: {e}"))?;
        }
        Ok(())
    }
}

fn log_loop(rec: RecordingStream, rx: Receiver<Message>, files: &[RecordingFile]) -> Result<Report> {
    let mut report = Report::default();
    let mut batch = Batch::new();
    let mut declared = Declared::default();
    let mut last_flush = Instant::now();
    loop {
        let msg = match rx.recv_timeout(FLUSH_EVERY) {
            Ok(m) => Some(m),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        match msg {
            Some(Message::Declare { layout, telemetry }) if declared.take(&rec, layout, &telemetry)? => send_layout(&rec, &declared.signals)?,
            Some(Message::Declare { .. }) => {}
            Some(Message::Row(r)) => {
                batch.push(&r, &declared);
                report.rows_logged += 1;
            }
            Some(Message::Event(e)) => {
                rec.set_time_sequence(timeline::TICK, e.tick as i64);
                rec.set_duration_secs(timeline::SIM_TIME, e.t_s);
                rec.log(e.entity.as_str(), &TextLog::new(e.text).with_level(e.level)).map_err(|err| anyhow!("{}: {err}", e.entity))?;
                report.events += 1;
            }
            Some(Message::Gap { tick, t_s }) => {
                rec.set_time_sequence(timeline::TICK, tick as i64);
                rec.set_duration_secs(timeline::SIM_TIME, t_s);
                for path in SIGNALS.iter().map(|s| s.path).chain(declared.signals.iter().map(|s| s.path.as_str())) {
                    rec.log(path, &Clear::flat()).map_err(|e| anyhow!("{path}: {e}"))?;
                }
            }
            None => {}
        }
        if batch.len() >= BATCH_ROWS || (batch.len() > 0 && last_flush.elapsed() >= FLUSH_EVERY) {
            batch.send(&rec, &declared.signals)?;
            report.batches += 1;
            last_flush = Instant::now();
        }
    }
    if batch.len() > 0 {
        batch.send(&rec, &declared.signals)?;
        report.batches += 1;
    }
    // Bounded: a live viewer closed mid-run must not hold the monitor (and the run) forever.
    // The file sinks are flushed either way.
    let before: Vec<u64> = files.iter().map(RecordingFile::flushes).collect();
    let flushed = rec.flush_with_timeout(FINAL_FLUSH);
    // A flush that timed out may be a live viewer's (the files are flushed first) or the
    // stream's own backlog (the files not yet written): the files are waited for either way.
    for (file, before) in files.iter().zip(before) {
        file.await_flush_after(before, FILE_WRITE_WAIT);
    }
    // A file that could not be written is the recording's failure, whatever a live viewer did.
    // Every file is finished (its footer written) before the monitor reports it whole.
    if let Some(why) = files.iter().map(RecordingFile::finish).collect::<Vec<_>>().into_iter().flatten().next() {
        bail!("{why}: the recording is cut");
    }
    if let Err(e) = flushed {
        // The live sinks are detached (their own queues): the files got every message.
        simbus_shared::say!("monitor-proc: warning: a live viewer did not take the whole stream within {} s ({e}); the recording files are whole", FINAL_FLUSH.as_secs());
        report.live_flush_failed = true;
    }
    Ok(report)
}

/// The file a monitor writes: `recording.rrd`, or, when a monitor of this run already wrote
/// that (a restarted monitor rejoining), the first free `recording.N.rrd`. The viewer merges
/// them (one recording id); nothing a previous monitor recorded is overwritten.
pub fn recording_path(out: &Path) -> PathBuf {
    next_free(&out.join("recording.rrd"))
}

/// `file` when it does not exist, else the first free `stem.N.ext` beside it (N from 1).
pub fn next_free(file: &Path) -> PathBuf {
    if file.symlink_metadata().is_err() {
        return file.to_path_buf();
    }
    let stem = file.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = file.extension().map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
    (1..).map(|n| file.with_file_name(format!("{stem}.{n}{ext}"))).find(|p| p.symlink_metadata().is_err()).expect("some numbered name is free")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};

    /// A listener on a free port whose every connection gets `answer` (after reading the
    /// client's first bytes), or nothing.
    fn server(answer: Option<&'static [u8]>) -> String {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let host = l.local_addr().unwrap().to_string();
        std::thread::spawn(move || {
            for mut s in l.incoming().flatten() {
                let mut first = [0u8; 24];
                let _ = s.read_exact(&mut first);
                match answer {
                    Some(a) => {
                        let _ = s.write_all(a);
                    }
                    None => std::thread::sleep(Duration::from_secs(30)),
                }
            }
        });
        host
    }

    #[test]
    fn only_a_server_that_answers_the_http2_preface_with_settings_is_taken_for_a_viewer() {
        let t0 = Instant::now();
        assert!(!speaks_http2(&server(None), Duration::from_millis(500)), "a silent listener");
        assert!(t0.elapsed() < Duration::from_secs(2), "given up within its bound: {:?}", t0.elapsed());
        assert!(!speaks_http2(&server(Some(b"HTTP/1.1 400 Bad Request\r\n\r\n")), Duration::from_millis(500)), "an HTTP/1 server");
        // A SETTINGS frame with one setting (MAX_CONCURRENT_STREAMS = 100), as servers send.
        assert!(speaks_http2(&server(Some(&[0, 0, 6, 4, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 100])), Duration::from_millis(500)));
        assert!(!speaks_http2("127.0.0.1:1", Duration::from_millis(500)), "nothing listening");
        let e = check_listening(&format!("rerun+http://{}/proxy", server(None))).unwrap_err().to_string();
        assert!(e.contains("no Rerun viewer") && e.contains("gRPC"), "{e}");
    }
}
