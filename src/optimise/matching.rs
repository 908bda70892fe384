//! The matching solve of the congruence method: moves the nodes so that the members of every class
//! coincide, within the deviation budget.
//!
//! Each Gauss–Newton step fixes the class targets — the mean length of each rank over the class's
//! members — and minimises
//!
//! ```text
//! Σ_f Σ_k (len(e_fk) − t_ck)²  +  Σ_v [ w_s s_v² + B (|s_v| − budget)₊² + D |x_v − x_v⁰|² ]
//!                               +  w_f Σ_v |L(x)_v − L(x*)_v|²
//! ```
//!
//! over the free nodes (`e_fk`: the edge of rank k of panel f, `t_ck`: its class's target, `s_v`:
//! the signed distance of node v to the surface). The last term is the fairness term (`w_f`, off
//! by default): `L(x)_v = x_v − mean of v's neighbours` is node v's umbrella vector, which bends
//! where the panels around it kink, held to what it was in the trial's start `x*`, so that the
//! panels do not wrinkle as they are matched. It is linear in x; its products are two passes
//! over the edges. With the targets fixed the residuals couple only
//! the two end points of an edge, so the system has the mesh's own sparsity, planar and without
//! hubs; the targets are then re-averaged, which is exact alternating minimisation of the class
//! variance (at the means the variance's gradient in x is the fixed-target gradient).
//!
//! The damped normal equations (Levenberg–Marquardt) are solved by conjugate gradients with a
//! 3 × 3 block-Jacobi preconditioner, matrix-free: each product is one pass over the nodes and
//! their edges. A step is kept only when it lowers the energy and folds, tilts or squashes no
//! panel. Every part of a step is O(V + F) (the closest-point queries O(V log F)); the inner
//! products are summed in fixed chunks, so the iterates do not depend on the thread count.

use std::time::Instant;

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;

use super::congruence::PanelGuard;
use crate::geometry::{ReferenceSurface, Topology};

/// Weight of a node's squared move (mm²). Only differences between a class's members are
/// penalised, so a whole class may drift (its members growing or sliding together) at no cost;
/// on a net of equal edges such drifts ran to metres. At this weight a 10 mm move costs what a
/// 0.1 mm edge mismatch does.
const DRIFT_WEIGHT: f64 = 1e-4;

/// Weight of the penalty on distances beyond the budget.
const BUDGET_WEIGHT: f64 = 100.0;

/// Conjugate-gradient iterations per Levenberg–Marquardt trial, at most. A truncated step: the
/// iterations left after the first few dozen go into the soft modes (moves that keep the matched
/// lengths, resisted only by the drift term), which the next steps take up anyway. Measured on
/// the roof fixture (3.7k, 14.8k and 47k panels): 50 gives the types of 200 or fewer (529–520
/// against 530, 908 against 905, 1,272 against 1,318) in half the time at 14.8k panels; 25–30
/// cost 1–4% more types.
const CG_ITERATIONS: usize = 50;

/// The conjugate gradients stop when the preconditioned residual has fallen by this factor.
const CG_REDUCTION: f64 = 1e-6;

/// The steps stop once one lowers the energy by less than this fraction.
const MIN_IMPROVEMENT: f64 = 1e-4;

/// Levenberg–Marquardt damping trials per step.
const LM_TRIALS: usize = 8;

/// Items a parallel task takes at least: the passes are light, and splitting them finer costs
/// more in waking and synchronising threads than it saves.
const MIN_LEN: usize = 2048;

/// Items per chunk of the order-fixed parallel sums.
const SUM_CHUNK: usize = 4096;

