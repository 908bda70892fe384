//! Mesh inputs: the OBJ and glTF readers on the third-party corpus, the glTF reader's refusal of
//! URIs it does not own, and the mesh reference surface with its retriangulation on the roof
//! fixture (a disc with one hole).

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use glam::DVec3;
use tessera::geometry::cut::CutMode;
use tessera::geometry::{LengthUnit, ParametrisationMethod, ReferenceSurface};
use tessera::io::import::gltf::read_gltf_file;
use tessera::pipeline::{load_design, Design, PanelizeOptions};
use tessera::tessellation::Density;

use crate::corpus;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

fn mesh_files(dirs: &[&str]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in dirs {
        let mut stack = vec![corpus::root().join(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "obj" || x == "gltf" || x == "glb") {
                    files.push(p);
                }
            }
        }
    }
    files.sort();
    files
}

/// Every mesh file of the corpus loads as a design (read, welded, flattened) or is refused with an
/// error that names it; none panics and none takes longer than the bound.
#[test]
fn every_corpus_mesh_loads_or_is_refused_by_name_within_a_time_bound() {
    let files = mesh_files(&[
        "tinyobjloader",
        "gltf-sample-assets",
        "gltf-transform",
        "gltf-pipeline",
        "tinygltf",
        "gltf-validator",
    ]);
    assert!(files.len() > 100, "only {} mesh files found", files.len());
    let (mut designs, mut refused) = (0, 0);
    for f in &files {
        let (tx, rx) = mpsc::channel();
        let path = f.clone();
        let worker = std::thread::spawn(move || {
            let r = load_design(&path, LengthUnit::Mm, 0, CutMode::None).map(|_| ()).map_err(|e| e.to_string());
            let _ = tx.send(r);
        });
        match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(Ok(())) => designs += 1,
            Ok(Err(msg)) => {
                refused += 1;
                assert!(msg.starts_with(&f.display().to_string()), "error does not name the file: {msg}");
                assert!(msg.len() > f.display().to_string().len() + 5, "error says nothing: {msg}");
            }
            Err(_) => {
                assert!(!worker.is_finished(), "{} panicked", f.display());
                panic!("{} took more than 30 s", f.display());
            }
        }
        assert!(worker.join().is_ok(), "{} panicked", f.display());
    }
    // most of the corpus is closed models (boxes, helmets) or invalid on purpose: refused; the
    // open surfaces load
    assert!(designs >= 3, "only {designs} corpus meshes load as designs ({refused} refused)");
}

/// Every valid glTF of the sample sets reads as a mesh (whether or not it can be flattened).
#[test]
fn corpus_valid_gltf_samples_read_and_invalid_ones_say_why() {
    for (file, triangles) in [
        ("gltf-sample-assets/Models/TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf", 1),
        ("gltf-sample-assets/Models/SimpleMeshes/glTF-Embedded/SimpleMeshes.gltf", 2),
        ("gltf-sample-assets/Models/SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf", 12),
    ] {
        let m = read_gltf_file(&corpus::file(file), 1e-3).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.mesh.faces.len() + m.degenerate_dropped, triangles, "{file}");
    }
    for (file, needle) in [
        ("gltf-transform/packages/extensions/test/in/BoxDraco.gltf", "compressed (KHR_draco_mesh_compression)"),
        ("gltf-transform/packages/extensions/test/in/BoxMeshopt.glb", "compressed"),
        ("gltf-pipeline/specs/data/1.0/box/box.gltf", "glTF 2.0"),
        ("gltf-pipeline/specs/data/1.0/box-textured-binary/box-textured-binary.glb", "GLB version 1"),
        // a typed-document error says where it is
        ("gltf-validator/test/base/data/json/integer_written_as_float.gltf", "expected u64 at line 22 column 29"),
        ("gltf-validator/test/base/data/mesh/empty_object.gltf", "missing field `primitives` at line 8"),
    ] {
        let e = read_gltf_file(&corpus::file(file), 1e-3).unwrap_err().to_string();
        assert!(e.contains(needle), "{file}: {e}");
    }
}

