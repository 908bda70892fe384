//! Opening an input file as a design surface, by its extension: a NURBS document (JSON) or a
//! designer's mesh (OBJ, glTF, GLB) flattened into a mesh reference surface.

use std::path::Path;

use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::geometry::cut::{CutMode, CutReport};
use crate::geometry::{
    LengthUnit, Mesh, MeshSurface, NurbsSurface, ParametrisationReport, ReferenceSurface, TrimmedSurface, UvRegion,
};
use crate::io::import::gltf::read_gltf_file;
use crate::io::import::obj::read_obj_file;
use crate::io::import::ply::read_ply_file;
use crate::io::import::{read_nurbs_json_file, ImportError, NurbsDocument};

/// Vertices of a mesh input closer than this (mm) are welded into one.
pub const WELD_MM: f64 = crate::io::import::obj::DEFAULT_WELD_MM;

/// What was read from a mesh file, for the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshInputReport {
    pub vertices: usize,
    pub triangles: usize,
    /// Object / group / node names of the file.
    pub groups: Vec<String>,
    pub degenerate_faces_dropped: usize,
    pub vertices_welded: usize,
    /// The seam a closed mesh, or one with handles, was cut open along (`--cut auto`).
    pub cut: Option<CutReport>,
    pub parametrisation: ParametrisationReport,
}

/// A design surface read from a file.
#[derive(Debug)]
pub enum Design {
    /// A NURBS document and the index of the chosen surface.
    Nurbs { document: NurbsDocument, index: usize },
    /// A face of a trimmed B-rep: surface `index` of the document with its trim region.
    Trimmed { document: NurbsDocument, index: usize, surface: Box<TrimmedSurface> },
    /// A flattened mesh.
    Mesh { surface: Box<MeshSurface>, format: &'static str, name: String, input: Box<MeshInputReport> },
}

impl Design {
    /// The reference surface every stage measures against.
    pub fn surface(&self) -> &dyn ReferenceSurface {
        match self {
            Self::Nurbs { document, index } => &document.surfaces[*index].surface,
            Self::Trimmed { surface, .. } => surface.as_ref(),
            Self::Mesh { surface, .. } => surface.as_ref(),
        }
    }

    /// The size (mm) of the design's bounding box: of a mesh's vertices, or of a patch sampled on
    /// a 17 × 17 grid of its (u, v) domain (for a trimmed face, of the untrimmed patch).
    pub fn extent_mm(&self) -> DVec3 {
        let (lo, hi) = match self {
            Self::Mesh { surface, .. } => surface.source().bounds(),
            _ => {
                let s = self.surface();
                let d = s.domain();
                let points: Vec<DVec3> = (0..17 * 17)
                    .map(|k| s.point(d.lerp(DVec2::new((k % 17) as f64 / 16.0, (k / 17) as f64 / 16.0))))
                    .collect();
                crate::geometry::mesh::bounds_of(&points)
            }
        };
        hi - lo
    }

    /// The NURBS surface, when the design is one.
    pub fn nurbs(&self) -> Option<&NurbsSurface> {
        match self {
            Self::Nurbs { document, index } => Some(&document.surfaces[*index].surface),
            Self::Trimmed { .. } | Self::Mesh { .. } => None,
        }
    }

    /// The format's name.
    pub fn format(&self) -> &str {
        match self {
            Self::Nurbs { document, .. } | Self::Trimmed { document, .. } => document.format.name(),
            Self::Mesh { format, .. } => format,
        }
    }

    /// The surface's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Nurbs { document, index } | Self::Trimmed { document, index, .. } => &document.surfaces[*index].name,
            Self::Mesh { name, .. } => name,
        }
    }

    /// Number of surfaces (faces) the file holds.
    pub fn surface_count(&self) -> usize {
        match self {
            Self::Nurbs { document, .. } | Self::Trimmed { document, .. } => document.surfaces.len(),
            Self::Mesh { .. } => 1,
        }
    }

    /// The seam a mesh design was cut open along (`--cut auto`), when it was.
    pub fn cut(&self) -> Option<&CutReport> {
        match self {
            Self::Mesh { surface, .. } => surface.cut_report(),
            _ => None,
        }
    }

    /// What was read from a mesh file.
    pub fn mesh_input(&self) -> Option<&MeshInputReport> {
        match self {
            Self::Mesh { input, .. } => Some(input),
            Self::Nurbs { .. } | Self::Trimmed { .. } => None,
        }
    }
}

/// The lowercase extension of `path`.
pub fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default()
}

