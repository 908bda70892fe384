//! The commands: each validates its arguments, runs the pipeline and writes its files. Only the
//! CLI prints.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::args::{
    check_tolerance, check_variations, ConvertArgs, Given, InfoArgs, OutputArgs, PanelizeArgs, StageArgs, SweepArgs,
};
use super::progress::Bars;
use super::CliError;
use crate::io::export::atomic::write_atomic;
use crate::io::export::charts::{write_congruence_sweep_chart, write_sweep_charts};
use crate::io::export::csv::{write_congruence_sweep_csv, write_sweep_file};
use crate::io::export::report::write_report;
use crate::io::export::set::{write_set, Outputs};
use crate::io::export::staged::{prepare as prepare_output, StagedDir};
use crate::io::import::gltf::read_gltf_file;
use crate::io::import::obj::{read_obj_file, DEFAULT_WELD_MM};
use crate::io::import::ply::read_ply_file;
use crate::pipeline::input::extension;
use crate::pipeline::{
    congruence_sweep, convert, load_design, panelize, read_document, sweep, Design, InputInfo, PanelizeOptions, Report,
    RunResult,
};
use crate::tessellation::grid::iso_curve_lengths;

pub(crate) fn create_dir(dir: &Path) -> Result<(), CliError> {
    check_output_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| CliError::Output(format!("{}: cannot create folder: {e}", dir.display())))
}

/// Refuses an output folder that cannot be one: a link to nothing, or a file (checked before a
/// run, so that it fails at once).
pub(crate) fn check_output_dir(dir: &Path) -> Result<(), CliError> {
    if let Ok(meta) = std::fs::symlink_metadata(dir) {
        if meta.file_type().is_symlink() && std::fs::metadata(dir).is_err() {
            return Err(CliError::Usage(format!(
                "{}: the output folder is a link to something that does not exist; remove the link or name another folder",
                dir.display()
            )));
        }
        if std::fs::metadata(dir).is_ok_and(|m| !m.is_dir()) {
            return Err(CliError::Usage(format!("{}: the output folder is a file; name a folder", dir.display())));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| CliError::Output(format!("{}: cannot create folder: {e}", dir.display())))
}

fn input_info(path: &Path, design: &Design) -> InputInfo {
    InputInfo {
        path: path.display().to_string(),
        format: design.format().to_string(),
        surface: design.name().to_string(),
        units: "mm".into(),
    }
}

/// Prints `value` as JSON on stdout; a closed pipe is not an error.
fn print_json(value: &impl Serialize) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| CliError::Internal(e.to_string()))?;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}") {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Output(format!("stdout: {e}"))),
        _ => Ok(()),
    }
}

/// The options of a run: the config file (when given) with the command line over it.
///
/// # Errors
/// [`CliError`] for a bad config file or an option out of range.
pub(crate) fn resolve_options(
    stages: &StageArgs,
    given: &Given,
    tolerance: f64,
    variations: usize,
) -> Result<PanelizeOptions, CliError> {
    let mut options = stage_options(stages, given)?;
    if given.has("tolerance") {
        options.tolerance_mm = check_tolerance(tolerance)?;
    }
    if given.has("variations") {
        options.release.variations = check_variations(variations)?;
    }
    // flags and config file alike
    options.validate().map_err(CliError::Usage)?;
    Ok(options)
}

/// The stage options: the config file (when given) with the flags given on the command line over
/// it.
fn stage_options(stages: &StageArgs, given: &Given) -> Result<PanelizeOptions, CliError> {
    match &stages.config {
        Some(path) => {
            let base = crate::pipeline::load_config(path).map_err(|e| CliError::Usage(e.to_string()))?;
            Ok(stages.options_over(base, given)?)
        }
        None => Ok(stages.options_over(PanelizeOptions::default(), given)?),
    }
}

/// Whether `a` and `b` are the same existing file (also through a link).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
        false
    }
    #[cfg(not(unix))]
    {
        matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    }
}

