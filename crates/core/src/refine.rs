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
//!
//! **How it runs.** Both maps at once, each in bands of rows in parallel. The window extrema
//! that find depth edges are van Herk/Gil-Werman running extrema along rows, then over rows.
//! The median of a window of integer disparities (the matcher's) is read from weight bins
//! filled as the window is visited, instead of sorting; where floating-point summation order
//! could change the answer (cumulative weight closer to half the total than 1e-5 of it,
//! `UNDECIDED_BAND`) the window is visited again and its samples sorted exactly as before.
//! `refine/reference.rs` keeps the first, straightforward implementation; tests check the two
//! agree bit for bit. `cargo bench --bench pipeline -- refine` measures an HD frame.

use rayon::prelude::*;

use crate::backward_map::fill_unknown_disparity;
use crate::error::Result;
use crate::image::{Image, Plane, rows_per_band};
use crate::matcher::DisparityPair;
use crate::subpixel::subpixel_pair;

#[cfg(test)]
mod reference;

/// Which post-processing the matcher's disparities get.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refinement {
    /// None: the paper's matcher output as it is.
    None,
    /// Colour-guided weighted median at depth edges, then a second cross-check.
    WeightedMedian,
    /// `WeightedMedian`, then sub-pixel disparities from the views
    /// ([`subpixel_pair`](crate::subpixel::subpixel_pair)).
    Subpixel,
}

impl Refinement {
    /// The default: `Subpixel`.
    pub const DEFAULT: Self = Self::Subpixel;
    /// Every refinement, in declaration order.
    pub const ALL: [Self; 3] = [Self::None, Self::WeightedMedian, Self::Subpixel];

    /// The name pipeline files and the CLI use (`none`, `weighted_median`, `subpixel`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::WeightedMedian => "weighted_median",
            Self::Subpixel => "subpixel",
        }
    }

    /// The refinement called `name`; errors (naming parameter `refine`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("refine", Self::ALL, Self::name, name)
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
    let (refined_left, refined_right) = rayon::join(
        || weighted_median_at_edges(left, &pair.left),
        || weighted_median_at_edges(right, &pair.right),
    );
    let (checked_left, checked_right) = rayon::join(
        || fill_unknown_disparity(&cross_check(&refined_left, &refined_right, -1.0)),
        || fill_unknown_disparity(&cross_check(&refined_right, &refined_left, 1.0)),
    );
    let pair = DisparityPair { left: checked_left, right: checked_right };
    match refinement {
        Refinement::Subpixel => subpixel_pair(left, right, pair),
        _ => Ok(pair),
    }
}

/// Number of integer bins of the histogram path of [`WeightedMedian`], centred on a window's
/// first sample: windows whose disparities reach farther from it are sorted.
const MAX_BINS: usize = 1024;

/// Half-width, relative to the total weight, of the band around half the total in which the
/// histogram path cannot decide and the samples are sorted instead. The sorted path sums up to
/// 81 weights in `f32`; a recursive sum of `n` non-negative terms errs by at most
/// `γ(n−1) = (n−1)·u/(1−(n−1)·u)` of their total, `u = 2⁻²⁴`: with 81 samples `4.8e-6`.
/// The test "cumulative ≥ half the total" compares two such sums, so its outcome is certain
/// once the exact cumulative weight lies more than `1.5·γ(80) ≈ 7.2e-6` of the total from
/// half of it; `1e-5` leaves room for the histogram's own `f64` rounding (about `1e-14`).
const UNDECIDED_BAND: f64 = 1e-5;

/// The colour weight for each step of [`WEIGHT_STEPS`] of colour difference.
fn weight_table() -> Vec<f32> {
    let table_len = (3.0 * WEIGHT_STEPS) as usize + 1;
    (0..table_len).map(|i| (-(i as f32 / WEIGHT_STEPS) / COLOUR_SIGMA).exp()).collect()
}

