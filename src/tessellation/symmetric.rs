//! The symmetric layouts: one half of the domain triangulated, the other half its mirror image, so
//! that every panel has a congruent twin across the mirror plane; a quarter mirrored across two
//! planes; a wedge turned about a rotation's axis.

use glam::{DAffine2, DAffine3, DVec2, DVec3};

use crate::geometry::{Mesh, ReferenceSurface, Symmetry, UvMirror, UvRotation};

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

/// A wedge layout: k copies of a wedge, each the rotation's image of the one before, joined
/// side to side.
#[derive(Debug, Clone)]
pub struct WedgedMesh {
    pub mesh: Mesh,
    /// Copy `j`'s vertex of the wedge's vertex `v`: `index[j * n + v]` for a wedge of `n`
    /// vertices (copy 0 is the wedge itself).
    pub index: Vec<u32>,
    /// Which side each of the wedge's vertices lies on (bit 0 the first, bit 1 the second,
    /// both: on the axis).
    pub sides: Vec<u8>,
}

/// Turns `wedge` (with (u, v); `sides[v]`: which of its sides vertex `v` lies on, the second
/// laid out as the image of the first) about the axis of `rotation` (order k), whose map of the
/// (u, v) domain is `uv`: k copies, each turned once more, copy j's second side shared with copy
/// j + 1's first (the last copy's with the wedge's). Each vertex of the wedge moves to the mean
/// of its k images turned back (each lifted onto the surface at its turned (u, v)), a vertex on
/// the axis onto it, and a vertex of the second side to the image of its twin on the first, so
/// the whole is exactly symmetric under the rotation.
///
/// # Errors
/// When the two sides do not hold the same number of vertices, or the second's are not the
/// images of the first's.
///
/// # Complexity
/// O(k (V + F)).
pub fn rotate_wedge(
    wedge: &Mesh,
    sides: &[u8],
    surface: &dyn ReferenceSurface,
    uv: &UvRotation,
    rotation: &Symmetry,
) -> Result<WedgedMesh, String> {
    let n = wedge.vertex_count();
    let k = uv.order as usize;
    let uvs = wedge.uvs.as_deref().expect("a triangulated wedge has (u, v)");
    let pair = side_pairs(uvs, sides, uv)?;
    let turns: Vec<(DAffine3, DAffine2)> = (0..uv.order).map(|j| (rotation.power(j), uv.power(j))).collect();
    let mut positions: Vec<DVec3> = (0..n)
        .map(|v| {
            let sum: DVec3 = turns
                .iter()
                .map(|(r, a)| r.inverse().transform_point3(surface.point(a.transform_point2(uvs[v]))))
                .sum();
            let p = sum / k as f64;
            match (sides[v], *rotation) {
                (3, Symmetry::Rotation { point, axis, .. }) => point + axis * (p - point).dot(axis),
                _ => p,
            }
        })
        .collect();
    for v in 0..n {
        if sides[v] == 1 {
            positions[pair[v] as usize] = turns[1].0.transform_point3(positions[v]);
        }
    }
    let part = Mesh { positions, uvs: wedge.uvs.clone(), faces: wedge.faces.clone() };
    let index = wedge_index(sides, &pair, k);
    let mesh = turn_wedge(&part, &index, rotation, uv);
    Ok(WedgedMesh { mesh, index, sides: sides.to_vec() })
}

/// Each vertex of the wedge's first side's twin on the second (`u32::MAX` elsewhere): the
/// sides' vertices in order of their distance from the fixed point, which the rotation keeps.
fn side_pairs(uvs: &[DVec2], sides: &[u8], uv: &UvRotation) -> Result<Vec<u32>, String> {
    let along = |bit: u8| {
        let mut v: Vec<u32> = (0..uvs.len() as u32).filter(|v| sides[*v as usize] == bit).collect();
        v.sort_by(|a, b| {
            uvs[*a as usize].distance_squared(uv.centre).total_cmp(&uvs[*b as usize].distance_squared(uv.centre))
        });
        v
    };
    let (first, second) = (along(1), along(2));
    if first.len() != second.len() {
        return Err(format!(
            "the wedge's sides hold {} and {} vertices: the second is not the image of the first",
            first.len(),
            second.len()
        ));
    }
    let scale = uvs.iter().fold(0.0f64, |m, p| m.max((*p - uv.centre).abs().max_element())).max(f64::MIN_POSITIVE);
    let mut pair = vec![u32::MAX; uvs.len()];
    for (a, b) in first.iter().zip(&second) {
        if uv.apply(uvs[*a as usize]).distance(uvs[*b as usize]) > 1e-6 * scale {
            return Err("the wedge's second side is not the image of its first".into());
        }
        pair[*a as usize] = *b;
    }
    Ok(pair)
}

