//! The paper's "crudest stereo method": fixed-window SAD block matching, winner-takes-all,
//! left-right cross-check, hole filling with the farthest neighbouring depth, 3×3 median.
//!
//! [`block_match`] computes both disparity maps of a rectified pair in the crate's convention
//! (`d_l(x)` maps left pixel `x` to `x − d_l` in the right image, `d_r(x)` maps right pixel `x`
//! to `x + d_r` in the left image):
//!
//! 1. **Cost.** The sum of absolute differences over a square `window × window` around the
//!    pixel, summed over the colour channels (the first three; one- and two-channel images
//!    work too). Samples are scaled by `1 / max(1, peak)` (the peak is the largest sample of
//!    both images, so HDR frames keep their relative contrast) and quantised to 8 bits, so the
//!    sums are exact integers. Windows are clamped at the image borders (replicated edges).
//! 2. **Winner takes all** over the disparities `0 ..= max_disparity` (only those that keep
//!    the match inside the other image); ties go to the smaller disparity. Both maps come from
//!    the same aggregated costs: the cost of right pixel `x_r` at `d` is that of left pixel
//!    `x_r + d` at `d`.
//! 3. **Cross-check.** A disparity survives if the other map, at the pixel it points to,
//!    agrees within `cross_check_tolerance` pixels.
//! 4. **Hole filling** ([`fill_unknown_disparity`]): each rejected pixel takes the farthest
//!    (smallest) of the nearest surviving disparities on its left and on its right along the
//!    scanline: the paper's "highest depth".
//! 5. **3×3 median**, with replicated borders.
//!
//! [`match_pair`] runs a [`MatchMethod`]: this block matcher (`block`, the paper's, kept bit
//! for bit) or semi-global matching ([`sgm`](crate::sgm), the default) over the signed range
//! `min_disparity ..= max_disparity`; [`match_auto`] first estimates the range
//! ([`estimate_range`]). Both report [`MatchStats`] for the caller's warnings.
//!
//! Disparities are whole pixels. Aggregation uses running box sums (vertical column sums
//! updated row by row, then a horizontal running sum), so the cost does not grow with the
//! window; bands of rows run in parallel with rayon.

use rayon::prelude::*;

use crate::backward_map::fill_unknown_disparity;
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::param::ParamRange;
use crate::search_range::{
    DisparityRange, MIN_TEXTURED_FRACTION, RangeEstimate, estimate_range, textured_fraction, textured_pixels,
};
use crate::sgm::semi_global_match;

/// Parameters of [`block_match`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchParams {
    /// Side of the square SAD window (odd; the block method's only).
    pub window: usize,
    /// Smallest disparity searched, in pixels; may be negative (converged plates). The block
    /// method searches from 0 only.
    pub min_disparity: i32,
    /// Largest disparity searched, in pixels.
    pub max_disparity: usize,
    /// Left-right consistency tolerance, in pixels.
    pub cross_check_tolerance: f32,
}

impl MatchParams {
    /// The paper's settings: a 9×9 window, disparities 0 to 64 px, 1 px cross-check.
    pub const DEFAULT: Self =
        Self { window: 9, min_disparity: 0, max_disparity: 64, cross_check_tolerance: 1.0 };
    /// Valid window sides (odd values only).
    pub const WINDOW: ParamRange = ParamRange::new("window", 1.0, 31.0);
    /// Valid smallest disparities (also more than minus the image width, at most
    /// `max_disparity`).
    pub const MIN_DISPARITY: ParamRange =
        ParamRange::new("min_disparity", -(MAX_DISPARITY_LIMIT as f64), MAX_DISPARITY_LIMIT as f64);
    /// Valid largest disparities (also less than the image width).
    pub const MAX_DISPARITY: ParamRange = ParamRange::new("max_disparity", 0.0, MAX_DISPARITY_LIMIT as f64);
    /// Valid cross-check tolerances, in pixels.
    pub const CROSS_CHECK_TOLERANCE: ParamRange = ParamRange::new("cross_check_tolerance", 0.0, 64.0);

    /// Errors (naming the parameter) unless every field is in its range and the window is odd.
    pub fn validate(&self) -> Result<()> {
        Self::WINDOW.check(self.window as f64)?;
        if self.window.is_multiple_of(2) {
            return Err(CoreError::InvalidParameter {
                name: Self::WINDOW.name,
                value: self.window.to_string(),
                reason: "must be odd, so that the window has a centre pixel".into(),
            });
        }
        Self::MIN_DISPARITY.check(f64::from(self.min_disparity))?;
        Self::MAX_DISPARITY.check(self.max_disparity as f64)?;
        if i64::from(self.min_disparity) > self.max_disparity as i64 {
            return Err(CoreError::InvalidParameter {
                name: Self::MIN_DISPARITY.name,
                value: self.min_disparity.to_string(),
                reason: format!("must not exceed max_disparity ({})", self.max_disparity),
            });
        }
        Self::CROSS_CHECK_TOLERANCE.check_f32(self.cross_check_tolerance)
    }