/// `disparity` with the joint weighted median of `image`'s colours wherever its window holds
/// a depth edge. Bands of rows in parallel, one histogram per band; a window the histogram
/// cannot decide is visited again for its samples, which are sorted.
fn weighted_median_at_edges(image: &Image, disparity: &Plane) -> Plane {
    let (width, height) = disparity.size();
    let colours = interleaved_colours(image);
    let span = window_span(disparity, WINDOW_RADIUS);
    let weights = weight_table();
    let window = Windows { disparity, colours: &colours, weights: &weights };
    let mut out = disparity.clone();
    let rows = rows_per_band(height);
    out.data_mut().par_chunks_mut(width * rows).enumerate().for_each(|(band, out_rows)| {
        let mut median = WeightedMedian::default();
        for (i, row) in out_rows.chunks_exact_mut(width).enumerate() {
            let y = band * rows + i;
            for (x, value) in row.iter_mut().enumerate() {
                if span.get(x, y) <= EDGE_JUMP_PX {
                    continue;
                }
                let histogram = &mut median.histogram;
                histogram.start();
                window.for_each_sample(x, y, |d, weight| histogram.add(d, weight));
                *value = match histogram.finish() {
                    Outcome::Empty => continue,
                    Outcome::Median(median) => median,
                    Outcome::Undecided => {
                        median.clear();
                        window.for_each_sample(x, y, |d, weight| median.push(d, weight));
                        sorted_weighted_median(&mut median.samples)
                    }
                };
            }
        }
    });
    out
}

/// What the windows of [`weighted_median_at_edges`] read.
struct Windows<'a> {
    disparity: &'a Plane,
    colours: &'a [[f32; 3]],
    weights: &'a [f32],
}

impl Windows<'_> {
    /// Calls `visit(d, weight)` for each finite disparity sample of pixel `(x, y)`'s window,
    /// row by row, with its colour weight.
    #[inline(always)]
    fn for_each_sample(&self, x: usize, y: usize, mut visit: impl FnMut(f32, f32)) {
        let (width, height) = self.disparity.size();
        let last = self.weights.len() - 1;
        let centre = self.colours[y * width + x];
        let columns = window(x, width);
        for yy in window(y, height).step_by(WINDOW_STRIDE) {
            let disparity_row = &self.disparity.row(yy)[columns.clone()];
            let colour_row = &self.colours[yy * width..(yy + 1) * width][columns.clone()];
            let samples = disparity_row.iter().zip(colour_row).step_by(WINDOW_STRIDE);
            for (&d, c) in samples {
                if !d.is_finite() {
                    continue;
                }
                let difference =
                    (c[0] - centre[0]).abs() + (c[1] - centre[1]).abs() + (c[2] - centre[2]).abs();
                // NaN colours fall to index 0 (weight 1): never a panic. The same index as
                // `((difference * WEIGHT_STEPS) as usize).min(last)`, as differences are not
                // negative, with a cheaper conversion.
                let scaled = difference * WEIGHT_STEPS;
                let index = if scaled >= last as f32 { last } else { scaled as i32 as usize };
                visit(d, self.weights[index]);
            }
        }
    }
}

/// The columns (or rows) of the window around `centre` along an axis of `len`, from the first
/// sample to the last: every [`WINDOW_STRIDE`]-th of them is a sample, the centre included.
fn window(centre: usize, len: usize) -> std::ops::RangeInclusive<usize> {
    let reach = WINDOW_RADIUS / WINDOW_STRIDE * WINDOW_STRIDE;
    let first = centre - (centre.min(reach) / WINDOW_STRIDE * WINDOW_STRIDE);
    let last = (centre + reach).min(len - 1);
    first..=last
}

/// The first three channels of `image` per pixel (a grey or two-channel image repeats its
/// last channel), so a window's colours are read together.
pub(crate) fn interleaved_colours(image: &Image) -> Vec<[f32; 3]> {
    let channels = image.channels();
    let plane = |c: usize| image.plane(c.min(channels - 1)).data();
    let (r, g, b) = (plane(0), plane(1), plane(2));
    r.par_iter().zip(g).zip(b).map(|((&r, &g), &b)| [r, g, b]).collect()
}

