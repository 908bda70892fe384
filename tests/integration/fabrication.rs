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
    let mut args = vec!["panelize", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--ply", "--gltf"];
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

fn check_folder(fixture: &str, extra: &[&str]) -> tempfile::TempDir {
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
    // panels.glb: each type's primitive has its own three corners a panel (issue 20, item 4: it
    // was the whole model's vertices per type in MeshLab)
    assert_eq!(measured["pymeshlab_glb_vertices"].as_u64(), report["panels"].as_u64().map(|p| 3 * p));
    // a DXF and an SVG per type, each read back by the oracle (ezdxf, an XML parser)
    assert_eq!(measured["cut_files"].as_u64(), report["panel_types_after"].as_u64().map(|t| 2 * t));
    let glbs: Vec<PathBuf> =
        ["panels.glb", "kink.glb", "deviation.glb", "panels.gltf"].iter().map(|f| dir.path().join(f)).collect();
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
    dir
}

#[test]
fn saddle_fabrication_set_passes_trimesh_pymeshlab_and_the_validator() {
    check_folder("saddle.json", &[]);
}

/// The designer's mesh of a roof around a courtyard: retriangulated, panelised, and the set
/// checked the same way (pymeshlab sees the hole as a second boundary loop).
#[test]
fn roof_mesh_fabrication_set_passes_trimesh_pymeshlab_and_the_validator() {
    check_folder("roof.obj", &[]);
}

#[test]
fn structure_report_and_stress_map() {
    let dir = tempfile::tempdir().unwrap();
    panelize("saddle.json", dir.path(), &["--structure", "--no-schedule", "--no-charts", "--no-csv", "--no-obj"]);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap()).unwrap();
    let s = &report["structure"];
    for key in [
        "max_stress_mpa",
        "min_stress_mpa",
        "max_displacement_mm",
        "total_weight_kn",
        "reaction_sum_kn",
        "equilibrium_residual",
    ] {
        assert!(s[key].is_number(), "structure.{key} missing");
    }
    assert!(s["equilibrium_residual"].as_f64().unwrap() < 1e-9);
    let (w, r) = (s["total_weight_kn"].as_f64().unwrap(), s["reaction_sum_kn"].as_f64().unwrap());
    assert!((w - r).abs() < 1e-6 * w);
    assert!(s["max_stress_mpa"].as_f64().unwrap() > 0.0 && s["min_stress_mpa"].as_f64().unwrap() < 0.0);
    let v = validate(&[dir.path().join("stress.glb")]);
    assert_eq!((v[0]["errors"].as_u64(), v[0]["warnings"].as_u64()), (Some(0), Some(0)), "{}", v[0]);
    // without --structure there is neither
    let plain = tempfile::tempdir().unwrap();
    panelize("saddle.json", plain.path(), &["--no-schedule", "--no-charts", "--no-csv", "--no-obj"]);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(plain.path().join("report.json")).unwrap()).unwrap();
    assert!(report.get("structure").is_none());
    assert!(!plain.path().join("stress.glb").exists());
}

#[test]
fn dome_fabrication_set_passes_trimesh_pymeshlab_and_the_validator() {
    check_folder("dome.json", &["--method", "release", "--edge-length", "1500", "--surface-weight", "0.5"]);
}

/// Issue 20, item 2: with `--handedness distinct` no type mixes hands, every panel's hand in
/// panels.csv is the one its winding gives and the counts per hand agree (the oracle recomputes
/// all of it, and the binning per hand, from panels.obj).
#[test]
fn saddle_with_a_type_per_hand_passes_the_oracle() {
    let dir = check_folder("saddle.json", &["--handedness", "distinct"]);
    // the saddle is mirror-symmetric: it has left- and right-handed types, each of one hand
    let types = std::fs::read_to_string(dir.path().join("types.csv")).unwrap();
    let hands: Vec<[u64; 3]> = types
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            [f[2], f[3], f[4]].map(|x| x.parse().unwrap())
        })
        .collect();
    let (right, left) = (hands.iter().filter(|h| h[0] > 0).count(), hands.iter().filter(|h| h[1] > 0).count());
    assert!(right > 0 && left > 0, "{right} right-handed and {left} left-handed types");
    assert!(hands.iter().all(|h| h.iter().filter(|n| **n > 0).count() == 1), "a type mixes hands");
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

