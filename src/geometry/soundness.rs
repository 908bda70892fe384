//! Whether a layout is whole and its panels sound, checked after every stage.
//!
//! A layout on its design surface (the tessellation, the relaxed mesh) must cover the design
//! region exactly: one boundary loop on each of the region's loops, no panel turned over in (u, v)
//! or against the surface's normal, and its (u, v) area that of the region, to what the
//! boundary's resampling cuts off (a layout that covers part of the region twice fails it). A stage that moves the
//! nodes in 3D (the congruence method, the release) keeps the faces, so the loops stay; it must
//! not turn a panel over against the surface, and one that holds the nodes within a deviation
//! budget must not change the panels' total area by more than [`AREA_TOLERANCE`] (the paper's
//! unbounded release changes it by about 1% by design: it is reported, not refused). Every panel keeps its smallest corner at or above the limit and its longest
//! edge at or below it — or, in a stage after the layout, no worse than the panel was when the
//! stage began (a designer's own triangles are not refused for their shapes).

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::mesh::Mesh;
use super::region::UvRegion;
use super::surface::ReferenceSurface;

/// A moving stage may change the panels' total area by this fraction of its start's.
pub const AREA_TOLERANCE: f64 = 0.005;

/// A layout's (u, v) area may differ from the region's by what its boundary's resampling cuts off
/// or adds (measured edge by edge) and this fraction of the region's area.
pub const RESAMPLING_SLACK: f64 = 0.001;

/// Panel shape limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeLimits {
    /// Smallest corner angle of a panel, degrees.
    pub min_angle_deg: f64,
    /// Longest edge of a panel, mm.
    pub max_edge_mm: f64,
}

impl ShapeLimits {
    /// No limits (a designer's own triangles at the layout stage).
    pub const NONE: Self = Self { min_angle_deg: 0.0, max_edge_mm: f64::INFINITY };
}

impl Default for ShapeLimits {
    fn default() -> Self {
        Self::NONE
    }
}

/// Smallest corner angle (degrees) and longest edge (mm) of a triangle.
pub fn panel_shape([a, b, c]: [DVec3; 3]) -> (f64, f64) {
    let corner = |p: DVec3, q: DVec3, r: DVec3| (q - p).angle_between(r - p).to_degrees();
    let angle = corner(a, b, c).min(corner(b, c, a)).min(corner(c, a, b));
    let edge = a.distance(b).max(b.distance(c)).max(c.distance(a));
    (if angle.is_nan() { 0.0 } else { angle }, edge)
}

