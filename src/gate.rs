//! The gate: what a campaign's gates may be (checked before anything flies) and the one
//! outcome of a results file ([`Outcome`], defined with the results in
//! [`crate::results::outcome`] and re-exported here).
//!
//! A shard (`--shard K/N`) holds only some seeds of a family: its family gates are recorded as
//! *deferred* (see [`crate::montecarlo::defer_gates`]), not decided, and `merge` decides them
//! over every seed.

pub use crate::results::outcome::*;

use crate::basics::diag::Diagnostic;
use crate::campaign::Campaign;

/// A campaign that passed [`check_campaign`], with its warnings.
pub struct Checked {
    pub campaign: Campaign,
    pub warnings: Vec<Diagnostic>,
}

/// Load a campaign for flying: [`crate::campaign::load`], then [`check_campaign`]. `Err`
/// holds every problem, located.
pub fn load_campaign(path: &std::path::Path) -> Result<Checked, Vec<Diagnostic>> {
    let text = crate::basics::yaml::read_text(path).map_err(|d| vec![d])?;
    let campaign = crate::campaign::parse_str(&text, path)?;
    let (errors, warnings) = check_campaign(&campaign, &text);
    if errors.is_empty() {
        Ok(Checked { campaign, warnings })
    } else {
        Err(errors)
    }
}

/// Evidence settings that cannot produce a verdict on this campaign: a switched-on gate that
/// cannot fail (see [`crate::results::gates::GateDef::cannot_fail`]), ELOS parameters or a
/// claimed MTBF with no population to weigh them. Returns (errors, warnings); the one warning
/// is a campaign with no gate at all, whose every flown case passes. `text` is the campaign
/// file's text, to locate each problem at its key.
pub fn check_campaign(campaign: &Campaign, text: &str) -> (Vec<Diagnostic>, Vec<Diagnostic>) {
    let file = &campaign.source;
    let mut errors = Vec::new();
    for (gate, why) in crate::results::gates::cannot_fail(campaign) {
        let (line, col) = locate(text, "gates", Some(gate));
        errors.push(Diagnostic::new(
            file,
            line,
            col,
            format!("gates.{gate}: {why}"),
        ));
    }
    if campaign.densities.is_empty() {
        if let Some((line, col)) = block(text, "elos") {
            errors.push(Diagnostic::new(
                file,
                line,
                col,
                "elos: no `population` to weigh it: the ELOS parameters change no result \
                 (add `population: [{name: DISTRICT, people_per_m2: RHO}]` and `mitigations`)",
            ));
        }
        if campaign
            .cases
            .iter()
            .any(|c| c.faults.iter().any(|f| f.fmea.mtbf_h.is_some()))
        {
            let (line, col) = key_anywhere(text, "mtbf_h").unwrap_or((1, 1));
            errors.push(Diagnostic::new(
                file,
                line,
                col,
                "fmea.mtbf_h: a claimed MTBF with no `population` gives no ELOS verdict \
                 (Eq. 6 needs the people per m² of a district)",
            ));
        }
    }
    // Requirement → gate and requirement → hazard links must name something real.
    for r in &campaign.requirements {
        let (line, col) = requirement_at(text, &r.id);
        for g in &r.gates {
            let known = crate::results::gates::REGISTRY
                .iter()
                .any(|d| d.name == g.as_str());
            let on = crate::results::gates::enabled(&campaign.gates).any(|d| d.name == g.as_str());
            if !on {
                let why = if known {
                    "which the campaign does not switch on under `gates:`".to_string()
                } else {
                    let names: Vec<&str> = crate::results::gates::REGISTRY
                        .iter()
                        .map(|d| d.name)
                        .collect();
                    format!("which is no gate (gates: {})", names.join(", "))
                };
                errors.push(Diagnostic::new(
                    file,
                    line,
                    col,
                    format!("requirement {}: traces to gate `{g}`, {why}", r.id),
                ));
            }
        }
        for h in &r.hazards {
            if !campaign.hazards.iter().any(|x| &x.id == h) {
                let ids: Vec<&str> = campaign.hazards.iter().map(|x| x.id.as_str()).collect();
                errors.push(Diagnostic::new(
                    file,
                    line,
                    col,
                    format!(
                        "requirement {}: mitigates hazard `{h}`, which is not defined under `hazards:` ({})",
                        r.id,
                        if ids.is_empty() { "none defined".to_string() } else { ids.join(", ") }
                    ),
                ));
            }
        }
    }
    let mut warnings = Vec::new();
    // Searches judge their own flights (a search that is not `found` fails the run), so a
    // campaign of searches only has nothing the warning is about.
    let plain_cases = !campaign.cases.is_empty() || campaign.searches.is_empty();
    if plain_cases
        && crate::results::gates::enabled(&campaign.gates)
            .next()
            .is_none()
    {
        let (line, col) = block(text, "gates").unwrap_or((1, 1));
        warnings.push(Diagnostic::new(
            file,
            line,
            col,
            "warning: no gate configured: every flown case will pass (see `gates:` in campaigns/README.md)",
        ));
    }
    // A density above 1 person per m² (10⁶ per km²; the densest city districts are about
    // 0.05 /m²) is almost surely a per-km² figure given as `people_per_m2`.
    for d in &campaign.densities {
        if d.people_per_m2 > 1.0 {
            let (line, col) = density_at(text, &d.name);
            warnings.push(Diagnostic::new(
                file,
                line,
                col,
                format!(
                    "warning: population `{}`: {} people per m² is implausible (more than 1 per m², the densest districts are about 0.05): did you mean people_per_km2?",
                    d.name, d.people_per_m2
                ),
            ));
        }
    }
    errors.sort_by_key(|e| (e.line, e.col));
    (errors, warnings)
}

