//! Progress of a run, reported by the pipeline and shown (or not) by the caller.

/// The stages of a run, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Tessellate,
    Relax,
    Release,
    /// The congruence solve (in the place of the release; `timings_s.release` times it).
    Congruence,
    Bin,
    Export,
}

impl Stage {
    /// Lower-case stage name, as in `timings_s` (where the congruence solve is `release`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Tessellate => "tessellate",
            Stage::Relax => "relax",
            Stage::Release => "release",
            Stage::Congruence => "congruence",
            Stage::Bin => "bin",
            Stage::Export => "export",
        }
    }
}

/// Receives progress. Every method has a no-op default.
pub trait Progress {
    /// A stage starts; `total` iterations (0 when unknown).
    fn start(&mut self, _stage: Stage, _total: usize) {}
    /// `done` of the stage's iterations are done.
    fn advance(&mut self, _done: usize) {}
    /// A short note on the stage's state (e.g. the best type count so far).
    fn message(&mut self, _message: &str) {}
    /// The stage ended.
    fn finish(&mut self) {}
}

/// Progress that goes nowhere.
pub struct NoProgress;

impl Progress for NoProgress {}
