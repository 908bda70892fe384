//! Dynamic relaxation in parameter space (the method's second stage).
//!
//! Every edge is a spring toward one common rest length. Spring forces are summed in 3D, mapped to
//! (u, v) through the surface Jacobian (`Δuv = (JᵀJ)⁻¹ Jᵀ F`, the tangent move that best realises
//! the force), and integrated with fictitious masses and kinetic (or viscous) damping. Nodes move
//! only in (u, v) and are lifted onto the surface after every step, so they stay exactly on it.
//! Boundary nodes slide along the boundary; corners stay fixed; a step that would flip a triangle
//! in (u, v) is refused for the nodes involved, so the relaxed mesh never folds.

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::{Mesh, ReferenceSurface, Topology};

/// Damping of the pseudo-dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Damping {
    /// Kinetic damping: velocities are zeroed whenever the kinetic energy peaks (Barnes).
    Kinetic,
    /// Viscous damping: velocities are multiplied by `factor` (0..1) every step.
    Viscous { factor: f64 },
}

/// Options of [`relax`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RelaxOptions {
    /// Most iterations (default 300, as in the paper).
    pub max_iterations: usize,
    /// Stop when the largest tangential force falls below this fraction of the mean edge length
    /// (default 1e-5).
    pub residual_tolerance: f64,
    /// Common rest length in mm; `None` (default) takes `rest_length_factor` × the mean initial
    /// edge length.
    pub rest_length_mm: Option<f64>,
    /// Rest length as a fraction of the mean initial edge length when `rest_length_mm` is unset
    /// (default 0.5). Below 1 so that every spring pulls: with the rest length at the mean, half
    /// the springs push, and a compressed sheet held at its boundary buckles in-plane on fine
    /// meshes (on the saddle at 180k triangles and more the relaxation then widens the length
    /// range instead of narrowing it); 0.8 still buckles at a million triangles.
    pub rest_length_factor: f64,
    /// Damping scheme (default kinetic).
    pub damping: Damping,
    /// A boundary node whose boundary turns by more than this angle in (u, v) is a fixed corner
    /// (default 30°).
    pub corner_angle_deg: f64,
}

impl Default for RelaxOptions {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            residual_tolerance: 1e-5,
            rest_length_mm: None,
            rest_length_factor: 0.5,
            damping: Damping::Kinetic,
            corner_angle_deg: 30.0,
        }
    }
}

/// What a relaxation did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RelaxReport {
    pub iterations: usize,
    pub converged: bool,
    /// Final largest tangential force relative to the mean initial edge length.
    pub residual: f64,
    pub rest_length_mm: f64,
    /// Node moves refused because they would have flipped a triangle in (u, v).
    pub refused_moves: usize,
    pub fixed_nodes: usize,
    pub sliding_nodes: usize,
}

/// Why relaxation could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RelaxError {
    #[error("the mesh has no (u, v) parameters to relax in")]
    NoParameters,
    #[error("rest length must be finite and >= 0 mm, got {0}")]
    BadRestLength(f64),
    #[error("viscous damping factor must be in [0, 1), got {0}")]
    BadDamping(f64),
    #[error("the mesh has no edges")]
    NoEdges,
}

/// How a node may move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeConstraint {
    Free,
    /// Moves only along this unit direction in (u, v) (a boundary tangent).
    Slide(DVec2),
    Fixed,
}

/// Constraints of the boundary nodes: each slides along the chord of its two boundary
/// neighbours; where the boundary turns by more than `corner_angle_deg`, it is fixed.
pub fn boundary_constraints(mesh: &Mesh, topo: &Topology, uvs: &[DVec2], corner_angle_deg: f64) -> Vec<NodeConstraint> {
    let mut c = vec![NodeConstraint::Free; mesh.vertex_count()];
    let cos_limit = corner_angle_deg.to_radians().cos();
    for lp in &topo.boundary_loops {
        let n = lp.len();
        for k in 0..n {
            let (prev, cur, next) = (lp[(k + n - 1) % n], lp[k], lp[(k + 1) % n]);
            let a = (uvs[cur as usize] - uvs[prev as usize]).normalize_or_zero();
            let b = (uvs[next as usize] - uvs[cur as usize]).normalize_or_zero();
            let constraint = if n < 3 || a.dot(b) < cos_limit {
                NodeConstraint::Fixed
            } else {
                NodeConstraint::Slide((uvs[next as usize] - uvs[prev as usize]).normalize_or_zero())
            };
            // a vertex on two loops (pinched) is fixed
            c[cur as usize] = match c[cur as usize] {
                NodeConstraint::Free => constraint,
                _ => NodeConstraint::Fixed,
            };
        }
    }
    c
}

