//! `rflysat stats LOG`: post-injection sensor-noise and response statistics of one flight
//! (a real ULog or data-set case folder, or a rflysat trace), measured one way for both.

use crate::basics::diag::{EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::logs::stats::{self, DEFAULT_WINDOW_S};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Post-injection statistics: per sensor channel the noise std (after removing a 25-sample
/// moving mean) and a coarse spectrum at the logged rate, before and after the injection;
/// then body-rate RMS, tilt, velocity and position error after it (docs/sensor-faults.md).
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct StatsArgs {
    /// PX4 ULog (.ulg), data-set case folder (log/ + TrueData/) or trace CSV of `rflysat fly --trace`.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Seconds after (and before) the injection the statistics cover.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_WINDOW_S)]
    pub window: f64,
    /// Injection time on the log's own time axis (s); default: the log's marker.
    #[arg(long, value_name = "T")]
    pub fault_at: Option<f64>,
    /// The faulted channel (accel_x … gyro_z, mag_x …); default: the one whose noise rose most.
    #[arg(long, value_name = "NAME")]
    pub channel: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `rflysat stats`.
pub fn run(args: StatsArgs) -> ExitCode {
    if !args.log.exists() {
        eprintln!("{}: no such file or folder", args.log.display());
        return ExitCode::from(EXIT_INVALID_INPUT);
    }
    match stats::stats_of(
        &args.log,
        args.fault_at,
        args.window,
        args.channel.as_deref(),
    ) {
        Ok(s) => {
            if args.json {
                say!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
            } else {
                let _ = crate::app::out(&s.text());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            let io = e.message.starts_with("cannot read");
            ExitCode::from(if io { EXIT_INFRA } else { EXIT_INVALID_INPUT })
        }
    }
}
