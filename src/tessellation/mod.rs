//! Tessellation: the initial triangulation of the design surface's parameter domain.

pub mod grid;

pub use grid::{grid, quad_counts, Density, DiagonalPattern, GridError, GridOptions};
