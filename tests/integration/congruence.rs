//! The congruence method checked from its outputs: an independent recount of the panel types from
//! the OBJ's vertex positions, every node within the budget of the design surface, no folded
//! panel; a flat rectangle; determinism across thread counts.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::DVec3;
use serde_json::{json, Value};

use crate::shells;

pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

/// `tessera panelize --method congruence` with `extra`; the report.
fn run(input: &Path, out: &Path, extra: &[&str], threads: Option<usize>) -> Value {
    let args: Vec<&str> = ["--method", "congruence"].iter().chain(extra).copied().collect();
    run_with(input, out, &args, threads)
}

/// `tessera panelize` with only `extra` (and no schedule, charts or GLBs); the report.
pub fn run_with(input: &Path, out: &Path, extra: &[&str], threads: Option<usize>) -> Value {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tessera"));
    cmd.args(["panelize", input.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args(["--no-schedule", "--no-charts", "--no-heat-maps", "--no-glb"])
        .args(extra);
    if let Some(t) = threads {
        cmd.env("RAYON_NUM_THREADS", t.to_string());
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

/// Vertex positions (mm, +Z up) and the faces of each OBJ group, read without tessera's reader:
/// the unit and up axis from the header tessera writes (`… units m, up +Y …`, the default,
/// undone as Blender's importer does it: file (x, y, z) → (x, −z, y)).
pub fn read_obj(path: &Path) -> (Vec<DVec3>, Vec<(String, [usize; 3])>) {
    let mut v = Vec::new();
    let mut faces = Vec::new();
    let mut group = String::new();
    let text = std::fs::read_to_string(path).unwrap();
    let header = text.lines().next().unwrap_or_default();
    let unit = |name: &str| match name {
        "mm" => 1.0,
        "cm" => 10.0,
        "m" => 1_000.0,
        "in" => 25.4,
        "ft" => 304.8,
        other => panic!("{}: unknown unit {other} in the header", path.display()),
    };
    let scale = header.split("units ").nth(1).map_or(1.0, |rest| unit(rest.split(',').next().unwrap().trim()));
    let y_up = header.contains("up +Y");
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first() {
            Some(&"v") => {
                let [x, y, z] = [1, 2, 3].map(|k| t[k].parse::<f64>().unwrap() * scale);
                v.push(if y_up { DVec3::new(x, -z, y) } else { DVec3::new(x, y, z) });
            }
            Some(&"g") => group = t[1].to_string(),
            Some(&"f") => {
                let i = |k: usize| t[k].split('/').next().unwrap().parse::<usize>().unwrap() - 1;
                faces.push((group.clone(), [i(1), i(2), i(3)]));
            }
            _ => {}
        }
    }
    (v, faces)
}

/// The panel types recounted from an OBJ's groups: every panel of a group must lie within `tol`
/// of the group's least-area member (its mother, the panel that is cut); returns the number of
/// groups.
pub fn recount_types(positions: &[DVec3], faces: &[(String, [usize; 3])], tol: f64) -> usize {
    let mut groups: HashMap<&str, Vec<[f64; 3]>> = HashMap::new();
    for (g, f) in faces {
        groups.entry(g.as_str()).or_default().push(sorted_edges(f.map(|i| positions[i])));
    }
    // every member within the tolerance of the group's least-area member (the mother that is cut)
    let area = |k: &[f64; 3]| {
        let s = 0.5 * (k[0] + k[1] + k[2]);
        (s * (s - k[0]) * (s - k[1]) * (s - k[2])).max(0.0).sqrt()
    };
    for (g, keys) in &groups {
        let mother = keys.iter().min_by(|a, b| area(a).total_cmp(&area(b))).expect("a group has members");
        for k in keys {
            let gap = (0..3).map(|i| (k[i] - mother[i]).abs()).fold(0.0, f64::max);
            assert!(gap <= tol + 1e-6, "{g}: a member is {gap} mm from the least-area member");
        }
    }
    groups.len()
}

/// The saddle fixture's NURBS surface, read with tessera's reader.
fn saddle_surface() -> tessera::geometry::NurbsSurface {
    tessera::io::import::read_nurbs_json_file(&fixture("saddle.json"), tessera::geometry::LengthUnit::Mm)
        .unwrap()
        .surfaces
        .remove(0)
        .surface
}

fn sorted_edges(p: [DVec3; 3]) -> [f64; 3] {
    let mut e = [p[0].distance(p[1]), p[1].distance(p[2]), p[2].distance(p[0])];
    e.sort_by(f64::total_cmp);
    e
}

#[test]
fn congruence_on_the_saddle_meets_tolerance_and_budget_by_an_independent_recount() {
    let dir = tempfile::tempdir().unwrap();
    let budget = 10.0;
    let tol = 1.0;
    let report = run(&fixture("saddle.json"), dir.path(), &["--edge-length", "1500", "--max-deviation", "10"], None);
    assert_eq!(report["method"], "congruence");
    assert_eq!(report["max_deviation_mm"], budget);
    let (positions, faces) = read_obj(&dir.path().join("panels.obj"));
    assert_eq!(faces.len() as u64, report["panels"].as_u64().unwrap());
    // the group count is the type count
    assert_eq!(recount_types(&positions, &faces, tol) as u64, report["panel_types_after"].as_u64().unwrap());
    assert!(report["worst_gap_mm"].as_f64().unwrap() <= tol + 1e-9);
    // every node within the budget, and no panel turned against the surface
    let surface = saddle_surface();
    let worst = positions.iter().map(|p| surface.closest_point(*p, None).distance).fold(0.0, f64::max);
    assert!(worst <= budget + 1e-6, "a node is {worst} mm from the surface");
    for (_, f) in &faces {
        let [a, b, c] = f.map(|i| positions[i]);
        let n = (b - a).cross(c - a).normalize();
        let foot = surface.closest_point((a + b + c) / 3.0, None);
        assert!(n.dot(surface.normal(foot.uv)) > 0.5, "a panel is folded or tilted");
    }
    // fewer types than the initial tessellation
    let before = report["panel_types_before"].as_u64().unwrap();
    let after = report["panel_types_after"].as_u64().unwrap();
    assert!(after < before, "{before} -> {after}");
}

#[test]
fn a_flat_rectangle_gets_very_few_types_and_no_deviation() {
    let dir = tempfile::tempdir().unwrap();
    let flat = dir.path().join("flat.json");
    std::fs::write(
        &flat,
        r#"{"units": "mm", "degree_u": 1, "degree_v": 1, "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1],
            "control_points": [[[0, 0, 0], [0, 10000, 0]], [[20000, 0, 0], [20000, 10000, 0]]]}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let report = run(&flat, &out, &["--edge-length", "1000"], None);
    assert!(report["panel_types_after"].as_u64().unwrap() <= 2, "{}", report["panel_types_after"]);
    assert!(report["deviation_mm"]["max"].as_f64().unwrap() < 1e-6);
}

#[test]
fn congruence_is_the_same_with_one_and_two_threads() {
    let strip = |mut v: Value| {
        v.as_object_mut().unwrap().remove("timings_s");
        v
    };
    // the roof mesh (auto: Delaunay) and the Great-Court-like roof (auto: symmetric, after the
    // symmetry search) and the saddle (auto: Chebyshev net)
    for (name, edge) in [("roof.obj", "2000"), ("greatcourt.obj", "3000"), ("saddle.json", "1500")] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let args = ["--edge-length", edge, "--max-deviation", "20"];
        let ra = strip(run(&fixture(name), a.path(), &args, Some(1)));
        let rb = strip(run(&fixture(name), b.path(), &args, Some(2)));
        assert_eq!(ra, rb, "{name}");
        assert_eq!(
            std::fs::read(a.path().join("panels.obj")).unwrap(),
            std::fs::read(b.path().join("panels.obj")).unwrap(),
            "{name}"
        );
    }
}

/// `tessera sweep --method congruence`: types never rise with the budget (each budget keeps the
/// smaller one's result when it cannot beat it), every row meets its tolerance and budget.
#[test]
fn the_congruence_sweep_is_monotone_in_the_budget() {
    // a generic doubly curved patch and a sphere patch
    for name in ["saddle.json", "dome.json"] {
        monotone_sweep(name);
    }
}

fn monotone_sweep(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["sweep", fixture(name).to_str().unwrap(), "-o", dir.path().to_str().unwrap()])
        .args(["--method", "congruence", "--max-deviation", "2,10,40", "--tolerances", "1,2", "--edge-length", "2000"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.path().join("sweep_congruence.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 6);
    for pair in rows.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if a[col("tolerance_mm")] == b[col("tolerance_mm")] {
            assert!(
                b[col("panel_types")] <= a[col("panel_types")],
                "{name}: types rose with the budget: {a:?} -> {b:?}"
            );
        }
    }
    for r in &rows {
        assert!(r[col("worst_gap_mm")] <= r[col("tolerance_mm")] + 1e-9);
        assert!(r[col("deviation_max_mm")] <= r[col("max_deviation_budget_mm")] + 1e-6);
        assert!(r[col("panel_types")] <= r[col("panel_types_before")]);
    }
    assert!(dir.path().join("chart_sweep_congruence.png").is_file());
}

/// The lattice layout on the dome (a surface of revolution): two panel types per ring, kept by
/// the congruence method with no deviation.
#[test]
fn the_lattice_layout_gives_two_types_per_ring_on_the_dome() {
    let dir = tempfile::tempdir().unwrap();
    let report = run(
        &fixture("dome.json"),
        dir.path(),
        &["--layout", "lattice", "--pattern", "uniform", "--grid", "30x20"],
        None,
    );
    assert_eq!(report["tessellation"]["method"], "lattice");
    assert_eq!(report["panels"], 1200);
    assert!(report["panel_types_after"].as_u64().unwrap() <= 40, "{}", report["panel_types_after"]);
    assert!(report["deviation_mm"]["max"].as_f64().unwrap() < 1e-6);
}

/// Vertices of an OBJ, for a design surface given as a mesh.
fn obj_triangles(path: &Path) -> Vec<[DVec3; 3]> {
    let (v, faces) = read_obj(path);
    faces.iter().map(|(_, f)| f.map(|i| v[i])).collect()
}

/// Distance from `p` to triangle `t` (closest point by the regions of the triangle's plane).
pub fn point_triangle_distance(p: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    let n = (b - a).cross(c - a);
    let q = p - n * (p - a).dot(n) / n.length_squared();
    let inside = [(a, b), (b, c), (c, a)].iter().all(|(s, e)| (*e - *s).cross(q - *s).dot(n) >= 0.0);
    if inside {
        return p.distance(q);
    }
    let seg = |s: DVec3, e: DVec3| {
        let t = ((p - s).dot(e - s) / (e - s).length_squared()).clamp(0.0, 1.0);
        p.distance(s + (e - s) * t)
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}

#[test]
fn the_great_court_roof_is_laid_out_symmetric_and_meets_its_target_by_an_independent_recount() {
    let dir = tempfile::tempdir().unwrap();
    let (tol, budget) = (1.0, 20.0);
    let design = fixture("greatcourt.obj");
    // auto found the mirror x -> -x and keeps the symmetric layout with its half's side nets,
    // which repeat more than the whole's side nets, and those more than Delaunay's
    let report = run(&design, dir.path(), &["--edge-length", "2000", "--max-deviation", "20"], None);
    let t = &report["tessellation"];
    assert_eq!((&t["method"], &t["symmetry"]["half"]), (&json!("symmetric"), &json!("sides")), "{t}");
    let candidates = t["candidates"].as_array().unwrap();
    let types_of = |name: &str| candidates.iter().find(|c| c["layout"] == name).unwrap()["types"].as_u64().unwrap();
    assert!(types_of("symmetric") < types_of("sides"), "{candidates:?}");
    assert!(types_of("sides") < types_of("delaunay"), "{candidates:?}");
    assert_eq!(t["symmetry"]["used"]["kind"], "mirror");
    // the issue's target: at most 20% of the panels as types, recounted from panels.obj
    let (positions, faces) = read_obj(&dir.path().join("panels.obj"));
    let (panels, types) = (faces.len(), recount_types(&positions, &faces, tol));
    assert!(5 * types <= panels, "{types} types for {panels} panels");
    // exactly symmetric, every node within the budget of the design mesh
    assert_exactly_symmetric(&design, dir.path(), &report, budget);
}

#[test]
fn the_symmetric_layout_refuses_a_design_without_a_mirror() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["panelize", fixture("saddle.json").to_str().unwrap(), "-o", dir.path().to_str().unwrap()])
        .args(["--layout", "symmetric", "--edge-length", "1500"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no mirror symmetry within 5 mm"), "{err}");
}

/// The smallest interior angle of each panel, degrees.
fn min_angles(positions: &[DVec3], faces: &[(String, [usize; 3])]) -> Vec<f64> {
    faces
        .iter()
        .map(|(_, f)| {
            let [a, b, c] = f.map(|i| positions[i]);
            [(a, b, c), (b, c, a), (c, a, b)]
                .map(|(p, q, r)| (q - p).angle_between(r - p).to_degrees())
                .into_iter()
                .fold(180.0, f64::min)
        })
        .collect()
}

/// How many of panels.obj's groups (types, as [`recount_types`] checks them) the panels with an
/// edge on the boundary (an edge of one panel only) fall in, and how many such panels there are.
fn boundary_panel_types(faces: &[(String, [usize; 3])]) -> (usize, usize) {
    let mut uses: HashMap<(usize, usize), usize> = HashMap::new();
    for (_, f) in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let on_boundary: Vec<&str> = faces
        .iter()
        .filter(|(_, f)| (0..3).any(|k| uses[&(f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]))] == 1))
        .map(|(g, _)| g.as_str())
        .collect();
    (on_boundary.iter().collect::<std::collections::HashSet<_>>().len(), on_boundary.len())
}

/// The saddle within 10 mm (issue 19's target: at most 12% of its panels as types): auto keeps the
/// side nets, whose panels along the boundary repeat like the inside's (a net laid from the centre
/// leaves a strip of boundary panels each its own type), and the Chebyshev net from the centre
/// still halves the grid's types. Recounted from panels.obj, every node within the budget of the
/// NURBS, the panels sound.
#[test]
fn the_side_nets_bring_the_saddle_under_an_eighth_of_its_panels_as_types() {
    let dir = tempfile::tempdir().unwrap();
    let (tol, budget) = (1.0, 10.0);
    let report = run(&fixture("saddle.json"), dir.path(), &["--edge-length", "1000", "--max-deviation", "10"], None);
    let t = &report["tessellation"];
    assert_eq!(t["method"], "sides", "{t}");
    let candidates = t["candidates"].as_array().unwrap();
    let types_of = |name: &str| candidates.iter().find(|c| c["layout"] == name).unwrap()["types"].as_u64().unwrap();
    // the saddle has no symmetry: auto tried grid, lattice, delaunay, chebyshev and sides only
    assert!(candidates.iter().all(|c| c["layout"] != "symmetric"), "{candidates:?}");
    assert!(
        2 * types_of("chebyshev") <= types_of("grid"),
        "chebyshev {} against grid {}",
        types_of("chebyshev"),
        types_of("grid")
    );
    let after = report["panel_types_after"].as_u64().unwrap();
    let panels = report["panels"].as_u64().unwrap();
    assert!(after * 100 <= 12 * panels, "{after} types of {panels} panels");
    // an independent recount, the budget, and panels still sound (no slivers, no stretched edges)
    let (positions, faces) = read_obj(&dir.path().join("panels.obj"));
    assert_eq!(recount_types(&positions, &faces, tol) as u64, after);
    let (boundary_types, boundary_panels) = boundary_panel_types(&faces);
    assert!(
        5 * boundary_types <= 3 * boundary_panels,
        "{boundary_types} types among {boundary_panels} boundary panels"
    );
    let surface = saddle_surface();
    let worst = positions.iter().map(|p| surface.closest_point(*p, None).distance).fold(0.0, f64::max);
    assert!(worst <= budget + 1e-6, "a node is {worst} mm from the surface");
    let smallest = min_angles(&positions, &faces).into_iter().fold(180.0, f64::min);
    assert!(smallest >= 15.0, "a panel has a {smallest:.1}° corner");
    let longest = faces.iter().flat_map(|(_, f)| sorted_edges(f.map(|i| positions[i]))).fold(0.0, f64::max);
    assert!(longest <= 2_500.0, "an edge of {longest:.0} mm at a 1,000 mm edge length");
    // the net from the centre, asked for, leaves the boundary's panels each its own type
    let centre = dir.path().join("chebyshev");
    run(
        &fixture("saddle.json"),
        &centre,
        &["--edge-length", "1000", "--max-deviation", "10", "--layout", "chebyshev"],
        None,
    );
    let (positions, faces) = read_obj(&centre.join("panels.obj"));
    recount_types(&positions, &faces, tol);
    let (types, panels) = boundary_panel_types(&faces);
    assert!(10 * types >= 9 * panels, "{types} types among {panels} boundary panels from the centre's net");
}

/// Williams's Great Court roof as the designer's mesh of the fixtures (3,312 triangles, its faces
/// not symmetric, its vertices symmetric): within 20 mm at 2 m, at most a quarter of its panels
/// as types, and with `--max-kink-change 2` at most 35% (issue 19's targets), auto keeping the
/// symmetric layout with the half's side nets, so the panelisation is exactly symmetric; recounted
/// from panels.obj, every node within 20 mm of the mesh (brute force over its triangles), and
/// every kink within 2° of the layout's (the same run stopped before the solve).
#[test]
fn williams_designer_mesh_takes_under_a_quarter_of_its_panels_as_types() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("williams_mesh.obj");
    let common = ["--edge-length", "2000", "--max-deviation", "20", "--tolerance", "1"];
    let report = run(&input, &dir.path().join("free"), &common, None);
    let t = &report["tessellation"];
    assert_eq!((&t["method"], &t["symmetry"]["half"]), (&json!("symmetric"), &json!("sides")), "{t}");
    assert_exactly_symmetric(&input, &dir.path().join("free"), &report, 20.0);
    let share = |r: &Value| r["panel_types_after"].as_f64().unwrap() / r["panels"].as_f64().unwrap();
    assert!(share(&report) <= 0.25, "{} types of {} panels", report["panel_types_after"], report["panels"]);
    let limited = run(&input, &dir.path().join("limited"), &[&common[..], &["--max-kink-change", "2"]].concat(), None);
    assert!(share(&limited) <= 0.35, "{} types of {} panels", limited["panel_types_after"], limited["panels"]);
    // recounted, within the budget of the mesh as given
    let mesh = obj_triangles(&input);
    for (name, r) in [("free", &report), ("limited", &limited)] {
        let (positions, faces) = read_obj(&dir.path().join(name).join("panels.obj"));
        assert_eq!(recount_types(&positions, &faces, 1.0) as u64, r["panel_types_after"].as_u64().unwrap(), "{name}");
        let worst = positions
            .iter()
            .map(|p| mesh.iter().map(|t| point_triangle_distance(*p, *t)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max);
        assert!(worst <= 20.0 + 1e-6, "{name}: a node is {worst} mm from the design mesh");
    }
    // the kink limit on every edge, against the layout the solve started from
    let layout = dir.path().join("layout");
    run(&input, &layout, &[&common[..], &["--types", "1000000"]].concat(), None);
    let (positions, faces) = read_obj(&layout.join("panels.obj"));
    let start = kinks_by_edge(&positions, &faces);
    let (positions, faces) = read_obj(&dir.path().join("limited").join("panels.obj"));
    let kinks = kinks_by_edge(&positions, &faces);
    assert_eq!(kinks.len(), start.len());
    let worst = kinks.iter().map(|(e, d)| (d - start[e]).abs()).fold(0.0, f64::max);
    assert!(worst <= 2.0 + 1e-6, "a kink changed by {worst} degrees");
}
/// The design surface of a fixture as a distance and a unit normal near a point: the NURBS
/// (closest point by tessera's own projection, checked against geomdl elsewhere) or a mesh by brute
/// force over its triangles (no tessera code).
fn design_of(name: &str) -> Box<dyn Fn(DVec3) -> (f64, DVec3)> {
    if name.ends_with(".json") {
        let surface = tessera::io::import::read_nurbs_json_file(&fixture(name), tessera::geometry::LengthUnit::Mm)
            .unwrap()
            .surfaces
            .remove(0)
            .surface;
        Box::new(move |p| {
            let c = surface.closest_point(p, None);
            (c.distance, surface.normal(c.uv))
        })
    } else {
        let triangles = obj_triangles(&fixture(name));
        Box::new(move |p| {
            let (d, t) = triangles
                .iter()
                .map(|t| (point_triangle_distance(p, *t), t))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap();
            (d, (t[1] - t[0]).cross(t[2] - t[0]).normalize())
        })
    }
}

/// Checks a congruence run from its files alone: the OBJ's groups recounted, every node within
/// the budget of the design, no panel folded against it, and never more types than the best
/// layout the run started from. Returns (panels, types).
fn check_run(name: &str, out: &Path, report: &Value, budget: f64, tol: f64) -> (usize, usize) {
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    assert_eq!(faces.len() as u64, report["panels"].as_u64().unwrap(), "{name}");
    let types = recount_types(&positions, &faces, tol);
    let after = report["panel_types_after"].as_u64().unwrap() as usize;
    assert_eq!(types, after, "{name}: the OBJ's groups");
    assert!(report["worst_gap_mm"].as_f64().unwrap() <= tol + 1e-9, "{name}");
    // never worse than the best start: the layout's own types (and every candidate auto built),
    // and the relaxed mesh's
    let c = &report["congruence"];
    let best_start = c["best_start_types"].as_u64().unwrap() as usize;
    let before = report["panel_types_before"].as_u64().unwrap() as usize;
    let relaxed = report["panel_types_relaxed"].as_u64().unwrap() as usize;
    assert_eq!(best_start, before.min(relaxed), "{name}");
    assert!(after <= best_start, "{name}: {best_start} types at the best start, {after} after");
    let design = design_of(name);
    for p in &positions {
        let (d, _) = design(*p);
        assert!(d <= budget + 1e-6, "{name}: a node is {d} mm from the design");
    }
    for (_, f) in &faces {
        let [a, b, c] = f.map(|i| positions[i]);
        let n = (b - a).cross(c - a);
        assert!(n.length() > 0.0, "{name}: a degenerate panel");
        let (_, normal) = design((a + b + c) / 3.0);
        assert!(n.normalize().dot(normal) > 0.5, "{name}: a panel folded or tilted against the design");
    }
    (faces.len(), types)
}

/// Issue 18: on every fixture, and at an edge length that gives over 10,000 panels, the result
/// never has more types than the best layout it started from, meets the budget and folds nothing.
#[test]
fn congruence_never_ends_above_its_best_start_on_every_fixture() {
    let cases: [(&str, &str); 5] = [
        ("saddle.json", "1000"),
        ("dome.json", "1500"),
        ("greatcourt.obj", "2500"),
        ("roof.obj", "1000"),
        ("roof.obj", "550"),
    ];
    let mut largest = 0;
    for (name, edge) in cases {
        let dir = tempfile::tempdir().unwrap();
        let report = run(&fixture(name), dir.path(), &["--edge-length", edge, "--max-deviation", "10"], None);
        let (panels, _) = check_run(name, dir.path(), &report, 10.0, 1.0);
        largest = largest.max(panels);
    }
    assert!(largest >= 10_000, "the largest case has {largest} panels");
}

/// `--time-limit`: the search stops, says so, and what it returns is a checked, valid result.
#[test]
fn a_time_limit_returns_a_valid_recounted_result_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let report = run(&fixture("roof.obj"), dir.path(), &["--edge-length", "600", "--time-limit", "1"], None);
    let c = &report["congruence"];
    assert_eq!(c["time_limit_s"], 1.0);
    assert_eq!(c["time_limit_reached"], true, "{c}");
    check_run("roof.obj", dir.path(), &report, 10.0, 1.0);
}

/// The default run, no method or budget given: the congruence method, every node within 10 mm.
#[test]
fn the_default_run_ships_panels_within_the_default_budget() {
    for name in ["saddle.json", "roof.obj"] {
        let dir = tempfile::tempdir().unwrap();
        let report = run_with(&fixture(name), dir.path(), &[], None);
        assert_eq!(report["method"], "congruence", "{name}");
        assert_eq!(report["max_deviation_mm"], 10.0, "{name}");
        check_run(name, dir.path(), &report, 10.0, 1.0);
    }
}

/// `--method release --max-deviation`: the paper's release, then every node projected back within
/// the budget; the report says what the projection moved and cost.
#[test]
fn a_bounded_release_keeps_every_node_within_its_budget() {
    let dir = tempfile::tempdir().unwrap();
    let release = ["--method", "release", "--release-iterations", "200"];
    let bounded: Vec<&str> = release.iter().chain(&["--max-deviation", "20"]).copied().collect();
    let report = run_with(&fixture("saddle.json"), dir.path(), &bounded, None);
    assert_eq!(report["method"], "release");
    assert_eq!(report["max_deviation_mm"], 20.0);
    let b = &report["release"]["budget"];
    assert!(b["deviation_max_before_mm"].as_f64().unwrap() > 20.0, "{b}");
    assert!(b["projected_nodes"].as_u64().unwrap() > 0, "{b}");
    assert!(b["types_before_projection"].as_u64().unwrap() > 0, "{b}");
    let (positions, faces) = read_obj(&dir.path().join("panels.obj"));
    let design = design_of("saddle.json");
    let worst = positions.iter().map(|p| design(*p).0).fold(0.0, f64::max);
    assert!(worst <= 20.0 + 1e-6, "a node is {worst} mm from the surface");
    assert_eq!(recount_types(&positions, &faces, 1.0) as u64, report["panel_types_after"].as_u64().unwrap());
    // without the flag the release is the paper's, unbounded
    let dir = tempfile::tempdir().unwrap();
    let report = run_with(&fixture("saddle.json"), dir.path(), &release, None);
    assert!(report["release"]["budget"].is_null());
    assert!(report["max_deviation_mm"].is_null());
    assert!(report["deviation_mm"]["max"].as_f64().unwrap() > 20.0);
}

/// Williams's Great Court roof as a designer's mesh of rings and spokes (3,312 triangles): with
/// an even number of spokes along its north and south sides its faces mirror onto its faces
/// across x = 0; with an odd number its vertices are still symmetric but its diagonals alternate
/// the other way in the mirror image (its mirror image is up to about 135 mm off it). Either way
/// the symmetric layout, its nodes kept where their exact twins can both lie within the budget,
/// moved as its half and unfolded, is exactly symmetric about the mirror it reports, every node
/// within 20 mm of the mesh. Within 0.5 mm the odd one's exact twins cannot both keep to the
/// mesh, which the symmetric layout says by name.
#[test]
fn the_williams_roof_gets_an_exactly_symmetric_panelisation_whichever_way_its_diagonals_run() {
    let dir = tempfile::tempdir().unwrap();
    for (name, spokes) in [("even", 30), ("odd", 31)] {
        let input = dir.path().join(format!("williams_{name}.obj"));
        shells::write_obj(&tessera::geometry::shapes::great_court::mesh(38, spokes, 12), &input);
        let out = dir.path().join(name);
        let report =
            run(&input, &out, &["--edge-length", "2500", "--max-deviation", "20", "--layout", "symmetric"], None);
        assert_exactly_symmetric(&input, &out, &report, 20.0);
        // only the faceting that does not mirror has nodes to move
        let eased = report["tessellation"]["symmetry"]["eased_nodes"].as_u64().unwrap();
        assert_eq!(eased > 0, name == "odd", "{name}: {eased} nodes eased");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["panelize", dir.path().join("williams_odd.obj").to_str().unwrap(), "-o"])
        .arg(dir.path().join("odd-tight"))
        .args(["--edge-length", "2500", "--max-deviation", "0.5", "--layout", "symmetric"])
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{message}");
    assert!(message.contains("not symmetric enough for exact twins within the 0.5 mm budget"), "{message}");
}

/// Checks a run laid out with a mirror from its files: the plane it reports is x = 0, every node
/// of panels.obj has its mirror image as a node to 1e-6 mm, every node is within `budget` of the
/// design mesh `input` (brute force over its triangles), and the OBJ's groups recount to the
/// report's types.
fn assert_exactly_symmetric(input: &Path, out: &Path, report: &Value, budget: f64) {
    let used = &report["tessellation"]["symmetry"]["used"];
    let vec = |v: &Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    let (point, normal) = (vec(&used["point"]), vec(&used["normal"]));
    assert!(normal.x.abs() > 0.9999 && point.x.abs() < 1.0, "{used}");
    assert!(report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6, "{}", report["symmetry_error_mm"]);
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    for p in &positions {
        let image = *p - 2.0 * (*p - point).dot(normal) * normal;
        let nearest = positions.iter().map(|q| q.distance(image)).fold(f64::INFINITY, f64::min);
        assert!(nearest <= 1e-6, "the mirror image of {p} is {nearest} mm from the nearest node");
    }
    let surface = obj_triangles(input);
    let worst = positions
        .iter()
        .map(|p| surface.iter().map(|t| point_triangle_distance(*p, *t)).fold(f64::INFINITY, f64::min))
        .fold(0.0, f64::max);
    assert!(worst <= budget + 1e-6, "a node is {worst} mm from the design mesh");
    assert_eq!(recount_types(&positions, &faces, 1.0) as u64, report["panel_types_after"].as_u64().unwrap());
}

/// Each interior edge's kink (the angle between its two panels' normals), degrees, by its nodes.
fn kinks_by_edge(positions: &[DVec3], faces: &[(String, [usize; 3])]) -> HashMap<(usize, usize), f64> {
    let mut sides: HashMap<(usize, usize), Vec<DVec3>> = HashMap::new();
    for (_, f) in faces {
        let [a, b, c] = f.map(|i| positions[i]);
        let n = (b - a).cross(c - a).normalize();
        for k in 0..3 {
            let (p, q) = (f[k], f[(k + 1) % 3]);
            sides.entry((p.min(q), p.max(q))).or_default().push(n);
        }
    }
    sides
        .into_iter()
        .filter(|(_, n)| n.len() == 2)
        .map(|(e, n)| (e, n[0].dot(n[1]).clamp(-1.0, 1.0).acos().to_degrees()))
        .collect()
}

/// Williams's roof with its faces symmetric (`great_court::mesh(38, 30, 12)`) as an OBJ in `dir`.
fn williams_even(dir: &Path) -> PathBuf {
    let input = dir.join("williams_even.obj");
    shells::write_obj(&tessera::geometry::shapes::great_court::mesh(38, 30, 12), &input);
    input
}

/// A run of `input` laid out symmetric at 2.5 m within 20 mm, with `extra` options, into `out`:
/// its report and the kinks of its panels.obj.
fn symmetric_kinks(input: &Path, out: &Path, extra: &[&str]) -> (Value, HashMap<(usize, usize), f64>) {
    let common = ["--edge-length", "2500", "--max-deviation", "20", "--layout", "symmetric"];
    let report = run(input, out, &[&common[..], extra].concat(), None);
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    (report, kinks_by_edge(&positions, &faces))
}

/// The kink limits hold on every edge of panels.obj, recomputed here against the layout the solve
/// started from (the same run stopped before any solve by `--types` at the panel count): on
/// Williams's roof with its faces symmetric, laid out symmetric, so the edges across the mirror
/// line (which the half's solve sees only through its mirror image) are among them.
#[test]
fn the_kink_limits_hold_on_every_edge_recounted_from_panels_obj() {
    let dir = tempfile::tempdir().unwrap();
    let input = williams_even(dir.path());
    let read = |name: &str, extra: &[&str]| symmetric_kinks(&input, &dir.path().join(name), extra);
    let (_, layout) = read("layout", &["--types", "1000000"]);
    let (free_report, free) = read("free", &[]);
    let (report, limited) = read("limited", &["--max-kink-change", "0.2", "--max-kink", "4"]);
    assert_eq!(layout.len(), limited.len());
    let change = |k: &HashMap<(usize, usize), f64>| k.iter().map(|(e, d)| (d - layout[e]).abs()).fold(0.0, f64::max);
    // the limit binds: without it the solve turns some edge by more
    assert!(change(&free) > 0.2, "the free run's largest kink change is {}", change(&free));
    assert!(change(&limited) <= 0.2 + 1e-6, "a kink changed by {} degrees", change(&limited));
    for (e, d) in &limited {
        assert!(*d <= layout[e].max(4.0) + 1e-6, "edge {e:?}: kink {d} from {} at the start", layout[e]);
    }
    let k = &report["kink_deg"];
    assert_eq!(k["max_change_limit_deg"].as_f64(), Some(0.2), "{k}");
    assert_eq!(k["max_limit_deg"].as_f64(), Some(4.0), "{k}");
    assert!((k["worst_change"]["deg"].as_f64().unwrap() - change(&limited)).abs() < 1e-3, "{k}");
    // still exactly symmetric, and it repeats less than without the limit (it costs something)
    assert!(report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6);
    let types = |r: &Value| r["panel_types_after"].as_u64().unwrap();
    assert!(types(&report) >= types(&free_report), "{} against {}", types(&report), types(&free_report));
    // the release holds no kink limit: refused by name
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["panelize", input.to_str().unwrap(), "-o"])
        .arg(dir.path().join("release"))
        .args(["--method", "release", "--max-kink", "4"])
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{message}");
    assert!(message.contains("--max-kink applies to --method congruence"), "{message}");
}