/// Reads every surface of a NURBS JSON file.
///
/// # Errors
/// [`ImportError`] for an unreadable, malformed or unsupported file.
pub fn read_document(path: &Path, units: LengthUnit) -> Result<NurbsDocument, ImportError> {
    match extension(path).as_str() {
        "json" => read_nurbs_json_file(path, units),
        _ => Err(ImportError::unsupported(path, "not a NURBS surface file: tessera reads NURBS surfaces as .json")),
    }
}

/// A mesh read from a file, in mm.
#[derive(Debug, Clone)]
pub struct MeshFile {
    pub mesh: Mesh,
    /// Object / group / node names of the file.
    pub groups: Vec<String>,
    /// Group of every triangle.
    pub face_group: Vec<u32>,
    pub degenerate_dropped: usize,
    pub welded: usize,
}

/// Reads a mesh file (OBJ and PLY in `units`; glTF in metres by specification) into mm.
///
/// # Errors
/// [`ImportError`] for an unreadable, malformed or unsupported file.
pub fn read_mesh(path: &Path, units: LengthUnit) -> Result<MeshFile, ImportError> {
    match extension(path).as_str() {
        "obj" | "ply" => {
            let m = if extension(path) == "ply" {
                read_ply_file(path, units, WELD_MM)?
            } else {
                read_obj_file(path, units, WELD_MM)?
            };
            Ok(MeshFile {
                mesh: m.mesh,
                groups: m.groups,
                face_group: m.face_group,
                degenerate_dropped: m.degenerate_dropped,
                welded: m.welded,
            })
        }
        "gltf" | "glb" => {
            let m = read_gltf_file(path, WELD_MM)?;
            Ok(MeshFile {
                mesh: m.mesh,
                groups: m.groups,
                face_group: m.face_group,
                degenerate_dropped: m.degenerate_dropped,
                welded: m.welded,
            })
        }
        _ => Err(ImportError::unsupported(path, "not a mesh file: tessera reads meshes as .obj, .ply, .gltf or .glb")),
    }
}

/// Reads `path` as a design surface: surface `index` of a NURBS file, or a mesh (with
/// [`CutMode::Auto`], a closed one or one with handles cut open along a seam).
///
/// # Errors
/// [`ImportError`] for an unreadable, malformed or unsupported file, a surface index beyond the
/// file's, or a mesh that cannot be flattened (closed, several pieces, handles).
pub fn load_design(path: &Path, units: LengthUnit, index: usize, cut: CutMode) -> Result<Design, ImportError> {
    match extension(path).as_str() {
        "json" => {
            let document = read_document(path, units)?;
            if index >= document.surfaces.len() {
                return Err(ImportError::unsupported(
                    path,
                    format!("surface {index} was asked for but the file holds {}", document.surfaces.len()),
                ));
            }
            let named = &document.surfaces[index];
            match &named.trim {
                None => Ok(Design::Nurbs { document, index }),
                Some(loops) => {
                    let region = UvRegion::new(loops.clone()).map_err(|e| {
                        ImportError::unsupported(
                            path,
                            format!("{}: its trim loops do not bound a region: {e}", named.name),
                        )
                    })?;
                    let surface = Box::new(TrimmedSurface { surface: named.surface.clone(), region });
                    Ok(Design::Trimmed { document, index, surface })
                }
            }
        }
        "obj" | "ply" | "gltf" | "glb" => {
            let file = read_mesh(path, units)?;
            let (vertices, triangles) = (file.mesh.vertex_count(), file.mesh.faces.len());
            let surface = MeshSurface::with_cut(file.mesh, cut)
                .map_err(|e| ImportError::unsupported(path, format!("cannot panelise this mesh: {e}")))?;
            let input = MeshInputReport {
                vertices,
                triangles,
                groups: file.groups,
                degenerate_faces_dropped: file.degenerate_dropped,
                vertices_welded: file.welded,
                cut: surface.cut_report().copied(),
                parametrisation: *surface.report(),
            };
            let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let format = match extension(path).as_str() {
                "obj" => "obj",
                "ply" => "ply",
                _ => "gltf",
            };
            Ok(Design::Mesh { surface: Box::new(surface), format, name, input: Box::new(input) })
        }
        _ if path.is_dir() => Err(ImportError::unsupported(
            path,
            "this is a folder: panelize, sweep and info read one file; `tessera batch FOLDER -o OUTDIR` panelizes \
             every design in a folder",
        )),
        _ => Err(ImportError::unsupported(
            path,
            "unknown file type: tessera reads NURBS surfaces as .json and meshes as .obj, .ply, .gltf or .glb",
        )),
    }
}
