//! Reporters: everything people act on, regenerated from `results.json` alone.
//!
//! [`write_all`] writes, next to the results:
//!
//! * `junit.xml` ([`junit`]): one testsuite per campaign and frame, one testcase per case;
//! * `fmea.csv`, `fmea.md` ([`fmea`]): one row per component × failure mode tested;
//! * `certification.md` ([`certification`]): a certification-style test report;
//! * `report.html` ([`html`]): all of the above with plots, self-contained.
//!
//! Every output is a pure function of the results (and their bytes, for the report id): no
//! wall clock, no environment, so the same results give byte-identical files.

pub mod certification;
pub mod fmea;
pub mod html;
pub mod junit;
pub mod provenance;
pub mod summary;
pub mod svg;
mod templates;
mod text;

use crate::results::Results;
use crate::results::fmea::Scale;
use crate::results::stream::ResultsStream;
use sha2::{Digest, Sha256};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// File names of the outputs, in the order [`write_all`] returns them.
pub const JUNIT_FILE: &str = "junit.xml";
pub const FMEA_CSV_FILE: &str = "fmea.csv";
pub const FMEA_MD_FILE: &str = "fmea.md";
pub const CERTIFICATION_FILE: &str = "certification.md";
pub const HTML_FILE: &str = "report.html";
pub const RESULTS_FILE: &str = "results.json";

/// How to report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportOptions {
    /// Rating scale of the FMEA tables (the results carry 1–5 ratings; see [`fmea`]).
    pub fmea_scale: Scale,
    /// The run's date, binary and input digests (from `run.json`), for the certification
    /// report; empty = none recorded.
    pub provenance: provenance::Provenance,
    /// The per-case files (`flights/CASE.json`: event logs and plots) of these results, for
    /// the cases shown in full; `None` = only what the records themselves carry.
    pub flights_dir: Option<PathBuf>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            fmea_scale: Scale::Paper,
            provenance: provenance::Provenance::default(),
            flights_dir: None,
        }
    }
}

impl ReportOptions {
    /// The per-case files of results stored in `dir`, if it has them.
    pub fn flights_of(dir: &Path) -> Option<PathBuf> {
        let f = dir.join(crate::results::detail::FLIGHTS_DIR);
        f.is_dir().then_some(f)
    }
}

/// A case's event log and plots: those the record carries, else its per-case file.
pub fn case_detail(
    flights_dir: Option<&Path>,
    c: &crate::results::CaseResult,
) -> Option<crate::results::detail::CaseDetail> {
    let a = c.assessment.as_ref()?;
    if !a.events.is_empty() || a.plots.is_some() {
        return Some(crate::results::detail::CaseDetail {
            id: c.id.clone(),
            events: a.events.clone(),
            plots: a.plots.clone(),
            hold: a.hold.clone(),
            effect_checks: a.effect_checks.clone(),
        });
    }
    crate::results::detail::CaseDetail::read(flights_dir?, &c.id)
}