/// The fairness term (`--fairness`, issue 19) holds the panels to the layout's bends: recounted
/// from panels.obj against the layout the solve started from (as above), the mean and the largest
/// kink change both fall, every node stays within the budget, and the weight is in the report.
/// A weight the release would ignore, or one that is no weight, is refused.
#[test]
fn the_fairness_term_keeps_the_panels_from_wrinkling() {
    let dir = tempfile::tempdir().unwrap();
    let input = williams_even(dir.path());
    let read = |name: &str, extra: &[&str]| symmetric_kinks(&input, &dir.path().join(name), extra);
    let (_, layout) = read("layout", &["--types", "1000000"]);
    let (free_report, free) = read("free", &[]);
    let (fair_report, fair) = read("fair", &["--fairness", "1"]);
    let changes = |k: &HashMap<(usize, usize), f64>| -> (f64, f64) {
        let d: Vec<f64> = k.iter().map(|(e, d)| (d - layout[e]).abs()).collect();
        (d.iter().sum::<f64>() / d.len() as f64, d.iter().copied().fold(0.0, f64::max))
    };
    let ((free_mean, free_max), (fair_mean, fair_max)) = (changes(&free), changes(&fair));
    assert!(fair_mean < 0.5 * free_mean, "mean kink change {fair_mean} with the term, {free_mean} without");
    assert!(fair_max < free_max, "largest kink change {fair_max} with the term, {free_max} without");
    assert!(fair_report["deviation_mm"]["max"].as_f64().unwrap() <= 20.0, "{}", fair_report["deviation_mm"]);
    assert_eq!(fair_report["options"]["congruence"]["fairness"].as_f64(), Some(1.0));
    assert_eq!(free_report["options"]["congruence"]["fairness"].as_f64(), Some(0.0));
    // it still repeats: fewer types than the layout
    let types = |r: &Value| r["panel_types_after"].as_u64().unwrap();
    assert!(types(&fair_report) < fair_report["panel_types_before"].as_u64().unwrap());
    for (args, expected) in [
        (&["--method", "release", "--fairness", "1"][..], "--fairness applies to --method congruence"),
        (&["--fairness", "-1"][..], "--fairness must be a weight >= 0, got -1"),
        (&["--fairness", "NaN"][..], "--fairness must be a weight >= 0, got NaN"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
            .args(["panelize", input.to_str().unwrap(), "-o"])
            .arg(dir.path().join("refused"))
            .args(args)
            .output()
            .unwrap();
        let message = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{message}");
        assert!(message.contains(expected), "{message}");
    }
}

/// A spherical cap of 30 m radius and 40° as a designer's mesh: a pole and `rings` rings of
/// `spokes` vertices, the quads' diagonals alternating (its vertices symmetric across a plane
/// through every spoke and between every two; its faces across those at right angles when
/// `spokes` is a multiple of four).
fn cap_obj(rings: usize, spokes: usize, path: &Path) {
    lobed_cap_obj(rings, spokes, 0, path);
}

/// As [`cap_obj`], its radius waving by 800 mm · (t / cap)² · cos(lobes · a) round the axis
/// (none for 0 lobes): a design with a rotational symmetry of order `lobes` (spokes a multiple
/// of it) and as many mirror planes.
fn lobed_cap_obj(rings: usize, spokes: usize, lobes: u32, path: &Path) {
    let (r, cap) = (30_000.0_f64, 40f64.to_radians());
    let mut text = format!("v 0 0 {r}\n");
    for j in 1..=rings {
        let t = cap * j as f64 / rings as f64;
        for i in 0..spokes {
            let a = std::f64::consts::TAU * i as f64 / spokes as f64;
            let r = if lobes == 0 { r } else { r + 800.0 * (t / cap).powi(2) * (f64::from(lobes) * a).cos() };
            text += &format!("v {} {} {}\n", r * t.sin() * a.cos(), r * t.sin() * a.sin(), r * t.cos());
        }
    }
    let id = |j: usize, i: usize| 2 + (j - 1) * spokes + i % spokes;
    for i in 0..spokes {
        text += &format!("f 1 {} {}\n", id(1, i), id(1, i + 1));
        for j in 1..rings {
            let [a, b, c, d] = [id(j, i), id(j + 1, i), id(j + 1, i + 1), id(j, i + 1)];
            text += &if (i + j) % 2 == 1 {
                format!("f {a} {b} {c}\nf {a} {c} {d}\n")
            } else {
                format!("f {a} {b} {d}\nf {b} {c} {d}\n")
            };
        }
    }
    std::fs::write(path, text).unwrap();
}

/// Issue 19: a design symmetric across two planes at right angles (a spherical cap with 24
/// spokes, as a designer's mesh) laid out by `--layout quarter`: one quarter triangulated with
/// both mirror lines as constraints, mirrored across both, moved as the quarter and unfolded.
/// Recounted from panels.obj: every node's image across either plane is a node (to 1e-6 mm), the
/// layout is whole (one disc), every panel has three congruent twins (types at most a quarter of
/// the panels), every node within the budget, the groups recounted; auto lists the quarter among
/// its candidates; a design with one mirror is refused by name.
#[test]
fn the_quarter_layout_is_exactly_symmetric_across_two_mirrors() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cap.obj");
    cap_obj(12, 24, &input);
    let out = dir.path().join("quarter");
    let budget = 10.0;
    let report = run(&input, &out, &["--layout", "quarter", "--edge-length", "1500", "--max-deviation", "10"], None);
    let t = &report["tessellation"];
    assert_eq!(t["method"], "quarter", "{t}");
    let vec = |v: &Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    let planes: Vec<(DVec3, DVec3)> = ["used", "second"]
        .iter()
        .map(|k| (vec(&t["symmetry"][k]["point"]), vec(&t["symmetry"][k]["normal"])))
        .collect();
    assert!(planes[0].1.dot(planes[1].1).abs() < 1e-3, "{}", t["symmetry"]);
    assert!(report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6, "{}", report["symmetry_error_mm"]);
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    for (point, normal) in &planes {
        for p in &positions {
            let image = *p - 2.0 * (*p - *point).dot(*normal) * *normal;
            let nearest = positions.iter().map(|q| q.distance(image)).fold(f64::INFINITY, f64::min);
            assert!(nearest <= 1e-6, "the image of {p} is {nearest} mm from the nearest node");
        }
    }
    // one disc: every edge in one or two panels, V - E + F = 1
    assert_eq!(euler_of_panels(&faces), 1);
    let types = recount_types(&positions, &faces, 1.0);
    assert_eq!(types as u64, report["panel_types_after"].as_u64().unwrap());
    assert!(4 * types <= faces.len(), "{types} types of {} panels", faces.len());
    let worst = farthest_from_mesh(&positions, &input);
    assert!(worst <= budget + 1e-6, "a node is {worst} mm from the design mesh");
    // auto tries the quarter too
    let report = run(&input, &dir.path().join("auto"), &["--edge-length", "1500", "--max-deviation", "10"], None);
    let candidates = report["tessellation"]["candidates"].as_array().unwrap();
    let quarter = candidates.iter().find(|c| c["layout"] == "quarter").expect("auto lists the quarter layout");
    assert!(quarter["refused"].is_null(), "{quarter}");
    // one mirror only: refused by name
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["panelize", fixture("dome.json").to_str().unwrap(), "-o"])
        .arg(dir.path().join("dome"))
        .args(["--layout", "quarter", "--edge-length", "1500"])
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{message}");
    assert!(message.contains("one mirror plane") && message.contains("not two at right angles"), "{message}");
}

