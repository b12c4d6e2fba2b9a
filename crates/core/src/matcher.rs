//! The paper's "crudest stereo method": fixed-window SAD block matching, winner-takes-all,
//! left-right cross-check, hole filling with the farthest neighbouring depth, 3×3 median.

use crate::error::Result;
use crate::image::{Image, Plane};

/// Parameters of [`block_match`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchParams {
    /// Side of the square SAD window (odd).
    pub window: usize,
    /// Largest disparity searched, in pixels.
    pub max_disparity: usize,
    /// Left-right consistency tolerance, in pixels.
    pub cross_check_tolerance: f32,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self { window: 9, max_disparity: 64, cross_check_tolerance: 1.0 }
    }
}

/// The two disparity maps of a stereo pair, in the crate's convention.
#[derive(Debug, Clone, PartialEq)]
pub struct DisparityPair {
    /// `d_l`, on left-view pixels.
    pub left: Plane,
    /// `d_r`, on right-view pixels.
    pub right: Plane,
}

/// Matches a rectified pair.
pub fn block_match(left: &Image, right: &Image, params: &MatchParams) -> Result<DisparityPair> {
    let _ = (left, right, params);
    Err(crate::CoreError::InvalidImage("matcher: not implemented yet".into()))
}
