//! Mirror and rotational symmetries of a reference surface, found within a tolerance.
//!
//! The surface is sampled over its domain (area-weighted; a mesh at its vertices, so that a
//! mesh whose vertices are symmetric is found so whichever way its diagonals run), and the
//! candidates are the planes
//! and axes of its principal frame: a mirror plane through the centroid normal to each principal
//! axis (and, where two principal moments are equal, normal to every 7.5° in their plane), and a
//! rotation about each principal axis by 2π/n, n = 2, and n = 3 to 12 where the other two
//! moments are equal. A candidate holds when every sample's image lies within the tolerance of
//! the surface (closest point); the error reported is the largest such distance. A symmetry of
//! the surface therefore also maps its boundary onto its boundary, within the tolerance.
//!
//! For the symmetric layout a mirror is also expressed in the surface's (u, v) domain: an affine
//! map fitted to the samples' images and checked against them, with the line it fixes.

use faer::{Mat, Side};
use glam::{DAffine2, DAffine3, DMat2, DMat3, DQuat, DVec2, DVec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use serde::Serialize;

use super::surface::ReferenceSurface;

/// A symmetry of a surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Symmetry {
    /// Reflection in the plane through `point` with unit `normal`.
    Mirror { point: DVec3, normal: DVec3, max_error_mm: f64 },
    /// Rotation by 2π / `order` about the axis through `point` along unit `axis`.
    Rotation { point: DVec3, axis: DVec3, order: u32, max_error_mm: f64 },
}

impl Symmetry {
    /// The image of `p`.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        match *self {
            Self::Mirror { point, normal, .. } => p - 2.0 * (p - point).dot(normal) * normal,
            Self::Rotation { point, axis, order, .. } => {
                point + DQuat::from_axis_angle(axis, std::f64::consts::TAU / f64::from(order)) * (p - point)
            }
        }
    }

    /// The symmetry applied `times` times, as an affine map (a rotation by `times` · 2π / order
    /// computed at once, not by repetition; a mirror applied an even number of times is the
    /// identity).
    pub fn power(&self, times: u32) -> DAffine3 {
        match *self {
            Self::Mirror { point, normal, .. } => {
                if times % 2 == 0 {
                    return DAffine3::IDENTITY;
                }
                let linear =
                    DMat3::IDENTITY - 2.0 * DMat3::from_cols(normal * normal.x, normal * normal.y, normal * normal.z);
                DAffine3::from_mat3_translation(linear, point - linear * point)
            }
            Self::Rotation { point, axis, order, .. } => {
                let angle = std::f64::consts::TAU * f64::from(times % order.max(1)) / f64::from(order.max(1));
                let linear = DMat3::from_quat(DQuat::from_axis_angle(axis, angle));
                DAffine3::from_mat3_translation(linear, point - linear * point)
            }
        }
    }

    /// The largest distance of a sample's image to the surface, mm.
    pub fn max_error_mm(&self) -> f64 {
        match *self {
            Self::Mirror { max_error_mm, .. } | Self::Rotation { max_error_mm, .. } => max_error_mm,
        }
    }
}

/// What the search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SymmetryReport {
    pub tolerance_mm: f64,
    pub samples: usize,
    /// Mirror planes found, best (smallest error) first.
    pub mirrors: Vec<Symmetry>,
    /// The rotation of highest order found, if any.
    pub rotation: Option<Symmetry>,
    /// Every axis's rotation of highest order found, highest order first (a design may turn
    /// about more than one: a hyperbolic paraboloid by half a turn about each of three axes).
    pub rotations: Vec<Symmetry>,
}

impl SymmetryReport {
    /// A one-line summary: "mirror (error 0.8 mm)", "none", …
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if !self.mirrors.is_empty() {
            parts.push(format!(
                "{} mirror plane(s) (error ≤ {:.2} mm)",
                self.mirrors.len(),
                self.mirrors[0].max_error_mm()
            ));
        }
        if let Some(Symmetry::Rotation { order, max_error_mm, .. }) = self.rotation {
            parts.push(format!("{order}-fold rotation (error {max_error_mm:.2} mm)"));
        }
        if parts.is_empty() {
            format!("none within {} mm", self.tolerance_mm)
        } else {
            parts.join(", ")
        }
    }
}

/// Samples per side of the (u, v) sampling grid.
const GRID: usize = 48;

/// An area-weighted sample of the surface.
struct Sample {
    uv: DVec2,
    point: DVec3,
    weight: f64,
}

/// At most this many samples are checked (every k-th of a large mesh's vertices, in order).
const MAX_SAMPLES: usize = 4_096;

/// Every k-th of `samples`, at most [`MAX_SAMPLES`].
fn thinned(samples: Vec<Sample>) -> Vec<Sample> {
    let step = samples.len().div_ceil(MAX_SAMPLES).max(1);
    samples.into_iter().step_by(step).collect()
}

