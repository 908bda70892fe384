//! One run of the method: tessellate → relax → release → bin → mother panels → mapping, with
//! every metric measured on the way. The only module that knows every stage.

use std::time::Instant;

use rayon::prelude::*;

use thiserror::Error;

use super::input::Design;
use super::layout::{check, shape_limits, tessellate, MeshFold, Tessellation};
use super::options::Method;
use super::options::PanelizeOptions;
use super::progress::{Progress, Stage};
use super::report::{
    EdgeLengthReport, HandCounts, HeatMapReport, KinkEdge, KinkReport, MappingReport, MeshReport, RelaxSection, Report,
    SymmetryError, TessellationReport, Timings,
};
use super::seam::LayoutSeam;
use crate::analysis::frame::{frame_from_mesh, solve_frame, FrameError, FrameOptions, StructureReport};
use crate::analysis::{deviations, kink_angles_deg, EdgeStats, HeatScale, Summary};
use crate::geometry::soundness::{self, Defect, ShapeLimits};
use crate::geometry::{Mesh, ReferenceSurface, Topology};
use crate::io::import::ImportError;
use crate::optimise::budget::project_onto_budget;
use crate::optimise::congruence::Glued;
use crate::optimise::{
    congruence, relax_pinned, release_pinned, CongruenceError, CongruenceReport, RelaxError, ReleaseBudget,
    ReleaseError, ReleaseOptions, ReleaseReport,
};
use crate::panels::{bin_triangles, BinError, Handedness, PanelLayout};
use crate::tessellation::{DelaunayError, GridError, HalfSurface};

