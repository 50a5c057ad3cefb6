//! Campaigns: the YAML file users write (`campaigns/README.md` documents it), its validation,
//! and its expansion into [`Case`]s plus the campaign-level data the runner and reports need.
//!
//! ```text
//! YAML ──serde-saphyr──▶ file::CampaignFile ──expand::resolve──▶ Campaign { cases, … }
//! ```

mod expand;
pub mod file;
pub mod hash;
pub mod legacy;
pub mod model;
pub mod px4_sitl;

pub use expand::{DEFAULT_MAX_TIME_S, MAX_CASES, all_trace_items};
pub use file::CampaignFile;
pub use hash::{HASH_HEX_LEN, canonical_flight_json, case_hash};
pub use model::{
    Assessment, Autopilot, CampaignCredibility, CredibilityMetric, CredibilitySettings, Criterion,
    Density, Elos, FallRule, FallRuleKind, Gates, HoverLimits, Indicator, MonteCarlo, Quantity,
    Reference, Rig, SafetyLevel, SearchSpec, TraceItem, Transport,
};

use crate::basics::diag::Diagnostic;
use crate::basics::yaml;
use crate::case::Case;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A validated, expanded campaign: cases to fly plus what the assessment and reports need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Campaign {
    pub name: String,
    pub id: String,
    pub description: String,
    /// The file it was loaded from.
    pub source: PathBuf,
    /// Name of the fault catalog the IDs were decoded with.
    pub catalog: String,
    pub requirements: Vec<TraceItem>,
    pub hazards: Vec<TraceItem>,
    /// Explicit cases first (file order), then the matrix (frames × faults × sequences × seeds).
    pub cases: Vec<Case>,
    /// Population densities (people/m²).
    pub densities: Vec<Density>,
    /// Mitigation factors P_mit.
    pub mitigations: Vec<f64>,
    pub elos: Elos,
    pub assessment: Assessment,
    pub gates: Gates,
    pub rigs: Vec<Rig>,
    /// Safety-margin searches, one per search × frame (`search:`).
    #[serde(default)]
    pub searches: Vec<SearchSpec>,
    /// Monte Carlo aggregation settings, if the campaign sets them (`monte_carlo:`).
    #[serde(default)]
    pub monte_carlo: Option<MonteCarlo>,
    /// Simulated-versus-real credibility, if the campaign names real logs (`credibility:`,
    /// case `real_log:`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub credibility: Option<CampaignCredibility>,
}

/// Load, validate and expand a campaign file. Every problem found is returned, each located
/// as `FILE:LINE:COL`. A YAML syntax error stops at the first one; type errors (unknown keys,
/// wrong types) are reported one per item, and the value and name checks run on the rest of
/// the file (what does not name a failed item).
pub fn load(path: &Path) -> Result<Campaign, Vec<Diagnostic>> {
    let text = yaml::read_text(path).map_err(|d| vec![d])?;
    parse_str(&text, path)
}

/// [`load`] on text already read; `path` names the file in diagnostics and locates sibling
/// `frames/` and relative catalog paths.
pub fn parse_str(text: &str, path: &Path) -> Result<Campaign, Vec<Diagnostic>> {
    let partial = match yaml::parse_all_partial::<CampaignFile>(
        text,
        path,
        &["name", "id"],
        &["faults", "sequences"],
    ) {
        Ok(file) => return expand::resolve(file, text, path),
        Err(p) => p,
    };
    let mut all = partial.errors;
    // The rest of the file, without the items that had type errors: its value and name
    // checks too, but nothing that names (or needs) a removed item — no "unknown fault X"
    // because the entry defining X was the one with the type error. Without `defaults` or
    // `frames` every case would be checked against settings the file does not have.
    let needs_all = ["defaults", "frames"];
    if let Some(rest) = partial.rest
        && !partial
            .removed_sections
            .iter()
            .any(|s| needs_all.contains(&s.as_str()))
        && let Err(more) = expand::resolve(rest, &partial.rest_text, path)
    {
        // Messages quote names in backticks (`gps`, case `C1`); a removed section may be
        // named bare (`without population`).
        let word_in = |m: &str, n: &str| {
            m.match_indices(n).any(|(i, _)| {
                let before = m[..i].chars().next_back();
                let after = m[i + n.len()..].chars().next();
                let word = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
                !word(before) && !word(after)
            })
        };
        let depends = |m: &str| {
            partial
                .removed_names
                .iter()
                .any(|n| m.contains(&format!("`{n}`")))
                || partial.removed_sections.iter().any(|s| word_in(m, s))
        };
        all.extend(more.into_iter().filter(|d| !depends(&d.message)));
    }
    let mut seen = std::collections::BTreeSet::new();
    all.retain(|d| seen.insert((d.line, d.col, d.message.clone())));
    all.sort_by_key(|d| (d.line, d.col));
    Err(all)
}

/// The JSON Schema of the campaign file format.
pub fn schema() -> schemars::Schema {
    schemars::schema_for!(CampaignFile)
}
