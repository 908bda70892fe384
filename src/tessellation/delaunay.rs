//! Triangulating a polygonal (u, v) region — a flattened mesh or a trimmed surface — at a target
//! edge length in 3D, with spade's constrained Delaunay triangulation.
//!
//! The (u, v) plane is first flattened so that lengths in it approach lengths on the surface: each
//! axis is reparametrised by the mean arc length along it (which absorbs uneven parameter speed,
//! such as a NURBS patch's knot spacing), then mapped linearly by the Cholesky factor of the mean
//! remaining metric (which absorbs shear and anisotropy). In that plane
//! the boundary loops are resampled at the target length measured on the surface (keeping their
//! corners), the interior is filled with an equilateral lattice of that spacing kept clear of the
//! boundary, the boundary runs are constraint edges, and spade's Delaunay refinement removes
//! slivers. Faces outside the outer loop and inside holes are dropped, so holes stay holes. New
//! vertices are lifted through the reference surface, so they lie on it exactly.

use glam::{DVec2, DVec3};
use serde::Serialize;
use spade::{AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation};
use thiserror::Error;

use crate::geometry::cut::SeamRole;
use crate::geometry::{Mesh, ReferenceSurface, RegionError, UvLine, UvMirror, UvRegion, UvRotation};

/// Options of [`delaunay`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelaunayOptions {
    /// Target edge length on the surface, mm.
    pub edge_length_mm: f64,
    /// Smallest interior angle the refinement aims for, degrees (default 25).
    pub min_angle_deg: f64,
}

impl Default for DelaunayOptions {
    fn default() -> Self {
        Self { edge_length_mm: 1_000.0, min_angle_deg: 25.0 }
    }
}

/// What the triangulation did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DelaunayReport {
    pub target_edge_mm: f64,
    pub boundary_vertices: usize,
    pub lattice_vertices: usize,
    /// Vertices the refinement added against slivers.
    pub refinement_vertices: usize,
    pub holes: usize,
}

/// An estimated vertex count in words: the number, or what it is when it is no number.
fn count_words(estimate: f64) -> String {
    if estimate.is_finite() {
        format!("about {estimate:.3e} vertices")
    } else {
        "an unbounded number of vertices (the design's size or the edge length is out of range)".into()
    }
}

/// Why a region could not be triangulated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DelaunayError {
    #[error("edge length must be finite and > 0 mm, got {0}")]
    BadEdgeLength(f64),
    #[error("the surface's metric is degenerate over its domain (zero or non-finite derivatives)")]
    DegenerateMetric,
    #[error("{} at this edge length is more than the {max} vertices tessera handles in one run; raise --edge-length", count_words(*.estimate))]
    TooMany { estimate: f64, max: usize },
    #[error("the boundary resampled at this edge length crosses itself ({0}); lower --edge-length")]
    Boundary(RegionError),
    #[error("spade could not triangulate: {0}")]
    Spade(String),
    /// The wedge's two sides cannot be laid out as images of each other.
    #[error("{0}")]
    Wedge(String),
    /// The side nets do not apply to the boundary.
    #[error("{0}")]
    Sides(String),
}

/// Most vertices of one triangulation.
const MAX_VERTICES: usize = 10_000_000;

/// Triangulates `region` on `surface` at `options.edge_length_mm`.
///
/// # Errors
/// [`DelaunayError`] for a bad edge length, a degenerate surface or a boundary too fine for the
/// edge length.
///
/// # Complexity
/// O(n log n) in the number of vertices (spade's bulk load and refinement); the lattice and the
/// clearance test are O(1) per candidate through the region's boundary grid.
pub fn delaunay(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
) -> Result<(Mesh, DelaunayReport), DelaunayError> {
    triangulate(surface, region, options, &[]).map(|(m, r, _)| (m, r))
}

/// Triangulates the part of `region` on the positive side of `mirror`'s fixed line (the line is a
/// constraint, resampled at the edge length like the boundary); returns the half mesh, the
/// report, and which vertices lie on the line.
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_half(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    mirror: &UvMirror,
) -> Result<(Mesh, DelaunayReport, Vec<bool>), DelaunayError> {
    triangulate(surface, region, options, &[mirror.line()]).map(|(m, r, on)| (m, r, lines(&on)))
}

/// Triangulates the part of `region` on the positive side of both `mirrors`' fixed lines (a
/// quarter, for two mirrors at right angles; the lines are constraints, resampled at the edge
/// length like the boundary, and meet at a shared vertex where they cross inside the region);
/// returns the quarter mesh, the report, and for each vertex which lines it lies on (bit `k`
/// for `mirrors[k]`).
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_quarter(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    mirrors: &[UvMirror; 2],
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    delaunay_between(surface, region, options, &mirrors.map(|m| m.line()), None)
}

/// Triangulates the part of `region` on the positive side of both `lines` (the sector between two
/// mirror lines; the lines are constraints, resampled at the edge length like the boundary, and
/// meet at a shared vertex where they cross inside the region), filled by a net's points and
/// edges where given (as [`delaunay_with_net`]); returns the part, the report, and for each vertex
/// which lines it lies on (bit `k` for `lines[k]`).
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_between(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    lines: &[UvLine; 2],
    net: Option<(&[DVec2], &[[u32; 2]])>,
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    triangulate_with(surface, region, options, lines, net.map(|(uvs, edges)| Net::free(uvs, edges)), None)
}

/// Triangulates one wedge of `region` for the rotation `rotation` of order k (a sector of angle
/// 2π / k about its fixed point, from the +u direction; a half-plane for k = 2), whose second side
/// is laid out as the rotation's image of the first (the same points, mapped), so that k copies
/// of the wedge, each the rotation's image of the one before, join side to side. Returns the
/// wedge, the report, and for each vertex which side it lies on (bit 0: the first, bit 1: the
/// second; both: the fixed point).
///
/// # Errors
/// As [`delaunay`]; [`DelaunayError::Wedge`] when the region's boundary does not cross the two
/// sides alike (it is not symmetric under the rotation in (u, v)) or a crease crosses a side.
pub fn delaunay_wedge(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    rotation: &UvRotation,
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    let sides = WedgeSides::new(rotation)?;
    triangulate_with(surface, region, options, &sides.lines(), None, Some(&sides))
}

/// As [`delaunay_wedge`], with the wedge filled by a net's points and edges (as
/// [`delaunay_with_net`]) where they are clear of the boundary and the sides.
///
/// # Errors
/// As [`delaunay_wedge`].
pub fn delaunay_wedge_with_net(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    rotation: &UvRotation,
    uvs: &[DVec2],
    edges: &[[u32; 2]],
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    let sides = WedgeSides::new(rotation)?;
    triangulate_with(surface, region, options, &sides.lines(), Some(Net::free(uvs, edges)), Some(&sides))
}

/// The two sides of a wedge: rays from the rotation's fixed point along `dirs[0]` (+u) and its
/// image `dirs[1]`.
struct WedgeSides {
    rotation: UvRotation,
    dirs: [DVec2; 2],
}

impl WedgeSides {
    fn new(rotation: &UvRotation) -> Result<Self, DelaunayError> {
        let d0 = DVec2::X;
        let d1 = (rotation.a * d0).normalize_or_zero();
        if rotation.order < 2 || d1 == DVec2::ZERO || !rotation.centre.is_finite() {
            return Err(DelaunayError::Wedge(format!(
                "the rotation of order {} has no wedge in (u, v) to lay out",
                rotation.order
            )));
        }
        Ok(Self { rotation: *rotation, dirs: [d0, d1] })
    }

