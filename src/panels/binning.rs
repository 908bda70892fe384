//! Panel binning by sorted edge lengths (the method's fourth stage).
//!
//! Each triangle's three edge lengths, sorted (short, medium, long), are its key. Every type is
//! judged against its mother — its least-area member (the lowest panel on a tie), the one size
//! cut for all its slots — and the promise is: every member's sorted edges are within the
//! tolerance of the mother's. Panels are visited in order; a panel joins the first existing type
//! (the paper's first-fit rule) that it can join keeping that promise:
//!
//! - it is within the tolerance of the type's mother in every sorted edge, and
//! - if it is smaller than the mother (it becomes the mother), every member is within the
//!   tolerance of it (checked on the members' per-edge range, O(1)),
//!
//! otherwise it founds a new type. A spatial hash over the mothers' keys, with cells two
//! tolerances wide, finds the candidate types in O(1) (a type moves cell when its mother
//! changes), so binning is O(n) expected instead of a scan over all types per panel. Mirror
//! images share a key, so they share a type (flat panels can be flipped).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;
use serde::Serialize;
use thiserror::Error;

/// Sorted edge lengths (short, medium, long) of a triangle, mm.
pub type PanelKey = [f64; 3];

/// Sorted edge lengths of the triangle `t`.
pub fn panel_key(t: [DVec3; 3]) -> PanelKey {
    let mut k = [t[0].distance(t[1]), t[1].distance(t[2]), t[2].distance(t[0])];
    k.sort_unstable_by(f64::total_cmp);
    k
}

/// The result of binning: one type per panel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Binning {
    /// Type index of every panel (0-based, in order of foundation).
    pub type_of: Vec<u32>,
    /// The mother of every type: its least-area member (by the area of its key; the lowest panel
    /// on a tie). Every member is within the tolerance of its mother's key.
    pub mothers: Vec<u32>,
    /// The key of every type's mother.
    pub mother_keys: Vec<PanelKey>,
    /// Number of panels of every type.
    pub counts: Vec<usize>,
}

impl Binning {
    /// Number of types.
    pub fn type_count(&self) -> usize {
        self.mothers.len()
    }
}

/// Area of a triangle from its sorted edge lengths, mm² (Heron, in the stable ordering; 0 for
/// keys that are not a triangle).
pub fn area_from_edges(k: &PanelKey) -> f64 {
    let [c, b, a] = *k; // a ≥ b ≥ c
    let s = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    0.25 * s.max(0.0).sqrt()
}

/// What binning keeps of a type besides its mother: the mother's area and the members' range
/// in each sorted edge.
#[derive(Debug, Clone, Copy)]
struct Span {
    area: f64,
    lo: PanelKey,
    hi: PanelKey,
}

impl Span {
    /// Whether a panel of `key` and `area` may join: within the tolerance of the mother, and, if
    /// it would become the mother, every member within the tolerance of it.
    fn admits(&self, mother: &PanelKey, key: &PanelKey, area: f64, tol: f64) -> bool {
        within(key, mother, tol)
            && (area >= self.area || (0..3).all(|i| self.hi[i] - key[i] <= tol && key[i] - self.lo[i] <= tol))
    }
}

/// Why binning could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BinError {
    #[error("tolerance must be finite and >= 0 mm, got {0}")]
    BadTolerance(f64),
    #[error("panel {panel} has a non-finite edge length")]
    NonFinite { panel: usize },
}

/// Whether `a` is within `tol` of `b` in every sorted edge.
pub fn within(a: &PanelKey, b: &PanelKey, tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
}

