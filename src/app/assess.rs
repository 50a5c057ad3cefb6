//! `rflysat assess …`: profust scores and levels of flights — a real flight log like a SIL
//! case, the public data set through the reference protocol, or reference JSON lines.

use super::{Failure, out};
use crate::assess::profust::{self, ProfustInput};
use crate::basics::diag::Diagnostic;
use crate::campaign;
use crate::campaign::FallRule;
use crate::fault::{Catalog, FaultId};
use crate::logs::dataset;
use crate::logs::offline::{self, InjectionTime, OfflineOptions, OwnFlight};
use std::io::Read;
use std::path::{Path, PathBuf};

/// `rflysat assess LOG`.
#[derive(Debug, Clone, Default)]
pub struct LogRequest {
    pub log: PathBuf,
    /// Injection time on the log's time axis (None: the log's fault marker).
    pub fault_at: Option<f64>,
    /// Campaign whose assessment, densities, mitigations and ELOS apply.
    pub campaign: Option<PathBuf>,
    /// Penalty k given on the command line (wins over every other source).
    pub penalty: Option<f64>,
    pub json: bool,
}

/// Where a log's penalty k came from, for the report.
#[derive(Debug, Clone, PartialEq)]
pub enum PenaltySource {
    /// `--penalty`.
    Given,
    /// The case the log's flight was (rflysat's own ULog names it) in the `--campaign`: its
    /// faults' largest penalty, as results.json has it (campaign overrides included).
    CampaignCase { case: String },
    /// The catalog entries of the log's faults (the largest k among them), found through
    /// `named_by`: the data set's readme, or rflysat's own ULog's fault record.
    Catalog {
        catalog: String,
        /// (ID as written, catalog name) of each fault.
        faults: Vec<(String, String)>,
        named_by: &'static str,
    },
    /// The largest penalty among the campaign's faults.
    Campaign,
    /// [`offline::DEFAULT_PENALTY`].
    Default,
}

impl PenaltySource {
    /// Where k came from, in words (`catalog rflysim-default, fault 123450 Motor fault
    /// recorded in the log`).
    pub fn text(&self) -> String {
        match self {
            PenaltySource::Given => "--penalty".to_string(),
            PenaltySource::CampaignCase { case } => {
                format!("the campaign's case {case} (the case the log records)")
            }
            PenaltySource::Catalog {
                catalog,
                faults,
                named_by,
            } => {
                let f: Vec<String> = faults.iter().map(|(id, n)| format!("{id} {n}")).collect();
                let what = if f.len() == 1 { "fault" } else { "faults" };
                format!("catalog {catalog}, {what} {} {named_by}", f.join(", "))
            }
            PenaltySource::Campaign => "the campaign's largest fault penalty".to_string(),
            PenaltySource::Default => "default".to_string(),
        }
    }
}

/// The data-set case a log belongs to: a case folder, its `TrueData/` or its `log/*.ulg`.
fn dataset_case(path: &Path) -> Option<dataset::ReadmeCase> {
    let case_dir = if path.is_dir() {
        if path.join("TrueData").is_dir() {
            path.to_path_buf()
        } else {
            path.parent()?.to_path_buf()
        }
    } else {
        path.parent()?.parent()?.to_path_buf()
    };
    dataset::readme_case_for(&case_dir)
}

/// A penalty k found in a catalog: (k, catalog name, [(fault ID as written, entry name)]).
type CatalogK = (f64, String, Vec<(String, String)>);

/// The largest catalog penalty among fault `ids` (as written), from the first of `catalogs`
/// that resolves and holds every one of them.
fn catalog_penalty(ids: &[String], catalogs: &[&str], base: Option<&Path>) -> Option<CatalogK> {
    if ids.is_empty() {
        return None;
    }
    let parsed: Vec<FaultId> = ids.iter().map(|i| i.parse().ok()).collect::<Option<_>>()?;
    catalogs.iter().find_map(|name| {
        let catalog = Catalog::resolve(name, base).ok()?;
        let entries: Vec<_> = parsed
            .iter()
            .map(|id| catalog.lookup(*id))
            .collect::<Option<_>>()?;
        let k = entries.iter().map(|e| e.penalty_k).fold(f64::NAN, f64::max);
        let faults = ids
            .iter()
            .zip(&entries)
            .map(|(i, e)| (i.clone(), e.name.clone()))
            .collect();
        k.is_finite().then(|| (k, name.to_string(), faults))
    })
}

