//! Sub-pixel disparities from the images: whole-pixel maps moved by a fraction of a pixel to
//! where the two views agree best.
//!
//! The matchers give whole pixels; the true disparities are fractional, and at alpha 0.5 a
//! whole-pixel disparity misplaces texture by up to a quarter of a pixel, which fine texture
//! shows. [`subpixel_pair`] solves, per pixel, for the one continuous disparity `D` of its
//! window that best aligns the views: a Lucas–Kanade step along the scanline.
//!
//! - At each pixel `q` of the window, with its disparity `d_q` and its match `m = x + s·d_q`
//!   in the other view (`s` = −1 for the left map, +1 for the right), the residual of a
//!   disparity `D` is, to first order, `e_q − s·g_q·(D − d_q)`: `e_q` the colour difference
//!   `I_own(x) − I_other(m)`, `g_q` the horizontal colour gradient (the mean of both views',
//!   at the pixel and at its match; the other view sampled linearly at `m`).
//! - Least squares over the window and the colour channels:
//!   `D = (Σ g²·d + s·g·e + λ·d_p) / (Σ g² + λ)`, where [`REGULARISATION`] `λ` keeps flat
//!   windows, which say nothing, where they are. The sums are box sums.
//! - `D` stays within [`MAX_SHIFT`] of the pixel's disparity.
//!
//! Pixels that are no evidence contribute nothing and keep their disparity: those the other
//! map does not confirm within [`CROSS_CHECK_PX`] (occlusions, fills), and those whose match
//! falls outside the other view. Depth edges are not treated apart: the clamp bounds what a
//! window across two surfaces can do, and skipping windows whose disparities span more than
//! 1, 2, 4 or 8 px measured worse (README, quality section).

use rayon::prelude::*;

use crate::error::Result;
use crate::image::{Image, Plane};
use crate::matcher::DisparityPair;
use crate::refine::cross_check_within;

/// Window half-width along the scanline, pixels (a 5-pixel-wide window).
pub const RADIUS_X: usize = 2;
/// Window half-height, pixels (a 5-row window).
pub const RADIUS_Y: usize = 2;
/// Largest move away from the given disparity, pixels.
pub const MAX_SHIFT: f32 = 0.5;
/// Tolerance of the left-right check that says which disparities are evidence, pixels.
pub const CROSS_CHECK_PX: f32 = 1.0;
/// Weight of the given disparity against the window's squared gradients (colour samples in
/// [0, 1], gradients per pixel).
pub const REGULARISATION: f32 = 1e-3;

/// `pair` (disparities of `left` and `right`, whole pixels or not) with sub-pixel disparities
/// where the views are evidence for them (see the [module docs](self)).
///
/// Errors when the images differ in shape or the maps in size from them.
pub fn subpixel_pair(left: &Image, right: &Image, pair: DisparityPair) -> Result<DisparityPair> {
    left.expect_same_shape("right image", right)?;
    let (width, height) = left.size();
    pair.left.expect_size("left disparity map", width, height)?;
    pair.right.expect_size("right disparity map", width, height)?;
    if width < 2 || height == 0 {
        return Ok(pair);
    }
    let (gradient_left, gradient_right) = rayon::join(|| gradients(left), || gradients(right));
    let left_side =
        Side { own: left, other: right, own_gradient: &gradient_left, other_gradient: &gradient_right };
    let right_side =
        Side { own: right, other: left, own_gradient: &gradient_right, other_gradient: &gradient_left };
    let (refined_left, refined_right) = rayon::join(
        || left_side.refine(&pair.left, &pair.right, -1.0),
        || right_side.refine(&pair.right, &pair.left, 1.0),
    );
    Ok(DisparityPair { left: refined_left, right: refined_right })
}

/// One view, the other, and their horizontal gradients.
struct Side<'a> {
    own: &'a Image,
    other: &'a Image,
    own_gradient: &'a [Plane],
    other_gradient: &'a [Plane],
}