/// Width, height and RGB(A) pixels of a PNG.
fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels = buf[..info.buffer_size()].chunks(channels).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width, info.height, pixels)
}

/// The pixels per metre a PNG declares (its pHYs chunk), if any.
fn pixels_per_metre(path: &Path) -> Option<(u32, u32)> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    reader.info().pixel_dims.filter(|d| d.unit == png::Unit::Meter).map(|d| (d.xppu, d.yppu))
}

/// Checks a rendered image: its size, its 300 dpi, that it is not blank, and that its title
/// strip (rows `title_rows`, where only text is drawn) holds dark text pixels.
fn check_image(path: &Path, size: (u32, u32), title_rows: std::ops::Range<u32>) {
    assert_eq!(pixels_per_metre(path), Some((11_811, 11_811)), "{}: not declared at 300 dpi", path.display());
    let (w, h, px) = decode_png(path);
    assert_eq!((w, h), size, "{}", path.display());
    let inked = px.iter().filter(|p| p.iter().any(|c| *c < 245)).count();
    assert!(inked as f64 > 0.02 * px.len() as f64, "{} is nearly blank", path.display());
    let mut colours: Vec<[u8; 3]> = px.clone();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 8, "{} has only {} colours", path.display(), colours.len());
    let strip = &px[(w * title_rows.start) as usize..(w * title_rows.end) as usize];
    let dark_text = strip.iter().filter(|p| p.iter().all(|c| *c < 90)).count();
    assert!(dark_text > 150, "{}: no title text rendered ({dark_text} dark pixels)", path.display());
}

#[test]
fn schedule_and_charts_render_with_the_embedded_font() {
    let dir = tempfile::tempdir().unwrap();
    panelize("saddle.json", dir.path(), &["--no-glb", "--no-heat-maps", "--no-obj"]);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap()).unwrap();
    let types = report["panel_types_after"].as_u64().unwrap() as usize;
    // A4 sheets at 300 dpi, 20 types a sheet, the heading below the top margin
    let pages = types.div_ceil(20);
    for k in 0..pages {
        let name = if k == 0 { "schedule.png".to_string() } else { format!("schedule-{}.png", k + 1) };
        check_image(&dir.path().join(name), (2480, 3508), 80..130);
    }
    assert!(!dir.path().join(format!("schedule-{}.png", pages + 1)).exists());
    // the placement plan: A3 sheets, as many as the labels need (the saddle's 30 m at 1:100)
    check_image(&dir.path().join("placement.png"), (4961, 3508), 80..125);
    let mut sheets = 1;
    while dir.path().join(format!("placement-{}.png", sheets + 1)).exists() {
        sheets += 1;
        check_image(&dir.path().join(format!("placement-{sheets}.png")), (4961, 3508), 80..125);
    }
    assert!(sheets <= 4, "{sheets} placement sheets for the saddle");
    for chart in ["chart_edge_lengths.png", "chart_kink.png", "chart_deviation.png"] {
        check_image(&dir.path().join(chart), (1000, 700), 0..45);
    }
    // the sweep's charts
    let input = root().join("fixtures/saddle.json");
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "sweep",
            input.to_str().unwrap(),
            "-o",
            dir.path().to_str().unwrap(),
            "--method",
            "release",
            "--variations",
            "6,8",
            "--tolerances",
            "0.5,1,2",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for chart in ["chart_sweep_types.png", "chart_sweep_deviation.png"] {
        check_image(&dir.path().join(chart), (1000, 700), 0..45);
    }
}

/// GLBs written by `tessera convert` (a mesh, and a NURBS surface meshed) pass the validator too.
#[test]
fn converted_glbs_pass_the_validator() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (input, name) in [("roof.obj", "roof.glb"), ("saddle.json", "saddle.glb"), ("roof.glb", "roof.gltf")] {
        let out = dir.path().join(name);
        let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
            .args(["convert", root().join("fixtures").join(input).to_str().unwrap(), out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(out);
    }
    for v in validate(&files) {
        assert_eq!((v["errors"].as_u64(), v["warnings"].as_u64()), (Some(0), Some(0)), "validator: {v}");
    }
}
