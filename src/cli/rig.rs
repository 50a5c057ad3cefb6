//! `rflysat rig …`: the MAVLink HIL rig. `rig bench` measures our side of the link against an
//! in-process echo autopilot over loopback TCP (lockstep steps/s, real-time jitter);
//! `rig probe` connects to an autopilot and reports its first HEARTBEAT.

use crate::app::rig as app;
use clap::{Args, Subcommand};
use std::process::ExitCode;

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

/// Runs a `rig` subcommand.
pub fn run(args: RigArgs) -> ExitCode {
    let result = match args.command {
        RigCommand::Bench(b) => app::bench(&app::BenchRequest {
            steps: b.steps,
            rt_seconds: b.rt_seconds,
            json: b.json,
        }),
        RigCommand::Probe(p) => app::probe(&p.connect, p.timeout_s),
        RigCommand::Emulate(e) => app::emulate(&app::EmulateRequest {
            connect: e.connect,
            command: e.command,
            campaign: e.campaign,
            case: e.case,
            frame: e.frame,
            timeout_s: e.timeout_s,
            flights: e.flights,
            misbehave: e.misbehave,
            misbehave_every: e.misbehave_every,
        }),
    };
    super::exit(result.map(|()| crate::basics::diag::EXIT_OK))
}