impl Side<'_> {
    /// `disparity` (matches at `x + sign·d`) moved to its window's best continuous disparity,
    /// with `other_map`, the other view's, saying which disparities are evidence.
    fn refine(&self, disparity: &Plane, other_map: &Plane, sign: f32) -> Plane {
        let confirmed = cross_check_within(disparity, other_map, sign, CROSS_CHECK_PX);
        let (weight, target) = self.normal_equations(&confirmed, sign);
        let (weight, target) = (box_sum(&weight), box_sum(&target));
        Plane::par_from_fn(disparity.width(), disparity.height(), |x, y| {
            let d = disparity.get(x, y);
            if !confirmed.get(x, y).is_finite() {
                return d;
            }
            let solved = (target.get(x, y) + REGULARISATION * d) / (weight.get(x, y) + REGULARISATION);
            solved.clamp(d - MAX_SHIFT, d + MAX_SHIFT)
        })
    }

    /// Per pixel, `Σ g²` and `Σ g²·d + s·g·e` over the colour channels (both 0 where the pixel
    /// is no evidence: unknown disparity, match outside the other view).
    fn normal_equations(&self, disparity: &Plane, sign: f32) -> (Plane, Plane) {
        let (width, height) = disparity.size();
        let mut weight = Plane::zeros(width, height);
        let mut target = Plane::zeros(width, height);
        let channels = self.own.channels().min(3);
        let rows = weight.data_mut().par_chunks_mut(width).zip(target.data_mut().par_chunks_mut(width));
        rows.enumerate().for_each(|(y, (weight_row, target_row))| {
            for (x, (w, t)) in weight_row.iter_mut().zip(target_row.iter_mut()).enumerate() {
                let d = disparity.get(x, y);
                let m = x as f32 + sign * d;
                // NaN fails the test too.
                if !(m >= 0.0 && m <= (width - 1) as f32) {
                    continue;
                }
                for c in 0..channels {
                    let e = self.own.plane(c).get(x, y) - linear(self.other.plane(c).row(y), m);
                    let g = 0.5 * (self.own_gradient[c].get(x, y) + linear(self.other_gradient[c].row(y), m));
                    *w += g * g;
                    *t += g * g * d + sign * g * e;
                }
            }
        });
        (weight, target)
    }
}

/// `row` sampled linearly at `position` (within `0 ..= len − 1`).
fn linear(row: &[f32], position: f32) -> f32 {
    let left = (position as usize).min(row.len() - 1);
    let right = (left + 1).min(row.len() - 1);
    let t = position - left as f32;
    row[left] + t * (row[right] - row[left])
}

/// The horizontal gradient of each of the first three channels: central differences,
/// one-sided at the first and last columns (the image is at least 2 wide).
fn gradients(image: &Image) -> Vec<Plane> {
    let (width, height) = image.size();
    (0..image.channels().min(3))
        .map(|c| {
            let plane = image.plane(c);
            Plane::par_from_fn(width, height, |x, y| {
                let row = plane.row(y);
                let (before, after) = (x.saturating_sub(1), (x + 1).min(width - 1));
                (row[after] - row[before]) / (after - before) as f32
            })
        })
        .collect()
}