    /// The searched range `min_disparity ..= max_disparity`.
    pub fn range(&self) -> DisparityRange {
        DisparityRange { min: self.min_disparity, max: self.max_disparity as i32 }
    }

    /// These parameters searching `range` instead.
    pub fn with_range(&self, range: DisparityRange) -> Self {
        Self { min_disparity: range.min, max_disparity: range.max.max(0) as usize, ..*self }
    }

    /// Errors unless the parameters fit an image of `width × height`.
    fn validate_for(&self, width: usize, height: usize) -> Result<()> {
        self.validate()?;
        if self.window > width.min(height) {
            return Err(CoreError::InvalidParameter {
                name: Self::WINDOW.name,
                value: self.window.to_string(),
                reason: format!("the window is larger than the {width}x{height} image"),
            });
        }
        if self.max_disparity >= width {
            return Err(CoreError::InvalidParameter {
                name: Self::MAX_DISPARITY.name,
                value: self.max_disparity.to_string(),
                reason: format!("must be less than the image width ({width})"),
            });
        }
        self.range().validate_for(width)
    }
}

impl Default for MatchParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The two disparity maps of a stereo pair, in the crate's convention.
#[derive(Debug, Clone, PartialEq)]
pub struct DisparityPair {
    /// `d_l`, on left-view pixels.
    pub left: Plane,
    /// `d_r`, on right-view pixels.
    pub right: Plane,
}

/// Which matcher [`match_pair`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatchMethod {
    /// The paper's SAD block matcher ([`block_match`]); disparities `0 ..= max_disparity`.
    Block,
    /// Semi-global matching on census costs ([`sgm`](crate::sgm)); a signed range.
    SemiGlobal,
}

impl MatchMethod {
    /// The default: `SemiGlobal`, the better of the two on the shared Middlebury scenes.
    pub const DEFAULT: Self = Self::SemiGlobal;
    /// Every method, in declaration order.
    pub const ALL: [Self; 2] = [Self::Block, Self::SemiGlobal];

    /// The name pipeline files and the CLI use (`block`, `sgm`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Block => "block",
            Self::SemiGlobal => "sgm",
        }
    }

    /// The method called `name`; errors (naming parameter `method`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("method", Self::ALL, Self::name, name)
    }
}

impl Default for MatchMethod {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// How a match went: what a caller should warn about.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchStats {
    /// Fraction of the textured left-view pixels (flat areas have no evidence of depth) whose
    /// disparity is on a limit of the searched range (that limit a real bound, not 0 of a range starting there; the semi-global method counts its
    /// winners before the left-right check, the block method its output): above [`MatchStats::LIMIT_WARNING`] the
    /// range is probably too narrow.
    pub at_range_limit: f64,
    /// The pair has (almost) no texture: the disparities are a finite guess.
    pub textureless: bool,
}

impl MatchStats {
    /// Fraction of disparities on a range limit above which a caller should warn.
    pub const LIMIT_WARNING: f64 = 0.01;

    /// Whether the range looks too narrow (see [`MatchStats::at_range_limit`]).
    pub fn range_too_narrow(&self) -> bool {
        self.at_range_limit > Self::LIMIT_WARNING
    }
}

/// A matched pair, the range that was searched, and how it went.
#[derive(Debug, Clone, PartialEq)]
pub struct Matched {
    /// Both disparity maps, complete and finite.
    pub pair: DisparityPair,
    /// The range searched.
    pub range: DisparityRange,
    /// Warnings for the caller.
    pub stats: MatchStats,
}

/// Matches a rectified pair with `method` over `params`' range.
pub fn match_pair(left: &Image, right: &Image, method: MatchMethod, params: &MatchParams) -> Result<Matched> {
    left.expect_same_shape("right image", right)?;
    let (width, height) = left.size();
    if width == 0 || height == 0 {
        return Err(CoreError::InvalidImage(format!("cannot match an empty {width}x{height} image")));
    }
    params.validate_for(width, height)?;
    let (pair, at_range_limit) = match method {
        MatchMethod::Block => {
            let pair = block_match(left, right, params)?;
            let at_range_limit = fraction_at_limits(&pair.left, params.range(), &textured_pixels(left));
            (pair, at_range_limit)
        }
        MatchMethod::SemiGlobal => {
            semi_global_match(left, right, params.range(), params.cross_check_tolerance)?
        }
    };
    let textureless = textured_fraction(left) < MIN_TEXTURED_FRACTION;
    let stats = MatchStats { at_range_limit, textureless };
    Ok(Matched { pair, range: params.range(), stats })
}

/// Estimates the range ([`estimate_range`]), then matches over it with `method` (the block
/// method searches `0 ..= max` of the estimate). Returns the estimate too.
pub fn match_auto(
    left: &Image,
    right: &Image,
    method: MatchMethod,
    params: &MatchParams,
) -> Result<(Matched, RangeEstimate)> {
    let estimate = estimate_range(left, right)?;
    let range = match method {
        MatchMethod::Block => DisparityRange { min: 0, max: estimate.range.max.max(0) },
        MatchMethod::SemiGlobal => estimate.range,
    };
    let mut matched = match_pair(left, right, method, &params.with_range(range))?;
    matched.stats.textureless |= estimate.textureless;
    Ok((matched, estimate))
}

