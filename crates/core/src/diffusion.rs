//! Stage 4: diffusion (artifact removal). Anisotropic diffusion driven by the artifact map:
//! artifacts are smoothed, pixels the map trusts are untouched.

use crate::error::Result;
use crate::image::{Image, Plane};

/// How the diffusion equation is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Scheme {
    /// The paper's explicit scheme and parameters, for reproduction (may be unstable).
    Paper,
    /// The same final time in enough explicit steps to satisfy the maximum principle.
    #[default]
    Stable,
}

/// Parameters of [`diffuse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffusionParams {
    /// Integration scheme.
    pub scheme: Scheme,
    /// Time step of the paper's scheme.
    pub time_step: f32,
    /// Number of steps of the paper's scheme; final time = `iterations · time_step`.
    pub iterations: u32,
}

impl Default for DiffusionParams {
    fn default() -> Self {
        Self { scheme: Scheme::default(), time_step: 0.3, iterations: 20 }
    }
}

/// What a diffusion run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiffusionStats {
    /// Pixels updated (conductance > 0 at the pixel or a 4-neighbour).
    pub active_pixels: usize,
    /// Explicit steps taken.
    pub steps: u32,
    /// Stability warnings (e.g. the paper's time step above the bound).
    pub warnings: Vec<String>,
}

/// The image after diffusion and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Diffused {
    /// The smoothed image.
    pub image: Image,
    /// Counters and warnings.
    pub stats: DiffusionStats,
}

/// Diffuses `image` with conductance `conductance` (the artifact map, in [0, 1]).
pub fn diffuse(image: &Image, conductance: &Plane, params: &DiffusionParams) -> Result<Diffused> {
    let _ = (image, conductance, params);
    Err(crate::CoreError::InvalidImage("diffusion: not implemented yet".into()))
}