/// First-fit binning of `keys` at `tolerance_mm`.
///
/// # Errors
/// [`BinError`] for a negative or non-finite tolerance or a non-finite key.
///
/// # Complexity
/// O(n) expected: cells are two tolerances wide, so the types within the tolerance of a key lie
/// in the 2 × 2 × 2 cells nearest to it (3 along an axis where the key sits within rounding of a
/// cell's middle); each cell lists its types through a chain, without an allocation per cell.
pub fn bin(keys: &[PanelKey], tolerance_mm: f64) -> Result<Binning, BinError> {
    if !(tolerance_mm.is_finite() && tolerance_mm >= 0.0) {
        return Err(BinError::BadTolerance(tolerance_mm));
    }
    // cell width: twice the tolerance, or (tolerance 0) a width small enough that only equal keys
    // meet
    let cell = if tolerance_mm > 0.0 { 2.0 * tolerance_mm } else { 1e-9 };
    // first type of every cell, and each type's successor in its cell
    let mut first: HashMap<[i64; 3], u32, BuildHasherDefault<CellHasher>> = HashMap::default();
    let mut next: Vec<u32> = Vec::new();
    // the cell each type is listed in (its mother's)
    let mut cell_of: Vec<[i64; 3]> = Vec::new();
    let mut spans: Vec<Span> = Vec::new();
    let mut out = Binning {
        type_of: Vec::with_capacity(keys.len()),
        mothers: Vec::new(),
        mother_keys: Vec::new(),
        counts: Vec::new(),
    };
    let cell_index = |key: &PanelKey| key.map(|x| (x / cell).floor() as i64);
    for (panel, key) in keys.iter().enumerate() {
        if key.iter().any(|x| !x.is_finite()) {
            return Err(BinError::NonFinite { panel });
        }
        let t = key.map(|x| x / cell);
        let c = t.map(|x| x.floor());
        // the neighbour cells an axis needs: below when the key is in the lower half of its cell,
        // above when in the upper half (both near the middle, for rounding)
        let reach = |axis: usize| -> (i64, i64) {
            let f = t[axis] - c[axis];
            (if f < 0.5 + MIDDLE_SLACK { -1 } else { 0 }, if f > 0.5 - MIDDLE_SLACK { 1 } else { 0 })
        };
        let c = c.map(|x| x as i64);
        let (rx, ry, rz) = (reach(0), reach(1), reach(2));
        let area = area_from_edges(key);
        let mut best: Option<u32> = None;
        for dx in rx.0..=rx.1 {
            for dy in ry.0..=ry.1 {
                for dz in rz.0..=rz.1 {
                    let mut ty = first.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).copied().unwrap_or(NONE);
                    while ty != NONE {
                        let t = ty as usize;
                        if best.is_none_or(|b| ty < b) && spans[t].admits(&out.mother_keys[t], key, area, tolerance_mm)
                        {
                            best = Some(ty);
                        }
                        ty = next[t];
                    }
                }
            }
        }
        let ty = match best {
            Some(ty) => {
                let t = ty as usize;
                let span = &mut spans[t];
                for i in 0..3 {
                    span.lo[i] = span.lo[i].min(key[i]);
                    span.hi[i] = span.hi[i].max(key[i]);
                }
                if area < span.area {
                    // the new mother: the type moves to her cell
                    span.area = area;
                    out.mothers[t] = panel as u32;
                    out.mother_keys[t] = *key;
                    if cell_of[t] != c {
                        unlink(&mut first, &mut next, cell_of[t], ty);
                        next[t] = first.insert(c, ty).unwrap_or(NONE);
                        cell_of[t] = c;
                    }
                }
                ty
            }
            None => {
                let ty = out.mothers.len() as u32;
                out.mothers.push(panel as u32);
                out.mother_keys.push(*key);
                out.counts.push(0);
                spans.push(Span { area, lo: *key, hi: *key });
                next.push(first.insert(c, ty).unwrap_or(NONE));
                cell_of.push(c);
                ty
            }
        };
        debug_assert_eq!(cell_of[ty as usize], cell_index(&out.mother_keys[ty as usize]));
        out.counts[ty as usize] += 1;
        out.type_of.push(ty);
    }
    Ok(out)
}

/// The end of a cell's chain of types.
const NONE: u32 = u32::MAX;

/// Takes type `ty` out of the chain of `cell`.
fn unlink(
    first: &mut HashMap<[i64; 3], u32, BuildHasherDefault<CellHasher>>,
    next: &mut [u32],
    cell: [i64; 3],
    ty: u32,
) {
    let head = first.get(&cell).copied().unwrap_or(NONE);
    if head == ty {
        if next[ty as usize] == NONE {
            first.remove(&cell);
        } else {
            first.insert(cell, next[ty as usize]);
        }
        return;
    }
    let mut at = head;
    while at != NONE {
        if next[at as usize] == ty {
            next[at as usize] = next[ty as usize];
            return;
        }
        at = next[at as usize];
    }
}

