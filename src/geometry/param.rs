//! Flattening a designer's mesh into the (u, v) plane, so it can serve as a reference surface.
//!
//! Most roofs are height fields over some plane: they are projected onto the plane normal to
//! their area-weighted mean normal, with u along the longer in-plane principal axis. When that
//! projection folds (a triangle turns over, or the boundary crosses itself), the mesh is
//! flattened by least-squares conformal maps (LSCM: per triangle, the gradient of v should be the
//! gradient of u turned by 90°), solved as one sparse least-squares problem with faer's sparse
//! Cholesky, with two boundary vertices pinned and the result scaled to the mesh's 3D area.
//! Closed meshes, meshes in several pieces and meshes with handles are refused with the reason.

use faer::prelude::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::{DVec2, DVec3};
use serde::Serialize;
use thiserror::Error;

use super::bijective;
use super::cut::{cut_open, Cut};
use super::mesh::{Mesh, MeshDefect, Topology};
use super::region::{RegionError, UvRegion};

/// How the mesh was flattened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParametrisationMethod {
    /// Projection onto the best-fit plane.
    Plane,
    /// Least-squares conformal map.
    Lscm,
    /// Tutte embedding relaxed by one-to-one ARAP steps (when the conformal map folds).
    TutteArap,
    /// The conformal map relaxed by one-to-one ARAP steps (a mesh cut open along a seam, whose
    /// conformal map shrinks and swells its area too much for panels of one edge length).
    LscmArap,
}

impl ParametrisationMethod {
    /// The method in words, for a summary.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Plane => "projection onto its plane",
            Self::Lscm => "conformal map (LSCM)",
            Self::TutteArap => "Tutte embedding relaxed by ARAP (the conformal map folded)",
            Self::LscmArap => "conformal map (LSCM) relaxed by ARAP (cut open along a seam)",
        }
    }
}

/// What the parametrisation found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParametrisationReport {
    pub method: ParametrisationMethod,
    /// Triangles the plane projection turned over (the reason for falling back to LSCM).
    pub plane_flipped_triangles: usize,
    /// Triangles the conformal map turned over, and whether its boundary crossed itself (the
    /// reasons for falling back to the Tutte–ARAP map); 0 and false when it was not tried.
    pub lscm_flipped_triangles: usize,
    pub lscm_boundary_crossed: bool,
    /// ARAP steps of the Tutte–ARAP map (0 for the other methods).
    pub arap_steps: usize,
    /// Triangles turned over in the parametrisation used (always 0: more are refused).
    pub flipped_triangles: usize,
    pub holes: usize,
    /// Largest and smallest ratio of 3D to (u, v) area over the triangles (1 = no distortion).
    pub area_ratio_max: f64,
    pub area_ratio_min: f64,
    /// Angle distortion: the ratio of the larger to the smaller principal stretch of a triangle's
    /// map (1 = angles kept), the largest over the triangles and the area-weighted mean.
    pub angle_distortion_max: f64,
    pub angle_distortion_mean: f64,
}

/// Why a mesh cannot be flattened.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParametrisationError {
    #[error("the mesh has no faces")]
    Empty,
    #[error("the mesh is not a clean surface: {0}")]
    Defects(String),
    #[error(
        "the mesh is closed (no boundary edge): tessera panelises open surfaces; `--cut auto` opens it along a seam \
         and welds the panels back across it"
    )]
    Closed,
    #[error("the mesh has {0} separate pieces: panelise each piece on its own")]
    Pieces(usize),
    #[error(
        "the mesh has {0} handle(s) (genus {0}): only discs and discs with holes can be flattened; `--cut auto` cuts \
         the handles open along a seam and welds the panels back across it"
    )]
    Handles(usize),
    #[error(
        "the mesh cannot be flattened one-to-one: {flipped} of {faces} triangles turn over or flatten to nothing even in the Tutte \
         embedding, which shrinks them below the precision of the numbers (a long, thin part of the mesh); split \
         the mesh there"
    )]
    Flipped { flipped: usize, faces: usize },
    #[error("the flattened boundary is not simple: {0}")]
    Boundary(RegionError),
    #[error(
        "the mesh's surface meets itself at a single vertex, ({:.1}, {:.1}, {:.1}) mm (vertex {vertex} lies on its \
         boundary more than once: a non-manifold vertex), so it is no disc; split the mesh there and panelise the \
         parts one by one", at[0], at[1], at[2]
    )]
    Pinched { vertex: u32, at: [f64; 3] },
    #[error(
        "the mesh folds over itself: faces {} and {} meet at ({:.1}, {:.1}, {:.1}) mm with their normals {turn_deg:.0}° \
         apart (over {FOLD_DEG:.0}°; {count} such edges), so panels on one side of the fold would face the other \
         way; smooth or split the mesh there", faces[0], faces[1], at[0], at[1], at[2]
    )]
    Folded { faces: [u32; 2], at: [f64; 3], turn_deg: f64, count: usize },
    #[error("the seam cutting the mesh open failed: {0}")]
    Cut(String),
    #[error("the conformal-map solve failed: {0}")]
    Solver(String),
}