/// Where the population entry `name` is: the first line of the `population:` block naming it,
/// else the block.
fn density_at(text: &str, name: &str) -> (usize, usize) {
    let Some((start, col)) = block(text, "population") else {
        return (1, 1);
    };
    text.lines()
        .enumerate()
        .skip(start.saturating_sub(1))
        .find_map(|(i, l)| {
            let c = l.find(&format!("name: {name}"))?;
            Some((i + 1, l[..c].chars().count() + 1))
        })
        .unwrap_or((start, col))
}

/// Where the requirement `id` is defined: the first line with `id: ID` in the
/// `requirements:` block, else the block.
fn requirement_at(text: &str, id: &str) -> (usize, usize) {
    let Some((start, _)) = block(text, "requirements") else {
        return (1, 1);
    };
    text.lines()
        .enumerate()
        .skip(start - 1)
        .find_map(|(i, l)| {
            let at = key_in_line(l, "id")?;
            let rest = l[l.char_indices().nth(at - 1).map_or(0, |(b, _)| b) + 2..]
                .trim_start_matches([' ', ':'])
                .trim_start_matches(['"', '\''].as_slice());
            rest.starts_with(id).then_some((i + 1, at))
        })
        .unwrap_or((start, 1))
}

/// Line and column of the top-level key `name:` (column 1), if the text has it.
fn block(text: &str, name: &str) -> Option<(usize, usize)> {
    text.lines().enumerate().find_map(|(i, l)| {
        let rest = l.strip_prefix(name)?;
        rest.trim_start().starts_with(':').then_some((i + 1, 1))
    })
}

/// Line and column of `key:` inside the top-level block `name:` (block or flow style); the
/// block's own position when the key is not found there, (1, 1) without the block.
fn locate(text: &str, name: &str, key: Option<&str>) -> (usize, usize) {
    let Some((start, _)) = block(text, name) else {
        return (1, 1);
    };
    let Some(key) = key else {
        return (start, 1);
    };
    for (i, l) in text.lines().enumerate().skip(start - 1) {
        let top_level = i + 1 > start
            && l.chars()
                .next()
                .is_some_and(|c| !c.is_whitespace() && c != '#');
        if top_level {
            break;
        }
        if let Some(col) = key_in_line(l, key) {
            return (i + 1, col);
        }
    }
    (start, 1)
}

