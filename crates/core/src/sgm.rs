//! Semi-global matching (method `sgm`): census costs, five aggregation paths in one downward
//! pass, whole-pixel winners, a left-right check, and holes filled along the scanline.
//!
//! 1. **Cost.** A 7×7 census transform of each view's grey level (the mean of the first three
//!    channels, scaled by the pair's peak): 48 bits saying which neighbours are darker than the
//!    centre. The cost of a candidate is the Hamming distance of the two codes: it depends on
//!    the order of the samples only, so exposure and colour differences between the cameras
//!    do not move it.
//! 2. **Signed range, in-image candidates only.** Disparities `min ..= max` (either may be
//!    negative: converged plates). A left pixel `x` only considers the `d` with
//!    `0 ≤ x − d < width`; a pixel with none is unknown. A winner on the edge of the
//!    in-image candidates (its match is the first or last column of the other view) is no
//!    evidence either — the true match may lie outside — so it is unknown too.
//! 3. **Aggregation.** Hirschmüller's recurrence `L(p,d) = C(p,d) + min(L(p−r,d),
//!    L(p−r,d±1) + P1, min L(p−r) + P2) − min L(p−r)` along five directions that a single
//!    top-to-bottom pass can follow (left→right, right→left, down, and the two down
//!    diagonals). Only the previous row of each path is kept: the cost volume is never whole
//!    in memory. `P2` is lowered across intensity edges so depth may jump there. Bands of rows
//!    run in parallel; each band starts [`WARM_UP_ROWS`] above its first row so that its
//!    vertical paths have history.
//! 4. **Winners.** Per left pixel and per right pixel (the right view's costs are the left
//!    view's, read along the diagonal `x_l = x_r + d`), the cheapest candidate (a parabola's
//!    sub-pixel position measured worse before the weighted-median refinement).
//! 5. **Left-right check** within the tolerance, then unknown pixels are filled from the same
//!    scanline ([`fill_unknown_disparity`]): inside the frame with the farther neighbour (an
//!    occluded pixel belongs to the background), at a frame border with the only neighbour
//!    there is, the interior surface that the border continues.
//!
//! **How it runs.** Bands of rows in parallel, two passes along each row: left to right, the
//! three downward paths and the left→right one, summed as they go; right to left, the
//! right→left path completes each pixel's sums, whose winner is taken at once, and each
//! right pixel keeps the least `cost << 16 | candidate` key offered to it (the first cheapest
//! candidate, as a scan of its diagonal would find). A row's costs read the right view's
//! census codes mirrored, so a pixel's candidates are one contiguous slice; census codes are
//! built one comparison at a time over whole rows. Rows above a band's first carry only the
//! downward paths. `sgm/reference.rs` keeps the first implementation; tests check the two
//! agree bit for bit. `cargo bench --bench pipeline -- default_match_refine` measures it.
//!
//! Views wider than [`FULL_RESOLUTION_WIDTH`] (HD and beyond) are matched at half size over
//! half the range and the doubled disparities upsampled: an eighth of the work, for detail the
//! full-resolution refinement restores at depth edges (measured on the Middlebury scenes
//! forced through that path, 0.7 dB lower; at HD each half-size pixel still sees 960 columns).

use rayon::prelude::*;

use crate::backward_map::fill_unknown_disparity;
use crate::error::Result;
use crate::image::{Image, Plane};
use crate::matcher::{DisparityPair, fraction_at_limits, peak_sample};
use crate::refine::cross_check_within;
use crate::search_range::{DisparityRange, downsample, textured_pixels};

#[cfg(test)]
mod reference;

/// Aggregated costs: signed 16 bits (they stay below 5 × ([`CENSUS_BITS`] + [`P2`])), whose
/// minimum is a SIMD instruction on every x86-64.
type Cost = i16;

/// Census window radius: a 7×7 window, 48 comparisons.
const CENSUS_RADIUS: usize = 3;
/// The largest census cost, also the cost of a candidate outside the other image.
const CENSUS_BITS: Cost = ((2 * CENSUS_RADIUS + 1) * (2 * CENSUS_RADIUS + 1) - 1) as Cost;
/// Penalty of a ±1 px disparity change between neighbours.
const P1: Cost = 5;
/// Penalty of a larger disparity change between neighbours of similar grey level. With
/// [`P1`] and [`P2_AT_EDGE`], measured over the 22 shared scenes against 8/96/32 (34.60 dB),
/// 10/120/40 (34.57), 6/80/24 (34.62), 4/48/12 (34.57): 34.65 dB.
const P2: Cost = 64;
/// Penalty of a larger change across an intensity edge (grey step above [`EDGE_STEP`]).
const P2_AT_EDGE: Cost = 16;
/// Grey step (of 255 levels) above which neighbours count as across an intensity edge.
const EDGE_STEP: f32 = 12.0;
/// How the matched disparities' winners are picked: no uniqueness test, whole pixels. Both
/// measured best before the weighted-median refinement, at full and at half resolution
/// (whole-pixel maps also take the refinement's fast histogram path).
const MATCH_WINNERS: Winners = Winners { uniqueness: 0.0, subpixel: false };
/// Widest view matched at full resolution: wider pairs (HD and beyond) are matched at half
/// resolution over half the range, and the doubled disparities upsampled; the refinement
/// then works at full resolution.
pub const FULL_RESOLUTION_WIDTH: usize = 1280;

