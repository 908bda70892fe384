//! The congruence method: the fewest panel types such that every panel is within the cutting
//! tolerance of its type and every node within the deviation budget of the design surface.
//!
//! Where the paper's release pulls every edge toward one of N lengths on its own, this solve
//! moves whole panels toward shared shapes:
//!
//! 1. **Clustering** in sorted-edge space: the panels are binned at a radius r (the first-fit
//!    rule of `panels::binning`); each class's shape is the mean of its members' sorted edges
//!    (a mean of triangles satisfies the triangle inequality, so it is a triangle).
//! 2. **Geometry solve** (local–global): the local step builds, for every panel, its class's
//!    triangle with the edges matched by rank and rotated onto the panel in its own plane
//!    (2D Procrustes), giving target vectors for its three edges; the global step moves the nodes
//!    so that edges match the (averaged) targets while a weight pulls them toward their closest
//!    surface points (one sparse Cholesky, reused). After every step each node farther than the
//!    budget from the surface is projected back onto the budget, so the budget holds throughout.
//!    Boundary nodes stay fixed; the class shapes are re-averaged between rounds.
//! 3. **Matching** (`matching`): Levenberg–Marquardt on the residuals `len(e) − t` of every
//!    class member's edges against its class's target length per rank, the targets unknowns
//!    too (an exact variance objective), with a weak pull to the surface and a steep penalty
//!    beyond the budget; the damped normal equations are solved by preconditioned conjugate
//!    gradients, matrix-free, so a step is O(V + F) whatever the classes. Rounds of matching
//!    follow one another: after each, the solved panels are clustered afresh (classes that
//!    came close merge) and solved again, while the rounds still pay.
//! 4. **Outer loop**: trials over starting meshes (the relaxed mesh and the initial tessellation,
//!    the one with fewer types first; a start far behind the best is skipped), clusterings (a
//!    cover at a radius, or nearest-neighbour pairs for starts with little repetition) and
//!    radii; each trial ends with the exact binning at the cutting tolerance, and the trial with
//!    the fewest types that meets the budget and folds no panel wins. The unchanged starts are
//!    trials too, so the result is never worse than the best of them. A time limit ends the
//!    search with the best checked state found by then.
//!
//! Deterministic: every loop is ordered and the binning is order-stable.

use std::time::{Duration, Instant};

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::budget::{deviations_and_feet, project_onto_budget};
use super::edge_system::EdgeSystem;
use super::matching::{self, Matching};
use crate::geometry::soundness::{ShapeLimits, AREA_TOLERANCE};
use crate::geometry::{Mesh, ReferenceSurface, Topology};
use crate::panels::{bin, panel_key, BinError, PanelKey};

/// Options of [`congruence`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CongruenceOptions {
    /// Cutting tolerance per sorted edge, mm (default 1.0).
    pub tolerance_mm: f64,
    /// Largest distance of any node from the design surface, mm (default 10).
    pub max_deviation_mm: f64,
    /// Stop at this many types or fewer, when set (the coarsest trial that reaches it wins).
    pub max_types: Option<usize>,
    /// Cluster radii to try, as multiples of the tolerance (default 2: on the fixtures, coarser
    /// covers ask for moves the budget does not allow).
    pub radii: Vec<f64>,
    /// Pairing radii to try, as multiples of the tolerance: each panel is paired with its nearest
    /// unpaired panel in sorted-edge space within the radius, so that classes hold two panels —
    /// what the counting bound allows on a generic doubly curved surface (default 8).
    pub pair_radii: Vec<f64>,
    /// Rounds of (solve, re-average the class shapes) per trial (default 4).
    pub rounds: usize,
    /// Local–global iterations per round (default 25).
    pub iterations: usize,
    /// Weight of the pull toward the closest surface point, relative to one edge (default 0.05).
    pub surface_weight: f64,
    /// Largest tilt of a panel's normal from the surface normal under it, degrees (default 20: within a
    /// budget of millimetres over metre-long panels a sound panel tilts by a degree or two).
    pub max_tilt_deg: f64,
    /// Levenberg–Marquardt iterations that make the members of each class congruent after the
    /// local–global rounds (default 40; 0 = off).
    pub polish_iterations: usize,
    /// Weight of the signed distance to the surface in that solve (default 0.01).
    pub polish_surface_weight: f64,
    /// Polish only meshes with at most this many free nodes (default 10,000,000: every mesh; the
    /// polish is O(V) per conjugate-gradient iteration).
    pub polish_max_nodes: usize,
    /// Rounds of matching at most: after each matching solve the panels are clustered again —
    /// a fresh cover of the solved panels, or, for pairs, the pairs that coincide kept and the
    /// others paired again among themselves — and solved again, until two rounds in a row each
    /// remove less than [`MIN_ROUND_GAIN`] of the types (default 10).
    pub matching_rounds: usize,
    /// Trials run from a start only when its types are at most this multiple of the best start's
    /// (default 1.25: on a layout built to repeat, the relaxed start has lost that repetition and
    /// its trials end far behind).
    pub start_types_factor: f64,
    /// Pairing trials run on a start only when its types are at least this fraction of its panels
    /// (default 0.33): a start whose panels already share types in classes of three or more is
    /// served by the cover, and pairing it breaks those classes up.
    pub pair_min_type_fraction: f64,
    /// Stop after this many seconds with the best checked state found by then (default none).
    pub time_limit_s: Option<f64>,
    /// No edge's kink (the angle between its two panels' normals) may change by more than this
    /// from the first start (the relaxed mesh, or the layout when it was not relaxed), degrees
    /// (default none).
    pub max_kink_change_deg: Option<f64>,
    /// No edge's kink may exceed this, or its kink in the first start where that is larger,
    /// degrees (default none).
    pub max_kink_deg: Option<f64>,
    /// Weight of the fairness term of the matching solve, relative to one edge's squared
    /// mismatch: each node's umbrella vector (the node less the mean of its neighbours, which
    /// bends where the panels around it kink) is held to what it was at the trial's start, so
    /// that matched panels do not wrinkle (default 0: off).
    pub fairness: f64,
    /// The boundary edges of a symmetric layout's part (a half, quarter or wedge) that the whole
    /// joins to images of the part's panels, when the meshes are that part: the kink across each
    /// (between its panel and the image) is held to the limits too (set by the pipeline; none by
    /// default).
    #[serde(skip)]
    pub glued: Vec<Glued>,
    /// No panel's smallest corner may fall below the limit or below what it was at the start,
    /// whichever is lower, nor its longest edge grow past the limit or what it was (set by the
    /// pipeline from its own shape limits; none by default).
    #[serde(skip)]
    pub shape_limits: ShapeLimits,
}

