//! The campaign's FMEA table (paper Block ④, Tables II–IV and VIII): one row per component ×
//! failure mode tested.
//!
//! Cases of the same component and failure mode are aggregated: the worst (highest) O, S
//! and D over them, the effects the simulations showed (distinct texts, in case order) and
//! the case ids. S comes from the flight outcome, O and D as the results carry them (see
//! `crate::assess::case`). Rows are sorted by action priority (H first), then RPN (highest
//! first); ties keep the order in which the failure mode first appears.
//!
//! **AIAG-VDA option.** The results rate on the paper's 1–5 scale. With
//! [`Scale::AiagVda`] each rating is mapped onto the AIAG & VDA 1–10 scale by the meaning
//! of its level, and AP comes from [`action_priority_aiag_vda`]:
//!
//! | paper | S (severity) | O (occurrence) | D (detection) |
//! |---|---|---|---|
//! | 1 | 1 no discernible effect | 1 extremely low | 2 very high (almost certain) |
//! | 2 | 3 annoyance: degraded, mission kept | 4 low | 4 high |
//! | 3 | 6 loss of a secondary function (the mission) | 6 moderate | 6 moderate |
//! | 4 | 8 loss of the primary function, safe failsafe | 8 high | 8 low |
//! | 5 | 10 safe operation affected (crash, harm) | 10 extremely high | 10 very low (remote) |
//!
//! D = 1 is left unused: on the handbook scale it means prevention by design, which a flight
//! test cannot show. RPN is computed on the mapped ratings; RL stays the paper's Table III
//! on the original 1–5 ratings (the handbook has no risk-level table).

use crate::results::Verdict;
use crate::results::fmea::{self, ActionPriority, FailureMode, Scale, action_priority_aiag_vda};
use crate::results::stream::ResultsStream;
use crate::results::{CaseResult, Results};
use serde::Serialize;

use super::text::{csv_field, md_cell};

/// A paper 1–5 severity on the AIAG-VDA 1–10 scale (module table).
pub fn aiag_vda_severity(s: u8) -> u8 {
    match s {
        1 => 1,
        2 => 3,
        3 => 6,
        4 => 8,
        _ => 10,
    }
}

/// A paper 1–5 occurrence on the AIAG-VDA 1–10 scale (module table).
pub fn aiag_vda_occurrence(o: u8) -> u8 {
    match o {
        1 => 1,
        2 => 4,
        3 => 6,
        4 => 8,
        _ => 10,
    }
}

/// A paper 1–5 detection on the AIAG-VDA 1–10 scale (module table).
pub fn aiag_vda_detection(d: u8) -> u8 {
    u8::min(d.max(1), 5) * 2
}

/// One aggregated FMEA row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FmeaTableRow {
    pub component: String,
    pub failure_mode: String,
    /// Distinct effects the simulations showed, in case order.
    pub effects: Vec<String>,
    /// Ratings on the table's scale.
    pub o: u8,
    pub s: u8,
    pub d: u8,
    /// The worst 1–5 ratings the results carry (equal to o/s/d on the paper scale).
    pub o_paper: u8,
    pub s_paper: u8,
    pub d_paper: u8,
    pub rpn: u32,
    /// Table III risk level on the 1–5 ratings (`G`/`Y`/`R`), empty if a rating is off-scale.
    pub risk_level: String,
    pub action_priority: String,
    /// Where O and D came from, as the results record it (distinct values).
    pub o_source: Vec<String>,
    pub d_source: Vec<String>,
    /// Cases of this failure mode, in campaign order.
    pub cases: Vec<String>,
    /// Cases of this failure mode that did not pass.
    pub failing_cases: Vec<String>,
}

/// The FMEA table of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FmeaTable {
    pub scale: &'static str,
    pub rows: Vec<FmeaTableRow>,
    /// Cases with no FMEA row (errored: nothing was assessed).
    pub unassessed_cases: Vec<String>,
}

fn push_distinct(v: &mut Vec<String>, s: &str) {
    if !v.iter().any(|x| x == s) {
        v.push(s.to_string());
    }
}

impl FmeaTable {
    /// Aggregates the cases' FMEA records by component × failure mode and rates the rows.
    pub fn from_results(results: &Results, scale: Scale) -> FmeaTable {
        Self::from_cases(results.cases.iter(), scale)
    }

