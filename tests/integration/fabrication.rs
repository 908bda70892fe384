//! The fabrication set as other tools see it: trimesh, pymeshlab and an independent re-binning
//! (`tests/oracles/check_outputs.py`, run with the Python of `TESSERA_PYTHON`), and the Khronos
//! glTF validator (`tests/node`, installed by `scripts/test.sh`). Missing tools fail the tests.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn panelize(fixture: &str, out: &Path, extra: &[&str]) {
    let input = root().join("fixtures").join(fixture);
    let mut args = vec!["panelize", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--ply"];
    args.extend_from_slice(extra);
    let o = Command::new(env!("CARGO_BIN_EXE_tessera")).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn python_checks(out: &Path) -> Value {
    let python = std::env::var_os("TESSERA_PYTHON")
        .expect("TESSERA_PYTHON is not set: run the tests with scripts/test.sh, which installs trimesh and pymeshlab");
    let o = Command::new(python).arg(root().join("tests/oracles/check_outputs.py")).arg(out).output().unwrap();
    assert!(o.status.success(), "output check failed:\n{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn validate(files: &[PathBuf]) -> Vec<Value> {
    let tools = root().join("tests/node");
    assert!(
        tools.join("node_modules/gltf-validator").is_dir(),
        "gltf-validator is not installed in tests/node: run the tests with scripts/test.sh"
    );
    let o = Command::new("node").arg(tools.join("validate.js")).args(files).output().expect("node runs");
    assert!(o.status.success(), "validator failed: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn check_folder(fixture: &str, extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    panelize(fixture, dir.path(), extra);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap()).unwrap();
    for f in [
        "report.json",
        "panels.glb",
        "kink.glb",
        "deviation.glb",
        "panels.obj",
        "panels.mtl",
        "panels.csv",
        "types.csv",
        "panels.ply",
    ] {
        let len = std::fs::metadata(dir.path().join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{fixture}: {f} missing or empty");
    }
    let measured = python_checks(dir.path());
    assert_eq!(measured["trimesh_glb_faces"], report["panels"]);
    assert_eq!(measured["trimesh_obj_faces"], report["panels"]);
    let glbs: Vec<PathBuf> = ["panels.glb", "kink.glb", "deviation.glb"].iter().map(|f| dir.path().join(f)).collect();
    for v in validate(&glbs) {
        assert_eq!((v["errors"].as_u64(), v["warnings"].as_u64()), (Some(0), Some(0)), "{fixture}: validator: {v}");
    }
    // the heat maps hold every panel, in ranges whose limits the report gives
    let limits = report["heat_maps"]["kink_deg"]["limits"].as_array().unwrap();
    assert_eq!(limits.len(), 8);
    // PLY: header counts and one coloured face per panel
    let ply = std::fs::read_to_string(dir.path().join("panels.ply")).unwrap();
    assert!(ply.contains(&format!("element face {}", report["panels"])));
    assert!(ply.contains("property uchar red"));
}

#[test]
fn saddle_fabrication_set_passes_trimesh_pymeshlab_and_the_validator() {
    check_folder("saddle.json", &[]);
}

#[test]
fn dome_fabrication_set_passes_trimesh_pymeshlab_and_the_validator() {
    check_folder("dome.json", &["--edge-length", "1500", "--surface-weight", "0.5"]);
}

#[test]
fn validator_catches_a_broken_glb() {
    // the validator check above can fail: a truncated file is reported with errors
    let dir = tempfile::tempdir().unwrap();
    panelize("saddle.json", dir.path(), &["--no-heat-maps", "--no-obj", "--no-csv"]);
    let bytes = std::fs::read(dir.path().join("panels.glb")).unwrap();
    let broken = dir.path().join("broken.glb");
    std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    let v = validate(&[broken]);
    assert!(v[0]["errors"].as_u64().unwrap() > 0, "{}", v[0]);
    assert!(!dir.path().join("kink.glb").exists(), "--no-heat-maps still wrote kink.glb");
}
