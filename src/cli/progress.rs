//! Progress bars on stderr (indicatif), shown only when stderr is a terminal.

use std::io::IsTerminal;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::pipeline::{Progress, Stage};

/// Progress bars for the stages of a run.
pub struct Bars {
    enabled: bool,
    bar: Option<ProgressBar>,
}

impl Default for Bars {
    /// Bars when stderr is a terminal, nothing otherwise.
    fn default() -> Self {
        Self { enabled: std::io::stderr().is_terminal(), bar: None }
    }
}

impl Progress for Bars {
    fn start(&mut self, stage: Stage, total: usize) {
        if !self.enabled {
            return;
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
        if let Some(b) = &self.bar {
            b.set_position(done as u64);
        }
    }

    fn message(&mut self, message: &str) {
        if let Some(b) = &self.bar {
            b.set_message(message.to_string());
        }
    }

    fn finish(&mut self) {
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
}

impl JobBar {
    /// A bar for input `name` under `multi` (hidden when `multi` is).
    pub fn new(multi: &MultiProgress, name: &str) -> Self {
        let bar = multi.add(ProgressBar::new(0));
        let style = ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(name.to_string());
        Self { bar, name: name.to_string() }
    }

    /// Removes the bar once the input is done.
    pub fn done(self, multi: &MultiProgress) {
        self.bar.finish_and_clear();
        multi.remove(&self.bar);
    }
}

impl Progress for JobBar {
    fn start(&mut self, stage: Stage, total: usize) {
        self.bar.set_prefix(stage.name());
        self.bar.set_length(total as u64);
        self.bar.set_position(0);
        self.bar.set_message(self.name.clone());
    }

    fn advance(&mut self, done: usize) {
        self.bar.set_position(done as u64);
    }

    fn message(&mut self, message: &str) {
        self.bar.set_message(format!("{} {message}", self.name));
    }

    fn finish(&mut self) {
        self.bar.set_position(self.bar.length().unwrap_or(0));
    }
}
