//! The Chebyshev-net layout: a net of equal edges laid on the surface (the "compass method"),
//! split into triangles along the short diagonal of each quad.
//!
//! Two generator curves leave a seed point at right angles, stepping the edge length `L` along
//! normal sections; every further node is the surface point at distance `L` from two neighbours
//! already placed, opposite the quad's fourth corner. A square net can shear by ±65° before its
//! panels get a corner under 25°, where a 60° net would stop at +35° (on the saddle it covered
//! about 70% of the surface, the square one nearly all of it: 300 types against 543). Every net edge has length `L`
//! exactly, so every net triangle is `(L, L, d)` with only its diagonal `d` free: the panel types
//! form a one-parameter family instead of the three-parameter one of a generic mesh, and a
//! tolerance of ±t groups them by `d` alone. The net follows the surface's curvature (its angles
//! shear where the Gaussian curvature is large) and stops at the boundary; a strip along the
//! boundary is filled by the constrained Delaunay triangulation of [`super::delaunay`].

use glam::{DVec2, DVec3};

use super::delaunay::{
    boundary_corners, delaunay_with_net, delaunay_with_pinned_net, DelaunayError, DelaunayOptions, DelaunayReport,
    CORNER_DEG,
};
use crate::geometry::{Mesh, ReferenceSurface, UvRegion};

/// What the net covered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NetReport {
    pub nodes: usize,
    pub edges: usize,
}

/// A node of the net.
#[derive(Debug, Clone, Copy)]
struct Node {
    uv: DVec2,
    p: DVec3,
}

/// Newton iterations per node.
const NEWTON: usize = 30;

/// Largest and smallest angle between the two edges meeting at a new node: past these the net
/// has sheared too far to make sound panels, and it stops there.
const MIN_ANGLE_DEG: f64 = 25.0;
const MAX_ANGLE_DEG: f64 = 155.0;

/// No node is placed closer than this fraction of the edge length to another: where the net runs
/// into itself (it folds over on a strongly curved saddle, or two quadrants meet) it stops
/// instead of stacking nodes (the shortest diagonal a sound quad has is 2 L sin 12.5° = 0.43 L).
const MIN_GAP: f64 = 0.3;

/// The nodes placed so far, hashed by their cell of side L in 3D.
struct Placed {
    cell: f64,
    cells: std::collections::HashMap<[i64; 3], Vec<DVec3>>,
}

impl Placed {
    fn new(l: f64) -> Self {
        Self { cell: l, cells: std::collections::HashMap::new() }
    }

    fn key(&self, p: DVec3) -> [i64; 3] {
        (p / self.cell).floor().as_i64vec3().to_array()
    }

    /// Whether a node already lies within `MIN_GAP · L` of `p`.
    fn crowded(&self, p: DVec3) -> bool {
        self.within(p, MIN_GAP * self.cell)
    }

    /// Whether a node lies within `gap` (at most the cell size) of `p`.
    fn within(&self, p: DVec3, gap: f64) -> bool {
        let [i, j, k] = self.key(p);
        (-1..=1).any(|di| {
            (-1..=1).any(|dj| {
                (-1..=1).any(|dk| {
                    self.cells.get(&[i + di, j + dj, k + dk]).is_some_and(|c| c.iter().any(|q| q.distance(p) < gap))
                })
            })
        })
    }

    fn insert(&mut self, p: DVec3) {
        self.cells.entry(self.key(p)).or_default().push(p);
    }
}

/// The surface point `x` at (u, v) with `|x − a| = l` and `g(x) = 0`, by Newton's method from
/// `start`; `g` returns its value and its gradient in 3D.
fn solve(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    start: DVec2,
    a: DVec3,
    l: f64,
    g: impl Fn(DVec3) -> (f64, DVec3),
) -> Option<Node> {
    let mut uv = start;
    for _ in 0..NEWTON {
        let (x, su, sv) = surface.jacobian(uv);
        let d = x - a;
        let f1 = d.length_squared() - l * l;
        let (f2, g2) = g(x);
        if f1.abs() <= 1e-12 * l * l && f2.abs() <= 1e-12 * l * l {
            return region.contains(uv).then_some(Node { uv, p: x });
        }
        let (j11, j12) = (2.0 * d.dot(su), 2.0 * d.dot(sv));
        let (j21, j22) = (g2.dot(su), g2.dot(sv));
        let det = j11 * j22 - j12 * j21;
        if !(det.is_finite() && det.abs() > 1e-300) {
            return None;
        }
        let step = DVec2::new((j22 * f1 - j12 * f2) / det, (j11 * f2 - j21 * f1) / det);
        uv -= step;
        if !uv.is_finite() {
            return None;
        }
        uv = surface.domain().clamp(uv);
    }
    None
}

