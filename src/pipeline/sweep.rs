//! The sweep: panel types against tolerance for each number of variations (the data behind the
//! paper's Figures 13 and 14). One tessellation and relaxation, one release per variation count
//! (in parallel), one binning per tolerance.

use rayon::prelude::*;
use serde::Serialize;

use super::input::Design;
use super::options::PanelizeOptions;
use super::progress::NoProgress;
use super::run::{check_stage, costs, prepare, release_stage, structure_check, type_count, PipelineError};
use crate::analysis::Summary;
use crate::optimise::{congruence_from, CongruenceOptions, ReleaseOptions};
use crate::panels::{BinError, PanelLayout};

/// One row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    pub variations: usize,
    pub tolerance_mm: f64,
    pub panel_types: usize,
    pub deviation_mean_mm: f64,
    pub deviation_max_mm: f64,
    pub kink_change_mean_deg: f64,
    /// Types of the initial tessellation at the same tolerance.
    pub panel_types_before: usize,
    pub panels: usize,
    /// Edges within the release's length tolerance of their ideal length.
    pub edges_within_tolerance: usize,
    /// Largest and smallest member stress, MPa (with `--structure`).
    pub max_stress_mpa: Option<f64>,
    pub min_stress_mpa: Option<f64>,
    /// Largest node displacement of the frame, mm (with `--structure`).
    pub max_frame_displacement_mm: Option<f64>,
}

/// Runs the sweep over `variations` × `tolerances_mm`; rows come ordered by variations, then
/// tolerance, as given.
///
/// # Errors
/// [`PipelineError`] from any stage, or a bad tolerance.
pub fn sweep(
    design: &Design,
    options: &PanelizeOptions,
    variations: &[usize],
    tolerances_mm: &[f64],
) -> Result<Vec<SweepRow>, PipelineError> {
    for &t in tolerances_mm {
        if !(t.is_finite() && t >= 0.0) {
            return Err(BinError::BadTolerance(t).into());
        }
    }
    let surface = design.surface();
    let prepared = prepare(design, options, &mut NoProgress)?;
    // (a design cut open is measured welded back across its seam, a symmetric layout unfolded)
    let welded_copy = prepared.whole_copy()?;
    let welded = welded_copy.as_ref().unwrap_or(&prepared);
    let before: Vec<usize> =
        tolerances_mm.iter().map(|t| type_count(&welded.initial, *t, options.handedness)).collect::<Result<_, _>>()?;
    let per_variation: Vec<Result<Vec<SweepRow>, PipelineError>> = variations
        .par_iter()
        .map(|&n| {
            let opts = ReleaseOptions { variations: n, ..options.release };
            let mut released = release_stage(&prepared, surface, &opts, &mut NoProgress)?;
            released.mesh = prepared.weld(released.mesh)?;
            let c = costs(welded, &released.mesh, surface);
            let dev = Summary::of(&c.deviation);
            let stress = match &options.structure {
                Some(f) => Some(structure_check(&released.mesh, &welded.topology, f)?.0),
                None => None,
            };
            let kink = Summary::of(&c.kink_change);
            tolerances_mm
                .iter()
                .zip(&before)
                .map(|(&tol, &b)| {
                    Ok(SweepRow {
                        variations: n,
                        tolerance_mm: tol,
                        panel_types: type_count(&released.mesh, tol, options.handedness)?,
                        deviation_mean_mm: dev.mean,
                        deviation_max_mm: dev.max,
                        kink_change_mean_deg: kink.mean,
                        panel_types_before: b,
                        panels: released.mesh.faces.len(),
                        edges_within_tolerance: released.report.as_ref().map_or(0, |r| r.edges_within_tolerance),
                        max_stress_mpa: stress.map(|s| s.max_stress_mpa),
                        min_stress_mpa: stress.map(|s| s.min_stress_mpa),
                        max_frame_displacement_mm: stress.map(|s| s.max_displacement_mm),
                    })
                })
                .collect()
        })
        .collect();
    let mut rows = Vec::new();
    for r in per_variation {
        rows.extend(r?);
    }
    Ok(rows)
}

