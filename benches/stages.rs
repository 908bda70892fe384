//! Per-stage benchmarks on the saddle fixture at four sizes: the default density (~1.5k
//! triangles), ~10k, ~100k and ~1M triangles; the export (GLB and OBJ of the panel layout, in
//! memory) at each; and the mesh-input stages (OBJ read, flattening, Delaunay retriangulation)
//! on the grid written as an OBJ, at ~10k and ~100k triangles (and closest-point queries on it).
//!
//! ```text
//! cargo bench --bench stages
//! ```
//!
//! `relax` and `release` are measured per iteration (`release` also pays its one factorisation,
//! so it is measured as factorisation + 5 local–global steps).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use serde_json::json;
use std::hint::black_box;
use tessera::geometry::{shapes, LengthUnit, MeshSurface, ReferenceSurface};
use tessera::io::export::gltf::{glb_bytes, Group};
use tessera::io::export::obj::{write_mesh_obj, write_obj, ObjFrame};
use tessera::io::import::obj::read_obj;
use tessera::optimise::{congruence, relax, release, CongruenceOptions, RelaxOptions, ReleaseOptions};
use tessera::panels::{Handedness, PanelLayout};
use tessera::tessellation::{delaunay, grid, DelaunayOptions, Density, GridOptions};

fn sizes() -> Vec<(&'static str, GridOptions)> {
    vec![
        ("1.5k", GridOptions::default()),
        ("10k", GridOptions { density: Density::Grid { u: 71, v: 71 }, ..Default::default() }),
        ("100k", GridOptions { density: Density::Grid { u: 224, v: 224 }, ..Default::default() }),
        ("1M", GridOptions { density: Density::Grid { u: 707, v: 707 }, ..Default::default() }),
    ]
}

fn stages(c: &mut Criterion) {
    let s = shapes::saddle();
    for (name, opts) in sizes() {
        let mesh = grid(&s, &opts).unwrap();
        let topo = mesh.topology();
        let mut g = c.benchmark_group(format!("stages/{name}"));
        g.sample_size(10);
        g.bench_function("tessellate", |b| b.iter(|| black_box(grid(&s, &opts).unwrap())));
        g.bench_function("topology", |b| b.iter(|| black_box(mesh.topology())));
        let one = RelaxOptions { max_iterations: 1, ..Default::default() };
        g.bench_function("relax_iteration", |b| {
            b.iter_batched(
                || mesh.clone(),
                |mut m| relax(&mut m, &topo, &s, &one, &mut |_, _| {}).unwrap(),
                BatchSize::LargeInput,
            )
        });
        let five = ReleaseOptions { max_iterations: 5, polish_iterations: 0, ..Default::default() };
        g.bench_function("release_factorise_plus_5_iterations", |b| {
            b.iter_batched(
                || mesh.clone(),
                |mut m| release(&mut m, &topo, &s, &five, &mut |_, _| {}).unwrap(),
                BatchSize::LargeInput,
            )
        });
        g.bench_function("bin_mother_map", |b| {
            b.iter_batched(
                || mesh.clone(),
                |m| PanelLayout::build(m, 1.0, Handedness::Same).unwrap(),
                BatchSize::LargeInput,
            )
        });
        let layout = PanelLayout::build(mesh.clone(), 1.0, Handedness::Same).unwrap();
        let groups: Vec<Group> = (0..layout.types.len())
            .map(|t| Group { name: format!("T{t}"), colour: [0.5, 0.5, 0.5], faces: Vec::new(), extras: json!({}) })
            .collect();
        let groups = layout.panel_type.iter().enumerate().fold(groups, |mut g, (f, t)| {
            g[*t as usize].faces.push(f as u32);
            g
        });
        g.bench_function("export_glb_and_obj", |b| {
            b.iter(|| {
                let glb = glb_bytes(&layout.mesh, &groups, &json!({})).unwrap();
                let mut obj = Vec::new();
                write_obj(&layout, ObjFrame::default(), "panels.mtl", &mut obj).unwrap();
                black_box((glb.len(), obj.len()))
            })
        });
        if mesh.faces.len() <= 200_000 {
            let mut text = Vec::new();
            write_mesh_obj(&mesh, &[], &vec![0; mesh.faces.len()], LengthUnit::Mm, &mut text).unwrap();
            let path = std::path::Path::new("bench.obj");
            g.bench_function("mesh_read_obj", |b| {
                b.iter(|| black_box(read_obj(std::io::Cursor::new(&text), path, LengthUnit::Mm, 0.01).unwrap()))
            });
            let source = read_obj(std::io::Cursor::new(&text), path, LengthUnit::Mm, 0.01).unwrap().mesh;
            g.bench_function("mesh_flatten", |b| b.iter(|| black_box(MeshSurface::new(source.clone()).unwrap())));
            let surface = MeshSurface::new(source.clone()).unwrap();
            let region = surface.region().unwrap().clone();
            // about as many panels as the source has triangles
            let edge = (2.0 * region.area() / (3f64.sqrt() * source.faces.len() as f64 / 2.0)).sqrt();
            let o = DelaunayOptions { edge_length_mm: edge, ..Default::default() };
            g.bench_function("mesh_retriangulate", |b| b.iter(|| black_box(delaunay(&surface, &region, &o).unwrap())));
            // closest points of 1,000 points 5 mm off the surface (the solvers' budget checks)
            let step = (source.positions.len() / 1000).max(1);
            let queries: Vec<_> = (0..source.positions.len())
                .step_by(step)
                .map(|i| {
                    let uv = surface.source_uvs()[i];
                    let (p, du, dv) = surface.jacobian(uv);
                    (p + 5.0 * du.cross(dv).normalize(), uv)
                })
                .collect();
            g.bench_function("mesh_closest_point_1000", |b| {
                b.iter(|| {
                    for (p, uv) in &queries {
                        black_box(surface.closest_point(*p, Some(*uv)));
                    }
                })
            });
        }
        g.finish();
    }
}