/// The range (max − min) of the finite disparities in the `(2r+1)²` window of each pixel (0
/// where the window holds none): van Herk/Gil-Werman extrema along rows, then the extrema of
/// those over `2r+1` rows, in bands of rows.
fn window_span(disparity: &Plane, r: usize) -> Plane {
    let (width, height) = disparity.size();
    let mut low = Plane::zeros(width, height);
    let mut high = Plane::zeros(width, height);
    let band = width * rows_per_band(height);
    low.data_mut()
        .par_chunks_mut(band)
        .zip(high.data_mut().par_chunks_mut(band))
        .zip(disparity.data().par_chunks(band))
        .for_each(|((low_rows, high_rows), rows)| {
            let mut scratch = SlidingScratch::default();
            for ((low_row, high_row), row) in low_rows
                .chunks_exact_mut(width)
                .zip(high_rows.chunks_exact_mut(width))
                .zip(rows.chunks_exact(width))
            {
                let finite_or = |sentinel: f32| move |d: &f32| if d.is_finite() { *d } else { sentinel };
                scratch.sliding(
                    row.iter().map(finite_or(f32::INFINITY)),
                    r,
                    f32::INFINITY,
                    f32::min,
                    low_row,
                );
                scratch.sliding(
                    row.iter().map(finite_or(f32::NEG_INFINITY)),
                    r,
                    f32::NEG_INFINITY,
                    f32::max,
                    high_row,
                );
            }
        });
    let mut span = Plane::zeros(width, height);
    let rows = rows_per_band(height);
    span.data_mut().par_chunks_mut(band).enumerate().for_each(|(index, out_rows)| {
        let mut lo = vec![0.0; width];
        let mut hi = vec![0.0; width];
        for (i, out) in out_rows.chunks_exact_mut(width).enumerate() {
            let y = index * rows + i;
            let (first, last) = (y.saturating_sub(r), (y + r).min(height - 1));
            lo.copy_from_slice(low.row(first));
            hi.copy_from_slice(high.row(first));
            for yy in first + 1..=last {
                lo.iter_mut().zip(low.row(yy)).for_each(|(a, &b)| *a = a.min(b));
                hi.iter_mut().zip(high.row(yy)).for_each(|(a, &b)| *a = a.max(b));
            }
            for ((value, &lo), &hi) in out.iter_mut().zip(&lo).zip(&hi) {
                let range = hi - lo;
                *value = if range.is_finite() { range } else { 0.0 };
            }
        }
    });
    span
}

/// Buffers of the van Herk/Gil-Werman sliding extremum, reused along a band.
#[derive(Default)]
struct SlidingScratch {
    padded: Vec<f32>,
    prefix: Vec<f32>,
    suffix: Vec<f32>,
}

impl SlidingScratch {
    /// `out[x]` = `combine` over `values[x−r..=x+r]` (clipped to the row), `identity` being
    /// `combine`'s neutral element: the row is padded with it by `r` on each side and cut into
    /// blocks of `2r+1`, whose running extrema from the left and from the right give each
    /// window's extremum in one more `combine`.
    fn sliding(
        &mut self,
        values: impl Iterator<Item = f32>,
        r: usize,
        identity: f32,
        combine: impl Fn(f32, f32) -> f32,
        out: &mut [f32],
    ) {
        let width = out.len();
        let block = 2 * r + 1;
        let len = (width + 2 * r).div_ceil(block) * block;
        self.padded.clear();
        self.padded.resize(r, identity);
        self.padded.extend(values);
        self.padded.resize(len, identity);
        self.prefix.resize(len, identity);
        self.suffix.resize(len, identity);
        for (padded, (prefix, suffix)) in self
            .padded
            .chunks_exact(block)
            .zip(self.prefix.chunks_exact_mut(block).zip(self.suffix.chunks_exact_mut(block)))
        {
            let mut running = identity;
            for (&value, prefix) in padded.iter().zip(prefix.iter_mut()) {
                running = combine(running, value);
                *prefix = running;
            }
            running = identity;
            for (&value, suffix) in padded.iter().zip(suffix.iter_mut()).rev() {
                running = combine(running, value);
                *suffix = running;
            }
        }
        for (x, out) in out.iter_mut().enumerate() {
            *out = combine(self.suffix[x], self.prefix[x + 2 * r]);
        }
    }
}

/// The weighted median of one window's `(value, weight)` samples, pushed in window order.
///
/// When every value is an integer over fewer than [`MAX_BINS`] bins, the weights are summed
/// per bin and the first bin whose cumulative weight reaches half the total is the median, as
/// sorting would find; where that comparison lies within [`UNDECIDED_BAND`] of half the total,
/// floating-point summation order could decide it, and the samples are sorted and summed
/// exactly as [`sorted_weighted_median`] does. Weights are positive and finite.
#[derive(Default)]
pub(crate) struct WeightedMedian {
    samples: Vec<(f32, f32)>,
    histogram: Histogram,
}

impl WeightedMedian {
    pub(crate) fn clear(&mut self) {
        self.samples.clear();
    }

    pub(crate) fn push(&mut self, value: f32, weight: f32) {
        self.samples.push((value, weight));
    }

