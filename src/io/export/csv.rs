//! CSV tables: `sweep.csv`, `sweep_congruence.csv`, `panels.csv`, `types.csv`.

use std::io::Write;
use std::path::Path;

use super::atomic::{write_atomic, WriteError};
use super::palette::{hex, type_colour};
use crate::panels::panel_key;
use crate::pipeline::{CongruenceRow, RunResult, SweepRow};

/// Column names of `sweep.csv` (the first six fixed by DESIGN.md).
pub const SWEEP_COLUMNS: &str = "variations,tolerance_mm,panel_types,deviation_mean_mm,deviation_max_mm,\
kink_change_mean_deg,panel_types_before,panels,edges_within_tolerance,max_stress_mpa,min_stress_mpa,max_frame_displacement_mm";

/// Columns of `sweep_congruence.csv`.
pub const CONGRUENCE_SWEEP_COLUMNS: &str =
    "tolerance_mm,max_deviation_budget_mm,panel_types,panel_types_before,panels,\
worst_gap_mm,deviation_mean_mm,deviation_p95_mm,deviation_max_mm,kink_change_max_deg,seconds";

/// Writes congruence sweep rows as CSV to `w`.
///
/// # Errors
/// Any error of `w`.
pub fn write_congruence_sweep_csv(rows: &[CongruenceRow], w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "{CONGRUENCE_SWEEP_COLUMNS}")?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3}",
            r.tolerance_mm,
            r.max_deviation_budget_mm,
            r.panel_types,
            r.panel_types_before,
            r.panels,
            r.worst_gap_mm,
            r.deviation_mean_mm,
            r.deviation_p95_mm,
            r.deviation_max_mm,
            r.kink_change_max_deg,
            r.seconds
        )?;
    }
    Ok(())
}

/// Writes sweep rows as CSV to `w`.
///
/// # Errors
/// Any error of `w`.
pub fn write_sweep_csv(rows: &[SweepRow], w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "{SWEEP_COLUMNS}")?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{:.6},{:.6},{:.6},{},{},{},{},{},{}",
            r.variations,
            r.tolerance_mm,
            r.panel_types,
            r.deviation_mean_mm,
            r.deviation_max_mm,
            r.kink_change_mean_deg,
            r.panel_types_before,
            r.panels,
            r.edges_within_tolerance,
            r.max_stress_mpa.map(|x| format!("{x:.4}")).unwrap_or_default(),
            r.min_stress_mpa.map(|x| format!("{x:.4}")).unwrap_or_default(),
            r.max_frame_displacement_mm.map(|x| format!("{x:.4}")).unwrap_or_default()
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

/// Writes `panels.csv`: one row per panel with its type, vertices, sorted edge lengths, area,
/// the offset of its mother panel and its largest node deviation.
///
/// # Errors
/// Any error of `w`.
pub fn write_panels_csv(result: &RunResult, w: &mut dyn Write) -> std::io::Result<()> {
    let layout = &result.layout;
    writeln!(w, "panel,type,v0,v1,v2,edge_short_mm,edge_medium_mm,edge_long_mm,area_mm2,offset_mm,max_deviation_mm")?;
    for (p, face) in layout.mesh.faces.iter().enumerate() {
        let t = layout.mesh.triangle(p);
        let k = panel_key(t);
        let area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
        writeln!(
            w,
            "{p},{},{},{},{},{:.4},{:.4},{:.4},{:.2},{:.4},{:.4}",
            layout.types[layout.panel_type[p] as usize].label,
            face[0],
            face[1],
            face[2],
            k[0],
            k[1],
            k[2],
            area,
            layout.placements[p].max_gap_mm,
            result.panel_deviation_mm[p]
        )?;
    }
    Ok(())
}

/// Writes `types.csv`: one row per type with its count, mother edge lengths and area, and colour.
///
/// # Errors
/// Any error of `w`.
pub fn write_types_csv(result: &RunResult, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "type,count,edge_short_mm,edge_medium_mm,edge_long_mm,mother_area_mm2,colour")?;
    for (i, t) in result.layout.types.iter().enumerate() {
        let e = t.mother.edges_mm;
        writeln!(
            w,
            "{},{},{:.4},{:.4},{:.4},{:.2},{}",
            t.label,
            t.count,
            e[0],
            e[1],
            e[2],
            t.mother.area_mm2,
            hex(type_colour(i))
        )?;
    }
    Ok(())
}