/// Fraction of the textured pixels (`textured`, one flag a pixel) whose `disparity` is within
/// half a pixel of a limit of `range` (0 counts only when it is not the range's lower bound).
/// Flat areas (a sky, the black outside a data window) have no evidence of depth, and their
/// arbitrary winners would raise a false alarm.
pub(crate) fn fraction_at_limits(disparity: &Plane, range: DisparityRange, textured: &[bool]) -> f64 {
    let (low, high) = (range.min as f32, range.max as f32);
    let on_limit = |d: f32| (range.min != 0 && d <= low + 0.5) || d >= high - 0.5;
    let seen = disparity.data().iter().zip(textured).filter(|&(_, &textured)| textured);
    let (count, total) =
        seen.fold((0usize, 0usize), |(count, total), (&d, _)| (count + usize::from(on_limit(d)), total + 1));
    count as f64 / total.max(1) as f64
}

/// Largest `max_disparity`: disparities are packed into the low bits of the cost keys.
const MAX_DISPARITY_LIMIT: usize = (1 << DISPARITY_BITS) - 1;
const DISPARITY_BITS: u32 = 11;
/// Quantisation levels of a sample: 8 bits. With at most 3 channels and a 31×31 window, a
/// column sum fits `u16` and a window cost shifted by [`DISPARITY_BITS`] stays below
/// `0x7F80_0000`, the first non-finite `f32` bit pattern (see [`slide_and_keep_cheapest`]).
const LEVELS: f32 = 255.0;
const LARGEST_WINDOW_COST: u64 = 31 * 31 * 3 * LEVELS as u64;
const _: () = assert!(31 * 3 * (LEVELS as u64) <= u16::MAX as u64);
const _: () = assert!(
    (LARGEST_WINDOW_COST << DISPARITY_BITS) + MAX_DISPARITY_LIMIT as u64 + NORMAL as u64 <= 0x7F80_0000
);

/// Matches a rectified pair: both disparity maps, cross-checked, hole-filled and median
/// filtered (see the [module docs](self)). The images must share size and channel count and
/// hold only finite samples.
pub fn block_match(left: &Image, right: &Image, params: &MatchParams) -> Result<DisparityPair> {
    left.expect_same_shape("right image", right)?;
    let (width, height) = left.size();
    if width == 0 || height == 0 {
        return Err(CoreError::InvalidImage(format!("cannot match an empty {width}x{height} image")));
    }
    params.validate_for(width, height)?;
    if params.min_disparity != 0 {
        return Err(CoreError::InvalidParameter {
            name: MatchParams::MIN_DISPARITY.name,
            value: params.min_disparity.to_string(),
            reason: "the block method searches from 0: use the sgm method for a signed range".into(),
        });
    }
    let (raw_left, raw_right) = winner_takes_all(left, right, params)?;
    let tolerance = params.cross_check_tolerance.floor() as u16;
    let (mut checked_left, mut checked_right) = cross_check(&raw_left, &raw_right, width, tolerance);
    let to_plane = |disparity: Vec<u16>| {
        let filtered = median3x3(&fill_holes(disparity, width, height)?, width);
        Plane::from_vec(width, height, filtered.into_iter().map(f32::from).collect())
    };
    let (left, right) = rayon::join(
        || to_plane(std::mem::take(&mut checked_left)),
        || to_plane(std::mem::take(&mut checked_right)),
    );
    Ok(DisparityPair { left: left?, right: right? })
}

/// A disparity that the cross-check rejected.
const UNKNOWN: u16 = u16::MAX;

/// Fills the rejected disparities with the farthest neighbouring depth along the scanline
/// ([`fill_unknown_disparity`]); rows with no surviving disparity become 0, the farthest.
fn fill_holes(disparity: Vec<u16>, width: usize, height: usize) -> Result<Vec<u16>> {
    let with_nan =
        disparity.into_iter().map(|d| if d == UNKNOWN { f32::NAN } else { f32::from(d) }).collect();
    let filled = fill_unknown_disparity(&Plane::from_vec(width, height, with_nan)?);
    // Filled values are surviving disparities, so they convert back exactly; NaN (an empty
    // row) casts to 0.
    Ok(filled.data().iter().map(|&d| d as u16).collect())
}

/// Both images quantised to 8-bit levels, planar, the right one mirrored per row and padded
/// so that the right samples of all disparities at a left pixel are one contiguous slice.
struct Quantized {
    width: usize,
    padded: usize,
    /// `left[c][y * width + x]`.
    left: Vec<Vec<u16>>,
    /// `right_mirrored[c][y * padded + j]` = right sample at `x = width − 1 − j`, replicated
    /// beyond the left edge (`j ≥ width`).
    right_mirrored: Vec<Vec<u16>>,
}

