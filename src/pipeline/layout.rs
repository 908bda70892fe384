//! The initial tessellation of a design, by layout: a grid or arc-length lattice over a NURBS
//! patch, a constrained Delaunay triangulation of a region, the designer's own triangles, one
//! half of a mirror-symmetric design triangulated and mirrored (`symmetric`), or the layout
//! with the fewest panel types among those that apply (`auto`).

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use super::input::Design;
use super::options::{Layout, Method, PanelizeOptions};
use super::report::TessellationReport;
use super::run::{type_count, PipelineError};
use crate::geometry::mesh::Topology;
use crate::geometry::soundness::{self, Defect, ShapeLimits};
use crate::geometry::symmetry::{self, uv_mirror};
use crate::geometry::{
    DomainSides, Mesh, ReferenceSurface, Symmetry, SymmetryReport, UvMirror, UvRegion, UvRotation, SIDE_NAMES,
};
use crate::optimise::congruence::Glued;
use crate::tessellation::{
    chebyshev, chebyshev_net_from, delaunay, delaunay_between, delaunay_half, delaunay_half_with_net, delaunay_quarter,
    delaunay_quarter_with_net, delaunay_wedge, delaunay_wedge_with_net, grid, half_of, half_side_nets, kaleidoscope,
    kaleidoscope_images, mirror_half, mirror_quarter, quad_counts, rotate_wedge, rotation_error_mm, sides,
    symmetry_error_mm, turn_wedge, unfold, DelaunayOptions, Density, GridOptions, HalfSurface, Spacing, WedgedMesh,
};

/// The initial mesh, what made it, and (symmetric, quarter and wedge layouts) the symmetry it
/// was built with.
#[derive(Debug, Clone)]
pub struct Tessellation {
    pub mesh: Mesh,
    pub report: TessellationReport,
    pub fold: Option<MeshFold>,
}

/// The symmetry a symmetric layout was built with: the part of the mesh the moving stages move,
/// and how the whole is made from it.
#[derive(Debug, Clone)]
pub enum MeshFold {
    /// A half mirrored (`symmetric`), or a quarter mirrored twice (`quarter`).
    Mirror(MeshMirror),
    /// A wedge turned about a rotation's axis (`wedge`).
    Wedge(MeshWedge),
    /// A sector between two mirrors mirrored into a wedge and turned (`kaleidoscope`).
    Kaleidoscope(MeshKaleidoscope),
}

/// The two mirrors a kaleidoscope layout was built with (at an angle of π / k), the rotation
/// they compose to, and how the sector, the wedge and its copies share vertices.
#[derive(Debug, Clone)]
pub struct MeshKaleidoscope {
    pub mirrors: [(Symmetry, UvMirror); 2],
    pub rotation: Symmetry,
    pub uv: UvRotation,
    /// Each of the wedge's vertices' twin across the second mirror.
    pub twin: Vec<u32>,
    pub sector_vertices: usize,
    /// The wedge's copies' vertices ([`WedgedMesh::index`]) and the wedge's sides.
    pub index: Vec<u32>,
    pub sides: Vec<u8>,
    /// Whether each of the sector's vertices lies on a mirror line.
    pub on_line: Vec<bool>,
}

/// The rotation a wedge layout was built with, and how its copies share vertices.
#[derive(Debug, Clone)]
pub struct MeshWedge {
    pub symmetry: Symmetry,
    /// The rotation in the (u, v) domain.
    pub uv: UvRotation,
    /// Copy `j`'s vertex of the wedge's vertex `v`: `index[j * n + v]` ([`WedgedMesh`]).
    pub index: Vec<u32>,
    /// Which side each of the wedge's vertices lies on (bit 0 the first, bit 1 the second).
    pub sides: Vec<u8>,
    /// Whether each of the wedge's vertices lies on a side (held by the moving stages).
    pub on_line: Vec<bool>,
}

impl MeshFold {
    /// The part of `mesh` (this layout, or one moved from it) the rest is made from: the half,
    /// the quarter or the wedge.
    pub fn part(&self, mesh: &Mesh) -> Mesh {
        match self {
            Self::Mirror(m) => m.half(mesh),
            Self::Wedge(w) => first_part(mesh, w.sides.len(), w.index.len() / w.sides.len().max(1)),
            Self::Kaleidoscope(k) => first_part(mesh, k.sector_vertices, 2 * (k.index.len() / k.sides.len().max(1))),
        }
    }

    /// The whole mesh from its part, exactly symmetric.
    pub fn unfold(&self, part: &Mesh) -> Mesh {
        match self {
            Self::Mirror(m) => m.unfold(part),
            Self::Wedge(w) => turn_wedge(part, &w.index, &w.symmetry, &w.uv),
            Self::Kaleidoscope(k) => {
                let wedge = unfold(part, &k.twin, &k.mirrors[1].0, &k.mirrors[1].1);
                turn_wedge(&wedge, &k.index, &k.rotation, &k.uv)
            }
        }
    }

    /// Whether each vertex of the part lies on a mirror line or a side of the wedge.
    pub fn on_line(&self) -> &[bool] {
        match self {
            Self::Mirror(m) => &m.on_line,
            Self::Wedge(w) => &w.on_line,
            Self::Kaleidoscope(k) => &k.on_line,
        }
    }

    /// The largest distance between a vertex's image and its twin in the whole `mesh`, mm: 0
    /// for an exactly symmetric mesh.
    pub fn error_mm(&self, mesh: &Mesh) -> f64 {
        match self {
            Self::Mirror(m) => m.error_mm(mesh),
            Self::Wedge(w) => rotation_error_mm(mesh, &w.index, w.sides.len(), &w.symmetry),
            Self::Kaleidoscope(k) => {
                // the whole is closed under the rotation and the second mirror (and so the first)
                let s1 = k.mirrors[1].0;
                let across = (0..k.twin.len())
                    .map(|v| s1.apply(mesh.positions[v]).distance(mesh.positions[k.twin[v] as usize]))
                    .fold(0.0, f64::max);
                across.max(rotation_error_mm(mesh, &k.index, k.sides.len(), &k.rotation))
            }
        }
    }

    /// The design as the part sees it ([`HalfSurface`]).
    pub fn seen<'a>(&self, surface: &'a dyn ReferenceSurface) -> HalfSurface<'a> {
        match self {
            Self::Mirror(m) => HalfSurface::mirrored(surface, &m.mirrors()),
            Self::Wedge(w) => HalfSurface::turned(surface, w.symmetry, &w.uv),
            Self::Kaleidoscope(k) => {
                HalfSurface { surface, images: kaleidoscope_images(&k.mirrors, &k.rotation, &k.uv) }
            }
        }
    }

    /// The symmetry the layout was built with (a quarter's first mirror).
    pub fn symmetry(&self) -> Symmetry {
        match self {
            Self::Mirror(m) => m.symmetry,
            Self::Wedge(w) => w.symmetry,
            Self::Kaleidoscope(k) => k.mirrors[0].0,
        }
    }

    /// A quarter layout's second mirror.
    pub fn second(&self) -> Option<Symmetry> {
        match self {
            Self::Mirror(m) => m.second.as_ref().map(|s| s.symmetry),
            Self::Wedge(_) => None,
            Self::Kaleidoscope(k) => Some(k.mirrors[1].0),
        }
    }

    /// The boundary edges of the `part` (with its topology) the whole joins to an image of a
    /// panel of the part: on a mirror's plane, the panel's own mirror image; on the wedge's first
    /// side, the last copy's panel on its second side.
    pub fn glued(&self, part: &Mesh, topo: &Topology) -> Vec<Glued> {
        let boundary = topo.edge_faces.iter().enumerate().filter(|(_, [_, g])| *g == crate::geometry::mesh::NO_FACE);
        match self {
            Self::Mirror(m) => glued_on_planes(part, topo, &m.mirrors().iter().map(|m| m.0).collect::<Vec<_>>()),
            Self::Kaleidoscope(k) => glued_on_planes(part, topo, &k.mirrors.map(|m| m.0)),
            Self::Wedge(w) => {
                let pair = wedge_pairs(w);
                let faces_at: std::collections::HashMap<[u32; 2], u32> =
                    boundary.clone().map(|(e, [f, _])| (topo.edges[e], *f)).collect();
                let turn = w.symmetry.power(w.uv.order - 1).matrix3;
                boundary
                    .filter_map(|(e, [f, _])| {
                        let [a, b] = topo.edges[e];
                        if w.sides[a as usize] & 1 == 0 || w.sides[b as usize] & 1 == 0 {
                            return None;
                        }
                        let (pa, pb) = (pair[a as usize], pair[b as usize]);
                        let across = faces_at.get(&[pa.min(pb), pa.max(pb)])?;
                        Some(Glued { face: *f, across: *across, turn })
                    })
                    .collect()
            }
        }
    }
}