    /// [`FmeaTable::from_results`] of results whose cases are read a pass at a time.
    pub fn from_stream(results: &ResultsStream, scale: Scale) -> FmeaTable {
        Self::from_cases(results.cases(), scale)
    }

    /// The table of one pass over the cases.
    fn from_cases<C: std::borrow::Borrow<CaseResult>>(
        cases: impl Iterator<Item = C>,
        scale: Scale,
    ) -> FmeaTable {
        let mut rows: Vec<FmeaTableRow> = Vec::new();
        let mut unassessed = Vec::new();
        for case in cases {
            let case = case.borrow();
            let Some(a) = &case.assessment else {
                unassessed.push(case.id.clone());
                continue;
            };
            let f = &a.fmea;
            let i = match rows
                .iter()
                .position(|r| r.component == f.component && r.failure_mode == f.failure_mode)
            {
                Some(i) => i,
                None => {
                    rows.push(FmeaTableRow {
                        component: f.component.clone(),
                        failure_mode: f.failure_mode.clone(),
                        effects: vec![],
                        o: 0,
                        s: 0,
                        d: 0,
                        o_paper: 0,
                        s_paper: 0,
                        d_paper: 0,
                        rpn: 0,
                        risk_level: String::new(),
                        action_priority: String::new(),
                        o_source: vec![],
                        d_source: vec![],
                        cases: vec![],
                        failing_cases: vec![],
                    });
                    rows.len() - 1
                }
            };
            let row = &mut rows[i];
            row.o_paper = row.o_paper.max(f.o);
            row.s_paper = row.s_paper.max(f.s);
            row.d_paper = row.d_paper.max(f.d);
            push_distinct(&mut row.effects, &f.effect);
            push_distinct(&mut row.o_source, &f.o_source);
            push_distinct(&mut row.d_source, &f.d_source);
            row.cases.push(case.id.clone());
            if case.verdict != Verdict::Pass {
                row.failing_cases.push(case.id.clone());
            }
        }
        for row in &mut rows {
            rate_row(row, scale);
        }
        // Stable: ties keep first-appearance order.
        rows.sort_by(|a, b| {
            ap_rank(&a.action_priority)
                .cmp(&ap_rank(&b.action_priority))
                .then(b.rpn.cmp(&a.rpn))
        });
        FmeaTable {
            scale: scale.as_str(),
            rows,
            unassessed_cases: unassessed,
        }
    }

    /// Rows with action priority H.
    pub fn high_priority(&self) -> impl Iterator<Item = &FmeaTableRow> {
        self.rows.iter().filter(|r| r.action_priority == "H")
    }

    /// `fmea.csv`: a header and one RFC 4180 record per row (lists joined with `; `).
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "component,failure_mode,effects,o,s,d,rpn,risk_level,action_priority,scale,o_source,d_source,cases\n",
        );
        for r in &self.rows {
            let fields = [
                csv_field(&r.component),
                csv_field(&r.failure_mode),
                csv_field(&r.effects.join(EFFECT_SEPARATOR)),
                r.o.to_string(),
                r.s.to_string(),
                r.d.to_string(),
                r.rpn.to_string(),
                r.risk_level.clone(),
                r.action_priority.clone(),
                self.scale.to_string(),
                csv_field(&r.o_source.join("; ")),
                csv_field(&r.d_source.join("; ")),
                csv_field(&r.cases.join("; ")),
            ];
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    /// The Markdown table (the body of `fmea.md` and of the certification report's worksheet).
    pub fn markdown_table(&self) -> String {
        let mut out = String::from(
            "| # | Component | Failure mode | Effects (simulation) | O | S | D | RL | RPN | AP | Cases |\n\
             |---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for (i, r) in self.rows.iter().enumerate() {
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                i + 1,
                md_cell(&r.component),
                md_cell(&r.failure_mode),
                md_cell(&r.effects.join(EFFECT_SEPARATOR)),
                r.o,
                r.s,
                r.d,
                md_cell(&r.risk_level),
                r.rpn,
                r.action_priority,
                md_cell(&r.cases.join(", ")),
            ));
        }
        out
    }

    /// `fmea.md`: title, scale, the table and notes on the ratings.
    pub fn to_markdown(&self) -> String {
        let mut out = String::from("# FMEA\n\n");
        out.push_str(&format!("{}\n\n", self.scale_note()));
        if self.rows.is_empty() {
            out.push_str("No assessed case: no failure mode to rate.\n");
        } else {
            out.push_str(&self.markdown_table());
        }
        out.push('\n');
        out.push_str(RATING_NOTE);
        out.push('\n');
        if !self.unassessed_cases.is_empty() {
            out.push_str(&format!(
                "\nNot rated (errored, no assessment): {}.\n",
                self.unassessed_cases.join(", ")
            ));
        }
        out
    }

    /// One sentence naming the scale.
    pub fn scale_note(&self) -> &'static str {
        if self.scale == Scale::AiagVda.as_str() {
            "Scale: AIAG & VDA 1–10 (ratings mapped from the paper's 1–5 by level meaning; AP from the handbook's DFMEA table; RL is Table III on the 1–5 ratings)."
        } else {
            "Scale: paper 1–5 (Table II); RL from Table III, AP from Table IV."
        }
    }
}

