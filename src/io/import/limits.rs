//! The largest inputs tessera reads, checked before anything of that size is allocated.
//!
//! A design mesh of a glazed roof has thousands to a million triangles; scans and dense exports a
//! few million. The limits leave room above that while keeping a hostile count (a glTF accessor
//! that claims 2^31 elements, nodes instancing a mesh thousands of times) from reserving
//! gigabytes: 2^24 vertices are 400 MB as f64 points. Input files are read only when they are
//! regular files (a FIFO or a device would block or never end) and no larger than
//! [`MAX_FILE_BYTES`]; a glTF's external buffer is read only as far as its `byteLength`.

use std::io::Read;
use std::path::Path;

/// Most vertices a mesh input may have (after node instancing, before welding).
pub const MAX_VERTICES: usize = 1 << 24;

/// Most triangles a mesh input may have (after polygons and strips are split).
pub const MAX_TRIANGLES: usize = 1 << 24;

/// Largest input file (or external glTF buffer) tessera reads, bytes.
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// Largest distance of a mesh vertex from the origin, mm (10⁶ km): squares and products of such
/// coordinates stay far inside f64, so the flattening and the solvers never overflow.
pub const MAX_COORDINATE_MM: f64 = 1e12;

/// Refuses a mesh with a vertex beyond [`MAX_COORDINATE_MM`] (the message names the vertex,
/// 1-based, and its distance).
///
/// # Errors
/// The message.
pub fn check_extent(positions: &[glam::DVec3]) -> Result<(), String> {
    let far = positions.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max);
    if far <= MAX_COORDINATE_MM {
        return Ok(());
    }
    let i = positions.iter().position(|p| p.abs().max_element() > MAX_COORDINATE_MM).unwrap_or(0);
    Err(format!(
        "vertex {} lies {:.3e} mm from the origin, beyond the largest coordinate tessera reads ({MAX_COORDINATE_MM:e} mm); \
         check the file's units (--units) and that its coordinates are a design's",
        i + 1,
        positions[i].abs().max_element()
    ))
}

/// Why a file was not read by [`read_file`].
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("it is not a regular file")]
    NotRegular,
    #[error("it has {0} bytes, more than tessera reads ({MAX_FILE_BYTES})")]
    TooLarge(u64),
}

/// The first `limit` bytes of the regular file `path` (all of it when shorter), refusing anything
/// that is not a regular file (checked before it is opened: opening a FIFO blocks) and a file
/// over [`MAX_FILE_BYTES`] when the whole of it is wanted.
///
/// # Errors
/// [`FileError`].
pub fn read_file(path: &Path, limit: Option<u64>) -> Result<Vec<u8>, FileError> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(FileError::NotRegular);
    }
    let want = limit.unwrap_or(meta.len()).min(meta.len());
    if want > MAX_FILE_BYTES {
        return Err(FileError::TooLarge(meta.len()));
    }
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::with_capacity(want as usize);
    file.take(want).read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinates_beyond_the_limit_are_refused_by_vertex() {
        use glam::DVec3;
        assert!(check_extent(&[DVec3::ZERO, DVec3::splat(-MAX_COORDINATE_MM)]).is_ok());
        let e = check_extent(&[DVec3::ZERO, DVec3::new(0.0, 1e306, 0.0)]).unwrap_err();
        assert!(e.contains("vertex 2") && e.contains("1.000e306 mm") && e.contains("--units"), "{e}");
    }

    #[test]
    fn only_regular_files_and_only_the_bytes_asked_for_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.bin");
        std::fs::write(&p, [7u8; 100]).unwrap();
        assert_eq!(read_file(&p, Some(10)).unwrap(), vec![7u8; 10]);
        assert_eq!(read_file(&p, None).unwrap().len(), 100);
        assert_eq!(read_file(&p, Some(1_000)).unwrap().len(), 100);
        assert!(matches!(read_file(dir.path(), None), Err(FileError::NotRegular)));
        #[cfg(unix)]
        {
            // a FIFO is refused without being opened (opening it would wait for a writer)
            let fifo = dir.path().join("fifo");
            let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
            assert!(made.success());
            assert!(matches!(read_file(&fifo, None), Err(FileError::NotRegular)));
        }
    }
}
