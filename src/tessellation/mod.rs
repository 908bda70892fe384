//! Tessellation: the initial triangulation of the design surface's parameter domain — a
//! structured grid over a rectangle, or a constrained Delaunay triangulation of a polygonal
//! region (flattened meshes, trimmed surfaces).

pub mod delaunay;
pub mod grid;

pub use delaunay::{delaunay, DelaunayError, DelaunayOptions, DelaunayReport};
pub use grid::{grid, quad_counts, Density, DiagonalPattern, GridError, GridOptions, Spacing};
