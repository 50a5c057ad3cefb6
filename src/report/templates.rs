//! The embedded templates (`templates/`, compiled into the binary so it reports from
//! anywhere) and the filters they use. `.html` templates are autoescaped; Markdown is not,
//! and escapes table cells with the `md` filter.

use super::text::{fixed, md_cell, md_code, opt_fixed, percent, yes_no};
use minijinja::Environment;
use minijinja::syntax::SyntaxConfig;

/// An environment holding every report template.
pub fn environment() -> Result<Environment<'static>, minijinja::Error> {
    let mut env = Environment::new();
    env.set_syntax(
        SyntaxConfig::builder()
            .trim_blocks(true)
            .lstrip_blocks(true)
            .keep_trailing_newline(true)
            .build()?,
    );
    env.add_filter("md", |s: String| md_cell(&s));
    env.add_filter("md_code", |s: String| md_code(&s));
    env.add_filter("yesno", |b: Option<bool>| yes_no(b).to_string());
    env.add_filter("fixed", |x: Option<f64>, d: usize| opt_fixed(x, d));
    env.add_filter("pct", |x: f64| percent(x));
    env.add_filter("num", |x: f64, d: usize| fixed(x, d));
    env.add_template(
        "certification.md",
        include_str!("../../templates/certification.md"),
    )?;
    env.add_template("report.html", include_str!("../../templates/report.html"))?;
    env.add_template("style.css", include_str!("../../templates/style.css"))?;
    Ok(env)
}