impl Quantized {
    fn new(left: &Image, right: &Image, max_disparity: usize) -> Result<Self> {
        let channels = left.channels().min(3);
        let peak =
            peak_sample(left, "left image", channels)?.max(peak_sample(right, "right image", channels)?);
        let scale = LEVELS / peak.max(1.0);
        // Round half up by truncation (the value is not negative): no library call.
        let quantize = |v: f32| (v.max(0.0) * scale + 0.5).min(LEVELS) as u16;
        let (width, height) = left.size();
        let padded = width + max_disparity + 1;
        let left =
            (0..channels).map(|c| left.plane(c).data().par_iter().map(|&v| quantize(v)).collect()).collect();
        let right_mirrored = (0..channels)
            .map(|c| {
                let plane = right.plane(c);
                let mut mirrored = vec![0u16; padded * height];
                mirrored.par_chunks_exact_mut(padded).enumerate().for_each(|(y, out)| {
                    let row = plane.row(y);
                    let (inside, beyond) = out.split_at_mut(width);
                    for (sample, &v) in inside.iter_mut().zip(row.iter().rev()) {
                        *sample = quantize(v);
                    }
                    beyond.fill(quantize(row[0]));
                });
                mirrored
            })
            .collect();
        Ok(Self { width, padded, left, right_mirrored })
    }
}

/// The largest sample of the first `channels` planes; errors on a non-finite one.
pub(crate) fn peak_sample(image: &Image, what: &str, channels: usize) -> Result<f32> {
    let mut peak = 0.0f32;
    for c in 0..channels {
        let plane = image.plane(c);
        let finite_peak = plane
            .data()
            .par_iter()
            .try_fold(|| 0.0f32, |m, &v| if v.is_finite() { Some(m.max(v)) } else { None })
            .try_reduce(|| 0.0, |a, b| Some(a.max(b)));
        match finite_peak {
            Some(p) => peak = peak.max(p),
            None => {
                let index = plane.data().iter().position(|v| !v.is_finite()).unwrap_or(0);
                let (x, y) = (index % plane.width(), index / plane.width());
                return Err(CoreError::InvalidImage(format!(
                    "{what} has a non-finite sample ({}) at x={x}, y={y}, channel {c}",
                    plane.data()[index]
                )));
            }
        }
    }
    Ok(peak)
}

/// Raw winner-takes-all disparities of both views (whole pixels, no cross-check).
fn winner_takes_all(left: &Image, right: &Image, params: &MatchParams) -> Result<(Vec<u16>, Vec<u16>)> {
    let quantized = Quantized::new(left, right, params.max_disparity)?;
    let (width, height) = left.size();
    let band = height.div_ceil(4 * rayon::current_num_threads()).max(16);
    let mut disparity_left = vec![0u16; width * height];
    let mut disparity_right = vec![0u16; width * height];
    disparity_left
        .par_chunks_mut(band * width)
        .zip(disparity_right.par_chunks_mut(band * width))
        .enumerate()
        .for_each(|(index, (out_left, out_right))| {
            let matcher = BandMatcher::new(&quantized, height, params);
            match quantized.left.len() {
                1 => matcher.run::<1>(index * band, out_left, out_right),
                2 => matcher.run::<2>(index * band, out_left, out_right),
                _ => matcher.run::<3>(index * band, out_left, out_right),
            }
        });
    Ok((disparity_left, disparity_right))
}

/// Matches one band of rows with its own column sums.
struct BandMatcher<'a> {
    quantized: &'a Quantized,
    height: usize,
    radius: usize,
    /// Candidate disparities `0 ..= max_disparity`.
    candidates: usize,
}

impl<'a> BandMatcher<'a> {
    fn new(quantized: &'a Quantized, height: usize, params: &MatchParams) -> Self {
        Self { quantized, height, radius: params.window / 2, candidates: params.max_disparity + 1 }
    }

    /// Row `y + offset`, clamped into the image.
    fn clamp_row(&self, y: usize, offset: isize) -> usize {
        y.saturating_add_signed(offset).min(self.height - 1)
    }

    /// Fills `out_left`/`out_right` (whole rows from `first_row`) with raw disparities.
    fn run<const N: usize>(&self, first_row: usize, out_left: &mut [u16], out_right: &mut [u16]) {
        let width = self.quantized.width;
        let radius = self.radius as isize;
        // column_sums[x * candidates + d]: SAD of column x over the window's rows, at d.
        let mut column_sums = vec![0u16; width * self.candidates];
        for offset in -radius..=radius {
            self.update_column_sums::<N>(&mut column_sums, self.clamp_row(first_row, offset), None);
        }
        let mut window_costs = vec![0i32; self.candidates];
        let mut best_right = vec![f32::MAX; width];
        let rows = out_left.chunks_exact_mut(width).zip(out_right.chunks_exact_mut(width));
        for (row_index, (row_left, row_right)) in rows.enumerate() {
            let y = first_row + row_index;
            if row_index > 0 {
                let (entering, leaving) = (self.clamp_row(y, radius), self.clamp_row(y, -radius - 1));
                self.update_column_sums::<N>(&mut column_sums, entering, Some(leaving));
            }
            self.match_row(&column_sums, &mut window_costs, &mut best_right, row_left, row_right);
        }
    }

