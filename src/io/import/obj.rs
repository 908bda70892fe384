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
use rayon::prelude::*;

use super::weld::{weld, NonFinite};
use super::ImportError;
use crate::geometry::{LengthUnit, Mesh};

/// Vertices closer than this (mm) are welded into one (default).
pub const DEFAULT_WELD_MM: f64 = 1e-3;

/// A polygon mesh read from an OBJ (or a PLY) file, in mm.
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
    let mut reader = reader;
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes).map_err(|source| ImportError::Io { file: file.to_path_buf(), source })?;
    read_obj_bytes(&bytes, file, units, weld_mm, CHUNK_BYTES)
}

/// Reads an OBJ file from disk.
///
/// # Errors
/// See [`read_obj`].
pub fn read_obj_file(path: &Path, units: LengthUnit, weld_mm: f64) -> Result<ObjMesh, ImportError> {
    let bytes = super::read_input(path)?;
    read_obj_bytes(&bytes, path, units, weld_mm, CHUNK_BYTES)
}

/// The text is parsed in chunks of about this many bytes (cut at line ends), in parallel.
const CHUNK_BYTES: usize = 1 << 18;

/// The elements of one chunk of lines, with indices and line numbers local to it.
#[derive(Default)]
struct Chunk {
    lines: usize,
    positions: Vec<DVec3>,
    /// Vertex indices as written (1-based, or negative for relative).
    corners: Vec<i64>,
    polygons: Vec<Polygon>,
    /// `o` / `g` names in order.
    names: Vec<String>,
    lines_and_points: usize,
    /// The first malformed line (local number, message); parsing stops there.
    error: Option<(usize, String)>,
}

struct Polygon {
    /// First corner in the chunk's `corners`, and their count.
    start: usize,
    count: usize,
    /// Local line number.
    line: usize,
    /// Vertices of the chunk read before the face.
    vertices_before: usize,
    /// The chunk's last name before the face (`None`: the group carried in from before).
    name: Option<usize>,
}

fn read_obj_bytes(
    bytes: &[u8],
    file: &Path,
    units: LengthUnit,
    weld_mm: f64,
    chunk_bytes: usize,
) -> Result<ObjMesh, ImportError> {
    let scale = units.to_mm();
    let chunks: Vec<Chunk> = line_chunks(bytes, chunk_bytes).into_par_iter().map(|c| parse_chunk(c, scale)).collect();
    // global vertex and line counts before each chunk
    let (mut vertices_before, mut lines_before) = (Vec::with_capacity(chunks.len()), Vec::with_capacity(chunks.len()));
    let (mut vertex_count, mut line_count) = (0, 0);
    for c in &chunks {
        vertices_before.push(vertex_count);
        lines_before.push(line_count);
        vertex_count += c.positions.len();
        line_count += c.lines;
    }
    // corners resolved to vertex numbers, each chunk checked on its own; the first error in the
    // file is the first chunk's that has one (a bad index before the line that stopped its parse)
    let corners: Vec<Result<Vec<u32>, (usize, String)>> =
        chunks.par_iter().zip(&vertices_before).map(|(c, &before)| resolve_corners(c, before)).collect();
    let mut resolved = Vec::with_capacity(chunks.len());
    for ((c, r), &lines) in chunks.iter().zip(corners).zip(&lines_before) {
        match (r, &c.error) {
            (Err((line, message)), _) => return Err(at(file, lines + line, message)),
            (Ok(_), Some((line, message))) => return Err(at(file, lines + line, message.clone())),
            (Ok(r), None) => resolved.push(r),
        }
    }
    // groups in order of appearance (a face before any `o` / `g` opens "default"); per chunk, the
    // group its first faces carry in and the group of each of its names
    let mut groups: Vec<String> = Vec::new();
    let mut current: Option<u32> = None;
    let mut chunk_groups: Vec<(u32, Vec<u32>)> = Vec::with_capacity(chunks.len());
    let group_of = |groups: &mut Vec<String>, name: &str| match groups.iter().position(|x| x == name) {
        Some(g) => g as u32,
        None => {
            groups.push(name.to_string());
            (groups.len() - 1) as u32
        }
    };
    for c in &chunks {
        if current.is_none() && c.polygons.first().is_some_and(|p| p.name.is_none()) {
            current = Some(group_of(&mut groups, "default"));
        }
        let ids: Vec<u32> = c.names.iter().map(|n| group_of(&mut groups, n)).collect();
        // only read for faces before the chunk's first name, which exist only if set above
        chunk_groups.push((current.unwrap_or(u32::MAX), ids));
        if let Some(&last) = chunk_groups.last().and_then(|(_, ids)| ids.last()) {
            current = Some(last);
        }
    }
    let polygons: usize = chunks.iter().map(|c| c.polygons.len()).sum();
    let lines_and_points = chunks.iter().map(|c| c.lines_and_points).sum();
    if polygons == 0 {
        let what = if lines_and_points > 0 { "only lines or points" } else { "no elements" };
        return Err(ImportError::Unsupported {
            file: file.to_path_buf(),
            message: format!("the OBJ has no faces ({what}): tessera needs a surface mesh"),
        });
    }
    let mut raw: Vec<DVec3> = Vec::with_capacity(vertex_count);
    for c in &chunks {
        raw.extend_from_slice(&c.positions);
    }
    // (the parser refused non-finite coordinates, naming the line)
    let welded = weld(raw, weld_mm).map_err(|NonFinite(i)| ImportError::Unsupported {
        file: file.to_path_buf(),
        message: format!("vertex {} has a non-finite coordinate", i + 1),
    })?;
    let positions = &welded.positions;
    super::limits::check_extent(positions)
        .map_err(|message| ImportError::Unsupported { file: file.to_path_buf(), message })?;
    // triangles of every polygon, per chunk in parallel, faces made degenerate dropped
    let per_chunk: Vec<(Vec<[u32; 3]>, Vec<u32>, usize)> = (&chunks, &resolved, &chunk_groups)
        .into_par_iter()
        .map(|(c, corners, (carried, ids))| {
            let mut faces = Vec::with_capacity(c.polygons.len());
            let mut groups = Vec::with_capacity(c.polygons.len());
            let mut dropped = 0;
            let mut ring = Vec::new();
            let mut triangles = Vec::new();
            for p in &c.polygons {
                ring.clear();
                ring.extend(corners[p.start..p.start + p.count].iter().map(|i| welded.index(*i) as usize));
                triangles.clear();
                triangulate(&ring, positions, &mut triangles);
                let g = p.name.map_or(*carried, |k| ids[k]);
                dropped += keep_sound(&triangles, positions, |f| {
                    faces.push(f);
                    groups.push(g);
                });
            }
            (faces, groups, dropped)
        })
        .collect();
    let total: usize = per_chunk.iter().map(|c| c.0.len()).sum();
    let (mut faces, mut face_group) = (Vec::with_capacity(total), Vec::with_capacity(total));
    let mut degenerate_dropped = 0;
    for (f, g, d) in per_chunk {
        faces.extend_from_slice(&f);
        face_group.extend_from_slice(&g);
        degenerate_dropped += d;
    }
    Ok(ObjMesh {
        welded: welded.merged,
        mesh: Mesh { positions: welded.positions, uvs: None, faces },
        groups,
        face_group,
        polygons,
        degenerate_dropped,
        lines_and_points,
    })
}

