//! Importers: each reads a file into a domain type in two steps — the raw format (parsed JSON
//! walked with its path) and validation into a domain type — and says which file and where when
//! it refuses.

pub mod gltf;
pub mod json_path;
pub mod limits;
pub mod nurbs_json;
pub mod obj;
pub mod ply;
mod weld;

use std::path::{Path, PathBuf};

use thiserror::Error;

pub use nurbs_json::{read_nurbs_json, read_nurbs_json_file, NamedSurface, NurbsDocument, NurbsFormat};

/// Why an input file could not be read.
#[derive(Debug, Error)]
pub enum ImportError {
    /// The file could not be opened or read.
    #[error("{}: {source}", file.display())]
    Io { file: PathBuf, source: std::io::Error },
    /// The file is not well-formed JSON.
    #[error("{}:{line}:{column}: not valid JSON: {message}", file.display())]
    Json { file: PathBuf, line: usize, column: usize, message: String },
    /// A field breaks a rule of the format.
    #[error("{}: {path}: {rule}", file.display())]
    Invalid { file: PathBuf, path: String, rule: String },
    /// The file is of a kind tessera does not read (or not yet).
    #[error("{}: {message}", file.display())]
    Unsupported { file: PathBuf, message: String },
}

impl ImportError {
    pub(crate) fn invalid(file: &Path, e: json_path::PathError) -> Self {
        Self::Invalid { file: file.to_path_buf(), path: e.path, rule: e.rule }
    }

    pub(crate) fn unsupported(file: &Path, message: impl Into<String>) -> Self {
        Self::Unsupported { file: file.to_path_buf(), message: message.into() }
    }
}

/// The whole of an input file: a regular file of at most [`limits::MAX_FILE_BYTES`].
///
/// # Errors
/// [`ImportError::Io`] when it cannot be read, [`ImportError::Unsupported`] when it is not a
/// regular file or too large.
pub(crate) fn read_input(path: &Path) -> Result<Vec<u8>, ImportError> {
    limits::read_file(path, None).map_err(|e| match e {
        limits::FileError::Io(source) => ImportError::Io { file: path.to_path_buf(), source },
        other => ImportError::unsupported(path, other.to_string()),
    })
}
