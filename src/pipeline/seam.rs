//! The seam of a design cut open along it (`--cut auto`): which layout nodes lie on it, and the
//! welding of a panelisation back across it.
//!
//! The layouts resample both sides of every seam strand alike (see
//! [`crate::geometry::cut::SeamRole`]), so each node on one side has a twin at the same point on
//! the other. The twins are found by position among the layout's boundary nodes (a uniform
//! grid, O(B)); the welded layout must have the topology of the design as given — its boundary
//! loops and its genus — or the seam did not close up. The nodes on the seam stay fixed through
//! the relaxation and the moving stage, so the twins still coincide at the end; that is checked
//! again when the result is welded.

use std::collections::HashMap;

use glam::DVec3;

use super::run::PipelineError;
use crate::geometry::cut::CutReport;
use crate::geometry::soundness::{self, Defect};
use crate::geometry::{Mesh, Topology, NO_FACE};

/// The nodes of a layout on the seam of a cut design.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutSeam {
    /// Each node's index in the welded mesh.
    pub welded_index: Vec<u32>,
    /// Nodes of the welded mesh.
    pub welded_count: usize,
    /// Whether each node lies on the seam (held fixed by the stages that move nodes).
    pub on_seam: Vec<bool>,
    /// Twins closer than this are one node, mm.
    pub tolerance_mm: f64,
}

/// Twins closer than this fraction of the layout's size are one node (the two sides lift the
/// same points through different triangles: they agree to rounding).
const RELATIVE_TOLERANCE: f64 = 1e-9;

fn broken(what: String) -> PipelineError {
    PipelineError::Unsound { stage: "the seam".into(), defects: what }
}

