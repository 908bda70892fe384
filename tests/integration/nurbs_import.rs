//! NURBS JSON readers on the corpus and on crafted invalid input: every file loads or is refused
//! with an error naming the file, the JSON path and the rule.

use std::path::Path;

use glam::DVec2;
use tessera::geometry::LengthUnit;
use tessera::io::import::{read_nurbs_json, read_nurbs_json_file, ImportError, NurbsFormat};

use crate::corpus;

fn read_str(text: &str) -> Result<tessera::io::import::NurbsDocument, ImportError> {
    read_nurbs_json(text.as_bytes(), Path::new("test.json"), LengthUnit::Mm)
}

fn invalid(text: &str) -> (String, String) {
    match read_str(text) {
        Err(ImportError::Invalid { path, rule, .. }) => (path, rule),
        other => panic!("expected an invalid-field error, got {other:?}"),
    }
}

#[test]
fn corpus_geomdl_cylinder_loads_with_v_fastest_order() {
    let doc = read_nurbs_json_file(&corpus::file("geomdl-cli/examples/surface.json"), LengthUnit::M).unwrap();
    assert_eq!(doc.format, NurbsFormat::Geomdl);
    assert_eq!(doc.surfaces.len(), 1);
    let s = &doc.surfaces[0].surface;
    assert_eq!(s.counts(), (2, 9));
    assert_eq!(s.degrees(), (1, 2));
    // the file's first v-row is the unit circle at z = 0 (weights rounded to 0.7071, so only
    // approximately circular); in metres → mm
    for k in 0..=16 {
        let p = s.point(DVec2::new(0.0, k as f64 / 16.0));
        assert!(p.z.abs() < 1e-9);
        let r = (p.x * p.x + p.y * p.y).sqrt();
        assert!((r - 1_000.0).abs() < 1.0, "radius {r}");
    }
}

#[test]
fn corpus_geomdl_multi_patch_file_loads_every_patch() {
    let doc = read_nurbs_json_file(&corpus::file("geomdl-cli/examples/surface_multi.json"), LengthUnit::Mm).unwrap();
    assert_eq!(doc.surfaces.len(), 3);
}

#[test]
fn corpus_compas_nurbs_cylinder_loads_and_curve_is_refused() {
    let doc =
        read_nurbs_json_file(&corpus::file("compas_nurbs/src/compas_nurbs/data/surface.json"), LengthUnit::Mm).unwrap();
    assert_eq!(doc.format, NurbsFormat::CompasNurbs);
    assert_eq!(doc.surfaces[0].surface.counts(), (9, 2));
    let err =
        read_nurbs_json_file(&corpus::file("compas_nurbs/src/compas_nurbs/data/bsplines_data.json"), LengthUnit::Mm)
            .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("bsplines_data.json") && msg.contains("curve"), "{msg}");
}

#[test]
fn corpus_kratos_all_zero_weights_are_refused_with_the_path() {
    let f =
        corpus::file("kratos-examples/iga/use_cases/external_boundary_circle_with_nurbs/nurbs_files/circle_nurbs.json");
    match read_nurbs_json_file(&f, LengthUnit::Mm) {
        Err(ImportError::Invalid { file, path, rule }) => {
            assert_eq!(file, f);
            assert_eq!(path, "Surfaces[0].Weights[0]");
            assert!(rule.contains("weight 0") && rule.contains("> 0"), "{rule}");
        }
        other => panic!("expected refusal, got {other:?}"),
    }
}

#[test]
fn every_corpus_nurbs_file_loads_or_is_refused_by_name() {
    for dir in ["geomdl-cli", "compas_nurbs", "kratos-examples", "cocodrilo", "compas_tna/data/tutorial", "compas_quad"]
    {
        let mut stack = vec![corpus::root().join(dir)];
        let mut seen = 0;
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let p = entry.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|e| e == "json") {
                    seen += 1;
                    if let Err(e) = read_nurbs_json_file(&p, LengthUnit::Mm) {
                        let msg = e.to_string();
                        assert!(msg.starts_with(&p.display().to_string()), "error does not name the file: {msg}");
                        assert!(msg.len() > p.display().to_string().len() + 10, "error says too little: {msg}");
                    }
                }
            }
        }
        assert!(seen > 0, "no JSON files under {dir}");
    }
}

const NATIVE: &str = r#"{
  "units": "m",
  "degree_u": 1, "degree_v": 1,
  "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1],
  "control_points": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]],
  "weights": [[1, 1], [1, 1]]
}"#;

#[test]
fn native_layout_loads_in_declared_units() {
    let doc = read_str(NATIVE).unwrap();
    assert_eq!(doc.format, NurbsFormat::Native);
    assert!(doc.units_declared);
    let p = doc.surfaces[0].surface.point(DVec2::new(1.0, 1.0));
    assert_eq!(p, glam::DVec3::new(1_000.0, 1_000.0, 1_000.0));
}