/// The first line anywhere with `key:`.
fn key_anywhere(text: &str, key: &str) -> Option<(usize, usize)> {
    text.lines()
        .enumerate()
        .find_map(|(i, l)| key_in_line(l, key).map(|c| (i + 1, c)))
}

/// 1-based column of `key` followed by `:` in a line, as a whole word.
fn key_in_line(line: &str, key: &str) -> Option<usize> {
    let word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut from = 0;
    while let Some(pos) = line[from..].find(key) {
        let at = from + pos;
        let before_ok = line[..at].chars().next_back().is_none_or(|c| !word(c));
        let after = &line[at + key.len()..];
        if before_ok && after.trim_start().starts_with(':') {
            return Some(line[..at].chars().count() + 1);
        }
        from = at + key.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_INFRA, EXIT_OK};
    use crate::campaign::SafetyLevel;
    use crate::results::{Results, Verdict, sample};

    fn results(verdicts: &[Verdict]) -> Results {
        let cases = verdicts
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let mut c = sample::case(
                    i,
                    &format!("C{i}"),
                    *v,
                    Some(sample::assessment(false, 0.9, SafetyLevel::Slight)),
                );
                if *v == Verdict::Fail {
                    c.gate_failures.push(crate::results::GateFailure {
                        gate: "no_fall".into(),
                        message: "the vehicle fell".into(),
                    });
                }
                if matches!(v, Verdict::Error | Verdict::RigError) {
                    c.error = Some("boom".into());
                    c.assessment = None;
                }
                c
            })
            .collect();
        Results {
            campaign: sample::meta("k", verdicts.len()),
            cases,
            searches: vec![],
            monte_carlo: vec![],
            twin: None,
        }
    }

    #[test]
    fn every_case_passing_is_exit_0() {
        let o = Outcome::of(&results(&[Verdict::Pass, Verdict::Pass]));
        assert_eq!(o.code, EXIT_OK);
        assert!(o.failures.is_empty());
        assert!(o.headline().starts_with("gate passed: 2 cases (2 pass"));
    }

    #[test]
    fn a_failed_or_errored_case_is_exit_1_and_a_rig_error_exit_3() {
        let o = Outcome::of(&results(&[Verdict::Pass, Verdict::Fail, Verdict::Error]));
        assert_eq!(o.code, EXIT_GATE_FAILED);
        assert_eq!(
            o.lines()[..2],
            [
                "FAIL C1: gate no_fall: the vehicle fell".to_string(),
                "ERROR C2: boom".to_string()
            ]
        );
        let o = Outcome::of(&results(&[Verdict::Fail, Verdict::RigError]));
        assert_eq!(o.code, EXIT_INFRA);
    }

    #[test]
    fn cases_selected_but_not_run_fail_the_gate() {
        let mut r = results(&[Verdict::Pass]);
        r.campaign.cases_in_campaign = 3;
        r.campaign.cases_selected = 3;
        let o = Outcome::of(&r);
        assert_eq!(o.code, EXIT_GATE_FAILED);
        assert_eq!(o.failures[0].gate, "not_run");
        assert!(o.headline().contains("2 not run"), "{}", o.headline());
    }

    #[test]
    fn a_shard_leaves_the_other_shards_cases_out_but_a_partial_merge_fails() {
        let mut r = results(&[Verdict::Pass]);
        r.campaign.cases_in_campaign = 3;
        r.campaign.shard = Some("2/3".into());
        assert_eq!(Outcome::of(&r).code, EXIT_OK);
        r.campaign.shard = Some("1,3/3 merged".into());
        let o = Outcome::of(&r);
        assert_eq!(o.code, EXIT_GATE_FAILED);
        r.campaign.shard = Some("1/3 merged".into());
        let o = Outcome::of(&r);
        assert_eq!(o.code, EXIT_GATE_FAILED);
        assert_eq!(o.failures[0].gate, "missing_shards");
        assert!(
            o.failures[0]
                .message
                .starts_with("shard 2/3, 3/3 missing: 2 of"),
            "{}",
            o.failures[0].message
        );
    }
}
