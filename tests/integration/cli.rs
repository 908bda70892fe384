//! The real `tessera` binary, run in temporary folders.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

use crate::corpus;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

fn tessera(args: &[&str], threads: Option<usize>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tessera"));
    c.args(args);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t.to_string());
    }
    c.output().expect("tessera runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn panelize(input: &Path, out: &Path, extra: &[&str], threads: Option<usize>) -> Value {
    let mut args = vec!["panelize", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = tessera(&args, threads);
    assert!(o.status.success(), "panelize failed: {}", stderr(&o));
    read_json(&out.join("report.json"))
}

#[test]
fn panelize_saddle_writes_the_report_and_obj() {
    let dir = tempfile::tempdir().unwrap();
    let r = panelize(&fixture("saddle.json"), dir.path(), &["--method", "release"], None);
    for key in [
        "input",
        "units",
        "tolerance_mm",
        "variations",
        "panels",
        "panel_types_before",
        "panel_types_after",
        "deviation_mm",
        "displacement_mm",
        "kink_deg",
        "edge_lengths_mm",
        "timings_s",
    ] {
        assert!(r.get(key).is_some(), "report.json lacks {key}");
    }
    for stage in ["initial", "relaxed", "released"] {
        for k in ["min", "max", "mean", "std", "distinct"] {
            assert!(r["edge_lengths_mm"][stage][k].is_number(), "edge_lengths_mm.{stage}.{k}");
        }
    }
    for part in ["before", "after", "change"] {
        assert!(r["kink_deg"][part]["mean"].is_number() && r["kink_deg"][part]["max"].is_number());
    }
    for t in ["tessellate", "relax", "release", "bin", "export"] {
        assert!(r["timings_s"][t].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(r["units"], "mm");
    assert_eq!(r["variations"], 8);
    let panels = r["panels"].as_u64().unwrap();
    assert!((1_300..=1_800).contains(&panels), "{panels} panels");
    let before = r["panel_types_before"].as_u64().unwrap();
    let after = r["panel_types_after"].as_u64().unwrap();
    assert!(after < before, "{after} types after, {before} before");
    assert_eq!(r["release"]["folded_panels"], 0);
    // relaxation narrowed the edge lengths
    let e = &r["edge_lengths_mm"];
    let range = |s: &str| e[s]["max"].as_f64().unwrap() - e[s]["min"].as_f64().unwrap();
    assert!(range("relaxed") < range("initial"));
    assert!(e["relaxed"]["std"].as_f64().unwrap() < e["initial"]["std"].as_f64().unwrap());
    // OBJ: one group and material per type, every panel once
    let obj = std::fs::read_to_string(dir.path().join("panels.obj")).unwrap();
    let groups = obj.lines().filter(|l| l.starts_with("g ")).count() as u64;
    let usemtl = obj.lines().filter(|l| l.starts_with("usemtl ")).count() as u64;
    let faces = obj.lines().filter(|l| l.starts_with("f ")).count() as u64;
    assert_eq!((groups, usemtl, faces), (after, after, panels));
    let mtl = std::fs::read_to_string(dir.path().join("panels.mtl")).unwrap();
    assert_eq!(mtl.lines().filter(|l| l.starts_with("newmtl T")).count() as u64, after);
    // nothing half-written left behind
    for entry in std::fs::read_dir(dir.path()).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "temporary file {name} left behind");
    }
}

/// Issue 20, item 6: the paper's N equal ranges can leave some empty (no edge, no ideal length);
/// the summary then says how many ideal lengths there are instead of claiming N.
#[test]
fn the_release_summary_counts_the_ideal_lengths_it_made() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = tessera(
        &["panelize", fixture("saddle.json").to_str().unwrap(), "-o", out.to_str().unwrap(), "--method", "release"],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&out.join("report.json"));
    let held = r["release"]["ideal_lengths_mm"].as_array().unwrap().len();
    assert_eq!(r["release"]["variations"], 8);
    // the saddle's relaxed grid leaves two of the eight ranges empty
    assert!(held < 8, "{held} ideal lengths");
    let line = format!("N = 8 ranges, {held} holding edges (so {held} ideal lengths):");
    assert!(stderr(&o).contains(&line), "{}", stderr(&o));
}

/// Issue 20, item 5: a mesh in metres read as mm (36 × 24 mm) with the default 1000 mm edges made
/// a few panels and exit 0; it is refused with the design's size and the `--units` hint, `info`
/// and the run's summary show the extent, and `--units m` panelises it.
#[test]
fn a_design_smaller_than_two_panels_is_refused_with_the_units_hint() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("metres.obj");
    let mut text = String::new();
    for j in 0..=8 {
        for i in 0..=12 {
            let (x, y) = (3.0 * i as f64, 3.0 * j as f64);
            text += &format!("v {x} {y} {}\n", 0.002 * (x - 18.0) * (y - 12.0));
        }
    }
    for j in 0..8 {
        for i in 0..12 {
            let v = |i: usize, j: usize| j * 13 + i + 1;
            text += &format!(
                "f {} {} {}\nf {} {} {}\n",
                v(i, j),
                v(i + 1, j),
                v(i + 1, j + 1),
                v(i, j),
                v(i + 1, j + 1),
                v(i, j + 1)
            );
        }
    }
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("the design is 36.0 × 24.0 × ") && e.contains("Give --units"), "{e}");
    let info = tessera(&["info", file.to_str().unwrap()], None);
    assert!(String::from_utf8_lossy(&info.stdout).contains("extent 36.0 × 24.0 × "), "{:?}", info);
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--units", "m"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("design         36.00 × 24.00 × "), "{}", stderr(&o));
    let r = read_json(&out.join("report.json"));
    assert!((r["design_extent_mm"][0].as_f64().unwrap() - 36_000.0).abs() < 1e-6, "{}", r["design_extent_mm"]);
}

/// Issue 20, item 8: with stderr not a terminal (a log, a batch job) each stage says when it
/// starts and ends, for a run and for every input of a batch.
#[test]
fn progress_goes_to_a_log_as_lines() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = tessera(&["panelize", fixture("saddle.json").to_str().unwrap(), "-o", out.to_str().unwrap()], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    for stage in ["tessellate", "congruence", "bin"] {
        assert!(
            e.contains(&format!("\n{stage}: started")) || e.starts_with(&format!("{stage}: started")),
            "{stage}: {e}"
        );
        assert!(e.contains(&format!("\n{stage}: done in ")), "{stage}: {e}");
    }
    let inputs = dir.path().join("in");
    std::fs::create_dir(&inputs).unwrap();
    std::fs::copy(fixture("saddle.json"), inputs.join("a.json")).unwrap();
    let o = tessera(&["batch", inputs.to_str().unwrap(), "-o", dir.path().join("b").to_str().unwrap()], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("a_json: congruence: done in "), "{}", stderr(&o));
}

/// The issue's acceptance criterion: fewer types after than before at 1 mm for N = 6, 8, 10, 12.
#[test]
fn sweep_reduces_types_for_every_variation_count() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("saddle.json");
    let o = tessera(
        &[
            "sweep",
            input.to_str().unwrap(),
            "-o",
            dir.path().to_str().unwrap(),
            "--method",
            "release",
            "--variations",
            "6,8,10,12",
            "--tolerances",
            "0.5,1",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header
        .starts_with("variations,tolerance_mm,panel_types,deviation_mean_mm,deviation_max_mm,kink_change_mean_deg"));
    // the stress columns stay empty without --structure
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').take(9).map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 8);
    for r in &rows {
        let (n, tol, after, before) = (r[0], r[1], r[2], r[6]);
        if tol == 1.0 {
            assert!(after < before, "N = {n}: {after} types after, {before} before");
        }
        assert!(r[4] >= r[3], "max deviation below the mean");
    }
}

#[test]
fn same_input_same_report_with_one_thread_and_two() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let strip = |mut v: Value| {
        v.as_object_mut().unwrap().remove("timings_s");
        v
    };
    let ra = strip(panelize(&fixture("saddle.json"), a.path(), &["--method", "release", "--variations", "6"], Some(1)));
    let rb = strip(panelize(&fixture("saddle.json"), b.path(), &["--method", "release", "--variations", "6"], Some(2)));
    assert_eq!(ra, rb);
    let oa = std::fs::read(a.path().join("panels.obj")).unwrap();
    let ob = std::fs::read(b.path().join("panels.obj")).unwrap();
    assert!(oa == ob, "panels.obj differs between 1 and 2 threads");
}

