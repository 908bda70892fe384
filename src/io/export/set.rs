//! The fabrication set: every file `tessera panelize` writes into its output folder.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde_json::json;

use super::atomic::{write_atomic, WriteError};
use super::charts::write_run_charts;
use super::csv::{write_edges_csv, write_nodes_csv, write_panels_csv, write_types_csv};
use super::cut::{is_cut_file, write_cut_files, CutContext, CUT_FOLDER};
use super::gltf::{write_glb, write_gltf, Group};
use super::obj::{write_obj_files, ObjFrame};
use super::palette::type_colour;
use super::placement::write_placement;
use super::ply::write_ply;
use super::schedule::write_schedule;
use crate::analysis::HeatScale;
use crate::pipeline::RunResult;

/// Which files to write (report.json is always written, by the caller).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outputs {
    /// panels.glb
    pub glb: bool,
    /// kink.glb and deviation.glb
    pub heat_maps: bool,
    /// panels.obj + panels.mtl
    pub obj: bool,
    /// the unit and up axis of panels.obj
    pub obj_frame: ObjFrame,
    /// panels.csv, types.csv, nodes.csv and edges.csv
    pub csv: bool,
    /// panels.ply (off by default)
    pub ply: bool,
    /// panels.gltf + panels.bin (off by default)
    pub gltf: bool,
    /// schedule.png (and further pages)
    pub schedule: bool,
    /// charts: edge-length, kink and deviation distributions
    pub charts: bool,
    /// the cut files: `cut/T001.dxf`, `cut/T001.svg`, … (one pair per type)
    pub cut: bool,
    /// the placement plan: placement.png (and further sheets)
    pub placement: bool,
}

impl Default for Outputs {
    fn default() -> Self {
        Self {
            glb: true,
            heat_maps: true,
            obj: true,
            obj_frame: ObjFrame::default(),
            csv: true,
            ply: false,
            gltf: false,
            schedule: true,
            charts: true,
            cut: true,
            placement: true,
        }
    }
}

/// The groups of panels.glb: one per panel type, with its data in extras.
pub fn type_groups(result: &RunResult) -> Vec<Group> {
    let layout = &result.layout;
    let mut faces: Vec<Vec<u32>> = vec![Vec::new(); layout.types.len()];
    for (p, t) in layout.panel_type.iter().enumerate() {
        faces[*t as usize].push(p as u32);
    }
    layout
        .types
        .iter()
        .zip(faces)
        .enumerate()
        .map(|(i, (t, faces))| Group {
            name: t.label.clone(),
            colour: type_colour(i),
            faces,
            extras: json!({
                "type": t.label,
                "count": t.count,
                "hands": { "R": t.hands[0], "L": t.hands[1], "S": t.hands[2] },
                "edges_mm": t.mother.edges_mm,
                "mother_area_mm2": t.mother.area_mm2,
                "mother_panel": t.mother.panel,
                "cut_file": format!("{CUT_FOLDER}/{}.dxf", t.label),
            }),
        })
        .collect()
}

/// The groups of a heat map: one per range of `scale` that holds a panel.
pub fn heat_groups(values: &[f64], scale: &HeatScale, quantity: &str, unit: &str) -> Vec<Group> {
    let mut faces: Vec<Vec<u32>> = vec![Vec::new(); crate::analysis::heat::HEAT_RANGES];
    for (p, v) in values.iter().enumerate() {
        faces[scale.range_of(*v)].push(p as u32);
    }
    faces
        .into_iter()
        .enumerate()
        .map(|(k, faces)| Group {
            // the top range of a fixed scale also holds what lies above it
            name: if k + 1 == scale.limits.len() - 1 && scale.above_top > 0 {
                format!("{quantity} {:.3} {unit} and above", scale.limits[k])
            } else {
                format!("{quantity} {:.3}-{:.3} {unit}", scale.limits[k], scale.limits[k + 1])
            },
            colour: HeatScale::colour(k),
            faces,
            extras: json!({ "range": k, "from": scale.limits[k], "to": scale.limits[k + 1], "unit": unit }),
        })
        .collect()
}

/// One output file (or a few that belong together): writes them and returns their paths.
type Job<'a> = Box<dyn Fn() -> Result<Vec<PathBuf>, WriteError> + Sync + 'a>;

/// Whether a run (panelize, sweep, batch) may write a file of this name into its output folder:
/// an input of that name there would be replaced.
pub fn is_output_name(name: &str) -> bool {
    const EXACT: [&str; 16] = [
        "report.json",
        "panels.glb",
        "panels.gltf",
        "panels.bin",
        "panels.obj",
        "panels.mtl",
        "panels.csv",
        "panels.ply",
        "types.csv",
        "nodes.csv",
        "edges.csv",
        "kink.glb",
        "deviation.glb",
        "stress.glb",
        "summary.csv",
        "summary.json",
    ];
    EXACT.contains(&name)
        || (name.starts_with("schedule") || name.starts_with("chart_") || name.starts_with("placement"))
            && name.ends_with(".png")
        || name.starts_with("sweep") && name.ends_with(".csv")
        || is_cut_file(name)
}

