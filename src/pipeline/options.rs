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
    /// Whether a closed mesh, or one with handles, is cut open along a seam (`auto`) or refused
    /// (`none`, the default).
    pub cut: crate::geometry::cut::CutMode,
    /// Keep a mesh input's own triangles and only move its vertices (default false: retriangulate).
    pub keep_topology: bool,
    /// Dynamic relaxation.
    pub relax: RelaxOptions,
    /// Relax the layouts built to repeat (lattice, chebyshev, sides, symmetric) too. Unset (the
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
    /// Whether mirror images are one panel type (`same`, the default) or two (`distinct`).
    pub handedness: crate::panels::Handedness,
    /// The structural check of the released panel grid (default off).
    pub structure: Option<FrameOptions>,
    /// No panel tessera lays out has a corner under this, degrees (default 15); a later stage
    /// leaves no panel's smallest corner below the limit or below what it was, whichever is lower.
    pub min_angle_deg: f64,
    /// No panel edge is longer than this multiple of the target edge length (default 3; of the
    /// layout's mean edge with `--grid`), or, in a later stage, than the limit or what it was.
    pub max_edge_factor: f64,
    /// The top of kink.glb's scale, degrees (unset: the run's largest kink), so that runs
    /// compare by colour.
    pub heat_kink_max_deg: Option<f64>,
    /// The top of deviation.glb's scale, mm (unset: the deviation budget, or without one the
    /// run's largest deviation).
    pub heat_deviation_max_mm: Option<f64>,
}

impl Default for PanelizeOptions {
    fn default() -> Self {
        Self {
            units: LengthUnit::Mm,
            surface_index: 0,
            grid: GridOptions::default(),
            layout: None,
            symmetry_tolerance_mm: 5.0,
            cut: crate::geometry::cut::CutMode::None,
            keep_topology: false,
            relax: RelaxOptions::default(),
            relax_repeating_layouts: None,
            method: Method::Congruence,
            release: ReleaseOptions::default(),
            congruence: CongruenceOptions::default(),
            tolerance_mm: 1.0,
            handedness: crate::panels::Handedness::Same,
            structure: None,
            min_angle_deg: 15.0,
            max_edge_factor: 3.0,
            heat_kink_max_deg: None,
            heat_deviation_max_mm: None,
        }
    }
}

/// Most iterations of any loop an option sets (more would run for days, not finish better).
const MAX_ITERATIONS: usize = 1_000_000;

/// Most release variations (the paper uses 6 to 12; each is a length every edge is tested against).
pub const MAX_VARIATIONS: usize = 1000;

