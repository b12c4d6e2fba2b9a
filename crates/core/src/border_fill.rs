//! The frame-border strips of matched disparities, filled by colour: the pixels of a view
//! whose match leaves the other view (left map `x − d < 0`, right map `x + d ≥ width`) are
//! seen by one camera only, so no matcher can measure them. The scanline fill
//! ([`fill_unknown_disparity`](crate::backward_map::fill_unknown_disparity)) gives a whole row
//! of such a strip the disparity of the first known pixel beside it; where a depth edge runs
//! into the strip, the other surface's pixels get the wrong depth.
//!
//! [`fill_border_strips`] gives each strip pixel instead the colour- and distance-weighted
//! median disparity of the *confirmed* pixels nearby (inside the image's seen part, and
//! consistent with the other map within [`CROSS_CHECK_PX`]), over a 2D window that reaches
//! across the strip and as far into the interior and into the rows above and below, sampled
//! on a grid of about [`SAMPLES_PER_SIDE`] samples each way. A strip pixel with no sample of
//! similar colour (colour difference below [`SIMILAR_COLOUR`]) keeps the scanline fill, and
//! so does one whose median is within [`OTHER_SURFACE_PX`] of it (the same surface).
//!
//! Measured with `interaxial eval --disparity match --matcher default` on the 22 shared scenes
//! at alpha 0.5: 34.63 → 34.72 dB, border strips 30.78 → 31.01 dB (README, quality section).
//!
//! The samples of a row's strip are gathered once; the strip pixels of a row are weighed
//! against them, rows in parallel.

use rayon::prelude::*;

use crate::error::Result;
use crate::image::{Image, Plane};
use crate::matcher::DisparityPair;
use crate::refine::{CROSS_CHECK_PX, WeightedMedian, cross_check_within, interleaved_colours};

/// Columns of interior the window reaches beyond a strip (and its rows above and below
/// beyond the strip's width), pixels.
pub const MARGIN_PX: usize = 2;
/// Samples of the window on each side of its centre, along each axis.
pub const SAMPLES_PER_SIDE: usize = 6;
/// Colour scale of the weights: a sample whose colour differs from the pixel's by this much
/// (sum of absolute differences over three channels, samples in [0, 1]) weighs `1/e`.
pub const COLOUR_SIGMA: f32 = 0.1;
/// Distance scale of the weights: a sample a window's radius over this from the pixel weighs
/// `1/e` (the nearest similar pixels decide).
pub const SPATIAL_SCALE: f32 = 10.0;
/// The colour fill replaces the scanline fill only where the two differ by more than this
/// (pixels): another surface. Closer values are the same surface, which the scanline fill
/// continues better (the median reaches into the interior, where a slanted surface's
/// disparity has moved on).
pub const OTHER_SURFACE_PX: f32 = 8.0;
/// A strip pixel whose nearest sample in colour differs by more than this keeps the
/// scanline fill.
pub const SIMILAR_COLOUR: f32 = 0.15;

/// `pair` (complete disparities of `left` and `right`) with the border strips of both maps
/// filled by colour (see the [module docs](self)).
///
/// Errors when the images differ in shape or the maps in size from them.
pub fn fill_border_strips(left: &Image, right: &Image, pair: DisparityPair) -> Result<DisparityPair> {
    left.expect_same_shape("right image", right)?;
    let (width, height) = left.size();
    pair.left.expect_size("left disparity map", width, height)?;
    pair.right.expect_size("right disparity map", width, height)?;
    if width == 0 || height == 0 {
        return Ok(pair);
    }
    let (filled_left, filled_right) = rayon::join(
        || fill_view(left, &pair.left, &pair.right, -1.0),
        || fill_view(right, &pair.right, &pair.left, 1.0),
    );
    Ok(DisparityPair { left: filled_left, right: filled_right })
}

/// Whether left-map (`sign = −1`) or right-map (`sign = +1`) pixel `x` with disparity `d`
/// matches outside a row of `width` (a non-finite `d` does).
fn leaves_the_other_view(x: usize, d: f32, sign: f32, width: usize) -> bool {
    let target = (x as f32 + sign * d).round();
    !(target >= 0.0 && target < width as f32)
}

