//! Welding coincident vertices, shared by the mesh readers (a designer's OBJ or glTF usually
//! repeats a vertex per face corner, or splits it along normal and texture seams).

use glam::DVec3;
use rayon::prelude::*;

/// Cells are this many tolerances wide, so that a point usually needs only its own cell (its
/// neighbours only when it lies within the tolerance of a cell face: about 1% of points).
const CELL_TOLERANCES: f64 = 512.0;

/// Adding this (1.5 × 2^52) to a number of magnitude below 2^51 rounds it to an integer (to
/// nearest), which then fills the low bits of the sum's mantissa: a cell key without an integer
/// conversion, and its neighbours one unit either side, exactly.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// No coordinate is more than this many cells (2^40) from the origin: the cells widen for a
/// larger model, so that the rounding above is exact and a coordinate's error in cell units
/// (below 2^-13) stays within [`MARGIN`].
const MAX_CELLS: f64 = 1_099_511_627_776.0;

/// Added to the tolerance in cell widths when deciding which neighbours a point needs.
const MARGIN: f64 = 1.0 / 4096.0;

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

/// A point with a non-finite coordinate (its index), which welding refuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NonFinite(pub usize);

/// Merges vertices closer than `tol` (the lowest-numbered kept vertex within the tolerance
/// survives); the kept positions are `points` itself, compacted in place.
///
/// The points are hashed into cells a few tolerances wide, and each cell's points listed in
/// increasing order (a hash table split into parts that fill in parallel). A point is a
/// candidate for merging only when an earlier point shares its cell's list or it lies within the
/// tolerance of a cell face; the candidates look, in parallel, for an earlier point within the
/// tolerance, and only those that find one need the ordered pass that decides which survive.
/// O(n) expected.
///
/// # Errors
/// [`NonFinite`] naming the first point with a non-finite coordinate.
pub(crate) fn weld(mut points: Vec<DVec3>, tol: f64) -> Result<Welded, NonFinite> {
    let n = points.len();
    assert!(n < NONE as usize, "more than 2^32 - 1 vertices");
    let cells = Cells::new(&points, tol)?;
    // candidates with an earlier point within the tolerance, whichever survives
    let candidates: Vec<u32> = cells.parts.iter().flat_map(|p| &p.candidates).copied().collect();
    let close: Vec<u32> =
        candidates.into_par_iter().filter(|i| cells.earlier_within(*i as usize, |_| true).is_some()).collect();
    if close.is_empty() {
        return Ok(Welded { positions: points, remap: None, merged: 0 });
    }
    let mut is_close = vec![false; n];
    for i in close {
        is_close[i as usize] = true;
    }
    // in order, each close point joins the lowest-numbered kept point within the tolerance;
    // `target[i]` is the old index it joins (NONE: kept)
    let mut target = vec![NONE; n];
    for i in (0..n).filter(|i| is_close[*i]) {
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
    Ok(Welded { positions: points, remap: Some(remap), merged: n - kept })
}

/// The points by cell. The hashes of the cells split them into parts by their top bits, one
/// part per thread or so; each part has an open-addressing table from a cell's hash to the first
/// point of its list, and each point's successor in its list. A slot holds only the head of the
/// list, whose hash tells whether the slot is the cell's; cells whose hashes collide share a
/// list, which only adds candidates that the distance test then rejects.
struct Cells<'a> {
    points: &'a [DVec3],
    tol: f64,
    /// 1 / the cell's width; and the offset from a cell's centre, in cell widths, beyond which
    /// a point lies within the tolerance of the cell's face.
    inv_cell: f64,
    near: f64,
    /// The shift that takes a hash to its part.
    part_shift: u32,
    parts: Vec<Part>,
}

/// The cells whose hashes share their top bits.
struct Part {
    /// The head of a list: a position in `points`; [`NONE`] in an empty slot.
    slots: Vec<u32>,
    /// The part's points, in increasing order, and the hashes of their cells.
    points: Vec<u32>,
    hashes: Vec<u64>,
    /// Per position in `points`: the next position of the same list ([`NONE`] at its end).
    next: Vec<u32>,
    /// The part's candidates for merging, in increasing order: points with an earlier point in
    /// their list or within the tolerance of a face of their cell.
    candidates: Vec<u32>,
}

