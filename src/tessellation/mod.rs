//! Tessellation: the initial triangulation of the design surface's parameter domain — a
//! structured grid over a rectangle, a constrained Delaunay triangulation of a polygonal
//! region (flattened meshes, trimmed surfaces), one half of it mirrored (the symmetric layout), a
//! quarter mirrored twice, a wedge turned about a rotation's axis, or a Chebyshev net of equal
//! edges with a Delaunay boundary strip.

pub mod chebyshev;
pub mod delaunay;
pub mod grid;
pub mod symmetric;

pub use chebyshev::{
    chebyshev, chebyshev_net, chebyshev_net_from, half_side_nets, side_nets, sides, NetReport, SideNets,
};
pub use delaunay::{
    delaunay, delaunay_between, delaunay_half, delaunay_half_with_net, delaunay_quarter, delaunay_quarter_with_net,
    delaunay_wedge, delaunay_wedge_with_net, delaunay_with_net, DelaunayError, DelaunayOptions, DelaunayReport,
};
pub use grid::{grid, quad_counts, Density, DiagonalPattern, GridError, GridOptions, Spacing};
pub use symmetric::{
    half_of, kaleidoscope, kaleidoscope_images, mirror_half, mirror_quarter, rotate_wedge, rotation_error_mm,
    symmetry_error_mm, turn_wedge, unfold, HalfSurface, Image, KaleidoscopeMesh, MirroredMesh, QuarteredMesh,
    WedgedMesh,
};
