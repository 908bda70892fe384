//! Wavefront OBJ + MTL of a panel layout: one object, group and material per panel type (`o`, `g`
//! and `usemtl`, since some readers ignore `g`), shared vertices, and `Kd` set to the type's
//! colour. OBJ has no units and no up axis of its own; panels.obj is written as Blender's,
//! MeshLab's and three.js's importers take an OBJ by default — metres, +Y up — unless
//! `--obj-units` / `--obj-up` say otherwise (see [`ObjFrame`]), and its first line says which.

use std::io::Write;
use std::path::Path;
use std::str::FromStr;

use glam::DVec3;

use super::atomic::{write_atomic, WriteError};
use super::palette::type_colour;
use crate::geometry::{LengthUnit, Mesh};
use crate::panels::PanelLayout;

/// Which axis of a written file is up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxis {
    /// +Y up (Blender's OBJ importer, three.js, MeshLab's view): tessera's (x, y, z) is written
    /// as (x, z, −y), a proper rotation, so handedness and the panels' winding survive.
    #[default]
    Y,
    /// +Z up, as tessera, Rhino and most CAD work.
    Z,
}

impl FromStr for UpAxis {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "y" | "Y" | "+y" | "+Y" => Ok(Self::Y),
            "z" | "Z" | "+z" | "+Z" => Ok(Self::Z),
            _ => Err(format!("unknown up axis '{s}' (expected y or z)")),
        }
    }
}

/// The unit and up axis an OBJ is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjFrame {
    pub units: LengthUnit,
    pub up: UpAxis,
}

impl Default for ObjFrame {
    /// Metres, +Y up: what Blender's, MeshLab's and three.js's OBJ importers assume.
    fn default() -> Self {
        Self { units: LengthUnit::M, up: UpAxis::Y }
    }
}

impl ObjFrame {
    /// tessera's point (mm, +Z up) in this frame.
    pub fn apply(self, p: DVec3) -> DVec3 {
        let q = p / self.units.to_mm();
        match self.up {
            UpAxis::Z => q,
            UpAxis::Y => DVec3::new(q.x, q.z, -q.y),
        }
    }

    /// How the header names the frame: `units m, up +Y`.
    pub fn describe(self) -> String {
        let up = match self.up {
            UpAxis::Y => "+Y (tessera's +Z)",
            UpAxis::Z => "+Z",
        };
        format!("units {}, up {up}", self.units)
    }
}

/// Writes the OBJ of `layout` to `w` in `frame`, referencing material library `mtl_name`.
///
/// # Errors
/// Any error of `w`.
pub fn write_obj(layout: &PanelLayout, frame: ObjFrame, mtl_name: &str, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(
        w,
        "# tessera panel layout: {} panels, {} types, {}",
        layout.panel_count(),
        layout.types.len(),
        frame.describe()
    )?;
    writeln!(w, "mtllib {mtl_name}")?;
    for p in &layout.mesh.positions {
        let q = frame.apply(*p);
        writeln!(w, "v {} {} {}", q.x, q.y, q.z)?;
    }
    // faces grouped by type, in panel order within a type
    let mut by_type: Vec<Vec<usize>> = vec![Vec::new(); layout.types.len()];
    for (p, t) in layout.panel_type.iter().enumerate() {
        by_type[*t as usize].push(p);
    }
    for (t, panels) in by_type.iter().enumerate() {
        let label = &layout.types[t].label;
        writeln!(w, "o {label}\ng {label}\nusemtl {label}")?;
        for &p in panels {
            let [a, b, c] = layout.mesh.faces[p];
            writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
        }
    }
    Ok(())
}

/// Writes a plain mesh as OBJ in `units`: one `o`/`g` per named group of faces (`face_group[f]`
/// indexes `groups`), shared vertices.
///
/// # Errors
/// Any error of `w`.
pub fn write_mesh_obj(
    mesh: &Mesh,
    groups: &[String],
    face_group: &[u32],
    units: LengthUnit,
    w: &mut dyn Write,
) -> std::io::Result<()> {
    let scale = 1.0 / units.to_mm();
    writeln!(w, "# tessera mesh: {} vertices, {} triangles, units {units}", mesh.vertex_count(), mesh.faces.len())?;
    for p in &mesh.positions {
        let q = *p * scale;
        writeln!(w, "v {} {} {}", q.x, q.y, q.z)?;
    }
    let mut by_group: Vec<Vec<usize>> = vec![Vec::new(); groups.len().max(1)];
    for f in 0..mesh.faces.len() {
        let g = face_group.get(f).map_or(0, |g| *g as usize).min(by_group.len() - 1);
        by_group[g].push(f);
    }
    for (g, faces) in by_group.iter().enumerate() {
        if faces.is_empty() {
            continue;
        }
        let name = groups.get(g).map_or("mesh", String::as_str).replace(char::is_whitespace, "_");
        writeln!(w, "o {name}\ng {name}")?;
        for &f in faces {
            let [a, b, c] = mesh.faces[f];
            writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
        }
    }
    Ok(())
}

/// Writes the MTL of `layout` to `w`.
///
/// # Errors
/// Any error of `w`.
pub fn write_mtl(layout: &PanelLayout, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "# tessera panel types")?;
    for (t, ty) in layout.types.iter().enumerate() {
        let [r, g, b] = type_colour(t);
        writeln!(w, "newmtl {}\nKd {r:.6} {g:.6} {b:.6}\nKa 0 0 0\nKs 0 0 0\nd 1\nillum 1", ty.label)?;
    }
    Ok(())
}

/// Writes `panels.obj`-style `obj_path` and its `.mtl` beside it, atomically.
///
/// # Errors
/// [`WriteError`] naming the file that failed.
pub fn write_obj_files(layout: &PanelLayout, frame: ObjFrame, obj_path: &Path) -> Result<(), WriteError> {
    let mtl_path = obj_path.with_extension("mtl");
    let mtl_name = mtl_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    write_atomic(&mtl_path, |w| write_mtl(layout, w))?;
    write_atomic(obj_path, |w| write_obj(layout, frame, &mtl_name, w))
}
