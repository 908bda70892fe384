//! CSV tables: `sweep.csv`, `sweep_congruence.csv`, `panels.csv`, `types.csv`.

use std::io::Write;
use std::path::Path;

use rayon::prelude::*;

use super::atomic::{write_atomic, WriteError};
use super::palette::{hex, type_colour};
use crate::geometry::{Topology, NO_FACE};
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

/// Writes `panels.csv`: one row per panel with its type, hand, vertices (in the winding), the
/// nodes that take the cut panel's corners A, B, C (see `cut`), whether it goes in turned over
/// against its cut drawing, sorted edge lengths, area, the offset of its mother panel and its
/// largest node deviation.
///
/// # Errors
/// Any error of `w`.
pub fn write_panels_csv(result: &RunResult, w: &mut dyn Write) -> std::io::Result<()> {
    let layout = &result.layout;
    writeln!(
        w,
        "panel,type,hand,v0,v1,v2,node_a,node_b,node_c,turned_over,edge_short_mm,edge_medium_mm,edge_long_mm,area_mm2,\
         offset_mm,max_deviation_mm"
    )?;
    let mirrored = layout.drawn_mirrored();
    write_rows(w, layout.mesh.faces.len(), |p, w| {
        let face = layout.mesh.faces[p];
        let t = layout.mesh.triangle(p);
        let k = panel_key(t);
        let area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
        let [a, b, c] = layout.slot_nodes(p);
        writeln!(
            w,
            "{p},{},{},{},{},{},{a},{b},{c},{},{},{},{},{},{},{}",
            layout.types[layout.panel_type[p] as usize].label,
            layout.hands[p].letter(),
            face[0],
            face[1],
            face[2],
            u8::from(layout.turned_over(p, &mirrored)),
            Fixed(k[0], 4),
            Fixed(k[1], 4),
            Fixed(k[2], 4),
            Fixed(area, 2),
            Fixed(layout.placements[p].max_gap_mm, 4),
            Fixed(result.panel_deviation_mm[p], 4)
        )
    })?;
    Ok(())
}

/// Writes `nodes.csv`: one row per node (mesh vertex) with its position, its distance to the
/// design surface, whether it lies on the boundary, and how many panels and edges meet there —
/// what node and bracket design start from.
///
/// # Errors
/// Any error of `w`.
pub fn write_nodes_csv(result: &RunResult, topo: &Topology, w: &mut dyn Write) -> std::io::Result<()> {
    let mesh = &result.layout.mesh;
    let mut panels = vec![0u32; mesh.positions.len()];
    for f in &mesh.faces {
        for &v in f {
            panels[v as usize] += 1;
        }
    }
    let mut edges = vec![0u32; mesh.positions.len()];
    for e in &topo.edges {
        edges[e[0] as usize] += 1;
        edges[e[1] as usize] += 1;
    }
    writeln!(w, "node,x_mm,y_mm,z_mm,deviation_mm,boundary,panels,edges")?;
    write_rows(w, mesh.positions.len(), |v, w| {
        let p = mesh.positions[v];
        writeln!(
            w,
            "{v},{},{},{},{},{},{},{}",
            Fixed(p.x, 4),
            Fixed(p.y, 4),
            Fixed(p.z, 4),
            Fixed(result.node_deviation_mm[v], 4),
            u8::from(topo.is_boundary_vertex[v]),
            panels[v],
            edges[v]
        )
    })
}

