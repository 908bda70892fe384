//! A flattening that is one-to-one on every disc (with holes): a Tutte embedding, then
//! as-rigid-as-possible steps that keep it one-to-one.
//!
//! The conformal map ([`super::param`]) is not guaranteed one-to-one: on strongly curved discs
//! its triangles can turn over or its boundary cross itself. A convex-combination (Tutte)
//! embedding is: with the outer boundary on a circle and every interior vertex an average of its
//! neighbours with positive weights, no triangle turns over (Floater's theorem for
//! triangulated discs). Holes are first closed by a fan around a virtual vertex, so the mesh is a
//! disc; the fans are dropped afterwards, leaving each hole a star-shaped polygon.
//!
//! The embedding is one-to-one but distorted (the boundary is forced onto a circle). It is then
//! relaxed towards an isometry by local–global ARAP steps (a rotation fitted per triangle, then
//! one sparse solve of the fixed stiffness matrix, factored once), with the boundary free. Each
//! step is taken only as far as keeps every triangle's orientation (the first root of each
//! triangle's signed area along the step, as locally injective solvers do), keeps the boundary
//! loops simple and apart, and lowers the energy: a locally injective map whose boundary is
//! simple is one-to-one, so every accepted iterate is.

use faer::prelude::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::{DVec2, DVec3};

use super::mesh::{Mesh, Topology};
use super::param::{region_of, triangle_gradients, uv_area, ParametrisationError};

/// ARAP steps at most; the relaxation stops earlier once a step lowers the energy by less than
/// [`CONVERGED`] of it.
const MAX_STEPS: usize = 200;
const CONVERGED: f64 = 1e-4;

/// The one-to-one flattening of a disc (with holes) and the number of ARAP steps taken.
///
/// # Errors
/// [`ParametrisationError::Solver`] when a sparse factorisation fails, and
/// [`ParametrisationError::Flipped`] when rounding turns a triangle of the embedding over (a mesh
/// whose embedding shrinks triangles below the precision of f64).
///
/// # Complexity
/// Two sparse factorisations of the mesh's (planar-graph) sparsity; then per step O(V + F) and
/// one pair of triangular solves, plus an O(B log B) boundary check.
pub fn flatten(mesh: &Mesh, topo: &Topology) -> Result<(Vec<DVec2>, usize), ParametrisationError> {
    let mut uvs = tutte(mesh, topo)?;
    let flipped = mesh.faces.iter().filter(|f| uv_area(&uvs, **f) <= 0.0).count();
    if flipped > 0 {
        return Err(ParametrisationError::Flipped { flipped, faces: mesh.faces.len() });
    }
    let steps = arap(mesh, topo, &mut uvs)?;
    Ok((uvs, steps))
}

/// Relaxes a one-to-one flattening `uvs` of a disc (with holes) towards an isometry by the same
/// one-to-one ARAP steps as [`flatten`]; returns the number of steps.
///
/// # Errors
/// [`ParametrisationError::Solver`] when the sparse factorisation fails.
pub fn relax_map(mesh: &Mesh, topo: &Topology, uvs: &mut [DVec2]) -> Result<usize, ParametrisationError> {
    arap(mesh, topo, uvs)
}

/// The loop of `topo` taken as the outer boundary: the longest in 3D.
fn outer_loop(mesh: &Mesh, topo: &Topology) -> usize {
    let length = |lp: &[u32]| -> f64 {
        (0..lp.len())
            .map(|k| mesh.positions[lp[k] as usize].distance(mesh.positions[lp[(k + 1) % lp.len()] as usize]))
            .sum()
    };
    (0..topo.boundary_loops.len())
        .max_by(|&a, &b| length(&topo.boundary_loops[a]).total_cmp(&length(&topo.boundary_loops[b])))
        .unwrap_or(0)
}

