//! The results as the reporters read them: the campaign, searches, families and twin in
//! memory, the cases a pass at a time ([`ResultsStream::cases`]), so a report of N cases
//! holds what it tallies, not N records.
//!
//! A results file in the layout [`super::ResultsWriter`] writes (one line for the campaign,
//! one per case, then the rest) is read line by line: a first pass checks every line and
//! reads what follows the cases (the fault lists the cases name, searches, families, twin),
//! and each later pass reads the case lines again from where they start. Any other layout
//! (a file pretty-printed or edited by hand) and any file the line reader cannot take is
//! parsed whole, as before: its error, if any, is the slice parser's, with line and column.

use super::{CampaignMeta, CaseLineIn, CaseResult, FaultSummary, Results};
use super::{montecarlo, search, twin};
use serde::Deserialize;
use std::io::{BufRead, Seek};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Results whose cases are read a pass at a time: from the file they are in, or from a list
/// in memory ([`ResultsStream::from`] a [`Results`]).
#[derive(Debug)]
pub struct ResultsStream {
    pub campaign: CampaignMeta,
    pub searches: Vec<search::SearchResult>,
    pub monte_carlo: Vec<montecarlo::FamilyResult>,
    pub twin: Option<twin::TwinSummary>,
    cases: Store,
    count: usize,
    /// The first error of a pass (the file changed or vanished since it was checked): the
    /// pass ends there and the reporters fail with it ([`ResultsStream::check`]).
    error: Mutex<Option<String>>,
}

#[derive(Debug)]
enum Store {
    Memory(Vec<CaseResult>),
    File {
        path: PathBuf,
        /// Byte offset of the first case's line.
        offset: u64,
        fault_sets: Vec<Vec<FaultSummary>>,
    },
}

/// Why a results file could not be read.
#[derive(Debug)]
pub enum OpenError {
    /// The file could not be read.
    Io(std::io::Error),
    /// The file is not a results file: serde's error on the whole text (line, column).
    Invalid(serde_json::Error),
}

impl std::fmt::Display for OpenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OpenError::Io(e) => write!(f, "{e}"),
            OpenError::Invalid(e) => write!(f, "{e}"),
        }
    }
}

impl From<Results> for ResultsStream {
    fn from(r: Results) -> ResultsStream {
        ResultsStream {
            campaign: r.campaign,
            searches: r.searches,
            monte_carlo: r.monte_carlo,
            twin: r.twin,
            count: r.cases.len(),
            cases: Store::Memory(r.cases),
            error: Mutex::new(None),
        }
    }
}

/// What follows the cases in the writer's layout.
#[derive(Deserialize)]
struct Tail {
    #[serde(default)]
    fault_sets: Vec<Vec<FaultSummary>>,
    #[serde(default)]
    searches: Vec<search::SearchResult>,
    #[serde(default)]
    monte_carlo: Vec<montecarlo::FamilyResult>,
    #[serde(default)]
    twin: Option<twin::TwinSummary>,
    /// Keys the head already gave: a file repeating them is not the writer's (the whole-text
    /// parser rejects it).
    #[serde(default)]
    campaign: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    cases: Option<serde::de::IgnoredAny>,
}

/// A case's line: the JSON without the `,` that separates it from the next.
fn case_text(line: &str, last: bool) -> Option<&str> {
    let line = line.strip_suffix('\n')?;
    if last {
        Some(line)
    } else {
        line.strip_suffix(',')
    }
}

/// A reader that hashes and counts the bytes read through it.
struct HashingReader<R> {
    inner: R,
    hasher: sha2::Sha256,
    bytes: usize,
}

impl<R: std::io::Read> std::io::Read for HashingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        use sha2::Digest;
        let n = self.inner.read(buf)?;
        self.hasher.update(&buf[..n]);
        self.bytes += n;
        Ok(n)
    }
}

