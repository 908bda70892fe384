//! tessera's native NURBS JSON (the layout in DESIGN.md), so surfaces round-trip.

use std::path::Path;

use serde_json::{json, Value};

use super::atomic::{write_atomic, WriteError};
use crate::geometry::NurbsSurface;

/// The native JSON value of `surface` (coordinates in mm).
pub fn native_json(surface: &NurbsSurface, name: &str) -> Value {
    let (cu, cv) = surface.counts();
    let (p, q) = surface.degrees();
    let mut points = Vec::with_capacity(cu);
    let mut weights = Vec::with_capacity(cu);
    for i in 0..cu {
        let mut row = Vec::with_capacity(cv);
        let mut wrow = Vec::with_capacity(cv);
        for j in 0..cv {
            let (pt, w) = surface.control_point(i, j);
            row.push(json!([pt.x, pt.y, pt.z]));
            wrow.push(json!(w));
        }
        points.push(Value::Array(row));
        weights.push(Value::Array(wrow));
    }
    json!({
        "name": name,
        "units": "mm",
        "degree_u": p,
        "degree_v": q,
        "knots_u": surface.knots_u().knots(),
        "knots_v": surface.knots_v().knots(),
        "control_points": points,
        "weights": weights,
    })
}

/// Writes `surface` as native JSON to `path`, atomically.
///
/// # Errors
/// [`WriteError`] naming the file.
pub fn write_native_json(surface: &NurbsSurface, name: &str, path: &Path) -> Result<(), WriteError> {
    let value = native_json(surface, name);
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, &value).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}