/// How winners are picked from the aggregated costs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Winners {
    /// A winner must be cheaper than every candidate more than 1 px away by this fraction
    /// of its cost (0: no uniqueness test).
    pub uniqueness: f32,
    /// Whether winners are refined to sub-pixel positions by a parabola.
    pub subpixel: bool,
}
/// Rows each band aggregates before its first output row.
pub const WARM_UP_ROWS: usize = 24;
/// Output rows of a band. Fixed, not derived from the thread count, so that a result does
/// not depend on how many workers computed it (a farm's chunks and a whole run agree).
pub const BAND_ROWS: usize = 96;

/// Cross-checked disparities of both views, NaN where unknown (see the [module docs](self)).
/// Winners that fail the uniqueness test of `winners` are unknown too.
/// The images must share shape and hold finite samples; `range` must fit the width.
pub(crate) fn checked_disparities(
    left: &Image,
    right: &Image,
    range: DisparityRange,
    tolerance: f32,
    winners: Winners,
) -> Result<Checked> {
    let matcher = Matcher {
        census,
        match_band: |views: &Views, first_row, out_left: &mut [f32], out_right: &mut [f32]| {
            views.match_band(first_row, out_left, out_right)
        },
    };
    checked_with(left, right, range, tolerance, winners, &matcher)
}

/// The parts of [`checked_disparities`] that `sgm/reference.rs` keeps as first written.
pub(crate) struct Matcher<F> {
    /// The census codes of a grey image.
    pub census: fn(&[f32], usize, usize) -> Vec<u64>,
    /// Matches a band of rows from its first row into raw disparities.
    pub match_band: F,
}

/// [`checked_disparities`] by `matcher`'s census and bands.
pub(crate) fn checked_with<F>(
    left: &Image,
    right: &Image,
    range: DisparityRange,
    tolerance: f32,
    winners: Winners,
    matcher: &Matcher<F>,
) -> Result<Checked>
where
    F: Fn(&Views, usize, &mut [f32], &mut [f32]) + Sync,
{
    let channels = left.channels().min(3);
    let peak = peak_sample(left, "left image", channels)?.max(peak_sample(right, "right image", channels)?);
    let (width, height) = left.size();
    let (grey_left, grey_right) = rayon::join(|| grey(left, peak), || grey(right, peak));
    let census = matcher.census;
    let (census_left, census_right) =
        rayon::join(|| census(&grey_left, width, height), || census(&grey_right, width, height));
    let views = Views {
        width,
        range,
        winners,
        grey: &grey_left,
        census_left: &census_left,
        census_right: &census_right,
    };
    let textured = textured_pixels(left);
    let band = BAND_ROWS;
    let mut raw_left = vec![f32::NAN; width * height];
    let mut raw_right = vec![f32::NAN; width * height];
    raw_left.par_chunks_mut(band * width).zip(raw_right.par_chunks_mut(band * width)).enumerate().for_each(
        |(index, (out_left, out_right))| (matcher.match_band)(&views, index * band, out_left, out_right),
    );
    let raw_left = Plane::from_vec(width, height, raw_left)?;
    let raw_right = Plane::from_vec(width, height, raw_right)?;
    let (mut left, mut right) = rayon::join(
        || cross_check_within(&raw_left, &raw_right, -1.0, tolerance),
        || cross_check_within(&raw_right, &raw_left, 1.0, tolerance),
    );
    rayon::join(|| forget_unseen_borders(&mut left, -1.0), || forget_unseen_borders(&mut right, 1.0));
    let at_range_limit = fraction_at_limits(&raw_left, range, &textured);
    Ok(Checked { left, right, at_range_limit })
}

/// Marks unknown, per row, the frame-border pixels that the other camera does not see: going
/// from the middle of the row towards a border, once the surface seen so far (the last known
/// disparity `s`) would match outside the other view (`x + sign·s` off the row), that pixel
/// and every one beyond it. Their winners were forced onto in-image candidates; filling
/// continues the surface instead.
fn forget_unseen_borders(map: &mut Plane, sign: f32) {
    let width = map.width();
    map.data_mut().par_chunks_mut(width.max(1)).for_each(|row| {
        let last = width as f32 - 1.0;
        let outside = |x: usize, s: f32| !(0.0..=last).contains(&(x as f32 + sign * s));
        for towards_left in [true, false] {
            let mut surface: Option<f32> = None;
            let mut order: Box<dyn Iterator<Item = usize>> =
                if towards_left { Box::new((0..width / 2).rev()) } else { Box::new(width / 2..width) };
            let cut = order.find(|&x| {
                if surface.is_some_and(|s| outside(x, s)) {
                    return true;
                }
                if row[x].is_finite() {
                    surface = Some(row[x]);
                }
                false
            });
            match (cut, towards_left) {
                (Some(x), true) => row[..=x].fill(f32::NAN),
                (Some(x), false) => row[x..].fill(f32::NAN),
                (None, _) => {}
            }
        }
    });
}

