//! The report of a run: every metric, serialised as `report.json` (key names fixed by DESIGN.md).

use serde::Serialize;

use super::input::MeshInputReport;
use super::layout::{LayoutCandidate, SymmetryLayoutReport};
use crate::analysis::frame::StructureReport;
use crate::analysis::{EdgeStats, HeatScale, Summary};
use crate::optimise::{CongruenceReport, RelaxReport, ReleaseReport};
use crate::tessellation::DelaunayReport;

/// Mean and maximum of a kink-angle sample, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct KinkSummary {
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
}

impl From<Summary> for KinkSummary {
    fn from(s: Summary) -> Self {
        Self { mean: s.mean, p95: s.p95, max: s.max }
    }
}

/// Kink angles before the release (the relaxed mesh, on the surface), after it, and the change
/// per edge (|after − before|).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct KinkReport {
    pub before: KinkSummary,
    pub after: KinkSummary,
    pub change: KinkSummary,
    /// Kink of the initial tessellation.
    pub initial: KinkSummary,
    /// The limits the congruence method held (`--max-kink-change`, `--max-kink`), when given.
    pub max_change_limit_deg: Option<f64>,
    pub max_limit_deg: Option<f64>,
    /// The edge whose kink changed most, and the sharpest edge after (none without an interior
    /// edge).
    pub worst_change: Option<KinkEdge>,
    pub worst: Option<KinkEdge>,
}

/// One edge's kink: its index (as in `edges.csv`), its nodes, its midpoint in mm and the angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct KinkEdge {
    pub edge: usize,
    pub nodes: [u32; 2],
    pub at_mm: [f64; 3],
    pub deg: f64,
}

/// Edge-length statistics at each stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct EdgeLengthReport {
    pub initial: EdgeStats,
    pub relaxed: EdgeStats,
    pub released: EdgeStats,
}

/// Wall-clock seconds per stage. The only part of a report that differs between identical runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Timings {
    pub tessellate: f64,
    pub relax: f64,
    pub release: f64,
    pub bin: f64,
    pub export: f64,
}

/// How far a symmetric layout is from exact symmetry, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SymmetryError {
    pub initial: f64,
    #[serde(rename = "final")]
    pub after: f64,
}

/// The tessellation that was used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TessellationReport {
    /// `grid` or `lattice` (NURBS patch), `delaunay` (mesh, trimmed domain, or a patch with
    /// `--layout delaunay`), `chebyshev` (a net of equal edges), `sides` (two nets from opposite
    /// corners along a four-sided boundary), `symmetric` (one half
    /// triangulated and mirrored), `quarter` (a quarter mirrored twice), `wedge` (a wedge turned
    /// about a rotation's axis), `kaleidoscope` (a sector between two mirrors, mirrored and
    /// turned) or `source` (the mesh's own triangles, `--keep-topology`).
    pub method: String,
    pub quads_u: Option<usize>,
    pub quads_v: Option<usize>,
    pub pattern: Option<String>,
    /// The sides of a patch's domain that collapse to a point (`v = max`, …), each closed by a
    /// fan of panels (grid and lattice); `quads_u` × `quads_v` then counts the longest row.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub poles: Vec<String>,
    pub vertices: usize,
    pub delaunay: Option<DelaunayReport>,
    /// The symmetry search (`symmetric` and `auto` layouts).
    pub symmetry: Option<SymmetryLayoutReport>,
    /// The layouts `auto` tried, with their panel and type counts.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub candidates: Vec<LayoutCandidate>,
}

impl TessellationReport {
    /// A report of `method` for `mesh`, with nothing else known yet.
    pub fn new(method: &str, mesh: &crate::geometry::Mesh) -> Self {
        Self {
            method: method.into(),
            quads_u: None,
            quads_v: None,
            pattern: None,
            poles: Vec::new(),
            vertices: mesh.vertex_count(),
            delaunay: None,
            symmetry: None,
            candidates: Vec::new(),
        }
    }
}

/// Cost of substituting mother panels: corner gaps and area differences over all slots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct MappingReport {
    pub offset_mm: Summary,
    pub area_difference_mm2: Summary,
    /// Slots filled by a flipped mother panel.
    pub flipped: usize,
    /// Panels per hand: `R`, `L` and `S` (its own mirror image within the tolerance).
    pub hands: HandCounts,
}