/// Writes the selected files into `dir`, several at once, and returns their paths (in a fixed
/// order).
///
/// # Errors
/// [`WriteError`] naming the first file, in that order, that failed.
pub fn write_set(result: &RunResult, dir: &Path, outputs: Outputs) -> Result<Vec<PathBuf>, WriteError> {
    let mesh = &result.layout.mesh;
    let extras = json!({
        "generator": "tessera",
        "panels": result.layout.panel_count(),
        "panel_types": result.layout.types.len(),
        "tolerance_mm": result.layout.tolerance_mm,
        "units_in_file": "m",
        "up_axis": "+Y (tessera's +Z)",
    });
    let mut jobs: Vec<Job> = Vec::new();
    if outputs.glb {
        jobs.push(Box::new(|| {
            let p = dir.join("panels.glb");
            write_glb(&p, mesh, &type_groups(result), &extras)?;
            Ok(vec![p])
        }));
    }
    if outputs.gltf {
        jobs.push(Box::new(|| {
            let p = dir.join("panels.gltf");
            write_gltf(&p, mesh, &type_groups(result), &extras)?;
            Ok(vec![p.with_extension("bin"), p])
        }));
    }
    if outputs.heat_maps {
        let h = &result.report.heat_maps;
        jobs.push(Box::new(|| {
            let p = dir.join("kink.glb");
            let scale = json!({ "quantity": "kink angle (largest on the panel's edges)", "unit": "deg", "limits": h.kink_deg.limits });
            write_glb(&p, mesh, &heat_groups(&result.panel_kink_deg, &h.kink_deg, "kink", "deg"), &scale)?;
            Ok(vec![p])
        }));
        jobs.push(Box::new(|| {
            let p = dir.join("deviation.glb");
            let scale = json!({ "quantity": "deviation from the design surface (largest of the panel's nodes)", "unit": "mm", "limits": h.deviation_mm.limits });
            write_glb(&p, mesh, &heat_groups(&result.panel_deviation_mm, &h.deviation_mm, "deviation", "mm"), &scale)?;
            Ok(vec![p])
        }));
    }
    if let (true, Some(stress), Some(scale)) =
        (outputs.heat_maps, &result.panel_stress_mpa, &result.report.heat_maps.stress_mpa)
    {
        jobs.push(Box::new(move || {
            let p = dir.join("stress.glb");
            let extras = json!({ "quantity": "largest absolute member stress on the panel's edges", "unit": "MPa", "limits": scale.limits });
            write_glb(&p, mesh, &heat_groups(stress, scale, "stress", "MPa"), &extras)?;
            Ok(vec![p])
        }));
    }
    if outputs.obj {
        jobs.push(Box::new(|| {
            let p = dir.join("panels.obj");
            write_obj_files(&result.layout, outputs.obj_frame, &p)?;
            Ok(vec![p.with_extension("mtl"), p])
        }));
    }
    if outputs.csv {
        jobs.push(Box::new(|| {
            let p = dir.join("panels.csv");
            write_atomic(&p, |w| write_panels_csv(result, w))?;
            let q = dir.join("types.csv");
            write_atomic(&q, |w| write_types_csv(result, w))?;
            let topo = result.layout.mesh.topology();
            let n = dir.join("nodes.csv");
            write_atomic(&n, |w| write_nodes_csv(result, &topo, w))?;
            let e = dir.join("edges.csv");
            write_atomic(&e, |w| write_edges_csv(result, &topo, w))?;
            Ok(vec![p, q, n, e])
        }));
    }
    if outputs.schedule {
        jobs.push(Box::new(|| write_schedule(result, dir)));
    }
    if outputs.placement {
        jobs.push(Box::new(|| write_placement(result, dir)));
    }
    if outputs.charts {
        jobs.push(Box::new(|| write_run_charts(result, dir)));
    }
    if outputs.cut {
        jobs.push(Box::new(|| {
            let context = CutContext {
                project: result.report.input.clone(),
                tolerance_mm: result.layout.tolerance_mm,
                handedness: result.layout.handedness.name(),
            };
            write_cut_files(&result.layout, &context, dir)?;
            // the folder stands for its files
            Ok(vec![dir.join(CUT_FOLDER)])
        }));
    }
    if outputs.ply {
        jobs.push(Box::new(|| {
            let p = dir.join("panels.ply");
            let types = &result.layout.panel_type;
            write_atomic(&p, |w| write_ply(mesh, &|f| type_colour(types[f] as usize), w))?;
            Ok(vec![p])
        }));
    }
    let done: Vec<Result<Vec<PathBuf>, WriteError>> = jobs.par_iter().map(|job| job()).collect();
    let mut written = Vec::new();
    for files in done {
        written.extend(files?);
    }
    Ok(written)
}