/// One way a layout is not whole or a panel not sound. Panels are named by index and by the
/// centroid of their corners, so that a user can find them.
#[derive(Debug, Clone, PartialEq)]
pub enum Defect {
    /// The layout's boundary loops do not match the region's loops one to one.
    Loops { expected: usize, found: usize, off_boundary: usize },
    /// The panels' (u, v) or 3D area differs from what it must be.
    Area { expected: f64, found: f64, what: &'static str },
    /// A panel turned over in the (u, v) plane.
    TurnedInUv { panel: usize, at: DVec3 },
    /// A panel turned over in the (u, v) plane where the surface turns by more than
    /// [`COARSE_TURN_DEG`] over it (`around`: over a panel sharing a corner with it): too long a
    /// panel for the surface's curvature there.
    CoarseInUv { panel: usize, at: DVec3, turn_deg: f64, around: bool },
    /// A panel whose normal points away from the surface's normal under it.
    TurnedOnSurface { panel: usize, at: DVec3 },
    /// A panel facing away from the surface where the surface turns by more than
    /// [`COARSE_TURN_DEG`] over the panel (`around`: over a panel sharing a corner with it): too
    /// long a panel for the surface's curvature there.
    Coarse { panel: usize, at: DVec3, turn_deg: f64, around: bool },
    /// A panel facing away from the surface that is also a sliver (a corner below the limit):
    /// the sliver is the fault, of a layout too coarse for the surface's metric there.
    TurnedSliver { panel: usize, at: DVec3, angle_deg: f64 },
    /// A panel facing away from the surface whose (u, v) triangle the surface maps so far from
    /// flat (an edge's (u, v) midpoint lands more than [`WARP_FRACTION`] of the panel's longest
    /// edge off the chord's midpoint, as where a crumpled net's parametrisation swirls) that the
    /// panel cannot follow it: too long a panel for the surface there.
    Warped { panel: usize, at: DVec3, fraction: f64 },
    /// A layout of a design cut open (`--cut auto`) that is broken where its panels are too long
    /// for the seam: the seam's shortest strand (between two of its ends or meeting points, mm)
    /// is shorter than [`SEAM_EDGES`] panel edges of the layout's typical length (mm), so the two
    /// sides of the seam cannot be laid out as a strip that welds back into the design's shape.
    CoarseSeam { strand_mm: f64, edge_mm: f64 },
    /// A layout of a design cut open whose seam does not weld, with a panel edge (of `edge_mm`,
    /// its middle `at`) running inside the layout from one side of the seam to the other: the
    /// design is narrower there than the panels are long.
    AcrossSeam { at: DVec3, edge_mm: f64 },
    /// A corner below the limit.
    Sliver { panel: usize, at: DVec3, angle_deg: f64, limit_deg: f64 },
    /// An edge past the limit.
    LongEdge { panel: usize, at: DVec3, length_mm: f64, limit_mm: f64 },
    /// How many more panels than those listed have the defect before this one (`shape`: a
    /// sliver or a long edge).
    More { count: usize, shape: bool },
}

impl Defect {
    /// Whether the defect is a panel outside the shape limits (which a user's limits can ask
    /// too much of), rather than a layout that is not whole or a panel turned over.
    pub fn is_shape(&self) -> bool {
        matches!(
            self,
            Self::Coarse { .. }
                | Self::CoarseInUv { .. }
                | Self::TurnedSliver { .. }
                | Self::Warped { .. }
                | Self::CoarseSeam { .. }
                | Self::AcrossSeam { .. }
                | Self::Sliver { .. }
                | Self::LongEdge { .. }
                | Self::More { shape: true, .. }
        )
    }
}

impl std::fmt::Display for Defect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = |p: &DVec3| format!("({:.0}, {:.0}, {:.0}) mm", p.x, p.y, p.z);
        match self {
            Self::Loops { expected, found, off_boundary } => write!(
                f,
                "{found} boundary loops where the design has {expected} ({off_boundary} not on the design's boundary: \
                 holes opened in the layout)"
            ),
            Self::Area { expected, found, what } => write!(
                f,
                "the panels' {what} area is {:+.2}% off ({found:.6e} against {expected:.6e})",
                100.0 * (found / expected - 1.0)
            ),
            Self::TurnedInUv { panel, at: p } => write!(f, "panel {panel} at {} is turned over in (u, v)", at(p)),
            Self::CoarseInUv { panel, at: p, turn_deg, around } => write!(
                f,
                "panel {panel} at {} is turned over in (u, v) where the design surface turns by {turn_deg:.0}° within \
                 {}: the surface curves too sharply there for panels this long (give a shorter --edge-length)",
                at(p),
                if *around { "a panel next to it" } else { "it" }
            ),
            Self::TurnedOnSurface { panel, at: p } => {
                write!(f, "panel {panel} at {} faces away from the design surface", at(p))
            }
            Self::Coarse { panel, at: p, turn_deg, around } => write!(
                f,
                "panel {panel} at {} faces away from the design surface, which turns by {turn_deg:.0}° within {}: \
                 the surface curves too sharply there for panels this long (give a shorter --edge-length)",
                at(p),
                if *around { "a panel next to it" } else { "the panel" }
            ),
            Self::TurnedSliver { panel, at: p, angle_deg } => write!(
                f,
                "panel {panel} at {} is a sliver (a corner of {angle_deg:.2} deg) facing away from the design surface: \
                 the layout cannot follow the surface there at this edge length (give a shorter --edge-length)",
                at(p)
            ),
            Self::Warped { panel, at: p, fraction } => write!(
                f,
                "panel {panel} at {} faces away from the design surface, which bends so far within the panel (over the \
                 middle of one of its edges it lies {:.0}% of the panel's longest edge from the edge) that panels this \
                 long cannot follow it (give a shorter --edge-length)",
                at(p),
                100.0 * fraction
            ),
            Self::CoarseSeam { strand_mm, edge_mm } => write!(
                f,
                "the panels are too long for the seam the cut opened, so the layout cannot close up along it \
                 soundly: the seam's shortest strand is {strand_mm:.0} mm, under {SEAM_EDGES} panels of {edge_mm:.0} \
                 mm (give an --edge-length below {:.0} mm)",
                strand_mm / SEAM_EDGES as f64
            ),
            Self::AcrossSeam { at: p, edge_mm } => write!(
                f,
                "the panels are too long for the design's width at the seam the cut opened, so the layout cannot close \
                 up along it: a panel edge of {edge_mm:.0} mm runs across the design from one side of the seam to the \
                 other near {} (give a shorter --edge-length)",
                at(p)
            ),
            Self::Sliver { panel, at: p, angle_deg, limit_deg } => {
                write!(f, "panel {panel} at {} has a corner of {angle_deg:.2} deg (the limit is {limit_deg:.2})", at(p))
            }
            Self::LongEdge { panel, at: p, length_mm, limit_mm } => {
                write!(f, "panel {panel} at {} has an edge of {length_mm:.0} mm (the limit is {limit_mm:.0} mm)", at(p))
            }
            Self::More { count, .. } => write!(f, "and {count} more such panels"),
        }
    }
}

