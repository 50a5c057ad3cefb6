//! Cases: explicit cases and the matrix (frames × faults × sequences × seeds) built from the
//! resolved parts, with rates, site, seeds and traces checked.

use super::*;

pub(super) fn resolve_rates(
    cx: &mut Ctx,
    r: Option<&At<crate::campaign::file::RatesDef>>,
) -> Rates {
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

pub(super) fn resolve_site(cx: &mut Ctx, s: Option<&At<crate::campaign::file::SiteDef>>) -> Site {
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

pub(super) struct Shared<'a> {
    pub(super) frames: &'a BTreeMap<String, std::sync::Arc<Frame>>,
    /// Frames listed in `frames` that did not load (already reported).
    pub(super) failed_frames: &'a BTreeSet<String>,
    pub(super) faults: &'a BTreeMap<String, FaultTemplate>,
    pub(super) sequences: &'a BTreeMap<String, SequenceTemplate>,
    pub(super) declared_sequences: Vec<String>,
    pub(super) declared_faults: Vec<String>,
    pub(super) rates: &'a Rates,
    pub(super) site: &'a Site,
    pub(super) rigs: &'a [Rig],
    pub(super) trace_ids: &'a BTreeSet<String>,
    pub(super) dir: Option<&'a Path>,
    /// `defaults.params`: autopilot parameters of every case.
    pub(super) params: Option<&'a At<BTreeMap<String, f64>>>,
    /// Frames found by name outside `frames` (built-in or beside the campaign), loaded once
    /// and shared by every case that names them.
    pub(super) found_frames: std::cell::RefCell<BTreeMap<String, std::sync::Arc<Frame>>>,
    /// Each frame's canonical JSON for the case hash, computed once per frame. The list holds
    /// the frames themselves, so a pointer in it cannot be reused by another frame.
    pub(super) frame_json: std::cell::RefCell<Vec<(std::sync::Arc<Frame>, std::rc::Rc<str>)>>,
    /// What the cases share, built once and handed to each case that has it.
    pub(super) parts: std::cell::RefCell<SharedParts>,
}

/// The fault list and steps of the cases with the same fault names and sequence (built by
/// the first of them that has no error), and the distinct trace lists and parameter sets.
#[derive(Default)]
pub(super) struct SharedParts {
    assembled: BTreeMap<(Vec<String>, String), Assembled>,
    traces: BTreeMap<Vec<String>, crate::case::Shared<Vec<String>>>,
    /// By each parameter's name and the bits of its value (equal bits, equal value).
    params: BTreeMap<Vec<(String, u64)>, crate::case::Shared<Params>>,
}

type Params = BTreeMap<String, f64>;

#[derive(Clone)]
struct Assembled {
    faults: crate::case::Shared<Vec<CaseFault>>,
    sequence: crate::case::Shared<Vec<Step>>,
}

impl SharedParts {
    fn traces(&mut self, traces: Vec<String>) -> crate::case::Shared<Vec<String>> {
        self.traces
            .entry(traces)
            .or_insert_with_key(|t| crate::case::Shared::new(t.clone()))
            .clone()
    }
    fn params(&mut self, params: Params) -> crate::case::Shared<Params> {
        let key = params
            .iter()
            .map(|(k, v)| (k.clone(), v.to_bits()))
            .collect();
        self.params
            .entry(key)
            .or_insert_with(|| crate::case::Shared::new(params))
            .clone()
    }
}

impl Shared<'_> {
    /// The frame's canonical JSON (`hash::canonical_frame_json`), computed on first use.
    fn frame_json(&self, frame: &std::sync::Arc<Frame>) -> std::rc::Rc<str> {
        let mut cache = self.frame_json.borrow_mut();
        if let Some((_, text)) = cache.iter().find(|(f, _)| std::sync::Arc::ptr_eq(f, frame)) {
            return text.clone();
        }
        let text: std::rc::Rc<str> = hash::canonical_frame_json(frame).into();
        cache.push((frame.clone(), text.clone()));
        text
    }
}