/// The net over `region` at edge length `l`: node (u, v)s and the edges of the triangles (the
/// quads' sides and short diagonals).
pub fn chebyshev_net(surface: &dyn ReferenceSurface, region: &UvRegion, l: f64) -> (Vec<DVec2>, Vec<[u32; 2]>) {
    let bounds = region.bounds();
    // the seed: the (u, v) centre of the region, or the region point nearest to it
    let centre = (bounds.min + bounds.max) * 0.5;
    chebyshev_net_from(surface, region, l, region.clamp(centre), None)
}

/// As [`chebyshev_net`], from the seed `seed_uv` with its first generator along the (u, v)
/// direction `along` (the u direction when `None`): a net seeded on a mirror line and along it
/// is itself symmetric where the surface is.
pub fn chebyshev_net_from(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    l: f64,
    seed_uv: DVec2,
    along: Option<DVec2>,
) -> (Vec<DVec2>, Vec<[u32; 2]>) {
    let (seed_p, su, sv) = surface.jacobian(seed_uv);
    let normal = su.cross(sv).normalize_or_zero();
    if normal == DVec3::ZERO {
        return (Vec::new(), Vec::new());
    }
    let t1 = along.map_or(su, |d| su * d.x + sv * d.y).normalize();
    let t2 = normal.cross(t1).normalize();
    // the net's extent in steps: the farthest lifted boundary point from the seed
    let reach = region.loops().iter().flatten().map(|uv| surface.point(*uv).distance(seed_p)).fold(0.0, f64::max);
    let n = ((reach / (l * 0.5)).ceil() as i64 + 2).min(4_000);
    let mut grid = Grid::new(-n, n, l);
    grid.set(0, 0, Node { uv: seed_uv, p: seed_p });
    // the generators: normal sections through the seed along t1 and t2, both ways
    for (di, dj, t) in [(1, 0, t1), (-1, 0, -t1), (0, 1, t2), (0, -1, -t2)] {
        let (mut prev, mut dir) = (Node { uv: seed_uv, p: seed_p }, t);
        let mut duv = {
            // the first step in (u, v): t through the Jacobian's pseudo-inverse
            let g = glam::DMat2::from_cols(DVec2::new(su.dot(su), su.dot(sv)), DVec2::new(su.dot(sv), sv.dot(sv)));
            g.inverse() * DVec2::new(su.dot(t), sv.dot(t)) * l
        };
        for k in 1..=n {
            let nrm = surface.normal(prev.uv);
            let b = nrm.cross(dir).normalize_or_zero();
            let start = prev.uv + duv;
            let Some(next) = solve(surface, region, start, prev.p, l, |x| ((x - prev.p).dot(b), b)) else {
                break;
            };
            if (next.p - prev.p).dot(dir) <= 0.0 || grid.placed.crowded(next.p) {
                break;
            }
            grid.set(di * k, dj * k, next);
            dir = (next.p - prev.p).normalize();
            duv = next.uv - prev.uv;
            prev = next;
        }
    }
    grid.fill(surface, region, l);
    let (uvs, edges, _) = grid.net();
    (uvs, edges)
}

/// A square net under construction: node (i, j) for `lo ≤ i, j ≤ n`, each cell holding the
/// index of its node (4 bytes a cell: the grid spans the net's bounding square).
struct Grid {
    lo: i64,
    n: i64,
    cells: Vec<u32>,
    nodes: Vec<Node>,
    placed: Placed,
}

/// A grid cell without a node.
const EMPTY: u32 = u32::MAX;

impl Grid {
    fn new(lo: i64, n: i64, l: f64) -> Self {
        let side = (n - lo + 1) as usize;
        Self { lo, n, cells: vec![EMPTY; side * side], nodes: Vec::new(), placed: Placed::new(l) }
    }

    fn at(&self, i: i64, j: i64) -> Option<usize> {
        let (lo, n) = (self.lo, self.n);
        let side = (n - lo + 1) as usize;
        ((lo..=n).contains(&i) && (lo..=n).contains(&j)).then(|| ((j - lo) as usize) * side + (i - lo) as usize)
    }

    fn get(&self, i: i64, j: i64) -> Option<Node> {
        self.at(i, j).and_then(|k| self.nodes.get(self.cells[k] as usize).copied())
    }

    fn set(&mut self, i: i64, j: i64, node: Node) {
        let k = self.at(i, j).expect("inside the net");
        self.placed.insert(node.p);
        self.cells[k] = self.nodes.len() as u32;
        self.nodes.push(node);
    }

