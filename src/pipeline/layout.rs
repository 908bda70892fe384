//! The initial tessellation of a design, by layout: a grid or arc-length lattice over a NURBS
//! patch, a constrained Delaunay triangulation of a region, the designer's own triangles, one
//! half of a mirror-symmetric design triangulated and mirrored (`symmetric`), or the layout
//! with the fewest panel types among those that apply (`auto`).

use glam::DVec2;
use serde::Serialize;

use super::input::Design;
use super::options::{Layout, PanelizeOptions};
use super::report::TessellationReport;
use super::run::{type_count, PipelineError};
use crate::geometry::soundness::{self, Defect, ShapeLimits};
use crate::geometry::symmetry::{self, uv_mirror};
use crate::geometry::{Mesh, ReferenceSurface, Symmetry, SymmetryReport, UvRegion};
use crate::tessellation::{
    chebyshev, delaunay, delaunay_half, grid, mirror_half, quad_counts, DelaunayOptions, Density, GridOptions, Spacing,
};

/// The initial mesh, what made it, and (symmetric layout) each vertex's mirror twin.
#[derive(Debug, Clone)]
pub struct Tessellation {
    pub mesh: Mesh,
    pub report: TessellationReport,
    pub mirror: Option<MeshMirror>,
}

/// The mirror a symmetric layout was built with, and each vertex's twin across it.
#[derive(Debug, Clone)]
pub struct MeshMirror {
    pub symmetry: Symmetry,
    pub twin: Vec<u32>,
}

/// What the symmetry search found and what the layout made of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SymmetryLayoutReport {
    pub found: SymmetryReport,
    /// The mirror the layout was built with (`symmetric`, or `auto` when it won).
    pub used: Option<Symmetry>,
}

/// One layout `auto` tried: its name and the panels and types of its tessellation, or why it
/// was refused (not whole, or a panel out of the shape limits: see [`soundness`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LayoutCandidate {
    pub layout: String,
    pub panels: usize,
    pub types: usize,
    pub refused: Option<String>,
}

/// The initial triangulation of the design at `options.layout`.
///
/// # Errors
/// [`PipelineError`] from the tessellation, a layout that does not apply to the design, or
/// `symmetric` asked of a design without a mirror symmetry.
/// The layout is checked whole and sound ([`soundness`]): a layout asked for by name that is
/// not is an error ([`PipelineError::Unsound`]); `auto` refuses it and keeps the best of the others.
pub fn tessellate(design: &Design, options: &PanelizeOptions) -> Result<Tessellation, PipelineError> {
    if let Some(surface) = design.nurbs() {
        refuse_collapsed_edges(surface)?;
    }
    let t = match options.layout() {
        Layout::Auto => return auto(design, options),
        Layout::Symmetric => {
            let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
            symmetric(design, options, found)?
        }
        layout => plain(design, options, layout)?,
    };
    let defects = check(design, &t.mesh, shape_limits(options, &t), None);
    if !defects.is_empty() {
        return Err(PipelineError::of_defects(format!("the {} layout", t.report.method), &defects));
    }
    Ok(t)
}

