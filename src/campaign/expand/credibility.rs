//! Simulated-versus-real credibility (`credibility:`, case `real_log:`).

use super::*;

/// The campaign's `credibility:` block and the cases' `real_log:` entries: the real log of
/// every case that has one (a case's own entry, else the block's `{id}` pattern). `None`
/// when the campaign names no real log at all.
pub(super) fn resolve_credibility(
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