    /// The quadrants, outward by rings from the generators (row and column 0): a node from any
    /// two placed neighbours that form a corner, at distance `l` from both, opposite the quad's
    /// fourth corner, and not sheared past the limits.
    fn fill(&mut self, surface: &dyn ReferenceSurface, region: &UvRegion, l: f64) {
        let n = self.n;
        for ring in 2..=2 * n {
            for j in -n..=n {
                let i_abs = ring - j.abs();
                if i_abs < 1 || i_abs > n || j == 0 {
                    continue;
                }
                for i in [-i_abs, i_abs] {
                    if self.get(i, j).is_some() {
                        continue;
                    }
                    let (si, sj) = (i.signum(), j.signum());
                    let (Some(a), Some(b), Some(c)) =
                        (self.get(i - si, j), self.get(i, j - sj), self.get(i - si, j - sj))
                    else {
                        continue;
                    };
                    let start = a.uv + b.uv - c.uv;
                    let node = solve(surface, region, start, a.p, l, |x| {
                        let d = x - b.p;
                        (d.length_squared() - l * l, 2.0 * d)
                    });
                    let Some(node) = node else { continue };
                    let (ea, eb) = (a.p - node.p, b.p - node.p);
                    let angle = ea.angle_between(eb).to_degrees();
                    let far_side = (node.p - c.p).dot(a.p + b.p - 2.0 * c.p) > 0.0;
                    if far_side && (MIN_ANGLE_DEG..=MAX_ANGLE_DEG).contains(&angle) && !self.placed.crowded(node.p) {
                        self.set(i, j, node);
                    }
                }
            }
        }
    }

    /// Keeps the nodes `keep` picks (by their place and node).
    fn retain(&mut self, keep: impl Fn(i64, i64, &Node) -> bool) {
        for j in self.lo..=self.n {
            for i in self.lo..=self.n {
                if self.get(i, j).is_some_and(|node| !keep(i, j, &node)) {
                    let k = self.at(i, j).expect("inside");
                    self.cells[k] = EMPTY;
                }
            }
        }
    }

    /// The nodes' (u, v)s, the edges of the triangles (the quads' sides and the short diagonal of
    /// every complete quad), and each node's place (i, j).
    fn net(&self) -> (Vec<DVec2>, Vec<[u32; 2]>, Vec<[i64; 2]>) {
        let (lo, n) = (self.lo, self.n);
        let mut index = vec![u32::MAX; self.cells.len()];
        let (mut uvs, mut places) = (Vec::new(), Vec::new());
        for j in lo..=n {
            for i in lo..=n {
                let k = self.at(i, j).expect("inside");
                if let Some(node) = self.get(i, j) {
                    index[k] = uvs.len() as u32;
                    uvs.push(node.uv);
                    places.push([i, j]);
                }
            }
        }
        let kept = |i: i64, j: i64| self.at(i, j).filter(|k| index[*k] != u32::MAX);
        let mut edges = Vec::new();
        for j in lo..=n {
            for i in lo..=n {
                let Some(k) = kept(i, j) else { continue };
                for (di, dj) in [(1, 0), (0, 1)] {
                    if let Some(m) = kept(i + di, j + dj) {
                        edges.push([index[k], index[m]]);
                    }
                }
                let (Some(r), Some(u), Some(ru)) = (kept(i + 1, j), kept(i, j + 1), kept(i + 1, j + 1)) else {
                    continue;
                };
                let p = |k: usize| self.nodes[self.cells[k] as usize].p;
                if p(r).distance(p(u)) <= p(k).distance(p(ru)) {
                    edges.push([index[r], index[u]]);
                } else {
                    edges.push([index[k], index[ru]]);
                }
            }
        }
        (uvs, edges, places)
    }
}

/// Two Chebyshev nets laid along a four-sided boundary: each seeded at one of two opposite
/// corners with its generators the two sides that meet there, stepped at chords of the edge
/// length along the boundary itself, so that the panels along every side are net panels
/// (`(L, L, d)`, repeating with the inside) instead of a strip cut across the net. The nets meet
/// along the diagonal between the other two corners, where constrained Delaunay joins them.
#[derive(Debug, Clone)]
pub struct SideNets {
    /// The region with the nets' points on the boundary inserted into its outer loop.
    pub region: UvRegion,
    pub uvs: Vec<DVec2>,
    pub edges: Vec<[u32; 2]>,
    /// Which points lie on the boundary (the generators).
    pub pinned: Vec<bool>,
}

/// The nets of [`SideNets`] over `region` at edge length `l`.
///
/// # Errors
/// [`DelaunayError::Sides`] when the region's outer loop does not have four corners;
/// [`DelaunayError`] where its boundary cannot be flattened.
pub fn side_nets(surface: &dyn ReferenceSurface, region: &UvRegion, l: f64) -> Result<SideNets, DelaunayError> {
    let corners = boundary_corners(surface, region)?;
    let lp = &region.loops()[0];
    let c: Vec<usize> = (0..lp.len()).filter(|k| corners[0][*k]).collect();
    if c.len() != 4 {
        return Err(DelaunayError::Sides(format!(
            "the side nets need a boundary of four sides; its outer loop has {} corners (turns over {CORNER_DEG}°)",
            c.len()
        )));
    }
    let mut pins = Vec::new();
    let mut grids = Vec::new();
    for q in [0, 2] {
        let (here, next, last) = (c[q], c[(q + 1) % 4], c[(q + 3) % 4]);
        let mut grid = corner_net(
            surface,
            region,
            lp,
            [&chain(lp, here, next, true), &chain(lp, here, last, false)],
            l,
            &mut pins,
        )?;
        // each net keeps its side of the diagonal between the other two corners
        let (a, b) = (lp[next], lp[last]);
        let side = |uv: DVec2| (b - a).perp_dot(uv - a);
        let own = side(lp[here]).signum();
        grid.retain(|i, j, node| i == 0 || j == 0 || side(node.uv) * own > 0.0);
        grids.push(grid);
    }
    joined(region, lp, grids, &pins, l)
}

