//! Identifiers that become file names and report anchors.

/// `[A-Za-z0-9._-]` kept, anything else becomes `_` (ids stay safe as file names).
pub fn sanitize(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() { "_".into() } else { out }
}
