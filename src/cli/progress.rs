//! Progress bars on stderr (indicatif), shown only when stderr is a terminal.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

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
        let style = ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {elapsed}")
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

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
