//! Integration tests: reports (JUnit, FMEA, certification, HTML), regression, scale-out (shards, merge, deploy, scripts) and the CLI beyond a single run.
//!
//! One test binary per area (each file below was a binary of its own): linking a handful of
//! binaries instead of dozens is most of a clean test build on two cores.

mod beyond_cli;
mod certification_provenance;
mod cli_behaviour;
mod fault_names;
mod fmea_evidence;
mod gate_outcome;
mod gate_registry;
mod mission_completion;
mod report_chromium;
mod report_fixture;
mod report_junitparser;
mod report_outputs;
mod report_regression;
mod results_file;
mod scaleout_deploy;
mod scaleout_end_to_end;
mod scaleout_merge;
mod scaleout_scripts;
mod scaleout_shard;
