//! The bodies of tessera's fuzz targets (`fuzz_targets/*.rs` call one each), kept here so that
//! every target is one function of bytes: a crash is a panic, an abort or a hang in tessera,
//! never in this harness. Each reader must answer any input with a mesh or surface that is
//! sound, or with an error that names the input.
//!
//! Byte-level targets (`obj`, `glb`, `gltf`, `nurbs_json`, `cad_json`, `config_toml`) hand the
//! bytes to a reader as they are; the structure-aware ones (`gltf_structured`,
//! `nurbs_structured`) build a well-formed document from the bytes (with [`arbitrary`]) whose
//! numbers, counts, strides, indices and node graphs are hostile, so the search spends its time
//! past the parsers; `pipeline` runs the whole method on tiny designs.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use arbitrary::{Arbitrary, Unstructured};
use serde_json::{json, Value};
use tessera::geometry::cut::CutMode;
use tessera::geometry::{LengthUnit, Mesh};
use tessera::pipeline::{self, Design, InputInfo, Layout, Method, NoProgress, PanelizeOptions};
use tessera::tessellation::Density;

/// The name every input goes by: errors must name it.
const NAME: &str = "fuzz-input";

/// A folder of this process for the inputs that must be files (external glTF buffers are looked
/// up beside the file; the pipeline reads designs by path).
fn scratch() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().expect("a scratch folder")).path()
}

fn input_path(extension: &str) -> PathBuf {
    scratch().join(format!("{NAME}.{extension}"))
}

/// An error must say which file it is about.
fn names_the_input(error: &dyn std::fmt::Display) {
    let text = error.to_string();
    assert!(text.contains(NAME), "an error that does not name the file: {text}");
}

/// A mesh a reader returns: indices in range, coordinates finite, no triangle repeating a corner.
fn check_mesh(mesh: &Mesh) {
    let n = mesh.positions.len();
    assert!(mesh.positions.iter().all(|p| p.is_finite()), "a coordinate is not finite");
    for f in &mesh.faces {
        assert!(f.iter().all(|&v| (v as usize) < n), "a face {f:?} indexes past {n} vertices");
        assert!(f[0] != f[1] && f[1] != f[2] && f[0] != f[2], "a face {f:?} repeats a corner");
    }
}

pub fn obj(data: &[u8]) {
    let path = Path::new("fuzz-input.obj");
    match tessera::io::import::obj::read_obj(data, path, LengthUnit::Mm, 1e-3) {
        Ok(m) => check_mesh(&m.mesh),
        Err(e) => names_the_input(&e),
    }
}

pub fn ply(data: &[u8]) {
    let path = Path::new("fuzz-input.ply");
    match tessera::io::import::ply::read_ply(data, path, LengthUnit::Mm, 1e-3) {
        Ok(m) => check_mesh(&m.mesh),
        Err(e) => names_the_input(&e),
    }
}

fn gltf_bytes(data: &[u8], extension: &str) {
    let path = input_path(extension);
    match tessera::io::import::gltf::read_gltf(data, &path, 1e-3) {
        Ok(m) => check_mesh(&m.mesh),
        Err(e) => names_the_input(&e),
    }
}

pub fn glb(data: &[u8]) {
    gltf_bytes(data, "glb");
}

pub fn gltf(data: &[u8]) {
    gltf_bytes(data, "gltf");
}

fn nurbs_bytes(data: &[u8], path: &Path) {
    match tessera::io::import::read_nurbs_json(data, path, LengthUnit::Mm) {
        Ok(document) => {
            for s in &document.surfaces {
                let (lo, hi) = s.surface.domain();
                let p = s.surface.point((lo + hi) * 0.5);
                let _ = s.surface.closest_point(p, None);
            }
        }
        Err(e) => names_the_input(&e),
    }
}

pub fn nurbs_json(data: &[u8]) {
    nurbs_bytes(data, Path::new("fuzz-input.json"));
}