/// How close to a cell's middle (in cell widths) a key counts as in both halves.
const MIDDLE_SLACK: f64 = 1e-9;

/// A multiply–xorshift hasher for integer cell keys (the table is local to one call and its keys
/// come from lengths, so no protection against chosen collisions is needed; SipHash cost more
/// than the rest of the binning).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        let h = self.0.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h ^ (h >> 31)
    }
    fn write(&mut self, bytes: &[u8]) {
        bytes.iter().for_each(|b| self.write_u64(u64::from(*b)));
    }
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(23) ^ v).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// As [`bin`], with panels of different `groups` (one per panel) never in one type: each group
/// is binned on its own, and the types of all groups are numbered in order of foundation (of
/// their first panel) across them.
///
/// # Errors
/// As [`bin`], naming the panel by its index in `keys`.
///
/// # Complexity
/// O(n log n).
pub fn bin_grouped(keys: &[PanelKey], groups: &[u8], tolerance_mm: f64) -> Result<Binning, BinError> {
    assert_eq!(keys.len(), groups.len(), "one group per panel");
    let mut members: std::collections::BTreeMap<u8, Vec<u32>> = std::collections::BTreeMap::new();
    for (p, g) in groups.iter().enumerate() {
        members.entry(*g).or_default().push(p as u32);
    }
    // (first panel, mother, mother key, count) of every type, and every panel's (group, type)
    let mut found: Vec<(u32, u32, PanelKey, usize)> = Vec::new();
    let mut local = vec![0u32; keys.len()];
    for panels in members.values() {
        let sub: Vec<PanelKey> = panels.iter().map(|&p| keys[p as usize]).collect();
        let b = bin(&sub, tolerance_mm).map_err(|e| match e {
            BinError::NonFinite { panel } => BinError::NonFinite { panel: panels[panel] as usize },
            other => other,
        })?;
        let offset = found.len() as u32;
        let mut first = vec![u32::MAX; b.type_count()];
        for (k, &t) in b.type_of.iter().enumerate() {
            local[panels[k] as usize] = offset + t;
            first[t as usize] = first[t as usize].min(panels[k]);
        }
        for t in 0..b.type_count() {
            found.push((first[t], panels[b.mothers[t] as usize], b.mother_keys[t], b.counts[t]));
        }
    }
    let mut order: Vec<u32> = (0..found.len() as u32).collect();
    order.sort_by_key(|&t| found[t as usize].0);
    let mut renumber = vec![0u32; found.len()];
    for (new, &old) in order.iter().enumerate() {
        renumber[old as usize] = new as u32;
    }
    Ok(Binning {
        type_of: local.iter().map(|&t| renumber[t as usize]).collect(),
        mothers: order.iter().map(|&t| found[t as usize].1).collect(),
        mother_keys: order.iter().map(|&t| found[t as usize].2).collect(),
        counts: order.iter().map(|&t| found[t as usize].3).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The rule, literally: scan every existing type, check the panel against its mother and,
    /// when it would become the mother, every member against it.
    fn brute_force(keys: &[PanelKey], tol: f64) -> Binning {
        let mut out = Binning { type_of: Vec::new(), mothers: Vec::new(), mother_keys: Vec::new(), counts: Vec::new() };
        for (p, key) in keys.iter().enumerate() {
            let area = area_from_edges(key);
            let fits = |t: usize, out: &Binning| {
                let mother = out.mothers[t] as usize;
                within(key, &keys[mother], tol)
                    && (area >= area_from_edges(&keys[mother])
                        || (0..p).filter(|q| out.type_of[*q] as usize == t).all(|q| within(&keys[q], key, tol)))
            };
            match (0..out.mothers.len()).find(|t| fits(*t, &out)) {
                Some(t) => {
                    out.counts[t] += 1;
                    out.type_of.push(t as u32);
                    if area < area_from_edges(&out.mother_keys[t]) {
                        out.mothers[t] = p as u32;
                        out.mother_keys[t] = *key;
                    }
                }
                None => {
                    out.type_of.push(out.mothers.len() as u32);
                    out.mothers.push(p as u32);
                    out.mother_keys.push(*key);
                    out.counts.push(1);
                }
            }
        }
        out
    }

    fn keys_strategy() -> impl Strategy<Value = Vec<PanelKey>> {
        // lengths on a coarse lattice so that many keys sit exactly on tolerance boundaries
        prop::collection::vec(prop::array::uniform3(0u32..40), 1..400).prop_map(|v| {
            v.into_iter()
                .map(|k| {
                    let mut k = k.map(|x| 1_000.0 + x as f64 * 0.25);
                    k.sort_unstable_by(f64::total_cmp);
                    k
                })
                .collect()
        })
    }

    proptest! {
        #[test]
        fn hashed_first_fit_equals_brute_force(keys in keys_strategy(), tol in prop::sample::select(vec![0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 3.3])) {
            let fast = bin(&keys, tol).unwrap();
            let slow = brute_force(&keys, tol);
            prop_assert_eq!(&fast, &slow);
            for (p, t) in fast.type_of.iter().enumerate() {
                prop_assert!(within(&keys[p], &fast.mother_keys[*t as usize], tol));
                prop_assert!(within(&keys[p], &keys[fast.mothers[*t as usize] as usize], tol));
                prop_assert_eq!(fast.type_of[fast.mothers[*t as usize] as usize], *t);
            }
            prop_assert_eq!(fast.counts.iter().sum::<usize>(), keys.len());
        }

        #[test]
        fn random_triangles_bin_like_brute_force(pts in prop::collection::vec(prop::array::uniform3(-3_000.0f64..3_000.0), 3..300), tol in 0.0f64..50.0) {
            let keys: Vec<PanelKey> = pts.chunks_exact(3).map(|c| panel_key([c[0], c[1], c[2]].map(DVec3::from_array))).collect();
            prop_assert_eq!(bin(&keys, tol).unwrap(), brute_force(&keys, tol));
        }
    }

    #[test]
    fn mirror_images_share_a_type() {
        let t = [DVec3::ZERO, DVec3::new(1_000.0, 0.0, 0.0), DVec3::new(300.0, 800.0, 0.0)];
        let m = t.map(|p| DVec3::new(-p.x, p.y, p.z));
        assert_eq!(bin(&[panel_key(t), panel_key(m)], 0.0).unwrap().type_count(), 1);
    }

    proptest! {
        /// Grouped binning is the binning of each group on its own: no type spans two groups,
        /// each group's partition is the one `bin` gives it, and types are numbered by their
        /// first panel.
        #[test]
        fn grouped_binning_bins_each_group_apart(keys in keys_strategy(), seed in 0u64..1000) {
            let groups: Vec<u8> = (0..keys.len()).map(|i| ((i as u64 * 7 + seed) % 3) as u8).collect();
            let b = bin_grouped(&keys, &groups, 1.0).unwrap();
            for g in 0..3u8 {
                let idx: Vec<usize> = (0..keys.len()).filter(|&i| groups[i] == g).collect();
                let sub: Vec<PanelKey> = idx.iter().map(|&i| keys[i]).collect();
                let alone = bin(&sub, 1.0).unwrap();
                for (a, &i) in idx.iter().enumerate() {
                    for (c, &j) in idx.iter().enumerate() {
                        prop_assert_eq!(alone.type_of[a] == alone.type_of[c], b.type_of[i] == b.type_of[j]);
                    }
                    prop_assert!(keys.iter().enumerate().all(|(j, _)| b.type_of[j] != b.type_of[i] || groups[j] == g));
                }
            }
            let firsts: Vec<usize> =
                (0..b.type_count()).map(|t| b.type_of.iter().position(|&x| x as usize == t).unwrap()).collect();
            prop_assert!(firsts.windows(2).all(|w| w[0] < w[1]));
            prop_assert_eq!(b.counts.iter().sum::<usize>(), keys.len());
        }
    }

    #[test]
    fn bad_input_is_refused() {
        assert_eq!(bin(&[[1.0; 3]], -1.0), Err(BinError::BadTolerance(-1.0)));
        assert_eq!(bin(&[[1.0, f64::NAN, 2.0]], 1.0), Err(BinError::NonFinite { panel: 0 }));
    }
}
