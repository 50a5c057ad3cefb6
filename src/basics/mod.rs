//! Input basics every layer may use and that use no other part of the crate: YAML parsing with
//! source spans, `FILE:LINE:COL` diagnostics and exit codes, file-safe identifiers, atomic file
//! writes, reference-exact rounding, and the transcendental functions (`math`) that give the same
//! bits on every x86-64 CPU.

pub mod diag;
pub mod fs;
pub mod ids;
pub mod math;
pub mod num;
pub mod yaml;