#[test]
fn native_layout_rules_name_their_paths() {
    let cases = [
        (NATIVE.replace(r#""knots_u": [0, 0, 1, 1]"#, r#""knots_u": [0, 0, 1]"#), "knots_u", "knot count is 3"),
        (NATIVE.replace(r#""knots_v": [0, 0, 1, 1]"#, r#""knots_v": [0, 0.5, 0.2, 1]"#), "knots_v[2]", "decrease"),
        (
            NATIVE.replace(r#""weights": [[1, 1], [1, 1]]"#, r#""weights": [[1, 1], [1, -2]]"#),
            "weights[1][1]",
            "weight -2",
        ),
        (NATIVE.replace("[[1, 0, 0], [1, 1, 1]]", "[[1, 0, 0]]"), "control_points", "ragged"),
        (NATIVE.replace(r#""degree_u": 1"#, r#""degree_u": 0"#), "degree_u", "degree 0 is below 1"),
        (NATIVE.replace(r#""degree_v": 1"#, r#""degree_v": 2"#), "degree_v", "needs at least 3 control points"),
        (NATIVE.replace(r#""units": "m""#, r#""units": "parsec""#), "units", "unknown length unit"),
        (NATIVE.replace("[0, 1, 0]]", "[0, 1]]"), "control_points[0][1]", "3 coordinates"),
    ];
    for (text, path, rule) in cases {
        let (p, r) = invalid(&text);
        assert_eq!(p, path, "rule was: {r}");
        assert!(r.contains(rule), "{p}: '{r}' does not mention '{rule}'");
    }
}

#[test]
fn geomdl_rules_name_their_paths() {
    let text = r#"{"shape": {"type": "surface", "data": [{
        "degree_u": 1, "degree_v": 1, "size_u": 2, "size_v": 2,
        "knotvector_u": [0, 0, 1, 1], "knotvector_v": [0, 0, 1, 1],
        "control_points": {"points": [[0,0,0],[0,1,0],[1,0,0],[1,1,1]], "weights": [1, 1, 0, 1]}}]}}"#;
    let (p, r) = invalid(text);
    assert_eq!(p, "shape.data[0].control_points.weights[2]");
    assert!(r.contains("weight 0"));
    let (p, _) = invalid(&text.replace(r#""size_v": 2"#, r#""size_v": 3"#));
    assert_eq!(p, "shape.data[0].control_points.points");
    let fixed = text.replace("[1, 1, 0, 1]", "[1, 1, 1, 1]");
    assert!(read_str(&fixed).is_ok());
    let (p, _) = invalid(&fixed.replace(r#""knotvector_u": [0, 0, 1, 1]"#, r#""knotvector_u": [0, 1, 1]"#));
    assert_eq!(p, "shape.data[0].knotvector_u");
}

#[test]
fn compas_distinct_knots_and_multiplicities() {
    let text = r#"{ "dtype": "compas.geometry/NurbsSurface",
      "data": { "points": [[[0,0,0],[0,1,0]],[[1,0,0],[1,1,1]]], "weights": [[1,1],[1,1]],
                "knots_u": [0,1], "knots_v": [0,1], "mults_u": [2,2], "mults_v": [2,2],
                "degree_u": 1, "degree_v": 1, "is_periodic_u": false, "is_periodic_v": false },
      "guid": "00000000-0000-0000-0000-000000000000" }"#;
    let doc = read_str(text).unwrap();
    assert_eq!(doc.format, NurbsFormat::Compas);
    assert_eq!(doc.surfaces[0].surface.point(DVec2::new(1.0, 1.0)), glam::DVec3::ONE);
    let (p, r) = invalid(&text.replace(r#""mults_u": [2,2]"#, r#""mults_u": [2,1]"#));
    assert_eq!(p, "data.knots_u");
    assert!(r.contains("knot count is 3"), "{r}");
    let (p, _) = invalid(&text.replace(r#""weights": [[1,1],[1,1]]"#, r#""weights": [[1,1],[1,"x"]]"#));
    assert_eq!(p, "data.weights[1][1]");
}

#[test]
fn corpus_wrong_kinds_of_json_are_refused_with_what_they_are() {
    let cases = [
        ("[1, 2]", "expected a JSON object"),
        (r#"{"vertex": {}, "face": {}}"#, "COMPAS mesh"),
        (r#"{"breps": []}"#, "trimmed B-rep"),
        (r#"{"dtype": "compas.datastructures/Mesh", "data": {}}"#, "not a NurbsSurface"),
        ("{}", "no NURBS surface layout"),
    ];
    for (text, what) in cases {
        let msg = read_str(text).unwrap_err().to_string();
        assert!(msg.starts_with("test.json: ") && msg.contains(what), "{msg}");
    }
    let msg = read_str("{\"degree_u\": 1,\n  oops}").unwrap_err().to_string();
    assert!(msg.starts_with("test.json:2:"), "{msg}");
    // non-finite numbers (Python's json writes NaN) are not JSON: refused with their line
    let msg = read_str(&NATIVE.replace("[1, 1, 1]]]", "[1, 1, NaN]]]")).unwrap_err().to_string();
    assert!(msg.starts_with("test.json:5:") && msg.contains("not valid JSON"), "{msg}");
}

mod obj {
    use std::path::PathBuf;

    use tessera::geometry::LengthUnit;
    use tessera::io::import::obj::{read_obj_file, DEFAULT_WELD_MM};
    use tessera::io::import::ImportError;

    use crate::corpus;

    #[test]
    fn every_corpus_obj_loads_or_is_refused_by_name_and_line() {
        let mut files: Vec<PathBuf> = Vec::new();
        for dir in ["tinyobjloader/models", "compas", "compas_fd", "compas_tna"] {
            let mut stack = vec![corpus::root().join(dir)];
            while let Some(d) = stack.pop() {
                for e in std::fs::read_dir(&d).unwrap() {
                    let p = e.unwrap().path();
                    if p.is_dir() {
                        stack.push(p);
                    } else if p.extension().is_some_and(|x| x == "obj") {
                        files.push(p);
                    }
                }
            }
        }
        files.sort();
        assert!(files.len() > 30, "only {} OBJ files found", files.len());
        let mut loaded = 0;
        for f in &files {
            match read_obj_file(f, LengthUnit::Mm, DEFAULT_WELD_MM) {
                Ok(m) => {
                    loaded += 1;
                    assert!(!m.mesh.faces.is_empty());
                    let defects = m.mesh.validate();
                    assert!(
                        defects.iter().all(|d| !matches!(d, tessera::geometry::MeshDefect::FaceIndexOutOfRange { .. })),
                        "{}: {defects:?}",
                        f.display()
                    );
                }
                Err(e) => {
                    let msg = e.to_string();
                    assert!(msg.starts_with(&f.display().to_string()), "error does not name the file: {msg}");
                }
            }
        }
        assert!(loaded > 20, "only {loaded} of {} OBJ files loaded", files.len());
    }

    #[test]
    fn known_corpus_files() {
        let cube =
            read_obj_file(&corpus::file("tinyobjloader/models/cube.obj"), LengthUnit::Mm, DEFAULT_WELD_MM).unwrap();
        assert_eq!(cube.mesh.faces.len(), 12);
        assert_eq!(cube.mesh.vertex_count(), 8);
        for (name, needle) in [
            ("tinyobjloader/models/line-prim.obj", "no faces"),
            ("tinyobjloader/models/points-prim.obj", "no faces"),
            ("tinyobjloader/models/issue-140-zero-face-idx.obj", "index 0"),
            ("tinyobjloader/models/test-nan.obj", "not"),
            ("compas/src/compas/data/samples/saddle.obj", "no faces"),
        ] {
            let f = corpus::file(name);
            let err = read_obj_file(&f, LengthUnit::Mm, DEFAULT_WELD_MM).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains(needle), "{name}: {msg}");
            if let ImportError::Invalid { path, .. } = &err {
                assert!(path.starts_with("line "), "{name}: {path}");
            }
        }
        // CRLF line endings (Rhino export) read like LF
        let crlf = read_obj_file(&corpus::file("compas_fd/data/hypar.obj"), LengthUnit::Mm, DEFAULT_WELD_MM).unwrap();
        let lf =
            read_obj_file(&corpus::file("compas/src/compas/data/samples/hypar.obj"), LengthUnit::Mm, DEFAULT_WELD_MM)
                .unwrap();
        assert_eq!(crlf.mesh, lf.mesh);
        assert!(crlf.mesh.validate().is_empty(), "{:?}", crlf.mesh.validate());
    }
}

/// Issue 17, items 3 and 4: a degree past the evaluator's (12) and knots whose domain width
/// overflows (±1e308) are refused by `info` and `panelize` with exit 2, the file and the JSON
/// path, instead of a panic in the basis functions or the span search.
#[test]
fn a_degree_above_eleven_and_an_overflowing_domain_are_refused_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let deg12 = dir.path().join("degree12.json");
    let knots: Vec<f64> = std::iter::repeat_n(0.0, 13).chain(std::iter::repeat_n(1.0, 13)).collect();
    let net: Vec<Vec<[f64; 3]>> =
        (0..13).map(|i| (0..2).map(|j| [i as f64 * 100.0, j as f64 * 100.0, 0.0]).collect()).collect();
    let doc = serde_json::json!({"units": "mm", "degree_u": 12, "degree_v": 1, "knots_u": knots,
        "knots_v": [0, 0, 1, 1], "control_points": net});
    std::fs::write(&deg12, doc.to_string()).unwrap();
    let wide = dir.path().join("wide.json");
    std::fs::write(
        &wide,
        r#"{"units": "mm", "degree_u": 1, "degree_v": 1, "knots_u": [-1e308, -1e308, 1e308, 1e308],
            "knots_v": [0, 0, 1, 1], "control_points": [[[0, 0, 0], [0, 1000, 0]], [[1000, 0, 0], [1000, 1000, 0]]]}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    for (file, needle) in
        [(&deg12, "knots_u: degree 12 is above the supported maximum 11"), (&wide, "knots_u: the parameter domain")]
    {
        for args in [
            vec!["info", file.to_str().unwrap()],
            vec!["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap()],
        ] {
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_tessera")).args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains(needle) && err.contains(file.to_str().unwrap()), "{args:?}: {err}");
            assert!(!err.contains("panicked"), "{args:?}: {err}");
        }
    }
}