/// Refuses a run whose output folder would replace its input: the input lies in `output` under
/// a name the run writes.
pub(crate) fn refuse_overwriting_input(input: &Path, output: &Path) -> Result<(), CliError> {
    let Some(name) = input.file_name().and_then(|n| n.to_str()) else { return Ok(()) };
    if crate::io::export::set::is_output_name(name) && same_file(input, &output.join(name)) {
        return Err(CliError::Usage(format!(
            "{}: the run would write {name} over its own input; choose another output folder",
            input.display()
        )));
    }
    Ok(())
}

/// `tessera panelize`.
pub fn panelize_command(args: &PanelizeArgs, given: &Given) -> Result<(), CliError> {
    check_output_dir(&args.output)?;
    refuse_overwriting_input(&args.input, &args.output)?;
    if args.stages.max_deviation.len() > 1 {
        return Err(CliError::Usage("panelize takes one --max-deviation (tessera sweep takes several)".into()));
    }
    let options = resolve_options(&args.stages, given, args.tolerance, args.variations)?;
    let design = load_design(&args.input, options.units, options.surface_index, options.cut)?;
    let count = design.surface_count();
    if args.stages.surface.is_some() || count == 1 {
        prepare_output(&args.output).map_err(CliError::Usage)?;
        return panelize_one(args, &design, &options, &args.output);
    }
    for k in 0..count {
        prepare_output(&args.output.join(format!("surface-{k}"))).map_err(CliError::Usage)?;
    }
    // every surface of a multi-surface file, each into its own folder
    eprintln!(
        "tessera: {} holds {count} surfaces; each goes to {}/surface-K",
        args.input.display(),
        args.output.display()
    );
    panelize_one(args, &design, &options, &args.output.join("surface-0"))?;
    for k in 1..count {
        let design = load_design(&args.input, options.units, k, options.cut)?;
        panelize_one(args, &design, &options, &args.output.join(format!("surface-{k}")))?;
    }
    Ok(())
}

fn panelize_one(
    args: &PanelizeArgs,
    design: &Design,
    options: &PanelizeOptions,
    output: &Path,
) -> Result<(), CliError> {
    let info = input_info(&args.input, design);
    let mut bars = Bars::default();
    let result = panelize(design, &info, options, &mut bars)?;
    let (report, written) = write_outputs_listed(result, output, &args.outputs)?;
    summarise(&report, &written);
    if args.json {
        print_json(&report)?;
    }
    Ok(())
}

/// Writes the fabrication set and report.json of `result` into `output`, replacing what was there
/// as a whole ([`StagedDir`]); returns the report.
///
/// # Errors
/// [`CliError`] when a file cannot be written (`output` is then as it was).
pub(crate) fn write_outputs(result: RunResult, output: &Path, flags: &OutputArgs) -> Result<Report, CliError> {
    Ok(write_outputs_listed(result, output, flags)?.0)
}

fn write_outputs_listed(
    result: RunResult,
    output: &Path,
    flags: &OutputArgs,
) -> Result<(Report, Vec<std::path::PathBuf>), CliError> {
    let t = Instant::now();
    let outputs = Outputs {
        glb: !flags.no_glb,
        heat_maps: !flags.no_heat_maps,
        obj: !flags.no_obj,
        obj_frame: crate::io::export::obj::ObjFrame { units: flags.obj_units, up: flags.obj_up },
        csv: !flags.no_csv,
        ply: flags.ply,
        gltf: flags.gltf,
        schedule: !flags.no_schedule,
        charts: !flags.no_charts,
        cut: !flags.no_cut,
        placement: !flags.no_placement,
    };
    let out = |e| CliError::Pipeline(crate::pipeline::PipelineError::from(e));
    let set = StagedDir::begin(output).map_err(out)?;
    let mut written = write_set(&result, set.path(), outputs).map_err(out)?;
    let mut report = result.report;
    report.timings_s.export = t.elapsed().as_secs_f64();
    let report_path = set.path().join("report.json");
    write_report(&report, &report_path).map_err(out)?;
    written.insert(0, report_path);
    set.commit().map_err(out)?;
    // the paths as they are now
    let written = written.iter().map(|p| output.join(p.file_name().unwrap_or_default())).collect();
    Ok((report, written))
}

