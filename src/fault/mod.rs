//! Faults: IDs as users write them, the typed kinds the simulator implements, and the
//! versioned catalogs that map one to the other.
//!
//! One home per kind: its parameters and their names ([`FaultKind`], [`params`]), its fixed random
//! stream ([`FaultKind::stream_id`]), its own duration, its default penalty and FMEA ratings.

mod catalog;
mod decode;
mod effect;
mod fmea;
mod id;
mod kind;
pub mod params;

pub use catalog::{Catalog, CatalogEntry, DEFAULT_CATALOG, ParamDoc};
pub use decode::{Decoder, Unlisted};
pub use effect::EffectCheck;
pub use fmea::FmeaInfo;
pub use id::{FaultId, FaultIdError};
pub use kind::{BaroFault, FaultKind, KIND_NAMES, NoiseModel, Sensor};
pub use params::KindError;
