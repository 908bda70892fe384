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

/// A torus of `m` × `n` quads with alternating diagonals, radii 12 m and 5 m, standing on the
/// ground; with `window`, the quads (i, j) it marks are left open.
fn torus_mesh(m: usize, n: usize, window: impl Fn(usize, usize) -> bool) -> Mesh {
    let (big, small) = (12_000.0, 5_000.0);
    let mut positions = Vec::with_capacity(m * n);
    for i in 0..m {
        for j in 0..n {
            let (a, b) = (TAU * i as f64 / m as f64, TAU * j as f64 / n as f64);
            let r = big + small * b.cos();
            positions.push(DVec3::new(r * a.cos(), r * a.sin(), small * b.sin() + small));
        }
    }
    let id = |i: usize, j: usize| ((i % m) * n + j % n) as u32;
    let mut faces = Vec::new();
    for i in 0..m {
        for j in 0..n {
            if window(i, j) {
                continue;
            }
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                faces.extend([[a, b, c], [a, c, d]]);
            } else {
                faces.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    let mut mesh = Mesh { positions, uvs: None, faces };
    // (a window leaves the vertices inside it unused)
    let mut used = vec![false; mesh.positions.len()];
    mesh.faces.iter().flatten().for_each(|v| used[*v as usize] = true);
    let mut index = vec![u32::MAX; used.len()];
    let mut kept = Vec::new();
    for (v, p) in mesh.positions.iter().enumerate().filter(|(v, _)| used[*v]) {
        index[v] = kept.len() as u32;
        kept.push(*p);
    }
    mesh.positions = kept;
    mesh.faces.iter_mut().for_each(|f| *f = f.map(|v| index[v as usize]));
    mesh
}

/// A closed torus, 72 × 36 quads (about 1 m edges on the outside): genus 1, no boundary.
pub fn torus() -> Mesh {
    torus_mesh(72, 36, |_, _| false)
}

/// The torus with a 6 × 6-quad window on its inner flank: a shell with one handle and one
/// boundary loop.
pub fn torus_shell() -> Mesh {
    torus_mesh(72, 36, |i, j| i < 6 && (6..12).contains(&j))
}

/// A closed blob: an octahedron subdivided five times onto a sphere, then stretched into an
/// ellipsoid of 10.4 × 8 × 6.4 m half-axes with three lobes around its waist (8,192 triangles,
/// about 0.5–1 m edges).
pub fn blob() -> Mesh {
    let mut positions = vec![DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z];
    let mut faces: Vec<[u32; 3]> =
        vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    for _ in 0..5 {
        let mut middle = std::collections::HashMap::new();
        let mut finer = Vec::with_capacity(4 * faces.len());
        for f in &faces {
            let mut mid = |a: u32, b: u32| {
                *middle.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                    (positions.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (mid(f[0], f[1]), mid(f[1], f[2]), mid(f[2], f[0]));
            finer.extend([[f[0], ab, ca], [ab, f[1], bc], [ca, bc, f[2]], [ab, bc, ca]]);
        }
        faces = finer;
    }
    for p in &mut positions {
        let (theta, phi) = (p.y.atan2(p.x), p.z.clamp(-1.0, 1.0).acos());
        let s = 8_000.0 * (1.0 + 0.12 * (3.0 * theta).sin() * phi.sin().powi(2) + 0.1 * (2.0 * phi).cos());
        *p = DVec3::new(1.3 * s * p.x, s * p.y, 0.8 * s * p.z);
    }
    Mesh { positions, uvs: None, faces }
}

/// A folded-plate roof, 20 × 10 m: ridges and valleys 2 m apart along y, 2.4 m high, sagging by
/// up to 0.5 m across; a regular grid of 500 mm quads whose edges run along the folds.
pub fn folded_plate() -> Mesh {
    let (nx, ny) = (40usize, 20usize);
    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (i as f64 * 500.0, j as f64 * 500.0);
            let k = (i % 8) as f64;
            let fold = if k <= 4.0 { k } else { 8.0 - k } * 600.0;
            positions.push(DVec3::new(x, y, fold + 2e-5 * (y - 5_000.0).powi(2)));
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut faces = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh { positions, uvs: None, faces }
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