impl LayoutSeam {
    /// The seam of `mesh`, a layout of a design cut open as `cut` says.
    ///
    /// # Errors
    /// [`PipelineError::Unsound`] when the welded layout does not have the design's topology
    /// (tessera's fault: the two sides of a strand were laid out differently), or
    /// [`PipelineError::ShapeLimits`] when its panels are too long for the seam
    /// ([`soundness::coarse_seam`]: the edge length's fault).
    pub fn find(mesh: &Mesh, topo: &Topology, cut: &CutReport) -> Result<Self, PipelineError> {
        let (lo, hi) = mesh.bounds();
        let tolerance_mm =
            (RELATIVE_TOLERANCE * lo.abs().max(hi.abs()).max_element().max((hi - lo).max_element())).max(1e-9);
        let boundary: Vec<u32> =
            (0..mesh.vertex_count() as u32).filter(|v| topo.is_boundary_vertex[*v as usize]).collect();
        let cell = |p: DVec3| (p / (4.0 * tolerance_mm)).floor().as_i64vec3().to_array();
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for &v in &boundary {
            grid.entry(cell(mesh.positions[v as usize])).or_default().push(v);
        }
        // each boundary node joins the lowest node within the tolerance (twins are two or, where
        // strands meet, a few)
        let mut representative: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
        for &v in &boundary {
            let p = mesh.positions[v as usize];
            let [x, y, z] = cell(p);
            let mut lowest = v;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &w in grid.get(&[x + dx, y + dy, z + dz]).map_or(&[][..], Vec::as_slice) {
                            if w < lowest && mesh.positions[w as usize].distance(p) <= tolerance_mm {
                                lowest = w;
                            }
                        }
                    }
                }
            }
            representative[v as usize] = representative[lowest as usize];
        }
        let mut on_seam = vec![false; mesh.vertex_count()];
        for v in 0..mesh.vertex_count() {
            let r = representative[v] as usize;
            if r != v {
                on_seam[v] = true;
                on_seam[r] = true;
            }
        }
        let mut welded_index = vec![u32::MAX; mesh.vertex_count()];
        let mut welded_count = 0;
        for v in 0..mesh.vertex_count() {
            let r = representative[v] as usize;
            if welded_index[r] == u32::MAX {
                welded_index[r] = welded_count;
                welded_count += 1;
            }
            welded_index[v] = welded_index[r];
        }
        let seam = Self { welded_index, welded_count: welded_count as usize, on_seam, tolerance_mm };
        match seam.weld(mesh).and_then(|welded| seam.check_topology(&welded, cut)) {
            Ok(()) => Ok(seam),
            Err(e) => {
                Err(match soundness::coarse_seam(mesh, cut.shortest_strand_mm).or_else(|| seam.across(mesh, topo)) {
                    Some(coarse) => PipelineError::of_defects("the seam".into(), &[coarse]),
                    None => e,
                })
            }
        }
    }

    /// A layout whose seam did not weld is the edge length's fault when one of its panel edges
    /// (not on the boundary) runs between two nodes of the seam: the panels reach across the
    /// opened design from seam to seam (found by the `pipeline` fuzz target: a torus of 4 × 3
    /// quads with a tube of 210 mm, cut open and laid out at 884 mm, whose welded layout shared
    /// an edge among four panels). The longest such edge.
    fn across(&self, mesh: &Mesh, topo: &Topology) -> Option<Defect> {
        topo.edges
            .iter()
            .zip(&topo.edge_faces)
            .filter(|(e, f)| f[1] != NO_FACE && e.iter().all(|v| self.on_seam[*v as usize]))
            .map(|(e, _)| e.map(|v| mesh.positions[v as usize]))
            .max_by(|a, b| a[0].distance(a[1]).total_cmp(&b[0].distance(b[1])))
            .map(|[a, b]| Defect::AcrossSeam { at: 0.5 * (a + b), edge_mm: a.distance(b) })
    }

    /// The nodes merged into their twins.
    pub fn merged(&self) -> usize {
        self.welded_index.len() - self.welded_count
    }

    /// `mesh` (a layout of this seam's nodes, or one moved from it) welded across the seam: each
    /// group of twins one node, at the position and (u, v) of its first.
    ///
    /// # Errors
    /// [`PipelineError::Unsound`] when twins have moved apart, or a panel would have two corners
    /// at one node.
    pub fn weld(&self, mesh: &Mesh) -> Result<Mesh, PipelineError> {
        let n = self.welded_count;
        let mut first = vec![u32::MAX; n];
        for (v, w) in self.welded_index.iter().enumerate() {
            let w = *w as usize;
            if first[w] == u32::MAX {
                first[w] = v as u32;
            } else {
                let d = mesh.positions[v].distance(mesh.positions[first[w] as usize]);
                if d.is_nan() || d > self.tolerance_mm {
                    return Err(broken(format!(
                        "node {v} on the seam is {d:.3e} mm from its twin {} (they must not move apart)",
                        first[w]
                    )));
                }
            }
        }
        let positions = first.iter().map(|v| mesh.positions[*v as usize]).collect();
        let uvs = mesh.uvs.as_ref().map(|uvs| first.iter().map(|v| uvs[*v as usize]).collect());
        let faces: Vec<[u32; 3]> = mesh.faces.iter().map(|f| f.map(|v| self.welded_index[v as usize])).collect();
        if let Some(f) = faces.iter().position(|f| f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) {
            return Err(broken(format!("panel {f} has two corners on twins across the seam")));
        }
        Ok(Mesh { positions, uvs, faces })
    }

    /// Refuses a welded layout whose boundary loops or genus are not the design's.
    fn check_topology(&self, welded: &Mesh, cut: &CutReport) -> Result<(), PipelineError> {
        let defects = welded.validate();
        if let Some(d) = defects.iter().find(|d| !matches!(d, crate::geometry::MeshDefect::UnusedVertex { .. })) {
            return Err(broken(format!("the welded layout is not a clean surface: {d}")));
        }
        let t = welded.topology();
        let chi = welded.vertex_count() as i64 - t.edges.len() as i64 + welded.faces.len() as i64;
        let expected = 2 - 2 * cut.genus as i64 - cut.boundary_loops as i64;
        if t.boundary_loops.len() != cut.boundary_loops || chi != expected {
            return Err(broken(format!(
                "welded along the seam the layout has {} boundary loops and Euler characteristic {chi}, the design {} \
                 and {expected} (the two sides of the seam were laid out differently)",
                t.boundary_loops.len(),
                cut.boundary_loops
            )));
        }
        Ok(())
    }
}
