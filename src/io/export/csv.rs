//! CSV tables: `sweep.csv`.

use std::io::Write;
use std::path::Path;

use super::atomic::{write_atomic, WriteError};
use crate::pipeline::SweepRow;

/// Column names of `sweep.csv` (the first six fixed by DESIGN.md).
pub const SWEEP_COLUMNS: &str = "variations,tolerance_mm,panel_types,deviation_mean_mm,deviation_max_mm,\
kink_change_mean_deg,panel_types_before,panels,edges_within_tolerance";

/// Writes sweep rows as CSV to `w`.
///
/// # Errors
/// Any error of `w`.
pub fn write_sweep_csv(rows: &[SweepRow], w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "{SWEEP_COLUMNS}")?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{:.6},{:.6},{:.6},{},{},{}",
            r.variations,
            r.tolerance_mm,
            r.panel_types,
            r.deviation_mean_mm,
            r.deviation_max_mm,
            r.kink_change_mean_deg,
            r.panel_types_before,
            r.panels,
            r.edges_within_tolerance
        )?;
    }
    Ok(())
}

/// Writes `sweep.csv` atomically.
///
/// # Errors
/// [`WriteError`] naming the file.
pub fn write_sweep_file(rows: &[SweepRow], path: &Path) -> Result<(), WriteError> {
    write_atomic(path, |w| write_sweep_csv(rows, w))
}