/// The matching problem of one trial.
pub(super) struct Matching<'a> {
    pub topo: &'a Topology,
    pub surface: &'a dyn ReferenceSurface,
    pub free: &'a [bool],
    pub class_of: &'a [u32],
    pub classes: usize,
    /// Weight of the squared signed distance to the surface (relative to one edge).
    pub w_s: f64,
    /// Signed distances beyond this are penalised steeply (the budget, held inside).
    pub budget: f64,
    /// A step may not fold, tilt or squash a panel.
    pub guard: &'a PanelGuard<'a>,
    /// Stop at this moment (the run's time limit).
    pub deadline: Option<Instant>,
    /// Weight of the fairness term (0: off).
    pub fairness: f64,
    /// The umbrella vectors the fairness term holds the nodes to ([`umbrella`] of the trial's
    /// start; empty when the term is off).
    pub umbrella: &'a [DVec3],
}

/// Each node's umbrella vector at `x`: the node less the mean of its neighbours (zero for a node
/// without any).
///
/// # Complexity
/// O(V + E).
pub(super) fn umbrella(topo: &Topology, x: &[DVec3]) -> Vec<DVec3> {
    (0..x.len())
        .into_par_iter()
        .with_min_len(MIN_LEN)
        .map(|v| {
            let around = topo.vertex_edges(v);
            if around.is_empty() {
                return DVec3::ZERO;
            }
            let sum: DVec3 = around.iter().map(|e| x[topo.other(*e, v as u32) as usize]).sum();
            x[v] - sum / around.len() as f64
        })
        .collect()
}

/// `Lᵀ y` for the umbrella operator `L` of `topo`: `y_v` less the sum of its neighbours' `y_u`
/// over their degrees.
fn umbrella_transpose(topo: &Topology, y: &[DVec3], v: usize) -> DVec3 {
    let mut out = y[v];
    for &e in topo.vertex_edges(v) {
        let u = topo.other(e, v as u32) as usize;
        out -= y[u] / topo.vertex_edges(u).len() as f64;
    }
    out
}

/// A node's foot on the surface: signed distance, unit normal, parameters.
type Foot = (f64, DVec3, DVec2);

/// No residual in this slot.
const NONE: u32 = u32::MAX;

/// The residuals of one step: the edge of each rank of every matched panel and its target.
struct Residuals {
    /// Per face, its edges by rank (none for panels alone in their class).
    ranked: Vec<Option<[u32; 3]>>,
    /// Per edge, the targets (`3 × class + rank`) of the residuals it carries, one per side.
    edge_targets: Vec<[u32; 2]>,
    /// Per edge, how many residuals it carries (0, 1 or 2).
    count: Vec<f64>,
}

/// The faces of every class.
struct Members {
    /// Faces per class.
    size: Vec<usize>,
    /// Per class, its entries in `members` (`start[c]..start[c + 1]`).
    start: Vec<usize>,
    /// The faces of every class in turn, each class's in face order (the targets' rows).
    members: Vec<u32>,
}

impl Members {
    fn of(class_of: &[u32], classes: usize) -> Self {
        let mut size = vec![0usize; classes];
        class_of.iter().for_each(|c| size[*c as usize] += 1);
        let mut start = vec![0usize; classes + 1];
        for (c, n) in size.iter().enumerate() {
            start[c + 1] = start[c] + n;
        }
        let mut members = vec![0u32; class_of.len()];
        let mut fill = start.clone();
        for (f, &c) in class_of.iter().enumerate() {
            members[fill[c as usize]] = f as u32;
            fill[c as usize] += 1;
        }
        Self { size, start, members }
    }
}

/// The unknowns of a step: a move per node and a change per class target.
struct Step {
    nodes: Vec<DVec3>,
    targets: Vec<f64>,
}

/// What a step's linear system needs besides the residual layout.
struct System<'s> {
    res: &'s Residuals,
    /// Per edge, its unit direction `(x_a − x_b) / l`.
    dir: Vec<DVec3>,
    /// Per node: gradient, the Hessian's node term, its diagonal block.
    nodes: Vec<(DVec3, DMat3, DMat3)>,
    /// Per target: gradient and the Hessian's diagonal (the class size).
    targets: Vec<(f64, f64)>,
    /// Per target, its entries in `target_edges` (`target_start[t]..target_start[t + 1]`).
    target_start: Vec<u32>,
    /// The edges of each target's rank over its class's members, at this step's ranks.
    target_edges: Vec<u32>,
    /// Per free node, its entries in `adj` (`adj_start[v]..adj_start[v + 1]`).
    adj_start: Vec<u32>,
    /// The edges that carry residuals at each free node, with the sign of the node in `x_a − x_b`.
    adj: Vec<(u32, f64)>,
}

