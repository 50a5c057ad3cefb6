//! Integration tests: the MAVLink HIL rig: links, codec, driver, commander, emulated and peer autopilots.
//!
//! One test binary per area (each file below was a binary of its own): linking a handful of
//! binaries instead of dozens is most of a clean test build on two cores.

mod hil_cli;
mod hil_commander;
mod hil_common;
mod hil_echo;
mod hil_emulate;
mod hil_pty;
mod hil_run;
mod hil_sim;
mod hil_statustext;
mod hil_tcp;
#[path = "../px4_common/mod.rs"]
mod px4_common;
mod px4_instances;
mod twin_run;
