//! Wavefront OBJ surface meshes.
//!
//! A small reader of tessera's own rather than tobj: tobj stores positions as f32 (about 0.002 mm
//! of rounding at 30 m) and its errors carry no line numbers. It reads `v` (a fourth component is
//! ignored), `f` with every index form (`v`, `v/t`, `v//n`, `v/t/n`, negative = relative), and
//! `o`/`g` names; it ignores materials, normals and texture coordinates. Polygons are cut into
//! triangles by ear clipping in their best-fit plane (non-convex polygons too); vertices closer
//! than the weld tolerance are merged; faces that become degenerate are dropped and counted.

use std::io::BufRead;
use std::path::Path;

use glam::{DVec2, DVec3};

use super::weld::weld;
use super::ImportError;
use crate::geometry::{LengthUnit, Mesh};

/// Vertices closer than this (mm) are welded into one (default).
pub const DEFAULT_WELD_MM: f64 = 1e-3;

/// A mesh read from an OBJ file, in mm.
#[derive(Debug, Clone)]
pub struct ObjMesh {
    pub mesh: Mesh,
    /// Object / group names in order of appearance (`default` for faces before any).
    pub groups: Vec<String>,
    /// Group of every triangle.
    pub face_group: Vec<u32>,
    /// Polygons read (before triangulation).
    pub polygons: usize,
    /// Triangles dropped because they were degenerate (after welding).
    pub degenerate_dropped: usize,
    /// Vertices merged into another by welding.
    pub welded: usize,
    /// Line and point elements skipped.
    pub lines_and_points: usize,
}

fn at(file: &Path, line: usize, message: impl Into<String>) -> ImportError {
    ImportError::Invalid { file: file.to_path_buf(), path: format!("line {line}"), rule: message.into() }
}

/// Reads an OBJ mesh whose coordinates are in `units`, welding within `weld_mm`.
///
/// # Errors
/// [`ImportError`] with the file and line: unreadable text, a malformed number or index, an index
/// out of range, a non-finite coordinate, or a file without faces.
pub fn read_obj(reader: impl BufRead, file: &Path, units: LengthUnit, weld_mm: f64) -> Result<ObjMesh, ImportError> {
    let scale = units.to_mm();
    let mut raw: Vec<DVec3> = Vec::new();
    // polygons as runs of one flat index list: (start, length, group)
    let mut corners: Vec<usize> = Vec::new();
    let mut polygons: Vec<(usize, usize, u32)> = Vec::new();
    let mut groups: Vec<String> = Vec::new();
    let mut current: Option<u32> = None;
    let mut lines_and_points = 0;
    let mut reader = reader;
    let mut buf = String::new();
    let mut n = 0;
    loop {
        buf.clear();
        let read = reader.read_line(&mut buf).map_err(|source| ImportError::Io { file: file.to_path_buf(), source })?;
        if read == 0 {
            break;
        }
        n += 1;
        let line = buf.split('#').next().unwrap_or("").trim();
        let mut parts = line.split_whitespace();
        match parts.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for i in 0..3 {
                    let Some(c) = parts.next() else {
                        return Err(at(file, n, format!("a vertex needs 3 coordinates, found {i}")));
                    };
                    p[i] = c.parse::<f64>().map_err(|_| at(file, n, format!("'{c}' is not a number")))?;
                    if !p[i].is_finite() {
                        return Err(at(file, n, format!("vertex coordinate '{c}' is not finite")));
                    }
                }
                raw.push(DVec3::from_array(p) * scale);
            }
            Some("f") => {
                let start = corners.len();
                for token in parts {
                    let first = token.split('/').next().unwrap_or("");
                    let i: i64 = first.parse().map_err(|_| at(file, n, format!("'{token}' is not a vertex index")))?;
                    let resolved = match i {
                        0 => return Err(at(file, n, "vertex index 0 is invalid (OBJ counts from 1)")),
                        i if i > 0 => i - 1,
                        i => raw.len() as i64 + i,
                    };
                    if resolved < 0 || resolved as usize >= raw.len() {
                        return Err(at(file, n, format!("face refers to vertex {i} but only {} exist", raw.len())));
                    }
                    corners.push(resolved as usize);
                }
                let count = corners.len() - start;
                if count < 3 {
                    return Err(at(file, n, format!("a face needs 3 vertices, found {count}")));
                }
                let g = *current.get_or_insert_with(|| {
                    groups.push("default".into());
                    (groups.len() - 1) as u32
                });
                polygons.push((start, count, g));
            }
            Some("o") | Some("g") => {
                let name = parts.collect::<Vec<_>>().join(" ");
                let name = if name.is_empty() { "default".to_string() } else { name };
                let g = match groups.iter().position(|x| *x == name) {
                    Some(g) => g,
                    None => {
                        groups.push(name);
                        groups.len() - 1
                    }
                };
                current = Some(g as u32);
            }
            Some("l") | Some("p") => lines_and_points += 1,
            _ => {}
        }
    }
    if polygons.is_empty() {
        let what = if lines_and_points > 0 { "only lines or points" } else { "no elements" };
        return Err(ImportError::Unsupported {
            file: file.to_path_buf(),
            message: format!("the OBJ has no faces ({what}): tessera needs a surface mesh"),
        });
    }
    let (positions, remap, welded) = weld(&raw, weld_mm);
    let mut faces = Vec::new();
    let mut face_group = Vec::new();
    let mut degenerate_dropped = 0;
    let mut ring: Vec<usize> = Vec::new();
    for &(start, count, g) in &polygons {
        ring.clear();
        ring.extend(corners[start..start + count].iter().map(|i| remap[*i]));
        for t in triangulate(&ring, &positions) {
            let [a, b, c] = t;
            let area = (positions[b] - positions[a]).cross(positions[c] - positions[a]).length();
            if a == b || b == c || a == c || area == 0.0 {
                degenerate_dropped += 1;
                continue;
            }
            faces.push([a as u32, b as u32, c as u32]);
            face_group.push(g);
        }
    }
    Ok(ObjMesh {
        mesh: Mesh { positions, uvs: None, faces },
        groups,
        face_group,
        polygons: polygons.len(),
        degenerate_dropped,
        welded,
        lines_and_points,
    })
}