fn summarise(r: &Report, written: &[std::path::PathBuf]) {
    let e = &r.edge_lengths_mm;
    eprintln!("tessera: {} ({}, {})", r.input, r.input_format, r.surface);
    let [x, y, z] = r.design_extent_mm.map(|mm| mm / 1_000.0);
    eprintln!("  design         {x:.2} × {y:.2} × {z:.2} m (bounding box)");
    if let Some(m) = &r.mesh_input {
        let p = &m.parametrisation;
        eprintln!(
            "  mesh           {} vertices, {} triangles ({} welded, {} degenerate dropped); flattened by {}, {} hole(s), area ratio {:.3}..{:.3}, angle distortion {:.3} at most",
            m.vertices,
            m.triangles,
            m.vertices_welded,
            m.degenerate_faces_dropped,
            p.method.describe(),
            p.holes,
            p.area_ratio_min,
            p.area_ratio_max,
            p.angle_distortion_max
        );
        if let Some(c) = &m.cut {
            let what = match (c.genus, c.boundary_loops) {
                (0, _) => "closed".to_string(),
                (g, 0) => format!("closed, {g} handle(s)"),
                (g, _) => format!("{g} handle(s)"),
            };
            eprintln!(
                "  seam           {what}: cut open along {} edges ({}), {} seam nodes welded back across it",
                c.seam_edges,
                if c.seam_length_mm >= 1_000.0 {
                    format!("{:.1} m", c.seam_length_mm / 1_000.0)
                } else {
                    format!("{:.1} mm", c.seam_length_mm)
                },
                r.mesh.seam_nodes_welded
            );
        }
    }
    let t = &r.tessellation;
    let how = match (t.quads_u, t.quads_v, &t.pattern, &t.delaunay) {
        (Some(u), Some(v), Some(p), _) if !t.poles.is_empty() => {
            format!("{} {u} x {v} quads ({p}), rows closing at the pole on {}", t.method, t.poles.join(" and "))
        }
        (Some(u), Some(v), Some(p), _) => format!("{} {u} x {v} quads ({p})", t.method),
        (_, _, _, Some(d)) if ["symmetric", "quarter", "wedge", "kaleidoscope"].contains(&t.method.as_str()) => {
            let fill = match t.symmetry.as_ref().and_then(|s| s.half.as_deref()) {
                Some("chebyshev") if t.method == "quarter" => {
                    "a Chebyshev net from the mirror lines, constrained Delaunay along the boundary"
                }
                Some("chebyshev") if t.method == "wedge" || t.method == "kaleidoscope" => {
                    "a Chebyshev net from the axis, constrained Delaunay along the boundary"
                }
                Some("chebyshev") => "a Chebyshev net from the mirror line, constrained Delaunay along the boundary",
                Some("sides") => {
                    "two Chebyshev nets from its corners along the sides, constrained Delaunay where they meet and \
                     along the mirror line"
                }
                _ => "constrained Delaunay",
            };
            if t.method == "quarter" {
                format!("one quarter at {} mm ({fill}) and its images across two mirrors", d.target_edge_mm)
            } else if t.method == "kaleidoscope" {
                let k = match t.symmetry.as_ref().map(|s| &s.found.rotations) {
                    Some(r) => r.iter().find_map(|r| match r {
                        crate::geometry::Symmetry::Rotation { order, .. } => Some(*order),
                        crate::geometry::Symmetry::Mirror { .. } => None,
                    }),
                    None => None,
                };
                let images = k.map_or("its images".into(), |k| format!("its {} images", 2 * k - 1));
                format!("one sector at {} mm ({fill}) between two mirrors and {images}", d.target_edge_mm)
            } else if t.method == "wedge" {
                let turns = match t.symmetry.as_ref().and_then(|s| s.used) {
                    Some(crate::geometry::Symmetry::Rotation { order, .. }) => format!("{order} turns"),
                    _ => "its turns".into(),
                };
                format!("one wedge at {} mm ({fill}) in {turns} about the axis", d.target_edge_mm)
            } else {
                format!("one half at {} mm ({fill}) and its mirror image", d.target_edge_mm)
            }
        }
        (_, _, _, Some(d)) if t.method == "chebyshev" => {
            format!("a Chebyshev net at {} mm, constrained Delaunay along the boundary", d.target_edge_mm)
        }
        (_, _, _, Some(d)) if t.method == "sides" => format!(
            "two Chebyshev nets at {} mm from opposite corners along the sides, constrained Delaunay where they meet",
            d.target_edge_mm
        ),
        (_, _, _, Some(d)) => format!("constrained Delaunay at {} mm", d.target_edge_mm),
        _ => "the mesh's own triangles".to_string(),
    };
    eprintln!("  tessellation   {how}, {} panels, {} nodes", r.panels, t.vertices);
    if let Some(s) = &t.symmetry {
        let eased = match s.eased_nodes {
            0 => String::new(),
            n => format!(" ({n} nodes moved to where their twins keep within the budget)"),
        };
        let errors = r.symmetry_error_mm.map_or(String::new(), |e| {
            format!("; twins {:.2} mm apart at most before, {:.2} mm after{eased}", e.initial, e.after)
        });
        eprintln!("  symmetry       {}{errors}", s.found.summary());
    }
    if !t.candidates.is_empty() {
        let list: Vec<String> = t
            .candidates
            .iter()
            .map(|c| match &c.refused {
                None => format!("{} {}", c.layout, c.types),
                Some(_) => format!("{} refused (see the report)", c.layout),
            })
            .collect();
        eprintln!("  layout auto    types per layout: {}; kept {}", list.join(", "), t.method);
    }
    match (&r.relax.run, &r.relax.note) {
        (Some(run), None) => eprintln!(
            "  relaxation     {} iterations: edge length range {:.1} -> {:.1} mm, std {:.1} -> {:.1} mm",
            run.iterations,
            e.initial.range(),
            e.relaxed.range(),
            e.initial.std,
            e.relaxed.std
        ),
        (_, Some(note)) => eprintln!("  relaxation     not used: {note}"),
        (None, None) => eprintln!("  relaxation     not run"),
    }
    if let Some(rel) = &r.release {
        // the paper's N equal ranges between the shortest and the longest edge: a range that
        // holds no edge gives no ideal length
        let held = rel.ideal_lengths_mm.len();
        let ranges = if held < r.variations {
            format!("N = {} ranges, {held} holding edges (so {held} ideal lengths)", r.variations)
        } else {
            format!("N = {}", r.variations)
        };
        eprintln!(
            "  release        {ranges}: {} of {} edges within {} mm of their ideal length; {} iterations",
            rel.edges_within_tolerance, rel.edges, rel.length_tolerance_mm, rel.iterations
        );
        if let Some(b) = &rel.budget {
            eprintln!(
                "  budget         {} mm: {} nodes projected back (deviation max {:.2} mm before); types {} -> {}{}",
                b.max_deviation_mm,
                b.projected_nodes,
                b.deviation_max_before_mm,
                b.types_before_projection,
                r.panel_types_after,
                if b.flipped_panels > 0 { format!("; {} panels turned over", b.flipped_panels) } else { String::new() }
            );
        }
        if rel.restored_nodes > 0 {
            eprintln!(
                "  restored       {} nodes put back where the release started: panels of theirs faced away from the \
                 design",
                rel.restored_nodes
            );
        }
    }
    if let Some(c) = &r.congruence {
        let chosen = c.chosen.map_or("earlier result (no trial beat it)".to_string(), |t| {
            let start = match c.starts.get(t.start).map(String::as_str) {
                Some("relaxed") => "relaxed mesh",
                _ => "layout",
            };
            if t.clustering == crate::optimise::congruence::Clustering::None {
                format!("{start} as it is (no solve beat it)")
            } else {
                format!("{start}, {:?} at {:.0} mm, {} classes", t.clustering, t.radius_mm, t.classes).to_lowercase()
            }
        });
        eprintln!(
            "  congruence     budget {} mm: {} trials in {:.1} s, best from the {chosen}; worst gap {:.3} mm",
            c.max_deviation_mm,
            c.trials.len(),
            r.timings_s.release,
            r.worst_gap_mm
        );
        if c.time_limit_reached {
            eprintln!(
                "  time limit     {} s reached: the best checked state found by then is kept",
                c.time_limit_s.unwrap_or_default()
            );
        }
    }
    eprintln!(
        "  cost           deviation mean {:.2} / max {:.2} mm; kink change mean {:.3} / max {:.3} deg",
        r.deviation_mm.mean, r.deviation_mm.max, r.kink_deg.change.mean, r.kink_deg.change.max
    );
    let k = &r.kink_deg;
    if k.max_change_limit_deg.is_some() || k.max_limit_deg.is_some() {
        let limit = |l: Option<f64>| l.map_or("none".to_string(), |d| format!("{d} deg"));
        let at = |e: &Option<crate::pipeline::report::KinkEdge>| {
            e.map_or(String::new(), |e| {
                format!(" (edge {} at {:.0}, {:.0}, {:.0} mm)", e.edge, e.at_mm[0], e.at_mm[1], e.at_mm[2])
            })
        };
        let kept = if k.max_limit_deg.is_some_and(|m| k.after.max > m) {
            " (the start's kinks above the limit are held where they were, not sharpened)"
        } else {
            ""
        };
        eprintln!(
            "  kink limits    change {}: worst {:.3} deg{}; kink {}: sharpest {:.3} deg{}{kept}",
            limit(k.max_change_limit_deg),
            k.change.max,
            at(&k.worst_change),
            limit(k.max_limit_deg),
            k.after.max,
            at(&k.worst)
        );
    }
    if let Some(s) = &r.structure {
        eprintln!(
            "  structure      {} members, {} supports: stress {:.1} .. {:.1} MPa, max displacement {:.2} mm, weight {:.1} kN (reactions {:.1} kN)",
            s.members, s.supports, s.min_stress_mpa, s.max_stress_mpa, s.max_displacement_mm, s.total_weight_kn, s.reaction_sum_kn
        );
    }
    eprintln!(
        "  panel types    at {} mm: {} before -> {} after ({:+.1}%)",
        r.tolerance_mm, r.panel_types_before, r.panel_types_after, r.panel_types_change_percent
    );
    let h = r.mapping.hands;
    let rule = match r.options.handedness {
        crate::panels::Handedness::Same => "mirror images share a type; --handedness distinct parts them",
        crate::panels::Handedness::Distinct => "a type per hand",
    };
    eprintln!("  hands          R {} / L {} / S {} (symmetric) panels: {rule}", h.right, h.left, h.symmetric);
    for (k, p) in written.iter().enumerate() {
        let what = if p.is_dir() {
            let files = std::fs::read_dir(p).map(|d| d.count()).unwrap_or(0);
            format!("{files} files")
        } else {
            human_size(std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
        };
        eprintln!("  {:<14} {} ({what})", if k == 0 { "wrote" } else { "" }, p.display());
    }
}

fn human_size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 20 => format!("{:.1} MB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} kB", b as f64 / 1024.0),
        b => format!("{b} B"),
    }
}

