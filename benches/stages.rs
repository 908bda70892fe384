//! Per-stage benchmarks on the saddle fixture at three sizes: the default density (~1.5k
//! triangles), ~100k and ~1M triangles.
//!
//! ```text
//! cargo bench --bench stages
//! ```
//!
//! `relax` and `release` are measured per iteration (`release` also pays its one factorisation,
//! so it is measured as factorisation + 5 local–global steps).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use std::hint::black_box;
use tessera::geometry::shapes;
use tessera::optimise::{relax, release, RelaxOptions, ReleaseOptions};
use tessera::panels::PanelLayout;
use tessera::tessellation::{grid, Density, GridOptions};

fn sizes() -> Vec<(&'static str, GridOptions)> {
    vec![
        ("1.5k", GridOptions::default()),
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
            b.iter_batched(|| mesh.clone(), |m| PanelLayout::build(m, 1.0).unwrap(), BatchSize::LargeInput)
        });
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

criterion_group!(benches, stages, frame);
criterion_main!(benches);
