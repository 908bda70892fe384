//! The spring release (the method's third stage): a particle-spring system in 3D.
//!
//! The edge-length range of the relaxed mesh is cut into N equal ranges ("variations"); every edge
//! gets the mean length of its range as its ideal length. Nodes are released from the surface and
//! pulled so that edges reach their ideal lengths, with an optional weight pulling each node toward
//! its closest point on the design surface.
//!
//! The solve is a local–global (projective) iteration rather than explicit spring dynamics: the
//! local step takes, for every edge, the vector of ideal length along its current direction and,
//! for every node, its closest surface point; the global step minimises
//! `Σ_e |x_i − x_j − d_e|² + W Σ_i |x_i − c_i|²` with one sparse Cholesky factorisation (faer)
//! reused for every iteration. Both steps lower the same energy, so the iteration converges
//! without a step size to tune. A step that would fold a panel (its normal tilting past the
//! limit from the surface normal, or its area collapsing) is shortened by backtracking toward the
//! previous, valid, state; the released mesh never folds.
//!
//! With the boundary anchored there are more edges than free coordinates, so not every edge can
//! reach its ideal length; the report says how many did (within the tolerance).

use faer::prelude::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::anderson::{Anderson, ANDERSON_DEPTH};
use super::edge_system::EdgeSystem;
use crate::geometry::{Mesh, ReferenceSurface, Topology};

/// What happens to the boundary nodes during the release.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryMode {
    /// Boundary nodes stay where they are (the paper's setting).
    #[default]
    Anchored,
    /// Boundary nodes move like interior ones.
    Free,
}

impl std::str::FromStr for BoundaryMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "anchored" => Ok(Self::Anchored),
            "free" => Ok(Self::Free),
            _ => Err(format!("unknown boundary mode '{s}' (expected anchored or free)")),
        }
    }
}

/// Options of [`release`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReleaseOptions {
    /// Number of ideal edge lengths N (default 8; the paper tests 6, 8, 10, 12).
    pub variations: usize,
    /// Most local–global iterations (default 1,000).
    pub max_iterations: usize,
    /// Stop when no node moves more than this in one iteration, mm (default 1e-4).
    pub move_tolerance_mm: f64,
    /// An edge within this of its ideal length counts as reached, mm (default 0.5).
    pub length_tolerance_mm: f64,
    /// Weight W of the pull toward the design surface, relative to one edge spring (default 0:
    /// nodes released completely, as in the paper; about 0.5 keeps them within millimetres).
    pub surface_weight: f64,
    /// Boundary nodes anchored (default) or free.
    pub boundary: BoundaryMode,
    /// Largest angle a panel's normal may tilt from the design surface's normal, degrees (default 60).
    pub max_tilt_deg: f64,
    /// Levenberg–Marquardt iterations that polish the local–global result (default 100; 0 = off).
    pub polish_iterations: usize,
    /// Polish only meshes with at most this many free nodes (default 10,000): each polishing step
    /// factorises a 3n × 3n matrix, which at a million triangles costs minutes and gigabytes.
    pub polish_max_nodes: usize,
    /// Deviation budget, mm (default none: the paper's method, whose nodes can end decimetres
    /// off the design). When set, every node farther from the surface after the release is
    /// projected back onto the budget, and the report says what that cost in types.
    pub max_deviation_mm: Option<f64>,
}

impl Default for ReleaseOptions {
    fn default() -> Self {
        Self {
            variations: 8,
            max_iterations: 1_000,
            move_tolerance_mm: 1e-4,
            length_tolerance_mm: 0.5,
            surface_weight: 0.0,
            boundary: BoundaryMode::Anchored,
            max_tilt_deg: 60.0,
            polish_iterations: 100,
            polish_max_nodes: 10_000,
            max_deviation_mm: None,
        }
    }
}

