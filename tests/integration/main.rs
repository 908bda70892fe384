//! tessera's integration tests: one binary (see STYLE.md), one module per concern.

mod corpus;
mod nurbs_import;