/// Points per chunk of the hashing pass.
const CHUNK: usize = 1 << 13;

/// Points of one part (from one chunk, or all), and the hashes of their cells.
type Picked = (Vec<u32>, Vec<u64>);

impl<'a> Cells<'a> {
    fn new(points: &'a [DVec3], tol: f64) -> Result<Self, NonFinite> {
        let cell = tol * CELL_TOLERANCES;
        let (mut c, hashed) = match Self::hashed(points, tol, cell) {
            Some(done) => done,
            None => {
                // a coordinate too far from the origin for cells this small, or not finite
                if let Some(i) = points.iter().position(|p| !p.is_finite()) {
                    return Err(NonFinite(i));
                }
                let extent = points.par_iter().map(|p| p.abs().max_element()).reduce(|| 0.0, f64::max);
                // (every coordinate is then within MAX_CELLS / 2 cells, so this cannot fail)
                Self::hashed(points, tol, cell.max(extent / MAX_CELLS * 2.0)).ok_or(NonFinite(0))?
            }
        };
        let part_count = 1 << (64 - c.part_shift);
        c.parts = (0..part_count).into_par_iter().map(|p| c.part_of(p, &hashed)).collect();
        Ok(c)
    }

    /// The cells `cell` wide, without their parts yet, and chunk by chunk, per part, the points
    /// and the hashes of their cells; `None` when a coordinate is not finite or more than
    /// [`MAX_CELLS`] from the origin.
    fn hashed(points: &'a [DVec3], tol: f64, cell: f64) -> Option<(Self, Vec<Vec<Picked>>)> {
        let cell = cell.max(f64::MIN_POSITIVE);
        // parts: a power of two, about one per thread
        let part_count = rayon::current_num_threads().next_power_of_two().min(64);
        let c = Self {
            points,
            tol,
            inv_cell: 1.0 / cell,
            near: 0.5 - (tol / cell + MARGIN),
            part_shift: 64 - part_count.trailing_zeros(),
            parts: Vec::new(),
        };
        // the hash of every point's cell, its lowest bit replaced by whether the point lies
        // within the tolerance of a face of its cell
        let hashed: Vec<Option<Vec<Picked>>> = (0..points.len().div_ceil(CHUNK))
            .into_par_iter()
            .map(|k| {
                let range = k * CHUNK..((k + 1) * CHUNK).min(points.len());
                let mut picked: Vec<Picked> = (0..part_count)
                    .map(|_| {
                        let room = 2 * range.len() / part_count + 16;
                        (Vec::with_capacity(room), Vec::with_capacity(room))
                    })
                    .collect();
                let mut inside = true;
                for i in range {
                    let (key, offset, t) = c.cell(i);
                    // (false for a NaN)
                    inside &= t.abs().cmplt(DVec3::splat(MAX_CELLS)).all();
                    let h = cell_hash(key) & !1 | u64::from(offset.abs().cmpgt(DVec3::splat(c.near)).any());
                    // (the part indexes, without a branch on it)
                    let (mine, hashes) = &mut picked[c.part(h)];
                    mine.push(i as u32);
                    hashes.push(h);
                }
                inside.then_some(picked)
            })
            .collect();
        let hashed = hashed.into_iter().collect::<Option<Vec<_>>>()?;
        Some((c, hashed))
    }

    /// Part `p`, from the points and hashes of each part, chunk by chunk.
    fn part_of(&self, p: usize, hashed: &[Vec<Picked>]) -> Part {
        let count = hashed.iter().map(|chunk| chunk[p].0.len()).sum();
        // its points in increasing order and their hashes
        let (mut mine, mut hashes) = (Vec::with_capacity(count), Vec::with_capacity(count));
        for chunk in hashed {
            mine.extend_from_slice(&chunk[p].0);
            hashes.extend_from_slice(&chunk[p].1);
        }
        // at most half full, so that probing usually stops at the first or second slot
        let mut slots = vec![NONE; (2 * count).next_power_of_two().max(16)];
        let mask = slots.len() - 1;
        let mut next = vec![NONE; count];
        let mut candidate = vec![false; count];
        // pushed from the last point so that every list runs in increasing order; the head a
        // point replaces is a later point of its list
        for (k, h) in hashes.iter().enumerate().rev() {
            let s = probe(&slots, &hashes, *h, mask);
            let head = slots[s];
            slots[s] = k as u32;
            next[k] = head;
            candidate[k] |= h & 1 == 1;
            if head != NONE {
                candidate[head as usize] = true;
            }
        }
        let candidates = mine.iter().zip(&candidate).filter(|(_, c)| **c).map(|(i, _)| *i).collect();
        Part { slots, points: mine, hashes, next, candidates }
    }