#[test]
fn dome_fixture_runs_and_nothing_folds() {
    let dir = tempfile::tempdir().unwrap();
    let r = panelize(
        &fixture("dome.json"),
        dir.path(),
        &["--method", "release", "--edge-length", "1500", "--surface-weight", "0.5"],
        None,
    );
    assert_eq!(r["release"]["folded_panels"], 0);
    assert!(r["deviation_mm"]["max"].as_f64().unwrap() < 50.0);
    assert!(r["panel_types_after"].as_u64().unwrap() <= r["panels"].as_u64().unwrap());
}

#[test]
fn info_describes_the_input() {
    let o = tessera(&["info", fixture("saddle.json").to_str().unwrap()], None);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("tessera NURBS JSON") && text.contains("degree 3 x 3") && text.contains("rational"),
        "{text}"
    );
}

/// `info` on third-party files: geomdl's multi-patch JSON and a Rhino mesh.
#[test]
fn corpus_info_describes_multi_patch_json_and_a_rhino_mesh() {
    let o =
        tessera(&["info", "--json", corpus::file("geomdl-cli/examples/surface_multi.json").to_str().unwrap()], None);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["surfaces"].as_array().unwrap().len(), 3);
    assert_eq!(v["units_declared"], false);
    let o =
        tessera(&["info", "--json", corpus::file("compas_tna/data/tutorial/rhinomesh.obj").to_str().unwrap()], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "Wavefront OBJ");
    assert!(v["triangles"].as_u64().unwrap() > 0 && v["boundary_loops"].as_u64().unwrap() >= 1, "{v}");
}

#[test]
fn bad_input_and_arguments_exit_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let saddle = fixture("saddle.json");
    let roof = fixture("roof.obj");
    let closed = dir.path().join("tetrahedron.obj");
    std::fs::write(&closed, "v 0 0 0\nv 1000 0 0\nv 0 1000 0\nv 0 0 1000\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n")
        .unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["panelize", "no/such/file.json", "-o", out], "no/such/file.json"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--tolerance", "-1"], "--tolerance"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--grid", "0x3"], "at least 1 quad"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--variations", "0"], "--variations"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--edge-length", "0.001"], "more than"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--surface", "3"], "surface 3"),
        (vec!["panelize", closed.to_str().unwrap(), "-o", out], "the mesh is closed"),
        (vec!["panelize", roof.to_str().unwrap(), "-o", out, "--grid", "10x10"], "--grid applies to NURBS"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--max-deviation", "5,10"], "takes one --max-deviation"),
        (
            vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--method", "congruence", "--max-deviation", "-1"],
            "--max-deviation",
        ),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--method", "best"], "unknown method"),
        // a flag of the method not in use is refused, not ignored
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--variations", "6"], "applies to --method release"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--boundary", "free"], "applies to --method release"),
        (
            vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--method", "release", "--time-limit", "5"],
            "applies to --method congruence",
        ),
        (vec!["sweep", saddle.to_str().unwrap(), "-o", out, "--variations", "6,8"], "applies to --method release"),
        // so is a symmetry tolerance for a layout that searches for no symmetry
        (
            vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--layout", "sides", "--symmetry-tolerance", "10"],
            "--symmetry-tolerance applies to the layouts that search for symmetry",
        ),
        (
            vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--method", "release", "--symmetry-tolerance", "10"],
            "but the layout is grid",
        ),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--time-limit", "-1"], "--time-limit"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--time-limit", "nan"], "--time-limit"),
        (vec!["panelize", saddle.to_str().unwrap()], "--output"),
        (vec!["sweep", saddle.to_str().unwrap(), "-o", out, "--tolerances", "1,x"], "invalid value"),
        (vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--structure", "--support-nodes", "0"], "mechanism"),
        (
            vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--structure", "--support-nodes", "99999"],
            "does not exist",
        ),
        (
            vec!["panelize", saddle.to_str().unwrap(), "-o", out, "--structure", "--section", "60x100x40"],
            "wall thinner",
        ),
    ];
    for (args, needle) in cases {
        let o = tessera(&args, None);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: stderr lacks '{needle}': {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?} panicked");
    }
    assert!(!dir.path().join("report.json").exists(), "a failed run wrote a report");
}

/// `tessera convert` round trips: OBJ → GLB → OBJ keeps the triangles (to glTF's f32 metres);
/// a NURBS surface meshes at a density; a mesh cannot become NURBS JSON.
/// A third-party file with a zero weight: exit 2, the JSON path and the rule named.
#[test]
fn corpus_a_zero_weight_is_refused_with_its_json_path() {
    let dir = tempfile::tempdir().unwrap();
    let zero =
        corpus::file("kratos-examples/iga/use_cases/external_boundary_circle_with_nurbs/nurbs_files/circle_nurbs.json");
    let o = tessera(&["panelize", zero.to_str().unwrap(), "-o", dir.path().to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("Surfaces[0].Weights[0]"), "{}", stderr(&o));
}

#[test]
fn convert_round_trips_meshes_and_meshes_nurbs() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("roof.glb");
    let back = dir.path().join("roof.obj");
    let roof = fixture("roof.obj");
    for (from, to) in [(&roof, &glb), (&glb, &back)] {
        let o = tessera(&["convert", from.to_str().unwrap(), to.to_str().unwrap()], None);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let read =
        |p: &Path| tessera::io::import::obj::read_obj_file(p, tessera::geometry::LengthUnit::Mm, 1e-3).unwrap().mesh;
    let (a, b) = (read(&roof), read(&back));
    assert_eq!(a.faces, b.faces);
    let worst = a.positions.iter().zip(&b.positions).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max);
    assert!(worst < 0.01, "OBJ -> GLB -> OBJ moved a vertex by {worst} mm");
    // NURBS → mesh at a density
    let mesh = dir.path().join("saddle.obj");
    let o = tessera(
        &["convert", fixture("saddle.json").to_str().unwrap(), mesh.to_str().unwrap(), "--grid", "10x8", "--json"],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["triangles"], 160);
    assert_eq!(read(&mesh).faces.len(), 160);
    // a mesh is not a NURBS surface
    let o = tessera(&["convert", roof.to_str().unwrap(), dir.path().join("x.json").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("cannot be written as a NURBS surface"), "{}", stderr(&o));
}

/// `tessera batch` over a folder holding a bad file: the others are done, the summary says which
/// failed and why, the exit code is 3; two shards merged give the same rows as one run.
#[test]
fn batch_isolates_failures_and_shards_merge() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("in");
    std::fs::create_dir_all(inputs.join("sub")).unwrap();
    std::fs::copy(fixture("saddle.json"), inputs.join("saddle.json")).unwrap();
    std::fs::copy(fixture("roof.obj"), inputs.join("sub/roof.obj")).unwrap();
    std::fs::write(inputs.join("broken.json"), "{\"degree_u\": 2").unwrap();
    std::fs::write(inputs.join("notes.txt"), "not an input").unwrap();
    let quick = [
        "--no-schedule",
        "--no-charts",
        "--no-glb",
        "--no-heat-maps",
        "--method",
        "release",
        "--release-iterations",
        "30",
        "--edge-length",
        "2000",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["batch", inputs.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(&quick);
        args.extend_from_slice(extra);
        tessera(&args, None)
    };
    let all = dir.path().join("all");
    let o = run(&all, &["--jobs", "2", "--json"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let rows: Value = serde_json::from_str(&std::fs::read_to_string(all.join("summary.json")).unwrap()).unwrap();
    // `--json` prints the summary's rows
    let printed: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, rows);
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 3, "the .txt is not an input");
    let failed: Vec<&Value> = rows.iter().filter(|r| r["status"] == "failed").collect();
    assert_eq!(failed.len(), 1);
    assert!(failed[0]["input"].as_str().unwrap().ends_with("broken.json"));
    assert!(failed[0]["error"].as_str().unwrap().contains("not valid JSON"));
    // a failed row has no numbers (null in the JSON, blank in the CSV), not zeros
    assert!(failed[0]["panels"].is_null() && failed[0]["types_after"].is_null(), "{}", failed[0]);
    let csv_text = std::fs::read_to_string(all.join("summary.csv")).unwrap();
    let broken = csv_text.lines().find(|l| l.contains("broken.json")).unwrap();
    assert!(broken.contains(",failed,,,,,"), "{broken}");
    // a path that does not exist (or a pattern that matches nothing) is a failed row, and the
    // rest of the batch is done
    let missing = dir.path().join("missing");
    let saddle = inputs.join("saddle.json");
    let o = tessera(
        &[
            &[
                "batch",
                saddle.to_str().unwrap(),
                "no/such/design.json",
                "nothing-*.obj",
                "-o",
                missing.to_str().unwrap(),
            ][..],
            &quick[..],
        ]
        .concat(),
        None,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let m: Value = serde_json::from_str(&std::fs::read_to_string(missing.join("summary.json")).unwrap()).unwrap();
    let m = m.as_array().unwrap();
    assert_eq!(m.len(), 3, "{m:?}");
    assert_eq!(m.iter().filter(|r| r["status"] == "ok").count(), 1);
    let errors: Vec<&str> = m.iter().filter_map(|r| r["error"].as_str()).filter(|e| !e.is_empty()).collect();
    assert!(
        errors.contains(&"no such file or folder") && errors.contains(&"the pattern matches no file"),
        "{errors:?}"
    );
    for r in rows.iter().filter(|r| r["status"] == "ok") {
        let out = Path::new(r["output"].as_str().unwrap());
        assert!(out.join("report.json").is_file() && out.join("panels.obj").is_file(), "{r}");
        assert!(r["types_after"].as_u64().unwrap() > 0);
    }
    let csv = std::fs::read_to_string(all.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    // shards 0/2 and 1/2, merged
    let (s0, s1, merged) = (dir.path().join("s0"), dir.path().join("s1"), dir.path().join("merged"));
    run(&s0, &["--shard", "0/2"]);
    run(&s1, &["--shard", "1/2"]);
    let o = tessera(
        &["batch", "--merge", s0.to_str().unwrap(), s1.to_str().unwrap(), "-o", merged.to_str().unwrap()],
        None,
    );
    assert_eq!(o.status.code(), Some(3));
    let m: Value = serde_json::from_str(&std::fs::read_to_string(merged.join("summary.json")).unwrap()).unwrap();
    let key = |v: &Value| -> Vec<(String, String, Option<u64>)> {
        let mut k: Vec<_> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["input"].as_str().unwrap().to_string(),
                    r["status"].as_str().unwrap().to_string(),
                    r["types_after"].as_u64(),
                )
            })
            .collect();
        k.sort();
        k
    };
    assert_eq!(key(&m), key(&Value::Array(rows.clone())));
    let o = tessera(
        &["batch", inputs.to_str().unwrap(), "-o", dir.path().join("x").to_str().unwrap(), "--shard", "2/2"],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("K must be below N"), "{}", stderr(&o));
}

