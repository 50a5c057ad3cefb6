//! `rflysat elos`: crash probability and the MTBF a design needs (paper Eqs. 5–6, Table VI).

use crate::assess::elos::{self, ElosQuery, ElosReport, GroundRisk};
use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_INVALID_INPUT};
use clap::Args;
use std::process::ExitCode;

/// Crash probability of a failure mode and the MTBF needed to meet the target level of safety.
///
/// Without --mtbf, prints the required MTBF (hours) for every density × mitigation. With
/// --mtbf, also prints the achieved P_elos and pass/fail per cell; the exit status is then 1
/// if any cell fails.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ElosArgs {
    /// Profust failure-safety score S of the failure mode, in [0, 1].
    #[arg(long)]
    pub safety_score: f64,
    /// Penalty factor k of the failure mode, in [0, 1) (paper: 0.6 sensor faults, 0.9 motor stop).
    #[arg(long)]
    pub penalty: f64,
    /// Adjustment coefficient η of Eq. 5.
    #[arg(long, default_value_t = elos::DEFAULT_ETA)]
    pub eta: f64,
    /// Population density (people/m²); repeatable. Default: the paper's five Changsha districts.
    #[arg(long = "density", value_name = "PEOPLE_PER_M2", num_args = 1..)]
    pub densities: Vec<f64>,
    /// Mitigation probability P_mit in [0, 1); repeatable. Default: 0.8, 0.6, 0.4.
    #[arg(long = "mitigation", value_name = "P_MIT", num_args = 1..)]
    pub mitigations: Vec<f64>,
    /// Exposed area A_exp (m²).
    #[arg(long, default_value_t = elos::DEFAULT_EXPOSED_AREA_M2, value_name = "M2")]
    pub exposed_area: f64,
    /// Penetration probability P_pen.
    #[arg(long, default_value_t = elos::DEFAULT_PENETRATION)]
    pub penetration: f64,
    /// Target level of safety P_clos (fatalities per flight hour).
    #[arg(long, default_value_t = elos::DEFAULT_TARGET_PER_H, value_name = "PER_H")]
    pub target: f64,
    /// Known MTBF of the component (hours): assess P_elos against the target.
    #[arg(long, value_name = "HOURS")]
    pub mtbf: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `rflysat elos`.
pub fn run(args: ElosArgs) -> ExitCode {
    let or_default = |v: Vec<f64>, d: &[f64]| if v.is_empty() { d.to_vec() } else { v };
    let query = ElosQuery {
        safety_score: args.safety_score,
        penalty: args.penalty,
        eta: args.eta,
        densities_per_m2: or_default(args.densities, &elos::PAPER_DENSITIES_PER_M2),
        mitigations: or_default(args.mitigations, &elos::PAPER_MITIGATIONS),
        risk: GroundRisk {
            exposed_area_m2: args.exposed_area,
            penetration: args.penetration,
            target_per_h: args.target,
        },
        mtbf_h: args.mtbf,
    };
    let report = match elos::elos_report(&query) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if args.json {
        match serde_json::to_string(&report) {
            Ok(s) => say!("{s}"),
            Err(e) => {
                eprintln!("error: cannot serialise the report: {e}");
                return ExitCode::from(EXIT_INVALID_INPUT);
            }
        }
    } else {
        let _ = crate::app::out(&table(&query, &report));
    }
    if report.passed == Some(false) {
        ExitCode::from(EXIT_GATE_FAILED)
    } else {
        ExitCode::SUCCESS
    }
}

/// Human-readable form: one row per density, one column per mitigation.
fn table(q: &ElosQuery, r: &ElosReport) -> String {
    let mut s = format!(
        "P_crash = {:.4} (S = {}, k = {}, eta = {})\n",
        r.p_crash, q.safety_score, q.penalty, q.eta
    );
    s += &format!(
        "Required MTBF (h) for P_elos <= {:e} /h (A_exp = {} m2, P_pen = {}):\n",
        q.risk.target_per_h, q.risk.exposed_area_m2, q.risk.penetration
    );
    s += &format!("{:>22}", "density (people/m2)");
    for m in &q.mitigations {
        s += &format!("{:>14}", format!("P_mit={m}"));
    }
    s += "\n";
    for (i, d) in q.densities_per_m2.iter().enumerate() {
        s += &format!("{d:>22}");
        for j in 0..q.mitigations.len() {
            let cell = &r.mtbf_required_h[i * q.mitigations.len() + j];
            s += &format!("{:>14.1}", cell.hours);
        }
        s += "\n";
    }
    if let Some(mtbf) = r.mtbf_h {
        s += &format!("Achieved P_elos (/h) with MTBF = {mtbf} h:\n");
        for (i, d) in q.densities_per_m2.iter().enumerate() {
            s += &format!("{d:>22}");
            for j in 0..q.mitigations.len() {
                let cell = &r.mtbf_required_h[i * q.mitigations.len() + j];
                let verdict = if cell.passed == Some(true) {
                    "ok"
                } else {
                    "FAIL"
                };
                let p = cell.p_elos.unwrap_or(f64::NAN);
                s += &format!("{:>14}", format!("{p:.2e} {verdict}"));
            }
            s += "\n";
        }
        let overall = if r.passed == Some(true) {
            "passed"
        } else {
            "FAILED"
        };
        s += &format!("Overall: {overall}\n");
    }
    s
}
