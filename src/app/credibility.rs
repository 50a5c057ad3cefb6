//! `rflysat credibility`: credibility η of a simulation metric against real flight (Eq. 7),
//! from a given error or from two flights' tracking errors.

use super::{Failure, outln};
use crate::assess::credibility::{self, PASS_THRESHOLD};
use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_OK};
use crate::logs::credibility::{CompareOptions, Metric, compare_tracks};
use crate::logs::track::read_track;
use std::path::PathBuf;

/// The two forms of the command.
#[derive(Debug, Clone)]
pub enum CredibilityRequest {
    /// A given error e_p with the threshold ε_p, or ε_p = K_p·|p| from the real value.
    Error {
        error: f64,
        threshold: Option<f64>,
        real_value: Option<f64>,
        kp: Option<f64>,
        mapping_coefficient: f64,
    },
    /// The tracking errors of a simulated and a real flight.
    Tracks {
        sim: PathBuf,
        real: PathBuf,
        options: CompareOptions,
    },
}

fn verdict(passed: bool) -> String {
    if passed {
        format!("passed (>= {:.0} %)", 100.0 * PASS_THRESHOLD)
    } else {
        format!("FAILED (< {:.0} %)", 100.0 * PASS_THRESHOLD)
    }
}

/// Assess and print (text or JSON); the exit code is 0 when the credibility passes, else 1.
pub fn credibility(req: &CredibilityRequest, json: bool) -> Result<u8, Failure> {
    let passed = match req {
        CredibilityRequest::Error {
            error,
            threshold,
            real_value,
            kp,
            mapping_coefficient,
        } => {
            let threshold = match (threshold, real_value, kp) {
                (Some(t), _, _) => Ok(*t),
                (None, Some(p), Some(k)) => credibility::error_threshold(*p, *k),
                _ => {
                    return Err(Failure::invalid(
                        "error: --error needs --threshold EPS or --real-value P --kp K",
                    ));
                }
            };
            let result = threshold
                .and_then(|t| credibility::assess(*error, t, *mapping_coefficient))
                .map_err(|e| Failure::invalid(format!("error: {e}")))?;
            if json {
                let s = serde_json::to_string(&result).map_err(|e| {
                    Failure::infra(format!("error: cannot serialise the result: {e}"))
                })?;
                outln(&s)?;
            } else {
                outln(&format!(
                    "credibility = {:.1} % (error {}, threshold {}, K_e {}): {}",
                    100.0 * result.credibility,
                    result.error,
                    result.threshold,
                    result.mapping_coefficient,
                    verdict(result.passed)
                ))?;
            }
            result.passed
        }
        CredibilityRequest::Tracks { sim, real, options } => {
            let (s, r) = read_track(sim)
                .and_then(|s| Ok((s, read_track(real)?)))
                .map_err(|e| Failure::invalid(e.to_string()))?;
            let opt = options;
            let c = compare_tracks(&s, &r, opt)
                .map_err(|e| Failure::invalid(format!("error: {}", e.message)))?;
            if json {
                let j = serde_json::to_string(&c).map_err(|e| {
                    Failure::infra(format!("error: cannot serialise the result: {e}"))
                })?;
                outln(&j)?;
            } else {
                let mut t = format!(
                    "{} grid points, {:.2}…{:.2} s after the arm; metric {:?} of the tracking error, K_p {} %, K_e {}\n",
                    c.samples,
                    c.window_s.0,
                    c.window_s.1,
                    opt.metric,
                    opt.threshold_percent,
                    opt.mapping_coefficient
                );
                for a in &c.axes {
                    let (ps, pr) = match opt.metric {
                        Metric::Mean => (a.sim.mean, a.real.mean),
                        Metric::Std => (a.sim.std_dev, a.real.std_dev),
                    };
                    t.push_str(&match &a.result {
                        Some(res) => format!(
                            "{:<8} sim {:.4} m, real {:.4} m: credibility {:.1} % {}\n",
                            a.axis,
                            ps,
                            pr,
                            100.0 * res.credibility,
                            if res.passed { "passed" } else { "FAILED" }
                        ),
                        None => format!(
                            "{:<8} sim {:.4} m, real {:.4} m: undefined ({})\n",
                            a.axis,
                            ps,
                            pr,
                            a.note.as_deref().unwrap_or("")
                        ),
                    });
                }
                t.push_str(&format!("overall: {}\n", verdict(c.passed)));
                super::out(&t)?;
            }
            c.passed
        }
    };
    Ok(if passed { EXIT_OK } else { EXIT_GATE_FAILED })
}
