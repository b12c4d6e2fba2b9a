//! Interaxial evaluation: how well the pipeline does, as a library.
//!
//! [`numerics`]: the diffusion schemes' error against run time, the whole pipeline at a few
//! diffusion settings, and the stiff checkerboard, as a [`Report`] that renders as CSV,
//! terminal tables and an SVG plot.
//!
//! Options are plain structs, the measuring functions return values, and separate functions
//! render or write them (every file atomically). Failures are an [`Error`] that keeps the
//! failure underneath as its [`source`](std::error::Error::source).
//!
//! The pipeline on the synthetic scene, scored against its exact view:
//!
//! ```
//! use interaxial_eval::numerics::{Stereo, pipeline_rows};
//!
//! let stereo = Stereo::synthetic(64, 48, 0.5)?;
//! let rows = pipeline_rows("pipeline", &stereo, 1)?;
//! assert_eq!(rows[0].scheme, "pipeline:none");
//! assert!(rows.iter().all(|row| row.psnr.is_some_and(|db| db > 20.0)));
//! # Ok::<(), interaxial_eval::Error>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod error;
pub mod numerics;
mod output;

pub use error::{Error, Result};
pub use numerics::Report;
pub use output::write_atomically;
