//! Command-line arguments (clap), and their validation into pipeline options.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::analysis::frame::{FrameOptions, Section, SupportMode};
use crate::geometry::LengthUnit;
use crate::optimise::BoundaryMode;
use crate::pipeline::{Layout, Method, PanelizeOptions};
use crate::tessellation::{Density, DiagonalPattern};

/// tessera: rationalise a freeform surface into flat triangular panels with few panel types.
#[derive(Debug, Parser)]
#[command(name = "tessera", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the whole method on one surface and write report.json and panels.obj/.mtl.
    Panelize(PanelizeArgs),
    /// Panel types against tolerance for several numbers of variations (writes sweep.csv).
    Sweep(SweepArgs),
    /// Say what an input file holds.
    Info(InfoArgs),
    /// Print the default config file (every stage's options, TOML).
    Config(ConfigArgs),
    /// Panelise many inputs (files, folders, patterns), each into its own folder, in parallel;
    /// exit code 3 when some failed.
    Batch(BatchArgs),
    /// Convert between formats: OBJ, glTF, GLB and PLY meshes; NURBS JSON (any layout tessera
    /// reads, .cad.json faces too) to a mesh at a density, or to tessera's NURBS JSON.
    Convert(ConvertArgs),
}

/// Options shared by every command that tessellates.
#[derive(Debug, Args)]
pub struct StageArgs {
    /// Read every stage's options from this TOML file (see `tessera config --print-default`);
    /// options given on the command line override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Quads along u and v, e.g. 40x30 (instead of --edge-length).
    #[arg(long, value_parser = parse_grid, conflicts_with = "edge_length")]
    pub grid: Option<(usize, usize)>,
    /// Target edge length along the surface, mm [default: 1000].
    #[arg(long, value_name = "MM")]
    pub edge_length: Option<f64>,
    /// Tessellation: grid (equal parameter steps, NURBS), lattice (equal arc length: congruent
    /// rows on surfaces of revolution, NURBS), delaunay, symmetric (one half of a
    /// mirror-symmetric design triangulated and mirrored), quarter (one quarter of a design with
    /// two mirrors at right angles, mirrored across both), wedge (one wedge of a design with a
    /// rotational symmetry of order k, turned k times), kaleidoscope (one sector between two
    /// mirror planes at 180°/k, mirrored and turned into 2k), chebyshev (a net of equal edges: every
    /// net panel (L, L, d)), sides (two such nets from opposite corners of a four-sided boundary,
    /// laid along its sides) or auto (each that applies, keeping the fewest types) [default: grid
    /// with --method release, auto with --method congruence].
    #[arg(long)]
    pub layout: Option<Layout>,
    /// Symmetries are searched within this distance, mm (symmetric, quarter, wedge, kaleidoscope
    /// and auto layouts; refused with the others, which search for none).
    #[arg(long, default_value_t = 5.0, value_name = "MM")]
    pub symmetry_tolerance: f64,
    /// For a mesh input: keep its own triangles and only move their vertices (instead of
    /// retriangulating at --edge-length).
    #[arg(long)]
    pub keep_topology: bool,
    /// Diagonal pattern of the grid: alternating or uniform.
    #[arg(long, default_value = "alternating")]
    pub pattern: DiagonalPattern,
    /// For a closed mesh or one with handles: cut it open along a seam found from the mesh
    /// (auto), panelise it and weld the panels back across the seam; or refuse it (none). A disc
    /// is left as it is.
    #[arg(long, default_value = "none", value_name = "none|auto")]
    pub cut: crate::geometry::cut::CutMode,
    /// Mirror images: one panel type for both hands (same), or a type per hand (distinct, for
    /// glass that cannot be turned over and is ordered per hand).
    #[arg(long, default_value = "same", value_name = "same|distinct")]
    pub handedness: crate::panels::Handedness,
    /// Relaxation iterations. The lattice, chebyshev, sides and symmetric layouts are built to repeat
    /// and are not relaxed unless this (or --rest-length-factor) is given; a relaxed mesh that is
    /// not whole and sound is not used.
    #[arg(long, default_value_t = 300, value_name = "K")]
    pub relax_iterations: usize,
    /// Relaxation rest length as a fraction of the mean edge length (below 1 keeps every spring
    /// in tension).
    #[arg(long, default_value_t = 0.5, value_name = "F")]
    pub rest_length_factor: f64,
    /// No panel tessera lays out has a corner under this, and no later stage makes a panel's
    /// smallest corner smaller than this or than it was, degrees.
    #[arg(long, default_value_t = 15.0, value_name = "DEG")]
    pub min_angle: f64,
    /// No panel edge is longer than this multiple of the edge length (of the layout's mean edge
    /// with --grid), nor made longer than that or than it was by a later stage.
    #[arg(long, default_value_t = 3.0, value_name = "X")]
    pub max_edge_factor: f64,
    /// Top of kink.glb's colour scale, degrees [default: the run's largest kink]: a fixed scale
    /// colours runs alike.
    #[arg(long, value_name = "DEG")]
    pub heat_kink_max: Option<f64>,
    /// Top of deviation.glb's colour scale, mm [default: the deviation budget, so red is at the
    /// budget; without one, the run's largest deviation].
    #[arg(long, value_name = "MM")]
    pub heat_deviation_max: Option<f64>,
    /// What moves the panels after the relaxation: congruence (the fewest panel types within
    /// --tolerance, every node within --max-deviation of the surface) or release (exactly the
    /// paper's method: a spring release toward N edge lengths, which can leave nodes decimetres
    /// off the design; bounded only when --max-deviation is given).
    #[arg(long, default_value = "congruence")]
    pub method: Method,
    /// Deviation budget: no node farther from the design surface, mm [default: 10 with --method
    /// congruence; none with --method release, which then projects the released nodes back
    /// within it] (`sweep`: several, comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "MM")]
    pub max_deviation: Vec<f64>,
    /// --method congruence: stop once this many types or fewer are reached.
    #[arg(long, value_name = "K")]
    pub types: Option<usize>,
    /// --method congruence: stop the search after this many seconds of the run and keep the best
    /// checked state found by then (the report and the summary say so).
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// --method congruence: no edge's kink (the angle between its two panels) may change by more
    /// than this from the start of the solve, degrees.
    #[arg(long, value_name = "DEG")]
    pub max_kink_change: Option<f64>,
    /// --method congruence: no edge's kink may exceed this, degrees (nor its kink at the start
    /// of the solve, where that is larger: the solve never makes a kink worse).
    #[arg(long, value_name = "DEG")]
    pub max_kink: Option<f64>,
    /// --method congruence: weight of the fairness term of the matching solve, which holds each
    /// node's umbrella vector (the node less the mean of its neighbours) to what it was at the
    /// start, so that matched panels do not wrinkle [default: 0, off].
    #[arg(long, value_name = "W")]
    pub fairness: Option<f64>,
    /// Release iterations (local-global steps).
    #[arg(long, default_value_t = 1_000, value_name = "K")]
    pub release_iterations: usize,
    /// Weight of the pull toward the design surface during the release (0 = none).
    #[arg(long, default_value_t = 0.0, value_name = "W")]
    pub surface_weight: f64,
    /// Boundary nodes during the release: anchored or free.
    #[arg(long, default_value = "anchored")]
    pub boundary: BoundaryMode,
    /// Unit of inputs that declare none: mm, cm, m, in, ft.
    #[arg(long, default_value = "mm")]
    pub units: LengthUnit,
    /// Which surface (or face of a trimmed B-rep) of a multi-surface file (0 = the first).
    /// Without it, `panelize` runs every surface of such a file, each into OUTDIR/surface-K;
    /// `sweep` takes the first.
    #[arg(long, visible_alias = "face", value_name = "N")]
    pub surface: Option<usize>,
    /// Check the released grid as a steel frame under self-weight (members on the edges).
    #[arg(long)]
    pub structure: bool,
    /// Member section for --structure: rectangular hollow WIDTHxDEPTHxWALL in mm (depth along
    /// the surface normal).
    #[arg(long, default_value = "60x100x5", value_parser = parse_section, value_name = "BxHxT")]
    pub section: (f64, f64, f64),
    /// Supports of the boundary nodes for --structure: pinned or fixed.
    #[arg(long, default_value = "pinned")]
    pub supports: SupportMode,
    /// Supported nodes for --structure (vertex ids, as in panels.csv), comma-separated; default:
    /// every boundary node.
    #[arg(long, value_delimiter = ',', value_name = "ID,...")]
    pub support_nodes: Vec<u32>,
    /// Glass thickness for --structure, mm.
    #[arg(long, default_value_t = 10.0, value_name = "MM")]
    pub glass_thickness: f64,
    /// Glass density for --structure, kg/m³.
    #[arg(long, default_value_t = 2_500.0, value_name = "KG_M3")]
    pub glass_density: f64,
    /// Young's modulus of the members for --structure, MPa.
    #[arg(long, default_value_t = 210_000.0, value_name = "MPA")]
    pub member_e: f64,
    /// Shear modulus of the members for --structure, MPa.
    #[arg(long, default_value_t = 81_000.0, value_name = "MPA")]
    pub member_g: f64,
    /// Density of the members for --structure, kg/m³.
    #[arg(long, default_value_t = 7_850.0, value_name = "KG_M3")]
    pub member_density: f64,
}