/// Issue 19: a design with a rotational symmetry of order 6 (a spherical cap waving in six lobes
/// round its axis, as a designer's mesh of 36 spokes) laid out by `--layout wedge`: one sector of
/// 60° triangulated, its second side the image of its first, turned six times, moved as the wedge
/// and turned again. Recounted from panels.obj: every node's image under the rotation is a node
/// (to 1e-6 mm), the layout is whole (one disc), every panel has five congruent twins (types at
/// most a sixth of the panels), every node within the budget; the kink limits hold on every edge,
/// those across the wedges' sides among them; auto lists the wedge; a design without a rotation
/// is refused by name.
#[test]
fn the_wedge_layout_is_exactly_symmetric_under_its_rotation() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("lobed.obj");
    lobed_cap_obj(12, 36, 6, &input);
    let common = ["--layout", "wedge", "--edge-length", "1500", "--max-deviation", "10"];
    let out = dir.path().join("wedge");
    let report = run(&input, &out, &common, None);
    let t = &report["tessellation"];
    assert_eq!(t["method"], "wedge", "{t}");
    let used = &t["symmetry"]["used"];
    assert_eq!(used["kind"], "rotation", "{used}");
    assert_eq!(used["order"], 6, "{used}");
    let vec = |v: &Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    let (point, axis) = (vec(&used["point"]), vec(&used["axis"]));
    assert!(report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6, "{}", report["symmetry_error_mm"]);
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    let turn = glam::DQuat::from_axis_angle(axis, std::f64::consts::TAU / 6.0);
    for p in &positions {
        let image = point + turn * (*p - point);
        let nearest = positions.iter().map(|q| q.distance(image)).fold(f64::INFINITY, f64::min);
        assert!(nearest <= 1e-6, "the image of {p} is {nearest} mm from the nearest node");
    }
    // one disc: every edge in one or two panels, V - E + F = 1
    assert_eq!(euler_of_panels(&faces), 1);
    let types = recount_types(&positions, &faces, 1.0);
    assert_eq!(types as u64, report["panel_types_after"].as_u64().unwrap());
    assert!(6 * types <= faces.len(), "{types} types of {} panels", faces.len());
    let worst = farthest_from_mesh(&positions, &input);
    assert!(worst <= 10.0 + 1e-6, "a node is {worst} mm from the design mesh");
    // the kink limits on every edge of the whole, against the layout the solve started from
    let kinks = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let report = run(&input, &out, &[&common[..], extra].concat(), None);
        let (positions, faces) = read_obj(&out.join("panels.obj"));
        (report, kinks_by_edge(&positions, &faces))
    };
    let (_, layout) = kinks("layout", &["--types", "1000000"]);
    let (_, free) = kinks("free", &[]);
    let (limited_report, limited) = kinks("limited", &["--max-kink-change", "0.03", "--max-kink", "4"]);
    assert_eq!(layout.len(), limited.len());
    let change = |k: &HashMap<(usize, usize), f64>| k.iter().map(|(e, d)| (d - layout[e]).abs()).fold(0.0, f64::max);
    // the limit binds: without it the solve turns some edge by more
    assert!(change(&free) > 0.03, "the free run's largest kink change is {}", change(&free));
    assert!(change(&limited) <= 0.03 + 1e-6, "a kink changed by {} degrees", change(&limited));
    for (e, d) in &limited {
        assert!(*d <= layout[e].max(4.0) + 1e-6, "edge {e:?}: kink {d} from {} at the start", layout[e]);
    }
    assert!(limited_report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6);
    // auto tries the wedge too
    let report = run(&input, &dir.path().join("auto"), &["--edge-length", "1500", "--max-deviation", "10"], None);
    let candidates = report["tessellation"]["candidates"].as_array().unwrap();
    let wedge = candidates.iter().find(|c| c["layout"] == "wedge").expect("auto lists the wedge layout");
    assert!(wedge["refused"].is_null(), "{wedge}");
    // no rotation: refused by name
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["panelize", fixture("dome.json").to_str().unwrap(), "-o"])
        .arg(dir.path().join("dome"))
        .args(["--layout", "wedge", "--edge-length", "1500"])
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{message}");
    assert!(message.contains("--layout wedge: the design has no rotational symmetry"), "{message}");
}

