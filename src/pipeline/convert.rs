//! `tessera convert`: between every format tessera reads and writes. A mesh is read and written
//! again (OBJ ↔ glTF/GLB, or PLY); a NURBS surface is written as tessera's NURBS JSON, or
//! tessellated at a density into a mesh (a grid, or a Delaunay triangulation inside a trim).

use std::path::Path;

use serde::Serialize;
use serde_json::json;

use super::input::{extension, load_design, read_mesh, Design};
use super::layout::tessellate;
use super::options::PanelizeOptions;
use super::run::PipelineError;
use crate::geometry::{LengthUnit, Mesh};
use crate::io::export::atomic::write_atomic;
use crate::io::export::gltf::{write_glb, write_gltf, Group};
use crate::io::export::nurbs_json::write_native_json;
use crate::io::export::obj::write_mesh_obj;
use crate::io::export::palette::type_colour;
use crate::io::export::ply::write_ply;

/// What a conversion wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvertSummary {
    pub input: String,
    pub output: String,
    /// `mesh`, `tessellated` (a NURBS surface meshed) or `nurbs`.
    pub kind: &'static str,
    pub vertices: usize,
    pub triangles: usize,
    /// Control points of a NURBS surface written as NURBS JSON.
    pub control_points: usize,
}

/// Converts `input` to `output` (formats by extension). `options` gives the input units, the
/// surface index and the tessellation density; OBJ output is written in `output_units`.
///
/// # Errors
/// [`PipelineError`] for an unreadable input, an unsupported pair of formats, a tessellation
/// failure or a write failure.
pub fn convert(
    input: &Path,
    output: &Path,
    options: &PanelizeOptions,
    output_units: LengthUnit,
) -> Result<ConvertSummary, PipelineError> {
    let out_ext = extension(output);
    if !matches!(out_ext.as_str(), "obj" | "gltf" | "glb" | "ply" | "json") {
        return Err(PipelineError::Options(format!(
            "{}: tessera writes .obj, .gltf, .glb, .ply (meshes) and .json (NURBS surfaces)",
            output.display()
        )));
    }
    let in_ext = extension(input);
    let summary = |kind, mesh: &Mesh| ConvertSummary {
        input: input.display().to_string(),
        output: output.display().to_string(),
        kind,
        vertices: mesh.vertex_count(),
        triangles: mesh.faces.len(),
        control_points: 0,
    };
    if matches!(in_ext.as_str(), "obj" | "ply" | "gltf" | "glb") {
        if out_ext == "json" {
            return Err(PipelineError::Options(format!(
                "{}: a mesh cannot be written as a NURBS surface; write .obj, .gltf, .glb or .ply",
                output.display()
            )));
        }
        let file = read_mesh(input, options.units)?;
        write_mesh(output, &file.mesh, &file.groups, &file.face_group, output_units)?;
        return Ok(summary("mesh", &file.mesh));
    }
    let design = load_design(input, options.units, options.surface_index, options.cut)?;
    if out_ext == "json" {
        let Design::Nurbs { document, index } = &design else {
            return Err(PipelineError::Options(
                "only an untrimmed NURBS surface can be written as tessera's NURBS JSON (its format has no trims)"
                    .into(),
            ));
        };
        let named = &document.surfaces[*index];
        write_native_json(&named.surface, &named.name, output)?;
        let (cu, cv) = named.surface.counts();
        return Ok(ConvertSummary {
            input: input.display().to_string(),
            output: output.display().to_string(),
            kind: "nurbs",
            vertices: 0,
            triangles: 0,
            control_points: cu * cv,
        });
    }
    let mesh = tessellate(&design, options)?.mesh;
    let mesh = Mesh { uvs: None, ..mesh };
    write_mesh(output, &mesh, &[design.name().to_string()], &vec![0; mesh.faces.len()], output_units)?;
    Ok(summary("tessellated", &mesh))
}

fn write_mesh(
    path: &Path,
    mesh: &Mesh,
    groups: &[String],
    face_group: &[u32],
    units: LengthUnit,
) -> Result<(), PipelineError> {
    let gltf_groups = || -> Vec<Group> {
        let mut faces: Vec<Vec<u32>> = vec![Vec::new(); groups.len().max(1)];
        let last = faces.len() - 1;
        for (f, g) in face_group.iter().enumerate() {
            faces[(*g as usize).min(last)].push(f as u32);
        }
        faces
            .into_iter()
            .enumerate()
            .map(|(g, faces)| Group {
                name: groups.get(g).cloned().unwrap_or_else(|| "mesh".into()),
                colour: type_colour(g),
                faces,
                extras: json!({}),
            })
            .collect()
    };
    let extras = json!({"generator": "tessera convert"});
    match extension(path).as_str() {
        "obj" => write_atomic(path, |w| write_mesh_obj(mesh, groups, face_group, units, w))?,
        "gltf" => write_gltf(path, mesh, &gltf_groups(), &extras)?,
        "glb" => write_glb(path, mesh, &gltf_groups(), &extras)?,
        _ => {
            let colour = |f: usize| type_colour(face_group.get(f).map_or(0, |g| *g as usize));
            write_atomic(path, |w| write_ply(mesh, &colour, w))?
        }
    }
    Ok(())
}
