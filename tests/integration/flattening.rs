//! Issue 21: every disc-shaped designer's mesh flattens one-to-one. Patches of Enneper's minimal
//! surface at radii where the conformal map crosses its own boundary (1.5) and turns a triangle
//! over (1.7, short of where the surface passes through itself), as public research meshes did,
//! are flattened by the Tutte–ARAP map. The (u, v) areas are rechecked here, the retriangulated
//! nodes are measured against the source mesh by trimesh's closest points (a BVH tessera did not
//! write), and the default run comes out whole.

use std::io::Write;
use std::path::Path;
use std::process::Command;

use tessera::geometry::{Mesh, MeshSurface, ParametrisationMethod, ReferenceSurface};
use tessera::tessellation::{delaunay, DelaunayOptions};

use crate::congruence::run_with;
use crate::shells;
use crate::wholeness::check_whole;

/// Writes `mesh` as an OBJ with coordinates to 1e-9 mm (for a distance check at 1e-6 mm).
fn write_precise_obj(mesh: &Mesh, path: &Path) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for p in &mesh.positions {
        writeln!(w, "v {:.9} {:.9} {:.9}", p.x, p.y, p.z).unwrap();
    }
    for f in &mesh.faces {
        writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
}

/// The largest distance from `points`' vertices to the surface of `source`, by trimesh.
fn trimesh_distance(source: &Path, points: &Path) -> f64 {
    let python = std::env::var_os("TESSERA_PYTHON")
        .expect("TESSERA_PYTHON is not set: run the tests with scripts/test.sh, which installs trimesh");
    let script = r#"
import sys, trimesh
src = trimesh.load(sys.argv[1], force="mesh", process=False)
pts = trimesh.load(sys.argv[2], force="mesh", process=False)
_, dist, _ = trimesh.proximity.closest_point(src, pts.vertices)
print(float(dist.max()))
"#;
    let o = Command::new(python).args(["-c", script]).arg(source).arg(points).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).trim().parse().unwrap()
}

#[test]
fn discs_the_conformal_map_folds_flatten_one_to_one_and_panelise_whole() {
    let dir = tempfile::tempdir().unwrap();
    for (reach, crossed, edge) in [(1.5, true, 600.0), (1.7, false, 600.0)] {
        let name = format!("enneper-{reach}");
        let mesh = shells::enneper(reach, 2_000.0);
        let surface = MeshSurface::new(mesh.clone()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = *surface.report();
        assert_eq!(r.method, ParametrisationMethod::TutteArap, "{name}: {r:?}");
        // the reason the conformal map was not used
        if crossed {
            assert!(r.lscm_boundary_crossed, "{name}: {r:?}");
        } else {
            assert!(r.lscm_flipped_triangles > 0, "{name}: {r:?}");
        }
        assert!(r.arap_steps > 0 && r.angle_distortion_max >= r.angle_distortion_mean, "{name}: {r:?}");
        // every source triangle keeps its orientation in (u, v)
        let (source, uvs) = (surface.source(), surface.source_uvs());
        for f in &source.faces {
            let [a, b, c] = f.map(|v| uvs[v as usize]);
            assert!((b - a).perp_dot(c - a) > 0.0, "{name}: face {f:?} turned over in (u, v)");
        }
        assert_eq!(r.flipped_triangles, 0);
        // the retriangulation's nodes lie on the source mesh
        let region = surface.region().expect("a mesh surface has a region").clone();
        let options = DelaunayOptions { edge_length_mm: edge, ..Default::default() };
        let (tessellated, _) = delaunay(&surface, &region, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(tessellated.faces.len() > 200, "{name}: {} faces", tessellated.faces.len());
        let (src_file, tri_file) = (dir.path().join(format!("{name}.obj")), dir.path().join(format!("{name}-tri.obj")));
        write_precise_obj(&mesh, &src_file);
        write_precise_obj(&tessellated, &tri_file);
        let distance = trimesh_distance(&src_file, &tri_file);
        assert!(distance < 1e-6, "{name}: a retriangulated node is {distance} mm off the source mesh");
        // and the default run is whole and sound
        let out = dir.path().join(&name);
        let report = run_with(&src_file, &out, &["--edge-length", &edge.to_string()], None);
        assert_eq!(report["mesh_input"]["parametrisation"]["method"], "tutte_arap");
        check_whole(&name, &mesh, &out, &report, edge);
    }
}
