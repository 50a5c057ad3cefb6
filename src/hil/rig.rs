//! Rigs: the pool of autopilots a HIL campaign flies on (each flies one case at a time; a case
//! pinned with `rig:` waits for that rig, any other takes the first free rig whose `supports`
//! covers its fault kinds), how a rig is reached, and one attempt of a case on a rig against
//! the remote autopilot (starting PX4 SITL first when rflysat runs it).

use super::connection;
use super::link::{LinkOptions, LinkSpec};
use super::params::{FAILURE_INJECTION_PARAM, ParamSetter};
use super::px4::{Px4Process, Px4Tree};
use super::remote::{RemoteConfig, RemotePilot};
use super::sim_plant::origin_of;
use super::sim_side::Pacing;
use crate::basics::ids::sanitize;
use crate::campaign::{Autopilot, Rig, Transport};
use crate::case::Case;
use crate::flight::outcome::FlightOutcome;
use crate::flight::{self, FlightError, FlightOptions};
use crate::results::RigRun;
use crate::trace::TraceSink;
use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpListener, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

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

pub use crate::campaign::px4_sitl::{PX4_GCS_BASE_PORT, PX4_MAX_INSTANCES};

/// The PX4 SITL instance a TCP rig's address belongs to (port 4560 + i, i below
/// [`PX4_MAX_INSTANCES`]), if any.
pub fn px4_instance(rig: &Rig) -> Option<u16> {
    if rig.transport != Transport::Tcp || rig.autopilot != Autopilot::Px4 {
        return None;
    }
    let port: u16 = rig.address.as_deref()?.rsplit_once(':')?.1.parse().ok()?;
    match crate::campaign::px4_sitl::sitl_port(port) {
        crate::campaign::px4_sitl::SitlPort::Instance(i) => Some(i),
        _ => None,
    }
}

/// Where commands and telemetry go when they do not share the simulator link: the rig's
/// `command_address`, else PX4 SITL's ground-station port for a PX4 SITL rig; `None`: one
/// link carries everything (serial HITL, emulated rigs).
pub fn command_link_spec(rig: &Rig) -> Result<Option<LinkSpec>, String> {
    let peer = match (&rig.command_address, px4_instance(rig)) {
        (Some(a), _) => a
            .to_socket_addrs()
            .ok()
            .and_then(|mut it| it.next())
            .ok_or_else(|| format!("rig {}: cannot resolve command_address `{a}`", rig.name))?,
        (None, Some(i)) => SocketAddr::from(([127, 0, 0, 1], PX4_GCS_BASE_PORT + i)),
        (None, None) => return Ok(None),
    };
    // Bind an ephemeral port on the peer's side of the network: PX4 answers whoever wrote
    // to it last, so nothing needs to be agreed beforehand.
    let bind = if peer.ip().is_loopback() {
        SocketAddr::from(([127, 0, 0, 1], 0))
    } else {
        SocketAddr::from(([0, 0, 0, 0], 0))
    };
    Ok(Some(LinkSpec::Udp {
        bind,
        peer: Some(peer),
    }))
}

/// PX4's HIL_SENSOR rate for simulators (IMU_INTEG_RATE), Hz.
pub const PX4_SENSOR_RATE_HZ: f64 = 250.0;

/// Lockstep wait for PX4's reply to one HIL_SENSOR before the step goes on without it: long
/// enough for a loaded 2-core machine (a 200 ms wait missed a reply there), well inside the
/// 5 s watchdog that fails the attempt when PX4 stops answering.
pub const PX4_STEP_TIMEOUT: Duration = Duration::from_secs(1);