/// The wedge layout's glued edges (what the kink limits see across the wedge's first side, where
/// the whole joins the wedge to the last copy's panels): one per edge of the first side, each
/// giving the kink the unfolded whole has across that edge, also once the wedge's nodes have
/// moved off their places.
#[test]
fn the_wedge_sees_the_kink_across_its_side_that_the_whole_has() {
    use tessera::pipeline::{load_design, tessellate, MeshFold, PanelizeOptions};
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("lobed.obj");
    lobed_cap_obj(8, 24, 6, &input);
    let design =
        load_design(&input, tessera::geometry::units::LengthUnit::Mm, 0, tessera::geometry::cut::CutMode::None)
            .unwrap();
    let options = PanelizeOptions {
        grid: tessera::tessellation::GridOptions {
            density: tessera::tessellation::Density::EdgeLength { mm: 2_000.0 },
            ..Default::default()
        },
        layout: Some(tessera::pipeline::Layout::Wedge),
        ..Default::default()
    };
    let t = tessellate(&design, &options).unwrap();
    let Some(fold @ MeshFold::Wedge(w)) = &t.fold else { panic!("no wedge: {:?}", t.report.method) };
    let mut part = fold.part(&t.mesh);
    // the free nodes moved (deterministically) by up to 50 mm
    for (v, p) in part.positions.iter_mut().enumerate() {
        if !w.on_line[v] {
            let s = (v as f64 * 0.618_034).fract() - 0.5;
            *p += DVec3::new(100.0 * s, -60.0 * s, 80.0 * s);
        }
    }
    let topo = part.topology();
    let glued = fold.glued(&part, &topo);
    let first_side = topo.edges.iter().filter(|e| e.iter().all(|v| w.sides[*v as usize] & 1 != 0)).count();
    assert!(first_side >= 3, "{first_side} edges on the first side");
    assert_eq!(glued.len(), first_side, "one glued edge per edge of the first side");
    let whole = fold.unfold(&part);
    let whole_topo = whole.topology();
    let normal = |m: &tessera::geometry::Mesh, f: u32| m.face_normal(f as usize);
    for g in &glued {
        let seen = normal(&part, g.face).dot(g.turn * normal(&part, g.across)).clamp(-1.0, 1.0).acos();
        // the whole's edge: the wedge's face's edge on the first side, interior in the whole
        let f = part.faces[g.face as usize];
        let e = whole_topo.face_edges[g.face as usize]
            .iter()
            .find(|e| {
                whole_topo.edges[**e as usize]
                    .iter()
                    .all(|v| (*v as usize) < part.vertex_count() && w.sides[*v as usize] & 1 != 0)
            })
            .copied()
            .unwrap_or_else(|| panic!("face {f:?} has no edge on the first side"));
        let [a, b] = whole_topo.edge_faces[e as usize];
        assert!(b != tessera::geometry::NO_FACE, "the first side's edge is interior in the whole");
        let actual = normal(&whole, a).dot(normal(&whole, b)).clamp(-1.0, 1.0).acos();
        assert!((seen - actual).abs() < 1e-9, "kink {seen} seen from the wedge, {actual} in the whole");
    }
}