impl Default for CongruenceOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1.0,
            max_deviation_mm: 10.0,
            max_types: None,
            radii: vec![2.0],
            pair_radii: vec![8.0],
            rounds: 4,
            iterations: 25,
            surface_weight: 0.05,
            max_tilt_deg: 20.0,
            polish_iterations: 40,
            polish_surface_weight: 0.01,
            polish_max_nodes: 10_000_000,
            matching_rounds: 10,
            start_types_factor: 1.25,
            pair_min_type_fraction: 0.33,
            time_limit_s: None,
            shape_limits: ShapeLimits::NONE,
            max_kink_change_deg: None,
            max_kink_deg: None,
            fairness: 0.0,
            glued: Vec::new(),
        }
    }
}

/// How a trial clusters the panels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Clustering {
    /// The starting mesh unchanged.
    None,
    /// First-fit binning at the radius.
    Cover,
    /// Nearest-neighbour pairs within the radius.
    Pairs,
}

/// One trial of the outer loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trial {
    /// Which starting mesh: 0 = the relaxed one, 1 = the initial tessellation.
    pub start: usize,
    pub clustering: Clustering,
    /// Cluster radius, mm (0 for the unchanged input).
    pub radius_mm: f64,
    /// Classes the clustering made.
    pub classes: usize,
    /// Types at the cutting tolerance after the solve.
    pub types: usize,
    pub max_deviation_mm: f64,
    /// Panels the guard refuses (folded, tilted, squashed, stretched), and edges past a kink
    /// limit: a trial is kept only with none.
    pub folded_panels: usize,
}

/// What the congruence solve did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CongruenceReport {
    pub tolerance_mm: f64,
    pub max_deviation_mm: f64,
    /// Types of the first starting mesh (the relaxed one) at the tolerance.
    pub types_before: usize,
    pub types_after: usize,
    /// The winning trial.
    pub chosen: Option<Trial>,
    pub trials: Vec<Trial>,
    pub free_nodes: usize,
    /// Types of the best starting mesh as it is: the result never has more.
    pub best_start_types: usize,
    /// The time limit it was given, s.
    pub time_limit_s: Option<f64>,
    /// True when the limit ended the solve before every trial had run: the result is the best
    /// checked state found by then.
    pub time_limit_reached: bool,
    /// What each start (`trials[].start`) is: `relaxed` or `layout` (filled in by the pipeline).
    pub starts: Vec<String>,
}

/// Why the solve could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CongruenceError {
    #[error("{0}")]
    BadOption(String),
    #[error(transparent)]
    Bin(#[from] BinError),
    #[error("the mesh has no (u, v) parameters")]
    NoParameters,
    #[error("factorisation failed: {0}")]
    Factorisation(String),
}

/// Starting from each of `starts` (meshes of the same faces on the surface, e.g. the relaxed mesh
/// and the initial tessellation), moves the nodes so that as few panel types as possible remain at
/// the tolerance, every node within the budget; returns the best mesh found (its `uvs` hold each
/// node's closest-point parameters) and the report.
///
/// # Errors
/// [`CongruenceError`] for bad options, a mesh without parameters or a failed factorisation.
///
/// # Complexity
/// One sparse factorisation; per iteration O(V + F) plus two triangular solves and a closest-point
/// query per node; starts × trials × rounds × iterations iterations in all.
pub fn congruence(
    starts: &[&Mesh],
    topo: &Topology,
    surface: &dyn ReferenceSurface,
    options: &CongruenceOptions,
    on_trial: &mut dyn FnMut(usize, usize, Option<usize>),
) -> Result<(Mesh, CongruenceReport), CongruenceError> {
    congruence_from(starts, None, topo, surface, options, on_trial)
}

