//! File formats: importers ([`import`]) and exporters ([`export`]).

pub mod export;
pub mod import;
