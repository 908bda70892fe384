//! Exporters: every file is written atomically ([`atomic`]), and a run's whole set is swapped
//! into its output folder at once ([`staged`]).

pub mod atomic;
pub mod charts;
pub mod csv;
pub mod cut;
pub mod gltf;
pub mod nurbs_json;
pub mod obj;
pub mod palette;
pub mod placement;
pub mod ply;
pub mod png;
pub mod report;
pub mod schedule;
pub mod set;
pub mod staged;
pub mod title;

pub use atomic::{write_atomic, WriteError};
