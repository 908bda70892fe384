//! The pipeline: options of every stage, the run that chains them, the sweep, the report.
//! Only this module knows every stage.

pub mod config;
pub mod convert;
pub mod input;
pub mod layout;
pub mod options;
pub mod progress;
pub mod report;
pub mod run;
pub mod seam;
pub mod sweep;

pub use config::{default_config_text, load_config, parse_config, ConfigError};
pub use convert::{convert, ConvertSummary};
pub use input::{load_design, read_document, read_mesh, Design, MeshFile, MeshInputReport};
pub use layout::{tessellate, MeshFold, Tessellation};
pub use options::{Layout, Method, PanelizeOptions};
pub use progress::{NoProgress, Progress, Stage};
pub use report::Report;
pub use run::{panelize, InputInfo, PipelineError, RunResult};
pub use sweep::{congruence_sweep, sweep, CongruenceRow, SweepRow};
