//! PLY meshes, ASCII and binary (either byte order), as MeshLab, CloudCompare and most scanners
//! write them, parsed by ply-rs-bw: the `vertex` element's `x`, `y`, `z` (of any numeric type)
//! and the `face` element's `vertex_indices` (or `vertex_index`) lists; every other element and
//! property is read past. Units, welding, limits and the triangulation of polygons are the OBJ
//! reader's, so a mesh reads the same from either format.

use std::io::Cursor;
use std::path::Path;

use glam::DVec3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{Encoding, Property, PropertyAccess, PropertyAccessResult};

use super::limits::{MAX_TRIANGLES, MAX_VERTICES};
use super::obj::{keep_sound, triangulate, ObjMesh};
use super::weld::{weld, NonFinite};
use super::ImportError;
use crate::geometry::{LengthUnit, Mesh};

/// A property's value as a number (lists are not numbers).
fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => f64::from(v),
        Property::UChar(v) => f64::from(v),
        Property::Short(v) => f64::from(v),
        Property::UShort(v) => f64::from(v),
        Property::Int(v) => f64::from(v),
        Property::UInt(v) => f64::from(v),
        Property::Float(v) => f64::from(v),
        Property::Double(v) => v,
        _ => return None,
    })
}

/// A list property as vertex numbers (`None` for a scalar, or a list of floats).
fn indices(p: Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
        Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
        Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
        Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
        Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
        Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
        _ => return None,
    })
}