/// One view's map `own` with its strips filled, `other` the other view's map.
fn fill_view(image: &Image, own: &Plane, other: &Plane, sign: f32) -> Plane {
    let (width, height) = own.size();
    let colours = interleaved_colours(image);
    let mut confirmed = cross_check_within(own, other, sign, CROSS_CHECK_PX);
    for (y, row) in confirmed.data_mut().chunks_exact_mut(width).enumerate() {
        for (x, d) in row.iter_mut().enumerate() {
            if leaves_the_other_view(x, own.get(x, y), sign, width) {
                *d = f32::NAN;
            }
        }
    }
    let window = Window { width, height, sign, colours: &colours, confirmed: &confirmed };
    let mut out = own.clone();
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| window.fill_row(y, row));
    out
}

/// What every row reads.
struct Window<'a> {
    width: usize,
    height: usize,
    sign: f32,
    colours: &'a [[f32; 3]],
    /// The map with NaN wherever a pixel is not confirmed (strips included).
    confirmed: &'a Plane,
}

/// One confirmed sample of a window.
struct Sample {
    x: f32,
    y: f32,
    disparity: f32,
    colour: [f32; 3],
}

impl Window<'_> {
    /// Fills the strip pixels of row `y` (`row` holds the map's row, filled in place).
    fn fill_row(&self, y: usize, row: &mut [f32]) {
        let width = self.width;
        let strip: Vec<usize> =
            (0..width).filter(|&x| leaves_the_other_view(x, row[x], self.sign, width)).collect();
        if strip.is_empty() {
            return;
        }
        // The strip is along the left edge of the left map and the right edge of the right map;
        // its extent from that edge is the widest reach of its pixels.
        let reach = match self.sign < 0.0 {
            true => strip.iter().max().map_or(0, |&x| x + 1),
            false => strip.iter().min().map_or(0, |&x| width - x),
        };
        let samples = self.samples(y, reach);
        if samples.is_empty() {
            return;
        }
        let spatial_scale = 1.0 / (reach + MARGIN_PX) as f32 * SPATIAL_SCALE;
        let mut median = WeightedMedian::default();
        for x in strip {
            let other_surface = |d: &f32| (d - row[x]).abs() > OTHER_SURFACE_PX;
            if let Some(d) =
                self.pixel_disparity(x, y, &samples, spatial_scale, &mut median).filter(other_surface)
            {
                row[x] = d;
            }
        }
    }

    /// The confirmed samples of the window of a strip `reach` pixels wide in row `y`: centred
    /// on the strip's inner edge, `reach + MARGIN_PX` each way.
    fn samples(&self, y: usize, reach: usize) -> Vec<Sample> {
        let (width, height) = (self.width as isize, self.height as isize);
        let radius = (reach + MARGIN_PX) as isize;
        let stride = (radius / SAMPLES_PER_SIDE as isize).max(1);
        let centre = if self.sign < 0.0 { reach as isize } else { width - reach as isize };
        let mut samples = Vec::new();
        for yy in (y as isize - radius..=y as isize + radius).step_by(stride as usize) {
            if yy < 0 || yy >= height {
                continue;
            }
            let confirmed = self.confirmed.row(yy as usize);
            for xx in (centre - radius..=centre + radius).step_by(stride as usize) {
                if xx < 0 || xx >= width {
                    continue;
                }
                let disparity = confirmed[xx as usize];
                if disparity.is_finite() {
                    let colour = self.colours[yy as usize * self.width + xx as usize];
                    samples.push(Sample { x: xx as f32, y: yy as f32, disparity, colour });
                }
            }
        }
        samples
    }

    /// The weighted median disparity of `samples` for strip pixel `(x, y)`; `None` when none
    /// is of similar colour.
    fn pixel_disparity(
        &self,
        x: usize,
        y: usize,
        samples: &[Sample],
        spatial_scale: f32,
        median: &mut WeightedMedian,
    ) -> Option<f32> {
        let centre = self.colours[y * self.width + x];
        let (x, y) = (x as f32, y as f32);
        median.clear();
        let mut nearest_colour = f32::INFINITY;
        for sample in samples {
            let difference = (sample.colour[0] - centre[0]).abs()
                + (sample.colour[1] - centre[1]).abs()
                + (sample.colour[2] - centre[2]).abs();
            if !difference.is_finite() {
                continue;
            }
            nearest_colour = nearest_colour.min(difference);
            let distance = (sample.x - x).hypot(sample.y - y) * spatial_scale;
            let weight = (-difference / COLOUR_SIGMA - distance).exp();
            if weight > 0.0 {
                median.push(sample.disparity, weight);
            }
        }
        if nearest_colour > SIMILAR_COLOUR {
            return None;
        }
        median.value()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WIDTH: usize = 64;
    const HEIGHT: usize = 32;
    const DARK: [f32; 3] = [0.2, 0.2, 0.2];
    const BRIGHT: [f32; 3] = [0.9, 0.8, 0.7];
    const RED: [f32; 3] = [1.0, 0.0, 0.0];
    const BACKGROUND: f32 = 4.0;
    const FOREGROUND: f32 = 16.0;

    /// A dark background (disparity 4) and, in the lower half, a bright foreground (16) over
    /// columns 8..40: the lower rows' left strip (x < 16) holds both surfaces, and a red patch
    /// (rows 28.., columns ..4) like nothing else.
    fn foreground(x: usize, y: usize) -> bool {
        y >= HEIGHT / 2 && (8..40).contains(&x)
    }

    fn colour(x: usize, y: usize) -> [f32; 3] {
        match (foreground(x, y), y >= 28 && x < 4) {
            (true, _) => BRIGHT,
            (false, true) => RED,
            (false, false) => DARK,
        }
    }

    fn true_left(x: usize, y: usize) -> f32 {
        if foreground(x, y) { FOREGROUND } else { BACKGROUND }
    }

    /// The left map as the scanline fill leaves it: each lower row's strip has the
    /// foreground's disparity, the first known to its right.
    fn scanline_filled_left() -> Plane {
        Plane::from_fn(
            WIDTH,
            HEIGHT,
            |x, y| if y >= HEIGHT / 2 && x < 16 { FOREGROUND } else { true_left(x, y) },
        )
    }

    /// The right map the true left map warps to (nearer wins; the background where unseen).
    fn right_map() -> Plane {
        let mut right = Plane::filled(WIDTH, HEIGHT, BACKGROUND);
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                let d = true_left(x, y);
                let target = x as f32 - d;
                if target >= 0.0 && right.get(target as usize, y) <= d {
                    right.set(target as usize, y, d);
                }
            }
        }
        right
    }

    fn image() -> Image {
        Image::from_fn(WIDTH, HEIGHT, 3, |c, x, y| colour(x, y)[c])
    }

    #[test]
    fn a_strip_holding_two_surfaces_takes_each_surfaces_disparity_by_colour() {
        let (image, left, right) = (image(), scanline_filled_left(), right_map());
        let pair = DisparityPair { left: left.clone(), right: right.clone() };
        let filled = fill_border_strips(&image, &image, pair).unwrap();
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                let expected = match colour(x, y) {
                    RED => FOREGROUND,
                    _ => true_left(x, y),
                };
                assert_eq!(filled.left.get(x, y), expected, "left {x},{y}");
            }
        }
        // The scanline fill changed nowhere else: the right map's strip is one surface.
        assert_eq!(filled.right, right);
        assert_ne!(filled.left, left);
    }

    #[test]
    fn bad_input_is_an_error_naming_it_and_nan_no_panic() {
        let (image, left, right) = (image(), scanline_filled_left(), right_map());
        let small = Plane::filled(WIDTH - 1, HEIGHT, 0.0);
        let error = fill_border_strips(&image, &image, DisparityPair { left: small, right: right.clone() })
            .unwrap_err();
        assert!(error.to_string().contains("left disparity map"), "{error}");
        let narrow = Image::from_fn(WIDTH - 1, HEIGHT, 3, |_, _, _| 0.5);
        let error =
            fill_border_strips(&image, &narrow, DisparityPair { left: left.clone(), right: right.clone() })
                .unwrap_err();
        assert!(error.to_string().contains("right image"), "{error}");
        let nan_image =
            Image::from_fn(WIDTH, HEIGHT, 3, |c, x, y| if x < 20 { f32::NAN } else { colour(x, y)[c] });
        let mut nan_left = left.clone();
        nan_left.set(3, 20, f32::NAN);
        let filled =
            fill_border_strips(&nan_image, &nan_image, DisparityPair { left: nan_left, right }).unwrap();
        assert_eq!(filled.left.size(), (WIDTH, HEIGHT));
        // Where no colour is comparable, the scanline fill stays.
        assert_eq!(filled.left.get(5, 20), FOREGROUND);
    }
}