/// The samples of `surface`: a mesh's vertices, else a 48 × 48 grid over its (u, v) domain.
/// The sample sets of `surface` a symmetry is judged on, each alone: a mesh's vertices (where
/// its faces need not mirror onto its faces) and a 48 × 48 grid over the (u, v) domain (where its
/// vertices need not mirror onto its vertices); a NURBS's grid.
fn sample_sets(surface: &dyn ReferenceSurface) -> Vec<Vec<Sample>> {
    let mut sets = Vec::new();
    if let Some(vertices) = surface.vertex_samples() {
        sets.push(
            vertices
                .into_iter()
                .filter(|(_, p, w)| p.is_finite() && w.is_finite() && *w > 0.0)
                .map(|(uv, point, weight)| Sample { uv, point, weight })
                .collect(),
        );
    }
    sets.push(grid_samples(surface));
    sets
}

/// A 48 × 48 grid of samples over the (u, v) domain (its cells' centres inside the region).
fn grid_samples(surface: &dyn ReferenceSurface) -> Vec<Sample> {
    let bounds = match surface.region() {
        Some(r) => r.bounds(),
        None => surface.domain(),
    };
    let cell = bounds.size() / GRID as f64;
    let mut out = Vec::with_capacity(GRID * GRID);
    for j in 0..GRID {
        for i in 0..GRID {
            let uv = bounds.min + cell * DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
            if surface.region().is_some_and(|r| !r.contains(uv)) {
                continue;
            }
            let (point, du, dv) = surface.jacobian(uv);
            let weight = du.cross(dv).length() * cell.x * cell.y;
            if point.is_finite() && weight.is_finite() && weight > 0.0 {
                out.push(Sample { uv, point, weight });
            }
        }
    }
    out
}

/// Centroid, principal axes (largest moment first) and moments of the samples.
fn principal_frame(samples: &[Sample]) -> (DVec3, [DVec3; 3], [f64; 3]) {
    let total: f64 = samples.iter().map(|s| s.weight).sum();
    let centroid = samples.iter().map(|s| s.point * s.weight).sum::<DVec3>() / total;
    let mut c = DMat3::ZERO;
    for s in samples {
        let d = s.point - centroid;
        c += DMat3::from_cols(d * d.x, d * d.y, d * d.z) * (s.weight / total);
    }
    let m = Mat::<f64>::from_fn(3, 3, |i, j| c.col(j)[i]);
    let Ok(eig) = m.self_adjoint_eigen(Side::Lower) else {
        return (centroid, [DVec3::X, DVec3::Y, DVec3::Z], [1.0, 1.0, 1.0]);
    };
    let (u, s) = (eig.U(), eig.S().column_vector());
    // faer sorts ascending; largest first here
    let axis = |k: usize| DVec3::new(u[(0, k)], u[(1, k)], u[(2, k)]).normalize();
    (centroid, [axis(2), axis(1), axis(0)], [s[2], s[1], s[0]])
}

/// Every this many samples are checked first, so that most failing candidates are given up
/// after an eighth of the closest points.
const SCREEN_STRIDE: usize = 8;

/// The samples a symmetry is checked on, with a k-d tree of their points: the image of a sample
/// under a symmetry that holds lies near another sample, whose (u, v) start its closest point.
struct SampleSet {
    samples: Vec<Sample>,
    tree: ImmutableKdTree<f64, 3>,
}

impl SampleSet {
    fn new(samples: Vec<Sample>) -> Self {
        let points: Vec<[f64; 3]> = samples.iter().map(|s| s.point.to_array()).collect();
        Self { tree: ImmutableKdTree::new_from_slice(&points), samples }
    }

    /// The (u, v) of the sample nearest to `p`.
    fn nearest_uv(&self, p: DVec3) -> DVec2 {
        self.samples[self.tree.nearest_one::<SquaredEuclidean>(&p.to_array()).item as usize].uv
    }

    /// The distance of `p` from the surface, exact where it exceeds `tolerance`: first from the
    /// nearest sample's (u, v) (a few Newton steps, an upper bound of the distance), and, when that
    /// is farther than `tolerance`, by the surface's full search as well (the start may lie in
    /// another basin).
    fn distance(&self, surface: &dyn ReferenceSurface, p: DVec3, tolerance: f64) -> f64 {
        let near = surface.closest_point(p, Some(self.nearest_uv(p))).distance;
        if near <= tolerance {
            return near;
        }
        let full = surface.closest_point(p, None).distance;
        if full <= near || near.is_nan() {
            full
        } else {
            near
        }
    }
}