/// A wedge of order 2 (a half-plane turned half a turn): a hyperbolic paraboloid (a bilinear-like
/// NURBS z = xy, as a degree-2 patch) turns half a turn about each of three axes; the two in its
/// plane turn it over (their (u, v) maps are reflections), so the wedge is laid out about the
/// vertical one. Recounted from panels.obj: every node's image under the half turn is a node,
/// one disc, types at most half the panels.
#[test]
fn a_half_turn_wedge_lays_out_a_hyperbolic_paraboloid_about_its_vertical_axis() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("hypar.json");
    let (l, h) = (10_000.0, 3_000.0);
    let net = serde_json::json!([
        [[-l, -l, h], [-l, 0.0, 0.0], [-l, l, -h]],
        [[0.0, -l, 0.0], [0.0, 0.0, 0.0], [0.0, l, 0.0]],
        [[l, -l, -h], [l, 0.0, 0.0], [l, l, h]]
    ]);
    let doc = serde_json::json!({"name": "hypar", "units": "mm", "degree_u": 2, "degree_v": 2,
        "knots_u": [0, 0, 0, 1, 1, 1], "knots_v": [0, 0, 0, 1, 1, 1], "control_points": net});
    std::fs::write(&input, doc.to_string()).unwrap();
    let out = dir.path().join("wedge");
    let report = run(&input, &out, &["--layout", "wedge", "--edge-length", "1200", "--max-deviation", "10"], None);
    let s = &report["tessellation"]["symmetry"];
    assert_eq!(s["found"]["rotations"].as_array().unwrap().len(), 3, "{s}");
    assert_eq!(s["used"]["order"], 2, "{s}");
    let vec = |v: &Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    let (point, axis) = (vec(&s["used"]["point"]), vec(&s["used"]["axis"]));
    assert!(axis.z.abs() > 0.999, "the wedge turns about {axis}");
    assert!(report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6, "{}", report["symmetry_error_mm"]);
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    let turn = glam::DQuat::from_axis_angle(axis, std::f64::consts::PI);
    for p in &positions {
        let image = point + turn * (*p - point);
        let nearest = positions.iter().map(|q| q.distance(image)).fold(f64::INFINITY, f64::min);
        assert!(nearest <= 1e-6, "the image of {p} is {nearest} mm from the nearest node");
    }
    assert_eq!(euler_of_panels(&faces), 1, "one disc");
    let types = recount_types(&positions, &faces, 1.0);
    assert!(2 * types <= faces.len(), "{types} types of {} panels", faces.len());
}