    /// The lines bounding the wedge, normals pointing into it: the line of the first side (for
    /// k = 2 the only one, holding both sides), and for k ≥ 3 that of the second.
    fn lines(&self) -> Vec<UvLine> {
        let c = self.rotation.centre;
        let [d0, d1] = self.dirs;
        let toward = |n: DVec2, d: DVec2| if n.dot(d) < 0.0 { -n } else { n };
        if self.rotation.order == 2 {
            vec![UvLine { point: c, normal: d0.perp() }]
        } else {
            vec![UvLine { point: c, normal: toward(d0.perp(), d1) }, UvLine { point: c, normal: toward(d1.perp(), d0) }]
        }
    }

    /// Which side `uv` lies on (bit 0 the first, bit 1 the second, both at the fixed point),
    /// points within `eps` of a line being on it.
    fn side_bits(&self, lines: &[UvLine], uv: DVec2, eps: f64) -> u8 {
        let c = self.rotation.centre;
        if uv.distance(c) <= eps {
            return 3;
        }
        let line = |k: usize| lines[if lines.len() == 1 { 0 } else { k }];
        (0..2)
            .filter(|k| line(*k).side(uv).abs() <= eps && (uv - c).dot(self.dirs[*k]) > 0.0)
            .fold(0u8, |b, k| b | 1 << k)
    }
}

/// As [`delaunay_quarter`], with the quarter filled by a net's points and edges (as
/// [`delaunay_with_net`]) where they are clear of the boundary and the mirror lines.
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_quarter_with_net(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    mirrors: &[UvMirror; 2],
    uvs: &[DVec2],
    edges: &[[u32; 2]],
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    delaunay_between(surface, region, options, &mirrors.map(|m| m.line()), Some((uvs, edges)))
}

/// Whether each vertex lies on a cut line, from the vertices' line bits.
fn lines(on: &[u8]) -> Vec<bool> {
    on.iter().map(|b| *b != 0).collect()
}

/// As [`delaunay_half`], with the half filled by a net's points and edges (as
/// [`delaunay_with_net`]) where they are clear of the boundary and the mirror line; the points
/// `pinned` (none, or the half's side nets' generators) are vertices of `region`'s loops (as
/// [`delaunay_with_pinned_net`]).
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_half_with_net(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    mirror: &UvMirror,
    uvs: &[DVec2],
    edges: &[[u32; 2]],
    pinned: &[bool],
) -> Result<(Mesh, DelaunayReport, Vec<bool>), DelaunayError> {
    triangulate_with(surface, region, options, &[mirror.line()], Some(Net { uvs, edges, pinned }), None)
        .map(|(m, r, on)| (m, r, lines(&on)))
}

/// Points in (u, v) with edges between them that must stay edges (a net); the points `pinned`
/// lie on the region's boundary loops, as vertices of them (a net laid along the boundary).
#[derive(Clone, Copy)]
struct Net<'a> {
    uvs: &'a [DVec2],
    edges: &'a [[u32; 2]],
    pinned: &'a [bool],
}

impl<'a> Net<'a> {
    /// A net with no point on the boundary.
    fn free(uvs: &'a [DVec2], edges: &'a [[u32; 2]]) -> Self {
        Self { uvs, edges, pinned: &[] }
    }

    fn is_pinned(&self, k: usize) -> bool {
        self.pinned.get(k).copied().unwrap_or(false)
    }
}

/// Triangulates `region` with the boundary resampled at the edge length and the inside filled
/// with the net's points `uvs`, keeping those clear of the boundary, and an equilateral lattice
/// where the net does not reach; the net's `edges` between kept points are constraints (any that
/// would cross another constraint is dropped).
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_with_net(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    uvs: &[DVec2],
    edges: &[[u32; 2]],
) -> Result<(Mesh, DelaunayReport), DelaunayError> {
    triangulate_with(surface, region, options, &[], Some(Net::free(uvs, edges)), None).map(|(m, r, _)| (m, r))
}

/// As [`delaunay_with_net`], for a net laid along the boundary: the points `pinned` are vertices
/// of `region`'s loops, kept as corners of the boundary's resampling (so the boundary runs
/// through them and the net's edges from them are constraints), and the net's points joined to
/// them by an edge may come nearer the boundary than a free net's.
///
/// # Errors
/// As [`delaunay`].
pub fn delaunay_with_pinned_net(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    uvs: &[DVec2],
    edges: &[[u32; 2]],
    pinned: &[bool],
) -> Result<(Mesh, DelaunayReport), DelaunayError> {
    triangulate_with(surface, region, options, &[], Some(Net { uvs, edges, pinned }), None).map(|(m, r, _)| (m, r))
}

/// The runs of `creases` on the kept side of `mirror`'s line, each cut where it meets the line
/// (at the point it crosses, which the line's resampling then passes through), and those
/// points; points on the line itself are dropped (the line is a constraint of its own).
fn clip_to_half(creases: &[Vec<DVec2>], mirror: &UvLine, eps: f64) -> (Vec<Vec<DVec2>>, Vec<DVec2>) {
    let (mut runs, mut on_line) = (Vec::new(), Vec::new());
    for chain in creases {
        let mut run: Vec<DVec2> = Vec::new();
        let close = |run: &mut Vec<DVec2>, runs: &mut Vec<Vec<DVec2>>| {
            if run.len() > 1 {
                runs.push(std::mem::take(run));
            }
            run.clear();
        };
        for (k, uv) in chain.iter().enumerate() {
            let s = mirror.side(*uv);
            let previous = k.checked_sub(1).map(|j| (chain[j], mirror.side(chain[j])));
            if s > eps {
                // entering the kept side from across the line: start at the crossing
                if let Some((p, sp)) = previous.filter(|(_, sp)| *sp < -eps) {
                    let x = p.lerp(*uv, sp / (sp - s));
                    run.push(x);
                    on_line.push(x);
                } else if let Some((p, _)) = previous.filter(|(_, sp)| sp.abs() <= eps) {
                    run.push(p);
                    on_line.push(p);
                }
                run.push(*uv);
            } else if !run.is_empty() {
                // leaving it: end at the crossing (or at the point on the line)
                let (p, sp) = previous.expect("a run has a point before this one");
                let x = if s < -eps { p.lerp(*uv, sp / (sp - s)) } else { *uv };
                run.push(x);
                on_line.push(x);
                close(&mut run, &mut runs);
            }
        }
        close(&mut run, &mut runs);
    }
    (runs, on_line)
}

fn triangulate(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    cuts: &[UvLine],
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    triangulate_with(surface, region, options, cuts, None, None)
}

