//! Post-processing of matched disparities: a colour-guided weighted median that moves
//! disparity edges onto image edges, then a second left-right check.
//!
//! Window-based matchers "fatten" the foreground: near a depth edge the window straddles both
//! surfaces and the textured foreground wins, so foreground disparities spill about half a
//! window (4 px for the paper's 9×9) into the background. [`refine_pair`] undoes that in two
//! steps:
//!
//! 1. **Joint weighted median.** Where a pixel's window holds a depth edge (its disparities
//!    span more than [`EDGE_JUMP_PX`]), the disparity becomes the median of the window's
//!    disparities weighted by colour similarity to the pixel (`exp(−|ΔI|₁ / σ)`,
//!    [`COLOUR_SIGMA`]): a background pixel resembles the background and takes its disparity
//!    back. Elsewhere nothing changes.
//! 2. **Cross-check again.** A disparity the other (refined) map does not confirm within
//!    [`CROSS_CHECK_PX`] becomes unknown and is filled with the farther of its scanline
//!    neighbours ([`fill_unknown_disparity`]), as the matcher fills its own rejections.
//!
//! Measured with `interaxial eval --disparity match` on the shared Middlebury scenes, this
//! raises enhanced mode by about 0.9 dB (README, quality section). On ground-truth disparities,
//! which already follow image edges, it would lower PSNR by about 1.2 dB: it belongs to the
//! matcher (the `match` node's `refine` parameter), not to the synthesis.

use rayon::prelude::*;

use crate::backward_map::fill_unknown_disparity;
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::matcher::DisparityPair;

/// Which post-processing the matcher's disparities get.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refinement {
    /// None: the paper's matcher output as it is.
    None,
    /// Colour-guided weighted median at depth edges, then a second cross-check.
    WeightedMedian,
}

impl Refinement {
    /// The default: `WeightedMedian`.
    pub const DEFAULT: Self = Self::WeightedMedian;
    /// Every refinement, in declaration order.
    pub const ALL: [Self; 2] = [Self::None, Self::WeightedMedian];

    /// The name pipeline files and the CLI use (`none`, `weighted_median`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::WeightedMedian => "weighted_median",
        }
    }

    /// The refinement called `name`; errors (naming parameter `refine`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|r| r.name() == name).ok_or_else(|| CoreError::InvalidParameter {
            name: "refine",
            value: name.to_owned(),
            reason: format!("must be one of: {}", Self::ALL.map(Self::name).join(", ")),
        })
    }
}

impl Default for Refinement {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Radius of the weighted-median window, pixels (a 17×17 window, sampled every
/// [`WINDOW_STRIDE`] pixels: 81 samples). Radius 4 measured 0.2 dB worse, 11 0.1 dB worse.
pub const WINDOW_RADIUS: usize = 8;
/// Step between the window's samples, pixels.
pub const WINDOW_STRIDE: usize = 2;
/// Colour scale of the weights: a sample whose colour differs from the pixel's by this much
/// (sum of absolute differences over three channels, samples in [0, 1]) weighs `1/e`.
pub const COLOUR_SIGMA: f32 = 0.1;
/// Windows whose disparities span at most this much (pixels) are left alone: matching noise,
/// not a depth edge.
pub const EDGE_JUMP_PX: f32 = 8.0;
/// Tolerance of the second left-right check, pixels.
pub const CROSS_CHECK_PX: f32 = 1.0;

/// Steps of the colour-weight table per unit of colour difference.
const WEIGHT_STEPS: f32 = 256.0;

/// `pair` (disparities of `left` and `right`) after `refinement`.
///
/// Errors when the images differ in shape or the maps in size from them.
pub fn refine_pair(
    left: &Image,
    right: &Image,
    pair: DisparityPair,
    refinement: Refinement,
) -> Result<DisparityPair> {
    left.expect_same_shape("right image", right)?;
    let (width, height) = left.size();
    pair.left.expect_size("left disparity map", width, height)?;
    pair.right.expect_size("right disparity map", width, height)?;
    if refinement == Refinement::None || width == 0 || height == 0 {
        return Ok(pair);
    }
    let refined_left = weighted_median_at_edges(left, &pair.left);
    let refined_right = weighted_median_at_edges(right, &pair.right);
    let checked_left = cross_check(&refined_left, &refined_right, -1.0);
    let checked_right = cross_check(&refined_right, &refined_left, 1.0);
    Ok(DisparityPair {
        left: fill_unknown_disparity(&checked_left),
        right: fill_unknown_disparity(&checked_right),
    })
}

/// `disparity` with the joint weighted median of `image`'s colours wherever its window holds
/// a depth edge.
fn weighted_median_at_edges(image: &Image, disparity: &Plane) -> Plane {
    let (width, height) = disparity.size();
    let colours = interleaved_colours(image);
    let span = window_span(disparity, WINDOW_RADIUS);
    let table_len = (3.0 * WEIGHT_STEPS) as usize + 1;
    let weights: Vec<f32> =
        (0..table_len).map(|i| (-(i as f32 / WEIGHT_STEPS) / COLOUR_SIGMA).exp()).collect();
    let mut out = disparity.clone();
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let mut samples: Vec<(f32, f32)> = Vec::with_capacity((2 * WINDOW_RADIUS / WINDOW_STRIDE + 1).pow(2));
        for (x, value) in row.iter_mut().enumerate() {
            if span.get(x, y) <= EDGE_JUMP_PX {
                continue;
            }
            samples.clear();
            let centre = colours[y * width + x];
            for yy in window(y, height) {
                let disparity_row = disparity.row(yy);
                let colour_row = &colours[yy * width..(yy + 1) * width];
                for xx in window(x, width) {
                    let d = disparity_row[xx];
                    if !d.is_finite() {
                        continue;
                    }
                    let c = colour_row[xx];
                    let difference =
                        (c[0] - centre[0]).abs() + (c[1] - centre[1]).abs() + (c[2] - centre[2]).abs();
                    // NaN colours fall to index 0 (weight 1): never a panic.
                    let index = ((difference * WEIGHT_STEPS) as usize).min(table_len - 1);
                    samples.push((d, weights[index]));
                }
            }
            if !samples.is_empty() {
                *value = weighted_median(&mut samples);
            }
        }
    });
    out
}