/// Reads an OBJ file from disk.
///
/// # Errors
/// See [`read_obj`].
pub fn read_obj_file(path: &Path, units: LengthUnit, weld_mm: f64) -> Result<ObjMesh, ImportError> {
    let f = std::fs::File::open(path).map_err(|source| ImportError::Io { file: path.to_path_buf(), source })?;
    read_obj(std::io::BufReader::new(f), path, units, weld_mm)
}

/// Ear clipping of a polygon (vertex ids into `positions`) in its best-fit (Newell) plane, keeping
/// the polygon's winding.
fn triangulate(ring: &[usize], positions: &[DVec3]) -> Vec<[usize; 3]> {
    if ring.len() == 3 {
        return vec![[ring[0], ring[1], ring[2]]];
    }
    let mut normal = DVec3::ZERO;
    for i in 0..ring.len() {
        let (a, b) = (positions[ring[i]], positions[ring[(i + 1) % ring.len()]]);
        normal += DVec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    let n = normal.normalize_or(DVec3::Z);
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let flat: Vec<DVec2> = ring.iter().map(|i| DVec2::new(positions[*i].dot(u), positions[*i].dot(v))).collect();
    let mut left: Vec<usize> = (0..ring.len()).collect();
    let mut out = Vec::with_capacity(ring.len() - 2);
    let cross = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
    while left.len() > 3 {
        let m = left.len();
        let mut clipped = false;
        for i in 0..m {
            let (ia, ib, ic) = (left[(i + m - 1) % m], left[i], left[(i + 1) % m]);
            let (a, b, c) = (flat[ia], flat[ib], flat[ic]);
            if cross(a, b, c) <= 0.0 {
                continue; // reflex or flat corner
            }
            let inside = left.iter().any(|&j| {
                j != ia && j != ib && j != ic && {
                    let p = flat[j];
                    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
                }
            });
            if !inside {
                out.push([ring[ia], ring[ib], ring[ic]]);
                left.remove(i);
                clipped = true;
                break;
            }
        }
        if !clipped {
            // no ear (self-intersecting or degenerate polygon): fall back to a fan
            for k in 1..left.len() - 1 {
                out.push([ring[left[0]], ring[left[k]], ring[left[k + 1]]]);
            }
            return out;
        }
    }
    out.push([ring[left[0]], ring[left[1]], ring[left[2]]]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<ObjMesh, ImportError> {
        read_obj(text.as_bytes(), Path::new("t.obj"), LengthUnit::M, DEFAULT_WELD_MM)
    }

    #[test]
    fn quads_and_concave_polygons_are_triangulated() {
        // an L-shaped hexagon (concave) and a quad, with every index form
        let m = read(
            "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\ng roof\nf 1/1 2/2/2 3//3 4 5 6\nf -6 -5 -4 -3\n",
        )
        .unwrap();
        assert_eq!(m.polygons, 2);
        assert_eq!(m.mesh.faces.len(), 4 + 2);
        assert_eq!(m.groups, vec!["roof".to_string()]);
        // the concave hexagon's triangles cover its area (3 m²) exactly, with its winding
        let area: f64 = (0..4).map(|f| m.mesh.face_area_vector(f).z / 2.0).sum();
        assert!((area - 3.0e6).abs() < 1e-6, "{area}");
        assert!((0..4).all(|f| m.mesh.face_area_vector(f).z > 0.0));
    }

    #[test]
    fn welding_and_degenerate_faces() {
        let m = read("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.0000001 0 0\nf 1 2 3\nf 4 2 3\nf 1 4 2\n").unwrap();
        assert_eq!(m.welded, 1);
        assert_eq!(m.mesh.vertex_count(), 3);
        assert_eq!(m.degenerate_dropped, 1);
        assert_eq!(m.mesh.faces.len(), 2);
    }

    #[test]
    fn errors_name_the_line() {
        let cases = [
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "line 4", "refers to vertex 9 but only 3 exist"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4", "index 0"),
            ("v 0 0 x\n", "line 1", "not a number"),
            ("v 0 0 nan\n", "line 1", "not finite"),
            ("v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3", "needs 3 vertices"),
        ];
        for (text, path, rule) in cases {
            match read(text) {
                Err(ImportError::Invalid { path: p, rule: r, .. }) => {
                    assert_eq!(p, path);
                    assert!(r.contains(rule), "{r}");
                }
                other => panic!("{text:?}: {other:?}"),
            }
        }
        let msg = read("v 0 0 0\nv 1 0 0\nl 1 2\n").unwrap_err().to_string();
        assert!(msg.starts_with("t.obj: ") && msg.contains("no faces"), "{msg}");
    }
}
