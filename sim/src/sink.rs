//! Where a run's rows go: `trajectory.csv`, formatted and written on a thread of its own so the
//! loop does not wait on text, or nowhere (the plant process, whose monitor records; a lean
//! campaign case).

use anyhow::{anyhow, bail, Context, Result};
use crossbeam_channel::{bounded, Sender};
use simbus_controller::{layout_of, Channel};
use simbus_shared::trajectory::{csv_header, write_csv_line, ControlSample, PlantSample};
use std::io::Write;
use std::path::Path;
use std::thread::JoinHandle;

/// Receives every tick's row, in order.
pub trait Sink {
    /// The controller's telemetry, before the first row: the trajectory's columns after the fixed
    /// ones.
    fn declare(&mut self, telemetry: &[Channel]) -> Result<()>;
    fn row(&mut self, plant: &PlantSample, control: &ControlSample) -> Result<()>;
    /// The run is over: everything is on its way to where it goes.
    fn finish(&mut self) -> Result<()>;
}

/// Rows nobody keeps.
pub struct Discard;

impl Sink for Discard {
    fn declare(&mut self, _: &[Channel]) -> Result<()> {
        Ok(())
    }
    fn row(&mut self, _: &PlantSample, _: &ControlSample) -> Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// Rows handed to the writer in batches: one channel message per batch keeps the hand-over
/// cheap against a tick of simulation (~2 µs).
const BATCH: usize = 512;
/// Batches in flight: the writer may fall this far behind before the loop waits for it
/// (8 MB of rows at most).
const IN_FLIGHT: usize = 32;

/// The writer's text goes to the file in pieces of about this size.
const WRITE_BYTES: usize = 1 << 20;

type Row = (PlantSample, ControlSample);

/// `trajectory.csv`: the header (once the controller's telemetry is declared), then one line a
/// tick ([`write_csv_line`]), written by a thread.
pub struct CsvFile {
    shown: String,
    file: Option<std::fs::File>,
    /// The declared telemetry's layout: every row's must be it (one controller in one process).
    layout: u32,
    batch: Vec<Row>,
    tx: Option<Sender<Vec<Row>>>,
    writer: Option<JoinHandle<Result<()>>>,
}

impl CsvFile {
    /// Creates (truncates) `path`; the writer starts when the telemetry is declared.
    pub fn create(path: &Path) -> Result<Self> {
        // Never through a link planted where the trajectory goes; readable, because a failed
        // write cuts the file back to its last whole row, read from its end.
        let file =
            simbus_shared::files::open_no_follow(std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(true), path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self { shown: path.display().to_string(), file: Some(file), layout: 0, batch: Vec::with_capacity(BATCH), tx: None, writer: None })
    }

    fn start(&mut self, header: String) -> Result<()> {
        let mut file = self.file.take().ok_or_else(|| anyhow!("{}: the telemetry is declared once", self.shown))?;
        let (tx, rx) = bounded::<Vec<Row>>(IN_FLIGHT);
        let shown = self.shown.clone();
        let writer = std::thread::Builder::new()
            .name("trajectory-writer".into())
            .spawn(move || -> Result<()> {
                // Rows are formatted straight into one buffer that goes to the file whole: no
                // copy of a line into a second buffer.
                let mut text = String::with_capacity(WRITE_BYTES + 4096);
                text.push_str(&header);
                text.push('\n');
                // A write that fails (a full disk) may leave part of a row: the file is cut back
                // to its last whole row, so that what is there reads as the rows it holds.
                let write = |file: &mut std::fs::File, text: &str| {
                    file.write_all(text.as_bytes()).map_err(|e| anyhow!("writing {shown}: {e}{}", simbus_shared::trajectory_tail::mend_after_failed_write(file)))
                };
                for batch in rx {
                    for (p, c) in &batch {
                        write_csv_line(&mut text, p, c, c.telemetry.values());
                        text.push('\n');
                        if text.len() >= WRITE_BYTES {
                            write(&mut file, &text)?;
                            text.clear();
                        }
                    }
                }
                write(&mut file, &text)
            })
            .context("starting the trajectory writer")?;
        (self.tx, self.writer) = (Some(tx), Some(writer));
        Ok(())
    }

    fn send(&mut self) -> Result<()> {
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        let tx = self.tx.as_ref().ok_or_else(|| anyhow!("trajectory.csv is already closed"))?;
        if tx.send(batch).is_err() {
            // The writer stopped: its error says why.
            return self.finish().and(Err(anyhow!("the trajectory writer stopped")));
        }
        Ok(())
    }
}

impl Sink for CsvFile {
    fn declare(&mut self, telemetry: &[Channel]) -> Result<()> {
        self.layout = layout_of(telemetry);
        self.start(csv_header(telemetry.iter().map(|c| c.name.as_str())))
    }

    fn row(&mut self, plant: &PlantSample, control: &ControlSample) -> Result<()> {
        if self.tx.is_none() {
            bail!("{}: a row before the controller's telemetry was declared", self.shown);
        }
        if control.telemetry.layout != self.layout {
            bail!("{}: tick {}'s telemetry is of another declaration ({:#x}, the file's columns are {:#x})", self.shown, plant.tick, control.telemetry.layout, self.layout);
        }
        self.batch.push((*plant, *control));
        if self.batch.len() == BATCH {
            self.send()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        if !self.batch.is_empty() && self.tx.is_some() {
            self.send()?;
        }
        self.tx = None;
        match self.writer.take() {
            Some(w) => w.join().map_err(|_| anyhow!("the trajectory writer panicked"))?,
            None => Ok(()),
        }
    }
}

impl Drop for CsvFile {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
