//! NURBS surface JSON in the layouts tessera reads: its own (see DESIGN.md), geomdl's exchange
//! JSON, COMPAS 2.x (and 1.x) `NurbsSurface`, the older compas_nurbs `BSpline` dictionary and the
//! Kratos SBM `Surfaces` file. The layout is recognised from the keys; each layout module turns
//! its raw fields into a control grid, and [`build`] validates that grid into a
//! [`NurbsSurface`], translating each broken rule into the JSON path of the field at fault.

mod cad;
mod compas;
mod geomdl;
mod kratos;
mod native;

use std::io::Read;
use std::path::Path;

use glam::DVec3;
use serde_json::Value;

use super::json_path::{Node, PathError, PathResult};
use super::limits::MAX_COORDINATE_MM;
use super::ImportError;
use crate::geometry::knots::KnotError;
use crate::geometry::nurbs::{Direction, NurbsError};
use crate::geometry::{LengthUnit, NurbsSurface};

/// Which JSON layout a file used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NurbsFormat {
    Native,
    Geomdl,
    Compas,
    CompasNurbs,
    KratosSbm,
    KratosCad,
}

impl NurbsFormat {
    /// A human name of the layout.
    pub fn name(self) -> &'static str {
        match self {
            Self::Native => "tessera NURBS JSON",
            Self::Geomdl => "geomdl exchange JSON",
            Self::Compas => "COMPAS NurbsSurface JSON",
            Self::CompasNurbs => "compas_nurbs BSpline JSON",
            Self::KratosSbm => "Kratos SBM NURBS JSON",
            Self::KratosCad => "Kratos / Cocodrilo trimmed B-rep (.cad.json)",
        }
    }
}

/// A surface and the name the file gave it (or `surface N`).
#[derive(Debug, Clone)]
pub struct NamedSurface {
    pub name: String,
    pub surface: NurbsSurface,
    /// Trim loops in the (u, v) plane (outer and holes), for a face of a trimmed B-rep.
    pub trim: Option<Vec<Vec<glam::DVec2>>>,
}

/// Every surface of a NURBS JSON file, in mm.
#[derive(Debug, Clone)]
pub struct NurbsDocument {
    pub format: NurbsFormat,
    /// The unit the file's coordinates were in (declared, or the caller's default).
    pub units: LengthUnit,
    /// Whether the file declared its unit.
    pub units_declared: bool,
    pub surfaces: Vec<NamedSurface>,
}

/// A control grid as read from a file, before validation: `points[i][j]` with i along u.
pub(crate) struct RawSurface {
    pub name: String,
    pub degree_u: usize,
    pub degree_v: usize,
    pub knots_u: Vec<f64>,
    pub knots_v: Vec<f64>,
    pub points: Vec<Vec<DVec3>>,
    pub weights: Option<Vec<Vec<f64>>>,
}

/// Where each part of a [`RawSurface`] lives in its file, for error messages.
pub(crate) trait Paths {
    fn degree(&self, d: Direction) -> String;
    fn knots(&self, d: Direction) -> String;
    fn point(&self, i: usize, j: usize) -> String;
    fn weight(&self, i: usize, j: usize) -> String;
    fn grid(&self) -> String;
}

/// Validates a raw grid into a surface scaled to mm, translating a broken rule into its path.
pub(crate) fn build(raw: RawSurface, to_mm: f64, paths: &dyn Paths) -> PathResult<NamedSurface> {
    let points: Vec<Vec<DVec3>> = raw.points.iter().map(|r| r.iter().map(|p| *p * to_mm).collect()).collect();
    // as for a mesh vertex: a control point beyond 10⁶ km is not a design's (the products of such
    // coordinates in the layouts and solvers would overflow)
    for (i, row) in points.iter().enumerate() {
        for (j, p) in row.iter().enumerate() {
            let far = p.abs().max_element();
            if far.is_finite() && far > MAX_COORDINATE_MM {
                return Err(PathError::new(
                    paths.point(i, j),
                    format!(
                        "the control point lies {far:.3e} mm from the origin, beyond the largest coordinate tessera \
                         reads ({MAX_COORDINATE_MM:e} mm); check the file's units (--units) and that its control \
                         points are a design's"
                    ),
                ));
            }
        }
    }
    NurbsSurface::new(raw.degree_u, raw.degree_v, raw.knots_u, raw.knots_v, &points, raw.weights.as_deref())
        .map(|surface| NamedSurface { name: raw.name, surface, trim: None })
        .map_err(|e| match e {
            NurbsError::EmptyGrid => PathError::new(paths.grid(), "the control grid is empty"),
            NurbsError::Ragged { row, expected, found } => PathError::new(
                paths.grid(),
                format!("control grid is ragged: row {row} has {found} points, row 0 has {expected}"),
            ),
            NurbsError::WeightShape { row } => {
                PathError::new(paths.weight(row, 0), "weights do not have the control grid's shape")
            }
            NurbsError::CoordinateNotFinite { i, j } => PathError::new(paths.point(i, j), "coordinate is not finite"),
            NurbsError::BadWeight { i, j, value } => {
                PathError::new(paths.weight(i, j), format!("weight {value} must be finite and > 0"))
            }
            NurbsError::WeightRatio { i, j, value, smallest } => PathError::new(
                paths.weight(i, j),
                format!(
                    "weight {value:e} and the net's smallest, {smallest:e}, are more than a factor {:e} apart: such \
                     a surface collapses onto a few control points; rescale the weights",
                    crate::geometry::nurbs::MAX_WEIGHT_RATIO
                ),
            ),
            NurbsError::Knots { direction, source } => {
                let path = match source {
                    KnotError::DegreeTooLow { .. } | KnotError::TooFewPoints { .. } => paths.degree(direction),
                    KnotError::NotFinite { index } | KnotError::Decreasing { index, .. } => {
                        format!("{}[{index}]", paths.knots(direction))
                    }
                    _ => paths.knots(direction),
                };
                PathError::new(path, source.to_string())
            }
        })
}