/// Penalty k for a log: `--penalty`; else, for rflysat's own ULog of a case of the
/// `--campaign`, that case's (what results.json has); else the catalog entries of the faults
/// the log records (rflysat's own ULog: its catalog, else the campaign's, else the default)
/// or its data-set readme names (the campaign's catalog, else the default); else the
/// campaign's largest fault penalty; else the default.
pub fn log_penalty(
    req: &LogRequest,
    campaign: Option<&campaign::Campaign>,
    own: Option<&OwnFlight>,
) -> (f64, PenaltySource) {
    if let Some(k) = req.penalty {
        return (k, PenaltySource::Given);
    }
    if let (Some(c), Some(id)) = (campaign, own.and_then(|o| o.case_id.as_deref()))
        && let Some(case) = c.cases.iter().find(|case| case.id == id)
    {
        let k = case
            .faults
            .iter()
            .map(|f| f.penalty_k)
            .fold(f64::NAN, f64::max);
        let k = if k.is_finite() {
            k
        } else {
            offline::DEFAULT_PENALTY
        };
        return (
            k,
            PenaltySource::CampaignCase {
                case: id.to_string(),
            },
        );
    }
    let campaign_catalog = campaign.map_or(crate::fault::DEFAULT_CATALOG, |c| c.catalog.as_str());
    let base = req
        .campaign
        .as_deref()
        .and_then(Path::parent)
        .map(Path::to_path_buf);
    let found = match own {
        Some(o) => {
            let mut catalogs: Vec<&str> = o.catalog.iter().map(String::as_str).collect();
            catalogs.extend([campaign_catalog, crate::fault::DEFAULT_CATALOG]);
            catalog_penalty(&o.fault_ids, &catalogs, base.as_deref())
                .map(|f| (f, "recorded in the log"))
        }
        None => dataset_case(&req.log).and_then(|c| {
            catalog_penalty(
                std::slice::from_ref(&c.fault_id),
                &[campaign_catalog],
                base.as_deref(),
            )
            .map(|f| (f, "named by the data set's readme"))
        }),
    };
    if let Some(((k, catalog, faults), named_by)) = found {
        return (
            k,
            PenaltySource::Catalog {
                catalog,
                faults,
                named_by,
            },
        );
    }
    // The largest penalty among the campaign's faults.
    let k = campaign
        .map(|c| {
            c.cases
                .iter()
                .flat_map(|case| case.faults.iter().map(|f| f.penalty_k))
                .fold(f64::NAN, f64::max)
        })
        .unwrap_or(f64::NAN);
    if k.is_finite() {
        (k, PenaltySource::Campaign)
    } else {
        (offline::DEFAULT_PENALTY, PenaltySource::Default)
    }
}

/// Assess one real flight log like a SIL case and print it (text or JSON).
pub fn assess_log(req: &LogRequest) -> Result<(), Failure> {
    let path = &req.log;
    let mut opt = OfflineOptions::default();
    if let Some(t) = req.fault_at {
        opt.injection = InjectionTime::At(t);
    }
    let loaded = match &req.campaign {
        Some(file) => Some(campaign::load(file).map_err(|d| Failure::diagnostics(&d))?),
        None => None,
    };
    if let Some(c) = &loaded {
        opt.densities = c.densities.clone();
        opt.mitigations = c.mitigations.clone();
        opt.elos = c.elos.clone();
        opt.assessment = c.assessment.clone();
    }
    let flight = offline::read_log_flight(path).map_err(|e| Failure::invalid(e.to_string()))?;
    let own = flight.own.as_ref();
    let (k, source) = log_penalty(req, loaded.as_ref(), own);
    opt.penalty = k;
    // rflysat's own ULog states the vehicle's mass (the fall energy's); other logs get the
    // data set's quadrotor.
    let mass_from_log = own.and_then(|o| o.mass_kg);
    if let Some(m) = mass_from_log {
        opt.mass_kg = m;
    }
    let a = offline::assess_read_log(path, &flight, &opt)
        .map_err(|e| Failure::invalid(e.to_string()))?;
    if req.json {
        let s = serde_json::to_string(&a)
            .map_err(|e| Failure::infra(format!("cannot serialise the assessment: {e}")))?;
        return super::outln(&s);
    }
    let opt_s = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3} s"));
    let c = &a.case;
    let mut t = String::new();
    t.push_str(&format!("log            {} ({})\n", path.display(), a.kind));
    t.push_str(&format!(
        "recorded       {} samples, {:.3}…{:.3} s, DataFreq {} Hz{}\n",
        a.samples,
        a.start_t_s,
        a.end_t_s,
        a.rate_hz,
        if a.rows_source == "recorded" {
            " (the flight's own assessment rows)"
        } else {
            ""
        }
    ));
    t.push_str(&format!(
        "injection      {:.3} s ({}), inject index {}, exit index {}\n",
        a.injection_t_s, a.injection_source, a.inject_index, a.exit_index
    ));
    if let Some(case) = own.and_then(|o| o.case_id.as_deref()) {
        t.push_str(&format!("case           {case} (recorded in the log)\n"));
    }
    t.push_str(&format!(
        "fall           {}{} (index {}, at {}, {} after injection), FallVel {} m/s, E {} J (mass {} kg{})\n",
        if c.is_fall { "yes" } else { "no" },
        c.fall_rule
            .as_ref()
            .map(|r| format!(" by the {r} rule"))
            .unwrap_or_default(),
        a.fall_index,
        opt_s(c.fall_time_s),
        opt_s(c.fall_time_since_injection_s),
        c.fall_vel_mps,
        c.fall_energy_j,
        opt.mass_kg,
        if mass_from_log.is_some() {
            ", recorded in the log"
        } else {
            ", the data set's quadrotor"
        }
    ));
    if let (Some(v), Some(e)) = (c.impact_speed_mps, c.impact_energy_j) {
        t.push_str(&format!("impact         {v:.2} m/s, {e} J\n"));
    }
    t.push_str(&format!(
        "status         {}\n",
        c.status_after_fault.as_deref().unwrap_or("-")
    ));
    t.push_str(&format!(
        "profust        score {} level {} (crash score {})\n",
        c.safety_score, c.safety_level, c.crash_score
    ));
    let from = source.text();
    t.push_str(&format!(
        "P_crash        {:.6} (penalty k {} from {from}, eta {})\n",
        c.p_crash, c.penalty_k, c.eta
    ));
    for m in &c.mtbf_required_h {
        t.push_str(&format!(
            "MTBF required  {:<16} rho {:.6} /m2, P_mit {}: {:.1} h\n",
            m.district, m.density_per_m2, m.mitigation, m.hours
        ));
    }
    t.push_str(&format!(
        "FMEA           O {} S {} D {}, RPN {} ({})\n",
        c.fmea.o, c.fmea.s, c.fmea.d, c.fmea.rpn, c.fmea.effect
    ));
    out(&t)
}

