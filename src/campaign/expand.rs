//! Resolution and expansion: a parsed [`CampaignFile`] becomes a [`Campaign`] — names looked
//! up, faults decoded, sequences translated, the matrix expanded into cases — with every
//! problem collected as a located diagnostic.

use super::file::{
    CampaignFile, CaseDef, ClearDef, FaultDef, FrameRef, OnsetDef, SeedsDef, SequenceDef, StepDef,
};
use super::legacy::{self, LegacyCmd};
use super::model::{
    Assessment, CampaignCredibility, Criterion, Density, Elos, Gates, HoverLimits, Rig, SearchSpec,
    TraceItem, Transport,
};
use super::yaml::{self, At};
use super::{Campaign, hash};
use crate::case::{Case, CaseFault, FmeaInfo, Mode, Rates, Site, Step, Trigger};
use crate::diag::Diagnostic;
use crate::fault::{Catalog, FaultKind, KIND_NAMES};
use crate::frame::{self, Frame};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Default hard limit on simulated time per case, s.
pub const DEFAULT_MAX_TIME_S: f64 = 120.0;
/// Most cases one campaign may expand to (a guard against typos like `count: 1e9`).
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
    fn err_at(&mut self, line: usize, col: usize, m: impl Into<String>) {
        self.errors.push(Diagnostic::new(self.path, line, col, m));
    }
}

/// A named fault, decoded but with onset/clear not yet tied to a sequence.
struct FaultTemplate {
    fault: CaseFault,
    onset: Option<At<OnsetDef>>,
    clear: Option<ClearDef>,
    traces: Vec<String>,
    line: usize,
    col: usize,
}

enum SeqStep {
    Plain(Step),
    InjectNamed(String, usize, usize),
    ClearNamed(String, usize, usize),
    InjectImplicit(usize),
}