/// Checks that a flat control-point list (u varying fastest) holds `count_u × count_v` points, as
/// the knot vectors and degrees imply.
pub(crate) fn check_flat_count(node: &Node<'_>, found: usize, count_u: usize, count_v: usize) -> PathResult<()> {
    if found == count_u * count_v && found > 0 {
        return Ok(());
    }
    Err(PathError::new(
        &node.path,
        format!(
            "holds {found} points but the knot vectors and degrees imply {count_u} × {count_v} = {}",
            count_u * count_v
        ),
    ))
}

/// Reads a point of 3 coordinates at `node`.
pub(crate) fn point3(node: &Node<'_>) -> PathResult<DVec3> {
    let v = node.point(3, 3)?;
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// Reads a NURBS JSON document.
///
/// `file` names the input in errors; `default_units` applies when the file declares none.
///
/// # Errors
/// [`ImportError`] naming the file and, for a broken rule, the JSON path and the rule.
pub fn read_nurbs_json(
    mut reader: impl Read,
    file: &Path,
    default_units: LengthUnit,
) -> Result<NurbsDocument, ImportError> {
    let mut text = String::new();
    reader.read_to_string(&mut text).map_err(|source| ImportError::Io { file: file.to_path_buf(), source })?;
    let value: Value = serde_json::from_str(&text).map_err(|e| ImportError::Json {
        file: file.to_path_buf(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let root = Node::root(&value);
    let format = detect(&value).map_err(|m| ImportError::unsupported(file, m))?;
    let units = match root.opt("units") {
        Some(u) => Some(
            u.str()
                .and_then(|s| s.parse::<LengthUnit>().map_err(|m| PathError::new(&u.path, m)))
                .map_err(|e| ImportError::invalid(file, e))?,
        ),
        None => None,
    };
    let units_declared = units.is_some();
    let units = units.unwrap_or(default_units);
    let to_mm = units.to_mm();
    let surfaces = match format {
        NurbsFormat::Native => native::read(&root, to_mm),
        NurbsFormat::Geomdl => geomdl::read(&root, to_mm),
        NurbsFormat::Compas => compas::read(&root, to_mm),
        NurbsFormat::CompasNurbs => compas::read_compas_nurbs(&root, to_mm),
        NurbsFormat::KratosSbm => kratos::read(&root, to_mm),
        NurbsFormat::KratosCad => cad::read(&root, to_mm),
    }
    .map_err(|e| ImportError::invalid(file, e))?;
    if surfaces.is_empty() {
        return Err(ImportError::unsupported(file, format!("the {} file holds no surface", format.name())));
    }
    Ok(NurbsDocument { format, units, units_declared, surfaces })
}

/// Reads a NURBS JSON file from disk.
///
/// # Errors
/// See [`read_nurbs_json`].
pub fn read_nurbs_json_file(path: &Path, default_units: LengthUnit) -> Result<NurbsDocument, ImportError> {
    let bytes = super::read_input(path)?;
    read_nurbs_json(bytes.as_slice(), path, default_units)
}

/// Recognises the layout from the keys, or says what the file seems to be instead.
fn detect(v: &Value) -> Result<NurbsFormat, String> {
    let Some(obj) = v.as_object() else {
        return Err("expected a JSON object describing a NURBS surface".into());
    };
    let has = |k: &str| obj.contains_key(k);
    if has("breps") {
        return Ok(NurbsFormat::KratosCad);
    }
    if has("shape") {
        return Ok(NurbsFormat::Geomdl);
    }
    if has("Surfaces") {
        return Ok(NurbsFormat::KratosSbm);
    }
    if let Some(dtype) = obj.get("dtype").and_then(Value::as_str) {
        return if dtype.contains("NurbsSurface") {
            Ok(NurbsFormat::Compas)
        } else {
            Err(format!("this is a COMPAS '{dtype}', not a NurbsSurface"))
        };
    }
    if has("mults_u") || has("u_mults") {
        return Ok(NurbsFormat::Compas);
    }
    if has("knots_u") && has("control_points") {
        return Ok(NurbsFormat::Native);
    }
    if has("knot_vector") && has("control_points") {
        return Ok(NurbsFormat::CompasNurbs);
    }
    if has("vertex") && has("face") {
        return Err("this is a COMPAS mesh (vertex/face data), not a NURBS surface".into());
    }
    Err("no NURBS surface layout recognised: expected tessera's (degree_u, knots_u, control_points), geomdl's (shape), \
         COMPAS's (dtype NurbsSurface), compas_nurbs's (knot_vector) or Kratos's (Surfaces) keys"
        .into())
}
