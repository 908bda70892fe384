//! PLY (ASCII) with one colour per face — the colouring MeshLab shows natively. Coordinates in mm.

use std::io::Write;

use super::palette::Rgb;
use crate::geometry::Mesh;

/// Writes `mesh` with face `f` coloured `colour_of(f)`.
///
/// # Errors
/// Any error of `w`.
pub fn write_ply(mesh: &Mesh, colour_of: &dyn Fn(usize) -> Rgb, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "ply\nformat ascii 1.0\ncomment tessera panel layout, units mm")?;
    writeln!(w, "element vertex {}\nproperty double x\nproperty double y\nproperty double z", mesh.vertex_count())?;
    writeln!(
        w,
        "element face {}\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header",
        mesh.faces.len()
    )?;
    for p in &mesh.positions {
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
    }
    for (f, [a, b, c]) in mesh.faces.iter().enumerate() {
        let [r, g, bl] = colour_of(f).map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
        writeln!(w, "3 {a} {b} {c} {r} {g} {bl}")?;
    }
    Ok(())
}