/// As [`congruence`], with an `incumbent` — a solution found before (for a smaller budget) —
/// that is kept when no trial beats it, so that a sweep over growing budgets never gets worse.
///
/// # Errors
/// As [`congruence`].
pub fn congruence_from(
    starts: &[&Mesh],
    incumbent: Option<&Mesh>,
    topo: &Topology,
    surface: &dyn ReferenceSurface,
    options: &CongruenceOptions,
    on_trial: &mut dyn FnMut(usize, usize, Option<usize>),
) -> Result<(Mesh, CongruenceReport), CongruenceError> {
    let o = options;
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(o.start_types_factor.is_finite() && o.start_types_factor >= 1.0) {
        return Err(CongruenceError::BadOption(format!(
            "the start types factor must be >= 1, got {}",
            o.start_types_factor
        )));
    }
    if !(o.pair_min_type_fraction.is_finite() && (0.0..=1.0).contains(&o.pair_min_type_fraction)) {
        return Err(CongruenceError::BadOption(format!(
            "the pairing's minimum type fraction must be between 0 and 1, got {}",
            o.pair_min_type_fraction
        )));
    }
    if !(o.tolerance_mm.is_finite() && o.tolerance_mm >= 0.0) {
        return Err(CongruenceError::BadOption(format!("tolerance must be >= 0 mm, got {}", o.tolerance_mm)));
    }
    if !(o.fairness.is_finite() && o.fairness >= 0.0) {
        return Err(CongruenceError::BadOption(format!("the fairness weight must be >= 0, got {}", o.fairness)));
    }
    if !(o.max_deviation_mm.is_finite() && o.max_deviation_mm >= 0.0) {
        return Err(CongruenceError::BadOption(format!("max deviation must be >= 0 mm, got {}", o.max_deviation_mm)));
    }
    let tilt_ok = o.max_tilt_deg > 0.0 && o.max_tilt_deg < 90.0;
    if !(positive(o.surface_weight) && tilt_ok) || o.radii.iter().chain(&o.pair_radii).any(|r| !positive(*r)) {
        return Err(CongruenceError::BadOption(
            "surface weight and radii must be > 0, the tilt limit between 0 and 90 degrees".into(),
        ));
    }
    if o.time_limit_s.is_some_and(|s| !(s.is_finite() && s >= 0.0)) {
        return Err(CongruenceError::BadOption(format!(
            "the time limit must be a number of seconds >= 0, got {}",
            o.time_limit_s.unwrap_or_default()
        )));
    }
    let Some(&first) = starts.first() else {
        return Err(CongruenceError::BadOption("no starting mesh".into()));
    };
    if starts.iter().any(|m| m.uvs.is_none()) {
        return Err(CongruenceError::NoParameters);
    }
    let faces = &first.faces;
    let started = Instant::now();
    let deadline = o.time_limit_s.map(|s| started + Duration::from_secs_f64(s.max(0.0)));
    let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);
    let free: Vec<bool> = topo.is_boundary_vertex.iter().map(|b| !b).collect();
    let mut system =
        EdgeSystem::new(topo, &free, o.surface_weight, &first.positions).map_err(CongruenceError::Factorisation)?;
    let cos_tilt = o.max_tilt_deg.to_radians().cos();
    let keys =
        |x: &[DVec3]| -> Vec<PanelKey> { faces.par_iter().map(|f| panel_key(f.map(|v| x[v as usize]))).collect() };
    let types_of = |x: &[DVec3]| -> Result<usize, BinError> { Ok(bin(&keys(x), o.tolerance_mm)?.type_count()) };
    let unit = o.tolerance_mm.max(1e-3);
    let plans: Vec<(Clustering, f64)> = o
        .radii
        .iter()
        .map(|r| (Clustering::Cover, r * unit))
        .chain(o.pair_radii.iter().map(|r| (Clustering::Pairs, r * unit)))
        .collect();
    let mut trials = Vec::new();
    let mut best: Best = None;
    let mut done = 0;
    let mut time_limit_reached = false;
    // every start as it is: always a checked candidate, so the result is never worse than the
    // best of them
    let mut unchanged = Vec::with_capacity(starts.len());
    for (start, mesh) in starts.iter().enumerate() {
        let x0 = &mesh.positions;
        let uvs0 = mesh.uvs.as_deref().unwrap_or_default();
        let guard = PanelGuard::new(faces, surface, x0, uvs0, cos_tilt, o.shape_limits).with_kinks(KinkGuard::new(
            o,
            topo,
            faces,
            &first.positions,
        ));
        let (dev0, _) = deviations_and_feet(surface, x0, uvs0);
        let types0 = types_of(x0)?;
        let trial = Trial {
            start,
            clustering: Clustering::None,
            radius_mm: 0.0,
            classes: types0,
            types: types0,
            max_deviation_mm: dev0.iter().copied().fold(0.0, f64::max),
            folded_panels: guard.bad(x0),
        };
        consider(o, trial, x0.clone(), uvs0.to_vec(), &mut trials, &mut best);
        unchanged.push((types0, start, guard));
        done += 1;
    }
    // the most promising start first, so that a time limit cuts the least promising trials
    unchanged.sort_by_key(|(types, start, _)| (*types, *start));
    let best_start_types = unchanged.first().map_or(0, |u| u.0);
    let planned: Vec<(usize, Clustering, f64)> = unchanged
        .iter()
        .filter(|(types0, _, _)| *types0 as f64 <= o.start_types_factor * best_start_types as f64)
        .flat_map(|(types0, start, _)| {
            plans
                .iter()
                .filter(|(c, _)| {
                    *c != Clustering::Pairs || *types0 as f64 >= o.pair_min_type_fraction * faces.len() as f64
                })
                .map(|(c, r)| (*start, *c, *r))
        })
        .collect();
    let total = starts.len() + planned.len();
    on_trial(done, total, best.as_ref().map(|b| b.0));
    for &(start, clustering, radius) in &planned {
        if o.max_types.is_some_and(|m| best.as_ref().is_some_and(|b| b.0 <= m)) {
            break;
        }
        if out_of_time() {
            time_limit_reached = true;
            break;
        }
        let guard = &unchanged.iter().find(|u| u.1 == start).expect("every planned start is a start").2;
        let mesh = starts[start];
        let x0 = &mesh.positions;
        let uvs0 = mesh.uvs.as_deref().unwrap_or_default();
        {
            let start_keys = keys(x0);
            let (class_of, classes) = match clustering {
                Clustering::Pairs => pairs(&start_keys, radius),
                _ => {
                    let b = bin(&start_keys, radius)?;
                    let n = b.type_count();
                    (b.type_of, n)
                }
            };
            let mut x = x0.clone();
            let mut uvs = uvs0.to_vec();
            'rounds: for _ in 0..o.rounds {
                let shapes = class_shapes(&keys(&x), &class_of, classes);
                for _ in 0..o.iterations {
                    if out_of_time() {
                        break 'rounds;
                    }
                    let d = edge_targets(faces, topo, &x, &class_of, &shapes);
                    let (_, feet) = deviations_and_feet(surface, &x, &uvs);
                    let anchor: Vec<DVec3> = feet.iter().map(|f| f.0).collect();
                    let mut next = system.solve(&x, &d, &anchor);
                    // the budget: project nodes back onto it (fresh closest points)
                    project_onto_budget(surface, &free, &mut next, &mut uvs, o.max_deviation_mm * BUDGET_MARGIN);
                    x = next;
                }
            }
            // the local–global rounds heed no kink limit: a state that breaks one is drawn back
            // toward the start (which holds them) until it holds them too, so that the matching
            // solve, which never lets the guard's count rise, keeps them from there
            if guard.kinks.is_some() && guard.bad(&x) > 0 {
                let reached = x.clone();
                let mut held = false;
                for k in 1..=KINK_BACKTRACKS {
                    let t = 0.5f64.powi(k as i32);
                    let mut cand: Vec<DVec3> = x0.iter().zip(&reached).map(|(a, b)| *a + (*b - *a) * t).collect();
                    let mut cand_uvs = uvs.clone();
                    project_onto_budget(surface, &free, &mut cand, &mut cand_uvs, o.max_deviation_mm * BUDGET_MARGIN);
                    if guard.bad(&cand) == 0 {
                        (x, uvs, held) = (cand, cand_uvs, true);
                        break;
                    }
                }
                if !held {
                    (x, uvs) = (x0.clone(), uvs0.to_vec());
                }
            }
            let mut class_of = class_of;
            let mut classes = classes;
            if free.iter().filter(|f| **f).count() <= o.polish_max_nodes && o.polish_iterations > 0 {
                let state_ok = |x: &[DVec3], uvs: &[DVec2]| {
                    let (dev, _) = deviations_and_feet(surface, x, uvs);
                    guard.bad(x) == 0 && dev.iter().all(|d| *d <= o.max_deviation_mm)
                };
                let umbrella = if o.fairness > 0.0 { matching::umbrella(topo, x0) } else { Vec::new() };
                let mut round_best: Option<(usize, Vec<DVec3>, Vec<DVec2>, usize)> = None;
                let mut idle_rounds = 0;
                for round in 0..o.matching_rounds.max(1) {
                    if out_of_time() {
                        break;
                    }
                    let problem = Matching {
                        topo,
                        surface,
                        free: &free,
                        class_of: &class_of,
                        classes,
                        w_s: o.polish_surface_weight,
                        budget: 0.9 * o.max_deviation_mm,
                        guard,
                        deadline,
                        fairness: o.fairness,
                        umbrella: &umbrella,
                    };
                    problem.solve(&mut x, &mut uvs, o.polish_iterations);
                    project_onto_budget(surface, &free, &mut x, &mut uvs, o.max_deviation_mm * BUDGET_MARGIN);
                    if round + 1 == o.matching_rounds {
                        break;
                    }
                    // the best checked state of the rounds is what the trial ends with
                    let types = types_of(&x)?;
                    let previous = round_best.as_ref().map(|b| b.0);
                    if round_best.as_ref().is_none_or(|b| types < b.0) && state_ok(&x, &uvs) {
                        round_best = Some((types, x.clone(), uvs.clone(), classes));
                    }
                    // another round only while they still pay (gains come in spurts: two idle
                    // rounds in a row end it)
                    if previous.is_some_and(|p| (types as f64) > (1.0 - MIN_ROUND_GAIN) * p as f64) {
                        idle_rounds += 1;
                        if idle_rounds == 2 {
                            break;
                        }
                    } else {
                        idle_rounds = 0;
                    }
                    (class_of, classes) = match clustering {
                        // keep the pairs that now coincide; pair the others again among themselves
                        Clustering::Pairs => repair(&keys(&x), &class_of, classes, 0.5 * o.tolerance_mm, radius),
                        // cover the solved panels afresh: classes that came close merge
                        _ => {
                            let b = bin(&keys(&x), radius)?;
                            let n = b.type_count();
                            (b.type_of, n)
                        }
                    };
                }
                let types = types_of(&x)?;
                if let Some(b) = round_best.take().filter(|b| b.0 < types || !state_ok(&x, &uvs)) {
                    (_, x, uvs, classes) = b;
                }
            }
            // whatever state the trial reached (also when the time ran out) is checked in full
            let (dev, _) = deviations_and_feet(surface, &x, &uvs);
            let trial = Trial {
                start,
                clustering,
                radius_mm: radius,
                classes,
                types: types_of(&x)?,
                max_deviation_mm: dev.iter().copied().fold(0.0, f64::max),
                folded_panels: guard.bad(&x),
            };
            consider(o, trial, x, uvs, &mut trials, &mut best);
            done += 1;
            on_trial(done, total, best.as_ref().map(|b| b.0));
            // a trial the limit cut short is still checked and counted above; nothing runs after it
            if out_of_time() {
                time_limit_reached = true;
                break;
            }
        }
    }
    if let Some(m) = incumbent {
        let uvs = m.uvs.clone().unwrap_or_default();
        let (dev, _) = deviations_and_feet(surface, &m.positions, &uvs);
        let max_dev = dev.iter().copied().fold(0.0, f64::max);
        let types = types_of(&m.positions)?;
        let beats = best.as_ref().is_none_or(|b| types < b.0);
        if max_dev <= o.max_deviation_mm && beats {
            best = Some((types, m.positions.clone(), uvs));
        }
    }
    let types_before = trials.first().map_or(0, |t| t.types);
    // the unchanged starts are valid unless one already broke the budget or folded
    let (types_after, x, uvs) = match best {
        Some(b) => b,
        None => (types_before, first.positions.clone(), first.uvs.clone().unwrap_or_default()),
    };
    // the winning trial (none when an incumbent won)
    let chosen = trials
        .iter()
        .find(|t| t.types == types_after && t.folded_panels == 0 && t.max_deviation_mm <= o.max_deviation_mm)
        .copied();
    let (_, feet) = deviations_and_feet(surface, &x, &uvs);
    let mesh = Mesh { positions: x, uvs: Some(feet.iter().map(|f| f.1).collect()), faces: faces.clone() };
    let report = CongruenceReport {
        tolerance_mm: o.tolerance_mm,
        max_deviation_mm: o.max_deviation_mm,
        types_before,
        types_after,
        best_start_types,
        chosen,
        trials,
        free_nodes: free.iter().filter(|f| **f).count(),
        time_limit_s: o.time_limit_s,
        time_limit_reached,
        starts: Vec::new(),
    };
    Ok((mesh, report))
}

