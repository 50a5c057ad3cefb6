//! Replay of the public RflySimSafe data set through the profust reference protocol
//! (`shared/spec/profust.md` §7): per case, rebuild the platform's inputs (velocity array with
//! its zero row, DataFreq, inject/exit/fall indices, FallEnergy) from the `TrueData` folder
//! and the control sequence in the data set's `readme.txt`, then run the reference assessment.

use super::LogError;
use super::truedata::{TruthLog, read_truedata};
use super::ulog::read_ulog;
use crate::assess::profust::{self, Indicator, ProfustInput, Quantity, SafetyLevel};
use crate::campaign::{FallRule, FallRuleKind};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Pooled SITL row rate of the completed runs, Σ(N_i − 1)/ΣT_sched,i (profust.md §7), used for
/// SITL runs that ended by a fall when the sibling runs are not at hand to pool.
pub const SITL_POOLED_RATE_HZ: f64 = 128.41931034482758;

/// One command of a control sequence: the numbers of `class,function,params…`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceCommand {
    pub numbers: Vec<f64>,
}

impl SequenceCommand {
    fn is(&self, class: f64, function: f64) -> bool {
        self.numbers.first() == Some(&class) && self.numbers.get(1) == Some(&function)
    }
    /// A `1,1,t` wait: its duration (s).
    pub fn wait_s(&self) -> Option<f64> {
        if self.is(1.0, 1.0) {
            self.numbers.get(2).copied()
        } else {
            None
        }
    }
    /// A `2,6,…` fault injection.
    pub fn is_fault(&self) -> bool {
        self.is(2.0, 6.0)
    }
    /// A `2,3,x,y,z` position command: the setpoint NED (m, PX4 local frame).
    pub fn position_ned_m(&self) -> Option<[f64; 3]> {
        if self.is(2.0, 3.0) && self.numbers.len() >= 5 {
            Some([self.numbers[2], self.numbers[3], self.numbers[4]])
        } else {
            None
        }
    }
}

/// The numbers of a command as AutoMavCmd extracts them (regex `-?\d+\.?[0-9]*`).
pub fn extract_numbers(text: &str) -> Vec<f64> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let neg = b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit);
        if !(neg || b[i].is_ascii_digit()) {
            i += 1;
            continue;
        }
        let start = i;
        if neg {
            i += 1;
        }
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i < b.len() && b[i] == b'.' {
            i += 1;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
        // The matched text is digits with at most one point: always a valid float.
        if let Ok(v) = text[start..i].parse::<f64>() {
            out.push(v);
        }
    }
    out
}

/// A parsed control sequence (`2,1;1,1,5;…`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlSequence {
    pub text: String,
    pub commands: Vec<SequenceCommand>,
}

impl ControlSequence {
    pub fn parse(text: &str) -> ControlSequence {
        let commands = text
            .split(';')
            .map(extract_numbers)
            .filter(|n| !n.is_empty())
            .map(|numbers| SequenceCommand { numbers })
            .collect();
        ControlSequence {
            text: text.trim().to_string(),
            commands,
        }
    }

    /// W_pre: the waits before the first fault command (s).
    pub fn pre_fault_wait_s(&self) -> f64 {
        self.commands
            .iter()
            .take_while(|c| !c.is_fault())
            .filter_map(SequenceCommand::wait_s)
            .sum()
    }

    /// T_sched: all waits (s).
    pub fn scheduled_s(&self) -> f64 {
        self.commands
            .iter()
            .filter_map(SequenceCommand::wait_s)
            .sum()
    }

    /// The fault command's values split as AutoMavCmd does: integer IDs (≥ 123450) and floats.
    pub fn fault_split(&self) -> (Vec<u32>, Vec<f64>) {
        let mut ints = Vec::new();
        let mut floats = Vec::new();
        if let Some(c) = self.commands.iter().find(|c| c.is_fault()) {
            for &v in &c.numbers[2..] {
                if v >= 123450.0 {
                    ints.push(v as u32);
                } else {
                    floats.push(v);
                }
            }
        }
        (ints, floats)
    }

    /// The position setpoint in force `t_s` seconds after the arm (PX4 local NED, m), if any:
    /// commands run back to back, each wait lasting its duration.
    pub fn position_setpoint_at(&self, t_s: f64) -> Option<[f64; 3]> {
        let mut clock = 0.0;
        let mut sp = None;
        for c in &self.commands {
            if clock > t_s {
                break;
            }
            if let Some(p) = c.position_ned_m() {
                sp = Some(p);
            }
            if let Some(w) = c.wait_s() {
                clock += w;
            }
        }
        sp
    }
}

/// One case of the data set's `readme.txt`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReadmeCase {
    pub case: String,
    pub subsystem: String,
    pub fault_id: String,
    pub fault_type: String,
    pub sequence: ControlSequence,
}