/// The output of [`checked_disparities`].
pub(crate) struct Checked {
    /// Left-view disparities, NaN where unknown.
    pub left: Plane,
    /// Right-view disparities, NaN where unknown.
    pub right: Plane,
    /// Fraction of the left view's winners, before the check, on a limit of the range.
    pub at_range_limit: f64,
}

/// Both disparity maps of a rectified pair, complete and finite (see the [module docs](self)),
/// and the fraction of winners on a limit of the range.
pub(crate) fn semi_global_match(
    left: &Image,
    right: &Image,
    range: DisparityRange,
    tolerance: f32,
) -> Result<(DisparityPair, f64)> {
    let checked = if left.width() > FULL_RESOLUTION_WIDTH {
        half_resolution_checked(left, right, range, tolerance)?
    } else {
        checked_disparities(left, right, range, tolerance, MATCH_WINNERS)?
    };
    let fallback = range.clamp(0.0);
    let complete = |checked: &Plane| {
        let mut filled = fill_unknown_disparity(checked);
        // Rows where nothing survived (no texture at all): the range's disparity nearest 0.
        filled.data_mut().iter_mut().filter(|d| !d.is_finite()).for_each(|d| *d = fallback);
        filled
    };
    let (left, right) = rayon::join(|| complete(&checked.left), || complete(&checked.right));
    Ok((DisparityPair { left, right }, checked.at_range_limit))
}

/// [`checked_disparities`] of the pair box-averaged to half size, over half the range
/// (widened outwards to whole pixels), doubled and upsampled to full size (each half-size
/// pixel's disparity on its 2×2 block).
fn half_resolution_checked(
    left: &Image,
    right: &Image,
    range: DisparityRange,
    tolerance: f32,
) -> Result<Checked> {
    let (half_left, half_right) = rayon::join(|| downsample(left, 2), || downsample(right, 2));
    let half_range = DisparityRange { min: range.min.div_euclid(2), max: (range.max + 1).div_euclid(2) };
    let half = checked_disparities(&half_left, &half_right, half_range, tolerance, MATCH_WINNERS)?;
    let (width, height) = left.size();
    let upsample = |plane: &Plane| Plane::par_from_fn(width, height, |x, y| 2.0 * plane.get(x / 2, y / 2));
    let (left, right) = rayon::join(|| upsample(&half.left), || upsample(&half.right));
    Ok(Checked { left, right, at_range_limit: half.at_range_limit })
}

/// Grey levels in `[0, 255]`: the mean of the first three channels, scaled by `peak`.
fn grey(image: &Image, peak: f32) -> Vec<f32> {
    let channels = image.channels().min(3);
    let scale = 255.0 / (peak.max(1.0) * channels as f32);
    let (width, height) = image.size();
    let mut out = vec![0.0f32; width * height];
    out.par_iter_mut().enumerate().for_each(|(i, g)| {
        let sum: f32 = (0..channels).map(|c| image.plane(c).data()[i].max(0.0)).sum();
        *g = sum * scale;
    });
    out
}

/// 7×7 census codes (bit set: that neighbour is darker than the centre), replicated borders.
/// Each of the 48 comparisons runs over a whole row at once, against a copy of the
/// neighbouring row padded with its edge samples.
fn census(grey: &[f32], width: usize, height: usize) -> Vec<u64> {
    let radius = CENSUS_RADIUS;
    let mut codes = vec![0u64; width * height];
    let padded_row = || vec![0.0f32; width + 2 * radius];
    codes.par_chunks_mut(width.max(1)).enumerate().for_each_init(padded_row, |padded, (y, codes)| {
        let centre = &grey[y * width..(y + 1) * width];
        for dy in -(radius as isize)..=radius as isize {
            let source = (y as isize + dy).clamp(0, height as isize - 1) as usize;
            let row = &grey[source * width..(source + 1) * width];
            padded[..radius].fill(row[0]);
            padded[radius..radius + width].copy_from_slice(row);
            padded[radius + width..].fill(row[width - 1]);
            for dx in 0..=2 * radius {
                if dx == radius && dy == 0 {
                    continue;
                }
                let neighbours = &padded[dx..dx + width];
                for ((code, &neighbour), &centre) in codes.iter_mut().zip(neighbours).zip(centre) {
                    *code = (*code << 1) | u64::from(neighbour < centre);
                }
            }
        }
    });
    codes
}

/// What every band reads.
pub(crate) struct Views<'a> {
    pub width: usize,
    pub range: DisparityRange,
    pub winners: Winners,
    pub grey: &'a [f32],
    pub census_left: &'a [u64],
    pub census_right: &'a [u64],
}

