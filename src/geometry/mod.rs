//! Geometry: NURBS surfaces, meshes, parameter-plane regions and the reference-surface
//! abstraction. Depends on nothing else in the crate.

mod bijective;
pub mod curve;
pub mod cut;
pub mod knots;
pub mod mesh;
pub mod mesh_surface;
pub mod nurbs;
pub mod param;
pub mod region;
pub mod shapes;
pub mod soundness;
pub mod surface;
pub mod symmetry;
pub mod trimmed;
pub mod units;
mod uv_grid;

pub use mesh::{Mesh, MeshDefect, Topology, NO_FACE};
pub use mesh_surface::MeshSurface;
pub use nurbs::{ClosestPoint, NurbsError, NurbsSurface};
pub use param::{ParametrisationError, ParametrisationMethod, ParametrisationReport};
pub use region::{RegionError, UvRegion};
pub use surface::{DomainSides, ReferenceSurface, UvRect, SIDE_NAMES};
pub use symmetry::{Symmetry, SymmetryReport, UvLine, UvMirror, UvRotation};
pub use trimmed::TrimmedSurface;
pub use units::LengthUnit;