impl<R> HashingReader<R> {
    fn new(inner: R) -> HashingReader<R> {
        use sha2::Digest;
        HashingReader {
            inner,
            hasher: sha2::Sha256::new(),
            bytes: 0,
        }
    }
    fn digest(self) -> super::WrittenDigest {
        use sha2::Digest;
        super::WrittenDigest {
            sha256: self
                .hasher
                .finalize()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
            bytes: self.bytes,
        }
    }
}

impl ResultsStream {
    /// Opens the results file `path`: its cases stay in the file when it has the writer's
    /// layout (checked in full here), else the whole file is parsed into memory.
    pub fn open(path: &Path) -> Result<ResultsStream, OpenError> {
        Self::open_digested(path).map(|(s, _)| s)
    }

    /// [`ResultsStream::open`], and the digest of the file's bytes, hashed as they are read
    /// for the check (the file is read once for both).
    pub fn open_digested(path: &Path) -> Result<(ResultsStream, super::WrittenDigest), OpenError> {
        match Self::open_lines(path) {
            Ok(Some(s)) => Ok(s),
            Err(e) if e.kind() != std::io::ErrorKind::InvalidData => Err(OpenError::Io(e)),
            _ => {
                let bytes = std::fs::read(path).map_err(OpenError::Io)?;
                let r: Results = serde_json::from_slice(&bytes).map_err(OpenError::Invalid)?;
                let mut hashed = HashingReader::new(&bytes[..]);
                std::io::copy(&mut hashed, &mut std::io::sink()).map_err(OpenError::Io)?;
                Ok((ResultsStream::from(r), hashed.digest()))
            }
        }
    }

    /// The line reader: `Ok(None)` (or an `InvalidData` error) when the file is not in the
    /// writer's layout or a line does not parse; the whole-text parser then decides. It reads
    /// the whole file (a stream is returned only at its end), so its digest is the file's.
    fn open_lines(path: &Path) -> std::io::Result<Option<(ResultsStream, super::WrittenDigest)>> {
        type Reader = std::io::BufReader<HashingReader<std::fs::File>>;
        let mut r: Reader = std::io::BufReader::new(HashingReader::new(std::fs::File::open(path)?));
        let mut line = String::new();
        let mut at: u64 = 0;
        let mut next = |r: &mut Reader, line: &mut String| {
            line.clear();
            let n = r.read_line(line)?;
            at += n as u64;
            Ok::<_, std::io::Error>((n, at))
        };
        next(&mut r, &mut line)?;
        let Some(head) = line
            .strip_prefix("{\"campaign\":")
            .and_then(|l| l.strip_suffix(",\n"))
        else {
            return Ok(None);
        };
        let Ok(campaign) = serde_json::from_str::<CampaignMeta>(head) else {
            return Ok(None);
        };
        let (_, offset) = next(&mut r, &mut line)?;
        // `"cases":[` then one line per case (each but the last ending in `,`) and `]`, or
        // `"cases":[]` at once. Every case line is parsed; only the fault-set indices are kept
        // until the sets (after the cases) are known.
        let mut count = 0usize;
        let mut sets_used: Vec<usize> = Vec::new();
        let end: String = if line == "\"cases\":[\n" {
            loop {
                if next(&mut r, &mut line)?.0 == 0 {
                    return Ok(None);
                }
                let (text, last) = match case_text(&line, false) {
                    Some(t) => (t, false),
                    None => match case_text(&line, true) {
                        Some(t) => (t, true),
                        None => return Ok(None),
                    },
                };
                let Ok(c) = CaseLineIn::parse(text) else {
                    return Ok(None);
                };
                if let Some(i) = c.fault_set {
                    if !c.case.faults.is_empty() {
                        return Ok(None);
                    }
                    sets_used.push(i);
                }
                count += 1;
                if last {
                    break;
                }
            }
            // The line after the last case closes the array.
            if next(&mut r, &mut line)?.0 == 0 {
                return Ok(None);
            }
            match line.strip_prefix(']') {
                Some(rest) => rest.to_string(),
                None => return Ok(None),
            }
        } else if let Some(rest) = line.strip_prefix("\"cases\":[]") {
            rest.to_string()
        } else {
            return Ok(None);
        };
        let tail: Tail = match end.as_str() {
            "}\n" => {
                let mut rest = String::new();
                std::io::Read::read_to_string(&mut r, &mut rest)?;
                if !rest.trim().is_empty() {
                    return Ok(None);
                }
                Tail {
                    fault_sets: vec![],
                    searches: vec![],
                    monte_carlo: vec![],
                    twin: None,
                    campaign: None,
                    cases: None,
                }
            }
            ",\n" => {
                let mut rest = String::from("{");
                std::io::Read::read_to_string(&mut r, &mut rest)?;
                match serde_json::from_str(&rest) {
                    Ok(t) => t,
                    Err(_) => return Ok(None),
                }
            }
            _ => return Ok(None),
        };
        if tail.campaign.is_some() || tail.cases.is_some() {
            return Ok(None);
        }
        if sets_used.iter().any(|i| *i >= tail.fault_sets.len()) {
            return Ok(None);
        }
        let monte_carlo = montecarlo::with_seed_ids(tail.monte_carlo);
        // At the end of the file (the tail was read to it): every byte went through the hash.
        let digest = r.into_inner().digest();
        Ok(Some((
            ResultsStream {
                campaign,
                searches: tail.searches,
                monte_carlo,
                twin: tail.twin,
                cases: Store::File {
                    path: path.to_path_buf(),
                    offset,
                    fault_sets: tail.fault_sets,
                },
                count,
                error: Mutex::new(None),
            },
            digest,
        )))
    }