/// The rolling buffers of one vertical path: the aggregated costs of the previous row and of
/// the row being computed, `width × candidates` each, and their minima per pixel.
struct PathRows {
    previous: Vec<Cost>,
    current: Vec<Cost>,
    previous_min: Vec<Cost>,
    current_min: Vec<Cost>,
}

impl PathRows {
    fn new(size: usize, width: usize) -> Self {
        Self {
            previous: vec![0; size],
            current: vec![0; size],
            previous_min: vec![0; width],
            current_min: vec![0; width],
        }
    }

    fn swap(&mut self) {
        std::mem::swap(&mut self.previous, &mut self.current);
        std::mem::swap(&mut self.previous_min, &mut self.current_min);
    }
}

/// The previous and the current pixel of a horizontal path (one column of candidates each).
struct Column {
    previous: Vec<Cost>,
    current: Vec<Cost>,
    previous_min: Cost,
}

impl Column {
    fn new(n: usize) -> Self {
        Self { previous: vec![0; n], current: vec![0; n], previous_min: 0 }
    }

    /// Advances the path to a pixel whose costs are `costs` (`p2`: `None` for the path's
    /// first pixel), adding its aggregated costs to `sums`.
    fn advance(&mut self, costs: &[Cost], p2: Option<Cost>, sums: &mut [Cost]) {
        let from = p2.map(|p2| (&self.previous[..], self.previous_min, p2));
        self.previous_min = advance::<ADD>(from, costs, &mut self.current, sums);
        std::mem::swap(&mut self.previous, &mut self.current);
    }
}

/// Everything one band of rows works in, allocated once per band.
struct Band {
    /// The census costs of the row, `width × candidates`.
    costs: Vec<Cost>,
    /// The right view's census codes of the row, mirrored (`mirrored[j]` is column
    /// `width − 1 − j`): a left pixel's candidates read them in increasing order.
    mirrored: Vec<u64>,
    /// Down, down-right (from the upper left), down-left (from the upper right).
    paths: [PathRows; 3],
    /// The sum of the five paths, `width × candidates`.
    sums: Vec<Cost>,
    left_to_right: Column,
    right_to_left: Column,
    /// Per right pixel (mirrored, as `mirrored`), the least `cost << 16 | candidate` seen.
    right_keys: Vec<i32>,
    /// One right pixel's candidates, gathered along a diagonal of `sums`.
    gathered: Vec<Cost>,
}

impl Band {
    fn new(width: usize, n: usize) -> Self {
        let size = width * n;
        Self {
            costs: vec![0; size],
            mirrored: vec![0; width],
            paths: [PathRows::new(size, width), PathRows::new(size, width), PathRows::new(size, width)],
            sums: vec![0; size],
            left_to_right: Column::new(n),
            right_to_left: Column::new(n),
            right_keys: vec![i32::MAX; width],
            gathered: vec![0; n],
        }
    }
}

/// What a path step does with its aggregated costs besides keeping them: nothing (rows above
/// a band's first, whose winners are not wanted), store them in the sums, or add them.
const IGNORE: u8 = 0;
const STORE: u8 = 1;
const ADD: u8 = 2;

/// Horizontal offset of the pixel each vertical path comes from, by path.
const PATH_DX: [isize; 3] = [0, 1, -1];

/// Widest range whose candidate index packs into the low 16 bits of a winner key.
const PACKED_CANDIDATES: usize = 1 << 16;