fn parse_section(s: &str) -> Result<(f64, f64, f64), String> {
    let parts: Vec<&str> = s.split(['x', 'X']).collect();
    let [b, h, t] = parts.as_slice() else {
        return Err(format!("'{s}' is not a section like 60x100x5 (width x depth x wall, mm)"));
    };
    let num = |v: &str| v.trim().parse::<f64>().map_err(|_| format!("'{v}' in '{s}' is not a number"));
    let (b, h, t) = (num(b)?, num(h)?, num(t)?);
    if !(b > 0.0 && h > 0.0 && t > 0.0 && 2.0 * t < b.min(h)) {
        return Err(format!("section '{s}' needs positive sizes and a wall thinner than half the width and depth"));
    }
    Ok((b, h, t))
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct PanelizeArgs {
    /// The design surface: NURBS JSON, or a mesh (.obj, .ply, .gltf, .glb).
    pub input: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long, value_name = "OUTDIR")]
    pub output: PathBuf,
    /// Number of ideal edge lengths N.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub variations: usize,
    /// Binning tolerance per sorted edge, mm.
    #[arg(long, default_value_t = 1.0, value_name = "MM")]
    pub tolerance: f64,
    #[command(flatten)]
    pub stages: StageArgs,
    #[command(flatten)]
    pub outputs: OutputArgs,
    /// Print report.json to stdout.
    #[arg(long)]
    pub json: bool,
}