/// Issue 19: the kaleidoscope layout on the cap waving in six lobes (six mirror planes through
/// its axis, 30° apart, and the 6-fold rotation they compose to): one sector of 30° between two
/// of the planes triangulated, mirrored into a wedge and turned six times. Recounted from
/// panels.obj: every node's image across both planes and under the rotation is a node (to
/// 1e-6 mm), one disc, types at most a twelfth of the panels, every node within the budget;
/// auto lists it; a design with one mirror is refused by name.
#[test]
fn the_kaleidoscope_layout_is_exactly_symmetric_across_its_mirrors_and_rotation() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("lobed.obj");
    lobed_cap_obj(12, 36, 6, &input);
    let common = ["--edge-length", "1500", "--max-deviation", "10"];
    let out = dir.path().join("kaleidoscope");
    let report = run(&input, &out, &[&["--layout", "kaleidoscope"][..], &common].concat(), None);
    let t = &report["tessellation"];
    assert_eq!(t["method"], "kaleidoscope", "{t}");
    assert!(report["symmetry_error_mm"]["final"].as_f64().unwrap() < 1e-6, "{}", report["symmetry_error_mm"]);
    let vec = |v: &Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    let (positions, faces) = read_obj(&out.join("panels.obj"));
    let nearest = |image: DVec3| positions.iter().map(|q| q.distance(image)).fold(f64::INFINITY, f64::min);
    let planes: Vec<(DVec3, DVec3)> = ["used", "second"]
        .iter()
        .map(|k| (vec(&t["symmetry"][k]["point"]), vec(&t["symmetry"][k]["normal"])))
        .collect();
    let angle = planes[0].1.dot(planes[1].1).abs().acos().to_degrees();
    assert!((angle - 30.0).abs() < 0.1, "the planes are {angle}° apart");
    let axis = planes[0].1.cross(planes[1].1).normalize();
    let turn = glam::DQuat::from_axis_angle(axis, std::f64::consts::TAU / 6.0);
    for p in &positions {
        for (point, normal) in &planes {
            let image = *p - 2.0 * (*p - *point).dot(*normal) * *normal;
            assert!(nearest(image) <= 1e-6, "the mirror image of {p} is {} mm from the nearest node", nearest(image));
        }
        let image = planes[0].0 + turn * (*p - planes[0].0);
        assert!(nearest(image) <= 1e-6, "the turned image of {p} is {} mm from the nearest node", nearest(image));
    }
    assert_eq!(euler_of_panels(&faces), 1, "one disc");
    let types = recount_types(&positions, &faces, 1.0);
    assert_eq!(types as u64, report["panel_types_after"].as_u64().unwrap());
    assert!(12 * types <= faces.len(), "{types} types of {} panels", faces.len());
    let worst = farthest_from_mesh(&positions, &input);
    assert!(worst <= 10.0 + 1e-6, "a node is {worst} mm from the design mesh");
    let report = run(&input, &dir.path().join("auto"), &common, None);
    let candidates = report["tessellation"]["candidates"].as_array().unwrap();
    let k = candidates.iter().find(|c| c["layout"] == "kaleidoscope").expect("auto lists the kaleidoscope");
    assert!(k["refused"].is_null(), "{k}");
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["panelize", fixture("dome.json").to_str().unwrap(), "-o"])
        .arg(dir.path().join("dome"))
        .args(["--layout", "kaleidoscope", "--edge-length", "1500"])
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{message}");
    assert!(message.contains("--layout kaleidoscope: the design has 1 mirror plane(s)"), "{message}");
}

