//! glTF 2.0 binary (GLB) files of a panelised mesh, built with gltf-json: one shared vertex buffer,
//! and per group (a panel type, or a heat-map range) one material, one mesh with one primitive,
//! and one node, all named after the group, with the group's data in `extras`.
//!
//! glTF is metres and +Y up by specification; tessera is millimetres and +Z up, so positions are
//! written as `(x, z, −y) / 1000`.

use std::path::Path;

use gj::validation::Checked::Valid;
use gj::validation::USize64;
use gltf::json as gj;
use serde_json::Value;

use super::atomic::{write_atomic, WriteError};
use super::palette::Rgb;
use crate::geometry::Mesh;

/// A set of faces drawn with one material.
#[derive(Debug, Clone)]
pub struct Group {
    pub name: String,
    pub colour: Rgb,
    pub faces: Vec<u32>,
    pub extras: Value,
}

/// tessera's position (mm, +Z up) in glTF's frame (m, +Y up).
pub fn to_gltf_frame(p: glam::DVec3) -> [f32; 3] {
    [(p.x / 1_000.0) as f32, (p.z / 1_000.0) as f32, (-p.y / 1_000.0) as f32]
}

fn raw(v: &Value) -> gj::Extras {
    serde_json::value::to_raw_value(v).ok()
}