pub fn cad_json(data: &[u8]) {
    nurbs_bytes(data, Path::new("fuzz-input.cad.json"));
}

pub fn config_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Err(e) = pipeline::parse_config(text, Path::new("fuzz-input.toml")) {
        names_the_input(&e);
    }
}

// ---------------------------------------------------------------------------------------------
// structure-aware glTF

/// A number as a hostile file would hold it: small, large, huge, tiny, or at the edges of f64.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Num {
    Small(i8),
    Int(i32),
    Scaled(i16, u8),
    Edge(u8),
}

impl Num {
    fn value(self) -> f64 {
        match self {
            Num::Small(v) => f64::from(v),
            Num::Int(v) => f64::from(v),
            Num::Scaled(m, e) => f64::from(m) * 10f64.powi(i32::from(e % 64) - 32),
            Num::Edge(k) => {
                [1e308, -1e308, 1.7e308, 1e-308, 5e-324, 1e300, -1e300, 1e154, 3e38, 0.0, -0.0, 1e16][k as usize % 12]
            }
        }
    }
}

/// A count or offset: small most of the time, sometimes huge.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Count {
    Small(u8),
    Mid(u16),
    Big(u32),
    Power(u8),
}

impl Count {
    fn value(self) -> u64 {
        match self {
            Count::Small(v) => u64::from(v),
            Count::Mid(v) => u64::from(v),
            Count::Big(v) => u64::from(v),
            Count::Power(p) => 1u64 << (p % 40),
        }
    }
}

#[derive(Arbitrary, Debug)]
struct NodeSpec {
    mesh: Option<u8>,
    children: Vec<u8>,
    matrix: Option<[Num; 16]>,
    translation: Option<[Num; 3]>,
    scale: Option<[Num; 3]>,
}

#[derive(Arbitrary, Debug)]
struct PrimitiveSpec {
    position: u8,
    indices: Option<u8>,
    mode: Option<u8>,
}

#[derive(Arbitrary, Debug)]
struct SparseSpec {
    count: Count,
    indices_view: u8,
    indices_offset: Count,
    indices_component: u8,
    values_view: u8,
    values_offset: Count,
}

#[derive(Arbitrary, Debug)]
struct AccessorSpec {
    view: Option<u8>,
    offset: Count,
    component: u8,
    kind: u8,
    count: Count,
    normalized: bool,
    sparse: Option<SparseSpec>,
    bounds: Option<([Num; 3], [Num; 3])>,
}

#[derive(Arbitrary, Debug)]
struct ViewSpec {
    buffer: u8,
    offset: Count,
    length: Count,
    stride: Option<u8>,
}

#[derive(Arbitrary, Debug)]
struct GltfSpec {
    scene: Vec<u8>,
    nodes: Vec<NodeSpec>,
    meshes: Vec<Vec<PrimitiveSpec>>,
    accessors: Vec<AccessorSpec>,
    views: Vec<ViewSpec>,
    buffer_length: Count,
    extra_buffer: Option<(Count, bool)>,
    blob: Vec<u8>,
}

const COMPONENTS: [u64; 7] = [5120, 5121, 5122, 5123, 5125, 5126, 5124];
const KINDS: [&str; 6] = ["SCALAR", "VEC2", "VEC3", "VEC4", "MAT4", "MAT2"];

fn capped<T>(v: &[T], n: usize) -> &[T] {
    &v[..v.len().min(n)]
}