/// The deviation budget of a bounded release and what it cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReleaseBudget {
    pub max_deviation_mm: f64,
    /// Largest node deviation of the release before the projection, mm.
    pub deviation_max_before_mm: f64,
    /// Nodes moved back within the budget.
    pub projected_nodes: usize,
    /// Panel types at the run's tolerance before the projection (after it: `panel_types_after`).
    pub types_before_projection: usize,
    /// Panels whose normal turned over in the projection.
    pub flipped_panels: usize,
}

/// What a release did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReleaseReport {
    pub variations: usize,
    /// The N ideal lengths (mm), ascending; a range with no edge has none.
    pub ideal_lengths_mm: Vec<f64>,
    pub iterations: usize,
    pub converged: bool,
    /// The tolerance edges were counted against, mm.
    pub length_tolerance_mm: f64,
    /// Edges within `length_tolerance_mm` of their ideal length, and how many edges there are.
    pub edges_within_tolerance: usize,
    pub edges: usize,
    /// Largest |length − ideal| after the release, mm.
    pub max_length_error_mm: f64,
    /// Mean |length − ideal| after the release, mm.
    pub mean_length_error_mm: f64,
    /// Iterations whose step was shortened to keep every panel unfolded.
    pub fold_guard_steps: usize,
    /// Whether the iteration stopped because the fold guard shrank every step to nothing.
    pub stalled_by_fold_guard: bool,
    /// Panels whose normal tilts past the limit at the end (0 unless the input already did).
    pub folded_panels: usize,
    pub free_nodes: usize,
    /// Accelerated (Anderson) steps that raised the energy and were replaced by plain ones.
    pub acceleration_rejected: usize,
    /// Whether the Levenberg–Marquardt polish ran (see `polish_max_nodes`).
    pub polished: bool,
    /// Levenberg–Marquardt steps accepted while polishing.
    pub polish_steps: usize,
    /// With a deviation budget: what projecting the released nodes back within it did.
    pub budget: Option<ReleaseBudget>,
    /// Nodes put back where the release started, because a panel of theirs ended facing away
    /// from the design surface (the fold guard's normals are those of where the panels started;
    /// a coarse, strongly curved design can slide a panel over).
    pub restored_nodes: usize,
    /// Energy `Σ (l − ideal)² + W Σ distance²` (mm²) before and after the release.
    pub energy_before: f64,
    pub energy_after: f64,
}

/// Why a release could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReleaseError {
    #[error("variations must be at least 1, got {0}")]
    NoVariations(usize),
    #[error("surface weight must be finite and >= 0, got {0}")]
    BadSurfaceWeight(f64),
    #[error("the mesh has no (u, v) parameters on the design surface")]
    NoParameters,
    #[error("the mesh has no edges")]
    NoEdges,
    #[error("{0}")]
    BadOption(String),
    #[error("sparse factorisation failed: {0}")]
    Factorisation(String),
}

/// Ideal length of every edge: the range of `lengths` cut into `n` equal ranges, each edge given
/// the mean of the lengths in its range. Returns the per-edge ideal lengths and the distinct ideal
/// values (ascending).
pub fn ideal_lengths(lengths: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let min = lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let max = lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = (max - min) / n as f64;
    let bin = |l: f64| if width > 0.0 { (((l - min) / width) as usize).min(n - 1) } else { 0 };
    let mut sum = vec![0.0; n];
    let mut count = vec![0usize; n];
    for &l in lengths {
        sum[bin(l)] += l;
        count[bin(l)] += 1;
    }
    let mean: Vec<f64> = (0..n).map(|b| if count[b] > 0 { sum[b] / count[b] as f64 } else { f64::NAN }).collect();
    let per_edge = lengths.iter().map(|&l| mean[bin(l)]).collect();
    (per_edge, mean.into_iter().filter(|m| m.is_finite()).collect())
}

/// Proximal weight that keeps the global system positive definite when nothing else anchors it.
const PROXIMAL_WEIGHT: f64 = 1e-6;
/// Step halvings the fold guard tries before it gives up on an iteration.
const MAX_BACKTRACKS: usize = 20;
/// A panel may not shrink below this fraction of its area before the release.
const MIN_AREA_FRACTION: f64 = 0.1;