/// The config file: `tessera config --print-default` reads back as the defaults, a value in it
/// takes effect, the command line overrides it, and an unknown key is refused by name and line.
#[test]
fn config_files_hold_the_options_and_the_command_line_overrides_them() {
    let dir = tempfile::tempdir().unwrap();
    let o = tessera(&["config", "--print-default"], None);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with('#') && text.contains("version = 1") && text.contains("[panelize.relax]"), "{text}");
    let config = dir.path().join("c.toml");
    std::fs::write(
        &config,
        text.replace("tolerance_mm = 1.0", "tolerance_mm = 2.0").replace("max_iterations = 300", "max_iterations = 20"),
    )
    .unwrap();
    let out = dir.path().join("out");
    let saddle = fixture("saddle.json");
    let base = [
        "panelize",
        saddle.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--json",
        "--no-schedule",
        "--no-charts",
    ];
    let report = |extra: &[&str]| -> Value {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        let o = tessera(&args, None);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let r = report(&[]);
    assert_eq!(r["tolerance_mm"], 2.0);
    assert_eq!(r["relax"]["iterations"], 20);
    let r = report(&["--tolerance", "1", "--relax-iterations", "30"]);
    assert_eq!(r["tolerance_mm"], 1.0);
    assert_eq!(r["relax"]["iterations"], 30);
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "version = 1\n[panelize]\ntolerence_mm = 2\n").unwrap();
    let o = tessera(
        &["panelize", saddle.to_str().unwrap(), "-o", out.to_str().unwrap(), "--config", bad.to_str().unwrap()],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.toml: line 3, column 1: unknown field `tolerence_mm`"), "{}", stderr(&o));
}