/// The first `vertices` vertices of `mesh` and the first of its `copies` equal runs of faces: the
/// part of a wedge or kaleidoscope layout.
fn first_part(mesh: &Mesh, vertices: usize, copies: usize) -> Mesh {
    Mesh {
        positions: mesh.positions[..vertices].to_vec(),
        uvs: mesh.uvs.as_ref().map(|uvs| uvs[..vertices].to_vec()),
        faces: mesh.faces[..mesh.faces.len() / copies.max(1)].to_vec(),
    }
}

/// The boundary edges of `part` (with its topology) on the plane of one of `mirrors`, each
/// glued to its own panel's mirror image across that plane.
fn glued_on_planes(part: &Mesh, topo: &Topology, mirrors: &[Symmetry]) -> Vec<Glued> {
    let (lo, hi) = part.bounds();
    let eps = 1e-9 * (hi - lo).length().max(1.0);
    let planes: Vec<(DVec3, DVec3, DMat3)> = mirrors
        .iter()
        .filter_map(|s| match *s {
            Symmetry::Mirror { point, normal, .. } => Some((point, normal, s.power(1).matrix3)),
            Symmetry::Rotation { .. } => None,
        })
        .collect();
    topo.edge_faces
        .iter()
        .enumerate()
        .filter(|(_, [_, g])| *g == crate::geometry::mesh::NO_FACE)
        .filter_map(|(e, [f, _])| {
            let on = |(point, normal, _): &&(DVec3, DVec3, DMat3)| {
                topo.edges[e].iter().all(|v| (part.positions[*v as usize] - *point).dot(*normal).abs() <= eps)
            };
            planes.iter().find(on).map(|(_, _, turn)| Glued { face: *f, across: *f, turn: *turn })
        })
        .collect()
}

/// Each of a wedge's vertices' twin on its other side: a first side's vertex's on the second
/// (where the first copy's is), the axis's itself; `u32::MAX` elsewhere.
fn wedge_pairs(w: &MeshWedge) -> Vec<u32> {
    let n = w.sides.len();
    // copy 1's first side is copy 0's second: index[n + v] for v on the first side
    (0..n)
        .map(|v| match w.sides[v] {
            3 => v as u32,
            1 => w.index.get(n + v).copied().filter(|i| (*i as usize) < n).unwrap_or(u32::MAX),
            _ => u32::MAX,
        })
        .collect()
}

/// The mirror a symmetric layout was built with, and each vertex's twin across it; a quarter
/// layout's second mirror too.
#[derive(Debug, Clone)]
pub struct MeshMirror {
    pub symmetry: Symmetry,
    /// The mirror in the (u, v) domain.
    pub uv: UvMirror,
    /// Each vertex's twin (itself on the mirror line).
    pub twin: Vec<u32>,
    /// The half the other is mirrored from: its first `half_vertices` vertices and the first
    /// half of the faces.
    pub half_vertices: usize,
    /// Whether each vertex of the part the moving stages move (the half, or a quarter layout's
    /// quarter) lies on a mirror line.
    pub on_line: Vec<bool>,
    /// A quarter layout's second mirror, at right angles to the first: the half is the quarter
    /// and its mirror image across it.
    pub second: Option<SecondMirror>,
}

/// The second mirror of a quarter layout, across which the half is mirrored from the quarter.
#[derive(Debug, Clone)]
pub struct SecondMirror {
    pub symmetry: Symmetry,
    pub uv: UvMirror,
    /// Each of the half's vertices' twin across this mirror.
    pub twin: Vec<u32>,
    /// The quarter: the half's first `quarter_vertices` vertices and the first half of its faces.
    pub quarter_vertices: usize,
}

impl MeshMirror {
    /// The part of `mesh` (this layout, or one moved from it) the rest is mirrored from: the
    /// half, or the quarter.
    pub fn half(&self, mesh: &Mesh) -> Mesh {
        let half = half_of(mesh, self.half_vertices);
        match &self.second {
            Some(second) => half_of(&half, second.quarter_vertices),
            None => half,
        }
    }

    /// The whole mesh from its part (the half, or the quarter), exactly symmetric.
    pub fn unfold(&self, part: &Mesh) -> Mesh {
        match &self.second {
            Some(s) => unfold(&unfold(part, &s.twin, &s.symmetry, &s.uv), &self.twin, &self.symmetry, &self.uv),
            None => unfold(part, &self.twin, &self.symmetry, &self.uv),
        }
    }

    /// The mirrors, first and (a quarter layout) second.
    pub fn mirrors(&self) -> Vec<(Symmetry, UvMirror)> {
        std::iter::once((self.symmetry, self.uv)).chain(self.second.as_ref().map(|s| (s.symmetry, s.uv))).collect()
    }

    /// The largest distance between a vertex's mirror image and its twin across either mirror
    /// in the whole `mesh`, mm: 0 for an exactly symmetric mesh.
    pub fn error_mm(&self, mesh: &Mesh) -> f64 {
        let first = symmetry_error_mm(mesh, &self.twin, &self.symmetry);
        let Some(s) = &self.second else { return first };
        // a vertex of the whole is a vertex of the half or the first mirror's image of one
        let twin: Vec<u32> = (0..mesh.vertex_count())
            .map(|w| if w < self.half_vertices { s.twin[w] } else { self.twin[s.twin[self.twin[w] as usize] as usize] })
            .collect();
        first.max(symmetry_error_mm(mesh, &twin, &s.symmetry))
    }
}

/// What the symmetry search found and what the layout made of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SymmetryLayoutReport {
    pub found: SymmetryReport,
    /// The mirror the layout was built with (`symmetric` or `quarter`, or `auto` when one won).
    pub used: Option<Symmetry>,
    /// A quarter layout's second mirror, at right angles to the first.
    pub second: Option<Symmetry>,
    /// How the half was filled: `delaunay`, `chebyshev` (a net seeded on the mirror line), or
    /// `sides` (the half's side nets).
    pub half: Option<String>,
    /// How many nodes of the part were moved before its twins were made exact, to where both
    /// keep within the budget ([`HalfSurface::ease`]).
    pub eased_nodes: usize,
}

/// One layout `auto` tried: its name and the panels and types of its tessellation, or why it
/// was refused (not whole, or a panel out of the shape limits: see [`soundness`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LayoutCandidate {
    pub layout: String,
    pub panels: usize,
    pub types: usize,
    pub refused: Option<String>,
}

/// The initial triangulation of the design at `options.layout`.
///
/// # Errors
/// [`PipelineError`] from the tessellation, a layout that does not apply to the design, or
/// `symmetric` asked of a design without a mirror symmetry.
/// The layout is checked whole and sound ([`soundness`]): a layout asked for by name that is
/// not is an error ([`PipelineError::Unsound`]); `auto` refuses it and keeps the best of the others.
pub fn tessellate(design: &Design, options: &PanelizeOptions) -> Result<Tessellation, PipelineError> {
    if let Some(surface) = design.nurbs() {
        check_sides(surface, options)?;
    }
    check_scale(design, options)?;
    let t = match options.layout() {
        Layout::Auto => return auto(design, options),
        Layout::Symmetric => {
            let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
            symmetric(design, options, found)?
        }
        Layout::Quarter => {
            let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
            quarter(design, options, found)?
        }
        Layout::Wedge => {
            let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
            wedge(design, options, found)?
        }
        Layout::Kaleidoscope => {
            let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
            kaleidoscope_layout(design, options, found)?
        }
        layout => plain(design, options, layout)?,
    };
    let defects = check(design, &t.mesh, shape_limits(options, &t), None);
    if !defects.is_empty() {
        return Err(PipelineError::of_defects(format!("the {} layout", t.report.method), &defects));
    }
    Ok(t)
}

