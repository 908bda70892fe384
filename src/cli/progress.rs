//! Progress on stderr: bars (indicatif) when stderr is a terminal, else plain lines for logs and
//! batch jobs (one when a stage starts and ends, and one every [`LOG_EVERY`] inside it).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::pipeline::{Progress, Stage};

/// How often a long stage says where it is when stderr is not a terminal.
pub const LOG_EVERY: Duration = Duration::from_secs(10);

/// Progress as plain lines on stderr, each starting with `prefix` (a batch input's name).
pub struct LogLines {
    prefix: String,
    stage: Option<(Stage, usize, Instant)>,
    last: Instant,
    message: String,
}

impl LogLines {
    pub fn new(prefix: &str) -> Self {
        Self { prefix: prefix.to_string(), stage: None, last: Instant::now(), message: String::new() }
    }
}

impl Progress for LogLines {
    fn start(&mut self, stage: Stage, total: usize) {
        let of = if total > 0 { format!(" ({total} steps at most)") } else { String::new() };
        eprintln!("{}{}: started{of}", self.prefix, stage.name());
        self.stage = Some((stage, total, Instant::now()));
        self.last = Instant::now();
        self.message.clear();
    }

    fn advance(&mut self, done: usize) {
        let Some((stage, total, started)) = self.stage else { return };
        if self.last.elapsed() < LOG_EVERY {
            return;
        }
        self.last = Instant::now();
        let of = if total > 0 { format!("{done} of {total}") } else { format!("{done}") };
        let note = if self.message.is_empty() { String::new() } else { format!(", {}", self.message) };
        eprintln!("{}{}: {of} after {:.0} s{note}", self.prefix, stage.name(), started.elapsed().as_secs_f64());
    }

    fn message(&mut self, message: &str) {
        self.message = message.to_string();
    }

    fn finish(&mut self) {
        if let Some((stage, _, started)) = self.stage.take() {
            eprintln!("{}{}: done in {:.1} s", self.prefix, stage.name(), started.elapsed().as_secs_f64());
        }
    }
}

/// Progress bars for the stages of a run, or lines when stderr is not a terminal.
pub struct Bars {
    lines: Option<LogLines>,
    bar: Option<ProgressBar>,
}

impl Default for Bars {
    /// Bars when stderr is a terminal, lines otherwise.
    fn default() -> Self {
        let lines = (!std::io::stderr().is_terminal()).then(|| LogLines::new(""));
        Self { lines, bar: None }
    }
}

impl Progress for Bars {
    fn start(&mut self, stage: Stage, total: usize) {
        if let Some(l) = &mut self.lines {
            return l.start(stage, total);
        }
        let bar = if total > 0 { ProgressBar::new(total as u64) } else { ProgressBar::new_spinner() };
        let style = ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(stage.name());
        self.bar = Some(bar);
    }

    fn advance(&mut self, done: usize) {
        if let Some(l) = &mut self.lines {
            l.advance(done);
        }
        if let Some(b) = &self.bar {
            b.set_position(done as u64);
        }
    }

    fn message(&mut self, message: &str) {
        if let Some(l) = &mut self.lines {
            l.message(message);
        }
        if let Some(b) = &self.bar {
            b.set_message(message.to_string());
        }
    }

    fn finish(&mut self) {
        if let Some(l) = &mut self.lines {
            l.finish();
        }
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

/// The bar of one input of a batch, inside the batch's [`MultiProgress`]: it shows the input's
/// name and its current stage.
pub struct JobBar {
    bar: ProgressBar,
    name: String,
    /// Lines prefixed with the input's name, when stderr is not a terminal.
    lines: Option<LogLines>,
}

impl JobBar {
    /// A bar for input `name` under `multi` (hidden when `multi` is), and lines when stderr is
    /// not a terminal.
    pub fn new(multi: &MultiProgress, name: &str) -> Self {
        let lines = (!std::io::stderr().is_terminal()).then(|| LogLines::new(&format!("{name}: ")));
        let bar = multi.add(ProgressBar::new(0));
        let style = ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(name.to_string());
        Self { bar, name: name.to_string(), lines }
    }

    /// Removes the bar once the input is done.
    pub fn done(self, multi: &MultiProgress) {
        self.bar.finish_and_clear();
        multi.remove(&self.bar);
    }
}

impl Progress for JobBar {
    fn start(&mut self, stage: Stage, total: usize) {
        if let Some(l) = &mut self.lines {
            l.start(stage, total);
        }
        self.bar.set_prefix(stage.name());
        self.bar.set_length(total as u64);
        self.bar.set_position(0);
        self.bar.set_message(self.name.clone());
    }

    fn advance(&mut self, done: usize) {
        if let Some(l) = &mut self.lines {
            l.advance(done);
        }
        self.bar.set_position(done as u64);
    }

    fn message(&mut self, message: &str) {
        if let Some(l) = &mut self.lines {
            l.message(message);
        }
        self.bar.set_message(format!("{} {message}", self.name));
    }

    fn finish(&mut self) {
        if let Some(l) = &mut self.lines {
            l.finish();
        }
        self.bar.set_position(self.bar.length().unwrap_or(0));
    }
}
