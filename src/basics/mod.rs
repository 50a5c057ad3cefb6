//! Input basics every layer may use and that use no other part of the crate: YAML parsing with
//! source spans, `FILE:LINE:COL` diagnostics and exit codes, file-safe identifiers, atomic file
//! writes, reference-exact rounding.

pub mod diag;
pub mod fs;
pub mod ids;
pub mod num;
pub mod yaml;
