//! Rational B-spline (NURBS) surfaces.
//!
//! [`NurbsSurface`] holds a validated control net in homogeneous form and two [`KnotVector`]s. It
//! evaluates points with first and second partial derivatives (rational quotient rule) and finds
//! the closest point to a 3D point by projected Newton iteration on the squared distance. Every
//! reader in `io::import` produces one of these; the rest of the crate sees it through
//! [`super::surface::ReferenceSurface`].

use glam::{DVec2, DVec3, DVec4};
use thiserror::Error;

use super::knots::{KnotError, KnotVector};

/// Parameter direction of a surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    U,
    V,
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Direction::U => "u",
            Direction::V => "v",
        })
    }
}

/// Why a control net could not form a surface. Indices are (u-index, v-index) into the grid;
/// readers translate them into the JSON path of their format.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NurbsError {
    #[error("the control grid is empty")]
    EmptyGrid,
    #[error("control grid is ragged: row {row} has {found} points, row 0 has {expected}")]
    Ragged { row: usize, expected: usize, found: usize },
    #[error("weights grid shape differs from the control grid at row {row}")]
    WeightShape { row: usize },
    #[error("coordinate of control point ({i}, {j}) is not finite")]
    CoordinateNotFinite { i: usize, j: usize },
    #[error("weight of control point ({i}, {j}) is {value}: weights must be finite and > 0")]
    BadWeight { i: usize, j: usize, value: f64 },
    #[error(
        "weight of control point ({i}, {j}) is {value:e} and the smallest is {smallest:e}: more than a factor \
         {MAX_WEIGHT_RATIO:e} apart, such a surface is pulled onto a few control points"
    )]
    WeightRatio { i: usize, j: usize, value: f64, smallest: f64 },
    #[error("{direction} direction: {source}")]
    Knots { direction: Direction, source: KnotError },
}

/// The largest ratio of two weights of one control net: a design's weights lie within a few
/// orders of magnitude (a circular arc's are cos(θ/2)); beyond this the surface collapses onto
/// the heaviest control points and its derivatives vanish in floating point elsewhere.
pub const MAX_WEIGHT_RATIO: f64 = 1e8;

/// A surface point with first and second partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceDerivatives {
    pub point: DVec3,
    pub du: DVec3,
    pub dv: DVec3,
    pub duu: DVec3,
    pub duv: DVec3,
    pub dvv: DVec3,
}

/// Result of a closest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    pub uv: DVec2,
    pub point: DVec3,
    pub distance: f64,
}

/// A validated NURBS surface of degree (p, q).
#[derive(Debug, Clone)]
pub struct NurbsSurface {
    knots_u: KnotVector,
    knots_v: KnotVector,
    /// Homogeneous control points (w·x, w·y, w·z, w), u-major: index `i * count_v + j`.
    control: Vec<DVec4>,
    /// Coarse samples (uv, point) used to seed closest-point queries without a hint.
    seeds: Vec<(DVec2, DVec3)>,
}