impl Views<'_> {
    fn candidates(&self) -> usize {
        self.range.len()
    }

    /// In-image candidates of left pixel `x`: indices `k` (disparity `min + k`) with
    /// `0 ≤ x − d < width`, as a half-open interval (empty when there are none).
    fn valid_candidates(&self, x: usize) -> (usize, usize) {
        let (x, min, width) = (x as i64, i64::from(self.range.min), self.width as i64);
        let lowest = (x - width + 1 - min).max(0);
        let highest = (x - min).min(self.candidates() as i64 - 1);
        if highest < lowest { (0, 0) } else { (lowest as usize, highest as usize + 1) }
    }

    /// Where left pixel `x`'s candidate `k` lies in the mirrored right row: `j = width − 1 −
    /// (x − min − k)`, for `k` among the valid candidates.
    fn mirrored_index(&self, x: usize, k: usize) -> usize {
        (self.width as i64 - 1 - x as i64 + i64::from(self.range.min) + k as i64) as usize
    }

    /// Census costs of row `y`: `costs[x * n + k]`, [`CENSUS_BITS`] outside the right image.
    fn row_costs(&self, y: usize, mirrored: &mut [u64], costs: &mut [Cost]) {
        let (width, n) = (self.width, self.candidates());
        let left = &self.census_left[y * width..(y + 1) * width];
        let right = &self.census_right[y * width..(y + 1) * width];
        mirrored.iter_mut().zip(right.iter().rev()).for_each(|(m, &code)| *m = code);
        for (x, column) in costs.chunks_exact_mut(n).enumerate() {
            let (lo, hi) = self.valid_candidates(x);
            column[..lo].fill(CENSUS_BITS);
            column[hi.max(lo)..].fill(CENSUS_BITS);
            if hi > lo {
                let first = self.mirrored_index(x, lo);
                let code = left[x];
                for (cost, &other) in column[lo..hi].iter_mut().zip(&mirrored[first..first + (hi - lo)]) {
                    *cost = (code ^ other).count_ones() as Cost;
                }
            }
        }
    }

    /// The large-jump penalty between pixels `a` and `b` (indices into the grey image).
    fn penalty(&self, a: usize, b: usize) -> Cost {
        if (self.grey[a] - self.grey[b]).abs() > EDGE_STEP { P2_AT_EDGE } else { P2 }
    }

    /// Matches rows `first_row ..` (as many as `out_left` holds) into raw disparities. Rows
    /// above `first_row` only carry the vertical paths down.
    fn match_band(&self, first_row: usize, out_left: &mut [f32], out_right: &mut [f32]) {
        let width = self.width;
        let rows = out_left.len() / width;
        let start = first_row.saturating_sub(WARM_UP_ROWS);
        let mut band = Band::new(width, self.candidates());
        for y in start..first_row + rows {
            self.row_costs(y, &mut band.mirrored, &mut band.costs);
            let wanted = y >= first_row;
            self.forward_pass(y, start, wanted, &mut band);
            if wanted {
                let row = y - first_row;
                let left_row = &mut out_left[row * width..(row + 1) * width];
                let right_row = &mut out_right[row * width..(row + 1) * width];
                self.backward_pass(y, &mut band, left_row, right_row);
            }
        }
    }

    /// Left to right along row `y`: the three vertical paths (into their current rows) and,
    /// when the row's winners are `wanted`, the left→right path, all summed into `sums`.
    fn forward_pass(&self, y: usize, start: usize, wanted: bool, band: &mut Band) {
        let (width, n) = (self.width, self.candidates());
        let Band { costs, paths, sums, left_to_right, .. } = band;
        for (x, (column, sum)) in costs.chunks_exact(n).zip(sums.chunks_exact_mut(n)).enumerate() {
            for (direction, path) in paths.iter_mut().enumerate() {
                let from = x as isize - PATH_DX[direction];
                let out = &mut path.current[x * n..(x + 1) * n];
                let mode = match (wanted, direction) {
                    (false, _) => IGNORE,
                    (true, 0) => STORE,
                    (true, _) => ADD,
                };
                let from = (y != start && from >= 0 && from < width as isize).then(|| {
                    let from = from as usize;
                    let p2 = self.penalty(y * width + x, (y - 1) * width + from);
                    (&path.previous[from * n..(from + 1) * n], path.previous_min[from], p2)
                });
                path.current_min[x] = advance_as(mode, from, column, out, sum);
            }
            if wanted {
                let p2 = (x > 0).then(|| self.penalty(y * width + x, y * width + x - 1));
                left_to_right.advance(column, p2, sum);
            }
        }
        paths.iter_mut().for_each(PathRows::swap);
    }

    /// Right to left along row `y`: the right→left path completes each pixel's sums, whose
    /// winners go to `left_row`; the right view's winners go to `right_row`. NaN where there
    /// is no usable winner.
    fn backward_pass(&self, y: usize, band: &mut Band, left_row: &mut [f32], right_row: &mut [f32]) {
        let (width, n, min) = (self.width, self.candidates(), self.range.min as f32);
        let keyed = self.winners.uniqueness <= 0.0 && !self.winners.subpixel && n <= PACKED_CANDIDATES;
        let Band { costs, sums, right_to_left, right_keys, .. } = band;
        right_keys.fill(i32::MAX);
        for x in (0..width).rev() {
            let (column, sum) = (&costs[x * n..(x + 1) * n], &mut sums[x * n..(x + 1) * n]);
            let p2 = (x + 1 < width).then(|| self.penalty(y * width + x, y * width + x + 1));
            right_to_left.advance(column, p2, sum);
            let (lo, hi) = self.valid_candidates(x);
            left_row[x] = best_candidate(sum, lo, hi, self.winners).map_or(f32::NAN, |k| min + k);
            if keyed && hi > lo {
                let first = self.mirrored_index(x, lo);
                let keys = right_keys[first..first + (hi - lo)].iter_mut();
                for (i, (key, &cost)) in keys.zip(&sum[lo..hi]).enumerate() {
                    *key = (*key).min(i32::from(cost) << 16 | (lo + i) as i32);
                }
            }
        }
        if keyed {
            self.right_winners_from_keys(right_keys, right_row);
        } else {
            self.right_winners_along_diagonals(sums, &mut band.gathered, right_row);
        }
    }

    /// Right pixel `x_r`'s candidates: at disparity `d = min + k` it is left pixel `x_r + d`,
    /// in the image for `k` in `[−x_r − min, width − 1 − x_r − min]` (half-open, clipped to
    /// the range; empty when there are none).
    fn right_candidates(&self, x_right: usize) -> (usize, usize) {
        let shift = -(x_right as i64) - i64::from(self.range.min);
        let lo = shift.max(0);
        let hi = (shift + self.width as i64).min(self.candidates() as i64);
        if hi <= lo { (0, 0) } else { (lo as usize, hi as usize) }
    }

    /// The right view's winners from the least keys of their candidates (whole pixels, no
    /// uniqueness test: the key's candidate is the first cheapest).
    fn right_winners_from_keys(&self, keys: &[i32], right_row: &mut [f32]) {
        let (n, min) = (self.candidates(), self.range.min as f32);
        for (x_right, out) in right_row.iter_mut().enumerate() {
            let key = keys[self.width - 1 - x_right];
            let (lo, hi) = self.right_candidates(x_right);
            if key == i32::MAX || hi <= lo {
                continue;
            }
            let best = (key & 0xFFFF) as usize;
            if !cut_by_border(best, lo, hi, n) {
                *out = min + best as f32;
            }
        }
    }

    /// The right view's winners, each from its candidates gathered along a diagonal of the
    /// row's sums (`gathered`: scratch of one column).
    fn right_winners_along_diagonals(&self, sums: &[Cost], gathered: &mut [Cost], right_row: &mut [f32]) {
        let (n, min) = (self.candidates(), self.range.min as f32);
        for (x_right, out) in right_row.iter_mut().enumerate() {
            let (lo, hi) = self.right_candidates(x_right);
            if hi <= lo {
                continue;
            }
            for (k, cost) in gathered.iter_mut().enumerate().take(hi).skip(lo) {
                *cost = sums[(x_right as i64 + i64::from(self.range.min) + k as i64) as usize * n + k];
            }
            *out = best_candidate(gathered, lo, hi, self.winners).map_or(f32::NAN, |k| min + k);
        }
    }
}

