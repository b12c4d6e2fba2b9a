//! Stage 2: synthesis. Samples both originals through the backward maps, blends them by
//! alpha and fills the remaining holes along the scanline.

use crate::backward_map::BackwardMaps;
use crate::error::Result;
use crate::image::{Image, Plane};

/// Where each pixel of the synthesized view came from (stored as `f32` codes in a [`Plane`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Visibility {
    /// Seen from neither view: filled along the scanline.
    Hole = 0,
    /// Seen from the left view only.
    LeftOnly = 1,
    /// Seen from the right view only.
    RightOnly = 2,
    /// Seen from both views: blended.
    Both = 3,
}

/// The synthesized view and its visibility mask.
#[derive(Debug, Clone, PartialEq)]
pub struct Synthesis {
    /// The new view.
    pub image: Image,
    /// [`Visibility`] code of each pixel.
    pub mask: Plane,
}

/// Synthesizes the view at `maps.alpha` from the two originals.
pub fn synthesize(left: &Image, right: &Image, maps: &BackwardMaps) -> Result<Synthesis> {
    let _ = (left, right, maps);
    Err(crate::CoreError::InvalidImage("synthesis: not implemented yet".into()))
}
