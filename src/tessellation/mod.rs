//! Tessellation: the initial triangulation of the design surface's parameter domain — a
//! structured grid over a rectangle, a constrained Delaunay triangulation of a polygonal
//! region (flattened meshes, trimmed surfaces), or one half of it mirrored (the symmetric layout).

pub mod delaunay;
pub mod grid;
pub mod symmetric;

pub use delaunay::{delaunay, delaunay_half, DelaunayError, DelaunayOptions, DelaunayReport};
pub use grid::{grid, quad_counts, Density, DiagonalPattern, GridError, GridOptions, Spacing};
pub use symmetric::{mirror_half, symmetry_error_mm, MirroredMesh};