/// HIL_SENSOR period of `case` on `rig`, µs: the rig's `sensor_rate_hz`, else for PX4 250 Hz
/// or the case's rate loop if that is slower, else the case's rate loop — in whole physics
/// steps. The plant samples its IMU at the rate loop's rate; PX4 answers (in lockstep) only
/// a HIL_SENSOR that carries a gyro sample, so a sensor rate above the IMU's would send
/// frames without one, each waited on for the step time-out (a 125 Hz IMU at 250 Hz flew
/// 25 s of a case in 11 minutes, docs/sensor-faults.md).
pub fn rig_sensor_period_us(rig: &Rig, case: &Case) -> u64 {
    let rate = rig.sensor_rate_hz.or(match rig.autopilot {
        Autopilot::Px4 => Some(PX4_SENSOR_RATE_HZ.min(case.rates.rate_loop_hz)),
        Autopilot::Builtin => None,
    });
    match rate {
        None => sensor_period_us(case),
        Some(hz) => case.rates.period_us(hz),
    }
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
    case.rates.period_us(case.rates.rate_loop_hz)
}

/// Fly `case` once on `rig`, an autopilot started outside rflysat: build the simulator,
/// open the link, check the rig's health, fly the shared loop against the remote autopilot.
/// A rig failure is [`FlightError::Rig`].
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
    let env = AttemptEnv {
        listener,
        ..AttemptEnv::default()
    };
    fly_attempt(case, rig, &env, opts, sinks).0
}

/// What an attempt needs beyond the case and the rig.
#[derive(Debug, Clone, Copy, Default)]
pub struct AttemptEnv<'a> {
    /// The PX4 SITL tree to start for this attempt (`None`: the autopilot is external).
    pub px4: Option<&'a Px4Tree>,
    /// The run's output directory: PX4's console and ULog go to `OUT/artifacts/CASE/`
    /// (`…/attempt-N/` for a retry). Without one they are not kept.
    pub out_dir: Option<&'a Path>,
    /// 1-based attempt number.
    pub attempt: usize,
    /// The rig's listening socket, bound by the caller and kept between attempts (TCP rigs);
    /// without one the rig's address is listened on for this attempt only.
    pub listener: Option<&'a TcpListener>,
}

fn rig_err(message: String) -> FlightError {
    FlightError::Rig { t_s: 0.0, message }
}

/// Fly `case` once on `rig`, starting PX4 first when `env.px4` names a tree: a fresh working
/// directory, PX4 as SITL instance i of the rig's port 4560 + i, stopped and reaped at the
/// end whatever happened, its console and ULog kept. A PX4 that exits, hangs or never
/// connects is a rig failure. Returns the flight and the attempt's record.
pub fn fly_attempt(
    case: &Case,
    rig: &Rig,
    env: &AttemptEnv<'_>,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
) -> (Result<FlightOutcome, FlightError>, RigRun) {
    let started = Instant::now();
    let mut run = RigRun::default();
    let mut px4: Option<Px4Process> = None;
    let mut result = fly_attempt_inner(case, rig, env, opts, sinks, started, &mut px4, &mut run);
    run.wall_s = started.elapsed().as_secs_f64();
    if let Some(mut p) = px4 {
        let exited = p.exited();
        run.px4_cpu_s = p.stop();
        if let (Some(st), Err(FlightError::Rig { message, .. })) = (exited, &mut result) {
            message.push_str(&format!(
                "; PX4 exited ({st}); its console ends: {}",
                p.console_tail(400).trim()
            ));
        }
        // A parameter PX4 would not take: quote what its console said about it.
        if let (Some(name), Err(FlightError::InvalidCase { message, .. })) =
            (&run.param_failed, &mut result)
        {
            let said = p.console_lines_about(name);
            if !said.is_empty() {
                message.push_str(&format!("; PX4's console: {}", said.join(" / ")));
            }
        }
        run.artifacts = keep_px4_files(&p, case, env);
        let _ = std::fs::remove_dir_all(p.workdir());
    }
    (result, run)
}