/// `tessera sweep`.
pub fn sweep_command(args: &SweepArgs, given: &Given) -> Result<(), CliError> {
    check_output_dir(&args.output)?;
    prepare_output(&args.output).map_err(CliError::Usage)?;
    refuse_overwriting_input(&args.input, &args.output)?;
    let options = stage_options(&args.stages, given)?;
    if options.method == crate::pipeline::Method::Congruence {
        return congruence_sweep_command(args, &options);
    }
    if args.variations.is_empty() || args.tolerances.is_empty() {
        return Err(CliError::Usage("--variations and --tolerances need at least one value each".into()));
    }
    for &n in &args.variations {
        check_variations(n)?;
    }
    for &t in &args.tolerances {
        check_tolerance(t)?;
    }
    let design = load_design(&args.input, options.units, options.surface_index, options.cut)?;
    eprintln!(
        "tessera: sweeping {} variation counts x {} tolerances on {}",
        args.variations.len(),
        args.tolerances.len(),
        args.input.display()
    );
    let rows = sweep(&design, &options, &args.variations, &args.tolerances)?;
    let out = |e| CliError::Pipeline(crate::pipeline::PipelineError::from(e));
    let set = StagedDir::begin(&args.output).map_err(out)?;
    write_sweep_file(&rows, &set.path().join("sweep.csv")).map_err(out)?;
    let charts = write_sweep_charts(&rows, set.path()).map_err(out)?;
    set.commit().map_err(out)?;
    let path = args.output.join("sweep.csv");
    let charts: Vec<_> = charts.iter().map(|c| args.output.join(c.file_name().unwrap_or_default())).collect();
    eprintln!("  {:>10} {:>12} {:>8} {:>8} {:>10}", "variations", "tolerance_mm", "before", "after", "dev_max_mm");
    for r in &rows {
        eprintln!(
            "  {:>10} {:>12} {:>8} {:>8} {:>10.2}",
            r.variations, r.tolerance_mm, r.panel_types_before, r.panel_types, r.deviation_max_mm
        );
    }
    eprintln!("  wrote {}", path.display());
    for c in charts {
        eprintln!("        {}", c.display());
    }
    if args.json {
        print_json(&rows)?;
    }
    Ok(())
}