fn frame(c: &mut Criterion) {
    use tessera::analysis::frame::{frame_from_mesh, solve_frame, FrameOptions};
    let s = shapes::saddle();
    // 182 × 182 quads: 33k nodes, ~100k members
    let mesh = grid(&s, &GridOptions { density: Density::Grid { u: 182, v: 182 }, ..Default::default() }).unwrap();
    let topo = mesh.topology();
    let model = frame_from_mesh(&mesh, &topo, &FrameOptions::default());
    let mut g = c.benchmark_group(format!("frame/{}_members", topo.edges.len()));
    g.sample_size(10);
    g.bench_function("assemble_and_solve", |b| b.iter(|| black_box(solve_frame(&model).unwrap())));
    g.finish();
}

/// The congruence method's two solves at 1.5k, 10k and 100k triangles, one start and one cover
/// trial each: the local–global solve (factorisation + 5 steps, no matching) and 5 matching steps
/// after one local–global step (each matching step: up to 50 conjugate-gradient iterations).
fn congruence_stages(c: &mut Criterion) {
    let s = shapes::saddle();
    for (name, opts) in sizes().into_iter().take(3) {
        let mesh = grid(&s, &opts).unwrap();
        let topo = mesh.topology();
        let mut g = c.benchmark_group(format!("congruence/{name}"));
        g.sample_size(10);
        let base = CongruenceOptions { radii: vec![2.0], pair_radii: vec![], rounds: 1, ..Default::default() };
        let local_global = CongruenceOptions { iterations: 5, polish_iterations: 0, ..base.clone() };
        g.bench_function("local_global_factorise_plus_5_steps", |b| {
            b.iter(|| black_box(congruence(&[&mesh], &topo, &s, &local_global, &mut |_, _, _| {}).unwrap()))
        });
        let matching = CongruenceOptions { iterations: 1, polish_iterations: 5, matching_rounds: 1, ..base };
        g.bench_function("matching_5_steps", |b| {
            b.iter(|| black_box(congruence(&[&mesh], &topo, &s, &matching, &mut |_, _, _| {}).unwrap()))
        });
        g.finish();
    }
}

/// The symmetry search (`geometry::symmetry::detect` at 5 mm) on a tiny bicubic bowl of 4 m (four
/// mirrors and a 4-fold rotation: the fuzz targets' kind of design), on the saddle (none) and on
/// the dome fixture and the Williams designer's mesh (one mirror each).
fn symmetry(c: &mut Criterion) {
    use glam::DVec3;
    use tessera::geometry::{symmetry, NurbsSurface};
    let knots = vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 2.0];
    let net: Vec<Vec<DVec3>> = (0..5)
        .map(|i| {
            (0..5)
                .map(|j| {
                    let (x, y) = (f64::from(i), f64::from(j));
                    DVec3::new(x * 1000.0, y * 1000.0, ((x - 2.0).powi(2) + (y - 2.0).powi(2)) * 60.0)
                })
                .collect()
        })
        .collect();
    let bowl = NurbsSurface::new(3, 3, knots.clone(), knots, &net, None).unwrap();
    let williams = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/williams_mesh.obj");
    let williams =
        read_obj(std::fs::File::open(&williams).map(std::io::BufReader::new).unwrap(), &williams, LengthUnit::Mm, 0.01)
            .unwrap()
            .mesh;
    let williams = MeshSurface::new(williams).unwrap();
    let mut g = c.benchmark_group("symmetry");
    g.sample_size(10);
    let designs: [(&str, &dyn ReferenceSurface); 4] =
        [("bowl_4m", &bowl), ("saddle", &shapes::saddle()), ("dome", &shapes::dome()), ("williams_mesh", &williams)];
    for (name, surface) in designs {
        g.bench_function(name, |b| b.iter(|| black_box(symmetry::detect(surface, 5.0))));
    }
    g.finish();
}

criterion_group!(benches, stages, frame, congruence_stages, symmetry);
criterion_main!(benches);
