//! `rflysat rig …`: the MAVLink HIL rig. `rig bench` measures our side of the link against an
//! in-process echo autopilot over loopback TCP (lockstep steps/s, real-time jitter);
//! `rig probe` connects to an autopilot and reports its first HEARTBEAT.

use crate::hil::emulator::EmulatorConfig;
use crate::hil::link::LinkSpec;
use crate::hil::{LinkOptions, bench, connection};
use clap::{Args, Subcommand};
use std::process::ExitCode;
use std::time::Duration;

#[derive(Debug, Args)]
pub struct RigArgs {
    #[command(subcommand)]
    pub command: RigCommand,
}

#[derive(Debug, Subcommand)]
pub enum RigCommand {
    /// Benchmark the HIL link: lockstep steps/s and 250 Hz real-time pacing jitter.
    Bench(BenchArgs),
    /// Connect to an autopilot, wait for its HEARTBEAT and print what it reports.
    Probe(ProbeArgs),
    /// Run rflysat's built-in autopilot behind a HIL link, answering like PX4 (an emulated rig).
    Emulate(EmulateArgs),
}

#[derive(Debug, Args)]
pub struct EmulateArgs {
    /// Where the simulator is: tcp:HOST:PORT (SITL-style client), serial:PATH[@BAUD], udp:…
    #[arg(long)]
    pub connect: String,
    /// Serve commands, acknowledgements and telemetry on this second link, as PX4 SITL does
    /// on its ground-station port (e.g. `udp-listen:127.0.0.1:18570`); without it, one link
    /// carries everything (as on a HITL board).
    #[arg(long)]
    pub command: Option<String>,
    /// Take the vehicle, site and loop rates from a case of this campaign.
    #[arg(long)]
    pub campaign: Option<std::path::PathBuf>,
    /// Case id in `--campaign` (default: its first HIL case, else its first case).
    #[arg(long)]
    pub case: Option<String>,
    /// Built-in frame when no campaign is given.
    #[arg(long, default_value = "rflysim-quadx-default")]
    pub frame: String,
    /// Seconds to wait for the connection.
    #[arg(long, default_value_t = 30.0)]
    pub timeout_s: f64,
    /// Serve this many flights one after the other (the simulator side opens a fresh
    /// connection per case); each gets a freshly booted autopilot.
    #[arg(long, default_value_t = 1)]
    pub flights: u32,
    /// Act out a rig failure to test the simulator side: KIND@T_S, KIND one of stall,
    /// hangup, garbage, slow:DELAY_S (e.g. `stall@3`: stop answering at t = 3 s).
    #[arg(long)]
    pub misbehave: Option<String>,
    /// With `--misbehave`: act it out on every Nth flight only (flights N, 2N, …), flying the
    /// others healthily (a soak test of the simulator side's recovery).
    #[arg(long, default_value_t = 1)]
    pub misbehave_every: u32,
}

#[derive(Debug, Args)]
pub struct ProbeArgs {
    /// serial:PATH[@BAUD] | tcp-listen:HOST:PORT | tcp:HOST:PORT | udp-listen:HOST:PORT |
    /// udp:HOST:PORT[@BIND] | sitl:INSTANCE (listens on 4560 + instance)
    #[arg(long)]
    pub connect: String,
    /// Seconds to wait for the connection and for the first HEARTBEAT.
    #[arg(long, default_value_t = 10.0)]
    pub timeout_s: f64,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Lockstep periods to run (4 ms of simulated time each).
    #[arg(long, default_value_t = 20_000)]
    pub steps: u64,
    /// Wall-clock seconds of 250 Hz real-time pacing (0 skips it).
    #[arg(long, default_value_t = 5.0)]
    pub rt_seconds: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: RigArgs) -> ExitCode {
    match args.command {
        RigCommand::Bench(b) => run_bench(&b),
        RigCommand::Probe(p) => run_probe(&p),
        RigCommand::Emulate(e) => run_emulate(&e),
    }
}