/// `tessera sweep --method congruence`: types against budget × tolerance.
fn congruence_sweep_command(args: &SweepArgs, options: &PanelizeOptions) -> Result<(), CliError> {
    let default_budget = [options.congruence.max_deviation_mm];
    let budgets = if args.stages.max_deviation.is_empty() { &default_budget[..] } else { &args.stages.max_deviation };
    if args.tolerances.is_empty() {
        return Err(CliError::Usage("--tolerances needs at least one value".into()));
    }
    for &t in &args.tolerances {
        check_tolerance(t)?;
    }
    let design = load_design(&args.input, options.units, options.surface_index, options.cut)?;
    eprintln!(
        "tessera: congruence over {} budgets x {} tolerances on {}",
        budgets.len(),
        args.tolerances.len(),
        args.input.display()
    );
    let rows = congruence_sweep(&design, options, budgets, &args.tolerances)?;
    let out = |e| CliError::Pipeline(crate::pipeline::PipelineError::from(e));
    let set = StagedDir::begin(&args.output).map_err(out)?;
    write_atomic(&set.path().join("sweep_congruence.csv"), |w| write_congruence_sweep_csv(&rows, w)).map_err(out)?;
    let chart = write_congruence_sweep_chart(&rows, set.path()).map_err(out)?;
    set.commit().map_err(out)?;
    let path = args.output.join("sweep_congruence.csv");
    let chart = args.output.join(chart.file_name().unwrap_or_default());
    eprintln!(
        "  {:>12} {:>10} {:>8} {:>8} {:>9} {:>10} {:>7}",
        "tolerance_mm", "budget_mm", "before", "after", "gap_mm", "dev_max_mm", "s"
    );
    for r in &rows {
        eprintln!(
            "  {:>12} {:>10} {:>8} {:>8} {:>9.3} {:>10.2} {:>7.1}",
            r.tolerance_mm,
            r.max_deviation_budget_mm,
            r.panel_types_before,
            r.panel_types,
            r.worst_gap_mm,
            r.deviation_max_mm,
            r.seconds
        );
    }
    eprintln!("  wrote {}\n        {}", path.display(), chart.display());
    if args.json {
        print_json(&rows)?;
    }
    Ok(())
}

