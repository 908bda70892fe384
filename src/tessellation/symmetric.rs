//! The symmetric layout: one half of the domain triangulated, the other half its mirror image, so
//! that every panel has a congruent twin across the mirror plane.

use glam::DVec3;

use crate::geometry::{Mesh, ReferenceSurface, Symmetry, UvMirror};

/// A mesh made of a half and its mirror image, with each vertex's twin (itself on the line).
#[derive(Debug, Clone)]
pub struct MirroredMesh {
    pub mesh: Mesh,
    pub twin: Vec<u32>,
}

/// Mirrors `half` (with (u, v)) across `uv`: the vertices flagged `on_line` are shared, the
/// others are copied at their mirrored (u, v) and lifted onto `surface` (so they lie on it
/// exactly, and within the symmetry's tolerance of the exact 3D mirror image), and every face is
/// copied with its orientation reversed (a reflection turns the (u, v) plane over).
///
/// # Complexity
/// O(V + F).
pub fn mirror_half(half: &Mesh, on_line: &[bool], surface: &dyn ReferenceSurface, uv: &UvMirror) -> MirroredMesh {
    let n = half.vertex_count();
    let uvs = half.uvs.as_deref().expect("a triangulated half has (u, v)");
    let mut positions: Vec<DVec3> = half.positions.clone();
    let mut out_uv = uvs.to_vec();
    let mut image = vec![0u32; n];
    let mut twin: Vec<u32> = (0..n as u32).collect();
    for v in 0..n {
        if on_line[v] {
            image[v] = v as u32;
        } else {
            image[v] = positions.len() as u32;
            twin[v] = positions.len() as u32;
            twin.push(v as u32);
            let image = uv.apply(uvs[v]);
            positions.push(surface.point(image));
            out_uv.push(image);
        }
    }
    let mut faces = half.faces.clone();
    faces.extend(half.faces.iter().map(|f| [image[f[0] as usize], image[f[2] as usize], image[f[1] as usize]]));
    MirroredMesh { mesh: Mesh { positions, uvs: Some(out_uv), faces }, twin }
}

/// The largest distance between a vertex's mirror image and its twin, mm: 0 for an exactly
/// symmetric mesh.
pub fn symmetry_error_mm(mesh: &Mesh, twin: &[u32], symmetry: &Symmetry) -> f64 {
    mesh.positions
        .iter()
        .zip(twin)
        .map(|(p, t)| symmetry.apply(*p).distance(mesh.positions[*t as usize]))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{shapes, symmetry, UvRegion};
    use crate::tessellation::{delaunay_half, DelaunayOptions};
    use glam::DVec2;

    #[test]
    fn the_dome_halves_mirror_into_one_valid_symmetric_mesh() {
        let dome = shapes::dome();
        let found = symmetry::detect(&dome, 1.0);
        let mirror = found.mirrors[0];
        let m = symmetry::uv_mirror(&dome, &mirror, 1.0).unwrap();
        let d = ReferenceSurface::domain(&dome);
        let rect = vec![d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)];
        let region = UvRegion::new(vec![rect]).unwrap();
        let (half, _, on_line) =
            delaunay_half(&dome, &region, &DelaunayOptions { edge_length_mm: 2_000.0, ..Default::default() }, &m)
                .unwrap();
        assert!(on_line.iter().filter(|x| **x).count() >= 3);
        let full = mirror_half(&half, &on_line, &dome, &m);
        assert!(full.mesh.validate().is_empty(), "{:?}", full.mesh.validate());
        assert_eq!(full.mesh.faces.len(), 2 * half.faces.len());
        assert_eq!(full.mesh.topology().boundary_loops.len(), 1, "the halves join along the line");
        assert!(symmetry_error_mm(&full.mesh, &full.twin, &mirror) < 1e-3);
        // every vertex on the dome
        for p in &full.mesh.positions {
            assert!(dome.closest_point(*p, None).distance < 1.0);
        }
    }
}