/// The Euler characteristic V − E + F of the panels of panels.obj, every edge asserted to lie in
/// one or two of them.
fn euler_of_panels(faces: &[(String, [usize; 3])]) -> i64 {
    let mut sides: HashMap<(usize, usize), usize> = HashMap::new();
    for (_, f) in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *sides.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    assert!(sides.values().all(|c| *c <= 2), "an edge in more than two panels");
    let used: std::collections::HashSet<usize> = faces.iter().flat_map(|(_, f)| *f).collect();
    used.len() as i64 - sides.len() as i64 + faces.len() as i64
}

/// The largest distance of `positions` from the triangles of the OBJ mesh at `input`, mm.
fn farthest_from_mesh(positions: &[DVec3], input: &Path) -> f64 {
    let surface = obj_triangles(input);
    positions
        .iter()
        .map(|p| surface.iter().map(|t| point_triangle_distance(*p, *t)).fold(f64::INFINITY, f64::min))
        .fold(0.0, f64::max)
}

/// A rotation's axis is the line the mirror planes found through it share (they are refined;
/// the samples' centroid is only nearly on the axis where the samples are few and unevenly
/// weighted): a heptagonal pyramid of seven facets (too few vertices to sample it at them, so it
/// is sampled over its (u, v) domain) has its 7-fold rotation within 0.5 mm about a vertical
/// axis through its apex's neighbourhood (1.28 mm about the centroid of its samples).
#[test]
fn a_rotation_turns_about_the_line_its_mirror_planes_share() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("pyramid.obj");
    let mut text = String::from("v 0 0 500\n");
    for k in 0..7 {
        let a = std::f64::consts::TAU * f64::from(k) / 7.0;
        text += &format!("v {} {} 0\n", 2_000.0 * a.cos(), 2_000.0 * a.sin());
    }
    for k in 0..7 {
        text += &format!("f 1 {} {}\n", k + 2, (k + 1) % 7 + 2);
    }
    std::fs::write(&input, text).unwrap();
    let report = run(&input, &dir.path().join("out"), &["--edge-length", "700", "--layout", "wedge"], None);
    let used = &report["tessellation"]["symmetry"]["used"];
    assert_eq!(used["order"], 7, "{used}");
    assert!(used["max_error_mm"].as_f64().unwrap() < 0.5, "{used}");
    let vec = |v: &Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    let (point, axis) = (vec(&used["point"]), vec(&used["axis"]));
    assert!(axis.z.abs() > 1.0 - 1e-6, "{axis}");
    assert!(DVec3::new(point.x, point.y, 0.0).length() < 1.0, "the axis passes {point}");
}