impl GltfSpec {
    fn document(&self) -> Value {
        let nodes: Vec<Value> = capped(&self.nodes, 48)
            .iter()
            .map(|n| {
                let mut node = json!({});
                if let Some(m) = n.mesh {
                    node["mesh"] = json!(m % 6);
                }
                if !n.children.is_empty() {
                    node["children"] = json!(capped(&n.children, 6).iter().map(|c| c % 50).collect::<Vec<_>>());
                }
                if let Some(m) = n.matrix {
                    node["matrix"] = json!(m.map(Num::value));
                }
                if let Some(t) = n.translation {
                    node["translation"] = json!(t.map(Num::value));
                }
                if let Some(s) = n.scale {
                    node["scale"] = json!(s.map(Num::value));
                }
                node
            })
            .collect();
        let meshes: Vec<Value> = capped(&self.meshes, 5)
            .iter()
            .map(|prims| {
                let p: Vec<Value> = capped(prims, 4)
                    .iter()
                    .map(|p| {
                        let mut prim = json!({ "attributes": { "POSITION": p.position % 10 } });
                        if let Some(i) = p.indices {
                            prim["indices"] = json!(i % 10);
                        }
                        if let Some(m) = p.mode {
                            prim["mode"] = json!(m % 8);
                        }
                        prim
                    })
                    .collect();
                json!({ "primitives": p })
            })
            .collect();
        let accessors: Vec<Value> = capped(&self.accessors, 8)
            .iter()
            .map(|a| {
                let mut acc = json!({
                    "componentType": COMPONENTS[a.component as usize % COMPONENTS.len()],
                    "type": KINDS[a.kind as usize % KINDS.len()],
                    "count": a.count.value(),
                });
                if let Some(v) = a.view {
                    acc["bufferView"] = json!(v % 7);
                    acc["byteOffset"] = json!(a.offset.value());
                }
                if a.normalized {
                    acc["normalized"] = json!(true);
                }
                if let Some((lo, hi)) = a.bounds {
                    acc["min"] = json!(lo.map(Num::value));
                    acc["max"] = json!(hi.map(Num::value));
                }
                if let Some(s) = &a.sparse {
                    let index_type = [5121u64, 5123, 5125, 5126][s.indices_component as usize % 4];
                    acc["sparse"] = json!({
                        "count": s.count.value(),
                        "indices": {
                            "bufferView": s.indices_view % 7,
                            "byteOffset": s.indices_offset.value(),
                            "componentType": index_type,
                        },
                        "values": { "bufferView": s.values_view % 7, "byteOffset": s.values_offset.value() },
                    });
                }
                acc
            })
            .collect();
        let views: Vec<Value> = capped(&self.views, 6)
            .iter()
            .map(|v| {
                let mut view = json!({
                    "buffer": v.buffer % 3,
                    "byteOffset": v.offset.value(),
                    "byteLength": v.length.value(),
                });
                if let Some(s) = v.stride {
                    view["byteStride"] = json!(s);
                }
                view
            })
            .collect();
        let mut buffers = vec![json!({ "byteLength": self.buffer_length.value() })];
        if let Some((len, external)) = self.extra_buffer {
            // an external buffer that is missing, or one that escapes the file's folder
            let uri = if external { "missing.bin" } else { "../outside.bin" };
            buffers.push(json!({ "byteLength": len.value(), "uri": uri }));
        }
        let scene: Vec<u8> = capped(&self.scene, 4).iter().map(|n| n % 50).collect();
        json!({
            "asset": { "version": "2.0" },
            "scene": 0,
            "scenes": [{ "nodes": scene }],
            "nodes": nodes,
            "meshes": meshes,
            "accessors": accessors,
            "bufferViews": views,
            "buffers": buffers,
        })
    }

    /// The document as a GLB container with the blob as its BIN chunk.
    fn glb(&self) -> Vec<u8> {
        let mut json = serde_json::to_vec(&self.document()).expect("a JSON value serialises");
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = capped(&self.blob, 4096).to_vec();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }
}

pub fn gltf_structured(data: &[u8]) {
    let Ok(spec) = GltfSpec::arbitrary(&mut Unstructured::new(data)) else { return };
    glb(&spec.glb());
}

// ---------------------------------------------------------------------------------------------
// structure-aware NURBS JSON, read and laid out

#[derive(Arbitrary, Debug)]
enum KnotSpec {
    ClampedUniform,
    Raw(Vec<Num>),
    Spread(Num, Num),
}

