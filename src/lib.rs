//! # tessera
//!
//! Rationalises a freeform design surface into flat triangular panels with as few distinct panel
//! types as possible, following "Optimised Paneling Solution" (GA2011), and measures what that
//! costs. Data flows one way:
//!
//! file → [`geometry::ReferenceSurface`] → [`geometry::Mesh`] (with UV) → relax → release →
//! [`panels::PanelLayout`] → [`pipeline::Report`] → files.
//!
//! | module | concept |
//! |---|---|
//! | [`geometry`] | NURBS surfaces ([`geometry::nurbs`]), knot vectors, the [`geometry::Mesh`] with its derived [`geometry::Topology`], the [`geometry::ReferenceSurface`] trait, exact test shapes |
//! | [`tessellation`] | the triangular grid over the UV domain ([`tessellation::grid`]) |
//! | [`optimise`] | dynamic relaxation in UV ([`optimise::relax`]) and the spring release in 3D ([`optimise::release`]) |
//! | [`panels`] | binning by sorted edge lengths ([`panels::binning`]), mother panels ([`panels::mother`]), mapping ([`panels::mapping`]) |
//! | [`analysis`] | deviation from the surface, kink angles, edge-length statistics |
//! | [`io`] | importers (NURBS JSON layouts) and exporters (OBJ, report JSON, sweep CSV) |
//! | [`pipeline`] | options of every stage, the run that chains them, the sweep |
//! | [`cli`] | the `tessera` command line: arguments, commands, progress, exit codes |

pub mod analysis;
pub mod cli;
pub mod geometry;
pub mod io;
pub mod optimise;
pub mod panels;
pub mod pipeline;
pub mod tessellation;
