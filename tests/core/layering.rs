//! The layer order stated in `src/lib.rs` holds: every `crate::…` path in `src/` names a module
//! of a lower layer than the module it is written in (or the module itself). Comments are not
//! imports; `#[cfg(test)]` code counts like any other.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Layer of each top-level module, from the `layer N: a b c` lines of src/lib.rs.
fn layers(lib_rs: &str) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for line in lib_rs.lines() {
        let Some(rest) = line.trim_start_matches("//!").trim().strip_prefix("layer") else {
            continue;
        };
        let Some((n, mods)) = rest.split_once(':') else {
            continue;
        };
        let Ok(n) = n.trim().parse::<usize>() else {
            continue;
        };
        for m in mods.split_whitespace() {
            assert!(out.insert(m.to_string(), n).is_none(), "`{m}` listed twice");
        }
    }
    out
}

/// The text without `//` line comments and `/* */` block comments (string literals are kept;
/// a `//` inside one cuts the rest of that line, which only ever drops paths, never adds them).
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        let line_c = rest.find("//");
        let block_c = rest.find("/*");
        match (line_c, block_c) {
            (Some(l), b) if b.is_none_or(|b| l < b) => {
                out.push_str(&rest[..l]);
                rest = &rest[l..];
                rest = rest.find('\n').map_or("", |e| &rest[e..]);
            }
            (_, Some(b)) => {
                out.push_str(&rest[..b]);
                rest = rest[b + 2..]
                    .find("*/")
                    .map_or("", |e| &rest[b + 2 + e + 2..]);
            }
            _ => {
                out.push_str(rest);
                rest = "";
            }
        }
    }
    out
}

/// Top-level modules named by the `crate::` paths of `code`, with their line numbers:
/// `crate::a::b`, and each first segment of a `crate::{a::x, b}` group.
fn crate_paths(code: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        if code[..i]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
        {
            continue; // `other_crate::` and the like
        }
        let line = code[..i].matches('\n').count() + 1;
        let after = &code[i + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            // Split at the group's own commas; each segment starts with a module name.
            let mut depth = 0usize;
            let mut segment_start = 0;
            let mut segments = Vec::new();
            for (j, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        segments.push(&group[segment_start..j]);
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        segments.push(&group[segment_start..j]);
                        segment_start = j + 1;
                    }
                    _ => {}
                }
            }
            for seg in segments {
                let ident: String = seg
                    .trim_start()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !ident.is_empty() {
                    out.push((line, ident));
                }
            }
        } else {
            let ident: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !ident.is_empty() {
                out.push((line, ident));
            }
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("read src/") {
        let p = e.expect("dir entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every import against the order, as `file:line: a (layer i) imports b (layer j)`.
fn violations(src: &Path) -> Vec<String> {
    let lib = std::fs::read_to_string(src.join("lib.rs")).expect("src/lib.rs");
    let order = layers(&lib);
    let mut bad = Vec::new();
    for m in lib.lines().filter_map(|l| l.strip_prefix("pub mod ")) {
        let m = m.trim_end_matches(';');
        if !order.contains_key(m) {
            bad.push(format!("src/lib.rs: module `{m}` has no layer"));
        }
    }
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files.sort();
    for f in files {
        let rel = f.strip_prefix(src).expect("under src");
        let top = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .expect("file name")
            .trim_end_matches(".rs")
            .to_string();
        if top == "lib" || top == "main" {
            continue;
        }
        let Some(&own) = order.get(&top) else {
            bad.push(format!(
                "src/{}: module `{top}` has no layer",
                rel.display()
            ));
            continue;
        };
        let code = strip_comments(&std::fs::read_to_string(&f).expect("read source"));
        for (line, m) in crate_paths(&code) {
            let Some(&theirs) = order.get(&m) else {
                continue; // a crate-root item, not a module
            };
            if m != top && theirs >= own {
                bad.push(format!(
                    "src/{}:{line}: `{top}` (layer {own}) imports `{m}` (layer {theirs})",
                    rel.display()
                ));
            }
        }
    }
    bad
}

#[test]
fn every_import_goes_down_the_stated_layer_order() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let bad = violations(&src);
    assert!(
        bad.is_empty(),
        "imports against the layer order of src/lib.rs:\n{}",
        bad.join("\n")
    );
}

#[test]
fn an_upward_or_sideways_import_is_reported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = dir.path();
    std::fs::write(
        src.join("lib.rs"),
        "//! layer 0: basics\n//! layer 1: fault frame\n//! layer 2: runner\n\
         pub mod basics;\npub mod fault;\npub mod frame;\npub mod runner;\npub mod stray;\n",
    )
    .unwrap();
    std::fs::write(
        src.join("basics.rs"),
        "// crate::runner in a comment is no import\n",
    )
    .unwrap();
    std::fs::create_dir(src.join("fault")).unwrap();
    std::fs::write(
        src.join("fault/mod.rs"),
        "use crate::basics::x;\nuse crate::{frame::F, runner::{a, b}};\n",
    )
    .unwrap();
    std::fs::write(src.join("runner.rs"), "fn f() { crate::fault::g(); }\n").unwrap();
    let bad = violations(src);
    assert_eq!(
        bad,
        [
            "src/lib.rs: module `stray` has no layer",
            "src/fault/mod.rs:2: `fault` (layer 1) imports `frame` (layer 1)",
            "src/fault/mod.rs:2: `fault` (layer 1) imports `runner` (layer 2)",
        ]
    );
}

/// Every `crate::` path in `report/` that names a module other than results, basics or report,
/// as `file:line: path`.
fn report_imports_beyond_results(src: &Path) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(&src.join("report"), &mut files);
    files.sort();
    let mut bad = Vec::new();
    for f in files {
        let code = strip_comments(&std::fs::read_to_string(&f).expect("read source"));
        let lines: Vec<&str> = code.lines().collect();
        for (line, m) in crate_paths(&code) {
            if ["results", "basics", "report"].contains(&m.as_str()) {
                continue;
            }
            let text = lines.get(line - 1).copied().unwrap_or("");
            bad.push(format!(
                "src/{}:{line}: report imports `{m}`: {}",
                f.strip_prefix(src).expect("under src").display(),
                text.trim()
            ));
        }
    }
    bad
}

#[test]
fn report_depends_on_results_alone() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let bad = report_imports_beyond_results(&src);
    assert!(
        bad.is_empty(),
        "report must render results, not recompute them:\n{}",
        bad.join("\n")
    );
}

#[test]
fn a_report_import_of_another_stage_is_reported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = dir.path();
    std::fs::create_dir(src.join("report")).unwrap();
    std::fs::write(
        src.join("report/mod.rs"),
        "use crate::results::Results;\nuse crate::results::fmea::Scale;\n\
         // crate::gate in a comment\nfn f() { crate::gate::Outcome::of(r); }\n",
    )
    .unwrap();
    assert_eq!(
        report_imports_beyond_results(src),
        ["src/report/mod.rs:4: report imports `gate`: fn f() { crate::gate::Outcome::of(r); }"]
    );
}
