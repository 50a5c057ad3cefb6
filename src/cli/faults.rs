//! `rflysat faults list|show`: the fault IDs of a catalog and how their floats decode.

use super::validate::print_errors;
use crate::basics::diag::{EXIT_INFRA, EXIT_INVALID_INPUT, EXIT_OK};
use crate::fault::{Catalog, CatalogEntry, FaultId};
use clap::Subcommand;
use std::process::ExitCode;

#[derive(Debug, Subcommand)]
pub enum FaultsCommand {
    /// List the catalog's fault IDs.
    List {
        /// Catalog: built-in name (rflysim-default, rflysim-2022-code) or file.
        #[arg(long, default_value = crate::fault::DEFAULT_CATALOG)]
        catalog: String,
        #[arg(long)]
        json: bool,
    },
    /// Show one fault ID (decimal 123544 or hex 1E298 / 0x1E298).
    Show {
        id: String,
        #[arg(long, default_value = crate::fault::DEFAULT_CATALOG)]
        catalog: String,
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: &FaultsCommand) -> ExitCode {
    let (FaultsCommand::List { catalog, .. } | FaultsCommand::Show { catalog, .. }) = cmd;
    let cat = match Catalog::resolve(catalog, None) {
        Ok(c) => c,
        Err(e) => {
            print_errors(&e);
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    match cmd {
        FaultsCommand::List { json: true, .. } => print_json(&cat),
        FaultsCommand::List { json: false, .. } => {
            say!("catalog {}: {}", cat.name, cat.description);
            say!(
                "{:<7} {:<6} {:<10} {:<26} {:<40} {:<5} NAME",
                "ID",
                "HEX",
                "SUBSYSTEM",
                "KIND",
                "DECODER",
                "K"
            );
            for e in &cat.entries {
                say!(
                    "{:<7} {:<6} {:<10} {:<26} {:<40} {:<5} {}",
                    e.id.0,
                    e.hex,
                    e.subsystem,
                    e.kind,
                    decoder_text(e),
                    e.penalty_k,
                    e.name
                );
            }
            ExitCode::from(EXIT_OK)
        }
        FaultsCommand::Show { id, json, .. } => {
            let id: FaultId = match id.parse() {
                Ok(i) => i,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(EXIT_INVALID_INPUT);
                }
            };
            let Some(e) = cat.lookup(id) else {
                eprintln!(
                    "unknown fault ID {id} ({}) in catalog `{}`; `rflysat faults list --catalog {}` lists them",
                    id.hex(),
                    cat.name,
                    cat.name
                );
                return ExitCode::from(EXIT_INVALID_INPUT);
            };
            if *json {
                return print_json(e);
            }
            say!(
                "{} (hex {}) in catalog {}: {}",
                e.id,
                e.hex,
                cat.name,
                e.name
            );
            say!("  subsystem:  {}", e.subsystem);
            say!("  kind:       {}", e.kind);
            say!("  decoder:    {}", decoder_text(e));
            for p in &e.params {
                say!("  param:      {} [{}]: {}", p.name, p.unit, p.doc);
            }
            say!("  penalty k:  {}", e.penalty_k);
            let r = |x: Option<u8>| x.map(|v| v.to_string()).unwrap_or_else(|| "-".into());
            say!(
                "  FMEA:       {} / {} (O {}, D {})",
                e.fmea.component,
                e.fmea.failure_mode,
                r(e.fmea.occurrence),
                r(e.fmea.detection)
            );
            for (k, f) in &e.fmea_by_effect {
                say!(
                    "  FMEA when {k}: {} / {} (O {}, D {})",
                    f.component,
                    f.failure_mode,
                    r(f.occurrence),
                    r(f.detection)
                );
            }
            if let Some([u, t, i]) = e.px4_failure {
                say!("  PX4 failure: unit {u}, type {t}, instance {i}");
            }
            if let Some(n) = &e.notes {
                say!("  notes:      {n}");
            }
            ExitCode::from(EXIT_OK)
        }
    }
}

fn decoder_text(e: &CatalogEntry) -> String {
    e.decoder.to_string()
}

fn print_json<T: serde::Serialize>(v: &T) -> ExitCode {
    match serde_json::to_string_pretty(v) {
        Ok(s) => {
            say!("{s}");
            ExitCode::from(EXIT_OK)
        }
        Err(e) => {
            eprintln!("cannot serialise: {e}");
            ExitCode::from(EXIT_INFRA)
        }
    }
}
