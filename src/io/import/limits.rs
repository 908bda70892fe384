//! The largest inputs tessera reads, checked before anything of that size is allocated.
//!
//! A design mesh of a glazed roof has thousands to a million triangles; scans and dense exports a
//! few million. The limits leave room above that while keeping a hostile count (a glTF accessor
//! that claims 2^31 elements, nodes instancing a mesh thousands of times) from reserving
//! gigabytes: 2^24 vertices are 400 MB as f64 points.

/// Most vertices a mesh input may have (after node instancing, before welding).
pub const MAX_VERTICES: usize = 1 << 24;

/// Most triangles a mesh input may have (after polygons and strips are split).
pub const MAX_TRIANGLES: usize = 1 << 24;
