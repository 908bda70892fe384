//! Kratos IgaApplication / Cocodrilo `.cad.json` B-reps (Rhino exports): every face of every
//! B-rep, with its surface (complete knot vectors, control points `[id, [x, y, z, w]]` with u
//! varying fastest, Cartesian coordinates) and its boundary loops, whose trimming curves are 2D
//! NURBS curves in the surface's parameter plane (`[u, v, 0, w]`), sampled into polygons.

use glam::DVec2;

use super::{build, check_flat_count, NamedSurface, Paths, RawSurface};
use crate::geometry::curve::NurbsCurve2;
use crate::geometry::nurbs::Direction;
use crate::io::import::json_path::{Node, PathError, PathResult};

struct CadPaths {
    base: String,
    count_u: usize,
}

impl Paths for CadPaths {
    fn degree(&self, _: Direction) -> String {
        format!("{}.degrees", self.base)
    }
    fn knots(&self, d: Direction) -> String {
        format!("{}.knot_vectors[{}]", self.base, if d == Direction::U { 0 } else { 1 })
    }
    fn point(&self, i: usize, j: usize) -> String {
        format!("{}.control_points[{}]", self.base, i + self.count_u * j)
    }
    fn weight(&self, i: usize, j: usize) -> String {
        format!("{}.control_points[{}][1][3]", self.base, i + self.count_u * j)
    }
    fn grid(&self) -> String {
        format!("{}.control_points", self.base)
    }
}

/// `[id, [x, y, z, w]]` → the coordinates and the weight.
fn weighted_point(node: &Node<'_>) -> PathResult<([f64; 3], f64)> {
    let items = node.items()?;
    let coords = match items.as_slice() {
        [_, c] => c.point(4, 4)?,
        _ => return Err(PathError::new(&node.path, "expected [id, [x, y, z, w]]")),
    };
    Ok(([coords[0], coords[1], coords[2]], coords[3]))
}

pub(super) fn read(root: &Node<'_>, to_mm: f64) -> PathResult<Vec<NamedSurface>> {
    let mut out = Vec::new();
    for brep in root.get("breps")?.items()? {
        for face in brep.get("faces")?.items()? {
            out.push(read_face(&face, to_mm)?);
        }
    }
    Ok(out)
}

fn read_face(face: &Node<'_>, to_mm: f64) -> PathResult<NamedSurface> {
    let s = face.get("surface")?;
    let degrees = s.get("degrees")?;
    let [p, q] = degrees.items()?.iter().map(Node::usize).collect::<PathResult<Vec<_>>>()?[..] else {
        return Err(PathError::new(&degrees.path, "expected two degrees [p, q]"));
    };
    let kv = s.get("knot_vectors")?;
    let knots = kv.items()?.iter().map(Node::numbers).collect::<PathResult<Vec<_>>>()?;
    let [knots_u, knots_v] =
        <[Vec<f64>; 2]>::try_from(knots).map_err(|_| PathError::new(&kv.path, "expected two knot vectors"))?;
    let count_u = knots_u.len().saturating_sub(p + 1);
    let count_v = knots_v.len().saturating_sub(q + 1);
    let cp = s.get("control_points")?;
    let flat = cp.items()?.iter().map(weighted_point).collect::<PathResult<Vec<_>>>()?;
    check_flat_count(&cp, flat.len(), count_u, count_v)?;
    let at = |i: usize, j: usize| flat[i + count_u * j];
    let points = (0..count_u).map(|i| (0..count_v).map(|j| at(i, j).0.into()).collect()).collect();
    let weights = Some((0..count_u).map(|i| (0..count_v).map(|j| at(i, j).1).collect()).collect());
    let name = match face.opt("brep_id") {
        Some(id) => format!("face {}", id.value),
        None => face.path.clone(),
    };
    let raw = RawSurface { name, degree_u: p, degree_v: q, knots_u, knots_v, points, weights };
    let mut named = build(raw, to_mm, &CadPaths { base: s.path.clone(), count_u })?;
    let (lo, hi) = named.surface.domain();
    let tolerance = 1e-4 * (hi - lo).max_element();
    let mut loops = Vec::new();
    if let Some(list) = face.opt("boundary_loops") {
        for lp in list.items()? {
            let polygon = read_loop(&lp, tolerance)?;
            if polygon.len() < 3 {
                return Err(PathError::new(
                    &lp.path,
                    format!("the trimming curves give {} distinct points, not a loop", polygon.len()),
                ));
            }
            loops.push(polygon);
        }
    }
    named.trim = (!loops.is_empty()).then_some(loops);
    Ok(named)
}

/// One boundary loop as a closed polygon (last point not repeated).
fn read_loop(lp: &Node<'_>, tolerance: f64) -> PathResult<Vec<DVec2>> {
    let mut polygon: Vec<DVec2> = Vec::new();
    for curve in lp.get("trimming_curves")?.items()? {
        let pc = curve.get("parameter_curve")?;
        let degree = pc.get("degree")?.usize()?;
        let knots = pc.get("knot_vector")?.numbers()?;
        let cps = pc.get("control_points")?;
        let pts = cps.items()?.iter().map(weighted_point).collect::<PathResult<Vec<_>>>()?;
        let uv: Vec<DVec2> = pts.iter().map(|(c, _)| DVec2::new(c[0], c[1])).collect();
        let w: Vec<f64> = pts.iter().map(|(_, w)| *w).collect();
        let c = NurbsCurve2::new(degree, knots, &uv, Some(&w)).map_err(|e| PathError::new(&pc.path, e.to_string()))?;
        let (mut a, mut b) = c.domain();
        if let Some(r) = pc.opt("active_range") {
            let r = r.point(2, 2)?;
            (a, b) = (r[0], r[1]);
        }
        let forward = match curve.opt("curve_direction") {
            Some(d) => d.value.as_bool().ok_or_else(|| PathError::new(&d.path, "expected true or false"))?,
            None => true,
        };
        let mut run = if forward { c.sample(a, b, tolerance) } else { c.sample(b, a, tolerance) };
        if polygon.last().zip(run.first()).is_some_and(|(l, f)| l.distance(*f) <= tolerance) {
            run.remove(0);
        }
        polygon.extend(run);
    }
    if polygon.len() > 1 && polygon[0].distance(polygon[polygon.len() - 1]) <= tolerance {
        polygon.pop();
    }
    Ok(polygon)
}
