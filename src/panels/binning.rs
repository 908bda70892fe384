//! Panel binning by sorted edge lengths (the method's fourth stage).
//!
//! Each triangle's three edge lengths, sorted (short, medium, long), are its key. Panels are
//! visited in order; a panel joins the first existing type whose reference key differs from its
//! own by at most the tolerance in every sorted edge, otherwise it founds a new type with its own
//! key as reference (the paper's first-fit rule). A spatial hash over reference keys, with cells as
//! wide as the tolerance, finds the candidate types in O(1), so binning is O(n) expected instead of
//! a scan over all types per panel. Mirror images share a key, so they share a type (flat panels
//! can be flipped).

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
    /// Reference key of every type: the key of its founding panel.
    pub references: Vec<PanelKey>,
    /// Number of panels of every type.
    pub counts: Vec<usize>,
}

impl Binning {
    /// Number of types.
    pub fn type_count(&self) -> usize {
        self.references.len()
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
    let mut out = Binning { type_of: Vec::with_capacity(keys.len()), references: Vec::new(), counts: Vec::new() };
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
        let mut best: Option<u32> = None;
        for dx in rx.0..=rx.1 {
            for dy in ry.0..=ry.1 {
                for dz in rz.0..=rz.1 {
                    let mut ty = first.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).copied().unwrap_or(NONE);
                    while ty != NONE {
                        if best.is_none_or(|b| ty < b) && within(key, &out.references[ty as usize], tolerance_mm) {
                            best = Some(ty);
                        }
                        ty = next[ty as usize];
                    }
                }
            }
        }
        let ty = match best {
            Some(ty) => ty,
            None => {
                let ty = out.references.len() as u32;
                out.references.push(*key);
                out.counts.push(0);
                next.push(first.insert(c, ty).unwrap_or(NONE));
                ty
            }
        };
        out.counts[ty as usize] += 1;
        out.type_of.push(ty);
    }
    Ok(out)
}

/// The end of a cell's chain of types.
const NONE: u32 = u32::MAX;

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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The paper's first-fit rule, literally: scan every existing type.
    fn brute_force(keys: &[PanelKey], tol: f64) -> Binning {
        let mut out = Binning { type_of: Vec::new(), references: Vec::new(), counts: Vec::new() };
        for key in keys {
            match out.references.iter().position(|r| within(key, r, tol)) {
                Some(t) => {
                    out.counts[t] += 1;
                    out.type_of.push(t as u32);
                }
                None => {
                    out.type_of.push(out.references.len() as u32);
                    out.references.push(*key);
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
                prop_assert!(within(&keys[p], &fast.references[*t as usize], tol));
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

    #[test]
    fn bad_input_is_refused() {
        assert_eq!(bin(&[[1.0; 3]], -1.0), Err(BinError::BadTolerance(-1.0)));
        assert_eq!(bin(&[[1.0, f64::NAN, 2.0]], 1.0), Err(BinError::NonFinite { panel: 0 }));
    }
}
