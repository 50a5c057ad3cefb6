//! `--filter EXPR`: which cases of a campaign to run.
//!
//! Grammar (nextest-like filtersets):
//!
//! ```text
//! expr := term (('|' | 'or') term)*
//! term := factor (('&' | 'and') factor)*
//! factor := ('!' | 'not') factor | '(' expr ')' | PRED '(' GLOB ')' | GLOB
//! PRED := id | frame | fault | kind | seed | mode | trace | rig
//! ```
//!
//! A bare glob matches the case id. Globs know `*` (any run of characters) and `?` (one
//! character) and are case-insensitive. `fault(…)` matches a fault's name in the campaign (its
//! key under `faults:`), its decimal ID, its hex ID (`1E298`) or its catalog name; `kind(…)` a
//! fault kind (`motor_efficiency`); `trace(…)` a requirement/hazard id. Examples: `RT00*`, `kind(accel_*) & !frame(*x450*)`,
//! `fault(1E23A) | fault(123453)`.

use crate::case::{Case, Mode};

/// A parsed filter expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Filter {
    All,
    Pred(Pred, String),
    Not(Box<Filter>),
    And(Box<Filter>, Box<Filter>),
    Or(Box<Filter>, Box<Filter>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pred {
    Id,
    Frame,
    Fault,
    Kind,
    Seed,
    Mode,
    Trace,
    Rig,
}

/// A filter that does not parse: the message and the 1-based column in the expression.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--filter column {col}: {message}")]
pub struct FilterError {
    pub col: usize,
    pub message: String,
}

impl Filter {
    /// Parse a filter expression.
    pub fn parse(text: &str) -> Result<Filter, FilterError> {
        let tokens = tokenize(text)?;
        if tokens.is_empty() {
            return Ok(Filter::All);
        }
        let mut p = Parser {
            tokens,
            pos: 0,
            len: text.chars().count(),
        };
        let f = p.expr()?;
        if let Some((col, t)) = p.tokens.get(p.pos) {
            return Err(FilterError {
                col: *col,
                message: format!("unexpected `{}`", t.text()),
            });
        }
        Ok(f)
    }

    /// Does the case match?
    pub fn matches(&self, case: &Case) -> bool {
        match self {
            Filter::All => true,
            Filter::Not(f) => !f.matches(case),
            Filter::And(a, b) => a.matches(case) && b.matches(case),
            Filter::Or(a, b) => a.matches(case) || b.matches(case),
            Filter::Pred(p, g) => match p {
                Pred::Id => glob(g, &case.id),
                Pred::Frame => glob(g, &case.frame.name),
                Pred::Fault => case.faults.iter().any(|f| {
                    glob(g, &f.name)
                        || f.campaign_key.as_deref().is_some_and(|k| glob(g, k))
                        || f.id
                            .is_some_and(|id| glob(g, &id.0.to_string()) || glob(g, &id.hex()))
                }),
                Pred::Kind => case
                    .faults
                    .iter()
                    .any(|f| f.effects.iter().any(|k| glob(g, k.name()))),
                Pred::Seed => glob(g, &case.seed.to_string()),
                Pred::Mode => glob(
                    g,
                    match case.mode {
                        Mode::Sil => "sil",
                        Mode::Hil => "hil",
                    },
                ),
                Pred::Trace => case.traces.iter().any(|t| glob(g, t)),
                Pred::Rig => case.rig.as_deref().is_some_and(|r| glob(g, r)),
            },
        }
    }
}

/// Case-insensitive glob with `*` and `?`.
pub fn glob(pattern: &str, text: &str) -> bool {
    let p: Vec<char> = pattern.to_lowercase().chars().collect();
    let t: Vec<char> = text.to_lowercase().chars().collect();
    // Iterative matcher with backtracking to the last `*`.
    let (mut pi, mut ti) = (0usize, 0usize);
    let mut star: Option<(usize, usize)> = None;
    while ti < t.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == t[ti]) {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, ti));
            pi += 1;
        } else if let Some((sp, st)) = star {
            pi = sp + 1;
            ti = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    LParen,
    RParen,
    And,
    Or,
    Not,
}

impl Tok {
    fn text(&self) -> String {
        match self {
            Tok::Word(w) => w.clone(),
            Tok::LParen => "(".into(),
            Tok::RParen => ")".into(),
            Tok::And => "&".into(),
            Tok::Or => "|".into(),
            Tok::Not => "!".into(),
        }
    }
}