/// Why a run failed.
#[derive(Debug, Error)]
pub enum PipelineError {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error("tessellation: {0}")]
    Grid(#[from] GridError),
    #[error("tessellation: {0}")]
    Delaunay(#[from] DelaunayError),
    #[error("{0}")]
    Options(String),
    #[error("relaxation: {0}")]
    Relax(#[from] RelaxError),
    #[error("release: {0}")]
    Release(#[from] ReleaseError),
    #[error("congruence: {0}")]
    Congruence(#[from] CongruenceError),
    #[error("binning: {0}")]
    Bin(#[from] BinError),
    #[error("structure: {0}")]
    Frame(#[from] FrameError),
    #[error("the tessellated mesh is invalid: {0}")]
    InvalidMesh(String),
    /// A stage left the layout with a hole, a turned panel or a panel out of the shape limits:
    /// tessera's fault, not the input's (nothing is written).
    #[error("{stage} left the layout broken: {defects}")]
    Unsound { stage: String, defects: String },
    /// A layout whose panels cannot meet the shape limits the options ask for.
    #[error(
        "{stage} cannot meet the panel shape limits (--min-angle, --max-edge-factor) at this --edge-length: {defects}"
    )]
    ShapeLimits { stage: String, defects: String },
    #[error(transparent)]
    Write(#[from] crate::io::export::WriteError),
}

impl PipelineError {
    /// Whether the failure is the input's or the options' fault (exit code 2) rather than an
    /// internal one (exit code 1).
    pub fn is_user_error(&self) -> bool {
        match self {
            Self::Import(_) | Self::Grid(_) | Self::Bin(_) | Self::Options(_) | Self::ShapeLimits { .. } => true,
            Self::Delaunay(e) => !matches!(e, DelaunayError::Spade(_)),
            Self::Frame(e) => !matches!(e, FrameError::Solver(_)),
            Self::Relax(e) => !matches!(e, RelaxError::NoEdges),
            Self::Release(e) => !matches!(e, ReleaseError::Factorisation(_)),
            Self::Congruence(e) => !matches!(e, CongruenceError::Factorisation(_)),
            Self::InvalidMesh(_) | Self::Unsound { .. } | Self::Write(_) => false,
        }
    }
}

/// The meshes and measurements of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub initial: Mesh,
    pub relaxed: Mesh,
    pub layout: PanelLayout,
    pub report: Report,
    /// Distance of every node of the released mesh to the design surface, mm.
    pub node_deviation_mm: Vec<f64>,
    /// Largest kink angle on each panel's interior edges after the release, degrees.
    pub panel_kink_deg: Vec<f64>,
    /// Largest node deviation of each panel, mm.
    pub panel_deviation_mm: Vec<f64>,
    /// Largest absolute member stress on each panel's edges, MPa (with `--structure`).
    pub panel_stress_mpa: Option<Vec<f64>>,
}

/// What a run was given, for the report.
#[derive(Debug, Clone)]
pub struct InputInfo {
    pub path: String,
    pub format: String,
    pub surface: String,
    pub units: String,
}

/// The meshes on the surface before the release, shared by a run and a sweep.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub initial: Mesh,
    /// The relaxed mesh, or the initial one where the relaxation was not used
    /// (`relax.used` false).
    pub relaxed: Mesh,
    pub topology: Topology,
    pub tessellation: TessellationReport,
    /// The symmetry of a symmetric, quarter or wedge layout, with each vertex's twins.
    pub fold: Option<MeshFold>,
    /// Whether the meshes (and the topology) are such a layout's part (the half, quarter or
    /// wedge), which the stages move with its nodes on the mirror lines (the wedge's sides)
    /// held, and which is unfolded into the whole once they have moved (so the result is
    /// exactly symmetric).
    pub halved: bool,
    pub relax: RelaxSection,
    /// The panel shape limits every stage is held to.
    pub limits: ShapeLimits,
    pub timings: Timings,
    /// The nodes on the seam of a design cut open (`--cut auto`): held fixed by every stage, and
    /// welded to their twins once the panels have moved.
    pub seam: Option<LayoutSeam>,
}

impl Prepared {
    /// The meshes a solve may start from, with their names: the relaxed mesh (when the
    /// relaxation was used) and the layout as it was tessellated.
    pub fn starts(&self) -> (Vec<&Mesh>, Vec<String>) {
        if self.relax.used {
            (vec![&self.relaxed, &self.initial], vec!["relaxed".into(), "layout".into()])
        } else {
            (vec![&self.initial], vec!["layout".into()])
        }
    }

    /// The nodes a stage must hold where they are (the seam's, or the half's on the mirror
    /// line; empty otherwise).
    pub fn pinned(&self) -> &[bool] {
        if let Some(seam) = &self.seam {
            return &seam.on_seam;
        }
        match &self.fold {
            Some(f) if self.halved => f.on_line(),
            _ => &[],
        }
    }

    /// The part's boundary edges the whole joins to images of its panels (mirror lines, the
    /// wedge's first side), while the meshes are a symmetric layout's part.
    pub fn glued(&self) -> Vec<Glued> {
        self.fold.as_ref().filter(|_| self.halved).map_or(Vec::new(), |f| f.glued(&self.initial, &self.topology))
    }

    /// The design as the symmetric layout's half sees it (each node as far from it as the
    /// farther of the node and its twin), while the meshes are the half; `None` otherwise.
    pub fn half_surface<'a>(&self, surface: &'a dyn ReferenceSurface) -> Option<HalfSurface<'a>> {
        self.fold.as_ref().filter(|_| self.halved).map(|f| f.seen(surface))
    }

    /// `mesh` (one of this layout's meshes, moved or not) welded across the seam, or unfolded
    /// from the symmetric layout's half; as it is otherwise.
    ///
    /// # Errors
    /// [`PipelineError::Unsound`] when twins across the seam moved apart.
    pub fn weld(&self, mesh: Mesh) -> Result<Mesh, PipelineError> {
        match (&self.seam, &self.fold) {
            (Some(seam), _) => seam.weld(&mesh),
            (None, Some(f)) if self.halved => Ok(f.unfold(&mesh)),
            _ => Ok(mesh),
        }
    }

    /// The prepared meshes welded ([`Self::welded`]) as a copy, when that changes anything (a sweep keeps the
    /// prepared meshes to move them again and measures against this).
    ///
    /// # Errors
    /// As [`Self::weld`].
    pub fn whole_copy(&self) -> Result<Option<Self>, PipelineError> {
        if self.seam.is_none() && !self.halved {
            return Ok(None);
        }
        self.clone().welded().map(Some)
    }

    /// The meshes welded across the seam or unfolded from the half, with their topology (the
    /// prepared meshes as they are otherwise): what the measurements and the outputs are made
    /// from.
    ///
    /// # Errors
    /// As [`Self::weld`].
    pub fn welded(self) -> Result<Self, PipelineError> {
        if self.seam.is_none() && !self.halved {
            return Ok(self);
        }
        let initial = self.weld(self.initial.clone())?;
        let relaxed = self.weld(self.relaxed.clone())?;
        let topology = initial.topology();
        let fold = if self.halved { self.fold } else { None };
        Ok(Self { initial, relaxed, topology, seam: None, fold, halved: false, ..self })
    }
}

/// Layouts built to repeat, which the relaxation would even out (and so lose their repetition):
/// they are not relaxed unless asked.
const REPEATING_LAYOUTS: [&str; 7] = ["lattice", "chebyshev", "sides", "symmetric", "quarter", "wedge", "kaleidoscope"];

/// Tessellates and relaxes.
///
/// # Errors
/// [`PipelineError`] from the tessellation or the relaxation.
pub fn prepare(
    design: &Design,
    options: &PanelizeOptions,
    progress: &mut dyn Progress,
) -> Result<Prepared, PipelineError> {
    let surface = design.surface();
    let mut timings = Timings::default();
    let t = Instant::now();
    progress.start(Stage::Tessellate, 0);
    let laid_out = tessellate(design, options)?;
    let limits = shape_limits(options, &laid_out);
    let Tessellation { mesh: initial, report: tessellation, fold } = laid_out;
    let defects = initial.validate();
    if !defects.is_empty() {
        let list: Vec<String> = defects.iter().take(5).map(ToString::to_string).collect();
        return Err(PipelineError::InvalidMesh(list.join("; ")));
    }
    // a symmetric layout is moved as its half, and unfolded into the whole afterwards
    let initial = match &fold {
        Some(f) => f.part(&initial),
        None => initial,
    };
    let halved = fold.is_some();
    let topology = initial.topology();
    let seam = design.cut().map(|cut| LayoutSeam::find(&initial, &topology, cut)).transpose()?;
    // the relaxation holds the seam's nodes, the half's on the mirror line, and the nodes laid
    // on the design's creases
    let on_line = |v: usize| fold.as_ref().is_some_and(|f| f.on_line()[v]);
    let pinned: Vec<bool> = match &initial.uvs {
        Some(uvs) if seam.is_some() || halved || !surface.creases().is_empty() => uvs
            .iter()
            .enumerate()
            .map(|(v, uv)| seam.as_ref().is_some_and(|s| s.on_seam[v]) || on_line(v) || surface.on_crease(*uv))
            .collect(),
        _ => Vec::new(),
    };
    progress.finish();
    timings.tessellate = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let repeating = REPEATING_LAYOUTS.contains(&tessellation.method.as_str());
    let (relaxed, relax_section) = if repeating && options.relax_repeating_layouts != Some(true) {
        let note = format!(
            "the {} layout is built to repeat and the relaxation would even that out (relax_repeating_layouts, or \
             --relax-iterations on the command line, relaxes it)",
            tessellation.method
        );
        (initial.clone(), RelaxSection { run: None, used: false, note: Some(note) })
    } else {
        progress.start(Stage::Relax, options.relax.max_iterations);
        let mut relaxed = initial.clone();
        let report = relax_pinned(&mut relaxed, &topology, surface, &options.relax, &pinned, &mut |done, _| {
            progress.advance(done)
        })?;
        progress.finish();
        // a relaxation that would open, turn or squash panels is not used
        let defects = check(design, &relaxed, limits, Some(&initial));
        if defects.is_empty() {
            (relaxed, RelaxSection { run: Some(report), used: true, note: None })
        } else {
            let note = format!("the relaxed mesh was not used: {}", soundness::describe(&defects));
            (initial.clone(), RelaxSection { run: Some(report), used: false, note: Some(note) })
        }
    };
    timings.relax = t.elapsed().as_secs_f64();
    Ok(Prepared { initial, relaxed, topology, tessellation, fold, halved, relax: relax_section, limits, timings, seam })
}

/// Whether the mesh a moving stage (`stage`) returns is sound against the mesh it started from
/// (`hold_area`: the stage kept its nodes within a deviation budget, so the area holds too).
///
/// # Errors
/// [`PipelineError::Unsound`] naming the stage and the panels.
pub fn check_stage(
    stage: &str,
    moved: &Mesh,
    start: &Mesh,
    surface: &dyn ReferenceSurface,
    limits: ShapeLimits,
    hold_area: bool,
) -> Result<(), PipelineError> {
    let defects = soundness::check_moved(moved, surface, limits, start, hold_area);
    if defects.is_empty() {
        Ok(())
    } else {
        Err(PipelineError::Unsound { stage: stage.into(), defects: soundness::describe(&defects) })
    }
}

impl PipelineError {
    /// The error for a stage's `defects`: the limits' (a user error) when every defect is a
    /// panel's shape, a broken layout (tessera's) otherwise.
    pub fn of_defects(stage: String, defects: &[Defect]) -> Self {
        let text = soundness::describe(defects);
        if defects.iter().all(Defect::is_shape) {
            Self::ShapeLimits { stage, defects: text }
        } else {
            Self::Unsound { stage, defects: text }
        }
    }
}

/// The released mesh and what the release (or the congruence solve) did.
pub struct Released {
    pub mesh: Mesh,
    pub report: Option<ReleaseReport>,
    pub congruence: Option<CongruenceReport>,
    /// A bounded release's nodes before they were projected within the budget.
    pub unbounded: Option<Mesh>,
    pub seconds: f64,
}

/// Releases the relaxed mesh toward `options.variations` ideal lengths; with a deviation budget,
/// then projects every node beyond it back onto it (the report's `budget` says what that moved;
/// its `types_before_projection` is filled in by the caller, who knows the tolerance).
///
/// # Errors
/// [`PipelineError::Release`].
pub fn release_stage(
    prepared: &Prepared,
    surface: &dyn ReferenceSurface,
    options: &ReleaseOptions,
    progress: &mut dyn Progress,
) -> Result<Released, PipelineError> {
    let t = Instant::now();
    let half = prepared.half_surface(surface);
    let surface: &dyn ReferenceSurface = half.as_ref().map_or(surface, |h| h);
    progress.start(Stage::Release, options.max_iterations);
    let mut mesh = prepared.relaxed.clone();
    let mut report =
        release_pinned(&mut mesh, &prepared.topology, surface, options, prepared.pinned(), &mut |done, _| {
            progress.advance(done)
        })?;
    let mut unbounded = None;
    if let Some(budget) = options.max_deviation_mm {
        let before = mesh.clone();
        let (deviation, _) = deviations(&mesh, surface);
        let all: Vec<bool> =
            (0..mesh.vertex_count()).map(|v| !prepared.pinned().get(v).copied().unwrap_or(false)).collect();
        let mut uvs = mesh.uvs.clone().unwrap_or_default();
        let projected =
            project_onto_budget(surface, &all, &mut mesh.positions, &mut uvs, budget * RELEASE_BUDGET_MARGIN);
        mesh.uvs = Some(uvs);
        let flipped =
            (0..mesh.faces.len()).filter(|&f| mesh.face_area_vector(f).dot(before.face_area_vector(f)) <= 0.0).count();
        report.budget = Some(ReleaseBudget {
            max_deviation_mm: budget,
            deviation_max_before_mm: deviation.iter().copied().fold(0.0, f64::max),
            projected_nodes: projected,
            types_before_projection: 0,
            flipped_panels: flipped,
        });
        unbounded = Some(before);
    }
    progress.finish();
    report.restored_nodes = restore_facing_away(&mut mesh, &prepared.relaxed, surface);
    // the paper's release holds no panel to the shape limits (only against folding): a result
    // outside them, and only that, is the method's limit and the user's to change, not a broken
    // layout (found by the `pipeline` target on a closed torus opened with `--cut auto`)
    let defects =
        soundness::check_moved(&mesh, surface, prepared.limits, &prepared.relaxed, options.max_deviation_mm.is_some());
    if !defects.is_empty() {
        let stage =
            "the release (the paper's method, which holds panels to no shape limit; the congruence method, the \
                     default, does)";
        return Err(PipelineError::of_defects(stage.into(), &defects));
    }
    Ok(Released { mesh, report: Some(report), congruence: None, unbounded, seconds: t.elapsed().as_secs_f64() })
}

/// Rounds of putting back the corners of panels that face away before the whole start is.
const RESTORE_ROUNDS: usize = 8;

/// Puts the corners of every panel of `mesh` that faces away from `surface` back where they are
/// in `start` (a sound layout of the same connectivity), round by round until none does (a node
/// put back can turn a neighbour over); after [`RESTORE_ROUNDS`], the whole of `start`. Returns
/// how many nodes differ from `mesh` as it came.
///
/// # Complexity
/// O(F) normal evaluations per round, for F panels.
fn restore_facing_away(mesh: &mut Mesh, start: &Mesh, surface: &dyn ReferenceSurface) -> usize {
    let mut restored = vec![false; mesh.vertex_count()];
    for round in 0..=RESTORE_ROUNDS {
        let away = soundness::panels_facing_away(mesh, surface);
        if away.is_empty() {
            break;
        }
        let corners: Vec<usize> = if round < RESTORE_ROUNDS {
            away.iter().flat_map(|&f| mesh.faces[f].map(|v| v as usize)).collect()
        } else {
            (0..mesh.vertex_count()).collect()
        };
        for v in corners {
            restored[v] |= mesh.positions[v] != start.positions[v];
            mesh.positions[v] = start.positions[v];
            if let (Some(uvs), Some(from)) = (mesh.uvs.as_mut(), start.uvs.as_ref()) {
                uvs[v] = from[v];
            }
        }
    }
    restored.iter().filter(|&&r| r).count()
}

/// A bounded release projects its nodes to this fraction of the budget, so that the closest
/// points measured afterwards (to rounding) still meet it.
const RELEASE_BUDGET_MARGIN: f64 = 0.999;

/// Moves the relaxed mesh toward few panel shapes within the tolerance and the deviation budget.
///
/// # Errors
/// [`PipelineError::Congruence`].
pub fn congruence_stage(
    prepared: &Prepared,
    surface: &dyn ReferenceSurface,
    options: &crate::optimise::CongruenceOptions,
    progress: &mut dyn Progress,
) -> Result<Released, PipelineError> {
    let t = Instant::now();
    let half = prepared.half_surface(surface);
    let surface: &dyn ReferenceSurface = half.as_ref().map_or(surface, |h| h);
    progress.start(Stage::Congruence, 2 * (options.radii.len() + options.pair_radii.len() + 1));
    let (starts, names) = prepared.starts();
    let options = &crate::optimise::CongruenceOptions {
        shape_limits: prepared.limits,
        glued: prepared.glued(),
        ..options.clone()
    };
    let (mesh, mut report) = congruence(&starts, &prepared.topology, surface, options, &mut |done, _, best| {
        progress.advance(done);
        if let Some(types) = best {
            progress.message(&format!("trials {done}, best {types} types"));
        }
    })?;
    progress.finish();
    let start = report.chosen.map_or(0, |c| c.start);
    let mut mesh = mesh;
    if let Err(e) = check_stage("the congruence method", &mesh, starts[start], surface, prepared.limits, true) {
        // the check sees more of a panel than the solve's guard (the normals over the whole
        // panel, not at its centre: found by the `pipeline` fuzz target, a folded bilinear net
        // whose solved panels faced away where the surface turns by 130° within them): the
        // result falls back to the best start as it was, which the layout's check passed
        let unchanged = report
            .trials
            .iter()
            .filter(|t| t.clustering == crate::optimise::congruence::Clustering::None && t.folded_panels == 0)
            .min_by_key(|t| (t.types, t.start))
            .copied();
        let Some(trial) = unchanged else { return Err(e) };
        mesh = starts[trial.start].clone();
        report.chosen = Some(trial);
        report.types_after = trial.types;
    }
    report.starts = names;
    Ok(Released { mesh, report: None, congruence: Some(report), unbounded: None, seconds: t.elapsed().as_secs_f64() })
}

/// Number of panel types of `mesh` at `tolerance_mm`.
///
/// # Errors
/// [`BinError`].
pub fn type_count(mesh: &Mesh, tolerance_mm: f64, handedness: Handedness) -> Result<usize, BinError> {
    let triangles: Vec<_> = (0..mesh.faces.len()).map(|f| mesh.triangle(f)).collect();
    Ok(bin_triangles(&triangles, tolerance_mm, handedness)?.0.type_count())
}

/// Deviation from the surface, displacement from the relaxed mesh, kink change per edge.
pub struct Costs {
    pub deviation: Vec<f64>,
    pub displacement: Vec<f64>,
    pub kink_before: Vec<f64>,
    pub kink_after: Vec<f64>,
    pub kink_change: Vec<f64>,
}

/// Measures what the release cost.
pub fn costs(prepared: &Prepared, released: &Mesh, surface: &dyn ReferenceSurface) -> Costs {
    let (deviation, _) = deviations(released, surface);
    let displacement =
        released.positions.iter().zip(&prepared.relaxed.positions).map(|(a, b)| a.distance(*b)).collect();
    let kink_before = kink_angles_deg(&prepared.relaxed, &prepared.topology);
    let kink_after = kink_angles_deg(released, &prepared.topology);
    let kink_change = kink_before.iter().zip(&kink_after).map(|(b, a)| (a - b).abs()).collect();
    Costs { deviation, displacement, kink_before, kink_after, kink_change }
}

/// A congruence-method limit as the run held it (none with the release).
fn congruence_limit(options: &PanelizeOptions, limit: Option<f64>) -> Option<f64> {
    limit.filter(|_| options.method == Method::Congruence)
}

/// The interior edge of `mesh` with the largest of `per_edge` (one value per interior edge, in
/// order), the first on a tie.
fn worst_edge(mesh: &Mesh, topo: &Topology, per_edge: &[f64]) -> Option<KinkEdge> {
    let (k, deg) = per_edge.iter().enumerate().fold(None, |best: Option<(usize, f64)>, (k, d)| match best {
        Some((_, b)) if b >= *d => best,
        _ => Some((k, *d)),
    })?;
    let edge = topo.interior_edges().nth(k)?;
    let nodes = topo.edges[edge];
    let at = 0.5 * (mesh.positions[nodes[0] as usize] + mesh.positions[nodes[1] as usize]);
    Some(KinkEdge { edge, nodes, at_mm: at.to_array(), deg })
}

/// Runs the whole method on `surface`.
///
/// # Errors
/// [`PipelineError`] from any stage.
pub fn panelize(
    design: &Design,
    input: &InputInfo,
    options: &PanelizeOptions,
    progress: &mut dyn Progress,
) -> Result<RunResult, PipelineError> {
    if !(options.tolerance_mm.is_finite() && options.tolerance_mm >= 0.0) {
        return Err(BinError::BadTolerance(options.tolerance_mm).into());
    }
    let run_started = Instant::now();
    let surface = design.surface();
    let prepared = prepare(design, options, progress)?;
    let mut released = match options.method {
        Method::Release => release_stage(&prepared, surface, &options.release, progress)?,
        Method::Congruence => {
            // the time limit counts from the start of the run
            let limit = options.congruence.time_limit_s;
            let o = crate::optimise::CongruenceOptions {
                tolerance_mm: options.tolerance_mm,
                time_limit_s: limit.map(|t| (t - run_started.elapsed().as_secs_f64()).max(0.0)),
                ..options.congruence.clone()
            };
            let mut released = congruence_stage(&prepared, surface, &o, progress)?;
            if let Some(c) = released.congruence.as_mut() {
                c.time_limit_s = limit;
            }
            released
        }
    };
    if let (Some(unbounded), Some(budget)) =
        (&released.unbounded, released.report.as_mut().and_then(|r| r.budget.as_mut()))
    {
        let unbounded = prepared.weld(unbounded.clone())?;
        budget.types_before_projection = type_count(&unbounded, options.tolerance_mm, options.handedness)?;
    }
    let mut timings = prepared.timings;
    timings.release = released.seconds;
    // a design cut open is measured and written welded back across its seam
    let seam_nodes_welded = prepared.seam.as_ref().map_or(0, LayoutSeam::merged);
    released.mesh = prepared.weld(released.mesh)?;
    let prepared = prepared.welded()?;

    let t = Instant::now();
    progress.start(Stage::Bin, 0);
    let types_before = type_count(&prepared.initial, options.tolerance_mm, options.handedness)?;
    let types_relaxed = type_count(&prepared.relaxed, options.tolerance_mm, options.handedness)?;
    let layout = PanelLayout::build(released.mesh.clone(), options.tolerance_mm, options.handedness)?;
    progress.finish();
    timings.bin = t.elapsed().as_secs_f64();

    let c = costs(&prepared, &released.mesh, surface);
    let topo = &prepared.topology;
    let mut edge_kink = vec![0.0; topo.edges.len()];
    for (e, k) in topo.interior_edges().zip(&c.kink_after) {
        edge_kink[e] = *k;
    }
    let panel_kink_deg: Vec<f64> =
        topo.face_edges.iter().map(|fe| fe.iter().map(|e| edge_kink[*e as usize]).fold(0.0, f64::max)).collect();
    let panel_deviation_mm: Vec<f64> =
        released.mesh.faces.iter().map(|f| f.iter().map(|v| c.deviation[*v as usize]).fold(0.0, f64::max)).collect();
    let offsets: Vec<f64> = layout.placements.iter().map(|p| p.max_gap_mm).collect();
    let areas: Vec<f64> = layout.placements.iter().map(|p| p.area_difference_mm2).collect();
    let types_after = layout.types.len();
    let (structure, panel_stress_mpa) = match &options.structure {
        Some(frame_options) => {
            let (summary, stress) = structure_check(&released.mesh, topo, frame_options)?;
            (Some(summary), Some(stress))
        }
        None => (None, None),
    };
    let shapes: Vec<(f64, f64)> = (0..released.mesh.faces.len())
        .into_par_iter()
        .map(|f| soundness::panel_shape(released.mesh.triangle(f)))
        .collect();
    let report = Report {
        tessera_version: env!("CARGO_PKG_VERSION").into(),
        options: options.clone(),
        input: input.path.clone(),
        input_format: input.format.clone(),
        surface: input.surface.clone(),
        units: input.units.clone(),
        design_extent_mm: design.extent_mm().to_array(),
        method: options.method.name().into(),
        tolerance_mm: options.tolerance_mm,
        variations: options.release.variations,
        panels: layout.panel_count(),
        panel_types_before: types_before,
        panel_types_relaxed: types_relaxed,
        panel_types_after: types_after,
        panel_types_change_percent: percent_change(types_before, types_after),
        deviation_mm: Summary::of(&c.deviation),
        displacement_mm: Summary::of(&c.displacement),
        kink_deg: KinkReport {
            before: Summary::of(&c.kink_before).into(),
            after: Summary::of(&c.kink_after).into(),
            change: Summary::of(&c.kink_change).into(),
            initial: Summary::of(&kink_angles_deg(&prepared.initial, topo)).into(),
            max_change_limit_deg: congruence_limit(options, options.congruence.max_kink_change_deg),
            max_limit_deg: congruence_limit(options, options.congruence.max_kink_deg),
            worst_change: worst_edge(&released.mesh, topo, &c.kink_change),
            worst: worst_edge(&released.mesh, topo, &c.kink_after),
        },
        edge_lengths_mm: EdgeLengthReport {
            initial: EdgeStats::of(&topo.edge_lengths(&prepared.initial)),
            relaxed: EdgeStats::of(&topo.edge_lengths(&prepared.relaxed)),
            released: EdgeStats::of(&topo.edge_lengths(&released.mesh)),
        },
        tessellation: prepared.tessellation.clone(),
        mesh_input: design.mesh_input().cloned(),
        mesh: MeshReport {
            vertices: released.mesh.vertex_count(),
            edges: topo.edges.len(),
            boundary_edges: topo.edges.len() - topo.interior_edges().count(),
            boundary_loops: topo.boundary_loops.len(),
            non_manifold_edges: released
                .mesh
                .validate()
                .iter()
                .filter(|d| matches!(d, crate::geometry::MeshDefect::NonManifoldEdge { .. }))
                .count(),
            area_initial_m2: soundness::total_area(&prepared.initial) * 1e-6,
            area_m2: soundness::total_area(&released.mesh) * 1e-6,
            min_angle_deg: shapes.iter().map(|s| s.0).fold(180.0, f64::min),
            max_edge_mm: shapes.iter().map(|s| s.1).fold(0.0, f64::max),
            min_angle_limit_deg: prepared.limits.min_angle_deg,
            max_edge_limit_mm: prepared.limits.max_edge_mm,
            seam_nodes_welded,
        },
        relax: prepared.relax,
        release: released.report,
        congruence: released.congruence,
        max_deviation_mm: match options.method {
            Method::Congruence => Some(options.congruence.max_deviation_mm),
            Method::Release => options.release.max_deviation_mm,
        },
        worst_gap_mm: layout.worst_gap_mm(),
        mapping: MappingReport {
            offset_mm: Summary::of(&offsets),
            area_difference_mm2: Summary::of(&areas),
            flipped: layout.placements.iter().filter(|p| p.flipped).count(),
            hands: {
                let of = |h: crate::panels::Hand| layout.hands.iter().filter(|x| **x == h).count();
                HandCounts {
                    right: of(crate::panels::Hand::Right),
                    left: of(crate::panels::Hand::Left),
                    symmetric: of(crate::panels::Hand::Symmetric),
                }
            },
        },
        heat_maps: HeatMapReport {
            kink_deg: HeatScale::fixed_or_own(options.heat_kink_max_deg, &panel_kink_deg),
            // the budget tops the deviation map unless a top is given: red is at the budget
            deviation_mm: HeatScale::fixed_or_own(
                options.heat_deviation_max_mm.or(match options.method {
                    Method::Congruence => Some(options.congruence.max_deviation_mm),
                    Method::Release => options.release.max_deviation_mm,
                }),
                &panel_deviation_mm,
            ),
            stress_mpa: panel_stress_mpa.as_deref().map(HeatScale::from_values),
        },
        structure,
        symmetry_error_mm: prepared
            .fold
            .as_ref()
            .map(|f| SymmetryError { initial: f.error_mm(&prepared.initial), after: f.error_mm(&released.mesh) }),
        timings_s: timings,
    };
    Ok(RunResult {
        initial: prepared.initial,
        relaxed: prepared.relaxed,
        layout,
        report,
        node_deviation_mm: c.deviation,
        panel_kink_deg,
        panel_deviation_mm,
        panel_stress_mpa,
    })
}

/// Solves the frame of `mesh` under self-weight; returns the summary and, per panel, the largest
/// absolute member stress on its edges.
///
/// # Errors
/// [`FrameError`] for a mechanism or a bad section.
pub fn structure_check(
    mesh: &Mesh,
    topo: &Topology,
    options: &FrameOptions,
) -> Result<(StructureReport, Vec<f64>), FrameError> {
    if let Some(&node) = options.support_nodes.iter().find(|v| **v as usize >= mesh.vertex_count()) {
        return Err(FrameError::NoSuchNode { node, count: mesh.vertex_count() });
    }
    let model = frame_from_mesh(mesh, topo, options);
    let result = solve_frame(&model)?;
    let member_abs: Vec<f64> =
        result.members.iter().map(|m| m.max_stress_mpa.abs().max(m.min_stress_mpa.abs())).collect();
    let per_panel =
        topo.face_edges.iter().map(|fe| fe.iter().map(|e| member_abs[*e as usize]).fold(0.0, f64::max)).collect();
    Ok((result.summary(&model), per_panel))
}

/// (after − before) / before in percent.
pub fn percent_change(before: usize, after: usize) -> f64 {
    if before == 0 {
        0.0
    } else {
        100.0 * (after as f64 - before as f64) / before as f64
    }
}
