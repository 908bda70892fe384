//! Triangular grid over a rectangular UV domain.
//!
//! The first stage of the method: nodes on a regular (u, v) lattice, each quad cut by one diagonal
//! (all the same way, or alternating like a checkerboard). The density is a node count or a target
//! edge length in mm measured along the surface. Every vertex keeps its (u, v).

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::{Mesh, ReferenceSurface};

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
}

/// Most triangles one grid may have (a guard against a typo like `--edge-length 0.01`).
pub const MAX_TRIANGLES: usize = 20_000_000;

/// Samples per iso-curve when measuring surface lengths.
const LENGTH_SAMPLES: usize = 64;
/// Iso-curves measured per direction.
const ISO_CURVES: usize = 9;

/// Mean length (mm) of the u- and v-iso-curves of `surface`.
pub fn iso_curve_lengths(surface: &dyn ReferenceSurface) -> DVec2 {
    let d = surface.domain();
    let mut sum = DVec2::ZERO;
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
    }
    sum / ISO_CURVES as f64
}

/// Quad counts (u, v) for `density` on `surface`.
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
            let l = iso_curve_lengths(surface);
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