/// The largest distance of an image to the surface, or `None` once one exceeds `tolerance`.
fn image_error(
    surface: &dyn ReferenceSurface,
    set: &SampleSet,
    map: impl Fn(DVec3) -> DVec3 + Sync,
    tolerance: f64,
) -> Option<f64> {
    let error = |s: &Sample| {
        let d = set.distance(surface, map(s.point), tolerance);
        (d.is_finite() && d <= tolerance).then_some(d)
    };
    let samples = &set.samples;
    samples.par_iter().step_by(SCREEN_STRIDE).map(error).try_reduce(|| 0.0, |a, b| Some(a.max(b)))?;
    samples.par_iter().map(error).try_reduce(|| 0.0, |a, b| Some(a.max(b)))
}

/// Mirror candidates within this many tolerances are refined before the check.
const REFINE_FROM: f64 = 20.0;

/// Refinement rounds of a mirror plane.
const REFINEMENTS: usize = 2;

/// Samples a refinement round fits the plane to, and the fewer a first coarse round uses: a
/// candidate the coarse round does not bring within twice the tolerance is given up (a design
/// close to symmetric offers many such candidates, and each full refinement costs about 60,000
/// closest points).
const REFINE_SAMPLES: usize = 400;
const COARSE_SAMPLES: usize = 100;

/// Golden-section steps per parameter and round, at most: the search stops earlier once its
/// bracket moves an image by less than the tolerance over [`BRACKET_SHARE`] (a design a few
/// tolerances across needs a handful of steps, a building all of them).
const GOLDEN_STEPS: usize = 24;
const BRACKET_SHARE: f64 = 50.0;

/// One refinement of the mirror plane `(point, normal)`: the normal is turned toward each of two
/// directions across it and the plane shifted along it, one parameter at a time, each by a
/// golden-section search minimising the mean squared distance of the images to the surface
/// (an in-plane tilt shows only through the surface's slope, so the pairs alone cannot fix it).
fn refine_mirror(
    surface: &dyn ReferenceSurface,
    samples: &[Sample],
    (point, normal): (DVec3, DVec3),
    subset_size: usize,
    tolerance_mm: f64,
) -> (DVec3, DVec3) {
    let step = (samples.len() / subset_size).max(1);
    let subset: Vec<&Sample> = samples.iter().step_by(step).collect();
    let size = subset.iter().map(|s| (s.point - point).length()).fold(0.0, f64::max).max(1e-9);
    let reflect = |p: DVec3, (c, n): (DVec3, DVec3)| p - 2.0 * (p - c).dot(n) * n;
    // the images move little within a round: each search starts from where the first plane's
    // image met the surface (a few Newton steps instead of a search from the sample itself)
    let hints: Vec<DVec2> =
        subset.par_iter().map(|s| surface.closest_point(reflect(s.point, (point, normal)), None).uv).collect();
    let cost = |plane: (DVec3, DVec3)| -> f64 {
        // summed in order, so that the result does not depend on the thread count
        let d: Vec<f64> = subset
            .par_iter()
            .zip(&hints)
            .map(|(s, hint)| surface.closest_point(reflect(s.point, plane), Some(*hint)).distance.powi(2))
            .collect();
        d.iter().sum::<f64>()
    };
    let helper = if normal.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t1 = normal.cross(helper).normalize();
    let t2 = normal.cross(t1);
    let mut plane = (point, normal);
    let max_turn = 0.02;
    // a turn by x moves an image by up to 2·x·size, a shift by 2·x
    let shift_precision = tolerance_mm.max(1e-9) / BRACKET_SHARE;
    let turn_precision = shift_precision / size;
    for t in [t1, t2] {
        let base = plane;
        let at = |x: f64| (base.0, (base.1 + t * x.tan()).normalize());
        plane = at(golden(|x| cost(at(x)), -max_turn, max_turn, turn_precision));
    }
    let base = plane;
    let at = |x: f64| (base.0 + base.1 * x, base.1);
    at(golden(|x| cost(at(x)), -max_turn * size, max_turn * size, shift_precision))
}

/// The minimiser of `f` over `[lo, hi]` by golden-section search, to a bracket of `precision`
/// or [`GOLDEN_STEPS`] steps (zero when `f` is as low there: a flat cost does not move).
fn golden(f: impl Fn(f64) -> f64, lo: f64, hi: f64, precision: f64) -> f64 {
    let mid = golden_section(&f, lo, hi, precision, GOLDEN_STEPS);
    // keep zero (no change) when it is as good: a flat cost must not move the plane
    if f(0.0) <= f(mid) {
        0.0
    } else {
        mid
    }
}

/// The minimiser of a unimodal `f` over `[lo, hi]` by golden-section search: the middle of the
/// last bracket, once it is `precision` wide or after `max_steps` steps.
pub(crate) fn golden_section(
    f: &dyn Fn(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    precision: f64,
    max_steps: usize,
) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut fa, mut fb) = (f(a), f(b));
    for _ in 0..max_steps {
        if hi - lo <= precision {
            break;
        }
        if fa <= fb {
            (hi, b, fb) = (b, a, fa);
            a = hi - r * (hi - lo);
            fa = f(a);
        } else {
            (lo, a, fa) = (a, b, fb);
            b = lo + r * (hi - lo);
            fb = f(b);
        }
    }
    0.5 * (lo + hi)
}

