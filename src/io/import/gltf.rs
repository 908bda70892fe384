//! glTF 2.0 surface meshes (`.gltf` with external or data-URI buffers, and `.glb`).
//!
//! Every triangle primitive of the default scene (of all scenes when none is set) is read with its
//! node transforms applied, indexed or not, sparse accessors included (the gltf crate's reader),
//! strips and fans unrolled, and converted from glTF's metres, +Y up, to tessera's millimetres,
//! +Z up. Vertices are welded, so split normals and texture seams do not cut the surface.
//!
//! The reader only opens what the input legitimately owns: a buffer URI must be relative, must
//! not leave the input file's folder (also through a symbolic link) and must not name a scheme
//! (`http:`, `file:`, …); image URIs are checked by the same rule although images are never
//! read. Draco and meshopt compression, other required extensions that change geometry, glTF 1.0
//! and point or line primitives are refused with the reason.

use std::borrow::Cow;
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Component, Path, PathBuf};

use base64::Engine;
use glam::{DMat3, DMat4, DVec3, DVec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use rayon::prelude::*;

use super::limits::{read_file, MAX_TRIANGLES, MAX_VERTICES};
use super::read_input;
use super::weld::{weld, NonFinite};
use super::ImportError;
use crate::geometry::Mesh;

/// A mesh read from a glTF file, in mm, +Z up.
#[derive(Debug, Clone)]
pub struct GltfMesh {
    pub mesh: Mesh,
    /// Name of every mesh instance read (node name, else mesh name, else `mesh N`).
    pub groups: Vec<String>,
    /// Group of every triangle.
    pub face_group: Vec<u32>,
    /// Triangle primitives read.
    pub primitives: usize,
    /// Point and line primitives skipped (a file with nothing else is refused).
    pub skipped_primitives: usize,
    pub degenerate_dropped: usize,
    pub welded: usize,
}

/// glTF's metres with +Y up to tessera's millimetres with +Z up: x stays, glTF's +Y becomes +Z,
/// and glTF's +Z (towards the viewer) becomes −Y.
const GLTF_TO_TESSERA: DMat4 = DMat4::from_cols(
    DVec4::new(1_000.0, 0.0, 0.0, 0.0),
    DVec4::new(0.0, 0.0, 1_000.0, 0.0),
    DVec4::new(0.0, -1_000.0, 0.0, 0.0),
    DVec4::W,
);

/// Required extensions that only change appearance, so reading geometry may ignore them.
const APPEARANCE_EXTENSIONS: &[&str] =
    &["KHR_materials_", "KHR_texture_", "EXT_texture_", "KHR_lights_punctual", "KHR_materials_variants", "EXT_lights_"];

/// Triangles per piece of a parallel pass at least: a file of many small primitives (one per
/// panel type, say) reads each on the calling thread instead of handing pieces of a few
/// triangles to the pool.
const SPLIT: usize = 1 << 12;

/// Reads a `.gltf` or `.glb` file, welding within `weld_mm`.
///
/// # Errors
/// [`ImportError`] naming the file: unreadable or malformed, glTF 1.0, compressed, an unsupported
/// required extension, a buffer that is missing, too short or outside the file's folder, or no
/// triangles.
pub fn read_gltf_file(path: &Path, weld_mm: f64) -> Result<GltfMesh, ImportError> {
    let bytes = read_input(path)?;
    read_gltf(&bytes, path, weld_mm)
}

/// Reads a `.gltf` or `.glb` document held in `bytes`; `path` names it in errors and locates
/// its external buffers (a relative URI is resolved in `path`'s folder).
///
/// # Errors
/// See [`read_gltf_file`].
pub fn read_gltf(bytes: &[u8], path: &Path, weld_mm: f64) -> Result<GltfMesh, ImportError> {
    // on a worker of the thread pool, so that each of the reader's parallel steps starts there
    // rather than handing its work over from the calling thread and waiting for it
    rayon::scope(|_| read_gltf_in_pool(bytes, path, weld_mm))
}

fn read_gltf_in_pool(bytes: &[u8], path: &Path, weld_mm: f64) -> Result<GltfMesh, ImportError> {
    let unsupported = |m: String| ImportError::unsupported(path, m);
    let (json_range, blob_range) = if bytes.starts_with(b"glTF") {
        if bytes.len() >= 8 {
            let version = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
            if version != 2 {
                return Err(unsupported(format!("GLB version {version} (glTF 1.0): tessera reads glTF 2.0")));
            }
        }
        split_glb(bytes).map_err(|e| unsupported(format!("not a valid GLB container: {e}")))?
    } else if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb")) && !looks_like_json(bytes) {
        let head: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
        return Err(unsupported(format!(
            "not a binary glTF (GLB): the file begins with the bytes {} instead of 'glTF'",
            head.join(" ")
        )));
    } else {
        (0..bytes.len(), None)
    };
    let json_bytes = &bytes[json_range];
    let blob = blob_range.map(|r| &bytes[r]);
    // straight into the typed document: a plain `serde_json::Value` first would cost most of the
    // read for a file of many meshes (tessera's own panels.glb: one per panel type); the plain
    // JSON is parsed only to explain a document the typed parse refuses, or to look into
    // compression extensions, which the typed document does not keep
    let mut root: gltf::json::Root = match serde_json::from_slice(json_bytes) {
        Ok(root) => root,
        Err(e) => {
            let value = plain_json(path, json_bytes)?;
            check_version(path, value.pointer("/asset/version").and_then(|v| v.as_str()))?;
            check_required_extensions(path, &string_list(&value, "extensionsRequired"))?;
            return Err(unsupported(format!("not a valid glTF 2.0 document: {e}")));
        }
    };
    check_version(path, Some(&root.asset.version))?;
    check_required_extensions(path, &root.extensions_required)?;
    check_attribute_indices(path, &root)?;
    if [&b"_draco_mesh_compression"[..], b"_meshopt_compression"]
        .iter()
        .any(|name| memchr::memmem::find(json_bytes, name).is_some())
    {
        check_compressed_parts(path, &plain_json(path, json_bytes)?)?;
    }
    // the required extensions were checked above; the gltf crate would refuse the appearance
    // ones it was built without
    root.extensions_required.clear();
    // the images' URIs from the JSON: the crate's `Image::source` panics on an image with a
    // buffer view and no MIME type, or with neither a URI nor a view
    let image_uris: Vec<String> = root.images.iter().filter_map(|i| i.uri.clone()).collect();
    let document = gltf::Document::from_json(root).map_err(|e| unsupported(first_line(&e)))?;
    let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
    for uri in image_uris.iter().filter(|u| !u.starts_with("data:")) {
        resolve_relative(path, &folder, uri, "image")?;
    }
    let buffers = load_buffers(path, &folder, &document, blob)?;
    check_accessors(path, &document, &buffers)?;
    read_meshes(path, &document, &buffers, weld_mm)
}