/// Refuses a patch with an edge of its domain collapsed to a point (a pole, as a sphere patch
/// up to 90° latitude has): every layout of its (u, v) domain squashes the panels there to
/// slivers or to nothing.
fn refuse_collapsed_edges(surface: &dyn ReferenceSurface) -> Result<(), PipelineError> {
    let d = surface.domain();
    let corners = [d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)];
    let names = ["v = min", "u = max", "v = max", "u = min"];
    // each edge of the domain sampled once, for the extent and for the collapse test
    let edges: Vec<Vec<glam::DVec3>> = (0..4)
        .map(|k| (0..=16).map(|i| surface.point(corners[k].lerp(corners[(k + 1) % 4], i as f64 / 16.0))).collect())
        .collect();
    let all: Vec<glam::DVec3> = edges.iter().flatten().copied().collect();
    let (lo, hi) = all.iter().fold((all[0], all[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let size = (hi - lo).length();
    if !size.is_finite() {
        return Err(PipelineError::Options(format!(
            "the surface's extent is not a finite number of mm (its boundary reaches ({:e}, {:e}, {:e})): the \
             control points are too large; scale the design (--units) or fix them",
            hi.x, hi.y, hi.z
        )));
    }
    if size == 0.0 {
        return Err(PipelineError::Options("the surface's boundary is a single point: nothing to panel".into()));
    }
    for (k, edge) in edges.iter().enumerate() {
        let spread = edge.iter().map(|p| p.distance(edge[0])).fold(0.0, f64::max);
        if spread <= 1e-9 * size {
            let p = edge[0];
            return Err(PipelineError::Options(format!(
                "the surface's edge {} collapses to a point (a pole) at ({:.1}, {:.1}, {:.1}) mm: no layout of its \
                 (u, v) domain gives sound panels there; trim the patch short of the pole, or split it there",
                names[k], p.x, p.y, p.z
            )));
        }
    }
    Ok(())
}

/// The panel shape limits of `options` for a tessellation: none for a designer's own triangles
/// (`source`), else the smallest corner and the longest edge (a multiple of the target edge
/// length, or of the layout's mean edge with `--grid`).
pub fn shape_limits(options: &PanelizeOptions, t: &Tessellation) -> ShapeLimits {
    if t.report.method == "source" {
        return ShapeLimits::NONE;
    }
    let target = match options.grid.density {
        Density::EdgeLength { mm } => mm,
        Density::Grid { .. } => {
            let lengths = t.mesh.topology().edge_lengths(&t.mesh);
            lengths.iter().sum::<f64>() / lengths.len().max(1) as f64
        }
    };
    ShapeLimits { min_angle_deg: options.min_angle_deg, max_edge_mm: options.max_edge_factor * target }
}

/// A layout without symmetry.
fn plain(design: &Design, options: &PanelizeOptions, layout: Layout) -> Result<Tessellation, PipelineError> {
    let (mesh, report) = match design {
        _ if layout == Layout::Chebyshev => {
            let mm = retriangulation_edge(options, "chebyshev")?;
            let (surface, region) = design_region(design)?;
            let (mesh, r, _) = chebyshev(surface, &region, &DelaunayOptions { edge_length_mm: mm, ..Default::default() })?;
            let report = TessellationReport { delaunay: Some(r), ..TessellationReport::new("chebyshev", &mesh) };
            (mesh, report)
        }
        Design::Nurbs { .. } if layout == Layout::Delaunay => {
            let surface = design.nurbs().expect("a NURBS design has a NURBS surface");
            let region = domain_region(surface)?;
            delaunay_tessellation(surface, &region, options, "--layout delaunay takes --edge-length MM, not --grid")?
        }
        Design::Nurbs { .. } => {
            let surface = design.nurbs().expect("a NURBS design has a NURBS surface");
            let (quads_u, quads_v) = quad_counts(surface, options.grid.density)?;
            let spacing = if layout == Layout::Lattice { Spacing::ArcLength } else { Spacing::Parameter };
            let mesh = grid(surface, &GridOptions { spacing, ..options.grid })?;
            let report = TessellationReport {
                method: if spacing == Spacing::ArcLength { "lattice" } else { "grid" }.into(),
                quads_u: Some(quads_u),
                quads_v: Some(quads_v),
                pattern: Some(format!("{:?}", options.grid.pattern).to_lowercase()),
                ..TessellationReport::new("", &mesh)
            };
            (mesh, report)
        }
        Design::Trimmed { .. } | Design::Mesh { .. } if layout == Layout::Lattice => {
            return Err(PipelineError::Options(
                "--layout lattice applies to untrimmed NURBS surfaces; trimmed faces and meshes take the Delaunay \
                 or the symmetric layout"
                    .into(),
            ))
        }
        Design::Trimmed { surface, .. } => delaunay_tessellation(
            surface.as_ref(),
            &surface.region,
            options,
            "--grid applies to untrimmed NURBS surfaces: a trimmed face is triangulated at --edge-length MM",
        )?,
        Design::Mesh { surface, .. } if options.keep_topology => {
            let mesh = surface.source_with_uvs();
            let report = TessellationReport::new("source", &mesh);
            (mesh, report)
        }
        Design::Mesh { surface, .. } => delaunay_tessellation(
            surface.as_ref(),
            surface.region().expect("a mesh surface has a region"),
            options,
            "--grid applies to NURBS surfaces: a mesh is retriangulated at --edge-length MM (or kept with --keep-topology)",
        )?,
    };
    Ok(Tessellation { mesh, report, mirror: None })
}

/// The edge length of a layout that retriangulates the design (`symmetric`, `chebyshev`): it
/// needs `--edge-length` and cannot keep a mesh's own triangles.
fn retriangulation_edge(options: &PanelizeOptions, layout: &str) -> Result<f64, PipelineError> {
    if options.keep_topology {
        return Err(PipelineError::Options(format!(
            "--layout {layout} retriangulates the design; it cannot keep the mesh's own triangles (--keep-topology)"
        )));
    }
    match options.grid.density {
        Density::EdgeLength { mm } => Ok(mm),
        Density::Grid { .. } => {
            Err(PipelineError::Options(format!("--layout {layout} takes --edge-length MM, not --grid")))
        }
    }
}

/// The defects of `mesh` as a layout of `design` (see [`soundness`]).
pub fn check(design: &Design, mesh: &Mesh, limits: ShapeLimits, start: Option<&Mesh>) -> Vec<Defect> {
    match design_region(design) {
        Ok((surface, region)) => soundness::check_on_surface(mesh, surface, &region, limits, start),
        Err(_) => Vec::new(),
    }
}

/// The rectangle of a patch's domain as a region.
fn domain_region(surface: &dyn ReferenceSurface) -> Result<UvRegion, PipelineError> {
    let d = surface.domain();
    let rect = vec![d.min, DVec2::new(d.max.x, d.min.y), d.max, DVec2::new(d.min.x, d.max.y)];
    UvRegion::new(vec![rect]).map_err(|e| PipelineError::Options(e.to_string()))
}

/// The region a design is triangulated over, and its surface.
fn design_region(design: &Design) -> Result<(&dyn ReferenceSurface, UvRegion), PipelineError> {
    Ok(match design {
        Design::Nurbs { .. } => {
            let surface = design.nurbs().expect("a NURBS design has a NURBS surface");
            (surface, domain_region(surface)?)
        }
        Design::Trimmed { surface, .. } => (surface.as_ref(), surface.region.clone()),
        Design::Mesh { surface, .. } => {
            (surface.as_ref(), surface.region().expect("a mesh surface has a region").clone())
        }
    })
}

/// One half of the domain, on one side of the best mirror plane, triangulated and mirrored.
fn symmetric(design: &Design, options: &PanelizeOptions, found: SymmetryReport) -> Result<Tessellation, PipelineError> {
    let mm = retriangulation_edge(options, "symmetric")?;
    let (surface, region) = design_region(design)?;
    let tol = options.symmetry_tolerance_mm;
    // the best mirror the (u, v) parametrisation carries
    let chosen = found.mirrors.iter().find_map(|m| uv_mirror(surface, m, tol).map(|uv| (*m, uv)));
    let Some((mirror, uv)) = chosen else {
        let why = if found.mirrors.is_empty() {
            format!("the design has no mirror symmetry within {tol} mm (--symmetry-tolerance)")
        } else {
            "the design is mirror-symmetric but its (u, v) parametrisation is not, so the halves cannot be laid out \
             in it"
                .into()
        };
        return Err(PipelineError::Options(format!("--layout symmetric: {why}")));
    };
    let (half, r, on_line) =
        delaunay_half(surface, &region, &DelaunayOptions { edge_length_mm: mm, ..Default::default() }, &uv)?;
    let mirrored = mirror_half(&half, &on_line, surface, &uv);
    let report = TessellationReport {
        delaunay: Some(r),
        symmetry: Some(SymmetryLayoutReport { found, used: Some(mirror) }),
        ..TessellationReport::new("symmetric", &mirrored.mesh)
    };
    Ok(Tessellation { mesh: mirrored.mesh, report, mirror: Some(MeshMirror { symmetry: mirror, twin: mirrored.twin }) })
}

/// Every layout that applies to the design, keeping the one whose tessellation has the fewest
/// panel types at the tolerance (the first listed on a tie) among those that are whole and sound.
fn auto(design: &Design, options: &PanelizeOptions) -> Result<Tessellation, PipelineError> {
    if matches!(design, Design::Mesh { .. }) && options.keep_topology {
        return plain(design, options, Layout::Grid);
    }
    let found = symmetry::detect(design.surface(), options.symmetry_tolerance_mm);
    let by_edge_length = matches!(options.grid.density, Density::EdgeLength { .. });
    let mut layouts = Vec::new();
    if design.nurbs().is_some() {
        layouts.extend([Layout::Lattice, Layout::Grid]);
        if by_edge_length {
            layouts.extend([Layout::Delaunay, Layout::Chebyshev]);
        }
    } else {
        layouts.extend([Layout::Delaunay, Layout::Chebyshev]);
    }
    let mut best: Option<(usize, Tessellation)> = None;
    let mut candidates = Vec::new();
    let mut all_shape = true;
    let mut consider = |t: Tessellation, name: &str| -> Result<(), PipelineError> {
        let types = type_count(&t.mesh, options.tolerance_mm)?;
        let defects = check(design, &t.mesh, shape_limits(options, &t), None);
        let refused = (!defects.is_empty()).then(|| soundness::describe(&defects));
        all_shape &= defects.iter().all(Defect::is_shape);
        let panels = t.mesh.faces.len();
        let sound = refused.is_none();
        candidates.push(LayoutCandidate { layout: name.into(), panels, types, refused });
        if sound && best.as_ref().is_none_or(|(b, _)| types < *b) {
            best = Some((types, t));
        }
        Ok(())
    };
    for layout in layouts {
        consider(plain(design, options, layout)?, layout.name())?;
    }
    if by_edge_length && !found.mirrors.is_empty() {
        // a mirror the parametrisation does not carry is not an error here: auto skips it
        if let Ok(t) = symmetric(design, options, found.clone()) {
            consider(t, Layout::Symmetric.name())?;
        }
    }
    let Some((_, mut chosen)) = best else {
        let list: Vec<String> =
            candidates.iter().map(|c| format!("{}: {}", c.layout, c.refused.as_deref().unwrap_or(""))).collect();
        let (stage, defects) = ("every layout auto tried".to_string(), list.join(" | "));
        return Err(if all_shape {
            PipelineError::ShapeLimits { stage, defects }
        } else {
            PipelineError::Unsound { stage, defects }
        });
    };
    chosen.report.candidates = candidates;
    let used = chosen.mirror.as_ref().map(|m| m.symmetry);
    chosen.report.symmetry = Some(SymmetryLayoutReport { found, used });
    Ok(chosen)
}

/// The constrained Delaunay triangulation of `region` at the options' edge length; `not_a_grid`
/// is the message when the options ask for a grid instead.
fn delaunay_tessellation(
    surface: &dyn ReferenceSurface,
    region: &UvRegion,
    options: &PanelizeOptions,
    not_a_grid: &str,
) -> Result<(Mesh, TessellationReport), PipelineError> {
    let Density::EdgeLength { mm } = options.grid.density else {
        return Err(PipelineError::Options(not_a_grid.into()));
    };
    let (mesh, r) = delaunay(surface, region, &DelaunayOptions { edge_length_mm: mm, ..Default::default() })?;
    let report = TessellationReport { delaunay: Some(r), ..TessellationReport::new("delaunay", &mesh) };
    Ok((mesh, report))
}
