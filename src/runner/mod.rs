//! The runner: flies the selected cases of a campaign in parallel, journals each finished
//! case durably, and emits [`RunEvent`]s for its consumers.
//!
//! The runner knows nothing about flying or assessing: a [`CaseExecutor`] turns a case into a
//! record (SIL flight + assessment, or a HIL rig run). Records are handed on in plan order
//! ([`run_each`]: a reorder buffer holds the few that finish before an earlier case), so the
//! results do not depend on the number of jobs or the order in which workers finish, and the
//! runner itself keeps no record once it is handed on.

pub mod event;
pub mod filter;
pub mod hil;
pub mod journal;
pub mod progress;
pub mod shard;
pub mod sil;

pub use event::{Counts, EventSink, RunEvent, Tee};
pub use filter::{Filter, FilterError};
pub use shard::{Shard, shard_of};

use crate::case::Case;
use crate::results::Verdict;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Turns one case into a record. Implementations never fail as a whole: a case that cannot
/// be flown becomes a record whose verdict is [`Verdict::Error`] or [`Verdict::RigError`].
pub trait CaseExecutor: Sync {
    type Record: Serialize + DeserializeOwned + Send;

    /// Fly and assess one case.
    fn execute(&self, case: &Case) -> Self::Record;

    /// The record's verdict against the gates.
    fn verdict(&self, record: &Self::Record) -> Verdict;

    /// One line for progress output (e.g. `no fall, score 0.93 slight`).
    fn summary(&self, record: &Self::Record) -> String;
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Reuse the journal of an interrupted run in the output directory.
    pub resume: bool,
    /// Stop scheduling new cases after the first case that does not pass.
    pub fail_fast: bool,
}

/// What a run produced, in plan order.
pub struct RunOutput<R> {
    /// One entry per planned case; `None` for cases not run (`--fail-fast`).
    pub records: Vec<Option<R>>,
    /// Wall time per case flown in this run (`None` for reused or not-run cases).
    pub wall: Vec<Option<Duration>>,
    /// Whether the record came from the journal.
    pub reused: Vec<bool>,
    pub counts: Counts,
    pub total_wall: Duration,
}

/// What [`run_each`] returns beside the records it handed on: per case (plan order) its wall
/// time and whether it came from the journal, the counts and the run's wall time.
pub struct RunStats {
    pub wall: Vec<Option<Duration>>,
    pub reused: Vec<bool>,
    pub counts: Counts,
    pub total_wall: Duration,
}

enum Msg<R> {
    Started(usize),
    Finished(usize, R, Duration),
    Skipped(usize),
}

/// Run `cases` (already filtered) with `exec`, journalling into `out_dir` (which must exist),
/// and return every record in plan order.
pub fn run<E: CaseExecutor>(
    campaign_id: &str,
    cases: &[Case],
    out_dir: &Path,
    opts: &RunOptions,
    exec: &E,
    sink: &mut dyn EventSink,
) -> std::io::Result<RunOutput<E::Record>> {
    let mut records = Vec::with_capacity(cases.len());
    let stats = run_each(
        campaign_id,
        cases,
        out_dir,
        opts,
        exec,
        sink,
        &mut |_, r| records.push(r),
    )?;
    Ok(RunOutput {
        records,
        wall: stats.wall,
        reused: stats.reused,
        counts: stats.counts,
        total_wall: stats.total_wall,
    })
}

/// Cases finished (or known not to run) out of plan order, until every case before them is.
struct Reorder<R> {
    next: usize,
    held: std::collections::BTreeMap<usize, Option<R>>,
}

impl<R> Reorder<R> {
    /// Case `i` is done (`None`: not run); hands on every case now due, in plan order.
    fn done(&mut self, i: usize, r: Option<R>, consume: &mut dyn FnMut(usize, Option<R>)) {
        self.held.insert(i, r);
        while let Some(r) = self.held.remove(&self.next) {
            consume(self.next, r);
            self.next += 1;
        }
    }
}