/// The triangulation of the part of `region` on the positive side of every line of `cuts` (none:
/// the whole region), with `net` inside when given: the mesh, the report, and for each vertex
/// which lines it lies on (bit `k` for `cuts[k]`). With `wedge`, the cuts are its lines: the
/// second side is laid out as the rotation's image of the first, and the bits are its sides'.
fn triangulate_with(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
    cuts: &[UvLine],
    net: Option<Net<'_>>,
    wedge: Option<&WedgeSides>,
) -> Result<(Mesh, DelaunayReport, Vec<u8>), DelaunayError> {
    let h = options.edge_length_mm;
    if !(h.is_finite() && h > 0.0) {
        return Err(DelaunayError::BadEdgeLength(h));
    }
    let metric = Flattening::of(surface, region)?;
    let estimate = region.area() * metric.area_scale / (0.433 * h * h);
    if estimate.is_nan() || estimate >= MAX_VERTICES as f64 {
        return Err(DelaunayError::TooMany { estimate, max: MAX_VERTICES });
    }
    let bits = |uv: DVec2| [uv.x.to_bits(), uv.y.to_bits()];
    // points closer to the cut line than this (in (u, v)) are on it
    let on_line_eps = 1e-9 * region.bounds().size().max_element();
    // how far inside the kept part (the nearest cut line's signed distance)
    let side = |uv: DVec2| {
        if cuts.is_empty() {
            1.0
        } else {
            cuts.iter().map(|m| m.side(uv)).fold(f64::INFINITY, f64::min)
        }
    };
    // the loops, with their crossings of the cut lines inserted as corners
    let (loops, forced): (Vec<Vec<DVec2>>, Vec<Vec<bool>>) = region
        .loops()
        .iter()
        .map(|lp| {
            cuts.iter().fold((lp.clone(), vec![false; lp.len()]), |(points, on), m| {
                insert_crossings(&points, &on, m, on_line_eps)
            })
        })
        .unzip();
    // a wedge's second side crosses the loops where the rotation takes the first side's
    // crossings: those points are moved onto the images (by at most a tenth of an edge), and
    // remembered for laying out the second side
    let mut loops = loops;
    let mut images: std::collections::HashMap<[u64; 2], DVec2> = std::collections::HashMap::new();
    if let Some(w) = wedge {
        let c = w.rotation.centre;
        let mut crossings: [Vec<(f64, usize, usize)>; 2] = [Vec::new(), Vec::new()];
        for (l, (lp, f)) in loops.iter().zip(&forced).enumerate() {
            for (i, uv) in lp.iter().enumerate() {
                let b = w.side_bits(cuts, *uv, on_line_eps);
                if f[i] && (b == 1 || b == 2) {
                    crossings[usize::from(b - 1)].push(((*uv - c).length(), l, i));
                }
            }
        }
        for side in &mut crossings {
            side.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        if crossings[0].len() != crossings[1].len() {
            return Err(DelaunayError::Wedge(format!(
                "the boundary crosses the wedge's sides {} and {} times: it is not symmetric under the rotation in \
                 (u, v)",
                crossings[0].len(),
                crossings[1].len()
            )));
        }
        for (&(_, l0, i0), &(_, l1, i1)) in crossings[0].iter().zip(&crossings[1]) {
            let (from, to) = (loops[l0][i0], w.rotation.apply(loops[l0][i0]));
            let off = surface.point(to).distance(surface.point(loops[l1][i1]));
            if off.is_nan() || off > 0.1 * h {
                return Err(DelaunayError::Wedge(format!(
                    "the rotation takes the boundary's crossing of the wedge's first side {off:.0} mm from its \
                     crossing of the second: the boundary is not symmetric under the rotation in (u, v)"
                )));
            }
            loops[l1][i1] = to;
            images.insert(bits(from), to);
        }
        images.insert(bits(c), c);
    }
    // boundary loops resampled on the surface: (u, v) on the original loop, and the same points
    // in the flattened plane
    // creases of the design the layout follows; in the symmetric layout's half, their runs
    // strictly inside the half and clear of the cut line (a crease is not split at the line: the
    // half's panels meet the line along the line's own constraint)
    let mut clipped: Vec<Vec<DVec2>> = Vec::new();
    let mut crease_crossings = Vec::new();
    for (k, m) in cuts.iter().enumerate() {
        let (runs, crossings) = clip_to_half(if k == 0 { surface.creases() } else { &clipped }, m, on_line_eps);
        clipped = runs;
        crease_crossings.extend(crossings);
    }
    // (a run's crossing of one line on the far side of another is no crossing of the part's)
    crease_crossings.retain(|uv| side(*uv) >= -on_line_eps);
    let creases: &[Vec<DVec2>] = if cuts.is_empty() { surface.creases() } else { &clipped };
    if wedge.is_some() && !crease_crossings.is_empty() {
        return Err(DelaunayError::Wedge(format!(
            "{} of the design's creases cross the wedge's sides, which the wedge layout does not follow",
            crease_crossings.len()
        )));
    }
    let crease_ends: std::collections::HashSet<[u64; 2]> =
        creases.iter().flat_map(|c| [bits(c[0]), bits(c[c.len() - 1])]).collect();
    // a net's points on the boundary, kept as corners
    let pins: std::collections::HashSet<[u64; 2]> =
        net.map(|n| (0..n.uvs.len()).filter(|k| n.is_pinned(*k)).map(|k| bits(n.uvs[k])).collect()).unwrap_or_default();
    let forced: Vec<Vec<bool>> = loops
        .iter()
        .zip(forced)
        .map(|(lp, f)| {
            lp.iter().zip(f).map(|(uv, f)| f || crease_ends.contains(&bits(*uv)) || pins.contains(&bits(*uv))).collect()
        })
        .collect();
    let corners = loop_corners(surface, &metric, &loops, &forced);
    let resampled: Vec<Vec<(DVec2, DVec2)>> =
        loops.iter().zip(&corners).map(|(lp, c)| resample_loop(surface, &metric, lp, c, h)).collect();
    let boundary = UvRegion::new(resampled.iter().map(|lp| lp.iter().map(|q| q.1).collect()).collect())
        .map_err(DelaunayError::Boundary)?;
    let mut vertices: Vec<Point2<f64>> = Vec::new();
    let mut known_uv: Vec<DVec2> = Vec::new();
    let mut edges = Vec::new();
    // the vertex of each crossing of the cut line, by its exact (u, v)
    let mut crossing_vertex: std::collections::HashMap<[u64; 2], usize> = std::collections::HashMap::new();
    let mut tips = Vec::new();
    // the boundary vertex of each of a net's pinned points
    let mut pin_vertex: std::collections::HashMap<[u64; 2], usize> = std::collections::HashMap::new();
    for lp in &resampled {
        let index: Vec<Option<usize>> = lp
            .iter()
            .map(|(uv, p)| {
                (side(*uv) >= -on_line_eps).then(|| {
                    vertices.push(Point2::new(p.x, p.y));
                    known_uv.push(*uv);
                    if pins.contains(&bits(*uv)) {
                        pin_vertex.insert(bits(*uv), vertices.len() - 1);
                    }
                    if side(*uv).abs() <= on_line_eps {
                        crossing_vertex.insert([uv.x.to_bits(), uv.y.to_bits()], vertices.len() - 1);
                    }
                    vertices.len() - 1
                })
            })
            .collect();
        for k in 0..lp.len() {
            if let (Some(a), Some(b)) = (index[k], index[(k + 1) % lp.len()]) {
                edges.push([a, b]);
            }
        }
        // the tips of the slits a cut design's seam ends in: where the seam ends and the two
        // sides leaving the corner are twins
        let n = lp.len();
        for k in 0..n {
            let (prev, tip, next) = (lp[(k + n - 1) % n].0, lp[k].0, lp[(k + 1) % n].0);
            if let Some(v) = index[k].filter(|_| {
                n >= 3
                    && surface.seam_role(tip) == Some(SeamRole::End)
                    && surface.point(prev).distance(surface.point(next)) <= 1e-6 * h
            }) {
                tips.push(v);
            }
        }
    }
    // the cut lines inside the region, resampled on the surface
    // the loops' crossings (their forced corners on the line: a crease's end is forced too, off
    // it) and the creases'; two lines share the point where they cross inside the region
    let mut line_points = crease_crossings.clone();
    let centre = match (wedge, cuts) {
        (Some(w), _) => Some(w.rotation.centre),
        (None, [m, n]) => m.crossing(n),
        _ => None,
    };
    if let Some(x) = centre {
        if region.contains(x) && !region.is_within_of_boundary(x, on_line_eps) {
            line_points.push(x);
        }
    }
    for uv in &line_points {
        if let std::collections::hash_map::Entry::Vacant(e) = crossing_vertex.entry(bits(*uv)) {
            let p = metric.to_plane(*uv);
            vertices.push(Point2::new(p.x, p.y));
            known_uv.push(*uv);
            e.insert(vertices.len() - 1);
        }
    }
    for m in cuts {
        let dir = -m.normal.perp();
        let mut crossings: Vec<(f64, DVec2)> = loops
            .iter()
            .zip(&forced)
            .flat_map(|(lp, f)| lp.iter().zip(f).filter(|(_, f)| **f).map(|(uv, _)| *uv))
            .filter(|uv| m.side(*uv).abs() <= on_line_eps && side(*uv) >= -on_line_eps)
            .chain(line_points.iter().copied().filter(|uv| m.side(*uv).abs() <= on_line_eps))
            .map(|uv| ((uv - m.point).dot(dir), uv))
            .collect();
        crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        for pair in crossings.windows(2) {
            let ((t0, a), (t1, b)) = (pair[0], pair[1]);
            let mid = m.point + dir * (0.5 * (t0 + t1));
            if t1 - t0 <= on_line_eps || !region.contains(mid) || side(mid) < -on_line_eps {
                continue;
            }
            // a wedge's second side is laid out with its first
            let on_side = wedge.map(|w| w.side_bits(cuts, mid, on_line_eps));
            if on_side == Some(2) {
                continue;
            }
            let (Some(&first), Some(&last)) = (
                crossing_vertex.get(&[a.x.to_bits(), a.y.to_bits()]),
                crossing_vertex.get(&[b.x.to_bits(), b.y.to_bits()]),
            ) else {
                continue;
            };
            let length: f64 = (0..64)
                .map(|k| {
                    surface.point(a.lerp(b, k as f64 / 64.0)).distance(surface.point(a.lerp(b, (k + 1) as f64 / 64.0)))
                })
                .sum();
            let pieces = ((length / h).round() as usize).max(1);
            let inner = |k: usize| a.lerp(b, k as f64 / pieces as f64);
            push_chain(&mut vertices, &mut known_uv, &mut edges, &metric, [first, last], (1..pieces).map(inner));
            // the stretch of the second side the rotation takes this one to
            if let (Some(1), Some(w)) = (on_side, wedge) {
                let image = |uv: DVec2| images.get(&bits(uv)).and_then(|im| crossing_vertex.get(&bits(*im)).copied());
                let (Some(first), Some(last)) = (image(a), image(b)) else {
                    return Err(DelaunayError::Wedge(
                        "a stretch of the wedge's first side has no image on the second (the boundary is not \
                         symmetric under the rotation in (u, v))"
                            .into(),
                    ));
                };
                let images = (1..pieces).map(|k| w.rotation.apply(inner(k)));
                push_chain(&mut vertices, &mut known_uv, &mut edges, &metric, [first, last], images);
            }
        }
    }
    // the boundary's and the cut line's edges come first: they must hold
    let essential = edges.len();
    // the creases, resampled on the surface as constraint lines (their ends shared with the
    // boundary's corners and with each other)
    let mut crease_lines = CreaseClearance::new(h);
    if !creases.is_empty() {
        let mut vertex_at: std::collections::HashMap<[u64; 2], usize> =
            (0..vertices.len()).map(|k| (bits(known_uv[k]), k)).collect();
        for chain in creases {
            let points = resample_line(surface, chain, h);
            let mut previous: Option<(usize, DVec2)> = None;
            for (k, uv) in points.iter().enumerate() {
                let p = metric.to_plane(*uv);
                let end = k == 0 || k + 1 == points.len();
                let index = match vertex_at.get(&bits(*uv)) {
                    Some(&i) if end => Some(i),
                    // a crease point the resampled boundary's chords leave outside, or all but on
                    // them, is left out and the crease stops short of it: kept, it would lie
                    // outside the layout, its segment crossing a boundary chord (found by the
                    // `pipeline` fuzz target: a 2 m sphere of eight facets round and ten rings,
                    // cut open pole to pole, whose ring creases end a facet short of the seam,
                    // laid out at 2 m: spade kept the creases and dropped the chords, a hole)
                    _ if !boundary.contains(p) || boundary.is_within_of_boundary(p, CREASE_CLEARANCE * h) => None,
                    _ => {
                        vertices.push(Point2::new(p.x, p.y));
                        known_uv.push(*uv);
                        if end {
                            vertex_at.insert(bits(*uv), vertices.len() - 1);
                        }
                        Some(vertices.len() - 1)
                    }
                };
                if let (Some((a, q)), Some(b)) = (previous, index) {
                    edges.push([a, b]);
                    crease_lines.add(q, p);
                }
                previous = index.map(|i| (i, p));
            }
        }
    }
    let boundary_vertices = vertices.len();
    // the inside: a lattice or the given net, clear of the boundary (and of the cut line and the
    // creases)
    let clear_by = |p: DVec2, uv: DVec2, clearance: f64| -> bool {
        if !boundary.contains(p)
            || boundary.is_within_of_boundary(p, clearance * h)
            || crease_lines.near(p, CLEARANCE * h)
        {
            return false;
        }
        cuts.iter().all(|m| {
            let s = m.side(uv);
            s > 0.0 && p.distance(metric.to_plane(uv - s * m.normal)) >= CLEARANCE * h
        })
    };
    let clear = |p: DVec2, uv: DVec2| clear_by(p, uv, CLEARANCE);
    // with a net, constraint edges also run inside the region, so spade's parity rule for outer
    // faces marks some net faces as outer: that only spares them the refinement (they are sound),
    // and faces are kept by whether their centroid is inside
    let with_net = net.is_some() || !crease_lines.is_empty();
    // the net's points (clear of the boundary) with its edges between kept points as constraints
    let mut net_cells: std::collections::HashMap<(i64, i64), Vec<DVec2>> = std::collections::HashMap::new();
    let cell = |p: DVec2| ((p.x / h).floor() as i64, (p.y / h).floor() as i64);
    if let Some(net) = net {
        let mut index = vec![usize::MAX; net.uvs.len()];
        // points joined to a pinned one (the net's first row off the boundary)
        let mut anchored = vec![false; net.uvs.len()];
        for [a, b] in net.edges {
            let (a, b) = (*a as usize, *b as usize);
            anchored[a] |= net.is_pinned(b);
            anchored[b] |= net.is_pinned(a);
        }
        for (k, uv) in net.uvs.iter().enumerate() {
            let p = metric.to_plane(*uv);
            if net.is_pinned(k) {
                if let Some(v) = pin_vertex.get(&bits(*uv)) {
                    index[k] = *v;
                    net_cells.entry(cell(p)).or_default().push(p);
                }
            } else if clear_by(p, *uv, if anchored[k] { PINNED_CLEARANCE } else { CLEARANCE }) {
                index[k] = vertices.len();
                vertices.push(Point2::new(p.x, p.y));
                known_uv.push(*uv);
                net_cells.entry(cell(p)).or_default().push(p);
            }
        }
        for [a, b] in net.edges {
            let (ka, kb) = (*a as usize, *b as usize);
            let (a, b) = (index[ka], index[kb]);
            // two pinned points are joined by the boundary's own edge
            if a != usize::MAX && b != usize::MAX && !(net.is_pinned(ka) && net.is_pinned(kb)) {
                edges.push([a, b]);
            }
        }
    }
    let near_net = |p: DVec2| {
        let (i, j) = cell(p);
        (-1..=1).any(|di| {
            (-1..=1).any(|dj| {
                net_cells.get(&(i + di, j + dj)).is_some_and(|v| v.iter().any(|q| q.distance(p) < NET_CLEARANCE * h))
            })
        })
    };
    // an equilateral lattice wherever there is no net (everywhere without one)
    {
        let b = boundary.bounds();
        let row = h * 3f64.sqrt() / 2.0;
        let rows = ((b.size().y / row).ceil() as usize) + 1;
        let cols = ((b.size().x / h).ceil() as usize) + 2;
        for j in 0..rows {
            let y = b.min.y + j as f64 * row;
            let shift = if j % 2 == 1 { 0.5 * h } else { 0.0 };
            for i in 0..cols {
                let p = DVec2::new(b.min.x + shift + i as f64 * h, y);
                let uv = metric.to_uv(p);
                if clear(p, uv) && (net_cells.is_empty() || !near_net(p)) {
                    vertices.push(Point2::new(p.x, p.y));
                    known_uv.push(uv);
                }
            }
        }
    }
    let lattice_vertices = vertices.len() - boundary_vertices;
    // with a net, the faces spade spares the refinement may be slivers where the net meets the
    // filling: a point inside the region at a sliver's widest corner is dropped and the rest
    // triangulated again (a few passes at most; without a net the refinement sees every face)
    let mut dropped = vec![false; vertices.len()];
    let mut pass = 0;
    let (cdt_vertices, faces, uvs, kept) = loop {
        let Triangulated { vertices: cdt_vertices, faces, uvs, origin: kept } = triangulate_points(
            &vertices,
            &known_uv,
            (&edges, essential),
            &dropped,
            &tips,
            &boundary,
            &metric,
            options.min_angle_deg,
            with_net,
            h,
        )?;
        pass += 1;
        let mut more = false;
        if with_net && pass < SLIVER_PASSES {
            for f in &faces {
                let corners = f.map(|v| metric.to_plane(uvs[v as usize]));
                let angle = |k: usize| {
                    let (p, q, r) = (corners[k], corners[(k + 1) % 3], corners[(k + 2) % 3]);
                    (q - p).angle_to(r - p).abs()
                };
                let angles = [angle(0), angle(1), angle(2)];
                if angles.iter().fold(f64::MAX, |a, b| a.min(*b)) >= SLIVER_DEG.to_radians() {
                    continue;
                }
                // the widest corner that is not on the boundary (input points only)
                let mut order = [0, 1, 2];
                order.sort_by(|a, b| angles[*b].total_cmp(&angles[*a]));
                if let Some(k) =
                    order.iter().map(|k| kept[f[*k] as usize]).find(|k| *k >= boundary_vertices && *k < vertices.len())
                {
                    more |= !dropped[k];
                    dropped[k] = true;
                }
            }
        }
        if !more {
            break (cdt_vertices, faces, uvs, kept);
        }
    };
    // a vertex the refinement added where it split a cut line's constraint edge comes back through
    // the flattening's inverse a little off the line (0.4 mm on a 100 m half): put onto it
    let mut uvs = uvs;
    let snap = LINE_SNAP * region.bounds().size().max_element();
    for (uv, origin) in uvs.iter_mut().zip(&kept) {
        if *origin != usize::MAX {
            continue;
        }
        if let Some(m) = cuts.iter().find(|m| m.side(*uv).abs() <= snap) {
            *uv -= m.side(*uv) * m.normal;
        }
    }
    let before_refinement = vertices.len() - dropped.iter().filter(|d| **d).count();
    let positions: Vec<DVec3> = {
        use rayon::prelude::*;
        uvs.par_iter().map(|uv| surface.point(*uv)).collect()
    };
    let report = DelaunayReport {
        target_edge_mm: h,
        boundary_vertices,
        lattice_vertices,
        refinement_vertices: cdt_vertices - before_refinement,
        holes: region.hole_count(),
    };
    let on_line: Vec<u8> = uvs
        .iter()
        .map(|uv| match wedge {
            Some(w) => w.side_bits(cuts, *uv, on_line_eps),
            None => (0..cuts.len()).filter(|k| cuts[*k].side(*uv).abs() <= on_line_eps).fold(0u8, |b, k| b | 1 << k),
        })
        .collect();
    // a face with its three corners on one cut line has no inside in the part (a sliver of the
    // line's points that a net's faces, kept by their centroid, let through): dropped
    let flat = |f: &[u32; 3]| f.iter().fold(u8::MAX, |b, v| b & on_line[*v as usize]) != 0;
    if faces.iter().any(flat) {
        let faces: Vec<[u32; 3]> = faces.into_iter().filter(|f| !flat(f)).collect();
        let mesh = Mesh { positions, uvs: Some(uvs), faces };
        let (mesh, kept) = mesh.without_unused_vertices();
        let on_line = kept.iter().map(|v| on_line[*v]).collect();
        return Ok((mesh, report, on_line));
    }
    Ok((Mesh { positions, uvs: Some(uvs), faces }, report, on_line))
}

/// Inserts `centres` (of faces to split) into `cdt` and marks its outer faces again, refining no
/// further.
///
/// # Errors
/// [`DelaunayError::Spade`] when spade refuses a point.
fn insert_centres(
    cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
    centres: Vec<Point2<f64>>,
) -> Result<spade::RefinementResult, DelaunayError> {
    for p in centres {
        cdt.insert(spade::mitigate_underflow(p)).map_err(|e| DelaunayError::Spade(format!("{e:?}")))?;
    }
    Ok(cdt.refine(
        RefinementParameters::<f64>::new()
            .exclude_outer_faces(true)
            .keep_constraint_edges()
            .with_max_additional_vertices(0),
    ))
}

/// The constrained Delaunay triangulation of the points not `dropped` (with the constraint
/// `edges` between them, of which the first `essential` — the boundary's and the cut line's —
/// hold over any that cross them), refined against corners under `min_angle_deg` (faces spade counts as
/// outer are spared; with a net they are kept by their centroid instead), and the faces inside
/// `boundary`: the number of triangulation vertices, the faces, the (u, v) of their vertices,
/// and which input point each vertex is (`usize::MAX` for one the refinement added).
#[allow(clippy::too_many_arguments)]
fn triangulate_points(
    vertices: &[Point2<f64>],
    known_uv: &[DVec2],
    (edges, essential): (&[[usize; 2]], usize),
    dropped: &[bool],
    tips: &[usize],
    boundary: &UvRegion,
    metric: &Flattening,
    min_angle_deg: f64,
    with_net: bool,
    h: f64,
) -> Result<Triangulated, DelaunayError> {
    let mut input: Vec<usize> = Vec::with_capacity(vertices.len());
    let mut at = vec![usize::MAX; vertices.len()];
    for (k, d) in dropped.iter().enumerate() {
        if !d {
            at[k] = input.len();
            input.push(k);
        }
    }
    // (a coordinate within 2^-142 of zero, which spade refuses, is zero: a symmetric half's
    // boundary on the side v = 0 came out at v = 2e-47, rounding from the mirror's affine map)
    let points: Vec<Point2<f64>> = input.iter().map(|k| spade::mitigate_underflow(vertices[*k])).collect();
    let keep = |[a, b]: &[usize; 2]| (!dropped[*a] && !dropped[*b]).then(|| [at[*a], at[*b]]);
    let (firm, loose): (Vec<[usize; 2]>, Vec<[usize; 2]>) =
        (edges[..essential].iter().filter_map(keep).collect(), edges[essential..].iter().filter_map(keep).collect());
    let load = |points: Vec<Point2<f64>>, edges: Vec<[usize; 2]>, conflicts: &mut usize| {
        ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(points, edges, |_| *conflicts += 1)
            .map_err(|e| DelaunayError::Spade(format!("{e:?}")))
    };
    // a net edge that would cross another constraint (a net folding near the boundary) is dropped;
    // spade may drop either of the two, so where a boundary edge lost, the boundary is loaded
    // alone and the other edges added where they fit
    let mut conflicts = 0;
    let mut cdt = load(points.clone(), [firm.as_slice(), &loose].concat(), &mut conflicts)?;
    let handle = spade::handles::FixedVertexHandle::from_index;
    let lost = |cdt: &ConstrainedDelaunayTriangulation<Point2<f64>>| {
        cdt.num_vertices() == points.len() && firm.iter().any(|[a, b]| !cdt.exists_constraint(handle(*a), handle(*b)))
    };
    if conflicts > 0 && lost(&cdt) {
        cdt = load(points.clone(), firm.clone(), &mut conflicts)?;
        for [a, b] in &loose {
            if cdt.can_add_constraint(handle(*a), handle(*b)) {
                cdt.add_constraint(handle(*a), handle(*b));
            }
        }
    }
    let before_refinement = cdt.num_vertices();
    // spade keeps the input order (it would only drop duplicates, which there are none of): the
    // boundary points keep their exact (u, v) on the original loops
    let known = before_refinement == input.len();
    let params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .keep_constraint_edges()
        .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
        .with_max_additional_vertices(before_refinement / 2 + 16);
    let mut result = cdt.refine(params);
    // the (u, v) of a triangulation vertex: an input point's own, else through the flattening
    let uv_of = |k: usize, p: Point2<f64>| match input.get(k).filter(|_| known) {
        Some(s) => known_uv[*s],
        None => metric.to_uv(DVec2::new(p.x, p.y)),
    };
    // the flattening is not linear in (u, v) (arc length along each axis): a triangle wide
    // against a steep change of the parameter speed can come out turned over in (u, v) (found by
    // `nurbs_structured`: a rational bilinear patch, weights 1 and 3). Its centre is inserted,
    // which splits it where the map is closer to linear, a few times at most.
    for _ in 0..UV_FLIP_PASSES {
        let mut excluded = vec![false; cdt.num_all_faces()];
        for f in &result.excluded_faces {
            excluded[f.index()] = true;
        }
        let turned: Vec<Point2<f64>> = cdt
            .inner_faces()
            .filter(|face| {
                let c = face.center();
                let kept = if with_net {
                    boundary.contains(DVec2::new(c.x, c.y)) && face.area() >= 1e-6 * h * h
                } else {
                    !excluded[face.fix().index()]
                };
                let [a, b, c] = face.vertices().map(|v| uv_of(v.fix().index(), v.position()));
                kept && (b - a).perp_dot(c - a) <= 0.0
            })
            .map(|face| face.center())
            .collect();
        if turned.is_empty() {
            break;
        }
        result = insert_centres(&mut cdt, turned)?;
    }
    // a slit's tip with fewer than three panels: welded, its sides close the panels into a fan of
    // two, one triangle twice (found by the `pipeline` fuzz target: a sphere of 23 vertices cut
    // open pole to pole, at 1 m). Each of its panels is split at its centre.
    if known {
        let mut excluded = vec![false; cdt.num_all_faces()];
        for f in &result.excluded_faces {
            excluded[f.index()] = true;
        }
        let kept = |face: spade::handles::FaceHandle<'_, spade::handles::InnerTag, _, _, _, _>| {
            let c = face.center();
            if with_net {
                boundary.contains(DVec2::new(c.x, c.y)) && face.area() >= 1e-6 * h * h
            } else {
                !excluded[face.fix().index()]
            }
        };
        let centres: Vec<Point2<f64>> = tips
            .iter()
            .filter(|t| !dropped[**t])
            .flat_map(|t| {
                let v = cdt.vertex(spade::handles::FixedVertexHandle::from_index(at[*t]));
                let around: Vec<Point2<f64>> = v
                    .out_edges()
                    .filter_map(|e| e.face().as_inner())
                    .filter(|f| kept(*f))
                    .map(|f| f.center())
                    .collect();
                if around.len() < 3 {
                    around
                } else {
                    Vec::new()
                }
            })
            .collect();
        if !centres.is_empty() {
            result = insert_centres(&mut cdt, centres)?;
        }
    }
    let mut excluded = vec![false; cdt.num_all_faces()];
    for f in &result.excluded_faces {
        excluded[f.index()] = true;
    }
    let mut index = vec![u32::MAX; cdt.num_vertices()];
    let mut uvs = Vec::with_capacity(cdt.num_vertices());
    let mut origin = Vec::with_capacity(cdt.num_vertices());
    let mut faces = Vec::with_capacity(cdt.num_inner_faces());
    for face in cdt.inner_faces() {
        // (the hull's slivers of collinear boundary points have no area and a centroid on the
        // boundary: dropped too)
        let outside = with_net && {
            let c = face.center();
            let area = face.area();
            !boundary.contains(DVec2::new(c.x, c.y)) || area < 1e-6 * h * h
        };
        if (!with_net && excluded[face.fix().index()]) || outside {
            continue;
        }
        let corners = face.vertices().map(|v| {
            let k = v.fix().index();
            if index[k] == u32::MAX {
                index[k] = uvs.len() as u32;
                let source = if known { input.get(k).copied() } else { None };
                uvs.push(uv_of(k, v.position()));
                origin.push(source.unwrap_or(usize::MAX));
            }
            index[k]
        });
        faces.push(corners);
    }
    Ok(Triangulated { vertices: cdt.num_vertices(), faces, uvs, origin })
}

