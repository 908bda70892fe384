//! A designer's triangle mesh as a reference surface.
//!
//! The mesh is flattened once ([`parametrise`]); a point at (u, v) is then found by locating the
//! (u, v) triangle that holds it and interpolating its corners barycentrically, so lifted points
//! lie exactly on the source mesh. Location goes through a uniform grid of the (u, v) triangles —
//! a constant-time lookup per query on average, stateless and therefore safe to run for every
//! node in parallel. The closest point to a 3D point is a BVH query on the source triangles
//! (parry's `TriMesh`), mapped back to (u, v) through the same barycentric coordinates.

use glam::{DVec2, DVec3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{TriMesh, Triangle};

use std::collections::HashMap;

use super::cut::{CutMode, CutReport, SeamRole};
use super::mesh::Mesh;
use super::nurbs::ClosestPoint;
use super::param::{cut_to_disc, parametrise_with, ParametrisationError, ParametrisationReport};
use super::region::UvRegion;
use super::surface::{ReferenceSurface, UvRect};
use super::uv_grid::UvGrid;

/// A triangle mesh with a (u, v) parametrisation.
pub struct MeshSurface {
    mesh: Mesh,
    uvs: Vec<DVec2>,
    region: UvRegion,
    /// ∂P/∂u and ∂P/∂v of every (u, v) triangle (the map is linear on each).
    frames: Vec<(DVec3, DVec3)>,
    locator: UvGrid,
    bvh: TriMesh,
    report: ParametrisationReport,
    /// The seam the mesh was cut open along (`--cut auto`), and the seam role of each boundary
    /// vertex by its exact (u, v).
    seam: Option<(CutReport, HashMap<[u64; 2], SeamRole>)>,
    /// With a seam: each face's neighbours across its edges (`u32::MAX` on the boundary).
    faces_around: Option<Vec<[u32; 3]>>,
    /// The mesh's creases (interior edges whose faces meet at more than [`CREASE_DEG`]) as
    /// (u, v) polylines, and a grid of their segments for [`ReferenceSurface::on_crease`].
    creases: Vec<Vec<DVec2>>,
    crease_grid: Option<UvGrid>,
    crease_segments: Vec<[DVec2; 2]>,
}

/// An interior edge whose faces meet at more than this (degrees) is a crease the layouts follow:
/// a designer's smooth surface is faceted at a few degrees an edge, a ridge or a fold is sharp.
pub const CREASE_DEG: f64 = 30.0;

/// The creases of `mesh`: chains of interior edges sharper than [`CREASE_DEG`], each from a
/// vertex where creases end, branch or meet the boundary to the next (a closed loop of creases
/// from its lowest vertex round to it again), as vertex lists.
fn crease_chains(mesh: &Mesh) -> Vec<Vec<u32>> {
    let topo = mesh.topology();
    let cos_crease = CREASE_DEG.to_radians().cos();
    let sharp: Vec<bool> = (0..topo.edges.len())
        .map(|e| {
            let [f, g] = topo.edge_faces[e];
            g != crate::geometry::NO_FACE && mesh.face_normal(f as usize).dot(mesh.face_normal(g as usize)) < cos_crease
        })
        .collect();
    let degree: Vec<usize> =
        (0..mesh.vertex_count()).map(|v| topo.vertex_edges(v).iter().filter(|e| sharp[**e as usize]).count()).collect();
    let is_end = |v: usize| degree[v] != 2 || topo.is_boundary_vertex[v];
    let mut used = vec![false; topo.edges.len()];
    let mut chains = Vec::new();
    let walk = |start: usize, first: u32, used: &mut Vec<bool>| {
        let mut chain = vec![start as u32];
        let (mut v, mut e) = (start, first);
        loop {
            used[e as usize] = true;
            let w = topo.other(e, v as u32) as usize;
            chain.push(w as u32);
            if is_end(w) || w == start {
                break;
            }
            let Some(&next) = topo.vertex_edges(w).iter().find(|x| sharp[**x as usize] && !used[**x as usize]) else {
                break;
            };
            (v, e) = (w, next);
        }
        chain
    };
    for v in (0..mesh.vertex_count()).filter(|v| degree[*v] > 0 && is_end(*v)) {
        for &e in topo.vertex_edges(v) {
            if sharp[e as usize] && !used[e as usize] {
                chains.push(walk(v, e, &mut used));
            }
        }
    }
    // closed loops of creases
    for e in 0..topo.edges.len() {
        if sharp[e] && !used[e] {
            let v = topo.edges[e][0] as usize;
            chains.push(walk(v, e as u32, &mut used));
        }
    }
    chains
}

impl std::fmt::Debug for MeshSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshSurface")
            .field("vertices", &self.mesh.vertex_count())
            .field("faces", &self.mesh.faces.len())
            .field("parametrisation", &self.report)
            .finish()
    }
}