/// A vertex: its coordinates and which of them the file gave.
struct PlyVertex {
    p: [f64; 3],
    given: u8,
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        Self { p: [0.0; 3], given: 0 }
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        let k = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return PropertyAccessResult::Ignored,
        };
        match scalar(&property) {
            Some(v) => {
                self.p[k] = v;
                self.given |= 1 << k;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

/// A face: its corners' vertex numbers.
struct PlyFace(Option<Vec<i64>>);

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        Self(None)
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if !matches!(name, "vertex_indices" | "vertex_index") {
            return PropertyAccessResult::Ignored;
        }
        match indices(property) {
            Some(v) => {
                self.0 = Some(v);
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

/// Any other element, read past.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Self
    }
}

/// Reads a PLY mesh whose coordinates are in `units`, welding within `weld_mm`; the result is
/// the OBJ reader's (one group, `default`).
///
/// # Errors
/// [`ImportError`] naming the file: a malformed header or payload (with its line for ASCII), no
/// `vertex` element or no `x`, `y`, `z`, no `face` element, a corner index out of range, counts
/// beyond the limits, a non-finite coordinate.
pub fn read_ply(bytes: &[u8], file: &Path, units: LengthUnit, weld_mm: f64) -> Result<ObjMesh, ImportError> {
    let bad = |message: String| ImportError::Invalid { file: file.to_path_buf(), path: "PLY".into(), rule: message };
    let mut reader = Reader::new(Cursor::new(bytes));
    let parser = Parser::<PlyVertex>::new();
    let header = parser.read_header(&mut reader).map_err(|e| bad(format!("not a readable PLY header: {e}")))?;
    let vertex_count = header.elements.get("vertex").map_or(0, |e| e.count);
    let face_count = header.elements.get("face").map_or(0, |e| e.count);
    if vertex_count == 0 || face_count == 0 {
        return Err(ImportError::unsupported(
            file,
            format!(
                "the PLY has {vertex_count} vertices and {face_count} faces: tessera needs a surface mesh (a `vertex` \
                 and a `face` element)"
            ),
        ));
    }
    if vertex_count > MAX_VERTICES || face_count > MAX_TRIANGLES {
        return Err(ImportError::unsupported(
            file,
            format!(
                "the PLY declares {vertex_count} vertices and {face_count} faces, beyond the {MAX_VERTICES} vertices \
                 and {MAX_TRIANGLES} triangles tessera reads"
            ),
        ));
    }
    // (a binary element cannot be smaller than a byte a vertex, an ASCII one than two)
    let least = if header.encoding == Encoding::Ascii { 2 } else { 1 };
    if vertex_count.saturating_add(face_count).saturating_mul(least) > bytes.len() {
        return Err(bad(format!(
            "the header declares {vertex_count} vertices and {face_count} faces, more than the file's {} bytes hold",
            bytes.len()
        )));
    }
    let (mut raw, mut polygons): (Vec<DVec3>, Vec<Vec<i64>>) = (Vec::new(), Vec::new());
    let scale = units.to_mm();
    for element in header.elements.values() {
        let read = |e: ply_rs_bw::parser::ParseError| bad(format!("element `{}`: {e}", element.name));
        match element.name.as_str() {
            "vertex" => {
                let vertices =
                    Parser::<PlyVertex>::new().read_payload_for_element(&mut reader, element, &header).map_err(read)?;
                if let Some(v) = vertices.iter().position(|v| v.given != 0b111) {
                    return Err(bad(format!("vertex {} has no x, y and z", v + 1)));
                }
                raw = vertices.iter().map(|v| DVec3::from_array(v.p) * scale).collect();
            }
            "face" => {
                let faces =
                    Parser::<PlyFace>::new().read_payload_for_element(&mut reader, element, &header).map_err(read)?;
                polygons = Vec::with_capacity(faces.len());
                for (k, f) in faces.into_iter().enumerate() {
                    polygons.push(f.0.ok_or_else(|| bad(format!("face {} has no vertex_indices list", k + 1)))?);
                }
            }
            _ => {
                Parser::<Skipped>::new().read_payload_for_element(&mut reader, element, &header).map_err(read)?;
            }
        }
    }
    let n = raw.len() as i64;
    for (k, p) in polygons.iter().enumerate() {
        if let Some(&i) = p.iter().find(|&&i| i < 0 || i >= n) {
            return Err(bad(format!("face {} names vertex {i}, but the vertices are 0 to {}", k + 1, n - 1)));
        }
    }
    let welded = weld(raw, weld_mm).map_err(|NonFinite(i)| {
        ImportError::unsupported(file, format!("vertex {} has a non-finite coordinate", i + 1))
    })?;
    let positions = &welded.positions;
    super::limits::check_extent(positions).map_err(|message| ImportError::unsupported(file, message))?;
    let (mut faces, mut dropped, mut ring, mut triangles) = (Vec::new(), 0, Vec::new(), Vec::new());
    for p in &polygons {
        ring.clear();
        ring.extend(p.iter().map(|&i| welded.index(i as u32) as usize));
        triangles.clear();
        if ring.len() >= 3 {
            triangulate(&ring, positions, &mut triangles);
        } else {
            dropped += 1;
        }
        dropped += keep_sound(&triangles, positions, |f| faces.push(f));
        if faces.len() > MAX_TRIANGLES {
            return Err(ImportError::unsupported(file, format!("more than {MAX_TRIANGLES} triangles")));
        }
    }
    let face_group = vec![0; faces.len()];
    Ok(ObjMesh {
        welded: welded.merged,
        mesh: Mesh { positions: welded.positions, uvs: None, faces },
        groups: vec!["default".into()],
        face_group,
        polygons: polygons.len(),
        degenerate_dropped: dropped,
        lines_and_points: 0,
    })
}

/// Reads a PLY file from disk (a regular file within the size limit).
///
/// # Errors
/// See [`read_ply`].
pub fn read_ply_file(path: &Path, units: LengthUnit, weld_mm: f64) -> Result<ObjMesh, ImportError> {
    let bytes = super::read_input(path)?;
    read_ply(&bytes, path, units, weld_mm)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE_ASCII: &str = "ply\nformat ascii 1.0\ncomment two triangles and a quad\nelement vertex 5\n\
        property float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 2\n\
        property list uchar int vertex_indices\nend_header\n0 0 0 255\n1 0 0 0\n1 1 0 0\n0 1 0 0\n2 2 0 0\n\
        4 0 1 2 3\n3 1 4 2\n";

    #[test]
    fn an_ascii_quad_and_triangle_read_in_metres() {
        let m = read_ply(SQUARE_ASCII.as_bytes(), Path::new("sq.ply"), LengthUnit::M, 1e-3).unwrap();
        assert_eq!((m.mesh.positions.len(), m.mesh.faces.len(), m.polygons), (5, 3, 2));
        assert_eq!(m.mesh.positions[2], DVec3::new(1_000.0, 1_000.0, 0.0));
        assert!(m.mesh.validate().is_empty(), "{:?}", m.mesh.validate());
    }

    #[test]
    fn a_binary_file_of_either_byte_order_reads_the_same() {
        let points = [[0.0f32, 0.0, 0.0], [1000.0, 0.0, 0.0], [0.0, 1000.0, 5.0]];
        for (order, little) in [("binary_little_endian", true), ("binary_big_endian", false)] {
            let mut bytes = format!(
                "ply\nformat {order} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 1\nproperty list uchar uint vertex_indices\nend_header\n"
            )
            .into_bytes();
            for p in points {
                for c in p {
                    bytes.extend_from_slice(&if little { c.to_le_bytes() } else { c.to_be_bytes() });
                }
            }
            bytes.push(3);
            for i in [0u32, 1, 2] {
                bytes.extend_from_slice(&if little { i.to_le_bytes() } else { i.to_be_bytes() });
            }
            let m = read_ply(&bytes, Path::new("t.ply"), LengthUnit::Mm, 1e-3).unwrap();
            assert_eq!(m.mesh.faces, [[0, 1, 2]], "{order}");
            assert_eq!(m.mesh.positions[2], DVec3::new(0.0, 1000.0, 5.0), "{order}");
        }
    }

    #[test]
    fn bad_files_are_refused_with_the_file_named() {
        let cases = [
            ("not a ply", "not a readable PLY header"),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n",
                "0 faces",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
                "names vertex 7",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n",
                "beyond the",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n",
                "more than the file",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0\n1 0\n0 1\n3 0 1 2\n",
                "has no x, y and z",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n",
                "element `vertex`",
            ),
        ];
        for (text, expected) in cases {
            let e = read_ply(text.as_bytes(), Path::new("bad.ply"), LengthUnit::Mm, 1e-3).unwrap_err().to_string();
            assert!(e.contains("bad.ply") && e.contains(expected), "{expected}: {e}");
        }
    }
}
