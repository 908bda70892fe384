//! Welding coincident vertices, shared by the mesh readers (a designer's OBJ or glTF usually
//! repeats a vertex per face corner, or splits it along normal and texture seams).

use std::collections::HashMap;

use glam::DVec3;

/// Merges vertices closer than `tol` (the first one seen survives); returns the kept positions,
/// the map old → new and the number merged. Hash grid of `tol`-sized cells: O(n) expected.
pub(crate) fn weld(points: &[DVec3], tol: f64) -> (Vec<DVec3>, Vec<usize>, usize) {
    let cell = tol.max(1e-12);
    let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    let mut kept: Vec<DVec3> = Vec::with_capacity(points.len());
    let mut remap = Vec::with_capacity(points.len());
    for p in points {
        let (x, y, z) = key(*p);
        // the lowest-numbered kept vertex within the tolerance, if any
        let mut found: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &k in grid.get(&(x + dx, y + dy, z + dz)).map_or(&[][..], Vec::as_slice) {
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
                grid.entry((x, y, z)).or_default().push(kept.len());
                remap.push(kept.len());
                kept.push(*p);
            }
        }
    }
    let merged = points.len() - kept.len();
    (kept, remap, merged)
}
