//! The HIL executor: flies HIL cases on a pool of rigs (PX4 SITL, PX4 HITL boards, emulated
//! autopilots), with the same simulator, mission, fault injection and assessment as SIL.
//!
//! Rig pool: each rig flies one case at a time; several rigs fly in parallel. A case pinned
//! with `rig:` waits for that rig; any other case takes the first free rig whose `supports`
//! covers its fault kinds. A link failure (connect time-out, no heartbeat, peer hangs up,
//! stalls, sends garbage, is too slow, watchdog) ends the attempt as a rig error, never as
//! pass/fail; the attempt is recorded in [`CaseResult::attempts`] and the case is retried —
//! on another compatible rig if there is one — up to [`HilExecutor::max_attempts`] times.
//! A case whose every attempt failed gets the verdict [`Verdict::RigError`].
//!
//! [`CampaignExecutor`] dispatches each case to the SIL or the HIL executor by its mode, so
//! one campaign may mix both.

use super::CaseExecutor;
use super::sil::{
    CaseIndex, SilExecutor, assess_context, flight_ulog_sink, keep_detail, result_shell,
    summary_line, with_assessment, with_error,
};
use crate::assess::case::{AssessContext, assess};
use crate::assess::plots::{PlotPolicy, ReportSink};
use crate::campaign::Campaign;
use crate::case::{Case, Mode};
use crate::flight::{FlightError, FlightOptions};
use crate::hil::px4::Px4Tree;
use crate::hil::px4_instances::{Px4Instance, claim_for_run};
use crate::hil::rig::{
    AttemptEnv, RigPool, compatible_rigs, fly_attempt, px4_instance, starts_px4,
};
use crate::results::{CaseResult, Verdict};
use crate::trace::{Tee, TraceSink};
use std::path::{Path, PathBuf};

/// Attempts per case: the first flight and up to two retries.
pub const DEFAULT_MAX_ATTEMPTS: usize = 3;

/// Flies HIL cases of one campaign on its rig pool.
pub struct HilExecutor<'a> {
    pub campaign: &'a Campaign,
    index_of: CaseIndex<'a>,
    pool: RigPool,
    pub plots: PlotPolicy,
    pub options: FlightOptions,
    /// Attempts per case (≥ 1): the first flight plus retries after rig errors.
    pub max_attempts: usize,
    /// Per rig: the PX4 SITL tree rflysat starts for it (see [`HilExecutor::find_px4`]).
    px4: Vec<Option<Px4Tree>>,
    /// Where attempts keep their files (PX4 console, ULog): `OUT/artifacts/`.
    pub out_dir: Option<PathBuf>,
    /// Where each flown case's own ULog goes (`OUT/flights/`); `None` writes none.
    pub flights_dir: Option<PathBuf>,
    /// The PX4 SITL instances this run starts PX4 as, held for the whole run (see
    /// [`HilExecutor::hold_px4_instances`]).
    instances: Vec<Px4Instance>,
    /// Where each assessed case's event log and plots go (see [`keep_detail`]).
    pub details_dir: Option<PathBuf>,
}

impl<'a> HilExecutor<'a> {
    pub fn new(campaign: &'a Campaign, selected_cases: usize) -> HilExecutor<'a> {
        HilExecutor {
            campaign,
            index_of: CaseIndex::new(campaign),
            pool: RigPool::new(campaign.rigs.clone()),
            plots: PlotPolicy::auto(selected_cases),
            options: FlightOptions::for_campaign(campaign),
            max_attempts: DEFAULT_MAX_ATTEMPTS,
            px4: vec![None; campaign.rigs.len()],
            out_dir: None,
            flights_dir: None,
            instances: Vec::new(),
            details_dir: None,
        }
    }

    /// Hold the PX4 SITL instance of every rig rflysat starts PX4 on (after
    /// [`HilExecutor::find_px4`]): those in `held` (claimed by the caller, e.g. `--twin`),
    /// else claimed from [`crate::hil::px4_instances`], waiting up to `wait` for another
    /// process to free one (`notice` says so), so two runs never start PX4 as one instance.
    pub fn hold_px4_instances(
        &mut self,
        held: Vec<Px4Instance>,
        wait: std::time::Duration,
        notice: &mut dyn FnMut(&str),
    ) -> Result<(), String> {
        let mut held = held;
        for (rig, tree) in self.campaign.rigs.iter().zip(&self.px4) {
            let Some(i) = tree.as_ref().and(px4_instance(rig)) else {
                continue;
            };
            if self.instances.iter().any(|x| x.number() == i) {
                continue;
            }
            let claim = match held.iter().position(|x| x.number() == i) {
                Some(k) => held.swap_remove(k),
                None => claim_for_run(i, wait, notice)
                    .map_err(|e| format!("rig `{}`: {e}", rig.name))?,
            };
            self.instances.push(claim);
        }
        Ok(())
    }

    /// Find the PX4 SITL tree for every rig rflysat starts PX4 on: `cli` (`--px4`), else the
    /// rig's `px4_dir` (relative to the campaign file), else `$RFLYSAT_PX4`. An error (exit
    /// 2) names the rig and says how to point rflysat at a PX4 build.
    pub fn find_px4(&mut self, cli: Option<&Path>) -> Result<(), String> {
        let dir = self
            .campaign
            .source
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        for (i, rig) in self.campaign.rigs.iter().enumerate() {
            if !starts_px4(rig) {
                if rig.px4_dir.is_some() {
                    return Err(format!(
                        "rig `{}`: px4_dir needs a PX4 SITL rig (transport tcp, autopilot px4, address port 4560 + instance, not external)",
                        rig.name
                    ));
                }
                continue;
            }
            self.px4[i] = match Px4Tree::lookup(cli, rig.px4_dir.as_deref(), &dir)
                .map_err(|e| format!("rig `{}`: {e}", rig.name))?
            {
                Some(t) => Some(t),
                None => {
                    return Err(format!(
                        "rig `{}` is a PX4 SITL rig and no PX4 was found: {}",
                        rig.name,
                        crate::hil::px4::HOW_TO_POINT
                    ));
                }
            };
        }
        Ok(())
    }

    pub fn pool(&self) -> &RigPool {
        &self.pool
    }

    fn context(&self) -> AssessContext<'_> {
        assess_context(self.campaign)
    }
}