/// A mesh's (u, v) per vertex and its domain.
#[derive(Debug, Clone)]
pub struct Parametrisation {
    pub uvs: Vec<DVec2>,
    pub region: UvRegion,
    pub report: ParametrisationReport,
}

/// Flattens `mesh`.
///
/// # Errors
/// [`ParametrisationError`] for a mesh that is not a disc or a disc with holes, or that cannot be
/// flattened without folding.
///
/// # Complexity
/// O(V + F) for the projection; the LSCM fallback is one sparse factorisation of a 2V × 2V
/// system of the mesh's (planar-graph) sparsity.
pub fn parametrise(mesh: &Mesh) -> Result<Parametrisation, ParametrisationError> {
    parametrise_with(mesh, false)
}

/// As [`parametrise`]; with `isometric`, the plane projection is not tried and a one-to-one
/// conformal map is relaxed by ARAP steps towards an isometry (for a mesh cut open along a seam:
/// a closed or handled surface opened into a disc has no plane to project on, and its conformal
/// map varies the area scale tenfold and more, where the panels of one edge length need it even).
///
/// # Errors
/// As [`parametrise`].
pub fn parametrise_with(mesh: &Mesh, isometric: bool) -> Result<Parametrisation, ParametrisationError> {
    if mesh.faces.is_empty() {
        return Err(ParametrisationError::Empty);
    }
    check_clean(mesh)?;
    let topo = mesh.topology();
    check_disc_with_holes(mesh, &topo)?;
    check_folds(mesh, &topo)?;

    let plane = project_to_plane(mesh);
    let plane_flipped = count_flipped(mesh, &plane);
    let (mut lscm_flipped, mut lscm_crossed, mut arap_steps) = (0, false, 0);
    let (method, uvs) = if !isometric && plane_flipped == 0 && region_of(&topo, &plane).is_ok() {
        (ParametrisationMethod::Plane, plane)
    } else {
        // the conformal map where it is one-to-one, else the map that always is
        let conformal = lscm(mesh, &topo);
        if let Ok(uvs) = &conformal {
            lscm_flipped = count_flipped(mesh, uvs);
            lscm_crossed = lscm_flipped == 0 && region_of(&topo, uvs).is_err();
        }
        match conformal {
            Ok(mut uvs) if lscm_flipped == 0 && !lscm_crossed && isometric => {
                arap_steps = bijective::relax_map(mesh, &topo, &mut uvs)?;
                (ParametrisationMethod::LscmArap, uvs)
            }
            Ok(uvs) if lscm_flipped == 0 && !lscm_crossed => (ParametrisationMethod::Lscm, uvs),
            _ => {
                let (uvs, steps) = bijective::flatten(mesh, &topo)?;
                arap_steps = steps;
                (ParametrisationMethod::TutteArap, uvs)
            }
        }
    };
    let flipped = count_flipped(mesh, &uvs);
    if flipped > 0 {
        return Err(ParametrisationError::Flipped { flipped, faces: mesh.faces.len() });
    }
    let region = region_of(&topo, &uvs).map_err(ParametrisationError::Boundary)?;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    let (mut angle_max, mut angle_sum, mut area_sum) = (1.0_f64, 0.0, 0.0);
    for f in 0..mesh.faces.len() {
        let a3 = 0.5 * mesh.face_area_vector(f).length();
        let auv = uv_area(&uvs, mesh.faces[f]);
        let r = a3 / auv;
        lo = lo.min(r);
        hi = hi.max(r);
        if let Some(d) = angle_distortion(mesh, f, &uvs) {
            angle_max = angle_max.max(d);
            angle_sum += a3 * d;
            area_sum += a3;
        }
    }
    let report = ParametrisationReport {
        method,
        plane_flipped_triangles: plane_flipped,
        lscm_flipped_triangles: lscm_flipped,
        lscm_boundary_crossed: lscm_crossed,
        arap_steps,
        flipped_triangles: flipped,
        holes: region.hole_count(),
        area_ratio_max: hi,
        area_ratio_min: lo,
        angle_distortion_max: angle_max,
        angle_distortion_mean: if area_sum > 0.0 { angle_sum / area_sum } else { 1.0 },
    };
    Ok(Parametrisation { uvs, region, report })
}

