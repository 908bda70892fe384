//! A region of the parameter plane bounded by polygon loops: the domain of a trimmed surface or
//! of a flattened mesh.
//!
//! [`UvRegion`] holds one outer loop (counter-clockwise) and any number of holes (clockwise). It
//! answers point-in-region, nearest boundary point and "clamp into the region", each through a
//! uniform grid of the boundary segments, so a query costs O(1) on average instead of a scan of
//! the boundary.

use glam::DVec2;
use thiserror::Error;

use super::surface::UvRect;
use super::uv_grid::UvGrid;

/// Why loops do not make a region.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RegionError {
    #[error("a boundary loop needs at least 3 points, loop {loop_index} has {points}")]
    TooFewPoints { loop_index: usize, points: usize },
    #[error("boundary loop {loop_index} has a non-finite or zero-area outline")]
    Degenerate { loop_index: usize },
    #[error("boundary loops {a} and {b} cross each other (or loop {a} crosses itself) near ({u:.6}, {v:.6})")]
    Crossing { a: usize, b: usize, u: f64, v: f64 },
}

/// A polygonal region of the (u, v) plane with holes.
#[derive(Debug, Clone)]
pub struct UvRegion {
    /// Loop 0 is the outer boundary (counter-clockwise); the others are holes (clockwise).
    loops: Vec<Vec<DVec2>>,
    /// Every boundary segment with the loop it belongs to.
    segments: Vec<Segment>,
    bounds: UvRect,
    grid: UvGrid,
    /// Segments by horizontal strip, for the crossing-number test.
    strips: Strips,
    /// Per grid cell: whether its anchor lies inside.
    cell_inside: Vec<bool>,
    /// Per grid cell that segments touch: a point of it well away from them, whose side is known
    /// (`cell_inside`); a query in the cell counts crossings on its way there. Cells no segment
    /// touches lie wholly on one side and need no anchor.
    cell_anchor: Vec<DVec2>,
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    a: DVec2,
    b: DVec2,
    loop_index: u32,
    /// Position of `a` in its loop.
    index: u32,
}

/// Nearest boundary point of a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryPoint {
    pub point: DVec2,
    pub distance: f64,
    pub loop_index: usize,
}

impl UvRegion {
    /// Builds a region from closed loops (the last point is not repeated). The loop with the
    /// largest area becomes the outer boundary; loops are reoriented as needed.
    ///
    /// # Errors
    /// [`RegionError`] for a loop with fewer than three points or zero area, or loops that cross.
    pub fn new(mut loops: Vec<Vec<DVec2>>) -> Result<Self, RegionError> {
        for (i, lp) in loops.iter().enumerate() {
            if lp.len() < 3 {
                return Err(RegionError::TooFewPoints { loop_index: i, points: lp.len() });
            }
            let a = polygon_area(lp);
            if !(a.is_finite() && a != 0.0) || lp.iter().any(|p| !p.is_finite()) {
                return Err(RegionError::Degenerate { loop_index: i });
            }
        }
        let outer = (0..loops.len())
            .max_by(|&a, &b| polygon_area(&loops[a]).abs().total_cmp(&polygon_area(&loops[b]).abs()))
            .ok_or(RegionError::TooFewPoints { loop_index: 0, points: 0 })?;
        loops.swap(0, outer);
        for (i, lp) in loops.iter_mut().enumerate() {
            let ccw = polygon_area(lp) > 0.0;
            if ccw != (i == 0) {
                lp.reverse();
            }
        }
        let mut segments = Vec::new();
        for (li, lp) in loops.iter().enumerate() {
            for k in 0..lp.len() {
                segments.push(Segment { a: lp[k], b: lp[(k + 1) % lp.len()], loop_index: li as u32, index: k as u32 });
            }
        }
        let mut min = DVec2::splat(f64::INFINITY);
        let mut max = DVec2::splat(f64::NEG_INFINITY);
        for p in loops.iter().flatten() {
            min = min.min(*p);
            max = max.max(*p);
        }
        let bounds = UvRect { min, max };
        let mean = segments.iter().map(|s| s.a.distance(s.b)).sum::<f64>() / segments.len() as f64;
        let boxes: Vec<_> = segments.iter().map(|s| (s.a.min(s.b), s.a.max(s.b))).collect();
        let grid = UvGrid::with_cell_size(bounds, 2.0 * mean, &boxes);
        let strips = Strips::build(&segments, bounds);
        let mut region =
            Self { loops, segments, bounds, grid, strips, cell_inside: Vec::new(), cell_anchor: Vec::new() };
        (region.cell_inside, region.cell_anchor) = region.classify_cells();
        if let Some((a, b, p)) = region.first_crossing() {
            return Err(RegionError::Crossing { a, b, u: p.x, v: p.y });
        }
        Ok(region)
    }

