//! Fault catalogs: versioned data files mapping RflySim fault IDs to typed kinds.
//!
//! The same ID means different things in different RflySim builds, so catalogs are data
//! (`fault-catalog/*.yaml`), named by campaigns and recorded in reports. Two are shipped and
//! embedded in the binary: `rflysim-default` (paper + public data set) and `rflysim-2022-code`.

use super::FmeaInfo;
use super::decode::Decoder;
use super::{FaultId, FaultKind, KIND_NAMES};
use crate::basics::diag::Diagnostic;
use crate::basics::yaml::{self, At, Scalar};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The catalogs shipped in `fault-catalog/`, embedded in the binary.
const BUILTIN: &[(&str, &str)] = &[
    (
        "rflysim-default",
        include_str!("../../fault-catalog/rflysim-default.yaml"),
    ),
    (
        "rflysim-2022-code",
        include_str!("../../fault-catalog/rflysim-2022-code.yaml"),
    ),
];

/// The catalog a campaign uses when it names none.
pub const DEFAULT_CATALOG: &str = "rflysim-default";

/// Documentation of one float parameter as the ID carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParamDoc {
    pub name: String,
    /// Unit (`1` for dimensionless).
    pub unit: String,
    pub doc: String,
}

/// One catalog entry: what an ID does and how its floats decode.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct CatalogEntry {
    pub id: FaultId,
    /// Upper-case hex spelling (`1E298`).
    pub hex: String,
    pub name: String,
    pub subsystem: String,
    /// The fault kind the decoder builds (see `FaultKind`).
    pub kind: String,
    pub decoder: Decoder,
    pub params: Vec<ParamDoc>,
    /// Penalty factor k for P_crash (paper Eq. 5).
    pub penalty_k: f64,
    pub fmea: FmeaInfo,
    /// FMEA row to use instead when the decoded effects include this kind (e.g. a GPS ID
    /// whose floats degrade the fix is a "satellite search failed", not interference).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub fmea_by_effect: BTreeMap<String, FmeaInfo>,
    /// PX4 MAV_CMD_INJECT_FAILURE `[unit, type, instance]` for rigs that inject in the autopilot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub px4_failure: Option<[u16; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
}

impl CatalogEntry {
    /// The FMEA info for a decoded effect list (`fmea_by_effect` first, then `fmea`).
    pub fn fmea_for(&self, effects: &[FaultKind]) -> FmeaInfo {
        effects
            .iter()
            .find_map(|e| self.fmea_by_effect.get(e.name()))
            .unwrap_or(&self.fmea)
            .clone()
    }
}