impl MeshSurface {
    /// Flattens `mesh` and builds its lookup structures.
    ///
    /// # Errors
    /// [`ParametrisationError`] when the mesh is not a disc (with holes) or cannot be flattened.
    pub fn new(mesh: Mesh) -> Result<Self, ParametrisationError> {
        Self::with_cut(mesh, CutMode::None)
    }

    /// As [`Self::new`]; with [`CutMode::Auto`] a closed mesh, or one with handles, is first cut
    /// open into a disc along a seam ([`cut_to_disc`]).
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn with_cut(mesh: Mesh, mode: CutMode) -> Result<Self, ParametrisationError> {
        let mesh = Mesh { uvs: None, ..mesh }.without_unused_vertices().0;
        let (mesh, cut) = match mode {
            CutMode::None => (mesh, None),
            CutMode::Auto => match cut_to_disc(&mesh)? {
                Some(cut) => (cut.mesh.clone(), Some(cut)),
                None => (mesh, None),
            },
        };
        let p = parametrise_with(&mesh, cut.is_some())?;
        let seam = cut.map(|c| {
            let roles = c
                .roles
                .iter()
                .enumerate()
                .filter_map(|(v, r)| r.map(|r| ([p.uvs[v].x.to_bits(), p.uvs[v].y.to_bits()], r)))
                .collect();
            (c.report, roles)
        });
        let frames = mesh
            .faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| mesh.positions[v as usize]);
                let [ua, ub, uc] = f.map(|v| p.uvs[v as usize]);
                let (e1, e2) = (ub - ua, uc - ua);
                let det = e1.perp_dot(e2);
                // [du dv] · [e1 e2] = [b − a, c − a]
                let (pa, pb) = (b - a, c - a);
                let du = (pa * e2.y - pb * e1.y) / det;
                let dv = (pb * e1.x - pa * e2.x) / det;
                (du, dv)
            })
            .collect();
        let boxes: Vec<_> = mesh
            .faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| p.uvs[v as usize]);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        // about one triangle per cell
        let locator = UvGrid::with_cell_count(p.region.bounds(), mesh.faces.len(), &boxes);
        let bvh = TriMesh::new(mesh.positions.clone(), mesh.faces.clone())
            .map_err(|e| ParametrisationError::Defects(format!("{e:?}")))?;
        // with a seam, closest points follow their hints across the faces (see closest_point)
        let faces_around = seam.as_ref().map(|_| {
            let t = mesh.topology();
            let around = t
                .face_edges
                .iter()
                .enumerate()
                .map(|(f, es)| {
                    es.map(|e| {
                        let [a, b] = t.edge_faces[e as usize];
                        if a as usize == f {
                            b
                        } else {
                            a
                        }
                    })
                })
                .collect();
            around
        });
        let creases: Vec<Vec<DVec2>> =
            crease_chains(&mesh).iter().map(|chain| chain.iter().map(|v| p.uvs[*v as usize]).collect()).collect();
        let crease_segments: Vec<[DVec2; 2]> =
            creases.iter().flat_map(|c| c.windows(2).map(|w| [w[0], w[1]])).collect();
        let crease_grid = (!crease_segments.is_empty()).then(|| {
            let boxes: Vec<_> = crease_segments.iter().map(|[a, b]| (a.min(*b), a.max(*b))).collect();
            UvGrid::with_cell_count(p.region.bounds(), crease_segments.len(), &boxes)
        });
        Ok(Self {
            mesh,
            uvs: p.uvs,
            region: p.region,
            frames,
            locator,
            bvh,
            report: p.report,
            seam,
            faces_around,
            creases,
            crease_grid,
            crease_segments,
        })
    }

    /// The source mesh (without parameters).
    pub fn source(&self) -> &Mesh {
        &self.mesh
    }

    /// (u, v) of every source vertex.
    pub fn source_uvs(&self) -> &[DVec2] {
        &self.uvs
    }

    /// How the mesh was flattened.
    pub fn report(&self) -> &ParametrisationReport {
        &self.report
    }

    /// The seam the mesh was cut open along, when it was.
    pub fn cut_report(&self) -> Option<&CutReport> {
        self.seam.as_ref().map(|s| &s.0)
    }

    /// The source mesh with its (u, v) parameters, for keeping the designer's triangulation.
    pub fn source_with_uvs(&self) -> Mesh {
        Mesh { uvs: Some(self.uvs.clone()), ..self.mesh.clone() }
    }

    /// The source triangle holding `uv` (or nearest to it) and the barycentric coordinates of
    /// `uv` in it, clamped into the triangle.
    pub fn locate(&self, uv: DVec2) -> (usize, [f64; 3]) {
        let tri = |f: u32| self.mesh.faces[f as usize].map(|v| self.uvs[v as usize]);
        let g = &self.locator;
        let centre = g.cell_of(uv);
        let mut best: Option<(f64, usize)> = None;
        for r in 0..=g.ring_count() {
            // a triangle holding the point first (the common case), distances only without one
            for (i, j) in g.ring(centre, r) {
                for &f in g.items(i, j) {
                    let b = barycentric(tri(f), uv);
                    if b.iter().all(|x| *x >= 0.0) {
                        return (f as usize, b);
                    }
                }
            }
            for (i, j) in g.ring(centre, r) {
                for &f in g.items(i, j) {
                    let d = clamped_distance(tri(f), uv);
                    if best.is_none_or(|(bd, bf)| d < bd || (d == bd && (f as usize) < bf)) {
                        best = Some((d, f as usize));
                    }
                }
            }
            // a triangle in a further ring is farther than the best one found
            if best.is_some_and(|(d, _)| d <= g.ring_clearance(r)) {
                break;
            }
        }
        let (_, f) = best.expect("a mesh surface has triangles");
        let t = tri(f as u32);
        (f, barycentric(t, closest_in_triangle(t, uv)).map(|x| x.max(0.0)))
    }

    fn lift(&self, f: usize, b: [f64; 3]) -> DVec3 {
        let [p, q, r] = self.mesh.faces[f].map(|v| self.mesh.positions[v as usize]);
        p * b[0] + q * b[1] + r * b[2]
    }
}

