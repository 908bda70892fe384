//! Exact constructions of standard NURBS surfaces: the project's fixtures and test oracles.
//!
//! [`saddle`] is the paper-like freeform roof (about 30 × 24 m, a saddle point, rational,
//! non-uniform knots); [`sphere_patch`] and [`cylinder_patch`] are exact rational patches whose
//! points have closed-form radii; [`Plan`] is the horizontal plane, over which the mesh fixtures
//! are triangulated before they are lifted. `examples/fixtures.rs` writes them to `fixtures/`.

use glam::{DVec2, DVec3};

use super::mesh::Mesh;
use super::nurbs::{ClosestPoint, NurbsSurface};
use super::surface::{ReferenceSurface, UvRect};

/// The horizontal plane z = 0, parametrised by x and y in mm (over ±10⁹ mm).
pub struct Plan;

impl ReferenceSurface for Plan {
    fn domain(&self) -> UvRect {
        UvRect { min: DVec2::splat(-1e9), max: DVec2::splat(1e9) }
    }
    fn point(&self, uv: DVec2) -> DVec3 {
        uv.extend(0.0)
    }
    fn jacobian(&self, uv: DVec2) -> (DVec3, DVec3, DVec3) {
        (uv.extend(0.0), DVec3::X, DVec3::Y)
    }
    fn closest_point(&self, target: DVec3, _hint: Option<DVec2>) -> ClosestPoint {
        ClosestPoint { uv: target.truncate(), point: target.truncate().extend(0.0), distance: target.z.abs() }
    }
}

/// The project's saddle fixture: a bicubic rational freeform over 30 m × 24 m (mm), with a saddle
/// point near its middle, a non-uniform knot vector in u and a deliberate lack of symmetry (as a
/// designer's roof would have).
pub fn saddle() -> NurbsSurface {
    let xs = [0.0, 5_200.0, 11_800.0, 18_000.0, 24_600.0, 30_000.0];
    let ys = [0.0, 6_500.0, 12_000.0, 17_800.0, 24_000.0];
    let mut points = Vec::with_capacity(xs.len());
    let mut weights = Vec::with_capacity(xs.len());
    for (i, &x) in xs.iter().enumerate() {
        let mut row = Vec::with_capacity(ys.len());
        let mut wrow = Vec::with_capacity(ys.len());
        for (j, &y) in ys.iter().enumerate() {
            let xn: f64 = 2.0 * x / 30_000.0 - 1.0;
            let yn: f64 = 2.0 * y / 24_000.0 - 1.0;
            // hyperbolic paraboloid, tilted and bent so that no mirror symmetry remains
            let z = 7_000.0 + 3_800.0 * (xn * xn - yn * yn) + 900.0 * xn + 450.0 * xn * yn * yn - 600.0 * yn;
            // a little in-plane irregularity of the control net
            let dx = 350.0 * (yn * 1.3).sin();
            let dy = -280.0 * (xn * 0.9).sin();
            row.push(DVec3::new(x + dx, y + dy, z));
            wrow.push(if (i, j) == (2, 2) || (i, j) == (3, 1) { 1.25 } else { 1.0 });
        }
        points.push(row);
        weights.push(wrow);
    }
    let knots_u = vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.55, 1.0, 1.0, 1.0, 1.0];
    let knots_v = vec![0.0, 0.0, 0.0, 0.0, 0.45, 1.0, 1.0, 1.0, 1.0];
    NurbsSurface::new(3, 3, knots_u, knots_v, &points, Some(&weights)).expect("the saddle construction is valid")
}

