//! The signed disparity range a matcher searches, and its automatic estimate.
//!
//! [`estimate_range`] matches a coarse level of the pair (both views box-averaged until at
//! most [`COARSE_WIDTH`] pixels wide) with the semi-global matcher over ±width/3, keeps the
//! matches that survive the left-right check, and takes robust percentiles of them
//! ([`TAIL_FRACTION`] cut from each end), scaled back to full size and widened by a margin
//! that covers the coarse level's error. A pair with almost no texture (fewer than
//! [`MIN_TEXTURED_FRACTION`] of its pixels next to a grey step) has no usable matches: it is
//! flagged, and the range is `0..=0`.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::sgm::{Winners, checked_disparities};

/// A closed, signed range of disparities `min ..= max`, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DisparityRange {
    /// Smallest disparity (may be negative: behind the convergence plane).
    pub min: i32,
    /// Largest disparity.
    pub max: i32,
}

impl DisparityRange {
    /// Number of candidate disparities.
    pub fn len(&self) -> usize {
        (i64::from(self.max) - i64::from(self.min) + 1).max(0) as usize
    }

    /// Whether the range holds no disparity (`min > max`).
    pub fn is_empty(&self) -> bool {
        self.max < self.min
    }

    /// `value` clamped into the range.
    pub fn clamp(&self, value: f32) -> f32 {
        value.clamp(self.min as f32, self.max as f32)
    }

    /// Errors (naming the parameter) unless `min ≤ max` and every disparity of the range
    /// keeps some pixel of a `width`-wide view inside the other view.
    pub fn validate_for(&self, width: usize) -> Result<()> {
        let error = |name: &'static str, value: i32, reason: String| {
            Err(CoreError::InvalidParameter { name, value: value.to_string(), reason })
        };
        if self.min > self.max {
            return error("min_disparity", self.min, format!("must not exceed max_disparity ({})", self.max));
        }
        let limit = width as i64;
        if i64::from(self.min) <= -limit {
            return error(
                "min_disparity",
                self.min,
                format!("must be greater than minus the image width ({width})"),
            );
        }
        if i64::from(self.max) >= limit {
            return error("max_disparity", self.max, format!("must be less than the image width ({width})"));
        }
        if self.len() > width {
            return error(
                "max_disparity",
                self.max,
                format!("the range {}..={} is wider than the image ({width})", self.min, self.max),
            );
        }
        Ok(())
    }
}

/// What [`estimate_range`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeEstimate {
    /// The range to search.
    pub range: DisparityRange,
    /// Fraction of the coarse level's pixels whose match survived the left-right check.
    pub confident_fraction: f64,
    /// The pair has (almost) no texture: no disparity can be measured.
    pub textureless: bool,
}

/// Widest coarse level the estimate matches, pixels.
pub const COARSE_WIDTH: usize = 256;
/// Fraction of the confident coarse matches cut from each end of their distribution.
pub const TAIL_FRACTION: f64 = 0.005;
/// Margin added on each side, as a fraction of the estimated span (besides one coarse pixel).
/// Measured against 0.15 and two coarse pixels: the same mean over the shared scenes, a
/// third fewer candidates.
pub const MARGIN_FRACTION: f64 = 0.1;
/// Uniqueness margin of the coarse matches: the winner's cost must be this fraction below
/// every candidate more than 1 px away.
pub const COARSE_UNIQUENESS: f32 = 0.1;
/// How the coarse winners are picked: unique, whole pixels.
const COARSE_WINNERS: Winners = Winners { uniqueness: COARSE_UNIQUENESS, subpixel: false };
/// Below this fraction of textured pixels a pair counts as textureless.
pub const MIN_TEXTURED_FRACTION: f64 = 0.005;
/// Grey step (of 255 levels) between horizontal neighbours that counts as texture.
const TEXTURE_STEP: f32 = 2.0;

