//! The monitor's `trajectory.csv`: its header made from the first row's controller declaration
//! (or read back from the file a monitor before this one began), and each row's telemetry put
//! in the header's columns by name — so a controller swapped in mid-run with other telemetry
//! fills the columns it shares with the first and leaves the rest empty (NaN), never shifted.

use anyhow::{bail, Context, Result};
use simbus_shared::bus::Declaration;
use simbus_shared::files;
use simbus_shared::interface::Channel;
use simbus_shared::trajectory::{csv_header, telemetry_columns, write_csv_line, ControlSample, PlantSample};
use std::collections::BTreeMap;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

pub struct TrajectoryFile {
    path: PathBuf,
    /// None once a write failed: the file was cut back to its last whole row, and nothing more
    /// is written (the buffer's rest is dropped, not flushed after the cut).
    out: Option<std::io::BufWriter<std::fs::File>>,
    /// The header's telemetry columns; None until the header is written.
    columns: Option<Vec<String>>,
    /// By layout: for each telemetry column, the index of its value in that declaration.
    maps: BTreeMap<u32, Vec<Option<usize>>>,
    line: String,
    values: Vec<f64>,
    /// Rows whose controller's declaration this monitor never saw: their telemetry is NaN.
    pub undeclared_rows: u64,
    /// The file's whole contents as this monitor has it (the rows of one before it included).
    hash: files::Sha256Stream,
    bytes: u64,
    identity: (u64, u64),
}

impl TrajectoryFile {
    /// Opens `path`: a new file (its header waits for the first row's declaration), or one a
    /// crashed monitor of this run began (continued after its last whole line); with the tick
    /// its rows go on from in that case.
    pub fn open(path: &Path) -> Result<(Self, Option<u64>)> {
        let mut columns = None;
        let mut resumed_at = None;
        let mut hash = files::Sha256Stream::default();
        let mut bytes = 0;
        // Never through a link: one planted in a live run's folder would have this monitor
        // append to whatever it leads to.
        let file = match files::open_no_follow(std::fs::OpenOptions::new().read(true).write(true), path) {
            Ok(mut f) => {
                let mut text = String::new();
                f.read_to_string(&mut text).with_context(|| format!("reading {}", path.display()))?;
                if !text.is_empty() {
                    let header = text.lines().next().unwrap_or("");
                    match telemetry_columns(header) {
                        Ok(c) => columns = Some(c),
                        Err(e) => bail!("{}: exists and is not a trajectory ({e}); not appending to it (move it away or choose another --out)", path.display()),
                    }
                    let keep = text.rfind('\n').map_or(0, |i| i + 1);
                    f.set_len(keep as u64).with_context(|| format!("truncating {}", path.display()))?;
                    f.seek(std::io::SeekFrom::End(0))?;
                    let last = text[..keep].lines().skip(1).last().and_then(|l| l.split(',').next()).and_then(|t| t.parse::<u64>().ok());
                    resumed_at = Some(last.map_or(0, |t| t + 1));
                    hash.update(&text.as_bytes()[..keep]);
                    bytes = keep as u64;
                }
                f
            }
            // Readable too: a failed write cuts the file back to its last whole row, read from its end.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => files::open_no_follow(std::fs::OpenOptions::new().read(true).write(true).create_new(true), path)?,
            Err(e) => return Err(e.into()),
        };
        let identity = files::identity_of(&file.metadata()?);
        let t = Self {
            path: path.into(),
            out: Some(std::io::BufWriter::new(file)),
            columns,
            maps: BTreeMap::new(),
            line: String::with_capacity(2048),
            values: Vec::new(),
            undeclared_rows: 0,
            hash,
            bytes,
            identity,
        };
        Ok((t, resumed_at))
    }

    pub fn has_header(&self) -> bool {
        self.columns.is_some()
    }

    /// Writes the header: the fixed columns, then `telemetry`'s names.
    pub fn write_header(&mut self, telemetry: &[Channel]) -> Result<()> {
        if self.columns.is_some() {
            bail!("{}: the header is written once", self.path.display());
        }
        let header = format!("{}\n", csv_header(telemetry.iter().map(|c| c.name.as_str())));
        self.put(header.as_bytes())?;
        self.columns = Some(telemetry.iter().map(|c| c.name.clone()).collect());
        Ok(())
    }

    /// Where each column's value is in a declaration's values.
    fn map_of(columns: &[String], d: &Declaration) -> Vec<Option<usize>> {
        columns.iter().map(|col| d.telemetry.iter().position(|c| &c.name == col)).collect()
    }

    /// Writes a row, its telemetry by the names `declared` gives its layout.
    pub fn row(&mut self, p: &PlantSample, c: &ControlSample, declared: &BTreeMap<u32, Declaration>) -> Result<()> {
        let Some(columns) = &self.columns else { bail!("{}: a row before the header", self.path.display()) };
        let layout = c.telemetry.layout;
        if let (std::collections::btree_map::Entry::Vacant(slot), Some(d)) = (self.maps.entry(layout), declared.get(&layout)) {
            slot.insert(Self::map_of(columns, d));
        }
        self.values.clear();
        match self.maps.get(&layout) {
            Some(map) => self.values.extend(map.iter().map(|at| at.and_then(|i| c.telemetry.values().get(i).copied()).unwrap_or(f64::NAN))),
            None => {
                self.undeclared_rows += 1;
                self.values.resize(columns.len(), f64::NAN);
            }
        }
        self.line.clear();
        write_csv_line(&mut self.line, p, c, &self.values);
        self.line.push('\n');
        let line = std::mem::take(&mut self.line);
        let put = self.put(line.as_bytes());
        self.line = line;
        put
    }