impl Matching<'_> {
    /// Runs up to `iterations` Levenberg–Marquardt steps on `x` (and the nodes' parameters).
    pub fn solve(&self, x: &mut Vec<DVec3>, uvs: &mut Vec<DVec2>, iterations: usize) {
        let anchor = x.clone();
        let mut feet = self.feet(x, uvs);
        let folded_before = self.guard.bad(x);
        let mut lambda = 1e-3;
        let classes = Members::of(self.class_of, self.classes);
        for _ in 0..iterations {
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            let res = self.residuals(x, &classes.size);
            // the targets start at the class means, where the variance's gradient in them is zero
            let targets = self.class_means(x, &res, &classes.size);
            let e_cur = self.energy(x, &targets, &anchor, &res, &feet);
            let system = self.system(x, &targets, &anchor, &res, &feet, &classes);
            let mut improved = false;
            for _ in 0..LM_TRIALS {
                let step = self.cg(&system, lambda);
                let mut cand = x.clone();
                cand.par_iter_mut().with_min_len(MIN_LEN).zip(&step.nodes).for_each(|(p, d)| *p += *d);
                let cand_targets: Vec<f64> = targets.iter().zip(&step.targets).map(|(t, d)| t + d).collect();
                let hints: Vec<DVec2> = feet.iter().map(|f| f.2).collect();
                let cand_feet = self.feet(&cand, &hints);
                let e_new = self.energy(&cand, &cand_targets, &anchor, &res, &cand_feet);
                if e_new < e_cur && self.guard.bad(&cand) <= folded_before {
                    improved = (e_cur - e_new) > MIN_IMPROVEMENT * e_cur;
                    *x = cand;
                    feet = cand_feet;
                    lambda = (lambda / 3.0).max(1e-12);
                    break;
                }
                lambda *= 4.0;
                if self.deadline.is_some_and(|d| Instant::now() >= d) {
                    break;
                }
            }
            if !improved {
                break;
            }
        }
        *uvs = feet.iter().map(|f| f.2).collect();
    }

    /// Closest points of every node: signed distance, normal, parameters.
    fn feet(&self, x: &[DVec3], uvs: &[DVec2]) -> Vec<Foot> {
        x.par_iter()
            .with_min_len(MIN_LEN)
            .zip(uvs)
            .map(|(p, uv)| {
                let c = self.surface.closest_point(*p, Some(*uv));
                let nrm = self.surface.normal(c.uv);
                (nrm.dot(*p - c.point), nrm, c.uv)
            })
            .collect()
    }

    /// Ranks every matched panel's edges at `x` and lists each edge's residuals.
    fn residuals(&self, x: &[DVec3], size: &[usize]) -> Residuals {
        let topo = self.topo;
        let ranked: Vec<Option<[u32; 3]>> = (0..topo.face_edges.len())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|f| {
                if size[self.class_of[f] as usize] < 2 {
                    return None;
                }
                let fe = topo.face_edges[f];
                let len = fe.map(|e| edge_length(topo, x, e));
                let mut order = [0usize, 1, 2];
                order.sort_by(|a, b| len[*a].total_cmp(&len[*b]).then(a.cmp(b)));
                Some(order.map(|k| fe[k]))
            })
            .collect();
        let edge_targets: Vec<[u32; 2]> = (0..topo.edges.len())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|e| {
                topo.edge_faces[e].map(|f| {
                    let Some(r) = ranked.get(f as usize).copied().flatten() else {
                        return NONE;
                    };
                    let k = r.iter().position(|&g| g as usize == e).expect("a face's ranks hold its edges");
                    3 * self.class_of[f as usize] + k as u32
                })
            })
            .collect();
        let count = edge_targets.iter().map(|t| t.iter().filter(|t| **t != NONE).count() as f64).collect();
        Residuals { ranked, edge_targets, count }
    }

    /// Mean length of every rank over each class's members.
    fn class_means(&self, x: &[DVec3], res: &Residuals, size: &[usize]) -> Vec<f64> {
        let mut sum = vec![0.0; 3 * self.classes];
        for (f, r) in res.ranked.iter().enumerate() {
            if let Some(r) = r {
                let c = self.class_of[f] as usize;
                for k in 0..3 {
                    sum[3 * c + k] += edge_length(self.topo, x, r[k]);
                }
            }
        }
        sum.iter().enumerate().map(|(i, s)| s / size[i / 3].max(1) as f64).collect()
    }

    /// Gradient and Hessian terms of the energy at `x` with `targets`.
    fn system<'s>(
        &self,
        x: &[DVec3],
        targets: &[f64],
        anchor: &[DVec3],
        res: &'s Residuals,
        feet: &[Foot],
        classes: &Members,
    ) -> System<'s> {
        let Members { size, start, members } = classes;
        let topo = self.topo;
        let dir: Vec<DVec3> = topo
            .edges
            .par_iter()
            .with_min_len(MIN_LEN)
            .map(|[a, b]| (x[*a as usize] - x[*b as usize]).normalize_or_zero())
            .collect();
        // per edge: the sum of its residuals l − t
        let rsum: Vec<f64> = (0..topo.edges.len())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|e| {
                let l = edge_length(topo, x, e as u32);
                res.edge_targets[e].iter().filter(|t| **t != NONE).map(|t| l - targets[*t as usize]).sum()
            })
            .collect();
        // the fairness term's residuals L(x) − L(x*)
        let fair: Vec<DVec3> = if self.fairness > 0.0 {
            umbrella(topo, x).iter().zip(self.umbrella).map(|(l, l0)| *l - *l0).collect()
        } else {
            Vec::new()
        };
        let nodes = (0..x.len())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|v| {
                if !self.free[v] {
                    return (DVec3::ZERO, DMat3::ZERO, DMat3::ZERO);
                }
                let (s, nrm, _) = feet[v];
                let over = (s.abs() - self.budget).max(0.0);
                let curv = self.w_s + if over > 0.0 { BUDGET_WEIGHT } else { 0.0 };
                let slope = self.w_s * s + BUDGET_WEIGHT * over * s.signum();
                let node = outer(nrm, nrm, curv) + DMat3::from_diagonal(DVec3::splat(DRIFT_WEIGHT));
                let mut grad = slope * nrm + DRIFT_WEIGHT * (x[v] - anchor[v]);
                let mut block = node;
                if self.fairness > 0.0 {
                    // LᵀL's diagonal at v: 1 + Σ over the neighbours u of 1 / deg(u)²
                    grad += self.fairness * umbrella_transpose(topo, &fair, v);
                    let diagonal = 1.0
                        + topo
                            .vertex_edges(v)
                            .iter()
                            .map(|e| (topo.vertex_edges(topo.other(*e, v as u32) as usize).len() as f64).powi(-2))
                            .sum::<f64>();
                    block += DMat3::from_diagonal(DVec3::splat(self.fairness * diagonal));
                }
                for &e in topo.vertex_edges(v) {
                    let e = e as usize;
                    if res.count[e] == 0.0 {
                        continue;
                    }
                    let sign = if topo.edges[e][0] as usize == v { 1.0 } else { -1.0 };
                    grad += sign * rsum[e] * dir[e];
                    block += outer(dir[e], dir[e], res.count[e]);
                }
                (grad, node, block)
            })
            .collect();
        // ∂/∂t of Σ (l − t)² over a class's members: −2 Σ (l − t), zero at the means
        let mut tgrad = vec![0.0; targets.len()];
        for (f, r) in res.ranked.iter().enumerate() {
            if let Some(r) = r {
                let c = self.class_of[f] as usize;
                for k in 0..3 {
                    tgrad[3 * c + k] -= edge_length(topo, x, r[k]) - targets[3 * c + k];
                }
            }
        }
        let targets = tgrad.iter().enumerate().map(|(i, g)| (*g, size[i / 3] as f64)).collect();
        let mut adj_start = Vec::with_capacity(x.len() + 1);
        let mut adj = Vec::with_capacity(2 * topo.edges.len());
        adj_start.push(0);
        for v in 0..x.len() {
            if self.free[v] {
                for &e in topo.vertex_edges(v) {
                    if res.count[e as usize] != 0.0 {
                        adj.push((e, if topo.edges[e as usize][0] as usize == v { 1.0 } else { -1.0 }));
                    }
                }
            }
            adj_start.push(adj.len() as u32);
        }
        let mut target_start = Vec::with_capacity(3 * self.classes + 1);
        let mut target_edges = Vec::with_capacity(3 * self.class_of.len());
        target_start.push(0);
        for c in 0..self.classes {
            for k in 0..3 {
                let ranked = members[start[c]..start[c + 1]].iter().filter_map(|f| res.ranked[*f as usize]);
                target_edges.extend(ranked.map(|r| r[k]));
                target_start.push(target_edges.len() as u32);
            }
        }
        System { res, dir, nodes, targets, target_start, target_edges, adj_start, adj }
    }

    /// The energy at `x` with the step's ranks and `targets`.
    fn energy(&self, x: &[DVec3], targets: &[f64], anchor: &[DVec3], res: &Residuals, feet: &[Foot]) -> f64 {
        let topo = self.topo;
        let matched = chunked_sum(res.ranked.len(), |f| match res.ranked[f] {
            Some(r) => {
                let c = self.class_of[f] as usize;
                (0..3).map(|k| (edge_length(topo, x, r[k]) - targets[3 * c + k]).powi(2)).sum()
            }
            None => 0.0,
        });
        let nodes = chunked_sum(x.len(), |v| {
            if !self.free[v] {
                return 0.0;
            }
            let s = feet[v].0;
            DRIFT_WEIGHT * x[v].distance_squared(anchor[v])
                + self.w_s * s * s
                + BUDGET_WEIGHT * (s.abs() - self.budget).max(0.0).powi(2)
        });
        let fair = if self.fairness > 0.0 {
            let l = umbrella(topo, x);
            self.fairness * chunked_sum(x.len(), |v| l[v].distance_squared(self.umbrella[v]))
        } else {
            0.0
        };
        matched + nodes + fair
    }

    /// The damped Gauss–Newton step: `(H + λ diag H) δ = −g` over the nodes and the class targets,
    /// by conjugate gradients preconditioned with the 3 × 3 node blocks and the targets' diagonal.
    /// Each iteration is five passes over fixed chunks (edges; nodes; targets; the update; the
    /// new direction), each summing its part of an inner product in chunk order.
    fn cg(&self, sys: &System<'_>, lambda: f64) -> Step {
        let topo = self.topo;
        let res = sys.res;
        let (n, nt, ne) = (sys.nodes.len(), sys.targets.len(), topo.edges.len());
        let damp: Vec<DVec3> = sys
            .nodes
            .iter()
            .map(|(_, _, b)| lambda * DVec3::new(b.x_axis.x, b.y_axis.y, b.z_axis.z) + DVec3::splat(1e-12))
            .collect();
        let tdiag: Vec<f64> = sys.targets.iter().map(|(_, d)| (1.0 + lambda) * d + 1e-12).collect();
        // fixed nodes and lone panels' targets have a zero preconditioner, so they never move
        let precond: Vec<DMat3> = sys
            .nodes
            .par_iter()
            .with_min_len(MIN_LEN)
            .zip(&damp)
            .zip(self.free)
            .map(|((node, d), free)| if *free { (node.2 + DMat3::from_diagonal(*d)).inverse() } else { DMat3::ZERO })
            .collect();
        // the node terms with the damping, one compact matrix per node
        let node_terms: Vec<DMat3> = sys
            .nodes
            .par_iter()
            .with_min_len(MIN_LEN)
            .zip(&damp)
            .map(|(node, d)| node.1 + DMat3::from_diagonal(*d))
            .collect();
        let tprecond: Vec<f64> =
            sys.targets.iter().zip(&tdiag).map(|((_, size), d)| if *size < 2.0 { 0.0 } else { 1.0 / d }).collect();
        let mut delta = Step { nodes: vec![DVec3::ZERO; n], targets: vec![0.0; nt] };
        let mut r = Step {
            nodes: sys.nodes.iter().map(|(g, _, _)| -*g).collect(),
            targets: sys.targets.iter().zip(&tprecond).map(|((g, _), m)| if *m == 0.0 { 0.0 } else { -*g }).collect(),
        };
        let mut z = Step {
            nodes: r.nodes.iter().zip(&precond).map(|(r, m)| *m * *r).collect(),
            targets: r.targets.iter().zip(&tprecond).map(|(r, m)| m * r).collect(),
        };
        let mut p = Step { nodes: z.nodes.clone(), targets: z.targets.clone() };
        let mut q = Step { nodes: vec![DVec3::ZERO; n], targets: vec![0.0; nt] };
        let mut along = vec![0.0; ne];
        // per edge, the sum of J p over its residuals times its direction
        let mut jp = vec![DVec3::ZERO; ne];
        let dot = |a: &Step, b: &Step| {
            chunked_sum(a.nodes.len(), |i| a.nodes[i].dot(b.nodes[i]))
                + chunked_sum(a.targets.len(), |i| a.targets[i] * b.targets[i])
        };
        let mut rz = dot(&r, &z);
        let stop = rz * CG_REDUCTION * CG_REDUCTION;
        for _ in 0..CG_ITERATIONS {
            if rz <= stop || rz == 0.0 {
                break;
            }
            // edges: u·(p_a − p_b), and the sum of J p over the edge's residuals
            along.par_chunks_mut(SUM_CHUNK).zip(jp.par_chunks_mut(SUM_CHUNK)).enumerate().for_each(|(c, (al, j))| {
                for i in 0..al.len() {
                    let e = c * SUM_CHUNK + i;
                    if res.count[e] == 0.0 {
                        continue;
                    }
                    let [a, b] = topo.edges[e];
                    let v = sys.dir[e].dot(p.nodes[a as usize] - p.nodes[b as usize]);
                    al[i] = v;
                    let t = res.edge_targets[e];
                    let sum = res.count[e] * v
                        - t.iter().filter(|t| **t != NONE).map(|t| p.targets[*t as usize]).sum::<f64>();
                    j[i] = sum * sys.dir[e];
                }
            });
            // the fairness term's L p (p is zero at the fixed nodes)
            let lp = if self.fairness > 0.0 { umbrella(topo, &p.nodes) } else { Vec::new() };
            // nodes: the node terms, Jᵀ of the edges' sums and the fairness term's Lᵀ L p
            let pq_nodes: Vec<f64> = q
                .nodes
                .par_chunks_mut(SUM_CHUNK)
                .enumerate()
                .map(|(c, qs)| {
                    let mut part = 0.0;
                    for (i, qv) in qs.iter_mut().enumerate() {
                        let v = c * SUM_CHUNK + i;
                        let pv = p.nodes[v];
                        let mut y = node_terms[v] * pv;
                        for &(e, sign) in &sys.adj[sys.adj_start[v] as usize..sys.adj_start[v + 1] as usize] {
                            y += sign * jp[e as usize];
                        }
                        if !lp.is_empty() && self.free[v] {
                            y += self.fairness * umbrella_transpose(topo, &lp, v);
                        }
                        *qv = y;
                        part += pv.dot(y);
                    }
                    part
                })
                .collect();
            // targets: −Σ over the class's members of (u·(p_a − p_b) − p_t), and the damping
            let pq_targets: Vec<f64> = q
                .targets
                .par_chunks_mut(SUM_CHUNK)
                .enumerate()
                .map(|(c, qs)| {
                    let mut part = 0.0;
                    for (j, qt) in qs.iter_mut().enumerate() {
                        let i = c * SUM_CHUNK + j;
                        if tprecond[i] == 0.0 {
                            *qt = 0.0;
                            continue;
                        }
                        let edges = &sys.target_edges[sys.target_start[i] as usize..sys.target_start[i + 1] as usize];
                        let along_sum: f64 = edges.iter().map(|e| along[*e as usize]).sum();
                        *qt = tdiag[i] * p.targets[i] - along_sum;
                        part += p.targets[i] * *qt;
                    }
                    part
                })
                .collect();
            let pq = pq_nodes.iter().sum::<f64>() + pq_targets.iter().sum::<f64>();
            if pq.is_nan() || pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            // the update: δ += α p, r −= α q, z = M r
            let rz_nodes: Vec<f64> = delta
                .nodes
                .par_chunks_mut(SUM_CHUNK)
                .zip(r.nodes.par_chunks_mut(SUM_CHUNK))
                .zip(z.nodes.par_chunks_mut(SUM_CHUNK))
                .enumerate()
                .map(|(c, ((d, rr), zz))| {
                    let mut part = 0.0;
                    for i in 0..d.len() {
                        let v = c * SUM_CHUNK + i;
                        d[i] += alpha * p.nodes[v];
                        rr[i] -= alpha * q.nodes[v];
                        zz[i] = precond[v] * rr[i];
                        part += rr[i].dot(zz[i]);
                    }
                    part
                })
                .collect();
            let mut rz_next = rz_nodes.iter().sum::<f64>();
            for i in 0..nt {
                delta.targets[i] += alpha * p.targets[i];
                r.targets[i] -= alpha * q.targets[i];
                z.targets[i] = tprecond[i] * r.targets[i];
                rz_next += r.targets[i] * z.targets[i];
            }
            let beta = rz_next / rz;
            rz = rz_next;
            p.nodes.par_chunks_mut(SUM_CHUNK).zip(z.nodes.par_chunks(SUM_CHUNK)).for_each(|(p, z)| {
                p.iter_mut().zip(z).for_each(|(p, z)| *p = *z + beta * *p);
            });
            p.targets.iter_mut().zip(&z.targets).for_each(|(p, z)| *p = *z + beta * *p);
        }
        delta
    }
}

