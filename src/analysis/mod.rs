//! Analysis: what the rationalisation costs — deviation from the design surface, kink angles,
//! and statistics of samples.

pub mod deviation;
pub mod frame;
pub mod heat;
pub mod kink;
pub mod stats;

pub use deviation::deviations;
pub use heat::HeatScale;
pub use kink::kink_angles_deg;
pub use stats::{EdgeStats, Summary};
