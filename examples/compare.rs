//! Times the work that `scripts/compare_python.py` times in Python, on the same inputs, and prints
//! the timings as JSON (seconds: the best and the median of 5 runs after one untimed run, 21 runs
//! for the reads, which take milliseconds; the Python side does the same):
//!
//! ```text
//! cargo run --release --example compare -- OUT_DIR
//! ```
//!
//! It writes into OUT_DIR the shared inputs (`mesh.obj`, `mesh.glb`: the roof fixture
//! retriangulated at 150 mm; `points.csv`: its (u, v) points; `keys.csv`: its panels' sorted edges)
//! and `rust.json`. Stages: reading the OBJ and the GLB; a Delaunay triangulation of the points
//! (spade); 100 relaxation iterations on the mesh (tessera's, on the surface); first-fit binning
//! of the keys at 1 mm.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use serde_json::json;
use spade::{DelaunayTriangulation, Point2, Triangulation};
use tessera::geometry::cut::CutMode;
use tessera::geometry::LengthUnit;
use tessera::io::export::gltf::{write_glb, Group};
use tessera::io::import::gltf::read_gltf_file;
use tessera::io::import::obj::read_obj_file;
use tessera::optimise::{relax, RelaxOptions};
use tessera::panels::{bin, panel_key};
use tessera::pipeline::{load_design, tessellate, PanelizeOptions};
use tessera::tessellation::{Density, GridOptions};

/// The allocator the tessera binary uses, so that the timings are the binary's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The shortest and the median of `repeat` runs of `f`, after one untimed run (the first in a
/// process pays for its memory's first touch), and the last run's result.
fn best<T>(repeat: usize, mut f: impl FnMut() -> T) -> (Timing, T) {
    std::hint::black_box(f());
    let mut out = None;
    let mut times = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let t = Instant::now();
        let r = f();
        times.push(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    times.sort_by(f64::total_cmp);
    (Timing { best: times[0], median: times[times.len() / 2] }, out.expect("repeat >= 1"))
}

/// Seconds.
struct Timing {
    best: f64,
    median: f64,
}

fn main() -> anyhow::Result<()> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/compare".into()));
    std::fs::create_dir_all(&out)?;
    let roof = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/roof.obj");
    let design = load_design(&roof, LengthUnit::Mm, 0, CutMode::None)?;
    let options = PanelizeOptions {
        grid: GridOptions { density: Density::EdgeLength { mm: 150.0 }, ..Default::default() },
        ..Default::default()
    };
    let mesh = tessellate(&design, &options)?.mesh;
    // shared inputs
    let obj = out.join("mesh.obj");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&obj)?);
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for f in &mesh.faces {
        writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
    }
    drop(w);
    let glb = out.join("mesh.glb");
    let group = Group {
        name: "mesh".into(),
        colour: [0.7, 0.7, 0.7],
        faces: (0..mesh.faces.len() as u32).collect(),
        extras: json!({}),
    };
    write_glb(&glb, &mesh, &[group], &json!({}))?;
    let uvs = mesh.uvs.clone().unwrap_or_default();
    let mut w = std::io::BufWriter::new(std::fs::File::create(out.join("points.csv"))?);
    for p in &uvs {
        writeln!(w, "{},{}", p.x, p.y)?;
    }
    drop(w);
    let keys: Vec<_> = (0..mesh.faces.len()).map(|f| panel_key(mesh.triangle(f))).collect();
    let mut w = std::io::BufWriter::new(std::fs::File::create(out.join("keys.csv"))?);
    for k in &keys {
        writeln!(w, "{},{},{}", k[0], k[1], k[2])?;
    }
    drop(w);

    // the reads take milliseconds, and this machine's noise (a busy neighbour, a wake-up)
    // lasts as long: more runs give their best and median a steady footing
    let (repeat, repeat_read) = (5, 21);
    let (t_obj, m) = best(repeat_read, || read_obj_file(&obj, LengthUnit::Mm, 1e-3).map(|m| m.mesh.faces.len()));
    let (t_glb, g) = best(repeat_read, || read_gltf_file(&glb, 1e-3).map(|m| m.mesh.faces.len()));
    let (t_delaunay, tri) = best(repeat, || {
        let pts: Vec<Point2<f64>> = uvs.iter().map(|p| Point2::new(p.x, p.y)).collect();
        DelaunayTriangulation::<Point2<f64>>::bulk_load(pts).map(|t| t.num_inner_faces())
    });
    let topo = mesh.topology();
    let iterations = 100;
    let (t_relax, _) = best(repeat, || {
        let mut m = mesh.clone();
        let o = RelaxOptions { max_iterations: iterations, residual_tolerance: 0.0, ..Default::default() };
        relax(&mut m, &topo, design.surface(), &o, &mut |_, _| {}).map(|r| r.iterations)
    });
    let (t_bin, types) = best(repeat, || bin(&keys, 1.0).map(|b| b.type_count()));
    let report = json!({
        "repeat": repeat, "repeat_read": repeat_read,
        "triangles": mesh.faces.len(),
        "vertices": mesh.vertex_count(),
        "read_obj_s": t_obj.best, "read_obj_median_s": t_obj.median, "obj_triangles": m?,
        "read_glb_s": t_glb.best, "read_glb_median_s": t_glb.median, "glb_triangles": g?,
        "delaunay_s": t_delaunay.best, "delaunay_median_s": t_delaunay.median, "delaunay_triangles": tri?,
        "relax_iterations": iterations, "relax_s": t_relax.best, "relax_median_s": t_relax.median,
        "bin_s": t_bin.best, "bin_median_s": t_bin.median, "types": types?,
    });
    std::fs::write(out.join("rust.json"), serde_json::to_vec_pretty(&report)?)?;
    println!("{report}");
    Ok(())
}
