//! rflysat: declarative UAV safety-test campaigns turned into safety evidence.
//!
//! The modules follow the data flow of a run:
//!
//! ```text
//! campaign (YAML) ──expand──▶ case ──runner──▶ sil flight | hil rig ──▶ trace
//!      │                                                               │
//!   fault catalog, frames                                          assessment ──▶ results ──▶ reporters
//! ```
//!
//! Each stage owns one module and hands plain typed data to the next. Units are SI, world
//! frame NED, body frame FRD; names carry the unit when it is not obvious (`alt_m`).
//!
//! # Layers
//!
//! The top-level modules, bottom up. A module may import only modules of lower layers (never
//! one of its own layer or above); `tests/core/layering.rs` reads `src/` and fails on any other
//! import. `docs/architecture.md` says what each layer owns and where new things go.
//!
//! ```text
//! layer  0: basics
//! layer  1: fault frame signals
//! layer  2: case trace
//! layer  3: campaign
//! layer  4: results
//! layer  5: sim autopilot
//! layer  6: mission
//! layer  7: flight
//! layer  8: hil
//! layer  9: assess
//! layer 10: logs montecarlo search compare
//! layer 11: runner merge gate
//! layer 12: report
//! layer 13: app
//! layer 14: cli
//! ```

pub mod app;
pub mod assess;
pub mod autopilot;
pub mod basics;
pub mod campaign;
pub mod case;
pub mod cli;
pub mod compare;
pub mod fault;
pub mod flight;
pub mod frame;
pub mod gate;
pub mod hil;
pub mod logs;
pub mod merge;
pub mod mission;
pub mod montecarlo;
pub mod report;
pub mod results;
pub mod runner;
pub mod search;
pub mod signals;
pub mod sim;
pub mod trace;