    /// The part of `hash`: its top bits.
    fn part(&self, hash: u64) -> usize {
        hash.checked_shr(self.part_shift).unwrap_or(0) as usize
    }

    /// The cell of point i (per axis, the coordinate in cell units rounded, plus [`ROUND`]),
    /// the point's offset from the cell's centre (from −0.5 to 0.5), and the point, in cell
    /// units.
    fn cell(&self, i: usize) -> (DVec3, DVec3, DVec3) {
        let t = self.points[i] * self.inv_cell;
        let key = t + DVec3::splat(ROUND);
        (key, t - (key - DVec3::splat(ROUND)), t)
    }

    /// The lowest-numbered point j < i within the tolerance of point i for which `accept(j)`.
    fn earlier_within(&self, i: usize, accept: impl Fn(usize) -> bool) -> Option<usize> {
        let p = self.points[i];
        let (key, offset, _) = self.cell(i);
        // per axis, the neighbour cells the point needs: those whose face it lies within the
        // tolerance of
        let steps = |f: f64| [0.0, -1.0, 1.0].into_iter().filter(move |d| d * f > self.near || *d == 0.0);
        let mut found: Option<usize> = None;
        for dx in steps(offset.x) {
            for dy in steps(offset.y) {
                for dz in steps(offset.z) {
                    let hash = cell_hash(key + DVec3::new(dx, dy, dz));
                    let part = &self.parts[self.part(hash)];
                    let mut at = part.slots[probe(&part.slots, &part.hashes, hash, part.slots.len() - 1)];
                    while at != NONE {
                        let k = part.points[at as usize] as usize;
                        if k >= i || found.is_some_and(|f| k >= f) {
                            break;
                        }
                        if self.points[k].distance(p) <= self.tol && accept(k) {
                            found = Some(k);
                            break;
                        }
                        at = part.next[at as usize];
                    }
                }
            }
        }
        found
    }
}

/// The slot of `hash` (its lowest bit ignored) in a table of `mask + 1` slots whose heads have
/// `hashes`: its own, or the empty one where it would go.
fn probe(slots: &[u32], hashes: &[u64], hash: u64, mask: usize) -> usize {
    let mut s = (hash >> 1) as usize & mask;
    while slots[s] != NONE && (hashes[slots[s] as usize] ^ hash) >> 1 != 0 {
        s = (s + 1) & mask;
    }
    s
}

