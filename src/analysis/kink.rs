//! Kink angles: the angle between the unit normals of the two panels on each interior edge
//! (0° = flat), the cost the paper weighs against fewer panel types.

use crate::geometry::{Mesh, Topology};

/// Kink angle (degrees) at every interior edge, in edge order of `topo` (boundary edges skipped).
///
/// # Complexity
/// O(E).
pub fn kink_angles_deg(mesh: &Mesh, topo: &Topology) -> Vec<f64> {
    let normals: Vec<_> = (0..mesh.faces.len()).map(|f| mesh.face_normal(f)).collect();
    topo.interior_edges()
        .map(|e| {
            let [f, g] = topo.edge_faces[e];
            let c = normals[f as usize].dot(normals[g as usize]).clamp(-1.0, 1.0);
            c.acos().to_degrees()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn right_angle_fold() {
        // two triangles folded 90° along the x axis
        let m = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1.0, 0.0), DVec3::new(0.5, 0.0, -1.0)],
            uvs: None,
            faces: vec![[0, 1, 2], [1, 0, 3]],
        };
        let k = kink_angles_deg(&m, &m.topology());
        assert_eq!(k.len(), 1);
        assert!((k[0] - 90.0).abs() < 1e-9, "{}", k[0]);
    }
}
