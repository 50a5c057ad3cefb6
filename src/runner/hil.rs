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

use super::sil::{
    SilExecutor, assess_context, case_indices, result_shell, summary_line, with_assessment,
    with_error,
};
use super::{CaseExecutor, Verdict};
use crate::assess::case::{AssessContext, assess};
use crate::assess::outcome::FlightOutcome;
use crate::assess::plots::{PlotPolicy, ReportSink};
use crate::campaign::{Autopilot, Campaign, Rig, Transport};
use crate::case::{Case, Mode};
use crate::flight::remote::{RemoteConfig, RemotePilot};
use crate::flight::{self, FlightError, FlightOptions};
use crate::hil::link::{LinkOptions, LinkSpec};
use crate::hil::sim_plant::origin_of;
use crate::hil::sim_side::Pacing;
use crate::results::CaseResult;
use crate::trace::TraceSink;
use std::collections::HashMap;
use std::net::{SocketAddr, TcpListener, ToSocketAddrs};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Attempts per case: the first flight and up to two retries.
pub const DEFAULT_MAX_ATTEMPTS: usize = 3;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Does `rig` support every fault kind of `case`? An empty `supports` list means every
/// simulator-side kind. Returns the first kind it does not support.
pub fn unsupported_kind<'c>(rig: &Rig, case: &'c Case) -> Option<&'c str> {
    if rig.supports.is_empty() {
        return None;
    }
    case.faults
        .iter()
        .flat_map(|f| f.effects.iter().map(|k| k.name()))
        .find(|k| !rig.supports.iter().any(|s| s == k))
}

/// Rigs a case may fly on: the pinned one, or every rig supporting its fault kinds.
pub fn compatible_rigs(rigs: &[Rig], case: &Case) -> Vec<usize> {
    rigs.iter()
        .enumerate()
        .filter(|(_, r)| case.rig.as_deref().is_none_or(|p| p == r.name))
        .filter(|(_, r)| unsupported_kind(r, case).is_none())
        .map(|(i, _)| i)
        .collect()
}

/// The rigs and which of them are flying (Mutex + Condvar check-out/return).
pub struct RigPool {
    rigs: Vec<Rig>,
    busy: Mutex<Vec<bool>>,
    freed: Condvar,
    /// Each TCP rig's listening socket: bound at its first attempt and kept for the run, so
    /// the port never changes hands between cases (an autopilot connecting between cases
    /// waits in the backlog) and `address: "127.0.0.1:0"` takes one system-chosen port.
    listeners: Vec<Mutex<Option<TcpListener>>>,
}

/// A rig checked out of the pool; returned when dropped.
pub struct RigLease<'p> {
    pool: &'p RigPool,
    pub index: usize,
}

impl RigLease<'_> {
    pub fn rig(&self) -> &Rig {
        &self.pool.rigs[self.index]
    }

    /// The rig's listening socket (TCP rigs), bound now if this is its first attempt. When
    /// the campaign's port is 0 the bound address is announced on standard error, as
    /// `rig NAME: listening on HOST:PORT`, for whoever starts the autopilot.
    pub fn listener(&self) -> Result<MutexGuard<'_, Option<TcpListener>>, String> {
        let mut slot = lock(&self.pool.listeners[self.index]);
        let rig = self.rig();
        if slot.is_none()
            && let LinkSpec::TcpListen { addr } = link_spec(rig)?
        {
            let l = TcpListener::bind(addr)
                .map_err(|e| format!("connect tcp-listen:{addr}: listen: {e}"))?;
            if addr.port() == 0 {
                let bound = l
                    .local_addr()
                    .map_err(|e| format!("listen on {addr}: {e}"))?;
                eprintln!("rig {}: listening on {bound}", rig.name);
            }
            *slot = Some(l);
        }
        Ok(slot)
    }
}

impl Drop for RigLease<'_> {
    fn drop(&mut self) {
        lock(&self.pool.busy)[self.index] = false;
        self.pool.freed.notify_all();
    }
}

impl RigPool {
    pub fn new(rigs: Vec<Rig>) -> RigPool {
        let n = rigs.len();
        RigPool {
            rigs,
            busy: Mutex::new(vec![false; n]),
            freed: Condvar::new(),
            listeners: (0..n).map(|_| Mutex::new(None)).collect(),
        }
    }

    pub fn rigs(&self) -> &[Rig] {
        &self.rigs
    }