/// Panels per hand (see [`crate::panels::hand`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct HandCounts {
    #[serde(rename = "R")]
    pub right: usize,
    #[serde(rename = "L")]
    pub left: usize,
    #[serde(rename = "S")]
    pub symmetric: usize,
}

/// Counts of the panel mesh, for checking it in other tools.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeshReport {
    pub vertices: usize,
    pub edges: usize,
    pub boundary_edges: usize,
    pub boundary_loops: usize,
    pub non_manifold_edges: usize,
    /// Total panel area of the layout as tessellated and of the final panels, m².
    pub area_initial_m2: f64,
    pub area_m2: f64,
    /// Smallest panel corner (degrees) and longest panel edge (mm) of the final panels, and the
    /// limits every stage was held to.
    pub min_angle_deg: f64,
    pub max_edge_mm: f64,
    pub min_angle_limit_deg: f64,
    pub max_edge_limit_mm: f64,
    /// Layout nodes merged into their twins across the seam of a design cut open (`--cut
    /// auto`; 0 without one).
    pub seam_nodes_welded: usize,
}

/// Range limits of the heat maps (kink.glb, deviation.glb): per-panel maxima in seven ranges.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeatMapReport {
    pub kink_deg: HeatScale,
    pub deviation_mm: HeatScale,
    /// Largest absolute member stress per panel, MPa (with `--structure`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stress_mpa: Option<HeatScale>,
}

/// Everything measured in one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The tessera that wrote it (`CARGO_PKG_VERSION`).
    pub tessera_version: String,
    /// Every option of the run as it took effect (flags, config file and defaults resolved), in
    /// the config file's keys.
    pub options: super::PanelizeOptions,
    pub input: String,
    pub input_format: String,
    pub surface: String,
    pub units: String,
    /// The size of the design's bounding box (x, y, z), mm.
    pub design_extent_mm: [f64; 3],
    pub method: String,
    pub tolerance_mm: f64,
    pub variations: usize,
    pub panels: usize,
    /// Panel types of the initial tessellation at the tolerance.
    pub panel_types_before: usize,
    /// Panel types of the relaxed mesh (before the release) at the tolerance.
    pub panel_types_relaxed: usize,
    /// Panel types after the release at the tolerance.
    pub panel_types_after: usize,
    /// (after − before) / before, percent (negative = fewer types).
    pub panel_types_change_percent: f64,
    /// Distance of every node to the design surface after the release, mm.
    pub deviation_mm: Summary,
    /// How far every node moved in the release, mm.
    pub displacement_mm: Summary,
    pub kink_deg: KinkReport,
    pub edge_lengths_mm: EdgeLengthReport,
    pub tessellation: TessellationReport,
    /// What the mesh reader and the parametrisation found (mesh inputs).
    pub mesh_input: Option<MeshInputReport>,
    pub mesh: MeshReport,
    pub relax: RelaxSection,
    /// What the release did (`method = release`).
    pub release: Option<ReleaseReport>,
    /// What the congruence solve did (`method = congruence`).
    pub congruence: Option<CongruenceReport>,
    /// The deviation budget (`method = congruence`), mm.
    pub max_deviation_mm: Option<f64>,
    /// Largest difference between a panel's sorted edges and its type's reference, mm (≤ the tolerance).
    pub worst_gap_mm: f64,
    pub mapping: MappingReport,
    pub heat_maps: HeatMapReport,
    /// The structural check (with `--structure`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureReport>,
    /// Symmetric layout: the largest distance between a node's mirror image and its twin, in the
    /// initial tessellation and in the final mesh, mm.
    pub symmetry_error_mm: Option<SymmetryError>,
    pub timings_s: Timings,
}

/// Whether the relaxation ran and its mesh was used: what it did (absent when it did not run),
/// and why its mesh was not used (a layout built to repeat is not relaxed unless asked; a
/// relaxed mesh that is not whole and sound is dropped).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RelaxSection {
    #[serde(flatten)]
    pub run: Option<RelaxReport>,
    pub used: bool,
    pub note: Option<String>,
}
