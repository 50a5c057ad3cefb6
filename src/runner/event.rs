//! Run events: what the runner tells its consumers (progress display, journal, reporters).
//!
//! As in cargo-nextest, the runner only emits events; every output is a consumer of them.

use crate::results::Verdict;
use std::time::Duration;

/// One event of a run.
#[derive(Debug, Clone)]
pub enum RunEvent<'a> {
    /// The plan is known: `total` cases selected, of which `reused` come from the journal.
    Started {
        campaign: &'a str,
        total: usize,
        reused: usize,
        jobs: usize,
    },
    /// A case was taken from the journal of an earlier run (`--resume`).
    CaseReused {
        index: usize,
        id: &'a str,
        verdict: Verdict,
    },
    /// A case started on a worker.
    CaseStarted { index: usize, id: &'a str },
    /// A case finished.
    CaseFinished {
        index: usize,
        id: &'a str,
        verdict: Verdict,
        summary: &'a str,
        wall: Duration,
    },
    /// `--fail-fast` stopped scheduling; `not_run` cases were skipped.
    Cancelled { not_run: usize },
    /// The run is over.
    Finished { counts: Counts, wall: Duration },
}

/// Case counts by verdict.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counts {
    pub pass: usize,
    pub fail: usize,
    pub error: usize,
    pub rig_error: usize,
    pub not_run: usize,
}

impl Counts {
    pub fn add(&mut self, v: Verdict) {
        match v {
            Verdict::Pass => self.pass += 1,
            Verdict::Fail => self.fail += 1,
            Verdict::Error => self.error += 1,
            Verdict::RigError => self.rig_error += 1,
        }
    }

    pub fn done(&self) -> usize {
        self.pass + self.fail + self.error + self.rig_error
    }
}

/// A consumer of run events. Called from the runner's single coordinating thread.
pub trait EventSink {
    fn event(&mut self, event: &RunEvent<'_>);
}

/// Fan an event out to several sinks.
pub struct Tee<'s>(pub Vec<&'s mut dyn EventSink>);

impl EventSink for Tee<'_> {
    fn event(&mut self, event: &RunEvent<'_>) {
        for s in self.0.iter_mut() {
            s.event(event);
        }
    }
}
