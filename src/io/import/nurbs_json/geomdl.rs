//! geomdl's exchange JSON: `shape.data[k]` with `degree_u/v`, `size_u/v`, complete
//! `knotvector_u/v`, flat `control_points.points` with v varying fastest (`idx = j + size_v·i`),
//! optional flat `control_points.weights`; coordinates are Cartesian.

use super::{build, point3, NamedSurface, Paths, RawSurface};
use crate::geometry::nurbs::Direction;
use crate::io::import::json_path::{Node, PathError, PathResult};

struct GeomdlPaths {
    base: String,
    size_v: usize,
}

impl Paths for GeomdlPaths {
    fn degree(&self, d: Direction) -> String {
        format!("{}.degree_{d}", self.base)
    }
    fn knots(&self, d: Direction) -> String {
        format!("{}.knotvector_{d}", self.base)
    }
    fn point(&self, i: usize, j: usize) -> String {
        format!("{}.control_points.points[{}]", self.base, j + self.size_v * i)
    }
    fn weight(&self, i: usize, j: usize) -> String {
        format!("{}.control_points.weights[{}]", self.base, j + self.size_v * i)
    }
    fn grid(&self) -> String {
        format!("{}.control_points.points", self.base)
    }
}

pub(super) fn read(root: &Node<'_>, to_mm: f64) -> PathResult<Vec<NamedSurface>> {
    let shape = root.get("shape")?;
    if let Some(t) = shape.opt("type") {
        let t = t.str()?;
        if t != "surface" {
            return Err(PathError::new(
                format!("{}.type", shape.path),
                format!("is '{t}': tessera reads surfaces only"),
            ));
        }
    }
    let data = shape.get("data")?.items()?;
    let mut out = Vec::with_capacity(data.len());
    for (k, d) in data.iter().enumerate() {
        let size_u = d.get("size_u")?.usize()?;
        let size_v = d.get("size_v")?.usize()?;
        let cp = d.get("control_points")?;
        let pts_node = cp.get("points")?;
        let flat = pts_node.items()?;
        if flat.len() != size_u * size_v {
            return Err(PathError::new(
                &pts_node.path,
                format!("holds {} points but size_u × size_v = {size_u} × {size_v} = {}", flat.len(), size_u * size_v),
            ));
        }
        let flat_points = flat.iter().map(point3).collect::<PathResult<Vec<_>>>()?;
        let points: Vec<Vec<_>> = (0..size_u).map(|i| flat_points[i * size_v..(i + 1) * size_v].to_vec()).collect();
        let weights = match cp.opt("weights") {
            Some(w) => {
                let flat_w = w.numbers()?;
                if flat_w.len() != flat_points.len() {
                    return Err(PathError::new(
                        &w.path,
                        format!("holds {} weights for {} points", flat_w.len(), flat_points.len()),
                    ));
                }
                Some((0..size_u).map(|i| flat_w[i * size_v..(i + 1) * size_v].to_vec()).collect())
            }
            None => None,
        };
        let name = match d.opt("name") {
            Some(n) => n.str().map(str::to_string).unwrap_or_else(|_| format!("surface {k}")),
            None => format!("surface {k}"),
        };
        let raw = RawSurface {
            name,
            degree_u: d.get("degree_u")?.usize()?,
            degree_v: d.get("degree_v")?.usize()?,
            knots_u: d.get("knotvector_u")?.numbers()?,
            knots_v: d.get("knotvector_v")?.numbers()?,
            points,
            weights,
        };
        out.push(build(raw, to_mm, &GeomdlPaths { base: d.path.clone(), size_v })?);
    }
    Ok(out)
}