    /// The median, or `None` without samples.
    pub(crate) fn value(&mut self) -> Option<f32> {
        if self.samples.is_empty() {
            return None;
        }
        if let Some(median) = self.histogram_median() {
            return Some(median);
        }
        Some(sorted_weighted_median(&mut self.samples))
    }

    /// The median of the samples by the [`Histogram`]; `None` when it cannot tell.
    fn histogram_median(&mut self) -> Option<f32> {
        self.histogram.start();
        self.samples.iter().for_each(|&(value, weight)| self.histogram.add(value, weight));
        match self.histogram.finish() {
            Outcome::Median(median) => Some(median),
            Outcome::Empty | Outcome::Undecided => None,
        }
    }
}

/// The weighted median of a stream of samples by integer bins centred on the first sample's
/// value. Runs of samples in one bin are summed in a register; only the bins touched are
/// scanned (in ascending order) and cleared.
#[derive(Default)]
struct Histogram {
    /// Weight per bin; all zero between windows.
    bins: Vec<f64>,
    /// The bins holding weight, to scan and clear.
    touched: Vec<usize>,
    /// The value of bin 0.
    base: i64,
    /// The bin of the current run of samples (`usize::MAX`: none yet) and its weight.
    run_bin: usize,
    run_weight: f64,
    /// Samples added since [`Histogram::start`].
    count: usize,
    /// Whether every sample so far was an integer within the bins.
    integers: bool,
}

/// What a [`Histogram`] found.
enum Outcome {
    /// There were no samples.
    Empty,
    /// The weighted median.
    Median(f32),
    /// A sample was not an integer within [`MAX_BINS`]/2 of the first, or the median is too
    /// close to call: sort the samples.
    Undecided,
}

impl Histogram {
    fn start(&mut self) {
        self.bins.resize(MAX_BINS, 0.0);
        (self.run_bin, self.run_weight, self.count, self.integers) = (usize::MAX, 0.0, 0, true);
    }

    #[inline(always)]
    fn add(&mut self, value: f32, weight: f32) {
        if self.count == 0 {
            self.base = i64::from(value as i32) - (MAX_BINS / 2) as i64;
        }
        self.count += 1;
        if !self.integers {
            return;
        }
        let whole = value as i32;
        // Negative offsets wrap to huge ones and fail the range test.
        let bin = (i64::from(whole) - self.base) as usize;
        // Bit equality: −0.0 (which sorts before +0.0) and saturated values are not integers.
        if (whole as f32).to_bits() != value.to_bits() || bin >= MAX_BINS {
            self.integers = false;
            return;
        }
        if bin != self.run_bin {
            add_to_bin(&mut self.bins, &mut self.touched, self.run_bin, self.run_weight);
            (self.run_bin, self.run_weight) = (bin, 0.0);
        }
        self.run_weight += f64::from(weight);
    }

    /// The outcome, the bins cleared for the next window.
    fn finish(&mut self) -> Outcome {
        add_to_bin(&mut self.bins, &mut self.touched, self.run_bin, self.run_weight);
        self.touched.sort_unstable();
        let median = self.integers.then(|| self.first_bin_past_half()).flatten();
        for &bin in &self.touched {
            self.bins[bin] = 0.0;
        }
        self.touched.clear();
        match (self.count, median) {
            (0, _) => Outcome::Empty,
            (_, Some(bin)) => Outcome::Median((self.base + bin as i64) as f32),
            (_, None) => Outcome::Undecided,
        }
    }

    /// The first touched bin whose cumulative weight reaches half the total, when that is
    /// more than [`UNDECIDED_BAND`] of the total clear of half.
    fn first_bin_past_half(&self) -> Option<usize> {
        let total: f64 = self.touched.iter().map(|&bin| self.bins[bin]).sum();
        let (half, band) = (0.5 * total, UNDECIDED_BAND * total);
        let mut cumulative = 0.0;
        for &bin in &self.touched {
            cumulative += self.bins[bin];
            if cumulative >= half - band {
                return (cumulative >= half + band).then_some(bin);
            }
        }
        None
    }
}

/// Adds `weight` to `bins[bin]` (no bin: `usize::MAX`), noting in `touched` bins that were
/// empty.
fn add_to_bin(bins: &mut [f64], touched: &mut Vec<usize>, bin: usize, weight: f64) {
    if bin == usize::MAX {
        return;
    }
    if bins[bin] == 0.0 {
        touched.push(bin);
    }
    bins[bin] += weight;
}

