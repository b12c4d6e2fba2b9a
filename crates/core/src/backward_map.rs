//! Stage 1: backward maps. Inverts the piecewise-linear forward maps
//! `φ_l(x) = x − α·d_l(x)` and `φ_r(x) = x + (1−α)·d_r(x)` per scanline, with an expansion
//! threshold separating depth discontinuities from slanted surfaces and the painter's
//! algorithm for occlusions.

use crate::error::Result;
use crate::image::Plane;

/// Parameters of [`backward_maps`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardMapParams {
    /// Position of the new view: 0 = left camera, 1 = right camera.
    pub alpha: f32,
    /// A forward-map segment longer than this (pixels) is a depth discontinuity, not a surface.
    pub expansion_threshold: f32,
}

impl Default for BackwardMapParams {
    fn default() -> Self {
        Self { alpha: 0.5, expansion_threshold: 2.0 }
    }
}

/// For every pixel of the new view, the x coordinate in each original view it comes from
/// (NaN = not visible from that view). A map is `None` when the new view cannot use it
/// (at `alpha = 0` only the left view contributes, at `alpha = 1` only the right one).
#[derive(Debug, Clone, PartialEq)]
pub struct BackwardMaps {
    /// Source x in the left view.
    pub left: Option<Plane>,
    /// Source x in the right view.
    pub right: Option<Plane>,
    /// The alpha the maps were built for.
    pub alpha: f32,
}

/// Builds both backward maps from the left and right disparity maps.
pub fn backward_maps(
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
) -> Result<BackwardMaps> {
    let _ = (disparity_left, disparity_right, params);
    Err(crate::CoreError::InvalidImage("backward maps: not implemented yet".into()))
}
