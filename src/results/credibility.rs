//! The campaign summary of the cases' credibility entries (fall agreement with the real log,
//! Eq. 7 on the pre-fault tracking error), a function of the results alone.

use super::CaseResult;
use serde::Serialize;

/// Campaign summary of the cases' credibility entries.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct CredibilitySummary {
    /// Cases with a credibility entry, and those whose real log was found and read.
    pub cases: usize,
    pub compared: usize,
    /// Fall / no-fall agreement: agreeing cases out of `compared`.
    pub fall_agree: usize,
    /// Eq. 7 on the pre-fault tracking error: passing cases out of those with an η.
    pub eta_passed: usize,
    pub eta_evaluated: usize,
    /// Cases whose real log is missing or unreadable.
    pub missing: Vec<String>,
    /// Cases whose SIL flight ends differently from the real one.
    pub disagreeing: Vec<String>,
}

impl CredibilitySummary {
    /// The summary over a run's cases; `None` when no case has a credibility entry.
    pub fn of<C: std::borrow::Borrow<CaseResult>>(
        cases: impl IntoIterator<Item = C>,
    ) -> Option<CredibilitySummary> {
        let mut s = CredibilitySummary::default();
        for r in cases {
            let r = r.borrow();
            let Some(c) = r.assessment.as_ref().and_then(|a| a.credibility.as_ref()) else {
                continue;
            };
            s.cases += 1;
            match c.fall_agrees {
                Some(agree) => {
                    s.compared += 1;
                    if agree {
                        s.fall_agree += 1;
                    } else {
                        s.disagreeing.push(r.id.clone());
                    }
                }
                None => s.missing.push(r.id.clone()),
            }
            if let Some(p) = c.passed {
                s.eta_evaluated += 1;
                s.eta_passed += usize::from(p);
            }
        }
        (s.cases > 0).then_some(s)
    }

    /// One line for the end of a run.
    pub fn line(&self) -> String {
        let mut t = format!(
            "credibility: fall/no-fall agrees with the real log in {}/{} cases; pre-fault tracking (Eq. 7) passes in {}/{}",
            self.fall_agree, self.compared, self.eta_passed, self.eta_evaluated
        );
        if !self.disagreeing.is_empty() {
            t.push_str(&format!("; differ: {}", self.disagreeing.join(", ")));
        }
        if !self.missing.is_empty() {
            t.push_str(&format!(
                "; real log not found/unreadable: {}",
                self.missing.len()
            ));
        }
        t
    }
}