/// How the ratings were obtained, for readers of the table.
pub const RATING_NOTE: &str = "S follows from what the simulation showed (crash 5, failsafe without harm 4, mission lost 3, degraded but mission kept 2, unaffected 1); O from the fault catalog or campaign (else the claimed MTBF, else 3); D from the catalog or campaign (else autopilot detection: detected 1, not detected 5). Rows aggregate every case of a component × failure mode with the worst O, S and D. RPN = O × S × D; RPN > 30 is a higher-priority risk.";

/// Joins the distinct effects of a row (the effect texts themselves may contain `;`).
pub const EFFECT_SEPARATOR: &str = " / ";

fn ap_rank(ap: &str) -> u8 {
    match ap {
        "H" => 0,
        "M" => 1,
        "L" => 2,
        _ => 3,
    }
}

fn rate_row(row: &mut FmeaTableRow, scale: Scale) {
    let (o, s, d) = match scale {
        Scale::Paper => (row.o_paper, row.s_paper, row.d_paper),
        Scale::AiagVda => (
            aiag_vda_occurrence(row.o_paper),
            aiag_vda_severity(row.s_paper),
            aiag_vda_detection(row.d_paper),
        ),
    };
    row.o = o;
    row.s = s;
    row.d = d;
    row.rpn = fmea::rpn(o, s, d);
    row.risk_level = fmea::risk_level(row.o_paper, row.s_paper)
        .map(|r| r.to_string())
        .unwrap_or_default();
    let ap: Option<ActionPriority> = match scale {
        Scale::Paper => fmea::rate(
            Scale::Paper,
            FailureMode {
                component: row.component.clone(),
                failure_mode: row.failure_mode.clone(),
                effect: String::new(),
                o,
                s,
                d,
            },
        )
        .ok()
        .map(|r| r.action_priority),
        Scale::AiagVda => action_priority_aiag_vda(s, o, d),
    };
    // A rating off the scale (hand-edited results) gets no AP rather than a guessed one.
    row.action_priority = ap.map(|a| a.to_string()).unwrap_or_default();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_aiag_vda_mapping_is_monotonic_and_spans_the_scale() {
        let maps: [fn(u8) -> u8; 3] = [aiag_vda_severity, aiag_vda_occurrence, aiag_vda_detection];
        for m in maps {
            let v: Vec<u8> = (1..=5).map(m).collect();
            assert!(v.windows(2).all(|w| w[0] < w[1]), "{v:?}");
            assert_eq!(v[4], 10);
        }
    }

    #[test]
    fn mapped_ratings_keep_the_paper_action_priority_of_the_motor_rows_of_table_viii() {
        // Motor circuit failure 3 5 4 → H; loss of efficiency 3 3 4 → M; battery low voltage 3 2 3 → L.
        for ((o, s, d), ap) in [((3, 5, 4), "H"), ((3, 3, 4), "M"), ((3, 2, 3), "L")] {
            let got = action_priority_aiag_vda(
                aiag_vda_severity(s),
                aiag_vda_occurrence(o),
                aiag_vda_detection(d),
            )
            .map(|a| a.to_string());
            assert_eq!(got.as_deref(), Some(ap), "O{o} S{s} D{d}");
        }
    }
}