/// Which files of the fabrication set to write.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Do not write panels.glb.
    #[arg(long)]
    pub no_glb: bool,
    /// Do not write the heat maps kink.glb and deviation.glb.
    #[arg(long)]
    pub no_heat_maps: bool,
    /// Do not write panels.obj and panels.mtl.
    #[arg(long)]
    pub no_obj: bool,
    /// Unit of panels.obj: mm, cm, m, in, ft (metres, as Blender, MeshLab and three.js read
    /// an OBJ).
    #[arg(long, default_value = "m", value_name = "UNIT", conflicts_with = "no_obj")]
    pub obj_units: LengthUnit,
    /// Up axis of panels.obj: y (as Blender, MeshLab and three.js read an OBJ) or z (tessera's
    /// and most CAD's).
    #[arg(long, default_value = "y", value_name = "AXIS", conflicts_with = "no_obj")]
    pub obj_up: crate::io::export::obj::UpAxis,
    /// Do not write the CSV schedules (panels.csv, types.csv, nodes.csv, edges.csv).
    #[arg(long)]
    pub no_csv: bool,
    /// Do not write the panel schedule (schedule.png and further sheets).
    #[arg(long)]
    pub no_schedule: bool,
    /// Do not write the placement plan (placement.png and further sheets).
    #[arg(long)]
    pub no_placement: bool,
    /// Do not write the charts (edge lengths, kink, deviation).
    #[arg(long)]
    pub no_charts: bool,
    /// Do not write the cut files (cut/T001.dxf and cut/T001.svg per type).
    #[arg(long)]
    pub no_cut: bool,
    /// Also write panels.ply (per-face colours, as MeshLab shows them).
    #[arg(long)]
    pub ply: bool,
    /// Also write panels.gltf with its buffer panels.bin.
    #[arg(long)]
    pub gltf: bool,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct BatchArgs {
    /// Input files, folders (searched recursively for .json, .obj, .ply, .gltf, .glb) and glob
    /// patterns ("designs/*.obj", quoted so that tessera expands it).
    pub inputs: Vec<PathBuf>,
    /// Output folder: one subfolder per input, plus summary.csv and summary.json.
    #[arg(short, long, value_name = "OUTDIR")]
    pub output: PathBuf,
    /// Inputs processed at once [default: the number of cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Take every N-th input starting at K (0-based, inputs in sorted order), e.g. 0/4 .. 3/4.
    #[arg(long, value_parser = super::batch::parse_shard, value_name = "K/N")]
    pub shard: Option<(usize, usize)>,
    /// Join the summaries of these shard output folders into OUTDIR instead of running.
    #[arg(long, num_args = 1.., value_name = "SHARD_DIR")]
    pub merge: Vec<PathBuf>,
    /// Print the summary (summary.json's rows) to stdout.
    #[arg(long)]
    pub json: bool,
    /// Number of ideal edge lengths N.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub variations: usize,
    /// Binning tolerance per sorted edge, mm.
    #[arg(long, default_value_t = 1.0, value_name = "MM")]
    pub tolerance: f64,
    #[command(flatten)]
    pub stages: StageArgs,
    #[command(flatten)]
    pub outputs: OutputArgs,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// The design surface: NURBS JSON, or a mesh (.obj, .ply, .gltf, .glb).
    pub input: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long, value_name = "OUTDIR")]
    pub output: PathBuf,
    /// Numbers of variations, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "6,8,10,12", value_name = "N,...")]
    pub variations: Vec<usize>,
    /// Tolerances in mm, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.25,0.5,1,2", value_name = "MM,...")]
    pub tolerances: Vec<f64>,
    #[command(flatten)]
    pub stages: StageArgs,
    /// Print the rows as JSON to stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// The file to convert.
    pub input: PathBuf,
    /// The file to write; its extension picks the format (.obj, .gltf, .glb, .ply, .json).
    pub output: PathBuf,
    /// Unit of inputs that declare none (OBJ, NURBS JSON without "units").
    #[arg(long, default_value = "mm")]
    pub units: LengthUnit,
    /// Unit of OBJ output [default: as --units].
    #[arg(long)]
    pub output_units: Option<LengthUnit>,
    /// Quads along u and v for meshing a NURBS surface, e.g. 40x30 (instead of --edge-length).
    #[arg(long, value_parser = parse_grid, conflicts_with = "edge_length")]
    pub grid: Option<(usize, usize)>,
    /// Target edge length for meshing a NURBS surface, mm [default: 1000].
    #[arg(long, value_name = "MM")]
    pub edge_length: Option<f64>,
    /// Which surface (or face) of a multi-surface file.
    #[arg(long, visible_alias = "face", default_value_t = 0, value_name = "N")]
    pub surface: usize,
    /// Print what was written as JSON to stdout.
    #[arg(long)]
    pub json: bool,
}

