//! A pan shot cut from a still stereo scene: crops of one size sliding a whole number of
//! pixels per frame across the scene's views, its ground-truth view and its disparities, so
//! every frame's truth is exact, the motion too.
//!
//! Frame `t` (from 0) is the crop whose top-left corner is at `t·step` in the scene. A crop
//! sliding right and down shows the scene moving left and up: the pixel at `p` of frame `t`
//! shows the scene point at `t·step + p`, which frame `t − 1` showed at `p + step`, so the
//! backward motion ([`Motion`]) is `−step` everywhere, visible where `p + step` lies inside
//! the crop.
//!
//! ```
//! use interaxial_core::{Image, Plane};
//! use interaxial_eval::pan::{PanShot, StillScene};
//!
//! let image = Image::from_fn(40, 30, 1, |_, x, y| (x + 100 * y) as f32);
//! let map = Plane::zeros(40, 30);
//! let still = StillScene { left: image.clone(), right: image.clone(), truth: image, disparity: [map.clone(), map] };
//! let shot = PanShot::new(still, 30, 20, (2, 1), 5).unwrap();
//! let (before, now) = (shot.frame(2).unwrap(), shot.frame(3).unwrap());
//! // p − m = p + (2, 1): the pixel now at (4, 4) was at (6, 5).
//! assert_eq!(now.left.plane(0).get(4, 4), before.left.plane(0).get(6, 5));
//! assert_eq!(shot.motion().x.get(4, 4), -2.0);
//! ```

use std::path::Path;

use interaxial_core::motion::Motion;
use interaxial_core::{CoreError, Image, Plane};
use interaxial_io::{read_image, read_middlebury_disparity};

use crate::error::Result;
use crate::middlebury::Scene;

/// A still stereo scene: both views, the exact view at the new position and both
/// disparity maps (`d_l`, `d_r`), all one size.
#[derive(Debug, Clone)]
pub struct StillScene {
    /// The left view.
    pub left: Image,
    /// The right view.
    pub right: Image,
    /// The exact new view.
    pub truth: Image,
    /// `d_l` and `d_r`, pixels (NaN unknown).
    pub disparity: [Plane; 2],
}

impl StillScene {
    /// A Middlebury scene's pair, its ground-truth view called `truth` (e.g. `view3`, alpha
    /// 0.5) and its ground-truth disparities (0 = unknown becomes NaN). Errors naming a file
    /// that cannot be read, or the view when the scene has none of that name.
    pub fn read_middlebury(scene: &Scene, truth: &str) -> Result<Self> {
        let (_, truth_path) = scene.find_view(truth).ok_or_else(|| {
            CoreError::InvalidImage(format!("scene {} has no view called {truth:?}", scene.name))
        })?;
        let disparity =
            |path: &Path| -> Result<Plane> { Ok(read_middlebury_disparity(path, scene.divisor)?) };
        Ok(Self {
            left: read_image(&scene.left)?,
            right: read_image(&scene.right)?,
            truth: read_image(truth_path)?,
            disparity: [disparity(&scene.disparity_left)?, disparity(&scene.disparity_right)?],
        })
    }
}

/// One frame of a [`PanShot`]: the crops.
#[derive(Debug, Clone)]
pub struct PanFrame {
    /// The left view's crop.
    pub left: Image,
    /// The right view's crop.
    pub right: Image,
    /// The exact new view's crop.
    pub truth: Image,
    /// The crops of `d_l` and `d_r`.
    pub disparity: [Plane; 2],
}

/// The pan shot (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct PanShot {
    still: StillScene,
    crop: (usize, usize),
    step: (usize, usize),
    frames: usize,
}

