//! A uniform grid over the parameter plane that lists, per cell, the items (segments, triangles)
//! whose bounding boxes touch it. Built in O(n) (CSR, two passes); shared by the region's
//! boundary queries and the mesh surface's point location.

use glam::DVec2;

use super::surface::UvRect;

/// Items by grid cell (CSR).
#[derive(Debug, Clone)]
pub(crate) struct UvGrid {
    origin: DVec2,
    cell: DVec2,
    pub nx: usize,
    pub ny: usize,
    offsets: Vec<u32>,
    items: Vec<u32>,
}

/// Most cells along one side.
const MAX_CELLS: usize = 4096;

impl UvGrid {
    /// A grid over `bounds` with cells of about `cell_size`, listing each item of `boxes`
    /// (min, max) in every cell its box touches.
    pub fn with_cell_size(bounds: UvRect, cell_size: f64, boxes: &[(DVec2, DVec2)]) -> Self {
        let size = bounds.size().max(DVec2::splat(f64::MIN_POSITIVE));
        let cell_size = if cell_size.is_finite() && cell_size > 0.0 { cell_size } else { size.max_element() };
        let n = |s: f64| ((s / cell_size).ceil() as usize).clamp(1, MAX_CELLS);
        Self::build(bounds, n(size.x), n(size.y), boxes)
    }

    /// A grid over `bounds` with about `count` square-ish cells.
    pub fn with_cell_count(bounds: UvRect, count: usize, boxes: &[(DVec2, DVec2)]) -> Self {
        let size = bounds.size().max(DVec2::splat(f64::MIN_POSITIVE));
        let aspect = (size.x / size.y).clamp(1e-3, 1e3);
        let count = count.max(1) as f64;
        let nx = ((count * aspect).sqrt().ceil() as usize).clamp(1, MAX_CELLS);
        let ny = ((count / aspect).sqrt().ceil() as usize).clamp(1, MAX_CELLS);
        Self::build(bounds, nx, ny, boxes)
    }

    fn build(bounds: UvRect, nx: usize, ny: usize, boxes: &[(DVec2, DVec2)]) -> Self {
        let size = bounds.size().max(DVec2::splat(f64::MIN_POSITIVE));
        let cell = size / DVec2::new(nx as f64, ny as f64);
        let mut g = Self { origin: bounds.min, cell, nx, ny, offsets: vec![0; nx * ny + 1], items: Vec::new() };
        let ranges: Vec<_> = boxes.iter().map(|(lo, hi)| (g.cell_of(*lo), g.cell_of(*hi))).collect();
        for &((i0, j0), (i1, j1)) in &ranges {
            for j in j0..=j1 {
                for i in i0..=i1 {
                    g.offsets[j * nx + i + 1] += 1;
                }
            }
        }
        for k in 1..g.offsets.len() {
            g.offsets[k] += g.offsets[k - 1];
        }
        let mut fill = g.offsets.clone();
        g.items = vec![0; *g.offsets.last().unwrap_or(&0) as usize];
        for (item, &((i0, j0), (i1, j1))) in ranges.iter().enumerate() {
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = j * nx + i;
                    g.items[fill[c] as usize] = item as u32;
                    fill[c] += 1;
                }
            }
        }
        g
    }

    /// The cell holding `p` (points outside go to the nearest cell).
    pub fn cell_of(&self, p: DVec2) -> (usize, usize) {
        let t = (p - self.origin) / self.cell;
        let i = if t.x.is_finite() { (t.x.max(0.0) as usize).min(self.nx - 1) } else { 0 };
        let j = if t.y.is_finite() { (t.y.max(0.0) as usize).min(self.ny - 1) } else { 0 };
        (i, j)
    }

    /// The centre of cell (i, j).
    pub fn centre(&self, i: usize, j: usize) -> DVec2 {
        self.point_in(i, j, DVec2::splat(0.5))
    }

    /// The point of cell (i, j) at fractions `t` (each in [0, 1]) of its sides.
    pub fn point_in(&self, i: usize, j: usize, t: DVec2) -> DVec2 {
        self.origin + self.cell * (DVec2::new(i as f64, j as f64) + t)
    }

    /// Items listed in cell (i, j).
    pub fn items(&self, i: usize, j: usize) -> &[u32] {
        let c = j * self.nx + i;
        &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }

    /// The cells at Chebyshev distance exactly `r` from `centre`, row by row.
    pub fn ring(&self, centre: (usize, usize), r: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let (ci, cj) = centre;
        let (i0, i1) = (ci.saturating_sub(r), (ci + r).min(self.nx - 1));
        let (j0, j1) = (cj.saturating_sub(r), (cj + r).min(self.ny - 1));
        (j0..=j1)
            .flat_map(move |j| (i0..=i1).map(move |i| (i, j)))
            .filter(move |&(i, j)| i.abs_diff(ci) == r || j.abs_diff(cj) == r)
    }

    /// Number of rings that cover the whole grid from any cell.
    pub fn ring_count(&self) -> usize {
        self.nx.max(self.ny)
    }

    /// Anything in ring r + 1 or beyond is at least this far from a point of the centre cell
    /// (or from a point outside the grid whose nearest cell is the centre).
    pub fn ring_clearance(&self, r: usize) -> f64 {
        r as f64 * self.cell.min_element()
    }
}