/// The ratio of the larger to the smaller singular value of triangle `f`'s map from 3D into
/// (u, v) (`None` for a triangle of no area).
fn angle_distortion(mesh: &Mesh, f: usize, uvs: &[DVec2]) -> Option<f64> {
    let (_, g) = triangle_gradients(mesh, f)?;
    let (mut c0, mut c1) = (DVec2::ZERO, DVec2::ZERO);
    for (k, v) in mesh.faces[f].iter().enumerate() {
        c0 += uvs[*v as usize] * g[k].x;
        c1 += uvs[*v as usize] * g[k].y;
    }
    // singular values of [c0 c1]: from its Frobenius norm and determinant
    let (frob, det) = (c0.length_squared() + c1.length_squared(), c0.perp_dot(c1).abs());
    let root = (frob * frob - 4.0 * det * det).max(0.0).sqrt();
    let (s1, s2) = (((frob + root) / 2.0).sqrt(), ((frob - root) / 2.0).max(0.0).sqrt());
    (s2 > 0.0).then(|| s1 / s2)
}

/// Refuses closed meshes, several pieces and handles (Euler characteristic V − E + F = 2 − b for
/// a connected orientable surface of genus 0 with b boundary loops).
fn check_disc_with_holes(mesh: &Mesh, topo: &Topology) -> Result<(), ParametrisationError> {
    let genus = genus_of(mesh, topo)?;
    if topo.boundary_loops.is_empty() {
        return Err(ParametrisationError::Closed);
    }
    if genus > 0 {
        return Err(ParametrisationError::Handles(genus));
    }
    Ok(())
}

/// Neighbouring faces whose normals turn by more than this (degrees) fold the surface back on
/// itself, as no design surface does: their planes meet at under 30°. (A coarse mesh may well
/// turn by 120°, as a torus three faces round does.)
pub const FOLD_DEG: f64 = 150.0;

/// Refuses a mesh two of whose neighbouring faces turn by more than [`FOLD_DEG`] (found by the
/// `pipeline` fuzz target: a torus crumpled by bumps larger than its tube, faces 180° apart,
/// whose panels across such a fold turned over or opened holes), naming the sharpest edge.
fn check_folds(mesh: &Mesh, topo: &Topology) -> Result<(), ParametrisationError> {
    let mut worst: Option<(f64, usize)> = None;
    let mut count = 0;
    for e in topo.interior_edges() {
        let [f, g] = topo.edge_faces[e];
        let turn = mesh.face_normal(f as usize).angle_between(mesh.face_normal(g as usize)).to_degrees();
        if turn > FOLD_DEG {
            count += 1;
            if worst.is_none_or(|(t, _)| turn > t) {
                worst = Some((turn, e));
            }
        }
    }
    let Some((turn_deg, e)) = worst else { return Ok(()) };
    let [a, b] = topo.edges[e];
    let at = (mesh.positions[a as usize] + mesh.positions[b as usize]) * 0.5;
    Err(ParametrisationError::Folded { faces: topo.edge_faces[e], at: at.to_array(), turn_deg, count })
}