/// Whether `bytes` could be a glTF's JSON (its first non-blank byte opens an object; a BOM is
/// allowed): a `.glb` that is neither GLB nor JSON is named as what it is not.
fn looks_like_json(bytes: &[u8]) -> bool {
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    text.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{')
}

/// Where the JSON and optional BIN chunks of a GLB container lie (header: magic, version, length;
/// then chunks of length, type, data), with every length checked against the bytes present.
fn split_glb(bytes: &[u8]) -> Result<(Range<usize>, Option<Range<usize>>), String> {
    let word =
        |at: usize| -> Option<u32> { bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])) };
    let declared = word(8).ok_or("shorter than its 12-byte header")? as usize;
    if declared > bytes.len() {
        return Err(format!("the header declares {declared} bytes but the file has {}", bytes.len()));
    }
    let mut at = 12;
    let (mut json, mut bin) = (None, None);
    while at < declared {
        let (Some(length), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(format!("a chunk header at byte {at} is cut off"));
        };
        let start = at + 8;
        let end = start
            .checked_add(length as usize)
            .filter(|e| *e <= declared)
            .ok_or_else(|| format!("the chunk at byte {at} declares {length} bytes, past the end of the container"))?;
        let data = start..end;
        match kind {
            0x4E4F534A if json.is_none() && at == 12 => json = Some(data),
            0x004E4942 if bin.is_none() && json.is_some() => bin = Some(data),
            0x4E4F534A | 0x004E4942 => return Err(format!("unexpected or repeated chunk at byte {at}")),
            _ => {} // unknown chunks are skipped, as the specification says
        }
        at = end.next_multiple_of(4);
    }
    Ok((json.ok_or("there is no JSON chunk")?, bin))
}

fn first_line(e: &dyn std::fmt::Display) -> String {
    e.to_string().lines().next().unwrap_or_default().to_string()
}

/// The JSON chunk as plain JSON, or the syntax error with its line and column.
fn plain_json(path: &Path, json: &[u8]) -> Result<serde_json::Value, ImportError> {
    serde_json::from_slice(json).map_err(|e| ImportError::Json {
        file: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })
}

/// The strings of the array at `key` of a JSON object (none when it is missing).
fn string_list(value: &serde_json::Value, key: &str) -> Vec<String> {
    value
        .get(key)
        .and_then(|v| v.as_array())
        .map(|a| a.iter().filter_map(|x| x.as_str().map(str::to_string)).collect())
        .unwrap_or_default()
}

/// Refuses a document that is not glTF 2.x (`asset.version`).
fn check_version(path: &Path, version: Option<&str>) -> Result<(), ImportError> {
    match version {
        Some(v) if v.starts_with("2.") => Ok(()),
        Some(v) => Err(ImportError::unsupported(path, format!("glTF version {v}: tessera reads glTF 2.0"))),
        None => Err(ImportError::unsupported(path, "asset.version is missing: not a glTF 2.0 file (glTF 1.0?)")),
    }
}

/// Refuses compression and other required extensions that change the geometry.
fn check_required_extensions(path: &Path, required: &[String]) -> Result<(), ImportError> {
    let unsupported = |m: String| ImportError::unsupported(path, m);
    let compression = ["KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"];
    if let Some(ext) = required.iter().find(|e| compression.contains(&e.as_str())) {
        return Err(unsupported(format!(
            "the geometry is compressed ({ext}), which tessera does not decode; export it uncompressed"
        )));
    }
    if let Some(ext) = required.iter().find(|e| !APPEARANCE_EXTENSIONS.iter().any(|p| e.starts_with(p))) {
        return Err(unsupported(format!("required extension {ext} is not supported (it changes the geometry)")));
    }
    Ok(())
}