/// The side nets of one half of a mirror-symmetric `region`, the part on the positive side of the
/// mirror's fixed `line` in (u, v), at edge length `l`: the half's two corners off the line, with
/// the side between them, are the nets' seeds; each net's generators are the side that runs from
/// its corner to the line and its half of the side between the corners (split at its middle,
/// along the surface), and each keeps its side of the line through that middle at right angles to
/// the mirror line. The half's outer loop gets its crossings of the line as points (on it
/// exactly, as the half's triangulation puts them). Mirrored, the half's nets are the whole's
/// four nets from its four corners, exactly symmetric.
///
/// # Errors
/// [`DelaunayError::Sides`] when the outer loop does not have exactly two corners on the kept
/// side joined by a side that stays there, and two crossings of the line; [`DelaunayError`] where
/// its boundary cannot be flattened.
pub fn half_side_nets(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    l: f64,
    line: &crate::geometry::UvLine,
) -> Result<SideNets, DelaunayError> {
    let corners = boundary_corners(surface, region)?;
    let eps = 1e-9 * region.bounds().size().max_element();
    let outer = &region.loops()[0];
    let m0 = outer.len();
    // the outer loop with its crossings of the line inserted: (u, v), a corner kept, on the line
    let mut lp: Vec<DVec2> = Vec::with_capacity(m0 + 3);
    let mut corner = Vec::with_capacity(m0 + 3);
    let mut on_line = Vec::with_capacity(m0 + 3);
    for k in 0..m0 {
        let (a, b) = (outer[k], outer[(k + 1) % m0]);
        let (sa, sb) = (line.side(a), line.side(b));
        lp.push(a);
        corner.push(corners[0][k] && sa > eps);
        on_line.push(sa.abs() <= eps);
        if (sa > eps && sb < -eps) || (sa < -eps && sb > eps) {
            let q = a.lerp(b, sa / (sa - sb));
            lp.push(q - line.side(q) * line.normal);
            corner.push(false);
            on_line.push(true);
        }
    }
    let refuse = |why: String| Err(DelaunayError::Sides(format!("the half's side nets {why}")));
    let kept: Vec<usize> = (0..lp.len()).filter(|k| corner[*k]).collect();
    let crossings = on_line.iter().filter(|o| **o).count();
    if kept.len() != 2 || crossings != 2 {
        return refuse(format!(
            "need the outer loop to have two corners (turns over {CORNER_DEG}°) on one side of the mirror line and to \
             cross it twice; it has {} corners there and {crossings} points on the line",
            kept.len()
        ));
    }
    // a and b such that the loop runs forward from a to b without meeting the line
    let clear = |a: usize, b: usize| chain(&lp, a, b, true).iter().all(|k| !on_line[*k] && line.side(lp[*k]) > eps);
    let (a, b) = if clear(kept[0], kept[1]) {
        (kept[0], kept[1])
    } else if clear(kept[1], kept[0]) {
        (kept[1], kept[0])
    } else {
        return refuse("need the side between the two corners off the mirror line to stay off it".into());
    };
    // the side's middle along the surface (each loop segment in a few pieces), a loop point
    let side = chain(&lp, a, b, true);
    let along = |s: usize, t: f64| surface.point(lp[side[s]].lerp(lp[side[s + 1]], t));
    let pieces: Vec<(usize, f64, f64)> = (0..side.len() - 1)
        .flat_map(|s| (0..MIDDLE_PIECES).map(move |k| (s, k as f64 / MIDDLE_PIECES as f64)))
        .map(|(s, t)| (s, t, along(s, t).distance(along(s, t + 1.0 / MIDDLE_PIECES as f64))))
        .collect();
    let half = 0.5 * pieces.iter().map(|(_, _, d)| d).sum::<f64>();
    let mut run = 0.0;
    let (k, t) = pieces
        .iter()
        .find_map(|&(s, t, d)| {
            run += d;
            (run >= half && d > 0.0).then(|| (s, t + (1.0 - (run - half) / d) / MIDDLE_PIECES as f64))
        })
        .unwrap_or((0, 0.0));
    let (s0, s1) = (side[k], side[k + 1]);
    let (mid, a, b) = if t <= 1e-9 {
        (s0, a, b)
    } else if t >= 1.0 - 1e-9 {
        (s1, a, b)
    } else {
        lp.insert(s0 + 1, lp[s0].lerp(lp[s1], t));
        on_line.insert(s0 + 1, false);
        let shift = |i: usize| if i > s0 { i + 1 } else { i };
        (s0 + 1, shift(a), shift(b))
    };
    let middle = lp[mid];
    let m = lp.len();
    // the crossing reached from a corner going away from the other
    let to_line = |from: usize, forward: bool| {
        let mut k = from;
        loop {
            k = if forward { (k + 1) % m } else { (k + m - 1) % m };
            if on_line[k] {
                return k;
            }
        }
    };
    let split = crate::geometry::UvLine { point: middle, normal: line.normal.perp() };
    let mut pins = Vec::new();
    let mut grids = Vec::new();
    for (here, forward) in [(a, true), (b, false)] {
        let paths: [&[usize]; 2] =
            [&chain(&lp, here, mid, forward), &chain(&lp, here, to_line(here, !forward), !forward)];
        let mut grid = corner_net(surface, region, &lp, paths, l, &mut pins)?;
        let own = split.side(lp[here]).signum();
        grid.retain(|i, j, node| i == 0 || j == 0 || (split.side(node.uv) * own > 0.0 && line.side(node.uv) > 0.0));
        grids.push(grid);
    }
    joined(region, &lp, grids, &pins, l)
}