    /// Adds the pixel costs of row `entering` to the column sums, and subtracts those of
    /// `leaving`. Arithmetic wraps: every true column sum fits `u16`, so the result is exact.
    fn update_column_sums<const N: usize>(&self, sums: &mut [u16], entering: usize, leaving: Option<usize>) {
        let q = self.quantized;
        let (width, n) = (q.width, self.candidates);
        let left_row =
            |y: usize| -> [&[u16]; N] { std::array::from_fn(|c| &q.left[c][y * width..(y + 1) * width]) };
        let right_row = |y: usize| -> [&[u16]; N] {
            std::array::from_fn(|c| &q.right_mirrored[c][y * q.padded..(y + 1) * q.padded])
        };
        let (left_in, right_in) = (left_row(entering), right_row(entering));
        let leaving = leaving.map(|y| (left_row(y), right_row(y)));
        for (x, column) in sums.chunks_exact_mut(n).enumerate() {
            // Right samples at x − d for d = 0..n, contiguous in the mirrored row.
            let start = width - 1 - x;
            let l_in: [u16; N] = std::array::from_fn(|c| left_in[c][x]);
            let r_in: [&[u16]; N] = std::array::from_fn(|c| &right_in[c][start..start + n]);
            match leaving {
                None => add_pixel_costs::<N>(column, l_in, r_in),
                Some((left_out, right_out)) => {
                    let l_out: [u16; N] = std::array::from_fn(|c| left_out[c][x]);
                    let r_out: [&[u16]; N] = std::array::from_fn(|c| &right_out[c][start..start + n]);
                    replace_pixel_costs::<N>(column, l_in, r_in, l_out, r_out);
                }
            }
        }
    }

    /// Winner-takes-all for one row: runs the horizontal box sum over the column sums and
    /// keeps, per left pixel and per right pixel, the cheapest disparity.
    fn match_row(
        &self,
        column_sums: &[u16],
        window_costs: &mut [i32],
        best_right: &mut [f32],
        row_left: &mut [u16],
        row_right: &mut [u16],
    ) {
        let (width, n) = (self.quantized.width, self.candidates);
        let column = |x: isize| {
            let x = x.clamp(0, width as isize - 1) as usize;
            &column_sums[x * n..(x + 1) * n]
        };
        let radius = self.radius as isize;
        window_costs.fill(0);
        for offset in -radius..=radius {
            for (cost, &sum) in window_costs.iter_mut().zip(column(offset)) {
                *cost += i32::from(sum);
            }
        }
        best_right.fill(f32::MAX);
        let mask = (1u32 << DISPARITY_BITS) - 1;
        for (x, out) in row_left.iter_mut().enumerate() {
            // At x = 0 the window is already in place: entering and leaving cancel.
            let (entering, leaving) = if x == 0 {
                (column(0), column(0))
            } else {
                (column(x as isize + radius), column(x as isize - radius - 1))
            };
            // Only disparities that keep the match inside the right image: x − d ≥ 0.
            let usable = n.min(x + 1);
            slide_window(&mut window_costs[usable..], &entering[usable..], &leaving[usable..]);
            let start = width - 1 - x;
            let best = slide_and_keep_cheapest(
                &mut window_costs[..usable],
                &entering[..usable],
                &leaving[..usable],
                &mut best_right[start..start + usable],
            );
            *out = (best & mask) as u16;
        }
        for (x, out) in row_right.iter_mut().enumerate() {
            *out = ((best_right[width - 1 - x].to_bits() - NORMAL) & mask) as u16;
        }
    }
}

/// `column[d] += Σ_c |l[c] − r[c][d]|`.
fn add_pixel_costs<const N: usize>(column: &mut [u16], l: [u16; N], r: [&[u16]; N]) {
    let r: [&[u16]; N] = std::array::from_fn(|c| &r[c][..column.len()]);
    for (d, sum) in column.iter_mut().enumerate() {
        let mut cost = 0u16;
        for c in 0..N {
            cost = cost.wrapping_add(l[c].abs_diff(r[c][d]));
        }
        *sum = sum.wrapping_add(cost);
    }
}

/// `column[d] += Σ_c |l_in[c] − r_in[c][d]| − Σ_c |l_out[c] − r_out[c][d]|`, wrapping.
fn replace_pixel_costs<const N: usize>(
    column: &mut [u16],
    l_in: [u16; N],
    r_in: [&[u16]; N],
    l_out: [u16; N],
    r_out: [&[u16]; N],
) {
    let len = column.len();
    let r_in: [&[u16]; N] = std::array::from_fn(|c| &r_in[c][..len]);
    let r_out: [&[u16]; N] = std::array::from_fn(|c| &r_out[c][..len]);
    for (d, sum) in column.iter_mut().enumerate() {
        let mut delta = 0u16;
        for c in 0..N {
            delta =
                delta.wrapping_add(l_in[c].abs_diff(r_in[c][d])).wrapping_sub(l_out[c].abs_diff(r_out[c][d]));
        }
        *sum = sum.wrapping_add(delta);
    }
}

