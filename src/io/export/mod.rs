//! Exporters: every file is written atomically ([`atomic`]).

pub mod atomic;
pub mod csv;
pub mod nurbs_json;
pub mod obj;
pub mod palette;
pub mod report;

pub use atomic::{write_atomic, WriteError};