/// Copy `j`'s vertex of each wedge vertex `v` (`index[j * n + v]`): the wedge's own in copy 0; in
/// copy j ≥ 1 a first side's vertex is copy j − 1's of its twin on the second, a vertex on the
/// axis the wedge's, the last copy's second side the wedge's first, the rest new vertices in
/// order.
fn wedge_index(sides: &[u8], pair: &[u32], k: usize) -> Vec<u32> {
    let n = sides.len();
    let mut back = vec![u32::MAX; n];
    for (v, w) in pair.iter().enumerate() {
        if *w != u32::MAX {
            back[*w as usize] = v as u32;
        }
    }
    let mut index: Vec<u32> = (0..n as u32).collect();
    let mut next = n as u32;
    for j in 1..k {
        for v in 0..n {
            let i = match sides[v] {
                3 => v as u32,
                1 => index[(j - 1) * n + pair[v] as usize],
                2 if j == k - 1 => back[v],
                _ => {
                    next += 1;
                    next - 1
                }
            };
            index.push(i);
        }
    }
    index
}

/// The whole mesh from its wedge (moved or not): copy j the wedge turned j times, at the
/// turned (u, v); a shared vertex takes the lowest copy's position (the wedge's own where it is
/// one of them).
///
/// # Complexity
/// O(k (V + F)).
pub fn turn_wedge(part: &Mesh, index: &[u32], rotation: &Symmetry, uv: &UvRotation) -> Mesh {
    let n = part.vertex_count();
    let k = index.len() / n.max(1);
    let total = index.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut positions = vec![DVec3::ZERO; total];
    let mut uvs = part.uvs.as_ref().map(|_| vec![DVec2::ZERO; total]);
    for j in (0..k).rev() {
        let (r, a) = (rotation.power(j as u32), uv.power(j as u32));
        for v in 0..n {
            let i = index[j * n + v] as usize;
            positions[i] = if j == 0 { part.positions[v] } else { r.transform_point3(part.positions[v]) };
            if let (Some(all), Some(own)) = (uvs.as_mut(), part.uvs.as_ref()) {
                all[i] = if j == 0 { own[v] } else { a.transform_point2(own[v]) };
            }
        }
    }
    let faces = (0..k).flat_map(|j| part.faces.iter().map(move |f| f.map(|v| index[j * n + v as usize]))).collect();
    Mesh { positions, uvs, faces }
}

/// The largest distance between a vertex's image under `rotation` and its twin in the next copy
/// of a wedge layout's whole `mesh`, mm: 0 for an exactly symmetric mesh.
pub fn rotation_error_mm(mesh: &Mesh, index: &[u32], n: usize, rotation: &Symmetry) -> f64 {
    let k = index.len() / n.max(1);
    let r = rotation.power(1);
    (0..k * n)
        .map(|i| {
            let next = index[((i / n + 1) % k) * n + i % n] as usize;
            r.transform_point3(mesh.positions[index[i] as usize]).distance(mesh.positions[next])
        })
        .fold(0.0, f64::max)
}

/// A kaleidoscope layout: a sector between two mirrors at an angle of π / k, mirrored across the
/// second into a wedge of 2π / k, and the wedge turned k times about the line where the planes
/// meet (the rotation `second ∘ first`).
#[derive(Debug, Clone)]
pub struct KaleidoscopeMesh {
    pub mesh: Mesh,
    /// Each of the wedge's vertices' twin across the second mirror (the sector is the wedge's
    /// first `sector_vertices`).
    pub twin: Vec<u32>,
    pub sector_vertices: usize,
    /// The wedge's copies' vertices (as [`WedgedMesh::index`]) and the wedge's sides.
    pub index: Vec<u32>,
    pub sides: Vec<u8>,
}

/// The images of a kaleidoscope's sector under every element of its group but the identity:
/// the rotation's powers, and each of them after the second mirror.
pub fn kaleidoscope_images(mirrors: &[(Symmetry, UvMirror); 2], rotation: &Symmetry, uv: &UvRotation) -> Vec<Image> {
    let (s1, m1) = mirrors[1];
    (0..uv.order)
        .flat_map(|j| {
            let (r, a) = (rotation.power(j), uv.power(j));
            [(j > 0).then(|| Image::new(r, a)), Some(Image::new(r * s1.power(1), a * m1.affine()))]
        })
        .flatten()
        .collect()
}