/// Adds `points` (in (u, v)) as vertices and the chain of constraint edges from vertex `ends[0]`
/// through them to `ends[1]`.
fn push_chain(
    vertices: &mut Vec<Point2<f64>>,
    known_uv: &mut Vec<DVec2>,
    edges: &mut Vec<[usize; 2]>,
    metric: &Flattening,
    [first, last]: [usize; 2],
    points: impl Iterator<Item = DVec2>,
) {
    let mut previous = first;
    for uv in points {
        let p = metric.to_plane(uv);
        vertices.push(Point2::new(p.x, p.y));
        known_uv.push(uv);
        edges.push([previous, vertices.len() - 1]);
        previous = vertices.len() - 1;
    }
    edges.push([previous, last]);
}

/// What [`triangulate_points`] made: the number of triangulation vertices, the faces kept, the
/// (u, v) of their vertices and which input point each is (`usize::MAX`: added by the refinement).
struct Triangulated {
    vertices: usize,
    faces: Vec<[u32; 3]>,
    uvs: Vec<DVec2>,
    origin: Vec<usize>,
}

/// `lp` with its crossings of `mirror`'s fixed line inserted, and which points are kept as
/// corners by the resampling: those on the line, and those `forced` already.
fn insert_crossings(lp: &[DVec2], forced: &[bool], mirror: &UvLine, eps: f64) -> (Vec<DVec2>, Vec<bool>) {
    let mut points = Vec::with_capacity(lp.len() + 4);
    let mut on = Vec::with_capacity(lp.len() + 4);
    for k in 0..lp.len() {
        let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
        let (sa, sb) = (mirror.side(a), mirror.side(b));
        points.push(a);
        on.push(forced[k] || sa.abs() <= eps);
        if (sa > eps && sb < -eps) || (sa < -eps && sb > eps) {
            let q = a.lerp(b, sa / (sa - sb));
            // exactly on the line
            points.push(q - mirror.side(q) * mirror.normal);
            on.push(true);
        }
    }
    (points, on)
}

