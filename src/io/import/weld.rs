//! Welding coincident vertices, shared by the mesh readers (a designer's OBJ or glTF usually
//! repeats a vertex per face corner, or splits it along normal and texture seams).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;

/// Cells are this many tolerances wide, so that a point usually needs only its own cell (its
/// neighbours only when it lies within the tolerance of a cell face).
const CELL_TOLERANCES: f64 = 16.0;

/// A multiply–xorshift hasher for integer cell keys (the keys are not attacker-chosen hash-flood
/// material: they come from coordinates, and the table is local to one call).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        let h = (self.0 ^ v).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
}

/// Merges vertices closer than `tol` (the lowest-numbered kept vertex within the tolerance
/// survives); returns the kept positions, the map old → new and the number merged. Hash grid of
/// cells a few tolerances wide: O(n) expected.
pub(crate) fn weld(points: &[DVec3], tol: f64) -> (Vec<DVec3>, Vec<usize>, usize) {
    let cell = (tol * CELL_TOLERANCES).max(1e-12);
    let mut grid: HashMap<[i64; 3], Vec<usize>, BuildHasherDefault<CellHasher>> = HashMap::default();
    let mut kept: Vec<DVec3> = Vec::with_capacity(points.len());
    let mut remap = Vec::with_capacity(points.len());
    for p in points {
        let t = *p / cell;
        let c = [t.x.floor(), t.y.floor(), t.z.floor()];
        let key = c.map(|v| v as i64);
        // neighbour cells along an axis only when the point is within the tolerance of that face
        let reach = |axis: usize| -> (i64, i64) {
            let f = [t.x, t.y, t.z][axis] - c[axis];
            let near = tol / cell;
            (if f < near { -1 } else { 0 }, if 1.0 - f <= near { 1 } else { 0 })
        };
        let (rx, ry, rz) = (reach(0), reach(1), reach(2));
        let mut found: Option<usize> = None;
        for dx in rx.0..=rx.1 {
            for dy in ry.0..=ry.1 {
                for dz in rz.0..=rz.1 {
                    let cell_key = [key[0] + dx, key[1] + dy, key[2] + dz];
                    for &k in grid.get(&cell_key).map_or(&[][..], Vec::as_slice) {
                        if kept[k].distance(*p) <= tol && found.is_none_or(|f| k < f) {
                            found = Some(k);
                        }
                    }
                }
            }
        }
        match found {
            Some(k) => remap.push(k),
            None => {
                grid.entry(key).or_default().push(kept.len());
                remap.push(kept.len());
                kept.push(*p);
            }
        }
    }
    let merged = points.len() - kept.len();
    (kept, remap, merged)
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
        let (kept, remap, _) = weld(&pts, tol);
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
        assert_eq!(remap, bf_remap);
    }
}
