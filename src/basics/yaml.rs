//! YAML plumbing shared by campaign, catalog and frame files: parsing with serde-saphyr,
//! turning its errors into `FILE:LINE:COL` diagnostics, and source locations kept on values.

use super::diag::Diagnostic;
use schemars::JsonSchema;
use serde::{Deserialize, Deserializer};
use std::borrow::Cow;
use std::path::Path;

/// Largest input accepted, in bytes: campaign, catalog and frame files are small text files.
pub const MAX_FILE_BYTES: usize = 8 * 1024 * 1024;

/// A value together with where it was written (1-based line and column, byte range).
///
/// Wraps [`serde_saphyr::Spanned`] so the campaign types can also derive a JSON Schema (the
/// schema of `At<T>` is the schema of `T`).
#[derive(Debug, Clone, PartialEq)]
pub struct At<T> {
    pub value: T,
    pub line: usize,
    pub col: usize,
    /// Byte offset and length of the node in the source, when known.
    pub bytes: Option<(usize, usize)>,
}

impl<T> At<T> {
    /// A value with no known location (line/column 0, reported as 1:1).
    pub fn unplaced(value: T) -> Self {
        At {
            value,
            line: 0,
            col: 0,
            bytes: None,
        }
    }

    /// A diagnostic at this value's location.
    pub fn diag(&self, file: &Path, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(file, self.line, self.col, message)
    }

    /// The source text of this node, if its byte range is known.
    pub fn source<'s>(&self, text: &'s str) -> Option<&'s str> {
        let (off, len) = self.bytes?;
        text.get(off..off.checked_add(len)?)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for At<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = serde_saphyr::Spanned::<T>::deserialize(d)?;
        let loc = s.referenced;
        let span = loc.span();
        let bytes = match (span.byte_offset(), span.byte_len()) {
            (Some(o), Some(l)) => usize::try_from(o).ok().zip(usize::try_from(l).ok()),
            _ => None,
        };
        Ok(At {
            value: s.value,
            line: loc.line() as usize,
            col: loc.column() as usize,
            bytes,
        })
    }
}

impl<T: JsonSchema> JsonSchema for At<T> {
    fn schema_name() -> Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        T::json_schema(generator)
    }
    fn inline_schema() -> bool {
        T::inline_schema()
    }
}

/// Parse YAML text into `T`; a syntax or type error becomes one located diagnostic.
pub fn parse<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T, Diagnostic> {
    if text.len() > MAX_FILE_BYTES {
        return Err(Diagnostic::new(
            file,
            1,
            1,
            format!("file is larger than {MAX_FILE_BYTES} bytes: expected a small YAML text file"),
        ));
    }
    if text
        .lines()
        .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'))
    {
        return Err(Diagnostic::new(
            file,
            1,
            1,
            "file is empty: expected a YAML mapping",
        ));
    }
    serde_saphyr::from_str::<T>(text).map_err(|e| saphyr_diag(&e, file))
}

/// Largest file [`parse_all`] splits to find more than one type error.
const MAX_SPLIT_BYTES: usize = 1024 * 1024;
/// Most items [`parse_all`] parses one at a time.
const MAX_SPLIT_ITEMS: usize = 200;

/// [`parse`], reporting every type error of a file whose YAML is well formed, one per item.
///
/// serde stops at the first error, so after a type error (unknown key, wrong type, missing
/// field) each top-level entry of the file — each list item, and each entry of the mappings
/// named in `collections`, on a line of its own — is parsed again alone: the file with every
/// other entry blanked (lines kept, so locations stay those of the file) and the top-level keys
/// in `keep` (required scalars such as `name`) left in. A syntax error is reported alone, as
/// the YAML after it cannot be trusted.
pub fn parse_all<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &Path,
    keep: &[&str],
    collections: &[&str],
) -> Result<T, Vec<Diagnostic>> {
    split_errors::<T>(text, file, keep, collections).map_err(|s| s.errors)
}

/// What [`split_errors`] found in a file that does not parse.
struct Split<'t> {
    /// Every type error, one per failing item, in file order (or the syntax error alone).
    errors: Vec<Diagnostic>,
    /// The file's lines, its units (see [`item_units`]) and whether each unit failed alone;
    /// `None` when the YAML is malformed or the file too large to split.
    #[allow(clippy::type_complexity)]
    items: Option<(Vec<&'t str>, Vec<(usize, usize, usize)>, Vec<bool>)>,
}