/// Refuses a patch whose boundary is not a finite number of mm or is a single point, and a
/// patch with a pole (a side of its domain collapsed to a point, as a sphere patch up to 90°
/// latitude has) for the layouts that triangulate the (u, v) domain freely: those squash the
/// panels at the pole to slivers or to nothing. The grid and the lattice close a pole in a fan
/// ([`grid`]).
fn check_sides(surface: &dyn ReferenceSurface, options: &PanelizeOptions) -> Result<(), PipelineError> {
    let layout = options.layout();
    let sides = DomainSides::of(surface);
    if !sides.extent().is_finite() {
        let hi = sides.hi;
        return Err(PipelineError::Options(format!(
            "the surface's extent is not a finite number of mm (its boundary reaches ({:e}, {:e}, {:e})): the \
             control points are too large; scale the design (--units) or fix them",
            hi.x, hi.y, hi.z
        )));
    }
    // (to the rounding of the evaluation: a net of one point evaluates to within a few ulps of it)
    let magnitude = sides.lo.abs().max(sides.hi.abs()).max_element();
    if sides.extent() <= (1e-9 * magnitude).max(1e-3) {
        return Err(PipelineError::Options(format!(
            "the surface's boundary is a single point ({:.1}, {:.1}, {:.1}) mm: nothing to panel",
            sides.lo.x, sides.lo.y, sides.lo.z
        )));
    }
    // the area by the Jacobian at the centres of a 32 × 32 grid of cells: a net on a line (or one
    // folded onto a line) has none, and every panel on it would have none
    let d = surface.domain();
    let cells = 32;
    let cell = d.size() / cells as f64;
    let centre = |i: usize, j: usize| d.min + cell * DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
    let frames: Vec<(DVec3, DVec3)> = (0..cells * cells)
        .map(|k| {
            let (_, du, dv) = surface.jacobian(centre(k % cells, k / cells));
            (du, dv)
        })
        .collect();
    let normals: Vec<DVec3> = frames.iter().map(|(du, dv)| du.cross(*dv)).collect();
    let area: f64 = normals.iter().map(|n| n.length()).sum::<f64>() * cell.x * cell.y;
    if area.is_nan() || area <= 1e-9 * sides.extent() * sides.extent() {
        return Err(PipelineError::Options(format!(
            "the surface has no area (about {area:.3e} mm² over a boundary {:.1} mm across): its control points lie \
             on a curve, or fold onto one; nothing to panel",
            sides.extent()
        )));
    }
    // a quarter of the domain or more collapsed to points or lines (where control points repeat)
    // has no surface to lay panels on; a pole collapses one side only, a row of cells
    let largest = normals.iter().map(|n| n.length()).fold(0.0, f64::max);
    let collapsed = normals.iter().filter(|n| n.length() <= 1e-9 * largest).count();
    if 4 * collapsed >= normals.len() {
        return Err(PipelineError::Options(format!(
            "{}% of the surface's domain collapses to points or lines (its control points repeat there), so it has \
             no surface to panel; check the control net",
            100 * collapsed / normals.len()
        )));
    }
    check_fold(&normals, cells, &|i, j| (centre(i, j), surface.point(centre(i, j))))?;
    check_stops(surface, &frames, cells, &centre)?;
    // a patch narrower than panels of the edge length can be without a corner under the shape
    // limit (across a strip narrower than `edge × tan(min_angle)`): its width taken as its area
    // over its length, which also sees a needle lying across the parameter directions (fuzz
    // findings: a net of a few mm by hundreds of km, a bilinear patch folded into a 57 mm sliver;
    // their slivers turned over, exit 1)
    if let Density::EdgeLength { mm } = options.grid.density {
        let width = area / sides.extent();
        let tan = options.min_angle_deg.to_radians().tan();
        if width < mm * tan {
            return Err(PipelineError::Options(format!(
                "the surface is about {} mm wide (its area over its length) and panels of {mm} mm would have corners \
                 under the {}° limit (--min-angle): give an --edge-length of at most {} mm",
                short(width),
                options.min_angle_deg,
                short(width / tan.max(1e-12))
            )));
        }
    }
    let Some(k) = sides.collapsed.iter().position(Option::is_some) else {
        return Ok(());
    };
    let p = sides.collapsed[k].expect("a collapsed side has its point");
    let pole = format!(
        "the surface's edge {} collapses to a point (a pole) at ({:.1}, {:.1}, {:.1}) mm",
        SIDE_NAMES[k], p.x, p.y, p.z
    );
    if sides.has_pole(true) && sides.has_pole(false) {
        let names = pole_names(&sides);
        return Err(PipelineError::Options(format!(
            "{pole}, and the edges {} collapse: poles on sides of constant u and of constant v cannot both be \
             closed by a grid of rows; split the patch between them",
            names.join(", ")
        )));
    }
    if matches!(
        layout,
        Layout::Delaunay
            | Layout::Chebyshev
            | Layout::Sides
            | Layout::Symmetric
            | Layout::Quarter
            | Layout::Wedge
            | Layout::Kaleidoscope
    ) {
        return Err(PipelineError::Options(format!(
            "{pole}: --layout {} triangulates the (u, v) domain, which squashes the panels at a pole; --layout \
             grid or lattice closes it in a fan of panels (--layout auto tries both)",
            layout.name()
        )));
    }
    Ok(())
}