/// The sample positions of a window around `centre` along an axis of `len`: every
/// [`WINDOW_STRIDE`]-th pixel within [`WINDOW_RADIUS`], the centre included.
fn window(centre: usize, len: usize) -> impl Iterator<Item = usize> + Clone {
    let reach = WINDOW_RADIUS / WINDOW_STRIDE * WINDOW_STRIDE;
    let first = centre - (centre.min(reach) / WINDOW_STRIDE * WINDOW_STRIDE);
    (first..=(centre + reach).min(len - 1)).step_by(WINDOW_STRIDE)
}

/// The first three channels of `image` per pixel (a grey or two-channel image repeats its
/// last channel), so a window's colours are read together.
fn interleaved_colours(image: &Image) -> Vec<[f32; 3]> {
    let channels = image.channels();
    let plane = |c: usize| image.plane(c.min(channels - 1)).data();
    let (r, g, b) = (plane(0), plane(1), plane(2));
    r.iter().zip(g).zip(b).map(|((&r, &g), &b)| [r, g, b]).collect()
}

/// The range (max − min) of the finite disparities in the `(2r+1)²` window of each pixel, by
/// separable sliding extrema (0 where the window holds none).
fn window_span(disparity: &Plane, r: usize) -> Plane {
    let (width, height) = disparity.size();
    let mut low = Plane::zeros(width, height);
    let mut high = Plane::zeros(width, height);
    low.data_mut().par_chunks_mut(width).zip(high.data_mut().par_chunks_mut(width)).enumerate().for_each(
        |(y, (low_row, high_row))| {
            let row = disparity.row(y);
            for x in 0..width {
                let window = &row[x.saturating_sub(r)..=(x + r).min(width - 1)];
                let finite = window.iter().copied().filter(|d| d.is_finite());
                low_row[x] = finite.clone().fold(f32::INFINITY, f32::min);
                high_row[x] = finite.fold(f32::NEG_INFINITY, f32::max);
            }
        },
    );
    let mut span = Plane::zeros(width, height);
    span.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, out)| {
        let rows = y.saturating_sub(r)..=(y + r).min(height - 1);
        for (x, value) in out.iter_mut().enumerate() {
            let lo = rows.clone().map(|yy| low.get(x, yy)).fold(f32::INFINITY, f32::min);
            let hi = rows.clone().map(|yy| high.get(x, yy)).fold(f32::NEG_INFINITY, f32::max);
            let range = hi - lo;
            *value = if range.is_finite() { range } else { 0.0 };
        }
    });
    span
}

/// The weighted median of `(value, weight)` samples (not empty): the smallest value whose
/// cumulative weight reaches half the total.
fn weighted_median(samples: &mut [(f32, f32)]) -> f32 {
    samples.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let total: f32 = samples.iter().map(|s| s.1).sum();
    let mut cumulative = 0.0;
    for &(value, weight) in samples.iter() {
        cumulative += weight;
        if cumulative >= 0.5 * total {
            return value;
        }
    }
    samples[samples.len() - 1].0
}