/// [`parse_all`]'s work, keeping which units failed so [`parse_all_partial`] can leave them
/// out without parsing each of them a second time.
fn split_errors<'t, T: serde::de::DeserializeOwned>(
    text: &'t str,
    file: &Path,
    keep: &[&str],
    collections: &[&str],
) -> Result<T, Split<'t>> {
    let first = match parse::<T>(text, file) {
        Ok(v) => return Ok(v),
        Err(d) => d,
    };
    let well_formed = serde_saphyr::from_str::<serde::de::IgnoredAny>(text).is_ok();
    if !well_formed || text.len() > MAX_SPLIT_BYTES {
        return Err(Split {
            errors: vec![first],
            items: None,
        });
    }
    let (lines, kept, units) = item_units(text, keep, collections);
    let mut all = vec![first];
    let mut failed = Vec::with_capacity(units.len());
    for unit in &units {
        let Err(d) = parse::<T>(&unit_text(&lines, &kept, unit), file) else {
            failed.push(false);
            continue;
        };
        failed.push(true);
        let artefact = d.message.contains("alias")
            || d.message.contains("anchor")
            || keep
                .iter()
                .any(|k| d.message.starts_with(&format!("missing field `{k}`")));
        if !artefact {
            all.push(d);
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    all.retain(|d| seen.insert((d.line, d.col, d.message.clone())));
    all.sort_by_key(|d| (d.line, d.col));
    Err(Split {
        errors: all,
        items: Some((lines, units, failed)),
    })
}

/// What [`parse_all_partial`] could read of a file with type errors.
#[derive(Debug)]
pub struct Partial<T> {
    /// The file without the items that failed (their lines blanked, so locations stay those
    /// of the file), parsed; `None` when even that does not parse (or the YAML is malformed).
    pub rest: Option<T>,
    /// The text `rest` was parsed from.
    pub rest_text: String,
    /// Every type error, one per failing item, in file order.
    pub errors: Vec<Diagnostic>,
    /// Top-level keys whose whole section was left out.
    pub removed_sections: Vec<String>,
    /// Names of the items left out: a mapping entry's key, a list item's `id`/`name` (when on
    /// its first line).
    pub removed_names: Vec<String>,
}

/// [`parse_all`], and then the file again without every item that had a type error, so the
/// caller can check the values of the rest (and leave out what depends on a removed item).
/// `Ok` when the whole file parses. Each item is parsed alone once, for both.
pub fn parse_all_partial<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &Path,
    keep: &[&str],
    collections: &[&str],
) -> Result<T, Partial<T>> {
    let split = match split_errors::<T>(text, file, keep, collections) {
        Ok(v) => return Ok(v),
        Err(s) => s,
    };
    let mut partial = Partial {
        rest: None,
        rest_text: String::new(),
        errors: split.errors,
        removed_sections: Vec::new(),
        removed_names: Vec::new(),
    };
    let Some((lines, units, failed)) = split.items else {
        return Err(partial);
    };
    let mut blank = vec![false; lines.len()];
    for (&(h, a, b), _) in units.iter().zip(&failed).filter(|(_, f)| **f) {
        let key = lines[h].split(':').next().unwrap_or("").trim().to_string();
        if a == h {
            partial.removed_sections.push(key);
            blank[h..b].iter_mut().for_each(|x| *x = true);
            continue;
        }
        blank[a..b].iter_mut().for_each(|x| *x = true);
        let first = lines[a].trim_start().trim_start_matches('-').trim_start();
        let name = if lines[a].trim_start().starts_with('-') {
            // `- {id: X, …}` or `- id: X`.
            let body = first.trim_start_matches('{');
            body.split(',').find_map(|kv| {
                let (k, v) = kv.split_once(':')?;
                matches!(k.trim(), "id" | "name").then(|| {
                    v.trim()
                        .trim_end_matches('}')
                        .trim()
                        .trim_matches(|c| c == '"' || c == '\'')
                        .to_string()
                })
            })
        } else {
            first.split(':').next().map(|k| k.trim().to_string())
        };
        partial.removed_names.extend(name.filter(|n| !n.is_empty()));
    }
    // Nothing found to leave out: the errors are not in one item (or the file is too large
    // to split), so nothing else can be checked.
    if !blank.iter().any(|b| *b) {
        return Err(partial);
    }
    let mut rest = String::with_capacity(text.len());
    for (i, l) in lines.iter().enumerate() {
        if !blank[i] {
            rest.push_str(l);
        }
        rest.push('\n');
    }
    partial.rest = parse::<T>(&rest, file).ok();
    partial.rest_text = rest;
    Err(partial)
}