    /// The loops: outer first (counter-clockwise), then the holes (clockwise).
    pub fn loops(&self) -> &[Vec<DVec2>] {
        &self.loops
    }

    /// Number of holes.
    pub fn hole_count(&self) -> usize {
        self.loops.len() - 1
    }

    /// Bounding box of the outer loop.
    pub fn bounds(&self) -> UvRect {
        self.bounds
    }

    /// Area of the region (outer minus holes).
    pub fn area(&self) -> f64 {
        self.loops.iter().map(|l| polygon_area(l)).sum()
    }

    /// Whether `p` lies inside (crossing-number test; points exactly on the boundary may go
    /// either way). O(1) in a grid cell that no boundary segment touches.
    pub fn contains(&self, p: DVec2) -> bool {
        if !(p.cmpge(self.bounds.min).all() && p.cmple(self.bounds.max).all()) {
            return false;
        }
        let (i, j) = self.grid.cell_of(p);
        let k = j * self.grid.nx + i;
        let items = self.grid.items(i, j);
        let mut inside = self.cell_inside[k];
        if items.is_empty() {
            return inside;
        }
        // the path from p to the cell's anchor stays in the cell, so only the cell's segments
        // can cross it
        let anchor = self.cell_anchor[k];
        for &s in items {
            let Segment { a, b, .. } = self.segments[s as usize];
            if crosses(p, anchor, a, b) {
                inside = !inside;
            }
        }
        inside
    }

    /// Per grid cell, whether it lies inside (a cell no segment touches) or whether its anchor
    /// does (a cell segments touch), and the anchors. Along each row the answer for untouched
    /// cells can only change across a touched one, so the crossing test runs once per run of
    /// untouched cells and once per touched cell.
    fn classify_cells(&self) -> (Vec<bool>, Vec<DVec2>) {
        let g = &self.grid;
        let mut inside = vec![false; g.nx * g.ny];
        let mut anchors = vec![DVec2::ZERO; g.nx * g.ny];
        for j in 0..g.ny {
            let mut known: Option<bool> = None;
            for i in 0..g.nx {
                let k = j * g.nx + i;
                if g.items(i, j).is_empty() {
                    inside[k] = *known.get_or_insert_with(|| self.crossing_test(g.centre(i, j)));
                } else {
                    known = None;
                    anchors[k] = self.anchor_of(i, j);
                    inside[k] = self.crossing_test(anchors[k]);
                }
            }
        }
        (inside, anchors)
    }

