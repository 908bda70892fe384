//! glTF 2.0 binary (GLB) files of a panelised mesh, built with gltf-json: per group (a panel type,
//! or a heat-map range) one material, one mesh with one primitive over the group's own vertices
//! (three per panel, each with its panel's index as `_PANEL`), and one node, all named after the
//! group, with the group's data in `extras`.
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
///
/// Every group's primitive has its own vertices, three per panel (no index buffer), so that a
/// viewer that loads each primitive as a layer (MeshLab) holds only that group's points, and a
/// panel is an island of its own that can be picked. Each vertex carries its panel's index (the
/// `panel` column of panels.csv) as the custom attribute `_PANEL`.
pub fn document(mesh: &Mesh, groups: &[Group], scene_extras: &Value, buffer_uri: Option<&str>) -> (gj::Root, Vec<u8>) {
    let groups: Vec<&Group> = groups.iter().filter(|g| !g.faces.is_empty()).collect();
    let corners: usize = groups.iter().map(|g| 3 * g.faces.len()).sum();
    let mut bin: Vec<u8> = Vec::with_capacity(corners * 16);
    // positions, group after group, with each group's bounds
    let mut bounds = Vec::with_capacity(groups.len());
    for g in &groups {
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for &f in &g.faces {
            for v in mesh.faces[f as usize] {
                let p = to_gltf_frame(mesh.positions[v as usize]);
                for k in 0..3 {
                    min[k] = min[k].min(p[k]);
                    max[k] = max[k].max(p[k]);
                    bin.extend_from_slice(&p[k].to_le_bytes());
                }
            }
        }
        bounds.push((min, max));
    }
    let positions_len = bin.len();
    // the panel index of every corner (as a float: exact below 2^24 panels, the reader's limit)
    for g in &groups {
        for &f in &g.faces {
            for _ in 0..3 {
                bin.extend_from_slice(&(f as f32).to_le_bytes());
            }
        }
    }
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
    // (the groups' accessors share a view, which glTF allows for vertex data with a stride)
    let view = |root: &mut gj::Root, name: &str, offset: usize, length: usize, stride: usize| {
        root.push(gj::buffer::View {
            buffer,
            byte_length: USize64::from(length),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: Some(gj::buffer::Stride(stride)),
            name: Some(name.into()),
            target: Some(Valid(gj::buffer::Target::ArrayBuffer)),
            extensions: None,
            extras: None,
        })
    };
    let position_view = view(&mut root, "positions", 0, positions_len, 12);
    let panel_view = view(&mut root, "panel ids", positions_len, corners * 4, 4);
    let mut nodes = Vec::new();
    let mut first = 0usize;
    for (g, (min, max)) in groups.iter().zip(bounds) {
        let count = 3 * g.faces.len();
        let accessor =
            |root: &mut gj::Root, view, offset: usize, type_, name: String, bounds: Option<(Value, Value)>| {
                let (min, max) = bounds.unzip();
                root.push(gj::Accessor {
                    buffer_view: Some(view),
                    byte_offset: Some(USize64::from(offset)),
                    count: USize64::from(count),
                    component_type: Valid(gj::accessor::GenericComponentType(gj::accessor::ComponentType::F32)),
                    extensions: None,
                    extras: None,
                    type_: Valid(type_),
                    min,
                    max,
                    name: Some(name),
                    normalized: false,
                    sparse: None,
                })
            };
        let positions = accessor(
            &mut root,
            position_view,
            first * 12,
            gj::accessor::Type::Vec3,
            format!("{} positions", g.name),
            Some((serde_json::json!(min), serde_json::json!(max))),
        );
        let panels =
            accessor(&mut root, panel_view, first * 4, gj::accessor::Type::Scalar, format!("{} panels", g.name), None);
        first += count;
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
            attributes: [
                (Valid(gj::mesh::Semantic::Positions), positions),
                (Valid(gj::mesh::Semantic::Extras("PANEL".into())), panels),
            ]
            .into_iter()
            .collect(),
            extensions: None,
            extras: None,
            indices: None,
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