/// Whether winner `best` of candidates `lo..hi` (of `n`) sits on the in-image edge of a wider
/// range: the true match may lie outside the other view.
fn cut_by_border(best: usize, lo: usize, hi: usize, n: usize) -> bool {
    (best == lo && lo > 0) || (best + 1 == hi && hi < n)
}

/// The first cheapest of candidates `lo..hi` of `costs` (one pixel's, all candidates), with
/// its sub-pixel offset; `None` when there are none or the winner is cut by the border
/// ([`cut_by_border`]) or fails the uniqueness test of `winners`.
fn best_candidate(costs: &[Cost], lo: usize, hi: usize, winners: Winners) -> Option<f32> {
    if hi <= lo {
        return None;
    }
    let least = *costs[lo..hi].iter().min()?;
    let best = lo + costs[lo..hi].iter().position(|&cost| cost == least)?;
    if cut_by_border(best, lo, hi, costs.len()) {
        return None;
    }
    if winners.uniqueness > 0.0 {
        let rival = (lo..hi).filter(|k| k.abs_diff(best) > 1).map(|k| costs[k]).min();
        let threshold = f32::from(least) * (1.0 + winners.uniqueness);
        if rival.is_some_and(|rival| f32::from(rival) <= threshold) {
            return None;
        }
    }
    if !winners.subpixel || best == lo || best + 1 == hi {
        return Some(best as f32);
    }
    let (before, at, after) = (f32::from(costs[best - 1]), f32::from(least), f32::from(costs[best + 1]));
    let curvature = before + after - 2.0 * at;
    let offset = if curvature > 0.0 { ((before - after) / (2.0 * curvature)).clamp(-0.5, 0.5) } else { 0.0 };
    Some(best as f32 + offset)
}

/// `sums` after a path's aggregated costs `value` at candidate `d`, by `MODE`.
#[inline(always)]
fn accumulate<const MODE: u8>(sum: &mut Cost, value: Cost) {
    match MODE {
        STORE => *sum = value,
        ADD => *sum += value,
        _ => {}
    }
}

/// The first pixel of a path: its own costs, accumulated into `sums` by `MODE`. Returns
/// their minimum.
fn start_path<const MODE: u8>(costs: &[Cost], out: &mut [Cost], sums: &mut [Cost]) -> Cost {
    let n = costs.len();
    out[..n].copy_from_slice(costs);
    sums[..n].iter_mut().zip(costs).for_each(|(sum, &cost)| accumulate::<MODE>(sum, cost));
    costs.iter().copied().min().unwrap_or(0)
}

