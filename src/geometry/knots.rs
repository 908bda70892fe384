//! Knot vectors and B-spline basis functions.
//!
//! A [`KnotVector`] is a validated, non-decreasing, clamped-or-not sequence of parameter values
//! together with the degree it was built for. It evaluates the non-zero basis functions at a
//! parameter and their derivatives (the standard span search and triangular recurrence), which
//! [`super::nurbs::NurbsSurface`] combines in each parameter direction.

use thiserror::Error;

/// Why a knot vector was refused. The reader adds the file and JSON path.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KnotError {
    /// Degree must be at least 1.
    #[error("degree {degree} is below 1")]
    DegreeTooLow { degree: usize },
    /// Degrees above [`MAX_ORDER`] − 1 are not evaluated (architectural surfaces are cubic or
    /// quintic; a higher degree is almost always a broken file).
    #[error(
        "degree {degree} is above the supported maximum {max}: reduce the degree (rebuild the surface) before export"
    )]
    DegreeTooHigh { degree: usize, max: usize },
    /// A surface of degree p needs at least p + 1 control points in that direction.
    #[error("degree {degree} needs at least {} control points, found {count}", degree + 1)]
    TooFewPoints { degree: usize, count: usize },
    /// `len(knots) == count + degree + 1` is violated.
    #[error("knot count is {found} but {count} control points of degree {degree} need {} (count + degree + 1)", count.saturating_add(*degree).saturating_add(1))]
    WrongLength { found: usize, count: usize, degree: usize },
    /// A knot is NaN or infinite.
    #[error("knot {index} is not finite")]
    NotFinite { index: usize },
    /// Knots must not decrease.
    #[error("knots decrease at index {index} ({previous} > {value})")]
    Decreasing { index: usize, previous: f64, value: f64 },
    /// The active domain `[knots[p], knots[n]]` has zero length.
    #[error("the parameter domain [{start}, {end}] is empty")]
    EmptyDomain { start: f64, end: f64 },
    /// The active domain's width overflows (knots near ±1e308).
    #[error("the parameter domain [{start:e}, {end:e}] is wider than a number can hold: rescale the knots")]
    DomainNotFinite { start: f64, end: f64 },
}

/// A validated knot vector for a given degree and control-point count.
#[derive(Debug, Clone, PartialEq)]
pub struct KnotVector {
    knots: Vec<f64>,
    degree: usize,
    count: usize,
}

impl KnotVector {
    /// Builds a knot vector, checking every rule a NURBS direction must obey.
    ///
    /// # Errors
    /// A [`KnotError`] naming the broken rule.
    pub fn new(knots: Vec<f64>, degree: usize, count: usize) -> Result<Self, KnotError> {
        Self::check_degree(degree)?;
        if count < degree + 1 {
            return Err(KnotError::TooFewPoints { degree, count });
        }
        if count.checked_add(degree + 1) != Some(knots.len()) {
            return Err(KnotError::WrongLength { found: knots.len(), count, degree });
        }
        for (i, k) in knots.iter().enumerate() {
            if !k.is_finite() {
                return Err(KnotError::NotFinite { index: i });
            }
            if i > 0 && knots[i - 1] > *k {
                return Err(KnotError::Decreasing { index: i, previous: knots[i - 1], value: *k });
            }
        }
        let (start, end) = (knots[degree], knots[count]);
        if end <= start {
            return Err(KnotError::EmptyDomain { start, end });
        }
        if !(end - start).is_finite() {
            return Err(KnotError::DomainNotFinite { start, end });
        }
        Ok(Self { knots, degree, count })
    }

    /// The degrees tessera evaluates: 1 to [`MAX_ORDER`] − 1.
    ///
    /// # Errors
    /// [`KnotError::DegreeTooLow`] or [`KnotError::DegreeTooHigh`].
    pub fn check_degree(degree: usize) -> Result<(), KnotError> {
        if degree < 1 {
            return Err(KnotError::DegreeTooLow { degree });
        }
        if degree >= MAX_ORDER {
            return Err(KnotError::DegreeTooHigh { degree, max: MAX_ORDER - 1 });
        }
        Ok(())
    }

    /// A clamped uniform knot vector on [0, 1].
    pub fn clamped_uniform(degree: usize, count: usize) -> Result<Self, KnotError> {
        Self::check_degree(degree)?;
        let spans = count.saturating_sub(degree).max(1);
        let mut knots = vec![0.0; degree + 1];
        knots.extend((1..spans).map(|i| i as f64 / spans as f64));
        knots.extend(std::iter::repeat_n(1.0, degree + 1));
        Self::new(knots, degree, count)
    }

    /// The knots.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The degree.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number of control points (basis functions).
    pub fn count(&self) -> usize {
        self.count
    }