#[derive(Arbitrary, Debug)]
struct NurbsSpec {
    degree_u: u8,
    degree_v: u8,
    count_u: u8,
    count_v: u8,
    knots_u: KnotSpec,
    knots_v: KnotSpec,
    points: Vec<[Num; 3]>,
    weights: Option<Vec<Num>>,
    units: u8,
    geomdl: bool,
    layout: u8,
    edge_divisor: u8,
}

fn knots(spec: &KnotSpec, degree: usize, count: usize) -> Vec<f64> {
    let n = count + degree + 1;
    match spec {
        KnotSpec::ClampedUniform => {
            (0..n).map(|i| (i.saturating_sub(degree) as f64).min(count.saturating_sub(degree) as f64)).collect()
        }
        KnotSpec::Raw(v) => capped(v, 40).iter().map(|k| k.value()).collect(),
        KnotSpec::Spread(lo, hi) => {
            let (lo, hi) = (lo.value(), hi.value());
            (0..n).map(|i| lo + (hi - lo) * (i.saturating_sub(degree).min(count - degree.min(count))) as f64).collect()
        }
    }
}

impl NurbsSpec {
    fn document(&self) -> Value {
        let (du, dv) = (usize::from(self.degree_u % 14), usize::from(self.degree_v % 14));
        let (cu, cv) = (usize::from(self.count_u % 9) + 1, usize::from(self.count_v % 9) + 1);
        let mut points = self.points.iter().cycle().map(|p| p.map(Num::value));
        let grid: Vec<Vec<[f64; 3]>> =
            (0..cu).map(|_| (0..cv).map(|_| points.next().unwrap_or([0.0; 3])).collect()).collect();
        let units = ["mm", "m", "cm", "in", "ft", "parsec"][self.units as usize % 6];
        let (ku, kv) = (knots(&self.knots_u, du, cu), knots(&self.knots_v, dv, cv));
        let weights: Option<Vec<Vec<f64>>> = self.weights.as_ref().map(|w| {
            let mut w = w.iter().cycle().map(|n| n.value());
            (0..cu).map(|_| (0..cv).map(|_| w.next().unwrap_or(1.0)).collect()).collect()
        });
        if self.geomdl {
            let flat: Vec<[f64; 3]> = (0..cv).flat_map(|j| grid.iter().map(move |r| r[j])).collect();
            let mut surface = json!({
                "type": "spline", "rational": weights.is_some(),
                "degree_u": du, "degree_v": dv, "knotvector_u": ku, "knotvector_v": kv,
                "size_u": cu, "size_v": cv, "control_points": { "points": flat },
            });
            if let Some(w) = &weights {
                let flat: Vec<f64> = (0..cv).flat_map(|j| w.iter().map(move |r| r[j])).collect();
                surface["control_points"]["weights"] = json!(flat);
            }
            return json!({ "shape": { "type": "surface", "count": 1, "data": [surface] } });
        }
        let mut doc = json!({
            "name": "fuzz", "units": units, "degree_u": du, "degree_v": dv,
            "knots_u": ku, "knots_v": kv, "control_points": grid,
        });
        if let Some(w) = weights {
            doc["weights"] = json!(w);
        }
        doc
    }
}

/// Options that keep a run on a tiny design short: a handful of panels, few iterations.
fn small_options(layout: u8, method: Method) -> PanelizeOptions {
    let mut o = PanelizeOptions { method, ..PanelizeOptions::default() };
    o.layout = Some(
        [Layout::Auto, Layout::Grid, Layout::Lattice, Layout::Delaunay, Layout::Chebyshev, Layout::Symmetric]
            [layout as usize % 6],
    );
    o.grid.density = Density::EdgeLength { mm: 1.0 }; // set from the design's size below
    o.relax.max_iterations = 30;
    o.release.max_iterations = 60;
    o.congruence.time_limit_s = Some(2.0);
    o
}