/// One step of a path: `out[d] = costs[d] + min(previous[d], previous[d ± 1] + P1,
/// previous_min + p2) − previous_min`, accumulated into `sums` by `MODE`. Returns the minimum
/// of `out`. The interior runs on shifted slices so that it compiles to SIMD minima.
fn step<const MODE: u8>(
    previous: &[Cost],
    previous_min: Cost,
    costs: &[Cost],
    out: &mut [Cost],
    sums: &mut [Cost],
    p2: Cost,
) -> Cost {
    let n = costs.len();
    let (previous, out, sums) = (&previous[..n], &mut out[..n], &mut sums[..n]);
    let jump = previous_min + p2;
    let at = |d: usize, below: Cost, above: Cost| {
        costs[d] + previous[d].min(below).min(above).min(jump) - previous_min
    };
    if n == 1 {
        out[0] = at(0, Cost::MAX, Cost::MAX);
        accumulate::<MODE>(&mut sums[0], out[0]);
        return out[0];
    }
    out[0] = at(0, Cost::MAX, previous[1] + P1);
    out[n - 1] = at(n - 1, previous[n - 2] + P1, Cost::MAX);
    accumulate::<MODE>(&mut sums[0], out[0]);
    accumulate::<MODE>(&mut sums[n - 1], out[n - 1]);
    let mut new_min = out[0].min(out[n - 1]);
    let interior = out[1..n - 1]
        .iter_mut()
        .zip(&mut sums[1..n - 1])
        .zip(&costs[1..n - 1])
        .zip(&previous[..n - 2])
        .zip(&previous[1..n - 1])
        .zip(&previous[2..]);
    for (((((out, sum), &cost), &below), &here), &above) in interior {
        let value = cost + here.min(below + P1).min(above + P1).min(jump) - previous_min;
        *out = value;
        accumulate::<MODE>(sum, value);
        new_min = new_min.min(value);
    }
    new_min
}

/// A path's next pixel: [`start_path`] without `from`, else [`step`] from `from` (the
/// previous pixel's aggregated costs, their minimum, the large-jump penalty).
fn advance<const MODE: u8>(
    from: Option<(&[Cost], Cost, Cost)>,
    costs: &[Cost],
    out: &mut [Cost],
    sums: &mut [Cost],
) -> Cost {
    match from {
        None => start_path::<MODE>(costs, out, sums),
        Some((previous, previous_min, p2)) => step::<MODE>(previous, previous_min, costs, out, sums, p2),
    }
}

/// [`advance`] with the mode chosen at run time.
fn advance_as(
    mode: u8,
    from: Option<(&[Cost], Cost, Cost)>,
    costs: &[Cost],
    out: &mut [Cost],
    sums: &mut [Cost],
) -> Cost {
    match mode {
        STORE => advance::<STORE>(from, costs, out, sums),
        ADD => advance::<ADD>(from, costs, out, sums),
        _ => advance::<IGNORE>(from, costs, out, sums),
    }
}