    /// Wait for a free rig among `candidates` (in order of preference) and check it out.
    /// `None` if `candidates` is empty.
    pub fn checkout(&self, candidates: &[usize]) -> Option<RigLease<'_>> {
        let candidates: Vec<usize> = candidates
            .iter()
            .copied()
            .filter(|&i| i < self.rigs.len())
            .collect();
        if candidates.is_empty() {
            return None;
        }
        let mut busy = lock(&self.busy);
        loop {
            if let Some(&i) = candidates.iter().find(|&&i| !busy[i]) {
                busy[i] = true;
                return Some(RigLease {
                    pool: self,
                    index: i,
                });
            }
            busy = self.freed.wait(busy).unwrap_or_else(|p| p.into_inner());
        }
    }
}

/// How rflysat reaches a rig: TCP rigs are PX4 SITL-style (rflysat listens on the address
/// and the autopilot connects), UDP binds the address, serial opens the device.
pub fn link_spec(rig: &Rig) -> Result<LinkSpec, String> {
    let addr = || -> Result<SocketAddr, String> {
        let a = rig
            .address
            .as_deref()
            .ok_or_else(|| format!("rig {} has no address", rig.name))?;
        a.to_socket_addrs()
            .ok()
            .and_then(|mut it| it.next())
            .ok_or_else(|| format!("rig {}: cannot resolve address `{a}`", rig.name))
    };
    Ok(match rig.transport {
        Transport::Tcp => LinkSpec::TcpListen { addr: addr()? },
        Transport::Udp => LinkSpec::Udp {
            bind: addr()?,
            peer: None,
        },
        Transport::Serial => LinkSpec::Serial {
            path: rig
                .path
                .clone()
                .ok_or_else(|| format!("rig {} has no serial path", rig.name))?,
            baud: rig.baud,
        },
    })
}

/// The wall-clock limit of one attempt of `case` on `rig`.
pub fn attempt_timeout(rig: &Rig, case: &Case) -> Duration {
    let s = rig
        .case_timeout_s
        .unwrap_or(rig.connect_timeout_s + 60.0 + 20.0 * case.max_time_s);
    Duration::try_from_secs_f64(s).unwrap_or(Duration::from_secs(3600))
}

/// HIL_SENSOR period for a case: the rate loop's period, at least one physics step and a
/// whole number of them, µs.
pub fn sensor_period_us(case: &Case) -> u64 {
    let dt_us = (1e6 / case.rates.physics_hz).round().max(1.0);
    let want_us = (1e6 / case.rates.rate_loop_hz).round().max(dt_us);
    ((want_us / dt_us).round().max(1.0) * dt_us) as u64
}

/// Fly `case` once on `rig`: build the simulator, open the link, check the rig's health,
/// fly the shared loop against the remote autopilot. A rig failure is
/// [`FlightError::Rig`].
pub fn fly_on_rig(
    case: &Case,
    rig: &Rig,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
) -> Result<FlightOutcome, FlightError> {
    fly_on_rig_via(case, rig, None, opts, sinks)
}

/// [`fly_on_rig`], accepting the autopilot on `listener` when given (a TCP rig's socket,
/// bound by the caller) instead of listening on the rig's address for this flight only.
pub fn fly_on_rig_via(
    case: &Case,
    rig: &Rig,
    listener: Option<&TcpListener>,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
) -> Result<FlightOutcome, FlightError> {
    let started = Instant::now();
    let rig_error = |message: String| FlightError::Rig { t_s: 0.0, message };
    let mut sim = crate::sim::Simulator::new(&case.frame, &case.site, &case.rates, case.seed)
        .map_err(|e| FlightError::InvalidCase {
            case: case.id.clone(),
            message: e.to_string(),
        })?;
    let spec = link_spec(rig).map_err(rig_error)?;
    let connect =
        Duration::try_from_secs_f64(rig.connect_timeout_s).unwrap_or(Duration::from_secs(10));
    let link = LinkOptions {
        connect_timeout: connect,
        read_poll: Duration::from_millis(10),
        ..LinkOptions::default()
    };
    let cfg = RemoteConfig {
        pacing: match rig.transport {
            Transport::Serial => Pacing::RealTime,
            Transport::Tcp | Transport::Udp => Pacing::Lockstep,
        },
        sensor_period_us: sensor_period_us(case),
        heartbeat_timeout: connect.max(Duration::from_secs(3)),
        deadline: Some(started + attempt_timeout(rig, case)),
        autopilot_failures: rig.autopilot == Autopilot::Px4,
        home_alt_msl_m: case.site.alt_m,
        motor_count: sim.motor_count(),
        origin: origin_of(&sim),
        ..RemoteConfig::default()
    };
    let mut pilot = match listener {
        Some(l) => RemotePilot::accept_on(l, &link, cfg),
        None => RemotePilot::connect(&spec, &link, cfg),
    }
    .map_err(rig_error)?;
    flight::fly_with_pilot(case, &mut sim, &mut pilot, opts, sinks)
}