/// The text one unit is parsed from: the unit (with its section header) and the kept lines,
/// every other line blank.
fn unit_text(lines: &[&str], kept: &[bool], &(h, a, b): &(usize, usize, usize)) -> String {
    let mut out = String::new();
    for (i, l) in lines.iter().enumerate() {
        if kept[i] || i == h || (a..b).contains(&i) {
            out.push_str(l);
        }
        out.push('\n');
    }
    out
}

/// The file's lines, which of them every text keeps, and its units: (section header line,
/// item start, item end); a whole section starts at its header.
#[allow(clippy::type_complexity)]
fn item_units<'t>(
    text: &'t str,
    keep: &[&str],
    collections: &[&str],
) -> (Vec<&'t str>, Vec<bool>, Vec<(usize, usize, usize)>) {
    let lines: Vec<&str> = text.lines().collect();
    let indent = |l: &str| l.len() - l.trim_start_matches(' ').len();
    let content = |l: &str| {
        let t = l.trim_start_matches(' ');
        !t.is_empty() && !t.starts_with('#')
    };
    let top: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i];
            content(l)
                && indent(l) == 0
                && !l.starts_with('-')
                && !l.starts_with("...")
                && !l.starts_with('%')
        })
        .collect();
    // (section header line, item start, item end); a whole section starts at its header.
    let mut units: Vec<(usize, usize, usize)> = Vec::new();
    let mut kept = vec![false; lines.len()];
    for (k, &h) in top.iter().enumerate() {
        let end = top.get(k + 1).copied().unwrap_or(lines.len());
        let key = lines[h].split(':').next().unwrap_or("").trim();
        if keep.contains(&key) {
            kept[h..end].iter_mut().for_each(|x| *x = true);
            continue;
        }
        let value_inline = lines[h]
            .split_once(':')
            .is_some_and(|(_, v)| content(v.trim_start()));
        let body: Vec<usize> = (h + 1..end).filter(|&i| content(lines[i])).collect();
        let mut starts = Vec::new();
        if !value_inline && let Some(&f) = body.first() {
            let c = indent(lines[f]);
            let list = lines[f][c..].starts_with('-');
            if list || (c > 0 && collections.contains(&key)) {
                let mut ok = true;
                for &i in &body {
                    let ci = indent(lines[i]);
                    if ci < c || (ci == c && list != lines[i][c..].starts_with('-')) {
                        ok = false;
                    }
                    if ci == c {
                        starts.push(i);
                    }
                }
                if !ok {
                    starts.clear();
                }
            }
        }
        if starts.len() < 2 {
            units.push((h, h, end));
        } else {
            for (j, &st) in starts.iter().enumerate() {
                units.push((h, st, starts.get(j + 1).copied().unwrap_or(end)));
            }
        }
    }
    if let Some(&f) = top.first() {
        kept[..f].iter_mut().for_each(|x| *x = true);
    }
    units.truncate(MAX_SPLIT_ITEMS);
    (lines, kept, units)
}

