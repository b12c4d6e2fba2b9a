//! The row sampler that synthesis and confidence share, so that both sample the originals
//! through the backward maps alike: `Views` (the two originals and the maps that see into
//! them, checked against each other), `Taps` (one pixel's taps: linear, or Keys cubic with
//! [`CUBIC_A`]), `RowTaps` (a whole row's taps, planned in a loop that vectorises) and
//! `sample_row_taps` (rows sampled at a row's taps, 8 pixels at once where their taps are
//! consecutive). The fast paths reproduce `Taps::apply`, one pixel's weighted sum, bit for
//! bit; the tests here check it.

use crate::backward_map::{BackwardMapParams, BackwardMaps};
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::small_float::{SMALL_LIMIT, round_small, small_index};

/// The two originals and the maps that see into them, checked against each other.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Views<'a> {
    pub(crate) left: &'a Image,
    pub(crate) right: &'a Image,
    pub(crate) left_map: Option<&'a Plane>,
    pub(crate) right_map: Option<&'a Plane>,
    pub(crate) alpha: f32,
}

impl<'a> Views<'a> {
    /// Checks shapes and that the maps this alpha needs are present.
    pub(crate) fn new(left: &'a Image, right: &'a Image, maps: &'a BackwardMaps) -> Result<Self> {
        let (width, height) = left.size();
        if width == 0 || height == 0 || left.channels() == 0 {
            return Err(CoreError::InvalidImage(format!("left image is {width}x{height}")));
        }
        left.expect_same_shape("right image", right)?;
        let alpha = maps.alpha;
        BackwardMapParams::ALPHA.check_f32(alpha)?;
        let needed = [
            ("left backward map", &maps.left, alpha != 1.0),
            ("right backward map", &maps.right, alpha != 0.0),
        ];
        for (what, map, needed) in needed {
            match map {
                Some(map) => map.expect_size(what, width, height)?,
                None if needed => {
                    return Err(CoreError::InvalidImage(format!("{what} is missing at alpha {alpha}")));
                }
                None => {}
            }
        }
        Ok(Self { left, right, left_map: maps.left.as_ref(), right_map: maps.right.as_ref(), alpha })
    }
}

/// Sampling taps of one view at one pixel: `N` clamped indices and their weights.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Taps<const N: usize> {
    index: [u32; N],
    weight: [f32; N],
}

impl<const N: usize> Default for Taps<N> {
    fn default() -> Self {
        Self { index: [0; N], weight: [0.0; N] }
    }
}

/// The cubic convolution parameter of enhanced sampling (Keys' `a`).
pub const CUBIC_A: f32 = -0.5;

impl<const N: usize> Taps<N> {
    /// Taps sampling a row of `width` at `s`: linear for `N = 2`, Keys cubic for `N = 4`.
    /// Indices are clamped to the row (replicated borders); linear sampling is exact at
    /// integer positions.
    #[inline]
    pub(crate) fn at(s: f32, width: usize) -> Self {
        let last = width - 1;
        let s = s.clamp(0.0, last as f32);
        let base = s as usize;
        let t = s - base as f32;
        let mut taps = Self::default();
        if N == 2 {
            taps.index[0] = base as u32;
            taps.index[1] = (base + 1).min(last) as u32;
            taps.weight[0] = 1.0 - t;
            taps.weight[1] = t;
        } else {
            let weights = cubic_weights(t);
            for (k, (index, weight)) in taps.index.iter_mut().zip(&mut taps.weight).enumerate() {
                *index = (base as isize + k as isize - 1).clamp(0, last as isize) as u32;
                *weight = weights[k];
            }
        }
        taps
    }

    /// The weighted sum of `row` at these taps (the sum the fast paths reproduce; the tests
    /// and references use it).
    #[cfg(test)]
    pub(crate) fn apply(&self, row: &[f32]) -> f32 {
        let mut sum = 0.0;
        for k in 0..N {
            sum += self.weight[k] * row[self.index[k] as usize];
        }
        sum
    }
}

/// Keys' cubic convolution weights of taps at offsets −1, 0, 1, 2 for fraction `t`.
#[inline]
fn cubic_weights(t: f32) -> [f32; 4] {
    let a = CUBIC_A;
    let near = |x: f32| ((a + 2.0) * x - (a + 3.0)) * x * x + 1.0;
    let far = |x: f32| ((a * x - 5.0 * a) * x + 8.0 * a) * x - 4.0 * a;
    [far(1.0 + t), near(t), near(1.0 - t), far(2.0 - t)]
}

/// The taps of one view for every pixel of a row, one array per tap weight (so that the
/// loop computing them vectorises): `base[x]` is the floor of the clamped source.
pub(crate) struct RowTaps<const N: usize> {
    pub(crate) base: Vec<u32>,
    pub(crate) weight: [Vec<f32>; N],
}

