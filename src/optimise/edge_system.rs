//! The global step shared by the local–global solvers (the release and the congruence solve):
//! minimise `Σ_e |x_a − x_b − d_e|² + w Σ_i |x_i − p_i|²` over the free nodes, for given edge
//! vectors `d_e` and anchor points `p_i`. The matrix (graph Laplacian of the free nodes + w I)
//! does not depend on `d` or `p`, so it is factorised once (faer sparse Cholesky) and every step
//! is two triangular solves.
//!
//! The unknowns are numbered by nested dissection of the nodes' positions (recursive bisection
//! at the median of the longest axis, the nodes of one half that touch the other numbered last),
//! the ordering that keeps the factor of a surface mesh's Laplacian smallest; the solves, which
//! read the whole factor twice per step, are bound by its size.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par, Side};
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
    llt: Option<Factor>,
    rhs: Mat<f64>,
}

/// A Cholesky factor and the workspace of its solves.
struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    solve_buffer: MemBuffer,
}

/// Parts this small are not split further.
const LEAF_NODES: usize = 4;

impl<'a> EdgeSystem<'a> {
    /// Factorises the system for the nodes with `free[v]`, anchor weight `weight` (> 0 keeps the
    /// matrix definite even where a free patch touches no fixed node); `positions` order the
    /// unknowns.
    ///
    /// # Errors
    /// The factorisation's message when it fails.
    pub fn new(topo: &'a Topology, free: &[bool], weight: f64, positions: &[DVec3]) -> Result<Self, String> {
        let natural: Vec<usize> = (0..free.len()).filter(|v| free[*v]).collect();
        let m = natural.len();
        let numbering = |order: &[usize]| {
            let mut index = vec![usize::MAX; free.len()];
            for (k, &v) in order.iter().enumerate() {
                index[v] = k;
            }
            index
        };
        let message = |e: &dyn std::fmt::Debug| format!("{e:?}");
        let analyse = |index: &[usize], ordering: SymmetricOrdering<'_, usize>| -> Result<_, String> {
            let a = matrix(topo, index, m, weight)?;
            let symbolic = factorize_symbolic_cholesky(a.symbolic(), Side::Upper, ordering, Default::default())
                .map_err(|e| message(&e))?;
            Ok((a, symbolic))
        };
        let (unknowns, index, llt) = if m == 0 {
            (natural, vec![usize::MAX; free.len()], None)
        } else {
            // nested dissection or minimum degree, whichever factor is smaller (dissection on
            // irregular meshes, minimum degree on small regular grids), the two analysed at once
            // (each runs on one thread)
            let (nd, md) = rayon::join(
                || {
                    let mut dissected = natural.clone();
                    dissection_order(topo, positions, &mut dissected);
                    let index = numbering(&dissected);
                    analyse(&index, SymmetricOrdering::Identity).map(|a| (dissected, index, a))
                },
                || {
                    let index = numbering(&natural);
                    analyse(&index, SymmetricOrdering::Amd).map(|a| (natural.clone(), index, a))
                },
            );
            let ((nd_order, nd_index, (nd_matrix, nd_symbolic)), (md_order, md_index, (md_matrix, md_symbolic))) =
                (nd?, md?);
            let (unknowns, index, a, symbolic) = if nd_symbolic.len_val() <= md_symbolic.len_val() {
                (nd_order, nd_index, nd_matrix, nd_symbolic)
            } else {
                (md_order, md_index, md_matrix, md_symbolic)
            };
            let mut values = vec![0.0; symbolic.len_val()];
            let scratch = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
            let mut buffer = MemBuffer::try_new(scratch).map_err(|e| message(&e))?;
            let stack = MemStack::new(&mut buffer);
            symbolic
                .factorize_numeric_llt(
                    &mut values,
                    a.as_ref(),
                    Side::Upper,
                    Default::default(),
                    Par::Seq,
                    stack,
                    Default::default(),
                )
                .map_err(|e| message(&e))?;
            let solve_buffer =
                MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(3, Par::Seq)).map_err(|e| message(&e))?;
            (unknowns, index, Some(Factor { symbolic, values, solve_buffer }))
        };
        Ok(Self { topo, index, unknowns, weight, llt, rhs: Mat::zeros(m, 3) })
    }

    /// Entries of the Cholesky factor.
    #[cfg(test)]
    fn factor_entries(&self) -> usize {
        self.llt.as_ref().map_or(0, |f| f.values.len())
    }

    /// The minimiser for edge vectors `d` (`d[e]` ≈ `x_a − x_b` for edge `[a, b]`) and anchors
    /// `anchor` (one per node; fixed nodes keep their `x`).
    pub fn solve(&mut self, x: &[DVec3], d: &[DVec3], anchor: &[DVec3]) -> Vec<DVec3> {
        let Some(llt) = &mut self.llt else {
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
        LltRef::new(&llt.symbolic, &llt.values).solve_in_place_with_conj(
            Conj::No,
            self.rhs.as_mut(),
            Par::Seq,
            MemStack::new(&mut llt.solve_buffer),
        );
        let mut out = x.to_vec();
        for (k, &v) in self.unknowns.iter().enumerate() {
            out[v] = DVec3::new(self.rhs[(k, 0)], self.rhs[(k, 1)], self.rhs[(k, 2)]);
        }
        out
    }
}

