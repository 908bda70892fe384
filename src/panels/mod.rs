//! Panels: binning by sorted edge lengths, mother panels, mapping, and the [`PanelLayout`] that
//! holds them together.

pub mod binning;
pub mod hand;
pub mod layout;
pub mod mapping;
pub mod mother;

pub use binning::{bin, panel_key, BinError, Binning, PanelKey};
pub use hand::{Hand, Handedness};
pub use layout::{bin_triangles, LayoutDefect, PanelLayout, PanelType};
pub use mapping::Placement;
pub use mother::MotherPanel;
