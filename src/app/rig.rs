//! `rflysat rig …`: the MAVLink HIL rig — benchmark our side of the link against an
//! in-process echo autopilot, probe an autopilot's HEARTBEAT, or emulate a rig with the
//! built-in autopilot.

use super::{Failure, outln};
use crate::hil::emulator::EmulatorConfig;
use crate::hil::link::LinkSpec;
use crate::hil::{LinkError, LinkOptions, bench, connection};
use std::path::PathBuf;
use std::time::Duration;

/// `rig emulate`.
#[derive(Debug, Clone)]
pub struct EmulateRequest {
    /// Where the simulator is (a link spec).
    pub connect: String,
    /// A second link for commands and telemetry (PX4 SITL's ground-station port).
    pub command: Option<String>,
    /// Vehicle, site and loop rates from a case of this campaign.
    pub campaign: Option<PathBuf>,
    /// Case id in `campaign` (default: its first HIL case, else its first case).
    pub case: Option<String>,
    /// Built-in frame when no campaign is given.
    pub frame: String,
    pub timeout_s: f64,
    /// Flights served one after the other.
    pub flights: u32,
    /// A rig failure to act out (`KIND@T_S`).
    pub misbehave: Option<String>,
    /// Act the failure out on flights N, 2N, … only (the others fly healthily).
    pub misbehave_every: u32,
}

/// `rig bench`.
#[derive(Debug, Clone)]
pub struct BenchRequest {
    /// Lockstep periods to run.
    pub steps: u64,
    /// Seconds of real-time pacing (0 skips it).
    pub rt_seconds: f64,
    pub json: bool,
}

fn rig_failure(context: &str, e: &LinkError) -> Failure {
    Failure {
        code: e.exit_code(),
        message: format!("error: {context}{e}"),
    }
}

fn positive_timeout(timeout_s: f64) -> Result<Duration, Failure> {
    if timeout_s.is_finite() && timeout_s > 0.0 {
        Ok(Duration::from_secs_f64(timeout_s))
    } else {
        Err(Failure::invalid(
            "error: --timeout-s must be a positive number of seconds",
        ))
    }
}

fn emulator_config(req: &EmulateRequest) -> Result<EmulatorConfig, String> {
    let Some(path) = &req.campaign else {
        let frame = crate::frame::builtin_frame(&req.frame).ok_or_else(|| {
            format!(
                "unknown built-in frame `{}`; expected one of {}",
                req.frame,
                crate::frame::builtin_frame_names().join(", ")
            )
        })?;
        return Ok(EmulatorConfig::for_vehicle(
            &frame,
            &crate::case::Site::default(),
            &crate::case::Rates::default(),
        ));
    };
    let campaign = crate::campaign::load(path).map_err(|d| {
        d.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    })?;
    let case = match &req.case {
        Some(id) => campaign.cases.iter().find(|c| &c.id == id),
        None => campaign
            .cases
            .iter()
            .find(|c| c.mode == crate::case::Mode::Hil)
            .or(campaign.cases.first()),
    };
    let case = case.ok_or_else(|| {
        format!(
            "{}: no case {}",
            path.display(),
            req.case.as_deref().unwrap_or("at all")
        )
    })?;
    Ok(EmulatorConfig::for_case(case))
}