impl PanelizeOptions {
    /// Every option in its range, whether it came from the command line or a config file: the
    /// first one out of range named by its config key (`release.variations`), with its value.
    ///
    /// # Errors
    /// A message naming the option, its value and its range.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |x: f64| x.is_finite();
        let mut checks: Vec<(&str, bool, String, &str)> = Vec::new();
        let mut check = |key: &'static str, ok: bool, value: String, range: &'static str| {
            checks.push((key, ok, value, range));
        };
        let f = |x: f64| format!("{x}");
        check("tolerance_mm", finite(self.tolerance_mm) && self.tolerance_mm >= 0.0, f(self.tolerance_mm), ">= 0");
        let s = self.symmetry_tolerance_mm;
        check("symmetry_tolerance_mm", finite(s) && s >= 0.0, f(s), ">= 0");
        let a = self.min_angle_deg;
        check("min_angle_deg", finite(a) && (0.0..60.0).contains(&a), f(a), "at least 0 and under 60");
        let e = self.max_edge_factor;
        check("max_edge_factor", finite(e) && e >= 1.0, f(e), ">= 1");
        if let Some(d) = self.heat_kink_max_deg {
            check("heat_kink_max_deg", finite(d) && d > 0.0 && d <= 180.0, f(d), "> 0 and at most 180");
        }
        if let Some(mm) = self.heat_deviation_max_mm {
            check("heat_deviation_max_mm", finite(mm) && mm > 0.0, f(mm), "> 0");
        }
        match self.grid.density {
            crate::tessellation::Density::EdgeLength { mm } => {
                check("grid.density.edge_length.mm", finite(mm) && mm > 0.0, f(mm), "> 0")
            }
            crate::tessellation::Density::Grid { u, v } => check(
                "grid.density.grid",
                u >= 1 && v >= 1 && u.saturating_mul(v) <= crate::io::import::limits::MAX_TRIANGLES / 2,
                format!("{u} x {v}"),
                "at least 1 x 1 and at most 2^23 quads",
            ),
        }
        let r = &self.relax;
        check("relax.max_iterations", r.max_iterations <= MAX_ITERATIONS, r.max_iterations.to_string(), "<= 1000000");
        check(
            "relax.residual_tolerance",
            finite(r.residual_tolerance) && r.residual_tolerance >= 0.0,
            f(r.residual_tolerance),
            ">= 0",
        );
        if let Some(mm) = r.rest_length_mm {
            check("relax.rest_length_mm", finite(mm) && mm > 0.0, f(mm), "> 0");
        }
        check(
            "relax.rest_length_factor",
            finite(r.rest_length_factor) && r.rest_length_factor >= 0.0,
            f(r.rest_length_factor),
            ">= 0",
        );
        let c = r.corner_angle_deg;
        check("relax.corner_angle_deg", finite(c) && (0.0..=180.0).contains(&c), f(c), "between 0 and 180");
        let l = &self.release;
        check(
            "release.variations",
            (1..=MAX_VARIATIONS).contains(&l.variations),
            l.variations.to_string(),
            "between 1 and 1000",
        );
        check("release.max_iterations", l.max_iterations <= MAX_ITERATIONS, l.max_iterations.to_string(), "<= 1000000");
        check(
            "release.move_tolerance_mm",
            finite(l.move_tolerance_mm) && l.move_tolerance_mm >= 0.0,
            f(l.move_tolerance_mm),
            ">= 0",
        );
        check(
            "release.length_tolerance_mm",
            finite(l.length_tolerance_mm) && l.length_tolerance_mm >= 0.0,
            f(l.length_tolerance_mm),
            ">= 0",
        );
        check(
            "release.surface_weight",
            finite(l.surface_weight) && l.surface_weight >= 0.0,
            f(l.surface_weight),
            ">= 0",
        );
        check(
            "release.max_tilt_deg",
            finite(l.max_tilt_deg) && l.max_tilt_deg > 0.0 && l.max_tilt_deg <= 90.0,
            f(l.max_tilt_deg),
            "above 0 and at most 90",
        );
        check(
            "release.polish_iterations",
            l.polish_iterations <= MAX_ITERATIONS,
            l.polish_iterations.to_string(),
            "<= 1000000",
        );
        if let Some(d) = l.max_deviation_mm {
            check("release.max_deviation_mm", finite(d) && d >= 0.0, f(d), ">= 0");
        }
        let g = &self.congruence;
        check(
            "congruence.max_deviation_mm",
            finite(g.max_deviation_mm) && g.max_deviation_mm >= 0.0,
            f(g.max_deviation_mm),
            ">= 0",
        );
        if let Some(t) = g.max_types {
            check("congruence.max_types", t >= 1, t.to_string(), ">= 1");
        }
        check(
            "congruence.radii",
            !g.radii.is_empty() && g.radii.iter().all(|r| finite(*r) && *r > 0.0),
            format!("{:?}", g.radii),
            "at least one, each > 0",
        );
        check(
            "congruence.pair_radii",
            g.pair_radii.iter().all(|r| finite(*r) && *r > 0.0),
            format!("{:?}", g.pair_radii),
            "each > 0",
        );
        check("congruence.rounds", g.rounds <= 1000, g.rounds.to_string(), "<= 1000");
        check("congruence.iterations", g.iterations <= MAX_ITERATIONS, g.iterations.to_string(), "<= 1000000");
        check(
            "congruence.surface_weight",
            finite(g.surface_weight) && g.surface_weight > 0.0,
            f(g.surface_weight),
            "> 0",
        );
        check(
            "congruence.max_tilt_deg",
            finite(g.max_tilt_deg) && g.max_tilt_deg > 0.0 && g.max_tilt_deg < 90.0,
            f(g.max_tilt_deg),
            "above 0 and under 90",
        );
        check(
            "congruence.polish_iterations",
            g.polish_iterations <= MAX_ITERATIONS,
            g.polish_iterations.to_string(),
            "<= 1000000",
        );
        check(
            "congruence.polish_surface_weight",
            finite(g.polish_surface_weight) && g.polish_surface_weight >= 0.0,
            f(g.polish_surface_weight),
            ">= 0",
        );
        check("congruence.matching_rounds", g.matching_rounds <= 1000, g.matching_rounds.to_string(), "<= 1000");
        check(
            "congruence.start_types_factor",
            finite(g.start_types_factor) && g.start_types_factor >= 1.0,
            f(g.start_types_factor),
            ">= 1",
        );
        let p = g.pair_min_type_fraction;
        check("congruence.pair_min_type_fraction", finite(p) && (0.0..=1.0).contains(&p), f(p), "between 0 and 1");
        for (key, limit) in
            [("congruence.max_kink_change_deg", g.max_kink_change_deg), ("congruence.max_kink_deg", g.max_kink_deg)]
        {
            if let Some(d) = limit {
                check(key, finite(d) && (0.0..=180.0).contains(&d), f(d), "between 0 and 180");
                // the release holds no kink limit: a limit given for it would be ignored
                check(key, self.method == Method::Congruence, f(d), "set only with method = \"congruence\"");
            }
        }
        check("congruence.fairness", finite(g.fairness) && g.fairness >= 0.0, f(g.fairness), ">= 0");
        if g.fairness > 0.0 {
            // the release has no fairness term: a weight given for it would be ignored
            check(
                "congruence.fairness",
                self.method == Method::Congruence,
                f(g.fairness),
                "set only with method = \"congruence\"",
            );
        }
        if let Some(t) = g.time_limit_s {
            check("congruence.time_limit_s", finite(t) && t >= 0.0, f(t), ">= 0");
        }
        if let Some(st) = &self.structure {
            let t = st.glass_thickness_mm;
            check("structure.glass_thickness_mm", finite(t) && t >= 0.0, f(t), ">= 0");
            let d = st.glass_density_kg_m3;
            check("structure.glass_density_kg_m3", finite(d) && d >= 0.0, f(d), ">= 0");
        }
        match checks.into_iter().find(|c| !c.1) {
            Some((key, _, value, range)) => Err(format!("{key} must be {range}, got {value}")),
            None => Ok(()),
        }
    }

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
    /// One quarter of a design symmetric across two planes at right angles triangulated at the
    /// edge length and mirrored across both, so that every panel has three congruent twins.
    Quarter,
    /// One wedge of a design with a rotational symmetry of order k (a sector of 2π / k about its
    /// axis) triangulated at the edge length and turned k times, so that every panel has k − 1
    /// congruent twins of the same hand.
    Wedge,
    /// One sector between two mirror planes at an angle of π / k (k = 3 to 12) triangulated at the
    /// edge length and reflected 2k times, so that every panel has 2k − 1 congruent twins (k
    /// of them mirror images).
    Kaleidoscope,
    /// A Chebyshev net of equal edges laid on the surface from its centre (every net panel is
    /// (L, L, d): one free length), with a Delaunay strip along the boundary.
    Chebyshev,
    /// Two Chebyshev nets seeded at opposite corners of a four-sided boundary, each along the two
    /// sides that meet there, so that the panels along every side are net panels too; a
    /// Delaunay strip joins them along the diagonal between the other two corners.
    Sides,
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
            Self::Quarter => "quarter",
            Self::Wedge => "wedge",
            Self::Kaleidoscope => "kaleidoscope",
            Self::Chebyshev => "chebyshev",
            Self::Sides => "sides",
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
            "quarter" => Ok(Self::Quarter),
            "wedge" => Ok(Self::Wedge),
            "kaleidoscope" => Ok(Self::Kaleidoscope),
            "chebyshev" => Ok(Self::Chebyshev),
            "sides" => Ok(Self::Sides),
            "auto" => Ok(Self::Auto),
            _ => Err(format!(
                "unknown layout '{s}' (expected grid, lattice, delaunay, symmetric, quarter, wedge, kaleidoscope, chebyshev, sides or auto)"
            )),
        }
    }
}