/// The points of the loop `lp` from its point `a` to its point `b`, forward or backward.
fn chain(lp: &[DVec2], a: usize, b: usize, forward: bool) -> Vec<usize> {
    let m = lp.len();
    let mut out = vec![a];
    let mut k = a;
    while k != b {
        k = if forward { (k + 1) % m } else { (k + m - 1) % m };
        out.push(k);
    }
    out
}

/// A point on a loop where a generator steps: the loop segment it lies inside (`None`: a loop
/// point), its parameter on it, its (u, v).
type Pin = (Option<usize>, f64, DVec2);

/// The Chebyshev net seeded at the first point of both `paths` (its corner) of the loop `lp`,
/// with its generators stepped at chords of `l` along them (their points added to `pins`),
/// filled over `region`.
///
/// # Errors
/// [`DelaunayError::Sides`] when a side is more than [`MAX_SIDE_STEPS`] edges long.
fn corner_net(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    lp: &[DVec2],
    paths: [&[usize]; 2],
    l: f64,
    pins: &mut Vec<Pin>,
) -> Result<Grid, DelaunayError> {
    let [gi, gj] = paths.map(|path| walk(surface, lp, path, l));
    let n = gi.len().max(gj.len()) as i64 + 1;
    if n > MAX_SIDE_STEPS {
        return Err(DelaunayError::Sides(format!(
            "a side of the boundary is more than {MAX_SIDE_STEPS} edges long at this edge length; raise --edge-length"
        )));
    }
    let mut grid = Grid::new(0, n, l);
    let here = lp[paths[0][0]];
    grid.set(0, 0, Node { uv: here, p: surface.point(here) });
    for (k, (seg, t, uv)) in gi.iter().enumerate() {
        grid.set(k as i64 + 1, 0, Node { uv: *uv, p: surface.point(*uv) });
        pins.push((*seg, *t, *uv));
    }
    for (k, (seg, t, uv)) in gj.iter().enumerate() {
        grid.set(0, k as i64 + 1, Node { uv: *uv, p: surface.point(*uv) });
        pins.push((*seg, *t, *uv));
    }
    grid.fill(surface, region, l);
    Ok(grid)
}

/// Two corner nets (`grids`, each already kept to its part) as one: the second gives way where it
/// meets the first, and the generators' `pins` are inserted into the outer loop `lp` (`region`'s,
/// or one with points added on it), whose loops the returned region has with that one replaced.
///
/// # Errors
/// [`DelaunayError::Boundary`] when the loops with the points inserted are no region.
fn joined(
    region: &UvRegion,
    lp: &[DVec2],
    mut grids: Vec<Grid>,
    pins: &[Pin],
    l: f64,
) -> Result<SideNets, DelaunayError> {
    let mut near_first = Placed::new(l);
    for node in grids[0].cells.iter().filter_map(|k| grids[0].nodes.get(*k as usize)) {
        near_first.insert(node.p);
    }
    grids[1].retain(|i, j, node| i == 0 || j == 0 || !near_first.within(node.p, SEAM_GAP * l));
    let (mut uvs, mut edges, mut pinned) = (Vec::new(), Vec::new(), Vec::new());
    for grid in &grids {
        let (u, e, places) = grid.net();
        let offset = uvs.len() as u32;
        uvs.extend(u);
        edges.extend(e.iter().map(|[a, b]| [a + offset, b + offset]));
        pinned.extend(places.iter().map(|[i, j]| *i == 0 || *j == 0));
    }
    let mut inserted: Vec<(usize, f64, DVec2)> =
        pins.iter().filter_map(|(seg, t, uv)| seg.map(|seg| (seg, *t, *uv))).collect();
    inserted.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut outer = Vec::with_capacity(lp.len() + inserted.len());
    let mut next_pin = inserted.iter().peekable();
    for (k, uv) in lp.iter().enumerate() {
        outer.push(*uv);
        while let Some((_, _, p)) = next_pin.next_if(|(seg, _, _)| *seg == k) {
            outer.push(*p);
        }
    }
    let mut loops = vec![outer];
    loops.extend(region.loops()[1..].iter().cloned());
    let region = UvRegion::new(loops).map_err(DelaunayError::Boundary)?;
    Ok(SideNets { region, uvs, edges, pinned })
}