/// Records `trial` and keeps its state when it is valid (no bad panel, within the budget) and
/// has fewer types than the best so far.
fn consider(
    o: &CongruenceOptions,
    trial: Trial,
    x: Vec<DVec3>,
    uvs: Vec<DVec2>,
    trials: &mut Vec<Trial>,
    best: &mut Best,
) {
    trials.push(trial);
    let valid = trial.folded_panels == 0 && trial.max_deviation_mm <= o.max_deviation_mm;
    if valid && best.as_ref().is_none_or(|b| trial.types < b.0) {
        *best = Some((trial.types, x, uvs));
    }
}

/// Keeps the classes whose members lie within `keep` of each other (sorted edges, L∞); the panels
/// of the other classes are paired again among themselves within `radius`.
fn repair(keys: &[PanelKey], class_of: &[u32], classes: usize, keep: f64, radius: f64) -> (Vec<u32>, usize) {
    let mut lo = vec![[f64::INFINITY; 3]; classes];
    let mut hi = vec![[f64::NEG_INFINITY; 3]; classes];
    let mut size = vec![0usize; classes];
    for (k, &c) in keys.iter().zip(class_of) {
        let c = c as usize;
        size[c] += 1;
        for i in 0..3 {
            lo[c][i] = lo[c][i].min(k[i]);
            hi[c][i] = hi[c][i].max(k[i]);
        }
    }
    let good: Vec<bool> = (0..classes).map(|c| size[c] >= 2 && (0..3).all(|i| hi[c][i] - lo[c][i] <= keep)).collect();
    let mut out = vec![u32::MAX; keys.len()];
    let mut renumber = vec![u32::MAX; classes];
    let mut next = 0u32;
    let mut loose = Vec::new();
    for (p, &c) in class_of.iter().enumerate() {
        if good[c as usize] {
            if renumber[c as usize] == u32::MAX {
                renumber[c as usize] = next;
                next += 1;
            }
            out[p] = renumber[c as usize];
        } else {
            loose.push(p);
        }
    }
    let loose_keys: Vec<PanelKey> = loose.iter().map(|p| keys[*p]).collect();
    let (loose_class, n) = pairs(&loose_keys, radius);
    for (p, c) in loose.iter().zip(loose_class) {
        out[*p] = next + c;
    }
    (out, next as usize + n)
}