/// The sparse sample: its sparse accessor moves some of the base grid's vertices up.
#[test]
fn corpus_sparse_accessors_are_applied() {
    let m = read_gltf_file(
        &corpus::file("gltf-sample-assets/Models/SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf"),
        1e-3,
    )
    .unwrap();
    // the base grid is flat (y = 0 in glTF, z = 0 here); the sparse values lift vertices to y > 0
    let lifted = m.mesh.positions.iter().filter(|p| p.z > 1.0).count();
    assert!(lifted > 0, "no vertex moved by the sparse accessor");
}

fn sorted_triangles(path: &Path) -> Vec<[[i64; 3]; 3]> {
    let m = read_gltf_file(path, 1e-3).unwrap_or_else(|e| panic!("{e}"));
    let key = |p: DVec3| [(p.x * 1e3).round() as i64, (p.y * 1e3).round() as i64, (p.z * 1e3).round() as i64];
    let mut t: Vec<[[i64; 3]; 3]> = (0..m.mesh.faces.len())
        .map(|f| {
            let mut c = m.mesh.triangle(f).map(key);
            // rotate so that the smallest corner comes first (keeps the winding)
            let k = (0..3).min_by_key(|&k| c[k]).unwrap();
            c.rotate_left(k);
            c
        })
        .collect();
    t.sort();
    t
}

#[test]
fn corpus_the_three_box_containers_give_the_same_triangles() {
    let base = "gltf-transform/packages/core/test/in";
    let separate = sorted_triangles(&corpus::file(&format!("{base}/Box_glTF/Box.gltf")));
    let embedded = sorted_triangles(&corpus::file(&format!("{base}/Box_glTF-Embedded/Box.gltf")));
    let binary = sorted_triangles(&corpus::file(&format!("{base}/Box_glTF-Binary/Box.glb")));
    assert_eq!(separate.len(), 12);
    assert_eq!(separate, embedded);
    assert_eq!(separate, binary);
}