/// Mirror normals closer than this (the cosine of 10°, more than the fan's 7.5° step) are one
/// plane.
const SAME_PLANE_COS: f64 = 0.984_807_753_012_208;

/// Two moments this close (relative) are treated as equal: the axes in their plane are not
/// determined by the moments, so more directions are tried.
const EQUAL_MOMENTS: f64 = 0.05;

/// Finds the mirror planes and the highest-order rotation of `surface` within `tolerance_mm`.
///
/// # Complexity
/// O(S) closest-point queries per candidate for S ≤ 4,096 samples (48² on a NURBS, a mesh's
/// vertices, every k-th of a large mesh's) and at most a few dozen candidates: independent of
/// the panel count; O(V) for the principal frame of a mesh of V vertices.
pub fn detect(surface: &dyn ReferenceSurface, tolerance_mm: f64) -> SymmetryReport {
    let mut merged: Option<SymmetryReport> = None;
    for set in sample_sets(surface) {
        let found = detect_on(surface, set, tolerance_mm);
        merged = Some(match merged {
            None => found,
            Some(mut m) => {
                // a plane found on both sets once, with the smaller error
                for mirror in found.mirrors {
                    let Symmetry::Mirror { normal: n, .. } = mirror else { continue };
                    let same = m.mirrors.iter().position(
                        |f| matches!(f, Symmetry::Mirror { normal, .. } if normal.dot(n).abs() >= SAME_PLANE_COS),
                    );
                    match same {
                        Some(k) if m.mirrors[k].max_error_mm() <= mirror.max_error_mm() => {}
                        Some(k) => m.mirrors[k] = mirror,
                        None => m.mirrors.push(mirror),
                    }
                }
                m.mirrors.sort_by(|a, b| a.max_error_mm().total_cmp(&b.max_error_mm()));
                let order = |r: &Option<Symmetry>| match r {
                    Some(Symmetry::Rotation { order, .. }) => *order,
                    _ => 0,
                };
                if order(&found.rotation) > order(&m.rotation) {
                    m.rotation = found.rotation;
                }
                // an axis found on both sets once, at the higher order
                for r in found.rotations {
                    let Symmetry::Rotation { axis: a, .. } = r else { continue };
                    let same = m.rotations.iter().position(
                        |f| matches!(f, Symmetry::Rotation { axis, .. } if axis.dot(a).abs() >= SAME_PLANE_COS),
                    );
                    match same {
                        Some(k) if order(&Some(m.rotations[k])) >= order(&Some(r)) => {}
                        Some(k) => m.rotations[k] = r,
                        None => m.rotations.push(r),
                    }
                }
                m.rotations.sort_by_key(|r| std::cmp::Reverse(order(&Some(*r))));
                m.samples = m.samples.max(found.samples);
                m
            }
        });
    }
    merged.unwrap_or(SymmetryReport {
        tolerance_mm,
        samples: 0,
        mirrors: Vec::new(),
        rotation: None,
        rotations: Vec::new(),
    })
}

