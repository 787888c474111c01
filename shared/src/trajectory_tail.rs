//! A `trajectory.csv`'s end, read and mended without reading the file: a run's file is written
//! row by row (newline-ended), so its last newline ends its last whole row. A write that failed
//! mid-row (a full disk) leaves part of a row after it, which [`cut_to_whole_rows`] removes; how
//! many rows a file holds is its last row's tick plus one ([`rows`]).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::os::unix::fs::FileExt;
use std::path::Path;

/// Bytes read from the end at a time: a row is ~1.4 kB, a header ~1 kB.
const CHUNK: u64 = 64 << 10;

/// Cuts `file` back to the end of its last whole row (its last newline; nothing when it has
/// none), and returns the length kept.
pub fn cut_to_whole_rows(file: &File) -> std::io::Result<u64> {
    let len = file.metadata()?.len();
    let mut end = len;
    let mut buf = vec![0u8; CHUNK as usize];
    while end > 0 {
        let start = end.saturating_sub(CHUNK);
        let chunk = &mut buf[..(end - start) as usize];
        file.read_exact_at(chunk, start)?;
        if let Some(i) = chunk.iter().rposition(|&b| b == b'\n') {
            let keep = start + i as u64 + 1;
            if keep < len {
                file.set_len(keep)?;
            }
            return Ok(keep);
        }
        end = start;
    }
    file.set_len(0)?;
    Ok(0)
}

/// After a write to `file` failed: cuts it back to its last whole row, and says how that went,
/// as the end of the failed write's message ("; the file keeps its whole rows"). Every writer of
/// a trajectory says it in these words.
pub fn mend_after_failed_write(file: &File) -> String {
    match cut_to_whole_rows(file) {
        Ok(_) => "; the file keeps its whole rows".into(),
        Err(e) => format!("; cutting it back to its last whole row failed too ({e})"),
    }
}

/// How the end of a trajectory file reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tail {
    /// Its last row is of tick `last` (rows 0 to `last`, one a tick).
    Rows { last: u64 },
    /// A header and no row.
    HeaderOnly,
    /// Not ending in a whole row, or its last line not a row: what is wrong.
    Cut(String),
}

/// The end of the trajectory at `path`, read from its last 64 kB.
pub fn tail(path: &Path) -> std::io::Result<Tail> {
    let mut file = crate::files::open_no_follow(std::fs::OpenOptions::new().read(true), path)?;
    let len = file.metadata()?.len();
    let mut bytes = Vec::new();
    file.seek(SeekFrom::Start(len.saturating_sub(CHUNK)))?;
    file.take(CHUNK).read_to_end(&mut bytes)?;
    let text = String::from_utf8_lossy(&bytes);
    let Some(body) = text.strip_suffix('\n') else { return Ok(Tail::Cut(format!("{len} bytes, not ending in a whole row"))) };
    let last = body.rsplit('\n').next().unwrap_or("");
    Ok(match last.split(',').next().map(str::parse::<u64>) {
        Some(Ok(tick)) => Tail::Rows { last: tick },
        _ if last.starts_with("tick,") => Tail::HeaderOnly,
        _ => Tail::Cut("its last line is not a row".into()),
    })
}

/// Rows of a whole trajectory file (its last row's tick plus one), None when it is not whole.
pub fn rows(path: &Path) -> Option<u64> {
    match tail(path).ok()? {
        Tail::Rows { last } => Some(last + 1),
        Tail::HeaderOnly => Some(0),
        Tail::Cut(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_cut_mid_row_is_mended_to_its_last_whole_row_and_counted() {
        let path = std::env::temp_dir().join(format!("simbus-tail-{}.csv", std::process::id()));
        let long = "9".repeat(100_000);
        std::fs::write(&path, format!("tick,t_s\n0,0\n1,1\n2,{long}")).unwrap();
        assert!(matches!(tail(&path).unwrap(), Tail::Cut(_)));
        assert_eq!(rows(&path), None);
        let file = std::fs::OpenOptions::new().read(true).write(true).open(&path).unwrap();
        // The last newline is more than one chunk from the end: the cut row is long.
        let kept = cut_to_whole_rows(&file).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "tick,t_s\n0,0\n1,1\n");
        assert_eq!(kept, std::fs::metadata(&path).unwrap().len());
        assert_eq!((tail(&path).unwrap(), rows(&path)), (Tail::Rows { last: 1 }, Some(2)));
        std::fs::write(&path, "tick,t_s\n").unwrap();
        assert_eq!(rows(&path), Some(0));
        std::fs::write(&path, "no newline at all").unwrap();
        let file = std::fs::OpenOptions::new().read(true).write(true).open(&path).unwrap();
        assert_eq!(cut_to_whole_rows(&file).unwrap(), 0);
        let _ = std::fs::remove_file(&path);
    }
}