struct SequenceTemplate {
    steps: Vec<SeqStep>,
    implicit: Vec<CaseFault>,
    legacy: Option<String>,
    wait_s: f64,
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
    let mut frames: BTreeMap<String, Frame> = BTreeMap::new();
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
        frames.insert(f.name.clone(), f);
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
    let rigs = resolve_rigs(&mut cx, &file.rigs);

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
        expand_matrix(
            &mut cx, &shared, m, mode, seed, max_time_s, &mut ids, &mut cases,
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
    let elos = match &file.elos {
        Some(e) => {
            check_elos(&mut cx, e);
            e.value.clone()
        }
        None => Elos::default(),
    };
    let assessment = match &file.assessment {
        Some(a) => {
            check_assessment(&mut cx, a);
            a.value.clone()
        }
        None => Assessment::default(),
    };
    let gates = match &file.gates {
        Some(g) => {
            check_gates(&mut cx, g);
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

/// The campaign's `credibility:` block and the cases' `real_log:` entries: the real log of
/// every case that has one (a case's own entry, else the block's `{id}` pattern). `None`
/// when the campaign names no real log at all.
fn resolve_credibility(
    cx: &mut Ctx,
    file: &CampaignFile,
    cases: &[Case],
) -> Option<CampaignCredibility> {
    let settings = file.credibility.as_ref().map(|c| {
        let v = &c.value;
        if !(v.threshold_percent.is_finite() && v.threshold_percent > 0.0) {
            cx.err(
                c,
                format!(
                    "credibility.threshold_percent {} must be a positive percentage",
                    v.threshold_percent
                ),
            );
        }
        if !(v.mapping_coefficient.is_finite() && v.mapping_coefficient > 0.0) {
            cx.err(
                c,
                format!(
                    "credibility.mapping_coefficient {} must be positive",
                    v.mapping_coefficient
                ),
            );
        }
        if v.from_s.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
            cx.err(
                c,
                format!(
                    "credibility.from_s {:?} must be a time in s since the arm (>= 0)",
                    v.from_s
                ),
            );
        }
        if v.real_log.as_ref().is_some_and(|p| p.trim().is_empty()) {
            cx.err(c, "credibility.real_log must not be empty");
        }
        v.clone()
    });
    let own: Vec<(&str, bool, &At<String>)> = file
        .cases
        .iter()
        .filter_map(|c| {
            let v = &c.value;
            v.real_log
                .as_ref()
                .map(|p| (v.id.value.as_str(), v.seeds.is_some(), p))
        })
        .collect();
    for (_, _, p) in &own {
        if p.value.trim().is_empty() {
            cx.err(*p, "real_log must not be empty");
        }
    }
    if settings.is_none() && own.is_empty() {
        return None;
    }
    let settings = settings.unwrap_or_default();
    let mut real_logs = std::collections::BTreeMap::new();
    for case in cases {
        let mine = own.iter().find(|(id, seeded, _)| {
            case.id == *id
                || (*seeded
                    && case
                        .id
                        .strip_prefix(*id)
                        .is_some_and(|r| r.starts_with("-s")))
        });
        let log = match (mine, &settings.real_log) {
            (Some((_, _, p)), _) => Some(p.value.clone()),
            (None, Some(pattern)) => Some(pattern.replace("{id}", &case.id)),
            (None, None) => None,
        };
        if let Some(l) = log {
            real_logs.insert(case.id.clone(), l);
        }
    }
    Some(CampaignCredibility {
        settings,
        real_logs,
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

fn resolve_rates(cx: &mut Ctx, r: Option<&At<super::file::RatesDef>>) -> Rates {
    let mut rates = Rates::default();
    let Some(r) = r else { return rates };
    let v = &r.value;
    for (slot, given, name) in [
        (&mut rates.physics_hz, v.physics_hz, "physics_hz"),
        (&mut rates.rate_loop_hz, v.rate_loop_hz, "rate_loop_hz"),
        (
            &mut rates.attitude_loop_hz,
            v.attitude_loop_hz,
            "attitude_loop_hz",
        ),
        (
            &mut rates.position_loop_hz,
            v.position_loop_hz,
            "position_loop_hz",
        ),
        (&mut rates.trace_hz, v.trace_hz, "trace_hz"),
    ] {
        if let Some(g) = given {
            *slot = g;
            if !(g.is_finite() && g > 0.0 && g <= 100_000.0) {
                cx.err(
                    r,
                    format!("rates.{name} must be a positive rate in Hz (at most 100000), got {g}"),
                );
            }
        }
    }
    if rates.rate_loop_hz > rates.physics_hz
        || rates.attitude_loop_hz > rates.physics_hz
        || rates.position_loop_hz > rates.physics_hz
        || rates.trace_hz > rates.physics_hz
    {
        cx.err(r, "rates: no loop or trace may run faster than physics_hz");
    }
    rates
}

fn resolve_site(cx: &mut Ctx, s: Option<&At<super::file::SiteDef>>) -> Site {
    let mut site = Site::default();
    let Some(s) = s else { return site };
    let v = &s.value;
    if let Some(x) = v.lat_deg {
        site.lat_deg = x;
    }
    if let Some(x) = v.lon_deg {
        site.lon_deg = x;
    }
    if let Some(x) = v.alt_m {
        site.alt_m = x;
    }
    site.gravity_mps2 = v.gravity_mps2;
    if !(site.lat_deg.is_finite() && (-90.0..=90.0).contains(&site.lat_deg)) {
        cx.err(
            s,
            format!(
                "site.lat_deg {} out of range: expected -90 to 90",
                site.lat_deg
            ),
        );
    }
    if !(site.lon_deg.is_finite() && (-180.0..=180.0).contains(&site.lon_deg)) {
        cx.err(
            s,
            format!(
                "site.lon_deg {} out of range: expected -180 to 180",
                site.lon_deg
            ),
        );
    }
    if !(site.alt_m.is_finite() && (-500.0..=10_000.0).contains(&site.alt_m)) {
        cx.err(
            s,
            format!(
                "site.alt_m {} out of range: expected -500 to 10000 m",
                site.alt_m
            ),
        );
    }
    if let Some(g) = site.gravity_mps2
        && !(g.is_finite() && (9.0..=10.5).contains(&g))
    {
        cx.err(
            s,
            format!("site.gravity_mps2 {g} out of range: expected 9 to 10.5 m/s^2"),
        );
    }
    site
}

fn resolve_fault(
    cx: &mut Ctx,
    name: &str,
    def: &At<FaultDef>,
    catalog: Option<&Catalog>,
    trace_ids: &BTreeSet<String>,
) -> Option<FaultTemplate> {
    let f = &def.value;
    let base = match (&f.id, &f.kind) {
        (Some(_), Some(k)) => {
            cx.err(
                k,
                format!("fault `{name}`: give either `id` or `kind`, not both"),
            );
            return None;
        }
        (Some(idv), None) => {
            if f.with.is_some() {
                cx.err(def, format!("fault `{name}`: `with` goes with `kind`; an `id` fault takes `params` (floats)"));
                return None;
            }
            let id = match yaml::fault_id(idv, cx.text) {
                Ok(id) => id,
                Err(m) => {
                    cx.err(idv, m);
                    return None;
                }
            };
            let catalog = catalog?;
            match catalog.decode(id, &f.params) {
                Ok((effects, entry)) => {
                    let fmea = entry.fmea_for(&effects);
                    CaseFault {
                        id: Some(id),
                        name: entry.name.clone(),
                        effects,
                        raw_params: f.params.clone(),
                        onset: Trigger::AtStep,
                        clear: Trigger::Never,
                        penalty_k: entry.penalty_k,
                        fmea,
                        px4_failure: entry.px4_failure,
                    }
                }
                Err(m) => {
                    let at_params = catalog.lookup(id).is_some();
                    if at_params {
                        cx.err(def, format!("fault `{name}`: {m}"));
                    } else {
                        cx.err(idv, format!("fault `{name}`: {m}"));
                    }
                    return None;
                }
            }
        }
        (None, Some(k)) => {
            if !f.params.is_empty() {
                cx.err(def, format!("fault `{name}`: `params` (floats) go with `id`; a `kind` fault takes named parameters under `with`"));
                return None;
            }
            let kind = build_kind(cx, name, k, f.with.as_ref())?;
            CaseFault {
                id: None,
                name: kind.name().to_string(),
                effects: vec![kind.clone()],
                raw_params: vec![],
                onset: Trigger::AtStep,
                clear: Trigger::Never,
                penalty_k: kind.default_penalty_k(),
                fmea: FmeaInfo {
                    component: kind
                        .sensor()
                        .map(|s| s.name().to_string())
                        .unwrap_or_else(|| kind.name().to_string()),
                    failure_mode: kind.name().replace('_', " "),
                    ..FmeaInfo::default()
                },
                px4_failure: None,
            }
        }
        (None, None) => {
            cx.err(
                def,
                format!(
                    "fault `{name}`: expected `id` (a catalog fault ID) or `kind` (a fault kind)"
                ),
            );
            return None;
        }
    };
    let mut fault = base;
    if let Some(n) = &f.name {
        fault.name = n.clone();
    }
    if let Some(k) = &f.penalty_k {
        if k.value.is_finite() && (0.0..1.0).contains(&k.value) {
            fault.penalty_k = k.value;
        } else {
            cx.err(
                k,
                format!("penalty_k {} out of range: expected 0 <= k < 1", k.value),
            );
        }
    }
    if let Some(o) = &f.fmea {
        let v = &o.value;
        if let Some(c) = &v.component {
            fault.fmea.component = c.clone();
        }
        if let Some(m) = &v.failure_mode {
            fault.fmea.failure_mode = m.clone();
        }
        for (r, what) in [(v.occurrence, "occurrence"), (v.detection, "detection")] {
            if let Some(r) = r
                && !(1..=5).contains(&r)
            {
                cx.err(
                    o,
                    format!("fmea.{what} {r} out of range: expected a rating 1 to 5"),
                );
            }
        }
        if v.occurrence.is_some() {
            fault.fmea.occurrence = v.occurrence;
            fault.fmea.occurrence_from_campaign = true;
        }
        if v.detection.is_some() {
            fault.fmea.detection = v.detection;
            fault.fmea.detection_from_campaign = true;
        }
        if let Some(m) = v.mtbf_h {
            if m.is_finite() && m > 0.0 {
                fault.fmea.mtbf_h = Some(m);
            } else {
                cx.err(
                    o,
                    format!("fmea.mtbf_h {m} must be a positive number of hours"),
                );
            }
        }
    }
    let clear = match (&f.clear, &f.duration_s) {
        (Some(c), Some(d)) => {
            cx.err(
                d,
                format!("fault `{name}`: give `clear` or `duration_s`, not both"),
            );
            let _ = c;
            None
        }
        (Some(c), None) => {
            match c.value {
                ClearDef::AtS(t) | ClearDef::AfterS(t) if !(t.is_finite() && t >= 0.0) => {
                    cx.err(
                        c,
                        format!("fault `{name}`: clear time {t} must be zero or positive seconds"),
                    );
                }
                _ => {}
            }
            Some(c.value.clone())
        }
        (None, Some(d)) => {
            if !(d.value.is_finite() && d.value > 0.0) {
                cx.err(
                    d,
                    format!("fault `{name}`: duration_s {} must be positive", d.value),
                );
            }
            Some(ClearDef::AfterS(d.value))
        }
        (None, None) => None,
    };
    if let Some(o) = &f.onset
        && let OnsetDef::AtS(t) = o.value
        && !(t.is_finite() && t >= 0.0)
    {
        cx.err(
            o,
            format!("fault `{name}`: onset time {t} must be zero or positive seconds"),
        );
    }
    let mut traces = Vec::new();
    for t in &f.traces {
        if !trace_ids.contains(&t.value) {
            cx.err(
                t,
                format!(
                    "unknown requirement/hazard `{}`{}",
                    t.value,
                    suggest(&t.value, trace_ids.iter().map(String::as_str))
                ),
            );
        }
        traces.push(t.value.clone());
    }
    Some(FaultTemplate {
        fault,
        onset: f.onset.clone(),
        clear,
        traces,
        line: def.line,
        col: def.col,
    })
}

/// A kind with named parameters: `{kind: <name>, ...with}` through serde, then a check that
/// every given parameter was used (so a typo is not silently dropped).
fn build_kind(
    cx: &mut Ctx,
    name: &str,
    k: &At<String>,
    with: Option<&At<serde_json::Value>>,
) -> Option<FaultKind> {
    if !KIND_NAMES.contains(&k.value.as_str()) {
        cx.err(
            k,
            format!(
                "fault `{name}`: unknown fault kind `{}`{}",
                k.value,
                suggest(&k.value, KIND_NAMES.iter().copied())
            ),
        );
        return None;
    }
    let mut obj = match with.map(|w| &w.value) {
        None | Some(serde_json::Value::Null) => serde_json::Map::new(),
        Some(serde_json::Value::Object(m)) => m.clone(),
        Some(_) => {
            if let Some(w) = with {
                cx.err(
                    w,
                    format!("fault `{name}`: `with` must be a mapping of the kind's parameters"),
                );
            }
            return None;
        }
    };
    let given: Vec<String> = obj.keys().cloned().collect();
    obj.insert("kind".into(), serde_json::Value::String(k.value.clone()));
    let at_line = with.map(|w| (w.line, w.col)).unwrap_or((k.line, k.col));
    match serde_json::from_value::<FaultKind>(serde_json::Value::Object(obj)) {
        Ok(kind) => {
            let used: Vec<String> = match serde_json::to_value(&kind) {
                Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
                _ => vec![],
            };
            for g in given {
                if !used.contains(&g) {
                    let hint =
                        yaml::closest(&g, used.iter().map(String::as_str).filter(|u| *u != "kind"))
                            .map(|c| format!(" (did you mean `{c}`?)"))
                            .unwrap_or_default();
                    cx.err_at(
                        at_line.0,
                        at_line.1,
                        format!(
                            "fault `{name}`: unknown parameter `{g}` for kind `{}`{hint}",
                            k.value
                        ),
                    );
                    return None;
                }
            }
            Some(kind)
        }
        Err(e) => {
            cx.err_at(
                at_line.0,
                at_line.1,
                format!("fault `{name}`: bad parameters for kind `{}`: {e}", k.value),
            );
            None
        }
    }
}

fn resolve_sequence(
    cx: &mut Ctx,
    def: &At<SequenceDef>,
    catalog: Option<&Catalog>,
) -> Option<SequenceTemplate> {
    let mut steps = Vec::new();
    let mut implicit = Vec::new();
    let mut wait_s = 0.0;
    let mut legacy_text = None;
    let start_errors = cx.errors.len();
    match &def.value {
        SequenceDef::Steps(list) => {
            if list.is_empty() {
                cx.err(def, "empty sequence: expected at least one step");
            }
            for s in list {
                let bad = |cx: &mut Ctx, m: String| cx.err(s, m);
                let finite3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
                let step = match &s.value {
                    StepDef::Arm => Step::Arm,
                    StepDef::Disarm => Step::Disarm,
                    StepDef::Land => Step::Land,
                    StepDef::Takeoff { alt_m } => {
                        if !(alt_m.is_finite() && *alt_m > 0.0) {
                            bad(
                                cx,
                                format!("takeoff alt_m {alt_m} must be a positive height in m"),
                            );
                        }
                        Step::Takeoff { alt_m: *alt_m }
                    }
                    StepDef::Goto { ned_m } => {
                        if !finite3(ned_m) {
                            bad(cx, "goto ned_m must be three finite numbers".into());
                        }
                        Step::Goto { ned_m: *ned_m }
                    }
                    StepDef::Velocity { ned_mps } => {
                        if !finite3(ned_mps) {
                            bad(cx, "velocity ned_mps must be three finite numbers".into());
                        }
                        Step::Velocity { ned_mps: *ned_mps }
                    }
                    StepDef::Wait { s: t } => {
                        if !(t.is_finite() && *t >= 0.0) {
                            bad(cx, format!("wait s {t} must be zero or positive seconds"));
                        }
                        wait_s += t;
                        Step::Wait { s: *t }
                    }
                    StepDef::WaitUntil {
                        condition,
                        timeout_s,
                    } => {
                        if !(timeout_s.is_finite() && *timeout_s > 0.0) {
                            bad(
                                cx,
                                format!(
                                    "wait_until timeout_s {timeout_s} must be positive seconds"
                                ),
                            );
                        }
                        Step::WaitUntil {
                            condition: condition.clone(),
                            timeout_s: *timeout_s,
                        }
                    }
                    StepDef::Inject { fault } => {
                        steps.push(SeqStep::InjectNamed(fault.clone(), s.line, s.col));
                        continue;
                    }
                    StepDef::Clear { fault } => {
                        steps.push(SeqStep::ClearNamed(fault.clone(), s.line, s.col));
                        continue;
                    }
                };
                steps.push(SeqStep::Plain(step));
            }
        }
        SequenceDef::Legacy(s) => {
            legacy_text = Some(s.clone());
            let quoted = def
                .source(cx.text)
                .is_some_and(|src| src.starts_with('"') || src.starts_with('\''));
            let col0 = def.col + usize::from(quoted);
            let place = |c: usize| (def.line, col0 + c - 1);
            match legacy::parse(s) {
                Err(e) => {
                    let (l, c) = place(e.col);
                    cx.err_at(l, c, format!("bad legacy sequence: {}", e.message));
                }
                Ok(cmds) => {
                    for cmd in cmds {
                        match cmd {
                            LegacyCmd::Wait(t) => {
                                wait_s += t;
                                steps.push(SeqStep::Plain(Step::Wait { s: t }));
                            }
                            LegacyCmd::Arm => steps.push(SeqStep::Plain(Step::Arm)),
                            LegacyCmd::Disarm => steps.push(SeqStep::Plain(Step::Disarm)),
                            LegacyCmd::Goto(p) => {
                                steps.push(SeqStep::Plain(Step::Goto { ned_m: p }))
                            }
                            LegacyCmd::Velocity(v) => {
                                steps.push(SeqStep::Plain(Step::Velocity { ned_mps: v }))
                            }
                            LegacyCmd::Land(p) => {
                                if let Some(p) = p {
                                    steps.push(SeqStep::Plain(Step::Goto { ned_m: p }));
                                }
                                steps.push(SeqStep::Plain(Step::Land));
                            }
                            LegacyCmd::Inject(list) => {
                                let Some(catalog) = catalog else { continue };
                                for (id, floats) in list {
                                    match catalog.decode(id, &floats) {
                                        Ok((effects, entry)) => {
                                            steps.push(SeqStep::InjectImplicit(implicit.len()));
                                            implicit.push(CaseFault {
                                                id: Some(id),
                                                name: entry.name.clone(),
                                                fmea: entry.fmea_for(&effects),
                                                effects,
                                                raw_params: floats,
                                                onset: Trigger::AtStep,
                                                clear: Trigger::Never,
                                                penalty_k: entry.penalty_k,
                                                px4_failure: entry.px4_failure,
                                            });
                                        }
                                        Err(m) => {
                                            let col = s
                                                .find(&id.0.to_string())
                                                .map(|b| s[..b].chars().count() + 1)
                                                .unwrap_or(1);
                                            let (l, c) = place(col);
                                            cx.err_at(l, c, format!("bad legacy sequence: {m}"));
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    (cx.errors.len() == start_errors).then_some(SequenceTemplate {
        steps,
        implicit,
        legacy: legacy_text,
        wait_s,
    })
}

fn resolve_rigs(cx: &mut Ctx, rigs: &[At<Rig>]) -> Vec<Rig> {
    let mut out: Vec<Rig> = Vec::new();
    for r in rigs {
        let v = &r.value;
        if out.iter().any(|o| o.name == v.name) {
            cx.err(r, format!("rig `{}` is defined twice", v.name));
        }
        match v.transport {
            Transport::Tcp | Transport::Udp => match &v.address {
                Some(a)
                    if a.rsplit_once(':')
                        .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok()) => {}
                Some(a) => cx.err(
                    r,
                    format!("rig `{}`: address `{a}` is not `host:port`", v.name),
                ),
                None => cx.err(
                    r,
                    format!(
                        "rig `{}`: transport {:?} needs `address: host:port`",
                        v.name, v.transport
                    ),
                ),
            },
            Transport::Serial => {
                if v.path.as_deref().is_none_or(str::is_empty) {
                    cx.err(
                        r,
                        format!(
                            "rig `{}`: transport serial needs `path` (e.g. /dev/ttyACM0)",
                            v.name
                        ),
                    );
                }
            }
        }
        if v.baud == 0 {
            cx.err(r, format!("rig `{}`: baud must be positive", v.name));
        }
        if !(v.connect_timeout_s.is_finite() && v.connect_timeout_s > 0.0) {
            cx.err(
                r,
                format!(
                    "rig `{}`: connect_timeout_s must be positive seconds",
                    v.name
                ),
            );
        }
        if let Some(t) = v.case_timeout_s
            && !(t.is_finite() && t > 0.0)
        {
            cx.err(
                r,
                format!("rig `{}`: case_timeout_s must be positive seconds", v.name),
            );
        }
        for k in &v.supports {
            if !KIND_NAMES.contains(&k.as_str()) {
                cx.err(
                    r,
                    format!(
                        "rig `{}`: unknown fault kind `{k}`{}",
                        v.name,
                        suggest(k, KIND_NAMES.iter().copied())
                    ),
                );
            }
        }
        out.push(v.clone());
    }
    out
}

struct Shared<'a> {
    frames: &'a BTreeMap<String, Frame>,
    /// Frames listed in `frames` that did not load (already reported).
    failed_frames: &'a BTreeSet<String>,
    faults: &'a BTreeMap<String, FaultTemplate>,
    sequences: &'a BTreeMap<String, SequenceTemplate>,
    declared_sequences: Vec<String>,
    declared_faults: Vec<String>,
    rates: &'a Rates,
    site: &'a Site,
    rigs: &'a [Rig],
    trace_ids: &'a BTreeSet<String>,
    dir: Option<&'a Path>,
}

/// What one case is made of, before it is built.
struct CaseSpec<'a> {
    id: String,
    frame: &'a At<String>,
    faults: Vec<&'a At<String>>,
    sequence: &'a At<String>,
    seed: u64,
    mode: Mode,
    max_time_s: f64,
    rig: Option<&'a At<String>>,
    traces: Vec<String>,
}

fn lookup_frame(cx: &mut Ctx, sh: &Shared, name: &At<String>) -> Option<Frame> {
    if let Some(f) = sh.frames.get(&name.value) {
        return Some(f.clone());
    }
    if sh.failed_frames.contains(&name.value) {
        return None;
    }
    match frame::find_frame(&name.value, sh.dir) {
        Ok(Some(f)) => Some(f),
        Ok(None) => {
            let mut known: Vec<String> = sh.frames.keys().cloned().collect();
            for b in frame::builtin_frame_names() {
                if !known.iter().any(|k| k == b) {
                    known.push(b.to_string());
                }
            }
            cx.err(
                name,
                format!(
                    "unknown frame `{}`{}",
                    name.value,
                    suggest(&name.value, known.iter().map(String::as_str))
                ),
            );
            None
        }
        Err(e) => {
            cx.errors.push(e);
            None
        }
    }
}

fn build_case(cx: &mut Ctx, sh: &Shared, spec: CaseSpec) -> Option<Case> {
    let start = cx.errors.len();
    let frame = lookup_frame(cx, sh, spec.frame);
    let mut templates: Vec<(&str, &FaultTemplate)> = Vec::new();
    for f in &spec.faults {
        match sh.faults.get(&f.value) {
            Some(t) => templates.push((f.value.as_str(), t)),
            // Declared but invalid: already reported; build nothing rather than cascade.
            None if sh.declared_faults.contains(&f.value) => return None,
            None => cx.err(
                f,
                format!(
                    "unknown fault `{}`{}",
                    f.value,
                    suggest(&f.value, sh.declared_faults.iter().map(String::as_str))
                ),
            ),
        }
    }
    let seq = match sh.sequences.get(&spec.sequence.value) {
        Some(s) => Some(s),
        None if sh.declared_sequences.contains(&spec.sequence.value) => None,
        None => {
            cx.err(
                spec.sequence,
                format!(
                    "unknown sequence `{}`{}",
                    spec.sequence.value,
                    suggest(
                        &spec.sequence.value,
                        sh.declared_sequences.iter().map(String::as_str)
                    )
                ),
            );
            None
        }
    };
    if let Some(r) = spec.rig
        && !sh.rigs.iter().any(|x| x.name == r.value)
    {
        cx.err(
            r,
            format!(
                "unknown rig `{}`{}",
                r.value,
                suggest(&r.value, sh.rigs.iter().map(|x| x.name.as_str()))
            ),
        );
    }
    if spec.mode == Mode::Hil && sh.rigs.is_empty() {
        cx.err(
            spec.frame,
            format!(
                "case `{}` runs in mode hil but the campaign defines no `rigs`",
                spec.id
            ),
        );
    }
    let (Some(frame), Some(seq)) = (frame, seq) else {
        return None;
    };
    if cx.errors.len() > start {
        return None;
    }

    // Faults: the named ones in order, then those a legacy sequence injects.
    let named: Vec<&str> = templates.iter().map(|(n, _)| *n).collect();
    let mut faults: Vec<CaseFault> = templates.iter().map(|(_, t)| t.fault.clone()).collect();
    let n_named = faults.len();
    faults.extend(seq.implicit.iter().cloned());
    let mut sequence = Vec::new();
    let mut injected = vec![false; n_named];
    let mut cleared = vec![false; n_named];
    for s in &seq.steps {
        match s {
            SeqStep::Plain(p) => sequence.push(p.clone()),
            SeqStep::InjectImplicit(k) => sequence.push(Step::Inject { fault: n_named + k }),
            SeqStep::InjectNamed(n, l, c) | SeqStep::ClearNamed(n, l, c) => {
                let is_inject = matches!(s, SeqStep::InjectNamed(..));
                match named.iter().position(|x| x == n) {
                    Some(i) => {
                        if is_inject {
                            injected[i] = true;
                            sequence.push(Step::Inject { fault: i });
                        } else {
                            cleared[i] = true;
                            sequence.push(Step::Clear { fault: i });
                        }
                    }
                    None => cx.err_at(
                        *l,
                        *c,
                        format!(
                            "sequence `{}` {} fault `{n}`, which case `{}` does not have (its faults: {})",
                            spec.sequence.value,
                            if is_inject { "injects" } else { "clears" },
                            spec.id,
                            if named.is_empty() { "none".to_string() } else { named.join(", ") }
                        ),
                    ),
                }
            }
        }
    }
    for (i, (n, t)) in templates.iter().enumerate() {
        let f = &mut faults[i];
        f.onset = match t.onset.as_ref().map(|o| &o.value) {
            None | Some(OnsetDef::Step) if injected[i] => Trigger::AtStep,
            None | Some(OnsetDef::Step) => {
                cx.err_at(t.line, t.col, format!(
                    "fault `{n}` starts at its inject step, but sequence `{}` of case `{}` never injects it: add `- inject: {{fault: {n}}}` or give `onset: {{at_s: T}}`",
                    spec.sequence.value, spec.id
                ));
                Trigger::AtStep
            }
            Some(OnsetDef::AtS(t_s)) => {
                if injected[i] {
                    cx.err_at(t.line, t.col, format!("fault `{n}` has `onset: {{at_s: {t_s}}}` and is also injected by sequence `{}`: use one", spec.sequence.value));
                }
                if *t_s > spec.max_time_s {
                    cx.err_at(
                        t.line,
                        t.col,
                        format!(
                            "fault `{n}` starts at {t_s} s, after case `{}` ends ({} s)",
                            spec.id, spec.max_time_s
                        ),
                    );
                }
                Trigger::AtTime { t_s: *t_s }
            }
        };
        f.clear = match &t.clear {
            None if cleared[i] => Trigger::AtStep,
            None | Some(ClearDef::Never) => Trigger::Never,
            Some(ClearDef::Step) if cleared[i] => Trigger::AtStep,
            Some(ClearDef::Step) => {
                cx.err_at(
                    t.line,
                    t.col,
                    format!(
                        "fault `{n}` clears at its clear step, but sequence `{}` never clears it",
                        spec.sequence.value
                    ),
                );
                Trigger::Never
            }
            Some(ClearDef::AtS(t_s)) => Trigger::AtTime { t_s: *t_s },
            Some(ClearDef::AfterS(d)) => Trigger::AfterDuration { duration_s: *d },
        };
    }
    if seq.wait_s > spec.max_time_s {
        cx.err(
            spec.sequence,
            format!(
                "sequence `{}` waits {} s in total, longer than max_time_s {} of case `{}`",
                spec.sequence.value, seq.wait_s, spec.max_time_s, spec.id
            ),
        );
    }
    let mut traces = spec.traces;
    for (_, t) in &templates {
        traces.extend(t.traces.iter().cloned());
    }
    let mut seen = BTreeSet::new();
    traces.retain(|t| seen.insert(t.clone()));
    if cx.errors.len() > start {
        return None;
    }
    let mut case = Case {
        id: spec.id,
        hash: String::new(),
        mode: spec.mode,
        frame,
        faults,
        sequence,
        legacy_sequence: seq.legacy.clone(),
        seed: spec.seed,
        rates: sh.rates.clone(),
        site: sh.site.clone(),
        traces,
        rig: spec.rig.map(|r| r.value.clone()),
        max_time_s: spec.max_time_s,
    };
    case.hash = hash::case_hash(&case);
    Some(case)
}

fn check_traces(cx: &mut Ctx, sh: &Shared, traces: &[At<String>]) -> Vec<String> {
    for t in traces {
        if !sh.trace_ids.contains(&t.value) {
            cx.err(
                t,
                format!(
                    "unknown requirement/hazard `{}`{}",
                    t.value,
                    suggest(&t.value, sh.trace_ids.iter().map(String::as_str))
                ),
            );
        }
    }
    traces.iter().map(|t| t.value.clone()).collect()
}

fn build_explicit(
    cx: &mut Ctx,
    sh: &Shared,
    c: &At<CaseDef>,
    id_seed: Option<(String, u64)>,
    mode: Mode,
    seed: u64,
    max_time_s: f64,
) -> Option<Case> {
    let v = &c.value;
    let (id, seed) = id_seed.unwrap_or_else(|| (v.id.value.clone(), v.seed.unwrap_or(seed)));
    let traces = check_traces(cx, sh, &v.traces);
    let max_time_s = match &v.max_time_s {
        Some(t) => positive(cx, t, "max_time_s"),
        None => max_time_s,
    };
    build_case(
        cx,
        sh,
        CaseSpec {
            id,
            frame: &v.frame,
            faults: v.faults.iter().collect(),
            sequence: &v.sequence,
            seed,
            mode: v.mode.unwrap_or(mode),
            max_time_s,
            rig: v.rig.as_ref(),
            traces,
        },
    )
}

/// `[A-Za-z0-9._-]` kept, anything else becomes `_` (ids stay safe as file names).
pub fn sanitize(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() { "_".into() } else { out }
}

/// The seeds a `seeds` entry lists (`default` when absent).
fn resolve_seeds(cx: &mut Ctx, seeds: Option<&At<SeedsDef>>, default: u64, what: &str) -> Vec<u64> {
    let range = |cx: &mut Ctx, at: &At<SeedsDef>, count: u64, start: u64| {
        if count == 0 || count as usize > MAX_CASES {
            cx.err(
                at,
                format!("{what}.count {count} out of range: expected 1 to {MAX_CASES}"),
            );
            vec![]
        } else {
            (0..count).map(|i| start.wrapping_add(i)).collect()
        }
    };
    match seeds.map(|s| (&s.value, s)) {
        None => vec![default],
        Some((SeedsDef::List(l), at)) => {
            if l.is_empty() {
                cx.err(at, format!("empty matrix: `{what}` lists no seed"));
            }
            l.clone()
        }
        Some((SeedsDef::Range { count, start }, at)) => range(cx, at, *count, *start),
        Some((SeedsDef::Count(count), at)) => range(cx, at, *count, 0),
    }
}

/// Resolve the `search` blocks: one [`SearchSpec`] per search × frame, each with a template
/// case that carries only the searched fault; the parameter must be settable at both ends.
fn resolve_searches(
    cx: &mut Ctx,
    sh: &Shared,
    defs: &[At<super::file::SearchDef>],
    mode: Mode,
    seed: u64,
    max_time_s: f64,
) -> Vec<SearchSpec> {
    let mut out = Vec::new();
    let mut names = BTreeSet::new();
    for d in defs {
        let v = &d.value;
        if !names.insert(v.name.value.clone()) {
            cx.err(
                &v.name,
                format!("search `{}` is defined twice", v.name.value),
            );
        }
        if v.name.value.trim().is_empty() {
            cx.err(&v.name, "search name must not be empty");
        }
        let [lo, hi] = v.range.value;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            cx.err(
                &v.range,
                format!("search range [{lo}, {hi}]: expected finite [lo, hi] with lo < hi"),
            );
        }
        let tol = v.tolerance.value;
        if !(tol.is_finite() && tol > 0.0) {
            cx.err(
                &v.tolerance,
                format!("search tolerance {tol}: expected a positive number"),
            );
        }
        if let Criterion::ScoreGe(x) = v.criterion.value
            && !(x.is_finite() && (0.0..=1.0).contains(&x))
        {
            cx.err(
                &v.criterion,
                format!("criterion score_ge {x} out of range: expected 0 to 1"),
            );
        }
        let hover = v
            .hover
            .as_ref()
            .map_or_else(HoverLimits::default, |h| h.value);
        if let Some(h) = &v.hover {
            if v.criterion.value != Criterion::Hover {
                cx.err(h, "`hover` limits are only read by `criterion: hover`");
            }
            let l = h.value;
            for (name, x) in [
                ("settle_s", l.settle_s),
                ("max_hold_error_m", l.max_hold_error_m),
                ("max_yaw_rate_radps", l.max_yaw_rate_radps),
                ("max_heading_error_deg", l.max_heading_error_deg),
            ] {
                if !(x.is_finite() && x >= 0.0) {
                    cx.err(h, format!("hover {name} {x}: expected a finite number ≥ 0"));
                }
            }
        }
        let max_flights = v.max_flights.as_ref().map_or(64, |m| m.value);
        if let Some(m) = &v.max_flights
            && m.value < 3
        {
            cx.err(
                m,
                "search max_flights must be at least 3 (both ends and one bisection)",
            );
        }
        let max_time_s = match &v.max_time_s {
            Some(t) => positive(cx, t, "max_time_s"),
            None => max_time_s,
        };
        let frames: Vec<&At<String>> = v.frame.iter().chain(v.frames.iter()).collect();
        if frames.is_empty() {
            cx.err(d, "search needs a `frame` (or a `frames` list)");
        }
        for fr in frames {
            let id = format!("search-{}-{}", sanitize(&v.name.value), sanitize(&fr.value));
            let Some(case) = build_case(
                cx,
                sh,
                CaseSpec {
                    id,
                    frame: fr,
                    faults: vec![&v.fault],
                    sequence: &v.sequence,
                    seed: v.seed.unwrap_or(seed),
                    mode,
                    max_time_s,
                    rig: None,
                    traces: vec![],
                },
            ) else {
                continue;
            };
            let kind = match crate::search::effect_with(&case, &v.parameter.value) {
                Ok(j) => case.faults[0].effects[j].name().to_string(),
                Err(m) => {
                    cx.err(&v.parameter, m);
                    continue;
                }
            };
            for x in [lo, hi] {
                if let Err(m) = crate::search::with_parameter(&case, &v.parameter.value, x) {
                    cx.err(&v.range, m);
                }
            }
            out.push(SearchSpec {
                name: v.name.value.clone(),
                frame: fr.value.clone(),
                fault: v.fault.value.clone(),
                fault_kind: kind,
                parameter: v.parameter.value.clone(),
                range: [lo, hi],
                criterion: v.criterion.value.clone(),
                hover,
                tolerance: tol,
                max_flights,
                case,
            });
        }
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn expand_matrix(
    cx: &mut Ctx,
    sh: &Shared,
    m: &At<super::file::MatrixDef>,
    mode: Mode,
    seed: u64,
    max_time_s: f64,
    ids: &mut BTreeSet<String>,
    cases: &mut Vec<Case>,
) {
    let v = &m.value;
    for (len, what) in [
        (v.frames.len(), "frames"),
        (v.faults.len(), "faults"),
        (v.sequences.len(), "sequences"),
    ] {
        if len == 0 {
            cx.err(m, format!("empty matrix: `matrix.{what}` lists nothing, so the matrix has no cases (use `faults: [[]]` for a no-fault baseline)"));
        }
    }
    let seeds = resolve_seeds(cx, v.seeds.as_ref(), seed, "matrix.seeds");
    let total = v.frames.len() * v.faults.len() * v.sequences.len() * seeds.len();
    if total > MAX_CASES {
        cx.err(
            m,
            format!("the matrix expands to {total} cases: at most {MAX_CASES} are allowed"),
        );
        return;
    }
    let traces = check_traces(cx, sh, &v.traces);
    // Fault-name lists as At<String> so errors point at the matrix entry.
    let fault_sets: Vec<Vec<At<String>>> = v
        .faults
        .iter()
        .map(|fs| {
            fs.value
                .0
                .iter()
                .map(|n| At {
                    value: n.clone(),
                    line: fs.line,
                    col: fs.col,
                    bytes: None,
                })
                .collect()
        })
        .collect();
    for fr in &v.frames {
        for fs in &fault_sets {
            for sq in &v.sequences {
                for &s in &seeds {
                    let fault_part = if fs.is_empty() {
                        "nofault".to_string()
                    } else {
                        fs.iter()
                            .map(|f| sanitize(&f.value))
                            .collect::<Vec<_>>()
                            .join("+")
                    };
                    let id = format!(
                        "{}-{}-{}-s{}",
                        sanitize(&fr.value),
                        fault_part,
                        sanitize(&sq.value),
                        s
                    );
                    if !ids.insert(id.clone()) {
                        cx.err(m, format!("duplicate case id `{id}` generated by the matrix: another case already has it (ids keep only [A-Za-z0-9._-] of the names)"));
                        continue;
                    }
                    if let Some(c) = build_case(
                        cx,
                        sh,
                        CaseSpec {
                            id,
                            frame: fr,
                            faults: fs.iter().collect(),
                            sequence: sq,
                            seed: s,
                            mode,
                            max_time_s,
                            rig: None,
                            traces: traces.clone(),
                        },
                    ) {
                        cases.push(c);
                    }
                }
            }
        }
    }
}

fn resolve_population(cx: &mut Ctx, file: &CampaignFile) -> Vec<Density> {
    let mut out: Vec<Density> = Vec::new();
    for p in &file.population {
        let v = &p.value;
        let per_m2 = match (v.people_per_km2, v.people_per_m2) {
            (Some(k), None) => k / 1e6,
            (None, Some(m)) => m,
            (Some(_), Some(_)) => {
                cx.err(p, format!("population `{}`: give exactly one of people_per_km2 or people_per_m2, not both", v.name));
                continue;
            }
            (None, None) => {
                cx.err(p, format!("population `{}`: missing unit key: expected people_per_km2 or people_per_m2", v.name));
                continue;
            }
        };
        if !(per_m2.is_finite() && per_m2 >= 0.0) {
            cx.err(
                p,
                format!("population `{}`: density must be zero or positive", v.name),
            );
        }
        if out.iter().any(|d| d.name == v.name) {
            cx.err(p, format!("population `{}` is listed twice", v.name));
        }
        out.push(Density {
            name: v.name.clone(),
            people_per_m2: per_m2,
        });
    }
    out
}

fn check_elos(cx: &mut Ctx, e: &At<Elos>) {
    let v = &e.value;
    if !(v.exposed_area_m2.is_finite() && v.exposed_area_m2 > 0.0) {
        cx.err(
            e,
            format!(
                "elos.exposed_area_m2 {} must be a positive area in m^2",
                v.exposed_area_m2
            ),
        );
    }
    if !(v.penetration.is_finite() && (0.0..=1.0).contains(&v.penetration)) {
        cx.err(
            e,
            format!(
                "elos.penetration {} out of range: expected a probability 0 to 1",
                v.penetration
            ),
        );
    }
    if !(v.target_fatality_rate_per_h.is_finite() && v.target_fatality_rate_per_h > 0.0) {
        cx.err(
            e,
            format!(
                "elos.target_fatality_rate_per_h {} must be positive",
                v.target_fatality_rate_per_h
            ),
        );
    }
}

fn check_assessment(cx: &mut Ctx, a: &At<Assessment>) {
    let v = &a.value;
    if v.indicators.is_empty() {
        cx.err(a, "assessment.indicators is empty: expected at least one {quantity, axis, weight, target}");
    }
    for (i, ind) in v.indicators.iter().enumerate() {
        if ind.axis > 2 {
            cx.err(
                a,
                format!(
                    "assessment.indicators[{i}].axis {} out of range: expected 0, 1 or 2",
                    ind.axis
                ),
            );
        }
        if !(ind.weight.is_finite() && ind.weight >= 0.0 && ind.target.is_finite()) {
            cx.err(
                a,
                format!(
                    "assessment.indicators[{i}]: weight must be zero or positive and target finite"
                ),
            );
        }
    }
    if !(v.eta.is_finite() && v.eta >= 0.0) {
        cx.err(
            a,
            format!("assessment.eta {} must be zero or positive", v.eta),
        );
    }
    let pos = |x: f64| x.is_finite() && x > 0.0;
    if !(pos(v.fall.max_alt_m) && pos(v.fall.min_descent_mps)) {
        cx.err(
            a,
            "assessment.fall: max_alt_m and min_descent_mps must be positive",
        );
    }
}

fn check_gates(cx: &mut Ctx, g: &At<Gates>) {
    let v = &g.value;
    for (x, what) in [
        (v.min_safety_score, "min_safety_score"),
        (v.max_p_crash, "max_p_crash"),
        (v.max_crash_rate_upper, "max_crash_rate_upper"),
    ] {
        if let Some(x) = x
            && !(x.is_finite() && (0.0..=1.0).contains(&x))
        {
            cx.err(g, format!("gates.{what} {x} out of range: expected 0 to 1"));
        }
    }
}

/// The traceability items of a campaign, requirements first.
pub fn all_trace_items(c: &Campaign) -> impl Iterator<Item = &TraceItem> {
    c.requirements.iter().chain(c.hazards.iter())
}