/// [`detect`] on one sample set.
fn detect_on(surface: &dyn ReferenceSurface, all: Vec<Sample>, tolerance_mm: f64) -> SymmetryReport {
    if all.len() < 16 {
        return SymmetryReport {
            tolerance_mm,
            samples: all.len(),
            mirrors: Vec::new(),
            rotation: None,
            rotations: Vec::new(),
        };
    }
    // the frame from every sample, the checks on at most MAX_SAMPLES of them
    let (centroid, axes, moments) = principal_frame(&all);
    let set = SampleSet::new(thinned(all));
    let samples = &set.samples;
    let mut report = SymmetryReport {
        tolerance_mm,
        samples: samples.len(),
        mirrors: Vec::new(),
        rotation: None,
        rotations: Vec::new(),
    };
    // candidates are refined from within REFINE_FROM tolerances, but never from farther than a
    // tenth of the design's size: on a design a few tolerances across every plane through it
    // would pass, and each be refined for nothing (found by the fuzzer: 0.6 s for a 120 mm net)
    let (lo, hi) =
        samples.iter().fold((samples[0].point, samples[0].point), |(lo, hi), s| (lo.min(s.point), hi.max(s.point)));
    let refine_from = (REFINE_FROM * tolerance_mm.max(1e-3)).min(0.1 * (hi - lo).length()).max(tolerance_mm);
    let equal = |a: f64, b: f64| (a - b).abs() <= EQUAL_MOMENTS * a.abs().max(b.abs());
    // mirror normals: the principal axes, and a fan in any plane of two equal moments
    let mut normals: Vec<DVec3> = axes.to_vec();
    for (i, j) in [(0, 1), (1, 2), (0, 2)] {
        if equal(moments[i], moments[j]) {
            for k in 1..24 {
                let t = std::f64::consts::PI * k as f64 / 24.0;
                normals.push((axes[i] * t.cos() + axes[j] * t.sin()).normalize());
            }
        }
    }
    // a plane seen twice (a fan's direction next to one found, or a refinement converging on
    // one found) is the same mirror: skipped, which also spares its refinement
    let near = |found: &[Symmetry], n: DVec3, cos: f64| {
        found.iter().any(|m| matches!(m, Symmetry::Mirror { normal, .. } if normal.dot(n).abs() >= cos))
    };
    for normal in normals {
        if near(&report.mirrors, normal, SAME_PLANE_COS) {
            continue;
        }
        // the principal frame of a sample is only nearly the true one: a candidate close enough
        // to pass at a looser tolerance is refined on its sample pairs, then checked
        let mut plane = (centroid, normal);
        let mirror = |(c, n): (DVec3, DVec3)| move |p: DVec3| p - 2.0 * (p - c).dot(n) * n;
        if image_error(surface, &set, mirror(plane), refine_from).is_none() {
            continue;
        }
        // a candidate that already holds to a tenth of the tolerance needs no refinement (an
        // exactly symmetric design's principal axes are exact)
        if let Some(e) = image_error(surface, &set, mirror(plane), 0.1 * tolerance_mm) {
            report.mirrors.push(Symmetry::Mirror { point: plane.0, normal: plane.1, max_error_mm: e });
            continue;
        }
        let coarse = refine_mirror(surface, samples, plane, COARSE_SAMPLES, tolerance_mm);
        if image_error(surface, &set, mirror(coarse), 2.0 * tolerance_mm).is_none() {
            continue;
        }
        // the full rounds, from the coarse plane; a round that brings it within the tolerance
        // is the last
        plane = coarse;
        let mut held = None;
        for _ in 0..REFINEMENTS {
            plane = refine_mirror(surface, samples, plane, REFINE_SAMPLES, tolerance_mm);
            held = image_error(surface, &set, mirror(plane), tolerance_mm);
            if held.is_some() {
                break;
            }
        }
        if near(&report.mirrors, plane.1, SAME_PLANE_COS) {
            continue;
        }
        if let Some(e) = held {
            report.mirrors.push(Symmetry::Mirror { point: plane.0, normal: plane.1, max_error_mm: e });
        }
    }
    report.mirrors.sort_by(|a, b| a.max_error_mm().total_cmp(&b.max_error_mm()));
    for (k, axis) in axes.iter().enumerate() {
        let others: Vec<f64> = (0..3).filter(|i| *i != k).map(|i| moments[i]).collect();
        let max_order = if equal(others[0], others[1]) { 12 } else { 2 };
        // the axis through the line two mirror planes found share where they hold one along it
        // (refined planes: the samples' centroid is only nearly on the axis where the samples
        // are few or their weights uneven), else through the centroid
        let (point, axis) = axis_through_mirrors(&report.mirrors, *axis, centroid).unwrap_or((centroid, *axis));
        for order in (2..=max_order).rev() {
            let candidate = Symmetry::Rotation { point, axis, order, max_error_mm: 0.0 };
            if let Some(e) = image_error(surface, &set, |p| candidate.apply(p), tolerance_mm) {
                let better = match report.rotation {
                    Some(Symmetry::Rotation { order: o, .. }) => order > o,
                    _ => true,
                };
                let found = Symmetry::Rotation { point, axis, order, max_error_mm: e };
                if better {
                    report.rotation = Some(found);
                }
                report.rotations.push(found);
                break;
            }
        }
    }
    let order = |r: &Symmetry| match r {
        Symmetry::Rotation { order, .. } => *order,
        Symmetry::Mirror { .. } => 0,
    };
    report.rotations.sort_by_key(|r| std::cmp::Reverse(order(r)));
    report
}

/// The line two of `mirrors` share, when it runs along `axis` (within the angle two planes are
/// the same by): its point level with `near` and its direction (on the side of `axis`); `None`
/// when no two do.
fn axis_through_mirrors(mirrors: &[Symmetry], axis: DVec3, near: DVec3) -> Option<(DVec3, DVec3)> {
    let planes: Vec<(DVec3, DVec3)> = mirrors
        .iter()
        .filter_map(|m| match *m {
            Symmetry::Mirror { point, normal, .. } => Some((point, normal)),
            Symmetry::Rotation { .. } => None,
        })
        .collect();
    for (i, (p, n)) in planes.iter().enumerate() {
        for (q, m) in &planes[i + 1..] {
            let d = n.cross(*m);
            if d.length() < 0.1 || d.normalize().dot(axis).abs() < SAME_PLANE_COS {
                continue;
            }
            // on both planes, and level with `near` along the axis
            let d = if d.dot(axis) < 0.0 { -d.normalize() } else { d.normalize() };
            let rows = DMat3::from_cols(*n, *m, d).transpose();
            let x = rows.inverse() * DVec3::new(n.dot(*p), m.dot(*q), d.dot(near));
            if x.is_finite() {
                return Some((x, d));
            }
        }
    }
    None
}