/// Issue 17, item 11: an output that would replace the input is refused (exit 2) and the input
/// is left as it was: `convert a.obj a.obj`, the same through a link, and `panelize p/panels.obj
/// -o p`.
#[test]
fn an_output_that_would_replace_the_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("a.obj");
    let text = "v 0 0 0\nv 1000 0 0\nv 0 1000 0\nv 1000 1000 100\nf 1 2 4\nf 1 4 3\n";
    std::fs::write(&obj, text).unwrap();
    let o = tessera(&["convert", obj.to_str().unwrap(), obj.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the output is the input itself"), "{}", stderr(&o));
    #[cfg(unix)]
    {
        let link = dir.path().join("b.obj");
        std::os::unix::fs::symlink(&obj, &link).unwrap();
        let o = tessera(&["convert", obj.to_str().unwrap(), link.to_str().unwrap()], None);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    }
    let own = dir.path().join("panels.obj");
    std::fs::write(&own, text).unwrap();
    let o = tessera(&["panelize", own.to_str().unwrap(), "-o", dir.path().to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("over its own input"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&obj).unwrap(), text);
    assert_eq!(std::fs::read_to_string(&own).unwrap(), text);
    // an input beside the outputs under another name is fine
    let o = tessera(&["convert", obj.to_str().unwrap(), dir.path().join("c.obj").to_str().unwrap()], None);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Issue 17, item 12: a sphere patch up to its pole (a row of control points collapsed to one
/// point) was an internal failure (`face N has zero area`, exit 1). Now the default run panelises
/// it: the rows close in a fan at the pole, which is one node of the welded panels; every panel
/// keeps the shape limits and lies on the sphere. The layouts that triangulate the (u, v) domain
/// freely are refused by name (exit 2), as are poles on sides of constant u and of constant v at
/// once, and `info` reads the file.
#[test]
fn a_patch_with_a_pole_is_panelised_with_a_fan_at_the_pole() {
    let dir = tempfile::tempdir().unwrap();
    let radius = 10_000.0;
    // a quarter of the sphere from pole to pole: the profile is two quadratic arcs
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let profile =
        [(0.0, -radius, 1.0), (radius, -radius, h), (radius, 0.0, 1.0), (radius, radius, h), (0.0, radius, 1.0)];
    let around = [(1.0, 0.0, 1.0), (1.0, 1.0, h), (0.0, 1.0, 1.0)];
    let points: Vec<Vec<_>> = around
        .iter()
        .map(|(x, y, _)| profile.iter().map(|(r, z, _)| glam::DVec3::new(r * x, r * y, *z)).collect())
        .collect();
    let weights: Vec<Vec<_>> = around.iter().map(|a| profile.iter().map(|p| a.2 * p.2).collect()).collect();
    let (k2, k4) = (vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0], vec![0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.0]);
    let both = tessera::geometry::NurbsSurface::new(2, 2, k2, k4, &points, Some(&weights)).unwrap();
    let one = tessera::geometry::shapes::sphere_patch(radius, 0.0, 90.0, 0.0, 90.0);
    for (name, patch, poles) in [("pole", one, vec!["v = max"]), ("poles", both, vec!["v = min", "v = max"])] {
        let file = dir.path().join(format!("{name}.json"));
        tessera::io::export::nurbs_json::write_native_json(&patch, name, &file).unwrap();
        let out = dir.path().join(name);
        // (panels.obj in tessera's own frame, which its reader takes as it is)
        let r = panelize(&file, &out, &["--obj-units", "mm", "--obj-up", "z"], None);
        assert_eq!(r["tessellation"]["poles"], serde_json::json!(poles), "{name}");
        let mesh =
            tessera::io::import::obj::read_obj_file(&out.join("panels.obj"), tessera::geometry::LengthUnit::Mm, 1e-3)
                .unwrap()
                .mesh;
        assert!(mesh.validate().is_empty(), "{name}: {:?}", mesh.validate());
        assert_eq!(mesh.topology().boundary_loops.len(), 1, "{name}: one piece, no hole");
        for z in poles.iter().map(|p| if *p == "v = max" { radius } else { -radius }) {
            let pole = glam::DVec3::new(0.0, 0.0, z);
            let at_pole = mesh.positions.iter().filter(|p| p.distance(pole) < 1e-3).count();
            assert_eq!(at_pole, 1, "{name}: one node at the pole {pole}");
        }
        for f in 0..mesh.faces.len() {
            let [a, b, c] = mesh.triangle(f);
            let smallest = [(a, b, c), (b, c, a), (c, a, b)]
                .iter()
                .map(|(p, q, r)| (q - p).angle_between(r - p).to_degrees())
                .fold(f64::MAX, f64::min);
            assert!(smallest >= 15.0, "{name}: panel {f} has a {smallest:.1}° corner");
        }
        let off = mesh.positions.iter().map(|p| (p.length() - radius).abs()).fold(0.0, f64::max);
        assert!(off < 1e-6, "{name}: a node {off} mm off the sphere");
        assert!(tessera(&["info", file.to_str().unwrap()], None).status.success());
        for layout in ["delaunay", "chebyshev", "symmetric"] {
            let o = tessera(
                &["panelize", file.to_str().unwrap(), "-o", dir.path().join("x").to_str().unwrap(), "--layout", layout],
                None,
            );
            assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
            let e = stderr(&o);
            assert!(e.contains("collapses to a point (a pole)") && e.contains("--layout grid or lattice"), "{e}");
        }
    }
    // a quadratic patch whose sides u = max and v = max both collapse onto one point
    let c = [5_000.0, 5_000.0, 2_000.0];
    let net = serde_json::json!({
        "name": "corner", "units": "mm", "degree_u": 2, "degree_v": 2,
        "knots_u": [0, 0, 0, 1, 1, 1], "knots_v": [0, 0, 0, 1, 1, 1],
        "control_points": [[[0, 0, 0], [0, 3000, 500], c], [[3000, 0, 500], [3000, 3000, 1500], c], [c, c, c]],
    });
    let file = dir.path().join("corner.json");
    std::fs::write(&file, net.to_string()).unwrap();
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", dir.path().join("y").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the edges u = max, v = max collapse"), "{}", stderr(&o));
}

/// The OBJ text of a closed torus (radii 2,000 and 800 mm) of `m` quads around its axis and `n`
/// around its tube, each split along the same diagonal, its vertices pushed out from the tube's
/// axis by `bumps` × 10 mm in turn (none when empty).
fn torus_obj(m: i32, n: i32, bumps: &[i32]) -> String {
    let mut text = String::new();
    let mut bump = bumps.iter().cycle();
    for i in 0..m {
        for j in 0..n {
            let (a, b) = (
                std::f64::consts::TAU * f64::from(i) / f64::from(m),
                std::f64::consts::TAU * f64::from(j) / f64::from(n),
            );
            let r = 2_000.0 + 800.0 * b.cos();
            let out = 10.0 * f64::from(*bump.next().unwrap_or(&0));
            let p = glam::DVec3::new(r * a.cos(), r * a.sin(), 800.0 * b.sin())
                + out * glam::DVec3::new(b.cos() * a.cos(), b.cos() * a.sin(), b.sin());
            text += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
    }
    let id = |i: i32, j: i32| (i % m) * n + j % n + 1;
    for i in 0..m {
        for j in 0..n {
            let [a, b, c, d] = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            text += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    text
}

/// `tessera panelize` with the paper's release on a torus of `m` × `n` quads cut open
/// (`--cut auto`) at `edge` mm: what it printed and its output folder.
fn release_on_cut_torus(dir: &Path, m: i32, n: i32, edge: &str) -> (Output, PathBuf) {
    let file = dir.join(format!("torus-{m}x{n}.obj"));
    std::fs::write(&file, torus_obj(m, n, &[])).unwrap();
    let out = dir.join(format!("torus-{m}x{n}"));
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let args = ["panelize", f, "-o", o, "--cut", "auto", "--method", "release", "--edge-length", edge];
    (tessera(&args, None), out)
}

/// Found by `pipeline` (2026-12-18, third session): the paper's release on a closed torus of
/// 3 × 5 quads opened with `--cut auto` slid a panel over, so that it faced away from the design
/// (exit 1, "left the layout broken"). The release now puts the corners of such panels back where
/// it started them: every panel of panels.obj faces the side of the design its nearest design
/// face does.
#[test]
fn the_release_puts_back_the_nodes_of_panels_it_turned_over() {
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = release_on_cut_torus(dir.path(), 3, 5, "1200");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let report = read_json(&out.join("report.json"));
    let restored = report["release"]["restored_nodes"].as_u64().unwrap();
    assert!(restored > 0, "the case the release turned a panel over in: {restored} nodes put back");
    assert!(stderr(&o).contains(&format!("{restored} nodes put back where the release started")), "{}", stderr(&o));
    // the panels' normals against the design's, read from both files
    let (dv, dfaces) = crate::congruence::read_obj(&dir.path().join("torus-3x5.obj"));
    let design: Vec<[glam::DVec3; 3]> = dfaces.iter().map(|(_, f)| f.map(|i| dv[i])).collect();
    let (pv, pfaces) = crate::congruence::read_obj(&out.join("panels.obj"));
    let normal = |t: [glam::DVec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]);
    let (mut along, mut against) = (0, 0);
    for (_, f) in &pfaces {
        let t = f.map(|i| pv[i]);
        let centre = (t[0] + t[1] + t[2]) / 3.0;
        let nearest = design
            .iter()
            .min_by(|a, b| {
                let d = |x: &[glam::DVec3; 3]| crate::congruence::point_triangle_distance(centre, *x);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        if normal(t).dot(normal(*nearest)) > 0.0 {
            along += 1;
        } else {
            against += 1;
        }
    }
    assert!(along.min(against) == 0, "{along} panels face one way and {against} the other");
    assert_eq!(along + against, pfaces.len());
}

/// The OBJ text of a sphere of 2 m radius: two poles and `n` rings of `m` vertices between them
/// (poles first), each vertex pushed out by `bumps` × 10 mm in turn (none when empty).
fn sphere_obj(m: i32, n: i32, bumps: &[i32]) -> String {
    let mut bump = bumps.iter().cycle();
    let mut text = String::new();
    let mut vertex = |o: [f64; 3]| {
        let r = 2_000.0 + 10.0 * f64::from(*bump.next().unwrap_or(&0));
        text += &format!("v {} {} {}\n", r * o[0], r * o[1], r * o[2]);
    };
    vertex([0.0, 0.0, 1.0]);
    vertex([0.0, 0.0, -1.0]);
    for j in 1..=n {
        let t = std::f64::consts::PI * f64::from(j) / f64::from(n + 1);
        for i in 0..m {
            let a = std::f64::consts::TAU * f64::from(i) / f64::from(m);
            vertex([t.sin() * a.cos(), t.sin() * a.sin(), t.cos()]);
        }
    }
    let id = |i: i32, j: i32| 3 + (j - 1) * m + i % m;
    for i in 0..m {
        text += &format!("f 1 {} {}\nf 2 {} {}\n", id(i, 1), id(i + 1, 1), id(i + 1, n), id(i, n));
        for j in 1..n {
            let [a, b, c, d] = [id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)];
            text += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    text
}

/// Found by `pipeline` (2026-12-23): a sphere of 23 vertices (7 round, three rings between the
/// poles) cut open pole to pole and laid out at 1 m: the layout had two panels at each end of the
/// slit, which welded into one triangle twice ("edge shared by 4 faces", exit 1, every layout).
/// Panels at a slit's tip are split until there are three; the welded panels.obj is closed, every
/// edge in two panels.
#[test]
fn the_tip_of_a_slit_has_three_panels_or_more() {
    let dir = tempfile::tempdir().unwrap();
    let text = sphere_obj(7, 3, &[]);
    let file = dir.path().join("sphere.obj");
    std::fs::write(&file, text).unwrap();
    for layout in ["delaunay", "chebyshev"] {
        let out = dir.path().join(layout);
        let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
        let o = tessera(&["panelize", f, "-o", o, "--cut", "auto", "--layout", layout, "--edge-length", "1000"], None);
        assert_eq!(o.status.code(), Some(0), "{layout}: {}", stderr(&o));
        let (_, faces) = crate::congruence::read_obj(&out.join("panels.obj"));
        let mut sides: std::collections::HashMap<(usize, usize), usize> = std::collections::HashMap::new();
        for (_, f) in &faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *sides.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(sides.values().all(|c| *c == 2), "{layout}: an edge not in two panels");
    }
    // the same sphere with its rings pushed out by 1.15 m in turn and one pole by 1.16 m: the
    // cut disc's flattening squashed a triangle flat against the seam (a vertex 0.009 (u, v)
    // units from it), and the seam's sides, split there on one side by the creases ending at
    // that vertex, did not weld (exit 1 at 1,535 and 2,047 mm); such a triangle counts as
    // turned over now, and a mesh that cannot be flattened without one is refused
    let file = dir.path().join("bumped.obj");
    std::fs::write(&file, sphere_obj(7, 3, &[0, 116, 115])).unwrap();
    let out = dir.path().join("bumped");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let o = tessera(&["panelize", f, "-o", o, "--cut", "auto", "--edge-length", "1535.5"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("triangles turn over or flatten to nothing"), "{}", stderr(&o));
}

/// Found by `pipeline` (2026-12-23): a plain sphere of 2 m, eight facets round and ten rings,
/// cut open pole to pole and laid out at 2 m (Delaunay, also auto): "1 boundary loops ... holes
/// opened in the layout", exit 1. The seam's sides are resampled into three chords each, which
/// leave the ends of the design's ring creases outside; spade kept the creases' segments across
/// the chords and dropped the chords. Such crease points are left out now, and a boundary chord
/// a crease crosses holds: the welded panels.obj is closed, every edge in two panels, one surface
/// of the sphere's shape.
#[test]
fn creases_past_the_resampled_boundary_open_no_hole() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sphere.obj");
    std::fs::write(&file, sphere_obj(8, 10, &[])).unwrap();
    for layout in ["delaunay", "auto"] {
        let out = dir.path().join(layout);
        let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
        let o = tessera(&["panelize", f, "-o", o, "--cut", "auto", "--layout", layout, "--edge-length", "2000"], None);
        assert_eq!(o.status.code(), Some(0), "{layout}: {}", stderr(&o));
        let (nodes, faces) = crate::congruence::read_obj(&out.join("panels.obj"));
        let mut sides: std::collections::HashMap<(usize, usize), usize> = std::collections::HashMap::new();
        let mut area = 0.0;
        for (_, f) in &faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *sides.entry((a.min(b), a.max(b))).or_default() += 1;
            }
            let [a, b, c] = f.map(|v| nodes[v]);
            area += 0.5 * (b - a).cross(c - a).length();
        }
        assert!(sides.values().all(|c| *c == 2), "{layout}: an edge not in two panels");
        // one closed surface of the sphere's shape (V - E + F = 2), its nodes on the sphere:
        // under the sphere's 50.3 m² and over the 27.7 m² of the octahedron inscribed in it
        let used: std::collections::HashSet<usize> = faces.iter().flat_map(|(_, f)| *f).collect();
        assert_eq!(used.len() as i64 - sides.len() as i64 + faces.len() as i64, 2, "{layout}");
        let sphere = 4.0 * std::f64::consts::PI * 2_000f64.powi(2);
        let octahedron = 4.0 * 3f64.sqrt() * 2_000f64.powi(2);
        assert!(area < sphere && area > octahedron, "{layout}: {:.1} m² of panels", area / 1e6);
    }
}

/// Found by `pipeline` (2026-12-24): a sphere crumpled into a star (ten round, eight rings,
/// alternate vertices at 1.9 and 3.21 m from the centre) cut open and laid out by the Chebyshev
/// net at 1.6-3.1 m: one panel turned over in (u, v) beside several over which the surface turns
/// by 126-148° (exit 1). A panel turned over next to such a panel is the edge length's fault
/// too (exit 2, naming the place).
#[test]
fn a_panel_turned_over_beside_a_sharp_turn_is_the_edge_lengths_fault() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("star.obj");
    std::fs::write(&file, sphere_obj(10, 8, &[-10, 121])).unwrap();
    for edge in ["1556.6", "2075.5", "3113.2"] {
        let out = dir.path().join(edge);
        let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
        let o =
            tessera(&["panelize", f, "-o", o, "--cut", "auto", "--layout", "chebyshev", "--edge-length", edge], None);
        assert_eq!(o.status.code(), Some(2), "{edge}: {}", stderr(&o));
        assert!(stderr(&o).contains("curves too sharply there for panels this long"), "{}", stderr(&o));
    }
}

/// Found by `pipeline` (2026-12-24): tiny designs whose congruence solve, every panel sound,
/// changed the panels' total area by 0.53-0.56% (a 1 m bilinear patch with a corner raised
/// 1.18 m; a sphere of 18 vertices, four round, its vertices pushed out by -10 to 10 mm), which
/// the pipeline's check after the solve then refused as a broken layout (exit 1). The solve's
/// guard holds the total area too now: every layout at every edge length the fuzz target tries
/// (a half to a seventh of the design's size) ends in a result or a refusal of the input (the
/// pipeline's own check holds a result's total area within 0.5% of its start's).
#[test]
fn the_congruence_solve_holds_the_total_area() {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join("tiny.json");
    let net = serde_json::json!({
        "name": "tiny", "units": "mm", "degree_u": 1, "degree_v": 1,
        "knots_u": [0.0, 0.0, 1.0, 1.0], "knots_v": [0.0, 0.0, 1.0, 1.0],
        "control_points": [[[0.0, 0.0, 1180.0], [0.0, 1000.0, 0.0]], [[1000.0, 0.0, -20.0], [1000.0, 1000.0, -20.0]]],
    });
    std::fs::write(&patch, net.to_string()).unwrap();
    let sphere = dir.path().join("sphere.obj");
    std::fs::write(&sphere, sphere_obj(4, 4, &[1, -1, 0])).unwrap();
    // the bounding boxes' largest sides
    for (file, size, cuts) in [(&patch, 1_200.0, &["none"][..]), (&sphere, 4_000.0, &["none", "auto"][..])] {
        for cut in cuts {
            for layout in ["auto", "grid", "lattice", "delaunay", "chebyshev", "sides", "symmetric"] {
                for divisor in 2..8 {
                    let edge = format!("{}", size / f64::from(divisor));
                    let out = dir.path().join(format!("{layout}-{cut}-{divisor}"));
                    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
                    let args = ["panelize", f, "-o", o, "--layout", layout, "--cut", cut, "--edge-length", &edge];
                    let run = tessera(&[&args[..], &["--no-schedule", "--no-charts", "--no-glb"]].concat(), None);
                    let code = run.status.code();
                    assert!(code == Some(0) || code == Some(2), "{f} {layout} {cut} {edge}: {}", stderr(&run));
                }
            }
        }
    }
}

/// Found by `pipeline` (2026-12-23): tori cut open (`--cut auto`) with two or three panels
/// round the tube, whose welded seam shared an edge among four panels (a flat torus of 10 × 4
/// quads at 1.3-3.2 m), opened a hole (3 × 10 quads swollen by a metre, Delaunay at 1,925 mm) or
/// turned a panel over in (u, v) (10 × 10 quads at 2.5 m), each exit 1. A layout whose panels
/// are too long for the seam's shortest strand, or reach across the design from seam to seam
/// where the seam does not weld, is the edge length's fault (exit 2, naming the
/// strand and an edge length that fits); at a shorter edge length the same design is panelised.
#[test]
fn a_layout_too_coarse_for_the_seam_is_the_edge_lengths_fault() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, (m, n): (i32, i32), bumps: &[i32], layout: &str, edge: &str| {
        let file = dir.path().join(format!("{name}.obj"));
        std::fs::write(&file, torus_obj(m, n, bumps)).unwrap();
        let out = dir.path().join(format!("{name}-{edge}"));
        let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
        tessera(&["panelize", f, "-o", o, "--cut", "auto", "--layout", layout, "--edge-length", edge], None)
    };
    for (name, size, bumps, layout, edge) in [
        ("flat", (10, 4), &[69, 0][..], "auto", "1300"),
        ("flat", (10, 4), &[69, 0][..], "delaunay", "2500"),
        ("swollen", (3, 10), &[101, 103][..], "delaunay", "1925"),
        ("thin", (10, 10), &[-3][..], "auto", "2500"),
        ("thin", (10, 10), &[-3][..], "delaunay", "2500"),
    ] {
        let o = run(name, size, bumps, layout, edge);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name} at {edge} mm: {e}");
        assert!(e.contains("cannot close up along it") && e.contains("give an --edge-length below"), "{e}");
    }
    // a torus of 4 × 3 quads with a tube of 210 mm at 884 mm (found 2026-12-24): the welded seam
    // shared an edge among four panels (exit 1), its panels reaching across the tube from seam
    // to seam
    let o = run("tiny", (4, 3), &[-59], "delaunay", "884");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("runs across the design from one side of the seam to the other"), "{e}");
    let o = run("thin", (10, 10), &[-3], "auto", "1500");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run("flat", (10, 4), &[69, 0], "auto", "1000");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// Issue 17, item 12: a control net whose points all coincide, and weights so far apart that the
/// surface collapses onto a few control points (was exit 1, "panel 0 faces away from the design
/// surface"), are refused at once with exit 2; the weight is named by its JSON path.
#[test]
fn a_coincident_net_and_extreme_weights_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, points: serde_json::Value, weights: Option<serde_json::Value>| {
        let mut net = serde_json::json!({
            "name": name, "units": "mm", "degree_u": 1, "degree_v": 1,
            "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1], "control_points": points,
        });
        if let Some(w) = weights {
            net["weights"] = w;
        }
        let file = dir.path().join(format!("{name}.json"));
        std::fs::write(&file, net.to_string()).unwrap();
        let o = tessera(&["panelize", file.to_str().unwrap(), "-o", dir.path().join(name).to_str().unwrap()], None);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        stderr(&o)
    };
    let p = [5, 5, 5];
    let e = write("coincident", serde_json::json!([[p, p], [p, p]]), None);
    assert!(e.contains("the surface's boundary is a single point"), "{e}");
    // found by the `nurbs_structured` fuzz target: a net of one point at degree 4 × 8 evaluates to
    // within a few ulps of it (was every layout "left broken", exit 1)
    let net = serde_json::json!({
        "name": "one point", "units": "mm", "degree_u": 4, "degree_v": 8,
        "knots_u": [0, 0, 0, 0, 0, 1, 2, 3, 4, 5, 5, 5, 5, 5],
        "knots_v": [0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1],
        "control_points": vec![vec![[-127.0, 0.0, 0.0]; 9]; 9],
    });
    // found by `nurbs_structured`: a net whose points all lie on one line has no area (was every
    // panel "faces away from the design surface", exit 1)
    let (a, o) = ([53.0, 53.0, 0.0], [0.0, 0.0, 0.0]);
    let line = serde_json::json!({
        "name": "line", "units": "mm", "degree_u": 2, "degree_v": 2,
        "knots_u": [0, 0, 0, 1, 2, 3, 3, 3], "knots_v": [0, 0, 0, 1, 1, 1],
        "control_points": [[a, o, a], [o, a, o], [a, o, a], [o, a, o], [a, o, a]],
    });
    std::fs::write(dir.path().join("line.json"), line.to_string()).unwrap();
    let file = dir.path().join("line.json");
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", dir.path().join("l").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the surface has no area"), "{}", stderr(&o));
    let file = dir.path().join("one-point.json");
    std::fs::write(&file, net.to_string()).unwrap();
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", dir.path().join("p").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the surface's boundary is a single point"), "{}", stderr(&o));
    // found by `nurbs_structured`: a net in the plane x = y whose rows cycle through four points, one
    // far out of line, folds over itself in its plane (was every layout "left broken", exit 1)
    let cycle = [[5.0, 5.0, 5.0], [5.0, 5.0, 48.0], [5.0, 5.0, -1313754779.0], [0.0, 0.0, 0.0]];
    let rows: Vec<Vec<[f64; 3]>> =
        [0, 3, 2, 1, 0, 3, 2].iter().map(|&start| (0..7).map(|k| cycle[(start + k) % 4]).collect()).collect();
    let folded = serde_json::json!({
        "name": "folded", "units": "mm", "degree_u": 3, "degree_v": 2,
        "knots_u": [0, 0, 0, 0, 1, 2, 3, 4, 4, 4, 4], "knots_v": [0, 0, 0, 1, 2, 3, 4, 5, 5, 5],
        "control_points": rows,
    });
    let file = dir.path().join("folded.json");
    std::fs::write(&file, folded.to_string()).unwrap();
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", dir.path().join("f").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the surface folds over itself near (u, v)"), "{}", stderr(&o));
    // found by `nurbs_structured`: a net whose points mostly repeat one point (with spikes of
    // 1.7e9 mm) collapses most of its domain; the layouts' panels turned over (exit 1)
    let (p, far) = ([25.0, 25.0, 25.0], |i: usize, j: usize| [i as f64 * 1e4, j as f64 * 1e4, 0.0]);
    let net: Vec<Vec<[f64; 3]>> =
        (0..4).map(|i| (0..4).map(|j| if i < 3 && j < 3 { p } else { far(i, j) }).collect()).collect();
    let collapsed = serde_json::json!({
        "name": "collapsed", "units": "mm", "degree_u": 1, "degree_v": 1,
        "knots_u": [0, 0, 1, 2, 3, 3], "knots_v": [0, 0, 1, 2, 3, 3], "control_points": net,
    });
    let file = dir.path().join("collapsed.json");
    std::fs::write(&file, collapsed.to_string()).unwrap();
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", dir.path().join("c").to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("of the surface's domain collapses to points or lines"), "{}", stderr(&o));
    // found by `nurbs_structured`: a strip a few mm wide and hundreds of km long made panels with
    // corners of 0° that turned over (exit 1); a strip narrower than panels of the edge length can
    // be without corners under the limit is refused with the edge length that would do
    let strip = serde_json::json!([[[0, 0, 0], [0, 200, 0]], [[10000, 0, 0], [10000, 200, 0]]]);
    let e = write("strip", strip, None);
    assert!(e.contains("the surface is about 200 mm wide") && e.contains("at most 746 mm"), "{e}");
    // bilinear patches with two opposite corners at one point crease along u + v = 1, where the
    // grid's samples lie, and fold back over themselves (found by `nurbs_structured`: a 57 mm
    // sliver, whose panels had corners of 1°, and a patch of 80 mm wide enough on average but a
    // needle along the crease, "every layout left the layout broken"; both exit 1)
    for (name, corner) in [("sliver", 2.23e-30), ("pinched", -79.0)] {
        let net = serde_json::json!([[[1.0, 1.0, 1.0], [1.0, 1.0, 57.0]], [[corner, 0.0, 0.0], [1.0, 1.0, 1.0]]]);
        let file = dir.path().join(format!("{name}.json"));
        let doc = serde_json::json!({"name": name, "units": "mm", "degree_u": 1, "degree_v": 1,
            "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1], "control_points": net});
        std::fs::write(&file, doc.to_string()).unwrap();
        let out = dir.path().join(name);
        let o =
            tessera(&["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "19"], None);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains("the surface folds over itself near (u, v)"), "{name}: {}", stderr(&o));
    }
    // found by `nurbs_structured`: a crumpled net (control points repeating, in feet) on which a
    // lattice panel of 7.3 m spans a turn of the surface of 140° and faces away from it (was "left
    // the layout broken", exit 1): the edge length is too long for the surface there
    let crumpled = serde_json::json!({"name": "crumpled", "units": "ft", "degree_u": 3, "degree_v": 1,
        "knots_u": [0, 0, 0, 0, 1, 1, 1, 1], "knots_v": [0, 0, 1, 1],
        "control_points": [[[0, 33, 0], [0, 0, 0]], [[0, 0, 0], [0, 49, 49]], [[49, 49, 49], [0, 49, 49]],
            [[49, 49, 0], [49, 14, 49]]]});
    let file = dir.path().join("crumpled.json");
    std::fs::write(&file, crumpled.to_string()).unwrap();
    let out = dir.path().join("crumpled");
    let o = tessera(
        &[
            "panelize",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--layout",
            "lattice",
            "--edge-length",
            "7300",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the surface curves too sharply there for panels this long"), "{}", stderr(&o));
    // found by `nurbs_structured`: a net whose control points repeat near one corner and that
    // curls over by 180°; near that corner the Delaunay and Chebyshev panels are slivers facing
    // away from the surface (was "left the layout broken", exit 1): the slivers are the fault
    let curled = serde_json::json!({"name": "curled", "units": "mm", "degree_u": 3, "degree_v": 1,
        "knots_u": [0, 0, 0, 0, 1, 1, 1, 1], "knots_v": [0, 0, 1, 1],
        "control_points": [[[2, 1e-308, 1e-308], [1e-308, 1e-308, 1e-308]], [[1e-308, 1e-308, 1e-308], [1e-308, 49, 49]],
            [[49, 49, 55], [52, 52, 1e-308]], [[119, 9, 0], [2, 1e-308, 1e-308]]]});
    let file = dir.path().join("curled.json");
    std::fs::write(&file, curled.to_string()).unwrap();
    let out = dir.path().join("curled");
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "10"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a sliver (a corner of"), "{}", stderr(&o));
    // found by `pipeline` (first session of 2026-12-18): the paper's release on a closed torus of
    // 10 x 10 quads opened with --cut auto left panels with corners of 12° (exit 1, "left the
    // layout broken"); the release holds no panel to the shape limits, so that is the limits'
    // and the method's to change (exit 2)
    let (o, _) = release_on_cut_torus(dir.path(), 10, 10, "1114");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the release (the paper's method, which holds panels to no shape limit"),
        "{}",
        stderr(&o)
    );
    // found by `nurbs_structured` (first session of 2026-12-18): the curled net with one control
    // point moved; a Chebyshev panel, well shaped and under a surface turning by less than 45°,
    // faced away from it (exit 1): the net's parametrisation swirls within the panel, the surface
    // over the middle of one of its edges lying 56% of its longest edge from the edge
    let swirled = serde_json::json!({"name": "swirled", "units": "mm", "degree_u": 3, "degree_v": 1,
        "knots_u": [0, 0, 0, 0, 1, 1, 1, 1], "knots_v": [0, 0, 1, 1],
        "control_points": [[[2, 1e-308, 1e-308], [1e-308, 1e-308, 1e-308]], [[1e-308, 1e-308, 1e-308], [1e-308, 49, 49]],
            [[49, 49, 55], [52, 46, 1e-308]], [[119, -247, 0], [2, 1e-308, 1e-308]]]});
    let file = dir.path().join("swirled.json");
    std::fs::write(&file, swirled.to_string()).unwrap();
    let out = dir.path().join("swirled");
    let o = tessera(
        &[
            "panelize",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--layout",
            "chebyshev",
            "--edge-length",
            "40",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("which bends so far within the panel"), "{}", stderr(&o));
    // found by `nurbs_structured` (2026-12-23): a ruled patch 36 m long and 80 mm wide, its
    // domain's corners at one point; at 40 mm two lattice panels, well shaped and under a surface
    // turning by 16°, faced away (exit 1): the parametrisation bends within them by 16-18% of
    // their longest edge, now past the limit (exit 2)
    let strip = serde_json::json!({"name": "strip", "units": "mm", "degree_u": 2, "degree_v": 1,
        "knots_u": [0, 0, 0, 1, 2, 2, 2], "knots_v": [0, 0, 1, 1],
        "control_points": [[[2, 117, 118], [-35980, 1e-308, 1e-308]], [[25, 93, 25], [-89, 1, 1]],
            [[25, 25, 25], [49, 49, 25]], [[0, 0, 0], [2, 117, 118]]]});
    let file = dir.path().join("strip.json");
    std::fs::write(&file, strip.to_string()).unwrap();
    let out = dir.path().join("strip");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let o = tessera(&["panelize", f, "-o", o, "--layout", "lattice", "--edge-length", "40"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("which bends so far within the panel (over the middle of one of its edges it lies 1"));
    // found by `nurbs_structured`: a twisted 120 mm patch at 24 mm, where a Delaunay panel faced
    // away for none of the reasons above next to one over which the surface turns by 177° (auto,
    // exit 1): the turn next to it is the edge length's fault too
    let twisted = serde_json::json!({"name": "fuzz", "units": "mm", "degree_u": 3, "degree_v": 1,
        "knots_u": [0, 0, 0, 0, 1, 1, 1, 1], "knots_v": [0, 0, 1, 1],
        "control_points": [[[2.0, 1e-308, -1.0], [1e-308, 1e-308, 1e-308]], [[1e-308, 1e-308, 1e-308],
            [1e-308, 49.0, 49.0]], [[49.0, 49.0, 55.0], [52.0, 46.0, 1e-308]], [[119.0, 107.0, 1e-308],
            [0.0, -2.0, 1.0]]]});
    std::fs::write(&file, twisted.to_string()).unwrap();
    for edge in ["24", "24.5"] {
        let args = ["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", edge];
        let o = tessera(&args, None);
        assert_eq!(o.status.code(), Some(2), "{edge}: {}", stderr(&o));
        // (since the warp limit came down to 15%, the panel at 24 mm is also warped past it)
        let e = stderr(&o);
        assert!(
            e.contains("within a panel next to it") || e.contains("which bends so far within the panel"),
            "{edge}: {e}"
        );
    }
    // found by `nurbs_structured`: a rational bilinear patch (weights 1 and 3) whose parameter
    // speed changes so steeply that triangles of the flattened plane came out turned over in
    // (u, v) (chebyshev, exit 1 at 20–50 mm); they are split until they are not
    let rational = serde_json::json!({"name": "fuzz", "units": "in", "degree_u": 1, "degree_v": 1,
        "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1], "weights": [[1.0, 3.0], [1.0, 1.0]],
        "control_points": [[[1.0, 1.0, 1.0], [1.0, 9.0, -8.0]], [[1.0, 1e-308, 1e-308], [0.0, 0.0, 1e-308]]]});
    std::fs::write(&file, rational.to_string()).unwrap();
    for edge in ["20", "25", "35", "50"] {
        let args = ["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", edge];
        let o = tessera(&[&args[..], &["--layout", "chebyshev"]].concat(), None);
        assert_eq!(o.status.code(), Some(2), "{edge}: {}", stderr(&o));
        assert!(!stderr(&o).contains("turned over in (u, v)"), "{edge}: {}", stderr(&o));
    }
    // found by `nurbs_structured`: rows of control points P0, P1, P0, P1 make a cubic that stands
    // still at u = ½ (its speed is (1 − 2u)²); the Delaunay panels across that line turned over in
    // (u, v) (exit 1)
    let stopped = serde_json::json!({"name": "stopped", "units": "mm", "degree_u": 3, "degree_v": 1,
        "knots_u": [0, 0, 0, 0, 1, 1, 1, 1], "knots_v": [0, 0, 1, 1],
        "control_points": [[[0, 0, -12], [49, 49, 0]], [[0, 0, 0], [0, -1, 0]], [[0, 0, -12], [49, 49, 0]],
            [[0, 0, 0], [0, -1, 0]]]});
    let file = dir.path().join("stopped.json");
    std::fs::write(&file, stopped.to_string()).unwrap();
    let out = dir.path().join("stopped");
    let o = tessera(&["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "10"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the surface's parametrisation stops along the line u = 0.5000"), "{}", stderr(&o));
    // found by `nurbs_structured` again: the same kind of net whose speed across the line varies
    // 40-fold along it, so that the slowest sample line (1/64 of the domain from the stop) was
    // above a hundredth of the median; the line is now searched for between the samples
    let stopped = serde_json::json!({"name": "fuzz", "units": "ft", "degree_u": 3, "degree_v": 1,
        "knots_u": [0, 0, 0, 0, 1, 1, 1, 1], "knots_v": [0, 0, 1, 1],
        "control_points": [[[-1, 1, 1], [1, 1, 1]], [[1, 1, 56], [0, 0, 0]], [[-1, 1, 1], [1, 1, 1]],
            [[1, 1, 56], [0, 0, 0]]]});
    std::fs::write(&file, stopped.to_string()).unwrap();
    for layout in ["chebyshev", "delaunay", "grid"] {
        let args = ["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "300"];
        let o = tessera(&[&args[..], &["--layout", layout]].concat(), None);
        assert_eq!(o.status.code(), Some(2), "{layout}: {}", stderr(&o));
        assert!(stderr(&o).contains("stops along the line u = 0.5000"), "{layout}: {}", stderr(&o));
    }
    let plane = serde_json::json!([[[0, 0, 0], [10000, 0, 0]], [[0, 10000, 0], [10000, 10000, 3000]]]);
    let e = write("weights", plane, Some(serde_json::json!([[1e300, 1e-300], [1e-300, 1e300]])));
    assert!(
        e.contains("weights[0][0]: weight 1e300 and the net's smallest, 1e-300, are more than a factor 1e8"),
        "{e}"
    );
}

/// Issue 17, item 13: messages a user can act on, exit 2 — an edge length that makes the vertex
/// count unbounded (was "18446744073709551615 vertices"), and an output folder that is a dangling
/// link (was exit 1, "cannot create folder: File exists") or a file.
#[test]
fn out_of_range_sizes_and_blocked_output_folders_get_plain_messages() {
    let dir = tempfile::tempdir().unwrap();
    let roof = fixture("roof.obj");
    let out = dir.path().join("out");
    let o =
        tessera(&["panelize", roof.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "1e-300"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("an unbounded number of vertices") && !stderr(&o).contains("18446744073709551615"));
    #[cfg(unix)]
    {
        let link = dir.path().join("dangling");
        std::os::unix::fs::symlink(dir.path().join("nowhere"), &link).unwrap();
        let o = tessera(&["panelize", roof.to_str().unwrap(), "-o", link.to_str().unwrap()], None);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("a link to something that does not exist"), "{}", stderr(&o));
    }
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = tessera(&["panelize", roof.to_str().unwrap(), "-o", file.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the output folder is a file"), "{}", stderr(&o));
}

/// Found by both the `pipeline` and `nurbs_structured` fuzz targets: a symmetric half's boundary
/// on the side v = 0 came out at v = 2e-47 through the mirror's affine map, which spade refuses
/// (a coordinate under 2^-142 but not zero), so an ordinary net ended in exit 1 (`spade could not
/// triangulate: TooSmall`) with the symmetric layout, and so with auto.
#[test]
fn a_symmetric_half_on_a_domain_from_zero_is_triangulated() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<serde_json::Value> =
        (0..3).map(|i| serde_json::json!([[i * 1000, 0, 0], [i * 1000, 1000, 1380], [i * 1000, 2000, 2500]])).collect();
    let net = serde_json::json!({"name": "strips", "units": "mm", "degree_u": 1, "degree_v": 1,
        "knots_u": [0, 0, 1, 2, 2], "knots_v": [0, 0, 1, 2, 2], "control_points": rows});
    let file = dir.path().join("strips.json");
    std::fs::write(&file, net.to_string()).unwrap();
    for layout in ["symmetric", "auto"] {
        let out = dir.path().join(layout);
        let args = ["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "300"];
        let o = tessera(&[&args[..], &["--layout", layout, "--no-glb"]].concat(), None);
        assert_eq!(o.status.code(), Some(0), "{layout}: {}", stderr(&o));
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
        let candidates = report["tessellation"]["candidates"].as_array().cloned().unwrap_or_default();
        if layout == "symmetric" {
            assert_eq!(report["tessellation"]["method"], "symmetric");
        } else {
            // auto laid the symmetric half out among the others (not refused), and kept the
            // lattice: two planar strips, one panel shape
            let symmetric = candidates.iter().find(|c| c["layout"] == "symmetric").expect("a symmetric candidate");
            assert!(symmetric["refused"].is_null(), "{symmetric}");
            assert_eq!(report["tessellation"]["method"], "lattice");
            assert_eq!(report["panel_types_after"], 1);
        }
    }
}

/// Issue 17, item 4: control points of 1e300 and 1e308 mm (finite, but their distances are not)
/// once reached the grid and the span search as NaN; they are refused by name (exit 2) with every
/// layout, as is a net of 1e153 mm (found by the `nurbs_structured` fuzz target: its panels' edges
/// overflowed, every layout "left broken", exit 1): beyond 1e12 mm, as for a mesh vertex.
#[test]
fn control_points_whose_extent_overflows_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for scale in [1e300, 1e308, 3.6e153, 2e12] {
        let points: Vec<Vec<[f64; 3]>> = (0..3)
            .map(|i| (0..3).map(|j| [scale * (i as f64 - 1.0), scale * (j as f64 - 1.0), 0.0]).collect())
            .collect();
        let doc = serde_json::json!({"type": "nurbs_surface", "degree_u": 2, "degree_v": 2,
            "knots_u": [0, 0, 0, 1, 1, 1], "knots_v": [0, 0, 0, 1, 1, 1], "control_points": points});
        let file = dir.path().join(format!("huge-{scale:e}.json"));
        std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
        for layout in ["grid", "lattice", "delaunay", "chebyshev", "sides", "auto"] {
            let out = dir.path().join("out");
            let o =
                tessera(&["panelize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--layout", layout], None);
            assert_eq!(o.status.code(), Some(2), "{scale:e} {layout}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(
                e.contains("control_points[0][0]: the control point lies") && e.contains("--units"),
                "{scale:e}: {e}"
            );
        }
    }
}

/// Issue 17, item 13: a mesh at 1e306 mm (once `Numeric(NonPositivePivot { index: 1 })` from the
/// flattening) is refused by name, the vertex and the units hint given.
#[test]
fn a_mesh_too_far_from_the_origin_is_refused_with_the_vertex_named() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("far.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1e306 0 0\nv 0 1e306 0\nv 1e306 1e306 1\nf 1 2 3\nf 2 4 3\n").unwrap();
    for command in ["panelize", "info"] {
        let mut args = vec![command, obj.to_str().unwrap()];
        if command == "panelize" {
            args.extend(["-o", dir.path().to_str().unwrap()]);
        }
        let o = tessera(&args, None);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{command}: {err}");
        assert!(err.contains("far.obj") && err.contains("vertex 2") && err.contains("--units"), "{command}: {err}");
        assert!(!err.contains("Pivot"), "{err}");
    }
}

/// Issue 20, item 9: a folder as input points to `batch`; a `.glb` of junk says it is not a GLB.
#[test]
fn a_folder_or_a_junk_glb_as_input_says_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = tessera(&["panelize", dir.path().to_str().unwrap(), "-o", out.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("this is a folder") && stderr(&o).contains("tessera batch"), "{}", stderr(&o));
    let junk = dir.path().join("junk.glb");
    std::fs::write(&junk, [0x89u8, 0x50, 0x4e, 0x47, 0, 1, 2, 3]).unwrap();
    let o = tessera(&["info", junk.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a binary glTF (GLB)") && stderr(&o).contains("89 50 4e 47"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("JSON"), "{}", stderr(&o));
}

/// Issue 20, item 9: report.json says which tessera wrote it and with which options.
#[test]
fn the_report_records_the_version_and_the_options_in_effect() {
    let dir = tempfile::tempdir().unwrap();
    let report = panelize(&fixture("saddle.json"), dir.path(), &["--tolerance", "2", "--max-deviation", "7"], None);
    assert_eq!(report["tessera_version"], env!("CARGO_PKG_VERSION"));
    let o = &report["options"];
    assert_eq!(o["tolerance_mm"], 2.0, "{o}");
    assert_eq!(o["congruence"]["max_deviation_mm"], 7.0, "{o}");
    assert_eq!(o["method"], "congruence", "{o}");
}

/// Issue 20, item 9: the heat maps' scales can be fixed (so runs compare by colour), and the
/// deviation map's top is the budget by default (red is at the budget); a bad top is refused.
#[test]
fn heat_map_scales_are_fixed_by_the_budget_or_by_the_user() {
    let dir = tempfile::tempdir().unwrap();
    let quiet = ["--no-schedule", "--no-charts", "--no-placement", "--no-cut", "--no-obj", "--no-csv"];
    let top = |r: &Value, key: &str| r["heat_maps"][key]["limits"][7].as_f64().unwrap();
    let r = panelize(&fixture("saddle.json"), &dir.path().join("a"), &quiet, None);
    assert_eq!(top(&r, "deviation_mm"), r["max_deviation_mm"].as_f64().unwrap(), "the budget tops the scale");
    assert_eq!(r["heat_maps"]["deviation_mm"]["above_top"], 0);
    let own_kink = top(&r, "kink_deg");
    let fixed = [&quiet[..], &["--heat-kink-max", "0.5", "--heat-deviation-max", "25"]].concat();
    let r = panelize(&fixture("saddle.json"), &dir.path().join("b"), &fixed, None);
    assert_eq!((top(&r, "kink_deg"), top(&r, "deviation_mm")), (0.5, 25.0));
    // kinks above the fixed top are counted, and the top group says it holds them
    assert!(own_kink > 0.5, "{own_kink}");
    assert!(r["heat_maps"]["kink_deg"]["above_top"].as_u64().unwrap() > 0);
    let m = tessera::io::import::gltf::read_gltf_file(&dir.path().join("b/kink.glb"), 1e-3).unwrap();
    assert!(m.groups.iter().any(|g| g.ends_with("deg and above")), "{:?}", m.groups);
    for bad in [["--heat-kink-max", "0"], ["--heat-deviation-max", "-1"]] {
        let o = tessera(
            &[&["panelize", fixture("saddle.json").to_str().unwrap(), "-o", "/tmp/never"][..], &bad[..]].concat(),
            None,
        );
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(bad[0]), "{}", stderr(&o));
    }
}
