//! The effect check of an injected fault: did it visibly act on the vehicle or its sensors, and
//! by which number? The simulator, a remote autopilot and the test plant produce it; the flight
//! outcome and results.json carry it unchanged.

use serde::{Deserialize, Serialize};

/// The verdict of one fault's effect check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectCheck {
    /// The case's fault index the kind was injected under (`fault` in results.json).
    #[serde(rename = "fault")]
    pub slot: usize,
    /// The fault kind's name.
    pub kind: String,
    /// The fault visibly acted.
    pub effective: bool,
    /// The deciding number (unit and meaning in `evidence`).
    pub metric: f64,
    /// The number in words. results.json leaves it out of an effective check (it is in the
    /// case's `flights/CASE.json`); empty = not written.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub evidence: String,
}
