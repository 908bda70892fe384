//! Triangular grid over a rectangular UV domain.
//!
//! The first stage of the method: nodes on a regular (u, v) lattice, each quad cut by one diagonal
//! (all the same way, or alternating like a checkerboard). The density is a node count or a target
//! edge length in mm measured along the surface. Every vertex keeps its (u, v).

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::{DomainSides, Mesh, ReferenceSurface};

/// How dense the grid is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Density {
    /// Quads along u and along v.
    Grid { u: usize, v: usize },
    /// Target length (mm) of the quad sides, measured along the surface's iso-curves.
    EdgeLength { mm: f64 },
}

impl Default for Density {
    fn default() -> Self {
        Density::EdgeLength { mm: 1_000.0 }
    }
}

/// Which way the quads are cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiagonalPattern {
    /// Checkerboard: the diagonal flips from quad to quad (vertex valence alternates 4 and 8).
    #[default]
    Alternating,
    /// Every quad cut the same way (valence 6: a topologically regular triangular lattice).
    Uniform,
}

impl std::str::FromStr for DiagonalPattern {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "alternating" => Ok(Self::Alternating),
            "uniform" => Ok(Self::Uniform),
            _ => Err(format!("unknown diagonal pattern '{s}' (expected alternating or uniform)")),
        }
    }
}

/// Options of [`grid`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridOptions {
    /// Density of the lattice (default: 1,000 mm edges).
    pub density: Density,
    /// Diagonal pattern (default alternating).
    pub pattern: DiagonalPattern,
    /// Where the grid lines sit (default: equal parameter steps).
    pub spacing: Spacing,
}

/// Where the grid's nodes sit along the iso-curves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    /// Equal steps of u and v.
    #[default]
    Parameter,
    /// Equal arc length: v-lines at equal steps of length along the middle v-iso-curve, and on
    /// each of them nodes at equal steps of length. On a surface of revolution parametrised by
    /// profile and angle, every ring of panels is then congruent (a lattice along the generators).
    ArcLength,
}

/// Why a grid could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GridError {
    #[error("a grid needs at least 1 × 1 quads, got {u} × {v}")]
    TooFew { u: usize, v: usize },
    #[error("edge length must be finite and > 0 mm, got {mm}")]
    BadEdgeLength { mm: f64 },
    #[error("{u} × {v} quads is more than the {max} triangles tessera handles in one run")]
    TooMany { u: usize, v: usize, max: usize },
    #[error(
        "the surface collapses to a point on a side of constant u and on a side of constant v: no grid of rows \
         reaches both poles; split the patch between them"
    )]
    PolesBothWays,
}

/// Most triangles one grid may have (a guard against a typo like `--edge-length 0.01`).
pub const MAX_TRIANGLES: usize = 20_000_000;

/// Samples per iso-curve when measuring surface lengths.
const LENGTH_SAMPLES: usize = 64;
/// Iso-curves measured per direction.
const ISO_CURVES: usize = 9;

/// Mean length (mm) of the u- and v-iso-curves of `surface`.
pub fn iso_curve_lengths(surface: &dyn ReferenceSurface) -> DVec2 {
    iso_curve_stats(surface).0
}

/// Mean and longest length (mm) of the u- and v-iso-curves of `surface`, of [`ISO_CURVES`] each.
fn iso_curve_stats(surface: &dyn ReferenceSurface) -> (DVec2, DVec2) {
    let d = surface.domain();
    let (mut sum, mut max) = (DVec2::ZERO, DVec2::ZERO);
    for c in 0..ISO_CURVES {
        let s = c as f64 / (ISO_CURVES - 1) as f64;
        let (mut lu, mut lv) = (0.0, 0.0);
        let (mut pu, mut pv) = (surface.point(d.lerp(DVec2::new(0.0, s))), surface.point(d.lerp(DVec2::new(s, 0.0))));
        for k in 1..=LENGTH_SAMPLES {
            let t = k as f64 / LENGTH_SAMPLES as f64;
            let qu = surface.point(d.lerp(DVec2::new(t, s)));
            let qv = surface.point(d.lerp(DVec2::new(s, t)));
            lu += qu.distance(pu);
            lv += qv.distance(pv);
            pu = qu;
            pv = qv;
        }
        sum += DVec2::new(lu, lv);
        max = max.max(DVec2::new(lu, lv));
    }
    (sum / ISO_CURVES as f64, max)
}

