//! Reading a recording back with Rerun's own decoder, to check it against `trajectory.csv`: what
//! the viewer will show is what the run flew.

use crate::signals::{timeline, SIGNALS};
use anyhow::{anyhow, bail, Context, Result};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Scalars, StoreKind, TextLog};
use simbus_shared::trajectory::telemetry_columns;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A recording's contents: each entity's scalars by tick, and the text events.
#[derive(Debug, Default)]
pub struct Recording {
    pub scalars: BTreeMap<String, BTreeMap<i64, f64>>,
    /// (entity, tick, text), in tick order.
    pub events: Vec<(String, i64, String)>,
    pub files: Vec<PathBuf>,
    /// Files whose end could not be decoded, and why.
    pub truncated: Vec<String>,
    /// The recording ids the files hold (a run's monitors share its run id; a campaign viewer's
    /// stream holds one a case).
    pub recording_ids: BTreeSet<String>,
    /// The name each recording gave itself (its properties), by id.
    pub names: BTreeMap<String, String>,
}

impl Recording {
    /// Reads one or more `.rrd` files of a run (a rejoined monitor's segments together), message
    /// by message with Rerun's decoder, only the recording `only` when it is given (every id
    /// seen is in [`Recording::recording_ids`]). A file cut short (its monitor was killed
    /// mid-write) is read up to the damage, which is reported in [`Recording::truncated`].
    pub fn read(paths: &[PathBuf], only: Option<&str>) -> Result<Self> {
        let mut r = Recording { files: paths.to_vec(), ..Default::default() };
        let scalars = Scalars::descriptor_scalars().component;
        let text = TextLog::descriptor_text().component;
        let mut truncated = Vec::new();
        for_each_chunk(paths, &mut truncated, |id, entity, chunk| {
            if !r.recording_ids.contains(id) {
                r.recording_ids.insert(id.to_owned());
            }
            if only.is_some_and(|o| o != id) {
                return;
            }
            if let Some(n) = name_of(entity, chunk) {
                r.names.insert(id.to_owned(), n);
            }
            let Some(ticks) = chunk.timelines().get(&timeline::TICK.into()) else { return };
            let ticks = ticks.times_raw();
            for (t, v) in ticks.iter().zip(chunk.iter_slices::<f64>(scalars)) {
                if let Some(&v) = v.first() {
                    r.scalars.entry(entity.to_owned()).or_default().insert(*t, v);
                }
            }
            for (t, s) in ticks.iter().zip(chunk.iter_slices::<String>(text)) {
                if let Some(s) = s.first() {
                    r.events.push((entity.to_owned(), *t, s.to_string()));
                }
            }
        })?;
        r.truncated = truncated;
        r.events.sort_by(|a, b| a.1.cmp(&b.1).then_with(|| a.0.cmp(&b.0)));
        Ok(r)
    }

    /// Every recording file a run's folder holds (`recording.rrd`, `recording.N.rrd`).
    pub fn files_in(out: &Path) -> Result<Vec<PathBuf>> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(out)
            .with_context(|| format!("reading {}", out.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("recording") && n.ends_with(".rrd")))
            .collect();
        v.sort();
        if v.is_empty() {
            bail!("{}: no recording*.rrd", out.display());
        }
        Ok(v)
    }
}

/// One recording of a set of files, as [`list`] finds it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listed {
    pub id: String,
    /// The name it gave itself, if it sent its properties.
    pub name: Option<String>,
    /// Distinct ticks it holds data at.
    pub ticks: usize,
}

/// The recordings `paths` hold (a campaign viewer's stream: one a case), in id order, read in
/// one pass without keeping their values.
pub fn list(paths: &[PathBuf]) -> Result<Vec<Listed>> {
    let mut found: BTreeMap<String, (Option<String>, BTreeSet<i64>)> = BTreeMap::new();
    let mut truncated = Vec::new();
    for_each_chunk(paths, &mut truncated, |id, entity, chunk| {
        let (name, ticks) = found.entry(id.to_owned()).or_default();
        if let Some(n) = name_of(entity, chunk) {
            *name = Some(n);
        }
        if let Some(t) = chunk.timelines().get(&timeline::TICK.into()) {
            ticks.extend(t.times_raw().iter().copied());
        }
    })?;
    if let Some(t) = truncated.first() {
        bail!("{t}");
    }
    Ok(found.into_iter().map(|(id, (name, ticks))| Listed { id, name, ticks: ticks.len() }).collect())
}

