//! The FMEA ratings a fault carries from its catalog entry or campaign definition.

use super::FaultKind;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Ratings that feed the FMEA row of a fault, from the catalog or the campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct FmeaInfo {
    /// Component (e.g. "motor", "IMU").
    pub component: String,
    /// Failure mode (e.g. "loss of efficiency").
    pub failure_mode: String,
    /// Occurrence rating 1–5, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occurrence: Option<u8>,
    /// Detection rating 1–5 from the catalog/campaign; `None` = rate from the autopilot's detection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detection: Option<u8>,
    /// Claimed MTBF of the component (h), if the campaign states one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mtbf_h: Option<f64>,
    /// The campaign's `fmea:` (not the catalog) set `occurrence` / `detection`: the FMEA row
    /// says `campaign` as their source.
    #[serde(skip)]
    pub occurrence_from_campaign: bool,
    #[serde(skip)]
    pub detection_from_campaign: bool,
}

impl FaultKind {
    /// The FMEA ratings of a fault given by kind alone (no catalog entry): the sensor it acts on
    /// (or the kind) as component, the kind's name as failure mode, no ratings.
    pub fn default_fmea(&self) -> FmeaInfo {
        FmeaInfo {
            component: self
                .sensor()
                .map(|s| s.name().to_string())
                .unwrap_or_else(|| self.name().to_string()),
            failure_mode: self.name().replace('_', " "),
            ..FmeaInfo::default()
        }
    }
}