    /// Cases in the results.
    pub fn len(&self) -> usize {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Whether the cases are read from a file (else they are in memory).
    pub fn streams(&self) -> bool {
        matches!(self.cases, Store::File { .. })
    }

    /// A pass over the cases, in campaign order, each case owned by the caller (read from
    /// the file, or copied from memory). A pass that fails (the file changed since it was
    /// opened) ends early and records why ([`ResultsStream::check`]).
    pub fn cases(&self) -> Cases<'_> {
        Pass::over(self)
    }

    /// [`ResultsStream::cases`] of a shared stream, owning what it needs (for template
    /// values, which outlive any borrow).
    pub fn cases_owned(self: &Arc<Self>) -> OwnedCases {
        Pass::over(self.clone())
    }

    /// The error a pass met, if any.
    pub fn check(&self) -> std::io::Result<()> {
        match self.error.lock().ok().and_then(|e| e.clone()) {
            Some(e) => Err(std::io::Error::other(e)),
            None => Ok(()),
        }
    }

    fn fail(&self, e: String) {
        if let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
    }

    /// The case at position `next` of a pass: from memory, or the next line of `reader`
    /// (opened at the first case's line on the first call).
    fn read(
        &self,
        reader: &mut Option<std::io::BufReader<std::fs::File>>,
        line: &mut String,
        next: usize,
    ) -> Option<CaseResult> {
        if next >= self.count {
            return None;
        }
        match &self.cases {
            Store::Memory(v) => v.get(next).cloned(),
            Store::File {
                path,
                offset,
                fault_sets,
            } => {
                let got = (|| -> Result<CaseResult, String> {
                    if reader.is_none() {
                        let mut f = std::fs::File::open(path).map_err(|e| e.to_string())?;
                        f.seek(std::io::SeekFrom::Start(*offset))
                            .map_err(|e| e.to_string())?;
                        *reader = Some(std::io::BufReader::with_capacity(1 << 16, f));
                    }
                    let r = reader.as_mut().ok_or("no reader")?;
                    line.clear();
                    r.read_line(line).map_err(|e| e.to_string())?;
                    let text = case_text(line, next + 1 == self.count)
                        .ok_or("a case line is missing or cut")?;
                    let c = CaseLineIn::parse(text).map_err(|e| e.to_string())?;
                    let mut case = c.case;
                    if let Some(i) = c.fault_set {
                        case.faults = fault_sets
                            .get(i)
                            .cloned()
                            .ok_or_else(|| format!("case {}: fault_set {i} unknown", case.id))?;
                    }
                    Ok(case)
                })();
                match got {
                    Ok(c) => Some(c),
                    Err(e) => {
                        self.fail(format!(
                            "{}: case {} of {}: {e} (the file changed after it was read?)",
                            path.display(),
                            next + 1,
                            self.count
                        ));
                        None
                    }
                }
            }
        }
    }
}

