//! Interaxial core: the algorithms of Devernay & Ramos Peon, "Novel View Synthesis for
//! Stereoscopic Cinema: Detecting and Removing Artifacts" (3DVP 2010), on in-memory planar
//! `f32` images.
//!
//! The left view stays the original; a new right view is synthesized at position `alpha`
//! between the cameras (0 = left camera, 1 = right camera):
//!
//! 1. [`backward_map`]: invert the forward maps `x − α·d_l` and `x + (1−α)·d_r` per scanline
//!    (the module also holds the configuration the maps carry on to the later stages:
//!    [`SynthesisMode`](backward_map::SynthesisMode) and enhanced mode's improvements);
//! 2. [`synthesis`]: sample both originals through the backward maps, blend, fill holes
//!    ([`channels`] resamples the other channels of the view, alpha, depth, motion, through
//!    the same maps);
//! 3. [`confidence`]: find where the new view disagrees with the originals;
//! 4. [`diffusion`]: smooth only those artifacts away.
//!
//! [`sampling`] is the row sampler synthesis and confidence share. The stage modules depend
//! on each other in one direction, `backward_map` → `sampling` → `synthesis` → `channels` →
//! `confidence` → `diffusion`: each uses only the modules to its left (and the shared basics, such as
//! [`image`] and [`error`]); a unit test checks this on the crate's own source.
//!
//! [`matcher`] holds the paper's block matcher and [`match_pair`](matcher::match_pair), which
//! runs it or [`sgm`] (semi-global matching over a signed range); [`search_range`] estimates
//! that range; [`refine`] is the matchers' post-processing, [`retarget`] the plan that moves a
//! shot to another screen (which eye is the hero, vergence, the depth budget), [`scene`] a procedural stereo
//! scene with exact ground truth (and [`scene::sequence`], the scene in motion), [`metrics`]
//! PSNR, SSIM and flicker, [`motion`] the motion between frames, [`flow`] that motion
//! computed from the images (Dense Inverse Search), [`temporal`] disparities
//! filtered along motion, [`disparity_check`] whether a
//! disparity map's values are plausible for its image, [`nuke`] Nuke's disparity layers in the
//! core's convention, [`colour`] the sRGB transfer function. This crate does no I/O and has no
//! `unsafe`. [`frame`] runs the four stages of a frame with buffers reused from one frame to
//! the next.
//!
//! Conventions: images are rectified; `d_l(x_l)` maps left pixel `x_l` to `x_l − d_l` in the
//! right image, `d_r(x_r)` maps right pixel `x_r` to `x_r + d_r` in the left image; bigger
//! disparity is closer. Unknown disparity is NaN.
//!
//! The four stages on the embedded synthetic scene, whose exact middle view is known:
//!
//! ```
//! use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
//! use interaxial_core::confidence::{ConfidenceParams, confidence};
//! use interaxial_core::diffusion::{DiffusionParams, diffuse};
//! use interaxial_core::metrics::psnr;
//! use interaxial_core::scene::SyntheticScene;
//! use interaxial_core::synthesis::synthesize;
//!
//! # fn main() -> interaxial_core::Result<()> {
//! let scene = SyntheticScene::new(192, 108)?;
//! let (left, right) = (scene.left(), scene.right());
//! let params = BackwardMapParams { alpha: 0.5, ..BackwardMapParams::DEFAULT };
//! let maps = backward_maps(&scene.disparity_left(), &scene.disparity_right(), &params)?;
//! let synthesis = synthesize(&left, &right, &maps)?;
//! let artifacts = confidence(&synthesis.image, &left, &right, &maps, &ConfidenceParams::DEFAULT)?;
//! let new_view = diffuse(&synthesis.image, &artifacts, &DiffusionParams::DEFAULT)?.image;
//! let exact = scene.view(0.5)?;
//! assert!(psnr(&exact, &new_view, 1.0)? > 30.0);
//! # Ok(())
//! # }
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod backward_map;
pub mod border_fill;
pub mod channels;
pub mod colour;
pub mod confidence;
pub mod diffusion;
pub mod disparities;
pub mod disparity_check;
pub mod error;
pub mod flow;
pub mod frame;
pub mod image;
#[cfg(test)]
mod layout;
pub mod matcher;
pub mod metrics;
pub mod motion;
pub mod nuke;
pub mod param;
pub mod refine;
pub mod retarget;
pub mod sampling;
pub mod scene;
pub mod search_range;
pub mod sgm;
mod small_float;
pub mod subpixel;
pub mod synthesis;
pub mod temporal;

pub use error::{CoreError, Result};
pub use image::{Image, Plane};
pub use param::ParamRange;
