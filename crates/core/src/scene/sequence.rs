//! The synthetic scene in motion: a shot with exact ground truth at every frame.
//!
//! [`SceneSequence::frame`] is the [`SyntheticScene`] at frame `t` (frame 0 is the still
//! scene): the camera pans (the whole image slides right and a little down) and dollies in
//! (the image and every disparity grow about the image centre, by 0.4% a frame), and each
//! shape moves on its own, at its own depth (the stripes and the low-texture patch too), so
//! occlusions open and close. Every frame has the exact views and disparities of the still
//! scene's API, and [`SceneSequence::motion`] the exact backward motion of any view with its
//! visibility (see [`Motion`]): the point each pixel shows, projected into the previous frame.
//!
//! The dolly is modelled as a scale of the image and of the disparities: the small-angle
//! picture of a camera moving towards a scene far from it compared with the move.
//!
//! ```
//! use interaxial_core::scene::sequence::SceneSequence;
//! let shot = SceneSequence::new(96, 54).unwrap();
//! let (previous, current) = (shot.frame(3).unwrap(), shot.frame(4).unwrap());
//! assert_ne!(previous.left(), current.left());
//! let motion = shot.motion(4, 0.5).unwrap();
//! assert_eq!(motion.size(), (96, 54));
//! assert!(motion.visible_fraction() > 0.9);
//! ```

use rayon::prelude::*;

use super::{Placement, SyntheticScene};
use crate::error::Result;
use crate::image::Plane;
use crate::motion::Motion;
use crate::param::ParamRange;

/// The moving synthetic scene (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSequence {
    still: SyntheticScene,
}

/// Pan per frame, in reference pixels (960-wide frame): right, and a little down.
const PAN_PER_FRAME: (f64, f64) = (1.3, 0.35);
/// Image and disparity growth per frame (the dolly).
const DOLLY_PER_FRAME: f64 = 0.004;
/// Each shape's own motion per frame, in reference pixels, in the order of the still scene's
/// shapes (stripes, low texture, rectangle, ellipse, front disc): `(x, y)` speed and the
/// amplitude of a vertical sway of period [`SWAY_PERIOD`] frames.
const SHAPE_MOTION: [(f64, f64, f64); 5] =
    [(1.1, 0.0, 0.0), (-0.7, -0.45, 0.0), (0.6, 0.0, 6.0), (-1.6, 0.25, 0.0), (-2.3, 0.0, 4.0)];
/// Frames of one sway.
const SWAY_PERIOD: f64 = 24.0;

impl SceneSequence {
    /// Valid frames: far enough from frame 0 that every shape may leave the image, no more.
    pub const FRAME: ParamRange = ParamRange::new("frame", -100_000.0, 100_000.0);

    /// The moving scene at `width × height`, the default seed.
    pub fn new(width: usize, height: usize) -> Result<Self> {
        Ok(Self { still: SyntheticScene::new(width, height)? })
    }

    /// The moving scene from a still one (its size and textures).
    pub fn from_still(still: SyntheticScene) -> Self {
        Self { still }
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        self.still.size()
    }

    /// The scene at frame `t`: every surface placed by the camera and its own motion.
    pub fn frame(&self, t: i64) -> Result<SyntheticScene> {
        Self::FRAME.check(t as f64)?;
        let t = t as f64;
        let (width, height) = self.size();
        let per_reference = width as f64 / super::REFERENCE_WIDTH;
        let scale = 1.0 + DOLLY_PER_FRAME * t;
        let (centre_x, centre_y) = (0.5 * width as f64, 0.5 * height as f64);
        // Surface coordinates moved by `(dx, dy)`, then the camera: the dolly about the
        // centre, then the pan.
        let place = |dx: f64, dy: f64| Placement {
            scale,
            x: scale * dx + centre_x * (1.0 - scale) + PAN_PER_FRAME.0 * per_reference * t,
            y: scale * dy + centre_y * (1.0 - scale) + PAN_PER_FRAME.1 * per_reference * t,
        };
        let mut scene = self.still.clone();
        scene.background.placement = place(0.0, 0.0);
        for (shape, &(speed_x, speed_y, sway)) in scene.shapes.iter_mut().zip(&SHAPE_MOTION) {
            let sway = sway * (std::f64::consts::TAU * t / SWAY_PERIOD).sin();
            shape.placement = place(speed_x * per_reference * t, (speed_y * t + sway) * per_reference);
        }
        Ok(scene)
    }

    /// The largest disparity over frames `frames` (a safe `max_disparity` is its ceiling).
    pub fn disparity_max(&self, frames: std::ops::RangeInclusive<i64>) -> Result<f32> {
        let largest = |t: i64| -> Result<f32> { Ok(self.frame(t)?.disparity_max_placed()) };
        let (first, last) = (largest(*frames.start())?, largest(*frames.end())?);
        Ok(first.max(last))
    }

