//! Geometry: NURBS surfaces, meshes and the reference-surface abstraction. Depends on nothing
//! else in the crate.

pub mod knots;
pub mod mesh;
pub mod nurbs;
pub mod shapes;
pub mod surface;
pub mod units;

pub use mesh::{Mesh, MeshDefect, Topology, NO_FACE};
pub use nurbs::{ClosestPoint, NurbsError, NurbsSurface};
pub use surface::{ReferenceSurface, UvRect};
pub use units::LengthUnit;
