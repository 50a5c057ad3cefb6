//! Integration tests: real flight logs: ULog, truth folders, the public data set, offline assessment, credibility.
//!
//! One test binary per area (each file below was a binary of its own): linking a handful of
//! binaries instead of dozens is most of a clean test build on two cores.

mod logs_assess;
mod logs_campaign;
mod logs_common;
mod logs_credibility;
mod logs_dataset;
mod logs_flight_ulog;
mod logs_sensor_agreement;
mod logs_stats;
mod logs_ulog;
mod logs_ulog_read;
#[path = "../px4_common/mod.rs"]
mod px4_common;