impl ConvertArgs {
    /// Validated options for the conversion.
    ///
    /// # Errors
    /// [`ArgError`] for a non-positive edge length.
    pub fn options(&self) -> Result<PanelizeOptions, ArgError> {
        let mut o = PanelizeOptions { units: self.units, surface_index: self.surface, ..Default::default() };
        o.grid.density = density(self.grid, self.edge_length)?;
        Ok(o)
    }
}

/// The tessellation density from `--grid` or `--edge-length`.
fn density(grid: Option<(usize, usize)>, edge_length: Option<f64>) -> Result<Density, ArgError> {
    Ok(match (grid, edge_length) {
        (Some((u, v)), _) => Density::Grid { u, v },
        (None, Some(mm)) => {
            if !(mm.is_finite() && mm > 0.0) {
                return Err(ArgError(format!("--edge-length must be > 0 mm, got {mm}")));
            }
            Density::EdgeLength { mm }
        }
        (None, None) => Density::default(),
    })
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The file to describe.
    pub input: PathBuf,
    /// Unit of inputs that declare none.
    #[arg(long, default_value = "mm")]
    pub units: LengthUnit,
    /// Print as JSON to stdout.
    #[arg(long)]
    pub json: bool,
}

fn parse_grid(s: &str) -> Result<(usize, usize), String> {
    let (u, v) = s.split_once(['x', 'X', '×']).ok_or_else(|| format!("'{s}' is not a grid size like 40x30"))?;
    let parse = |t: &str| t.trim().parse::<usize>().map_err(|_| format!("'{t}' in '{s}' is not a whole number"));
    let (u, v) = (parse(u)?, parse(v)?);
    if u == 0 || v == 0 {
        return Err(format!("grid '{s}' must have at least 1 quad each way"));
    }
    Ok((u, v))
}