/// Refuses a mesh with defects (unused vertices and missing parameters aside).
fn check_clean(mesh: &Mesh) -> Result<(), ParametrisationError> {
    let defects: Vec<MeshDefect> = mesh
        .validate()
        .into_iter()
        .filter(|d| !matches!(d, MeshDefect::UnusedVertex { .. } | MeshDefect::UvCountMismatch { .. }))
        .collect();
    if defects.is_empty() {
        return Ok(());
    }
    let mut list: Vec<String> = defects.iter().take(5).map(ToString::to_string).collect();
    if defects.len() > 5 {
        list.push(format!("and {} more", defects.len() - 5));
    }
    Err(ParametrisationError::Defects(list.join("; ")))
}

/// The genus of a connected surface without pinched vertices; several pieces and pinched
/// vertices are refused.
fn genus_of(mesh: &Mesh, topo: &Topology) -> Result<usize, ParametrisationError> {
    let used: Vec<bool> = {
        let mut u = vec![false; mesh.vertex_count()];
        mesh.faces.iter().flatten().for_each(|&v| u[v as usize] = true);
        u
    };
    let pieces = components(mesh);
    if pieces > 1 {
        return Err(ParametrisationError::Pieces(pieces));
    }
    // a vertex the boundary passes twice joins parts of the surface at one point (a bow tie)
    let mut seen = vec![false; mesh.vertex_count()];
    for &v in topo.boundary_loops.iter().flatten() {
        if std::mem::replace(&mut seen[v as usize], true) {
            return Err(ParametrisationError::Pinched { vertex: v, at: mesh.positions[v as usize].to_array() });
        }
    }
    let v = used.iter().filter(|u| **u).count() as i64;
    let chi = v - topo.edges.len() as i64 + mesh.faces.len() as i64;
    let b = topo.boundary_loops.len() as i64;
    Ok(((2 - b - chi) / 2).max(0) as usize)
}

/// Cuts `mesh` open into a disc when it is closed or has handles (`None` when it is a disc,
/// with holes or not, already).
///
/// # Errors
/// As [`parametrise`], for a mesh that is not clean, in several pieces or pinched; and
/// [`ParametrisationError::Cut`] when the seam does not give one disc.
pub fn cut_to_disc(mesh: &Mesh) -> Result<Option<Cut>, ParametrisationError> {
    if mesh.faces.is_empty() {
        return Err(ParametrisationError::Empty);
    }
    check_clean(mesh)?;
    let topo = mesh.topology();
    let genus = genus_of(mesh, &topo)?;
    check_folds(mesh, &topo)?;
    cut_open(mesh, &topo, genus).map_err(ParametrisationError::Cut)
}

