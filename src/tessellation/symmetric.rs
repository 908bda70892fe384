//! The symmetric layout: one half of the domain triangulated, the other half its mirror image, so
//! that every panel has a congruent twin across the mirror plane.

use glam::DVec3;

use crate::geometry::{Mesh, ReferenceSurface, Symmetry, UvMirror};

/// A mesh made of a half and its mirror image, with each vertex's twin (itself on the line).
/// The half is the first `half_vertices` vertices and the first half of the faces.
#[derive(Debug, Clone)]
pub struct MirroredMesh {
    pub mesh: Mesh,
    pub twin: Vec<u32>,
    pub half_vertices: usize,
}

/// Mirrors `half` (with (u, v)) across `uv`, the mirror `symmetry` in its (u, v) domain: the
/// vertices flagged `on_line` are shared, the others are copied at their mirrored (u, v), and
/// every face is copied with its orientation reversed (a reflection turns the (u, v) plane over).
///
/// Each pair of twins is then made exactly symmetric: the vertex moves to the mean of its own
/// point and the mirror image of its twin's (both lifted onto the surface), its twin to the
/// mirror image of that, and a vertex on the line onto the mirror plane. On a surface that is
/// symmetric only within the tolerance (a designer's mesh whose faces do not mirror onto its
/// faces) the nodes are then off it by up to half the asymmetry, which the moving stage takes
/// back within the deviation budget.
///
/// # Complexity
/// O(V + F).
pub fn mirror_half(
    half: &Mesh,
    on_line: &[bool],
    surface: &dyn ReferenceSurface,
    uv: &UvMirror,
    symmetry: &Symmetry,
) -> MirroredMesh {
    let n = half.vertex_count();
    let uvs = half.uvs.as_deref().expect("a triangulated half has (u, v)");
    let mut positions: Vec<DVec3> = half.positions.clone();
    let mut out_uv = uvs.to_vec();
    let mut twin: Vec<u32> = (0..n as u32).collect();
    for v in 0..n {
        if !on_line[v] {
            twin[v] = positions.len() as u32;
            twin.push(v as u32);
            let image = uv.apply(uvs[v]);
            positions.push(surface.point(image));
            out_uv.push(image);
        }
    }
    for v in 0..n {
        let t = twin[v] as usize;
        if t == v {
            positions[v] = on_plane(positions[v], symmetry);
        } else {
            let mean = 0.5 * (positions[v] + symmetry.apply(positions[t]));
            positions[v] = mean;
            positions[t] = symmetry.apply(mean);
        }
    }
    let mesh = Mesh { positions, uvs: Some(out_uv), faces: mirrored_faces(&half.faces, &twin) };
    MirroredMesh { mesh, twin, half_vertices: n }
}

/// Each vertex's twin when the vertices not `on_line` of a mesh of `n` are copied, in order, after
/// the `n` (a vertex on the line is its own twin).
fn twins(n: usize, on_line: impl Fn(usize) -> bool) -> Vec<u32> {
    let mut twin: Vec<u32> = (0..n as u32).collect();
    for v in 0..n {
        if !on_line(v) {
            twin[v] = twin.len() as u32;
            twin.push(v as u32);
        }
    }
    twin
}

/// A quarter layout: the half mirrored from a quarter across the second mirror, and the whole
/// mirrored from the half across the first.
#[derive(Debug, Clone)]
pub struct QuarteredMesh {
    /// The half (`mesh`), each of its vertices' twin across `mirrors[1]`, and the quarter's
    /// vertex count (`half_vertices`).
    pub half: MirroredMesh,
    /// The whole, each vertex's twin across `mirrors[0]`, and the half's vertex count.
    pub whole: MirroredMesh,
    /// Whether each of the quarter's vertices lies on either mirror line.
    pub on_line: Vec<bool>,
}