/// Control points and weights of an exact rational quadratic circular arc of `radius` in the
/// plane spanned by unit axes `a` (angle 0) and `b` (angle 90°), from `start_deg` to `end_deg`
/// (a span below 180°).
fn arc(radius: f64, start_deg: f64, end_deg: f64) -> [(f64, f64, f64); 3] {
    let (s, e) = (start_deg.to_radians(), end_deg.to_radians());
    let half = 0.5 * (e - s);
    let m = 0.5 * (s + e);
    let r1 = radius / half.cos();
    [
        (radius * s.cos(), radius * s.sin(), 1.0),
        (r1 * m.cos(), r1 * m.sin(), half.cos()),
        (radius * e.cos(), radius * e.sin(), 1.0),
    ]
}

/// An exact biquadratic rational patch of the sphere of `radius` about the origin, between
/// latitudes `lat0_deg`..`lat1_deg` and longitudes `lon0_deg`..`lon1_deg` (each span < 180°).
/// u runs along longitude, v along latitude.
pub fn sphere_patch(radius: f64, lat0_deg: f64, lat1_deg: f64, lon0_deg: f64, lon1_deg: f64) -> NurbsSurface {
    let profile = arc(radius, lat0_deg, lat1_deg); // (rho, z, w)
    let around = arc(1.0, lon0_deg, lon1_deg); // (cos-ish, sin-ish, w) on the unit circle
    let mut points = Vec::new();
    let mut weights = Vec::new();
    for &(cx, cy, wu) in &around {
        let mut row = Vec::new();
        let mut wrow = Vec::new();
        for &(rho, z, wv) in &profile {
            row.push(DVec3::new(rho * cx, rho * cy, z));
            wrow.push(wu * wv);
        }
        points.push(row);
        weights.push(wrow);
    }
    let k = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    NurbsSurface::new(2, 2, k.clone(), k, &points, Some(&weights)).expect("the sphere patch is valid")
}

/// An exact rational patch of the cylinder of `radius` about the z axis, `angle_deg` (< 180°)
/// around (u, quadratic) and `length` high (v, linear).
pub fn cylinder_patch(radius: f64, length: f64, angle_deg: f64) -> NurbsSurface {
    let around = arc(radius, 0.0, angle_deg);
    let mut points = Vec::new();
    let mut weights = Vec::new();
    for &(x, y, w) in &around {
        points.push(vec![DVec3::new(x, y, 0.0), DVec3::new(x, y, length)]);
        weights.push(vec![w, w]);
    }
    NurbsSurface::new(2, 1, vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0], vec![0.0, 0.0, 1.0, 1.0], &points, Some(&weights))
        .expect("the cylinder patch is valid")
}

/// The project's dome fixture: an exact sphere patch of radius 25 m, latitudes 15°–60°,
/// longitudes 0°–90°.
pub fn dome() -> NurbsSurface {
    sphere_patch(25_000.0, 15.0, 60.0, 0.0, 90.0)
}

/// Moves the interior vertices of a mesh laid out in plan (z = 0 up) by up to `amount_mm` in x
/// and y, by a fixed hash of their index (so the result is reproducible), as a designer's
/// irregular mesh would have them; false, with the mesh as it was, when that would turn a
/// triangle over.
pub fn jitter_in_plan(mesh: &mut Mesh, amount_mm: f64) -> bool {
    let boundary = mesh.topology().is_boundary_vertex;
    let before = mesh.positions.clone();
    for (v, p) in mesh.positions.iter_mut().enumerate() {
        if !boundary[v] {
            let h = |k: u64| {
                ((v as u64 * 2_654_435_761 + k * 40_503).wrapping_mul(2_246_822_519) % 10_007) as f64 / 10_007.0
            };
            p.x += 2.0 * amount_mm * (h(1) - 0.5);
            p.y += 2.0 * amount_mm * (h(2) - 0.5);
        }
    }
    let up = |f: &[u32; 3]| {
        let [a, b, c] = f.map(|i| mesh.positions[i as usize].truncate());
        (b - a).perp_dot(c - a) > 0.0
    };
    let ok = mesh.faces.iter().all(up);
    if !ok {
        mesh.positions = before;
    }
    ok
}