impl<const N: usize> RowTaps<N> {
    pub(crate) fn new(width: usize) -> Self {
        Self { base: vec![0; width], weight: std::array::from_fn(|_| vec![0.0; width]) }
    }

    /// The taps of every source of a row: [`Taps::at`]'s weights bit for bit (NaN sources
    /// get harmless taps at the row start; the visibility says not to use them).
    pub(crate) fn plan(&mut self, sources: &[f32]) {
        let width = sources.len();
        let last = (width - 1) as f32;
        if last > SMALL_LIMIT {
            // Rows too wide for `round_small`: the same taps through `Taps::at`.
            for (x, &source) in sources.iter().enumerate() {
                let taps = Taps::<N>::at(if source.is_finite() { source } else { 0.0 }, width);
                self.base[x] = taps.index[if N == 4 { 1 } else { 0 }];
                for k in 0..N {
                    self.weight[k][x] = taps.weight[k];
                }
            }
            return;
        }
        if N == 2 {
            let [w0, w1, ..] = &mut self.weight[..] else { unreachable!("N = 2") };
            for (((&source, base), w0), w1) in sources.iter().zip(&mut self.base).zip(w0).zip(w1) {
                let (floor, t) = floor_and_fraction(source, last);
                *base = small_index(floor);
                *w0 = 1.0 - t;
                *w1 = t;
            }
        } else {
            let [w0, w1, w2, w3, ..] = &mut self.weight[..] else { unreachable!("N = 4") };
            let weights = w0.iter_mut().zip(w1.iter_mut()).zip(w2.iter_mut().zip(w3.iter_mut()));
            for ((&source, base), ((w0, w1), (w2, w3))) in sources.iter().zip(&mut self.base).zip(weights) {
                let (floor, t) = floor_and_fraction(source, last);
                *base = small_index(floor);
                [*w0, *w1, *w2, *w3] = cubic_weights(t);
            }
        }
    }

    /// The weight arrays, each cut to the first `width` pixels.
    #[inline(always)]
    fn weights_of_row(&self, width: usize) -> [&[f32]; N] {
        std::array::from_fn(|k| &self.weight[k][..width])
    }
}

/// The source clamped to `[0, last]` (NaN to 0), its floor and its fraction, as
/// [`Taps::at`] computes them, without the saturating cast that keeps loops scalar.
#[inline(always)]
fn floor_and_fraction(source: f32, last: f32) -> (f32, f32) {
    let source = if source > 0.0 { if source < last { source } else { last } } else { 0.0 };
    let nearest = round_small(source);
    let floor = if nearest > source { nearest - 1.0 } else { nearest };
    (floor, source - floor)
}

/// The samples of `C` rows (of one length) at taps `base − 1 … base + 2` (cubic) or
/// `base, base + 1` (linear) with `weight`, indices clamped to the row (replicated borders),
/// summed as [`Taps::apply`] sums them. Away from the borders the taps are one slice; only
/// border pixels clamp each index.
#[inline(always)]
fn sample_rows<const N: usize, const C: usize>(rows: &[&[f32]; C], base: u32, weight: &[f32; N]) -> [f32; C] {
    let width = rows[0].len();
    let first = if N == 4 { (base as usize).wrapping_sub(1) } else { base as usize };
    // `Taps::apply` starts its sum at 0.0; starting at −0.0 gives the same value (x + −0.0 = x,
    // where 0.0 would only turn a −0.0 sum into 0.0) and the compiler drops the addition.
    let mut sums = [-0.0; C];
    if first < width && width - first >= N {
        for (sum, row) in sums.iter_mut().zip(rows) {
            let taps = &row[first..first + N];
            for k in 0..N {
                *sum += weight[k] * taps[k];
            }
        }
    } else {
        let last = width as isize - 1;
        let offset = if N == 4 { 1 } else { 0 };
        for (sum, row) in sums.iter_mut().zip(rows) {
            for (k, &w) in weight.iter().enumerate() {
                *sum += w * row[(base as isize + k as isize - offset).clamp(0, last) as usize];
            }
        }
    }
    sums
}

/// Consecutive pixels whose taps [`sample_row_taps`] applies at once.
const TAP_BLOCK: usize = 8;