/// A pass over the cases of the stream `S` holds (a borrow or an `Arc`).
pub struct Pass<S> {
    stream: S,
    reader: Option<std::io::BufReader<std::fs::File>>,
    line: String,
    next: usize,
}

/// A pass over the cases ([`ResultsStream::cases`]).
pub type Cases<'a> = Pass<&'a ResultsStream>;

/// A pass over the cases of a shared stream ([`ResultsStream::cases_owned`]).
pub type OwnedCases = Pass<Arc<ResultsStream>>;

impl<S: std::ops::Deref<Target = ResultsStream>> Pass<S> {
    fn over(stream: S) -> Self {
        Pass {
            stream,
            reader: None,
            line: String::new(),
            next: 0,
        }
    }
}

impl<S: std::ops::Deref<Target = ResultsStream>> Iterator for Pass<S> {
    type Item = CaseResult;
    fn next(&mut self) -> Option<CaseResult> {
        let c = self
            .stream
            .read(&mut self.reader, &mut self.line, self.next)?;
        self.next += 1;
        Some(c)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let count = self.stream.count;
        (0, Some(count - self.next.min(count)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::sample;
    use crate::results::{SafetyLevel, Verdict};

    fn fault(name: &str) -> FaultSummary {
        FaultSummary {
            id: None,
            hex: None,
            name: name.into(),
            key: Some(name.into()),
            effects: vec![],
            params: vec![1.5],
            penalty_k: 0.6,
        }
    }

    /// Five cases, two sharing a fault list, one with another, two without; an errored one;
    /// a search.
    fn results(n: usize) -> Results {
        let cases = (0..n)
            .map(|i| {
                let mut c = sample::case(
                    i,
                    &format!("C{i}"),
                    if i == 3 {
                        Verdict::Error
                    } else {
                        Verdict::Pass
                    },
                    (i != 3)
                        .then(|| sample::assessment(false, 0.1 * i as f64, SafetyLevel::Slight)),
                );
                c.faults = match i % 3 {
                    0 => vec![fault("a")],
                    1 => vec![fault("a"), fault("b")],
                    _ => vec![],
                };
                c
            })
            .collect();
        Results {
            campaign: sample::meta("s", n),
            cases,
            searches: vec![],
            monte_carlo: vec![],
            twin: None,
        }
    }

    fn write(dir: &Path, r: &Results) -> PathBuf {
        let path = dir.join("results.json");
        let mut bytes = Vec::new();
        r.write_json(&mut bytes).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rflysat-stream-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The writer's file is read line by line, and every pass gives the cases the whole-text
    /// parser gives, fault lists resolved.
    #[test]
    fn a_written_file_streams_the_cases_the_whole_parser_reads() {
        let d = dir("written");
        for n in [0, 1, 5] {
            let r = results(n);
            let path = write(&d, &r);
            let whole: Results = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
            assert_eq!(whole, r);
            let s = ResultsStream::open(&path).unwrap();
            assert!(
                s.streams(),
                "{n} cases: the writer's layout is read line by line"
            );
            assert_eq!(s.len(), n);
            for _ in 0..2 {
                assert_eq!(s.cases().collect::<Vec<_>>(), whole.cases);
            }
            assert_eq!(s.campaign, whole.campaign);
            s.check().unwrap();
        }
    }

    /// A results file in another layout (pretty-printed, faults inline) is read whole.
    #[test]
    fn another_layout_is_read_whole() {
        let d = dir("pretty");
        let r = results(4);
        let path = d.join("results.json");
        std::fs::write(&path, serde_json::to_string_pretty(&r).unwrap()).unwrap();
        let s = ResultsStream::open(&path).unwrap();
        assert!(!s.streams());
        assert_eq!(s.cases().collect::<Vec<_>>(), r.cases);
    }

    /// A case line parses as `CaseLineIn` deserialises it, the writer's `fault_set` last or
    /// the key anywhere else (then through serde's `flatten`), a bad value an error in both.
    #[test]
    fn a_case_line_parses_as_serde_reads_it_wherever_its_fault_set_is() {
        let d = dir("lines");
        let text = std::fs::read_to_string(write(&d, &results(5))).unwrap();
        let lines: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("{\"index\":"))
            .map(|l| l.strip_suffix(',').unwrap_or(l))
            .collect();
        assert!(lines.iter().any(|l| l.ends_with(",\"fault_set\":1}")));
        let mut variants: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        for l in &lines {
            if let Some(i) = l.find(",\"fault_set\":") {
                // The key first, a leading zero, a negative number, the key twice.
                let (body, set) = (&l[..i], &l[i + 1..l.len() - 1]);
                variants.push(format!("{{{set},{}}}", &body[1..]));
                variants.push(format!("{body},\"fault_set\":01}}"));
                variants.push(format!("{body},\"fault_set\":-1}}"));
                variants.push(format!("{body},{set},{set}}}"));
            }
        }
        for v in &variants {
            let fast = CaseLineIn::parse(v).map(|c| (c.case, c.fault_set));
            let serde = serde_json::from_str::<CaseLineIn>(v).map(|c| (c.case, c.fault_set));
            match (fast, serde) {
                (Ok(a), Ok(b)) => assert_eq!(a, b, "{v}"),
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{v}"),
                (a, b) => panic!("{v}: {a:?} against serde's {b:?}"),
            }
        }
    }

    /// Opening a results file gives the digest of its bytes (what the certification report
    /// cites), hashed as they are read for the check, in either layout.
    #[test]
    fn opening_hashes_the_file_it_reads() {
        use sha2::Digest;
        let d = dir("digest");
        let r = results(5);
        let written = write(&d, &r);
        let pretty = d.join("pretty.json");
        std::fs::write(&pretty, serde_json::to_string_pretty(&r).unwrap()).unwrap();
        for (path, streams) in [(written, true), (pretty, false)] {
            let bytes = std::fs::read(&path).unwrap();
            let (s, digest) = ResultsStream::open_digested(&path).unwrap();
            assert_eq!(s.streams(), streams);
            let want: String = sha2::Sha256::digest(&bytes)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect();
            assert_eq!(digest.sha256, want, "{}", path.display());
            assert_eq!(digest.bytes, bytes.len());
        }
    }

    /// A bad file's error is the whole-text parser's, with its line and column, whether the
    /// line reader or the layout gave up first.
    #[test]
    fn a_bad_file_reports_the_whole_parsers_position() {
        let d = dir("bad");
        let path = write(&d, &results(5));
        let good = std::fs::read_to_string(&path).unwrap();
        let bad_json = good.replacen("\"id\":\"C2\"", "\"id\":C2", 1);
        let bad_set = good.replacen("\"fault_set\":1", "\"fault_set\":7", 1);
        let cut = good[..good.len() / 2].to_string();
        for text in [bad_json, bad_set, cut] {
            std::fs::write(&path, &text).unwrap();
            let want = serde_json::from_str::<Results>(&text).unwrap_err();
            match ResultsStream::open(&path) {
                Err(OpenError::Invalid(e)) => {
                    assert_eq!((e.line(), e.column()), (want.line(), want.column()));
                    assert_eq!(e.to_string(), want.to_string());
                }
                other => panic!("expected the parser's error, got {other:?}"),
            }
        }
    }

    /// A file changed after it was opened ends the pass and is reported, never read as
    /// fewer cases silently.
    #[test]
    fn a_file_cut_after_opening_fails_the_pass() {
        let d = dir("cut");
        let path = write(&d, &results(5));
        let s = ResultsStream::open(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let third = text.match_indices('\n').nth(3).unwrap().0;
        std::fs::write(&path, &text[..=third]).unwrap();
        assert_eq!(s.cases().count(), 2);
        let e = s.check().unwrap_err().to_string();
        assert!(e.contains("case 3 of 5"), "{e}");
    }
}
