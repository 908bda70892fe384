//! Welding coincident vertices, shared by the mesh readers (a designer's OBJ or glTF usually
//! repeats a vertex per face corner, or splits it along normal and texture seams).

use glam::DVec3;
use rayon::prelude::*;

/// Cells are this many tolerances wide, so that a point usually needs only its own cell (its
/// neighbours only when it lies within the tolerance of a cell face).
const CELL_TOLERANCES: f64 = 128.0;

/// No point (an empty slot of the cell table, the end of a cell's list).
const NONE: u32 = u32::MAX;

/// Vertices after welding.
pub(crate) struct Welded {
    /// The kept positions, in their original order.
    pub positions: Vec<DVec3>,
    /// Old index → new index; `None` when nothing merged (the numbering is unchanged).
    pub remap: Option<Vec<u32>>,
    pub merged: usize,
}

impl Welded {
    /// The new index of old vertex `i`.
    pub fn index(&self, i: u32) -> u32 {
        self.remap.as_ref().map_or(i, |r| r[i as usize])
    }
}

/// Merges vertices closer than `tol` (the lowest-numbered kept vertex within the tolerance
/// survives); the kept positions are `points` itself, compacted in place.
///
/// The points are hashed into cells a few tolerances wide (an open-addressing table of each
/// cell's points in increasing order). A point is a candidate for merging only when an earlier point
/// shares its cell's list or it lies within the tolerance of a cell face; the candidates look, in
/// parallel, for an earlier point within the tolerance, and only those that find one need the
/// ordered pass that decides which survive. O(n) expected.
pub(crate) fn weld(mut points: Vec<DVec3>, tol: f64) -> Welded {
    let n = points.len();
    assert!(n < NONE as usize, "more than 2^32 - 1 vertices");
    let (cells, candidate) = Cells::new(&points, tol);
    // candidates with an earlier point within the tolerance, whichever survives
    let close: Vec<u32> = candidate
        .par_iter()
        .enumerate()
        .filter(|(i, c)| **c && cells.earlier_within(*i, |_| true).is_some())
        .map(|(i, _)| i as u32)
        .collect();
    if close.is_empty() {
        return Welded { positions: points, remap: None, merged: 0 };
    }
    // in order, each close point joins the lowest-numbered kept point within the tolerance;
    // `target[i]` is the old index it joins (NONE: kept)
    let mut target = vec![NONE; n];
    for &i in &close {
        let i = i as usize;
        if let Some(j) = cells.earlier_within(i, |j| target[j] == NONE) {
            target[i] = j as u32;
        }
    }
    drop(cells);
    let mut kept = 0;
    let mut remap = Vec::with_capacity(n);
    for (i, t) in target.iter().enumerate() {
        if *t == NONE {
            remap.push(kept as u32);
            points[kept] = points[i];
            kept += 1;
        } else {
            // an earlier, kept point: already renumbered
            remap.push(remap[*t as usize]);
        }
    }
    points.truncate(kept);
    Welded { positions: points, remap: Some(remap), merged: n - kept }
}

/// The points by cell: an open-addressing table from a cell's hash to its first point, and each
/// point's successor in its cell. A slot holds the hash's upper half as a tag and the head of the
/// list (one cache line read per lookup); cells whose hashes collide share a list, which only
/// adds candidates that the distance test then rejects.
struct Cells<'a> {
    points: &'a [DVec3],
    tol: f64,
    /// 1 / the cell's width, and the tolerance in cell widths.
    inv_cell: f64,
    near: f64,
    /// (tag, head); an empty slot has head [`NONE`].
    slots: Vec<(u32, u32)>,
    next: Vec<u32>,
}

impl<'a> Cells<'a> {
    /// The table, and which points are candidates for merging: those with an earlier point in
    /// their list or within the tolerance of a face of their cell.
    fn new(points: &'a [DVec3], tol: f64) -> (Self, Vec<bool>) {
        let cell = (tol * CELL_TOLERANCES).max(1e-12);
        let mut c = Self {
            points,
            tol,
            inv_cell: 1.0 / cell,
            near: tol / cell,
            slots: vec![(0, NONE); (points.len() + points.len() / 2).next_power_of_two().max(16)],
            next: vec![NONE; points.len()],
        };
        // the hash of every point's cell, its lowest bit replaced by whether the point lies within
        // the tolerance of a face of its cell
        let hashes: Vec<u64> = (0..points.len())
            .into_par_iter()
            .map(|i| {
                let (key, reach) = c.reach(i);
                cell_hash(key) & !1 | u64::from(reach != [(0, 0); 3])
            })
            .collect();
        let mut candidate: Vec<bool> = hashes.iter().map(|h| h & 1 == 1).collect();
        // pushed from the last point so that every list runs in increasing order; the head a
        // point replaces is a later point of its list
        for (i, h) in hashes.iter().enumerate().rev() {
            let s = c.slot(*h);
            let head = c.slots[s].1;
            c.slots[s] = ((h >> 32) as u32, i as u32);
            c.next[i] = head;
            if head != NONE {
                candidate[head as usize] = true;
            }
        }
        (c, candidate)
    }