#[derive(Serialize)]
struct SurfaceInfo {
    name: String,
    degree_u: usize,
    degree_v: usize,
    control_points_u: usize,
    control_points_v: usize,
    rational: bool,
    domain_u: [f64; 2],
    domain_v: [f64; 2],
    bounding_box_mm: [[f64; 3]; 2],
    mean_iso_curve_length_mm: [f64; 2],
    /// Trim loops of a B-rep face (outer and holes).
    trim_loops: Option<usize>,
}

#[derive(Serialize)]
struct FileInfo {
    input: String,
    format: String,
    units: String,
    units_declared: bool,
    surfaces: Vec<SurfaceInfo>,
}

#[derive(Serialize)]
struct MeshInfo {
    input: String,
    format: &'static str,
    units: String,
    vertices: usize,
    triangles: usize,
    polygons: usize,
    groups: Vec<String>,
    welded_vertices: usize,
    degenerate_faces_dropped: usize,
    lines_and_points_skipped: usize,
    boundary_loops: usize,
    /// The size of the bounding box (x, y, z), mm.
    extent_mm: [f64; 3],
    defects: Vec<String>,
}

/// Group names `info` prints of a mesh (all of them are in `--json`).
const INFO_GROUPS: usize = 8;

/// The size of a mesh's bounding box, mm.
fn extent_of(mesh: &crate::geometry::Mesh) -> [f64; 3] {
    let (lo, hi) = mesh.bounds();
    (hi - lo).to_array()
}