impl PanShot {
    /// Frames `0..frames` of `width × height` crops of `still` moving by `step` pixels a
    /// frame. Errors when the scene's images differ in size or the last crop leaves the scene.
    pub fn new(
        still: StillScene,
        width: usize,
        height: usize,
        step: (usize, usize),
        frames: usize,
    ) -> Result<Self> {
        let (scene_width, scene_height) = still.left.size();
        still.right.expect_size("right view", scene_width, scene_height)?;
        still.truth.expect_size("ground-truth view", scene_width, scene_height)?;
        still.disparity[0].expect_size("left disparity", scene_width, scene_height)?;
        still.disparity[1].expect_size("right disparity", scene_width, scene_height)?;
        let last = frames.saturating_sub(1);
        let fits = |crop: usize, step: usize, scene: usize| crop > 0 && crop + step * last <= scene;
        if !(fits(width, step.0, scene_width) && fits(height, step.1, scene_height)) {
            return Err(CoreError::InvalidImage(format!(
                "{frames} crops of {width}x{height} moving by {}x{} px leave the {scene_width}x{scene_height} scene",
                step.0, step.1
            ))
            .into());
        }
        Ok(Self { still, crop: (width, height), step, frames })
    }

    /// How many frames the shot has.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// `(width, height)` of a frame.
    pub fn size(&self) -> (usize, usize) {
        self.crop
    }

    /// Frame `t`'s crops; errors on a frame beyond the shot.
    pub fn frame(&self, t: usize) -> Result<PanFrame> {
        if t >= self.frames {
            return Err(CoreError::InvalidImage(format!(
                "frame {t} is beyond the shot's {} frames",
                self.frames
            ))
            .into());
        }
        let (x0, y0) = (t * self.step.0, t * self.step.1);
        let (width, height) = self.crop;
        let plane = |plane: &Plane| Plane::from_fn(width, height, |x, y| plane.get(x0 + x, y0 + y));
        let image = |image: &Image| Image::from_planes(image.planes().iter().map(plane).collect());
        Ok(PanFrame {
            left: image(&self.still.left)?,
            right: image(&self.still.right)?,
            truth: image(&self.still.truth)?,
            disparity: [plane(&self.still.disparity[0]), plane(&self.still.disparity[1])],
        })
    }

    /// The backward motion of every frame but the first, of every view: `−step`, visible where
    /// the previous crop saw the point.
    pub fn motion(&self) -> Motion {
        let (width, height) = self.crop;
        let (sx, sy) = self.step;
        let visible =
            Plane::from_fn(width, height, |x, y| f32::from(u8::from(x + sx < width && y + sy < height)));
        Motion {
            x: Plane::filled(width, height, -(sx as f32)),
            y: Plane::filled(width, height, -(sy as f32)),
            visible,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(width: usize, height: usize) -> StillScene {
        let image = Image::from_fn(width, height, 3, |c, x, y| (c + 3 * x + 1000 * y) as f32);
        let map = Plane::from_fn(width, height, |x, _| x as f32);
        StillScene { left: image.clone(), right: image.clone(), truth: image, disparity: [map.clone(), map] }
    }

    #[test]
    fn the_motion_takes_every_visible_pixel_to_its_place_in_the_previous_frame() {
        let shot = PanShot::new(still(70, 50), 45, 30, (2, 1), 10).unwrap();
        let motion = shot.motion();
        let (before, now) = (shot.frame(8).unwrap(), shot.frame(9).unwrap());
        let warped = motion.warp_previous(before.truth.plane(2)).unwrap();
        let mut compared = 0;
        for y in 0..30 {
            for x in 0..45 {
                let expected = x + 2 < 45 && y + 1 < 30;
                assert_eq!(warped.get(x, y).is_finite(), expected, "({x}, {y})");
                if expected {
                    assert_eq!(warped.get(x, y), now.truth.plane(2).get(x, y));
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 43 * 29);
        assert_eq!(now.disparity[0].get(0, 0), 18.0, "the map is cropped too");
    }

    #[test]
    fn a_shot_that_leaves_the_scene_or_mismatched_views_are_refused() {
        // 10 frames of 45 px moving 2 px reach x = 45 + 18 = 63 > 60.
        let error = PanShot::new(still(60, 40), 45, 30, (2, 0), 10).unwrap_err().to_string();
        assert!(error.contains("leave the 60x40 scene"), "{error}");
        let mut mismatched = still(60, 40);
        mismatched.truth = Image::zeros(60, 39, 3);
        let error = PanShot::new(mismatched, 45, 30, (1, 0), 10).unwrap_err().to_string();
        assert!(error.contains("ground-truth view"), "{error}");
        let shot = PanShot::new(still(60, 40), 45, 30, (1, 1), 10).unwrap();
        assert!(shot.frame(10).unwrap_err().to_string().contains("beyond"));
    }
}