/// Quad counts (u, v) for `density` on `surface` (on a patch with a pole, the count along its
/// rows is the longest row's: see [`grid`]).
///
/// # Errors
/// [`GridError`] for an empty grid, a non-positive edge length or an absurdly dense grid.
pub fn quad_counts(surface: &dyn ReferenceSurface, density: Density) -> Result<(usize, usize), GridError> {
    let (u, v) = match density {
        Density::Grid { u, v } => (u, v),
        Density::EdgeLength { mm } => {
            if !(mm.is_finite() && mm > 0.0) {
                return Err(GridError::BadEdgeLength { mm });
            }
            // a patch with a pole: its rows are cut by their own lengths (see [`rings`]), and the
            // longest sets the count
            let sides = DomainSides::of(surface);
            let (mean, max) = iso_curve_stats(surface);
            let l = DVec2::new(
                if sides.has_pole(true) { max.x } else { mean.x },
                if sides.has_pole(false) { max.y } else { mean.y },
            );
            let u = (l.x / mm).round().max(1.0);
            let v = (l.y / mm).round().max(1.0);
            if u * v * 2.0 > MAX_TRIANGLES as f64 {
                return Err(GridError::TooMany { u: u as usize, v: v as usize, max: MAX_TRIANGLES });
            }
            (u as usize, v as usize)
        }
    };
    if u == 0 || v == 0 {
        return Err(GridError::TooFew { u, v });
    }
    if u.saturating_mul(v).saturating_mul(2) > MAX_TRIANGLES {
        return Err(GridError::TooMany { u, v, max: MAX_TRIANGLES });
    }
    Ok((u, v))
}

/// Triangulates the UV domain of `surface` as a regular grid and lifts it onto the surface.
///
/// Faces are counter-clockwise in (u, v), so their normals agree with `∂u × ∂v`.
///
/// # Errors
/// See [`quad_counts`].
///
/// # Complexity
/// O(n) in the number of vertices.
pub fn grid(surface: &dyn ReferenceSurface, options: &GridOptions) -> Result<Mesh, GridError> {
    let (nu, nv) = quad_counts(surface, options.density)?;
    let sides = DomainSides::of(surface);
    match (sides.has_pole(true), sides.has_pole(false)) {
        (false, false) => {}
        (true, true) => return Err(GridError::PolesBothWays),
        (along_u, _) => return Ok(rings(surface, options, if along_u { (nu, nv) } else { (nv, nu) }, along_u, &sides)),
    }
    let d = surface.domain();
    let mut uvs = Vec::with_capacity((nu + 1) * (nv + 1));
    match options.spacing {
        Spacing::Parameter => {
            for i in 0..=nu {
                for j in 0..=nv {
                    uvs.push(d.lerp(DVec2::new(i as f64 / nu as f64, j as f64 / nv as f64)));
                }
            }
        }
        Spacing::ArcLength => {
            // t along each direction at equal length; v from the middle iso-curve u = ½
            let vs = equal_lengths(|t| surface.point(d.lerp(DVec2::new(0.5, t))), nv);
            let rows: Vec<Vec<f64>> =
                vs.iter().map(|&v| equal_lengths(|t| surface.point(d.lerp(DVec2::new(t, v))), nu)).collect();
            for i in 0..=nu {
                for (j, &v) in vs.iter().enumerate() {
                    uvs.push(d.lerp(DVec2::new(rows[j][i], v)));
                }
            }
        }
    }
    let id = |i: usize, j: usize| (i * (nv + 1) + j) as u32;
    let mut faces = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, e) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let main_diagonal = match options.pattern {
                DiagonalPattern::Uniform => true,
                DiagonalPattern::Alternating => (i + j) % 2 == 0,
            };
            if main_diagonal {
                faces.push([a, b, c]);
                faces.push([a, c, e]);
            } else {
                faces.push([a, b, e]);
                faces.push([b, c, e]);
            }
        }
    }
    use rayon::prelude::*;
    let positions = uvs.par_iter().map(|uv| surface.point(*uv)).collect();
    Ok(Mesh { positions, uvs: Some(uvs), faces })
}