/// The weighted median of `(value, weight)` samples (not empty): the smallest value whose
/// cumulative weight reaches half the total.
fn sorted_weighted_median(samples: &mut [(f32, f32)]) -> f32 {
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
    cross_check_within(own, other, sign, CROSS_CHECK_PX)
}

/// [`cross_check`] with the tolerance `tolerance` (pixels).
pub(crate) fn cross_check_within(own: &Plane, other: &Plane, sign: f32, tolerance: f32) -> Plane {
    let width = own.width();
    let mut out = own.clone();
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let other_row = other.row(y);
        for (x, d) in row.iter_mut().enumerate() {
            let Some(target) = rounded_index(x as f32 + sign * *d, width) else { continue };
            // A NaN on either side is no confirmation.
            let confirmed = (other_row[target] - *d).abs() <= tolerance;
            if !confirmed {
                *d = f32::NAN;
            }
        }
    });
    out
}

/// `position` rounded half away from zero, when that is a column of a `width`-wide row:
/// `position.round()` without the library call (baseline x86-64 has no rounding
/// instruction). Rounding lands in `0..width` exactly when `−0.5 < position < width − 0.5`;
/// there, truncation and the exact fraction it leaves give the rounded value.
fn rounded_index(position: f32, width: usize) -> Option<usize> {
    if !(position > -0.5 && position < width as f32 - 0.5) {
        return None;
    }
    let whole = position as i64;
    let fraction = position - whole as f32;
    Some((whole + i64::from(fraction >= 0.5)) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounded_indices_are_the_rounded_positions_inside_the_row() {
        let width = 7;
        let toward_zero = |v: f32| f32::from_bits(v.to_bits() - 1);
        let positions = [-0.5, toward_zero(-0.5), -0.0, 0.0, toward_zero(0.5), 0.5, 2.5, 3.5, 6.49, 6.5];
        for position in positions.into_iter().chain([f32::NAN, f32::INFINITY, -f32::INFINITY, 1e9]) {
            let rounded = position.round();
            let expected = (0.0..width as f32).contains(&rounded).then_some(rounded as usize);
            assert_eq!(rounded_index(position, width), expected, "{position}");
        }
        for i in 0..100_000u32 {
            let position = i as f32 * 0.000_37 - 3.0;
            let rounded = position.round();
            let expected = (0.0..30.0).contains(&rounded).then_some(rounded as usize);
            assert_eq!(rounded_index(position, 30), expected, "{position}");
        }
    }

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
        let positions: Vec<usize> = window(3, 10).step_by(WINDOW_STRIDE).collect();
        assert_eq!(positions, [1, 3, 5, 7, 9]);
        let positions: Vec<usize> = window(0, 1).step_by(WINDOW_STRIDE).collect();
        assert_eq!(positions, [0]);
    }

    /// A small xorshift generator: reproducible random test data without a dependency.
    struct Random(u64);

    impl Random {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        /// Uniform in [0, 1).
        fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }

        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    /// Fast and reference agree bit for bit on the span and on the refined disparities.
    fn assert_matches_reference(image: &Image, disparity: &Plane, what: &str) {
        let (fast_span, slow_span) =
            (window_span(disparity, WINDOW_RADIUS), reference::window_span(disparity, WINDOW_RADIUS));
        assert!(fast_span.data().iter().zip(slow_span.data()).all(|(a, b)| a == b), "{what}: span");
        let fast = weighted_median_at_edges(image, disparity);
        let slow = reference::weighted_median_at_edges(image, disparity);
        assert_eq!(fast.size(), slow.size());
        for (i, (a, b)) in fast.data().iter().zip(slow.data()).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "{what}: sample {i} ({a} vs {b})");
        }
    }

    /// How many pixels the median changes (so a test is known to exercise it).
    fn changed(disparity: &Plane, refined: &Plane) -> usize {
        disparity.data().iter().zip(refined.data()).filter(|(a, b)| a.to_bits() != b.to_bits()).count()
    }

    #[test]
    fn fast_equals_reference_on_matched_disparities_of_the_synthetic_scene() {
        for (width, height) in [(192, 108), (320, 180)] {
            let scene = crate::scene::SyntheticScene::new(width, height).unwrap();
            let (left, right) = (scene.left(), scene.right());
            let params = crate::matcher::MatchParams { max_disparity: width / 8, ..Default::default() };
            let pair = crate::matcher::block_match(&left, &right, &params).unwrap();
            for (image, disparity, side) in [(&left, &pair.left, "left"), (&right, &pair.right, "right")] {
                assert_matches_reference(image, disparity, &format!("{width}x{height} {side}"));
                assert!(changed(disparity, &weighted_median_at_edges(image, disparity)) > 0);
            }
            // The whole refinement too (cross-check and refill on top).
            let expected = DisparityPair {
                left: reference::weighted_median_at_edges(&left, &pair.left),
                right: reference::weighted_median_at_edges(&right, &pair.right),
            };
            let refined = refine_pair(&left, &right, pair, Refinement::WeightedMedian).unwrap();
            let checked_left = cross_check(&expected.left, &expected.right, -1.0);
            assert_eq!(refined.left, fill_unknown_disparity(&checked_left));
        }
    }

    /// Random maps: integer disparities in a few layers (the histogram path), fractional ones
    /// (the sorted path), NaN and infinities, −0.0; colour, grey and four-channel images.
    #[test]
    fn fast_equals_reference_on_random_maps_and_images() {
        let mut random = Random(0x9e37_79b9_7f4a_7c15);
        let sizes = [(1, 1), (1, 7), (23, 1), (1, 40), (40, 1), (37, 29), (64, 48)];
        for (case, &(width, height)) in sizes.iter().cycle().take(3 * sizes.len()).enumerate() {
            for channels in [1, 2, 3, 4] {
                let image = Image::from_fn(width, height, channels, |_, _, _| random.unit());
                let layers: Vec<f32> = (0..4).map(|_| random.below(40) as f32).collect();
                let integer = Plane::from_fn(width, height, |_, _| match random.below(20) {
                    0 => f32::NAN,
                    1 => -0.0,
                    _ => layers[random.below(4) as usize],
                });
                let fractional = Plane::from_fn(width, height, |_, _| match random.below(30) {
                    0 => f32::NAN,
                    1 => f32::INFINITY,
                    2 => f32::NEG_INFINITY,
                    _ => 30.0 * random.unit(),
                });
                let what = format!("case {case}, {width}x{height}, {channels} channels");
                assert_matches_reference(&image, &integer, &format!("{what}, integers"));
                assert_matches_reference(&image, &fractional, &format!("{what}, fractions"));
                // Flat colour: all weights 1, so cumulative sums land exactly on half the total.
                let flat = Image::from_fn(width, height, channels, |_, _, _| 0.5);
                assert_matches_reference(&flat, &integer, &format!("{what}, flat colour"));
            }
        }
    }

    #[test]
    fn the_histogram_decides_clear_medians_and_defers_exact_ties() {
        let mut median = WeightedMedian::default();
        // Weights 1, 1 | 1, 1: the cumulative weight of value 2 is exactly half the total,
        // where summation order could matter: deferred to sorting, which returns 2.
        median.clear();
        for value in [7.0, 2.0, 2.0, 7.0] {
            median.push(value, 1.0);
        }
        assert_eq!(median.histogram_median(), None);
        assert_eq!(median.value(), Some(2.0));
        // A clear majority is decided by the bins.
        median.clear();
        for (value, weight) in [(7.0, 0.9), (2.0, 0.2), (3.0, 0.1), (7.0, 0.3)] {
            median.push(value, weight);
        }
        assert_eq!(median.histogram_median(), Some(7.0));
        // Fractions, −0.0 and wide ranges are sorted.
        for values in [[0.5, 1.0], [-0.0, 3.0], [0.0, 1e6], [1e6, 0.0], [3.0, 2.5]] {
            median.clear();
            median.push(values[0], 1.0);
            median.push(values[1], 0.2);
            assert_eq!(median.histogram_median(), None, "{values:?}");
            assert_eq!(median.value(), Some(values[0]));
        }
        // Random windows of integer samples: the same answer as sorting, ties included.
        let mut random = Random(12345);
        let mut decided = 0;
        for _ in 0..20_000 {
            median.clear();
            let count = 1 + random.below(81) as usize;
            let mut samples = Vec::new();
            for _ in 0..count {
                let weight = if random.below(2) == 0 { 1.0 } else { random.unit().max(1e-6) };
                samples.push((random.below(6) as f32, weight));
            }
            samples.iter().for_each(|&(v, w)| median.push(v, w));
            decided += usize::from(median.histogram_median().is_some());
            assert_eq!(median.value(), Some(sorted_weighted_median(&mut samples)));
        }
        assert!(decided > 18_000, "{decided}");
    }
}
