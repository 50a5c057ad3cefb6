//! Resolution and expansion: a parsed [`CampaignFile`] becomes a [`Campaign`] — names looked
//! up, faults decoded, sequences translated, the matrix expanded into cases — with every
//! problem collected as a located diagnostic.

mod analysis;
mod cases;
mod credibility;
mod faults;
mod rigs;
mod searches;
mod sequences;

use super::file::{
    CampaignFile, CaseDef, ClearDef, FaultDef, FrameRef, OnsetDef, SeedsDef, SequenceDef, StepDef,
    StepItem,
};
use super::legacy::{self, LegacyCmd};
use super::model::{
    Assessment, Autopilot, CampaignCredibility, Criterion, Density, Elos, Gates, HoverLimits, Rig,
    SearchSpec, TraceItem, Transport,
};
use super::{Campaign, hash};
use crate::basics::diag::Diagnostic;
use crate::basics::ids::sanitize;
use crate::basics::yaml::{self, At};
use crate::case::{Case, CaseFault, Mode, Rates, Site, Step, Trigger};
use crate::fault::{Catalog, FaultKind, KIND_NAMES, KindError, params};
use crate::frame::{self, Frame};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use analysis::*;
use cases::*;
use credibility::*;
use faults::*;
use rigs::*;
use searches::*;
use sequences::*;

/// Default hard limit on simulated time per case, s.
pub const DEFAULT_MAX_TIME_S: f64 = 120.0;
/// Most cases one campaign may expand to, counted over listed cases with their seeds, the
/// matrix and search flights (a guard against typos like `count: 1000000`).
pub const MAX_CASES: usize = 100_000;

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
    errors: Vec<Diagnostic>,
}

impl Ctx<'_> {
    fn err<T>(&mut self, at: &At<T>, m: impl Into<String>) {
        self.errors.push(at.diag(self.path, m));
    }
    /// [`Ctx::err`], unless the same message at the same place is already reported (a
    /// campaign-wide setting checked once per case).
    fn err_once<T>(&mut self, at: &At<T>, m: impl Into<String>) {
        let d = at.diag(self.path, m);
        if !self.errors.contains(&d) {
            self.errors.push(d);
        }
    }
    fn err_at(&mut self, line: usize, col: usize, m: impl Into<String>) {
        self.errors.push(Diagnostic::new(self.path, line, col, m));
    }
}

fn suggest<'a>(given: &str, names: impl IntoIterator<Item = &'a str> + Clone) -> String {
    let list: Vec<&str> = names.clone().into_iter().collect();
    let hint = yaml::closest(given, names)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default();
    if list.is_empty() {
        format!("{hint}: none are defined")
    } else {
        format!("{hint}: expected one of {}", list.join(", "))
    }
}