/// A minimal glTF (one triangle) whose buffer has the given URI.
fn triangle_gltf(buffer_uri: &str, image_uri: Option<&str>) -> String {
    let images = image_uri.map(|u| format!(r#","images":[{{"uri":"{u}"}}]"#)).unwrap_or_default();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "buffers":[{{"byteLength":36,"uri":"{buffer_uri}"}}]{images}}}"#
    )
}

fn triangle_bytes() -> Vec<u8> {
    [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Found by the `gltf` fuzz target: an image with a buffer view and no MIME type, or with
/// neither a URI nor a view, panicked inside the glTF crate (`Image::source`). The mesh is read;
/// the images do not matter to it.
#[test]
fn images_without_a_mime_type_or_a_source_do_not_stop_the_read() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.bin"), triangle_bytes()).unwrap();
    for images in [r#"[{"bufferView":0}]"#, "[{}]", r#"[{"name":"x"},{"bufferView":0,"mimeType":"image/png"}]"#] {
        let text = triangle_gltf("t.bin", None);
        let text = format!("{},\"images\":{images}}}", text.trim_end().strip_suffix('}').unwrap());
        let path = dir.path().join("images.gltf");
        std::fs::write(&path, text).unwrap();
        let m = read_gltf_file(&path, 1e-3).unwrap_or_else(|e| panic!("{images}: {e}"));
        assert_eq!(m.mesh.faces.len(), 1, "{images}");
    }
}

/// Buffers and images outside the input's folder are refused — even when the file exists — and a
/// buffer beside it is read.
#[test]
fn gltf_uris_outside_the_folder_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let inside = dir.path().join("model");
    let outside = dir.path().join("secret");
    std::fs::create_dir_all(&inside).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("data.bin"), triangle_bytes()).unwrap();
    std::fs::write(inside.join("ok.bin"), triangle_bytes()).unwrap();
    let secret = outside.join("data.bin");
    let absolute = secret.to_str().unwrap().to_string();
    let file_url = format!("file://{absolute}");
    let cases = [
        "../../etc/passwd",
        "/etc/passwd",
        "file:///etc/passwd",
        "http://example.com/data.bin",
        "https://example.com/data.bin",
        "../secret/data.bin",
        absolute.as_str(),
        file_url.as_str(),
        "%2E%2E/secret/data.bin",
    ];
    for uri in cases {
        let path = inside.join("bad.gltf");
        std::fs::write(&path, triangle_gltf(uri, None)).unwrap();
        let e = read_gltf_file(&path, 1e-3).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()) && e.contains("refused"), "{uri}: {e}");
    }
    // a link inside the folder that leads out of it
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&secret, inside.join("link.bin")).unwrap();
        let path = inside.join("link.gltf");
        std::fs::write(&path, triangle_gltf("link.bin", None)).unwrap();
        let e = read_gltf_file(&path, 1e-3).unwrap_err().to_string();
        assert!(e.contains("outside the input file's folder"), "{e}");
    }
    // images are held to the same rule (though never read)
    let path = inside.join("image.gltf");
    std::fs::write(&path, triangle_gltf("ok.bin", Some("../secret/data.bin"))).unwrap();
    let e = read_gltf_file(&path, 1e-3).unwrap_err().to_string();
    assert!(e.contains("image URI") && e.contains("refused"), "{e}");
    // the legitimate buffer reads
    let path = inside.join("good.gltf");
    std::fs::write(&path, triangle_gltf("ok.bin", Some("texture.png"))).unwrap();
    let m = read_gltf_file(&path, 1e-3).unwrap();
    assert_eq!(m.mesh.faces.len(), 1);
    // metres → mm, +Y up → +Z up: glTF (0, 1, 0) is (0, 0, 1000) here
    assert!(
        m.mesh.positions.iter().any(|p| (*p - DVec3::new(0.0, 0.0, 1000.0)).length() < 1e-6),
        "{:?}",
        m.mesh.positions
    );
}

