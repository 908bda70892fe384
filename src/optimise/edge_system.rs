//! The global step shared by the local–global solvers (the release and the congruence solve):
//! minimise `Σ_e |x_a − x_b − d_e|² + w Σ_i |x_i − p_i|²` over the free nodes, for given edge
//! vectors `d_e` and anchor points `p_i`. The matrix (graph Laplacian of the free nodes + w I)
//! does not depend on `d` or `p`, so it is factorised once (faer sparse Cholesky) and every step
//! is two triangular solves.

use faer::prelude::Solve;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::DVec3;

use crate::geometry::Topology;

/// A factorised edge system.
pub(crate) struct EdgeSystem<'a> {
    topo: &'a Topology,
    /// Unknown index of every node (`usize::MAX` for fixed nodes).
    index: Vec<usize>,
    /// The free nodes, in unknown order.
    unknowns: Vec<usize>,
    weight: f64,
    llt: Option<Llt<usize, f64>>,
    rhs: Mat<f64>,
}

impl<'a> EdgeSystem<'a> {
    /// Factorises the system for the nodes with `free[v]`, anchor weight `weight` (> 0 keeps the
    /// matrix definite even where a free patch touches no fixed node).
    ///
    /// # Errors
    /// The factorisation's message when it fails.
    pub fn new(topo: &'a Topology, free: &[bool], weight: f64) -> Result<Self, String> {
        let mut index = vec![usize::MAX; free.len()];
        let mut unknowns = Vec::new();
        for (v, f) in free.iter().enumerate() {
            if *f {
                index[v] = unknowns.len();
                unknowns.push(v);
            }
        }
        let m = unknowns.len();
        let llt = if m == 0 {
            None
        } else {
            let mut triplets = Vec::with_capacity(m + 2 * topo.edges.len());
            for k in 0..m {
                triplets.push(Triplet::new(k, k, weight));
            }
            for &[a, b] in &topo.edges {
                let (ia, ib) = (index[a as usize], index[b as usize]);
                if ia != usize::MAX {
                    triplets.push(Triplet::new(ia, ia, 1.0));
                }
                if ib != usize::MAX {
                    triplets.push(Triplet::new(ib, ib, 1.0));
                }
                if ia != usize::MAX && ib != usize::MAX {
                    // lower triangle only
                    let (r, c) = if ia > ib { (ia, ib) } else { (ib, ia) };
                    triplets.push(Triplet::new(r, c, -1.0));
                }
            }
            let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &triplets).map_err(|e| format!("{e:?}"))?;
            Some(a.sp_cholesky(Side::Lower).map_err(|e| format!("{e:?}"))?)
        };
        Ok(Self { topo, index, unknowns, weight, llt, rhs: Mat::zeros(m, 3) })
    }

    /// The minimiser for edge vectors `d` (`d[e]` ≈ `x_a − x_b` for edge `[a, b]`) and anchors
    /// `anchor` (one per node; fixed nodes keep their `x`).
    pub fn solve(&mut self, x: &[DVec3], d: &[DVec3], anchor: &[DVec3]) -> Vec<DVec3> {
        let Some(llt) = &self.llt else {
            return x.to_vec();
        };
        let rhs = &mut self.rhs;
        rhs.fill(0.0);
        let mut add = |row: usize, t: DVec3| {
            rhs[(row, 0)] += t.x;
            rhs[(row, 1)] += t.y;
            rhs[(row, 2)] += t.z;
        };
        for (k, &v) in self.unknowns.iter().enumerate() {
            add(k, anchor[v] * self.weight);
        }
        for (e, &[a, b]) in self.topo.edges.iter().enumerate() {
            let (ia, ib) = (self.index[a as usize], self.index[b as usize]);
            if ia != usize::MAX {
                add(ia, if ib == usize::MAX { d[e] + x[b as usize] } else { d[e] });
            }
            if ib != usize::MAX {
                add(ib, if ia == usize::MAX { x[a as usize] - d[e] } else { -d[e] });
            }
        }
        llt.solve_in_place(self.rhs.as_mut());
        let mut out = x.to_vec();
        for (k, &v) in self.unknowns.iter().enumerate() {
            out[v] = DVec3::new(self.rhs[(k, 0)], self.rhs[(k, 1)], self.rhs[(k, 2)]);
        }
        out
    }
}