/// A mirror as an affine map of the (u, v) domain: `uv ↦ a · uv + b`, with the line it fixes
/// (through `line_point`, normal `line_normal`, unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvMirror {
    pub a: glam::DMat2,
    pub b: DVec2,
    pub line_point: DVec2,
    pub line_normal: DVec2,
}

impl UvMirror {
    /// The image of `uv`.
    pub fn apply(&self, uv: DVec2) -> DVec2 {
        self.a * uv + self.b
    }

    /// Signed distance of `uv` from the fixed line (positive on the side the normal points to).
    pub fn side(&self, uv: DVec2) -> f64 {
        self.line().side(uv)
    }

    /// Where this mirror's fixed line crosses `other`'s; `None` when they are parallel.
    pub fn crossing(&self, other: &UvMirror) -> Option<DVec2> {
        self.line().crossing(&other.line())
    }

    /// The line the mirror fixes.
    pub fn line(&self) -> UvLine {
        UvLine { point: self.line_point, normal: self.line_normal }
    }

    /// The map as an affine map of the (u, v) plane.
    pub fn affine(&self) -> DAffine2 {
        DAffine2::from_mat2_translation(self.a, self.b)
    }
}

/// A line of the (u, v) plane through `point` with unit `normal`, bounding the half-plane the
/// normal points into (a symmetric layout's part lies on that side of each of its lines).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvLine {
    pub point: DVec2,
    pub normal: DVec2,
}

impl UvLine {
    /// Signed distance of `uv` from the line (positive on the side the normal points to).
    pub fn side(&self, uv: DVec2) -> f64 {
        (uv - self.point).dot(self.normal)
    }

    /// Where this line crosses `other`; `None` when they are parallel.
    pub fn crossing(&self, other: &UvLine) -> Option<DVec2> {
        let (m, n) = (self.normal, other.normal);
        let det = m.perp_dot(n);
        let (c, d) = (m.dot(self.point), n.dot(other.point));
        (det.abs() > 1e-9).then(|| DVec2::new(c * n.y - d * m.y, d * m.x - c * n.x) / det)
    }
}

/// A rotation of order `order` as an affine map of the (u, v) domain, `uv ↦ a · uv + b`, with
/// the point it fixes (where the axis meets the surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvRotation {
    pub a: DMat2,
    pub b: DVec2,
    pub centre: DVec2,
    pub order: u32,
}

impl UvRotation {
    /// The image of `uv`.
    pub fn apply(&self, uv: DVec2) -> DVec2 {
        self.a * uv + self.b
    }

    /// The map applied `times` times.
    pub fn power(&self, times: u32) -> DAffine2 {
        let one = DAffine2::from_mat2_translation(self.a, self.b);
        (0..times % self.order.max(1)).fold(DAffine2::IDENTITY, |m, _| one * m)
    }
}

/// The mirror `symmetry` as an affine map of `surface`'s (u, v) domain, when the
/// parametrisation carries it (a plane projection, a symmetric control net): every sample's
/// mapped (u, v) must land within `tolerance_mm` (in 3D) of the surface point closest to the
/// sample's mirror image. `None`
/// when the parametrisation does not carry the mirror.
pub fn uv_mirror(surface: &dyn ReferenceSurface, symmetry: &Symmetry, tolerance_mm: f64) -> Option<UvMirror> {
    let Symmetry::Mirror { .. } = symmetry else {
        return None;
    };
    sample_sets(surface).into_iter().find_map(|set| uv_mirror_on(surface, symmetry, &thinned(set), tolerance_mm))
}

/// [`uv_mirror`] fitted to and checked on one sample set.
fn uv_mirror_on(
    surface: &dyn ReferenceSurface,
    symmetry: &Symmetry,
    samples: &[Sample],
    tolerance_mm: f64,
) -> Option<UvMirror> {
    let (a, b) = fit_uv_map(surface, symmetry, samples, tolerance_mm, |a| {
        // a reflection: a² = 1, det a = −1
        (a.determinant() + 1.0).abs() <= 1e-3
            && (a * a - DMat2::IDENTITY).to_cols_array().iter().all(|x| x.abs() < 1e-3)
    })?;
    // the fixed line: direction along a + 1 (rank one for a reflection), through the midpoints
    let fix = a + DMat2::IDENTITY;
    let dir = if fix.x_axis.length() >= fix.y_axis.length() { fix.x_axis } else { fix.y_axis }.normalize();
    let line_normal = dir.perp();
    let line_point = samples.iter().map(|s| 0.5 * (s.uv + a * s.uv + b)).sum::<DVec2>() / samples.len() as f64;
    Some(UvMirror { a, b, line_point, line_normal })
}

