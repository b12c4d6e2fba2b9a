//! Interaxial core: the algorithms of Devernay & Ramos Peon, "Novel View Synthesis for
//! Stereoscopic Cinema: Detecting and Removing Artifacts" (3DVP 2010), on in-memory planar
//! `f32` images.
//!
//! The left view stays the original; a new right view is synthesized at position `alpha`
//! between the cameras (0 = left camera, 1 = right camera):
//!
//! 1. [`backward_map`]: invert the forward maps `x − α·d_l` and `x + (1−α)·d_r` per scanline;
//! 2. [`synthesis`]: sample both originals through the backward maps, blend, fill holes;
//! 3. [`confidence`]: find where the new view disagrees with the originals;
//! 4. [`diffusion`]: smooth only those artifacts away.
//!
//! [`matcher`] is the paper's block matcher, [`refine`] its post-processing, [`scene`] a
//! procedural stereo scene with exact ground truth, [`metrics`] PSNR and SSIM. This crate
//! does no I/O and has no `unsafe`. [`frame`] runs the four stages of a frame with buffers
//! reused from one frame to the next.
//!
//! Conventions: images are rectified; `d_l(x_l)` maps left pixel `x_l` to `x_l − d_l` in the
//! right image, `d_r(x_r)` maps right pixel `x_r` to `x_r + d_r` in the left image; bigger
//! disparity is closer. Unknown disparity is NaN.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod backward_map;
pub mod confidence;
pub mod diffusion;
pub mod error;
pub mod frame;
pub mod image;
#[cfg(test)]
mod layout;
pub mod matcher;
pub mod metrics;
pub mod param;
pub mod refine;
pub mod sampling;
pub mod scene;
mod small_float;
pub mod synthesis;

pub use error::{CoreError, Result};
pub use image::{Image, Plane};
pub use param::ParamRange;