/// Pieces of each loop segment along which the half's side nets measure the side between their
/// corners.
const MIDDLE_PIECES: usize = 16;

/// Most steps along one side of the boundary (a side net's grid is the square of this).
const MAX_SIDE_STEPS: i64 = 4_000;

/// Where two side nets meet, the second's nodes keep this fraction of the edge length from the
/// first's.
const SEAM_GAP: f64 = 0.5;

/// Points along the loop `lp` through its points `path` (from one corner to the next) at chords
/// of `l` on the surface, each as (the loop segment it lies inside, `None` when it is a loop point;
/// its parameter on that segment from the segment's first point; its (u, v)); the corners
/// themselves are left out, and the last point is dropped when it would leave a piece under half
/// an edge before the end.
fn walk(surface: &dyn ReferenceSurface, lp: &[DVec2], path: &[usize], l: f64) -> Vec<Pin> {
    let m = lp.len();
    let mut out = Vec::new();
    let mut prev = surface.point(lp[path[0]]);
    for pair in path.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let forward = b == (a + 1) % m;
        let (seg, ua, ub) = if forward { (a, lp[a], lp[b]) } else { (b, lp[a], lp[b]) };
        let chord = surface.point(ua).distance(surface.point(ub));
        let steps = (8.0 + (chord / (l / 8.0)).ceil()).min(10_000.0) as usize;
        let mut s0 = 0.0;
        let mut k = 1;
        while k <= steps {
            if out.len() as i64 > MAX_SIDE_STEPS {
                return out;
            }
            let s1 = k as f64 / steps as f64;
            if surface.point(ua.lerp(ub, s1)).distance(prev) >= l {
                // the crossing between s0 and s1, by bisection
                let (mut lo, mut hi) = (s0, s1);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if surface.point(ua.lerp(ub, mid)).distance(prev) >= l {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                // a point on the segment's end is that loop point itself (not inserted again)
                let (uv, at) = if hi >= 1.0 - 1e-12 { (ub, None) } else { (ua.lerp(ub, hi), Some(seg)) };
                prev = surface.point(uv);
                out.push((at, if forward { hi } else { 1.0 - hi }, uv));
                s0 = hi;
                continue;
            }
            s0 = s1;
            k += 1;
        }
    }
    let end = surface.point(lp[*path.last().expect("a path has its ends")]);
    if out.last().is_some_and(|(_, _, uv)| surface.point(*uv).distance(end) < 0.5 * l) {
        out.pop();
    }
    out
}

/// The options' edge length, or why it is none.
fn edge_length(options: &DelaunayOptions) -> Result<f64, DelaunayError> {
    let h = options.edge_length_mm;
    if h.is_finite() && h > 0.0 {
        Ok(h)
    } else {
        Err(DelaunayError::BadEdgeLength(h))
    }
}

/// The Chebyshev-net layout of `region` at `options.edge_length_mm`: the net, with the boundary
/// strip triangulated by constrained Delaunay.
///
/// # Errors
/// [`DelaunayError`] as for [`super::delaunay`].
///
/// # Complexity
/// O(n) Newton solves for the net's n nodes, then the triangulation's O(n log n).
pub fn chebyshev(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
) -> Result<(Mesh, DelaunayReport, NetReport), DelaunayError> {
    let h = edge_length(options)?;
    let (uvs, edges) = chebyshev_net(surface, region, h);
    let net = NetReport { nodes: uvs.len(), edges: edges.len() };
    let (mesh, report) = delaunay_with_net(surface, region, options, &uvs, &edges)?;
    Ok((mesh, report, net))
}