/// Connected components of the faces (union–find over shared vertices).
fn components(mesh: &Mesh) -> usize {
    let mut parent: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for f in &mesh.faces {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, f[0]), find(&mut parent, f[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut roots: Vec<u32> = mesh.faces.iter().map(|f| find(&mut parent, f[0])).collect();
    roots.sort_unstable();
    roots.dedup();
    roots.len()
}

/// Projection onto the plane normal to the area-weighted mean normal; u along the longer
/// principal axis of the projected vertices, (u, v) right-handed about the normal so that the
/// faces keep their orientation.
fn project_to_plane(mesh: &Mesh) -> Vec<DVec2> {
    let n = (0..mesh.faces.len()).map(|f| mesh.face_area_vector(f)).sum::<DVec3>().normalize_or_zero();
    let n = if n == DVec3::ZERO { DVec3::Z } else { n };
    let helper = if n.z.abs() < 0.9 { DVec3::Z } else { DVec3::X };
    let a = helper.cross(n).normalize();
    let b = n.cross(a);
    let centre = mesh.positions.iter().sum::<DVec3>() / mesh.vertex_count().max(1) as f64;
    let flat: Vec<DVec2> =
        mesh.positions.iter().map(|p| DVec2::new((*p - centre).dot(a), (*p - centre).dot(b))).collect();
    // principal axis of the projected points
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for q in &flat {
        sxx += q.x * q.x;
        sxy += q.x * q.y;
        syy += q.y * q.y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (s, c) = angle.sin_cos();
    // rotate by −angle so that the principal axis becomes u; round the rotation away for
    // axis-aligned inputs so that they stay axis-aligned exactly
    let (s, c) = if s.abs() < 1e-12 { (0.0, c.signum()) } else { (s, c) };
    flat.iter().map(|q| DVec2::new(c * q.x + s * q.y, -s * q.x + c * q.y)).collect()
}

/// A triangle's area and the gradients of its three barycentric functions in an isometric frame
/// of its plane (the first axis along its first edge); `None` for a triangle of no area.
pub(super) fn triangle_gradients(mesh: &Mesh, f: usize) -> Option<(f64, [DVec2; 3])> {
    let [x0, x1, x2] = mesh.triangle(f);
    let e1 = (x1 - x0).normalize_or_zero();
    let normal = (x1 - x0).cross(x2 - x0);
    let area = 0.5 * normal.length();
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    let e2 = normal.normalize().cross(e1);
    let q = [DVec2::ZERO, DVec2::new((x1 - x0).dot(e1), 0.0), DVec2::new((x2 - x0).dot(e1), (x2 - x0).dot(e2))];
    let g = std::array::from_fn(|i| {
        let e = q[(i + 2) % 3] - q[(i + 1) % 3];
        DVec2::new(-e.y, e.x) / (2.0 * area)
    });
    Some((area, g))
}

pub(super) fn uv_area(uvs: &[DVec2], f: [u32; 3]) -> f64 {
    let [a, b, c] = f.map(|v| uvs[v as usize]);
    0.5 * (b - a).perp_dot(c - a)
}

/// Triangles whose (u, v) area is not positive.
/// Triangles turned over in `uvs`, or squashed so flat that their area scale is under
/// [`SQUASHED`] of the mesh's mean (one of the map's is then as good as turned over: a vertex on
/// an opposite edge, as the cut disc of a bumped sphere had at 0.009 (u, v) units from the seam,
/// found by the `pipeline` fuzz target).
fn count_flipped(mesh: &Mesh, uvs: &[DVec2]) -> usize {
    let areas: Vec<(f64, f64)> =
        (0..mesh.faces.len()).map(|f| (uv_area(uvs, mesh.faces[f]), 0.5 * mesh.face_area_vector(f).length())).collect();
    let (uv_total, total) = areas.iter().fold((0.0, 0.0), |(u, a), (fu, fa)| (u + fu.max(0.0), a + fa));
    let scale = if total > 0.0 { uv_total / total } else { 0.0 };
    areas.iter().filter(|(uv, area)| *uv <= 0.0 || *uv < SQUASHED * scale * area).count()
}

/// A triangle whose (u, v) area over its 3D area is under this fraction of the mesh's is squashed.
const SQUASHED: f64 = 1e-4;

pub(super) fn region_of(topo: &Topology, uvs: &[DVec2]) -> Result<UvRegion, RegionError> {
    UvRegion::new(topo.boundary_loops.iter().map(|l| l.iter().map(|v| uvs[*v as usize]).collect()).collect())
}

/// Least-squares conformal map with two far-apart boundary vertices pinned, scaled so that the
/// (u, v) area equals the 3D area.
fn lscm(mesh: &Mesh, topo: &Topology) -> Result<Vec<DVec2>, ParametrisationError> {
    let n = mesh.vertex_count();
    // pins: a boundary vertex and the boundary vertex farthest from it
    let boundary: Vec<u32> = topo.boundary_loops.iter().flatten().copied().collect();
    let p0 = boundary[0];
    let p1 = *boundary
        .iter()
        .max_by(|a, b| {
            let da = mesh.positions[**a as usize].distance(mesh.positions[p0 as usize]);
            let db = mesh.positions[**b as usize].distance(mesh.positions[p0 as usize]);
            da.total_cmp(&db)
        })
        .unwrap_or(&p0);
    let pin_uv =
        [(p0, DVec2::ZERO), (p1, DVec2::new(mesh.positions[p0 as usize].distance(mesh.positions[p1 as usize]), 0.0))];
    // unknowns: u of every unpinned vertex, then v
    let mut index = vec![usize::MAX; n];
    let mut free = 0;
    for v in 0..n {
        if v as u32 != p0 && v as u32 != p1 {
            index[v] = free;
            free += 1;
        }
    }
    let dim = 2 * free;
    let pinned = |v: u32| pin_uv.iter().find(|p| p.0 == v).map(|p| p.1);
    let mut triplets = Vec::with_capacity(mesh.faces.len() * 72);
    let mut rhs = Mat::<f64>::zeros(dim, 1);
    for (f, face) in mesh.faces.iter().enumerate() {
        let Some((area, g)) = triangle_gradients(mesh, f) else { continue };
        let w = area.sqrt();
        // residual rows: ∂v/∂x + ∂u/∂y and ∂v/∂y − ∂u/∂x, coefficients on (u_i, v_i)
        let rows: [[(usize, f64); 6]; 2] = [
            [(0, g[0].y), (1, g[1].y), (2, g[2].y), (3, g[0].x), (4, g[1].x), (5, g[2].x)],
            [(0, -g[0].x), (1, -g[1].x), (2, -g[2].x), (3, g[0].y), (4, g[1].y), (5, g[2].y)],
        ];
        for row in &rows {
            // unknown index or pinned value of each local coefficient
            let mut cols = [(usize::MAX, 0.0); 6];
            let mut known = 0.0;
            for (k, &(local, c)) in row.iter().enumerate() {
                let vtx = face[local % 3];
                let is_v = local >= 3;
                let c = c * w;
                match pinned(vtx) {
                    Some(p) => known += c * if is_v { p.y } else { p.x },
                    None => cols[k] = (index[vtx as usize] + if is_v { free } else { 0 }, c),
                }
            }
            for &(i, ci) in &cols {
                if i == usize::MAX {
                    continue;
                }
                rhs[(i, 0)] -= ci * known;
                for &(j, cj) in &cols {
                    if j != usize::MAX && j <= i {
                        triplets.push(Triplet::new(i, j, ci * cj));
                    }
                }
            }
        }
    }
    // a tiny regularisation keeps isolated (unused) vertices from making the matrix singular
    triplets.extend((0..dim).map(|i| Triplet::new(i, i, 1e-12)));
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, &triplets)
        .map_err(|e| ParametrisationError::Solver(format!("{e:?}")))?;
    let llt = a.sp_cholesky(Side::Lower).map_err(|e| ParametrisationError::Solver(format!("{e:?}")))?;
    let x = llt.solve(&rhs);
    let mut uvs = vec![DVec2::ZERO; n];
    for v in 0..n {
        uvs[v] = match pinned(v as u32) {
            Some(p) => p,
            None => DVec2::new(x[(index[v], 0)], x[(index[v] + free, 0)]),
        };
    }
    // scale to the 3D area
    let a3: f64 = (0..mesh.faces.len()).map(|f| 0.5 * mesh.face_area_vector(f).length()).sum();
    let auv: f64 = mesh.faces.iter().map(|f| uv_area(&uvs, *f)).sum();
    if auv > 0.0 {
        let s = (a3 / auv).sqrt();
        uvs.iter_mut().for_each(|p| *p *= s);
    }
    Ok(uvs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A (nu × nv)-quad grid over [0, 1]², each quad split in two, mapped by `f`.
    fn grid(nu: usize, nv: usize, f: impl Fn(f64, f64) -> DVec3) -> Mesh {
        let mut m = Mesh::default();
        for j in 0..=nv {
            for i in 0..=nu {
                m.positions.push(f(i as f64 / nu as f64, j as f64 / nv as f64));
            }
        }
        let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
        for j in 0..nv {
            for i in 0..nu {
                m.faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                m.faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        m
    }

    #[test]
    fn a_height_field_is_projected_onto_its_plane() {
        let m = grid(20, 10, |u, v| DVec3::new(20_000.0 * u, 10_000.0 * v, 1_000.0 * (u * 3.0).sin() * v));
        let p = parametrise(&m).unwrap();
        assert_eq!(p.report.method, ParametrisationMethod::Plane);
        assert_eq!(p.report.flipped_triangles, 0);
        assert_eq!(p.report.holes, 0);
        // the projection keeps lengths in the plane: the u extent is the 20 m side
        let (lo, hi) = p.uvs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| (lo.min(q.x), hi.max(q.x)));
        assert!((hi - lo - 20_000.0).abs() < 500.0, "{}", hi - lo);
    }

    #[test]
    fn a_folded_strip_falls_back_to_a_conformal_map() {
        // a half-cylinder rolled past vertical: 270° of arc, so projection folds
        let m = grid(40, 8, |u, v| {
            let t = -0.75 * std::f64::consts::PI + 1.5 * std::f64::consts::PI * u;
            DVec3::new(5_000.0 * t.sin(), 20_000.0 * v, 5_000.0 * t.cos())
        });
        let p = parametrise(&m).unwrap();
        assert_eq!(p.report.method, ParametrisationMethod::Lscm);
        assert!(p.report.plane_flipped_triangles > 0);
        assert_eq!(p.report.flipped_triangles, 0);
        // a cylinder develops isometrically: LSCM finds it (area ratio 1 everywhere)
        assert!((p.report.area_ratio_max - 1.0).abs() < 1e-3, "{:?}", p.report);
        assert!((p.report.area_ratio_min - 1.0).abs() < 1e-3, "{:?}", p.report);
    }

    #[test]
    fn closed_pieces_and_handles_are_refused() {
        // a tetrahedron is closed
        let tet = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            uvs: None,
            faces: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        };
        assert_eq!(parametrise(&tet).unwrap_err(), ParametrisationError::Closed);
        // two separate triangles
        let two = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::Z + DVec3::X, DVec3::Z + DVec3::Y],
            uvs: None,
            faces: vec![[0, 1, 2], [3, 4, 5]],
        };
        assert_eq!(parametrise(&two).unwrap_err(), ParametrisationError::Pieces(2));
        // two triangles meeting at a vertex (glTF's SimpleMeshes, instanced side by side)
        let bow_tie = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, 2.0 * DVec3::X, DVec3::X + DVec3::Y],
            uvs: None,
            faces: vec![[0, 1, 2], [1, 3, 4]],
        };
        assert!(matches!(parametrise(&bow_tie).unwrap_err(), ParametrisationError::Pinched { vertex: 1, .. }));
        // two triangles hinged on the edge 0-1, their normals turned by 160° (refused) and by
        // 140° (a sharp crease)
        let hinged = |deg: f64| {
            let t = deg.to_radians();
            Mesh {
                positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1.0, 0.0), DVec3::new(0.5, -t.cos(), t.sin())],
                uvs: None,
                faces: vec![[0, 1, 2], [1, 0, 3]],
            }
        };
        match parametrise(&hinged(160.0)).unwrap_err() {
            ParametrisationError::Folded { faces, turn_deg, count, .. } => {
                assert_eq!((faces, count), ([0, 1], 1));
                assert!((turn_deg - 160.0).abs() < 1e-9, "{turn_deg}");
            }
            e => panic!("{e}"),
        }
        assert!(parametrise(&hinged(140.0)).is_ok());
        // an open cylinder is an annulus (two boundary loops, genus 0): fine topologically, and a
        // torus with a hole punched in it has a handle
        let torus = grid(24, 12, |u, v| {
            let (a, b) = (u * std::f64::consts::TAU, v * std::f64::consts::TAU);
            DVec3::new((3.0 + b.cos()) * a.cos(), (3.0 + b.cos()) * a.sin(), b.sin())
        });
        let mut torus = weld(torus);
        torus.faces.remove(0);
        torus.faces.remove(0);
        assert_eq!(parametrise(&torus).unwrap_err(), ParametrisationError::Handles(1));
    }

    /// Merges coincident vertices.
    fn weld(mut m: Mesh) -> Mesh {
        let mut map = Vec::with_capacity(m.positions.len());
        let mut kept: Vec<DVec3> = Vec::new();
        for p in &m.positions {
            match kept.iter().position(|q| q.distance(*p) < 1e-9) {
                Some(k) => map.push(k as u32),
                None => {
                    map.push(kept.len() as u32);
                    kept.push(*p);
                }
            }
        }
        m.faces.iter_mut().for_each(|f| *f = f.map(|v| map[v as usize]));
        m.positions = kept;
        m
    }
}