/// Pairs every panel with its nearest unpaired panel in sorted-edge space (L∞) within `radius`
/// (panels in index order; a hash grid of radius-sized cells finds the candidates). Returns the
/// class of every panel and the number of classes.
fn pairs(keys: &[PanelKey], radius: f64) -> (Vec<u32>, usize) {
    use std::collections::HashMap;
    let cell = |k: &PanelKey| k.map(|v| (v / radius).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (p, k) in keys.iter().enumerate() {
        grid.entry(cell(k)).or_default().push(p as u32);
    }
    let mut class = vec![u32::MAX; keys.len()];
    let mut classes = 0u32;
    for p in 0..keys.len() {
        if class[p] != u32::MAX {
            continue;
        }
        let c = cell(&keys[p]);
        let mut found: Option<(f64, u32)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &q in grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).map_or(&[][..], Vec::as_slice) {
                        if q as usize == p || class[q as usize] != u32::MAX {
                            continue;
                        }
                        let d = (0..3).map(|i| (keys[p][i] - keys[q as usize][i]).abs()).fold(0.0, f64::max);
                        if d <= radius && found.is_none_or(|(bd, bq)| d < bd || (d == bd && q < bq)) {
                            found = Some((d, q));
                        }
                    }
                }
            }
        }
        class[p] = classes;
        if let Some((_, q)) = found {
            class[q as usize] = classes;
        }
        classes += 1;
    }
    (class, classes as usize)
}