/// Passes each of `triangles` that is not degenerate (a repeated corner, or no area after
/// welding) to `keep`; returns how many were dropped.
pub(super) fn keep_sound(triangles: &[[usize; 3]], positions: &[DVec3], mut keep: impl FnMut([u32; 3])) -> usize {
    let mut dropped = 0;
    for &[a, b, c] in triangles {
        let area = (positions[b] - positions[a]).cross(positions[c] - positions[a]).length();
        if a == b || b == c || a == c || area == 0.0 {
            dropped += 1;
        } else {
            keep([a as u32, b as u32, c as u32]);
        }
    }
    dropped
}

/// `bytes` cut into pieces of about `size` bytes, each ending after a line break (the last at
/// the end of the text).
fn line_chunks(bytes: &[u8], size: usize) -> Vec<&[u8]> {
    let mut out = Vec::with_capacity(bytes.len() / size.max(1) + 1);
    let mut rest = bytes;
    while !rest.is_empty() {
        let cut = match rest.get(size.max(1)..).and_then(|tail| tail.iter().position(|b| *b == b'\n')) {
            Some(k) => size.max(1) + k + 1,
            None => rest.len(),
        };
        let (head, tail) = rest.split_at(cut);
        out.push(head);
        rest = tail;
    }
    out
}

/// Parses one chunk of whole lines (`v`, `f`, `o`, `g`, `l`, `p`; the rest ignored).
fn parse_chunk(text: &[u8], scale: f64) -> Chunk {
    let mut c = Chunk::default();
    let mut start = 0;
    // every chunk but the last ends in a line break, so its line count is its break count
    for end in memchr::memchr_iter(b'\n', text).chain([text.len()]) {
        c.lines += usize::from(end < text.len());
        let number = c.lines + usize::from(end == text.len());
        if let Err(message) = parse_line(&mut c, &text[start..end], number, scale) {
            c.error = Some((number, message));
            break;
        }
        start = (end + 1).min(text.len());
    }
    c
}