/// A positive weight per edge of a triangle for the convex combination: the symmetrised
/// mean-value weights tan(θ/2) / |e| of the corners at either end (positive for every
/// non-degenerate triangle, and bounded for degenerate ones).
fn corner_weights(p: [DVec3; 3]) -> [f64; 3] {
    // weight of edge k (corners k and k + 1)
    let mut w = [0.0; 3];
    for k in 0..3 {
        let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
        let len = a.distance(b).max(1e-12);
        // the half-angle tangents at a (between b and c) and at b (between a and c)
        let half = |o: DVec3, x: DVec3, y: DVec3| {
            let (e, f) = (x - o, y - o);
            let denominator = e.length() * f.length() + e.dot(f);
            (e.cross(f).length() / denominator.max(1e-300)).clamp(1e-6, 1e6)
        };
        w[k] = (half(a, b, c) + half(b, a, c)) / len;
    }
    w
}

/// The Tutte embedding: the outer loop on a circle by 3D arc length, every other vertex the
/// weighted mean of its neighbours, holes closed by virtual fans during the solve.
fn tutte(mesh: &Mesh, topo: &Topology) -> Result<Vec<DVec2>, ParametrisationError> {
    let n = mesh.vertex_count();
    let outer = outer_loop(mesh, topo);
    // the triangles of the solve: the mesh's and a fan into each hole around its 3D centroid
    let mut positions = mesh.positions.clone();
    let mut faces = mesh.faces.clone();
    for (k, lp) in topo.boundary_loops.iter().enumerate() {
        if k == outer {
            continue;
        }
        let centre = lp.iter().map(|v| mesh.positions[*v as usize]).sum::<DVec3>() / lp.len() as f64;
        let hub = positions.len() as u32;
        positions.push(centre);
        // the faces run a hole's loop one way; its fan runs it the other way
        faces.extend((0..lp.len()).map(|i| [lp[(i + 1) % lp.len()], lp[i], hub]));
    }
    let all = positions.len();
    // the outer loop on a circle of its 3D length, counter-clockwise as its faces run it
    let lp = &topo.boundary_loops[outer];
    let steps: Vec<f64> = (0..lp.len())
        .map(|k| mesh.positions[lp[k] as usize].distance(mesh.positions[lp[(k + 1) % lp.len()] as usize]))
        .collect();
    let total: f64 = steps.iter().sum();
    let radius = total / std::f64::consts::TAU;
    let mut fixed = vec![None; all];
    let mut along = 0.0;
    for (k, &v) in lp.iter().enumerate() {
        let angle = std::f64::consts::TAU * along / total;
        fixed[v as usize] = Some(radius * DVec2::new(angle.cos(), angle.sin()));
        along += steps[k].max(1e-9 * total);
    }
    let mut index = vec![usize::MAX; all];
    let mut free = 0;
    for v in 0..all {
        if fixed[v].is_none() {
            index[v] = free;
            free += 1;
        }
    }
    let mut uvs: Vec<DVec2> = fixed.iter().map(|f| f.unwrap_or(DVec2::ZERO)).collect();
    if free > 0 {
        let mut triplets = Vec::with_capacity(faces.len() * 9 + free);
        let mut rhs = Mat::<f64>::zeros(free, 2);
        for face in &faces {
            let w = corner_weights(face.map(|v| positions[v as usize]));
            for k in 0..3 {
                let (a, b) = (face[k] as usize, face[(k + 1) % 3] as usize);
                for (i, j) in [(a, b), (b, a)] {
                    let Some(row) = (index[i] != usize::MAX).then_some(index[i]) else { continue };
                    triplets.push(Triplet::new(row, row, w[k]));
                    match fixed[j] {
                        Some(p) => {
                            rhs[(row, 0)] += w[k] * p.x;
                            rhs[(row, 1)] += w[k] * p.y;
                        }
                        // the lower triangle only, for the Cholesky factor
                        None if index[j] < row => triplets.push(Triplet::new(row, index[j], -w[k])),
                        None => {}
                    }
                }
            }
        }
        // a vertex in no face (parametrise allows unused ones) would leave its row empty
        let largest = triplets.iter().map(|t| t.val).fold(0.0, f64::max);
        triplets.extend((0..free).map(|i| Triplet::new(i, i, 1e-12 * largest)));
        let x = solve_spd(free, &triplets, &rhs)?;
        for v in 0..all {
            if index[v] != usize::MAX {
                uvs[v] = DVec2::new(x[(index[v], 0)], x[(index[v], 1)]);
            }
        }
    }
    uvs.truncate(n);
    Ok(uvs)
}

