//! Deviation: the distance from each node to the closest point of the design surface (not the
//! node's displacement, which is reported separately).

use glam::DVec2;
use rayon::prelude::*;

use crate::geometry::{Mesh, ReferenceSurface};

/// Distance (mm) from every vertex of `mesh` to `surface`, seeded by the vertex's (u, v) when
/// known. Returns the distances and the foot points' (u, v).
///
/// # Complexity
/// O(V) closest-point queries with hints, parallel; without (u, v), each query also scans a
/// coarse sample grid.
pub fn deviations(mesh: &Mesh, surface: &dyn ReferenceSurface) -> (Vec<f64>, Vec<DVec2>) {
    let hints = mesh.uvs.as_deref();
    mesh.positions
        .par_iter()
        .enumerate()
        .map(|(v, p)| {
            let c = surface.closest_point(*p, hints.map(|h| h[v]));
            (c.distance, c.uv)
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;

    #[test]
    fn offset_sphere_points_deviate_by_the_offset() {
        let r = 20_000.0;
        let s = shapes::sphere_patch(r, 20.0, 70.0, 0.0, 90.0);
        let mut m = Mesh::default();
        let mut uvs = Vec::new();
        for i in 1..10 {
            for j in 1..10 {
                let uv = DVec2::new(i as f64 / 10.0, j as f64 / 10.0);
                let p = s.point(uv);
                m.positions.push(p * (r + 37.0) / r);
                uvs.push(uv);
            }
        }
        m.uvs = Some(uvs);
        let (d, _) = deviations(&m, &s);
        for x in d {
            assert!((x - 37.0).abs() < 1e-6, "{x}");
        }
        m.uvs = None; // without hints too
        let (d, _) = deviations(&m, &s);
        assert!(d.iter().all(|x| (x - 37.0).abs() < 1e-6));
    }
}