/// A panel facing away from the surface is the edge length's fault, not the layout's, when the
/// surface's normal turns by more than this over the panel (between its corners, edge midpoints
/// and centre): a surface that curves that sharply within one panel (a radius of curvature under
/// the panel's size) can put a flat triangle through its corners facing either way.
const COARSE_TURN_DEG: f64 = 45.0;

/// A panel facing away from the surface is the edge length's fault when the surface over one of
/// its (u, v) edges lies farther than this fraction of its longest edge from the edge's chord
/// (0.25 until a ruled strip's lattice panels faced away at 16-18%, found by `nurbs_structured`).
const WARP_FRACTION: f64 = 0.15;

/// A layout of a cut design needs this many panel edges along the seam's shortest strand, or
/// whatever is broken about it is the edge length's fault (found by the `pipeline` fuzz target:
/// tori cut open and laid out at 1.3-3.2 m, two or three panels round the tube, whose welded
/// seam shared an edge among four panels or opened a hole).
pub const SEAM_EDGES: usize = 3;

/// The [`Defect::CoarseSeam`] of a layout `mesh` (its panels' median edge, mm) of a design whose
/// seam's shortest strand is `strand_mm`, when the strand is under [`SEAM_EDGES`] such edges.
pub fn coarse_seam(mesh: &Mesh, strand_mm: f64) -> Option<Defect> {
    let mut lengths = mesh.topology().edge_lengths(mesh);
    if lengths.is_empty() || strand_mm <= 0.0 {
        return None;
    }
    let middle = lengths.len() / 2;
    let edge_mm = *lengths.select_nth_unstable_by(middle, f64::total_cmp).1;
    (strand_mm < SEAM_EDGES as f64 * edge_mm).then_some(Defect::CoarseSeam { strand_mm, edge_mm })
}

/// Most panels a check lists of each kind (the count of the rest is what matters then).
const LISTED: usize = 3;