/// A vertex the refinement added this close to a cut line (a share of the region's size in
/// (u, v); the lattice keeps 0.6 of an edge from it) lies on it.
const LINE_SNAP: f64 = 1e-6;

/// Rounds of splitting the triangles turned over in (u, v) by the flattening's curvature.
const UV_FLIP_PASSES: usize = 4;

/// With a net, faces with a corner under this (degrees) lose a point and are triangulated again,
/// at most this many times.
const SLIVER_DEG: f64 = 20.0;
const SLIVER_PASSES: usize = 4;

/// Lattice points closer to the boundary than this fraction of the edge length are dropped.
const CLEARANCE: f64 = 0.6;

/// Crease points closer to the resampled boundary than this fraction of the edge length (and
/// not on it) are dropped.
const CREASE_CLEARANCE: f64 = 0.25;

/// Lattice points filling where a net did not reach keep this fraction of the edge length from
/// its nodes.
const NET_CLEARANCE: f64 = 0.75;

/// A net's points joined by an edge to one pinned on the boundary keep this fraction of the edge
/// length from the boundary (their own edges to the boundary make the panels there).
const PINNED_CLEARANCE: f64 = 0.25;

/// Corners sharper than this turn (degrees) are kept when a boundary loop is resampled.
pub(crate) const CORNER_DEG: f64 = 25.0;