/// Parses the data set's `readme.txt` (blocks of `Data Set:`, `Subsystem:`, `FaultID:`,
/// `FaultType:`, `ControlSequence:` lines).
pub fn parse_readme(text: &str) -> Vec<ReadmeCase> {
    let mut cases: Vec<ReadmeCase> = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        let Some((key, value)) = line.split_once(':') else {
            continue;
        };
        let value = value.trim().to_string();
        match key.trim() {
            "Data Set" => cases.push(ReadmeCase {
                case: value,
                subsystem: String::new(),
                fault_id: String::new(),
                fault_type: String::new(),
                sequence: ControlSequence::parse(""),
            }),
            k => {
                if let Some(c) = cases.last_mut() {
                    match k {
                        "Subsystem" => c.subsystem = value,
                        "FaultID" => c.fault_id = value,
                        "FaultType" => c.fault_type = value,
                        "ControlSequence" => c.sequence = ControlSequence::parse(&value),
                        _ => {}
                    }
                }
            }
        }
    }
    cases
}

/// Reads `readme.txt` of a data-set folder (`HITL/` or `SITL/`).
pub fn read_readme(set_dir: &Path) -> Result<Vec<ReadmeCase>, LogError> {
    let path = set_dir.join("readme.txt");
    let text = super::read_text_log(&path, "the data set readme")?;
    let cases = parse_readme(&text);
    if cases.is_empty() {
        return Err(LogError::new(
            &path,
            "expected `Data Set: STxxx` blocks with a `ControlSequence:` line, found none",
        ));
    }
    Ok(cases)
}

/// Everything the replay derived for one case, and the reference's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayRow {
    /// `HITL` or `SITL` (the folder name).
    pub set: String,
    pub case: String,
    pub fault_id: String,
    /// Rows N in the CSVs.
    pub rows: usize,
    /// Recording span (s): from the stamps (HITL) or (N − 1)/f (SITL).
    pub span_s: f64,
    /// Row rate (1/s) behind the span.
    pub row_rate_hz: f64,
    /// DataFreq passed to the reference.
    pub data_freq: u32,
    pub pre_fault_wait_s: f64,
    pub scheduled_s: f64,
    pub inject_index: usize,
    /// Where the ULog's fault marker falls on the rows (HITL with a ULog only).
    pub inject_index_ulog_crosscheck: Option<usize>,
    pub exit_index: usize,
    /// 0 = no fall.
    pub fall_index: usize,
    pub fall_vel_mps: f64,
    pub fall_energy_j: f64,
    pub ended_by_fall: bool,
    pub fall_rule: FallRuleKind,
    pub score: f64,
    pub level: SafetyLevel,
}

/// Step 3: the last row descends fast near the ground.
pub fn ended_by_fall(truth: &TruthLog) -> bool {
    let n = truth.rows();
    truth.vel_ned_mps[n - 1][2] > 3.5 && truth.pos_ned_m[n - 1][2].abs() < 2.0
}

/// Replays one case. `sitl_fall_rate_hz`: the row rate assumed for a SITL run that ended by a
/// fall (the pooled rate of the completed runs).
pub fn replay_case(
    case_dir: &Path,
    readme: &ReadmeCase,
    rule: &FallRule,
    sitl_fall_rate_hz: f64,
) -> Result<ReplayRow, LogError> {
    let truth = read_truedata(case_dir)?;
    let n = truth.rows();
    let seq = &readme.sequence;
    let w_pre = seq.pre_fault_wait_s();
    let t_sched = seq.scheduled_s();
    let fell = ended_by_fall(&truth);

    // Step 4: row times, span, DataFreq; step 5: the inject index.
    let (span_s, row_rate_hz, r_inj, row_t_ms): (f64, f64, Option<usize>, Option<&[f64]>) =
        match &truth.stamps_ms {
            Some(t) => {
                let span = (t[n - 1] - t[0]) / 1000.0;
                let r = t.iter().position(|&tr| tr - t[0] >= 1000.0 * w_pre);
                (span, (n - 1) as f64 / span, r, Some(t.as_slice()))
            }
            None => {
                let f = if fell {
                    sitl_fall_rate_hz
                } else {
                    (n - 1) as f64 / t_sched
                };
                let r = (0..n).find(|&r| r as f64 / f >= w_pre);
                ((n - 1) as f64 / f, f, r, None)
            }
        };
    if !(span_s > 0.0 && span_s.is_finite()) {
        return Err(LogError::new(
            &truth.dir,
            format!("the recording span is {span_s} s: expected a positive duration"),
        ));
    }
    let data_freq = (n as f64 / span_s).round_ties_even();
    let r_inj = r_inj.ok_or_else(|| {
        LogError::new(
            &truth.dir,
            format!("the recording ({span_s:.3} s) ends before the fault command at {w_pre} s"),
        )
    })?;
    let inject_index = r_inj + 1;

    // Step 7: the fall.
    let strict = (0..n)
        .find(|&r| {
            truth.pos_ned_m[r][2].abs() < rule.max_alt_m
                && truth.vel_ned_mps[r][2].abs() > rule.min_descent_mps
        })
        .map(|r| r + 1);
    let fall_index = match (strict, rule.rule) {
        (Some(i), _) => i,
        (None, FallRuleKind::FallAtEnd) if fell => n,
        _ => 0,
    };
    let mut v = Vec::with_capacity(n + 1);
    v.push([0.0; 3]);
    v.extend_from_slice(&truth.vel_ned_mps);
    let (fall_vel_mps, fall_energy_j) = if fall_index > 0 {
        let max = v[..=fall_index]
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        (
            profust::round_np(max, 2),
            profust::platform_fall_energy_j(max),
        )
    } else {
        (0.0, 0.0)
    };

    // Cross-check: the ULog fault marker on the stamped rows.
    let inject_index_ulog_crosscheck = match row_t_ms {
        Some(t) => ulog_in(case_dir)
            .and_then(|p| read_ulog(&p).ok())
            .and_then(|u| u.fault_marker_t_s())
            .and_then(|tm| t.iter().position(|&tr| tr / 1000.0 >= tm))
            .map(|r| r + 1),
        None => None,
    };

    let input = ProfustInput {
        rate_hz: data_freq,
        start: inject_index as i64,
        end: n as i64,
        fall_index: fall_index as i64,
        fall_energy_j,
        indicators: vec![Indicator {
            quantity: Quantity::Vel,
            axis: 1,
            weight: 1.0,
            target: 0.0,
            samples: v,
        }],
    };
    let out = profust::assess(&input).map_err(|e| LogError::new(&truth.dir, e.to_string()))?;
    Ok(ReplayRow {
        set: set_name(case_dir),
        case: readme.case.clone(),
        fault_id: readme.fault_id.clone(),
        rows: n,
        span_s,
        row_rate_hz,
        data_freq: data_freq as u32,
        pre_fault_wait_s: w_pre,
        scheduled_s: t_sched,
        inject_index,
        inject_index_ulog_crosscheck,
        exit_index: n,
        fall_index,
        fall_vel_mps,
        fall_energy_j,
        ended_by_fall: fell,
        fall_rule: rule.rule,
        score: out.score,
        level: out.level,
    })
}