/// The glTF document and its binary buffer for `mesh` drawn in `groups` (empty groups are left
/// out). `buffer_uri` names an external buffer file (for `.gltf`); `None` for GLB.
pub fn document(mesh: &Mesh, groups: &[Group], scene_extras: &Value, buffer_uri: Option<&str>) -> (gj::Root, Vec<u8>) {
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| to_gltf_frame(*p)).collect();
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    for p in &positions {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    let mut bin: Vec<u8> = Vec::with_capacity(positions.len() * 12 + mesh.faces.len() * 12);
    for p in &positions {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let positions_len = bin.len();
    let mut root = gj::Root {
        asset: gj::Asset { generator: Some(format!("tessera {}", env!("CARGO_PKG_VERSION"))), ..Default::default() },
        ..Default::default()
    };
    let buffer = root.push(gj::Buffer {
        byte_length: USize64(0),
        name: None,
        uri: buffer_uri.map(str::to_string),
        extensions: None,
        extras: None,
    });
    let position_view = root.push(gj::buffer::View {
        buffer,
        byte_length: USize64::from(positions_len),
        byte_offset: Some(USize64(0)),
        byte_stride: None,
        name: Some("positions".into()),
        target: Some(Valid(gj::buffer::Target::ArrayBuffer)),
        extensions: None,
        extras: None,
    });
    let position_accessor = root.push(gj::Accessor {
        buffer_view: Some(position_view),
        byte_offset: Some(USize64(0)),
        count: USize64::from(positions.len()),
        component_type: Valid(gj::accessor::GenericComponentType(gj::accessor::ComponentType::F32)),
        extensions: None,
        extras: None,
        type_: Valid(gj::accessor::Type::Vec3),
        min: Some(serde_json::json!(min)),
        max: Some(serde_json::json!(max)),
        name: Some("POSITION".into()),
        normalized: false,
        sparse: None,
    });
    let index_start = bin.len();
    let mut ranges = Vec::new();
    for g in groups.iter().filter(|g| !g.faces.is_empty()) {
        let offset = bin.len() - index_start;
        for &f in &g.faces {
            for v in mesh.faces[f as usize] {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
        ranges.push((g, offset, g.faces.len() * 3));
    }
    let index_view = root.push(gj::buffer::View {
        buffer,
        byte_length: USize64::from(bin.len() - index_start),
        byte_offset: Some(USize64::from(index_start)),
        byte_stride: None,
        name: Some("indices".into()),
        target: Some(Valid(gj::buffer::Target::ElementArrayBuffer)),
        extensions: None,
        extras: None,
    });
    let mut nodes = Vec::new();
    for (g, offset, count) in ranges {
        let indices = root.push(gj::Accessor {
            buffer_view: Some(index_view),
            byte_offset: Some(USize64::from(offset)),
            count: USize64::from(count),
            component_type: Valid(gj::accessor::GenericComponentType(gj::accessor::ComponentType::U32)),
            extensions: None,
            extras: None,
            type_: Valid(gj::accessor::Type::Scalar),
            min: None,
            max: None,
            name: Some(format!("{} indices", g.name)),
            normalized: false,
            sparse: None,
        });
        let [r, gr, b] = g.colour;
        let material = root.push(gj::Material {
            name: Some(g.name.clone()),
            double_sided: true,
            pbr_metallic_roughness: gj::material::PbrMetallicRoughness {
                base_color_factor: gj::material::PbrBaseColorFactor([r as f32, gr as f32, b as f32, 1.0]),
                metallic_factor: gj::material::StrengthFactor(0.0),
                roughness_factor: gj::material::StrengthFactor(0.8),
                ..Default::default()
            },
            extras: raw(&g.extras),
            ..Default::default()
        });
        let primitive = gj::mesh::Primitive {
            attributes: [(Valid(gj::mesh::Semantic::Positions), position_accessor)].into_iter().collect(),
            extensions: None,
            extras: None,
            indices: Some(indices),
            material: Some(material),
            mode: Valid(gj::mesh::Mode::Triangles),
            targets: None,
        };
        let mesh_index = root.push(gj::Mesh {
            extensions: None,
            extras: raw(&g.extras),
            name: Some(g.name.clone()),
            primitives: vec![primitive],
            weights: None,
        });
        nodes.push(root.push(gj::Node {
            mesh: Some(mesh_index),
            name: Some(g.name.clone()),
            extras: raw(&g.extras),
            ..Default::default()
        }));
    }
    let scene =
        root.push(gj::Scene { extensions: None, extras: raw(scene_extras), name: Some("tessera".into()), nodes });
    root.scene = Some(scene);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    root.buffers[0].byte_length = USize64::from(bin.len());
    (root, bin)
}

/// The GLB bytes of `mesh` drawn in `groups`.
///
/// # Errors
/// A serialisation error as `std::io::Error`.
pub fn glb_bytes(mesh: &Mesh, groups: &[Group], scene_extras: &Value) -> std::io::Result<Vec<u8>> {
    let (root, bin) = document(mesh, groups, scene_extras, None);
    let json = gj::serialize::to_vec(&root).map_err(std::io::Error::other)?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: json.into(),
        bin: Some(bin.into()),
    };
    glb.to_vec().map_err(|e| std::io::Error::other(e.to_string()))
}

/// Writes `path` (`.gltf`, JSON) and its buffer beside it (same stem, `.bin`), atomically.
///
/// # Errors
/// [`WriteError`] naming the file that failed.
pub fn write_gltf(path: &Path, mesh: &Mesh, groups: &[Group], scene_extras: &Value) -> Result<(), WriteError> {
    let bin_path = path.with_extension("bin");
    let bin_name = bin_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let (root, bin) = document(mesh, groups, scene_extras, Some(&bin_name));
    let json = gj::serialize::to_vec_pretty(&root)
        .map_err(|e| WriteError { file: path.to_path_buf(), source: std::io::Error::other(e) })?;
    write_atomic(&bin_path, |w| w.write_all(&bin))?;
    write_atomic(path, |w| w.write_all(&json))
}

/// Writes a GLB atomically.
///
/// # Errors
/// [`WriteError`] naming the file.
pub fn write_glb(path: &Path, mesh: &Mesh, groups: &[Group], scene_extras: &Value) -> Result<(), WriteError> {
    let bytes =
        glb_bytes(mesh, groups, scene_extras).map_err(|source| WriteError { file: path.to_path_buf(), source })?;
    write_atomic(path, |w| w.write_all(&bytes))
}