fn emulator_config(args: &EmulateArgs) -> Result<EmulatorConfig, String> {
    let Some(path) = &args.campaign else {
        let frame = crate::frame::builtin_frame(&args.frame).ok_or_else(|| {
            format!(
                "unknown built-in frame `{}`; expected one of {}",
                args.frame,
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
    let case = match &args.case {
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
            args.case.as_deref().unwrap_or("at all")
        )
    })?;
    Ok(EmulatorConfig::for_case(case))
}

fn run_emulate(args: &EmulateArgs) -> ExitCode {
    if !(args.timeout_s.is_finite() && args.timeout_s > 0.0) {
        eprintln!("error: --timeout-s must be a positive number of seconds");
        return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
    }
    let mut cfg = match emulator_config(args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
        }
    };
    if let Some(m) = &args.misbehave {
        match m.parse() {
            Ok(m) => cfg.misbehave = Some(m),
            Err(e) => {
                eprintln!("error: --misbehave: {e}");
                return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
            }
        }
    }
    if args.misbehave_every == 0 {
        eprintln!("error: --misbehave-every must be at least 1");
        return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
    }
    if args.flights == 0 {
        eprintln!("error: --flights must be at least 1");
        return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
    }
    let spec = match args.connect.parse::<LinkSpec>() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(e.exit_code());
        }
    };
    let command = match args
        .command
        .as_deref()
        .map(str::parse::<LinkSpec>)
        .transpose()
    {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: --command: {e}");
            return ExitCode::from(e.exit_code());
        }
    };
    let opts = LinkOptions {
        connect_timeout: Duration::from_secs_f64(args.timeout_s),
        read_poll: Duration::from_millis(10),
        system_id: 1,
        component_id: 1,
        ..LinkOptions::default()
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let healthy = EmulatorConfig {
        misbehave: None,
        ..cfg.clone()
    };
    for flight in 1..=args.flights {
        let cfg = if flight % args.misbehave_every == 0 {
            &cfg
        } else {
            &healthy
        };
        let result = crate::hil::link::open(&spec, &opts).and_then(|(r, w, _closer)| {
            // A fresh command link per flight, as a freshly booted PX4 has.
            let cmd = match &command {
                Some(c) => {
                    let (cr, cw, _) = crate::hil::link::open(c, &opts)?;
                    Some((cr, cw))
                }
                None => None,
            };
            crate::hil::emulator::serve_with_command_link(r, w, cmd, cfg, &stop)
        });
        match result {
            Ok(rep) => println!("{}", serde_json::to_string(&rep).unwrap_or_default()),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(e.exit_code());
            }
        }
    }
    ExitCode::SUCCESS
}

fn run_probe(args: &ProbeArgs) -> ExitCode {
    if !(args.timeout_s.is_finite() && args.timeout_s > 0.0) {
        eprintln!("error: --timeout-s must be a positive number of seconds");
        return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
    }
    let timeout = Duration::from_secs_f64(args.timeout_s);
    let result = args.connect.parse::<LinkSpec>().and_then(|spec| {
        let opts = LinkOptions {
            connect_timeout: timeout,
            ..LinkOptions::default()
        };
        let (sim, _cmd) = connection::open(&spec, &opts)?;
        sim.wait_for_autopilot(timeout)
    });
    match result {
        Ok(status) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&status).unwrap_or_default()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn run_bench(args: &BenchArgs) -> ExitCode {
    if !(args.rt_seconds.is_finite() && args.rt_seconds >= 0.0) {
        eprintln!("error: --rt-seconds must be a non-negative number of seconds");
        return ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
    }
    let lockstep = match bench::lockstep(args.steps) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: lockstep benchmark: {e}");
            return ExitCode::from(e.exit_code());
        }
    };
    let rt = if args.rt_seconds > 0.0 {
        match bench::real_time(args.rt_seconds) {
            Ok(f) => Some(f),
            Err(e) => {
                eprintln!("error: real-time benchmark: {e}");
                return ExitCode::from(e.exit_code());
            }
        }
    } else {
        None
    };
    if args.json {
        let doc = serde_json::json!({ "lockstep": lockstep, "real_time": rt });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return ExitCode::SUCCESS;
    }
    println!(
        "lockstep over loopback TCP (in-process echo peer): {} steps in {:.3} s = {:.0} steps/s \
         ({:.1}x real time)",
        lockstep.steps, lockstep.wall_s, lockstep.steps_per_s, lockstep.real_time_factor
    );
    if let Some(rt) = rt
        && let Some(j) = rt.driver.jitter
    {
        println!(
            "real-time pacing at {:.0} Hz: {} steps, lateness p50 {:.1} us, p99 {:.1} us, \
             max {:.1} us, mean {:.1} us, overruns {}",
            rt.rate_hz, j.samples, j.p50_us, j.p99_us, j.max_us, j.mean_us, j.overruns
        );
    }
    ExitCode::SUCCESS
}