impl NurbsSurface {
    /// Builds a surface from Cartesian control points `points[i][j]` (i along u) and optional
    /// weights of the same shape.
    ///
    /// # Errors
    /// [`NurbsError`] for a ragged or empty grid, a non-finite coordinate, a weight that is not
    /// finite and positive, or a knot vector that breaks a rule.
    pub fn new(
        degree_u: usize,
        degree_v: usize,
        knots_u: Vec<f64>,
        knots_v: Vec<f64>,
        points: &[Vec<DVec3>],
        weights: Option<&[Vec<f64>]>,
    ) -> Result<Self, NurbsError> {
        let count_u = points.len();
        let count_v = points.first().map_or(0, Vec::len);
        if count_u == 0 || count_v == 0 {
            return Err(NurbsError::EmptyGrid);
        }
        for (row, r) in points.iter().enumerate() {
            if r.len() != count_v {
                return Err(NurbsError::Ragged { row, expected: count_v, found: r.len() });
            }
        }
        if let Some(w) = weights {
            if w.len() != count_u {
                return Err(NurbsError::WeightShape { row: w.len().min(count_u) });
            }
            for (row, r) in w.iter().enumerate() {
                if r.len() != count_v {
                    return Err(NurbsError::WeightShape { row });
                }
            }
        }
        let mut control = Vec::with_capacity(count_u * count_v);
        for (i, row) in points.iter().enumerate() {
            for (j, p) in row.iter().enumerate() {
                if !p.is_finite() {
                    return Err(NurbsError::CoordinateNotFinite { i, j });
                }
                let w = weights.map_or(1.0, |w| w[i][j]);
                if !(w.is_finite() && w > 0.0) {
                    return Err(NurbsError::BadWeight { i, j, value: w });
                }
                control.push((*p * w).extend(w));
            }
        }
        let (lightest, heaviest) = control.iter().enumerate().fold((0, 0), |(lo, hi), (k, c)| {
            (if c.w < control[lo].w { k } else { lo }, if c.w > control[hi].w { k } else { hi })
        });
        let ratio = control[heaviest].w / control[lightest].w;
        if ratio > MAX_WEIGHT_RATIO {
            // the weight farther from 1 is the odd one out, named beside the lightest
            let k = if control[heaviest].w.ln().abs() >= control[lightest].w.ln().abs() { heaviest } else { lightest };
            let (value, smallest) = (control[k].w, control[lightest].w);
            return Err(NurbsError::WeightRatio { i: k / count_v, j: k % count_v, value, smallest });
        }
        let knots_u = KnotVector::new(knots_u, degree_u, count_u)
            .map_err(|source| NurbsError::Knots { direction: Direction::U, source })?;
        let knots_v = KnotVector::new(knots_v, degree_v, count_v)
            .map_err(|source| NurbsError::Knots { direction: Direction::V, source })?;
        let mut surface = Self { knots_u, knots_v, control, seeds: Vec::new() };
        surface.seeds = surface.sample_seeds();
        Ok(surface)
    }

    /// Knot vector in u.
    pub fn knots_u(&self) -> &KnotVector {
        &self.knots_u
    }

    /// Knot vector in v.
    pub fn knots_v(&self) -> &KnotVector {
        &self.knots_v
    }

    /// Number of control points in u and v.
    pub fn counts(&self) -> (usize, usize) {
        (self.knots_u.count(), self.knots_v.count())
    }

    /// Degrees (p, q).
    pub fn degrees(&self) -> (usize, usize) {
        (self.knots_u.degree(), self.knots_v.degree())
    }

    /// Cartesian control point (i, j) and its weight.
    pub fn control_point(&self, i: usize, j: usize) -> (DVec3, f64) {
        let h = self.control[i * self.knots_v.count() + j];
        (h.truncate() / h.w, h.w)
    }

    /// True when any weight differs from 1.
    pub fn is_rational(&self) -> bool {
        self.control.iter().any(|h| (h.w - 1.0).abs() > 1e-12)
    }

    /// The parameter domain as (min corner, max corner).
    pub fn domain(&self) -> (DVec2, DVec2) {
        let (u0, u1) = self.knots_u.domain();
        let (v0, v1) = self.knots_v.domain();
        (DVec2::new(u0, v0), DVec2::new(u1, v1))
    }

    /// Point at (u, v) (clamped into the domain).
    pub fn point(&self, uv: DVec2) -> DVec3 {
        self.evaluate(uv, 0).point
    }

    /// Point and first partial derivatives at (u, v).
    pub fn first_derivatives(&self, uv: DVec2) -> (DVec3, DVec3, DVec3) {
        let d = self.evaluate(uv, 1);
        (d.point, d.du, d.dv)
    }