/// Why arguments were refused after parsing.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ArgError(pub String);

impl StageArgs {
    /// Validated pipeline options from the flags alone (tolerance and variations set by the
    /// caller).
    ///
    /// # Errors
    /// [`ArgError`] for a value out of range.
    pub fn options(&self) -> Result<PanelizeOptions, ArgError> {
        self.options_over(PanelizeOptions::default(), &Given::all())
    }

    /// Validated pipeline options: `base` (from a config file) with the flags that `given` says
    /// were on the command line applied over it.
    ///
    /// # Errors
    /// [`ArgError`] for a value out of range.
    pub fn options_over(&self, base: PanelizeOptions, given: &Given) -> Result<PanelizeOptions, ArgError> {
        let g = |id: &str| given.has(id);
        let mut o = base;
        if g("units") {
            o.units = self.units;
        }
        if g("surface") {
            o.surface_index = self.surface.unwrap_or(0);
        }
        if g("grid") || g("edge_length") {
            o.grid.density = density(self.grid, self.edge_length)?;
        }
        if g("pattern") {
            o.grid.pattern = self.pattern;
        }
        if g("handedness") {
            o.handedness = self.handedness;
        }
        if g("keep_topology") {
            o.keep_topology = self.keep_topology;
        }
        if g("cut") {
            o.cut = self.cut;
        }
        if g("layout") && self.layout.is_some() {
            o.layout = self.layout;
        }
        if !(self.symmetry_tolerance.is_finite() && self.symmetry_tolerance >= 0.0) {
            return Err(ArgError(format!("--symmetry-tolerance must be >= 0 mm, got {}", self.symmetry_tolerance)));
        }
        if g("symmetry_tolerance") {
            o.symmetry_tolerance_mm = self.symmetry_tolerance;
        }
        if g("relax_iterations") {
            o.relax.max_iterations = self.relax_iterations;
        }
        if !(self.rest_length_factor.is_finite() && self.rest_length_factor >= 0.0) {
            return Err(ArgError(format!("--rest-length-factor must be >= 0, got {}", self.rest_length_factor)));
        }
        if g("rest_length_factor") {
            o.relax.rest_length_factor = self.rest_length_factor;
        }
        let relax_given = given.on_command_line("relax_iterations") || given.on_command_line("rest_length_factor");
        if relax_given && o.relax_repeating_layouts.is_none() {
            o.relax_repeating_layouts = Some(true);
        }
        if !(self.min_angle.is_finite() && (0.0..60.0).contains(&self.min_angle)) {
            return Err(ArgError(format!(
                "--min-angle must be at least 0 and under 60 degrees, got {}",
                self.min_angle
            )));
        }
        if g("min_angle") {
            o.min_angle_deg = self.min_angle;
        }
        if !(self.max_edge_factor.is_finite() && self.max_edge_factor >= 1.0) {
            return Err(ArgError(format!("--max-edge-factor must be at least 1, got {}", self.max_edge_factor)));
        }
        if g("max_edge_factor") {
            o.max_edge_factor = self.max_edge_factor;
        }
        if let Some(deg) = self.heat_kink_max {
            if !(deg.is_finite() && deg > 0.0 && deg <= 180.0) {
                return Err(ArgError(format!("--heat-kink-max must be > 0 and at most 180 degrees, got {deg}")));
            }
            o.heat_kink_max_deg = Some(deg);
        }
        if let Some(mm) = self.heat_deviation_max {
            if !(mm.is_finite() && mm > 0.0) {
                return Err(ArgError(format!("--heat-deviation-max must be > 0 mm, got {mm}")));
            }
            o.heat_deviation_max_mm = Some(mm);
        }
        if g("release_iterations") {
            o.release.max_iterations = self.release_iterations;
        }
        if !(self.surface_weight.is_finite() && self.surface_weight >= 0.0) {
            return Err(ArgError(format!("--surface-weight must be >= 0, got {}", self.surface_weight)));
        }
        if g("surface_weight") {
            o.release.surface_weight = self.surface_weight;
        }
        if g("boundary") {
            o.release.boundary = self.boundary;
        }
        if g("method") {
            o.method = self.method;
        }
        if let Some(b) = self.max_deviation.iter().find(|b| !(b.is_finite() && **b >= 0.0)) {
            return Err(ArgError(format!("--max-deviation must be >= 0 mm, got {b}")));
        }
        if let Some(&budget) = self.max_deviation.first() {
            o.congruence.max_deviation_mm = budget;
            o.release.max_deviation_mm = Some(budget);
        }
        if g("types") && self.types.is_some() {
            o.congruence.max_types = self.types;
        }
        if let Some(t) = self.time_limit {
            if !(t.is_finite() && t >= 0.0) {
                return Err(ArgError(format!("--time-limit must be a number of seconds >= 0, got {t}")));
            }
            o.congruence.time_limit_s = Some(t);
        }
        for (flag, value, slot) in [
            ("--max-kink-change", self.max_kink_change, &mut o.congruence.max_kink_change_deg),
            ("--max-kink", self.max_kink, &mut o.congruence.max_kink_deg),
        ] {
            if let Some(d) = value {
                if !(d.is_finite() && (0.0..=180.0).contains(&d)) {
                    return Err(ArgError(format!("{flag} must be between 0 and 180 degrees, got {d}")));
                }
                *slot = Some(d);
            }
        }
        if let Some(w) = self.fairness {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ArgError(format!("--fairness must be a weight >= 0, got {w}")));
            }
            o.congruence.fairness = w;
        }
        // a flag of the other method would be silently ignored: refuse it
        let release_only = [
            ("variations", "--variations"),
            ("release_iterations", "--release-iterations"),
            ("surface_weight", "--surface-weight"),
            ("boundary", "--boundary"),
        ];
        let congruence_only = [
            ("types", "--types"),
            ("time_limit", "--time-limit"),
            ("max_kink_change", "--max-kink-change"),
            ("max_kink", "--max-kink"),
            ("fairness", "--fairness"),
        ];
        let (others, method) = match o.method {
            Method::Congruence => (&release_only[..], "release"),
            Method::Release => (&congruence_only[..], "congruence"),
        };
        if let Some((_, flag)) = others.iter().find(|(id, _)| given.on_command_line(id)) {
            return Err(ArgError(format!(
                "{flag} applies to --method {method}, but the method is {} (the default is congruence; \
                 --method release runs the paper's spring release)",
                o.method.name()
            )));
        }
        // the symmetry search runs only for the layouts that use it
        let searches = matches!(
            o.layout(),
            Layout::Symmetric | Layout::Quarter | Layout::Wedge | Layout::Kaleidoscope | Layout::Auto
        );
        if given.on_command_line("symmetry_tolerance") && !searches {
            return Err(ArgError(format!(
                "--symmetry-tolerance applies to the layouts that search for symmetry (symmetric, quarter, wedge, \
                 kaleidoscope, auto), but the layout is {}",
                o.layout().name()
            )));
        }
        if self.structure {
            let non_negative = [
                ("--glass-thickness", self.glass_thickness),
                ("--glass-density", self.glass_density),
                ("--member-density", self.member_density),
            ];
            for (flag, v) in non_negative {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ArgError(format!("{flag} must be >= 0, got {v}")));
                }
            }
            for (flag, v) in [("--member-e", self.member_e), ("--member-g", self.member_g)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ArgError(format!("{flag} must be > 0 MPa, got {v}")));
                }
            }
            let (width_mm, depth_mm, wall_mm) = self.section;
            o.structure = Some(FrameOptions {
                section: Section {
                    width_mm,
                    depth_mm,
                    wall_mm,
                    e_mpa: self.member_e,
                    g_mpa: self.member_g,
                    density_kg_m3: self.member_density,
                },
                glass_thickness_mm: self.glass_thickness,
                glass_density_kg_m3: self.glass_density,
                supports: self.supports,
                support_nodes: self.support_nodes.clone(),
            });
        }
        Ok(o)
    }
}

