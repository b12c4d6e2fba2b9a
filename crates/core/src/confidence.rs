//! Stage 3: confidence (artifact map). Compares intensity, gradient and Laplacian of the
//! synthesized view with the originals seen through the same backward maps.

use crate::backward_map::BackwardMaps;
use crate::error::Result;
use crate::image::{Image, Plane};

/// Parameters of [`confidence`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfidenceParams {
    /// At most this fraction of pixels keeps a non-zero value (the paper: 5%).
    pub max_fraction: f32,
}

impl Default for ConfidenceParams {
    fn default() -> Self {
        Self { max_fraction: 0.05 }
    }
}

/// The artifact map in [0, 1]: 0 = trusted, 1 = the worst artifact.
pub fn confidence(
    synthesized: &Image,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    params: &ConfidenceParams,
) -> Result<Plane> {
    let _ = (synthesized, left, right, maps, params);
    Err(crate::CoreError::InvalidImage("confidence: not implemented yet".into()))
}
