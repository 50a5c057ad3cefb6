//! The progress display: a bar with cases done/failed and ETA on a terminal, plain lines
//! otherwise (CI logs). A consumer of [`RunEvent`]s, writing to standard error.

use super::event::{EventSink, RunEvent};
use crate::results::Verdict;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};

/// Progress output for a run.
pub struct Progress {
    bar: Option<ProgressBar>,
    total: usize,
    done: usize,
    failed: usize,
    quiet: bool,
}

impl Progress {
    /// A bar when standard error is a terminal (and not `quiet`), plain lines otherwise.
    pub fn new(quiet: bool) -> Progress {
        let tty = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
        let bar = (tty && !quiet).then(|| {
            let b = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} [{bar:30}] {pos}/{len} cases  {msg}  ETA {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b
        });
        Progress {
            bar,
            total: 0,
            done: 0,
            failed: 0,
            quiet,
        }
    }

    fn line(&self, text: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(text),
            None => {
                let mut e = std::io::stderr().lock();
                let _ = writeln!(e, "{text}");
            }
        }
    }

    fn width(&self) -> usize {
        self.total.to_string().len()
    }
}

impl EventSink for Progress {
    fn event(&mut self, event: &RunEvent<'_>) {
        match event {
            RunEvent::Started {
                campaign,
                total,
                reused,
                jobs,
            } => {
                self.total = *total;
                if let Some(b) = &self.bar {
                    b.set_length(*total as u64);
                }
                let resumed = if *reused > 0 {
                    format!(", {reused} reused from the journal")
                } else {
                    String::new()
                };
                self.line(&format!(
                    "running {campaign}: {total} cases on {jobs} jobs{resumed}"
                ));
            }
            RunEvent::CaseReused { verdict, .. } => {
                self.done += 1;
                if *verdict != Verdict::Pass {
                    self.failed += 1;
                }
                if let Some(b) = &self.bar {
                    b.inc(1);
                }
            }
            RunEvent::CaseStarted { .. } => {}
            RunEvent::CaseFinished {
                id,
                verdict,
                summary,
                wall,
                ..
            } => {
                self.done += 1;
                if *verdict != Verdict::Pass {
                    self.failed += 1;
                }
                let w = self.width();
                self.line(&format!(
                    "[{:>w$}/{}] {:<9} {id}  {summary}  ({:.2} s)",
                    self.done,
                    self.total,
                    verdict.as_str().to_uppercase(),
                    wall.as_secs_f64()
                ));
                if let Some(b) = &self.bar {
                    b.inc(1);
                    b.set_message(format!("{} failed", self.failed));
                }
            }
            RunEvent::Cancelled { not_run } => {
                self.line(&format!("--fail-fast: {not_run} cases not run"))
            }
            RunEvent::Finished { counts, wall } => {
                if let Some(b) = &self.bar {
                    b.finish_and_clear();
                }
                self.line(&format!(
                    "done in {:.2} s: {} pass, {} fail, {} error, {} rig-error{}",
                    wall.as_secs_f64(),
                    counts.pass,
                    counts.fail,
                    counts.error,
                    counts.rig_error,
                    if counts.not_run > 0 {
                        format!(", {} not run", counts.not_run)
                    } else {
                        String::new()
                    }
                ));
            }
        }
    }
}