/// The largest side (mm) of the design's bounding box, or `None` when it is not finite.
/// (Corner and middle points alone undersize a patch whose domain corners meet.)
fn extent(design: &Design) -> Option<f64> {
    let e = design.extent_mm().max_element();
    (e.is_finite() && e > 0.0).then_some(e)
}

/// Reads `path` as a design and lays it out (and, with `method`, panelises it) at about
/// `1 / (2 + edge_divisor % 6)` of its extent.
fn design_run(path: &Path, layout: u8, edge_divisor: u8, method: Option<Method>, cut: CutMode) {
    let design = match pipeline::load_design(path, LengthUnit::Mm, 0, cut) {
        Ok(d) => d,
        Err(e) => return names_the_input(&e),
    };
    let Some(size) = extent(&design) else { return };
    let mut options = small_options(layout, method.unwrap_or(Method::Congruence));
    options.cut = cut;
    options.grid.density = Density::EdgeLength { mm: size / f64::from(2 + edge_divisor % 6) };
    let result = match method {
        None => pipeline::tessellate(&design, &options).map(|_| ()),
        Some(_) => {
            let input = InputInfo {
                path: path.display().to_string(),
                format: design.format().into(),
                surface: design.name().into(),
                units: "mm".into(),
            };
            pipeline::panelize(&design, &input, &options, &mut NoProgress).map(|_| ())
        }
    };
    if let Err(e) = result {
        // a design the method cannot serve is the input's fault, never an internal failure
        assert!(e.is_user_error(), "an internal failure on a tiny design: {e}");
    }
}

pub fn nurbs_structured(data: &[u8]) {
    let Ok(spec) = NurbsSpec::arbitrary(&mut Unstructured::new(data)) else { return };
    let path = input_path("json");
    std::fs::write(&path, serde_json::to_vec(&spec.document()).expect("a JSON value serialises"))
        .expect("the scratch folder is writable");
    design_run(&path, spec.layout, spec.edge_divisor, None, CutMode::None);
}

// ---------------------------------------------------------------------------------------------
// the whole pipeline on tiny designs

#[derive(Arbitrary, Debug)]
enum TinyDesign {
    /// A bicubic-or-lower net of up to 5 × 5 points on a 1 m grid, heights from the bytes.
    Net { degree: u8, heights: Vec<i8>, size: u8 },
    /// A mesh of up to 40 vertices and 60 triangles with coordinates on a 100 mm grid.
    Mesh { vertices: Vec<(i8, i8, i8)>, faces: Vec<(u8, u8, u8)> },
    /// A closed mesh: a torus (genus 1) or a sphere with poles, `m` × `n` quads (3–10 each, or
    /// fewer where it closes), radii about 2 m, each vertex pushed out by up to ±127 × 10 mm.
    Closed { torus: bool, m: u8, n: u8, bumps: Vec<i8> },
}

