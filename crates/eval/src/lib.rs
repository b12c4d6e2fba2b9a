//! Interaxial evaluation: how well the pipeline does, as a library.
//!
//! - [`scores`]: [`evaluate`] scores the pipeline on a folder in the [`middlebury`] layout
//!   (`scenes.tsv` and one folder per scene) against the captured views: PSNR and SSIM
//!   before and after artifact removal, PSNR of the [`border`] strips and of the interior,
//!   the disparities' bad pixels ([`disparity_errors`]), per scene and alpha, as an
//!   [`Evaluation`] that renders as CSV and Markdown. Disparities come from the ground truth,
//!   a [`Matcher`] or another tool's maps ([`external`]); any two views are the pair and any
//!   other the target ([`pairs`]).
//! - [`figures`]: one picture per scene and alpha (the views, their errors, the confidence
//!   map and magnified crops of the worst windows) and a JSON sidecar saying where
//!   everything in it is.
//! - [`numerics`]: the diffusion schemes' error against run time, the whole pipeline at a
//!   few diffusion settings, and the stiff checkerboard, as a [`Report`] that renders as CSV,
//!   terminal tables and an SVG plot.
//! - [`pan`]: a pan shot cut from a still scene (crops sliding a few pixels a frame), whose
//!   every frame and motion are exact.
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
//!
//! An evaluation of a Middlebury folder at alpha 0.5, written as `eval.csv` and `eval.md`
//! with one figure per scene:
//!
//! ```no_run
//! use std::path::Path;
//! use interaxial_eval::{EvalOptions, evaluate, figures};
//!
//! let options = EvalOptions { alphas: vec![0.5], ..EvalOptions::default() };
//! let out = Path::new("eval-out");
//! let mut sidecars = Vec::new();
//! let evaluation = evaluate(Path::new("data/middlebury"), &options, |scored| {
//!     let figure = scored.figure(&options.settings());
//!     figures::write(&out.join("figures"), &figure)?;
//!     sidecars.push(figure.sidecar);
//!     Ok(())
//! })?;
//! evaluation.write(out, &sidecars)?;
//! # Ok::<(), interaxial_eval::Error>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod border;
pub mod disparity_errors;
mod error;
pub mod external;
pub mod figures;
pub mod middlebury;
pub mod numerics;
mod output;
pub mod pairs;
pub mod pan;
pub mod scores;

pub use error::{Error, Result};
pub use numerics::Report;
pub use output::write_atomically;
pub use scores::{DisparitySource, EvalOptions, Evaluation, Matcher, Row, Scored, evaluate};
