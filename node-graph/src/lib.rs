//! Interaxial node graph: typed nodes, TOML pipeline files, a demand-driven runner.
//!
//! [`declaration`] holds the plain-data description of a node type (typed ports, parameters
//! with defaults, ranges and docs) and [`registry`] the explicit list of built-in node types;
//! both are usable from a `cdylib` (no global constructors, no I/O). With the default
//! `runner` feature the crate also reads pipeline files ([`pipeline`]) or builds graphs in code
//! ([`builder`]), checks either the same way ([`check`]), plans which nodes a
//! frame needs ([`plan`]) and runs frame sequences ([`run`]), one render-farm chunk at a time
//! if need be ([`farm`]). Node types discovered at run time (OpenFX plug-ins) join the built-in
//! ones in a [`node::Catalog`], with owned declarations.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod declaration;
pub mod registry;

#[cfg(feature = "runner")]
pub mod builder;
#[cfg(feature = "runner")]
pub mod check;
#[cfg(feature = "runner")]
pub mod error;
#[cfg(feature = "runner")]
pub mod farm;
#[cfg(feature = "runner")]
pub mod frames;
#[cfg(feature = "runner")]
pub mod node;
#[cfg(feature = "runner")]
pub mod nodes;
#[cfg(feature = "runner")]
pub mod pipeline;
#[cfg(feature = "runner")]
pub mod plan;
#[cfg(feature = "runner")]
pub mod run;
#[cfg(feature = "runner")]
pub mod value;

pub use declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
pub use registry::{find, registry};
