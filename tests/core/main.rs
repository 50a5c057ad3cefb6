//! Integration tests: campaign files, catalogs, frames, the safety math (profust, ELOS, FMEA, credibility), Monte Carlo, searches, the layer order.
//!
//! One test binary per area (each file below was a binary of its own): linking a handful of
//! binaries instead of dozens is most of a clean test build on two cores.

mod assess_own_ulog;
mod campaign_bad_files;
mod campaign_cli;
mod campaign_expansion;
mod catalog_decoding;
mod frames_files;
mod layering;
mod mission_refused;
mod montecarlo_families;
mod montecarlo_wilson;
mod options_act;
mod profust_cli;
mod profust_golden;
mod profust_reference;
mod safety_math_credibility;
mod safety_math_elos;
mod safety_math_fmea;
mod search_bisection;
mod validate_one_pass;