    /// Unit normal `du × dv` at (u, v); zero where the surface is degenerate.
    pub fn normal(&self, uv: DVec2) -> DVec3 {
        let (_, du, dv) = self.first_derivatives(uv);
        du.cross(dv).normalize_or_zero()
    }

    /// Point with derivatives up to order `order` (0, 1 or 2); higher ones are zero.
    ///
    /// # Complexity
    /// O((p+1)(q+1)) after two O(log n) span searches.
    pub fn evaluate(&self, uv: DVec2, order: usize) -> SurfaceDerivatives {
        let (p, q) = self.degrees();
        let (su, nu) = self.knots_u.basis_derivatives(uv.x, order);
        let (sv, nv) = self.knots_v.basis_derivatives(uv.y, order);
        let cv = self.knots_v.count();
        // homogeneous sums: a[k][l] = d^k/du^k d^l/dv^l of (wx, wy, wz, w)
        let mut a = [[DVec4::ZERO; 3]; 3];
        for r in 0..=p {
            let i = su - p + r;
            let mut row = [DVec4::ZERO; 3];
            for s in 0..=q {
                let h = self.control[i * cv + sv - q + s];
                for l in 0..=order.min(2) {
                    row[l] += h * nv[l][s];
                }
            }
            for k in 0..=order.min(2) {
                for l in 0..=(order.min(2) - k) {
                    a[k][l] += row[l] * nu[k][r];
                }
            }
        }
        let w = a[0][0].w;
        let point = a[0][0].truncate() / w;
        let mut d = SurfaceDerivatives {
            point,
            du: DVec3::ZERO,
            dv: DVec3::ZERO,
            duu: DVec3::ZERO,
            duv: DVec3::ZERO,
            dvv: DVec3::ZERO,
        };
        if order >= 1 {
            d.du = (a[1][0].truncate() - point * a[1][0].w) / w;
            d.dv = (a[0][1].truncate() - point * a[0][1].w) / w;
        }
        if order >= 2 {
            d.duu = (a[2][0].truncate() - 2.0 * a[1][0].w * d.du - a[2][0].w * point) / w;
            d.dvv = (a[0][2].truncate() - 2.0 * a[0][1].w * d.dv - a[0][2].w * point) / w;
            d.duv = (a[1][1].truncate() - a[1][0].w * d.dv - a[0][1].w * d.du - a[1][1].w * point) / w;
        }
        d
    }

    fn sample_seeds(&self) -> Vec<(DVec2, DVec3)> {
        let (lo, hi) = self.domain();
        let spans_u = distinct_spans(&self.knots_u);
        let spans_v = distinct_spans(&self.knots_v);
        let nu = (spans_u * 4).clamp(8, 64);
        let nv = (spans_v * 4).clamp(8, 64);
        let mut seeds = Vec::with_capacity((nu + 1) * (nv + 1));
        for i in 0..=nu {
            for j in 0..=nv {
                let uv = lo + (hi - lo) * DVec2::new(i as f64 / nu as f64, j as f64 / nv as f64);
                seeds.push((uv, self.point(uv)));
            }
        }
        seeds
    }

    /// The closest point of the surface to `target`, by projected Newton iteration on the squared
    /// distance, started from `hint` when given (the normal case inside the pipeline: a node's
    /// previous parameters), otherwise from the nearest of a coarse sample grid.
    ///
    /// # Complexity
    /// O(1) with a hint (a bounded number of Newton steps); O(samples) without.
    pub fn closest_point(&self, target: DVec3, hint: Option<DVec2>) -> ClosestPoint {
        if let Some(uv) = hint {
            return self.newton_closest(target, uv);
        }
        // Without a hint, from the three nearest seeds: the nearest may sit in a local minimum
        // on strongly curved surfaces. A few extra starts keep this robust.
        let seeds = self.seed_candidates(target, 3);
        let mut best = self.newton_closest(target, seeds[0]);
        for uv in &seeds[1..] {
            let c = self.newton_closest(target, *uv);
            if c.distance < best.distance {
                best = c;
            }
        }
        best
    }