/// Builds a kaleidoscope layout from `sector` (with (u, v); `on[v]`: bit `k` set when the vertex
/// lies on mirror `k`'s line), between the two `mirrors` (each with its map of the (u, v) domain)
/// whose composition is `rotation` of order k (`uv` in the domain). Each vertex of the sector
/// moves to the mean of its 2k images taken back (each lifted onto the surface at its mapped
/// (u, v)), onto the plane of each mirror whose line it lies on; the sector is mirrored across
/// the second mirror into a wedge, whose first side is the first mirror's line, and the wedge is
/// turned k times: the whole is exactly symmetric under both mirrors and the rotation.
///
/// # Complexity
/// O(k (V + F)).
pub fn kaleidoscope(
    sector: &Mesh,
    on: &[u8],
    surface: &dyn ReferenceSurface,
    mirrors: &[(Symmetry, UvMirror); 2],
    rotation: &Symmetry,
    uv: &UvRotation,
) -> KaleidoscopeMesh {
    let n = sector.vertex_count();
    let uvs = sector.uvs.as_deref().expect("a triangulated sector has (u, v)");
    let images = kaleidoscope_images(mirrors, rotation, uv);
    let positions: Vec<DVec3> = (0..n)
        .map(|v| {
            let sum: DVec3 = images
                .iter()
                .map(|im| im.back.transform_point3(surface.point(im.uv.transform_point2(uvs[v]))))
                .sum::<DVec3>()
                + sector.positions[v];
            let mut p = sum / (images.len() + 1) as f64;
            for (k, (s, _)) in mirrors.iter().enumerate() {
                if on[v] & (1 << k) != 0 {
                    p = on_plane(p, s);
                }
            }
            p
        })
        .collect();
    let part = Mesh { positions, uvs: sector.uvs.clone(), faces: sector.faces.clone() };
    let twin = twins(n, |v| on[v] & 2 != 0);
    let wedge = unfold(&part, &twin, &mirrors[1].0, &mirrors[1].1);
    // the wedge's sides: the first mirror's line in the sector, and its image across the second
    let mut sides = vec![0u8; wedge.vertex_count()];
    let mut pair = vec![u32::MAX; wedge.vertex_count()];
    for v in 0..n {
        match on[v] {
            3 => sides[v] = 3,
            1 => {
                sides[v] = 1;
                sides[twin[v] as usize] = 2;
                pair[v] = twin[v];
            }
            _ => {}
        }
    }
    let index = wedge_index(&sides, &pair, uv.order as usize);
    let mesh = turn_wedge(&wedge, &index, rotation, uv);
    KaleidoscopeMesh { mesh, twin, sector_vertices: n, index, sides }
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
    /// Where the part's nodes have twins: the images of a half across its mirror, of a quarter
    /// across either mirror and both, of a wedge turned once to k − 1 times.
    pub images: Vec<Image>,
}

/// One image of a symmetric layout's part: the isometry `map` (and its inverse `back`) that
/// takes a node to its twin, and the map of the (u, v) domain that goes with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Image {
    pub map: DAffine3,
    pub back: DAffine3,
    pub uv: DAffine2,
}

impl Image {
    fn new(map: DAffine3, uv: DAffine2) -> Self {
        Self { map, back: map.inverse(), uv }
    }
}

impl<'a> HalfSurface<'a> {
    /// The design as the half across one mirror sees it.
    pub fn new(surface: &'a dyn ReferenceSurface, symmetry: Symmetry, uv: UvMirror) -> Self {
        Self::mirrored(surface, &[(symmetry, uv)])
    }

    /// The design as the part mirrored across `mirrors` (at right angles: they commute) sees
    /// it: a node's twins are its images across every non-empty combination of them.
    pub fn mirrored(surface: &'a dyn ReferenceSurface, mirrors: &[(Symmetry, UvMirror)]) -> Self {
        let images = (1..1u32 << mirrors.len())
            .map(|set| {
                let chosen = mirrors.iter().enumerate().filter(|(k, _)| set & (1 << k) != 0).map(|(_, m)| m);
                let (map, uv) = chosen.fold((DAffine3::IDENTITY, DAffine2::IDENTITY), |(m, u), (s, uv)| {
                    (s.power(1) * m, uv.affine() * u)
                });
                Image::new(map, uv)
            })
            .collect();
        Self { surface, images }
    }

    /// The design as a wedge turned about the axis of `rotation` (order k) sees it: a node's
    /// twins are its images turned once to k − 1 times.
    pub fn turned(surface: &'a dyn ReferenceSurface, rotation: Symmetry, uv: &UvRotation) -> Self {
        let images = (1..uv.order).map(|j| Image::new(rotation.power(j), uv.power(j))).collect();
        Self { surface, images }
    }
}