fn mesh_info(args: &InfoArgs) -> Result<(), CliError> {
    let ext = extension(&args.input);
    let info = if ext == "obj" || ext == "ply" {
        let m = if ext == "ply" {
            read_ply_file(&args.input, args.units, DEFAULT_WELD_MM)?
        } else {
            read_obj_file(&args.input, args.units, DEFAULT_WELD_MM)?
        };
        MeshInfo {
            input: args.input.display().to_string(),
            format: if ext == "ply" { "PLY" } else { "Wavefront OBJ" },
            units: args.units.symbol().into(),
            vertices: m.mesh.vertex_count(),
            triangles: m.mesh.faces.len(),
            polygons: m.polygons,
            groups: m.groups.clone(),
            welded_vertices: m.welded,
            degenerate_faces_dropped: m.degenerate_dropped,
            lines_and_points_skipped: m.lines_and_points,
            boundary_loops: m.mesh.topology().boundary_loops.len(),
            extent_mm: extent_of(&m.mesh),
            defects: m.mesh.validate().iter().take(20).map(ToString::to_string).collect(),
        }
    } else {
        let m = read_gltf_file(&args.input, DEFAULT_WELD_MM)?;
        MeshInfo {
            input: args.input.display().to_string(),
            format: "glTF 2.0",
            units: "m (read as mm)".into(),
            vertices: m.mesh.vertex_count(),
            triangles: m.mesh.faces.len(),
            polygons: m.primitives,
            groups: m.groups.clone(),
            welded_vertices: m.welded,
            degenerate_faces_dropped: m.degenerate_dropped,
            lines_and_points_skipped: m.skipped_primitives,
            boundary_loops: m.mesh.topology().boundary_loops.len(),
            extent_mm: extent_of(&m.mesh),
            defects: m.mesh.validate().iter().take(20).map(ToString::to_string).collect(),
        }
    };
    if args.json {
        return print_json(&info);
    }
    // a file of one group per panel type has a thousand: the first few name them well enough
    let shown = info.groups.len().min(INFO_GROUPS);
    let mut groups = info.groups[..shown].join(", ");
    if info.groups.len() > shown {
        groups += &format!(", … and {} more", info.groups.len() - shown);
    }
    let [x, y, z] = info.extent_mm;
    let mut text = format!(
        "{}: {}, units {} (--units)\n  {} vertices, {} triangles from {} polygons, {} groups ({groups})\n  welded {} vertices, dropped {} degenerate faces, skipped {} lines/points; {} boundary loops\n  extent {x:.1} × {y:.1} × {z:.1} mm (bounding box)\n",
        info.input,
        info.format,
        info.units,
        info.vertices,
        info.triangles,
        info.polygons,
        info.groups.len(),
        info.welded_vertices,
        info.degenerate_faces_dropped,
        info.lines_and_points_skipped,
        info.boundary_loops
    );
    for d in &info.defects {
        text += &format!("  defect: {d}\n");
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Output(format!("stdout: {e}"))),
        _ => Ok(()),
    }
}

