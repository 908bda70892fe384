//! Options of every stage of a run, gathered in one place, with their defaults.

use serde::{Deserialize, Serialize};

use crate::analysis::frame::FrameOptions;
use crate::geometry::LengthUnit;
use crate::optimise::{RelaxOptions, ReleaseOptions};
use crate::tessellation::GridOptions;

/// Everything a `panelize` run needs besides its input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PanelizeOptions {
    /// Unit of inputs that do not declare one (default mm).
    pub units: LengthUnit,
    /// Which surface of a multi-surface file (default 0, the first).
    pub surface_index: usize,
    /// Tessellation (for meshes: only the edge length of `density` applies).
    pub grid: GridOptions,
    /// Keep a mesh input's own triangles and only move its vertices (default false: retriangulate).
    pub keep_topology: bool,
    /// Dynamic relaxation.
    pub relax: RelaxOptions,
    /// Spring release.
    pub release: ReleaseOptions,
    /// Binning tolerance per sorted edge, mm (default 1.0).
    pub tolerance_mm: f64,
    /// The structural check of the released panel grid (default off).
    pub structure: Option<FrameOptions>,
}

impl Default for PanelizeOptions {
    fn default() -> Self {
        Self {
            units: LengthUnit::Mm,
            surface_index: 0,
            grid: GridOptions::default(),
            keep_topology: false,
            relax: RelaxOptions::default(),
            release: ReleaseOptions::default(),
            tolerance_mm: 1.0,
            structure: None,
        }
    }
}