/// The rotation `symmetry` as an affine map of `surface`'s (u, v) domain, when the
/// parametrisation carries it (a plane projection, a rotationally symmetric control net) and
/// its fixed point lies in the domain: every sample's mapped (u, v) must land within
/// `tolerance_mm` (in 3D) of the surface point closest to the sample's image. `None` otherwise
/// (a mirror; a surface of revolution parametrised by its angle, whose rotation shifts the
/// domain and fixes no point of it).
pub fn uv_rotation(surface: &dyn ReferenceSurface, symmetry: &Symmetry, tolerance_mm: f64) -> Option<UvRotation> {
    let Symmetry::Rotation { order, .. } = *symmetry else {
        return None;
    };
    if order < 2 {
        return None;
    }
    sample_sets(surface).into_iter().find_map(|set| {
        let samples = thinned(set);
        let (a, b) = fit_uv_map(surface, symmetry, &samples, tolerance_mm, |a| {
            // orientation kept, and a^order = 1
            let power = (0..order).fold(DMat2::IDENTITY, |m, _| a * m);
            (a.determinant() - 1.0).abs() <= 1e-3
                && (power - DMat2::IDENTITY).to_cols_array().iter().all(|x| x.abs() < 1e-3)
                && (DMat2::IDENTITY - a).determinant().abs() > 1e-6
        })?;
        // the fixed point: (1 − a) c = b
        let centre = (DMat2::IDENTITY - a).inverse() * b;
        let d = surface.domain();
        (centre.is_finite() && centre.cmpge(d.min).all() && centre.cmple(d.max).all()).then_some(UvRotation {
            a,
            b,
            centre,
            order,
        })
    })
}