/// Relaxes `mesh` on `surface` in (u, v). Positions are re-lifted from the new (u, v).
///
/// `on_iteration(done, total)` is called after every iteration (for progress display).
///
/// # Errors
/// [`RelaxError`] when the mesh has no parameters or edges, or an option is out of range.
///
/// # Complexity
/// O(V + E) per iteration, parallel over vertices; deterministic for any thread count (each
/// vertex sums its own edges in a fixed order).
pub fn relax(
    mesh: &mut Mesh,
    topo: &Topology,
    surface: &dyn ReferenceSurface,
    options: &RelaxOptions,
    on_iteration: &mut dyn FnMut(usize, usize),
) -> Result<RelaxReport, RelaxError> {
    relax_pinned(mesh, topo, surface, options, &[], on_iteration)
}

/// As [`relax`], with the nodes marked in `pinned` (when it is not empty) held where they are
/// (the nodes on a seam, whose twins on its other side must stay at the same point).
///
/// # Errors
/// As [`relax`].
pub fn relax_pinned(
    mesh: &mut Mesh,
    topo: &Topology,
    surface: &dyn ReferenceSurface,
    options: &RelaxOptions,
    pinned: &[bool],
    on_iteration: &mut dyn FnMut(usize, usize),
) -> Result<RelaxReport, RelaxError> {
    let Some(mut uvs) = mesh.uvs.clone() else {
        return Err(RelaxError::NoParameters);
    };
    if topo.edges.is_empty() {
        return Err(RelaxError::NoEdges);
    }
    if let Damping::Viscous { factor } = options.damping {
        if !(0.0..1.0).contains(&factor) {
            return Err(RelaxError::BadDamping(factor));
        }
    }
    let lengths = topo.edge_lengths(mesh);
    let mean_length = lengths.iter().sum::<f64>() / lengths.len() as f64;
    let rest = options.rest_length_mm.unwrap_or(options.rest_length_factor * mean_length);
    if !(rest.is_finite() && rest >= 0.0) {
        return Err(RelaxError::BadRestLength(rest));
    }
    let mut constraints = boundary_constraints(mesh, topo, &uvs, options.corner_angle_deg);
    for (c, _) in constraints.iter_mut().zip(pinned).filter(|(_, p)| **p) {
        *c = NodeConstraint::Fixed;
    }
    let n = mesh.vertex_count();
    let neighbours = Neighbours::of(topo, n);
    let vertex_faces = vertex_faces(mesh);
    let area_floor: Vec<f64> = mesh.faces.iter().map(|f| MIN_AREA_FRACTION * signed_area(&uvs, *f)).collect();
    let mut velocity = vec![DVec2::ZERO; n];
    // point and tangents of every node, evaluated once per iteration (each node keeps the
    // surface's location hint from the last one); the points apart, as the force loop reads
    // them for every neighbour
    let mut hints = vec![u32::MAX; n];
    let mut points = vec![DVec3::ZERO; n];
    let mut tangents = vec![(DVec3::ZERO, DVec3::ZERO); n];
    let evaluate = |uvs: &[DVec2], hints: &mut [u32], points: &mut [DVec3], tangents: &mut [(DVec3, DVec3)]| {
        (uvs, hints, points, tangents).into_par_iter().for_each(|(uv, h, p, t)| {
            let (x, du, dv) = surface.jacobian_cached(*uv, h);
            (*p, *t) = (x, (du, dv));
        });
    };
    evaluate(&uvs, &mut hints, &mut points, &mut tangents);
    // per node: the tangential length of its move and its kinetic energy
    let mut terms = vec![(0.0, 0.0); n];
    let mut candidate = uvs.clone();
    let mut previous_energy = 0.0;
    let mut report = RelaxReport {
        iterations: 0,
        converged: false,
        residual: f64::INFINITY,
        rest_length_mm: rest,
        refused_moves: 0,
        fixed_nodes: constraints.iter().filter(|c| **c == NodeConstraint::Fixed).count(),
        sliding_nodes: constraints.iter().filter(|c| matches!(c, NodeConstraint::Slide(_))).count(),
    };
    for it in 0..options.max_iterations {
        // 1. forces, mapped into (u, v), and 2. the velocities they give
        // fictitious mass (dt = 1): the incident stiffness, axial (1 per spring) plus geometric
        // (|l − rest| / l), recomputed every step so that short, stiff edges stay stable
        (&mut velocity, &mut terms).into_par_iter().enumerate().for_each(|(v, (w, term))| {
            let (du, dv) = tangents[v];
            let (step, tangential, mass) = if constraints[v] == NodeConstraint::Fixed {
                (DVec2::ZERO, 0.0, 1.0)
            } else {
                let x = points[v];
                let mut f = DVec3::ZERO;
                let mut mass = 0.0;
                for &o in neighbours.of_vertex(v) {
                    let d = points[o as usize] - x;
                    let l = d.length();
                    if l > 0.0 {
                        f += d * ((l - rest) / l);
                        mass += 1.0 + ((l - rest) / l).abs();
                    }
                }
                let g = [du.dot(du), du.dot(dv), dv.dot(dv)];
                let rhs = DVec2::new(du.dot(f), dv.dot(f));
                let mut duv = solve_sym2(g, rhs);
                if let NodeConstraint::Slide(t) = constraints[v] {
                    duv = t * duv.dot(t);
                }
                let tangential = (du * duv.x + dv * duv.y).length();
                let mass = mass.max(1.0);
                (duv / mass, tangential, mass)
            };
            *w = match options.damping {
                Damping::Kinetic => *w + step,
                Damping::Viscous { factor } => *w * factor + step,
            };
            let energy = match options.damping {
                Damping::Kinetic => mass * (du * w.x + dv * w.y).length_squared(),
                Damping::Viscous { .. } => 0.0,
            };
            *term = (tangential, energy);
        });
        let residual = terms.iter().map(|t| t.0).fold(0.0, f64::max) / mean_length;
        report.residual = residual;
        report.iterations = it + 1;
        if residual < options.residual_tolerance {
            report.converged = true;
            on_iteration(it + 1, options.max_iterations);
            break;
        }
        if let Damping::Kinetic = options.damping {
            // summed in node order whatever the thread count
            let energy: f64 = terms.iter().map(|t| t.1).sum();
            if energy < previous_energy {
                // past the energy peak: restart from rest
                velocity.iter_mut().for_each(|w| *w = DVec2::ZERO);
                previous_energy = 0.0;
                on_iteration(it + 1, options.max_iterations);
                continue;
            }
            previous_energy = energy;
        }
        // 3. the moves: free nodes stay in the domain, sliding nodes on its boundary
        (&mut candidate, &uvs, &velocity, (&constraints, &hints)).into_par_iter().for_each(
            |(c, uv, w, (constraint, hint))| {
                *c = match constraint {
                    NodeConstraint::Fixed => *uv,
                    NodeConstraint::Slide(_) => surface.snap_to_boundary(*uv + *w),
                    NodeConstraint::Free => surface.clamp_to_domain_cached(*uv + *w, *hint),
                };
            },
        );
        // 4. refuse moves that flip a triangle in (u, v)
        let refused = refuse_flips(mesh, &vertex_faces, &area_floor, &uvs, &mut candidate);
        for &v in &refused {
            velocity[v] = DVec2::ZERO;
        }
        report.refused_moves += refused.len();
        std::mem::swap(&mut uvs, &mut candidate);
        evaluate(&uvs, &mut hints, &mut points, &mut tangents);
        on_iteration(it + 1, options.max_iterations);
    }
    mesh.positions = points;
    mesh.uvs = Some(uvs);
    Ok(report)
}

