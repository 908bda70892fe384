//! tessera's own layout: `degree_u/v`, complete `knots_u/v`, `control_points[i][j]` (i along u),
//! optional `weights[i][j]` and `units`.

use super::{build, point3, NamedSurface, Paths, RawSurface};
use crate::geometry::nurbs::Direction;
use crate::io::import::json_path::{Node, PathResult};

struct NativePaths;

impl Paths for NativePaths {
    fn degree(&self, d: Direction) -> String {
        format!("degree_{d}")
    }
    fn knots(&self, d: Direction) -> String {
        format!("knots_{d}")
    }
    fn point(&self, i: usize, j: usize) -> String {
        format!("control_points[{i}][{j}]")
    }
    fn weight(&self, i: usize, j: usize) -> String {
        format!("weights[{i}][{j}]")
    }
    fn grid(&self) -> String {
        "control_points".into()
    }
}

pub(super) fn read(root: &Node<'_>, to_mm: f64) -> PathResult<Vec<NamedSurface>> {
    let points = root
        .get("control_points")?
        .items()?
        .iter()
        .map(|row| row.items()?.iter().map(point3).collect::<PathResult<Vec<_>>>())
        .collect::<PathResult<Vec<_>>>()?;
    let weights = match root.opt("weights") {
        Some(w) => Some(w.items()?.iter().map(|r| r.numbers()).collect::<PathResult<Vec<_>>>()?),
        None => None,
    };
    let name = match root.opt("name") {
        Some(n) => n.str()?.to_string(),
        None => "surface 0".into(),
    };
    let raw = RawSurface {
        name,
        degree_u: root.get("degree_u")?.usize()?,
        degree_v: root.get("degree_v")?.usize()?,
        knots_u: root.get("knots_u")?.numbers()?,
        knots_v: root.get("knots_v")?.numbers()?,
        points,
        weights,
    };
    Ok(vec![build(raw, to_mm, &NativePaths)?])
}