/// `own` with NaN wherever `other`, at the pixel `own` points to (`x + sign·d`), disagrees by
/// more than [`CROSS_CHECK_PX`]. Pixels pointing outside the image keep their disparity.
fn cross_check(own: &Plane, other: &Plane, sign: f32) -> Plane {
    let width = own.width();
    let mut out = own.clone();
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let other_row = other.row(y);
        for (x, d) in row.iter_mut().enumerate() {
            let target = (x as f32 + sign * *d).round();
            if !(target >= 0.0 && target < width as f32) {
                continue;
            }
            // A NaN on either side is no confirmation.
            let confirmed = (other_row[target as usize] - *d).abs() <= CROSS_CHECK_PX;
            if !confirmed {
                *d = f32::NAN;
            }
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-surface scene: foreground (bright, disparity 12) left of column 20, background
    /// (dark, disparity 2) right of it, in both views (a fronto-parallel step).
    fn step(width: usize, edge: usize) -> Image {
        Image::from_fn(width, 16, 3, |_, x, _| if x < edge { 0.9 } else { 0.1 })
    }

    #[test]
    fn a_fattened_foreground_shrinks_back_to_the_image_edge() {
        let (width, edge) = (48, 20);
        let image = step(width, edge);
        // The matcher's fattening: the foreground disparity spills 4 px into the background.
        let fat = Plane::from_fn(width, 16, |x, _| if x < edge + 4 { 12.0 } else { 2.0 });
        let refined = weighted_median_at_edges(&image, &fat);
        for x in 0..width {
            let expected = if x < edge { 12.0 } else { 2.0 };
            assert_eq!(refined.get(x, 8), expected, "x {x}");
        }
    }

    #[test]
    fn smooth_disparities_and_the_none_refinement_are_left_alone() {
        let image = step(32, 10);
        let ramp = Plane::from_fn(32, 16, |x, y| 3.0 + 0.1 * x as f32 + 0.05 * y as f32);
        assert_eq!(weighted_median_at_edges(&image, &ramp), ramp);
        let pair = DisparityPair { left: ramp.clone(), right: ramp.clone() };
        let same = refine_pair(&image, &image, pair.clone(), Refinement::None).unwrap();
        assert_eq!(same.left, pair.left);
    }

    #[test]
    fn unconfirmed_disparities_are_refilled_from_the_farther_side() {
        // Left map: 5 everywhere but a spike of 20 at x = 25 that the right map (5 everywhere,
        // consistent with the rest) does not confirm. A disparity pointing outside the image
        // (x = 2 → −3) has nothing to be checked against and stays.
        let left = Plane::from_fn(32, 1, |x, _| if x == 25 { 20.0 } else { 5.0 });
        let right = Plane::filled(32, 1, 5.0);
        let checked = cross_check(&left, &right, -1.0);
        assert!(checked.get(25, 0).is_nan());
        assert_eq!(checked.get(24, 0), 5.0);
        assert_eq!(checked.get(2, 0), 5.0);
        assert_eq!(fill_unknown_disparity(&checked).get(25, 0), 5.0);
        // The right map checks the other way (x + d).
        let right = Plane::from_fn(32, 1, |x, _| if x == 3 { 9.0 } else { 5.0 });
        let checked = cross_check(&right, &Plane::filled(32, 1, 5.0), 1.0);
        assert!(checked.get(3, 0).is_nan() && checked.get(4, 0) == 5.0);
    }

    #[test]
    fn names_round_trip_and_sizes_are_checked() {
        for refinement in Refinement::ALL {
            assert_eq!(Refinement::from_name(refinement.name()).unwrap(), refinement);
        }
        let err = Refinement::from_name("bilateral").unwrap_err().to_string();
        assert!(err.contains("`refine`") && err.contains("bilateral"), "{err}");
        let image = step(8, 4);
        let pair = DisparityPair { left: Plane::zeros(8, 16), right: Plane::zeros(8, 15) };
        let err = refine_pair(&image, &image, pair, Refinement::DEFAULT).unwrap_err().to_string();
        assert!(err.contains("right disparity map"), "{err}");
    }

    #[test]
    fn windows_include_the_centre_and_stay_inside() {
        let positions: Vec<usize> = window(3, 10).collect();
        assert_eq!(positions, [1, 3, 5, 7, 9]);
        let positions: Vec<usize> = window(0, 1).collect();
        assert_eq!(positions, [0]);
    }
}
