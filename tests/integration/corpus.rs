//! Locating the shared third-party test corpus (`../shared/corpus`, or `TESSERA_CORPUS`). A
//! missing corpus fails the tests that need it; it never skips them.

use std::path::PathBuf;

/// The corpus folder.
pub fn root() -> PathBuf {
    let dir = match std::env::var_os("TESSERA_CORPUS") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus"),
    };
    assert!(dir.join("README.md").is_file(), "test corpus not found at {} (set TESSERA_CORPUS)", dir.display());
    dir
}

/// A file of the corpus, which must exist.
pub fn file(relative: &str) -> PathBuf {
    let p = root().join(relative);
    assert!(p.is_file(), "corpus file {} is missing", p.display());
    p
}