/// Every output, rendered in memory: (file name, bytes).
pub struct Rendered {
    pub files: Vec<(&'static str, Vec<u8>)>,
}

/// Writes every report for `results` into `out_dir` (created if missing) and returns the
/// paths written. The report id hashes the bytes of `out_dir/results.json` when that file
/// holds these results, else the bytes `rflysat run` would write for them; the provenance
/// comes from `out_dir/run.json`, if there is one.
pub fn write_all(results: &Results, out_dir: &Path) -> io::Result<Vec<PathBuf>> {
    let on_disk = std::fs::read(out_dir.join(RESULTS_FILE))
        .ok()
        .filter(|b| serde_json::from_slice::<Results>(b).is_ok_and(|r| &r == results));
    let bytes = match on_disk {
        Some(b) => b,
        None => results_bytes(results)?,
    };
    let digest = crate::results::WrittenDigest {
        sha256: sha256_hex(&bytes),
        bytes: bytes.len(),
    };
    drop(bytes);
    write_all_digested(&in_memory(results), &digest, out_dir)
}

/// Results in memory as the reporters read them (a copy of the cases).
fn in_memory(results: &Results) -> Arc<ResultsStream> {
    Arc::new(ResultsStream::from(results.clone()))
}

/// [`write_all`] for results whose file was just written, given that file's digest (what
/// [`crate::results::Results::write_to_dir`] returns): neither reads the file back whole nor
/// holds its bytes, so `rflysat run` reports from a pass at a time over its cases.
pub fn write_all_digested(
    results: &Arc<ResultsStream>,
    results_digest: &crate::results::WrittenDigest,
    out_dir: &Path,
) -> io::Result<Vec<PathBuf>> {
    let results_digest = certification::Digest {
        file: RESULTS_FILE.to_string(),
        sha256: results_digest.sha256.clone(),
        bytes: results_digest.bytes,
    };
    let opts = ReportOptions {
        provenance: provenance::Provenance::from_dir(out_dir),
        flights_dir: ReportOptions::flights_of(out_dir),
        ..ReportOptions::default()
    };
    write_digested(results, results_digest, &opts, None, out_dir)
}

/// Writes every report given the exact bytes of the results file (hashed into the report id
/// and the reproducibility bundle).
pub fn write_all_with(
    results: &Results,
    results_json: &[u8],
    out_dir: &Path,
    opts: &ReportOptions,
) -> io::Result<Vec<PathBuf>> {
    write_all_compared(results, results_json, out_dir, opts, None)
}

/// Renders every output in memory, in the order they are written.
pub fn render_all(
    results: &Results,
    results_json: &[u8],
    opts: &ReportOptions,
) -> io::Result<Rendered> {
    render_all_compared(results, results_json, opts, None)
}

/// [`write_all_with`], the HTML report also showing the comparison against a baseline.
pub fn write_all_compared(
    results: &Results,
    results_json: &[u8],
    out_dir: &Path,
    opts: &ReportOptions,
    baseline: Option<html::Baseline<'_>>,
) -> io::Result<Vec<PathBuf>> {
    let digest = certification::Digest::of(RESULTS_FILE, results_json);
    write_digested(&in_memory(results), digest, opts, baseline, out_dir)
}

/// [`write_all_compared`] given the results file's digest instead of its bytes (which the
/// caller need not keep while the reports are written).
pub fn write_all_compared_digested(
    results: &Arc<ResultsStream>,
    results_digest: certification::Digest,
    out_dir: &Path,
    opts: &ReportOptions,
    baseline: Option<html::Baseline<'_>>,
) -> io::Result<Vec<PathBuf>> {
    write_digested(results, results_digest, opts, baseline, out_dir)
}

/// Renders every output straight into its file in `out_dir` (created if missing), one at a
/// time: junit.xml case by case ([`junit::write_with`]), each other file dropped once
/// written, so no two reports are in memory together. Returns the paths.
fn write_digested(
    results: &Arc<ResultsStream>,
    results_digest: certification::Digest,
    opts: &ReportOptions,
    baseline: Option<html::Baseline<'_>>,
    out_dir: &Path,
) -> io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out_dir)?;
    let mut sink = DirSink {
        dir: out_dir,
        paths: Vec::new(),
    };
    render_into(results, results_digest, opts, baseline, &mut sink)?;
    Ok(sink.paths)
}

/// Where [`render_into`] puts each output: `fill` writes its bytes; the sink returns their
/// digest.
trait Sink {
    fn put(
        &mut self,
        name: &'static str,
        fill: &mut dyn FnMut(&mut dyn io::Write) -> io::Result<()>,
    ) -> io::Result<certification::Digest>;

    /// Exchange the places of the last two outputs put (written in one order, listed in the
    /// other).
    fn swap_last_two(&mut self);
}