/// The grid of a patch with a pole: rows along the iso-curves parallel to the collapsed side(s)
/// (`along_u`: curves of constant v, running along u), each cut into as many pieces as its length
/// calls for, and neighbouring rows stitched by a zipper of triangles. A collapsed row is one
/// node, so the rows next to it close in a fan of sound panels instead of slivers.
///
/// `counts` is (pieces of the longest row, rows). Towards a pole a row's count halves while its
/// pieces stay within √2 of the longest row's, so a ring of panels repeats around a surface of
/// revolution even where the count changes; where it cannot halve (an odd count) it is rounded
/// to the row's length. A pole's node sits on a corner of the domain (s = 0 of its row), so the
/// relaxation keeps it fixed. Faces are counter-clockwise in (u, v) as [`grid`]'s are.
///
/// # Complexity
/// O(n) in the number of vertices.
fn rings(
    surface: &dyn ReferenceSurface,
    options: &GridOptions,
    (pieces, rows): (usize, usize),
    along_u: bool,
    sides: &DomainSides,
) -> Mesh {
    let d = surface.domain();
    // (s along a row, t across the rows) in [0, 1]² → (u, v)
    let uv_of = |s: f64, t: f64| if along_u { d.lerp(DVec2::new(s, t)) } else { d.lerp(DVec2::new(t, s)) };
    let at = |s: f64, t: f64| surface.point(uv_of(s, t));
    let (start_pole, end_pole) =
        if along_u { (sides.collapsed[0], sides.collapsed[2]) } else { (sides.collapsed[3], sides.collapsed[1]) };
    let ts: Vec<f64> = match options.spacing {
        Spacing::Parameter => (0..=rows).map(|j| j as f64 / rows as f64).collect(),
        Spacing::ArcLength => equal_lengths(|t| at(0.5, t), rows),
    };
    let length = |t: f64| {
        (1..=LENGTH_SAMPLES)
            .map(|k| at(k as f64 / LENGTH_SAMPLES as f64, t).distance(at((k - 1) as f64 / LENGTH_SAMPLES as f64, t)))
            .sum::<f64>()
    };
    let lengths: Vec<f64> = ts.iter().map(|&t| length(t)).collect();
    let piece = lengths.iter().fold(0.0, |m: f64, l| m.max(*l)) / pieces as f64;
    let counts: Vec<usize> = (0..=rows)
        .map(|j| {
            if (j == 0 && start_pole.is_some()) || (j == rows && end_pole.is_some()) {
                return 0;
            }
            let l = lengths[j];
            let mut n = pieces;
            while n % 2 == 0 && l / (n / 2) as f64 <= std::f64::consts::SQRT_2 * piece {
                n /= 2;
            }
            if l / (n as f64) < piece / std::f64::consts::SQRT_2 {
                n = n.min(((l / piece).round() as usize).max(1));
            }
            n
        })
        .collect();
    let mut uvs = Vec::new();
    let mut first = Vec::with_capacity(rows + 1); // index of each row's first node
    for (j, &n) in counts.iter().enumerate() {
        first.push(uvs.len() as u32);
        let t = ts[j];
        let ss: Vec<f64> = match (n, options.spacing) {
            (0, _) => vec![0.0],
            (_, Spacing::Parameter) => (0..=n).map(|i| i as f64 / n as f64).collect(),
            (_, Spacing::ArcLength) => equal_lengths(|s| at(s, t), n),
        };
        uvs.extend(ss.into_iter().map(|s| uv_of(s, t)));
    }
    let mut faces = Vec::new();
    for j in 0..rows {
        let (a0, b0, na, nb) = (first[j], first[j + 1], counts[j], counts[j + 1]);
        let (mut i, mut k) = (0, 0);
        while i < na || k < nb {
            // advance along the row whose next node comes first; on a tie, cut the quad as the
            // diagonal pattern says
            let along_a = if i == na {
                false
            } else if k == nb {
                true
            } else {
                match ((i + 1) * nb).cmp(&((k + 1) * na)) {
                    std::cmp::Ordering::Less => true,
                    std::cmp::Ordering::Greater => false,
                    std::cmp::Ordering::Equal => match options.pattern {
                        DiagonalPattern::Uniform => false,
                        DiagonalPattern::Alternating => (i + j) % 2 != 0,
                    },
                }
            };
            let (ai, bk) = (a0 + i as u32, b0 + k as u32);
            if along_a {
                faces.push([ai, ai + 1, bk]);
                i += 1;
            } else {
                faces.push([ai, bk + 1, bk]);
                k += 1;
            }
        }
    }
    if !along_u {
        // (s, t) = (v, u) turns the winding over
        for f in &mut faces {
            f.swap(1, 2);
        }
    }
    use rayon::prelude::*;
    let mut positions: Vec<_> = uvs.par_iter().map(|uv| surface.point(*uv)).collect();
    // a pole's node is the pole exactly, whatever the evaluation's rounding
    for (j, pole) in [(0, start_pole), (rows, end_pole)] {
        if let (Some(p), 0) = (pole, counts[j]) {
            positions[first[j] as usize] = p;
        }
    }
    Mesh { positions, uvs: Some(uvs), faces }
}