fn tokenize(text: &str) -> Result<Vec<(usize, Tok)>, FilterError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        match c {
            ' ' | '\t' => i += 1,
            '(' => {
                out.push((col, Tok::LParen));
                i += 1
            }
            ')' => {
                out.push((col, Tok::RParen));
                i += 1
            }
            '&' => {
                out.push((col, Tok::And));
                i += 1
            }
            '|' => {
                out.push((col, Tok::Or));
                i += 1
            }
            '!' => {
                out.push((col, Tok::Not));
                i += 1
            }
            _ => {
                let start = i;
                while i < chars.len()
                    && !matches!(chars[i], ' ' | '\t' | '(' | ')' | '&' | '|' | '!')
                {
                    i += 1;
                }
                let w: String = chars[start..i].iter().collect();
                let tok = match w.as_str() {
                    "and" => Tok::And,
                    "or" => Tok::Or,
                    "not" => Tok::Not,
                    _ => Tok::Word(w),
                };
                out.push((start + 1, tok));
            }
        }
    }
    Ok(out)
}

struct Parser {
    tokens: Vec<(usize, Tok)>,
    pos: usize,
    len: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.tokens.get(self.pos).map(|(_, t)| t)
    }

    fn col(&self) -> usize {
        self.tokens
            .get(self.pos)
            .map(|(c, _)| *c)
            .unwrap_or(self.len + 1)
    }

    fn expr(&mut self) -> Result<Filter, FilterError> {
        let mut f = self.term()?;
        while self.peek() == Some(&Tok::Or) {
            self.pos += 1;
            f = Filter::Or(Box::new(f), Box::new(self.term()?));
        }
        Ok(f)
    }

    fn term(&mut self) -> Result<Filter, FilterError> {
        let mut f = self.factor()?;
        while self.peek() == Some(&Tok::And) {
            self.pos += 1;
            f = Filter::And(Box::new(f), Box::new(self.factor()?));
        }
        Ok(f)
    }

    fn factor(&mut self) -> Result<Filter, FilterError> {
        let col = self.col();
        match self.peek().cloned() {
            Some(Tok::Not) => {
                self.pos += 1;
                Ok(Filter::Not(Box::new(self.factor()?)))
            }
            Some(Tok::LParen) => {
                self.pos += 1;
                let f = self.expr()?;
                self.expect_rparen()?;
                Ok(f)
            }
            Some(Tok::Word(w)) => {
                self.pos += 1;
                if self.peek() == Some(&Tok::LParen) {
                    let pred = match w.as_str() {
                        "id" => Pred::Id,
                        "frame" => Pred::Frame,
                        "fault" => Pred::Fault,
                        "kind" => Pred::Kind,
                        "seed" => Pred::Seed,
                        "mode" => Pred::Mode,
                        "trace" => Pred::Trace,
                        "rig" => Pred::Rig,
                        other => {
                            return Err(FilterError {
                                col,
                                message: format!(
                                    "unknown predicate `{other}`: expected one of id, frame, fault, kind, seed, mode, trace, rig"
                                ),
                            });
                        }
                    };
                    self.pos += 1;
                    let gcol = self.col();
                    let g = match self.peek().cloned() {
                        Some(Tok::Word(g)) => {
                            self.pos += 1;
                            g
                        }
                        _ => {
                            return Err(FilterError {
                                col: gcol,
                                message: format!("expected a pattern inside `{w}(…)`"),
                            });
                        }
                    };
                    self.expect_rparen()?;
                    Ok(Filter::Pred(pred, g))
                } else {
                    Ok(Filter::Pred(Pred::Id, w))
                }
            }
            Some(t) => Err(FilterError {
                col,
                message: format!("unexpected `{}`: expected a pattern, `!` or `(`", t.text()),
            }),
            None => Err(FilterError {
                col,
                message: "expression ends too early: expected a pattern".into(),
            }),
        }
    }

    fn expect_rparen(&mut self) -> Result<(), FilterError> {
        if self.peek() == Some(&Tok::RParen) {
            self.pos += 1;
            Ok(())
        } else {
            Err(FilterError {
                col: self.col(),
                message: "expected `)`".into(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_match_like_shell_patterns_ignoring_case() {
        assert!(glob("RT00*", "rt001"));
        assert!(glob("*x200*", "feisi-fs-x200"));
        assert!(glob("ST0?1", "ST011"));
        assert!(!glob("ST0?1", "ST0112"));
        assert!(glob("*", ""));
        assert!(!glob("a*b", "acd"));
        assert!(glob("a*b*c", "aXbYbZc"));
    }

    #[test]
    fn expressions_parse_with_precedence_and_report_columns() {
        let f = Filter::parse("RT001 | kind(motor_*) & !frame(x450)").unwrap();
        match f {
            Filter::Or(_, rhs) => assert!(matches!(*rhs, Filter::And(_, _))),
            other => panic!("unexpected {other:?}"),
        }
        let e = Filter::parse("colour(red)").unwrap_err();
        assert_eq!(e.col, 1);
        let e = Filter::parse("id(RT*").unwrap_err();
        assert!(e.message.contains("`)`"), "{e}");
        let e = Filter::parse("RT001 &").unwrap_err();
        assert_eq!(e.col, 8);
        assert_eq!(Filter::parse("  ").unwrap(), Filter::All);
    }
}