/// Move PX4's console and ULogs from its working directory into `OUT/artifacts/CASE/`;
/// returns their paths relative to OUT.
fn keep_px4_files(p: &Px4Process, case: &Case, env: &AttemptEnv<'_>) -> Vec<String> {
    let Some(out) = env.out_dir else {
        return Vec::new();
    };
    let mut rel = PathBuf::from("artifacts").join(sanitize(&case.id));
    if env.attempt > 1 {
        rel.push(format!("attempt-{}", env.attempt));
    }
    if std::fs::create_dir_all(out.join(&rel)).is_err() {
        return Vec::new();
    }
    let mut kept = Vec::new();
    let mut files = vec![(
        p.console_path().to_path_buf(),
        "px4-console.txt".to_string(),
    )];
    for u in p.ulogs() {
        let name = u
            .file_name()
            .map(|n| format!("px4-{}", n.to_string_lossy()))
            .unwrap_or_else(|| "px4.ulg".into());
        files.push((u, name));
    }
    for (from, name) in files {
        let to = rel.join(&name);
        if super::px4::move_file(&from, &out.join(&to)).is_ok() {
            kept.push(to.to_string_lossy().into_owned());
        }
    }
    kept
}

/// A fresh working directory for PX4 (under OUT when there is one, else the system's
/// temporary directory), named after the case, instance and attempt.
fn px4_workdir(env: &AttemptEnv<'_>, case: &Case, instance: u16) -> PathBuf {
    let name = format!(
        "{}-i{instance}-a{}-{}",
        sanitize(&case.id),
        env.attempt,
        std::process::id()
    );
    let base = match env.out_dir {
        Some(o) => o.join("artifacts").join(".px4-work"),
        None => std::env::temp_dir().join("rflysat-px4"),
    };
    base.join(name)
}

#[allow(clippy::too_many_arguments)]
fn fly_attempt_inner(
    case: &Case,
    rig: &Rig,
    env: &AttemptEnv<'_>,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
    started: Instant,
    px4: &mut Option<Px4Process>,
    run: &mut RigRun,
) -> Result<FlightOutcome, FlightError> {
    let mut sim = crate::sim::Simulator::new(&case.frame, &case.site, &case.rates, case.seed)
        .map_err(|e| FlightError::InvalidCase {
            case: case.id.clone(),
            message: e.to_string(),
        })?;
    let params = case_params(case, rig)?;
    let spec = link_spec(rig).map_err(rig_err)?;
    let command = command_link_spec(rig).map_err(rig_err)?;
    let connect =
        Duration::try_from_secs_f64(rig.connect_timeout_s).unwrap_or(Duration::from_secs(10));
    let link = LinkOptions {
        connect_timeout: connect,
        read_poll: Duration::from_millis(10),
        ..LinkOptions::default()
    };
    let launched = env.px4.is_some();
    let cfg = RemoteConfig {
        pacing: match rig.transport {
            Transport::Serial => Pacing::RealTime,
            Transport::Tcp | Transport::Udp => Pacing::Lockstep,
        },
        sensor_period_us: rig_sensor_period_us(rig, case),
        heartbeat_timeout: connect.max(Duration::from_secs(3)),
        deadline: Some(started + attempt_timeout(rig, case)),
        autopilot_failures: rig.autopilot == Autopilot::Px4,
        home_alt_msl_m: case.site.alt_m,
        motor_count: sim.motor_count(),
        origin: origin_of(&sim),
        // PX4 may take a while for one step on a loaded machine: the watchdog is generous.
        reply_timeout: if launched || rig.autopilot == Autopilot::Px4 {
            Duration::from_secs(5)
        } else {
            RemoteConfig::default().reply_timeout
        },
        // PX4 answers every HIL_SENSOR (one per IMU sample, `rig_sensor_period_us`), so a late
        // reply is a loaded machine, not a frame PX4 skips: wait for it rather than step on
        // without it (a step taken without PX4's outputs makes the flight depend on the load).
        step_timeout: if rig.autopilot == Autopilot::Px4 {
            PX4_STEP_TIMEOUT
        } else {
            RemoteConfig::default().step_timeout
        },
        ..RemoteConfig::default()
    };
    let (sim_port, shared_port) = match (env.px4, env.listener) {
        (None, Some(l)) => {
            let mut pilot =
                RemotePilot::accept_on(l, command.as_ref(), &link, cfg).map_err(rig_err)?;
            pilot.set_params(ParamSetter::new(&params));
            return fly_recorded(case, &mut sim, &mut pilot, opts, sinks, run);
        }
        (None, None) => {
            connection::open(&spec, &link).map_err(|e| rig_err(format!("connect {spec}: {e}")))?
        }
        (Some(tree), bound) => {
            let LinkSpec::TcpListen { addr } = spec else {
                return Err(rig_err(format!(
                    "rig {}: rflysat starts PX4 SITL only on tcp rigs",
                    rig.name
                )));
            };
            let instance = px4_instance(rig).ok_or_else(|| {
                rig_err(format!(
                    "rig {}: PX4 SITL instance i connects to port 4560 + i (i < {PX4_MAX_INSTANCES}); `{}` is not such a port",
                    rig.name,
                    rig.address.as_deref().unwrap_or("")
                ))
            })?;
            // Listen before PX4 starts (bound once, never re-picked), then accept it.
            let own;
            let listener = match bound {
                Some(l) => l,
                None => {
                    own = TcpListener::bind(addr)
                        .map_err(|e| rig_err(format!("listen on {addr} for PX4: {e}")))?;
                    &own
                }
            };
            let wd = px4_workdir(env, case, instance);
            let _ = std::fs::remove_dir_all(&wd);
            let p = px4.insert(tree.start(&wd, instance).map_err(rig_err)?);
            let stream = accept_px4(listener, p, connect)?;
            run.px4_startup_s = Some(p.started.elapsed().as_secs_f64());
            let (r, w, c) = super::link::from_tcp(stream, &link)
                .map_err(|e| rig_err(format!("PX4's connection: {e}")))?;
            connection::start(r, w, c)
        }
    };
    let mut pilot =
        RemotePilot::start(sim_port, shared_port, command.as_ref(), &link, cfg).map_err(rig_err)?;
    pilot.set_params(ParamSetter::new(&params));
    fly_recorded(case, &mut sim, &mut pilot, opts, sinks, run)
}

