//! Rational NURBS curves in the (u, v) parameter plane: the trimming curves of a trimmed surface.
//! Evaluated with the surface's knot machinery and sampled adaptively into polylines.

use glam::DVec2;
use thiserror::Error;

use super::knots::{KnotError, KnotVector};

/// Why a curve is invalid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CurveError {
    #[error(transparent)]
    Knots(#[from] KnotError),
    #[error("{weights} weights for {points} control points")]
    WeightCount { weights: usize, points: usize },
    #[error("control point {index} is not finite")]
    NotFinite { index: usize },
    #[error("weight {value} of control point {index} must be finite and > 0")]
    BadWeight { index: usize, value: f64 },
}

/// A (rational) NURBS curve in the plane.
#[derive(Debug, Clone)]
pub struct NurbsCurve2 {
    knots: KnotVector,
    /// Control points premultiplied by their weights, and the weights.
    points: Vec<(DVec2, f64)>,
}

impl NurbsCurve2 {
    /// A curve of `degree` over complete `knots` (count + degree + 1).
    ///
    /// # Errors
    /// [`CurveError`] for bad knots, weights or coordinates.
    pub fn new(degree: usize, knots: Vec<f64>, points: &[DVec2], weights: Option<&[f64]>) -> Result<Self, CurveError> {
        let knots = KnotVector::new(knots, degree, points.len())?;
        if let Some(w) = weights {
            if w.len() != points.len() {
                return Err(CurveError::WeightCount { weights: w.len(), points: points.len() });
            }
        }
        let mut out = Vec::with_capacity(points.len());
        for (index, p) in points.iter().enumerate() {
            if !p.is_finite() {
                return Err(CurveError::NotFinite { index });
            }
            let w = weights.map_or(1.0, |w| w[index]);
            if !(w.is_finite() && w > 0.0) {
                return Err(CurveError::BadWeight { index, value: w });
            }
            out.push((*p * w, w));
        }
        Ok(Self { knots, points: out })
    }

    /// The parameter domain.
    pub fn domain(&self) -> (f64, f64) {
        self.knots.domain()
    }

    /// Point at `t` (clamped into the domain).
    pub fn point(&self, t: f64) -> DVec2 {
        let (span, ders) = self.knots.basis_derivatives(t, 0);
        let p = self.knots.degree();
        let (mut num, mut den) = (DVec2::ZERO, 0.0);
        for j in 0..=p {
            let (pw, w) = self.points[span - p + j];
            num += pw * ders[0][j];
            den += w * ders[0][j];
        }
        num / den
    }

    /// A polyline through the curve over `[t0, t1]` (reversed when `t0 > t1`): the ends, every
    /// distinct knot inside, and midpoints added wherever the chord strays more than `tolerance`
    /// from the curve (checked at the quarter points), down to `max_depth` halvings.
    pub fn sample(&self, t0: f64, t1: f64, tolerance: f64) -> Vec<DVec2> {
        let (lo, hi) = (t0.min(t1), t0.max(t1));
        let mut breaks = vec![lo];
        for &k in self.knots.knots() {
            if k > lo && k < hi && breaks.last().is_some_and(|b| k > *b) {
                breaks.push(k);
            }
        }
        breaks.push(hi);
        let mut out = vec![self.point(lo)];
        for w in breaks.windows(2) {
            self.refine(w[0], w[1], tolerance, 0, &mut out);
        }
        if t0 > t1 {
            out.reverse();
        }
        out
    }

    fn refine(&self, a: f64, b: f64, tolerance: f64, depth: usize, out: &mut Vec<DVec2>) {
        const MAX_DEPTH: usize = 12;
        let (pa, pb) = (self.point(a), self.point(b));
        let straight = self.knots.degree() == 1 && self.points.iter().all(|p| p.1 == self.points[0].1);
        let off = |t: f64| {
            let q = self.point(t);
            super::region::closest_on_segment(q, pa, pb).distance(q)
        };
        let bent = !straight && depth < MAX_DEPTH && {
            let (m, q1, q3) = ((a + b) * 0.5, a + 0.25 * (b - a), a + 0.75 * (b - a));
            off(m).max(off(q1)).max(off(q3)) > tolerance || depth < 2
        };
        if bent {
            let m = (a + b) * 0.5;
            self.refine(a, m, tolerance, depth + 1, out);
            self.refine(m, b, tolerance, depth + 1, out);
        } else {
            out.push(pb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rational_quarter_circle_is_sampled_within_tolerance() {
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let c = NurbsCurve2::new(
            2,
            vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            &[DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)],
            Some(&[1.0, w, 1.0]),
        )
        .unwrap();
        for t in [0.0, 0.3, 0.5, 0.9, 1.0] {
            assert!((c.point(t).length() - 1.0).abs() < 1e-12);
        }
        let poly = c.sample(0.0, 1.0, 1e-4);
        assert!(poly.len() > 10);
        // chord midpoints stay within the tolerance of the circle
        for s in poly.windows(2) {
            let mid = (s[0] + s[1]) * 0.5;
            assert!(1.0 - mid.length() <= 1e-4 * 1.01, "{}", 1.0 - mid.length());
        }
        let back = c.sample(1.0, 0.0, 1e-4);
        assert_eq!(back.first(), poly.last());
    }

    #[test]
    fn a_line_is_its_two_ends() {
        let c = NurbsCurve2::new(1, vec![0.0, 0.0, 5.0, 5.0], &[DVec2::ZERO, DVec2::new(5.0, 0.0)], None).unwrap();
        assert_eq!(c.sample(0.0, 5.0, 1e-6), vec![DVec2::ZERO, DVec2::new(5.0, 0.0)]);
        assert!(matches!(
            NurbsCurve2::new(1, vec![0.0, 0.0, 5.0, 5.0], &[DVec2::ZERO, DVec2::X], Some(&[1.0, 0.0])),
            Err(CurveError::BadWeight { index: 1, .. })
        ));
    }
}
