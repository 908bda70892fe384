//! Optimisation stages: dynamic relaxation on the surface, then the spring release in 3D (the
//! paper's method) or the congruence solve (few panel shapes within a tolerance and a budget).

pub mod anderson;
pub mod budget;
pub mod congruence;
mod edge_system;
mod matching;
pub mod relax;
pub mod release;

pub use congruence::{congruence, congruence_from, CongruenceError, CongruenceOptions, CongruenceReport};
pub use relax::{relax, relax_pinned, Damping, RelaxError, RelaxOptions, RelaxReport};
pub use release::{release, release_pinned, BoundaryMode, ReleaseBudget, ReleaseError, ReleaseOptions, ReleaseReport};