/// Outputs kept in memory ([`render_all`]).
struct MemorySink(Vec<(&'static str, Vec<u8>)>);

impl Sink for MemorySink {
    fn put(
        &mut self,
        name: &'static str,
        fill: &mut dyn FnMut(&mut dyn io::Write) -> io::Result<()>,
    ) -> io::Result<certification::Digest> {
        let mut bytes = Vec::new();
        fill(&mut bytes)?;
        let d = certification::Digest::of(name, &bytes);
        self.0.push((name, bytes));
        Ok(d)
    }

    fn swap_last_two(&mut self) {
        let n = self.0.len();
        if n >= 2 {
            self.0.swap(n - 2, n - 1);
        }
    }
}

/// Outputs written atomically into a directory, hashed as they pass.
struct DirSink<'a> {
    dir: &'a Path,
    paths: Vec<PathBuf>,
}

impl Sink for DirSink<'_> {
    fn put(
        &mut self,
        name: &'static str,
        fill: &mut dyn FnMut(&mut dyn io::Write) -> io::Result<()>,
    ) -> io::Result<certification::Digest> {
        let path = self.dir.join(name);
        let mut digest = None;
        crate::basics::fs::write_atomic_with(&path, |w| {
            let mut h = Hashing {
                inner: w,
                hasher: Sha256::new(),
                bytes: 0,
            };
            fill(&mut h)?;
            digest = Some(certification::Digest {
                file: name.to_string(),
                sha256: h
                    .hasher
                    .finalize()
                    .iter()
                    .map(|b| format!("{b:02x}"))
                    .collect(),
                bytes: h.bytes,
            });
            Ok(())
        })?;
        self.paths.push(path);
        digest.ok_or_else(|| io::Error::other(format!("{name}: nothing was written")))
    }

    fn swap_last_two(&mut self) {
        let n = self.paths.len();
        if n >= 2 {
            self.paths.swap(n - 2, n - 1);
        }
    }
}

/// A writer that hashes and counts what passes through it.
struct Hashing<'a> {
    inner: &'a mut dyn io::Write,
    hasher: Sha256,
    bytes: usize,
}

impl io::Write for Hashing<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.bytes += n;
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// [`render_all`] with an optional baseline comparison in `report.html`.
pub fn render_all_compared(
    results: &Results,
    results_json: &[u8],
    opts: &ReportOptions,
    baseline: Option<html::Baseline<'_>>,
) -> io::Result<Rendered> {
    let digest = certification::Digest::of(RESULTS_FILE, results_json);
    render_digested(&in_memory(results), digest, opts, baseline)
}

/// [`render_all_compared`] given the results file's digest instead of its bytes.
fn render_digested(
    results: &Arc<ResultsStream>,
    results_digest: certification::Digest,
    opts: &ReportOptions,
    baseline: Option<html::Baseline<'_>>,
) -> io::Result<Rendered> {
    let mut sink = MemorySink(Vec::new());
    render_into(results, results_digest, opts, baseline, &mut sink)?;
    Ok(Rendered { files: sink.0 })
}

/// Renders every output into `sink`, in the order they are written.
fn render_into(
    results: &Arc<ResultsStream>,
    results_digest: certification::Digest,
    opts: &ReportOptions,
    baseline: Option<html::Baseline<'_>>,
    sink: &mut dyn Sink,
) -> io::Result<()> {
    let flights = opts.flights_dir.as_deref();
    let junit = sink.put(JUNIT_FILE, &mut |w| junit::write_with(results, flights, w))?;
    results.check()?;
    let table = fmea::FmeaTable::from_stream(results, opts.fmea_scale);
    let fmea_csv = sink.put(FMEA_CSV_FILE, &mut |w| {
        w.write_all(table.to_csv().as_bytes())
    })?;
    let fmea_md = sink.put(FMEA_MD_FILE, &mut |w| {
        w.write_all(table.to_markdown().as_bytes())
    })?;
    let results_sha256 = results_digest.sha256.clone();
    let digests = vec![results_digest, junit, fmea_csv, fmea_md];
    let mut cert = certification::Certification::build(
        results,
        &results_sha256,
        &table,
        digests,
        &opts.provenance,
    );
    // report.html shows the certification report, so it cannot carry its own digest; the
    // markdown report, rendered after it, does. Each is rendered straight into its file (no
    // copy of either in memory); report.html is written first, and listed last (the order of
    // the outputs).
    let mut baseline = baseline;
    let html = sink.put(HTML_FILE, &mut |w| {
        html::write_compared_with(results, &table, &cert, baseline.take(), flights, w)
            .map_err(io::Error::other)
    })?;
    cert.digests.push(html);
    sink.put(CERTIFICATION_FILE, &mut |w| {
        certification::write_markdown(&cert, w).map_err(io::Error::other)
    })?;
    sink.swap_last_two();
    // A pass that met a file changed since it was read ended early: the reports are wrong.
    results.check()
}

/// The bytes `rflysat run` writes for `results` ([`Results::write_json`]).
pub fn results_bytes(results: &Results) -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    results.write_json(&mut bytes)?;
    Ok(bytes)
}

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
