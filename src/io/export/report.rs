//! `report.json`: the run's [`Report`] as pretty JSON.

use std::path::Path;

use super::atomic::{write_atomic, WriteError};
use crate::pipeline::Report;

/// Writes `report` to `path` atomically.
///
/// # Errors
/// [`WriteError`] naming the file.
pub fn write_report(report: &Report, path: &Path) -> Result<(), WriteError> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, report).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}