/// The vertices joined to each vertex, in the order of [`Topology::vertex_edges`] (so that
/// force sums keep their order), as one flat list.
struct Neighbours {
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Neighbours {
    fn of(topo: &Topology, n: usize) -> Self {
        let mut offsets = Vec::with_capacity(n + 1);
        let mut items = Vec::with_capacity(2 * topo.edges.len());
        offsets.push(0);
        for v in 0..n {
            items.extend(topo.vertex_edges(v).iter().map(|&e| topo.other(e, v as u32)));
            offsets.push(items.len() as u32);
        }
        Self { offsets, items }
    }

    fn of_vertex(&self, v: usize) -> &[u32] {
        &self.items[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// Minimum signed uv area, relative to its area before relaxation, that a triangle must keep.
const MIN_AREA_FRACTION: f64 = 0.05;

/// Faces around each vertex (CSR as a `Vec<Vec<u32>>` is fine at this size).
fn vertex_faces(mesh: &Mesh) -> Vec<Vec<u32>> {
    let mut vf = vec![Vec::new(); mesh.vertex_count()];
    for (f, face) in mesh.faces.iter().enumerate() {
        for &v in face {
            vf[v as usize].push(f as u32);
        }
    }
    vf
}

fn signed_area(uvs: &[DVec2], face: [u32; 3]) -> f64 {
    let [a, b, c] = face.map(|v| uvs[v as usize]);
    0.5 * (b - a).perp_dot(c - a)
}

/// Faces per piece of the parallel check for flips.
const FLIP_PIECE: usize = 1 << 12;

/// Resets to `old` every vertex of a face whose uv area would drop below its `floor`, repeating
/// until no face does. Returns the reset vertices.
fn refuse_flips(mesh: &Mesh, vertex_faces: &[Vec<u32>], floor: &[f64], old: &[DVec2], new: &mut [DVec2]) -> Vec<usize> {
    let is_bad = |new: &[DVec2], f: u32| signed_area(new, mesh.faces[f as usize]) < floor[f as usize];
    // every face once, in parallel; after that only the faces around reset vertices
    let mut bad: Vec<u32> = {
        let new = &*new;
        // in pieces that list their bad faces (usually none, so no list is allocated; a
        // parallel `filter` would collect through a list of vectors, 0.1 ms more a step)
        let pieces: Vec<Vec<u32>> = (0..mesh.faces.len().div_ceil(FLIP_PIECE))
            .into_par_iter()
            .map(|k| {
                let faces = (k * FLIP_PIECE) as u32..((k + 1) * FLIP_PIECE).min(mesh.faces.len()) as u32;
                faces.filter(|&f| is_bad(new, f)).collect()
            })
            .collect();
        pieces.concat()
    };
    let mut refused = Vec::new();
    while !bad.is_empty() {
        let mut suspects = Vec::new();
        for f in bad {
            for v in mesh.faces[f as usize] {
                let v = v as usize;
                if new[v] != old[v] {
                    new[v] = old[v];
                    refused.push(v);
                    suspects.extend_from_slice(&vertex_faces[v]);
                }
            }
        }
        suspects.sort_unstable();
        suspects.dedup();
        bad = suspects.into_iter().filter(|&f| is_bad(new, f)).collect();
    }
    refused.sort_unstable();
    refused.dedup();
    refused
}

/// Solves the symmetric 2×2 system [[g0, g1], [g1, g2]] x = b (zero when singular).
fn solve_sym2(g: [f64; 3], b: DVec2) -> DVec2 {
    let det = g[0] * g[2] - g[1] * g[1];
    if det.abs() <= f64::EPSILON * (g[0] * g[2]).abs() || det == 0.0 {
        return DVec2::ZERO;
    }
    DVec2::new(g[2] * b.x - g[1] * b.y, g[0] * b.y - g[1] * b.x) / det
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::EdgeStats;
    use crate::geometry::shapes;
    use crate::tessellation::{grid, GridOptions};

    #[test]
    fn relaxation_narrows_edge_lengths_on_the_saddle_and_keeps_nodes_on_it() {
        let s = shapes::saddle();
        let mut m = grid(&s, &GridOptions::default()).unwrap();
        let topo = m.topology();
        let before = EdgeStats::of(&topo.edge_lengths(&m));
        let corners_before: Vec<DVec3> = [0usize, m.vertex_count() - 1].iter().map(|&v| m.positions[v]).collect();
        let r = relax(&mut m, &topo, &s, &RelaxOptions::default(), &mut |_, _| {}).unwrap();
        let after = EdgeStats::of(&topo.edge_lengths(&m));
        assert!(after.max - after.min < before.max - before.min, "range {before:?} -> {after:?}");
        assert!(after.std < before.std, "std {before:?} -> {after:?}");
        assert_eq!(r.fixed_nodes, 4);
        // on the surface exactly, and corners unmoved
        for (p, uv) in m.positions.iter().zip(m.uvs.as_ref().unwrap()) {
            assert!(p.distance(s.point(*uv)) < 1e-9);
        }
        assert_eq!(m.positions[0], corners_before[0]);
        assert_eq!(m.positions[m.vertex_count() - 1], corners_before[1]);
        // boundary nodes still on the domain boundary
        let (lo, hi) = s.domain();
        for (v, uv) in m.uvs.as_ref().unwrap().iter().enumerate() {
            if topo.is_boundary_vertex[v] {
                let on = [uv.x - lo.x, hi.x - uv.x, uv.y - lo.y, hi.y - uv.y].iter().any(|d| d.abs() < 1e-12);
                assert!(on, "boundary vertex {v} left the boundary: {uv}");
            }
        }
        // nothing flipped
        let uvs = m.uvs.as_ref().unwrap();
        assert!(m.faces.iter().all(|f| signed_area(uvs, *f) > 0.0));
    }

    /// A common rest length at the mean edge length puts half the springs in compression; on a
    /// fine grid the compressed sheet buckles in-plane and the relaxation widens the length range.
    /// The default (half the mean) keeps every spring in tension and narrows it.
    #[test]
    fn fine_grids_relax_without_buckling() {
        let s = shapes::saddle();
        let opts = GridOptions { density: crate::tessellation::Density::Grid { u: 300, v: 300 }, ..Default::default() };
        let m0 = grid(&s, &opts).unwrap();
        let topo = m0.topology();
        let before = EdgeStats::of(&topo.edge_lengths(&m0));
        let run = |factor: f64| {
            let mut m = m0.clone();
            let o = RelaxOptions { rest_length_factor: factor, ..Default::default() };
            let r = relax(&mut m, &topo, &s, &o, &mut |_, _| {}).unwrap();
            (EdgeStats::of(&topo.edge_lengths(&m)), r)
        };
        let (default, report) = run(RelaxOptions::default().rest_length_factor);
        assert!(default.range() < 0.5 * before.range(), "{before:?} -> {default:?}");
        assert_eq!(report.refused_moves, 0);
        let (at_mean, report) = run(1.0);
        assert!(at_mean.range() > before.range(), "buckling no longer seen: {before:?} -> {at_mean:?}");
        assert!(report.refused_moves > 0);
    }

    #[test]
    fn viscous_damping_also_narrows_the_lengths() {
        let s = shapes::saddle();
        let mut m = grid(&s, &GridOptions::default()).unwrap();
        let topo = m.topology();
        let before = EdgeStats::of(&topo.edge_lengths(&m));
        let opts = RelaxOptions { damping: Damping::Viscous { factor: 0.8 }, ..Default::default() };
        relax(&mut m, &topo, &s, &opts, &mut |_, _| {}).unwrap();
        let after = EdgeStats::of(&topo.edge_lengths(&m));
        assert!(after.std < before.std && after.range() < before.range(), "{before:?} -> {after:?}");
        let bad = RelaxOptions { damping: Damping::Viscous { factor: 1.5 }, ..Default::default() };
        assert_eq!(relax(&mut m, &topo, &s, &bad, &mut |_, _| {}), Err(RelaxError::BadDamping(1.5)));
    }
}