impl ReferenceSurface for MeshSurface {
    fn domain(&self) -> UvRect {
        self.region.bounds()
    }

    fn point(&self, uv: DVec2) -> DVec3 {
        let (f, b) = self.locate(uv);
        self.lift(f, b)
    }

    fn jacobian(&self, uv: DVec2) -> (DVec3, DVec3, DVec3) {
        let (f, b) = self.locate(uv);
        let (du, dv) = self.frames[f];
        (self.lift(f, b), du, dv)
    }

    fn jacobian_cached(&self, uv: DVec2, cache: &mut u32) -> (DVec3, DVec3, DVec3) {
        // strictly inside the cached triangle: no other triangle holds the point, so the grid
        // would find this one too
        if let Some(face) = self.mesh.faces.get(*cache as usize) {
            let b = barycentric(face.map(|v| self.uvs[v as usize]), uv);
            if b.iter().all(|x| *x > 0.0) {
                let f = *cache as usize;
                let (du, dv) = self.frames[f];
                return (self.lift(f, b), du, dv);
            }
        }
        let (f, b) = self.locate(uv);
        *cache = f as u32;
        let (du, dv) = self.frames[f];
        (self.lift(f, b), du, dv)
    }

    fn clamp_to_domain_cached(&self, uv: DVec2, cache: u32) -> DVec2 {
        // strictly inside a triangle of the flattened mesh is inside the region it bounds
        if let Some(face) = self.mesh.faces.get(cache as usize) {
            if barycentric(face.map(|v| self.uvs[v as usize]), uv).iter().all(|x| *x > 0.0) {
                return uv;
            }
        }
        self.clamp_to_domain(uv)
    }