/// Panels that fold, tilt past the limit, shrink below [`MIN_AREA_FRACTION`] or grow beyond
/// [`MAX_AREA_FACTOR`] of their starting area, or leave the shape limits (a corner under the
/// limit or under the panel's own at the start, an edge past the limit or its own), and a total
/// area changed by more than the pipeline's check allows ([`AREA_SHARE`] of
/// [`soundness::AREA_TOLERANCE`](crate::geometry::soundness::AREA_TOLERANCE)): what no trial may
/// produce. The tilt is measured
/// from the surface normal under the panel, or, for a panel that already tilts past the limit
/// at the start (a coarse panel over a faceted design mesh can), from its own starting normal:
/// the guard judges what a trial changes, so a start as it is never fails it for its tilt.
pub(super) struct PanelGuard<'a> {
    faces: &'a [[u32; 3]],
    normals: Vec<DVec3>,
    area: Vec<f64>,
    cos_tilt: f64,
    /// Per panel: the largest cosine a corner may have, and the longest edge (squared) it may have.
    max_corner_cos: Vec<f64>,
    max_edge_sq: Vec<f64>,
    /// Twice the panels' total area at the start.
    total: f64,
    kinks: Option<KinkGuard>,
}

/// A boundary edge of a symmetric layout's part that the whole joins to an image of a panel of
/// the part: the kink across it is between `face` and the image (under the linear map `turn`) of
/// `across`'s normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Glued {
    pub face: u32,
    pub across: u32,
    pub turn: DMat3,
}

/// What a panel's edge kinks against: the panel across the edge, or (on a symmetric layout's
/// mirror line or wedge side) the image of a panel of the part, its normal under the map.
#[derive(Debug, Clone, Copy)]
enum Across {
    Panel(u32),
    Image(u32, DMat3),
}

/// The kink limits of [`CongruenceOptions`]: per guarded edge its panel, what it kinks against,
/// and the range its kink may take, degrees.
pub(super) struct KinkGuard {
    edges: Vec<(u32, Across)>,
    range: Vec<(f64, f64)>,
}

/// Unit normal of `faces[f]` at `x` (zero when degenerate).
fn face_normal(faces: &[[u32; 3]], x: &[DVec3], f: u32) -> DVec3 {
    let [a, b, c] = faces[f as usize].map(|v| x[v as usize]);
    (b - a).cross(c - a).normalize_or_zero()
}

impl KinkGuard {
    /// The limits of `o` over `topo`'s interior edges (and the part's glued boundary edges),
    /// from the kinks of `reference`; `None` without limits.
    fn new(o: &CongruenceOptions, topo: &Topology, faces: &[[u32; 3]], reference: &[DVec3]) -> Option<Self> {
        if o.max_kink_change_deg.is_none() && o.max_kink_deg.is_none() {
            return None;
        }
        let mut edges: Vec<(u32, Across)> = topo
            .edge_faces
            .iter()
            .filter(|[_, g]| *g != crate::geometry::mesh::NO_FACE)
            .map(|[f, g]| (*f, Across::Panel(*g)))
            .collect();
        edges.extend(o.glued.iter().map(|g| (g.face, Across::Image(g.across, g.turn))));
        let mut guard = Self { edges, range: Vec::new() };
        let kinks = guard.kinks(faces, reference);
        guard.range = kinks
            .iter()
            .map(|k| {
                let (mut lo, mut hi) = (0.0, 180.0);
                if let Some(d) = o.max_kink_change_deg {
                    (lo, hi) = (k - d, k + d);
                }
                if let Some(m) = o.max_kink_deg {
                    hi = f64::min(hi, m.max(*k));
                }
                // a hair of slack, so that an edge a trial did not move is never refused
                (lo - 1e-9, hi + 1e-9)
            })
            .collect();
        Some(guard)
    }

    /// The kink of every guarded edge at `x`, degrees.
    fn kinks(&self, faces: &[[u32; 3]], x: &[DVec3]) -> Vec<f64> {
        self.edges.par_iter().map(|&(f, across)| self.kink(faces, x, f, across)).collect()
    }