/// Replay the public data set through the profust reference protocol: a table, or JSON lines.
pub fn assess_dataset(dir: &Path, rule: &FallRule, json: bool) -> Result<(), Failure> {
    let rows = dataset::replay_dataset(dir, rule).map_err(|e| Failure::invalid(e.to_string()))?;
    let mut text = String::new();
    if json {
        for r in &rows {
            let s = serde_json::to_string(r)
                .map_err(|e| Failure::infra(format!("cannot serialise a row: {e}")))?;
            text.push_str(&format!("{s}\n"));
        }
    } else {
        text.push_str(&format!(
            "{:<5} {:<6} {:>5} {:>8} {:>7} {:>6} {:>8} {:>6} {:<11} {}\n",
            "set",
            "case",
            "N",
            "DataFreq",
            "inject",
            "fall",
            "E_J",
            "score",
            "level",
            "ended_by_fall"
        ));
        for r in &rows {
            text.push_str(&format!(
                "{:<5} {:<6} {:>5} {:>8} {:>7} {:>6} {:>8} {:>6} {:<11} {}\n",
                r.set,
                r.case,
                r.rows,
                r.data_freq,
                r.inject_index,
                r.fall_index,
                r.fall_energy_j,
                r.score,
                r.level.as_str(),
                if r.ended_by_fall { "yes" } else { "no" }
            ));
        }
    }
    out(&text)
}

/// Assess reference JSON lines from `input` (`-` = standard input) and print one JSON object
/// per line; any bad line is reported (FILE:LINE:COL) and nothing is printed.
pub fn assess_profust(input: &Path) -> Result<(), Failure> {
    let from_stdin = input.as_os_str() == "-";
    let name = if from_stdin {
        Path::new("<stdin>")
    } else {
        input
    };
    let mut text = String::new();
    let read = if from_stdin {
        std::io::stdin().read_to_string(&mut text).map(|_| ())
    } else {
        std::fs::File::open(input).and_then(|mut f| f.read_to_string(&mut text).map(|_| ()))
    };
    read.map_err(|e| Failure::infra(format!("{}: cannot read: {e}", name.display())))?;
    let lines = assess_lines(name, &text).map_err(|d| Failure::diagnostics(&d))?;
    let mut all = String::new();
    for line in lines {
        all.push_str(&line);
        all.push('\n');
    }
    out(&all)
}

/// Assesses every non-blank line, returning the output lines, or a diagnostic per bad line.
pub fn assess_lines(file: &Path, text: &str) -> Result<Vec<String>, Vec<Diagnostic>> {
    let mut outputs = Vec::new();
    let mut diagnostics = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match assess_line(line) {
            Ok(json) => outputs.push(json),
            Err((col, message)) => diagnostics.push(Diagnostic::new(file, i + 1, col, message)),
        }
    }
    if diagnostics.is_empty() {
        Ok(outputs)
    } else {
        Err(diagnostics)
    }
}

/// One line: parse, assess, serialise. Errors carry the 1-based column and a message.
fn assess_line(line: &str) -> Result<String, (usize, String)> {
    let input: ProfustInput = serde_json::from_str(line).map_err(|e| {
        let message = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = message
            .strip_suffix(&suffix)
            .unwrap_or(&message)
            .to_string();
        (e.column(), message)
    })?;
    let output = profust::assess(&input).map_err(|e| (1, e.to_string()))?;
    serde_json::to_string(&output).map_err(|e| (1, format!("cannot serialise the result: {e}")))
}