/// A loaded catalog.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct Catalog {
    pub name: String,
    pub description: String,
    /// Where the mapping comes from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Entries sorted by ID.
    pub entries: Vec<CatalogEntry>,
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct CatalogFile {
    name: At<String>,
    description: String,
    #[serde(default)]
    source: Option<String>,
    entries: Vec<At<EntryFile>>,
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct EntryFile {
    id: At<Scalar>,
    name: String,
    subsystem: String,
    kind: At<String>,
    decoder: Decoder,
    #[serde(default)]
    params: Vec<ParamDoc>,
    #[serde(default)]
    penalty_k: Option<f64>,
    fmea: FmeaInfo,
    #[serde(default)]
    fmea_by_effect: BTreeMap<String, FmeaInfo>,
    #[serde(default)]
    px4_failure: Option<[u16; 3]>,
    #[serde(default)]
    notes: Option<String>,
}

impl Catalog {
    /// Names of the catalogs shipped in the binary.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// The text of a shipped catalog, by name (what its digest is taken of).
    pub fn builtin_text(name: &str) -> Option<&'static str> {
        BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
    }

    /// A shipped catalog by name. Each is parsed once per process (every campaign that
    /// names one would otherwise re-parse its YAML) and handed out as a copy.
    pub fn builtin(name: &str) -> Option<Catalog> {
        static PARSED: std::sync::OnceLock<Vec<Option<Catalog>>> = std::sync::OnceLock::new();
        let parsed = PARSED.get_or_init(|| {
            BUILTIN
                .iter()
                .map(|(n, text)| {
                    Catalog::parse_str(
                        text,
                        Path::new(&format!("<builtin>/fault-catalog/{n}.yaml")),
                    )
                    .ok()
                })
                .collect()
        });
        let i = BUILTIN.iter().position(|(n, _)| *n == name)?;
        parsed[i].clone()
    }

    /// Read and check a catalog file.
    pub fn load(path: &Path) -> Result<Catalog, Vec<Diagnostic>> {
        let text = yaml::read_text(path).map_err(|d| vec![d])?;
        Catalog::parse_str(&text, path)
    }

    /// A catalog by built-in name, or by file path (relative paths against `base_dir`, then
    /// the working directory).
    pub fn resolve(
        name_or_path: &str,
        base_dir: Option<&Path>,
    ) -> Result<Catalog, Vec<Diagnostic>> {
        if let Some(c) = Catalog::builtin(name_or_path) {
            return Ok(c);
        }
        let p = Path::new(name_or_path);
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(b) = base_dir
            && p.is_relative()
        {
            candidates.push(b.join(p));
        }
        candidates.push(p.to_path_buf());
        match candidates.into_iter().find(|c| c.is_file()) {
            Some(c) => Catalog::load(&c),
            None => Err(vec![Diagnostic::new(
                p,
                1,
                1,
                format!(
                    "no catalog `{name_or_path}`: expected a built-in name ({}) or a catalog file",
                    Catalog::builtin_names().join(", ")
                ),
            )]),
        }
    }

    /// Parse and check catalog YAML (every entry's decoder must fit its kind).
    pub fn parse_str(text: &str, path: &Path) -> Result<Catalog, Vec<Diagnostic>> {
        let file: CatalogFile = yaml::parse(text, path).map_err(|d| vec![d])?;
        let mut errors = Vec::new();
        let mut entries: Vec<CatalogEntry> = Vec::new();
        for e in file.entries {
            let at = (e.line, e.col);
            let e = e.value;
            let id = match crate::fault::FaultId::from_yaml(&e.id, text) {
                Ok(id) => id,
                Err(m) => {
                    errors.push(e.id.diag(path, m));
                    continue;
                }
            };
            if entries.iter().any(|x| x.id == id) {
                errors.push(e.id.diag(
                    path,
                    format!("fault ID {id} ({}) is listed twice", id.hex()),
                ));
                continue;
            }
            if !KIND_NAMES.contains(&e.kind.value.as_str()) {
                let hint = yaml::closest(&e.kind.value, KIND_NAMES.iter().copied())
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                errors.push(e.kind.diag(
                    path,
                    format!(
                        "unknown fault kind `{}`{hint}: expected one of {}",
                        e.kind.value,
                        KIND_NAMES.join(", ")
                    ),
                ));
                continue;
            }
            if let Err(m) = e.decoder.decode(&e.kind.value, &e.decoder.sample_floats()) {
                errors.push(Diagnostic::new(
                    path,
                    at.0,
                    at.1,
                    format!("fault ID {id}: {m}"),
                ));
                continue;
            }
            let penalty_k = match e.penalty_k {
                Some(k) if (0.0..1.0).contains(&k) => k,
                Some(k) => {
                    errors.push(Diagnostic::new(
                        path,
                        at.0,
                        at.1,
                        format!("fault ID {id}: penalty_k {k} out of range: expected 0 <= k < 1"),
                    ));
                    continue;
                }
                None => e
                    .decoder
                    .decode(&e.kind.value, &e.decoder.sample_floats())
                    .ok()
                    .and_then(|k| k.first().map(FaultKind::default_penalty_k))
                    .unwrap_or(0.6),
            };
            for (k, f) in std::iter::once((&String::new(), &e.fmea)).chain(e.fmea_by_effect.iter())
            {
                if !k.is_empty() && !KIND_NAMES.contains(&k.as_str()) {
                    errors.push(Diagnostic::new(
                        path,
                        at.0,
                        at.1,
                        format!("fault ID {id}: fmea_by_effect names unknown kind `{k}`"),
                    ));
                }
                for r in [f.occurrence, f.detection].into_iter().flatten() {
                    if !(1..=5).contains(&r) {
                        errors.push(Diagnostic::new(
                            path,
                            at.0,
                            at.1,
                            format!("fault ID {id}: FMEA rating {r} out of range: expected 1 to 5"),
                        ));
                    }
                }
            }
            entries.push(CatalogEntry {
                id,
                hex: id.hex(),
                name: e.name,
                subsystem: e.subsystem,
                kind: e.kind.value,
                decoder: e.decoder,
                params: e.params,
                penalty_k,
                fmea: e.fmea,
                fmea_by_effect: e.fmea_by_effect,
                px4_failure: e.px4_failure,
                notes: e.notes,
            });
        }
        if file.name.value.trim().is_empty() {
            errors.push(file.name.diag(path, "catalog name must not be empty"));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        entries.sort_by_key(|e| e.id);
        Ok(Catalog {
            name: file.name.value,
            description: file.description,
            source: file.source,
            entries,
        })
    }

    /// The entry for an ID.
    pub fn lookup(&self, id: FaultId) -> Option<&CatalogEntry> {
        self.entries.iter().find(|e| e.id == id)
    }

    /// Decode an ID's floats into typed kinds, with the entry that did it.
    pub fn decode(
        &self,
        id: FaultId,
        floats: &[f64],
    ) -> Result<(Vec<FaultKind>, &CatalogEntry), String> {
        let entry = self.lookup(id).ok_or_else(|| {
            format!(
                "unknown fault ID {id} ({}) in catalog `{}`: expected one of {}",
                id.hex(),
                self.name,
                self.entries
                    .iter()
                    .map(|e| e.id.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        let kinds = entry
            .decoder
            .decode(&entry.kind, floats)
            .map_err(|m| format!("fault ID {id} ({}, {}): {m}", entry.hex, entry.name))?;
        Ok((kinds, entry))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_catalogs_load() {
        for n in Catalog::builtin_names() {
            let text = BUILTIN.iter().find(|(m, _)| *m == n).unwrap().1;
            if let Err(e) = Catalog::parse_str(text, Path::new(n)) {
                panic!(
                    "{n}: {}",
                    e.iter()
                        .map(|d| d.to_string())
                        .collect::<Vec<_>>()
                        .join("\n")
                );
            }
        }
    }
}