/// Serve `req.flights` flights as an emulated rig, printing each flight's report as a JSON line.
pub fn emulate(req: &EmulateRequest) -> Result<(), Failure> {
    let timeout = positive_timeout(req.timeout_s)?;
    let mut cfg = emulator_config(req).map_err(|e| Failure::invalid(format!("error: {e}")))?;
    if let Some(m) = &req.misbehave {
        cfg.misbehave = Some(
            m.parse()
                .map_err(|e| Failure::invalid(format!("error: --misbehave: {e}")))?,
        );
    }
    if req.misbehave_every == 0 {
        return Err(Failure::invalid(
            "error: --misbehave-every must be at least 1",
        ));
    }
    if req.flights == 0 {
        return Err(Failure::invalid("error: --flights must be at least 1"));
    }
    let spec = req
        .connect
        .parse::<LinkSpec>()
        .map_err(|e| rig_failure("", &e))?;
    let command = req
        .command
        .as_deref()
        .map(str::parse::<LinkSpec>)
        .transpose()
        .map_err(|e| rig_failure("--command: ", &e))?;
    let opts = LinkOptions {
        connect_timeout: timeout,
        read_poll: Duration::from_millis(10),
        system_id: crate::hil::emulator::SYSTEM_ID,
        component_id: crate::hil::emulator::COMPONENT_ID,
        ..LinkOptions::default()
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let healthy = EmulatorConfig {
        misbehave: None,
        ..cfg.clone()
    };
    for flight in 1..=req.flights {
        let cfg = if flight % req.misbehave_every == 0 {
            &cfg
        } else {
            &healthy
        };
        let rep = crate::hil::link::open(&spec, &opts)
            .and_then(|(r, w, _closer)| {
                // A fresh command link per flight, as a freshly booted PX4 has.
                let cmd = match &command {
                    Some(c) => {
                        let (cr, cw, _) = crate::hil::link::open(c, &opts)?;
                        Some((cr, cw))
                    }
                    None => None,
                };
                crate::hil::emulator::serve_with_command_link(r, w, cmd, cfg, &stop)
            })
            .map_err(|e| rig_failure("", &e))?;
        outln(&serde_json::to_string(&rep).unwrap_or_default())?;
    }
    Ok(())
}

/// Connect, wait for the autopilot's HEARTBEAT and print what it reports.
pub fn probe(connect: &str, timeout_s: f64) -> Result<(), Failure> {
    let timeout = positive_timeout(timeout_s)?;
    let status = connect
        .parse::<LinkSpec>()
        .and_then(|spec| {
            let opts = LinkOptions {
                connect_timeout: timeout,
                ..LinkOptions::default()
            };
            let (sim, _cmd) = connection::open(&spec, &opts)?;
            sim.wait_for_autopilot(timeout)
        })
        .map_err(|e| rig_failure("", &e))?;
    outln(&serde_json::to_string_pretty(&status).unwrap_or_default())
}

/// Benchmark the HIL link and print the figures.
pub fn bench(req: &BenchRequest) -> Result<(), Failure> {
    if !(req.rt_seconds.is_finite() && req.rt_seconds >= 0.0) {
        return Err(Failure::invalid(
            "error: --rt-seconds must be a non-negative number of seconds",
        ));
    }
    let lockstep =
        bench::lockstep(req.steps).map_err(|e| rig_failure("lockstep benchmark: ", &e))?;
    let rt = if req.rt_seconds > 0.0 {
        Some(
            bench::real_time(req.rt_seconds)
                .map_err(|e| rig_failure("real-time benchmark: ", &e))?,
        )
    } else {
        None
    };
    if req.json {
        let doc = serde_json::json!({ "lockstep": lockstep, "real_time": rt });
        return outln(&serde_json::to_string_pretty(&doc).unwrap_or_default());
    }
    outln(&format!(
        "lockstep over loopback TCP (in-process echo peer): {} steps in {:.3} s = {:.0} steps/s \
         ({:.1}x real time)",
        lockstep.steps, lockstep.wall_s, lockstep.steps_per_s, lockstep.real_time_factor
    ))?;
    if let Some(rt) = rt
        && let Some(j) = rt.driver.jitter
    {
        outln(&format!(
            "real-time pacing at {:.0} Hz: {} steps, lateness p50 {:.1} us, p99 {:.1} us, \
             max {:.1} us, mean {:.1} us, overruns {}",
            rt.rate_hz, j.samples, j.p50_us, j.p99_us, j.max_us, j.mean_us, j.overruns
        ))?;
    }
    Ok(())
}
