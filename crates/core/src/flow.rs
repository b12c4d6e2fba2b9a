//! Optical flow by Dense Inverse Search (Kroeger, Timofte, Dai and Van Gool, "Fast Optical
//! Flow using Dense Inverse Search", ECCV 2016): the backward [`Motion`] of a frame from the
//! frame before it, computed from the two images alone.
//!
//! Both frames become grey pyramids (each level half the size of the one below, by 2×2
//! averages; [`pyramid`]). From the coarsest level down to [`FlowParams::finest_level`], a
//! grid of square patches of the current frame (side `patch_size`, every `patch_stride`
//! pixels) is each searched for in the previous frame by inverse-compositional Lucas–Kanade
//! ([`patches`]): starting from the coarser level's motion at the patch centre, a few
//! Gauss–Newton steps on the zero-mean patch difference, with the template's gradient and
//! Hessian computed once. A patch that ends worse than it started, or moves further than its
//! own size, keeps its start. The patches' motions are then made dense: every pixel takes the
//! average of the patches that cover it, each weighted by `1 / max(1, |I_{t−1}(p + u) −
//! I_t(p)|)` (grey levels 0–255), so a patch that does not fit the pixel counts little.
//! Then, unless [`FlowParams::refinement`] is 0, a few fixed-point iterations of variational
//! refinement ([`variational`]: brightness and gradient constancy along the motion, robustly
//! penalised and normalised by the gradient, plus smoothness) correct it. The finest level's
//! motion is scaled up to the full frame by bilinear interpolation.
//!
//! The result looks back, as [`Motion`] does: the pixel at `p` of frame `t` shows the point
//! that was at `p − m(p)` in frame `t − 1`. It is marked visible where `p − m(p)` lies inside
//! the previous frame; the flow does not detect occlusions.
//!
//! The presets follow OpenCV's `DISOpticalFlow` (`ultrafast`, `fast`, `medium`; OpenCV's
//! spatial propagation between neighbouring patches is not done: on the moving synthetic
//! scene it made the motion worse). The README's section on flicker compares them with
//! OpenCV's.
//!
//! ```
//! use interaxial_core::flow::{FlowParams, optical_flow};
//! use interaxial_core::image::Image;
//!
//! // A texture that moved 2 px right and 1 px down between the frames.
//! let texture = |x: f32, y: f32| (0.31 * x).sin() * (0.23 * y).cos() + (0.17 * (x + y)).sin();
//! let previous = Image::from_fn(96, 64, 1, |_, x, y| texture(x as f32, y as f32));
//! let current = Image::from_fn(96, 64, 1, |_, x, y| texture(x as f32 - 2.0, y as f32 - 1.0));
//! let full_size = FlowParams { finest_level: 0, ..FlowParams::DEFAULT };
//! let motion = optical_flow(&current, &previous, &full_size).unwrap();
//! assert!((motion.x.get(48, 32) - 2.0).abs() < 0.1 && (motion.y.get(48, 32) - 1.0).abs() < 0.1);
//! ```

mod patches;
mod pyramid;
mod variational;

use crate::error::{CoreError, Result};
use crate::image::Image;
use crate::motion::Motion;
use crate::param::ParamRange;

use patches::{PatchGrid, densify, search_patches};
use pyramid::{Flow, grey, pyramid};
use variational::refine;

/// A named set of [`FlowParams`], after OpenCV's `DISOpticalFlow` presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlowPreset {
    /// Patches of 8 every 4 pixels down to a quarter of the size, 12 steps, no refinement.
    Ultrafast,
    /// As `ultrafast` with 16 steps and 5 refinement iterations.
    Fast,
    /// Patches of 12 every 8 pixels down to half the size, 25 steps, 5 refinement iterations.
    Medium,
}

impl FlowPreset {
    /// Every preset.
    pub const ALL: [Self; 3] = [Self::Ultrafast, Self::Fast, Self::Medium];
    /// The preset the `flow` node and `synth --motion flow` use.
    pub const DEFAULT: Self = Self::Fast;

    /// The name pipeline files and the CLI use.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ultrafast => "ultrafast",
            Self::Fast => "fast",
            Self::Medium => "medium",
        }
    }

    /// The preset called `name`; errors listing the presets otherwise.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("preset", Self::ALL, Self::name, name)
    }

    /// Its parameters.
    pub const fn params(self) -> FlowParams {
        let (patch_size, patch_stride, iterations, finest_level, refinement) = match self {
            Self::Ultrafast => (8, 4, 12, 2, 0),
            Self::Fast => (8, 4, 16, 2, 5),
            Self::Medium => (12, 8, 25, 1, 5),
        };
        FlowParams { patch_size, patch_stride, iterations, finest_level, levels: 0, refinement }
    }
}