/// What one case is made of, before it is built.
pub(super) struct CaseSpec<'a> {
    pub(super) id: String,
    pub(super) frame: &'a At<String>,
    pub(super) faults: Vec<&'a At<String>>,
    pub(super) sequence: &'a At<String>,
    pub(super) seed: u64,
    pub(super) mode: Mode,
    pub(super) max_time_s: f64,
    pub(super) rig: Option<&'a At<String>>,
    pub(super) traces: Vec<String>,
    /// The case's own autopilot parameters (`params:`), if given.
    pub(super) params: Option<&'a At<BTreeMap<String, f64>>>,
}

pub(super) fn lookup_frame(
    cx: &mut Ctx,
    sh: &Shared,
    name: &At<String>,
) -> Option<std::sync::Arc<Frame>> {
    if let Some(f) = sh.frames.get(&name.value) {
        return Some(f.clone());
    }
    if sh.failed_frames.contains(&name.value) {
        return None;
    }
    if let Some(f) = sh.found_frames.borrow().get(&name.value) {
        return Some(f.clone());
    }
    match frame::find_frame(&name.value, sh.dir) {
        Ok(Some(f)) => {
            let f = std::sync::Arc::new(f);
            sh.found_frames
                .borrow_mut()
                .insert(name.value.clone(), f.clone());
            Some(f)
        }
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

pub(super) fn build_case(cx: &mut Ctx, sh: &Shared, spec: CaseSpec) -> Option<Case> {
    let start = cx.errors.len();
    let frame = lookup_frame(cx, sh, spec.frame);
    let mut templates: Vec<(&str, &FaultTemplate)> = Vec::new();
    // A fault declared but invalid is already reported: the case is not built (no cascade),
    // but its own references (sequence, rig, parameters) are still checked.
    let mut failed_fault = false;
    for f in &spec.faults {
        match sh.faults.get(&f.value) {
            Some(t) => templates.push((f.value.as_str(), t)),
            None if sh.declared_faults.contains(&f.value) => failed_fault = true,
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
    let params = check_case_params(cx, sh, &spec);
    if spec.mode == Mode::Hil && sh.rigs.is_empty() {
        cx.err(
            spec.frame,
            format!(
                "case `{}` runs in mode hil but the campaign defines no `rigs`",
                spec.id
            ),
        );
    }
    let (Some(frame), Some(seq), false) = (frame, seq, failed_fault) else {
        return None;
    };
    if cx.errors.len() > start {
        return None;
    }

    // Faults and steps depend on the fault names and the sequence alone: once a case with
    // them is built, the next shares its lists. What depends on the case's own length is
    // checked for each (the onsets and the waiting against `max_time_s`, in the order the
    // assembly below checks them; the assembly's other checks passed for the first).
    let key = (
        spec.faults
            .iter()
            .map(|f| f.value.clone())
            .collect::<Vec<_>>(),
        spec.sequence.value.clone(),
    );
    let known = sh.parts.borrow().assembled.get(&key).cloned();
    let assembled = match known {
        Some(a) => {
            for (n, t) in &templates {
                if let Some(OnsetDef::AtS(t_s)) = t.onset.as_ref().map(|o| &o.value) {
                    check_onset_in_flight(cx, &spec, n, t, *t_s);
                }
            }
            a
        }
        None => assemble(cx, &spec, &templates, seq),
    };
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
    let mut parts = sh.parts.borrow_mut();
    parts
        .assembled
        .entry(key)
        .or_insert_with(|| assembled.clone());
    let mut case = Case {
        id: spec.id,
        hash: String::new(),
        mode: spec.mode,
        frame,
        faults: assembled.faults,
        sequence: assembled.sequence,
        legacy_sequence: seq.legacy.clone(),
        seed: spec.seed,
        rates: sh.rates.clone(),
        site: sh.site.clone(),
        traces: parts.traces(traces),
        rig: spec.rig.map(|r| r.value.clone()),
        max_time_s: spec.max_time_s,
        params: parts.params(params),
    };
    drop(parts);
    case.hash = hash::case_hash_with_frame(&case, &sh.frame_json(&case.frame));
    Some(case)
}

/// The fault list (the named faults in order, then those a legacy sequence injects, each
/// with its onset and clearing) and the steps of a case, every problem reported.
/// A fault's timed onset must come before its case ends (`max_time_s`): the error is at the
/// fault's definition.
fn check_onset_in_flight(cx: &mut Ctx, spec: &CaseSpec, n: &str, t: &FaultTemplate, t_s: f64) {
    if t_s > spec.max_time_s {
        cx.err_at(
            t.line,
            t.col,
            format!(
                "fault `{n}` starts at {t_s} s, after case `{}` ends ({} s)",
                spec.id, spec.max_time_s
            ),
        );
    }
}

fn assemble(
    cx: &mut Ctx,
    spec: &CaseSpec,
    templates: &[(&str, &FaultTemplate)],
    seq: &SequenceTemplate,
) -> Assembled {
    let named: Vec<&str> = templates.iter().map(|(n, _)| *n).collect();
    let mut faults: Vec<CaseFault> = templates.iter().map(|(_, t)| t.fault.clone()).collect();
    let n_named = faults.len();
    faults.extend(seq.implicit.iter().cloned());
    let mut sequence = Vec::new();
    let mut injected = vec![false; n_named];
    let mut cleared = vec![false; n_named];
    // A bare `inject` takes the case's faults that start at their inject step and that no
    // step injects by name.
    let by_name: BTreeSet<&str> = seq
        .steps
        .iter()
        .filter_map(|s| match s {
            SeqStep::InjectNamed(n, ..) => Some(n.as_str()),
            _ => None,
        })
        .collect();
    let case_own: Vec<usize> = templates
        .iter()
        .enumerate()
        .filter(|(_, (n, t))| {
            matches!(
                t.onset.as_ref().map(|o| &o.value),
                None | Some(OnsetDef::Step)
            ) && !by_name.contains(n)
        })
        .map(|(i, _)| i)
        .collect();
    for s in &seq.steps {
        match s {
            SeqStep::Plain(p) => sequence.push(p.clone()),
            SeqStep::InjectCase(l, c) => {
                // A case without faults (the `[]` baseline of a matrix) flies the same
                // sequence fault-free: its bare `inject` injects nothing. A case whose faults
                // all have their own onset or a named inject has nothing left for it, which
                // is a mistake.
                if case_own.is_empty() && n_named > 0 {
                    cx.err_at(
                        *l,
                        *c,
                        format!(
                            "sequence `{}`: a bare `inject` injects the case's own faults, but case `{}` has none left to inject: {} (a bare `inject` takes the faults that start at their inject step and no step injects by name)",
                            spec.sequence.value,
                            spec.id,
                            named.join(", ")
                        ),
                    );
                }
                for &i in &case_own {
                    injected[i] = true;
                    sequence.push(Step::Inject { fault: i });
                }
            }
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
                check_onset_in_flight(cx, spec, n, t, *t_s);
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
    Assembled {
        faults: faults.into(),
        sequence: sequence.into(),
    }
}

/// The case's autopilot parameters: `defaults.params` overridden per name by its own, checked.
/// A SIL case flies the built-in autopilot, which takes the names of
/// [`crate::case::BUILTIN_AUTOPILOT_PARAMS`]; a HIL case's go to its PX4 rig. Problems in
/// `defaults.params` are reported once, at the defaults.
fn check_case_params(cx: &mut Ctx, sh: &Shared, spec: &CaseSpec) -> BTreeMap<String, f64> {
    let mut params = BTreeMap::new();
    let start = cx.errors.len();
    let mut ok = true;
    if let Some(d) = sh.params {
        if spec.mode == Mode::Sil {
            if let Err(m) = crate::case::check_builtin_params(&d.value) {
                ok = false;
                cx.err_once(
                    d,
                    format!("defaults.params (SIL cases, built-in autopilot): {m}"),
                );
            }
        } else if !sh.rigs.is_empty() && !sh.rigs.iter().any(|r| r.autopilot == Autopilot::Px4) {
            cx.err_once(
                d,
                "defaults.params: a HIL case's `params` are PX4 parameters, and no rig has `autopilot: px4`",
            );
        }
        params.extend(d.value.iter().map(|(k, v)| (k.clone(), *v)));
    }
    if let Some(p) = spec.params {
        check_params(cx, p, &p.value, &format!("case `{}`", spec.id));
        if spec.mode == Mode::Sil {
            if let Err(m) = crate::case::check_builtin_params(&p.value) {
                ok = false;
                cx.err(
                    p,
                    format!("case `{}` (SIL, built-in autopilot): {m}", spec.id),
                );
            }
        } else if !sh.rigs.is_empty() && !sh.rigs.iter().any(|r| r.autopilot == Autopilot::Px4) {
            cx.err(
                p,
                format!(
                    "case `{}`: `params` are PX4 parameters, and no rig has `autopilot: px4`",
                    spec.id
                ),
            );
        }
        params.extend(p.value.iter().map(|(k, v)| (k.clone(), *v)));
    }
    if ok
        && cx.errors.len() == start
        && spec.mode == Mode::Sil
        && !params.is_empty()
        && let Err(m) = crate::case::check_builtin_params(&params)
    {
        // Each map passed on its own; together they name the D-term cutoff twice.
        let at = spec.params.or(sh.params);
        if let Some(at) = at {
            cx.err(
                at,
                format!("case `{}` (with defaults.params): {m}", spec.id),
            );
        }
    }
    params
}

/// Longest PX4 parameter name (PX4's `param_id` field holds 16 characters).
pub(super) const MAX_PARAM_NAME_LEN: usize = 16;

/// Check autopilot parameters (`params:` of a case or rig): names of 1–16 characters from
/// `A-Z a-z 0-9 _` (PX4 spells them in capitals and matches them exactly), finite values.
pub(super) fn check_params<T>(
    cx: &mut Ctx,
    at: &At<T>,
    params: &BTreeMap<String, f64>,
    whose: &str,
) {
    for (name, value) in params {
        let ok_chars = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if name.is_empty() || name.len() > MAX_PARAM_NAME_LEN || !ok_chars {
            cx.err(
                at,
                format!(
                    "{whose}: parameter `{name}` is not a PX4 parameter name: expected 1 to {MAX_PARAM_NAME_LEN} characters from A-Z, 0-9 and _ (e.g. SYS_FAILURE_EN)"
                ),
            );
        }
        if !value.is_finite() {
            cx.err(
                at,
                format!("{whose}: parameter `{name}`: value {value} is not a finite number"),
            );
        }
    }
}

pub(super) fn check_traces(cx: &mut Ctx, sh: &Shared, traces: &[At<String>]) -> Vec<String> {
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

pub(super) fn build_explicit(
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
            params: v.params.as_ref(),
        },
    )
}

/// The seeds a `seeds` entry lists (`default` when absent).
pub(super) fn resolve_seeds(
    cx: &mut Ctx,
    seeds: Option<&At<SeedsDef>>,
    default: u64,
    what: &str,
) -> Vec<u64> {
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

#[allow(clippy::too_many_arguments)]
pub(super) fn expand_matrix(
    cx: &mut Ctx,
    sh: &Shared,
    m: &At<crate::campaign::file::MatrixDef>,
    frames: &[At<String>],
    mode: Mode,
    seed: u64,
    max_time_s: f64,
    ids: &mut BTreeSet<String>,
    cases: &mut Vec<Case>,
) {
    let v = &m.value;
    if v.frames.is_none() && frames.is_empty() {
        cx.err(
            m,
            "the matrix has no frames: give `matrix.frames` or the campaign's `frames:`",
        );
    }
    for (len, what) in [
        (v.frames.as_ref().map_or(1, Vec::len), "frames"),
        (v.faults.len(), "faults"),
        (v.sequences.len(), "sequences"),
    ] {
        if len == 0 {
            cx.err(m, format!("empty matrix: `matrix.{what}` lists nothing, so the matrix has no cases (use `faults: [[]]` for a no-fault baseline)"));
        }
    }
    let seeds = resolve_seeds(cx, v.seeds.as_ref(), seed, "matrix.seeds");
    let total = frames.len() * v.faults.len() * v.sequences.len() * seeds.len();
    if total > MAX_CASES {
        cx.err(
            m,
            format!("the matrix expands to {total} cases: at most {MAX_CASES} are allowed"),
        );
        return;
    }
    let traces = check_traces(cx, sh, &v.traces);
    // Room for every case at once: a list grown by doubling would hold up to twice the
    // matrix's cases (a case is ~200 bytes inline) at the end of the expansion.
    cases.reserve(total);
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
    for fr in frames {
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
                            params: None,
                        },
                    ) {
                        cases.push(c);
                    }
                }
            }
        }
    }
}

/// How many seeds a `seeds` entry stands for, counted without expanding it.
fn seed_count(seeds: Option<&At<SeedsDef>>) -> u64 {
    match seeds.map(|s| &s.value) {
        None => 1,
        Some(SeedsDef::List(l)) => l.len() as u64,
        Some(SeedsDef::Range { count, .. }) | Some(SeedsDef::Count(count)) => *count,
    }
}

/// The whole campaign's case budget, counted from the file before anything is built: listed
/// cases times their `seeds` (Monte Carlo), the matrix, and each search's `max_flights` per
/// frame. Over [`MAX_CASES`], one clear diagnostic (at the largest part) and nothing is
/// allocated for the cases.
pub(super) fn check_case_budget(file: &CampaignFile, path: &Path) -> Result<(), Diagnostic> {
    let listed = file
        .cases
        .iter()
        .map(|c| seed_count(c.value.seeds.as_ref()))
        .fold(0u64, u64::saturating_add);
    let matrix = file.matrix.as_ref().map_or(0, |m| {
        let v = &m.value;
        let frames = v.frames.as_ref().map_or(file.frames.len(), Vec::len);
        [frames, v.faults.len(), v.sequences.len()]
            .iter()
            .fold(seed_count(v.seeds.as_ref()), |n, &k| {
                n.saturating_mul(k as u64)
            })
    });
    let searches = file
        .search
        .iter()
        .map(|s| {
            let frames = s.value.frames.len() + usize::from(s.value.frame.is_some());
            let flights = s.value.max_flights.as_ref().map_or(64, |m| m.value);
            u64::from(flights).saturating_mul(frames as u64)
        })
        .fold(0u64, u64::saturating_add);
    let total = listed.saturating_add(matrix).saturating_add(searches);
    if total <= MAX_CASES as u64 {
        return Ok(());
    }
    // Point at the largest part.
    let (line, col) = if matrix >= listed && matrix >= searches {
        file.matrix.as_ref().map(|m| (m.line, m.col))
    } else if listed >= searches {
        file.cases
            .iter()
            .rev()
            .max_by_key(|c| seed_count(c.value.seeds.as_ref()))
            .map(|c| (c.line, c.col))
    } else {
        file.search.first().map(|s| (s.line, s.col))
    }
    .unwrap_or((1, 1));
    Err(Diagnostic::new(
        path,
        line,
        col,
        format!(
            "the campaign expands to {total} cases ({listed} from `cases` with their seeds, \
             {matrix} from `matrix`, up to {searches} search flights): at most {MAX_CASES} \
             are allowed; split it into several campaigns"
        ),
    ))
}
