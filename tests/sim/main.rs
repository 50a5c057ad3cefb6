//! Integration tests: the simulator, the built-in autopilot and SIL flights.
//!
//! One test binary per area (each file below was a binary of its own): linking a handful of
//! binaries instead of dozens is most of a clean test build on two cores.

mod autopilot_failsafes;
mod autopilot_params;
mod flight_dataset;
mod flight_hover;
mod flight_paper_cases;
mod mission_reference_defaults;
mod portable_results;
mod sim_analytic;
mod sim_faults;
mod sim_reference;