/// The flattening of the (u, v) plane: per-axis mean arc length, then a linear map.
struct Flattening {
    /// Parameter values of the samples along u, and the mean arc length from the first one.
    u_at: Vec<f64>,
    u_len: Vec<f64>,
    v_at: Vec<f64>,
    v_len: Vec<f64>,
    /// Upper-triangular factor [[a, b], [0, c]] of the mean remaining metric.
    a: f64,
    b: f64,
    c: f64,
    /// Surface area per unit of (u, v) area, on average.
    area_scale: f64,
}

/// Samples per axis of the flattening.
const SAMPLES: usize = 64;

impl Flattening {
    fn of(surface: &dyn ReferenceSurface, region: &UvRegion) -> Result<Self, DelaunayError> {
        let bounds = region.bounds();
        let size = bounds.size();
        let at = |i: usize, lo: f64, d: f64| lo + d * (i as f64 + 0.5) / SAMPLES as f64;
        let mut frames = Vec::with_capacity(SAMPLES * SAMPLES);
        for j in 0..SAMPLES {
            for i in 0..SAMPLES {
                let uv = DVec2::new(at(i, bounds.min.x, size.x), at(j, bounds.min.y, size.y));
                let (_, du, dv) = surface.jacobian(uv);
                frames.push((du, dv, region.contains(uv)));
            }
        }
        // parameter speed per column and per row (over the samples inside, or all of them)
        let speed = |along_u: bool, k: usize| -> f64 {
            let pick = |m: usize| if along_u { frames[m * SAMPLES + k] } else { frames[k * SAMPLES + m] };
            let mean = |inside_only: bool| {
                let (sum, n) = (0..SAMPLES)
                    .map(pick)
                    .filter(|f| f.2 || !inside_only)
                    .fold((0.0, 0), |(s, n), f| (s + if along_u { f.0.length() } else { f.1.length() }, n + 1));
                (n > 0).then(|| sum / n as f64)
            };
            mean(true).or_else(|| mean(false)).unwrap_or(0.0)
        };
        let speeds_u: Vec<f64> = (0..SAMPLES).map(|k| speed(true, k)).collect();
        let speeds_v: Vec<f64> = (0..SAMPLES).map(|k| speed(false, k)).collect();
        let floor = |s: &[f64]| 1e-9 * s.iter().sum::<f64>() / s.len() as f64;
        let cumulative = |speeds: &[f64], lo: f64, d: f64| -> Option<(Vec<f64>, Vec<f64>)> {
            let f = floor(speeds);
            if !(f.is_finite() && f > 0.0) {
                return None;
            }
            let step = d / SAMPLES as f64;
            let mut at = vec![lo];
            let mut len = vec![0.0];
            for (k, s) in speeds.iter().enumerate() {
                at.push(lo + step * (k + 1) as f64);
                len.push(len[k] + s.max(f) * step);
            }
            Some((at, len))
        };
        let (u_at, u_len) = cumulative(&speeds_u, bounds.min.x, size.x).ok_or(DelaunayError::DegenerateMetric)?;
        let (v_at, v_len) = cumulative(&speeds_v, bounds.min.y, size.y).ok_or(DelaunayError::DegenerateMetric)?;
        // the metric left after the reparametrisation
        let (mut g00, mut g01, mut g11, mut n) = (0.0, 0.0, 0.0, 0.0);
        let (mut area, mut count) = (0.0, 0.0);
        for j in 0..SAMPLES {
            for i in 0..SAMPLES {
                let (du, dv, inside) = frames[j * SAMPLES + i];
                area += du.cross(dv).length();
                count += 1.0;
                if !inside {
                    continue;
                }
                let (su, sv) = (speeds_u[i].max(floor(&speeds_u)), speeds_v[j].max(floor(&speeds_v)));
                let (a, b) = (du / su, dv / sv);
                g00 += a.dot(a);
                g01 += a.dot(b);
                g11 += b.dot(b);
                n += 1.0;
            }
        }
        let (g00, g01, g11) = if n > 0.0 { (g00 / n, g01 / n, g11 / n) } else { (1.0, 0.0, 1.0) };
        let a = g00.sqrt();
        let b = g01 / a;
        let c2 = g11 - b * b;
        if !(a.is_finite() && a > 0.0 && c2.is_finite() && c2 > 0.0) {
            return Err(DelaunayError::DegenerateMetric);
        }
        Ok(Self { u_at, u_len, v_at, v_len, a, b, c: c2.sqrt(), area_scale: area / count })
    }