fn parse_line(c: &mut Chunk, line: &[u8], number: usize, scale: f64) -> Result<(), String> {
    let line = memchr::memchr(b'#', line).map_or(line, |k| &line[..k]);
    let mut parts = line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty());
    match parts.next() {
        Some(b"v") => {
            let mut p = [0.0; 3];
            for (i, x) in p.iter_mut().enumerate() {
                let Some(t) = parts.next() else {
                    return Err(format!("a vertex needs 3 coordinates, found {i}"));
                };
                let text = || String::from_utf8_lossy(t);
                *x = std::str::from_utf8(t)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .ok_or_else(|| format!("'{}' is not a number", text()))?;
                if !x.is_finite() {
                    return Err(format!("vertex coordinate '{}' is not finite", text()));
                }
            }
            c.positions.push(DVec3::from_array(p) * scale);
        }
        Some(b"f") => {
            let start = c.corners.len();
            for t in parts {
                let first = t.split(|b| *b == b'/').next().unwrap_or_default();
                let i = parse_index(first)
                    .ok_or_else(|| format!("'{}' is not a vertex index", String::from_utf8_lossy(t)))?;
                if i == 0 {
                    return Err("vertex index 0 is invalid (OBJ counts from 1)".into());
                }
                c.corners.push(i);
            }
            let count = c.corners.len() - start;
            if count < 3 {
                return Err(format!("a face needs 3 vertices, found {count}"));
            }
            let name = c.names.len().checked_sub(1);
            c.polygons.push(Polygon { start, count, line: number, vertices_before: c.positions.len(), name });
        }
        Some(b"o") | Some(b"g") => {
            let name = parts.map(String::from_utf8_lossy).collect::<Vec<_>>().join(" ");
            c.names.push(if name.is_empty() { "default".to_string() } else { name });
        }
        Some(b"l") | Some(b"p") => c.lines_and_points += 1,
        _ => {}
    }
    Ok(())
}

/// A decimal integer with an optional sign (`None` when malformed or out of range).
fn parse_index(t: &[u8]) -> Option<i64> {
    let (negative, digits) = match t {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, t),
    };
    if digits.is_empty() {
        return None;
    }
    let mut v: i64 = 0;
    for d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(i64::from(d - b'0'))?;
    }
    Some(if negative { -v } else { v })
}

/// The chunk's corners as vertex numbers of the whole file (`before`: vertices of the earlier
/// chunks), or the first face (local line) that refers to a vertex not yet read.
fn resolve_corners(c: &Chunk, before: usize) -> Result<Vec<u32>, (usize, String)> {
    let mut out = Vec::with_capacity(c.corners.len());
    for p in &c.polygons {
        let known = (before + p.vertices_before) as i64;
        for &i in &c.corners[p.start..p.start + p.count] {
            let resolved = if i > 0 { i - 1 } else { known + i };
            if resolved < 0 || resolved >= known {
                return Err((p.line, format!("face refers to vertex {i} but only {known} exist")));
            }
            out.push(resolved as u32);
        }
    }
    Ok(out)
}

/// Polygons with more corners than this are triangulated by constrained Delaunay (O(n log n));
/// ear clipping is quadratic (an OBJ face of 200,000 corners took over a minute).
const EAR_CLIPPING_MAX: usize = 64;

/// The constrained Delaunay triangulation of a simple polygon given in its plane (`flat`,
/// counter-clockwise), its faces inside the polygon as vertex ids of `ring`; false (nothing
/// written) when the polygon is not simple or repeats a point, so that the caller falls back.
fn constrained_delaunay(ring: &[usize], flat: &[DVec2], out: &mut Vec<[usize; 3]>) -> bool {
    use spade::{ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation};
    let n = flat.len();
    let points: Vec<Point2<f64>> = flat.iter().map(|p| spade::mitigate_underflow(Point2::new(p.x, p.y))).collect();
    let edges: Vec<[usize; 2]> = (0..n).map(|k| [k, (k + 1) % n]).collect();
    let mut crossing = false;
    let Ok(mut cdt) =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(points, edges, |_| crossing = true)
    else {
        return false;
    };
    // (spade keeps the input order unless it merged a repeated point)
    if crossing || cdt.num_vertices() != n {
        return false;
    }
    // the faces outside the polygon, by spade's parity of constraint crossings; nothing inserted
    let result =
        cdt.refine(RefinementParameters::<f64>::new().exclude_outer_faces(true).with_max_additional_vertices(0));
    if cdt.num_vertices() != n {
        return false;
    }
    let mut excluded = vec![false; cdt.num_all_faces()];
    for f in &result.excluded_faces {
        excluded[f.index()] = true;
    }
    let before = out.len();
    for face in cdt.inner_faces() {
        if !excluded[face.fix().index()] {
            out.push(face.vertices().map(|v| ring[v.fix().index()]));
        }
    }
    // a simple polygon of n corners has n − 2 triangles
    if out.len() - before != n - 2 {
        out.truncate(before);
        return false;
    }
    true
}