/// Factors the symmetric positive definite matrix given by the lower-triangle `triplets` and
/// solves for `rhs`.
fn solve_spd(
    dim: usize,
    triplets: &[Triplet<usize, usize, f64>],
    rhs: &Mat<f64>,
) -> Result<Mat<f64>, ParametrisationError> {
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, triplets)
        .map_err(|e| ParametrisationError::Solver(format!("{e:?}")))?;
    let llt = a.sp_cholesky(Side::Lower).map_err(|e| ParametrisationError::Solver(format!("{e:?}")))?;
    Ok(llt.solve(rhs))
}

/// A triangle's ARAP data: its 3D area and the gradients of its barycentric functions in an
/// isometric frame of its plane.
struct Element {
    area: f64,
    gradients: [DVec2; 3],
}

/// The Jacobian of `face`'s map from its 3D frame into (u, v), as columns (∂/∂x, ∂/∂y).
fn jacobian(e: &Element, face: [u32; 3], uvs: &[DVec2]) -> (DVec2, DVec2) {
    let mut c = (DVec2::ZERO, DVec2::ZERO);
    for k in 0..3 {
        let x = uvs[face[k] as usize];
        c.0 += x * e.gradients[k].x;
        c.1 += x * e.gradients[k].y;
    }
    c
}

/// The rotation closest to the 2 × 2 matrix with columns `j`, as (cos, sin).
fn closest_rotation(j: (DVec2, DVec2)) -> DVec2 {
    // J = [[a, b], [c, d]] with columns (a, c) and (b, d)
    let (a, c, b, d) = (j.0.x, j.0.y, j.1.x, j.1.y);
    let angle = (c - b).atan2(a + d);
    DVec2::new(angle.cos(), angle.sin())
}

/// The ARAP energy Σ area · ‖J − R‖², with each triangle's best rotation.
fn energy(elements: &[Option<Element>], mesh: &Mesh, uvs: &[DVec2]) -> f64 {
    elements
        .iter()
        .zip(&mesh.faces)
        .filter_map(|(e, f)| e.as_ref().map(|e| (e, f)))
        .map(|(e, f)| {
            let j = jacobian(e, *f, uvs);
            let r = closest_rotation(j);
            let (c0, c1) = (DVec2::new(r.x, r.y), DVec2::new(-r.y, r.x));
            e.area * ((j.0 - c0).length_squared() + (j.1 - c1).length_squared())
        })
        .sum()
}

/// The largest step in (0, 1] along `d` from `uvs` that turns no triangle over: 0.9 of the
/// first positive root of any triangle's signed area.
fn injective_step(mesh: &Mesh, uvs: &[DVec2], d: &[DVec2]) -> f64 {
    let mut t = 1.0_f64;
    for f in &mesh.faces {
        let [a, b, c] = f.map(|v| uvs[v as usize]);
        let [da, db, dc] = f.map(|v| d[v as usize]);
        let (e1, e2, g1, g2) = (b - a, c - a, db - da, dc - da);
        // 2 · area(t) = p + q t + r t²
        let (p, q, r) = (e1.perp_dot(e2), e1.perp_dot(g2) + g1.perp_dot(e2), g1.perp_dot(g2));
        let root = first_positive_root(p, q, r);
        if root < 1.0 / 0.9 {
            t = t.min(0.9 * root);
        }
    }
    t
}

/// The smallest t > 0 with p + q t + r t² = 0 (infinity when there is none).
fn first_positive_root(p: f64, q: f64, r: f64) -> f64 {
    let scale = p.abs().max(q.abs()).max(r.abs());
    if scale == 0.0 {
        return f64::INFINITY;
    }
    let (p, q, r) = (p / scale, q / scale, r / scale);
    let mut roots = [f64::INFINITY; 2];
    if r.abs() < 1e-12 {
        if q != 0.0 {
            roots[0] = -p / q;
        }
    } else {
        let disc = q * q - 4.0 * r * p;
        if disc >= 0.0 {
            // the numerically stable pair
            let s = -0.5 * (q + q.signum() * disc.sqrt());
            roots = [s / r, if s != 0.0 { p / s } else { f64::INFINITY }];
        }
    }
    roots.into_iter().filter(|t| *t > 0.0).fold(f64::INFINITY, f64::min)
}

