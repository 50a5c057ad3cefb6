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

pub mod assess;
pub mod autopilot;
pub mod campaign;
pub mod case;
pub mod cli;
pub mod compare;
pub mod diag;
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