/// The sum of `plane` over the `(2·RADIUS_X+1) × (2·RADIUS_Y+1)` window of each pixel,
/// clipped at the borders.
fn box_sum(plane: &Plane) -> Plane {
    let (width, height) = plane.size();
    let columns = Plane::par_from_fn(width, height, |x, y| {
        let (first, last) = (y.saturating_sub(RADIUS_Y), (y + RADIUS_Y).min(height - 1));
        (first..=last).map(|row| plane.get(x, row)).sum()
    });
    Plane::par_from_fn(width, height, |x, y| {
        let (first, last) = (x.saturating_sub(RADIUS_X), (x + RADIUS_X).min(width - 1));
        columns.row(y)[first..=last].iter().sum()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A textured pair whose true disparity is `truth` everywhere: the right view is the left
    /// shifted by `truth` (a smooth texture, so linear sampling is nearly exact).
    fn shifted_pair(width: usize, height: usize, truth: f32) -> (Image, Image) {
        let texture = |x: f32, y: usize| 0.5 + 0.2 * (0.7 * x).sin() + 0.1 * (0.3 * x + 0.9 * y as f32).cos();
        let left = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32 + c as f32, y));
        let right = Image::from_fn(width, height, 3, |c, x, y| texture(x as f32 + truth + c as f32, y));
        (left, right)
    }

    #[test]
    fn whole_pixel_disparities_move_to_the_true_fraction() {
        let (left, right) = shifted_pair(64, 16, 5.3);
        let pair = DisparityPair { left: Plane::filled(64, 16, 5.0), right: Plane::filled(64, 16, 5.0) };
        let refined = subpixel_pair(&left, &right, pair).unwrap();
        // Away from the columns whose match leaves the other view.
        for x in 12..52 {
            assert!((refined.left.get(x, 8) - 5.3).abs() < 0.05, "left x {x}: {}", refined.left.get(x, 8));
            assert!((refined.right.get(x, 8) - 5.3).abs() < 0.05, "right x {x}: {}", refined.right.get(x, 8));
        }
    }

    #[test]
    fn the_move_is_clamped_and_unconfirmed_pixels_are_left_alone() {
        let (left, right) = shifted_pair(64, 16, 6.4);
        // 5 is 1.4 px off: the move stops at MAX_SHIFT.
        let mut left_map = Plane::filled(64, 16, 5.0);
        // A spike and a far surface (15 from x = 48) that the right map does not confirm.
        left_map.set(20, 8, 9.0);
        for y in 0..16 {
            for x in 48..64 {
                left_map.set(x, y, 15.0);
            }
        }
        let pair = DisparityPair { left: left_map, right: Plane::filled(64, 16, 5.0) };
        let refined = subpixel_pair(&left, &right, pair).unwrap();
        assert_eq!(refined.left.get(30, 8), 5.0 + MAX_SHIFT);
        assert_eq!(refined.left.get(20, 8), 9.0);
        assert_eq!(refined.left.get(50, 8), 15.0);
        // Right pixels whose match leaves the left view (x + 5 > 63) keep theirs.
        assert_eq!(refined.right.get(60, 8), 5.0);
    }

    #[test]
    fn flat_views_keep_their_disparities_and_sizes_are_checked() {
        let flat = Image::from_fn(32, 8, 3, |_, _, _| 0.5);
        let pair = DisparityPair { left: Plane::filled(32, 8, 3.0), right: Plane::filled(32, 8, 3.0) };
        let refined = subpixel_pair(&flat, &flat, pair.clone()).unwrap();
        assert_eq!(refined, pair);
        let short = DisparityPair { left: Plane::zeros(32, 8), right: Plane::zeros(32, 7) };
        let err = subpixel_pair(&flat, &flat, short).unwrap_err().to_string();
        assert!(err.contains("right disparity map"), "{err}");
    }

    /// The default refinement is the weighted median then this step, and on the synthetic
    /// scene (fractional disparities) it brings the matched map closer to the exact one.
    #[test]
    fn the_default_refinement_ends_nearer_the_exact_disparities_of_the_scene() {
        use crate::disparities::{DisparitySettings, compute_disparities};
        use crate::refine::Refinement;
        let scene = crate::scene::SyntheticScene::new(320, 180).unwrap();
        let (left, right) = (scene.left(), scene.right());
        let whole_settings =
            DisparitySettings { refinement: Refinement::WeightedMedian, ..DisparitySettings::DEFAULT };
        let (whole, _) = compute_disparities(&left, &right, &whole_settings).unwrap();
        let (default, _) = compute_disparities(&left, &right, &DisparitySettings::DEFAULT).unwrap();
        let (seen_left, seen_right) = crate::colour::perceptual_pair(&left, &right);
        assert_eq!(default, subpixel_pair(&seen_left, &seen_right, whole.clone()).unwrap());
        let (exact, occluded) = (scene.disparity_left(), scene.occlusion_left());
        let error = |map: &Plane| {
            let seen = (0..exact.data().len()).filter(|&i| occluded.data()[i] == 0.0);
            let errors: Vec<f64> = seen.map(|i| f64::from((map.data()[i] - exact.data()[i]).abs())).collect();
            errors.iter().filter(|&&e| e < 1.0).sum::<f64>() / errors.len() as f64
        };
        let (before, after) = (error(&whole.left), error(&default.left));
        assert!(
            after < 0.8 * before,
            "mean error below 1 px: whole pixels {before:.4}, sub-pixel {after:.4}"
        );
    }

    #[test]
    fn box_sums_clip_at_the_borders() {
        let ones = Plane::filled(7, 6, 1.0);
        let sums = box_sum(&ones);
        assert_eq!(sums.get(3, 3), 25.0);
        assert_eq!(sums.get(0, 0), 9.0);
        assert_eq!(sums.get(6, 5), 9.0);
        assert_eq!(sums.get(1, 0), 12.0);
    }
}
