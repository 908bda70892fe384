//! Designers' meshes of the kinds that once came out of the layouts broken (holes opened, panels
//! flipped, slivers, more types than the start): a hypar shell with scalloped edges, an igloo
//! that turns past vertical, a dome whose rim curls down steeply, and a shell with three oculi.
//! Each is triangulated irregularly in plan by tessera's own Delaunay code and lifted.

use std::f64::consts::{PI, TAU};
use std::io::Write;
use std::path::Path;

use glam::{DVec2, DVec3};
use tessera::geometry::shapes::{self, Plan};
use tessera::geometry::{Mesh, UvRegion};
use tessera::tessellation::{delaunay, DelaunayOptions};

/// A closed polygon of `n` points at radius `r(θ)` about `centre`, counter-clockwise.
fn polar_loop(n: usize, centre: DVec2, r: impl Fn(f64) -> f64) -> Vec<DVec2> {
    (0..n)
        .map(|k| {
            let t = TAU * k as f64 / n as f64;
            centre + r(t) * DVec2::new(t.cos(), t.sin())
        })
        .collect()
}

/// Triangulates `loops` in plan at `edge_mm` and moves every interior vertex by up to
/// `jitter_mm` in x and y (a fixed hash, so the meshes are reproducible).
fn plan_mesh(loops: Vec<Vec<DVec2>>, edge_mm: f64, jitter_mm: f64) -> Mesh {
    let region = UvRegion::new(loops).expect("a valid plan region");
    let options = DelaunayOptions { edge_length_mm: edge_mm, ..Default::default() };
    let (mut mesh, _) = delaunay(&Plan, &region, &options).expect("the plan triangulates");
    // (left regular where the jitter would turn a triangle over)
    shapes::jitter_in_plan(&mut mesh, jitter_mm);
    mesh.uvs = None;
    mesh
}

/// A Candela-style hypar shell: z = 9 m · (x² − y²)/R² over a plan whose edge scallops in and out
/// four times (R = 26 m), one boundary loop, about 1.4 m edges.
pub fn hypar_shell() -> Mesh {
    let r0 = 26_000.0;
    let outline = polar_loop(160, DVec2::ZERO, |t| r0 * (0.82 + 0.18 * (4.0 * t).cos()));
    let mut mesh = plan_mesh(vec![outline], 1_250.0, 250.0);
    for p in &mut mesh.positions {
        p.z = 9_000.0 * (p.x * p.x - p.y * p.y) / (r0 * r0);
    }
    mesh
}

/// An igloo: a sphere of radius 6.5 m from its pole to 100° (past its equator, so no plane
/// projection is one-to-one), from a plan disc by the azimuthal equidistant map, about 550 mm edges.
pub fn igloo() -> Mesh {
    let radius = 6_500.0;
    let reach = 100f64.to_radians() * radius;
    let outline = polar_loop(120, DVec2::ZERO, |_| reach);
    let mut mesh = plan_mesh(vec![outline], 500.0, 100.0);
    for p in &mut mesh.positions {
        let (r, t) = (p.truncate().length(), p.y.atan2(p.x));
        let phi = r / radius;
        *p = radius * DVec3::new(phi.sin() * t.cos(), phi.sin() * t.sin(), phi.cos());
    }
    mesh
}

/// A dome of 20 m radius in plan whose rim curls down steeply: z = 6 m · (1 − (r/R)⁴), slopes to
/// 50° and a 5.5 m radius of curvature at the rim, about 1.1 m edges.
pub fn curled_dome() -> Mesh {
    let r0 = 20_000.0;
    let outline = polar_loop(140, DVec2::ZERO, |_| r0);
    let mut mesh = plan_mesh(vec![outline], 1_000.0, 200.0);
    for p in &mut mesh.positions {
        let s = p.truncate().length() / r0;
        p.z = 6_000.0 * (1.0 - s.powi(4));
    }
    mesh
}

/// A spherical shell (radius 30 m) over an 18 m plan circle with three 3 m oculi, about 900 mm
/// edges: a disc with three holes.
pub fn shell_with_oculi() -> Mesh {
    let r0 = 18_000.0;
    let sphere = 30_000.0;
    let mut loops = vec![polar_loop(120, DVec2::ZERO, |_| r0)];
    for k in 0..3 {
        let t = TAU * k as f64 / 3.0 + PI / 6.0;
        loops.push(polar_loop(24, 9_000.0 * DVec2::new(t.cos(), t.sin()), |_| 3_000.0));
    }
    let mut mesh = plan_mesh(loops, 900.0, 150.0);
    for p in &mut mesh.positions {
        p.z = (sphere * sphere - p.truncate().length_squared()).sqrt() - (sphere * sphere - r0 * r0).sqrt();
    }
    mesh
}

/// A patch of Enneper's minimal surface over the parameter disc of radius `reach` (dimensionless;
/// past √3 the surface passes through itself), scaled by `scale_mm`, about 40 edges across the
/// parameter disc. Its curvature is concentrated at the centre and its rim waves up and down
/// three times a turn.
pub fn enneper(reach: f64, scale_mm: f64) -> Mesh {
    let outline = polar_loop(200, DVec2::ZERO, |_| reach * scale_mm);
    let mut mesh = plan_mesh(vec![outline], reach * scale_mm / 20.0, reach * scale_mm / 100.0);
    for p in &mut mesh.positions {
        let (u, v) = (p.x / scale_mm, p.y / scale_mm);
        *p = scale_mm * DVec3::new(u - u * u * u / 3.0 + u * v * v, v - v * v * v / 3.0 + v * u * u, u * u - v * v);
    }
    mesh
}

/// Every shell by name.
pub fn all() -> Vec<(&'static str, Mesh)> {
    vec![
        ("hypar_shell", hypar_shell()),
        ("igloo", igloo()),
        ("curled_dome", curled_dome()),
        ("shell_with_oculi", shell_with_oculi()),
    ]
}

/// Writes `mesh` as an OBJ in mm.
pub fn write_obj(mesh: &Mesh, path: &Path) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).expect("create the OBJ"));
    for p in &mesh.positions {
        writeln!(w, "v {:.3} {:.3} {:.3}", p.x, p.y, p.z).unwrap();
    }
    for f in &mesh.faces {
        writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
}