/// The defects of `mesh` as a layout on `surface` over `region` (its nodes on the surface, with
/// (u, v)): loops, turned panels, (u, v) area, and panel shapes against `limits`, each panel held
/// to the worse of the limit and its own shape in `start` when given.
pub fn check_on_surface(
    mesh: &Mesh,
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    limits: ShapeLimits,
    start: Option<&Mesh>,
) -> Vec<Defect> {
    let mut defects = Vec::new();
    let Some(uvs) = mesh.uvs.as_deref() else {
        return shape_defects(mesh, surface, limits, start);
    };
    // every boundary loop on its own loop of the region
    let topo = mesh.topology();
    let mut claimed = vec![0usize; region.loops().len()];
    let mut off_boundary = 0;
    let mut on_region = Vec::with_capacity(topo.boundary_loops.len());
    for lp in &topo.boundary_loops {
        let mean_edge =
            (0..lp.len()).map(|k| uvs[lp[k] as usize].distance(uvs[lp[(k + 1) % lp.len()] as usize])).sum::<f64>()
                / lp.len() as f64;
        let near: Vec<_> = lp.iter().map(|v| region.nearest_boundary_point(uvs[*v as usize])).collect();
        let first = near[0].loop_index;
        let on = near.iter().all(|b| b.loop_index == first && b.distance <= 0.25 * mean_edge);
        if on {
            claimed[first] += 1;
        } else {
            off_boundary += 1;
        }
        on_region.push(on);
    }
    if off_boundary > 0 || claimed.iter().any(|c| *c != 1) {
        defects.push(Defect::Loops { expected: region.loops().len(), found: topo.boundary_loops.len(), off_boundary });
    }
    let centroid = |f: usize| mesh.triangle(f).iter().sum::<DVec3>() / 3.0;
    let turned: Vec<usize> = (0..mesh.faces.len())
        .into_par_iter()
        .filter(|&f| {
            let [a, b, c] = mesh.faces[f].map(|v| uvs[v as usize]);
            (b - a).perp_dot(c - a) <= 0.0
        })
        .collect();
    // a panel turned over in (u, v) where the surface turns by more than the limit within it is
    // the edge length's fault, as one facing away there is (found by the `pipeline` fuzz target:
    // a torus crumpled by bumps of a metre, cut open and laid out by Delaunay)
    let (mut coarse, mut plain) = (Vec::new(), Vec::new());
    for f in turned {
        let turn = surface_turn(surface, mesh.faces[f].map(|v| uvs[v as usize]));
        if turn > COARSE_TURN_DEG {
            coarse.push((f, turn, false));
        } else {
            plain.push(f);
        }
    }
    // one next to a panel over which the surface turns by more than the limit, likewise (found
    // by the `pipeline` fuzz target: a sphere crumpled by alternate vertices pushed out by 1.2 m,
    // cut open, Chebyshev at 1.6-3.1 m, one panel turned over beside several that were coarse)
    let around = turn_around(mesh, uvs, surface, &plain);
    let mut turned = Vec::new();
    for (f, turn) in plain.into_iter().zip(around) {
        if turn > COARSE_TURN_DEG {
            coarse.push((f, turn, true));
        } else {
            turned.push(f);
        }
    }
    coarse.sort_by_key(|c| c.0);
    defects.extend(turned.iter().take(LISTED).map(|&f| Defect::TurnedInUv { panel: f, at: centroid(f) }));
    if turned.len() > LISTED {
        defects.push(Defect::More { count: turned.len() - LISTED, shape: false });
    }
    defects.extend(coarse.iter().take(LISTED).map(|&(f, turn_deg, around)| Defect::CoarseInUv {
        panel: f,
        at: centroid(f),
        turn_deg,
        around,
    }));
    if coarse.len() > LISTED {
        defects.push(Defect::More { count: coarse.len() - LISTED, shape: true });
    }
    let uv_area: f64 = mesh
        .faces
        .par_chunks(4096)
        .map(|c| {
            c.iter()
                .map(|f| {
                    let [a, b, c] = f.map(|v| uvs[v as usize]);
                    0.5 * (b - a).perp_dot(c - a)
                })
                .sum::<f64>()
        })
        .collect::<Vec<_>>()
        .iter()
        .sum();
    // what the boundary's resampling may cut off or add: between each boundary edge (a chord)
    // and the region's boundary, about 2/3 of the chord times its midpoint's distance (loops on
    // the region's boundary only: a hole in the layout is no resampling)
    let resampling: f64 = topo
        .boundary_loops
        .iter()
        .zip(&on_region)
        .filter(|(_, on)| **on)
        .flat_map(|(lp, _)| (0..lp.len()).map(move |k| (lp[k], lp[(k + 1) % lp.len()])))
        .map(|(a, b)| {
            let (a, b) = (uvs[a as usize], uvs[b as usize]);
            2.0 / 3.0 * a.distance(b) * region.nearest_boundary_point(0.5 * (a + b)).distance
        })
        .sum();
    let allowed = 1.5 * resampling + RESAMPLING_SLACK * region.area();
    if (uv_area - region.area()).abs() > allowed {
        defects.push(Defect::Area { expected: region.area(), found: uv_area, what: "(u, v)" });
    }
    defects.extend(shape_defects(mesh, surface, limits, start));
    defects
}