/// Mirrors `quarter` (with (u, v)) across the second and then the first of two mirrors at right
/// angles, `symmetries`, whose maps of the (u, v) domain are `uv` (`on[v]`: bit `k` set when the
/// vertex lies on mirror `k`'s line). Each vertex of the quarter moves to the mean of its own
/// point and the images of its three twins (each lifted onto the surface at its mirrored
/// (u, v)), onto the plane of each mirror whose line it lies on, and every twin to the image of
/// that, so the whole is exactly symmetric across both planes.
///
/// # Complexity
/// O(V + F).
pub fn mirror_quarter(
    quarter: &Mesh,
    on: &[u8],
    surface: &dyn ReferenceSurface,
    uv: &[UvMirror; 2],
    symmetries: &[Symmetry; 2],
) -> QuarteredMesh {
    let n = quarter.vertex_count();
    let uvs = quarter.uvs.as_deref().expect("a triangulated quarter has (u, v)");
    let [s0, s1] = symmetries;
    let positions: Vec<DVec3> = (0..n)
        .map(|v| {
            let u = uvs[v];
            let images = [
                quarter.positions[v],
                s1.apply(surface.point(uv[1].apply(u))),
                s0.apply(surface.point(uv[0].apply(u))),
                s1.apply(s0.apply(surface.point(uv[0].apply(uv[1].apply(u))))),
            ];
            let mut p = images.iter().sum::<DVec3>() / 4.0;
            for (k, s) in symmetries.iter().enumerate() {
                if on[v] & (1 << k) != 0 {
                    p = on_plane(p, s);
                }
            }
            p
        })
        .collect();
    let part = Mesh { positions, uvs: quarter.uvs.clone(), faces: quarter.faces.clone() };
    let twin1 = twins(n, |v| on[v] & 2 != 0);
    let half = unfold(&part, &twin1, s1, &uv[1]);
    // a twin across the second mirror lies on the first's line when its vertex does (the
    // mirrors are at right angles)
    let on0 = |v: usize| on[if v < n { v } else { twin1[v] as usize }] & 1 != 0;
    let twin0 = twins(half.vertex_count(), on0);
    let whole = unfold(&half, &twin0, s0, &uv[0]);
    let half_vertices = half.vertex_count();
    QuarteredMesh {
        half: MirroredMesh { mesh: half, twin: twin1, half_vertices: n },
        whole: MirroredMesh { mesh: whole, twin: twin0, half_vertices },
        on_line: on.iter().map(|b| *b != 0).collect(),
    }
}

/// The projection of `p` onto the plane of the mirror `symmetry` (itself for a rotation).
fn on_plane(p: DVec3, symmetry: &Symmetry) -> DVec3 {
    match *symmetry {
        Symmetry::Mirror { point, normal, .. } => p - (p - point).dot(normal) * normal,
        Symmetry::Rotation { .. } => p,
    }
}

/// The half's faces and their mirror images (orientation reversed).
fn mirrored_faces(half: &[[u32; 3]], twin: &[u32]) -> Vec<[u32; 3]> {
    let mut faces = half.to_vec();
    faces.extend(half.iter().map(|f| [twin[f[0] as usize], twin[f[2] as usize], twin[f[1] as usize]]));
    faces
}

/// The half of `mesh` (a [`MirroredMesh`], or one moved from it): its first `half_vertices`
/// vertices and the first half of its faces.
pub fn half_of(mesh: &Mesh, half_vertices: usize) -> Mesh {
    Mesh {
        positions: mesh.positions[..half_vertices].to_vec(),
        uvs: mesh.uvs.as_ref().map(|uvs| uvs[..half_vertices].to_vec()),
        faces: mesh.faces[..mesh.faces.len() / 2].to_vec(),
    }
}

/// The whole mesh from its `half` (moved or not): each twin exactly the mirror image of its
/// vertex, at the mirrored (u, v); the vertices on the line as they are.
///
/// # Complexity
/// O(V + F).
pub fn unfold(half: &Mesh, twin: &[u32], symmetry: &Symmetry, uv: &UvMirror) -> Mesh {
    let n = half.vertex_count();
    let mut positions = vec![DVec3::ZERO; twin.len()];
    positions[..n].copy_from_slice(&half.positions);
    let mut uvs = half.uvs.as_ref().map(|u| {
        let mut all = vec![glam::DVec2::ZERO; twin.len()];
        all[..n].copy_from_slice(u);
        all
    });
    for v in 0..n {
        let t = twin[v] as usize;
        if t != v {
            positions[t] = symmetry.apply(half.positions[v]);
            if let Some(all) = uvs.as_mut() {
                all[t] = uv.apply(all[v]);
            }
        }
    }
    Mesh { positions, uvs, faces: mirrored_faces(&half.faces, twin) }
}

/// The design surface as the half of a symmetric layout sees it: a node is as far from it as the
/// farther of the node and its twin (the node's mirror image) is from the design. The stages
/// that move the half hold this distance within the deviation budget, so the unfolded whole
/// holds it at every node although the design (a designer's mesh whose faces do not mirror onto
/// its faces) is symmetric only within a tolerance. Everything but the closest point is the
/// design's.
pub struct HalfSurface<'a> {
    pub surface: &'a dyn ReferenceSurface,
    /// The mirrors the part is unfolded across (one for a half, two at right angles for a
    /// quarter), each with its map of the (u, v) domain: a node's twins are its images across
    /// every combination of them.
    pub mirrors: Vec<(Symmetry, UvMirror)>,
}

impl<'a> HalfSurface<'a> {
    /// The design as the half across one mirror sees it.
    pub fn new(surface: &'a dyn ReferenceSurface, symmetry: Symmetry, uv: UvMirror) -> Self {
        Self { surface, mirrors: vec![(symmetry, uv)] }
    }
}

