//! Interaxial node graph: typed nodes, TOML pipeline files, a demand-driven runner.
//!
//! [`declaration`] holds the plain-data description of a node type (typed ports, parameters
//! with defaults, ranges and docs) and [`registry`] the explicit list of built-in node types;
//! both are usable from a `cdylib` (no global constructors, no I/O).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod declaration;
mod pending;
pub mod registry;

pub use declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
pub use registry::{find, registry};