/// Total area of the panels, mm² (summed in fixed chunks: the same whatever the thread count).
pub fn total_area(m: &Mesh) -> f64 {
    (0..m.faces.len())
        .into_par_iter()
        .chunks(4096)
        .map(|c| c.iter().map(|f| 0.5 * m.face_area_vector(*f).length()).sum::<f64>())
        .collect::<Vec<_>>()
        .iter()
        .sum()
}

/// The defects of `mesh` after a stage that moved its nodes in 3D from `start` (same faces):
/// panels turned against the surface, shapes against `limits` or the start's, whichever is
/// worse, and (`hold_area`: a stage that keeps the nodes near the surface) the total area against
/// the start's.
pub fn check_moved(
    mesh: &Mesh,
    surface: &dyn ReferenceSurface,
    limits: ShapeLimits,
    start: &Mesh,
    hold_area: bool,
) -> Vec<Defect> {
    let mut defects = Vec::new();
    let (before, after) = (total_area(start), total_area(mesh));
    if hold_area && (after / before - 1.0).abs() > AREA_TOLERANCE {
        defects.push(Defect::Area { expected: before, found: after, what: "3D" });
    }
    defects.extend(shape_defects(mesh, surface, limits, Some(start)));
    defects
}

/// The panels turned against the surface's normal at the mean of their corners' (u, v), every
/// one (the check lists a few); none when the mesh has no (u, v).
pub fn panels_facing_away(mesh: &Mesh, surface: &dyn ReferenceSurface) -> Vec<usize> {
    let Some(uvs) = mesh.uvs.as_deref() else { return Vec::new() };
    (0..mesh.faces.len())
        .into_par_iter()
        .filter(|&f| {
            let uv = mesh.faces[f].iter().map(|&v| uvs[v as usize]).sum::<DVec2>() / 3.0;
            mesh.face_area_vector(f).dot(surface.normal(uv)) <= 0.0
        })
        .collect()
}

