//! The output folder as a unit (issue 17, item 10): a killed or interrupted run leaves the
//! previous complete set or the new one, never a mix; no temporary folder outlives the next run's
//! start; nothing stale is left beside a new set; the user's own files stay.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

fn tessera() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
}

fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect()
}

/// The two sets the runs alternate between: (flags, what the folder then holds besides the
/// user's file). They differ in files (a GLB or not) and in content (the tolerance).
fn variants() -> [Vec<&'static str>; 2] {
    [vec!["--tolerance", "1"], vec!["--tolerance", "3", "--no-glb", "--no-charts"]]
}

/// A short run on the saddle into `out`.
fn args(out: &Path, flags: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = vec!["panelize".into(), fixture("saddle.json").display().to_string(), "-o".into()];
    a.push(out.display().to_string());
    a.extend(["--edge-length", "1000", "--no-heat-maps"].map(String::from));
    a.extend(flags.iter().map(|f| f.to_string()));
    a
}

/// Which variant the folder holds, checked for consistency: the report's tolerance and type
/// count agree with types.csv, and the files are exactly that variant's.
fn which_set(out: &Path, sets: &[BTreeSet<String>; 2]) -> usize {
    let report: Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let tolerance = report["tolerance_mm"].as_f64().unwrap();
    let k = if tolerance == 1.0 { 0 } else { 1 };
    assert_eq!(names(out), sets[k], "the folder holds exactly the files of one set");
    let types = std::fs::read_to_string(out.join("types.csv")).unwrap().lines().count() - 1;
    assert_eq!(types as u64, report["panel_types_after"].as_u64().unwrap(), "types.csv and report.json agree");
    k
}

#[test]
fn a_killed_run_leaves_the_previous_set_or_the_new_one_and_nothing_else() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("my-notes.txt"), "mine").unwrap();
    // each variant once, to learn its files and how long a run takes
    let mut sets: [BTreeSet<String>; 2] = Default::default();
    let mut longest = Duration::ZERO;
    for (k, flags) in variants().iter().enumerate() {
        let t = Instant::now();
        let o = tessera().args(args(&out, flags)).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        longest = longest.max(t.elapsed());
        sets[k] = names(&out);
        assert!(sets[k].contains("my-notes.txt"), "the user's file stays");
    }
    assert!(sets[0].contains("panels.glb") && !sets[1].contains("panels.glb"), "no stale GLB: {:?}", sets[1]);
    assert_eq!(which_set(&out, &sets), 1);
    // kill runs at moments spread over a whole run, the export included
    let mut current = 1;
    let mut killed = 0;
    for i in 0..12 {
        let k = i % 2;
        let at = longest.mul_f64(0.1 + 0.09 * i as f64);
        let mut child =
            tessera().args(args(&out, &variants()[k])).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        std::thread::sleep(at);
        let _ = child.kill();
        let status = child.wait().unwrap();
        let now = which_set(&out, &sets);
        if status.success() {
            assert_eq!(now, k, "a finished run leaves its own set");
        } else {
            killed += 1;
            assert!(now == current || now == k, "killed after {at:?}: the previous set or the new one");
        }
        current = now;
        assert_eq!(std::fs::read_to_string(out.join("my-notes.txt")).unwrap(), "mine");
    }
    // the next run cleans up whatever the killed ones left beside the folder, before it runs
    let mut child =
        tessera().args(args(&out, &variants()[0])).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let started = Instant::now();
    let mut clean_while_running = false;
    while child.try_wait().unwrap().is_none() {
        let beside: Vec<String> = names(root.path()).into_iter().filter(|n| n != "out").collect();
        if beside.iter().all(|n| n.ends_with(&format!("-{}", child.id()))) {
            clean_while_running = true;
        }
        std::thread::sleep(Duration::from_millis(20));
        assert!(started.elapsed() < Duration::from_secs(120));
    }
    assert!(clean_while_running, "the dead runs' folders are gone once the next run has started");
    assert_eq!(names(root.path()), BTreeSet::from(["out".to_string()]));
    assert_eq!(which_set(&out, &sets), 0);
    assert!(killed >= 6, "most runs were killed before they ended ({killed} of 12)");
}

#[test]
fn ctrl_c_stops_with_130_and_keeps_the_previous_set() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let flags = variants();
    let o = tessera().args(args(&out, &flags[1])).output().unwrap();
    assert!(o.status.success());
    let before = names(&out);
    let report = std::fs::read(out.join("report.json")).unwrap();
    // a run long enough to be interrupted in the middle
    let roof = fixture("roof.obj");
    let long = ["panelize", roof.to_str().unwrap(), "-o", out.to_str().unwrap(), "--edge-length", "500"];
    let child = tessera().args(long).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let k = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted") && err.contains("previous"), "{err}");
    assert_eq!(names(&out), before);
    assert_eq!(std::fs::read(out.join("report.json")).unwrap(), report);
    assert_eq!(names(root.path()), BTreeSet::from(["out".to_string()]), "no staging folder left");
}

#[test]
fn a_folder_holding_folders_tessera_did_not_write_is_refused_before_the_run() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("project");
    std::fs::create_dir_all(out.join("src")).unwrap();
    std::fs::write(out.join("src/design.txt"), "mine").unwrap();
    let o = tessera().args(args(&out, &[])).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("project") && err.contains("(src)") && err.contains("did not write"), "{err}");
    assert_eq!(names(&out), BTreeSet::from(["src".to_string()]));
    // the folders of tessera's own sets (a multi-surface run's surface-K) are replaceable
    let own = root.path().join("own");
    std::fs::create_dir_all(own.join("surface-1")).unwrap();
    std::fs::write(own.join("surface-1/report.json"), "{}").unwrap();
    let o = tessera().args(args(&own, &[])).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!own.join("surface-1").exists(), "a stale set of an earlier run is not left beside the new one");
}