impl ReferenceSurface for HalfSurface<'_> {
    fn domain(&self) -> crate::geometry::UvRect {
        self.surface.domain()
    }
    fn point(&self, uv: glam::DVec2) -> DVec3 {
        self.surface.point(uv)
    }
    fn jacobian(&self, uv: glam::DVec2) -> (DVec3, DVec3, DVec3) {
        self.surface.jacobian(uv)
    }
    fn jacobian_cached(&self, uv: glam::DVec2, cache: &mut u32) -> (DVec3, DVec3, DVec3) {
        self.surface.jacobian_cached(uv, cache)
    }
    /// The closest point to `target` or, when the design is farther from one of `target`'s
    /// images (the farthest), the image back of the point closest to that (at the (u, v)
    /// closest to the target: moving the node toward it moves that twin toward the design).
    fn closest_point(&self, target: DVec3, hint: Option<glam::DVec2>) -> crate::geometry::ClosestPoint {
        let own = self.surface.closest_point(target, hint);
        let mut best = own;
        // each non-empty combination of the mirrors (reflections at right angles commute)
        for set in 1..1u32 << self.mirrors.len() {
            let chosen = || self.mirrors.iter().enumerate().filter(move |(k, _)| set & (1 << k) != 0).map(|(_, m)| m);
            let (p, h) = chosen().fold((target, hint), |(p, h), (s, uv)| (s.apply(p), h.map(|h| uv.apply(h))));
            let image = self.surface.closest_point(p, h);
            if image.distance > best.distance {
                let back = chosen().fold(image.point, |q, (s, _)| s.apply(q));
                best = crate::geometry::ClosestPoint { uv: own.uv, point: back, distance: image.distance };
            }
        }
        best
    }
    fn normal(&self, uv: glam::DVec2) -> DVec3 {
        self.surface.normal(uv)
    }
    fn clamp_to_domain(&self, uv: glam::DVec2) -> glam::DVec2 {
        self.surface.clamp_to_domain(uv)
    }
    fn clamp_to_domain_cached(&self, uv: glam::DVec2, cache: u32) -> glam::DVec2 {
        self.surface.clamp_to_domain_cached(uv, cache)
    }
    fn snap_to_boundary(&self, uv: glam::DVec2) -> glam::DVec2 {
        self.surface.snap_to_boundary(uv)
    }
    fn region(&self) -> Option<&crate::geometry::UvRegion> {
        self.surface.region()
    }
    fn seam_role(&self, uv: glam::DVec2) -> Option<crate::geometry::cut::SeamRole> {
        self.surface.seam_role(uv)
    }
    fn creases(&self) -> &[Vec<glam::DVec2>] {
        self.surface.creases()
    }
    fn vertex_samples(&self) -> Option<Vec<(glam::DVec2, DVec3, f64)>> {
        self.surface.vertex_samples()
    }
    fn on_crease(&self, uv: glam::DVec2) -> bool {
        self.surface.on_crease(uv)
    }
}

/// The largest distance between a vertex's mirror image and its twin, mm: 0 for an exactly
/// symmetric mesh.
pub fn symmetry_error_mm(mesh: &Mesh, twin: &[u32], symmetry: &Symmetry) -> f64 {
    mesh.positions
        .iter()
        .zip(twin)
        .map(|(p, t)| symmetry.apply(*p).distance(mesh.positions[*t as usize]))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{shapes, symmetry, UvRegion};
    use crate::tessellation::{delaunay_half, DelaunayOptions};
    use glam::DVec2;

    #[test]
    fn the_dome_halves_mirror_into_one_valid_symmetric_mesh() {
        let dome = shapes::dome();
        let found = symmetry::detect(&dome, 1.0);
        let mirror = found.mirrors[0];
        let m = symmetry::uv_mirror(&dome, &mirror, 1.0).unwrap();
        let d = ReferenceSurface::domain(&dome);
        let rect = vec![d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)];
        let region = UvRegion::new(vec![rect]).unwrap();
        let (half, _, on_line) =
            delaunay_half(&dome, &region, &DelaunayOptions { edge_length_mm: 2_000.0, ..Default::default() }, &m)
                .unwrap();
        assert!(on_line.iter().filter(|x| **x).count() >= 3);
        let full = mirror_half(&half, &on_line, &dome, &m, &mirror);
        assert!(full.mesh.validate().is_empty(), "{:?}", full.mesh.validate());
        assert_eq!(full.mesh.faces.len(), 2 * half.faces.len());
        assert_eq!(full.mesh.topology().boundary_loops.len(), 1, "the halves join along the line");
        assert!(symmetry_error_mm(&full.mesh, &full.twin, &mirror) < 1e-3);
        // every vertex on the dome
        for p in &full.mesh.positions {
            assert!(dome.closest_point(*p, None).distance < 1.0);
        }
    }
}
