//! tessera's NURBS evaluation and its geomdl reader checked against geomdl itself (a Python
//! package installed by `scripts/test.sh`; the path to its interpreter comes in `TESSERA_PYTHON`).
//! Without it these tests fail: they never skip.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DVec2, DVec3};
use serde_json::Value;
use tessera::geometry::{LengthUnit, NurbsSurface};
use tessera::io::import::read_nurbs_json_file;

use crate::corpus;

/// Relative agreement required between tessera and geomdl.
const AGREEMENT: f64 = 1e-9;

fn python() -> PathBuf {
    let p = std::env::var_os("TESSERA_PYTHON")
        .expect("TESSERA_PYTHON is not set: run the tests with scripts/test.sh, which installs geomdl");
    PathBuf::from(p)
}

fn params(s: &NurbsSurface) -> Vec<DVec2> {
    let (lo, hi) = s.domain();
    let mut out = Vec::new();
    for i in 0..=10 {
        for j in 0..=10 {
            // include the domain edges and the knots' neighbourhood
            let t = DVec2::new(i as f64 / 10.0, j as f64 / 10.0);
            out.push(lo + (hi - lo) * t);
        }
    }
    out
}

fn geomdl(kind: &str, file: &Path, uvs: &[DVec2]) -> Vec<[DVec3; 3]> {
    let dir = tempfile::tempdir().unwrap();
    let pfile = dir.path().join("params.json");
    let list: Vec<[f64; 2]> = uvs.iter().map(|p| [p.x, p.y]).collect();
    std::fs::write(&pfile, serde_json::to_string(&list).unwrap()).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/oracles/geomdl_eval.py");
    let o = Command::new(python()).arg(script).arg(kind).arg(file).arg(&pfile).output().expect("python runs");
    assert!(o.status.success(), "geomdl failed: {}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let p = |key: &str, k: usize| {
        let a = &v[key][k];
        DVec3::new(a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap())
    };
    (0..uvs.len()).map(|k| [p("points", k), p("du", k), p("dv", k)]).collect()
}

fn compare(ours: &NurbsSurface, theirs: &[[DVec3; 3]], uvs: &[DVec2], scale_to_file: f64) {
    let mut worst: f64 = 0.0;
    for (uv, t) in uvs.iter().zip(theirs) {
        let (p, du, dv) = ours.first_derivatives(*uv);
        let size = t[0].length().max(t[1].length()).max(t[2].length()).max(1.0);
        for (a, b) in [(p, t[0]), (du, t[1]), (dv, t[2])] {
            let err = (a * scale_to_file - b).length() / size;
            worst = worst.max(err);
            assert!(err < AGREEMENT, "at {uv}: tessera {a} vs geomdl {b} (relative {err:e})");
        }
    }
    assert!(worst < AGREEMENT);
}

#[test]
fn fixtures_evaluate_like_geomdl() {
    for name in ["saddle.json", "dome.json"] {
        let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name);
        let doc = read_nurbs_json_file(&file, LengthUnit::Mm).unwrap();
        let s = &doc.surfaces[0].surface;
        let uvs = params(s);
        compare(s, &geomdl("native", &file, &uvs), &uvs, 1.0);
    }
}

#[test]
fn corpus_geomdl_reader_agrees_with_geomdl_on_its_own_files() {
    for name in ["geomdl-cli/examples/surface.json", "geomdl-cli/examples/surface_multi.json"] {
        let file = corpus::file(name);
        let doc = read_nurbs_json_file(&file, LengthUnit::Mm).unwrap();
        let s = &doc.surfaces[0].surface;
        let uvs = params(s);
        compare(s, &geomdl("geomdl", &file, &uvs), &uvs, 1.0);
    }
}