/// The ULog of a case folder (`log/*.ulg`, the first by name), if any.
pub fn ulog_in(case_dir: &Path) -> Option<PathBuf> {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(case_dir.join("log"))
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ulg"))
        .collect();
    logs.sort();
    logs.into_iter().next()
}

fn set_name(case_dir: &Path) -> String {
    case_dir
        .parent()
        .and_then(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The data-set folders under `dir`: `dir` itself when it holds a `readme.txt` (a `HITL` or
/// `SITL` folder), else its subfolders that do, sorted.
pub fn set_dirs(dir: &Path) -> Result<Vec<PathBuf>, LogError> {
    if dir.join("readme.txt").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let entries =
        std::fs::read_dir(dir).map_err(|e| LogError::new(dir, format!("cannot read: {e}")))?;
    let mut sets: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("readme.txt").is_file())
        .collect();
    sets.sort();
    if sets.is_empty() {
        return Err(LogError::new(
            dir,
            "expected the data set folder (with HITL/ and SITL/ subfolders) or one of them (with readme.txt and STxxx/ case folders)",
        ));
    }
    Ok(sets)
}

/// The pooled row rate of a SITL set's completed runs, Σ(N_i − 1)/ΣT_sched,i; `None` when no
/// run completed.
pub fn pooled_sitl_rate_hz(set_dir: &Path, cases: &[ReadmeCase]) -> Result<Option<f64>, LogError> {
    let mut rows = 0usize;
    let mut sched = 0.0;
    for c in cases {
        let dir = set_dir.join(&c.case);
        if !dir.is_dir() {
            continue;
        }
        let truth = read_truedata(&dir)?;
        if truth.has_stamps() || ended_by_fall(&truth) {
            continue;
        }
        rows += truth.rows() - 1;
        sched += c.sequence.scheduled_s();
    }
    Ok((sched > 0.0).then(|| rows as f64 / sched))
}

/// Replays every case of the data set (or one of its halves) in set, then case order.
pub fn replay_dataset(dir: &Path, rule: &FallRule) -> Result<Vec<ReplayRow>, LogError> {
    let mut rows = Vec::new();
    for set in set_dirs(dir)? {
        let cases = read_readme(&set)?;
        let pooled = pooled_sitl_rate_hz(&set, &cases)?.unwrap_or(SITL_POOLED_RATE_HZ);
        for c in &cases {
            let case_dir = set.join(&c.case);
            if !case_dir.is_dir() {
                continue;
            }
            rows.push(replay_case(&case_dir, c, rule, pooled)?);
        }
    }
    Ok(rows)
}

/// The readme entry of a case folder (`…/SET/STxxx`), read from `…/SET/readme.txt`.
pub fn readme_case_for(case_dir: &Path) -> Option<ReadmeCase> {
    let name = case_dir.file_name()?.to_string_lossy().into_owned();
    let set = case_dir.parent()?;
    read_readme(set).ok()?.into_iter().find(|c| c.case == name)
}
