//! tessera's frame solver against PyNiteFEA (installed by `scripts/test.sh`, interpreter in
//! `TESSERA_PYTHON`) on a small triangulated grid shell: the same nodes, members, section, supports
//! and loads. Displacements and member end forces must agree within 0.5%.

use std::path::PathBuf;
use std::process::Command;

use serde_json::{json, Value};
use tessera::analysis::frame::{frame_from_mesh, solve_frame, FrameOptions, Section};
use tessera::geometry::shapes;
use tessera::tessellation::{grid, Density, GridOptions};

/// Agreement required with PyNite, relative to the largest value of the compared quantity.
const AGREEMENT: f64 = 0.005;

#[test]
fn grid_shell_agrees_with_pynite() {
    let surface = shapes::saddle();
    let mesh = grid(&surface, &GridOptions { density: Density::Grid { u: 6, v: 5 }, ..Default::default() }).unwrap();
    let topo = mesh.topology();
    // a square section, so that neither program's choice of local y/z matters
    let section = Section { width_mm: 120.0, depth_mm: 120.0, wall_mm: 6.0, ..Default::default() };
    let model = frame_from_mesh(&mesh, &topo, &FrameOptions { section, ..Default::default() });
    let ours = solve_frame(&model).unwrap();
    let p = section.properties();
    let input = json!({
        "nodes": model.nodes.iter().map(|n| n.to_array()).collect::<Vec<_>>(),
        "members": model.members,
        "E": section.e_mpa, "G": section.g_mpa,
        "A": p.area_mm2, "Iy": p.iy_mm4, "Iz": p.iz_mm4, "J": p.j_mm4,
        "supports": model.supports,
        "loads": model.loads,
    });
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("model.json");
    std::fs::write(&file, input.to_string()).unwrap();
    let python = std::env::var_os("TESSERA_PYTHON")
        .expect("TESSERA_PYTHON is not set: run the tests with scripts/test.sh, which installs PyNiteFEA");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/oracles/pynite_frame.py");
    let o = Command::new(python).arg(script).arg(&file).output().unwrap();
    assert!(o.status.success(), "PyNite failed: {}", String::from_utf8_lossy(&o.stderr));
    let theirs: Value = serde_json::from_slice(&o.stdout).unwrap();
    let compare = |name: &str, a: &[f64], b: &[f64]| {
        let scale = b.iter().map(|x| x.abs()).fold(0.0, f64::max);
        assert!(scale > 0.0, "{name}: nothing to compare");
        let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale;
        assert!(worst < AGREEMENT, "{name}: differs by {:.3}% of its largest value", 100.0 * worst);
        worst
    };
    let f = |v: &Value| v.as_f64().unwrap();
    let mut table = Vec::new();
    for k in 0..3 {
        let a: Vec<f64> = ours.displacements.iter().map(|d| d[k]).collect();
        let b: Vec<f64> = theirs["displacements"].as_array().unwrap().iter().map(|d| f(&d[k])).collect();
        table.push((["ux", "uy", "uz"][k], compare(["ux", "uy", "uz"][k], &a, &b)));
    }
    let tm = theirs["members"].as_array().unwrap();
    let a: Vec<f64> = ours.members.iter().map(|m| m.axial_n).collect();
    let b: Vec<f64> = tm.iter().map(|m| f(&m["axial"])).collect();
    table.push(("axial", compare("axial", &a, &b)));
    let a: Vec<f64> = ours.members.iter().map(|m| m.torsion_nmm).collect();
    let b: Vec<f64> = tm.iter().map(|m| f(&m["torsion"])).collect();
    table.push(("torsion", compare("torsion", &a, &b)));
    let a: Vec<f64> = ours.members.iter().map(|m| m.my_nmm[0].hypot(m.mz_nmm[0])).collect();
    let b: Vec<f64> = tm.iter().map(|m| f(&m["moment_i"])).collect();
    table.push(("moment_i", compare("moment_i", &a, &b)));
    let a: Vec<f64> = ours.members.iter().map(|m| m.my_nmm[1].hypot(m.mz_nmm[1])).collect();
    let b: Vec<f64> = tm.iter().map(|m| f(&m["moment_j"])).collect();
    table.push(("moment_j", compare("moment_j", &a, &b)));
    let a: Vec<f64> = ours.reactions.iter().map(|r| r.1[2]).collect();
    let b: Vec<f64> = theirs["reactions"].as_array().unwrap().iter().map(|r| f(&r[2])).collect();
    table.push(("reaction_z", compare("reaction_z", &a, &b)));
    // reactions balance the load
    let s = ours.summary(&model);
    assert!(s.equilibrium_residual < 1e-6, "{s:?}");
    eprintln!("PyNite comparison (largest difference / largest value): {table:?}");
}