/// Length of edge `e` at `x`.
fn edge_length(topo: &Topology, x: &[DVec3], e: u32) -> f64 {
    let [a, b] = topo.edges[e as usize];
    x[a as usize].distance(x[b as usize])
}

/// `s · a bᵀ`.
fn outer(a: DVec3, b: DVec3, s: f64) -> DMat3 {
    DMat3::from_cols(a * (s * b.x), a * (s * b.y), a * (s * b.z))
}

/// `Σ_{i < n} f(i)`, in parallel over fixed chunks added in order: the same bits at any thread count.
fn chunked_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let parts: Vec<f64> = (0..n.div_ceil(SUM_CHUNK))
        .into_par_iter()
        .with_min_len(MIN_LEN)
        .map(|c| (c * SUM_CHUNK..((c + 1) * SUM_CHUNK).min(n)).map(&f).sum())
        .collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunked_sums_do_not_depend_on_the_thread_count() {
        let f = |i: usize| ((i as f64) * 0.37).sin() * 1e3;
        let n = 3 * SUM_CHUNK + 17;
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| chunked_sum(n, f));
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| chunked_sum(n, f));
        assert_eq!(one.to_bits(), two.to_bits());
        let plain: f64 = (0..n).map(f).sum();
        assert!((one - plain).abs() < 1e-6 * plain.abs().max(1.0));
    }

    #[test]
    fn the_outer_product_is_a_times_b_transposed() {
        let (a, b) = (DVec3::new(1.0, 2.0, 3.0), DVec3::new(-1.0, 0.5, 4.0));
        let m = outer(a, b, 2.0);
        let v = DVec3::new(0.3, -0.7, 1.1);
        assert!((m * v - 2.0 * a * b.dot(v)).length() < 1e-12);
    }
}
