//! tessera's integration tests: one binary (see STYLE.md), one module per concern.

mod cli;
mod congruence;
mod corpus;
mod fabrication;
mod flattening;
mod geomdl_oracle;
mod mesh_input;
mod nurbs_import;
mod output_set;
mod shells;
mod structure;
mod trimmed;
mod wholeness;