/// Rings and directions an [`HalfSurface::ease`] searches around a node.
const EASE_RINGS: usize = 8;
const EASE_DIRECTIONS: usize = 16;
/// The least share of its area a face keeps in (u, v) when [`HalfSurface::ease`] moves one of
/// its corners.
const EASE_KEPT_AREA: f64 = 0.25;

impl HalfSurface<'_> {
    /// Where a node of the part at `uv` is put when its twins are made exact: the mean of its
    /// own point and its twins' points (each lifted onto the design at its image's (u, v))
    /// mapped back, as [`mirror_half`], [`mirror_quarter`] and [`rotate_wedge`] place it.
    pub fn exact_point(&self, uv: DVec2) -> DVec3 {
        let own = self.surface.point(uv);
        let sum = self
            .images
            .iter()
            .fold(own, |sum, im| sum + im.back.transform_point3(self.surface.point(im.uv.transform_point2(uv))));
        sum / (1 + self.images.len()) as f64
    }

    /// How far the node at `uv` and its twins are from the design, at the worst, when they are
    /// made exact (mm).
    pub fn exact_distance(&self, uv: DVec2) -> f64 {
        self.closest_point(self.exact_point(uv), Some(uv)).distance
    }

    /// Moves each node of `part` (a triangulated part with (u, v), on the design) that is not
    /// `fixed` and whose exact twins would lie farther than `limit` from the design to the
    /// nearest place around it where they would not: on a designer's mesh whose vertices are
    /// symmetric but whose faces do not mirror onto its faces (the diagonals alternate), the
    /// faceting is symmetric at its vertices and along its unflipped edges, and asymmetric in
    /// the middle of the faces that are not flat, so a node there moves toward their edges. A
    /// node looks on rings out to half its shortest edge in (u, v), nearest ring first, and
    /// takes the place of least distance on the first ring that has one; no face around it
    /// turns over or keeps less than [`EASE_KEPT_AREA`] of its area. Nodes with no such place
    /// stay. Returns how many moved.
    ///
    /// # Complexity
    /// O(V) closest-point queries to find the nodes, and a constant number per node moved.
    pub fn ease(&self, part: &mut Mesh, fixed: &[bool], limit: f64) -> usize {
        use rayon::prelude::*;
        let n = part.vertex_count();
        let Some(uvs) = part.uvs.as_mut() else { return 0 };
        let off: Vec<usize> =
            (0..n).into_par_iter().filter(|&v| !fixed[v] && self.exact_distance(uvs[v]) > limit).collect();
        if off.is_empty() {
            return 0;
        }
        let mut around: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (f, face) in part.faces.iter().enumerate() {
            for &v in face {
                around[v as usize].push(f as u32);
            }
        }
        let signed = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
        let mut moved = 0;
        for v in off {
            let here = uvs[v];
            let faces = &around[v];
            let corners = |f: u32| part.faces[f as usize].map(|k| k as usize);
            let shortest = faces
                .iter()
                .flat_map(|&f| corners(f).into_iter().filter(|&k| k != v).map(|k| uvs[k].distance(here)))
                .fold(f64::INFINITY, f64::min);
            if !shortest.is_finite() {
                continue;
            }
            let keeps = |at: DVec2| {
                faces.iter().all(|&f| {
                    let c = corners(f);
                    let before = signed(uvs[c[0]], uvs[c[1]], uvs[c[2]]);
                    let p = c.map(|k| if k == v { at } else { uvs[k] });
                    let after = signed(p[0], p[1], p[2]);
                    after * before.signum() >= EASE_KEPT_AREA * before.abs()
                })
            };
            let found = (1..=EASE_RINGS).find_map(|ring| {
                let r = 0.5 * shortest * ring as f64 / EASE_RINGS as f64;
                (0..EASE_DIRECTIONS)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / EASE_DIRECTIONS as f64;
                        here + r * DVec2::new(a.cos(), a.sin())
                    })
                    .filter(|&at| keeps(at) && self.region().is_none_or(|region| region.contains(at)))
                    .map(|at| (self.exact_distance(at), at))
                    .filter(|(d, _)| *d <= limit)
                    .min_by(|a, b| a.0.total_cmp(&b.0))
            });
            if let Some((_, at)) = found {
                uvs[v] = at;
                part.positions[v] = self.surface.point(at);
                moved += 1;
            }
        }
        moved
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
        for im in &self.images {
            let image =
                self.surface.closest_point(im.map.transform_point3(target), hint.map(|h| im.uv.transform_point2(h)));
            if image.distance > best.distance {
                let back = im.back.transform_point3(image.point);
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