/// The samples of `R` rows (of one length, at least the taps' width) at every pixel's taps,
/// into `outputs`: [`sample_rows`]' sums bit for bit. Where the taps of [`TAP_BLOCK`]
/// consecutive pixels are consecutive and inside the row (along most of a smooth backward
/// map), the block is sampled at once, which vectorises.
pub(crate) fn sample_row_taps<const N: usize, const R: usize>(
    taps: &RowTaps<N>,
    rows: [&[f32]; R],
    outputs: [&mut [f32]; R],
) {
    let width = outputs[0].len();
    let rows = rows.map(|row| &row[..width]);
    let mut outputs = outputs.map(|output| &mut output[..width]);
    let base = &taps.base[..width];
    let weights = taps.weights_of_row(width);
    // The first tap of a pixel is at `base − lead`.
    let lead = if N == 4 { 1 } else { 0 };
    let sample_one = |outputs: &mut [&mut [f32]; R], x: usize| {
        let weight: [f32; N] = std::array::from_fn(|k| weights[k][x]);
        let values = sample_rows(&rows, base[x], &weight);
        for (output, value) in outputs.iter_mut().zip(values) {
            output[x] = value;
        }
    };
    let blocks = width / TAP_BLOCK * TAP_BLOCK;
    for x in (0..blocks).step_by(TAP_BLOCK) {
        let block: &[u32; TAP_BLOCK] = base[x..x + TAP_BLOCK].try_into().expect("a block");
        let start = block[0] as usize;
        let consecutive = block.iter().enumerate().fold(true, |all, (i, &b)| all & (b as usize == start + i));
        if !(consecutive && start >= lead && start - lead + TAP_BLOCK + N - 1 <= width) {
            for x in x..x + TAP_BLOCK {
                sample_one(&mut outputs, x);
            }
            continue;
        }
        let first = start - lead;
        let block_weights: [&[f32; TAP_BLOCK]; N] =
            std::array::from_fn(|k| weights[k][x..x + TAP_BLOCK].try_into().expect("a block"));
        for (row, output) in rows.iter().zip(outputs.iter_mut()) {
            let span = &row[first..first + TAP_BLOCK + N - 1];
            // From −0.0 as `sample_rows` sums.
            let mut sums = [-0.0f32; TAP_BLOCK];
            for (k, weight) in block_weights.iter().enumerate() {
                let taps = &span[k..k + TAP_BLOCK];
                for i in 0..TAP_BLOCK {
                    sums[i] += weight[i] * taps[i];
                }
            }
            output[x..x + TAP_BLOCK].copy_from_slice(&sums);
        }
    }
    for x in blocks..width {
        sample_one(&mut outputs, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_sampling_is_exact_at_integers_and_clamps() {
        let row = [1.0, 3.0, 7.0];
        let linear = |s: f32| Taps::<2>::at(s, row.len()).apply(&row);
        assert_eq!(linear(1.0), 3.0);
        assert_eq!(linear(0.5), 2.0);
        assert_eq!(linear(-4.0), 1.0);
        assert_eq!(linear(1e9), 7.0);
        assert_eq!(Taps::<2>::at(0.0, 1).apply(&[5.0]), 5.0);
        // Cubic: interpolates, reproduces linear functions, sums to one.
        let ramp = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        for s in [1.0, 1.25, 2.5, 3.9] {
            let value = Taps::<4>::at(s, ramp.len()).apply(&ramp);
            assert!((value - s).abs() < 1e-5, "{s}: {value}");
        }
        assert_eq!(cubic_weights(0.0), [0.0, 1.0, 0.0, 0.0]);
    }

    /// The block sampler equals [`Taps::apply`] pixel by pixel (bit for bit, `Taps::apply`
    /// summing from +0.0 only turns a −0.0 into +0.0): blocks of consecutive taps, taps
    /// reaching past either row end, scattered and unknown sources, rows not a whole number
    /// of blocks.
    fn assert_block_sampling_equals_taps<const N: usize>() {
        for width in [1, 5, 8, 23, 64] {
            let rows: [Vec<f32>; 2] = [
                (0..width).map(|x| (x * x % 7) as f32 - 2.5).collect(),
                (0..width).map(|x| x as f32).collect(),
            ];
            let sources: Vec<f32> = (0..width)
                .map(|x| match x % 19 {
                    0 if x > 0 => f32::NAN,
                    11 => (x * 5 % width) as f32 + 0.3,
                    _ => x as f32 + 0.375 - if x > width / 2 { 1.0 } else { 0.0 },
                })
                .collect();
            let mut taps = RowTaps::<N>::new(width);
            taps.plan(&sources);
            let (mut first, mut second) = (vec![9.0; width], vec![9.0; width]);
            sample_row_taps(&taps, [&rows[0], &rows[1]], [&mut first, &mut second]);
            for (x, &source) in sources.iter().enumerate() {
                let at = Taps::<N>::at(if source.is_finite() { source } else { 0.0 }, width);
                for (row, got) in rows.iter().zip([first[x], second[x]]) {
                    let want = at.apply(row);
                    assert!(
                        got.to_bits() == want.to_bits() || (got == 0.0 && want == 0.0),
                        "N {N} width {width} x {x}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn block_sampling_equals_per_pixel_taps() {
        assert_block_sampling_equals_taps::<2>();
        assert_block_sampling_equals_taps::<4>();
    }
}