/// The OBJ text of a closed torus or sphere of `m` × `n` quads with its vertices pushed out.
fn closed_obj(torus: bool, m: u8, n: u8, bumps: &[i8]) -> String {
    let (m, n) = (usize::from(m % 8) + 3, usize::from(n % 8) + 3);
    let mut bump = bumps.iter().cycle();
    let mut push = |p: [f64; 3], outward: [f64; 3]| {
        let b = f64::from(*bump.next().unwrap_or(&0)) * 10.0;
        [p[0] + b * outward[0], p[1] + b * outward[1], p[2] + b * outward[2]]
    };
    let mut text = String::new();
    let mut faces: Vec<[usize; 3]> = Vec::new();
    let tau = std::f64::consts::TAU;
    if torus {
        for i in 0..m {
            for j in 0..n {
                let (a, b) = (tau * i as f64 / m as f64, tau * j as f64 / n as f64);
                let r = 2_000.0 + 800.0 * b.cos();
                let p = push([r * a.cos(), r * a.sin(), 800.0 * b.sin()], [b.cos() * a.cos(), b.cos() * a.sin(), b.sin()]);
                text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
            }
        }
        let id = |i: usize, j: usize| (i % m) * n + j % n;
        for i in 0..m {
            for j in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    } else {
        // rings 1..n of m vertices between two poles
        let ring = |j: usize| std::f64::consts::PI * j as f64 / (n + 1) as f64;
        for (p, o) in [([0.0, 0.0, 2_000.0], [0.0, 0.0, 1.0]), ([0.0, 0.0, -2_000.0], [0.0, 0.0, -1.0])] {
            let q = push(p, o);
            text += &format!("v {} {} {}\n", q[0], q[1], q[2]);
        }
        for j in 1..=n {
            for i in 0..m {
                let (a, t) = (tau * i as f64 / m as f64, ring(j));
                let o = [t.sin() * a.cos(), t.sin() * a.sin(), t.cos()];
                let q = push([2_000.0 * o[0], 2_000.0 * o[1], 2_000.0 * o[2]], o);
                text += &format!("v {} {} {}\n", q[0], q[1], q[2]);
            }
        }
        let id = |i: usize, j: usize| 2 + (j - 1) * m + i % m;
        for i in 0..m {
            faces.push([0, id(i, 1), id(i + 1, 1)]);
            faces.push([1, id(i + 1, n), id(i, n)]);
            for j in 1..n {
                faces.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
            }
        }
    }
    for [a, b, c] in faces {
        text += &format!("f {} {} {}\n", a + 1, b + 1, c + 1);
    }
    text
}

#[derive(Arbitrary, Debug)]
struct PipelineSpec {
    design: TinyDesign,
    release: bool,
    layout: u8,
    edge_divisor: u8,
    /// `--cut auto`: a closed mesh or one with handles is cut open and welded back.
    cut: bool,
}

pub fn pipeline(data: &[u8]) {
    let Ok(spec) = PipelineSpec::arbitrary(&mut Unstructured::new(data)) else { return };
    let path = match &spec.design {
        TinyDesign::Net { degree, heights, size } => {
            let n = usize::from(size % 4) + 2;
            let d = usize::from(*degree % 3 + 1).min(n - 1);
            let mut h = heights.iter().cycle();
            let grid: Vec<Vec<[f64; 3]>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| [i as f64 * 1_000.0, j as f64 * 1_000.0, f64::from(*h.next().unwrap_or(&0)) * 20.0])
                        .collect()
                })
                .collect();
            let k: Vec<f64> = (0..n + d + 1).map(|i| (i.saturating_sub(d) as f64).min((n - d) as f64)).collect();
            let doc = json!({
                "name": "tiny", "units": "mm", "degree_u": d, "degree_v": d,
                "knots_u": k, "knots_v": k, "control_points": grid,
            });
            let path = input_path("json");
            std::fs::write(&path, doc.to_string()).expect("the scratch folder is writable");
            path
        }
        TinyDesign::Mesh { vertices, faces } => {
            let mut text = String::new();
            for (x, y, z) in capped(vertices, 40) {
                text += &format!("v {} {} {}\n", f64::from(*x) * 100.0, f64::from(*y) * 100.0, f64::from(*z) * 10.0);
            }
            for (a, b, c) in capped(faces, 60) {
                text += &format!("f {} {} {}\n", a % 41, b % 41, c % 41);
            }
            let path = input_path("obj");
            std::fs::write(&path, text).expect("the scratch folder is writable");
            path
        }
        TinyDesign::Closed { torus, m, n, bumps } => {
            let path = input_path("obj");
            std::fs::write(&path, closed_obj(*torus, *m, *n, bumps)).expect("the scratch folder is writable");
            path
        }
    };
    let method = if spec.release { Method::Release } else { Method::Congruence };
    let cut = if spec.cut { CutMode::Auto } else { CutMode::None };
    design_run(&path, spec.layout, spec.edge_divisor, Some(method), cut);
}