/// Checks a tolerance argument.
///
/// # Errors
/// [`ArgError`] for a negative or non-finite value.
pub fn check_tolerance(t: f64) -> Result<f64, ArgError> {
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(ArgError(format!("--tolerance must be >= 0 mm, got {t}")))
    }
}

/// Checks a variations argument.
///
/// # Errors
/// [`ArgError`] outside 1..=1000.
pub fn check_variations(n: usize) -> Result<usize, ArgError> {
    if (1..=1000).contains(&n) {
        Ok(n)
    } else {
        Err(ArgError(format!("--variations must be between 1 and 1000, got {n}")))
    }
}

/// Which flags were given on the command line. With a config file only those override it;
/// without one every flag applies (their defaults are the options' defaults).
#[derive(Debug, Clone, Default)]
pub struct Given {
    /// Whether a config file is in use.
    pub config: bool,
    /// The argument ids given on the command line.
    pub ids: std::collections::HashSet<String>,
}

impl Given {
    /// Every flag applies and none was given (the library's defaults, as in tests).
    pub fn all() -> Self {
        Self::default()
    }

    /// Whether the flag with this argument id applies.
    pub fn has(&self, id: &str) -> bool {
        !self.config || self.ids.contains(id)
    }

    /// Whether the flag with this argument id was on the command line.
    pub fn on_command_line(&self, id: &str) -> bool {
        self.ids.contains(id)
    }
}

#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Print the default config file (commented TOML) to stdout.
    #[arg(long)]
    pub print_default: bool,
}