/// The side-nets layout of `region` at `options.edge_length_mm` ([`SideNets`]): the nets, joined
/// along their seam and any holes by constrained Delaunay.
///
/// # Errors
/// As [`side_nets`] and [`super::delaunay`].
///
/// # Complexity
/// O(n) Newton solves for the nets' n nodes, O(b) surface points for the walk along the boundary's b
/// loop points, then the triangulation's O(n log n).
pub fn sides(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &DelaunayOptions,
) -> Result<(Mesh, DelaunayReport, NetReport), DelaunayError> {
    let h = edge_length(options)?;
    let nets = side_nets(surface, region, h)?;
    let net = NetReport { nodes: nets.uvs.len(), edges: nets.edges.len() };
    let (mesh, report) =
        delaunay_with_pinned_net(surface, &nets.region, options, &nets.uvs, &nets.edges, &nets.pinned)?;
    Ok((mesh, report, net))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use glam::DVec2;

    /// The surface's whole domain as a region.
    fn domain_of(s: &dyn ReferenceSurface) -> UvRegion {
        let d = s.domain();
        UvRegion::new(vec![vec![d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)]]).unwrap()
    }

    /// Every panel of `m` has all its corners over 15°.
    fn assert_corners_over_15_degrees(m: &Mesh) {
        for f in 0..m.faces.len() {
            let [p, q, r] = m.triangle(f);
            let smallest = [(p, q, r), (q, r, p), (r, p, q)]
                .map(|(a, b, c)| (b - a).angle_between(c - a).to_degrees())
                .into_iter()
                .fold(180.0, f64::min);
            assert!(smallest > 15.0, "face {f}: {smallest}");
        }
    }

    #[test]
    fn every_net_edge_on_the_saddle_has_the_edge_length() {
        let s = shapes::saddle();
        let region = domain_of(&s);
        let (uvs, edges) = chebyshev_net(&s, &region, 1_000.0);
        assert!(uvs.len() > 300, "{} nodes", uvs.len());
        // quad sides are exactly L; diagonals are free
        let sides = edges.iter().filter(|[a, b]| {
            let l = s.point(uvs[*a as usize]).distance(s.point(uvs[*b as usize]));
            (l - 1_000.0).abs() < 1e-6
        });
        assert!(sides.count() * 3 >= edges.len() * 2 - 200, "most edges are sides of length L");
    }

    #[test]
    fn the_layout_triangulates_the_whole_saddle_with_sound_panels() {
        let s = shapes::saddle();
        let region = domain_of(&s);
        let (m, _, net) =
            chebyshev(&s, &region, &DelaunayOptions { edge_length_mm: 1_000.0, ..Default::default() }).unwrap();
        assert!(m.validate().is_empty(), "{:?}", m.validate());
        let topo = m.topology();
        assert_eq!(topo.boundary_loops.len(), 1);
        assert!(net.nodes * 10 >= m.vertex_count() * 7, "the net makes most of the nodes");
        // the surface's area is covered: the panels' area is that of a fine grid
        let fine = crate::tessellation::grid(
            &s,
            &crate::tessellation::GridOptions {
                density: crate::tessellation::Density::Grid { u: 120, v: 120 },
                ..Default::default()
            },
        )
        .unwrap();
        let area = |m: &Mesh| (0..m.faces.len()).map(|f| 0.5 * m.face_area_vector(f).length()).sum::<f64>();
        let (a, b) = (area(&m), area(&fine));
        assert!((a - b).abs() < 0.01 * b, "{a} against {b}");
        assert_corners_over_15_degrees(&m);
    }

    #[test]
    fn the_side_nets_step_the_edge_length_along_the_saddles_sides() {
        let s = shapes::saddle();
        let region = domain_of(&s);
        let l = 1_000.0;
        let nets = side_nets(&s, &region, l).unwrap();
        // every pinned point is a point of the new outer loop, and the loop only gained points
        let outer = &nets.region.loops()[0];
        let bits = |uv: DVec2| [uv.x.to_bits(), uv.y.to_bits()];
        let on_loop: std::collections::HashSet<_> = outer.iter().map(|uv| bits(*uv)).collect();
        let pins: Vec<DVec2> = (0..nets.uvs.len()).filter(|k| nets.pinned[*k]).map(|k| nets.uvs[k]).collect();
        assert!(pins.iter().all(|uv| on_loop.contains(&bits(*uv))));
        assert_eq!(outer.len(), 4 + pins.len() - 2, "the two seed corners were loop points already");
        // the loop's pieces are chords of L on the surface, but for the one at each far corner
        let chords: Vec<f64> =
            (0..outer.len()).map(|k| s.point(outer[k]).distance(s.point(outer[(k + 1) % outer.len()]))).collect();
        let exact = chords.iter().filter(|c| (**c - l).abs() < 1e-6).count();
        assert!(exact + 4 >= chords.len(), "{exact} of {} boundary pieces are {l} mm: {chords:?}", chords.len());
        // and the nets' quad sides are L too
        let quad_sides = nets.edges.iter().filter(|[a, b]| {
            let len = s.point(nets.uvs[*a as usize]).distance(s.point(nets.uvs[*b as usize]));
            (len - l).abs() < 1e-6
        });
        assert!(quad_sides.count() * 3 >= nets.edges.len() * 2 - 200, "most edges are sides of length L");
        // the layout: whole, sound, the boundary's edges L but near the far corners
        let (m, _, net) = sides(&s, &region, &DelaunayOptions { edge_length_mm: l, ..Default::default() }).unwrap();
        assert!(m.validate().is_empty(), "{:?}", m.validate());
        let topo = m.topology();
        assert_eq!(topo.boundary_loops.len(), 1);
        assert!(net.nodes * 10 >= m.vertex_count() * 9, "the nets make most of the nodes");
        let boundary: Vec<f64> = topo.boundary_loops[0]
            .iter()
            .zip(topo.boundary_loops[0].iter().cycle().skip(1))
            .map(|(a, b)| m.positions[*a as usize].distance(m.positions[*b as usize]))
            .collect();
        let exact = boundary.iter().filter(|c| (**c - l).abs() < 1e-6).count();
        assert!(exact + 4 >= boundary.len(), "{exact} of {} boundary edges are {l} mm", boundary.len());
        assert_corners_over_15_degrees(&m);
    }

    /// The half of the saddle's domain below its middle u line: the half's nets keep to it, their
    /// generators step L along its three sides off the line, the loop gets the line's crossings
    /// on the line exactly, and the half mirrored is whole and sound.
    #[test]
    fn the_half_side_nets_step_the_edge_length_along_the_halfs_sides_off_the_mirror_line() {
        let s = shapes::saddle();
        let region = domain_of(&s);
        let d = ReferenceSurface::domain(&s);
        let c = 0.5 * (d.min + d.max);
        let mirror = crate::geometry::UvMirror {
            a: glam::DMat2::from_diagonal(DVec2::new(-1.0, 1.0)),
            b: DVec2::new(2.0 * c.x, 0.0),
            line_point: c,
            line_normal: DVec2::NEG_X,
        };
        let line = mirror.line();
        let l = 1_000.0;
        let nets = half_side_nets(&s, &region, l, &line).unwrap();
        let eps = 1e-9 * (d.max - d.min).max_element();
        assert!(nets.uvs.iter().all(|uv| line.side(*uv) > eps), "every net point on the kept side");
        let outer = &nets.region.loops()[0];
        assert_eq!(outer.iter().filter(|uv| line.side(**uv).abs() <= eps).count(), 2, "the two crossings");
        let bits = |uv: DVec2| [uv.x.to_bits(), uv.y.to_bits()];
        let on_loop: std::collections::HashSet<_> = outer.iter().map(|uv| bits(*uv)).collect();
        let pins: Vec<DVec2> = (0..nets.uvs.len()).filter(|k| nets.pinned[*k]).map(|k| nets.uvs[k]).collect();
        assert!(pins.iter().all(|uv| on_loop.contains(&bits(*uv))));
        // the loop's pieces on the kept side are chords of L, but for one at each crossing and
        // two at the middle of the side between the corners
        let kept: Vec<f64> = (0..outer.len())
            .map(|k| (outer[k], outer[(k + 1) % outer.len()]))
            .filter(|(a, b)| line.side(*a) > eps || line.side(*b) > eps)
            .map(|(a, b)| s.point(a).distance(s.point(b)))
            .collect();
        let exact = kept.iter().filter(|c| (**c - l).abs() < 1e-6).count();
        assert!(exact + 4 >= kept.len(), "{exact} of {} pieces are {l} mm: {kept:?}", kept.len());
        let o = DelaunayOptions { edge_length_mm: l, ..Default::default() };
        let (half, _, on_line) = crate::tessellation::delaunay_half_with_net(
            &s,
            &nets.region,
            &o,
            &mirror,
            &nets.uvs,
            &nets.edges,
            &nets.pinned,
        )
        .unwrap();
        let symmetry =
            crate::geometry::Symmetry::Mirror { point: s.point(line.point), normal: glam::DVec3::X, max_error_mm: 0.0 };
        let whole = crate::tessellation::mirror_half(&half, &on_line, &s, &mirror, &symmetry).mesh;
        assert!(whole.validate().is_empty(), "{:?}", whole.validate());
        assert_eq!(whole.topology().boundary_loops.len(), 1);
        assert_corners_over_15_degrees(&half);
    }

    #[test]
    fn the_half_side_nets_refuse_a_line_with_one_corner_on_its_side() {
        let s = shapes::saddle();
        let region = domain_of(&s);
        let d = ReferenceSurface::domain(&s);
        // the diagonal through two corners: one corner on each side, none kept between
        let line = crate::geometry::UvLine { point: d.min, normal: (d.max - d.min).perp().normalize() };
        let err = half_side_nets(&s, &region, 1_000.0, &line).unwrap_err();
        assert!(err.to_string().contains("need the outer loop to have two corners"), "{err}");
    }

    #[test]
    fn the_side_nets_refuse_a_boundary_without_four_corners() {
        let s = shapes::saddle();
        let d = ReferenceSurface::domain(&s);
        let (c, r) = ((d.min + d.max) * 0.5, 0.4 * (d.max - d.min));
        let disc: Vec<DVec2> = (0..64)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 64.0;
                c + DVec2::new(r.x * t.cos(), r.y * t.sin())
            })
            .collect();
        let region = UvRegion::new(vec![disc]).unwrap();
        let err = side_nets(&s, &region, 1_000.0).unwrap_err();
        assert!(err.to_string().contains("need a boundary of four sides; its outer loop has 0 corners"), "{err}");
    }
}
