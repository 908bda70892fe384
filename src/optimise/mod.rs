//! Optimisation stages: dynamic relaxation on the surface, then the spring release in 3D.

pub mod anderson;
pub mod relax;
pub mod release;

pub use relax::{relax, Damping, RelaxError, RelaxOptions, RelaxReport};
pub use release::{release, BoundaryMode, ReleaseError, ReleaseOptions, ReleaseReport};