    /// The closest point of the whole mesh (a BVH query). On a mesh cut open along a seam, a
    /// point near the seam may be closest to a triangle on its far side, whose (u, v) lie across
    /// the domain: given a hint, unless that triangle is the hint's or next to it, the point is
    /// instead the closest within the basin of the hint — triangles visited from the hint's
    /// across their edges (never across the seam), nearest first, until none left to visit is
    /// nearer than the best found. (A node's (u, v) so stays on its side of the seam.)
    fn closest_point(&self, target: DVec3, hint: Option<DVec2>) -> ClosestPoint {
        let (proj, (f, _)) = self.bvh.project_local_point_and_get_location(target, false);
        let global = self.on_face(f as usize, proj.point, target);
        let (Some(hint), Some(around)) = (hint, &self.faces_around) else { return global };
        let start = self.locate(hint).0;
        if start == f as usize || around[start].contains(&f) {
            global
        } else {
            self.closest_near(target, start, around)
        }
    }

    fn region(&self) -> Option<&UvRegion> {
        Some(&self.region)
    }

    fn creases(&self) -> &[Vec<DVec2>] {
        &self.creases
    }

    fn vertex_samples(&self) -> Option<Vec<(DVec2, DVec3, f64)>> {
        let mut area = vec![0.0; self.mesh.positions.len()];
        for f in &self.mesh.faces {
            let [p, q, r] = f.map(|v| self.mesh.positions[v as usize]);
            let third = (q - p).cross(r - p).length() / 6.0;
            for v in f {
                area[*v as usize] += third;
            }
        }
        Some(self.uvs.iter().zip(&self.mesh.positions).zip(area).map(|((uv, p), a)| (*uv, *p, a)).collect())
    }

