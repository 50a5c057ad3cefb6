//! Population densities (`population:`), each with exactly one unit key. The ranges of the
//! other analysis inputs (ELOS, assessment, gates) are checked by their types in `model`.

use super::*;

pub(super) fn resolve_population(cx: &mut Ctx, file: &CampaignFile) -> Vec<Density> {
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