/// A view of an endless random texture, read `shift` pixels to the right: for test pairs
/// whose right view is `shifted_view(…, d)` beside `shifted_view(…, 0)`, left pixel `x` is
/// right pixel `x − d`.
#[cfg(test)]
pub(crate) fn shifted_view(width: usize, height: usize, shift: i64) -> Image {
    let noise = |x: i64, y: i64| {
        let mut h =
            (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        h ^= h >> 29;
        h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h ^= h >> 32;
        (h % 1024) as f32 / 1024.0
    };
    Image::from_fn(width, height, 3, |c, x, y| noise(x as i64 + shift, y as i64) * (0.8 + 0.1 * c as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn textured(width: usize, height: usize, shift: i64) -> Image {
        shifted_view(width, height, shift)
    }

    #[test]
    fn finds_a_negative_constant_disparity_exactly() {
        // right(x) = left(x − 6): left pixel x is right pixel x + 6, d = −6.
        let (left, right) = (textured(64, 40, 0), textured(64, 40, -6));
        let range = DisparityRange { min: -12, max: 4 };
        let (pair, _) = semi_global_match(&left, &right, range, 1.0).unwrap();
        for y in 0..40 {
            // Away from the census window's reach of either view's edge (replicated there).
            for x in CENSUS_RADIUS..55 {
                assert!((pair.left.get(x, y) + 6.0).abs() < 0.5, "left {x},{y}: {}", pair.left.get(x, y));
            }
            for x in 9..64 {
                assert!((pair.right.get(x, y) + 6.0).abs() < 0.5, "right {x},{y}: {}", pair.right.get(x, y));
            }
        }
    }

    #[test]
    fn the_result_does_not_depend_on_the_number_of_threads() {
        // Texture in the top rows only: below them the vertical paths carry the disparity
        // down, so a band that started its aggregation elsewhere would choose otherwise.
        let (width, height) = (96, 2 * BAND_ROWS + 37);
        let flat_below = |image: Image| {
            Image::from_fn(width, height, 3, |c, x, y| if y < 8 { image.plane(c).get(x, y) } else { 0.5 })
        };
        let (left, right) = (flat_below(textured(width, height, 0)), flat_below(textured(width, height, 5)));
        let range = DisparityRange { min: -4, max: 12 };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| semi_global_match(&left, &right, range, 1.0).unwrap())
        };
        let (one, three) = (on(1), on(3));
        assert_eq!(one.0, three.0);
        assert_eq!(one.1, three.1);
    }

    #[test]
    fn a_wide_pair_is_matched_at_half_size_to_the_same_disparity() {
        // right(x) = left(x − 10) on a pair wider than FULL_RESOLUTION_WIDTH: half size sees a
        // shift of 5, doubled back to 10 on every 2×2 block.
        let width = FULL_RESOLUTION_WIDTH + 20;
        let (left, right) = (textured(width, 24, 0), textured(width, 24, 10));
        let (pair, _) = semi_global_match(&left, &right, DisparityRange { min: 0, max: 16 }, 1.0).unwrap();
        for y in 4..20 {
            for x in 24..width - 8 {
                assert_eq!(pair.left.get(x, y), 10.0, "left {x},{y}");
                assert_eq!(pair.right.get(x - 10, y), 10.0, "right {},{y}", x - 10);
            }
        }
    }

    #[test]
    fn pixels_whose_match_leaves_the_other_view_are_unknown_before_filling() {
        let (left, right) = (textured(64, 24, 0), textured(64, 24, 9));
        let checked =
            checked_disparities(&left, &right, DisparityRange { min: 0, max: 16 }, 1.0, MATCH_WINNERS)
                .unwrap();
        let checked = checked.left;
        for y in 0..24 {
            // Left pixels 0..9 see what the right camera does not (columns 0..3, whose census
            // windows are replicated alike in both views, may agree on 0).
            for x in 3..9 {
                assert!(checked.get(x, y).is_nan(), "{x},{y} forced to {}", checked.get(x, y));
            }
            assert!((checked.get(20, y) - 9.0).abs() < 0.5, "{}", checked.get(20, y));
        }
    }

    #[test]
    fn valid_candidates_keep_matches_inside_the_right_view() {
        let views = Views {
            width: 10,
            range: DisparityRange { min: -3, max: 4 },
            winners: MATCH_WINNERS,
            grey: &[],
            census_left: &[],
            census_right: &[],
        };
        // x = 0: d in −3..=0 → k 0..=3. x = 9: d in 0..=4 (x − d ≤ 9) → k 3..=7.
        assert_eq!(views.valid_candidates(0), (0, 4));
        assert_eq!(views.valid_candidates(9), (3, 8));
    }

    #[test]
    fn a_path_step_penalises_jumps() {
        let (mut out, mut sums) = ([0; 4], [1; 4]);
        let min = step::<ADD>(&[0, 50, 50, 50], 0, &[5, 0, 10, 0], &mut out, &mut sums, 20);
        assert_eq!(out, [5, P1, 30, 20]);
        assert_eq!(sums, [6, P1 + 1, 31, 21]);
        assert_eq!(min, 5);
    }

    /// The fast matcher and the first one agree bit for bit on the raw winners, the checked
    /// maps and the limit fraction.
    fn assert_matches_reference(left: &Image, right: &Image, range: DisparityRange, winners: Winners) {
        let what = format!("{}x{} {range:?} {winners:?}", left.width(), left.height());
        let fast = checked_disparities(left, right, range, 1.0, winners).unwrap();
        let slow = reference::checked_disparities(left, right, range, 1.0, winners).unwrap();
        for (a, b, side) in [(&fast.left, &slow.left, "left"), (&fast.right, &slow.right, "right")] {
            for (i, (a, b)) in a.data().iter().zip(b.data()).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "{what} {side}: sample {i} ({a} vs {b})");
            }
            assert!(a.data().iter().any(|d| d.is_finite()), "{what} {side}: nothing matched");
        }
        assert_eq!(fast.at_range_limit, slow.at_range_limit, "{what}");
    }

    #[test]
    fn fast_equals_reference_on_the_synthetic_scene_and_shifted_textures() {
        let unique = Winners { uniqueness: 0.1, subpixel: false };
        let subpixel = Winners { uniqueness: 0.0, subpixel: true };
        let scene = crate::scene::SyntheticScene::new(240, 2 * BAND_ROWS + 20).unwrap();
        let (left, right) = (scene.left(), scene.right());
        for winners in [MATCH_WINNERS, unique, subpixel] {
            assert_matches_reference(&left, &right, DisparityRange { min: 0, max: 40 }, winners);
            assert_matches_reference(&left, &right, DisparityRange { min: -80, max: 80 }, winners);
        }
        let (left, right) = (textured(72, 30, 0), textured(72, 30, -6));
        for range in [
            DisparityRange { min: -12, max: 4 },
            DisparityRange { min: -6, max: -6 },
            DisparityRange { min: -71, max: 0 },
            DisparityRange { min: 3, max: 60 },
        ] {
            assert_matches_reference(&left, &right, range, MATCH_WINNERS);
            assert_matches_reference(&left, &right, range, unique);
        }
    }

    #[test]
    fn fast_census_equals_reference_at_every_size() {
        for (width, height) in [(1, 1), (2, 5), (7, 7), (13, 4), (40, 9)] {
            let view = textured(width, height, 3);
            let grey = grey(&view, 1.0);
            assert_eq!(
                census(&grey, width, height),
                reference::census(&grey, width, height),
                "{width}x{height}"
            );
        }
    }
}