/// Flies HIL cases of one campaign on its rig pool.
pub struct HilExecutor<'a> {
    pub campaign: &'a Campaign,
    index_of: HashMap<String, usize>,
    pool: RigPool,
    pub plots: PlotPolicy,
    pub options: FlightOptions,
    /// Attempts per case (≥ 1): the first flight plus retries after rig errors.
    pub max_attempts: usize,
}

impl<'a> HilExecutor<'a> {
    pub fn new(campaign: &'a Campaign, selected_cases: usize) -> HilExecutor<'a> {
        HilExecutor {
            campaign,
            index_of: case_indices(campaign),
            pool: RigPool::new(campaign.rigs.clone()),
            plots: PlotPolicy::auto(selected_cases),
            options: FlightOptions::default(),
            max_attempts: DEFAULT_MAX_ATTEMPTS,
        }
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
        let index = self.index_of.get(&case.id).copied().unwrap_or(usize::MAX);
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
            let flown = match lease.listener() {
                Ok(l) => fly_on_rig_via(case, &rig, l.as_ref(), &self.options, &mut sink),
                Err(message) => Err(FlightError::Rig { t_s: 0.0, message }),
            };
            drop(lease);
            shell.rig = Some(rig.name.clone());
            match flown {
                Ok(outcome) => {
                    let (plots, events) = sink.into_parts();
                    return match assess(case, &outcome, events, plots, &self.context()) {
                        Ok(a) => with_assessment(shell, a, self.campaign),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::Transport;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn rig(name: &str, supports: &[&str]) -> Rig {
        Rig {
            name: name.into(),
            transport: Transport::Tcp,
            address: Some("127.0.0.1:1".into()),
            path: None,
            baud: 921_600,
            autopilot: Autopilot::Builtin,
            supports: supports.iter().map(|s| s.to_string()).collect(),
            connect_timeout_s: 1.0,
            case_timeout_s: None,
        }
    }

    #[test]
    fn each_rig_flies_one_case_at_a_time() {
        let pool = Arc::new(RigPool::new(vec![rig("a", &[]), rig("b", &[])]));
        let flying = Arc::new(AtomicUsize::new(0));
        let most = Arc::new(AtomicUsize::new(0));
        let threads: Vec<_> = (0..6)
            .map(|_| {
                let (pool, flying, most) = (pool.clone(), flying.clone(), most.clone());
                std::thread::spawn(move || {
                    let lease = pool.checkout(&[0, 1]).expect("a rig");
                    let now = flying.fetch_add(1, Ordering::SeqCst) + 1;
                    most.fetch_max(now, Ordering::SeqCst);
                    std::thread::sleep(Duration::from_millis(20));
                    flying.fetch_sub(1, Ordering::SeqCst);
                    drop(lease);
                })
            })
            .collect();
        for t in threads {
            t.join().expect("worker");
        }
        assert!(most.load(Ordering::SeqCst) <= 2);
        assert!(*lock(&pool.busy) == vec![false, false]);
    }

    #[test]
    fn a_pinned_case_waits_for_its_rig() {
        let pool = RigPool::new(vec![rig("a", &[]), rig("b", &[])]);
        let held = pool.checkout(&[1]).expect("b");
        std::thread::scope(|s| {
            let t = s.spawn(|| pool.checkout(&[1]).map(|l| l.index));
            std::thread::sleep(Duration::from_millis(30));
            assert!(!t.is_finished(), "b is busy: the pinned case must wait");
            drop(held);
            assert_eq!(t.join().expect("waiter"), Some(1));
        });
        assert!(pool.checkout(&[]).is_none());
    }

    #[test]
    fn sensor_period_follows_the_rate_loop_in_whole_physics_steps() {
        let mut c = Case {
            id: "T".into(),
            hash: String::new(),
            mode: Mode::Hil,
            frame: crate::autopilot::mixer::test_frames::f450(),
            faults: vec![],
            sequence: vec![],
            legacy_sequence: None,
            seed: 1,
            rates: crate::case::Rates::default(),
            site: crate::case::Site::default(),
            traces: vec![],
            rig: None,
            max_time_s: 10.0,
        };
        assert_eq!(sensor_period_us(&c), 2000);
        c.rates.rate_loop_hz = 300.0;
        assert_eq!(sensor_period_us(&c), 3000);
        c.rates.physics_hz = 250.0;
        c.rates.rate_loop_hz = 250.0;
        assert_eq!(sensor_period_us(&c), 4000);
        let r = rig("a", &["motor_efficiency"]);
        assert_eq!(unsupported_kind(&r, &c), None);
    }
}
