//! Issue 21: every disc-shaped designer's mesh flattens one-to-one. Patches of Enneper's minimal
//! surface at radii where the conformal map crosses its own boundary (1.5) and turns a triangle
//! over (1.7, short of where the surface passes through itself), as public research meshes did,
//! are flattened by the Tutte–ARAP map. The (u, v) areas are rechecked here, the retriangulated
//! nodes are measured against the source mesh by trimesh's closest points (a BVH tessera did not
//! write), and the default run comes out whole.

use std::io::Write;
use std::path::Path;
use std::process::Command;

use serde_json::Value;

use tessera::geometry::cut::CutMode;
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

/// Counts of `obj` by trimesh (its vertices and faces as written, not merged): vertices, faces, Euler
/// number, watertight, bodies, and vertices left after merging those at one point.
fn trimesh_counts(obj: &Path) -> Value {
    let python = std::env::var_os("TESSERA_PYTHON")
        .expect("TESSERA_PYTHON is not set: run the tests with scripts/test.sh, which installs trimesh");
    // (the vertices and face indices as written: trimesh's OBJ loader splits the file into one
    // mesh per material, each with its own copy of the vertices it uses)
    let script = r#"
import sys, json, trimesh
v, f = [], []
for line in open(sys.argv[1]):
    t = line.split()
    if t and t[0] == "v":
        v.append([float(x) for x in t[1:4]])
    elif t and t[0] == "f":
        f.append([int(x.split("/")[0]) - 1 for x in t[1:]])
m = trimesh.Trimesh(vertices=v, faces=f, process=False)
out = {"vertices": len(m.vertices), "faces": len(m.faces), "euler": int(m.euler_number),
       "watertight": bool(m.is_watertight), "bodies": int(m.body_count)}
m.merge_vertices(merge_tex=True, merge_norm=True)
out["merged_vertices"] = len(m.vertices)
print(json.dumps(out))
"#;
    let o = Command::new(python).args(["-c", script]).arg(obj).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Issue 21, item 2: a closed blob, a closed torus and a torus shell with a window (one handle)
/// are cut open into discs that flatten one-to-one, whose retriangulation lies on the source mesh
/// (trimesh's closest points, under 1e-6 mm); they are refused by default with a pointer to
/// `--cut auto`, and with it panelise into one welded
/// mesh of the design's topology — recounted by trimesh from panels.obj as written — that passes
/// the wholeness check of the shells (no panel facing away, corners and edges within the limits,
/// area, types no more than the best start).
#[test]
fn closed_and_handled_meshes_panelise_with_cut_auto_into_one_welded_mesh() {
    let dir = tempfile::tempdir().unwrap();
    // (the blob at a shorter edge: panels of 1.5 m over its 6.4 m radius give up 0.9% of its area)
    for (name, mesh, genus, loops, edge) in [
        ("blob", shells::blob(), 0, 0, 1_000.0),
        ("torus", shells::torus(), 1, 0, 1_500.0),
        ("torus_shell", shells::torus_shell(), 1, 1, 1_500.0),
    ] {
        let input = dir.path().join(format!("{name}.obj"));
        shells::write_obj(&mesh, &input);
        // the cut disc flattens one-to-one and its retriangulation lies on the source mesh
        let surface = MeshSurface::with_cut(mesh.clone(), CutMode::Auto).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(surface.report().method, ParametrisationMethod::LscmArap, "{name}");
        let (source, uvs) = (surface.source(), surface.source_uvs());
        assert!(source.faces.iter().all(|f| {
            let [a, b, c] = f.map(|v| uvs[v as usize]);
            (b - a).perp_dot(c - a) > 0.0
        }));
        let region = surface.region().expect("a mesh surface has a region").clone();
        let options = DelaunayOptions { edge_length_mm: edge, ..Default::default() };
        let (tessellated, _) = delaunay(&surface, &region, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (src_file, tri_file) =
            (dir.path().join(format!("{name}-src.obj")), dir.path().join(format!("{name}-tri.obj")));
        write_precise_obj(&mesh, &src_file);
        write_precise_obj(&tessellated, &tri_file);
        let distance = trimesh_distance(&src_file, &tri_file);
        assert!(distance < 1e-6, "{name}: a retriangulated node is {distance} mm off the source mesh");

        let refused = Command::new(env!("CARGO_BIN_EXE_tessera"))
            .args(["panelize", input.to_str().unwrap(), "-o"])
            .arg(dir.path().join(format!("{name}-refused")))
            .output()
            .unwrap();
        let message = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{name}: {message}");
        assert!(message.contains("--cut auto"), "{name}: {message}");

        let out = dir.path().join(name);
        let report = run_with(&input, &out, &["--edge-length", &edge.to_string(), "--cut", "auto"], None);
        let cut = &report["mesh_input"]["cut"];
        assert_eq!(cut["genus"], genus, "{name}: {cut}");
        assert_eq!(cut["boundary_loops"], loops, "{name}: {cut}");
        assert!(cut["seam_edges"].as_u64().unwrap() > 0 && cut["seam_length_mm"].as_f64().unwrap() > edge);
        assert_eq!(report["mesh"]["boundary_loops"], loops, "{name}");
        assert!(report["mesh"]["seam_nodes_welded"].as_u64().unwrap() > 0, "{name}");
        // the panels as written: one body of the design's topology, no two vertices at one point
        let counts = trimesh_counts(&out.join("panels.obj"));
        assert_eq!(counts["faces"], report["panels"], "{name}: {counts}");
        assert_eq!(counts["euler"], 2 - 2 * genus - loops, "{name}: {counts}");
        assert_eq!(counts["bodies"], 1, "{name}: {counts}");
        assert_eq!(counts["watertight"], loops == 0, "{name}: {counts}");
        assert_eq!(counts["merged_vertices"], counts["vertices"], "{name}: vertices left unwelded: {counts}");
        check_whole(name, &mesh, &out, &report, edge);
    }
}