/// One row of `sweep_congruence.csv`: the congruence method at one tolerance and budget.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CongruenceRow {
    pub tolerance_mm: f64,
    pub max_deviation_budget_mm: f64,
    pub panel_types: usize,
    /// Types of the initial tessellation at the same tolerance.
    pub panel_types_before: usize,
    pub panels: usize,
    pub worst_gap_mm: f64,
    pub deviation_mean_mm: f64,
    pub deviation_p95_mm: f64,
    pub deviation_max_mm: f64,
    pub kink_change_max_deg: f64,
    pub seconds: f64,
}

/// The congruence method over `tolerances_mm` × `budgets_mm` (one tessellation and relaxation).
/// Within a tolerance the budgets run in ascending order and each keeps the previous budget's
/// result when it cannot beat it, so the types never rise with the budget. Rows come ordered by
/// tolerance, then budget, as given (sorted ascending).
///
/// # Errors
/// [`PipelineError`] from any stage, or a bad tolerance or budget.
pub fn congruence_sweep(
    design: &Design,
    options: &PanelizeOptions,
    budgets_mm: &[f64],
    tolerances_mm: &[f64],
) -> Result<Vec<CongruenceRow>, PipelineError> {
    for &t in tolerances_mm.iter().chain(budgets_mm) {
        if !(t.is_finite() && t >= 0.0) {
            return Err(BinError::BadTolerance(t).into());
        }
    }
    let mut budgets = budgets_mm.to_vec();
    budgets.sort_by(f64::total_cmp);
    budgets.dedup();
    let mut tolerances = tolerances_mm.to_vec();
    tolerances.sort_by(f64::total_cmp);
    tolerances.dedup();
    let design_surface = design.surface();
    let prepared = prepare(design, options, &mut NoProgress)?;
    let welded_copy = prepared.whole_copy()?;
    let welded = welded_copy.as_ref().unwrap_or(&prepared);
    // the half of a symmetric layout is held to the budget with its twins
    let half = prepared.half_surface(design_surface);
    let surface: &dyn crate::geometry::ReferenceSurface = half.as_ref().map_or(design_surface, |h| h);
    let per_tolerance: Vec<Result<Vec<CongruenceRow>, PipelineError>> = tolerances
        .par_iter()
        .map(|&tol| {
            let before = type_count(&welded.initial, tol, options.handedness)?;
            let mut rows = Vec::new();
            let mut incumbent: Option<crate::geometry::Mesh> = None;
            for &budget in &budgets {
                let t = std::time::Instant::now();
                let o = CongruenceOptions {
                    tolerance_mm: tol,
                    max_deviation_mm: budget,
                    shape_limits: prepared.limits,
                    glued: prepared.glued(),
                    ..options.congruence.clone()
                };
                let (starts, _) = prepared.starts();
                let (mesh, report) =
                    congruence_from(&starts, incumbent.as_ref(), &prepared.topology, surface, &o, &mut |_, _, _| {})?;
                // (an incumbent that won is checked against the first start: it came from one)
                let start = starts[report.chosen.map_or(0, |c| c.start)];
                check_stage("the congruence method", &mesh, start, surface, prepared.limits, true)?;
                let layout = PanelLayout::build(prepared.weld(mesh.clone())?, tol, options.handedness)?;
                let c = costs(welded, &layout.mesh, design_surface);
                let dev = Summary::of(&c.deviation);
                rows.push(CongruenceRow {
                    tolerance_mm: tol,
                    max_deviation_budget_mm: budget,
                    panel_types: layout.types.len(),
                    panel_types_before: before,
                    panels: layout.mesh.faces.len(),
                    worst_gap_mm: layout.worst_gap_mm(),
                    deviation_mean_mm: dev.mean,
                    deviation_p95_mm: dev.p95,
                    deviation_max_mm: dev.max,
                    kink_change_max_deg: Summary::of(&c.kink_change).max,
                    seconds: t.elapsed().as_secs_f64(),
                });
                incumbent = Some(mesh);
            }
            Ok(rows)
        })
        .collect();
    let mut rows = Vec::new();
    for r in per_tolerance {
        rows.extend(r?);
    }
    Ok(rows)
}