/// `tessera info`.
pub fn info_command(args: &InfoArgs) -> Result<(), CliError> {
    if matches!(extension(&args.input).as_str(), "obj" | "ply" | "gltf" | "glb") {
        return mesh_info(args);
    }
    let doc = read_document(&args.input, args.units)?;
    let surfaces = doc
        .surfaces
        .iter()
        .map(|ns| {
            let s = &ns.surface;
            let (p, q) = s.degrees();
            let (cu, cv) = s.counts();
            let (lo, hi) = s.domain();
            let mut bb = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
            for i in 0..cu {
                for j in 0..cv {
                    let (pt, _) = s.control_point(i, j);
                    for k in 0..3 {
                        bb[0][k] = bb[0][k].min(pt[k]);
                        bb[1][k] = bb[1][k].max(pt[k]);
                    }
                }
            }
            let l = iso_curve_lengths(s);
            SurfaceInfo {
                name: ns.name.clone(),
                degree_u: p,
                degree_v: q,
                control_points_u: cu,
                control_points_v: cv,
                rational: s.is_rational(),
                domain_u: [lo.x, hi.x],
                domain_v: [lo.y, hi.y],
                bounding_box_mm: bb,
                mean_iso_curve_length_mm: [l.x, l.y],
                trim_loops: ns.trim.as_ref().map(Vec::len),
            }
        })
        .collect();
    let info = FileInfo {
        input: args.input.display().to_string(),
        format: doc.format.name().into(),
        units: doc.units.symbol().into(),
        units_declared: doc.units_declared,
        surfaces,
    };
    if args.json {
        return print_json(&info);
    }
    let mut out = std::io::stdout().lock();
    let mut text = format!(
        "{}: {}, units {}{}\n",
        info.input,
        info.format,
        info.units,
        if info.units_declared { "" } else { " (not declared; --units)" }
    );
    for (k, s) in info.surfaces.iter().enumerate() {
        text += &format!(
            "  [{k}] {}: degree {} x {}, {} x {} control points{}, domain u {:?} v {:?}\n      control net box {:.0?} .. {:.0?} mm, iso-curves about {:.0} x {:.0} mm\n",
            s.name,
            s.degree_u,
            s.degree_v,
            s.control_points_u,
            s.control_points_v,
            if s.rational { ", rational" } else { "" },
            s.domain_u,
            s.domain_v,
            s.bounding_box_mm[0],
            s.bounding_box_mm[1],
            s.mean_iso_curve_length_mm[0],
            s.mean_iso_curve_length_mm[1]
        );
        if let Some(n) = s.trim_loops {
            text += &format!("      trimmed: {n} boundary loop(s) ({} hole(s))\n", n.saturating_sub(1));
        }
    }
    match out.write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Output(format!("stdout: {e}"))),
        _ => Ok(()),
    }
}

/// `tessera convert`.
pub fn convert_command(args: &ConvertArgs) -> Result<(), CliError> {
    if same_file(&args.input, &args.output) {
        return Err(CliError::Usage(format!(
            "{}: the output is the input itself; write the conversion to another file",
            args.input.display()
        )));
    }
    let options = args.options()?;
    let s = convert(&args.input, &args.output, &options, args.output_units.unwrap_or(args.units))?;
    let what = match s.kind {
        "nurbs" => format!("NURBS surface, {} control points", s.control_points),
        kind => format!("{kind} mesh, {} vertices, {} triangles", s.vertices, s.triangles),
    };
    eprintln!("tessera: {} -> {} ({what})", s.input, s.output);
    if args.json {
        print_json(&s)?;
    }
    Ok(())
}

/// `tessera config`.
pub fn config_command(args: &super::args::ConfigArgs) -> Result<(), CliError> {
    if !args.print_default {
        return Err(CliError::Usage("tessera config: say what to do (--print-default)".into()));
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(crate::pipeline::default_config_text().as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Output(format!("stdout: {e}"))),
        _ => Ok(()),
    }
}