/// Relaxes the one-to-one `uvs` towards an isometry by ARAP steps that keep it one-to-one
/// (see the module comment); returns the number of steps taken.
fn arap(mesh: &Mesh, topo: &Topology, uvs: &mut [DVec2]) -> Result<usize, ParametrisationError> {
    let n = mesh.vertex_count();
    let elements: Vec<Option<Element>> = (0..mesh.faces.len())
        .map(|f| triangle_gradients(mesh, f).map(|(area, gradients)| Element { area, gradients }))
        .collect();
    // the stiffness matrix Σ area · ∇φi · ∇φj, with vertex `pin` held where it is
    let pin = mesh.faces[0][0] as usize;
    let index: Vec<usize> = (0..n)
        .map(|v| {
            if v < pin {
                v
            } else if v > pin {
                v - 1
            } else {
                usize::MAX
            }
        })
        .collect();
    let dim = n - 1;
    let mut triplets = Vec::with_capacity(mesh.faces.len() * 6 + dim);
    for (e, face) in elements.iter().zip(&mesh.faces) {
        let Some(e) = e else { continue };
        for i in 0..3 {
            for j in 0..3 {
                let (r, c) = (index[face[i] as usize], index[face[j] as usize]);
                if r != usize::MAX && c != usize::MAX && c <= r {
                    triplets.push(Triplet::new(r, c, e.area * e.gradients[i].dot(e.gradients[j])));
                }
            }
        }
    }
    // vertices only in degenerate triangles would make the matrix singular
    let scale = elements.iter().flatten().map(|e| e.area * e.gradients[0].length_squared()).fold(0.0, f64::max);
    triplets.extend((0..dim).map(|i| Triplet::new(i, i, 1e-12 * scale)));
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, &triplets)
        .map_err(|e| ParametrisationError::Solver(format!("{e:?}")))?;
    let llt = a.sp_cholesky(Side::Lower).map_err(|e| ParametrisationError::Solver(format!("{e:?}")))?;
    let mut current = energy(&elements, mesh, uvs);
    let mut target = vec![DVec2::ZERO; n];
    let mut trial = vec![DVec2::ZERO; n];
    let mut d = vec![DVec2::ZERO; n];
    for step in 0..MAX_STEPS {
        // local: the best rotation per triangle; global: the positions those rotations ask for
        let mut rhs = Mat::<f64>::zeros(dim, 2);
        for (e, face) in elements.iter().zip(&mesh.faces) {
            let Some(e) = e else { continue };
            let r = closest_rotation(jacobian(e, *face, uvs));
            for k in 0..3 {
                let row = index[face[k] as usize];
                let pinned = uvs[pin];
                // Σ area · R · ∇φk, less the pinned vertex's column of the stiffness matrix
                let g = e.gradients[k];
                let rg = DVec2::new(r.x * g.x - r.y * g.y, r.y * g.x + r.x * g.y);
                let mut b = e.area * rg;
                for (m, &other) in face.iter().enumerate() {
                    if other as usize == pin {
                        b -= e.area * e.gradients[m].dot(g) * pinned;
                    }
                }
                if row != usize::MAX {
                    rhs[(row, 0)] += b.x;
                    rhs[(row, 1)] += b.y;
                }
            }
        }
        let x = llt.solve(&rhs);
        for v in 0..n {
            target[v] = if v == pin { uvs[v] } else { DVec2::new(x[(index[v], 0)], x[(index[v], 1)]) };
            d[v] = target[v] - uvs[v];
        }
        // as far along as keeps the map one-to-one and lowers the energy
        let mut t = injective_step(mesh, uvs, &d);
        let mut accepted = None;
        while t > 1e-6 {
            for v in 0..n {
                trial[v] = uvs[v] + t * d[v];
            }
            let e = energy(&elements, mesh, &trial);
            if e < current && region_of(topo, &trial).is_ok() {
                accepted = Some(e);
                break;
            }
            t *= 0.5;
        }
        let Some(e) = accepted else { return Ok(step) };
        uvs.copy_from_slice(&trial);
        let gain = (current - e) / current.max(1e-300);
        current = e;
        if gain < CONVERGED {
            return Ok(step + 1);
        }
    }
    Ok(MAX_STEPS)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An annulus of `rings` × `sectors` quads (each split in two) between radii `inner` and
    /// `outer`, counter-clockwise seen from +z, mapped by `f`.
    fn annulus(rings: usize, sectors: usize, inner: f64, outer: f64, f: impl Fn(f64, f64) -> DVec3) -> Mesh {
        let mut mesh = Mesh::default();
        for i in 0..=rings {
            let r = inner + (outer - inner) * i as f64 / rings as f64;
            for j in 0..sectors {
                let t = std::f64::consts::TAU * j as f64 / sectors as f64;
                mesh.positions.push(f(r * t.cos(), r * t.sin()));
            }
        }
        let at = |i: usize, j: usize| (i * sectors + j % sectors) as u32;
        for i in 0..rings {
            for j in 0..sectors {
                mesh.faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                mesh.faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        mesh
    }

    /// Enneper's surface over the parameter plane, scaled by 1,000.
    fn enneper(u: f64, v: f64) -> DVec3 {
        1_000.0 * DVec3::new(u - u * u * u / 3.0 + u * v * v, v - v * v * v / 3.0 + v * u * u, u * u - v * v)
    }

    /// An annulus of Enneper's surface reaching far past where it passes through itself: flat
    /// in (u, v) one-to-one, its hole kept a hole, and nearer an isometry than the embedding.
    #[test]
    fn a_strongly_curved_annulus_flattens_one_to_one_with_its_hole() {
        let mesh = annulus(24, 96, 0.6, 3.0, enneper);
        let topo = mesh.topology();
        assert_eq!(topo.boundary_loops.len(), 2);
        let embedding = tutte(&mesh, &topo).unwrap();
        let (uvs, steps) = flatten(&mesh, &topo).unwrap();
        assert!(steps > 0);
        for f in &mesh.faces {
            assert!(uv_area(&uvs, *f) > 0.0, "face {f:?} turned over");
        }
        let region = region_of(&topo, &uvs).expect("the flattened boundary is simple");
        assert_eq!(region.hole_count(), 1);
        let elements: Vec<Option<Element>> = (0..mesh.faces.len())
            .map(|f| triangle_gradients(&mesh, f).map(|(area, gradients)| Element { area, gradients }))
            .collect();
        let (before, after) = (energy(&elements, &mesh, &embedding), energy(&elements, &mesh, &uvs));
        assert!(after < 0.5 * before, "ARAP energy {before} -> {after}");
    }

    #[test]
    fn roots_of_the_area_along_a_step() {
        // 2 − 3t + t² = (1 − t)(2 − t)
        assert!((first_positive_root(2.0, -3.0, 1.0) - 1.0).abs() < 1e-12);
        // 1 + t: no positive root
        assert_eq!(first_positive_root(1.0, 1.0, 0.0), f64::INFINITY);
        // 1 − 4t (linear)
        assert!((first_positive_root(1.0, -4.0, 0.0) - 0.25).abs() < 1e-12);
        // 1 + t²: none
        assert_eq!(first_positive_root(1.0, 0.0, 1.0), f64::INFINITY);
    }

    #[test]
    fn the_closest_rotation_of_a_scaled_rotation_is_the_rotation() {
        let angle = 0.7_f64;
        let (s, c) = angle.sin_cos();
        let r = closest_rotation((3.0 * DVec2::new(c, s), 3.0 * DVec2::new(-s, c)));
        assert!((r - DVec2::new(c, s)).length() < 1e-12);
    }
}
