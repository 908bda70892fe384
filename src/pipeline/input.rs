//! Opening an input file as a reference surface, by its extension.

use std::path::Path;

use crate::geometry::{LengthUnit, NurbsSurface};
use crate::io::import::{read_nurbs_json_file, ImportError, NurbsDocument};

/// A design surface read from a file.
#[derive(Debug, Clone)]
pub struct LoadedSurface {
    pub document: NurbsDocument,
    /// Index of the chosen surface in the document.
    pub index: usize,
}

impl LoadedSurface {
    /// The chosen surface.
    pub fn surface(&self) -> &NurbsSurface {
        &self.document.surfaces[self.index].surface
    }
}

/// Reads every surface of `path`.
///
/// # Errors
/// [`ImportError`] for an unreadable, malformed or unsupported file.
pub fn read_document(path: &Path, units: LengthUnit) -> Result<NurbsDocument, ImportError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    match ext.as_str() {
        "json" => read_nurbs_json_file(path, units),
        "obj" | "gltf" | "glb" => Err(ImportError::Unsupported {
            file: path.to_path_buf(),
            message: format!(
                "{ext} meshes cannot be panelised yet (`tessera info` reads OBJ); tessera panelises NURBS surfaces as JSON"
            ),
        }),
        _ => Err(ImportError::Unsupported {
            file: path.to_path_buf(),
            message: "unknown file type: tessera reads NURBS surfaces as .json".into(),
        }),
    }
}

/// Reads `path` and picks surface `index`.
///
/// # Errors
/// [`ImportError`] as [`read_document`], or when the file has fewer surfaces than `index + 1`.
pub fn load_surface(path: &Path, units: LengthUnit, index: usize) -> Result<LoadedSurface, ImportError> {
    let document = read_document(path, units)?;
    if index >= document.surfaces.len() {
        return Err(ImportError::Unsupported {
            file: path.to_path_buf(),
            message: format!("surface {index} was asked for but the file holds {}", document.surfaces.len()),
        });
    }
    Ok(LoadedSurface { document, index })
}
