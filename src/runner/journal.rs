//! The run journal: one JSON line per finished case, appended and flushed to disk before the
//! next case is reported, so that `--resume` after a crash, `kill -9` or power loss re-flies only
//! the cases that did not finish.
//!
//! Format (`DIR/journal.jsonl`): a header line `{"rflysat_journal":1,"campaign":ID}`, then one
//! line per case `{"index":I,"id":ID,"hash":H,"record":{...}}`. A line that does not parse (a
//! write cut short by a crash) ends the usable part of the journal; everything before it is kept.
//! Entries are keyed by case id *and* content hash, so a case whose content changed is re-flown.

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// File name of the journal inside the output directory.
pub const JOURNAL_FILE: &str = "journal.jsonl";

#[derive(Serialize, serde::Deserialize)]
struct Header {
    rflysat_journal: u32,
    campaign: String,
}

#[derive(Serialize)]
struct EntryOut<'a, R> {
    index: usize,
    id: &'a str,
    hash: &'a str,
    record: &'a R,
}

#[derive(serde::Deserialize)]
struct EntryIn<R> {
    id: String,
    hash: String,
    record: R,
}

/// An open journal, appending.
pub struct Journal {
    file: File,
    path: PathBuf,
}

impl Journal {
    /// Start a new journal (truncating any old one) for `campaign`.
    pub fn create(dir: &Path, campaign: &str) -> std::io::Result<Journal> {
        let path = dir.join(JOURNAL_FILE);
        let mut file = File::create(&path)?;
        let header = Header {
            rflysat_journal: 1,
            campaign: campaign.to_string(),
        };
        writeln!(
            file,
            "{}",
            serde_json::to_string(&header).map_err(std::io::Error::other)?
        )?;
        file.sync_data()?;
        Ok(Journal { file, path })
    }

    /// Reopen an existing journal for appending, after `read` has recovered its entries.
    /// A torn last line is cut off first so that new entries start on a fresh line.
    pub fn reopen(dir: &Path, valid_len: u64) -> std::io::Result<Journal> {
        let path = dir.join(JOURNAL_FILE);
        let file = OpenOptions::new().write(true).open(&path)?;
        file.set_len(valid_len)?;
        let mut file = OpenOptions::new().append(true).open(&path)?;
        file.flush()?;
        Ok(Journal { file, path })
    }

    /// Append one finished case and make it durable before returning.
    pub fn append<R: Serialize>(
        &mut self,
        index: usize,
        id: &str,
        hash: &str,
        record: &R,
    ) -> std::io::Result<()> {
        let line = serde_json::to_string(&EntryOut {
            index,
            id,
            hash,
            record,
        })
        .map_err(std::io::Error::other)?;
        // One write call per line: a crash leaves at worst a torn last line, which `read` drops.
        let mut buf = line.into_bytes();
        buf.push(b'\n');
        self.file.write_all(&buf)?;
        self.file.sync_data()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// What a previous run left behind.
pub struct Recovered<R> {
    /// Records by (case id, case hash).
    pub entries: HashMap<(String, String), R>,
    /// Bytes of the journal that hold whole, parseable lines.
    pub valid_len: u64,
}

/// Read a journal for `campaign`. `Ok(None)` when there is no journal, or it belongs to
/// another campaign (then nothing can be reused).
pub fn read<R: DeserializeOwned>(
    dir: &Path,
    campaign: &str,
) -> std::io::Result<Option<Recovered<R>>> {
    let path = dir.join(JOURNAL_FILE);
    let file = match File::open(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    let mut valid_len: u64 = 0;
    let n = reader.read_line(&mut line)?;
    if n == 0 || !line.ends_with('\n') {
        return Ok(None);
    }
    match serde_json::from_str::<Header>(line.trim_end()) {
        Ok(h) if h.rflysat_journal == 1 && h.campaign == campaign => {}
        _ => return Ok(None),
    }
    valid_len += n as u64;
    let mut entries = HashMap::new();
    loop {
        line.clear();
        let n = reader.read_line(&mut line)?;
        if n == 0 || !line.ends_with('\n') {
            break;
        }
        match serde_json::from_str::<EntryIn<R>>(line.trim_end()) {
            Ok(e) => {
                entries.insert((e.id, e.hash), e.record);
                valid_len += n as u64;
            }
            Err(_) => break,
        }
    }
    Ok(Some(Recovered { entries, valid_len }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_last_line_is_dropped_and_the_rest_recovered() {
        let dir = tempfile::tempdir().unwrap();
        let mut j = Journal::create(dir.path(), "C1").unwrap();
        j.append(0, "A", "h0", &serde_json::json!({"x": 1}))
            .unwrap();
        j.append(1, "B", "h1", &serde_json::json!({"x": 2}))
            .unwrap();
        drop(j);
        let path = dir.path().join(JOURNAL_FILE);
        let mut bytes = std::fs::read(&path).unwrap();
        let full = bytes.len();
        bytes.extend_from_slice(b"{\"index\":2,\"id\":\"C\",\"hash\":\"h2\",\"rec");
        std::fs::write(&path, &bytes).unwrap();

        let r: Recovered<serde_json::Value> = read(dir.path(), "C1").unwrap().unwrap();
        assert_eq!(r.entries.len(), 2);
        assert_eq!(r.valid_len as usize, full);
        assert_eq!(r.entries[&("B".to_string(), "h1".to_string())]["x"], 2);

        let mut j = Journal::reopen(dir.path(), r.valid_len).unwrap();
        j.append(2, "C", "h2", &serde_json::json!({"x": 3}))
            .unwrap();
        let r: Recovered<serde_json::Value> = read(dir.path(), "C1").unwrap().unwrap();
        assert_eq!(r.entries.len(), 3);
    }

    #[test]
    fn a_journal_of_another_campaign_is_not_reused() {
        let dir = tempfile::tempdir().unwrap();
        let mut j = Journal::create(dir.path(), "C1").unwrap();
        j.append(0, "A", "h0", &1).unwrap();
        assert!(read::<i32>(dir.path(), "C2").unwrap().is_none());
        assert!(read::<i32>(dir.path(), "C1").unwrap().is_some());
    }
}