/// The autopilot parameters `case` sets on `rig`: the rig's `params`, the case's over them,
/// and `SYS_FAILURE_EN = 1` on a PX4 rig when a fault of the case goes to PX4's failure
/// injection ([`super::remote::px4_failure_applies`]) and neither names it. A non-PX4 rig with parameters is a case error.
pub fn case_params(case: &Case, rig: &Rig) -> Result<BTreeMap<String, f64>, FlightError> {
    let mut p = rig.params.clone();
    p.extend(case.params.iter().map(|(k, v)| (k.clone(), *v)));
    if rig.autopilot == Autopilot::Px4 {
        if case.faults.iter().any(super::remote::px4_failure_applies) {
            p.entry(FAILURE_INJECTION_PARAM.to_string()).or_insert(1.0);
        }
    } else if !p.is_empty() {
        return Err(FlightError::InvalidCase {
            case: case.id.clone(),
            message: format!(
                "rig {} has `autopilot: {:?}`: autopilot parameters ({}) need a PX4 rig",
                rig.name,
                rig.autopilot,
                p.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        });
    }
    Ok(p)
}

/// Fly with `pilot` and record what the attempt measured and what the autopilot said; an
/// arm the autopilot refused throughout is a case error quoting its reason.
fn fly_recorded(
    case: &Case,
    sim: &mut crate::sim::Simulator,
    pilot: &mut RemotePilot,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
    run: &mut RigRun,
) -> Result<FlightOutcome, FlightError> {
    let flown = flight::fly_with_pilot(case, sim, pilot, opts, sinks);
    let stats = pilot.driver_stats();
    run.sim_s = stats.sim_time_us as f64 * 1e-6;
    run.preroll_steps = stats.preroll_steps;
    run.missed_replies = stats.missed_replies;
    run.params = pilot.params_confirmed().to_vec();
    pilot.flush_words();
    let words = pilot.words();
    // Also for a case error: the configuration flown is part of the evidence either way.
    if let Some((v, h)) = &words.version {
        run.firmware_version = Some(v.clone());
        run.firmware_git_hash = h.clone();
    }
    if let Some(f) = pilot.param_failure(flown.is_ok()) {
        run.param_failed = Some(f.name.clone());
        return Err(FlightError::InvalidCase {
            case: case.id.clone(),
            message: f.message,
        });
    }
    let words = pilot.words();
    let outcome = flown?;
    if !words.ever_armed
        && let Some(reason) = &words.arm_refusal
        && case
            .sequence
            .iter()
            .any(|s| matches!(s, crate::case::Step::Arm))
    {
        return Err(FlightError::InvalidCase {
            case: case.id.clone(),
            message: format!("the autopilot refused to arm: {reason}"),
        });
    }
    Ok(outcome)
}

/// Accept PX4's connection on `listener` within `timeout`, noticing a PX4 that exits first.
fn accept_px4(
    listener: &TcpListener,
    p: &mut Px4Process,
    timeout: Duration,
) -> Result<std::net::TcpStream, FlightError> {
    let deadline = Instant::now() + timeout;
    loop {
        let slice =
            Duration::from_millis(100).min(deadline.saturating_duration_since(Instant::now()));
        match super::link::accept_within(listener, slice) {
            Ok(s) => return Ok(s),
            Err(super::link::LinkError::Timeout { .. }) => {}
            Err(e) => return Err(rig_err(format!("accept PX4's connection: {e}"))),
        }
        if let Some(st) = p.exited() {
            return Err(rig_err(format!(
                "PX4 exited ({st}) before connecting; its console ends: {}",
                p.console_tail(400).trim()
            )));
        }
        if Instant::now() >= deadline {
            return Err(rig_err(format!(
                "PX4 did not connect within {:.0} s (started, but no connection to the simulator port)",
                timeout.as_secs_f64()
            )));
        }
    }
}

/// Is `rig` a PX4 SITL rig rflysat starts PX4 for (tcp, PX4, port 4560 + i, not external)?
pub fn starts_px4(rig: &Rig) -> bool {
    !rig.external && px4_instance(rig).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Mode;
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
            sensor_rate_hz: None,
            command_address: None,
            px4_dir: None,
            external: false,
            params: Default::default(),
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
        let mut c = Case::builder("T", crate::autopilot::mixer::test_frames::f450())
            .mode(Mode::Hil)
            .max_time_s(10.0)
            .build();
        assert_eq!(sensor_period_us(&c), 2000);
        c.rates.rate_loop_hz = 300.0;
        assert_eq!(sensor_period_us(&c), 3000);
        c.rates.physics_hz = 250.0;
        c.rates.rate_loop_hz = 250.0;
        assert_eq!(sensor_period_us(&c), 4000);
        let r = rig("a", &["motor_efficiency"]);
        assert_eq!(unsupported_kind(&r, &c), None);
    }

    #[test]
    fn px4_gets_one_hil_sensor_per_imu_sample_below_250_hz() {
        let mut c = Case::builder("T", crate::autopilot::mixer::test_frames::f450())
            .mode(Mode::Hil)
            .max_time_s(10.0)
            .build();
        let mut r = rig("px4", &[]);
        r.autopilot = Autopilot::Px4;
        // 500 Hz IMU: PX4's 250 Hz simulator rate.
        assert_eq!(rig_sensor_period_us(&r, &c), 4000);
        // The HITL rig's 66.7 Hz: one HIL_SENSOR per 15 ms IMU sample, not one in four.
        c.rates.rate_loop_hz = 66.7;
        c.rates.attitude_loop_hz = 66.7;
        assert_eq!(rig_sensor_period_us(&r, &c), 15_000);
        c.rates.rate_loop_hz = 125.0;
        assert_eq!(rig_sensor_period_us(&r, &c), 8000);
        // The rig's own rate still wins.
        r.sensor_rate_hz = Some(250.0);
        assert_eq!(rig_sensor_period_us(&r, &c), 4000);
    }
}