    fn kink(&self, faces: &[[u32; 3]], x: &[DVec3], f: u32, across: Across) -> f64 {
        let n = face_normal(faces, x, f);
        let m = match across {
            Across::Panel(g) => face_normal(faces, x, g),
            // the image of a panel has the mapped normal (a reflection reverses the orientation,
            // and a mirror image's corners are listed reversed)
            Across::Image(g, turn) => turn * face_normal(faces, x, g),
        };
        n.dot(m).clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// How many guarded edges of `x` are outside their range.
    fn bad(&self, faces: &[[u32; 3]], x: &[DVec3]) -> usize {
        (0..self.edges.len())
            .into_par_iter()
            .filter(|&i| {
                let (f, across) = self.edges[i];
                let k = self.kink(faces, x, f, across);
                let (lo, hi) = self.range[i];
                !(lo..=hi).contains(&k)
            })
            .count()
    }
}

/// The largest corner cosine (at the smallest corner) and the longest squared edge of a triangle.
fn corner_cos_and_edge([a, b, c]: [DVec3; 3]) -> (f64, f64) {
    let (ab, bc, ca) = (b - a, c - b, a - c);
    let (lab, lbc, lca) = (ab.length_squared(), bc.length_squared(), ca.length_squared());
    let cos = |u: DVec3, v: DVec3, lu: f64, lv: f64| u.dot(v) / (lu * lv).sqrt();
    let worst = cos(ab, -ca, lab, lca).max(cos(bc, -ab, lbc, lab)).max(cos(ca, -bc, lca, lbc));
    (if worst.is_nan() { 1.0 } else { worst }, lab.max(lbc).max(lca))
}

/// A panel may not shrink below this fraction of its area at the start.
const MIN_AREA_FRACTION: f64 = 0.5;

/// The share of the pipeline's total-area tolerance a trial may use (the rest covers the
/// rounding of another order of summation; found by the `pipeline` fuzz target: tiny designs
/// whose solve, every panel sound, changed the total area by 0.53-0.56%, which the pipeline's
/// check then refused, exit 1).
const AREA_SHARE: f64 = 0.98;

/// Twice the total area of `faces` at `x` (summed in fixed chunks: the same whatever the thread
/// count).
fn doubled_area(faces: &[[u32; 3]], x: &[DVec3]) -> f64 {
    faces
        .par_chunks(4096)
        .map(|c| {
            c.iter()
                .map(|f| {
                    let [a, b, c] = f.map(|v| x[v as usize]);
                    (b - a).cross(c - a).length()
                })
                .sum::<f64>()
        })
        .collect::<Vec<_>>()
        .iter()
        .sum()
}

/// Nor grow beyond this multiple of it.
const MAX_AREA_FACTOR: f64 = 2.0;

impl<'a> PanelGuard<'a> {
    fn new(
        faces: &'a [[u32; 3]],
        surface: &dyn ReferenceSurface,
        x: &[DVec3],
        uvs: &[DVec2],
        cos_tilt: f64,
        limits: ShapeLimits,
    ) -> Self {
        let limit_cos = limits.min_angle_deg.to_radians().cos();
        let limit_edge_sq = limits.max_edge_mm * limits.max_edge_mm;
        let (max_corner_cos, max_edge_sq) = faces
            .par_iter()
            .map(|f| {
                let (c, e) = corner_cos_and_edge(f.map(|v| x[v as usize]));
                // a hair of slack, so that a panel a trial did not move is never refused
                (limit_cos.max(c) + 1e-12, limit_edge_sq.max(e) * (1.0 + 1e-12))
            })
            .unzip();
        let (normals, area) = faces
            .par_iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| x[v as usize]);
                let av = (b - a).cross(c - a);
                let len = av.length();
                let under = surface.normal(f.iter().map(|v| uvs[*v as usize]).sum::<DVec2>() / 3.0);
                let normal = if len > 0.0 && av.dot(under) < cos_tilt * len { av / len } else { under };
                (normal, len)
            })
            .unzip();
        let total = doubled_area(faces, x);
        Self { faces, normals, area, cos_tilt, max_corner_cos, max_edge_sq, total, kinks: None }
    }

    /// The guard with the kink limits too.
    fn with_kinks(self, kinks: Option<KinkGuard>) -> Self {
        Self { kinks, ..self }
    }

    /// How many panels of `x` break the guard, and edges its kink limits (and one more when the
    /// total area is off).
    pub fn bad(&self, x: &[DVec3]) -> usize {
        let area_off = (doubled_area(self.faces, x) / self.total - 1.0).abs() > AREA_SHARE * AREA_TOLERANCE;
        self.kinks.as_ref().map_or(0, |k| k.bad(self.faces, x)) + self.bad_panels(x) + usize::from(area_off)
    }

    fn bad_panels(&self, x: &[DVec3]) -> usize {
        (0..self.faces.len())
            .into_par_iter()
            .filter(|&i| {
                let t = self.faces[i].map(|v| x[v as usize]);
                let [a, b, c] = t;
                let area = (b - a).cross(c - a);
                let len = area.length();
                let a0 = self.area[i];
                let (corner_cos, edge_sq) = corner_cos_and_edge(t);
                len == 0.0
                    || len < MIN_AREA_FRACTION * a0
                    || len > MAX_AREA_FACTOR * a0
                    || area.dot(self.normals[i]) < self.cos_tilt * len
                    || corner_cos > self.max_corner_cos[i]
                    || edge_sq > self.max_edge_sq[i]
            })
            .count()
    }
}

/// The best state so far: types, positions, parameters.
type Best = Option<(usize, Vec<DVec3>, Vec<DVec2>)>;

/// Halvings of the way back to the start a state that breaks a kink limit gets.
const KINK_BACKTRACKS: usize = 10;

/// A matching round must remove this fraction of the types for another to follow.
pub const MIN_ROUND_GAIN: f64 = 0.01;

/// Nodes are held this fraction inside the budget, so that the final closest points (which may
/// differ slightly from the ones the projection used) still meet it.
const BUDGET_MARGIN: f64 = 0.98;

/// Mean sorted edges of every class.
fn class_shapes(keys: &[PanelKey], class_of: &[u32], classes: usize) -> Vec<PanelKey> {
    let mut sum = vec![[0.0; 3]; classes];
    let mut count = vec![0usize; classes];
    for (k, &c) in keys.iter().zip(class_of) {
        for i in 0..3 {
            sum[c as usize][i] += k[i];
        }
        count[c as usize] += 1;
    }
    sum.iter().zip(&count).map(|(s, &n)| s.map(|v| v / n.max(1) as f64)).collect()
}