/// Moves the horizontal box one pixel right: adds the entering column sums, removes the
/// leaving ones.
fn slide_window(window_costs: &mut [i32], entering: &[u16], leaving: &[u16]) {
    let (entering, leaving) = (&entering[..window_costs.len()], &leaving[..window_costs.len()]);
    for ((cost, &add), &remove) in window_costs.iter_mut().zip(entering).zip(leaving) {
        *cost += i32::from(add) - i32::from(remove);
    }
}

/// Added to every key so that it is a normal float (subnormal operands are slow).
const NORMAL: u32 = 0x0080_0000;
/// Lanes of the explicit minimum accumulator in [`slide_and_keep_cheapest`].
const LANES: usize = 8;

/// Slides the horizontal box one pixel (as [`slide_window`]), then packs each cost with its
/// disparity into a key, `cost << DISPARITY_BITS | d`, so that the smallest key is the
/// cheapest disparity (ties to the smaller one). Keeps the element-wise minimum key in
/// `best_right` (the right pixels `x − d`, mirrored) and returns the minimum key.
///
/// Keys are handled as `f32` bit patterns: non-negative integers below `0x7F80_0000` order
/// exactly like the finite floats they encode, and `if a < b { a } else { b }` on floats is a
/// single SIMD instruction on every x86-64, where the integer minimum is not.
fn slide_and_keep_cheapest(
    window_costs: &mut [i32],
    entering: &[u16],
    leaving: &[u16],
    best_right: &mut [f32],
) -> u32 {
    let n = window_costs.len();
    let (entering, leaving, best_right) = (&entering[..n], &leaving[..n], &mut best_right[..n]);
    let key = |cost: i32, d: usize| f32::from_bits(((cost << DISPARITY_BITS) | d as i32) as u32 + NORMAL);
    let min = |a: f32, b: f32| if a < b { a } else { b };
    let step =
        |costs: &mut [i32], add: &[u16], remove: &[u16], right: &mut [f32], best: &mut [f32], base: usize| {
            for lane in 0..costs.len() {
                let cost = costs[lane] + i32::from(add[lane]) - i32::from(remove[lane]);
                costs[lane] = cost;
                let k = key(cost, base + lane);
                best[lane] = min(best[lane], k);
                right[lane] = min(right[lane], k);
            }
        };
    let full = n - n % LANES;
    let mut lanes = [f32::MAX; LANES];
    let chunks = window_costs[..full]
        .chunks_exact_mut(LANES)
        .zip(entering[..full].chunks_exact(LANES))
        .zip(leaving[..full].chunks_exact(LANES))
        .zip(best_right[..full].chunks_exact_mut(LANES));
    for (index, (((costs, add), remove), right)) in chunks.enumerate() {
        let costs: &mut [i32; LANES] = costs.try_into().expect("chunk of LANES");
        let add: &[u16; LANES] = add.try_into().expect("chunk of LANES");
        let remove: &[u16; LANES] = remove.try_into().expect("chunk of LANES");
        let right: &mut [f32; LANES] = right.try_into().expect("chunk of LANES");
        step(costs, add, remove, right, &mut lanes, index * LANES);
    }
    let mut tail = [f32::MAX; LANES];
    let rest = n - full;
    step(
        &mut window_costs[full..],
        &entering[full..],
        &leaving[full..],
        &mut best_right[full..],
        &mut tail[..rest],
        full,
    );
    let best = lanes.into_iter().chain(tail).fold(f32::MAX, min);
    best.to_bits() - NORMAL
}

/// Left-right consistency: a disparity survives (else [`UNKNOWN`]) when the other map, at the
/// pixel it points to, agrees within `tolerance`.
fn cross_check(left: &[u16], right: &[u16], width: usize, tolerance: u16) -> (Vec<u16>, Vec<u16>) {
    let check = |own: &[u16], other: &[u16], towards_left: bool| {
        let mut out = own.to_vec();
        out.par_chunks_mut(width).zip(other.par_chunks(width)).for_each(|(row, other_row)| {
            for (x, d) in row.iter_mut().enumerate() {
                let target =
                    if towards_left { x.checked_sub(usize::from(*d)) } else { Some(x + usize::from(*d)) };
                let agrees =
                    target.and_then(|t| other_row.get(t)).is_some_and(|o| o.abs_diff(*d) <= tolerance);
                if !agrees {
                    *d = UNKNOWN;
                }
            }
        });
        out
    };
    rayon::join(|| check(left, right, true), || check(right, left, false))
}

/// 3×3 median filter with replicated borders, on row-major samples. Each 3-sample column is
/// sorted once; the median of nine is the median of (largest low, median of middles,
/// smallest high).
fn median3x3(data: &[u16], width: usize) -> Vec<u16> {
    let mut out = vec![0u16; data.len()];
    if width == 0 {
        return out;
    }
    let height = data.len() / width;
    let row = |y: usize| &data[y * width..(y + 1) * width];
    out.par_chunks_mut(width).enumerate().for_each(|(y, out_row)| {
        let (above, here, below) = (row(y.saturating_sub(1)), row(y), row((y + 1).min(height - 1)));
        let columns: Vec<[u16; 3]> =
            above.iter().zip(here).zip(below).map(|((&a, &b), &c)| sort3(a, b, c)).collect();
        for (x, out) in out_row.iter_mut().enumerate() {
            let (a, b, c) = (columns[x.saturating_sub(1)], columns[x], columns[(x + 1).min(width - 1)]);
            let low = a[0].max(b[0]).max(c[0]);
            let high = a[2].min(b[2]).min(c[2]);
            *out = median3(low, median3(a[1], b[1], c[1]), high);
        }
    });
    out
}

