//! Interaxial node graph: typed nodes, TOML pipeline files, a demand-driven runner.
//!
//! [`declaration`] holds the plain-data description of a node type (typed ports, parameters
//! with defaults, ranges and docs); [`node`] what a node type implements and the [`Catalog`]
//! of node types a pipeline may use; [`nodes`] the built-in node types, one file each, and
//! the one list of them, from which [`registry`], [`docs`] and the OpenFX plugin's effects
//! derive (no global constructors, so a `cdylib` can use them). The crate reads pipeline
//! files ([`pipeline`]) or builds graphs in code ([`builder`]), checks either the same way
//! ([`check`]), plans which nodes a frame needs ([`plan`]) and runs frame sequences
//! ([`run`]), one render-farm chunk at a time if need be ([`farm`]); a node may read another's
//! output at a frame offset (`"plate.left@-1"`), and the runner then orders the frames that
//! depend on each other, keeping a bounded window of them. Node types discovered at
//! run time (OpenFX plug-ins) join the built-in ones in a [`Catalog`], with owned
//! declarations.
//!
//! A pipeline from TOML text, run on one frame:
//!
//! ```
//! use std::path::Path;
//!
//! use interaxial_graph::pipeline::{self, LoadOptions};
//! use interaxial_graph::run::{self, RunOptions, Silent};
//! use interaxial_graph::{Catalog, plan, value::Value};
//!
//! let text = r#"
//! [nodes.scene]
//! type = "scene"
//! width = 64
//! height = 32
//!
//! [nodes.preview]
//! type = "side_by_side"
//! left = "scene.left"
//! right = "scene.right"
//! "#;
//! let catalog = Catalog::builtin();
//! let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
//! let graph = pipeline::parse(text, "preview.toml", Path::new("."), options)?;
//! let plan = plan::plan(&graph, &["preview.image".to_owned()], false)?;
//! let outcome = run::run(&graph, &plan, &RunOptions::default(), &Silent)?;
//! assert!(outcome.ok());
//! let Some(Value::Image(preview)) = outcome.outputs.get("preview.image") else { panic!("no preview") };
//! assert_eq!(preview.size(), (128, 32));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod builder;
pub mod check;
pub mod declaration;
pub mod docs;
pub mod error;
pub mod farm;
pub mod frames;
pub mod node;
pub mod nodes;
pub mod other_frames;
pub mod pipeline;
pub mod plan;
pub mod pool;
pub mod registry;
pub mod run;
pub mod value;
mod window;

pub use declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
pub use node::Catalog;
pub use registry::{find, registry};