/// Resolve and expand a parsed campaign file.
pub fn resolve(file: CampaignFile, text: &str, path: &Path) -> Result<Campaign, Vec<Diagnostic>> {
    // Refuse a campaign too large to run before building (or allocating for) any case.
    check_case_budget(&file, path).map_err(|d| vec![d])?;
    let mut cx = Ctx {
        path,
        text,
        errors: Vec::new(),
    };
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    for (f, what) in [(&file.name, "name"), (&file.id, "id")] {
        if f.value.trim().is_empty() {
            cx.err(f, format!("campaign {what} must not be empty"));
        }
    }

    // Traceability.
    let mut trace_ids: BTreeSet<String> = BTreeSet::new();
    let mut requirements = Vec::new();
    let mut hazards = Vec::new();
    for (list, out) in [
        (&file.requirements, &mut requirements),
        (&file.hazards, &mut hazards),
    ] {
        for t in list {
            if !trace_ids.insert(t.value.id.clone()) {
                cx.err(
                    t,
                    format!("requirement/hazard id `{}` is defined twice", t.value.id),
                );
            }
            out.push(t.value.clone());
        }
    }

    // Defaults.
    let d = &file.defaults;
    let mode = d.mode.unwrap_or_default();
    let seed = d.seed.unwrap_or(1);
    let catalog_name = d
        .catalog
        .as_ref()
        .map(|c| c.value.clone())
        .unwrap_or_else(|| crate::fault::DEFAULT_CATALOG.to_string());
    let catalog = match Catalog::resolve(&catalog_name, dir) {
        Ok(c) => Some(c),
        Err(es) => {
            match &d.catalog {
                Some(at) if es.iter().all(|e| e.file == Path::new(&catalog_name)) => {
                    for e in es {
                        cx.err(at, e.message);
                    }
                }
                _ => cx.errors.extend(es),
            }
            None
        }
    };
    let rates = resolve_rates(&mut cx, d.rates.as_ref());
    let site = resolve_site(&mut cx, d.site.as_ref());
    let max_time_s = match &d.max_time_s {
        Some(t) => positive(&mut cx, t, "defaults.max_time_s"),
        None => DEFAULT_MAX_TIME_S,
    };

    // Frames.
    let mut frames: BTreeMap<String, std::sync::Arc<Frame>> = BTreeMap::new();
    let mut failed_frames: BTreeSet<String> = BTreeSet::new();
    for fr in &file.frames {
        let declared = match &fr.value {
            FrameRef::Name(n) => n.clone(),
            FrameRef::Inline(f) => f.name.clone(),
        };
        failed_frames.insert(declared.clone());
        let f = match &fr.value {
            FrameRef::Name(n) => match frame::find_frame(n, dir) {
                Ok(Some(f)) => f,
                Ok(None) => {
                    let names = frame::builtin_frame_names();
                    cx.err(
                        fr,
                        format!("unknown frame `{n}`{}", suggest(n, names.iter().copied())),
                    );
                    continue;
                }
                Err(e) => {
                    cx.errors.push(e);
                    continue;
                }
            },
            FrameRef::Inline(f) => {
                if let Err(m) = frame::validate_frame(f) {
                    let (line, col) = key_after(text, fr.line, &m).unwrap_or((fr.line, fr.col));
                    cx.err_at(line, col, format!("invalid frame `{}`: {m}", f.name));
                    continue;
                }
                (**f).clone()
            }
        };
        if frames.contains_key(&f.name) {
            cx.err(fr, format!("frame `{}` is listed twice", f.name));
        }
        failed_frames.remove(&declared);
        frames.insert(f.name.clone(), std::sync::Arc::new(f));
    }

    // Faults.
    let mut faults: BTreeMap<String, FaultTemplate> = BTreeMap::new();
    for (name, def) in &file.faults {
        if let Some(t) = resolve_fault(&mut cx, name, def, catalog.as_ref(), &trace_ids) {
            faults.insert(name.clone(), t);
        }
    }

    // Sequences.
    let mut sequences: BTreeMap<String, SequenceTemplate> = BTreeMap::new();
    for (name, def) in &file.sequences {
        if let Some(s) = resolve_sequence(&mut cx, def, catalog.as_ref()) {
            sequences.insert(name.clone(), s);
        }
    }

    // Rigs.
    let rigs = resolve_rigs(&mut cx, &file.rigs, &rates);
    if let Some(p) = &d.params {
        cases::check_params(&mut cx, p, &p.value, "defaults");
    }

    // Cases.
    let shared = Shared {
        frames: &frames,
        failed_frames: &failed_frames,
        faults: &faults,
        sequences: &sequences,
        declared_sequences: file.sequences.keys().cloned().collect(),
        declared_faults: file.faults.keys().cloned().collect(),
        rates: &rates,
        site: &site,
        rigs: &rigs,
        trace_ids: &trace_ids,
        dir,
        params: d.params.as_ref(),
        found_frames: Default::default(),
        frame_json: Default::default(),
        parts: Default::default(),
    };
    let mut cases: Vec<Case> = Vec::new();
    let mut ids: BTreeSet<String> = BTreeSet::new();
    for c in &file.cases {
        if !ids.insert(c.value.id.value.clone()) {
            cx.err(
                &c.value.id,
                format!("duplicate case id `{}`", c.value.id.value),
            );
            continue;
        }
        if c.value.id.value.trim().is_empty() {
            cx.err(&c.value.id, "case id must not be empty");
            continue;
        }
        let Some(seeds_at) = &c.value.seeds else {
            if let Some(case) = build_explicit(&mut cx, &shared, c, None, mode, seed, max_time_s) {
                cases.push(case);
            }
            continue;
        };
        if c.value.seed.is_some() {
            cx.err(seeds_at, "a case takes `seed` or `seeds`, not both");
        }
        for s in resolve_seeds(&mut cx, Some(seeds_at), seed, "seeds") {
            let id = format!("{}-s{s}", c.value.id.value);
            if !ids.insert(id.clone()) {
                cx.err(
                    &c.value.id,
                    format!("duplicate case id `{id}` (from `seeds`)"),
                );
                continue;
            }
            if let Some(case) =
                build_explicit(&mut cx, &shared, c, Some((id, s)), mode, seed, max_time_s)
            {
                cases.push(case);
            }
        }
    }
    if let Some(m) = &file.matrix {
        // Without `matrix.frames` the matrix flies every frame the campaign declares.
        let declared: Vec<At<String>> = file
            .frames
            .iter()
            .map(|f| At {
                value: match &f.value {
                    FrameRef::Name(n) => n.clone(),
                    FrameRef::Inline(fr) => fr.name.clone(),
                },
                line: f.line,
                col: f.col,
                bytes: None,
            })
            .collect();
        let frames = m.value.frames.as_deref().unwrap_or(&declared);
        expand_matrix(
            &mut cx, &shared, m, frames, mode, seed, max_time_s, &mut ids, &mut cases,
        );
    }
    let searches = resolve_searches(&mut cx, &shared, &file.search, mode, seed, max_time_s);
    if file.cases.is_empty() && file.matrix.is_none() && file.search.is_empty() {
        cx.err_at(
            1,
            1,
            "no cases: expected a `cases` list, a `matrix` or a `search`",
        );
    }

    // Campaign-level data.
    let densities = resolve_population(&mut cx, &file);
    let mut mitigations = Vec::new();
    for m in &file.mitigations {
        if !(m.value.is_finite() && (0.0..1.0).contains(&m.value)) {
            cx.err(
                m,
                format!(
                    "mitigation {} out of range: expected 0 <= P_mit < 1",
                    m.value
                ),
            );
        }
        mitigations.push(m.value);
    }
    // A population without `mitigations` is flown unmitigated (P_mit = 0), so the required MTBF
    // (Eq. 6) and the ELOS verdict come of it rather than an empty table read as a pass.
    if mitigations.is_empty() && !densities.is_empty() {
        mitigations.push(0.0);
    }
    let elos = match &file.elos {
        Some(e) => {
            for m in e.value.range_problems() {
                cx.err(e, m);
            }
            e.value.clone()
        }
        None => Elos::default(),
    };
    let assessment = match &file.assessment {
        Some(a) => {
            for m in a.value.range_problems() {
                cx.err(a, m);
            }
            a.value.clone()
        }
        None => Assessment::default(),
    };
    let gates = match &file.gates {
        Some(g) => {
            for m in g.value.range_problems() {
                cx.err(g, m);
            }
            g.value.clone()
        }
        None => Gates::default(),
    };

    let credibility = resolve_credibility(&mut cx, &file, &cases);

    if !cx.errors.is_empty() {
        let mut seen = BTreeSet::new();
        let mut errs: Vec<Diagnostic> = cx
            .errors
            .into_iter()
            .filter(|e| seen.insert((e.line, e.col, e.message.clone())))
            .collect();
        errs.sort_by_key(|e| (e.line, e.col));
        return Err(errs);
    }
    Ok(Campaign {
        name: file.name.value,
        id: file.id.value,
        description: file.description,
        source: path.to_path_buf(),
        catalog: catalog.map(|c| c.name).unwrap_or(catalog_name),
        requirements,
        hazards,
        cases,
        densities,
        mitigations,
        elos,
        assessment,
        gates,
        rigs,
        searches,
        monte_carlo: file.monte_carlo.map(|m| m.value),
        credibility,
    })
}

/// Line and column of the first `KEY:` at or after `from_line`, where KEY is the leading
/// identifier of a validation message (`mass_kg must ...`): points inline-frame errors at
/// the offending field.
fn key_after(text: &str, from_line: usize, message: &str) -> Option<(usize, usize)> {
    let key: String = message
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    if key.is_empty() {
        return None;
    }
    text.lines()
        .enumerate()
        .skip(from_line.saturating_sub(1))
        .take(200)
        .find_map(|(i, l)| {
            let t = l.trim_start().trim_start_matches("- ").trim_start();
            let rest = t.strip_prefix(key.as_str())?;
            rest.trim_start()
                .starts_with(':')
                .then(|| (i + 1, l.chars().count() - t.chars().count() + 1))
        })
}

fn positive(cx: &mut Ctx, t: &At<f64>, what: &str) -> f64 {
    if !(t.value.is_finite() && t.value > 0.0) {
        cx.err(
            t,
            format!(
                "{what} must be a positive number of seconds, got {}",
                t.value
            ),
        );
    }
    t.value
}

/// The traceability items of a campaign, requirements first.
pub fn all_trace_items(c: &Campaign) -> impl Iterator<Item = &TraceItem> {
    c.requirements.iter().chain(c.hazards.iter())
}