/// The parameters of [`optical_flow`] (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FlowParams {
    /// Side of the square patches, pixels of their level.
    pub patch_size: usize,
    /// Distance between neighbouring patches, pixels (at most `patch_size`, so the patches
    /// cover every pixel).
    pub patch_stride: usize,
    /// Gauss–Newton steps per patch and level (fewer when a step moves less than 0.01 px).
    pub iterations: usize,
    /// The finest level searched (0: the full frame; 2: a quarter of its width), whose motion
    /// is scaled up to the frame.
    pub finest_level: usize,
    /// How many levels are searched, from the finest up; 0: as many as the frame's size allows
    /// (OpenCV's choice: the coarsest level is about four patches across).
    pub levels: usize,
    /// Fixed-point iterations of the variational refinement of each level's dense motion
    /// (0: none).
    pub refinement: usize,
}

impl FlowParams {
    /// Valid patch sides, pixels.
    pub const PATCH_SIZE: ParamRange = ParamRange::new("patch_size", 4.0, 32.0);
    /// Valid patch strides, pixels.
    pub const PATCH_STRIDE: ParamRange = ParamRange::new("patch_stride", 1.0, 32.0);
    /// Valid step counts.
    pub const ITERATIONS: ParamRange = ParamRange::new("iterations", 1.0, 200.0);
    /// Valid finest levels.
    pub const FINEST_LEVEL: ParamRange = ParamRange::new("finest_level", 0.0, 6.0);
    /// Valid level counts (0: automatic).
    pub const LEVELS: ParamRange = ParamRange::new("levels", 0.0, 12.0);
    /// Valid refinement iteration counts.
    pub const REFINEMENT: ParamRange = ParamRange::new("refinement_iterations", 0.0, 50.0);
    /// The default preset's parameters.
    pub const DEFAULT: Self = FlowPreset::DEFAULT.params();

    /// Checks every parameter against its range, and the stride against the patch size.
    pub fn validate(&self) -> Result<()> {
        Self::PATCH_SIZE.check(self.patch_size as f64)?;
        Self::PATCH_STRIDE.check(self.patch_stride as f64)?;
        Self::ITERATIONS.check(self.iterations as f64)?;
        Self::FINEST_LEVEL.check(self.finest_level as f64)?;
        Self::LEVELS.check(self.levels as f64)?;
        Self::REFINEMENT.check(self.refinement as f64)?;
        if self.patch_stride > self.patch_size {
            return Err(CoreError::InvalidParameter {
                name: Self::PATCH_STRIDE.name,
                value: self.patch_stride.to_string(),
                reason: format!(
                    "must be at most `patch_size` = {}, or some pixels are in no patch",
                    self.patch_size
                ),
            });
        }
        Ok(())
    }

    /// The levels searched for a frame of `width × height`, coarsest first; errors when the
    /// frame is smaller than a patch.
    fn searched_levels(&self, width: usize, height: usize) -> Result<Vec<usize>> {
        let patch = self.patch_size;
        if width.min(height) < patch {
            return Err(CoreError::InvalidImage(format!(
                "the frames are {width}x{height}, smaller than a flow patch ({patch} px)"
            )));
        }
        // The deepest level at which a patch still fits.
        let deepest = ((width.min(height) / patch) as f64).log2().floor() as usize;
        let coarsest = match self.levels {
            0 => {
                let across = (width.max(height) as f64 / (4 * patch) as f64).log2().round().max(0.0);
                (across as usize).max(self.finest_level).min(deepest)
            }
            levels => (self.finest_level + levels - 1).min(deepest),
        };
        let finest = self.finest_level.min(coarsest);
        Ok((finest..=coarsest).rev().collect())
    }
}