/// The affine map of the (u, v) domain that carries `symmetry` on `samples`, least squares over
/// the (u, v) of each sample's image's closest point, when its linear part passes `accept` and
/// it reproduces the closest-point map within `tolerance_mm` at every sample.
fn fit_uv_map(
    surface: &dyn ReferenceSurface,
    symmetry: &Symmetry,
    samples: &[Sample],
    tolerance_mm: f64,
    accept: impl Fn(DMat2) -> bool,
) -> Option<(DMat2, DVec2)> {
    if samples.len() < 16 {
        return None;
    }
    let closest: Vec<(DVec2, DVec3)> = samples
        .par_iter()
        .map(|s| {
            let c = surface.closest_point(symmetry.apply(s.point), Some(s.uv));
            (c.uv, c.point)
        })
        .collect();
    // least squares for each image coordinate as a + b u + c v
    let mut ata = DMat3::ZERO;
    let (mut atx, mut aty) = (DVec3::ZERO, DVec3::ZERO);
    let scale = {
        let b = surface.domain();
        b.size().max_element().max(f64::MIN_POSITIVE)
    };
    let origin = samples[0].uv;
    for (s, (im, _)) in samples.iter().zip(&closest) {
        let r = DVec3::new(1.0, (s.uv.x - origin.x) / scale, (s.uv.y - origin.y) / scale);
        ata += DMat3::from_cols(r * r.x, r * r.y, r * r.z);
        atx += r * ((im.x - origin.x) / scale);
        aty += r * ((im.y - origin.y) / scale);
    }
    if ata.determinant().abs() < 1e-18 {
        return None;
    }
    let inv = ata.inverse();
    let (cx, cy) = (inv * atx, inv * aty);
    // in unscaled coordinates: im = origin + scale * (c0 + c1 (u - o) / scale + c2 (v - o) / scale)
    let a = DMat2::from_cols(DVec2::new(cx.y, cy.y), DVec2::new(cx.z, cy.z));
    let b = origin + scale * DVec2::new(cx.x, cy.x) - a * origin;
    if !accept(a) {
        return None;
    }
    // the affine map must reproduce the closest-point map of the symmetry
    let fits = samples.par_iter().zip(&closest).all(|(s, c)| surface.point(a * s.uv + b).distance(c.1) <= tolerance_mm);
    fits.then_some((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;

    #[test]
    fn the_dome_patch_is_mirror_symmetric_about_its_middle_meridian() {
        // the dome fixture spans a quarter turn: one mirror plane through its middle meridian
        let dome = shapes::dome();
        let r = detect(&dome, 1.0);
        assert!(!r.mirrors.is_empty(), "{r:?}");
        let Symmetry::Mirror { normal, max_error_mm, .. } = r.mirrors[0] else { panic!() };
        assert!(max_error_mm < 1.0);
        // the meridian plane at 45° contains the z axis: its normal is horizontal
        assert!(normal.z.abs() < 1e-3, "{normal}");
        let m = uv_mirror(&dome, &r.mirrors[0], 1.0).expect("the dome's parametrisation carries its mirror");
        // the fixed line is an iso-line of the parameter along the turn
        assert!(m.line_normal.x.abs() > 0.999 || m.line_normal.y.abs() > 0.999, "{m:?}");
    }

    #[test]
    fn the_nearest_sample_is_found_among_many_coincident_ones() {
        // a net collapsed onto a few points (the fuzzers' favourite) gives thousands of equal
        // coordinates on every axis: the tree must still answer, and answer the nearest
        let samples: Vec<Sample> = (0..5_000)
            .map(|k| {
                let point = if k % 1_000 == 999 { DVec3::new(k as f64, 0.0, 0.0) } else { DVec3::ZERO };
                Sample { uv: DVec2::new(k as f64, 1.0), point, weight: 1.0 }
            })
            .collect();
        let set = SampleSet::new(samples);
        assert_eq!(set.nearest_uv(DVec3::new(2_990.0, 1.0, 0.0)), DVec2::new(2_999.0, 1.0));
        assert_eq!(set.nearest_uv(DVec3::new(-3.0, 0.0, 0.0)).y, 1.0);
        // a flat design's samples all share one height
        let flat = SampleSet::new(
            (0..64 * 64)
                .map(|k| {
                    let (i, j) = ((k % 64) as f64, (k / 64) as f64);
                    Sample { uv: DVec2::new(i, j), point: DVec3::new(i * 10.0, j * 10.0, 5.0), weight: 1.0 }
                })
                .collect(),
        );
        assert_eq!(flat.nearest_uv(DVec3::new(331.0, 119.0, 0.0)), DVec2::new(33.0, 12.0));
    }

    #[test]
    fn a_flat_square_has_its_five_mirror_planes_each_once() {
        // four in its plane (two axes, two diagonals) and the plane it lies in; the fan of trial
        // directions around the equal moments found neighbours of each and refined them into
        // duplicates (6 were reported)
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let square = crate::geometry::NurbsSurface::new(
            1,
            1,
            vec![0.0, 0.0, 1.0, 1.0],
            vec![0.0, 0.0, 1.0, 1.0],
            &[vec![p(0.0, 0.0), p(0.0, 1000.0)], vec![p(1000.0, 0.0), p(1000.0, 1000.0)]],
            None,
        )
        .unwrap();
        let r = detect(&square, 1.0);
        assert_eq!(r.mirrors.len(), 5, "{}", r.summary());
        let normals: Vec<DVec3> = r
            .mirrors
            .iter()
            .map(|m| if let Symmetry::Mirror { normal, .. } = m { *normal } else { DVec3::ZERO })
            .collect();
        for (k, a) in normals.iter().enumerate() {
            for b in &normals[k + 1..] {
                assert!(a.dot(*b).abs() < 0.99, "two mirrors {a} and {b} are one plane");
            }
        }
        assert!(matches!(r.rotation, Some(Symmetry::Rotation { order: 4, .. })), "{}", r.summary());
    }

    #[test]
    fn a_mesh_whose_vertices_are_symmetric_is_found_so_whichever_way_its_diagonals_run() {
        // Williams's Great Court roof as rings and spokes whose diagonals alternate the other way
        // in the mirror image (31 spokes along its north side): its faces' interiors are off
        // their images by up to a tenth of a metre, its vertices mirror onto vertices
        let mesh = shapes::great_court::mesh(38, 31, 12);
        let surface = crate::geometry::MeshSurface::new(mesh.clone()).unwrap();
        let mirror = |p: DVec3| DVec3::new(-p.x, p.y, p.z);
        let off = mesh
            .faces
            .iter()
            .map(|f| {
                let centre = f.iter().map(|v| mesh.positions[*v as usize]).sum::<DVec3>() / 3.0;
                surface.closest_point(mirror(centre), None).distance
            })
            .fold(0.0, f64::max);
        assert!(off > 100.0, "the faceting is not asymmetric: {off} mm");
        let r = detect(&surface, 5.0);
        assert_eq!(r.mirrors.len(), 1, "{}", r.summary());
        let Symmetry::Mirror { point, normal, max_error_mm } = r.mirrors[0] else { panic!() };
        assert!(normal.x.abs() > 0.999_999 && point.x.abs() < 1.0 && max_error_mm < 1.0, "{:?}", r.mirrors[0]);
        assert!(r.rotation.is_none(), "{}", r.summary());
        // the mirror is carried by the flattening (a projection onto the roof's plane)
        assert!(uv_mirror(&surface, &r.mirrors[0], 5.0).is_some());
    }

    #[test]
    fn the_saddle_fixture_has_no_symmetry_at_a_millimetre() {
        let r = detect(&shapes::saddle(), 1.0);
        assert!(r.mirrors.is_empty() && r.rotation.is_none(), "{}", r.summary());
    }
}