    /// The cell of point i and, per axis, the neighbour cells (−1, +1 or 0) it needs: those
    /// whose face it lies within the tolerance of.
    fn reach(&self, i: usize) -> ([i64; 3], [(i64, i64); 3]) {
        let t = (self.points[i] * self.inv_cell).to_array();
        let near = self.near;
        let axis = |x: f64| -> (i64, (i64, i64)) {
            let (c, f) = floor(x);
            (c, (if f < near { -1 } else { 0 }, if 1.0 - f <= near { 1 } else { 0 }))
        };
        let [(x, rx), (y, ry), (z, rz)] = t.map(axis);
        ([x, y, z], [rx, ry, rz])
    }

    /// The slot of `hash` (its lowest bit ignored): its own, or the empty one where it would go.
    fn slot(&self, hash: u64) -> usize {
        let mask = self.slots.len() - 1;
        let tag = (hash >> 32) as u32;
        let mut s = (hash >> 1) as usize & mask;
        while self.slots[s].1 != NONE && self.slots[s].0 != tag {
            s = (s + 1) & mask;
        }
        s
    }

    /// The lowest-numbered point j < i within the tolerance of point i for which `accept(j)`.
    fn earlier_within(&self, i: usize, accept: impl Fn(usize) -> bool) -> Option<usize> {
        let p = self.points[i];
        let (key, [rx, ry, rz]) = self.reach(i);
        let mut found: Option<usize> = None;
        for dx in rx.0..=rx.1 {
            for dy in ry.0..=ry.1 {
                for dz in rz.0..=rz.1 {
                    let mut j = self.slots[self.slot(cell_hash([key[0] + dx, key[1] + dy, key[2] + dz]))].1;
                    while j != NONE && (j as usize) < i && found.is_none_or(|f| (j as usize) < f) {
                        let k = j as usize;
                        if self.points[k].distance(p) <= self.tol && accept(k) {
                            found = Some(k);
                            break;
                        }
                        j = self.next[k];
                    }
                }
            }
        }
        found
    }
}

/// `x.floor()` as an integer, and `x` less it, through an integer conversion, which compiles to
/// a few instructions where the library call does not inline (coordinates in cell units are far
/// inside the i64 range; a non-finite one was refused by the readers).
fn floor(x: f64) -> (i64, f64) {
    let i = x as i64;
    let f = i as f64;
    if f > x {
        (i - 1, x - (f - 1.0))
    } else {
        (i, x - f)
    }
}

/// A hash of a cell: the coordinates combined, then the splitmix64 finaliser, so that the low bits
/// the table uses depend on every bit of every coordinate (the keys come from coordinates and
/// the table is local to one call, so no protection against chosen collisions is needed).
fn cell_hash(key: [i64; 3]) -> u64 {
    let mut h = (key[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (key[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (key[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid finds exactly the pairs a scan finds, also across cell faces.
    #[test]
    fn welding_agrees_with_a_scan() {
        let tol = 1e-3;
        let cell = tol * CELL_TOLERANCES;
        let mut pts = Vec::new();
        for k in 0..400 {
            let base = DVec3::new((k % 7) as f64 * cell, (k / 7 % 5) as f64 * cell, (k / 35) as f64 * 0.37);
            // points straddling cell faces, some within the tolerance of each other
            let jitter = DVec3::splat(((k * 37) % 11) as f64 * 0.2e-3 - 1e-3);
            pts.push(base + jitter);
        }
        // a chain 0.6 tolerances apart: the second merges into the first, the third is kept
        // (the second, within its reach, was merged away), and so on
        pts.extend((0..9).map(|k| DVec3::new(5.0 + k as f64 * 0.6 * tol, 7.0, 7.0)));
        // exact repeats, as an unindexed mesh has
        pts.extend_from_within(0..100);
        let w = weld(pts.clone(), tol);
        let remap: Vec<u32> = (0..pts.len() as u32).map(|i| w.index(i)).collect();
        let kept = w.positions;
        // brute force: each point maps to the lowest-numbered earlier kept point within tol
        let mut bf_kept: Vec<DVec3> = Vec::new();
        let mut bf_remap = Vec::new();
        for p in &pts {
            match bf_kept.iter().position(|q| q.distance(*p) <= tol) {
                Some(k) => bf_remap.push(k),
                None => {
                    bf_remap.push(bf_kept.len());
                    bf_kept.push(*p);
                }
            }
        }
        assert_eq!(kept, bf_kept);
        assert_eq!(remap.iter().map(|r| *r as usize).collect::<Vec<_>>(), bf_remap);
        // nothing to merge: the points come back as they were, numbered as they were
        let apart: Vec<DVec3> = (0..500).map(|k| DVec3::new(k as f64 * 0.5 * cell, (k % 3) as f64, 0.0)).collect();
        let w = weld(apart.clone(), tol);
        assert_eq!((w.positions, w.remap, w.merged), (apart, None, 0));
    }
}