    fn put(&mut self, bytes: &[u8]) -> Result<()> {
        let written = match self.out.as_mut() {
            Some(out) => out.write_all(bytes),
            None => return Err(self.closed()),
        };
        if let Err(e) = written {
            return Err(self.failed(e));
        }
        self.hash.update(bytes);
        self.bytes += bytes.len() as u64;
        Ok(())
    }

    pub fn flush(&mut self) -> Result<()> {
        let flushed = match self.out.as_mut() {
            Some(out) => out.flush(),
            None => return Err(self.closed()),
        };
        if let Err(e) = flushed {
            return Err(self.failed(e));
        }
        Ok(())
    }

    fn closed(&self) -> anyhow::Error {
        anyhow::anyhow!("{}: a write failed before; the file was cut back to its last whole row", self.path.display())
    }

    /// A failed write: part of a row may be in the file. It is cut back to its last whole row and
    /// written no more.
    fn failed(&mut self, e: std::io::Error) -> anyhow::Error {
        let kept = self.out.take().map(std::io::BufWriter::into_parts).map_or_else(String::new, |(file, _unwritten)| simbus_shared::trajectory_tail::mend_after_failed_write(&file));
        anyhow::anyhow!("writing {}: {e}{kept}", self.path.display())
    }

    /// What this monitor wrote, checked against the file at its path now (flushed): the same
    /// file, the same bytes. A trajectory swapped, cut and written on, or edited while the run
    /// flew is refused here, not reported as the run's.
    pub fn written(&mut self) -> Result<simbus_shared::summary::WrittenFile> {
        self.flush()?;
        let path = self.path.display().to_string();
        let now = files::identity(&self.path).map_err(|e| anyhow::anyhow!("{path}: gone at the run's end ({e}): removed or moved while the run flew; what was recorded there is lost"))?;
        if now != self.identity {
            bail!("{path}: another file at the run's end (replaced while the run flew); what this monitor recorded is not there");
        }
        let written = simbus_shared::summary::WrittenFile { path, bytes: self.bytes, sha256: self.hash.hex() };
        let (bytes, sha256) = files::sha256_of_file(&self.path, "trajectory")?;
        if (bytes, &sha256) != (written.bytes, &written.sha256) {
            bail!(
                "{}: changed while the run flew (it holds {bytes} bytes of SHA-256 {sha256}; this monitor wrote {} bytes of SHA-256 {}): cut, edited or written into by another process; its rows are not the run's",
                written.path,
                written.bytes,
                written.sha256
            );
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use simbus_shared::interface::layout_of;
    use simbus_shared::trajectory::Telemetry;

    fn declaration(name: &str, channels: &[(&str, &str)]) -> Declaration {
        let telemetry: Vec<Channel> = channels.iter().map(|(n, u)| Channel::new(n, u)).collect();
        Declaration { name: name.into(), layout: layout_of(&telemetry), telemetry }
    }

    #[test]
    fn a_swapped_in_controllers_telemetry_fills_the_columns_it_shares_by_name_and_a_rejoin_keeps_the_header() {
        let dir = std::env::temp_dir().join(format!("simbus-monitor-trajectory-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("trajectory.csv");
        let _ = std::fs::remove_file(&path);
        let first = declaration("a", &[("x", ""), ("y", "deg")]);
        let second = declaration("b", &[("y", "deg"), ("z", "")]);
        let declared: BTreeMap<u32, Declaration> = [(first.layout, first.clone()), (second.layout, second.clone())].into();
        let (mut t, resumed) = TrajectoryFile::open(&path).unwrap();
        assert_eq!(resumed, None);
        t.write_header(&first.telemetry).unwrap();
        let row = |tick, layout, v: &[f64]| (PlantSample { tick, ..Default::default() }, ControlSample { telemetry: Telemetry::new(layout, v), ..Default::default() });
        for (p, c) in [row(0, first.layout, &[1.0, 2.0]), row(1, second.layout, &[3.0, 4.0]), row(2, 12345, &[5.0])] {
            t.row(&p, &c, &declared).unwrap();
        }
        t.flush().unwrap();
        assert_eq!(t.undeclared_rows, 1);
        let text = std::fs::read_to_string(&path).unwrap();
        let tails: Vec<String> = text.lines().skip(1).map(|l| l.rsplitn(3, ',').collect::<Vec<_>>().into_iter().rev().skip(1).collect::<Vec<_>>().join(",")).collect();
        assert_eq!(tails, ["1.0,2.0", "NaN,3.0", "NaN,NaN"]);
        drop(t);
        // A monitor rejoining reads the columns back and goes on after the last whole line.
        std::fs::OpenOptions::new().append(true).open(&path).unwrap().write_all(b"3,0.0").unwrap();
        let (t, resumed) = TrajectoryFile::open(&path).unwrap();
        assert!(t.has_header());
        assert_eq!(resumed, Some(3));
        assert_eq!(t.columns.as_deref(), Some(&["x".to_string(), "y".to_string()][..]));
        std::fs::write(&path, "time,value\n1,2\n").unwrap();
        let e = TrajectoryFile::open(&path).err().unwrap().to_string();
        assert!(e.contains("not a trajectory"), "{e}");
        // A link planted in the trajectory's place is refused, and what it leads to untouched.
        let victim = dir.join("victim.csv");
        std::fs::write(&victim, "mine").unwrap();
        std::fs::remove_file(&path).unwrap();
        std::os::unix::fs::symlink(&victim, &path).unwrap();
        let e = TrajectoryFile::open(&path).err().unwrap().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