/// Refuses an attribute naming an accessor that does not exist (the gltf crate's validation
/// would index with it before checking it).
fn check_attribute_indices(path: &Path, root: &gltf::json::Root) -> Result<(), ImportError> {
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                if index.value() >= accessors {
                    let (name, index) = (semantic.to_string(), index.value());
                    return Err(ImportError::unsupported(
                        path,
                        format!(
                            "meshes[{m}].primitives[{p}].attributes.{name}: accessor {index} does not exist ({accessors} accessors)"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Refuses Draco-compressed primitives and meshopt-compressed views that have no plain fallback
/// (the compression extensions may be used without being required).
fn check_compressed_parts(path: &Path, value: &serde_json::Value) -> Result<(), ImportError> {
    let unsupported = |m: String| ImportError::unsupported(path, m);
    let meshes = value.get("meshes").and_then(|m| m.as_array()).map_or(&[][..], Vec::as_slice);
    for (m, mesh) in meshes.iter().enumerate() {
        let prims = mesh.get("primitives").and_then(|p| p.as_array()).map_or(&[][..], Vec::as_slice);
        for (p, prim) in prims.iter().enumerate() {
            // compressed primitives whose accessors hold no plain data
            if prim.pointer("/extensions/KHR_draco_mesh_compression").is_some() {
                let position = prim.pointer("/attributes/POSITION").and_then(|i| i.as_u64());
                let plain = position.is_some_and(|i| value.pointer(&format!("/accessors/{i}/bufferView")).is_some());
                if !plain {
                    return Err(unsupported(format!(
                        "meshes[{m}].primitives[{p}] is compressed (KHR_draco_mesh_compression) without a fallback, which tessera does not decode; export it uncompressed"
                    )));
                }
            }
        }
    }
    // meshopt-compressed views whose fallback buffer is only a placeholder (no data)
    let views = value.get("bufferViews").and_then(|v| v.as_array()).map_or(&[][..], Vec::as_slice);
    for (k, view) in views.iter().enumerate() {
        for ext in ["EXT_meshopt_compression", "KHR_meshopt_compression"] {
            if view.pointer(&format!("/extensions/{ext}")).is_some() {
                let buffer = view.get("buffer").and_then(|b| b.as_u64()).unwrap_or(0);
                let placeholder = value.pointer(&format!("/buffers/{buffer}/uri")).is_none()
                    && value.pointer(&format!("/buffers/{buffer}/extensions/{ext}/fallback")).is_some();
                if placeholder {
                    return Err(unsupported(format!(
                        "bufferViews[{k}] is compressed ({ext}) without a fallback, which tessera does not decode; export it uncompressed"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Resolves a relative URI inside `folder`, refusing anything absolute, remote or escaping.
fn resolve_relative(file: &Path, folder: &Path, uri: &str, what: &str) -> Result<PathBuf, ImportError> {
    let refuse = |why: &str| ImportError::unsupported(file, format!("{what} URI '{uri}' refused: {why}"));
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| refuse("it is not valid percent-encoded UTF-8"))?
        .into_owned();
    if let Some(colon) = decoded.find(':') {
        let scheme = &decoded[..colon];
        if !scheme.contains('/') && !scheme.contains('\\') {
            return Err(refuse("tessera reads no URL scheme or drive path (only files beside the input)"));
        }
    }
    if decoded.starts_with('/') || decoded.starts_with('\\') {
        return Err(refuse("absolute paths are not allowed"));
    }
    let relative = Path::new(&decoded);
    let mut depth: i64 = 0;
    for c in relative.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return Err(refuse("it leads outside the input file's folder"));
                }
            }
            Component::RootDir | Component::Prefix(_) => return Err(refuse("absolute paths are not allowed")),
        }
    }
    let joined = folder.join(relative);
    // a symbolic link inside the folder could still point outside it
    if let (Ok(real), Ok(base)) =
        (joined.canonicalize(), folder.canonicalize().or_else(|_| Path::new(".").canonicalize()))
    {
        if !real.starts_with(&base) {
            return Err(refuse("it resolves (through a link) outside the input file's folder"));
        }
    }
    Ok(joined)
}

/// The buffers' bytes: the GLB's binary chunk borrowed, external files and data URIs read.
fn load_buffers<'a>(
    path: &Path,
    folder: &Path,
    document: &gltf::Document,
    mut blob: Option<&'a [u8]>,
) -> Result<Vec<Cow<'a, [u8]>>, ImportError> {
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => Cow::Borrowed(blob.take().ok_or_else(|| {
                ImportError::unsupported(
                    path,
                    format!("buffer {} refers to a GLB binary chunk that is missing", buffer.index()),
                )
            })?),
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                Cow::Owned(decode_data_uri(uri).ok_or_else(|| {
                    ImportError::unsupported(path, format!("buffer {}: malformed data URI", buffer.index()))
                })?)
            }
            gltf::buffer::Source::Uri(uri) => {
                // a regular file, and only as far as the buffer's declared length
                let file = resolve_relative(path, folder, uri, "buffer")?;
                Cow::Owned(read_file(&file, Some(buffer.length() as u64)).map_err(|e| {
                    ImportError::unsupported(path, format!("buffer {} ('{uri}') cannot be read: {e}", buffer.index()))
                })?)
            }
        };
        if data.len() < buffer.length() {
            return Err(ImportError::unsupported(
                path,
                format!("buffer {} declares {} bytes but holds {}", buffer.index(), buffer.length(), data.len()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

fn decode_data_uri(uri: &str) -> Option<Vec<u8>> {
    let (head, data) = uri.strip_prefix("data:")?.split_once(',')?;
    if head.ends_with(";base64") {
        base64::engine::general_purpose::STANDARD.decode(data.trim()).ok()
    } else {
        Some(percent_encoding::percent_decode_str(data).collect())
    }
}

/// Checks that every accessor the meshes use lies inside its buffer view and buffer, so the reader
/// never indexes out of range.
fn check_accessors(path: &Path, document: &gltf::Document, buffers: &[Cow<[u8]>]) -> Result<(), ImportError> {
    let bad = |m: String| ImportError::unsupported(path, m);
    let view_ok = |view: &gltf::buffer::View| -> Result<(), ImportError> {
        let end = view.offset().checked_add(view.length());
        let len = buffers[view.buffer().index()].len().min(view.buffer().length());
        match end {
            Some(end) if end <= len => Ok(()),
            _ => Err(bad(format!("bufferViews[{}] runs past the end of its buffer", view.index()))),
        }
    };
    let span_ok = |view: &gltf::buffer::View, offset: usize, count: usize, elem: usize, what: String| {
        view_ok(view)?;
        // elements may not overlap (the validator's ACCESSOR_SMALL_BYTESTRIDE; the gltf crate's
        // reader would panic on it)
        if let Some(stride) = view.stride().filter(|s| *s < elem) {
            return Err(bad(format!(
                "bufferViews[{}] has a byteStride of {stride} bytes, smaller than the {elem}-byte elements of {what}",
                view.index()
            )));
        }
        let stride = view.stride().unwrap_or(elem).max(elem);
        let need = if count == 0 { Some(0) } else { (count - 1).checked_mul(stride).and_then(|s| s.checked_add(elem)) };
        match need.and_then(|n| n.checked_add(offset)) {
            Some(end) if end <= view.length() => Ok(()),
            _ => Err(bad(format!("{what} runs past the end of bufferViews[{}]", view.index()))),
        }
    };
    for mesh in document.meshes() {
        for prim in mesh.primitives() {
            let at = || format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
            // the kinds the specification allows (the gltf crate's reader would panic on others)
            if let Some(a) = prim.get(&gltf::Semantic::Positions) {
                if a.data_type() != DataType::F32 || a.dimensions() != Dimensions::Vec3 || a.normalized() {
                    return Err(bad(format!(
                        "{}: POSITION accessor {} is {:?} {:?}, not VEC3 of floats",
                        at(),
                        a.index(),
                        a.dimensions(),
                        a.data_type()
                    )));
                }
            }
            if let Some(a) = prim.indices() {
                let integer = matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32);
                if !integer || a.dimensions() != Dimensions::Scalar {
                    return Err(bad(format!(
                        "{}: indices accessor {} is {:?} {:?}, not SCALAR of unsigned integers",
                        at(),
                        a.index(),
                        a.dimensions(),
                        a.data_type()
                    )));
                }
            }
            let accessors = prim.get(&gltf::Semantic::Positions).into_iter().chain(prim.indices());
            for a in accessors {
                let what = format!("accessors[{}]", a.index());
                // (an accessor without a buffer view is all zeros but for its sparse values, so its
                // count is backed by nothing: bounded here, before the reader allocates it)
                if a.count() > MAX_VERTICES.max(3 * MAX_TRIANGLES) {
                    return Err(bad(format!(
                        "{what} has {} elements, more than tessera reads ({} vertices, {} triangles)",
                        a.count(),
                        MAX_VERTICES,
                        MAX_TRIANGLES
                    )));
                }
                if let Some(view) = a.view() {
                    span_ok(&view, a.offset(), a.count(), a.size(), what.clone())?;
                }
                if let Some(sparse) = a.sparse() {
                    let n = sparse.count();
                    let iv = sparse.indices();
                    span_ok(&iv.view(), iv.offset(), n, iv.index_type().size(), format!("{what} sparse indices"))?;
                    let vv = sparse.values();
                    span_ok(&vv.view(), vv.offset(), n, a.size(), format!("{what} sparse values"))?;
                }
            }
        }
    }
    Ok(())
}

fn read_meshes(
    path: &Path,
    document: &gltf::Document,
    buffers: &[Cow<[u8]>],
    weld_mm: f64,
) -> Result<GltfMesh, ImportError> {
    let read_buffer = |b: gltf::Buffer| buffers.get(b.index()).map(|b| &**b);
    let mut raw: Vec<DVec3> = Vec::new();
    // where in `raw` the points of a POSITION accessor under a transform (its matrix's bits) are
    let mut decoded: HashMap<(usize, [u64; 16]), (usize, usize)> = HashMap::new();
    // the first primitive, whose indices are checked later
    let mut unchecked: Option<Unchecked> = None;
    // corners as indices into `raw`, and the group of every triangle
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut triangle_group: Vec<u32> = Vec::new();
    let mut groups = Vec::new();
    let (mut primitives, mut skipped) = (0, 0);
    let mut skipped_modes: Vec<&'static str> = Vec::new();
    let scenes: Vec<gltf::Scene> = match document.default_scene() {
        Some(s) => vec![s],
        None => document.scenes().collect(),
    };
    // glTF nodes form disjoint trees: a node listed as a child more than once (by two parents,
    // or twice by one) would be read once per path, and a chain of such nodes doubles the paths
    // at every level, so it is refused before any traversal
    let mut parents = vec![0u32; document.nodes().len()];
    for n in document.nodes() {
        for c in n.children() {
            parents[c.index()] += 1;
            if parents[c.index()] > 1 {
                return Err(ImportError::Invalid {
                    file: path.to_path_buf(),
                    path: format!("nodes[{}].children", n.index()),
                    rule: format!(
                        "nodes[{}] is a child of more than one node (or listed twice): glTF nodes must form \
                         disjoint trees",
                        c.index()
                    ),
                });
            }
        }
    }
    // nodes to visit with their parent transforms, pushed in reverse so that they are read
    // depth first in the file's order (groups and faces come out in that order); a cycle is
    // caught by the depth guard
    let mut stack: Vec<(gltf::Node, DMat4, usize)> = Vec::new();
    for scene in scenes.iter().rev() {
        let roots: Vec<gltf::Node> = scene.nodes().collect();
        stack.extend(roots.into_iter().rev().map(|node| (node, DMat4::IDENTITY, 0)));
    }
    // without scenes, every root node (a node nobody lists as a child)
    if scenes.is_empty() {
        let mut is_child = vec![false; document.nodes().len()];
        for n in document.nodes() {
            for c in n.children() {
                is_child[c.index()] = true;
            }
        }
        let roots: Vec<gltf::Node> = document.nodes().filter(|n| !is_child[n.index()]).collect();
        stack.extend(roots.into_iter().rev().map(|node| (node, DMat4::IDENTITY, 0)));
    }
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(ImportError::unsupported(path, "the node hierarchy is deeper than 256 levels (a cycle?)"));
        }
        // a node's matrix must be an affine transform (glTF: decomposable into translation,
        // rotation and scale), so its last row is (0, 0, 0, 1)
        if let gltf::scene::Transform::Matrix { matrix } = node.transform() {
            let last_row = [matrix[0][3], matrix[1][3], matrix[2][3], matrix[3][3]];
            if last_row != [0.0, 0.0, 0.0, 1.0] || matrix.iter().flatten().any(|x| !x.is_finite()) {
                return Err(ImportError::Invalid {
                    file: path.to_path_buf(),
                    path: format!("nodes[{}].matrix", node.index()),
                    rule: format!(
                        "the matrix's last row is {last_row:?} (or a value is not finite): a node's matrix must be \
                         an affine transform with last row (0, 0, 0, 1)"
                    ),
                });
            }
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            let name =
                node.name().or(mesh.name()).map(str::to_string).unwrap_or_else(|| format!("mesh {}", mesh.index()));
            let group = groups.len() as u32;
            groups.push(name);
            let flip = world.determinant() < 0.0;
            for prim in mesh.primitives() {
                let mode = prim.mode();
                if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                    skipped += 1;
                    skipped_modes.push(mode_name(mode));
                    continue;
                }
                let Some(accessor) = prim.get(&gltf::Semantic::Positions) else {
                    return Err(ImportError::unsupported(
                        path,
                        format!("meshes[{}].primitives[{}] has no POSITION attribute", mesh.index(), prim.index()),
                    ));
                };
                // the node's transform, then glTF's metres with +Y up to tessera's mm with +Z up
                let m = GLTF_TO_TESSERA * world;
                let (linear, shift) = (DMat3::from_mat4(m), m.w_axis.truncate());
                let to_mm = |p: [f32; 3]| linear * DVec3::new(p[0].into(), p[1].into(), p[2].into()) + shift;
                let before = triangles.len();
                let indices = prim.indices();
                // the totals over every instance, before anything of their size is allocated
                let corner_count = indices.as_ref().map_or(accessor.count(), gltf::Accessor::count);
                let new_triangles =
                    if mode == Mode::Triangles { corner_count / 3 } else { corner_count.saturating_sub(2) };
                // primitives often share one vertex buffer (one accessor of all the positions,
                // each primitive with its own indices): its points are read once per transform
                let key = (accessor.index(), m.to_cols_array().map(f64::to_bits));
                let new_vertices = if decoded.contains_key(&key) { 0 } else { accessor.count() };
                if raw.len() + new_vertices > MAX_VERTICES || before + new_triangles > MAX_TRIANGLES {
                    return Err(ImportError::unsupported(
                        path,
                        format!(
                            "the meshes in the scene have more than {MAX_VERTICES} vertices or {MAX_TRIANGLES} triangles \
                             (at meshes[{}].primitives[{}]): more than tessera reads",
                            mesh.index(),
                            prim.index()
                        ),
                    ));
                }
                // the positions and the triangles side by side (each pass is bound by memory
                // more than by arithmetic, so two passes at once gain more than one split)
                let positions = |raw: &mut Vec<DVec3>| match plain(&accessor, buffers) {
                    // (check_accessors made POSITION a VEC3 of floats, the indices unsigned
                    // integers; every element has its 12 bytes, the last may lack the stride's
                    // padding)
                    Some((bytes, stride)) => {
                        let f = |b: &[u8], k: usize| f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
                        if stride == 12 {
                            // (packed: the length of every chunk known, and so its bounds checks gone)
                            raw.extend(bytes.chunks_exact(12).map(|b| {
                                let b: [u8; 12] = b.try_into().unwrap_or_default();
                                to_mm([f(&b, 0), f(&b, 4), f(&b, 8)])
                            }));
                        } else {
                            raw.extend(bytes.chunks(stride).map(|b| to_mm([f(b, 0), f(b, 4), f(b, 8)])));
                        }
                    }
                    _ => raw.extend(prim.reader(read_buffer).read_positions().into_iter().flatten().map(to_mm)),
                };
                let corners = |out: &mut Vec<[u32; 3]>, out_group: &mut Vec<u32>| {
                    match indices.as_ref().and_then(|a| plain(a, buffers).map(|p| (a.data_type(), p))) {
                        // a plain triangle list, decoded straight into triangles
                        Some((kind, (bytes, stride))) if mode == Mode::Triangles && stride == kind.size() => match kind
                        {
                            DataType::U8 => extend_triangles(out, bytes, |b: [u8; 1]| b[0].into()),
                            DataType::U16 => extend_triangles(out, bytes, |b| u16::from_le_bytes(b).into()),
                            _ => extend_triangles(out, bytes, u32::from_le_bytes),
                        },
                        _ => {
                            let list: Vec<u32> = match &indices {
                                Some(_) => prim
                                    .reader(read_buffer)
                                    .read_indices()
                                    .map(|i| i.into_u32().collect())
                                    .unwrap_or_default(),
                                None => (0..accessor.count() as u32).collect(),
                            };
                            unroll(mode, &list, out);
                        }
                    }
                    out_group.resize(out.len(), group);
                };
                let (base, count) = match decoded.get(&key) {
                    Some(&known) => {
                        corners(&mut triangles, &mut triangle_group);
                        known
                    }
                    None => {
                        let base = raw.len();
                        rayon::join(|| positions(&mut raw), || corners(&mut triangles, &mut triangle_group));
                        if u32::try_from(raw.len()).is_err() {
                            return Err(ImportError::unsupported(path, "more than 2^32 - 1 vertices"));
                        }
                        decoded.insert(key, (base, raw.len() - base));
                        (base, raw.len() - base)
                    }
                };
                let new = &mut triangles[before..];
                if primitives == 0 && base == 0 && !flip {
                    // the first primitive's indices need no offset: they are checked in the pass
                    // over all triangles after welding, which reads them anyway
                    unchecked = Some(Unchecked { end: new.len(), count, mesh: mesh.index(), primitive: prim.index() });
                } else {
                    check_indices(path, new, count, mesh.index(), prim.index())?;
                    let base = base as u32;
                    if flip || base != 0 {
                        new.par_iter_mut().with_min_len(SPLIT).for_each(|t| {
                            let c = if flip { [t[0], t[2], t[1]] } else { *t };
                            *t = c.map(|i| base + i);
                        });
                    }
                }
                primitives += 1;
            }
        }
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|child| (child, world, depth + 1)));
    }
    if primitives == 0 {
        let message = if skipped > 0 {
            skipped_modes.sort_unstable();
            skipped_modes.dedup();
            format!(
                "the glTF has no triangles, only {} primitives: tessera needs a surface mesh",
                skipped_modes.join(" and ")
            )
        } else {
            "the glTF has no mesh in its scene: tessera needs a surface mesh".to_string()
        };
        return Err(ImportError::unsupported(path, message));
    }
    let welded = weld(raw, weld_mm)
        .map_err(|NonFinite(i)| ImportError::unsupported(path, format!("vertex {i} has a non-finite coordinate")))?;
    let positions = &welded.positions;
    super::limits::check_extent(positions).map_err(|m| ImportError::unsupported(path, m))?;
    // corners renumbered in place; faces that welding or the file made degenerate are dropped
    let read = triangles.len();
    // (a repeated corner makes the cross product zero too); the first primitive's triangles
    // with an index outside it are listed too, and refused below
    let (end, count) = unchecked.as_ref().map_or((0, 0), |u| (u.end, u.count));
    let dropped = |f: usize, t: &mut [u32; 3]| {
        if f < end && t.iter().any(|i| *i as usize >= count) {
            return true;
        }
        if let Some(remap) = &welded.remap {
            *t = t.map(|i| remap[i as usize]);
        }
        let [a, b, c] = t.map(|i| positions[i as usize]);
        (b - a).cross(c - a) == DVec3::ZERO
    };
    // in pieces that list what they drop (usually nothing, so no list is allocated)
    let degenerate: Vec<usize> = triangles
        .par_chunks_mut(SPLIT)
        .enumerate()
        .map(|(k, piece)| {
            let first = k * SPLIT;
            piece.iter_mut().enumerate().filter_map(|(j, t)| dropped(first + j, t).then_some(first + j)).collect()
        })
        .collect::<Vec<Vec<usize>>>()
        .concat();
    if let Some(u) = unchecked.filter(|_| degenerate.first().is_some_and(|f| *f < end)) {
        check_indices(path, &triangles[..u.end], u.count, u.mesh, u.primitive)?;
    }
    if !degenerate.is_empty() {
        let mut keep = vec![true; read];
        for f in degenerate {
            keep[f] = false;
        }
        let mut k = keep.iter();
        triangles.retain(|_| *k.next().unwrap_or(&false));
        let mut k = keep.iter();
        triangle_group.retain(|_| *k.next().unwrap_or(&false));
    }
    let (faces, face_group) = (triangles, triangle_group);
    let degenerate_dropped = read - faces.len();
    if faces.is_empty() {
        return Err(ImportError::unsupported(path, "every triangle of the glTF is degenerate (zero area)"));
    }
    Ok(GltfMesh {
        welded: welded.merged,
        mesh: Mesh { positions: welded.positions, uvs: None, faces },
        groups,
        face_group,
        primitives,
        skipped_primitives: skipped,
        degenerate_dropped,
    })
}

/// A primitive whose indices were not checked yet: its triangles (from the first) end at `end`,
/// and it has `count` vertices.
struct Unchecked {
    end: usize,
    count: usize,
    mesh: usize,
    primitive: usize,
}

/// Refuses a primitive's triangles with an index of `count` or more, naming the first.
fn check_indices(
    path: &Path,
    triangles: &[[u32; 3]],
    count: usize,
    mesh: usize,
    primitive: usize,
) -> Result<(), ImportError> {
    let outside = |i: &u32| *i as usize >= count;
    // the largest index by a plain reduction (`any` would poll a shared flag per item)
    let largest = triangles.par_iter().with_min_len(SPLIT).map(|t| t[0].max(t[1]).max(t[2])).max();
    if largest.is_some_and(|i| outside(&i)) {
        let i = triangles.iter().flatten().copied().find(outside).unwrap_or_default();
        return Err(ImportError::unsupported(
            path,
            format!("meshes[{mesh}].primitives[{primitive}]: index {i} but only {count} vertices"),
        ));
    }
    Ok(())
}

/// Appends the triangles of a plain list of `N`-byte indices.
fn extend_triangles<const N: usize>(out: &mut Vec<[u32; 3]>, bytes: &[u8], index: impl Fn([u8; N]) -> u32 + Sync) {
    out.par_extend(bytes.par_chunks_exact(3 * N).with_min_len(SPLIT).map(|t| {
        let corner = |k: usize| {
            let mut b = [0; N];
            b.copy_from_slice(&t[k * N..(k + 1) * N]);
            index(b)
        };
        [corner(0), corner(1), corner(2)]
    }));
}

/// The bytes of an accessor whose elements lie plainly in a buffer view (not sparse), from its
/// first element, and the stride between elements; `None` for anything else, which the gltf
/// crate's reader decodes. [`check_accessors`] checked the extent.
fn plain<'b>(accessor: &gltf::Accessor, buffers: &'b [Cow<[u8]>]) -> Option<(&'b [u8], usize)> {
    if accessor.sparse().is_some() || accessor.normalized() {
        return None;
    }
    let view = accessor.view()?;
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size).max(size);
    let start = view.offset().checked_add(accessor.offset())?;
    let need = match accessor.count() {
        0 => 0,
        n => (n - 1).checked_mul(stride)?.checked_add(size)?,
    };
    buffers.get(view.buffer().index())?.get(start..)?.get(..need).map(|b| (b, stride))
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// Appends to `out` the triangles of a triangle-list, strip or fan index sequence
/// (counter-clockwise kept).
fn unroll(mode: Mode, idx: &[u32], out: &mut Vec<[u32; 3]>) {
    match mode {
        Mode::TriangleStrip => out.extend((2..idx.len()).map(|k| {
            if k % 2 == 0 {
                [idx[k - 2], idx[k - 1], idx[k]]
            } else {
                [idx[k - 1], idx[k - 2], idx[k]]
            }
        })),
        Mode::TriangleFan => out.extend((2..idx.len()).map(|k| [idx[0], idx[k - 1], idx[k]])),
        _ => out.par_extend(idx.par_chunks_exact(3).with_min_len(SPLIT).map(|c| [c[0], c[1], c[2]])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_unroll_counter_clockwise() {
        let run = |mode| {
            let mut out = vec![[9, 9, 9]];
            unroll(mode, &[0, 1, 2, 3], &mut out);
            out
        };
        assert_eq!(run(Mode::TriangleStrip), vec![[9, 9, 9], [0, 1, 2], [2, 1, 3]]);
        assert_eq!(run(Mode::TriangleFan), vec![[9, 9, 9], [0, 1, 2], [0, 2, 3]]);
        assert_eq!(run(Mode::Triangles), vec![[9, 9, 9], [0, 1, 2]]);
    }

    #[test]
    fn uris_outside_the_folder_are_refused_before_any_file_is_opened() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.gltf");
        for uri in [
            "../../etc/passwd",
            "/etc/passwd",
            "file:///etc/passwd",
            "http://example.com/a.bin",
            "https://x/y.bin",
            "a/../../b.bin",
            "C:/Windows/x.bin",
            "%2e%2e/%2e%2e/etc/passwd",
        ] {
            let e = resolve_relative(&file, dir.path(), uri, "buffer").unwrap_err().to_string();
            assert!(e.contains("refused") && e.contains("a.gltf"), "{uri}: {e}");
        }
        assert_eq!(
            resolve_relative(&file, dir.path(), "sub/../b%20c.bin", "buffer").unwrap(),
            dir.path().join("sub/../b c.bin")
        );
    }

    /// `bytes` as a base64 data URI, as a buffer's `uri`.
    fn data_uri(bytes: &[u8]) -> String {
        format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
    }

    /// Interleaved positions (with normals between them) and u8, u16 and u32 triangle lists,
    /// decoded without the gltf crate's reader, give the closed-form vertices and faces; a
    /// strip takes the reader's path and gives the same faces.
    #[test]
    fn plain_accessors_decode_like_the_specification_says() {
        let corners = [[0.0f32, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, -1.0], [0.0, 1.0, -1.0]];
        let dir = tempfile::tempdir().unwrap();
        for (kind, size, mode, list) in [
            (5121, 1, 4, vec![0u32, 1, 2, 0, 2, 3]),
            (5123, 2, 4, vec![0, 1, 2, 0, 2, 3]),
            (5125, 4, 4, vec![0, 1, 2, 0, 2, 3]),
            (5123, 2, 5, vec![1, 2, 0, 3]),
        ] {
            let mut bin = Vec::new();
            for c in corners {
                for x in c.iter().chain(&[0.0f32, 1.0, 0.0]) {
                    bin.extend_from_slice(&x.to_le_bytes());
                }
            }
            for i in &list {
                bin.extend_from_slice(&i.to_le_bytes()[..size]);
            }
            let uri = data_uri(&bin);
            let doc = serde_json::json!({
                "asset": {"version": "2.0"},
                "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": mode}]}],
                "buffers": [{"byteLength": bin.len(), "uri": uri}],
                "bufferViews": [
                    {"buffer": 0, "byteOffset": 0, "byteLength": 96, "byteStride": 24},
                    {"buffer": 0, "byteOffset": 96, "byteLength": list.len() * size}
                ],
                "accessors": [
                    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                     "min": [0.0, 0.0, -1.0], "max": [2.0, 1.0, 0.0]},
                    {"bufferView": 1, "componentType": kind, "count": list.len(), "type": "SCALAR"}
                ]
            });
            let file = dir.path().join(format!("quad-{kind}-{mode}.gltf"));
            std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
            let m = read_gltf_file(&file, 1e-3).unwrap();
            // metres, +Y up → mm, +Z up: (x, y, z) → 1000 (x, −z, y)
            let expected: Vec<DVec3> =
                corners.iter().map(|c| DVec3::new(c[0].into(), (-c[2]).into(), c[1].into()) * 1000.0).collect();
            assert_eq!(m.mesh.positions, expected, "{kind} {mode}");
            let faces = if mode == 4 { vec![[0, 1, 2], [0, 2, 3]] } else { vec![[1, 2, 0], [0, 2, 3]] };
            assert_eq!(m.mesh.faces, faces, "{kind} {mode}");
        }
    }

    /// Writes and reads a glTF of one mesh whose two primitives share the POSITION accessor of
    /// a quad's four points, with the `first` and `second` triangle lists, under `nodes` (every
    /// one a root of the scene).
    fn two_primitive_quad(
        file: &Path,
        first: &[u32],
        second: &[u32],
        nodes: serde_json::Value,
    ) -> Result<GltfMesh, ImportError> {
        let mut bin = Vec::new();
        for x in [0.0f32, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 1.0, -1.0, 0.0, 1.0, -1.0] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        for i in first.iter().chain(second) {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let roots: Vec<usize> = (0..nodes.as_array().map_or(0, Vec::len)).collect();
        let doc = serde_json::json!({
            "asset": {"version": "2.0"},
            "scenes": [{"nodes": roots}], "nodes": nodes,
            "meshes": [{"primitives": [
                {"attributes": {"POSITION": 0}, "indices": 1},
                {"attributes": {"POSITION": 0}, "indices": 2}
            ]}],
            "buffers": [{"byteLength": bin.len(), "uri": data_uri(&bin)}],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": 48},
                {"buffer": 0, "byteOffset": 48, "byteLength": first.len() * 4},
                {"buffer": 0, "byteOffset": 48 + first.len() * 4, "byteLength": second.len() * 4}
            ],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                 "min": [0.0, 0.0, -1.0], "max": [2.0, 1.0, 0.0]},
                {"bufferView": 1, "componentType": 5125, "count": first.len(), "type": "SCALAR"},
                {"bufferView": 2, "componentType": 5125, "count": second.len(), "type": "SCALAR"}
            ]
        });
        std::fs::write(file, serde_json::to_vec(&doc).unwrap()).unwrap();
        read_gltf_file(file, 1e-3)
    }

    /// Indices beyond a primitive's own vertices are refused, naming the primitive and the index,
    /// whether the primitive is the first (checked after welding) or a later one (checked as it
    /// is read), and even where another primitive's vertices would make the index exist.
    #[test]
    fn indices_outside_their_primitive_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, first: &[u32], second: &[u32]| {
            two_primitive_quad(&dir.path().join(name), first, second, serde_json::json!([{"mesh": 0}]))
        };
        let quad = [0, 1, 2, 0, 2, 3];
        // the shared positions read once (nothing to weld); the second's faces repeat the first's
        let m = write("ok.gltf", &quad, &quad).unwrap();
        assert_eq!((m.mesh.positions.len(), m.mesh.faces.len(), m.welded), (4, 4, 0));
        for (name, first, second, message) in [
            ("first.gltf", &[0, 1, 2, 0, 2, 4][..], &quad[..], "meshes[0].primitives[0]: index 4 but only 4 vertices"),
            // index 5 exists among all eight vertices, but not among the first primitive's four
            ("first-beyond.gltf", &[0, 1, 2, 5, 2, 3][..], &quad[..], "meshes[0].primitives[0]: index 5 but only 4"),
            ("second.gltf", &quad[..], &[0, 1, 2, 0, 2, 9][..], "meshes[0].primitives[1]: index 9 but only 4"),
        ] {
            let e = write(name, first, second).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(message) && e.contains(name), "{name}: {e}");
        }
    }

    /// Primitives that share one POSITION accessor (as tessera's own panels.glb does, one
    /// primitive per panel type) have its points read once per node transform: once for two
    /// primitives, or two nodes with the same matrix; twice, apart, for a moved instance.
    #[test]
    fn shared_positions_are_read_once_per_transform() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, nodes: serde_json::Value| {
            two_primitive_quad(&dir.path().join(name), &[0, 1, 2], &[0, 2, 3], nodes).unwrap()
        };
        // one node: the two triangles of the quad over its four points, nothing welded
        let m = write("one.gltf", serde_json::json!([{"mesh": 0}]));
        assert_eq!((m.mesh.positions.len(), m.mesh.faces.clone(), m.welded), (4, vec![[0, 1, 2], [0, 2, 3]], 0));
        // two nodes with the same matrix: still four points; the faces twice
        let same = serde_json::json!([{"mesh": 0, "translation": [5.0, 0.0, 0.0]}, {"mesh": 0, "translation": [5.0, 0.0, 0.0]}]);
        let m = write("same.gltf", same);
        assert_eq!((m.mesh.positions.len(), m.mesh.faces.len(), m.welded), (4, 4, 0));
        assert_eq!(m.mesh.positions[0], DVec3::new(5000.0, 0.0, 0.0));
        // an instance moved 10 m along glTF's x: its own four points, 10,000 mm along x
        let moved = serde_json::json!([{"mesh": 0}, {"mesh": 0, "translation": [10.0, 0.0, 0.0]}]);
        let m = write("moved.gltf", moved);
        assert_eq!((m.mesh.positions.len(), m.mesh.faces.len(), m.welded), (8, 4, 0));
        let mut xs: Vec<f64> = m.mesh.positions.iter().map(|p| p.x).collect();
        xs.sort_by(f64::total_cmp);
        assert_eq!(xs, [0.0, 0.0, 2000.0, 2000.0, 10_000.0, 10_000.0, 12_000.0, 12_000.0]);
    }

    /// tessera's own panels.glb (one primitive per panel type, three corners per panel) reads
    /// back welded into the mesh's own vertices, with every face in its group.
    #[test]
    fn tesseras_own_glb_reads_back_welded_into_the_mesh() {
        use crate::io::export::gltf::{write_glb, Group};
        let positions: Vec<DVec3> =
            (0..12).map(|k| DVec3::new((k % 4) as f64 * 500.0, (k / 4) as f64 * 500.0, 0.0)).collect();
        let faces: Vec<[u32; 3]> = (0..6)
            .flat_map(|q| {
                let (i, j) = (q % 3, q / 3);
                let a = (4 * j + i) as u32;
                [[a, a + 1, a + 5], [a, a + 5, a + 4]]
            })
            .collect();
        let mesh = Mesh { positions: positions.clone(), uvs: None, faces: faces.clone() };
        // three types, four faces each
        let groups: Vec<Group> = (0..3)
            .map(|g| Group {
                name: format!("type {g}"),
                colour: [0.5, 0.5, 0.5],
                faces: (0..12).filter(|f| f % 3 == g).collect(),
                extras: serde_json::json!({}),
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("panels.glb");
        write_glb(&file, &mesh, &groups, &serde_json::json!({})).unwrap();
        let m = read_gltf_file(&file, 1e-3).unwrap();
        // 36 corners written, the mesh's 12 vertices read
        assert_eq!((m.mesh.positions.len(), m.welded, m.mesh.faces.len()), (12, 24, 12));
        // the groups in the file's order
        assert_eq!(m.groups, ["type 0", "type 1", "type 2"]);
        // every face read is one of the mesh's, in the group it was written in
        for (f, face) in m.mesh.faces.iter().enumerate() {
            let corners = face.map(|i| m.mesh.positions[i as usize]);
            let written = faces.iter().position(|w| {
                let c = w.map(|i| positions[i as usize]);
                (0..3).any(|r| (0..3).all(|k| c[(k + r) % 3].distance(corners[k]) < 1e-3))
            });
            let group = &m.groups[m.face_group[f] as usize];
            assert_eq!(written.map(|w| format!("type {}", w % 3)).as_ref(), Some(group), "face {f}");
        }
    }

    /// Accessors of the wrong kind (2D positions, float indices) never reach the direct decode:
    /// the file is refused with a message, never a panic.
    #[test]
    fn accessors_of_the_wrong_kind_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut bin = Vec::new();
        for x in [0.0f32, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 1.0, -1.0] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        for i in [0.0f32, 1.0, 2.0] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let uri = data_uri(&bin);
        for (position_type, index_type, min, max) in
            [("VEC2", 5125, vec![0.0, 0.0], vec![2.0, 1.0]), ("VEC3", 5126, vec![0.0, 0.0, -1.0], vec![2.0, 1.0, 0.0])]
        {
            let doc = serde_json::json!({
                "asset": {"version": "2.0"},
                "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
                "buffers": [{"byteLength": bin.len(), "uri": uri}],
                "bufferViews": [
                    {"buffer": 0, "byteOffset": 0, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 12}
                ],
                "accessors": [
                    {"bufferView": 0, "componentType": 5126, "count": 3, "type": position_type, "min": min, "max": max},
                    {"bufferView": 1, "componentType": index_type, "count": 3, "type": "SCALAR"}
                ]
            });
            let file = dir.path().join(format!("bad-{position_type}-{index_type}.gltf"));
            std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
            let e = read_gltf_file(&file, 1e-3).map(|m| m.mesh.faces.len());
            let e = e.unwrap_err().to_string();
            // 2D positions fail the gltf crate's validation of their bounds; float indices ours
            let expected = if index_type == 5126 { "not SCALAR of unsigned integers" } else { "POSITION" };
            assert!(e.contains(expected), "{e}");
            assert!(e.contains(&format!("bad-{position_type}-{index_type}.gltf")), "{e}");
        }
    }

    /// Issue 17, items 1 and 2: a sparse POSITION accessor without a buffer view claiming 2^31
    /// elements (once a 48 GB allocation and an abort), and a sparse accessor over a buffer view
    /// whose byteStride is smaller than its elements (once a panic in the gltf crate's reader), are
    /// refused by name before anything is allocated or read.
    #[test]
    fn hostile_accessor_counts_and_strides_are_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        // sparse data: one index (u32) and one VEC3 value, then a triangle's indices
        let mut bin = Vec::new();
        bin.extend_from_slice(&0u32.to_le_bytes());
        for x in [1.0f32, 2.0, 3.0] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        for i in [0u32, 1, 2] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let uri = data_uri(&bin);
        let doc = |position: serde_json::Value, views: serde_json::Value| {
            serde_json::json!({
                "asset": {"version": "2.0"},
                "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
                "buffers": [{"byteLength": bin.len(), "uri": uri}],
                "bufferViews": views,
                "accessors": [position, {"bufferView": 2, "componentType": 5125, "count": 3, "type": "SCALAR"}]
            })
        };
        let sparse = serde_json::json!({"count": 1, "indices": {"bufferView": 0, "componentType": 5125},
                                        "values": {"bufferView": 1}});
        let views = serde_json::json!([
            {"buffer": 0, "byteOffset": 0, "byteLength": 4},
            {"buffer": 0, "byteOffset": 4, "byteLength": 12},
            {"buffer": 0, "byteOffset": 16, "byteLength": 12}
        ]);
        let huge = serde_json::json!({"componentType": 5126, "count": 1u64 << 31, "type": "VEC3",
                                      "min": [0.0, 0.0, 0.0], "max": [1.0, 2.0, 3.0], "sparse": sparse});
        let file = dir.path().join("huge.gltf");
        std::fs::write(&file, serde_json::to_vec(&doc(huge.clone(), views.clone())).unwrap()).unwrap();
        let e = read_gltf_file(&file, 1e-3).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("huge.gltf") && e.contains("accessors[0] has 2147483648 elements"), "{e}");
        // a count under the accessor bound but past the scene's vertex limit: refused before it
        // is decoded
        let mut over = huge.clone();
        over["count"] = (MAX_VERTICES + 1).into();
        let file = dir.path().join("over.gltf");
        std::fs::write(&file, serde_json::to_vec(&doc(over, views.clone())).unwrap()).unwrap();
        let e = read_gltf_file(&file, 1e-3).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("over.gltf") && e.contains("more than 16777216 vertices"), "{e}");
        // a base view (the index view, 12 bytes long) declared with a 4-byte stride under VEC3s
        let mut strided = views;
        strided[2]["byteStride"] = 4.into();
        let small = serde_json::json!({"bufferView": 2, "componentType": 5126, "count": 1, "type": "VEC3",
                                       "min": [0.0, 0.0, 0.0], "max": [1.0, 2.0, 3.0], "sparse": sparse});
        let file = dir.path().join("stride.gltf");
        std::fs::write(&file, serde_json::to_vec(&doc(small, strided)).unwrap()).unwrap();
        let e = read_gltf_file(&file, 1e-3).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("stride.gltf") && e.contains("byteStride of 4 bytes"), "{e}");
    }

    /// Issue 17, item 13: a node matrix that is not affine (its last row not (0, 0, 0, 1)) is
    /// refused with its JSON path, not applied as a projection.
    #[test]
    fn a_node_matrix_that_is_not_affine_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let projective = serde_json::json!([{"mesh": 0, "matrix": [1.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0,
                                                                   0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]}]);
        let e = two_primitive_quad(&dir.path().join("m.gltf"), &[0, 1, 2], &[0, 2, 3], projective)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("m.gltf") && e.contains("nodes[0].matrix") && e.contains("last row"), "{e}");
        let affine = serde_json::json!([{"mesh": 0, "matrix": [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                                                               0.0, 0.0, 1.0, 0.0, 3.0, 0.0, 0.0, 1.0]}]);
        assert!(two_primitive_quad(&dir.path().join("a.gltf"), &[0, 1, 2], &[0, 2, 3], affine).is_ok());
    }

    /// Issue 17, item 7: an external buffer is read only as far as its byteLength (a 72-byte
    /// buffer backed by a 3 GB file took 3 GB), and only from a regular file (a FIFO hung).
    #[test]
    fn external_buffers_are_read_to_their_length_and_only_from_regular_files() {
        let dir = tempfile::tempdir().unwrap();
        let mut bin = Vec::new();
        for x in [0.0f32, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 1.0, 0.0] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        let declared = bin.len();
        // the file holds 4 MB more than the buffer declares
        let mut file = bin.clone();
        file.resize(declared + (4 << 20), 0xAB);
        std::fs::write(dir.path().join("big.bin"), &file).unwrap();
        let doc = |uri: &str| {
            serde_json::json!({
                "asset": {"version": "2.0"},
                "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
                "buffers": [{"byteLength": declared, "uri": uri}],
                "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": declared}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0.0, 0.0, 0.0], "max": [2.0, 1.0, 0.0]}]
            })
        };
        let gltf = dir.path().join("big.gltf");
        std::fs::write(&gltf, serde_json::to_vec(&doc("big.bin")).unwrap()).unwrap();
        // (that only the declared bytes are read is `limits::read_file`'s test)
        assert_eq!(read_gltf_file(&gltf, 1e-3).unwrap().mesh.faces.len(), 1);
        #[cfg(unix)]
        {
            let fifo = dir.path().join("fifo.bin");
            assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
            let gltf = dir.path().join("fifo.gltf");
            std::fs::write(&gltf, serde_json::to_vec(&doc("fifo.bin")).unwrap()).unwrap();
            let e = read_gltf_file(&gltf, 1e-3).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains("fifo.gltf") && e.contains("not a regular file"), "{e}");
            // nor is a FIFO read as the input itself
            let e = read_gltf_file(&fifo, 1e-3).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains("not a regular file"), "{e}");
        }
    }

    #[test]
    fn data_uris_decode() {
        assert_eq!(decode_data_uri("data:application/octet-stream;base64,AAEC").unwrap(), vec![0, 1, 2]);
        assert_eq!(decode_data_uri("data:,a%20b").unwrap(), b"a b".to_vec());
        assert!(decode_data_uri("data:application/octet-stream;base64,@@@").is_none());
    }
}