/// The target vector of every edge (`x_a − x_b` for edge `[a, b]`): the mean over its panels of
/// the class triangle fitted onto the panel.
fn edge_targets(faces: &[[u32; 3]], topo: &Topology, x: &[DVec3], class_of: &[u32], shapes: &[PanelKey]) -> Vec<DVec3> {
    // per panel: target vectors of its three edges (corner k → corner k+1)
    let per_face: Vec<[DVec3; 3]> = faces
        .par_iter()
        .zip(class_of)
        .map(|(f, &c)| fitted_edges(f.map(|v| x[v as usize]), shapes[c as usize]))
        .collect();
    // panels alone in their class have no shape to reach: they follow their neighbours
    let mut size = vec![0u32; shapes.len()];
    class_of.iter().for_each(|c| size[*c as usize] += 1);
    let mut d = vec![DVec3::ZERO; topo.edges.len()];
    let mut n = vec![0u8; topo.edges.len()];
    for (f, face) in faces.iter().enumerate() {
        if size[class_of[f] as usize] < 2 {
            continue;
        }
        for k in 0..3 {
            let e = topo.face_edges[f][k] as usize;
            let (from, to) = (face[k], face[(k + 1) % 3]);
            // v is the panel's target for (to − from); the edge [a, b] wants one for x_a − x_b
            let v = per_face[f][k];
            d[e] += if topo.edges[e] == [from, to] { -v } else { v };
            n[e] += 1;
        }
    }
    // an edge of singletons only keeps its current vector
    d.iter()
        .zip(&n)
        .zip(&topo.edges)
        .map(|((v, c), [a, b])| if *c == 0 { x[*a as usize] - x[*b as usize] } else { *v / f64::from(*c) })
        .collect()
}

/// The triangle with sorted edge lengths `shape`, its edges matched to `t`'s by rank, rotated onto
/// `t` in `t`'s plane; returns its edge vectors corner k → k+1.
fn fitted_edges(t: [DVec3; 3], shape: PanelKey) -> [DVec3; 3] {
    let e = [t[1] - t[0], t[2] - t[1], t[0] - t[2]];
    let len = e.map(|v| v.length());
    // rank of each edge among the three (stable on ties)
    let mut order = [0usize, 1, 2];
    order.sort_by(|a, b| len[*a].total_cmp(&len[*b]).then(a.cmp(b)));
    let mut target_len = [0.0; 3];
    for (rank, &edge) in order.iter().enumerate() {
        target_len[edge] = shape[rank];
    }
    let normal = e[0].cross(-e[2]);
    if normal.length() == 0.0 || len[0] == 0.0 {
        return e;
    }
    // the current panel in its plane: corner 0 at the origin, edge 0 along +x
    let ex = e[0] / len[0];
    let ey = normal.normalize().cross(ex);
    let local = |p: DVec3| DVec2::new((p - t[0]).dot(ex), (p - t[0]).dot(ey));
    let cur = [DVec2::ZERO, local(t[1]), local(t[2])];
    // the target triangle: corner 0 at the origin, edge 0 (length L0) along +x, corner 2 above
    let (l0, l1, l2) = (target_len[0], target_len[1], target_len[2]);
    let px = (l0 * l0 + l2 * l2 - l1 * l1) / (2.0 * l0);
    let py = (l2 * l2 - px * px).max(0.0).sqrt();
    let tgt = [DVec2::ZERO, DVec2::new(l0, 0.0), DVec2::new(px, py)];
    // best rotation of the centred target onto the centred panel
    let (cc, ct) = ((cur[0] + cur[1] + cur[2]) / 3.0, (tgt[0] + tgt[1] + tgt[2]) / 3.0);
    let (mut dot, mut cross) = (0.0, 0.0);
    for k in 0..3 {
        let (a, b) = (tgt[k] - ct, cur[k] - cc);
        dot += a.dot(b);
        cross += a.perp_dot(b);
    }
    let angle = cross.atan2(dot);
    let rot = DVec2::from_angle(angle);
    let to3 = |v: DVec2| ex * v.x + ey * v.y;
    let r = tgt.map(|p| to3(rot.rotate(p)));
    [r[1] - r[0], r[2] - r[1], r[0] - r[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fitted_triangle_has_the_class_lengths_and_the_panel_orientation() {
        let t = [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1000.0, 50.0, 10.0), DVec3::new(300.0, 900.0, -20.0)];
        let shape = [950.0, 1010.0, 1030.0];
        let e = fitted_edges(t, shape);
        let mut got: Vec<f64> = e.iter().map(|v| v.length()).collect();
        got.sort_by(f64::total_cmp);
        for (g, s) in got.iter().zip(shape) {
            assert!((g - s).abs() < 1e-9, "{got:?}");
        }
        // closes, lies in the panel's plane, same orientation
        assert!((e[0] + e[1] + e[2]).length() < 1e-9);
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        assert!(e.iter().all(|v| v.dot(n).abs() < 1e-9));
        assert!(e[0].cross(-e[2]).dot(n) > 0.0);
        // a panel already of the class shape is its own fit
        let own = fitted_edges(t, panel_key(t));
        for k in 0..3 {
            assert!((own[k] - [t[1] - t[0], t[2] - t[1], t[0] - t[2]][k]).length() < 1e-9);
        }
    }
}