fn roof(name: &str) -> Design {
    load_design(&fixture(name), LengthUnit::Mm, 0, CutMode::None).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_roof_is_flattened_by_projection_without_flips_and_keeps_its_hole() {
    for name in ["roof.obj", "roof.glb"] {
        let design = roof(name);
        let input = design.mesh_input().unwrap();
        assert_eq!(input.parametrisation.method, ParametrisationMethod::Plane, "{name}");
        assert_eq!(input.parametrisation.flipped_triangles, 0, "{name}");
        assert_eq!(input.parametrisation.plane_flipped_triangles, 0, "{name}");
        assert_eq!(input.parametrisation.holes, 1, "{name}");
        assert!(input.triangles > 2_000, "{name}: {input:?}");
    }
}

#[test]
fn retriangulation_keeps_the_hole_lies_on_the_source_and_meets_the_edge_length() {
    let design = roof("roof.obj");
    let Design::Mesh { surface, .. } = &design else { unreachable!() };
    for target in [1_000.0, 1_500.0] {
        // the Delaunay retriangulation itself (`auto` may keep a Chebyshev net, whose strip along
        // the boundary does not aim at the edge length)
        let options = PanelizeOptions {
            grid: tessera::tessellation::GridOptions {
                density: Density::EdgeLength { mm: target },
                ..Default::default()
            },
            layout: Some(tessera::pipeline::Layout::Delaunay),
            ..Default::default()
        };
        let tessera::pipeline::Tessellation { mesh, report, .. } =
            tessera::pipeline::tessellate(&design, &options).unwrap();
        assert!(mesh.validate().is_empty(), "{:?}", mesh.validate().first());
        let topo = mesh.topology();
        assert_eq!(topo.boundary_loops.len(), 2, "the outer edge and exactly one hole");
        assert_eq!(report.delaunay.unwrap().holes, 1);
        // every vertex on the source mesh (BVH distance)
        let worst = mesh.positions.iter().map(|p| surface.closest_point(*p, None).distance).fold(0.0, f64::max);
        assert!(worst < 1e-6, "a lifted vertex is {worst} mm off the source mesh");
        // and every boundary vertex on the source boundary: its (u, v) on the region's boundary
        let region = surface.region().unwrap();
        for (v, uv) in mesh.uvs.as_ref().unwrap().iter().enumerate() {
            if topo.is_boundary_vertex[v] {
                assert!(region.nearest_boundary_point(*uv).distance < 1e-6, "boundary vertex {v} is off the boundary");
            }
        }
        let lengths = topo.edge_lengths(&mesh);
        let within = lengths.iter().filter(|l| (**l / target - 1.0).abs() <= 0.25).count();
        assert!(
            within as f64 >= 0.9 * lengths.len() as f64,
            "{within} of {} edges within ±25% of {target} mm",
            lengths.len()
        );
    }
}

#[test]
fn keep_topology_moves_the_designers_vertices_only() {
    let design = roof("roof.obj");
    let options = PanelizeOptions { keep_topology: true, ..Default::default() };
    let tessera::pipeline::Tessellation { mesh, report, .. } =
        tessera::pipeline::tessellate(&design, &options).unwrap();
    let Design::Mesh { surface, .. } = &design else { unreachable!() };
    assert_eq!(report.method, "source");
    assert_eq!(mesh.faces, surface.source().faces);
    assert_eq!(mesh.positions, surface.source().positions);
}

/// Relaxation on a mesh reference: nodes move in (u, v) and are lifted through the
/// parametrisation, so they stay on the source mesh; boundary nodes slide along the outer edge
/// and the courtyard's edge without leaving them. (The Delaunay layout: the layouts built to
/// repeat, which auto keeps on this roof, are not relaxed.)
#[test]
fn relaxation_on_the_roof_mesh_keeps_nodes_on_it_and_the_boundary_on_the_boundary() {
    let design = roof("roof.obj");
    let Design::Mesh { surface, .. } = &design else { unreachable!() };
    let options = PanelizeOptions { layout: Some(tessera::pipeline::Layout::Delaunay), ..Default::default() };
    let prepared = tessera::pipeline::run::prepare(&design, &options, &mut tessera::pipeline::NoProgress).unwrap();
    let topo = &prepared.topology;
    let region = surface.region().unwrap();
    let uvs = prepared.relaxed.uvs.as_ref().unwrap();
    let moved = uvs.iter().zip(prepared.initial.uvs.as_ref().unwrap()).filter(|(a, b)| a.distance(**b) > 1.0).count();
    assert!(moved > uvs.len() / 2, "only {moved} of {} nodes moved", uvs.len());
    for (v, (p, uv)) in prepared.relaxed.positions.iter().zip(uvs).enumerate() {
        assert!(surface.closest_point(*p, None).distance < 1e-6, "node {v} left the source mesh");
        if topo.is_boundary_vertex[v] {
            assert!(region.nearest_boundary_point(*uv).distance < 1e-6, "boundary node {v} left the boundary");
        } else {
            assert!(region.contains(*uv), "node {v} left the domain");
        }
    }
    assert_eq!(prepared.relaxed.validate(), vec![]);
    let before = tessera::analysis::EdgeStats::of(&topo.edge_lengths(&prepared.initial));
    let after = tessera::analysis::EdgeStats::of(&topo.edge_lengths(&prepared.relaxed));
    assert!(after.std < before.std, "{before:?} -> {after:?}");
}

/// Issue 17, item 5: a node graph that is a DAG (each of 40 nodes lists the next twice, a mesh
/// at the leaf: 2^40 paths) is refused at once, naming the node, instead of running for ever.
#[test]
fn a_gltf_node_reached_twice_is_refused_not_walked_once_per_path() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tri.bin"), triangle_bytes()).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&triangle_gltf("tri.bin", None)).unwrap();
    let mut nodes: Vec<serde_json::Value> = (0..40).map(|i| serde_json::json!({"children": [i + 1, i + 1]})).collect();
    nodes.push(serde_json::json!({"mesh": 0}));
    doc["nodes"] = serde_json::Value::Array(nodes);
    let path = dir.path().join("dag.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let (tx, rx) = mpsc::channel();
    let p = path.clone();
    std::thread::spawn(move || tx.send(read_gltf_file(&p, 1e-3).map(|_| ()).map_err(|e| e.to_string())));
    let result = rx.recv_timeout(Duration::from_secs(10)).expect("the reader did not return within 10 s");
    let err = result.expect_err("a DAG of nodes was accepted");
    assert!(err.contains("nodes[0].children") && err.contains("nodes[1] is a child of more than one node"), "{err}");
    // the same file with each child listed once reads
    let chain: Vec<serde_json::Value> = (0..40).map(|i| serde_json::json!({"children": [i + 1]})).collect();
    doc["nodes"] = serde_json::Value::Array(chain.into_iter().chain([serde_json::json!({"mesh": 0})]).collect());
    std::fs::write(&path, doc.to_string()).unwrap();
    read_gltf_file(&path, 1e-3).unwrap();
}

/// Issue 21, item 3: PLY files, ASCII and binary, written by trimesh from the roof fixture, read
/// with the counts trimesh gives and panelise; a PLY of tessera's own (panels.ply) reads back.
#[test]
fn ply_files_in_both_encodings_read_with_trimeshs_counts() {
    let python = std::env::var_os("TESSERA_PYTHON")
        .expect("TESSERA_PYTHON is not set: run the tests with scripts/test.sh, which installs trimesh");
    let dir = tempfile::tempdir().unwrap();
    let script = r#"
import sys, json, trimesh
m = trimesh.load(sys.argv[1], force="mesh", process=False)
out = {}
for enc in ("ascii", "binary"):
    path = f"{sys.argv[2]}/roof-{enc}.ply"
    with open(path, "wb") as f:
        f.write(trimesh.exchange.ply.export_ply(m, encoding=enc))
    back = trimesh.load(path, force="mesh", process=False)
    out[enc] = [len(back.vertices), len(back.faces)]
print(json.dumps(out))
"#;
    let o = std::process::Command::new(python)
        .args(["-c", script, fixture("roof.obj").to_str().unwrap(), dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let counts: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let tessera =
        |args: &[&str]| std::process::Command::new(env!("CARGO_BIN_EXE_tessera")).args(args).output().unwrap();
    for enc in ["ascii", "binary"] {
        let file = dir.path().join(format!("roof-{enc}.ply"));
        let head = std::fs::read(&file).unwrap();
        let header = String::from_utf8_lossy(&head[..200]);
        assert!(
            header.contains(if enc == "ascii" { "format ascii" } else { "format binary_little_endian" }),
            "{header}"
        );
        let o = tessera(&["info", file.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{enc}: {}", String::from_utf8_lossy(&o.stderr));
        let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(info["format"], "PLY");
        assert_eq!([&info["vertices"], &info["triangles"]], [&counts[enc][0], &counts[enc][1]], "{enc}: {info}");
        let mesh = load_design(&file, LengthUnit::Mm, 0, CutMode::None).unwrap();
        assert!(matches!(mesh, Design::Mesh { .. }), "{enc}");
    }
    // a whole run from the binary file, and tessera's own PLY read back with the same mesh
    let out = dir.path().join("out");
    let bin = dir.path().join("roof-binary.ply");
    let o = tessera(&[
        "panelize",
        bin.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--ply",
        "--no-schedule",
        "--no-placement",
        "--no-cut",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let o = tessera(&["info", out.join("panels.ply").to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["triangles"], report["panels"]);
}