impl Default for FlowParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The backward motion of `image` (frame `t`) from `previous` (frame `t − 1`), by Dense
/// Inverse Search (see the [module docs](self)). Colour frames are compared by their luma.
/// Errors when the frames' sizes differ, a sample is not finite (naming the frame: `image` or
/// `previous`), a frame is smaller than a patch, or a parameter is out of range.
pub fn optical_flow(image: &Image, previous: &Image, params: &FlowParams) -> Result<Motion> {
    params.validate()?;
    let (width, height) = image.size();
    previous.expect_size("`previous`", width, height)?;
    let levels = params.searched_levels(width, height)?;
    let coarsest = levels[0];
    let current = pyramid(grey(image, "`image`")?, coarsest);
    let before = pyramid(grey(previous, "`previous`")?, coarsest);
    let mut flow: Option<Flow> = None;
    for &level in &levels {
        let (template, target) = (&current[level], &before[level]);
        let start = match flow {
            Some(coarser) => coarser.scaled(template.width(), template.height(), 2.0),
            None => Flow::zeros(template.width(), template.height()),
        };
        let grid = PatchGrid::new(template.width(), template.height(), params);
        let found = search_patches(template, target, &start, &grid, params.iterations);
        let dense = densify(template, target, &grid, &found);
        flow = Some(refine(template, target, dense, params.refinement));
    }
    let finest = flow.expect("at least one level is searched");
    let factor = (1 << levels[levels.len() - 1]) as f32;
    finest.motion(width, height, factor)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::sequence::SceneSequence;

    #[test]
    fn the_moving_scene_motion_is_found_within_a_fraction_of_a_pixel() {
        let shot = SceneSequence::new(640, 360).unwrap();
        let (previous, current) = (shot.frame(5).unwrap().left(), shot.frame(6).unwrap().left());
        let exact = shot.motion(6, 0.0).unwrap();
        let none = Motion::still(640, 360).end_point_error(&exact);
        for preset in FlowPreset::ALL {
            let found = optical_flow(&current, &previous, &preset.params()).unwrap();
            let error = found.end_point_error(&exact);
            assert!(error < 0.35 && error < none / 3.0, "{}: EPE {error} px, {none} px still", preset.name());
        }
    }

    #[test]
    fn out_of_frame_sources_are_not_visible() {
        let texture = |x: f32, y: f32| (0.37 * x).sin() + (0.29 * y).cos() + (0.11 * x * y).sin();
        let previous = Image::from_fn(64, 48, 3, |_, x, y| texture(x as f32, y as f32));
        let current = Image::from_fn(64, 48, 3, |_, x, y| texture(x as f32 - 3.0, y as f32));
        let motion =
            optical_flow(&current, &previous, &FlowParams { finest_level: 0, ..FlowParams::DEFAULT })
                .unwrap();
        assert_eq!(motion.visible.get(0, 20), 0.0, "x − 3 is outside the previous frame");
        assert_eq!(motion.visible.get(40, 20), 1.0);
        assert!((motion.x.get(40, 20) - 3.0).abs() < 0.1, "{}", motion.x.get(40, 20));
    }

    #[test]
    fn bad_frames_and_parameters_are_refused_by_name() {
        let frame = Image::from_fn(32, 32, 1, |_, x, y| ((x * 7 + y * 3) % 11) as f32);
        let small = Image::zeros(32, 30, 1);
        let error = optical_flow(&frame, &small, &FlowParams::DEFAULT).unwrap_err().to_string();
        assert!(error.contains("`previous`") && error.contains("32x30"), "{error}");
        let mut nan = frame.clone();
        nan.plane_mut(0).set(3, 4, f32::NAN);
        let error = optical_flow(&nan, &frame, &FlowParams::DEFAULT).unwrap_err().to_string();
        assert!(error.contains("`image`") && error.contains("non-finite"), "{error}");
        let error = optical_flow(&frame, &nan, &FlowParams::DEFAULT).unwrap_err().to_string();
        assert!(error.contains("`previous`"), "{error}");
        let tiny = Image::zeros(6, 6, 1);
        let error = optical_flow(&tiny, &tiny, &FlowParams::DEFAULT).unwrap_err().to_string();
        assert!(error.contains("6x6") && error.contains("patch"), "{error}");
        let wide = FlowParams { patch_stride: 9, ..FlowParams::DEFAULT };
        let error = optical_flow(&frame, &frame, &wide).unwrap_err().to_string();
        assert!(error.contains("patch_stride"), "{error}");
        let none = FlowParams { iterations: 0, ..FlowParams::DEFAULT };
        assert!(optical_flow(&frame, &frame, &none).unwrap_err().to_string().contains("iterations"));
        assert!(FlowPreset::from_name("slow").unwrap_err().to_string().contains("ultrafast, fast, medium"));
    }

    #[test]
    fn the_levels_fit_the_frame() {
        let params = FlowParams::DEFAULT;
        // 1920/32 = 60 → 2^6 (OpenCV's choice); 135 patches high allow 7.
        assert_eq!(params.searched_levels(1920, 1080).unwrap(), [6, 5, 4, 3, 2]);
        // Too small for the finest level: searched at the deepest level a patch fits.
        assert_eq!(params.searched_levels(20, 20).unwrap(), [1]);
        let three = FlowParams { levels: 3, ..params };
        assert_eq!(three.searched_levels(1920, 1080).unwrap(), [4, 3, 2]);
    }
}