/// Read a file as UTF-8 text; the error says what was expected.
pub fn read_text(path: &Path) -> Result<String, Diagnostic> {
    let bytes = std::fs::read(path)
        .map_err(|e| Diagnostic::new(path, 1, 1, format!("cannot read file: {e}")))?;
    if bytes.len() > MAX_FILE_BYTES {
        return Err(Diagnostic::new(
            path,
            1,
            1,
            format!("file is larger than {MAX_FILE_BYTES} bytes: expected a small YAML text file"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let (line, col) = line_col_of_byte(&e.as_bytes()[..e.utf8_error().valid_up_to()]);
        Diagnostic::new(path, line, col, "invalid UTF-8: expected a YAML text file")
    })
}

fn line_col_of_byte(prefix: &[u8]) -> (usize, usize) {
    let line = 1 + prefix.iter().filter(|&&b| b == b'\n').count();
    let col = 1 + prefix.iter().rev().take_while(|&&b| b != b'\n').count();
    (line, col)
}

/// Convert a serde-saphyr error into a diagnostic, adding "did you mean" for unknown keys.
pub fn saphyr_diag(e: &serde_saphyr::Error, file: &Path) -> Diagnostic {
    let (line, col) = e
        .location()
        .map(|l| (l.line() as usize, l.column() as usize))
        .unwrap_or((1, 1));
    let raw = e.without_snippet().to_string();
    Diagnostic::new(file, line, col, polish_message(&raw))
}

/// Strip location suffixes the library appends (we print our own) and add a suggestion to
/// serde's "unknown field/variant `x`, expected one of ..." messages.
fn polish_message(raw: &str) -> String {
    let mut msg = raw.lines().next().unwrap_or(raw).trim().to_string();
    if let Some(pos) = msg.find(" at line ") {
        msg.truncate(pos);
    }
    for (lib, ours) in [
        ("expected sequence start", "wrong type: expected a list"),
        ("expected mapping start", "wrong type: expected a mapping"),
        ("invalid floating point", "wrong type: expected a number"),
        ("invalid integer", "wrong type: expected a whole number"),
        (
            "invalid u64",
            "expected a whole number, zero or more (seeds, counts and indices cannot be negative)",
        ),
        (
            "invalid u32",
            "expected a whole number, zero or more (counts cannot be negative)",
        ),
        (
            "invalid u8",
            "expected a whole number from 0 to 255 (ratings, axes and indices cannot be negative)",
        ),
    ] {
        if msg.starts_with(lib) {
            msg = format!("{ours} ({lib})");
        }
    }
    if msg.starts_with("tabs disallowed") {
        msg = format!("a tab in the indentation: use spaces to indent YAML ({msg})");
    }
    if let Some(rest) = msg.strip_prefix("duplicate mapping key: ") {
        let key = rest.split(',').next().unwrap_or(rest).trim();
        msg = format!("duplicate key `{key}`: each key may appear only once in a mapping");
    }
    for what in ["unknown field `", "unknown variant `"] {
        if let Some(start) = msg.find(what) {
            let rest = &msg[start + what.len()..];
            let Some(end) = rest.find('`') else { continue };
            let given = &rest[..end];
            let expected: Vec<&str> = rest[end..].split('`').skip(2).step_by(2).collect();
            if let Some(best) = closest(given, expected.iter().copied()) {
                msg.push_str(&format!(" (did you mean `{best}`?)"));
            }
        }
    }
    msg
}

/// The candidate closest to `given` by edit distance, if it is close enough to be a typo.
pub fn closest<'a>(given: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(&given.to_ascii_lowercase(), &c.to_ascii_lowercase());
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    let (d, c) = best?;
    let limit = (given.chars().count().max(c.chars().count()) / 3).max(2);
    (d <= limit).then_some(c)
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_key_is_suggested_for_typos_only() {
        let keys = ["params", "onset", "clear", "duration_s"];
        assert_eq!(closest("parms", keys), Some("params"));
        assert_eq!(closest("onsett", keys), Some("onset"));
        assert_eq!(closest("zzzzzzzz", keys), None);
    }

    #[test]
    fn unknown_field_messages_get_a_suggestion() {
        let m = polish_message("unknown field `parms`, expected one of `id`, `params`");
        assert!(m.ends_with("(did you mean `params`?)"), "{m}");
    }
}

/// Any YAML scalar, as the parser typed it (used where the source spelling matters, such as
/// fault IDs: an unquoted `1E298` is the float 1·10²⁹⁸ to YAML 1.2).
#[derive(Debug, Clone, PartialEq)]
pub enum Scalar {
    Int(i128),
    Float(f64),
    Str(String),
    Bool(bool),
    Null,
}

impl<'de> Deserialize<'de> for Scalar {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Scalar;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a string")
            }
            fn visit_bool<E>(self, v: bool) -> Result<Scalar, E> {
                Ok(Scalar::Bool(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Scalar, E> {
                Ok(Scalar::Int(v.into()))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Scalar, E> {
                Ok(Scalar::Int(v.into()))
            }
            fn visit_i128<E>(self, v: i128) -> Result<Scalar, E> {
                Ok(Scalar::Int(v))
            }
            fn visit_u128<E: serde::de::Error>(self, v: u128) -> Result<Scalar, E> {
                i128::try_from(v)
                    .map(Scalar::Int)
                    .map_err(|_| E::custom("number too large"))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Scalar, E> {
                Ok(Scalar::Float(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<Scalar, E> {
                Ok(Scalar::Str(v.to_string()))
            }
            fn visit_unit<E>(self) -> Result<Scalar, E> {
                Ok(Scalar::Null)
            }
            fn visit_none<E>(self) -> Result<Scalar, E> {
                Ok(Scalar::Null)
            }
        }
        d.deserialize_any(V)
    }
}

impl JsonSchema for Scalar {
    fn schema_name() -> Cow<'static, str> {
        "FaultIdText".into()
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A RflySim fault ID: decimal (123544) or hex (1E298, 0x1E298).",
            "type": ["integer", "string"]
        })
    }
}