/// The disparity range of a rectified pair, estimated on a coarse level (see the
/// [module docs](self)). The images must share shape and hold finite samples.
pub fn estimate_range(left: &Image, right: &Image) -> Result<RangeEstimate> {
    left.expect_same_shape("right image", right)?;
    let (width, height) = left.size();
    if width == 0 || height == 0 {
        return Err(CoreError::InvalidImage(format!("cannot match an empty {width}x{height} image")));
    }
    let flat = RangeEstimate {
        range: DisparityRange { min: 0, max: 0 },
        confident_fraction: 0.0,
        textureless: true,
    };
    if textured_fraction(left) < MIN_TEXTURED_FRACTION || textured_fraction(right) < MIN_TEXTURED_FRACTION {
        return Ok(flat);
    }
    let factor = width.div_ceil(COARSE_WIDTH).max(1);
    let (coarse_left, coarse_right) = (downsample(left, factor), downsample(right, factor));
    let coarse_width = coarse_left.width() as i32;
    let reach = (coarse_width / 3).max(1);
    let search = DisparityRange { min: -reach, max: reach };
    let checked = checked_disparities(&coarse_left, &coarse_right, search, 1.0, COARSE_WINNERS)?;
    // Matches on the search limits are no evidence of where the range ends.
    // A lone match is not a surface: only supported matches count.
    let mut confident: Vec<f32> = supported(&checked.left)
        .into_iter()
        .filter(|d| d.is_finite() && d.abs() < reach as f32 - 0.5)
        .collect();
    let confident_fraction = confident.len() as f64 / checked.left.data().len() as f64;
    if confident.is_empty() {
        return Ok(RangeEstimate { confident_fraction, ..flat });
    }
    confident.sort_unstable_by(f32::total_cmp);
    let at = |fraction: f64| confident[((confident.len() - 1) as f64 * fraction).round() as usize];
    let (low, high) =
        (f64::from(at(TAIL_FRACTION)) * factor as f64, f64::from(at(1.0 - TAIL_FRACTION)) * factor as f64);
    let margin = factor as f64 + MARGIN_FRACTION * (high - low);
    let limit = width as f64 - 1.0;
    let min = (low - margin).floor().max(-limit);
    let max = (high + margin).ceil().min(limit).max(min);
    let mut range = DisparityRange { min: min as i32, max: max as i32 };
    // Keep the range narrower than the image: trim the side farther from zero.
    while range.len() > width {
        if range.max.abs() > range.min.abs() { range.max -= 1 } else { range.min += 1 }
    }
    Ok(RangeEstimate { range, confident_fraction, textureless: false })
}

/// Radius of the neighbourhood in which a coarse match needs support.
const SUPPORT_RADIUS: usize = 2;
/// Fraction of a neighbourhood's pixels that must agree with a coarse match within 1 px.
const SUPPORT_FRACTION: f32 = 0.5;

/// The disparities of `checked` that at least [`SUPPORT_FRACTION`] of their
/// `(2·SUPPORT_RADIUS + 1)²` neighbourhood agree with within 1 px: a surface, not a lone
/// false match. Others are NaN.
fn supported(checked: &Plane) -> Vec<f32> {
    let (width, height) = checked.size();
    let r = SUPPORT_RADIUS;
    let needed = SUPPORT_FRACTION * ((2 * r + 1) * (2 * r + 1)) as f32;
    (0..width * height)
        .map(|i| {
            let (x, y, d) = (i % width, i / width, checked.data()[i]);
            if !d.is_finite() {
                return f32::NAN;
            }
            let rows = y.saturating_sub(r)..(y + r + 1).min(height);
            let agreeing = rows
                .flat_map(|ny| {
                    (x.saturating_sub(r)..(x + r + 1).min(width)).map(move |nx| checked.get(nx, ny))
                })
                .filter(|n| (n - d).abs() <= 1.0)
                .count();
            if agreeing as f32 >= needed { d } else { f32::NAN }
        })
        .collect()
}

/// Fraction of pixels next to a grey step (`textured_pixels`).
pub fn textured_fraction(image: &Image) -> f64 {
    let textured = textured_pixels(image);
    textured.iter().filter(|&&t| t).count() as f64 / textured.len().max(1) as f64
}

/// Per pixel, whether its grey level (the mean of the first three channels) differs from its
/// right neighbour's by more than [`TEXTURE_STEP`] of 255 levels of the image's peak.
pub(crate) fn textured_pixels(image: &Image) -> Vec<bool> {
    let (width, height) = image.size();
    let channels = image.channels().min(3);
    if width < 2 || channels == 0 {
        return vec![false; width * height];
    }
    let mut grey = vec![0.0f32; width * height];
    grey.par_chunks_mut(width).enumerate().for_each(|(y, grey)| {
        // −0.0 is the neutral start of a float sum, as `Iterator::sum`'s.
        grey.fill(-0.0);
        for c in 0..channels {
            grey.iter_mut().zip(image.plane(c).row(y)).for_each(|(sum, &v)| *sum += v);
        }
        grey.iter_mut().for_each(|sum| *sum /= channels as f32);
    });
    let peak = grey.par_iter().copied().reduce(|| 0.0f32, f32::max).max(1.0);
    let step = TEXTURE_STEP * peak / 255.0;
    let mut textured = vec![false; width * height];
    textured.par_chunks_mut(width).zip(grey.par_chunks(width)).for_each(|(flags, grey)| {
        let steps = grey.windows(2).map(|pair| (pair[0] - pair[1]).abs() > step);
        flags.iter_mut().zip(steps).for_each(|(flag, textured)| *flag = textured);
    });
    textured
}