/// Writes `edges.csv`: one row per edge (member) with its nodes, length, the panels on either
/// side and their types, and the kink between them (the angle between their outward normals,
/// 0 = flat) with its sense: `ridge` where the surface turns away from its outside across the
/// edge (a dome's edges), `valley` where it turns towards it; boundary edges have one panel and
/// no kink.
///
/// # Errors
/// Any error of `w`.
pub fn write_edges_csv(result: &RunResult, topo: &Topology, w: &mut dyn Write) -> std::io::Result<()> {
    let layout = &result.layout;
    let mesh = &layout.mesh;
    writeln!(w, "edge,node_a,node_b,length_mm,panel_1,panel_2,type_1,type_2,kink_deg,fold")?;
    write_rows(w, topo.edges.len(), |e, w| {
        let [a, b] = topo.edges[e];
        let length = mesh.positions[a as usize].distance(mesh.positions[b as usize]);
        let [f, g] = topo.edge_faces[e];
        let label = |f: u32| layout.types[layout.panel_type[f as usize] as usize].label.as_str();
        write!(w, "{e},{a},{b},{},{f},", Fixed(length, 4))?;
        if g == NO_FACE {
            return writeln!(w, ",{},,,", label(f));
        }
        let (n1, n2) = (mesh.face_normal(f as usize), mesh.face_normal(g as usize));
        let kink = n1.dot(n2).clamp(-1.0, 1.0).acos().to_degrees();
        // the corner of the second panel off the edge, against the first panel's plane
        let off = mesh.faces[g as usize].into_iter().find(|&v| v != a && v != b).unwrap_or(a);
        let side = (mesh.positions[off as usize] - mesh.positions[a as usize]).dot(n1);
        let fold = if kink < 1e-9 {
            ""
        } else if side < 0.0 {
            "ridge"
        } else {
            "valley"
        };
        writeln!(w, "{g},{},{},{},{fold}", label(f), label(g), Fixed(kink, 4))
    })
}

/// `x` with `decimals` decimals, the text of `{:.N}`: a value that rounds to zero is written
/// directly, as the standard formatter takes its slow exact path for it (the offsets and
/// deviations of most panels are such values).
struct Fixed(f64, usize);

impl std::fmt::Display for Fixed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Fixed(x, decimals) = *self;
        // well below half a unit of the last decimal: rounds to zero whatever the binary value
        if x.abs() < 0.4 * 10f64.powi(-(decimals as i32)) {
            let sign = if x.is_sign_negative() { "-" } else { "" };
            if decimals == 0 {
                return write!(f, "{sign}0");
            }
            return write!(f, "{sign}0.{:0<decimals$}", "");
        }
        write!(f, "{x:.decimals$}")
    }
}

/// Rows formatted per batch on every thread (fixed-precision float formatting is slow), written
/// in order: the same text as formatting them one by one, with a batch in memory at a time.
fn write_rows(
    w: &mut dyn Write,
    rows: usize,
    row: impl Fn(usize, &mut Vec<u8>) -> std::io::Result<()> + Sync,
) -> std::io::Result<()> {
    const PIECE: usize = 4096;
    const BATCH: usize = 16 * PIECE;
    for start in (0..rows).step_by(BATCH) {
        let end = (start + BATCH).min(rows);
        let pieces: Vec<std::io::Result<Vec<u8>>> = (start..end)
            .step_by(PIECE)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|from| {
                let mut text = Vec::with_capacity(PIECE * 96);
                for r in from..(from + PIECE).min(end) {
                    row(r, &mut text)?;
                }
                Ok(text)
            })
            .collect();
        for piece in pieces {
            w.write_all(&piece?)?;
        }
    }
    Ok(())
}

/// Writes `types.csv`: one row per type with its count, mother edge lengths and area, and colour.
///
/// # Errors
/// Any error of `w`.
pub fn write_types_csv(result: &RunResult, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "type,count,count_r,count_l,count_s,edge_short_mm,edge_medium_mm,edge_long_mm,mother_area_mm2,colour")?;
    for (i, t) in result.layout.types.iter().enumerate() {
        let e = t.mother.edges_mm;
        writeln!(
            w,
            "{},{},{},{},{},{:.4},{:.4},{:.4},{:.2},{}",
            t.label,
            t.count,
            t.hands[0],
            t.hands[1],
            t.hands[2],
            e[0],
            e[1],
            e[2],
            t.mother.area_mm2,
            hex(type_colour(i))
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_writes_what_the_standard_formatter_writes() {
        let values = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            3.9e-5,
            -3.9e-5,
            4.0e-5,
            4.9999e-5,
            5e-5,
            5.0001e-5,
            -5e-5,
            0.039,
            0.04,
            0.4,
            1.23456789,
            -1.23456789,
            999.99995,
            1234.56785,
            0.125,
            0.0049,
            0.004,
            -0.005,
            1e20,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in values {
            for d in [0, 1, 2, 4, 6] {
                assert_eq!(Fixed(x, d).to_string(), format!("{x:.d$}"), "{x:e} with {d} decimals");
            }
        }
    }
}