/// Refuses a surface that folds over itself: between neighbouring samples of a fine grid its
/// normal turns by more than 120°, which no smooth surface does (a sphere's turns by 6°). Such a
/// patch doubles back on a crease where its Jacobian vanishes (a control point far out of line
/// with its neighbours), and every panel on one side of the crease would face the other way.
///
/// The crease may run exactly through a row or a diagonal of samples (a bilinear patch with two
/// opposite corners at one point creases along u + v = 1), where the normals are rounding noise:
/// such samples are skipped, and samples are compared with their neighbours along the rows,
/// columns and both diagonals, one and two steps away, so a crease is straddled whichever way it
/// runs.
fn check_fold(
    normals: &[DVec3],
    cells: usize,
    at: &dyn Fn(usize, usize) -> (DVec2, DVec3),
) -> Result<(), PipelineError> {
    let largest = normals.iter().map(|n| n.length()).fold(0.0, f64::max);
    let unit = |i: usize, j: usize| {
        let n = normals[j * cells + i];
        (n.length() > 1e-6 * largest).then(|| n.normalize())
    };
    const STEPS: [(isize, isize); 8] = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 0), (0, 2), (2, 2), (2, -2)];
    for j in 0..cells {
        for i in 0..cells {
            let Some(a) = unit(i, j) else { continue };
            for (di, dj) in STEPS {
                let (Some(m), Some(n)) = (i.checked_add_signed(di), j.checked_add_signed(dj)) else { continue };
                if m >= cells || n >= cells {
                    continue;
                }
                let Some(b) = unit(m, n) else { continue };
                let turn = a.dot(b).clamp(-1.0, 1.0).acos().to_degrees();
                if turn > 120.0 {
                    let (uv, p) = at(i, j);
                    return Err(PipelineError::Options(format!(
                        "the surface folds over itself near (u, v) = ({:.4}, {:.4}), at ({:.1}, {:.1}, {:.1}) mm: \
                         its normal turns by {turn:.0}° between neighbouring samples, so panels on one side of the \
                         fold would face the other way; check the control points there (one far out of line with \
                         its neighbours, or two corners of the net at one point, makes such a crease)",
                        uv.x, uv.y, p.x, p.y, p.z
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Refuses a surface whose parametrisation stops along a line inside its domain: ∂S/∂u vanishes
/// all along a line of constant u (or ∂S/∂v along one of constant v), as where control points
/// repeat (a cubic through P0, P1, P0, P1 moves at a speed (1 − 2u)² and stands still at
/// u = ½). The surface may be whole there, but the (u, v) domain squashes to nothing across the
/// line, and the panels laid in it turn over (found by `nurbs_structured`). A line counts as
/// stopped when the speed along it stays under a hundredth of the median speed; the domain's own
/// sides are left to the pole checks. `frames`: ∂S/∂u and ∂S/∂v at the centres of `cells` ×
/// `cells` cells, row by row.
fn check_stops(
    surface: &dyn ReferenceSurface,
    frames: &[(DVec3, DVec3)],
    cells: usize,
    centre: &dyn Fn(usize, usize) -> DVec2,
) -> Result<(), PipelineError> {
    let speeds: Vec<(f64, f64)> = frames.iter().map(|(du, dv)| (du.length(), dv.length())).collect();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (mu, mv) = (median(speeds.iter().map(|s| s.0).collect()), median(speeds.iter().map(|s| s.1).collect()));
    for axis in 0..2 {
        // the top speed along each interior line of constant u (axis 0) or v (axis 1)
        let top = |line: usize| {
            (0..cells)
                .map(|k| if axis == 0 { speeds[k * cells + line].0 } else { speeds[line * cells + k].1 })
                .fold(0.0, f64::max)
        };
        let Some(slowest) = (1..cells - 1).min_by(|a, b| top(*a).total_cmp(&top(*b))) else { continue };
        // a stop between the samples (a speed like (1 − 2u)² is small only near u = ½): the
        // slowest line's neighbourhood is searched for the slowest line of all, each line's speed
        // taken at `cells` points along it
        let along = |t: f64| -> f64 {
            (0..cells)
                .map(|k| {
                    let c = centre(k, k);
                    let uv = if axis == 0 { DVec2::new(t, c.y) } else { DVec2::new(c.x, t) };
                    let (_, du, dv) = surface.jacobian(uv);
                    if axis == 0 {
                        du.length()
                    } else {
                        dv.length()
                    }
                })
                .fold(0.0, f64::max)
        };
        let at_line = |line: usize| if axis == 0 { centre(line, 0).x } else { centre(0, line).y };
        let at = crate::geometry::symmetry::golden_section(
            &along,
            at_line(slowest - 1),
            at_line(slowest + 1),
            0.0,
            STOP_SEARCH_STEPS,
        );
        let (found, median, name) = (along(at).min(top(slowest)), [mu, mv][axis], ["u", "v"][axis]);
        if found < 1e-2 * median {
            return Err(PipelineError::Options(format!(
                "the surface's parametrisation stops along the line {name} = {at:.4} inside its domain (∂S/∂{name} is \
                 under a hundredth of its usual size all along it, where control points repeat), so the panels across \
                 it would be squashed flat or turned over; remove the repeated control points or split the surface \
                 there"
            )));
        }
    }
    Ok(())
}

/// Golden-section steps of the search for a stopped line between two sample lines.
const STOP_SEARCH_STEPS: usize = 40;

/// Refuses an edge length longer than half the design's largest dimension: then the design is
/// a handful of panels, which most often means a file in metres, centimetres or inches read as
/// mm (a 36 m roof in metres is 36 mm across).
fn check_scale(design: &Design, options: &PanelizeOptions) -> Result<(), PipelineError> {
    let Density::EdgeLength { mm } = options.grid.density else { return Ok(()) };
    if options.keep_topology && matches!(design, Design::Mesh { .. }) {
        return Ok(());
    }
    let size = design.extent_mm();
    let largest = size.max_element();
    if largest.is_finite() && largest < 2.0 * mm {
        return Err(PipelineError::Options(format!(
            "the design is {} × {} × {} mm (its bounding box), less than two panels of {mm} mm across: is the file \
             in other units than {}? Give --units (m, cm, in, ft), or a shorter --edge-length",
            short(size.x),
            short(size.y),
            short(size.z),
            options.units.symbol()
        )));
    }
    Ok(())
}

/// A length in mm to three significant figures.
fn short(mm: f64) -> String {
    if mm == 0.0 {
        return "0".into();
    }
    let digits = (2 - mm.abs().log10().floor() as i32).max(0) as usize;
    format!("{mm:.digits$}")
}

/// Whether a NURBS design has a pole (see [`check_sides`]).
fn has_pole(design: &Design) -> bool {
    design.nurbs().is_some_and(|s| !poles(s).is_empty())
}

/// The names of the sides of `surface`'s domain that collapse to a point.
fn poles(surface: &dyn ReferenceSurface) -> Vec<String> {
    pole_names(&DomainSides::of(surface))
}

/// The names of the collapsed sides of `sides`.
fn pole_names(sides: &DomainSides) -> Vec<String> {
    (0..4).filter(|&k| sides.collapsed[k].is_some()).map(|k| SIDE_NAMES[k].to_string()).collect()
}

/// The panel shape limits of `options` for a tessellation: none for a designer's own triangles
/// (`source`), else the smallest corner and the longest edge (a multiple of the target edge
/// length, or of the layout's mean edge with `--grid`).
pub fn shape_limits(options: &PanelizeOptions, t: &Tessellation) -> ShapeLimits {
    if t.report.method == "source" {
        return ShapeLimits::NONE;
    }
    let target = match options.grid.density {
        Density::EdgeLength { mm } => mm,
        Density::Grid { .. } => {
            let lengths = t.mesh.topology().edge_lengths(&t.mesh);
            lengths.iter().sum::<f64>() / lengths.len().max(1) as f64
        }
    };
    ShapeLimits { min_angle_deg: options.min_angle_deg, max_edge_mm: options.max_edge_factor * target }
}

/// A layout without symmetry.
fn plain(design: &Design, options: &PanelizeOptions, layout: Layout) -> Result<Tessellation, PipelineError> {
    let (mesh, report) = match design {
        _ if layout == Layout::Chebyshev => {
            let mm = retriangulation_edge(options, "chebyshev")?;
            let (surface, region) = design_region(design)?;
            let (mesh, r, _) = chebyshev(surface, &region, &DelaunayOptions { edge_length_mm: mm, ..Default::default() })?;
            let report = TessellationReport { delaunay: Some(r), ..TessellationReport::new("chebyshev", &mesh) };
            (mesh, report)
        }
        _ if layout == Layout::Sides => {
            let mm = retriangulation_edge(options, "sides")?;
            if design.cut().is_some() {
                return Err(PipelineError::Options(
                    "--layout sides does not apply to a mesh cut open along a seam (--cut auto): its two nets would \
                     step the seam's two sides from different corners, which would then not weld; use delaunay, \
                     chebyshev or auto"
                        .into(),
                ));
            }
            let (surface, region) = design_region(design)?;
            let (mesh, r, _) = sides(surface, &region, &DelaunayOptions { edge_length_mm: mm, ..Default::default() })
                .map_err(|e| match e {
                    crate::tessellation::DelaunayError::Sides(why) => PipelineError::Options(format!("--layout sides: {why}")),
                    e => e.into(),
                })?;
            let report = TessellationReport { delaunay: Some(r), ..TessellationReport::new("sides", &mesh) };
            (mesh, report)
        }
        Design::Nurbs { .. } if layout == Layout::Delaunay => {
            let surface = design.nurbs().expect("a NURBS design has a NURBS surface");
            let region = domain_region(surface)?;
            delaunay_tessellation(surface, &region, options, "--layout delaunay takes --edge-length MM, not --grid")?
        }
        Design::Nurbs { .. } => {
            let surface = design.nurbs().expect("a NURBS design has a NURBS surface");
            let (quads_u, quads_v) = quad_counts(surface, options.grid.density)?;
            let spacing = if layout == Layout::Lattice { Spacing::ArcLength } else { Spacing::Parameter };
            let mesh = grid(surface, &GridOptions { spacing, ..options.grid })?;
            let report = TessellationReport {
                method: if spacing == Spacing::ArcLength { "lattice" } else { "grid" }.into(),
                quads_u: Some(quads_u),
                quads_v: Some(quads_v),
                pattern: Some(format!("{:?}", options.grid.pattern).to_lowercase()),
                poles: poles(surface),
                ..TessellationReport::new("", &mesh)
            };
            (mesh, report)
        }
        Design::Trimmed { .. } | Design::Mesh { .. } if layout == Layout::Lattice => {
            return Err(PipelineError::Options(
                "--layout lattice applies to untrimmed NURBS surfaces; trimmed faces and meshes take the Delaunay \
                 or the symmetric layout"
                    .into(),
            ))
        }
        Design::Trimmed { surface, .. } => delaunay_tessellation(
            surface.as_ref(),
            &surface.region,
            options,
            "--grid applies to untrimmed NURBS surfaces: a trimmed face is triangulated at --edge-length MM",
        )?,
        Design::Mesh { surface, .. } if options.keep_topology => {
            let mesh = surface.source_with_uvs();
            let report = TessellationReport::new("source", &mesh);
            (mesh, report)
        }
        Design::Mesh { surface, .. } => delaunay_tessellation(
            surface.as_ref(),
            surface.region().expect("a mesh surface has a region"),
            options,
            "--grid applies to NURBS surfaces: a mesh is retriangulated at --edge-length MM (or kept with --keep-topology)",
        )?,
    };
    Ok(Tessellation { mesh, report, fold: None })
}

/// The edge length of a layout that retriangulates the design (`symmetric`, `chebyshev`): it
/// needs `--edge-length` and cannot keep a mesh's own triangles.
fn retriangulation_edge(options: &PanelizeOptions, layout: &str) -> Result<f64, PipelineError> {
    if options.keep_topology {
        return Err(PipelineError::Options(format!(
            "--layout {layout} retriangulates the design; it cannot keep the mesh's own triangles (--keep-topology)"
        )));
    }
    match options.grid.density {
        Density::EdgeLength { mm } => Ok(mm),
        Density::Grid { .. } => {
            Err(PipelineError::Options(format!("--layout {layout} takes --edge-length MM, not --grid")))
        }
    }
}

/// The defects of `mesh` as a layout of `design` (see [`soundness`]). On a design cut open,
/// a layout too coarse for the seam has whatever is wrong with it put down to the edge length
/// ([`Defect::CoarseSeam`] first, in place of the defects that are not panel shapes).
pub fn check(design: &Design, mesh: &Mesh, limits: ShapeLimits, start: Option<&Mesh>) -> Vec<Defect> {
    let mut defects = match design_region(design) {
        Ok((surface, region)) => soundness::check_on_surface(mesh, surface, &region, limits, start),
        Err(_) => Vec::new(),
    };
    if !defects.is_empty() {
        if let Some(coarse) = design.cut().and_then(|cut| soundness::coarse_seam(mesh, cut.shortest_strand_mm)) {
            defects.retain(Defect::is_shape);
            defects.insert(0, coarse);
        }
    }
    defects
}

/// The rectangle of a patch's domain as a region.
fn domain_region(surface: &dyn ReferenceSurface) -> Result<UvRegion, PipelineError> {
    let d = surface.domain();
    let rect = vec![d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)];
    UvRegion::new(vec![rect]).map_err(|e| PipelineError::Options(e.to_string()))
}

/// The region a design is triangulated over, and its surface.
fn design_region(design: &Design) -> Result<(&dyn ReferenceSurface, UvRegion), PipelineError> {
    Ok(match design {
        Design::Nurbs { .. } => {
            let surface = design.nurbs().expect("a NURBS design has a NURBS surface");
            (surface, domain_region(surface)?)
        }
        Design::Trimmed { surface, .. } => (surface.as_ref(), surface.region.clone()),
        Design::Mesh { surface, .. } => {
            (surface.as_ref(), surface.region().expect("a mesh surface has a region").clone())
        }
    })
}

/// What a mirrored layout (`symmetric`, `quarter`) is built from: its edge length, the design's
/// surface and region, and the deviation budget its exact twins must leave room in.
struct Mirrored<'a> {
    mm: f64,
    surface: &'a dyn ReferenceSurface,
    region: UvRegion,
    budget: f64,
}

impl<'a> Mirrored<'a> {
    /// # Errors
    /// [`PipelineError::Options`] when the layout does not apply (a design cut open, the
    /// designer's own triangles kept, no edge length).
    fn of(design: &'a Design, options: &PanelizeOptions, layout: &str) -> Result<Self, PipelineError> {
        let mm = retriangulation_edge(options, layout)?;
        if design.cut().is_some() {
            return Err(PipelineError::Options(format!(
                "--layout {layout} does not apply to a mesh cut open along a seam (--cut auto): the seam is not \
                 mirrored in its (u, v) domain; use delaunay, chebyshev or auto"
            )));
        }
        let (surface, region) = design_region(design)?;
        let budget = match options.method {
            Method::Congruence => options.congruence.max_deviation_mm,
            Method::Release => options.release.max_deviation_mm.unwrap_or(options.symmetry_tolerance_mm),
        };
        Ok(Self { mm, surface, region, budget })
    }
}

/// What one fill of a symmetric layout's part made: the whole, or why it does not apply (the
/// fill skipped: its failure is the first fill's to answer for).
enum Filled {
    Made(Box<Tessellation>),
    Skipped,
    Refused(String),
}

/// The sound fill (Delaunay, then a Chebyshev net) of a symmetric layout (`layout`, whose part
/// is a `part`) with the fewer panel types; the first unsound one when none is sound (its
/// defects are reported by the caller); else the first refusal.
fn best_fill(
    design: &Design,
    options: &PanelizeOptions,
    layout: &str,
    part: &str,
    mut make: impl FnMut(HalfFill) -> Result<Filled, PipelineError>,
) -> Result<Tessellation, PipelineError> {
    let mut best: Option<(usize, Tessellation)> = None;
    let mut unsound: Option<Tessellation> = None;
    let mut refusal = None;
    for fill in [HalfFill::Delaunay, HalfFill::Chebyshev, HalfFill::Sides] {
        let t = match make(fill)? {
            Filled::Made(t) => *t,
            Filled::Skipped => continue,
            Filled::Refused(why) => {
                refusal = refusal.or(Some(why));
                continue;
            }
        };
        if !check(design, &t.mesh, shape_limits(options, &t), None).is_empty() {
            unsound = unsound.or(Some(t));
            continue;
        }
        let types = type_count(&t.mesh, options.tolerance_mm, options.handedness)?;
        if best.as_ref().is_none_or(|(b, _)| types < *b) {
            best = Some((types, t));
        }
    }
    match (best, unsound, refusal) {
        (Some((_, t)), _, _) | (None, Some(t), _) => Ok(t),
        (None, None, Some(why)) => Err(PipelineError::Options(format!("--layout {layout}: {why}"))),
        (None, None, None) => Err(PipelineError::Options(format!("--layout {layout}: no {part} could be laid out"))),
    }
}

/// A part's triangulation, or the fill skipped (a Chebyshev fill's failure is the Delaunay
/// fill's to answer for).
fn filled<T>(
    fill: HalfFill,
    made: Result<T, crate::tessellation::DelaunayError>,
) -> Result<Option<T>, crate::tessellation::DelaunayError> {
    match made {
        Ok(t) => Ok(Some(t)),
        Err(_) if fill != HalfFill::Delaunay => Ok(None),
        Err(e) => Err(e),
    }
}

/// The symmetry report of a symmetric layout's tessellation.
fn symmetry_report(
    found: &SymmetryReport,
    used: Symmetry,
    second: Option<Symmetry>,
    fill: HalfFill,
    eased_nodes: usize,
) -> SymmetryLayoutReport {
    SymmetryLayoutReport { found: found.clone(), used: Some(used), second, half: Some(fill.name().into()), eased_nodes }
}

/// One half of the domain, on one side of the best mirror plane, triangulated and mirrored.
fn symmetric(design: &Design, options: &PanelizeOptions, found: SymmetryReport) -> Result<Tessellation, PipelineError> {
    let Mirrored { mm, surface, region, budget } = Mirrored::of(design, options, "symmetric")?;
    let tol = options.symmetry_tolerance_mm;
    // the best mirror the (u, v) parametrisation carries
    let chosen = found.mirrors.iter().find_map(|m| uv_mirror(surface, m, tol).map(|uv| (*m, uv)));
    let Some((mirror, uv)) = chosen else {
        let why = if found.mirrors.is_empty() {
            format!("the design has no mirror symmetry within {tol} mm (--symmetry-tolerance)")
        } else {
            "the design is mirror-symmetric but its (u, v) parametrisation is not, so the halves cannot be laid out \
             in it"
                .into()
        };
        return Err(PipelineError::Options(format!("--layout symmetric: {why}")));
    };
    let o = DelaunayOptions { edge_length_mm: mm, ..Default::default() };
    let seen = HalfSurface::new(surface, mirror, uv);
    // the half filled by constrained Delaunay, and by a Chebyshev net seeded on the mirror line
    // and along it (so the net is itself symmetric where the design is)
    best_fill(design, options, "symmetric", "half", |fill| {
        let half = match fill {
            HalfFill::Delaunay => delaunay_half(surface, &region, &o, &uv),
            HalfFill::Chebyshev => {
                let Some((seed, along)) = line_seed(&region, &uv) else { return Ok(Filled::Skipped) };
                let (uvs, edges) = chebyshev_net_from(surface, &region, mm, seed, Some(along));
                delaunay_half_with_net(surface, &region, &o, &uv, &uvs, &edges, &[])
            }
            HalfFill::Sides => {
                let Ok(nets) = half_side_nets(surface, &region, mm, &uv.line()) else { return Ok(Filled::Skipped) };
                delaunay_half_with_net(surface, &nets.region, &o, &uv, &nets.uvs, &nets.edges, &nets.pinned)
            }
        };
        let Some((mut half, r, on_line)) = filled(fill, half)? else { return Ok(Filled::Skipped) };
        let eased = ease_twins(&seen, &mut half, &on_line, budget);
        let mirrored = mirror_half(&half, &on_line, surface, &uv, &mirror);
        if let Err(why) = exact_twins_fit(&seen, &mirrored.mesh, mirrored.half_vertices, budget) {
            return Ok(Filled::Refused(why));
        }
        let report = TessellationReport {
            delaunay: Some(r),
            symmetry: Some(symmetry_report(&found, mirror, None, fill, eased)),
            ..TessellationReport::new("symmetric", &mirrored.mesh)
        };
        let fold = MeshMirror {
            symmetry: mirror,
            uv,
            twin: mirrored.twin,
            half_vertices: mirrored.half_vertices,
            on_line,
            second: None,
        };
        Ok(Filled::Made(Box::new(Tessellation { mesh: mirrored.mesh, report, fold: Some(MeshFold::Mirror(fold)) })))
    })
}

/// One quarter of the domain, between two mirror planes at right angles, triangulated and
/// mirrored across both: every panel has three congruent twins (two of them mirror images).
fn quarter(design: &Design, options: &PanelizeOptions, found: SymmetryReport) -> Result<Tessellation, PipelineError> {
    let Mirrored { mm, surface, region, budget } = Mirrored::of(design, options, "quarter")?;
    let tol = options.symmetry_tolerance_mm;
    let Some([(m0, uv0), (m1, uv1)]) = mirrors_at_right_angles(surface, &region, &found, tol) else {
        let planes = found.mirrors.iter().filter(|m| matches!(m, Symmetry::Mirror { .. })).count();
        let why = match planes {
            0 => format!("the design has no mirror symmetry within {tol} mm (--symmetry-tolerance)"),
            1 => format!(
                "the design has one mirror plane within {tol} mm (--symmetry-tolerance), not two at right angles; \
                 --layout symmetric lays out a half"
            ),
            n => format!(
                "the design has {n} mirror planes within {tol} mm (--symmetry-tolerance) but no two at right angles \
                 that its (u, v) parametrisation carries; --layout symmetric lays out a half"
            ),
        };
        return Err(PipelineError::Options(format!("--layout quarter: {why}")));
    };
    let o = DelaunayOptions { edge_length_mm: mm, ..Default::default() };
    let seen = HalfSurface::mirrored(surface, &[(m0, uv0), (m1, uv1)]);
    // the quarter filled by constrained Delaunay, and by a Chebyshev net seeded where the lines
    // cross (or on the first line) and along the first
    best_fill(design, options, "quarter", "quarter", |fill| {
        let part = match fill {
            HalfFill::Delaunay => delaunay_quarter(surface, &region, &o, &[uv0, uv1]),
            HalfFill::Chebyshev => {
                let along = uv0.line_normal.perp();
                let seed = uv0
                    .crossing(&uv1)
                    .filter(|x| region.contains(*x))
                    .or_else(|| line_seed(&region, &uv0).map(|(seed, _)| seed));
                let Some(seed) = seed else { return Ok(Filled::Skipped) };
                let (uvs, edges) = chebyshev_net_from(surface, &region, mm, seed, Some(along));
                delaunay_quarter_with_net(surface, &region, &o, &[uv0, uv1], &uvs, &edges)
            }
            HalfFill::Sides => return Ok(Filled::Skipped),
        };
        let Some((mut part, r, on)) = filled(fill, part)? else { return Ok(Filled::Skipped) };
        let eased = ease_twins(&seen, &mut part, &on_a_line(&on), budget);
        let q = mirror_quarter(&part, &on, surface, &[uv0, uv1], &[m0, m1]);
        if let Err(why) = exact_twins_fit(&seen, &q.whole.mesh, q.half.half_vertices, budget) {
            return Ok(Filled::Refused(why));
        }
        let report = TessellationReport {
            delaunay: Some(r),
            symmetry: Some(symmetry_report(&found, m0, Some(m1), fill, eased)),
            ..TessellationReport::new("quarter", &q.whole.mesh)
        };
        let fold = MeshMirror {
            symmetry: m0,
            uv: uv0,
            twin: q.whole.twin,
            half_vertices: q.whole.half_vertices,
            on_line: q.on_line,
            second: Some(SecondMirror {
                symmetry: m1,
                uv: uv1,
                twin: q.half.twin,
                quarter_vertices: q.half.half_vertices,
            }),
        };
        Ok(Filled::Made(Box::new(Tessellation { mesh: q.whole.mesh, report, fold: Some(MeshFold::Mirror(fold)) })))
    })
}

/// One wedge of the domain, a sector of 2π / k about the axis of the design's rotation of order
/// k, triangulated and turned k times: every panel has k − 1 congruent twins, all of its hand.
fn wedge(design: &Design, options: &PanelizeOptions, found: SymmetryReport) -> Result<Tessellation, PipelineError> {
    let Mirrored { mm, surface, region, budget } = Mirrored::of(design, options, "wedge")?;
    let tol = options.symmetry_tolerance_mm;
    let refuse = |why: String| PipelineError::Options(format!("--layout wedge: {why}"));
    if found.rotations.is_empty() {
        return Err(refuse(format!("the design has no rotational symmetry within {tol} mm (--symmetry-tolerance)")));
    }
    // the rotation of highest order the (u, v) parametrisation carries about a point of its
    // domain (a half turn about an axis in the surface's plane turns it over: (u, v) mirrors)
    let carried = found.rotations.iter().find_map(|r| symmetry::uv_rotation(surface, r, tol).map(|uv| (*r, uv)));
    let Some((rotation, uv)) = carried else {
        let orders: Vec<String> = found
            .rotations
            .iter()
            .filter_map(|r| match r {
                Symmetry::Rotation { order, .. } => Some(format!("{order}-fold")),
                Symmetry::Mirror { .. } => None,
            })
            .collect();
        return Err(refuse(format!(
            "the design has rotational symmetry ({}) but its (u, v) parametrisation does not carry it about a point of \
             its domain, so the wedges cannot be laid out in it",
            orders.join(", ")
        )));
    };
    let o = DelaunayOptions { edge_length_mm: mm, ..Default::default() };
    let seen = HalfSurface::turned(surface, rotation, &uv);
    // the wedge filled by constrained Delaunay, and by a Chebyshev net seeded on the axis and
    // along the first side
    best_fill(design, options, "wedge", "wedge", |fill| {
        let part = match fill {
            HalfFill::Delaunay => delaunay_wedge(surface, &region, &o, &uv),
            HalfFill::Chebyshev => {
                if !region.contains(uv.centre) {
                    return Ok(Filled::Skipped);
                }
                let (uvs, edges) = chebyshev_net_from(surface, &region, mm, uv.centre, Some(DVec2::X));
                delaunay_wedge_with_net(surface, &region, &o, &uv, &uvs, &edges)
            }
            HalfFill::Sides => return Ok(Filled::Skipped),
        };
        let (mut part, r, sides) = match filled(fill, part) {
            Ok(Some(p)) => p,
            Ok(None) => return Ok(Filled::Skipped),
            Err(crate::tessellation::DelaunayError::Wedge(why)) => return Ok(Filled::Refused(why)),
            Err(e) => return Err(e.into()),
        };
        let eased = ease_twins(&seen, &mut part, &on_a_line(&sides), budget);
        let turned = rotate_wedge(&part, &sides, surface, &uv, &rotation).and_then(|w| {
            exact_twins_fit(&seen, &w.mesh, part.vertex_count(), budget)?;
            Ok(w)
        });
        let WedgedMesh { mesh, index, sides } = match turned {
            Ok(w) => w,
            Err(why) => return Ok(Filled::Refused(why)),
        };
        let report = TessellationReport {
            delaunay: Some(r),
            symmetry: Some(symmetry_report(&found, rotation, None, fill, eased)),
            ..TessellationReport::new("wedge", &mesh)
        };
        let on_line = on_a_line(&sides);
        let fold = MeshWedge { symmetry: rotation, uv, index, sides, on_line };
        Ok(Filled::Made(Box::new(Tessellation { mesh, report, fold: Some(MeshFold::Wedge(fold)) })))
    })
}

/// One sector of the domain between two mirror planes at an angle of π / k (k = 3 to 12; the
/// quarter is k = 2), triangulated, mirrored across the second into a wedge and turned k times:
/// every panel has 2k − 1 congruent twins.
fn kaleidoscope_layout(
    design: &Design,
    options: &PanelizeOptions,
    found: SymmetryReport,
) -> Result<Tessellation, PipelineError> {
    let Mirrored { mm, surface, region, budget } = Mirrored::of(design, options, "kaleidoscope")?;
    let tol = options.symmetry_tolerance_mm;
    let Some((mirrors, rotation, uv)) = mirrors_at_angle(surface, &found, tol) else {
        let planes = found.mirrors.len();
        return Err(PipelineError::Options(format!(
            "--layout kaleidoscope: the design has {planes} mirror plane(s) within {tol} mm (--symmetry-tolerance) but \
             no two at an angle of 180°/k (k = 3 to 12) whose (u, v) maps its parametrisation carries and whose lines \
             cross in its domain; --layout quarter takes two at right angles, wedge a rotation"
        )));
    };
    // the sector: both lines' normals into it, the angle between them obtuse
    let l0 = mirrors[0].1.line();
    let mut l1 = mirrors[1].1.line();
    if l0.normal.dot(l1.normal) > 0.0 {
        l1.normal = -l1.normal;
    }
    let o = DelaunayOptions { edge_length_mm: mm, ..Default::default() };
    let seen = HalfSurface { surface, images: kaleidoscope_images(&mirrors, &rotation, &uv) };
    // the sector filled by constrained Delaunay, and by a Chebyshev net seeded where the lines
    // cross and along the first
    best_fill(design, options, "kaleidoscope", "sector", |fill| {
        let part = match fill {
            HalfFill::Delaunay => delaunay_between(surface, &region, &o, &[l0, l1], None),
            HalfFill::Chebyshev => {
                if !region.contains(uv.centre) {
                    return Ok(Filled::Skipped);
                }
                let (uvs, edges) = chebyshev_net_from(surface, &region, mm, uv.centre, Some(l0.normal.perp()));
                delaunay_between(surface, &region, &o, &[l0, l1], Some((&uvs, &edges)))
            }
            HalfFill::Sides => return Ok(Filled::Skipped),
        };
        let Some((mut part, r, on)) = filled(fill, part)? else { return Ok(Filled::Skipped) };
        let eased = ease_twins(&seen, &mut part, &on_a_line(&on), budget);
        let k = kaleidoscope(&part, &on, surface, &mirrors, &rotation, &uv);
        if let Err(why) = exact_twins_fit(&seen, &k.mesh, k.sector_vertices, budget) {
            return Ok(Filled::Refused(why));
        }
        let report = TessellationReport {
            delaunay: Some(r),
            symmetry: Some(symmetry_report(&found, mirrors[0].0, Some(mirrors[1].0), fill, eased)),
            ..TessellationReport::new("kaleidoscope", &k.mesh)
        };
        let fold = MeshKaleidoscope {
            mirrors,
            rotation,
            uv,
            twin: k.twin,
            sector_vertices: k.sector_vertices,
            index: k.index,
            sides: k.sides,
            on_line: on.iter().map(|b| *b != 0).collect(),
        };
        Ok(Filled::Made(Box::new(Tessellation { mesh: k.mesh, report, fold: Some(MeshFold::Kaleidoscope(fold)) })))
    })
}

/// Two mirrors, each with its map of the (u, v) domain, and the rotation they compose to (the
/// second after the first) with its map.
type Kaleidoscope = ([(Symmetry, UvMirror); 2], Symmetry, UvRotation);

/// Two mirror planes `found` at an angle of π / k (k = 3 to 12, within 0.1°; the largest k
/// kept) whose maps of the (u, v) domain the parametrisation carries and whose lines cross in
/// the domain: the second mirror through the line where the planes meet, the first made exact
/// for the rotation of exactly 2π / k they compose to (second after first), and that rotation
/// with its map of the domain.
fn mirrors_at_angle(surface: &dyn ReferenceSurface, found: &SymmetryReport, tol: f64) -> Option<Kaleidoscope> {
    let planes: Vec<(Symmetry, UvMirror)> =
        found.mirrors.iter().filter_map(|m| uv_mirror(surface, m, tol).map(|uv| (*m, uv))).collect();
    let slack = RIGHT_ANGLE_SLACK_DEG.to_radians();
    let domain = surface.domain();
    let mut best: Option<Kaleidoscope> = None;
    for (i, a) in planes.iter().enumerate() {
        for b in &planes[i + 1..] {
            let (
                Symmetry::Mirror { point: p0, normal: n0, max_error_mm: e0 },
                Symmetry::Mirror { point: p1, normal: n1, max_error_mm: e1 },
            ) = (a.0, b.0)
            else {
                continue;
            };
            let angle = n0.dot(n1).abs().clamp(0.0, 1.0).acos();
            let k = (std::f64::consts::PI / angle).round();
            if !(3.0..=12.0).contains(&k) || (angle - std::f64::consts::PI / k).abs() > slack {
                continue;
            }
            let k = k as u32;
            if best.as_ref().is_some_and(|(_, r, _)| matches!(r, Symmetry::Rotation { order, .. } if *order >= k)) {
                continue;
            }
            let Some(centre) = a.1.crossing(&b.1) else { continue };
            if !(centre.cmpge(domain.min).all() && centre.cmple(domain.max).all()) {
                continue;
            }
            // the axis: the line both planes hold, through its point nearest the second's point
            let d = n0.cross(n1).normalize_or_zero();
            let rows = DMat3::from_cols(n0, n1, d).transpose();
            if d == DVec3::ZERO || rows.determinant().abs() < 1e-12 {
                continue;
            }
            let on_axis = rows.inverse() * DVec3::new(n0.dot(p0), n1.dot(p1), d.dot(p1));
            let second = Symmetry::Mirror { point: on_axis, normal: n1, max_error_mm: e1 };
            let first_found = Symmetry::Mirror { point: on_axis, normal: n0, max_error_mm: e0 };
            // the rotation the two compose to (the second after the first), exactly of order k
            let composed = second.power(1) * first_found.power(1);
            let probe = on_axis + n0.cross(d).normalize_or_zero() * (p1 - on_axis).length().max(1_000.0);
            let off = |r: &Symmetry| r.apply(probe).distance(composed.transform_point3(probe));
            let rotation = [d, -d]
                .into_iter()
                .map(|axis| Symmetry::Rotation { point: on_axis, axis, order: k, max_error_mm: e0.max(e1) })
                .min_by(|r, s| off(r).total_cmp(&off(s)))?;
            // the first mirror exactly the second after the rotation: its normal the direction
            // that map reverses
            let linear = second.power(1).matrix3 * rotation.power(1).matrix3;
            let first_normal = (n0 - linear * n0).normalize_or_zero();
            if first_normal == DVec3::ZERO {
                continue;
            }
            let first = Symmetry::Mirror { point: on_axis, normal: first_normal, max_error_mm: e0 };
            let (u0, u1) = (a.1, b.1);
            let uv = UvRotation { a: u1.a * u0.a, b: u1.a * u0.b + u1.b, centre, order: k };
            best = Some(([(first, u0), (second, u1)], rotation, uv));
        }
    }
    best
}

/// Two mirror planes are at right angles when their normals are within this of it, degrees.
const RIGHT_ANGLE_SLACK_DEG: f64 = 0.1;

/// The first two mirror planes `found` at right angles (normals within 0.1° of it) whose maps
/// of the (u, v) domain the parametrisation carries and which commute there (their images of the
/// region's corners agree to 1e-9 of its size), with those maps.
fn mirrors_at_right_angles(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    found: &SymmetryReport,
    tol: f64,
) -> Option<[(Symmetry, UvMirror); 2]> {
    let planes: Vec<(Symmetry, DVec3, UvMirror)> = found
        .mirrors
        .iter()
        .filter_map(|m| match m {
            Symmetry::Mirror { normal, .. } => uv_mirror(surface, m, tol).map(|uv| (*m, *normal, uv)),
            Symmetry::Rotation { .. } => None,
        })
        .collect();
    let b = region.bounds();
    let size = b.size().max_element();
    let corners = [b.min, DVec2::new(b.max.x, b.min.y), b.max, DVec2::new(b.min.x, b.max.y)];
    for (i, (a, na, ua)) in planes.iter().enumerate() {
        for (b, nb, ub) in &planes[i + 1..] {
            let square = na.dot(*nb).abs() <= RIGHT_ANGLE_SLACK_DEG.to_radians().sin();
            let commute =
                corners.iter().all(|c| ua.apply(ub.apply(*c)).distance(ub.apply(ua.apply(*c))) <= 1e-9 * size);
            if square && commute {
                return Some([(*a, *ua), (*b, *ub)]);
            }
        }
    }
    None
}

/// How the symmetric layout's half is filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HalfFill {
    Delaunay,
    Chebyshev,
    /// Nets from the part's corners along its sides (the symmetric layout's half only).
    Sides,
}

impl HalfFill {
    fn name(self) -> &'static str {
        match self {
            Self::Delaunay => "delaunay",
            Self::Chebyshev => "chebyshev",
            Self::Sides => "sides",
        }
    }
}

/// Moves the part's inner nodes whose exact twins would start more than
/// [`SYMMETRIC_START_SHARE`] of the `budget` off the design to where they would not
/// ([`HalfSurface::ease`]); the nodes on a mirror line or a wedge's side (`on_line`) and on the
/// boundary stay.
fn ease_twins(seen: &HalfSurface<'_>, part: &mut Mesh, on_line: &[bool], budget: f64) -> usize {
    let boundary = part.topology().is_boundary_vertex;
    let fixed: Vec<bool> = on_line.iter().zip(&boundary).map(|(l, b)| *l || *b).collect();
    seen.ease(part, &fixed, SYMMETRIC_START_SHARE * budget)
}

/// Whether each vertex of a part lies on any of its lines (bit flags per vertex).
fn on_a_line(bits: &[u8]) -> Vec<bool> {
    bits.iter().map(|b| *b != 0).collect()
}

/// Refuses exact twins that would start more than [`SYMMETRIC_START_SHARE`] of the `budget` off
/// the design: a design symmetric only within the tolerance (a mesh whose faces do not mirror
/// onto its faces) has exact twins off it by up to half its asymmetry, and the moving stage must
/// have room within the budget left. `seen`: the design as the part sees it; the part is the
/// first `part` vertices of the whole `mesh`.
fn exact_twins_fit(seen: &HalfSurface<'_>, mesh: &Mesh, part: usize, budget: f64) -> Result<(), String> {
    let (worst, at) = (0..part)
        .into_par_iter()
        .map(|v| (seen.closest_point(mesh.positions[v], None).distance, v))
        .reduce(|| (0.0, 0), |a, b| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a });
    if worst <= SYMMETRIC_START_SHARE * budget {
        return Ok(());
    }
    let p = mesh.positions[at];
    Err(format!(
        "the design is not symmetric enough for exact twins within the {budget} mm budget: near ({:.0}, {:.0}, \
         {:.0}) mm a node and its twins cannot all lie within {} mm of it (a twin is off it by about {:.0} mm \
         there, as on a mesh whose faces do not map onto its faces under the symmetry); give a larger \
         --max-deviation, or use auto, sides, delaunay or chebyshev",
        p.x,
        p.y,
        p.z,
        short(SYMMETRIC_START_SHARE * budget),
        2.0 * worst
    ))
}

/// A seed for a net on the mirror line of `uv`: the middle of the longest stretch of the line
/// inside `region`, with the line's direction; `None` when the line misses the region.
fn line_seed(region: &UvRegion, uv: &UvMirror) -> Option<(DVec2, DVec2)> {
    let dir = uv.line_normal.perp();
    let b = region.bounds();
    let corners = [b.min, DVec2::new(b.max.x, b.min.y), b.max, DVec2::new(b.min.x, b.max.y)];
    let ts = corners.map(|c| (c - uv.line_point).dot(dir));
    let (lo, hi) =
        (ts.iter().copied().fold(f64::INFINITY, f64::min), ts.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    const STEPS: usize = 1_024;
    let at = |k: usize| uv.line_point + dir * (lo + (hi - lo) * (k as f64 + 0.5) / STEPS as f64);
    let (mut best, mut run_start): (Option<(usize, usize)>, Option<usize>) = (None, None);
    for k in 0..=STEPS {
        let inside = k < STEPS && region.contains(at(k));
        match (inside, run_start) {
            (true, None) => run_start = Some(k),
            (false, Some(s)) => {
                if best.is_none_or(|(a, e)| k - s > e - a) {
                    best = Some((s, k));
                }
                run_start = None;
            }
            _ => {}
        }
    }
    let (a, e) = best?;
    Some((at((a + e) / 2), dir))
}

/// The share of the deviation budget the symmetric layout's exact twins may start off the design
/// (the rest is the moving stage's).
const SYMMETRIC_START_SHARE: f64 = 0.5;

/// How many times the types of the best layout without symmetry an exactly symmetric layout
/// (`symmetric`, `quarter`, `wedge`, `kaleidoscope`) may start with and still be kept by `auto`:
/// its twins are exact through the solve, which moves only the part (mirror images share a type
/// unless hands are kept apart), so it ends with fewer types than its start suggests (Williams's
/// designer mesh at 20 mm: the half's side nets start with 689 types against the whole's 611 and
/// end with 439 against 458), and a symmetric design then gets a symmetric set of panels.
const SYMMETRIC_PREFERENCE: f64 = 1.25;

/// Every layout that applies to the design, keeping the one whose tessellation has the fewest
/// panel types at the tolerance (the first listed on a tie) among those that are whole and sound,
/// a symmetric layout's counted as a [`SYMMETRIC_PREFERENCE`] share of them.
fn auto(design: &Design, options: &PanelizeOptions) -> Result<Tessellation, PipelineError> {
    if matches!(design, Design::Mesh { .. }) && options.keep_topology {
        return plain(design, options, Layout::Grid);
    }
    let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
    let by_edge_length = matches!(options.grid.density, Density::EdgeLength { .. });
    let mut layouts = Vec::new();
    let pole = has_pole(design);
    if design.nurbs().is_some() {
        layouts.extend([Layout::Lattice, Layout::Grid]);
        if by_edge_length && !pole {
            layouts.extend([Layout::Delaunay, Layout::Chebyshev, Layout::Sides]);
        }
    } else {
        layouts.extend([Layout::Delaunay, Layout::Chebyshev, Layout::Sides]);
    }
    let mut best: Option<(f64, Tessellation)> = None;
    let mut candidates = Vec::new();
    let mut all_shape = true;
    // a layout made, or one that does not apply (its reason, listed as refused)
    let mut consider = |t: Result<Tessellation, String>, name: &str| -> Result<(), PipelineError> {
        let t = match t {
            Ok(t) => t,
            Err(why) => {
                let refused = Some(why.trim_start_matches(&format!("--layout {name}: ")).to_string());
                candidates.push(LayoutCandidate { layout: name.into(), panels: 0, types: 0, refused });
                return Ok(());
            }
        };
        let types = type_count(&t.mesh, options.tolerance_mm, options.handedness)?;
        let defects = check(design, &t.mesh, shape_limits(options, &t), None);
        let refused = (!defects.is_empty()).then(|| soundness::describe(&defects));
        all_shape &= defects.iter().all(Defect::is_shape);
        let panels = t.mesh.faces.len();
        let sound = refused.is_none();
        candidates.push(LayoutCandidate { layout: name.into(), panels, types, refused });
        // an exactly symmetric layout counts its types as a share of them
        let score = if t.fold.is_some() { types as f64 / SYMMETRIC_PREFERENCE } else { types as f64 };
        if sound && best.as_ref().is_none_or(|(b, _)| score < *b) {
            best = Some((score, t));
        }
        Ok(())
    };
    // a symmetry the parametrisation does not carry, a design not symmetric enough for exact
    // twins within the budget, or a boundary the side nets do not fit, is not an error here:
    // auto lists the layout as refused
    let applies = |made: Result<Tessellation, PipelineError>| match made {
        Ok(t) => Ok(Ok(t)),
        Err(PipelineError::Options(why)) => Ok(Err(why)),
        Err(e) => Err(e),
    };
    for layout in layouts {
        let made = plain(design, options, layout);
        consider(if layout == Layout::Sides { applies(made)? } else { Ok(made?) }, layout.name())?;
    }
    if by_edge_length && !pole && !found.mirrors.is_empty() && design.cut().is_none() {
        consider(applies(symmetric(design, options, found.clone()))?, Layout::Symmetric.name())?;
        // two mirrors at right angles: the quarter too
        // (by the planes' normals alone: the quarter fits their (u, v) maps itself, and lists
        // itself refused when the parametrisation does not carry two of them)
        let normals: Vec<DVec3> = found
            .mirrors
            .iter()
            .filter_map(|m| match m {
                Symmetry::Mirror { normal, .. } => Some(*normal),
                Symmetry::Rotation { .. } => None,
            })
            .collect();
        let right_angles = normals
            .iter()
            .enumerate()
            .any(|(i, a)| normals[i + 1..].iter().any(|b| a.dot(*b).abs() <= RIGHT_ANGLE_SLACK_DEG.to_radians().sin()));
        if right_angles {
            consider(applies(quarter(design, options, found.clone()))?, Layout::Quarter.name())?;
        }
    }
    // a rotation: the wedge too (its own reasons listed when it does not apply)
    if by_edge_length && !pole && !found.rotations.is_empty() && design.cut().is_none() {
        consider(applies(wedge(design, options, found.clone()))?, Layout::Wedge.name())?;
        // mirrors through the rotation's axis: the kaleidoscope too (three or more planes)
        if found.mirrors.len() >= 3 {
            consider(applies(kaleidoscope_layout(design, options, found.clone()))?, Layout::Kaleidoscope.name())?;
        }
    }
    let Some((_, mut chosen)) = best else {
        let list: Vec<String> =
            candidates.iter().map(|c| format!("{}: {}", c.layout, c.refused.as_deref().unwrap_or(""))).collect();
        let (stage, defects) = ("every layout auto tried".to_string(), list.join(" | "));
        return Err(if all_shape {
            PipelineError::ShapeLimits { stage, defects }
        } else {
            PipelineError::Unsound { stage, defects }
        });
    };
    chosen.report.candidates = candidates;
    let used = chosen.fold.as_ref().map(MeshFold::symmetry);
    let second = chosen.fold.as_ref().and_then(MeshFold::second);
    let half = chosen.report.symmetry.as_ref().and_then(|s| s.half.clone());
    let eased_nodes = chosen.report.symmetry.as_ref().map_or(0, |s| s.eased_nodes);
    chosen.report.symmetry = Some(SymmetryLayoutReport { found, used, second, half, eased_nodes });
    Ok(chosen)
}

/// The constrained Delaunay triangulation of `region` at the options' edge length; `not_a_grid`
/// is the message when the options ask for a grid instead.
fn delaunay_tessellation(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &PanelizeOptions,
    not_a_grid: &str,
) -> Result<(Mesh, TessellationReport), PipelineError> {
    let Density::EdgeLength { mm } = options.grid.density else {
        return Err(PipelineError::Options(not_a_grid.into()));
    };
    let (mesh, r) = delaunay(surface, region, &DelaunayOptions { edge_length_mm: mm, ..Default::default() })?;
    let report = TessellationReport { delaunay: Some(r), ..TessellationReport::new("delaunay", &mesh) };
    Ok((mesh, report))
}
