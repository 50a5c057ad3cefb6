//! Small text helpers shared by the reporters: fixed-precision numbers, CSV and Markdown
//! cells. All deterministic (no locale).

/// `x` with `decimals` decimals; `–` for a non-finite value.
pub fn fixed(x: f64, decimals: usize) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else {
        "–".to_string()
    }
}

/// An optional number with `decimals` decimals, `–` when absent.
pub fn opt_fixed(x: Option<f64>, decimals: usize) -> String {
    x.map_or_else(|| "–".to_string(), |v| fixed(v, decimals))
}

/// A probability as a percentage with two decimals (`95.18 %`).
pub fn percent(p: f64) -> String {
    if p.is_finite() {
        format!("{:.2} %", p * 100.0)
    } else {
        "–".to_string()
    }
}

/// `yes` / `no` / `–`.
pub fn yes_no(b: Option<bool>) -> &'static str {
    match b {
        Some(true) => "yes",
        Some(false) => "no",
        None => "–",
    }
}

/// One CSV field (RFC 4180): quoted when it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A Markdown table cell that reads right both rendered (GitHub, any CommonMark viewer) and as
/// plain text: pipes escaped, a `<` escaped (`\<`) only where it could open an HTML tag or an
/// autolink (before a letter, `/`, `!` or `?`: `<builtin>`), so `k < 1` and `a -> b` stay as
/// written (no entities), line breaks flattened, empty shown as `–`.
pub fn md_cell(s: &str) -> String {
    let flat = s.replace("\r\n", " ").replace(['\n', '\r'], " ");
    let mut out = String::with_capacity(flat.len());
    let mut chars = flat.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' => out.push_str("\\\\"),
            '|' => out.push_str("\\|"),
            '<' if chars
                .peek()
                .is_some_and(|n| n.is_ascii_alphabetic() || matches!(n, '/' | '!' | '?')) =>
            {
                out.push_str("\\<")
            }
            c => out.push(c),
        }
    }
    if out.trim().is_empty() {
        "–".to_string()
    } else {
        out
    }
}

/// A Markdown table cell as a code span (file names, paths): shown literally rendered and as
/// plain text; only pipes are escaped (a GFM table needs it, even in code), line breaks
/// flattened, empty shown as `–`.
pub fn md_code(s: &str) -> String {
    let flat = s.replace("\r\n", " ").replace(['\n', '\r'], " ");
    if flat.trim().is_empty() {
        return "–".to_string();
    }
    let fence = if flat.contains('`') { "``" } else { "`" };
    let pad = if flat.starts_with('`') || flat.ends_with('`') {
        " "
    } else {
        ""
    };
    format!("{fence}{pad}{}{pad}{fence}", flat.replace('|', "\\|"))
}

/// Escapes text for XML/HTML content and attributes (used inside hand-built SVG).
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_separators_are_quoted_and_quotes_doubled() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    }

    #[test]
    fn markdown_cells_cannot_break_the_table() {
        assert_eq!(md_cell("a|b\nc"), "a\\|b c");
        assert_eq!(md_cell(""), "–");
        assert_eq!(md_cell("<b>"), "\\<b>");
        assert_eq!(md_cell("k < 1, a -> b"), "k < 1, a -> b");
        assert_eq!(md_cell("<builtin>/x.yaml"), "\\<builtin>/x.yaml");
        assert_eq!(md_code("<builtin>/x.yaml"), "`<builtin>/x.yaml`");
        assert_eq!(md_code("a|b"), "`a\\|b`");
    }

    #[test]
    fn non_finite_numbers_print_as_a_dash() {
        assert_eq!(fixed(f64::NAN, 2), "–");
        assert_eq!(fixed(1.23456, 3), "1.235");
        assert_eq!(percent(0.9518), "95.18 %");
    }
}