    /// The active parameter domain `[knots[p], knots[n]]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.count])
    }

    /// The knot span index `i` with `knots[i] <= t < knots[i+1]` (the last non-empty span at the
    /// domain end). `t` is clamped into the domain.
    ///
    /// # Complexity
    /// O(log n) binary search.
    pub fn span(&self, t: f64) -> usize {
        let (a, b) = self.domain();
        let t = t.clamp(a, b);
        let n = self.count - 1;
        if t >= self.knots[n + 1] {
            // last non-empty span
            let mut i = n;
            while i > self.degree && self.knots[i] >= self.knots[n + 1] {
                i -= 1;
            }
            return i;
        }
        // largest i in [p, n] with knots[i] <= t
        let slice = &self.knots[self.degree..=n];
        let pos = slice.partition_point(|k| *k <= t);
        self.degree + pos - 1
    }

    /// Values and derivatives up to order `nd` of the `p + 1` non-zero basis functions at `t`.
    /// Returns the span and `ders[k][j]` = k-th derivative of `N_{span-p+j}` at `t`.
    /// `nd` is at most 2 here (all the library needs).
    pub fn basis_derivatives(&self, t: f64, nd: usize) -> (usize, [[f64; MAX_ORDER]; 3]) {
        let p = self.degree;
        assert!(p < MAX_ORDER, "degree {p} above the supported maximum {}", MAX_ORDER - 1);
        let nd = nd.min(2);
        let (a, b) = self.domain();
        let t = t.clamp(a, b);
        let span = self.span(t);
        let u = &self.knots;
        let mut ndu = [[0.0f64; MAX_ORDER]; MAX_ORDER];
        let mut left = [0.0f64; MAX_ORDER];
        let mut right = [0.0f64; MAX_ORDER];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = t - u[span + 1 - j];
            right[j] = u[span + j] - t;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut ders = [[0.0f64; MAX_ORDER]; 3];
        for j in 0..=p {
            ders[0][j] = ndu[j][p];
        }
        let mut a2 = [[0.0f64; MAX_ORDER]; 2];
        for r in 0..=p {
            let (mut s1, mut s2) = (0usize, 1usize);
            a2[0][0] = 1.0;
            for k in 1..=nd.min(p) {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if r >= k {
                    a2[s2][0] = a2[s1][0] / ndu[pk + 1][rk as usize];
                    d = a2[s2][0] * ndu[rk as usize][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if (r as isize - 1) <= pk as isize { k - 1 } else { p - r };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a2[s2][j] = (a2[s1][j] - a2[s1][j - 1]) / ndu[pk + 1][idx];
                    d += a2[s2][j] * ndu[idx][pk];
                }
                if r <= pk {
                    a2[s2][k] = -a2[s1][k - 1] / ndu[pk + 1][r];
                    d += a2[s2][k] * ndu[r][pk];
                }
                ders[k][r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut factor = p as f64;
        for k in 1..=nd.min(p) {
            for j in 0..=p {
                ders[k][j] *= factor;
            }
            factor *= (p - k) as f64;
        }
        (span, ders)
    }
}

/// One more than the highest supported degree (basis arrays are stack-allocated).
pub const MAX_ORDER: usize = 12;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_are_checked() {
        assert_eq!(KnotVector::new(vec![0.0, 0.0, 1.0, 1.0], 0, 2), Err(KnotError::DegreeTooLow { degree: 0 }));
        assert_eq!(
            KnotVector::new(vec![0.0, 0.0, 1.0], 1, 2),
            Err(KnotError::WrongLength { found: 3, count: 2, degree: 1 })
        );
        // issue 17: degrees past the evaluator's are refused, not a panic later
        assert_eq!(
            KnotVector::new(vec![0.0; 13].into_iter().chain(vec![1.0; 13]).collect(), 12, 13),
            Err(KnotError::DegreeTooHigh { degree: 12, max: MAX_ORDER - 1 })
        );
        assert_eq!(KnotVector::clamped_uniform(1000, 1001), Err(KnotError::DegreeTooHigh { degree: 1000, max: 11 }));
        // a domain whose width overflows
        assert_eq!(
            KnotVector::new(vec![-1e308, -1e308, 1e308, 1e308], 1, 2),
            Err(KnotError::DomainNotFinite { start: -1e308, end: 1e308 })
        );
        // a count so large that count + degree + 1 overflows is a wrong length, not a wrap
        assert!(matches!(KnotVector::new(vec![0.0, 1.0], 1, usize::MAX - 1), Err(KnotError::WrongLength { .. })));
        assert!(matches!(KnotVector::new(vec![0.0, 0.5, 0.2, 1.0], 1, 2), Err(KnotError::Decreasing { index: 2, .. })));
        assert!(matches!(KnotVector::new(vec![0.0, f64::NAN, 1.0, 1.0], 1, 2), Err(KnotError::NotFinite { index: 1 })));
        assert_eq!(KnotVector::new(vec![0.0; 6], 2, 3), Err(KnotError::EmptyDomain { start: 0.0, end: 0.0 }));
        assert_eq!(
            KnotVector::new(vec![0.0, 0.0, 1.0, 1.0], 2, 1),
            Err(KnotError::TooFewPoints { degree: 2, count: 1 })
        );
    }

    #[test]
    fn span_search_matches_definition() {
        let kv = KnotVector::new(vec![0.0, 0.0, 0.0, 0.3, 0.3, 0.7, 1.0, 1.0, 1.0], 2, 6).unwrap();
        assert_eq!(kv.span(0.0), 2);
        assert_eq!(kv.span(0.29), 2);
        assert_eq!(kv.span(0.3), 4);
        assert_eq!(kv.span(0.8), 5);
        assert_eq!(kv.span(1.0), 5);
    }

    #[test]
    fn cubic_bezier_basis_is_bernstein() {
        let kv = KnotVector::clamped_uniform(3, 4).unwrap();
        let t = 0.3;
        let (_, d) = kv.basis_derivatives(t, 2);
        let s = 1.0 - t;
        let b = [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t];
        let db = [-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t];
        let ddb = [6.0 * s, -12.0 * s + 6.0 * t, 6.0 * s - 12.0 * t, 6.0 * t];
        for j in 0..4 {
            assert!((d[0][j] - b[j]).abs() < 1e-12);
            assert!((d[1][j] - db[j]).abs() < 1e-12);
            assert!((d[2][j] - ddb[j]).abs() < 1e-12);
        }
    }
}