/// Panels turned against the surface's normal (at the mean of their corners' (u, v), when the
/// mesh has them), and panels outside the shape limits (or their shape in `start`).
fn shape_defects(
    mesh: &Mesh,
    surface: &dyn ReferenceSurface,
    limits: ShapeLimits,
    start: Option<&Mesh>,
) -> Vec<Defect> {
    let centroid = |f: usize| mesh.triangle(f).iter().sum::<DVec3>() / 3.0;
    let found: Vec<(usize, u8, f64, f64)> = (0..mesh.faces.len())
        .into_par_iter()
        .flat_map_iter(|f| {
            let mut out = Vec::new();
            let (angle, edge) = panel_shape(mesh.triangle(f));
            let (floor, ceiling) = match start {
                Some(s) => {
                    let (a0, e0) = panel_shape(s.triangle(f));
                    (limits.min_angle_deg.min(a0), limits.max_edge_mm.max(e0))
                }
                None => (limits.min_angle_deg, limits.max_edge_mm),
            };
            if let Some(uvs) = mesh.uvs.as_deref() {
                let corners = mesh.faces[f].map(|v| uvs[v as usize]);
                let uv = corners.iter().sum::<DVec2>() / 3.0;
                if mesh.face_area_vector(f).dot(surface.normal(uv)) <= 0.0 {
                    let turn = surface_turn(surface, corners);
                    // how far the surface over the panel's (u, v) edges lies from its chords
                    let t = mesh.triangle(f);
                    let warp = (0..3)
                        .map(|k| {
                            let (i, j) = (k, (k + 1) % 3);
                            surface.point(0.5 * (corners[i] + corners[j])).distance(0.5 * (t[i] + t[j]))
                        })
                        .fold(0.0, f64::max)
                        / edge;
                    out.push(if turn > COARSE_TURN_DEG {
                        (f, 3, turn, 0.0)
                    } else if angle < floor - 1e-9 {
                        (f, 4, angle, 0.0)
                    } else if warp > WARP_FRACTION {
                        (f, 5, warp, 0.0)
                    } else {
                        (f, 0, 0.0, 0.0)
                    });
                }
            }
            // a hair of slack: a panel the stage did not touch is not refused for rounding
            if angle < floor - 1e-9 {
                out.push((f, 1, angle, floor));
            }
            if edge > ceiling * (1.0 + 1e-12) {
                out.push((f, 2, edge, ceiling));
            }
            out
        })
        .collect();
    // a panel facing away for none of those reasons, next to one over which the surface turns
    // by more than the limit, is in the same place the layout cannot follow (found by the fuzz
    // target `nurbs_structured`: a twisted 120 mm patch at 24 mm, whose surface turns by 177°
    // within the panel next to one that faced away)
    let mut found = found;
    if let Some(uvs) = mesh.uvs.as_deref() {
        let away: Vec<usize> = found.iter().filter(|d| d.1 == 0).map(|d| d.0).collect();
        let turns = turn_around(mesh, uvs, surface, &away);
        for (d, turn) in found.iter_mut().filter(|d| d.1 == 0).zip(turns) {
            if turn > COARSE_TURN_DEG {
                *d = (d.0, 6, turn, 0.0);
            }
        }
    }
    let mut defects = Vec::new();
    for kind in [0, 3, 6, 4, 5, 1, 2u8] {
        let of_kind: Vec<_> = found.iter().filter(|d| d.1 == kind).collect();
        for &&(f, _, value, limit) in of_kind.iter().take(LISTED) {
            let at = centroid(f);
            defects.push(match kind {
                0 => Defect::TurnedOnSurface { panel: f, at },
                3 => Defect::Coarse { panel: f, at, turn_deg: value, around: false },
                6 => Defect::Coarse { panel: f, at, turn_deg: value, around: true },
                4 => Defect::TurnedSliver { panel: f, at, angle_deg: value },
                5 => Defect::Warped { panel: f, at, fraction: value },
                1 => Defect::Sliver { panel: f, at, angle_deg: value, limit_deg: limit },
                _ => Defect::LongEdge { panel: f, at, length_mm: value, limit_mm: limit },
            });
        }
        if of_kind.len() > LISTED {
            defects.push(Defect::More { count: of_kind.len() - LISTED, shape: kind != 0 });
        }
    }
    defects
}