fn sort3(a: u16, b: u16, c: u16) -> [u16; 3] {
    let (a, b) = (a.min(b), a.max(b));
    let (b, c) = (b.min(c), b.max(c));
    let (a, b) = (a.min(b), a.max(b));
    [a, b, c]
}

fn median3(a: u16, b: u16, c: u16) -> u16 {
    a.min(b).max(a.max(b).min(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_textured_pixels_count_towards_the_range_limit() {
        let range = DisparityRange { min: -8, max: 8 };
        // Four pixels on the upper limit, two inside; only the first three are textured.
        let disparity = Plane::from_vec(6, 1, vec![8.0, 8.0, 0.0, 8.0, 8.0, 3.0]).unwrap();
        let textured = [true, true, true, false, false, false];
        assert!((fraction_at_limits(&disparity, range, &textured) - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(fraction_at_limits(&disparity, range, &[false; 6]), 0.0);
    }

    #[test]
    fn holes_take_the_farther_neighbour_and_empty_rows_the_farthest_depth() {
        let u = UNKNOWN;
        let filled = fill_holes(vec![u, 5, u, u, 2, u, 7, u, u, u, u, u, u, u, u, u], 8, 2).unwrap();
        assert_eq!(filled, [5, 5, 2, 2, 2, 2, 7, 7, 0, 0, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn median_removes_isolated_outliers_and_keeps_edges() {
        let step: Vec<u16> = (0..30).map(|i| if i % 6 < 3 { 1 } else { 4 }).collect();
        let mut noisy = step.clone();
        noisy[2 * 6 + 1] = 90;
        assert_eq!(median3x3(&noisy, 6), step);
    }

    #[test]
    fn median_of_nine_matches_sorting() {
        let values: Vec<u16> = (0..49).map(|i| ((i * 37) % 23) as u16).collect();
        let filtered = median3x3(&values, 7);
        for y in 1..6 {
            for x in 1..6 {
                let mut window: Vec<u16> =
                    (0..9).map(|k| values[(y + k / 3 - 1) * 7 + x + k % 3 - 1]).collect();
                window.sort_unstable();
                assert_eq!(filtered[y * 7 + x], window[4], "at {x},{y}");
            }
        }
    }

    #[test]
    fn cross_check_rejects_inconsistent_pixels() {
        let (l, r) = cross_check(&[0, 1, 1, 3], &[1, 1, 0, 0], 4, 0);
        // left x=0, d=0 → right x=0 holds 1: rejected. left x=2, d=1 → right x=1 holds 1: kept.
        assert_eq!(l, [UNKNOWN, 1, 1, UNKNOWN]);
        // right x=0, d=1 → left x=1 holds 1: kept. right x=2, d=0 → left x=2 holds 1: rejected.
        assert_eq!(r, [1, 1, UNKNOWN, UNKNOWN]);
    }

    #[test]
    fn finds_a_constant_shift_exactly() {
        let texture = |x: i64, y: i64| (((x * 7919 + y * 104729) % 97) as f32) / 97.0;
        let shift = 5;
        let left = Image::from_fn(40, 24, 1, |_, x, y| texture(x as i64, y as i64));
        let right = Image::from_fn(40, 24, 1, |_, x, y| texture(x as i64 + shift, y as i64));
        let params = MatchParams { window: 5, max_disparity: 12, ..MatchParams::DEFAULT };
        let pair = block_match(&left, &right, &params).unwrap();
        for y in 0..24 {
            for x in shift as usize + 3..37 {
                assert_eq!(pair.left.get(x, y), shift as f32, "left at {x},{y}");
            }
            for x in 2..30 {
                assert_eq!(pair.right.get(x, y), shift as f32, "right at {x},{y}");
            }
        }
    }

    /// A textured pair whose right view is the left one moved by `disparity`: left pixel `x`
    /// is right pixel `x − disparity`. The texture continues beyond the frame.
    fn shifted_pair(width: usize, height: usize, disparity: i64) -> (Image, Image) {
        (crate::sgm::shifted_view(width, height, 0), crate::sgm::shifted_view(width, height, disparity))
    }

    #[test]
    fn translating_the_right_view_by_s_changes_every_disparity_by_minus_s() {
        let (left, right) = shifted_pair(160, 32, 5);
        let params = MatchParams { min_disparity: -50, max_disparity: 50, ..MatchParams::DEFAULT };
        let base = match_pair(&left, &right, MatchMethod::SemiGlobal, &params).unwrap().pair;
        for s in [-40i64, 40] {
            // Translated right by s: right'(x) = right(x − s), the texture moved by 5 − s.
            let (_, translated) = shifted_pair(160, 32, 5 - s);
            let moved = match_pair(&left, &translated, MatchMethod::SemiGlobal, &params).unwrap().pair;
            for y in 0..32 {
                // Pixels both pairs measure (not filled from the interior), whose census
                // windows stay inside both views.
                for x in 49..121 {
                    let (before, after) = (base.left.get(x, y), moved.left.get(x, y));
                    assert!(
                        (after - (before - s as f32)).abs() < 0.05,
                        "s={s} at {x},{y}: {before} → {after}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_block_method_searches_from_zero_only() {
        let (left, right) = shifted_pair(40, 16, 3);
        let params = MatchParams { min_disparity: -4, max_disparity: 8, ..MatchParams::DEFAULT };
        let err = match_pair(&left, &right, MatchMethod::Block, &params).unwrap_err();
        assert!(matches!(err, CoreError::InvalidParameter { name: "min_disparity", .. }), "{err}");
    }

    #[test]
    fn a_signed_range_must_be_ordered_and_fit_the_image() {
        let (left, right) = shifted_pair(40, 16, 3);
        let name_of = |min_disparity, max_disparity| {
            let params = MatchParams { min_disparity, max_disparity, ..MatchParams::DEFAULT };
            match match_pair(&left, &right, MatchMethod::SemiGlobal, &params).unwrap_err() {
                CoreError::InvalidParameter { name, .. } => name,
                other => panic!("{other}"),
            }
        };
        assert_eq!(name_of(9, 8), "min_disparity");
        assert_eq!(name_of(-40, 8), "min_disparity");
        assert_eq!(name_of(-20, 20), "max_disparity");
        assert!(MatchParams { min_disparity: 9, ..MatchParams::DEFAULT }.validate().is_ok());
        assert!(MatchParams { min_disparity: 65, ..MatchParams::DEFAULT }.validate().is_err());
    }

    #[test]
    fn the_automatic_range_covers_the_scene_and_follows_a_translation() {
        let scene = crate::scene::SyntheticScene::new(480, 270).unwrap();
        let truth = scene.disparity_left();
        let known = || truth.data().iter().copied();
        let (low, high) = (known().fold(f32::MAX, f32::min), known().fold(f32::MIN, f32::max));
        for shift in [0i32, -60, 30] {
            let right = scene.right();
            let (width, height) = right.size();
            let moved = Image::from_fn(width, height, 3, |c, x, y| {
                right.plane(c).get((x as i64 - i64::from(shift)).clamp(0, width as i64 - 1) as usize, y)
            });
            let estimate = estimate_range(&scene.left(), &moved).unwrap();
            let (min, max) = (estimate.range.min as f32, estimate.range.max as f32);
            let (true_min, true_max) = (low - shift as f32, high - shift as f32);
            assert!(
                min <= true_min && max >= true_max,
                "shift {shift}: {min}..={max} misses {true_min}..={true_max}"
            );
            assert!(max - min <= 1.6 * (true_max - true_min) + 16.0, "shift {shift}: {min}..={max} too wide");
            assert!(!estimate.textureless);
        }
    }

    #[test]
    fn a_pair_without_texture_is_flagged_and_finite() {
        let flat = Image::from_fn(64, 32, 3, |c, _, _| 0.2 + 0.1 * c as f32);
        let (matched, estimate) =
            match_auto(&flat, &flat, MatchMethod::SemiGlobal, &MatchParams::DEFAULT).unwrap();
        assert!(estimate.textureless && matched.stats.textureless);
        for map in [&matched.pair.left, &matched.pair.right] {
            assert!(map.data().iter().all(|d| d.is_finite()));
        }
    }

    #[test]
    fn winners_on_a_range_limit_are_counted() {
        let (left, right) = shifted_pair(64, 24, 12);
        let narrow = MatchParams { min_disparity: 0, max_disparity: 6, ..MatchParams::DEFAULT };
        let stats = match_pair(&left, &right, MatchMethod::SemiGlobal, &narrow).unwrap().stats;
        assert!(stats.range_too_narrow(), "{stats:?}");
        let wide = MatchParams { min_disparity: 0, max_disparity: 20, ..MatchParams::DEFAULT };
        let stats = match_pair(&left, &right, MatchMethod::SemiGlobal, &wide).unwrap().stats;
        assert!(!stats.range_too_narrow() && !stats.textureless, "{stats:?}");
    }

    #[test]
    fn validate_names_each_parameter() {
        let name_of = |p: MatchParams| match p.validate().unwrap_err() {
            CoreError::InvalidParameter { name, .. } => name,
            other => panic!("{other}"),
        };
        assert_eq!(name_of(MatchParams { window: 8, ..MatchParams::DEFAULT }), "window");
        assert_eq!(name_of(MatchParams { window: 33, ..MatchParams::DEFAULT }), "window");
        assert_eq!(name_of(MatchParams { max_disparity: 5000, ..MatchParams::DEFAULT }), "max_disparity");
        assert_eq!(
            name_of(MatchParams { cross_check_tolerance: f32::NAN, ..MatchParams::DEFAULT }),
            "cross_check_tolerance"
        );
        assert!(MatchParams::DEFAULT.validate().is_ok());
    }
}