    /// The exact backward motion of the view at `alpha` from frame `t − 1` to frame `t`, at
    /// pixel centres, with its visibility: 1.0 where the point a pixel shows at `t` was, at
    /// `t − 1`, inside the frame and not hidden.
    pub fn motion(&self, t: i64, alpha: f32) -> Result<Motion> {
        SyntheticScene::ALPHA.check_f32(alpha)?;
        let (current, previous) = (self.frame(t)?, self.frame(t - 1)?);
        let alpha = f64::from(alpha);
        let (width, height) = self.size();
        let mut samples = vec![[0.0f32; 3]; width * height];
        samples.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let hit = current.cast(alpha, x as f64, y as f64);
                let (px, py, _) = previous.project(hit.surface, hit.u, hit.v, alpha);
                let inside = px >= -0.5 && px < width as f64 - 0.5 && py >= -0.5 && py < height as f64 - 0.5;
                let seen = inside && previous.cast(alpha, px, py).surface == hit.surface;
                *out = [(x as f64 - px) as f32, (y as f64 - py) as f32, if seen { 1.0 } else { 0.0 }];
            }
        });
        let plane = |k: usize| Plane::from_fn(width, height, |x, y| samples[y * width + x][k]);
        Motion::new(plane(0), plane(1), plane(2))
    }
}

impl SyntheticScene {
    /// The largest disparity of the scene as placed (a sequence frame's, dolly included).
    fn disparity_max_placed(&self) -> f32 {
        let scale = self.background.placement.scale as f32;
        self.disparity_max() * scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_zero_is_the_still_scene() {
        let shot = SceneSequence::new(96, 54).unwrap();
        let still = SyntheticScene::new(96, 54).unwrap();
        let frame = shot.frame(0).unwrap();
        assert_eq!(frame.left(), still.left());
        assert_eq!(frame.disparity_right(), still.disparity_right());
        assert!(shot.frame(1_000_000).is_err());
    }

    #[test]
    fn the_dolly_grows_the_disparities() {
        let shot = SceneSequence::new(320, 180).unwrap();
        let max = shot.disparity_max(0..=25).unwrap();
        assert!((max - 0.07 * 320.0 * 1.1).abs() < 1e-3, "{max}");
        let (d0, d25) = (shot.frame(0).unwrap().disparity_left(), shot.frame(25).unwrap().disparity_left());
        let mean = |p: &Plane| p.data().iter().map(|&d| f64::from(d)).sum::<f64>() / p.data().len() as f64;
        assert!(mean(&d25) > mean(&d0) * 1.05, "{} {}", mean(&d0), mean(&d25));
    }

    /// Each view of frame `t`, and its disparity map, is frame `t − 1` moved by the exact
    /// motion, wherever that motion is visible (away from the depth edges, where a bilinear
    /// sample mixes two surfaces).
    #[test]
    fn frames_follow_their_motion() {
        let shot = SceneSequence::new(320, 180).unwrap();
        for alpha in [0.0, 0.5, 1.0] {
            let motion = shot.motion(6, alpha).unwrap();
            let (previous, current) = (shot.frame(5).unwrap(), shot.frame(6).unwrap());
            let visible = motion.visible_fraction();
            assert!(visible > 0.85 && visible < 0.999, "{visible}");
            let (d_previous, d_current) =
                (previous.disparity(alpha).unwrap(), current.disparity(alpha).unwrap());
            let warped = motion.warp_previous(&d_previous).unwrap();
            let (mut close, mut compared) = (0, 0);
            for (&w, &d) in warped.data().iter().zip(d_current.data()) {
                if w.is_finite() {
                    compared += 1;
                    // The dolly grows each disparity by 0.4%: at most 0.1 px here.
                    close += usize::from((w - d).abs() < 0.15);
                }
            }
            assert!(close as f64 > 0.97 * compared as f64, "alpha {alpha}: {close} of {compared}");
            let view = |scene: &SyntheticScene| scene.view(alpha).unwrap();
            let warped = motion.warp_previous(view(&previous).plane(1)).unwrap();
            let current_view = view(&current);
            let errors: Vec<f32> = warped
                .data()
                .iter()
                .zip(current_view.plane(1).data())
                .filter(|(w, _)| w.is_finite())
                .map(|(w, c)| (w - c).abs())
                .collect();
            let mean = errors.iter().sum::<f32>() / errors.len() as f32;
            assert!(mean < 0.02, "alpha {alpha}: mean error {mean}");
        }
    }

    #[test]
    fn every_pixel_moves_from_frame_to_frame() {
        let shot = SceneSequence::new(96, 54).unwrap();
        let motion = shot.motion(0, 0.0).unwrap();
        // Frame −1 to 0 is a move like any other: the pan and the dolly move every pixel.
        let moves = motion.x.data().iter().zip(motion.y.data()).all(|(x, y)| x.hypot(*y) > 0.01);
        assert!(moves);
    }
}