impl CaseExecutor for HilExecutor<'_> {
    type Record = CaseResult;

    fn execute(&self, case: &Case) -> CaseResult {
        let index = self.index_of.of(&case.id).unwrap_or(usize::MAX);
        let mut shell = result_shell(index, case);
        let compatible = compatible_rigs(self.pool.rigs(), case);
        if compatible.is_empty() {
            let why = match &case.rig {
                Some(p) => format!("rig `{p}` does not exist or does not support its faults"),
                None => "no rig supports its fault kinds".to_string(),
            };
            return with_error(shell, Verdict::Error, format!("case {}: {why}", case.id));
        }
        let mut failed: Vec<usize> = Vec::new();
        let mut last_error = String::new();
        for _ in 0..self.max_attempts.max(1) {
            // Prefer a rig this case has not failed on; fall back to any compatible one.
            let fresh: Vec<usize> = compatible
                .iter()
                .copied()
                .filter(|i| !failed.contains(i))
                .collect();
            let candidates = if fresh.is_empty() {
                &compatible
            } else {
                &fresh
            };
            let Some(lease) = self.pool.checkout(candidates) else {
                break;
            };
            let rig = lease.rig().clone();
            let rig_index = lease.index;
            let mut sink = ReportSink::new(self.plots);
            let listener = match lease.listener() {
                Ok(l) => l,
                Err(message) => {
                    last_error = format!("rig {}: at t=0.0 s: {message}", rig.name);
                    shell.attempts.push(last_error.clone());
                    if !failed.contains(&rig_index) {
                        failed.push(rig_index);
                    }
                    continue;
                }
            };
            let env = AttemptEnv {
                px4: self.px4.get(rig_index).and_then(Option::as_ref),
                out_dir: self.out_dir.as_deref(),
                attempt: shell.attempts.len() + 1,
                listener: listener.as_ref(),
            };
            // Each attempt writes the case's ULog afresh: the last attempt's stays.
            let mut ulog = match flight_ulog_sink(
                self.flights_dir.as_deref(),
                self.campaign,
                case,
                self.options.outcome.recording_hz,
            ) {
                Ok(u) => u,
                Err(e) => return with_error(shell, Verdict::Error, e),
            };
            let mut sinks: Vec<&mut dyn TraceSink> = vec![&mut sink];
            if let Some(u) = ulog.as_mut() {
                sinks.push(u);
            }
            let (flown, rig_run) = fly_attempt(case, &rig, &env, &self.options, &mut Tee { sinks });
            drop(ulog);
            drop(listener);
            drop(lease);
            shell.rig = Some(rig.name.clone());
            shell.rig_run = Some(rig_run);
            match flown {
                Ok(outcome) => {
                    let (plots, events) = sink.into_parts();
                    return match assess(case, &outcome, events, plots, &self.context()) {
                        Ok(mut a) => {
                            match keep_detail(self.details_dir.as_deref(), &case.id, &mut a) {
                                Ok(()) => with_assessment(shell, a, self.campaign),
                                Err(e) => with_error(shell, Verdict::Error, e),
                            }
                        }
                        Err(e) => with_error(shell, Verdict::Error, e),
                    };
                }
                Err(FlightError::Rig { t_s, message }) => {
                    last_error = format!("rig {}: at t={t_s:.1} s: {message}", rig.name);
                    shell.attempts.push(last_error.clone());
                    if !failed.contains(&rig_index) {
                        failed.push(rig_index);
                    }
                }
                Err(e) => return with_error(shell, Verdict::Error, format!("flight: {e}")),
            }
        }
        let n = shell.attempts.len();
        with_error(
            shell,
            Verdict::RigError,
            format!("rig error after {n} attempt(s); last: {last_error}"),
        )
    }

    fn verdict(&self, r: &CaseResult) -> Verdict {
        r.verdict
    }

    fn summary(&self, r: &CaseResult) -> String {
        let mut s = summary_line(r);
        if let Some(rig) = &r.rig {
            s.push_str(&format!("  [rig {rig}"));
            if !r.attempts.is_empty() && r.verdict != Verdict::RigError {
                s.push_str(&format!(", {} failed attempt(s)", r.attempts.len()));
            }
            s.push(']');
        }
        s
    }
}

/// Runs each case by its mode: SIL in-process, HIL on the rig pool.
pub struct CampaignExecutor<'a> {
    pub sil: SilExecutor<'a>,
    pub hil: HilExecutor<'a>,
}

impl CaseExecutor for CampaignExecutor<'_> {
    type Record = CaseResult;

    fn execute(&self, case: &Case) -> CaseResult {
        match case.mode {
            Mode::Sil => self.sil.execute(case),
            Mode::Hil => self.hil.execute(case),
        }
    }

    fn verdict(&self, r: &CaseResult) -> Verdict {
        r.verdict
    }

    fn summary(&self, r: &CaseResult) -> String {
        match r.mode {
            Mode::Sil => self.sil.summary(r),
            Mode::Hil => self.hil.summary(r),
        }
    }
}