/// [`run`], handing each case's record to `consume` in plan order (its index, `None` for a
/// case not run) as soon as it and every case before it are done; only the records that
/// finished ahead of an earlier case are held meanwhile (the workers take the cases in plan
/// order, so only those that overtook a slower one, plus the journal's records on `--resume`).
pub fn run_each<E: CaseExecutor>(
    campaign_id: &str,
    cases: &[Case],
    out_dir: &Path,
    opts: &RunOptions,
    exec: &E,
    sink: &mut dyn EventSink,
    consume: &mut dyn FnMut(usize, Option<E::Record>),
) -> std::io::Result<RunStats> {
    let t0 = Instant::now();
    let n = cases.len();
    // The journal's records to reuse, by plan index.
    let mut records: std::collections::BTreeMap<usize, E::Record> = Default::default();
    let mut wall = vec![None; n];
    let mut reused = vec![false; n];

    let mut journal = None;
    if opts.resume
        && let Some(mut rec) = journal::read::<E::Record>(out_dir, campaign_id)?
    {
        for (i, c) in cases.iter().enumerate() {
            // A rig error is no evidence: resuming retries it.
            if let Some(r) = rec.entries.remove(&(c.id.clone(), c.hash.clone()))
                && exec.verdict(&r) != Verdict::RigError
            {
                records.insert(i, r);
                reused[i] = true;
            }
        }
        journal = Some(journal::Journal::reopen(out_dir, rec.valid_len)?);
    }
    let mut journal = match journal {
        Some(j) => j,
        None => journal::Journal::create(out_dir, campaign_id)?,
    };

    let n_reused = reused.iter().filter(|r| **r).count();
    let jobs = opts.jobs.max(1);
    sink.event(&RunEvent::Started {
        campaign: campaign_id,
        total: n,
        reused: n_reused,
        jobs,
    });
    let mut counts = Counts::default();
    for (&i, r) in &records {
        let v = exec.verdict(r);
        counts.add(v);
        sink.event(&RunEvent::CaseReused {
            index: i,
            id: &cases[i].id,
            verdict: v,
        });
    }

    let pending: Vec<usize> = (0..n).filter(|i| !reused[*i]).collect();
    let mut order = Reorder {
        next: 0,
        held: Default::default(),
    };
    for (i, r) in records {
        order.done(i, Some(r), consume);
    }
    let cancel = AtomicBool::new(opts.fail_fast && counts.done() > counts.pass);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("rflysat-worker-{i}"))
        .build()
        .map_err(std::io::Error::other)?;
    let (tx, rx) = mpsc::channel::<Msg<E::Record>>();
    let mut io_error = None;
    let mut not_run = 0usize;

    std::thread::scope(|ts| {
        let cancel = &cancel;
        let pending = &pending;
        ts.spawn(move || {
            // Every worker takes the next case in plan order, so the cases finish about in
            // that order and the reorder buffer holds only the few that overtook a slower
            // one (rayon's splitting of the list gave one worker its second half: half of
            // every record waited there for the first half).
            let next = std::sync::atomic::AtomicUsize::new(0);
            let next = &next;
            pool.scope(|s| {
                for _ in 0..jobs {
                    let tx = tx.clone();
                    s.spawn(move |_| {
                        loop {
                            let k = next.fetch_add(1, Ordering::SeqCst);
                            let Some(&i) = pending.get(k) else { break };
                            if cancel.load(Ordering::SeqCst) {
                                let _ = tx.send(Msg::Skipped(i));
                                continue;
                            }
                            let _ = tx.send(Msg::Started(i));
                            let t = Instant::now();
                            let r = exec.execute(&cases[i]);
                            // Decide fail-fast on the worker, so no further case starts after
                            // this one.
                            if opts.fail_fast && exec.verdict(&r) != Verdict::Pass {
                                cancel.store(true, Ordering::SeqCst);
                            }
                            let _ = tx.send(Msg::Finished(i, r, t.elapsed()));
                        }
                    });
                }
            });
            drop(tx);
        });

        for msg in rx {
            match msg {
                Msg::Started(i) => sink.event(&RunEvent::CaseStarted {
                    index: i,
                    id: &cases[i].id,
                }),
                Msg::Skipped(i) => {
                    not_run += 1;
                    order.done(i, None, consume);
                }
                Msg::Finished(i, r, dt) => {
                    let v = exec.verdict(&r);
                    if io_error.is_none()
                        && let Err(e) = journal.append(i, &cases[i].id, &cases[i].hash, &r)
                    {
                        io_error = Some(e);
                        cancel.store(true, Ordering::SeqCst);
                    }
                    counts.add(v);
                    let summary = exec.summary(&r);
                    sink.event(&RunEvent::CaseFinished {
                        index: i,
                        id: &cases[i].id,
                        verdict: v,
                        summary: &summary,
                        wall: dt,
                    });
                    wall[i] = Some(dt);
                    order.done(i, Some(r), consume);
                }
            }
        }
    });

    // Every case finished or was skipped, so nothing is held; hand on any gap all the same.
    while order.next < n {
        let i = order.next;
        let r = order.held.remove(&i).flatten();
        consume(i, r);
        order.next += 1;
    }
    if let Some(e) = io_error {
        return Err(std::io::Error::new(
            e.kind(),
            format!("writing the journal {}: {e}", journal.path().display()),
        ));
    }
    counts.not_run = not_run;
    if not_run > 0 {
        sink.event(&RunEvent::Cancelled { not_run });
    }
    let total_wall = t0.elapsed();
    sink.event(&RunEvent::Finished {
        counts,
        wall: total_wall,
    });
    Ok(RunStats {
        wall,
        reused,
        counts,
        total_wall,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Aero, Drag, DragModel, Frame, Layout, MotorModel, RotationalDrag};
    use std::sync::atomic::AtomicUsize;

    fn test_frame() -> Frame {
        Frame {
            name: "test".into(),
            description: None,
            layout: Layout::QuadX,
            mass_kg: 1.0,
            inertia_kg_m2: [0.01, 0.01, 0.02],
            arm_length_m: 0.2,
            rotors: vec![],
            motor: MotorModel::StaticLinearThrust {
                a_t_n: 5.0,
                b_t_n: 0.0,
                a_m_nm: 0.1,
                b_m_nm: 0.0,
                speed_poly_rad_s: None,
                min_throttle: 0.05,
                max_throttle: 1.0,
                time_constant_s: 0.0,
                rotor_inertia_kg_m2: 0.0,
            },
            propeller: None,
            aero: Aero {
                body_drag: Drag {
                    model: DragModel::Linear,
                    cd: [0.1; 3],
                },
                aero_center_below_cg_m: 0.0,
                rotational_drag: RotationalDrag {
                    model: DragModel::Linear,
                    ccm: [0.01; 3],
                },
            },
            battery: None,
        }
    }

    fn cases(n: usize) -> Vec<Case> {
        (0..n)
            .map(|i| {
                Case::builder(format!("C{i:03}"), test_frame())
                    .hash(format!("h{i}"))
                    .seed(i as u64)
                    .max_time_s(1.0)
                    .build()
            })
            .collect()
    }

    /// Fails every case whose seed is divisible by 5; counts executions.
    struct Fake {
        runs: AtomicUsize,
    }

    impl CaseExecutor for Fake {
        type Record = (String, u64);
        fn execute(&self, case: &Case) -> Self::Record {
            self.runs.fetch_add(1, Ordering::SeqCst);
            (case.id.clone(), case.seed * 7)
        }
        fn verdict(&self, r: &Self::Record) -> Verdict {
            if r.1 % 35 == 0 {
                Verdict::Fail
            } else {
                Verdict::Pass
            }
        }
        fn summary(&self, r: &Self::Record) -> String {
            format!("{}", r.1)
        }
    }

    struct Collect(Vec<String>);
    impl EventSink for Collect {
        fn event(&mut self, e: &RunEvent<'_>) {
            self.0.push(format!("{e:?}"));
        }
    }

    fn opts(jobs: usize, resume: bool, fail_fast: bool) -> RunOptions {
        RunOptions {
            jobs,
            resume,
            fail_fast,
        }
    }

    #[test]
    fn records_come_back_in_plan_order_whatever_the_job_count() {
        let cs = cases(40);
        let dir = tempfile::tempdir().unwrap();
        let exec = Fake {
            runs: AtomicUsize::new(0),
        };
        let a = run(
            "K",
            &cs,
            dir.path(),
            &opts(1, false, false),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        let b = run(
            "K",
            &cs,
            dir.path(),
            &opts(4, false, false),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        let ra: Vec<_> = a.records.into_iter().map(Option::unwrap).collect();
        let rb: Vec<_> = b.records.into_iter().map(Option::unwrap).collect();
        assert_eq!(ra, rb);
        assert_eq!(ra[3], ("C003".to_string(), 21));
        assert_eq!(a.counts.fail, 8);
        assert_eq!(a.counts.pass, 32);
    }

    /// The consumer gets every case once, in plan order, with several workers finishing out
    /// of order, and the not-run cases of `--fail-fast` as `None` in their places.
    #[test]
    fn run_each_hands_records_on_in_plan_order() {
        let cs = cases(40);
        let dir = tempfile::tempdir().unwrap();
        let exec = Fake {
            runs: AtomicUsize::new(0),
        };
        let mut seen = Vec::new();
        run_each(
            "K",
            &cs,
            dir.path(),
            &opts(4, false, false),
            &exec,
            &mut Collect(vec![]),
            &mut |i, r| seen.push((i, r)),
        )
        .unwrap();
        assert_eq!(seen.len(), 40);
        for (k, (i, r)) in seen.iter().enumerate() {
            assert_eq!(*i, k);
            assert_eq!(r.as_ref().unwrap().0, format!("C{k:03}"));
        }
        let mut seen = Vec::new();
        let stats = run_each(
            "K",
            &cs,
            dir.path(),
            &opts(1, false, true),
            &exec,
            &mut Collect(vec![]),
            &mut |i, r| seen.push((i, r.is_some())),
        )
        .unwrap();
        assert_eq!(stats.counts.not_run, 39);
        let expected: Vec<(usize, bool)> = (0..40).map(|i| (i, i == 0)).collect();
        assert_eq!(seen, expected);
    }

    #[test]
    fn resume_reflies_only_cases_missing_from_the_journal() {
        let cs = cases(10);
        let dir = tempfile::tempdir().unwrap();
        let exec = Fake {
            runs: AtomicUsize::new(0),
        };
        // A first run "crashes" after 4 cases: simulate by journalling only the first 4.
        run(
            "K",
            &cs[..4],
            dir.path(),
            &opts(2, false, false),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        assert_eq!(exec.runs.load(Ordering::SeqCst), 4);
        let out = run(
            "K",
            &cs,
            dir.path(),
            &opts(2, true, false),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        assert_eq!(
            exec.runs.load(Ordering::SeqCst),
            10,
            "only the 6 unfinished cases fly again"
        );
        assert_eq!(out.reused.iter().filter(|r| **r).count(), 4);
        assert!(out.records.iter().all(Option::is_some));
    }

    #[test]
    fn a_changed_case_is_not_taken_from_the_journal() {
        let mut cs = cases(3);
        let dir = tempfile::tempdir().unwrap();
        let exec = Fake {
            runs: AtomicUsize::new(0),
        };
        run(
            "K",
            &cs,
            dir.path(),
            &opts(1, false, false),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        cs[1].hash = "changed".into();
        let out = run(
            "K",
            &cs,
            dir.path(),
            &opts(1, true, false),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        assert_eq!(out.reused, vec![true, false, true]);
    }

    #[test]
    fn fail_fast_stops_scheduling_after_a_failure() {
        let cs = cases(30);
        let dir = tempfile::tempdir().unwrap();
        let exec = Fake {
            runs: AtomicUsize::new(0),
        };
        let out = run(
            "K",
            &cs,
            dir.path(),
            &opts(1, false, true),
            &exec,
            &mut Collect(vec![]),
        )
        .unwrap();
        // Case 0 (seed 0) fails first with one job: everything after it is not run.
        assert_eq!(out.counts.fail, 1);
        assert_eq!(out.counts.not_run, 29);
        assert!(out.records[1].is_none());
    }
}