/// The upper triangle of the system's matrix for the unknowns numbered by `index` (`usize::MAX`:
/// fixed), `m` of them.
fn matrix(topo: &Topology, index: &[usize], m: usize, weight: f64) -> Result<SparseColMat<usize, f64>, String> {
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
            // upper triangle only (the factorisation reads it as given, in this order)
            let (r, c) = if ia < ib { (ia, ib) } else { (ib, ia) };
            triplets.push(Triplet::new(r, c, -1.0));
        }
    }
    SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &triplets).map_err(|e| format!("{e:?}"))
}

/// Reorders `nodes` by nested dissection: each part is cut at the median of the longest axis of
/// its bounding box, the nodes of the upper half with a neighbour in the lower half form the
/// separator, and the order is lower half, upper half, separator (each half recursively). Ties
/// are broken by node number, so the order is deterministic. O(n log n).
fn dissection_order(topo: &Topology, x: &[DVec3], nodes: &mut [usize]) {
    let mut lower = vec![false; x.len()];
    dissect(topo, x, nodes, &mut lower);
}

fn dissect(topo: &Topology, x: &[DVec3], nodes: &mut [usize], lower: &mut [bool]) {
    if nodes.len() <= LEAF_NODES {
        return;
    }
    let (lo, hi) =
        nodes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &v| (lo.min(x[v]), hi.max(x[v])));
    let extent = hi - lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = nodes.len() / 2;
    nodes.select_nth_unstable_by(mid, |a, b| x[*a][axis].total_cmp(&x[*b][axis]).then(a.cmp(b)));
    let (low, high) = nodes.split_at_mut(mid);
    low.iter().for_each(|&v| lower[v] = true);
    let touches = |v: usize| topo.vertex_edges(v).iter().any(|&e| lower[topo.other(e, v as u32) as usize]);
    let (mut rest, separator): (Vec<usize>, Vec<usize>) = high.iter().partition(|&&v| !touches(v));
    low.iter().for_each(|&v| lower[v] = false);
    let kept = rest.len();
    rest.extend(separator);
    high.copy_from_slice(&rest);
    dissect(topo, x, low, lower);
    dissect(topo, x, &mut high[..kept], lower);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use crate::tessellation::{grid, Density, GridOptions};

    /// The dissection numbers every node once; of it and faer's approximate minimum degree, the
    /// ordering with the smaller factor is used; the solve meets the system it factorised.
    #[test]
    fn dissection_is_a_permutation_and_the_smaller_factor_is_taken() {
        let s = shapes::saddle();
        let m = grid(&s, &GridOptions { density: Density::Grid { u: 90, v: 70 }, ..Default::default() }).unwrap();
        let topo = m.topology();
        let n = m.vertex_count();
        let mut order: Vec<usize> = (0..n).collect();
        dissection_order(&topo, &m.positions, &mut order);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        let fill = |index: &[usize], ordering: SymmetricOrdering<'_, usize>| {
            let a = matrix(&topo, index, n, 1e-3).unwrap();
            factorize_symbolic_cholesky(a.symbolic(), Side::Upper, ordering, Default::default()).unwrap().len_val()
        };
        let mut dissected = vec![0; n];
        for (k, &v) in order.iter().enumerate() {
            dissected[v] = k;
        }
        let natural: Vec<usize> = (0..n).collect();
        let (nd, amd) = (fill(&dissected, SymmetricOrdering::Identity), fill(&natural, SymmetricOrdering::Amd));
        // the system takes the smaller factor (on a small regular grid, minimum degree's)
        let all = EdgeSystem::new(&topo, &vec![true; n], 1e-3, &m.positions).unwrap();
        assert_eq!(all.factor_entries(), nd.min(amd), "nested dissection {nd} entries, minimum degree {amd}");
        // the solution satisfies the normal equations: every free node sits at the weighted mean
        // of its neighbours and its anchor
        let free: Vec<bool> = topo.is_boundary_vertex.iter().map(|b| !b).collect();
        let w = 0.1;
        let mut system = EdgeSystem::new(&topo, &free, w, &m.positions).unwrap();
        let d: Vec<DVec3> =
            topo.edges.iter().map(|&[a, b]| (m.positions[a as usize] - m.positions[b as usize]) * 0.9).collect();
        let anchor: Vec<DVec3> = m.positions.iter().map(|p| *p + DVec3::Z).collect();
        let x = system.solve(&m.positions, &d, &anchor);
        for v in (0..n).filter(|v| free[*v]) {
            let mut r = (x[v] - anchor[v]) * w;
            for &e in topo.vertex_edges(v) {
                let [a, b] = topo.edges[e as usize];
                let (dv, o) = if a as usize == v { (d[e as usize], b) } else { (-d[e as usize], a) };
                r += x[v] - x[o as usize] - dv;
            }
            assert!(r.length() < 1e-6, "node {v}: residual {r}");
        }
    }
}
