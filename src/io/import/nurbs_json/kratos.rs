//! Kratos SBM NURBS files: `Surfaces[k]` with `pDegreeU/V`, complete `knotVectors.Xi/Eta`, flat
//! `CPCoordinates` with u varying fastest and flat `Weights`.

use super::{build, check_flat_count, point3, NamedSurface, Paths, RawSurface};
use crate::geometry::nurbs::Direction;
use crate::io::import::json_path::{Node, PathError, PathResult};

struct KratosPaths {
    base: String,
    count_u: usize,
}

impl Paths for KratosPaths {
    fn degree(&self, d: Direction) -> String {
        format!("{}.pDegree{}", self.base, d.to_string().to_uppercase())
    }
    fn knots(&self, d: Direction) -> String {
        format!("{}.knotVectors.{}", self.base, if d == Direction::U { "Xi" } else { "Eta" })
    }
    fn point(&self, i: usize, j: usize) -> String {
        format!("{}.CPCoordinates[{}]", self.base, i + self.count_u * j)
    }
    fn weight(&self, i: usize, j: usize) -> String {
        format!("{}.Weights[{}]", self.base, i + self.count_u * j)
    }
    fn grid(&self) -> String {
        format!("{}.CPCoordinates", self.base)
    }
}

pub(super) fn read(root: &Node<'_>, to_mm: f64) -> PathResult<Vec<NamedSurface>> {
    let mut out = Vec::new();
    for (k, s) in root.get("Surfaces")?.items()?.iter().enumerate() {
        let degree_u = s.get("pDegreeU")?.usize()?;
        let degree_v = s.get("pDegreeV")?.usize()?;
        let kv = s.get("knotVectors")?;
        let knots_u = kv.get("Xi")?.numbers()?;
        let knots_v = kv.get("Eta")?.numbers()?;
        let count_u = knots_u.len().saturating_sub(degree_u + 1);
        let count_v = knots_v.len().saturating_sub(degree_v + 1);
        let cp = s.get("CPCoordinates")?;
        let flat = cp.items()?.iter().map(point3).collect::<PathResult<Vec<_>>>()?;
        check_flat_count(&cp, flat.len(), count_u, count_v)?;
        let points: Vec<Vec<_>> = (0..count_u).map(|i| (0..count_v).map(|j| flat[i + count_u * j]).collect()).collect();
        let weights = match s.opt("Weights") {
            Some(w) => {
                let fw = w.numbers()?;
                if fw.len() != flat.len() {
                    return Err(PathError::new(
                        &w.path,
                        format!("holds {} weights for {} points", fw.len(), flat.len()),
                    ));
                }
                Some((0..count_u).map(|i| (0..count_v).map(|j| fw[i + count_u * j]).collect()).collect())
            }
            None => None,
        };
        let name = match s.opt("id") {
            Some(id) => format!("surface id {}", id.value),
            None => format!("surface {k}"),
        };
        let raw = RawSurface { name, degree_u, degree_v, knots_u, knots_v, points, weights };
        out.push(build(raw, to_mm, &KratosPaths { base: s.path.clone(), count_u })?);
    }
    Ok(out)
}
