//! Options of every stage of a run, gathered in one place, with their defaults.

use serde::{Deserialize, Serialize};

use crate::analysis::frame::FrameOptions;
use crate::geometry::LengthUnit;
use crate::optimise::{CongruenceOptions, RelaxOptions, ReleaseOptions};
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
    /// How the design is tessellated (meshes and trimmed faces take the Delaunay triangulation
    /// of their region, or its symmetric form); unset, the method's default ([`Self::layout`]).
    pub layout: Option<Layout>,
    /// Symmetries are searched within this distance, mm (default 5; `symmetric` and `auto` layouts).
    pub symmetry_tolerance_mm: f64,
    /// Keep a mesh input's own triangles and only move its vertices (default false: retriangulate).
    pub keep_topology: bool,
    /// Dynamic relaxation.
    pub relax: RelaxOptions,
    /// Relax the layouts built to repeat (lattice, chebyshev, symmetric) too. Unset (the
    /// default): only when relaxation settings are given (`--relax-iterations`,
    /// `--rest-length-factor`, or `max_iterations` / `rest_length_factor` changed from their defaults
    /// in `[panelize.relax]`);
    /// otherwise they go to the solve as laid out, since the relaxation evens out their repetition.
    pub relax_repeating_layouts: Option<bool>,
    /// What moves the panels after the relaxation (default the congruence method; the paper's
    /// release is `Method::Release`).
    pub method: Method,
    /// Spring release (`method = release`).
    pub release: ReleaseOptions,
    /// Congruence solve (`method = congruence`); its tolerance is `tolerance_mm`.
    pub congruence: CongruenceOptions,
    /// Binning tolerance per sorted edge, mm (default 1.0).
    pub tolerance_mm: f64,
    /// The structural check of the released panel grid (default off).
    pub structure: Option<FrameOptions>,
    /// No panel tessera lays out has a corner under this, degrees (default 15); a later stage
    /// leaves no panel's smallest corner below the limit or below what it was, whichever is lower.
    pub min_angle_deg: f64,
    /// No panel edge is longer than this multiple of the target edge length (default 3; of the
    /// layout's mean edge with `--grid`), or, in a later stage, than the limit or what it was.
    pub max_edge_factor: f64,
}

impl Default for PanelizeOptions {
    fn default() -> Self {
        Self {
            units: LengthUnit::Mm,
            surface_index: 0,
            grid: GridOptions::default(),
            layout: None,
            symmetry_tolerance_mm: 5.0,
            keep_topology: false,
            relax: RelaxOptions::default(),
            relax_repeating_layouts: None,
            method: Method::Congruence,
            release: ReleaseOptions::default(),
            congruence: CongruenceOptions::default(),
            tolerance_mm: 1.0,
            structure: None,
            min_angle_deg: 15.0,
            max_edge_factor: 3.0,
        }
    }
}

impl PanelizeOptions {
    /// The layout in effect: the one set, else the paper's grid for the release and `auto` for
    /// the congruence method.
    pub fn layout(&self) -> Layout {
        self.layout.unwrap_or(match self.method {
            Method::Release => Layout::Grid,
            Method::Congruence => Layout::Auto,
        })
    }
}

/// The third stage of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's spring release toward N edge lengths.
    Release,
    /// The fewest panel types within the tolerance and a deviation budget.
    #[default]
    Congruence,
}

impl Method {
    /// The name used in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Release => "release",
            Self::Congruence => "congruence",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "release" => Ok(Self::Release),
            "congruence" => Ok(Self::Congruence),
            _ => Err(format!("unknown method '{s}' (expected release or congruence)")),
        }
    }
}

/// The initial tessellation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// A grid at equal parameter steps (the paper's).
    #[default]
    Grid,
    /// A grid at equal arc length along the iso-curves: rows of congruent panels on surfaces of
    /// revolution and translation surfaces.
    Lattice,
    /// A constrained Delaunay triangulation of the domain at the edge length.
    Delaunay,
    /// One half of a mirror-symmetric design triangulated at the edge length and mirrored, so
    /// that every panel has a congruent twin.
    Symmetric,
    /// A Chebyshev net of equal edges laid on the surface from its centre (every net panel is
    /// (L, L, d): one free length), with a Delaunay strip along the boundary.
    Chebyshev,
    /// Each layout that applies, keeping the one with the fewest panel types.
    Auto,
}

impl Layout {
    /// The name used in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Lattice => "lattice",
            Self::Delaunay => "delaunay",
            Self::Symmetric => "symmetric",
            Self::Chebyshev => "chebyshev",
            Self::Auto => "auto",
        }
    }
}

impl std::str::FromStr for Layout {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "grid" => Ok(Self::Grid),
            "lattice" => Ok(Self::Lattice),
            "delaunay" => Ok(Self::Delaunay),
            "symmetric" => Ok(Self::Symmetric),
            "chebyshev" => Ok(Self::Chebyshev),
            "auto" => Ok(Self::Auto),
            _ => Err(format!("unknown layout '{s}' (expected grid, lattice, delaunay, symmetric, chebyshev or auto)")),
        }
    }
}