    fn on_crease(&self, uv: DVec2) -> bool {
        let Some(grid) = &self.crease_grid else { return false };
        let eps = 1e-9 * self.region.bounds().size().max_element();
        let (i, j) = grid.cell_of(uv);
        grid.items(i, j).iter().any(|&s| {
            let [a, b] = self.crease_segments[s as usize];
            let d = b - a;
            let t = ((uv - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
            uv.distance(a + d * t) <= eps
        })
    }

    fn seam_role(&self, uv: DVec2) -> Option<SeamRole> {
        self.seam.as_ref().and_then(|(_, roles)| roles.get(&[uv.x.to_bits(), uv.y.to_bits()]).copied())
    }
}

impl MeshSurface {
    /// The closest point of a point `point` on face `f` to `target`.
    fn on_face(&self, f: usize, point: DVec3, target: DVec3) -> ClosestPoint {
        let [p, q, r] = self.mesh.faces[f].map(|v| self.mesh.positions[v as usize]);
        let b = barycentric_3d([p, q, r], point);
        let [a, bb, c] = self.mesh.faces[f].map(|v| self.uvs[v as usize]);
        let uv = a * b[0] + bb * b[1] + c * b[2];
        ClosestPoint { uv, point, distance: point.distance(target) }
    }

    /// The closest point to `target` in the basin of face `start`: faces visited across their
    /// edges nearest first, until every face left to visit is farther than the best found.
    fn closest_near(&self, target: DVec3, start: usize, around: &[[u32; 3]]) -> ClosestPoint {
        use std::cmp::Reverse;
        use std::collections::{BinaryHeap, HashSet};
        let project = |f: usize| {
            let [p, q, r] = self.mesh.faces[f].map(|v| self.mesh.positions[v as usize]);
            let point = Triangle::new(p, q, r).project_local_point(target, false).point;
            (point.distance(target), point)
        };
        let (d0, p0) = project(start);
        let mut best = (d0, start, p0);
        let mut seen = HashSet::from([start]);
        let mut heap = BinaryHeap::from([Reverse((d0.to_bits(), start))]);
        while let Some(Reverse((bits, f))) = heap.pop() {
            if f64::from_bits(bits) > best.0 {
                break;
            }
            for &g in &around[f] {
                if g == u32::MAX || !seen.insert(g as usize) {
                    continue;
                }
                let (d, point) = project(g as usize);
                if d < best.0 || (d == best.0 && (g as usize) < best.1) {
                    best = (d, g as usize, point);
                }
                heap.push(Reverse((d.to_bits(), g as usize)));
            }
        }
        self.on_face(best.1, best.2, target)
    }
}

/// Barycentric coordinates of `p` in the (u, v) triangle `t`.
pub(crate) fn barycentric(t: [DVec2; 3], p: DVec2) -> [f64; 3] {
    let (e1, e2, d) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let det = e1.perp_dot(e2);
    let b1 = d.perp_dot(e2) / det;
    let b2 = e1.perp_dot(d) / det;
    [1.0 - b1 - b2, b1, b2]
}

/// Barycentric coordinates of a point `p` of the plane of the 3D triangle `t`.
fn barycentric_3d(t: [DVec3; 3], p: DVec3) -> [f64; 3] {
    let (e1, e2, d) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let b1 = ((d22 * d1 - d12 * d2) / det).clamp(0.0, 1.0);
    let b2 = ((d11 * d2 - d12 * d1) / det).clamp(0.0, 1.0 - b1);
    [1.0 - b1 - b2, b1, b2]
}

fn closest_in_triangle(t: [DVec2; 3], p: DVec2) -> DVec2 {
    let b = barycentric(t, p);
    if b.iter().all(|x| *x >= 0.0) {
        return p;
    }
    (0..3)
        .map(|k| super::region::closest_on_segment(p, t[k], t[(k + 1) % 3]))
        .min_by(|a, b| a.distance(p).total_cmp(&b.distance(p)))
        .unwrap_or(p)
}

fn clamped_distance(t: [DVec2; 3], p: DVec2) -> f64 {
    closest_in_triangle(t, p).distance(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use crate::tessellation::{grid, Density, GridOptions};

    /// The hints only save searches: with any hint, a point and its clamp into the domain are
    /// those found without one.
    #[test]
    fn hinted_queries_agree_with_unhinted_ones() {
        let opts = GridOptions { density: Density::Grid { u: 12, v: 9 }, ..Default::default() };
        let surface = MeshSurface::new(grid(&shapes::saddle(), &opts).unwrap()).unwrap();
        let d = surface.domain();
        let faces = surface.source().faces.len() as u32;
        for k in 0..4000u32 {
            // points inside and up to a fifth of the domain outside it
            let t = DVec2::new((k as f64 * 0.618_034).fract(), (k as f64 * 0.754_878).fract()) * 1.4 - 0.2;
            let uv = d.min + d.size() * t;
            // the triangle holding the point (the hint's fast path), others, none
            for hint in [surface.locate(uv).0 as u32, k % faces, (k * 7 + 3) % faces, u32::MAX] {
                assert_eq!(surface.clamp_to_domain_cached(uv, hint), surface.clamp_to_domain(uv), "{uv} hint {hint}");
                if surface.region.contains(uv) {
                    let mut h = hint;
                    assert_eq!(surface.jacobian_cached(uv, &mut h), surface.jacobian(uv), "{uv} hint {hint}");
                }
            }
        }
    }
}