/// Samples along an iso-curve for the arc-length spacing.
const ARC_SAMPLES: usize = 2048;

/// Parameters in [0, 1] that cut the curve `c` into `n` pieces of equal length (by a dense chord
/// polygon, inverted piecewise-linearly); the ends are exactly 0 and 1.
fn equal_lengths(c: impl Fn(f64) -> glam::DVec3, n: usize) -> Vec<f64> {
    let mut cumulative = vec![0.0; ARC_SAMPLES + 1];
    let mut prev = c(0.0);
    for k in 1..=ARC_SAMPLES {
        let p = c(k as f64 / ARC_SAMPLES as f64);
        cumulative[k] = cumulative[k - 1] + p.distance(prev);
        prev = p;
    }
    let total = cumulative[ARC_SAMPLES];
    (0..=n)
        .map(|i| {
            if i == 0 || total == 0.0 {
                return i as f64 / n as f64;
            }
            if i == n {
                return 1.0;
            }
            let target = total * i as f64 / n as f64;
            let k = cumulative.partition_point(|l| *l < target).clamp(1, ARC_SAMPLES);
            let (l0, l1) = (cumulative[k - 1], cumulative[k]);
            let f = if l1 > l0 { (target - l0) / (l1 - l0) } else { 0.0 };
            (k as f64 - 1.0 + f) / ARC_SAMPLES as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use glam::DVec3;

    #[test]
    fn grid_counts_and_orientation() {
        let s = shapes::saddle();
        for pattern in [DiagonalPattern::Alternating, DiagonalPattern::Uniform] {
            let m = grid(&s, &GridOptions { density: Density::Grid { u: 6, v: 4 }, pattern, ..Default::default() })
                .unwrap();
            assert_eq!(m.positions.len(), 7 * 5);
            assert_eq!(m.faces.len(), 48);
            assert!(m.validate().is_empty());
            let t = m.topology();
            assert_eq!(t.boundary_loops.len(), 1);
            assert_eq!(t.boundary_loops[0].len(), 2 * (6 + 4));
            for f in 0..m.faces.len() {
                let uv = m.uvs.as_ref().unwrap();
                let [a, b, c] = m.faces[f].map(|v| uv[v as usize]);
                assert!((b - a).perp_dot(c - a) > 0.0, "face {f} is clockwise in uv");
                let centroid = (a + b + c) / 3.0;
                assert!(m.face_normal(f).dot(s.normal(centroid)) > 0.9);
            }
        }
    }

    /// A surface of revolution (the dome: a sphere patch of latitude × longitude) laid out at equal
    /// arc length with uniform diagonals has two panel types per ring, where equal parameter steps
    /// (the rational arc is not parametrised by angle) leave almost every panel unique.
    #[test]
    fn arc_length_lattice_gives_two_types_per_ring_on_a_surface_of_revolution() {
        let s = shapes::dome();
        let count = |spacing| {
            let o = GridOptions { density: Density::Grid { u: 24, v: 10 }, pattern: DiagonalPattern::Uniform, spacing };
            let m = grid(&s, &o).unwrap();
            assert!(m.validate().is_empty());
            let keys: Vec<_> = (0..m.faces.len()).map(|f| crate::panels::panel_key(m.triangle(f))).collect();
            crate::panels::bin(&keys, 0.05).unwrap().type_count()
        };
        // which direction is the ring: the dome's u runs along the latitude circles
        let rings = 10;
        let lattice = count(Spacing::ArcLength);
        assert!(lattice <= 2 * rings, "{lattice} types for {rings} rings");
        assert!(count(Spacing::Parameter) > 4 * rings);
    }

    /// `s` with its u and v swapped (the same surface, parametrised the other way round).
    fn transposed(s: &crate::geometry::NurbsSurface) -> crate::geometry::NurbsSurface {
        let (nu, nv) = s.counts();
        let (du, dv) = s.degrees();
        let points: Vec<Vec<_>> = (0..nv).map(|j| (0..nu).map(|i| s.control_point(i, j).0).collect()).collect();
        let weights: Vec<Vec<_>> = (0..nv).map(|j| (0..nu).map(|i| s.control_point(i, j).1).collect()).collect();
        let (ku, kv) = (s.knots_u().knots().to_vec(), s.knots_v().knots().to_vec());
        crate::geometry::NurbsSurface::new(dv, du, kv, ku, &points, Some(&weights)).unwrap()
    }

    /// A sphere patch up to its pole, parametrised either way round: the rows close in a fan, the
    /// pole is one node, the mesh is one disc with every corner above 20°, counter-clockwise in
    /// (u, v) and facing the surface's normal; towards the pole the rows' counts halve.
    #[test]
    fn a_pole_closes_in_a_fan_of_sound_panels() {
        let radius = 10_000.0;
        let s = shapes::sphere_patch(radius, 0.0, 90.0, 0.0, 90.0);
        let pole = DVec3::new(0.0, 0.0, radius);
        for (surface, along_u) in [(s.clone(), true), (transposed(&s), false)] {
            let sides = DomainSides::of(&surface);
            assert!(sides.has_pole(along_u));
            assert!(!sides.has_pole(!along_u));
            for spacing in [Spacing::Parameter, Spacing::ArcLength] {
                let o = GridOptions { density: Density::EdgeLength { mm: 1_000.0 }, spacing, ..Default::default() };
                let m = grid(&surface, &o).unwrap();
                assert!(m.validate().is_empty(), "{:?}", m.validate());
                assert_eq!(m.positions.iter().filter(|p| p.distance(pole) < 1e-6).count(), 1);
                assert!(m.positions.iter().all(|p| p.distance(pole) < 1e-6 || p.distance(pole) > 500.0));
                let t = m.topology();
                assert_eq!(t.boundary_loops.len(), 1);
                assert_eq!(m.vertex_count() + m.faces.len() - t.edges.len(), 1, "a disc (Euler characteristic 1)");
                let uv = m.uvs.as_ref().unwrap();
                for f in 0..m.faces.len() {
                    let [a, b, c] = m.faces[f].map(|v| uv[v as usize]);
                    assert!((b - a).perp_dot(c - a) > 0.0, "face {f} is clockwise in uv");
                    let centroid = (a + b + c) / 3.0;
                    assert!(m.face_normal(f).dot(surface.normal(centroid)) > 0.9, "face {f} faces away");
                    let [p, q, r] = m.triangle(f);
                    let smallest = [(p, q, r), (q, r, p), (r, p, q)]
                        .iter()
                        .map(|(a, b, c)| (b - a).angle_between(c - a).to_degrees())
                        .fold(f64::MAX, f64::min);
                    assert!(smallest > 20.0, "face {f}: a {smallest:.1}° corner");
                }
            }
        }
        // the equator has 16 pieces of about 1 m; the row next to the pole (π/2 · 1 m long) has 2
        let m = grid(&s, &GridOptions { density: Density::EdgeLength { mm: 1_000.0 }, ..Default::default() }).unwrap();
        let on = |z: f64| m.positions.iter().filter(|p| (p.z - z).abs() < 1e-6).count();
        assert_eq!(on(0.0), 17);
        let below_pole = m.positions.iter().map(|p| p.z).filter(|z| *z < radius).fold(f64::MIN, f64::max);
        assert_eq!(on(below_pole), 3, "the last ring before the pole: 2 pieces");
    }

    /// A patch that collapses on a side of constant u and on a side of constant v is refused.
    #[test]
    fn poles_on_both_directions_are_refused() {
        let c = DVec3::new(5.0, 5.0, 2.0);
        let points = vec![
            vec![DVec3::ZERO, DVec3::new(0.0, 3.0, 0.5), c],
            vec![DVec3::new(3.0, 0.0, 0.5), DVec3::new(3.0, 3.0, 1.5), c],
            vec![c, c, c],
        ];
        let k = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let s = crate::geometry::NurbsSurface::new(2, 2, k.clone(), k, &points, None).unwrap();
        let o = GridOptions { density: Density::Grid { u: 4, v: 4 }, ..Default::default() };
        assert_eq!(grid(&s, &o).unwrap_err(), GridError::PolesBothWays);
    }

    #[test]
    fn edge_length_density_hits_the_target() {
        let s = shapes::saddle();
        let m = grid(&s, &GridOptions { density: Density::EdgeLength { mm: 1_000.0 }, ..Default::default() }).unwrap();
        assert!((1_300..=1_900).contains(&m.faces.len()), "{} faces", m.faces.len());
        assert!(matches!(quad_counts(&s, Density::EdgeLength { mm: 0.0 }), Err(GridError::BadEdgeLength { .. })));
        assert!(matches!(quad_counts(&s, Density::EdgeLength { mm: 0.001 }), Err(GridError::TooMany { .. })));
        assert!(matches!(quad_counts(&s, Density::Grid { u: 0, v: 3 }), Err(GridError::TooFew { .. })));
    }
}