/// Releases `mesh` (on `surface`, with (u, v)) into 3D toward N ideal edge lengths.
/// On return `mesh.uvs` holds each node's closest-point parameters on the surface.
///
/// # Errors
/// [`ReleaseError`] for bad options, a mesh without parameters or edges, or a failed
/// factorisation.
///
/// # Complexity
/// One sparse Cholesky factorisation, then per iteration O(V + E) work plus two sparse
/// triangular solves; deterministic for any thread count.
pub fn release(
    mesh: &mut Mesh,
    topo: &Topology,
    surface: &dyn ReferenceSurface,
    options: &ReleaseOptions,
    on_iteration: &mut dyn FnMut(usize, usize),
) -> Result<ReleaseReport, ReleaseError> {
    release_pinned(mesh, topo, surface, options, &[], on_iteration)
}

/// As [`release`], with the nodes marked in `pinned` (when it is not empty) held where they are
/// whatever the boundary mode (the nodes on a seam, whose twins must stay at the same point).
///
/// # Errors
/// As [`release`].
pub fn release_pinned(
    mesh: &mut Mesh,
    topo: &Topology,
    surface: &dyn ReferenceSurface,
    options: &ReleaseOptions,
    pinned: &[bool],
    on_iteration: &mut dyn FnMut(usize, usize),
) -> Result<ReleaseReport, ReleaseError> {
    if options.variations == 0 {
        return Err(ReleaseError::NoVariations(0));
    }
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(positive(options.move_tolerance_mm)
        && options.length_tolerance_mm.is_finite()
        && options.length_tolerance_mm >= 0.0)
    {
        return Err(ReleaseError::BadOption("tolerances must be finite, the move tolerance > 0".into()));
    }
    if !(options.max_tilt_deg > 0.0 && options.max_tilt_deg < 90.0) {
        return Err(ReleaseError::BadOption(format!(
            "max tilt must be between 0 and 90 degrees, got {}",
            options.max_tilt_deg
        )));
    }
    if options.max_deviation_mm.is_some_and(|b| !(b.is_finite() && b >= 0.0)) {
        return Err(ReleaseError::BadOption(format!(
            "max deviation must be >= 0 mm, got {}",
            options.max_deviation_mm.unwrap_or_default()
        )));
    }
    let w_s = options.surface_weight;
    if !(w_s.is_finite() && w_s >= 0.0) {
        return Err(ReleaseError::BadSurfaceWeight(w_s));
    }
    let Some(mut uvs) = mesh.uvs.clone() else {
        return Err(ReleaseError::NoParameters);
    };
    if topo.edges.is_empty() {
        return Err(ReleaseError::NoEdges);
    }
    let n = mesh.vertex_count();
    let lengths = topo.edge_lengths(mesh);
    let (ideal, ideal_values) = ideal_lengths(&lengths, options.variations);

    // unknowns: the free vertices
    let mut index = vec![usize::MAX; n];
    let mut unknowns = Vec::new();
    for v in 0..n {
        let moves = options.boundary == BoundaryMode::Free || !topo.is_boundary_vertex[v];
        if moves && !pinned.get(v).copied().unwrap_or(false) {
            index[v] = unknowns.len();
            unknowns.push(v);
        }
    }
    let mut x = mesh.positions.clone();
    let initial_area: Vec<f64> = (0..mesh.faces.len()).map(|f| mesh.face_area_vector(f).length()).collect();
    let cos_tilt = options.max_tilt_deg.to_radians().cos();
    // the design surface's normal where each panel starts: the fold guard's reference
    let reference_normals: Vec<DVec3> = mesh
        .faces
        .par_iter()
        .map(|face| surface.normal(face.iter().map(|v| uvs[*v as usize]).sum::<DVec2>() / 3.0))
        .collect();
    let guard = FoldGuard { faces: &mesh.faces, normals: &reference_normals, initial_area: &initial_area, cos_tilt };
    let mut report = ReleaseReport {
        variations: options.variations,
        ideal_lengths_mm: ideal_values,
        iterations: 0,
        converged: unknowns.is_empty(),
        length_tolerance_mm: options.length_tolerance_mm,
        edges_within_tolerance: 0,
        edges: topo.edges.len(),
        max_length_error_mm: 0.0,
        mean_length_error_mm: 0.0,
        fold_guard_steps: 0,
        stalled_by_fold_guard: false,
        folded_panels: 0,
        free_nodes: unknowns.len(),
        acceleration_rejected: 0,
        polished: false,
        polish_steps: 0,
        restored_nodes: 0,
        budget: None,
        energy_before: 0.0,
        energy_after: 0.0,
    };
    report.energy_before = energy(topo, &x, &ideal, w_s, &vec![0.0; n]);
    if !unknowns.is_empty() {
        let free: Vec<bool> = index.iter().map(|i| *i != usize::MAX).collect();
        let mut system =
            EdgeSystem::new(topo, &free, w_s + PROXIMAL_WEIGHT, &x).map_err(ReleaseError::Factorisation)?;
        // One local–global step from `x`: returns the global solution, the foot points of `x` and
        // the energy at `x` (which the step cannot increase).
        let mut pd_map = |x: &[DVec3], uvs: &[DVec2]| -> (Vec<DVec3>, Vec<(DVec3, DVec2)>, f64) {
            // edge vectors of ideal length along the current edges
            let d: Vec<DVec3> = topo
                .edges
                .par_iter()
                .zip(&ideal)
                .map(|([a, b], l)| (x[*a as usize] - x[*b as usize]).normalize_or_zero() * *l)
                .collect();
            let feet: Vec<(DVec3, DVec2)> = if w_s > 0.0 {
                (0..n)
                    .into_par_iter()
                    .map(|v| {
                        let c = surface.closest_point(x[v], Some(uvs[v]));
                        (c.point, c.uv)
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let distances: Vec<f64> =
                if w_s > 0.0 { feet.iter().zip(x).map(|(f, p)| f.0.distance(*p)).collect() } else { vec![0.0; n] };
            let e_x = energy(topo, x, &ideal, w_s, &distances);
            // anchors: a proximal pull to x, plus the surface pull to the foot points
            let anchor: Vec<DVec3> = (0..n)
                .map(|v| {
                    let foot = if w_s > 0.0 { feet[v].0 * w_s } else { DVec3::ZERO };
                    (x[v] * PROXIMAL_WEIGHT + foot) / (PROXIMAL_WEIGHT + w_s)
                })
                .collect();
            (system.solve(x, &d, &anchor), feet, e_x)
        };
        let mut anderson = Anderson::new(ANDERSON_DEPTH);
        // plain step and energy of the iterate before an accelerated step, to fall back to
        let mut fallback: Option<(Vec<DVec3>, f64)> = None;
        for it in 0..options.max_iterations {
            let (mut g, mut feet, mut e_x) = pd_map(&x, &uvs);
            if let Some((plain, e_prev)) = fallback.take() {
                if e_x > e_prev {
                    // the accelerated step raised the energy: take the plain step instead
                    x = plain;
                    anderson.reset();
                    report.acceleration_rejected += 1;
                    (g, feet, e_x) = pd_map(&x, &uvs);
                }
            }
            let flat = |p: &[DVec3]| -> Vec<f64> {
                let mut out = Vec::with_capacity(3 * unknowns.len());
                out.extend(unknowns.iter().flat_map(|&v| p[v].to_array()));
                out
            };
            let accelerated = anderson.step(&flat(&x), &flat(&g));
            // the accelerated step if it folds nothing (then known to pass the guard), else the
            // plain one
            let (target, mut passes) = match accelerated {
                Some(acc) => {
                    let mut target = g.clone();
                    for (k, &v) in unknowns.iter().enumerate() {
                        target[v] = DVec3::new(acc[3 * k], acc[3 * k + 1], acc[3 * k + 2]);
                    }
                    if guard.folded(&target) > 0 {
                        anderson.reset();
                        (g, false)
                    } else {
                        fallback = Some((g, e_x));
                        (target, true)
                    }
                }
                None => (g, false),
            };
            // fold guard: backtrack toward the previous (valid) state
            let mut t = 1.0;
            let mut candidate: Option<Vec<DVec3>> = None;
            let mut ok = false;
            for _ in 0..=MAX_BACKTRACKS {
                if passes || guard.folded(candidate.as_ref().unwrap_or(&target)) == 0 {
                    ok = true;
                    break;
                }
                t *= 0.5;
                let c = candidate.get_or_insert_with(|| target.clone());
                for &v in &unknowns {
                    c[v] = x[v] + (target[v] - x[v]) * t;
                }
                passes = false;
            }
            let candidate = candidate.unwrap_or(target);
            if t < 1.0 {
                report.fold_guard_steps += 1;
                fallback = None;
                anderson.reset();
            }
            report.iterations = it + 1;
            on_iteration(it + 1, options.max_iterations);
            if !ok {
                report.stalled_by_fold_guard = true;
                break;
            }
            let max_move = unknowns.iter().map(|&v| candidate[v].distance(x[v])).fold(0.0, f64::max);
            x = candidate;
            if w_s > 0.0 {
                for v in 0..n {
                    uvs[v] = feet[v].1;
                }
            }
            if max_move < options.move_tolerance_mm {
                // a step shortened by the fold guard is not convergence: the guard stalled it
                report.converged = t == 1.0;
                report.stalled_by_fold_guard = t < 1.0;
                break;
            }
        }
    }
    report.polished =
        !unknowns.is_empty() && options.polish_iterations > 0 && unknowns.len() <= options.polish_max_nodes;
    if report.polished {
        let problem = Problem { topo, surface, ideal: &ideal, w_s, index: &index, unknowns: &unknowns, guard: &guard };
        report.polish_steps = polish(&problem, &mut x, &mut uvs, options.polish_iterations)?;
    }
    // final foot points for every node
    let closest: Vec<(DVec2, f64)> = (0..n)
        .into_par_iter()
        .map(|v| {
            let c = surface.closest_point(x[v], Some(uvs[v]));
            (c.uv, c.distance)
        })
        .collect();
    let (feet, distances): (Vec<DVec2>, Vec<f64>) = closest.into_iter().unzip();
    report.energy_after = energy(topo, &x, &ideal, w_s, &distances);
    report.folded_panels = guard.folded(&x);
    mesh.positions = x;
    mesh.uvs = Some(feet);
    let errors: Vec<f64> = topo.edge_lengths(mesh).iter().zip(&ideal).map(|(l, i)| (l - i).abs()).collect();
    report.edges_within_tolerance = errors.iter().filter(|e| **e <= options.length_tolerance_mm).count();
    report.max_length_error_mm = errors.iter().copied().fold(0.0, f64::max);
    report.mean_length_error_mm = errors.iter().sum::<f64>() / errors.len() as f64;
    Ok(report)
}

/// `Σ_e (l_e − ideal_e)² + W Σ_i d_i²`.
fn energy(topo: &Topology, x: &[DVec3], ideal: &[f64], w_s: f64, distances: &[f64]) -> f64 {
    let edges: f64 = topo
        .edges
        .iter()
        .zip(ideal)
        .map(|([a, b], i)| {
            let r = x[*a as usize].distance(x[*b as usize]) - i;
            r * r
        })
        .sum();
    edges + w_s * distances.iter().map(|d| d * d).sum::<f64>()
}

/// Everything the polishing step reads.
struct Problem<'a> {
    topo: &'a Topology,
    surface: &'a dyn ReferenceSurface,
    ideal: &'a [f64],
    w_s: f64,
    index: &'a [usize],
    unknowns: &'a [usize],
    guard: &'a FoldGuard<'a>,
}

/// Levenberg–Marquardt on the residuals `l_e − ideal_e` and `√W · n·(x − c)` (the signed distance
/// to the surface), with a sparse Cholesky of the damped Gauss–Newton matrix. A step is taken only
/// when it lowers the energy and folds no panel. Returns the number of accepted steps.
fn polish(p: &Problem<'_>, x: &mut Vec<DVec3>, uvs: &mut Vec<DVec2>, iterations: usize) -> Result<usize, ReleaseError> {
    let n = x.len();
    let m = p.unknowns.len();
    let dim = 3 * m;
    let closest = |x: &[DVec3], uvs: &[DVec2]| -> Vec<(DVec3, DVec2, f64)> {
        (0..n)
            .into_par_iter()
            .map(|v| {
                let c = p.surface.closest_point(x[v], Some(uvs[v]));
                (c.point, c.uv, c.distance)
            })
            .collect()
    };
    let mut feet = closest(x, uvs);
    let dist: Vec<f64> = feet.iter().map(|f| f.2).collect();
    let mut e_cur = energy(p.topo, x, p.ideal, p.w_s, &dist);
    let mut lambda = 1e-3;
    let mut accepted = 0;
    let mut symbolic: Option<faer::sparse::linalg::solvers::SymbolicLlt<usize>> = None;
    for _ in 0..iterations {
        // assemble H = JᵀJ (lower triangle) and g = Jᵀr
        let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(6 * m + 9 * p.topo.edges.len());
        let mut grad = vec![0.0; dim];
        let mut diag = vec![0.0; dim];
        let push_block =
            |t: &mut Vec<Triplet<usize, usize, f64>>, diag: &mut [f64], r: usize, c: usize, b: [[f64; 3]; 3]| {
                for i in 0..3 {
                    for j in 0..3 {
                        let (gr, gc) = (3 * r + i, 3 * c + j);
                        if r != c || i >= j {
                            t.push(Triplet::new(gr, gc, b[i][j]));
                        }
                        if gr == gc {
                            diag[gr] += b[i][j];
                        }
                    }
                }
            };
        for (k, &v) in p.unknowns.iter().enumerate() {
            let nrm = p.surface.normal(feet[v].1);
            let s = nrm.dot(x[v] - feet[v].0);
            let b = outer(nrm, nrm, p.w_s);
            push_block(&mut triplets, &mut diag, k, k, b);
            for i in 0..3 {
                grad[3 * k + i] += p.w_s * s * nrm[i];
            }
        }
        for (e, &[a, b]) in p.topo.edges.iter().enumerate() {
            let d = x[a as usize] - x[b as usize];
            let l = d.length();
            if l == 0.0 {
                continue;
            }
            let g = d / l;
            let r = l - p.ideal[e];
            let block = outer(g, g, 1.0);
            let (ia, ib) = (p.index[a as usize], p.index[b as usize]);
            if ia != usize::MAX {
                push_block(&mut triplets, &mut diag, ia, ia, block);
                for i in 0..3 {
                    grad[3 * ia + i] += r * g[i];
                }
            }
            if ib != usize::MAX {
                push_block(&mut triplets, &mut diag, ib, ib, block);
                for i in 0..3 {
                    grad[3 * ib + i] -= r * g[i];
                }
            }
            if ia != usize::MAX && ib != usize::MAX {
                let (hi, lo) = if ia > ib { (ia, ib) } else { (ib, ia) };
                push_block(&mut triplets, &mut diag, hi, lo, outer(g, g, -1.0));
            }
        }
        let mean_diag = diag.iter().sum::<f64>() / dim as f64;
        let damping_len = triplets.len();
        triplets.extend((0..dim).map(|i| Triplet::new(i, i, 0.0)));
        let mut improved = false;
        for _ in 0..8 {
            for i in 0..dim {
                triplets[damping_len + i].val = lambda * (diag[i] + 1e-6 * mean_diag);
            }
            let h = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, &triplets)
                .map_err(|e| ReleaseError::Factorisation(format!("{e:?}")))?;
            if symbolic.is_none() {
                symbolic = Some(
                    faer::sparse::linalg::solvers::SymbolicLlt::try_new(h.symbolic(), Side::Lower)
                        .map_err(|e| ReleaseError::Factorisation(format!("{e:?}")))?,
                );
            }
            let sym = symbolic.clone().expect("set above");
            let Ok(llt) = faer::sparse::linalg::solvers::Llt::try_new_with_symbolic(sym, h.as_ref(), Side::Lower)
            else {
                lambda *= 10.0;
                continue;
            };
            let mut rhs = Mat::<f64>::from_fn(dim, 1, |i, _| -grad[i]);
            llt.solve_in_place(rhs.as_mut());
            let mut cand = x.clone();
            for (k, &v) in p.unknowns.iter().enumerate() {
                cand[v] += DVec3::new(rhs[(3 * k, 0)], rhs[(3 * k + 1, 0)], rhs[(3 * k + 2, 0)]);
            }
            let cand_uvs: Vec<DVec2> = feet.iter().map(|f| f.1).collect();
            let cand_feet = closest(&cand, &cand_uvs);
            let cand_dist: Vec<f64> = cand_feet.iter().map(|f| f.2).collect();
            let e_new = energy(p.topo, &cand, p.ideal, p.w_s, &cand_dist);
            let foot_uvs: Vec<DVec2> = cand_feet.iter().map(|f| f.1).collect();
            if e_new < e_cur && p.guard.folded(&cand) == 0 {
                let relative = (e_cur - e_new) / e_cur.max(f64::MIN_POSITIVE);
                *x = cand;
                feet = cand_feet;
                *uvs = foot_uvs;
                e_cur = e_new;
                lambda = (lambda / 3.0).max(1e-12);
                accepted += 1;
                improved = relative > POLISH_CONVERGED;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Ok(accepted)
}

/// Relative energy decrease below which polishing stops.
const POLISH_CONVERGED: f64 = 1e-10;

fn outer(a: DVec3, b: DVec3, s: f64) -> [[f64; 3]; 3] {
    [
        [a.x * b.x * s, a.x * b.y * s, a.x * b.z * s],
        [a.y * b.x * s, a.y * b.y * s, a.y * b.z * s],
        [a.z * b.x * s, a.z * b.y * s, a.z * b.z * s],
    ]
}

/// The fold guard: a panel folds when its normal tilts past the limit from the design surface's
/// normal where it started, or its area collapses.
struct FoldGuard<'a> {
    faces: &'a [[u32; 3]],
    normals: &'a [DVec3],
    initial_area: &'a [f64],
    cos_tilt: f64,
}

impl FoldGuard<'_> {
    /// Number of folded panels with corners at `x`.
    fn folded(&self, x: &[DVec3]) -> usize {
        self.faces
            .par_iter()
            .enumerate()
            .filter(|(f, face)| {
                let [a, b, c] = face.map(|v| x[v as usize]);
                let area = (b - a).cross(c - a);
                let len = area.length();
                len < MIN_AREA_FRACTION * self.initial_area[*f] || area.dot(self.normals[*f]) < self.cos_tilt * len
            })
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use crate::optimise::relax::{relax, RelaxOptions};
    use crate::tessellation::{grid, GridOptions};

    #[test]
    fn bad_options_are_refused() {
        let s = shapes::saddle();
        let (mut m, t) = relaxed_saddle();
        let mut run = |o: ReleaseOptions| release(&mut m, &t, &s, &o, &mut |_, _| {}).unwrap_err();
        assert_eq!(run(ReleaseOptions { variations: 0, ..Default::default() }), ReleaseError::NoVariations(0));
        assert_eq!(
            run(ReleaseOptions { surface_weight: -1.0, ..Default::default() }),
            ReleaseError::BadSurfaceWeight(-1.0)
        );
        assert!(matches!(run(ReleaseOptions { max_tilt_deg: 95.0, ..Default::default() }), ReleaseError::BadOption(_)));
        assert!(matches!(
            run(ReleaseOptions { move_tolerance_mm: 0.0, ..Default::default() }),
            ReleaseError::BadOption(_)
        ));
    }

    #[test]
    fn ideal_lengths_are_range_means() {
        let l = [1.0, 1.1, 2.0, 2.9, 3.0];
        let (per, values) = ideal_lengths(&l, 2);
        assert_eq!(values.len(), 2);
        // ranges [1, 2) and [2, 3]
        assert!((per[0] - 1.05).abs() < 1e-12);
        assert!((per[2] - (2.0 + 2.9 + 3.0) / 3.0).abs() < 1e-12);
        let (per, values) = ideal_lengths(&[5.0, 5.0], 6);
        assert_eq!(values, vec![5.0]);
        assert_eq!(per, vec![5.0, 5.0]);
    }

    fn relaxed_saddle() -> (Mesh, Topology) {
        let s = shapes::saddle();
        let mut m = grid(&s, &GridOptions::default()).unwrap();
        let t = m.topology();
        relax(&mut m, &t, &s, &RelaxOptions::default(), &mut |_, _| {}).unwrap();
        (m, t)
    }

    #[test]
    fn release_never_folds_and_keeps_anchors() {
        let s = shapes::saddle();
        let (mut m, t) = relaxed_saddle();
        let before = m.positions.clone();
        for w in [0.0, 0.02, 1.0] {
            let mut mm = m.clone();
            let r =
                release(&mut mm, &t, &s, &ReleaseOptions { surface_weight: w, ..Default::default() }, &mut |_, _| {})
                    .unwrap();
            assert_eq!(r.folded_panels, 0);
            for v in 0..mm.vertex_count() {
                if t.is_boundary_vertex[v] {
                    assert_eq!(mm.positions[v], before[v]);
                }
            }
            for f in 0..mm.faces.len() {
                let c = mm.faces[f].iter().map(|v| mm.uvs.as_ref().unwrap()[*v as usize]).sum::<DVec2>() / 3.0;
                assert!(mm.face_normal(f).dot(s.normal(c)) > 0.5);
            }
        }
        let r = release(&mut m, &t, &s, &ReleaseOptions::default(), &mut |_, _| {}).unwrap();
        assert!(r.iterations > 0);
    }

    /// With the boundary freed the system is no longer over-constrained: given enough
    /// iterations, the release brings most edges within 0.5 mm of their N = 6 ideal lengths, far
    /// more than with the boundary anchored, and never folds a panel.
    #[test]
    fn free_boundary_release_reaches_most_ideal_lengths() {
        let s = shapes::saddle();
        let (m, t) = relaxed_saddle();
        let run = |boundary| {
            let mut mm = m.clone();
            let opts = ReleaseOptions { variations: 6, boundary, max_iterations: 3_000, ..Default::default() };
            release(&mut mm, &t, &s, &opts, &mut |_, _| {}).unwrap()
        };
        let free = run(BoundaryMode::Free);
        let anchored = run(BoundaryMode::Anchored);
        assert_eq!(free.folded_panels, 0);
        assert_eq!(anchored.folded_panels, 0);
        let share = free.edges_within_tolerance as f64 / free.edges as f64;
        assert!(share > 0.5, "only {:.1}% of edges within 0.5 mm: {free:?}", 100.0 * share);
        assert!(free.edges_within_tolerance > 2 * anchored.edges_within_tolerance, "{free:?}\n{anchored:?}");
        assert!(free.energy_after < 0.05 * free.energy_before);
    }
}