    fn to_plane(&self, uv: DVec2) -> DVec2 {
        let s = DVec2::new(interpolate(&self.u_at, &self.u_len, uv.x), interpolate(&self.v_at, &self.v_len, uv.y));
        DVec2::new(self.a * s.x + self.b * s.y, self.c * s.y)
    }

    fn to_uv(&self, p: DVec2) -> DVec2 {
        let y = p.y / self.c;
        let x = (p.x - self.b * y) / self.a;
        DVec2::new(interpolate(&self.u_len, &self.u_at, x), interpolate(&self.v_len, &self.v_at, y))
    }
}

/// Piecewise-linear interpolation of the increasing table `xs → ys`, extended linearly past its
/// ends.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    let k = xs.partition_point(|v| *v <= x).clamp(1, n - 1);
    let (x0, x1, y0, y1) = (xs[k - 1], xs[k], ys[k - 1], ys[k]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// Resamples an open (u, v) polyline (a closed one ends where it starts) at about spacing `h`
/// measured on the surface (chords between its lifted points), ends kept: the points in (u, v),
/// on the polyline.
fn resample_line(surface: &dyn ReferenceSurface, line: &[DVec2], h: f64) -> Vec<DVec2> {
    let lifted: Vec<DVec3> = line.iter().map(|uv| surface.point(*uv)).collect();
    let seg_len: Vec<f64> = lifted.windows(2).map(|w| w[0].distance(w[1])).collect();
    let length: f64 = seg_len.iter().sum();
    let closed = line.len() > 2 && line[0] == line[line.len() - 1];
    let pieces = ((length / h).round() as usize).max(if closed { 3 } else { 1 });
    let step = length / pieces as f64;
    let mut out = vec![line[0]];
    let (mut next, mut walked) = (step, 0.0);
    for (i, l) in seg_len.iter().enumerate() {
        while next < walked + l && next < length - 0.5 * step {
            let t = if *l > 0.0 { (next - walked) / l } else { 0.0 };
            out.push(line[i].lerp(line[i + 1], t));
            next += step;
        }
        walked += l;
    }
    out.push(line[line.len() - 1]);
    out
}

/// The crease lines' segments in the flattened plane, in a hash of cells of the edge length, for
/// keeping the filling clear of them.
struct CreaseClearance {
    cell: f64,
    segments: Vec<[DVec2; 2]>,
    cells: std::collections::HashMap<(i64, i64), Vec<u32>>,
}

impl CreaseClearance {
    fn new(h: f64) -> Self {
        Self { cell: h, segments: Vec::new(), cells: std::collections::HashMap::new() }
    }

    fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    fn add(&mut self, a: DVec2, b: DVec2) {
        let k = self.segments.len() as u32;
        self.segments.push([a, b]);
        let (lo, hi) = (self.key(a.min(b)), self.key(a.max(b)));
        for i in lo.0..=hi.0 {
            for j in lo.1..=hi.1 {
                self.cells.entry((i, j)).or_default().push(k);
            }
        }
    }

    /// Whether `p` is within `radius` (at most the cell size) of a segment.
    fn near(&self, p: DVec2, radius: f64) -> bool {
        if self.segments.is_empty() {
            return false;
        }
        let (i, j) = self.key(p);
        (-1..=1).any(|di| {
            (-1..=1).any(|dj| {
                self.cells.get(&(i + di, j + dj)).is_some_and(|list| {
                    list.iter().any(|s| {
                        let [a, b] = self.segments[*s as usize];
                        let d = b - a;
                        let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
                        p.distance(a + d * t) < radius
                    })
                })
            })
        })
    }
}

/// Which points of each of `region`'s loops are corners, as the boundary's resampling keeps them
/// (see [`loop_corners`]).
///
/// # Errors
/// [`DelaunayError`] where the region cannot be flattened.
pub(crate) fn boundary_corners(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
) -> Result<Vec<Vec<bool>>, DelaunayError> {
    let metric = Flattening::of(surface, region)?;
    let forced: Vec<Vec<bool>> = region.loops().iter().map(|lp| vec![false; lp.len()]).collect();
    Ok(loop_corners(surface, &metric, region.loops(), &forced))
}

/// The points of every loop that are corners: where the loop turns by more than [`CORNER_DEG`]
/// in the flattened plane, or `forced`. On a seam the surface was cut open along, a strand's
/// ends are corners, and a point inside a strand is one exactly when its copy on the strand's
/// other side is (where either turns), so the two sides are resampled alike.
fn loop_corners(
    surface: &dyn ReferenceSurface,
    metric: &Flattening,
    loops: &[Vec<DVec2>],
    forced: &[Vec<bool>],
) -> Vec<Vec<bool>> {
    let cos_corner = CORNER_DEG.to_radians().cos();
    let turns = |lp: &[DVec2], k: usize| {
        let n = lp.len();
        let (p, q, r) =
            (metric.to_plane(lp[(k + n - 1) % n]), metric.to_plane(lp[k]), metric.to_plane(lp[(k + 1) % n]));
        (q - p).normalize_or_zero().dot((r - q).normalize_or_zero()) < cos_corner
    };
    let roles: Vec<Vec<Option<SeamRole>>> =
        loops.iter().map(|lp| lp.iter().map(|uv| surface.seam_role(*uv)).collect()).collect();
    let mut strand_corners = std::collections::HashSet::new();
    for ((lp, r), f) in loops.iter().zip(&roles).zip(forced) {
        let forced_at = |k: usize| f[k];
        for k in 0..lp.len() {
            if let Some(SeamRole::Run(key)) = r[k] {
                if forced_at(k) || turns(lp, k) {
                    strand_corners.insert(key);
                }
            }
        }
    }
    loops
        .iter()
        .zip(&roles)
        .zip(forced)
        .map(|((lp, r), f)| {
            (0..lp.len())
                .map(|k| {
                    f[k] || match r[k] {
                        None => turns(lp, k),
                        Some(SeamRole::End) => true,
                        Some(SeamRole::Run(key)) => strand_corners.contains(&key),
                    }
                })
                .collect()
        })
        .collect()
}

/// Resamples a closed (u, v) polyline at spacing `h` measured on the surface (chords between
/// lifted loop points), keeping the `corner` points; returns each new point in (u, v) — on the
/// original polyline — and in the flattened plane.
fn resample_loop(
    surface: &dyn ReferenceSurface,
    metric: &Flattening,
    lp: &[DVec2],
    corner: &[bool],
    h: f64,
) -> Vec<(DVec2, DVec2)> {
    let n = lp.len();
    let plane: Vec<DVec2> = lp.iter().map(|p| metric.to_plane(*p)).collect();
    let lifted: Vec<DVec3> = lp.iter().map(|p| surface.point(*p)).collect();
    let seg_len: Vec<f64> = (0..n).map(|k| lifted[k].distance(lifted[(k + 1) % n])).collect();
    let mut corners: Vec<usize> = (0..n).filter(|&k| corner[k]).collect();
    if corners.is_empty() {
        corners.push(0);
    }
    // arcs between consecutive corners, with the number of segments of each
    let arcs: Vec<(usize, usize, f64)> = (0..corners.len())
        .map(|c| {
            let (start, end) = (corners[c], corners[(c + 1) % corners.len()]);
            let count = if end > start { end - start } else { end + n - start };
            let length: f64 = (0..count).map(|k| seg_len[(start + k) % n]).sum();
            (start, count, length)
        })
        .collect();
    let mut pieces: Vec<usize> = arcs.iter().map(|a| ((a.2 / h).round() as usize).max(1)).collect();
    while pieces.iter().sum::<usize>() < 3 {
        let longest = (0..arcs.len())
            .max_by(|a, b| (arcs[*a].2 / pieces[*a] as f64).total_cmp(&(arcs[*b].2 / pieces[*b] as f64)));
        pieces[longest.unwrap_or(0)] += 1;
    }
    let mut out = Vec::new();
    for (&(start, count, length), &m) in arcs.iter().zip(&pieces) {
        out.push((lp[start], plane[start]));
        // walk the arc, dropping a point every length / m
        let step = length / m as f64;
        let mut next = step;
        let mut walked = 0.0;
        for k in 0..count {
            let i = (start + k) % n;
            let l = seg_len[i];
            while next < walked + l && next < length - 0.5 * step {
                let t = if l > 0.0 { (next - walked) / l } else { 0.0 };
                let uv = lp[i].lerp(lp[(i + 1) % n], t);
                out.push((uv, metric.to_plane(uv)));
                next += step;
            }
            walked += l;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::EdgeStats;
    use crate::geometry::shapes;

    #[test]
    fn a_disc_with_a_hole_on_the_saddle_keeps_its_hole_and_the_edge_length() {
        let s = shapes::saddle();
        let (lo, hi) = s.domain();
        let c = (lo + hi) * 0.5;
        let r = (hi - lo) * 0.2;
        let hole: Vec<DVec2> = (0..48)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 48.0;
                c + r * DVec2::new(t.cos(), t.sin())
            })
            .collect();
        let outer = vec![lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        let region = UvRegion::new(vec![outer, hole]).unwrap();
        let (m, report) =
            delaunay(&s, &region, &DelaunayOptions { edge_length_mm: 1_000.0, ..Default::default() }).unwrap();
        assert!(m.validate().is_empty(), "{:?}", &m.validate()[..3.min(m.validate().len())]);
        let topo = m.topology();
        assert_eq!(topo.boundary_loops.len(), 2, "one outer loop and one hole");
        assert_eq!(report.holes, 1);
        // on the surface exactly
        for (p, uv) in m.positions.iter().zip(m.uvs.as_ref().unwrap()) {
            assert!(p.distance(s.point(*uv)) < 1e-9);
        }
        // every vertex inside the region or on its boundary (none in the hole)
        for uv in m.uvs.as_ref().unwrap() {
            assert!(region.contains(*uv) || region.nearest_boundary_point(*uv).distance < 1e-9, "{uv}");
        }
        let lengths = topo.edge_lengths(&m);
        let within = lengths.iter().filter(|l| (**l - 1_000.0).abs() <= 250.0).count();
        let stats = EdgeStats::of(&lengths);
        assert!(within as f64 >= 0.9 * lengths.len() as f64, "{within} of {} within ±25%: {stats:?}", lengths.len());
    }
}