/// For each of `panels`, the largest turn of `surface`'s normal over the other panels sharing a
/// corner with it ([`surface_turn`]), degrees.
fn turn_around(mesh: &Mesh, uvs: &[DVec2], surface: &dyn ReferenceSurface, panels: &[usize]) -> Vec<f64> {
    if panels.is_empty() {
        return Vec::new();
    }
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); mesh.vertex_count()];
    for (g, face) in mesh.faces.iter().enumerate() {
        for v in face {
            around[*v as usize].push(g as u32);
        }
    }
    panels
        .iter()
        .map(|&f| {
            mesh.faces[f]
                .iter()
                .flat_map(|v| &around[*v as usize])
                .filter(|g| **g as usize != f)
                .map(|g| surface_turn(surface, mesh.faces[*g as usize].map(|v| uvs[v as usize])))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The largest turn of `surface`'s normal over the (u, v) triangle `corners`, degrees: between
/// its corners, edge midpoints and centre.
fn surface_turn(surface: &dyn ReferenceSurface, corners: [DVec2; 3]) -> f64 {
    let [a, b, c] = corners;
    let centre = (a + b + c) / 3.0;
    let normals = [a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a), centre].map(|q| surface.normal(q));
    let mut turn = 0.0_f64;
    for i in 0..normals.len() {
        for j in 0..i {
            let t = normals[i].angle_between(normals[j]).to_degrees();
            if t.is_finite() {
                turn = turn.max(t);
            }
        }
    }
    turn
}

/// The defects as one message.
pub fn describe(defects: &[Defect]) -> String {
    defects.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Plan;

    /// A 6 × 6 grid of 1 m squares in the plane, split along one diagonal, with (u, v) = (x, y).
    fn grid() -> (Mesh, UvRegion) {
        let n = 6;
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                positions.push(DVec3::new(1_000.0 * i as f64, 1_000.0 * j as f64, 0.0));
            }
        }
        let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut faces = Vec::new();
        for j in 0..n {
            for i in 0..n {
                faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let uvs = positions.iter().map(|p| p.truncate()).collect();
        let side = 1_000.0 * n as f64;
        let region = UvRegion::new(vec![vec![
            DVec2::ZERO,
            DVec2::new(side, 0.0),
            DVec2::new(side, side),
            DVec2::new(0.0, side),
        ]])
        .unwrap();
        (Mesh { positions, uvs: Some(uvs), faces }, region)
    }

    const LIMITS: ShapeLimits = ShapeLimits { min_angle_deg: 15.0, max_edge_mm: 3_000.0 };

    #[test]
    fn a_whole_grid_passes() {
        let (mesh, region) = grid();
        assert_eq!(check_on_surface(&mesh, &Plan, &region, LIMITS, None), vec![]);
    }

    #[test]
    fn a_hole_is_found_as_a_loop_off_the_boundary_and_as_missing_area() {
        let (mut mesh, region) = grid();
        mesh.faces.drain(30..32); // an interior square
        let defects = check_on_surface(&mesh, &Plan, &region, LIMITS, None);
        assert!(matches!(defects[0], Defect::Loops { expected: 1, found: 2, off_boundary: 1 }), "{defects:?}");
        assert!(defects.iter().any(|d| matches!(d, Defect::Area { .. })), "{defects:?}");
    }

    #[test]
    fn turned_and_squashed_panels_are_named() {
        let (mut mesh, region) = grid();
        // an interior node pushed across its neighbours' edges: panels turn over in (u, v) and in 3D
        let v = 3 * 7 + 3;
        mesh.uvs.as_mut().unwrap()[v].x += 1_500.0;
        mesh.positions[v].x += 1_500.0;
        let defects = check_on_surface(&mesh, &Plan, &region, LIMITS, None);
        assert!(defects.iter().any(|d| matches!(d, Defect::TurnedInUv { .. })), "{defects:?}");
        assert!(defects.iter().any(|d| matches!(d, Defect::TurnedOnSurface { .. })), "{defects:?}");
        let text = describe(&defects);
        assert!(text.contains("panel ") && text.contains(" mm"), "{text}");
    }

    #[test]
    fn a_panel_turned_over_in_uv_across_a_sharp_turn_of_the_surface_is_the_edge_lengths_fault() {
        // a third of a cylinder of 1 m radius: a panel over most of its (u, v) domain spans a turn of
        // the normal by over 45°, a small one next to a corner by under a degree
        let surface = crate::geometry::shapes::cylinder_patch(1_000.0, 4_000.0, 120.0);
        let d = ReferenceSurface::domain(&surface);
        let region =
            UvRegion::new(vec![vec![d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)]])
                .unwrap();
        let panel = |uvs: [DVec2; 3]| Mesh {
            positions: uvs.iter().map(|uv| surface.point(*uv)).collect(),
            uvs: Some(uvs.to_vec()),
            faces: vec![[0, 2, 1]],
        };
        let at = |s: f64, t: f64| d.min + d.size() * DVec2::new(s, t);
        let big =
            check_on_surface(&panel([at(0.05, 0.1), at(0.95, 0.1), at(0.5, 0.9)]), &surface, &region, LIMITS, None);
        assert!(big.iter().any(|d| matches!(d, Defect::CoarseInUv { turn_deg, .. } if *turn_deg > 45.0)), "{big:?}");
        assert!(!big.iter().any(|d| matches!(d, Defect::TurnedInUv { .. })), "{big:?}");
        assert!(describe(&big).contains("is turned over in (u, v) where the design surface turns by"), "{big:?}");
        let small =
            check_on_surface(&panel([at(0.0, 0.0), at(0.01, 0.0), at(0.0, 0.01)]), &surface, &region, LIMITS, None);
        assert!(small.iter().any(|d| matches!(d, Defect::TurnedInUv { .. })), "{small:?}");
        assert!(!small.iter().any(|d| matches!(d, Defect::CoarseInUv { .. })), "{small:?}");
    }

    /// The plane with its normal turned over beyond x = 3,500 mm: panels there face away from
    /// it with no turn within them, and those across the line span a turn of 180°.
    struct FoldedPlane;

    impl ReferenceSurface for FoldedPlane {
        fn domain(&self) -> crate::geometry::UvRect {
            Plan.domain()
        }
        fn point(&self, uv: DVec2) -> DVec3 {
            Plan.point(uv)
        }
        fn jacobian(&self, uv: DVec2) -> (DVec3, DVec3, DVec3) {
            Plan.jacobian(uv)
        }
        fn closest_point(&self, target: DVec3, hint: Option<DVec2>) -> crate::geometry::ClosestPoint {
            Plan.closest_point(target, hint)
        }
        fn normal(&self, uv: DVec2) -> DVec3 {
            if uv.x > 3_500.0 {
                -DVec3::Z
            } else {
                DVec3::Z
            }
        }
    }

    #[test]
    fn a_panel_facing_away_beside_a_sharp_turn_is_the_edge_lengths_fault() {
        let (mesh, region) = grid();
        let defects = check_on_surface(&mesh, &FoldedPlane, &region, LIMITS, None);
        // the panels beyond the fold face away with no turn within them; those next to the
        // panels across it are put down to the turn beside them, the others are not
        assert!(defects
            .iter()
            .any(|d| matches!(d, Defect::Coarse { around: true, turn_deg, .. } if *turn_deg > 179.0)));
        assert!(defects.iter().any(|d| matches!(d, Defect::TurnedOnSurface { .. })), "{defects:?}");
        assert!(describe(&defects).contains("which turns by 180° within a panel next to it"), "{defects:?}");
    }

    #[test]
    fn shape_limits_hold_a_later_stage_to_the_worse_of_the_limit_and_the_start() {
        let (mut start, region) = grid();
        // a node moved 900 mm along a row: corners of about 6 degrees next to it
        let v = 3 * 7 + 3;
        start.positions[v].x += 900.0;
        start.uvs.as_mut().unwrap()[v].x += 900.0;
        let layout = check_on_surface(&start, &Plan, &region, LIMITS, None);
        assert!(!layout.is_empty() && layout.iter().all(Defect::is_shape), "{layout:?}");
        // a stage that leaves it as it was is not refused for it; one that makes it worse is
        assert_eq!(check_moved(&start, &Plan, LIMITS, &start, true), vec![]);
        let mut worse = start.clone();
        worse.positions[v].x += 50.0;
        let defects = check_moved(&worse, &Plan, LIMITS, &start, true);
        assert!(defects.iter().any(|d| matches!(d, Defect::Sliver { .. })), "{defects:?}");
        // and a long edge against the limit
        let mut long = grid().0;
        long.positions[0] -= DVec3::new(3_000.0, 3_000.0, 0.0);
        let defects = check_moved(&long, &Plan, LIMITS, &grid().0, false);
        assert!(defects.iter().any(|d| matches!(d, Defect::LongEdge { .. })), "{defects:?}");
    }
}