/// Ear clipping of a polygon (vertex ids into `positions`) in its best-fit (Newell) plane, keeping
/// the polygon's winding.
pub(super) fn triangulate(ring: &[usize], positions: &[DVec3], out: &mut Vec<[usize; 3]>) {
    if ring.len() == 3 {
        out.push([ring[0], ring[1], ring[2]]);
        return;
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
    if ring.len() > EAR_CLIPPING_MAX && constrained_delaunay(ring, &flat, out) {
        return;
    }
    let mut left: Vec<usize> = (0..ring.len()).collect();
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
            return;
        }
    }
    out.push([ring[left[0]], ring[left[1]], ring[left[2]]]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<ObjMesh, ImportError> {
        read_obj(text.as_bytes(), Path::new("t.obj"), LengthUnit::M, DEFAULT_WELD_MM)
    }

    /// Issue 17, item 6: a face of 200,000 corners (a concave star) is triangulated in
    /// O(n log n), into n − 2 triangles that cover it exactly and keep its winding.
    #[test]
    fn a_polygon_of_200k_corners_is_triangulated_fast_and_exactly() {
        let n = 200_000;
        let corner = |k: usize| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            let r = if k % 2 == 0 { 10.0 } else { 9.0 };
            DVec2::new(r * t.cos(), r * t.sin())
        };
        let mut text = String::new();
        for k in 0..n {
            let p = corner(k);
            text.push_str(&format!("v {:.9} {:.9} 0\n", p.x, p.y));
        }
        text.push('f');
        for k in 1..=n {
            text.push_str(&format!(" {k}"));
        }
        text.push('\n');
        let m = read(&text).unwrap();
        assert_eq!(m.mesh.faces.len(), n - 2);
        let area: f64 = (0..m.mesh.faces.len()).map(|f| 0.5 * m.mesh.face_area_vector(f).z).sum();
        let polygon: f64 = (0..n).map(|k| 0.5 * corner(k).perp_dot(corner((k + 1) % n))).sum::<f64>() * 1e6;
        assert!((area - polygon).abs() < 1e-6 * polygon, "{area} against {polygon} mm²");
        assert!((0..m.mesh.faces.len()).all(|f| m.mesh.face_area_vector(f).z > 0.0), "the winding is kept");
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

    /// The file is parsed in chunks in parallel: cut after every line, or anywhere, the result
    /// is the one-chunk result — vertices, faces, groups (also a face before any group and a
    /// group reopened across chunks), relative indices and the first error's line.
    #[test]
    fn chunked_parsing_matches_one_chunk() {
        let good = "# header\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\ng a\nv 2 0 0\nf -4 -1 -3\n\
                    g b\nf 1 3 4\ng a\nv 2 1 0 # trailing comment\nf 2 5 6 3\nl 1 2\no\nf 1 2 4\n";
        let bad = [
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\nv 1 1 0\nv 0 0 x\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1 1 0\nv 0 0 x\nf 1 2 9\n",
            "v 0 0 0\nv 1 0 0\nf 1 2 -3\nv 0 1 0\n",
        ];
        let run = |text: &str, size: usize| {
            read_obj_bytes(text.as_bytes(), Path::new("t.obj"), LengthUnit::M, DEFAULT_WELD_MM, size)
        };
        let whole = run(good, usize::MAX).unwrap();
        assert_eq!(whole.groups, vec!["default", "a", "b"]);
        assert_eq!(whole.face_group, vec![0, 1, 2, 1, 1, 0]);
        assert_eq!(whole.mesh.faces[1], [1, 4, 2]);
        for size in [1, 2, 5, 13, 40] {
            let m = run(good, size).unwrap();
            assert_eq!(m.mesh.positions, whole.mesh.positions, "chunks of {size}");
            assert_eq!(m.mesh.faces, whole.mesh.faces, "chunks of {size}");
            assert_eq!((&m.groups, &m.face_group), (&whole.groups, &whole.face_group), "chunks of {size}");
            assert_eq!((m.polygons, m.lines_and_points), (whole.polygons, whole.lines_and_points));
            for text in bad {
                assert_eq!(run(text, size).unwrap_err().to_string(), run(text, usize::MAX).unwrap_err().to_string());
            }
        }
        let lines: Vec<String> = bad.iter().map(|t| run(t, 3).unwrap_err().to_string()).collect();
        assert!(lines[0].contains("line 5") && lines[0].contains("vertex 4 but only 3"), "{}", lines[0]);
        assert!(lines[1].contains("line 6") && lines[1].contains("not a number"), "{}", lines[1]);
        assert!(lines[2].contains("line 3") && lines[2].contains("vertex -3 but only 2"), "{}", lines[2]);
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
