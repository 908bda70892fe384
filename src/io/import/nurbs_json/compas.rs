//! COMPAS layouts.
//!
//! COMPAS 2.x `NurbsSurface` (`{"dtype": "compas.geometry/NurbsSurface", "data": {...}}` or the
//! bare data): nested `points` and `weights`, distinct `knots_u/v` with `mults_u/v` (COMPAS 1.x:
//! `u_knots`, `u_mults`, `u_degree`, ...). The row order of `points` is ambiguous between
//! backends, so it is decided from the counts the knots imply; a square grid whose counts cannot
//! tell is read with rows along u, as the Rhino and OCC backends write it.
//!
//! The older compas_nurbs `BSpline` dictionary: nested `control_points`, `degree: [p, q]`,
//! `knot_vector: [U, V]` (complete), optional `weights`. Its points are read as Cartesian, as its
//! class documents them.

use super::{build, point3, NamedSurface, Paths, RawSurface};
use crate::geometry::nurbs::Direction;
use crate::io::import::json_path::{Node, PathError, PathResult};

struct NestedPaths {
    base: String,
    points: &'static str,
    knots: [&'static str; 2],
    degrees: [&'static str; 2],
    transposed: bool,
}

impl NestedPaths {
    fn join(&self, key: &str) -> String {
        if self.base == "$" {
            key.to_string()
        } else {
            format!("{}.{key}", self.base)
        }
    }
    fn ij(&self, i: usize, j: usize) -> (usize, usize) {
        if self.transposed {
            (j, i)
        } else {
            (i, j)
        }
    }
}

impl Paths for NestedPaths {
    fn degree(&self, d: Direction) -> String {
        self.join(self.degrees[(d == Direction::V) as usize])
    }
    fn knots(&self, d: Direction) -> String {
        self.join(self.knots[(d == Direction::V) as usize])
    }
    fn point(&self, i: usize, j: usize) -> String {
        let (a, b) = self.ij(i, j);
        format!("{}[{a}][{b}]", self.join(self.points))
    }
    fn weight(&self, i: usize, j: usize) -> String {
        let (a, b) = self.ij(i, j);
        format!("{}[{a}][{b}]", self.join("weights"))
    }
    fn grid(&self) -> String {
        self.join(self.points)
    }
}

fn nested_points(node: &Node<'_>) -> PathResult<Vec<Vec<glam::DVec3>>> {
    node.items()?.iter().map(|row| row.items()?.iter().map(point3).collect()).collect()
}

fn nested_weights(node: &Node<'_>) -> PathResult<Vec<Vec<f64>>> {
    node.items()?.iter().map(Node::numbers).collect()
}

fn transpose<T: Clone>(g: &[Vec<T>]) -> Vec<Vec<T>> {
    let cols = g.first().map_or(0, Vec::len);
    (0..cols).map(|j| g.iter().filter_map(|r| r.get(j).cloned()).collect()).collect()
}

/// Expands distinct knots with multiplicities into a complete knot vector.
fn expand(knots: &Node<'_>, mults: &Node<'_>) -> PathResult<Vec<f64>> {
    let k = knots.numbers()?;
    let m = mults.items()?;
    if k.len() != m.len() {
        return Err(PathError::new(&mults.path, format!("has {} multiplicities for {} knots", m.len(), k.len())));
    }
    let mut out = Vec::new();
    for (x, mult) in k.iter().zip(&m) {
        let n = mult.usize()?;
        if n == 0 || n > 64 {
            return Err(PathError::new(&mult.path, format!("multiplicity {n} must be between 1 and 64")));
        }
        out.extend(std::iter::repeat_n(*x, n));
    }
    Ok(out)
}

pub(super) fn read(root: &Node<'_>, to_mm: f64) -> PathResult<Vec<NamedSurface>> {
    let data = if root.has("dtype") { root.get("data")? } else { root.clone() };
    let v1 = data.has("u_knots");
    let key = |k2: &'static str, k1: &'static str| if v1 { k1 } else { k2 };
    let (ku, kv, mu, mv, du, dv) = (
        key("knots_u", "u_knots"),
        key("knots_v", "v_knots"),
        key("mults_u", "u_mults"),
        key("mults_v", "v_mults"),
        key("degree_u", "u_degree"),
        key("degree_v", "v_degree"),
    );
    for periodic in [key("is_periodic_u", "is_u_periodic"), key("is_periodic_v", "is_v_periodic")] {
        if let Some(p) = data.opt(periodic) {
            if p.value.as_bool() == Some(true) {
                return Err(PathError::new(&p.path, "periodic surfaces are not supported; export the surface clamped"));
            }
        }
    }
    let degree_u = data.get(du)?.usize()?;
    let degree_v = data.get(dv)?.usize()?;
    let knots_u = expand(&data.get(ku)?, &data.get(mu)?)?;
    let knots_v = expand(&data.get(kv)?, &data.get(mv)?)?;
    let pts_node = data.get("points")?;
    let mut points = nested_points(&pts_node)?;
    let mut weights = match data.opt("weights") {
        Some(w) => Some(nested_weights(&w)?),
        None => None,
    };
    let count_u = knots_u.len().saturating_sub(degree_u + 1);
    let count_v = knots_v.len().saturating_sub(degree_v + 1);
    let rows = points.len();
    let transposed = rows != count_u && rows == count_v;
    if transposed {
        points = transpose(&points);
        weights = weights.map(|w| transpose(&w));
    }
    let name = match root.opt("name") {
        Some(n) => n.str().map(str::to_string).unwrap_or_else(|_| "surface 0".into()),
        None => "surface 0".into(),
    };
    let paths =
        NestedPaths { base: data.path.clone(), points: "points", knots: [ku, kv], degrees: [du, dv], transposed };
    let raw = RawSurface { name, degree_u, degree_v, knots_u, knots_v, points, weights };
    Ok(vec![build(raw, to_mm, &paths)?])
}

pub(super) fn read_compas_nurbs(root: &Node<'_>, to_mm: f64) -> PathResult<Vec<NamedSurface>> {
    let degree = root.get("degree")?;
    let degrees = match degree.items() {
        Ok(d) if d.len() == 2 => [d[0].usize()?, d[1].usize()?],
        Ok(d) => {
            return Err(PathError::new(&degree.path, format!("must hold 2 degrees for a surface, found {}", d.len())))
        }
        Err(_) => {
            return Err(PathError::new(&degree.path, "is a single degree: this is a curve, not a surface"));
        }
    };
    let kv = root.get("knot_vector")?;
    let kvs = kv.items()?;
    if kvs.len() != 2 || kvs[0].numbers().is_err() {
        return Err(PathError::new(&kv.path, "must hold two knot vectors [U, V] for a surface"));
    }
    let points = nested_points(&root.get("control_points")?)?;
    let weights = match root.opt("weights") {
        Some(w) => Some(nested_weights(&w)?),
        None => None,
    };
    let paths = NestedPaths {
        base: "$".into(),
        points: "control_points",
        knots: ["knot_vector[0]", "knot_vector[1]"],
        degrees: ["degree[0]", "degree[1]"],
        transposed: false,
    };
    let raw = RawSurface {
        name: "surface 0".into(),
        degree_u: degrees[0],
        degree_v: degrees[1],
        knots_u: kvs[0].numbers()?,
        knots_v: kvs[1].numbers()?,
        points,
        weights,
    };
    Ok(vec![build(raw, to_mm, &paths)?])
}