/// Calls `f(recording id, entity path without its leading slash, chunk)` for every chunk of a
/// recording store in `paths`, in file order. A file that cannot be decoded to its end is read
/// up to the damage, which goes into `truncated`.
fn for_each_chunk(paths: &[PathBuf], truncated: &mut Vec<String>, mut f: impl FnMut(&str, &str, &Chunk)) -> Result<()> {
    for path in paths {
        let file = simbus_shared::files::open_regular(path, "Rerun recording")?;
        let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).with_context(|| format!("{}: not a Rerun recording", path.display()))?;
        for msg in decoder {
            let msg = match msg {
                Ok(m) => m,
                Err(e) => {
                    truncated.push(format!("{}: {e}", path.display()));
                    break;
                }
            };
            let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
            if store.kind() != StoreKind::Recording {
                continue;
            }
            let chunk = Chunk::from_arrow_msg(&arrow).with_context(|| format!("{}: a chunk", path.display()))?;
            let entity = chunk.entity_path().to_string();
            f(store.recording_id().as_str(), entity.trim_start_matches('/'), &chunk);
        }
    }
    Ok(())
}

/// The recording's name, when `chunk` is its properties' (`__properties`: Rerun's RecordingInfo).
fn name_of(entity: &str, chunk: &Chunk) -> Option<String> {
    if entity != "__properties" {
        return None;
    }
    chunk.iter_slices::<String>(rerun::RecordingInfo::descriptor_name().component).filter_map(|s| s.first().map(ToString::to_string)).last()
}

pub use simbus_shared::summary::RecordingCheck as Comparison;

/// Compares every signal that has a CSV column, tick by tick. Ticks the CSV has and the
/// recording lacks count as missing rows (the row counts show them).
pub fn compare(rec: &Recording, csv_path: &Path) -> Result<Comparison> {
    let text = simbus_shared::files::read_input_text(csv_path, "trajectory", u64::MAX)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or_else(|| anyhow!("{}: empty", csv_path.display()))?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let tick_col = col("tick").ok_or_else(|| anyhow!("{}: no tick column", csv_path.display()))?;
    let header_line = text.lines().next().unwrap_or("");
    let telemetry = telemetry_columns(header_line).map_err(|e| anyhow!("{}: {e}", csv_path.display()))?;
    // The fixed signals, then each telemetry column's `control/<name>`.
    let signals: Vec<(String, Option<&str>)> = SIGNALS.iter().map(|s| (s.path.to_string(), s.csv)).chain(telemetry.iter().map(|n| (format!("control/{n}"), Some(n.as_str())))).collect();
    let mut c = Comparison { signals: signals.len(), recorded_rows_min: usize::MAX, ..Default::default() };
    // Each row with its tick, parsed once for all signals.
    let mut rows: Vec<(i64, Vec<&str>)> = Vec::new();
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            bail!("{} line {}: {} cells, the header has {}", csv_path.display(), i + 2, cells.len(), header.len());
        }
        let tick: i64 = cells[tick_col].parse().with_context(|| format!("{} line {}: tick {:?}", csv_path.display(), i + 2, cells[tick_col]))?;
        rows.push((tick, cells));
    }
    c.csv_rows = rows.len();
    for (path, csv) in &signals {
        let Some(series) = rec.scalars.get(path) else {
            c.missing_entities.push(path.clone());
            continue;
        };
        c.recorded_rows_min = c.recorded_rows_min.min(series.len());
        c.recorded_rows_max = c.recorded_rows_max.max(series.len());
        let Some(ci) = csv.and_then(col) else { continue };
        for &(tick, ref r) in &rows {
            let want: f64 = r[ci].parse().with_context(|| format!("{}: {} = {:?} at tick {tick}", csv_path.display(), header[ci], r[ci]))?;
            let Some(&got) = series.get(&tick) else { continue };
            c.values_compared += 1;
            let rel = (got - want).abs() / want.abs().max(1e-300);
            let rel = if got == want || (got.is_nan() && want.is_nan()) { 0.0 } else { rel };
            if rel > 1e-12 {
                c.values_different += 1;
            }
            if rel > c.worst_relative_difference {
                c.worst_relative_difference = rel;
                c.worst_signal = format!("{path} at tick {tick}: {got} vs {want}");
            }
        }
    }
    if c.recorded_rows_min == usize::MAX {
        c.recorded_rows_min = 0;
    }
    c.events = rec.events.len();
    c.truncated = rec.truncated.clone();
    Ok(c)
}