    fn seed_candidates(&self, target: DVec3, k: usize) -> Vec<DVec2> {
        let mut best: Vec<(f64, DVec2)> = Vec::with_capacity(k + 1);
        for (uv, p) in &self.seeds {
            let d = p.distance_squared(target);
            if best.len() < k || d < best[best.len() - 1].0 {
                let pos = best.partition_point(|(e, _)| *e <= d);
                best.insert(pos, (d, *uv));
                best.truncate(k);
            }
        }
        best.into_iter().map(|(_, uv)| uv).collect()
    }

    fn newton_closest(&self, target: DVec3, start: DVec2) -> ClosestPoint {
        let (lo, hi) = self.domain();
        let extent = hi - lo;
        let mut uv = start.clamp(lo, hi);
        let mut d = self.evaluate(uv, 2);
        let mut f = (d.point - target).length_squared();
        for _ in 0..MAX_NEWTON_STEPS {
            let r = d.point - target;
            let g = DVec2::new(d.du.dot(r), d.dv.dot(r));
            let gn = [d.du.dot(d.du), d.du.dot(d.dv), d.dv.dot(d.dv)];
            let mut h = [gn[0] + d.duu.dot(r), gn[1] + d.duv.dot(r), gn[2] + d.dvv.dot(r)];
            if h[0] <= 0.0 || h[0] * h[2] - h[1] * h[1] <= 0.0 {
                h = gn; // Gauss–Newton fallback keeps the step a descent direction
            }
            let mut step = solve2(h, -g);
            // Active set: a coordinate on its bound whose step points outward stays put.
            let mut free = [true, true];
            for axis in 0..2 {
                let (x, s) = (uv[axis], step[axis]);
                if (x <= lo[axis] && s < 0.0) || (x >= hi[axis] && s > 0.0) {
                    free[axis] = false;
                }
            }
            if !free[0] || !free[1] {
                step = DVec2::ZERO;
                for axis in 0..2 {
                    if free[axis] {
                        let hh = if axis == 0 { h[0] } else { h[2] };
                        if hh > 0.0 {
                            step[axis] = -g[axis] / hh;
                        }
                    }
                }
            }
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..MAX_LINE_SEARCH {
                let cand = (uv + step * t).clamp(lo, hi);
                let dc = self.evaluate(cand, 2);
                let fc = (dc.point - target).length_squared();
                if fc <= f {
                    let moved = ((cand - uv) / extent).abs().max_element();
                    uv = cand;
                    d = dc;
                    f = fc;
                    accepted = true;
                    if moved < PARAM_CONVERGED {
                        return self.finish(uv, d, target);
                    }
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        self.finish(uv, d, target)
    }

    fn finish(&self, uv: DVec2, d: SurfaceDerivatives, target: DVec3) -> ClosestPoint {
        ClosestPoint { uv, point: d.point, distance: d.point.distance(target) }
    }
}

/// Newton iterations for a closest-point query.
const MAX_NEWTON_STEPS: usize = 40;
/// Step halvings before a Newton step is given up.
const MAX_LINE_SEARCH: usize = 12;
/// Relative parameter change below which Newton has converged.
const PARAM_CONVERGED: f64 = 1e-13;

fn distinct_spans(k: &KnotVector) -> usize {
    let (a, b) = k.domain();
    let mut n = 0;
    let ks = k.knots();
    for w in ks.windows(2) {
        if w[1] > w[0] && w[0] >= a && w[1] <= b {
            n += 1;
        }
    }
    n.max(1)
}

/// Solves the symmetric 2×2 system [[h0, h1], [h1, h2]] x = b.
fn solve2(h: [f64; 3], b: DVec2) -> DVec2 {
    let det = h[0] * h[2] - h[1] * h[1];
    if det.abs() < f64::MIN_POSITIVE {
        return DVec2::ZERO;
    }
    DVec2::new(h[2] * b.x - h[1] * b.y, h[0] * b.y - h[1] * b.x) / det
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use proptest::prelude::*;

    /// Relative tolerance for exact-geometry checks.
    const EXACT: f64 = 1e-9;

    #[test]
    fn sphere_patch_points_lie_on_the_sphere() {
        let r = 20_000.0;
        let s = shapes::sphere_patch(r, 20.0, 70.0, 0.0, 90.0);
        for i in 0..=20 {
            for j in 0..=20 {
                let p = s.point(DVec2::new(i as f64 / 20.0, j as f64 / 20.0));
                assert!((p.length() - r).abs() / r < EXACT, "radius {} at {i},{j}", p.length());
            }
        }
        // the normal of a sphere is radial
        let uv = DVec2::new(0.37, 0.61);
        let n = s.normal(uv);
        let p = s.point(uv);
        assert!(n.cross(p.normalize()).length() < 1e-9);
    }

    #[test]
    fn cylinder_patch_points_lie_on_the_cylinder() {
        let r = 3_000.0;
        let s = shapes::cylinder_patch(r, 5_000.0, 120.0);
        for i in 0..=16 {
            for j in 0..=16 {
                let p = s.point(DVec2::new(i as f64 / 16.0, j as f64 / 16.0));
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                assert!((rho - r).abs() / r < EXACT);
            }
        }
    }

    #[test]
    fn out_of_domain_parameters_are_clamped() {
        let s = shapes::saddle();
        let (lo, hi) = s.domain();
        assert_eq!(s.point(lo - 1.0), s.point(lo));
        assert_eq!(s.point(hi + 1.0), s.point(hi));
    }

    fn fd_check(s: &NurbsSurface, uv: DVec2) {
        let h = 1e-6;
        let d = s.evaluate(uv, 2);
        let scale = d.du.length().max(d.dv.length());
        let du = (s.point(uv + DVec2::X * h) - s.point(uv - DVec2::X * h)) / (2.0 * h);
        let dv = (s.point(uv + DVec2::Y * h) - s.point(uv - DVec2::Y * h)) / (2.0 * h);
        assert!((du - d.du).length() < 1e-5 * scale, "du {du} vs {}", d.du);
        assert!((dv - d.dv).length() < 1e-5 * scale, "dv {dv} vs {}", d.dv);
        let e = |uv| s.evaluate(uv, 1);
        let duu = (e(uv + DVec2::X * h).du - e(uv - DVec2::X * h).du) / (2.0 * h);
        let dvv = (e(uv + DVec2::Y * h).dv - e(uv - DVec2::Y * h).dv) / (2.0 * h);
        let duv = (e(uv + DVec2::Y * h).du - e(uv - DVec2::Y * h).du) / (2.0 * h);
        let scale2 = d.duu.length().max(d.dvv.length()).max(d.duv.length()).max(scale);
        assert!((duu - d.duu).length() < 1e-4 * scale2, "duu {duu} vs {}", d.duu);
        assert!((dvv - d.dvv).length() < 1e-4 * scale2, "dvv {dvv} vs {}", d.dvv);
        assert!((duv - d.duv).length() < 1e-4 * scale2, "duv {duv} vs {}", d.duv);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn derivatives_match_finite_differences(u in 0.01f64..0.99, v in 0.01f64..0.99) {
            fd_check(&shapes::saddle(), DVec2::new(u, v));
            fd_check(&shapes::sphere_patch(10_000.0, 10.0, 80.0, 0.0, 90.0), DVec2::new(u, v));
        }

        #[test]
        fn basis_is_a_partition_of_unity(t in 0.0f64..=1.0) {
            let s = shapes::saddle();
            for k in [s.knots_u(), s.knots_v()] {
                let (a, b) = k.domain();
                let (_, d) = k.basis_derivatives(a + (b - a) * t, 2);
                let p = k.degree();
                let sum: f64 = d[0][..=p].iter().sum();
                let dsum: f64 = d[1][..=p].iter().sum();
                let ddsum: f64 = d[2][..=p].iter().sum();
                prop_assert!((sum - 1.0).abs() < 1e-12);
                prop_assert!(dsum.abs() < 1e-9);
                prop_assert!(ddsum.abs() < 1e-6);
                prop_assert!(d[0][..=p].iter().all(|x| *x >= -1e-15));
            }
        }

        #[test]
        fn closest_point_round_trips(u in 0.0f64..=1.0, v in 0.0f64..=1.0) {
            let s = shapes::saddle();
            let uv = DVec2::new(u, v);
            let p = s.point(uv);
            let c = s.closest_point(p, None);
            prop_assert!(c.distance < 1e-6, "distance {}", c.distance);
            prop_assert!((c.uv - uv).length() < 1e-6, "uv {} vs {}", c.uv, uv);
            // an offset point along the normal projects back to the same foot point
            let n = s.normal(uv);
            let off = p + n * 150.0;
            let c2 = s.closest_point(off, Some(uv + DVec2::splat(0.01)));
            if u > 0.0 && u < 1.0 && v > 0.0 && v < 1.0 {
                prop_assert!((c2.distance - 150.0).abs() < 1e-5, "offset distance {}", c2.distance);
            }
        }
    }

    #[test]
    fn closest_point_outside_the_domain_lands_on_the_edge() {
        let s = shapes::saddle();
        let (lo, _) = s.domain();
        let corner = s.point(lo);
        let (_, du, dv) = s.first_derivatives(lo);
        let outside = corner - du.normalize() * 500.0 - dv.normalize() * 500.0;
        let c = s.closest_point(outside, None);
        assert!((c.uv - lo).length() < 1e-9, "{}", c.uv);
    }

    #[test]
    fn bad_weights_and_ragged_grids_are_refused() {
        let pts = vec![vec![DVec3::ZERO, DVec3::X], vec![DVec3::Y, DVec3::ONE]];
        let k = vec![0.0, 0.0, 1.0, 1.0];
        let w = vec![vec![1.0, 0.0], vec![1.0, 1.0]];
        assert_eq!(
            NurbsSurface::new(1, 1, k.clone(), k.clone(), &pts, Some(&w)).unwrap_err(),
            NurbsError::BadWeight { i: 0, j: 1, value: 0.0 }
        );
        let ragged = vec![vec![DVec3::ZERO, DVec3::X], vec![DVec3::Y]];
        assert!(matches!(
            NurbsSurface::new(1, 1, k.clone(), k.clone(), &ragged, None),
            Err(NurbsError::Ragged { row: 1, expected: 2, found: 1 })
        ));
        // weights more than MAX_WEIGHT_RATIO apart: the one farther from 1 is named
        let w = vec![vec![1.0, 2.0], vec![1e-9, 1.0]];
        assert_eq!(
            NurbsSurface::new(1, 1, k.clone(), k.clone(), &pts, Some(&w)).unwrap_err(),
            NurbsError::WeightRatio { i: 1, j: 0, value: 1e-9, smallest: 1e-9 }
        );
        let w = vec![vec![1.0, 1e7], vec![0.5, 1.0]];
        assert!(NurbsSurface::new(1, 1, k.clone(), k.clone(), &pts, Some(&w)).is_ok());
        let nan = vec![vec![DVec3::ZERO, DVec3::X], vec![DVec3::new(f64::NAN, 0.0, 0.0), DVec3::ONE]];
        assert!(matches!(
            NurbsSurface::new(1, 1, k.clone(), k, &nan, None),
            Err(NurbsError::CoordinateNotFinite { i: 1, j: 0 })
        ));
    }
}