    /// Of a few points spread over cell (i, j), the one farthest from the cell's segments (so
    /// that its side is not in doubt).
    fn anchor_of(&self, i: usize, j: usize) -> DVec2 {
        const FRACTIONS: [f64; 4] = [0.2, 0.4, 0.6, 0.8];
        let clearance = |p: DVec2| {
            self.grid
                .items(i, j)
                .iter()
                .map(|&s| {
                    let Segment { a, b, .. } = self.segments[s as usize];
                    closest_on_segment(p, a, b).distance(p)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut best = (f64::NEG_INFINITY, self.grid.centre(i, j));
        for fy in FRACTIONS {
            for fx in FRACTIONS {
                let p = self.grid.point_in(i, j, DVec2::new(fx, fy));
                let c = clearance(p);
                if c > best.0 {
                    best = (c, p);
                }
            }
        }
        best.1
    }

    /// The crossing-number test through the horizontal strips.
    fn crossing_test(&self, p: DVec2) -> bool {
        let mut inside = false;
        for &s in self.strips.items(p.y) {
            let Segment { a, b, .. } = self.segments[s as usize];
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > p.x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// The boundary point nearest to `p`.
    pub fn nearest_boundary_point(&self, p: DVec2) -> BoundaryPoint {
        self.nearest_within(p, f64::INFINITY)
    }

    /// Whether the boundary comes within `radius` of `p`: a bounded search, O(1) for a radius
    /// of the order of the boundary's segment length however far `p` is from the boundary.
    pub fn is_within_of_boundary(&self, p: DVec2, radius: f64) -> bool {
        self.nearest_within(p, radius).distance <= radius
    }

    /// The boundary point nearest to `p` among those within `max` (distance infinite if none),
    /// searching the grid's rings outward only as far as `max` needs.
    fn nearest_within(&self, p: DVec2, max: f64) -> BoundaryPoint {
        let g = &self.grid;
        let centre = g.cell_of(p);
        let mut best = BoundaryPoint { point: self.loops[0][0], distance: f64::INFINITY, loop_index: 0 };
        for r in 0..=g.ring_count() {
            for (i, j) in g.ring(centre, r) {
                for &s in g.items(i, j) {
                    let seg = self.segments[s as usize];
                    let q = closest_on_segment(p, seg.a, seg.b);
                    let d = q.distance(p);
                    if d < best.distance {
                        best = BoundaryPoint { point: q, distance: d, loop_index: seg.loop_index as usize };
                    }
                }
            }
            if best.distance <= g.ring_clearance(r) || g.ring_clearance(r) > max {
                break;
            }
        }
        best
    }

    /// `p` itself when inside, otherwise its nearest boundary point.
    pub fn clamp(&self, p: DVec2) -> DVec2 {
        if self.contains(p) {
            p
        } else {
            self.nearest_boundary_point(p).point
        }
    }

    /// The first pair of segments that cross (not counting neighbours meeting at their shared
    /// end), as (loop, loop, point).
    fn first_crossing(&self) -> Option<(usize, usize, DVec2)> {
        let g = &self.grid;
        for j in 0..g.ny {
            for i in 0..g.nx {
                let items = g.items(i, j);
                for (x, &s) in items.iter().enumerate() {
                    for &t in &items[x + 1..] {
                        let (p, q) = (self.segments[s as usize], self.segments[t as usize]);
                        if self.adjacent(&p, &q) {
                            continue;
                        }
                        if let Some(at) = proper_crossing(p.a, p.b, q.a, q.b) {
                            return Some((p.loop_index as usize, q.loop_index as usize, at));
                        }
                    }
                }
            }
        }
        None
    }

    fn adjacent(&self, p: &Segment, q: &Segment) -> bool {
        if p.loop_index != q.loop_index {
            return false;
        }
        let n = self.loops[p.loop_index as usize].len() as u32;
        (p.index + 1) % n == q.index || (q.index + 1) % n == p.index
    }
}

/// Signed area of a closed polygon (positive when counter-clockwise).
pub fn polygon_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n).map(|k| points[k].perp_dot(points[(k + 1) % n])).sum::<f64>() * 0.5
}

/// Closest point to `p` on the segment `a`–`b`.
pub fn closest_on_segment(p: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let d = b - a;
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return a;
    }
    a + d * ((p - a).dot(d) / len2).clamp(0.0, 1.0)
}

/// Intersection point when segments `a`–`b` and `c`–`d` cross or overlap (touching counts).
/// Whether the path from `p` to `q` crosses segment `ab`. Each endpoint's side of the line pq is
/// decided by one half-open rule, so a path through a vertex of the boundary counts the two
/// segments meeting there consistently (once when the boundary passes through, none or twice
/// when it only touches).
fn crosses(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> bool {
    let side = |x: DVec2| (q - p).perp_dot(x - p) > 0.0;
    if side(a) == side(b) {
        return false;
    }
    let d = b - a;
    (d.perp_dot(p - a) > 0.0) != (d.perp_dot(q - a) > 0.0)
}

fn proper_crossing(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Option<DVec2> {
    let r = b - a;
    let s = d - c;
    let denom = r.perp_dot(s);
    let scale = r.length() * s.length();
    if denom.abs() <= 1e-12 * scale {
        // parallel: crossing only when collinear and overlapping
        if (c - a).perp_dot(r).abs() > 1e-12 * scale.max(f64::MIN_POSITIVE) {
            return None;
        }
        let len2 = r.length_squared();
        let t0 = (c - a).dot(r) / len2;
        let t1 = (d - a).dot(r) / len2;
        let (lo, hi) = (t0.min(t1), t0.max(t1));
        return (hi >= 0.0 && lo <= 1.0).then(|| a + r * lo.max(0.0));
    }
    let t = (c - a).perp_dot(s) / denom;
    let u = (c - a).perp_dot(r) / denom;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)).then(|| a + r * t)
}

/// Segments by horizontal strip of the bounding box (CSR).
#[derive(Debug, Clone)]
struct Strips {
    min: f64,
    height: f64,
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Strips {
    fn build(segments: &[Segment], bounds: UvRect) -> Self {
        let n = ((segments.len() as f64).sqrt().ceil() as usize).clamp(1, 4096);
        let height = (bounds.size().y / n as f64).max(f64::MIN_POSITIVE);
        let mut s = Self { min: bounds.min.y, height, offsets: vec![0; n + 1], items: Vec::new() };
        let ranges: Vec<_> = segments.iter().map(|g| (s.strip(g.a.y.min(g.b.y)), s.strip(g.a.y.max(g.b.y)))).collect();
        for &(a, b) in &ranges {
            for k in a..=b {
                s.offsets[k + 1] += 1;
            }
        }
        for k in 1..s.offsets.len() {
            s.offsets[k] += s.offsets[k - 1];
        }
        let mut fill = s.offsets.clone();
        s.items = vec![0; *s.offsets.last().unwrap_or(&0) as usize];
        for (g, &(a, b)) in ranges.iter().enumerate() {
            for k in a..=b {
                s.items[fill[k] as usize] = g as u32;
                fill[k] += 1;
            }
        }
        s
    }

    fn strip(&self, y: f64) -> usize {
        let n = self.offsets.len() - 1;
        let t = (y - self.min) / self.height;
        if t.is_finite() {
            (t.max(0.0) as usize).min(n - 1)
        } else {
            0
        }
    }

    fn items(&self, y: f64) -> &[u32] {
        let k = self.strip(y);
        &self.items[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(c: DVec2, r: f64, n: usize) -> Vec<DVec2> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                c + r * DVec2::new(t.cos(), t.sin())
            })
            .collect()
    }

    #[test]
    fn annulus_contains_and_clamps() {
        // holes given counter-clockwise and outer given clockwise: both are reoriented
        let mut outer = circle(DVec2::ZERO, 10.0, 64);
        outer.reverse();
        let r = UvRegion::new(vec![circle(DVec2::ZERO, 4.0, 32), outer]).unwrap();
        assert_eq!(r.hole_count(), 1);
        assert!(polygon_area(&r.loops()[0]) > 0.0 && polygon_area(&r.loops()[1]) < 0.0);
        assert!(r.contains(DVec2::new(7.0, 0.3)));
        assert!(!r.contains(DVec2::new(0.5, 0.5)), "inside the hole");
        assert!(!r.contains(DVec2::new(12.0, 0.0)));
        let expected = std::f64::consts::PI * (100.0 - 16.0);
        assert!((r.area() - expected).abs() < 0.01 * expected);
        // clamping from the hole lands on the hole's loop
        let q = r.clamp(DVec2::new(1.0, 0.0));
        assert!((q.length() - 4.0).abs() < 0.05, "{q}");
        assert_eq!(r.nearest_boundary_point(DVec2::new(1.0, 0.0)).loop_index, 1);
        let far = r.clamp(DVec2::new(30.0, 0.0));
        assert!((far - DVec2::new(10.0, 0.0)).length() < 0.05, "{far}");
        assert_eq!(r.clamp(DVec2::new(7.0, 0.3)), DVec2::new(7.0, 0.3));
    }

    #[test]
    fn nearest_point_agrees_with_a_scan() {
        let r = UvRegion::new(vec![circle(DVec2::new(3.0, -2.0), 5.0, 200)]).unwrap();
        let all: Vec<DVec2> = r.loops()[0].clone();
        for k in 0..200 {
            let p = DVec2::new((k as f64 * 0.37).sin() * 9.0, (k as f64 * 0.91).cos() * 9.0);
            let n = all.len();
            let scan = (0..n)
                .map(|i| closest_on_segment(p, all[i], all[(i + 1) % n]).distance(p))
                .fold(f64::INFINITY, f64::min);
            assert!((r.nearest_boundary_point(p).distance - scan).abs() < 1e-12, "{p}");
            // the bounded search agrees with the scan on either side of the radius
            for radius in [0.05, 0.5, 2.0, 7.0] {
                assert_eq!(r.is_within_of_boundary(p, radius), scan <= radius, "{p} at {radius}");
            }
        }
    }

    #[test]
    fn containment_agrees_with_a_scan_of_every_segment() {
        let outer = circle(DVec2::new(1.0, 0.5), 10.0, 300);
        let holes = [circle(DVec2::new(4.0, 0.0), 2.0, 60), circle(DVec2::new(-4.0, 2.0), 1.5, 7)];
        let loops: Vec<Vec<DVec2>> = std::iter::once(outer).chain(holes).collect();
        let r = UvRegion::new(loops.clone()).unwrap();
        for k in 0..20_000 {
            let p =
                DVec2::new((k as f64 * 0.6180339).fract() * 24.0 - 11.0, (k as f64 * 0.7548776).fract() * 24.0 - 11.5);
            let mut inside = false;
            for lp in &loops {
                for i in 0..lp.len() {
                    let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
                    if (a.y > p.y) != (b.y > p.y) && a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) > p.x {
                        inside = !inside;
                    }
                }
            }
            assert_eq!(r.contains(p), inside, "{p}");
        }
    }

    /// A rectilinear staircase puts boundary vertices and axis-parallel segments exactly on
    /// the lines the containment paths run along; a point's side is still its parity.
    #[test]
    fn containment_on_a_staircase_agrees_with_a_closed_form() {
        // the region under the staircase y = floor(x) + 1 over 0 <= x <= 12
        let mut lp = vec![DVec2::new(12.0, 0.0), DVec2::new(12.0, 12.0)];
        for k in (0..12).rev() {
            lp.push(DVec2::new(k as f64 + 1.0, k as f64 + 1.0));
            lp.push(DVec2::new(k as f64, k as f64 + 1.0));
        }
        lp.push(DVec2::new(0.0, 0.0));
        lp.dedup();
        let r = UvRegion::new(vec![lp]).unwrap();
        for i in -4..104 {
            for j in -4..104 {
                // odd multiples of 1/8: never on the boundary
                let p = DVec2::new((2 * i + 1) as f64 / 8.0, (2 * j + 1) as f64 / 8.0);
                let inside = (0.0..12.0).contains(&p.x) && p.y > 0.0 && p.y < p.x.floor() + 1.0;
                assert_eq!(r.contains(p), inside, "{p}");
            }
        }
    }

    #[test]
    fn crossing_loops_are_refused() {
        let bow = vec![DVec2::new(0.0, 0.0), DVec2::new(4.0, 3.0), DVec2::new(4.0, 0.0), DVec2::new(0.0, 1.0)];
        assert!(matches!(UvRegion::new(vec![bow]), Err(RegionError::Crossing { .. })));
        let big = circle(DVec2::ZERO, 10.0, 40);
        let straddling = circle(DVec2::new(9.5, 0.0), 2.0, 20);
        assert!(matches!(UvRegion::new(vec![big, straddling]), Err(RegionError::Crossing { a: 0, b: 1, .. })));
        assert!(matches!(UvRegion::new(vec![vec![DVec2::ZERO, DVec2::X]]), Err(RegionError::TooFewPoints { .. })));
    }
}