/// A hash of a cell: the coordinates combined, then the splitmix64 finaliser, so that the low bits
/// the table uses depend on every bit of every coordinate (the keys come from coordinates and
/// the table is local to one call, so no protection against chosen collisions is needed).
fn cell_hash(key: DVec3) -> u64 {
    let mut h = key.x.to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ key.y.to_bits().wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ key.z.to_bits().wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each point maps to the lowest-numbered earlier kept point within `tol`, by a scan.
    fn scan(points: &[DVec3], tol: f64) -> (Vec<DVec3>, Vec<usize>) {
        let mut kept: Vec<DVec3> = Vec::new();
        let mut remap = Vec::new();
        for p in points {
            match kept.iter().position(|q| q.distance(*p) <= tol) {
                Some(k) => remap.push(k),
                None => {
                    remap.push(kept.len());
                    kept.push(*p);
                }
            }
        }
        (kept, remap)
    }

    /// Welds on a pool of `threads` threads, as (kept points, old index → new index).
    fn welded(points: &[DVec3], tol: f64, threads: usize) -> (Vec<DVec3>, Vec<usize>) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let w = pool.install(|| weld(points.to_vec(), tol)).unwrap();
        let remap = (0..points.len() as u32).map(|i| w.index(i) as usize).collect();
        (w.positions, remap)
    }

    /// Points around corners of cells, jittered across their faces (some within the tolerance of each
    /// other), a chain, and exact repeats as an unindexed mesh has; `origin` moves them all.
    fn awkward_points(tol: f64, origin: DVec3) -> Vec<DVec3> {
        let cell = tol * CELL_TOLERANCES;
        let mut pts = Vec::new();
        for k in 0..3000 {
            // cells are centred on whole multiples of the cell width: faces lie halfway
            let face = |j: usize| (j as f64 + 0.5) * cell;
            // 105 corners of cells, about 28 points around each
            let base = DVec3::new(face(k % 7), face(k / 7 % 5), face(k / 35 % 3));
            let jitter = DVec3::new(
                ((k * 37) % 11) as f64 * 0.2 * tol - tol,
                ((k * 53) % 7) as f64 * 0.3 * tol - tol,
                ((k * 19) % 5) as f64 * 0.5 * tol - tol,
            );
            pts.push(origin + base + jitter);
        }
        // a chain 0.6 tolerances apart: the second merges into the first, the third is kept
        // (the second, within its reach, was merged away), and so on
        pts.extend((0..9).map(|k| origin + DVec3::new(5.0 + k as f64 * 0.6 * tol, 7.0, 7.0)));
        pts.extend_from_within(0..500);
        pts
    }

    /// The cells find exactly the pairs a scan finds, across cell faces, whatever the number of
    /// threads (and so of the table's parts).
    #[test]
    fn welding_agrees_with_a_scan() {
        let tol = 1e-3;
        let pts = awkward_points(tol, DVec3::ZERO);
        let expected = scan(&pts, tol);
        assert!(expected.0.len() < pts.len() - 500, "the test points must merge across faces too");
        for threads in [1, 2, 3, 8] {
            assert_eq!(welded(&pts, tol, threads), expected, "{threads} threads");
        }
        // nothing to merge: the points come back as they were, numbered as they were
        let cell = tol * CELL_TOLERANCES;
        let apart: Vec<DVec3> = (0..500).map(|k| DVec3::new(k as f64 * 0.5 * cell, (k % 3) as f64, 0.0)).collect();
        let w = weld(apart.clone(), tol).unwrap();
        assert_eq!((w.positions, w.remap, w.merged), (apart, None, 0));
    }

    /// Far from the origin the cells widen (their keys must stay exact), and welding still finds
    /// what a scan finds.
    #[test]
    fn welding_far_from_the_origin_agrees_with_a_scan() {
        let tol = 1e-3;
        // 10^12 mm: 2 · 10^12 cells of 0.5 mm, beyond MAX_CELLS
        let origin = DVec3::new(1e12, -1e12, 3e11);
        assert!(origin.x / (tol * CELL_TOLERANCES) > MAX_CELLS);
        // (the tolerance is far above the coordinates' rounding, 10^12 · 2^-52 ≈ 2 · 10^-4);
        // a diagonal line 0.8 tolerances a step through the widened cells' faces, jittered
        let step = DVec3::splat(0.8 * tol / 3f64.sqrt());
        let mut pts: Vec<DVec3> = (0..8000)
            .map(|k| origin + step * k as f64 + DVec3::new(0.0, ((k * 7) % 5) as f64 * 0.05 * tol, 0.0))
            .collect();
        pts.extend_from_within(0..300);
        let expected = scan(&pts, tol);
        assert!(expected.0.len() < pts.len() - 300);
        assert_eq!(welded(&pts, tol, 2), expected);
    }

    #[test]
    fn non_finite_points_are_named() {
        let mut pts: Vec<DVec3> = (0..100).map(|k| DVec3::splat(k as f64)).collect();
        pts[41].y = f64::NAN;
        assert_eq!(weld(pts.clone(), 1e-3).err(), Some(NonFinite(41)));
        pts[70].z = f64::NEG_INFINITY;
        assert_eq!(weld(pts.clone(), 1e-3).err(), Some(NonFinite(41)));
        pts[41].y = 0.0;
        assert_eq!(weld(pts, 1e-3).err(), Some(NonFinite(70)));
    }
}