/// `image` box-averaged over `factor × factor` blocks (partial blocks at the edges average
/// what they hold). Each output row sums its block's rows one after another into all its
/// pixels at once, every pixel's samples in the order of a walk along its block's rows.
pub(crate) fn downsample(image: &Image, factor: usize) -> Image {
    if factor == 1 {
        return image.clone();
    }
    let (width, height) = image.size();
    let (coarse_width, coarse_height) = (width.div_ceil(factor), height.div_ceil(factor));
    let whole_blocks = width / factor;
    let planes = image
        .planes()
        .iter()
        .map(|plane| {
            let mut coarse = vec![0.0f32; coarse_width * coarse_height];
            coarse.par_chunks_mut(coarse_width.max(1)).enumerate().for_each(|(cy, out)| {
                let rows = cy * factor..((cy + 1) * factor).min(height);
                // −0.0 is the neutral start of a float sum, as `Iterator::sum`'s.
                out.fill(-0.0);
                for y in rows.clone() {
                    let row = plane.row(y);
                    let (whole, partial) = out.split_at_mut(whole_blocks);
                    for (sum, block) in whole.iter_mut().zip(row.chunks_exact(factor)) {
                        block.iter().for_each(|&v| *sum += v);
                    }
                    if let Some(sum) = partial.first_mut() {
                        row[whole_blocks * factor..].iter().for_each(|&v| *sum += v);
                    }
                }
                for (cx, value) in out.iter_mut().enumerate() {
                    let columns = (cx * factor..((cx + 1) * factor).min(width)).len();
                    *value /= (rows.len() * columns) as f32;
                }
            });
            Plane::from_vec(coarse_width, coarse_height, coarse).expect("coarse size")
        })
        .collect();
    Image::from_planes(planes).expect("planes of one size")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_the_parameter() {
        let name_of = |range: DisparityRange, width| match range.validate_for(width).unwrap_err() {
            CoreError::InvalidParameter { name, .. } => name,
            other => panic!("{other}"),
        };
        assert_eq!(name_of(DisparityRange { min: 5, max: 4 }, 100), "min_disparity");
        assert_eq!(name_of(DisparityRange { min: -100, max: 4 }, 100), "min_disparity");
        assert_eq!(name_of(DisparityRange { min: 0, max: 100 }, 100), "max_disparity");
        assert_eq!(name_of(DisparityRange { min: -60, max: 60 }, 100), "max_disparity");
        assert!(DisparityRange { min: -49, max: 50 }.validate_for(100).is_ok());
    }

    #[test]
    fn downsampling_averages_blocks() {
        let image = Image::from_fn(5, 2, 1, |_, x, y| (x + 10 * y) as f32);
        let coarse = downsample(&image, 2);
        assert_eq!(coarse.size(), (3, 1));
        assert_eq!(coarse.plane(0).data(), &[5.5, 7.5, 9.0]);
    }

    /// The first `downsample`: each block's samples summed by an iterator.
    fn reference_downsample(image: &Image, factor: usize) -> Image {
        let (width, height) = image.size();
        let (coarse_width, coarse_height) = (width.div_ceil(factor), height.div_ceil(factor));
        let block = |cell: usize, len: usize| cell * factor..((cell + 1) * factor).min(len);
        let planes = image.planes().iter().map(|plane| {
            Plane::from_fn(coarse_width, coarse_height, |cx, cy| {
                let (rows, columns) = (block(cy, height), block(cx, width));
                let count = (rows.len() * columns.len()) as f32;
                rows.flat_map(|y| &plane.row(y)[columns.clone()]).sum::<f32>() / count
            })
        });
        Image::from_planes(planes.collect()).unwrap()
    }

    #[test]
    fn downsampling_equals_the_first_implementation_bit_for_bit() {
        let scene = crate::scene::SyntheticScene::new(203, 77).unwrap();
        let mut view = scene.left();
        view.plane_mut(0).set(5, 5, -0.0);
        for factor in [2, 3, 8] {
            let (fast, slow) = (downsample(&view, factor), reference_downsample(&view, factor));
            assert_eq!(fast.size(), slow.size());
            for (p, q) in fast.planes().iter().zip(slow.planes()) {
                assert!(
                    p.data().iter().zip(q.data()).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "factor {factor}"
                );
            }
        }
    }

    #[test]
    fn textured_pixels_equal_the_first_implementation() {
        let scene = crate::scene::SyntheticScene::new(97, 41).unwrap();
        for image in [scene.left(), Image::from_fn(9, 3, 2, |c, x, y| ((x * 7 + y * 3 + c) % 5) as f32)] {
            let (width, height) = image.size();
            let channels = image.channels().min(3);
            let grey: Vec<f32> = (0..width * height)
                .map(|i| (0..channels).map(|c| image.plane(c).data()[i]).sum::<f32>() / channels as f32)
                .collect();
            let step = TEXTURE_STEP * grey.iter().copied().fold(0.0f32, f32::max).max(1.0) / 255.0;
            let expected: Vec<bool> = (0..width * height)
                .map(|i| i % width + 1 < width && (grey[i] - grey[i + 1]).abs() > step)
                .collect();
            assert_eq!(textured_pixels(&image), expected);
            assert!(expected.iter().any(|&t| t));
        }
    }

    #[test]
    fn a_flat_pair_is_textureless() {
        let flat = Image::from_fn(64, 32, 3, |_, _, _| 0.4);
        let estimate = estimate_range(&flat, &flat).unwrap();
        assert!(estimate.textureless);
        assert_eq!(estimate.range, DisparityRange { min: 0, max: 0 });
    }
}
