//! Trimmed B-reps from Rhino (Kratos / Cocodrilo `.cad.json`): every corpus file reads with its
//! faces and trim loops, and the Scordelis-Lo roof panelises inside its trimmed domain.

use std::path::PathBuf;

use glam::DVec2;
use tessera::geometry::cut::CutMode;
use tessera::geometry::{LengthUnit, ReferenceSurface};
use tessera::io::import::read_nurbs_json_file;
use tessera::pipeline::{load_design, panelize, Design, InputInfo, NoProgress, PanelizeOptions};

use crate::corpus;

fn cad_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![corpus::root().join("kratos-examples"), corpus::root().join("cocodrilo")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(".cad.json") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_corpus_brep_reads_its_faces_and_trim_loops() {
    let files = cad_files();
    assert!(files.len() >= 4, "only {} .cad.json files", files.len());
    let mut faces = 0;
    for f in &files {
        match read_nurbs_json_file(f, LengthUnit::M) {
            Ok(doc) => {
                for s in &doc.surfaces {
                    let loops =
                        s.trim.as_ref().unwrap_or_else(|| panic!("{}: {} has no trim loops", f.display(), s.name));
                    assert!(loops.iter().all(|l| l.len() >= 3));
                    faces += 1;
                }
                // and each face makes a design
                for k in 0..doc.surfaces.len() {
                    let d = load_design(f, LengthUnit::M, k, CutMode::None).unwrap_or_else(|e| panic!("{e}"));
                    assert!(matches!(d, Design::Trimmed { .. }));
                }
            }
            Err(e) => {
                // a B-rep without faces (the cable net holds only edges) is refused by name
                let msg = e.to_string();
                assert!(msg.starts_with(&f.display().to_string()) && msg.contains("no surface"), "{msg}");
            }
        }
    }
    assert!(faces >= 4, "only {faces} faces read");
}

#[test]
fn corpus_scordelis_lo_panelises_inside_its_trimmed_domain() {
    let file = corpus::file(
        "kratos-examples/iga/validation/geometric_linear_analysis_single_patch_scordelis_lo_roof/source/geometry.cad.json",
    );
    let design = load_design(&file, LengthUnit::M, 0, CutMode::None).unwrap();
    let Design::Trimmed { surface, .. } = &design else { panic!("not read as a trimmed face") };
    // the trim is the whole 80° × 50 m patch here: its region is the domain rectangle
    assert_eq!(surface.region.loops().len(), 1);
    assert!((surface.region.area() - 34.906585039886586 * 50.0).abs() < 1e-6);
    let mut options = PanelizeOptions::default();
    options.release.max_iterations = 200;
    let info =
        InputInfo { path: file.display().to_string(), format: "cad".into(), surface: "face".into(), units: "m".into() };
    let result = panelize(&design, &info, &options, &mut NoProgress).unwrap();
    assert!(result.report.panels > 3_000, "{} panels", result.report.panels);
    let inside = |uv: DVec2| surface.region.contains(uv) || surface.region.nearest_boundary_point(uv).distance < 1e-9;
    // tessellated and relaxed nodes lie in the trimmed domain
    for mesh in [&result.initial, &result.relaxed] {
        for uv in mesh.uvs.as_ref().unwrap() {
            assert!(inside(*uv), "node at {uv} outside the trim");
        }
    }
    // released panels project (on the untrimmed patch) into the trimmed domain
    let tolerance = 1e-3 * 50.0;
    let released = &result.layout.mesh;
    for f in 0..released.faces.len() {
        let [a, b, c] = released.triangle(f);
        let cp = surface.surface.closest_point((a + b + c) / 3.0, None);
        assert!(
            surface.region.contains(cp.uv) || surface.region.nearest_boundary_point(cp.uv).distance < tolerance,
            "panel {f} projects to {} outside the trim",
            cp.uv
        );
    }
    // on the surface before the release: exactly
    for (p, uv) in result.initial.positions.iter().zip(result.initial.uvs.as_ref().unwrap()) {
        assert!(p.distance(surface.point(*uv)) < 1e-9);
    }
}

#[test]
fn a_trim_with_a_hole_keeps_it() {
    // a flat 10 × 10 m patch trimmed to a square with a circular hole (a NURBS circle as the
    // inner loop's trimming curve)
    let w = std::f64::consts::FRAC_1_SQRT_2;
    let circle_pts: Vec<String> = [
        (7.0, 5.0, 1.0),
        (7.0, 7.0, w),
        (5.0, 7.0, 1.0),
        (3.0, 7.0, w),
        (3.0, 5.0, 1.0),
        (3.0, 3.0, w),
        (5.0, 3.0, 1.0),
        (7.0, 3.0, w),
        (7.0, 5.0, 1.0),
    ]
    .iter()
    .enumerate()
    .map(|(k, (u, v, w))| format!("[{k}, [{u}, {v}, 0, {w}]]"))
    .collect();
    let line = |a: (f64, f64), b: (f64, f64)| {
        format!(
            r#"{{"curve_direction": true, "parameter_curve": {{"degree": 1, "knot_vector": [0, 0, 1, 1],
            "control_points": [[0, [{}, {}, 0, 1]], [1, [{}, {}, 0, 1]]]}}}}"#,
            a.0, a.1, b.0, b.1
        )
    };
    let outer = [
        line((0.0, 0.0), (10.0, 0.0)),
        line((10.0, 0.0), (10.0, 10.0)),
        line((10.0, 10.0), (0.0, 10.0)),
        line((0.0, 10.0), (0.0, 0.0)),
    ];
    let text = format!(
        r#"{{"breps": [{{"faces": [{{"brep_id": 7, "surface": {{"degrees": [1, 1], "knot_vectors": [[0, 0, 10, 10], [0, 0, 10, 10]],
        "control_points": [[1, [0, 0, 0, 1]], [2, [10, 0, 0, 1]], [3, [0, 10, 0, 1]], [4, [10, 10, 0, 1]]]}},
        "boundary_loops": [{{"loop_type": "outer", "trimming_curves": [{}]}},
          {{"loop_type": "inner", "trimming_curves": [{{"curve_direction": false, "parameter_curve": {{"degree": 2,
            "knot_vector": [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], "control_points": [{}]}}}}]}}]}}]}}]}}"#,
        outer.join(","),
        circle_pts.join(",")
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("holed.cad.json");
    std::fs::write(&path, text).unwrap();
    let design = load_design(&path, LengthUnit::M, 0, CutMode::None).unwrap_or_else(|e| panic!("{e}"));
    let Design::Trimmed { surface, .. } = &design else { panic!() };
    assert_eq!(surface.region.hole_count(), 1);
    let expected = 100.0 - std::f64::consts::PI * 4.0;
    // the polygon lies within the sampling tolerance (1e-4 of the domain) inside the circle
    assert!((surface.region.area() - expected).abs() < 0.02, "{}", surface.region.area());
    let options = PanelizeOptions::default();
    let mesh = tessera::pipeline::tessellate(&design, &options).unwrap().mesh;
    let topo = mesh.topology();
    assert_eq!(topo.boundary_loops.len(), 2);
    // no node inside the hole (radius 2 m about (5, 5))
    for uv in mesh.uvs.as_ref().unwrap() {
        assert!((*uv - DVec2::splat(5.0)).length() > 2.0 - 1e-3, "{uv}");
    }
}
