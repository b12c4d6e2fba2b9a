//! Stage 1: backward maps. Inverts the piecewise-linear forward maps
//! `φ_l(x) = x − α·d_l(x)` and `φ_r(x) = x + (1−α)·d_r(x)` per scanline, with an expansion
//! threshold separating depth discontinuities from slanted surfaces and the painter's
//! algorithm for occlusions.
//!
//! A segment between source pixels `x` and `x+1` exists iff `0 < φ(x+1) − φ(x) < e` (both
//! ends finite); every integer `x_α` of the closed interval `[φ(x), φ(x+1)]` inside the image
//! gets the source coordinate `x + (x_α − φ(x)) / (φ(x+1) − φ(x))`. A map `x + s·d(x)` is
//! swept left to right when `s < 0` and right to left when `s > 0`, later writes winning: in
//! that order a later segment is nearer to the camera, so this equals a z-buffer on the
//! interpolated disparity. Between the cameras the left map (`s = −α`) is swept left to right
//! and the right map (`s = 1−α`) right to left; extrapolating beyond the right camera
//! (`α > 1`) reverses the right map's order, beyond the left camera (`α < 0`) the left map's.
//!
//! **Leave out what the view does not need.** At `alpha = 0` the new view *is* the left view
//! (the right view's blending weight is 0), so [`BackwardMaps::right`] is `None` and the left
//! map is the identity whatever the disparities hold (the term `α·d_l` is 0, even where `d_l`
//! is unknown). Symmetrically at `alpha = 1` only the right map is built, as the identity.
//!
//! [`fill_unknown_disparity`] is the hole-filling rule the pipeline applies to unknown
//! disparities before building maps (the block matcher uses the same rule).
//!
//! This module also holds stage 1's configuration, which the maps carry on to synthesis and
//! confidence ([`SynthesisMode`], [`Enhancements`], [`DISAGREEMENT_PX`]; `mode.rs`),
//! enhanced mode's foreground growth ([`enhance_disparities`], [`max_filter_3x3`];
//! `growth.rs`) and its preparation of the disparities beyond a camera ([`median_3x3`],
//! [`EXPANSION_BEYOND_PX`]; `beyond.rs`).
//!
//! **How it runs.** Bands of rows in parallel; each band inverts both forward maps (growing
//! the band's disparities first in enhanced mode, with one halo row on each side, so no
//! intermediate plane is written) and applies `keep_nearer` while the band is in cache. With
//! segments shorter than 2 px (the default threshold) a segment covers at most two pixels,
//! so the targets and values of all segments of a row are computed in a branch-free loop
//! that vectorises, then written in sweep order. `backward_map/reference.rs` keeps the
//! straightforward row-by-row implementation; tests check the two agree bit for bit.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Plane, rows_per_band, written};
use crate::param::ParamRange;
use crate::retarget::Remap;
use crate::small_float::{SMALL_LIMIT, round_small, small_index};

mod beyond;
mod growth;
mod mode;
#[cfg(test)]
pub(crate) mod reference;

pub(crate) use self::beyond::is_beyond;
pub use self::beyond::{EXPANSION_BEYOND_PX, median_3x3};
use self::growth::{GrowScratch, grow_band};
pub use self::growth::{enhance_disparities, max_filter_3x3};
pub use self::mode::{DISAGREEMENT_PX, Enhancements, SynthesisMode};

/// Parameters of [`backward_maps`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardMapParams {
    /// Position of the new view: 0 = left camera, 1 = right camera; below 0 and above 1
    /// the view is extrapolated beyond a camera (see [`Self::ALPHA`]).
    pub alpha: f32,
    /// A forward-map segment at least this long (pixels) is a depth discontinuity, not a
    /// surface. Must exceed 1, or fronto-parallel surfaces (segments of exactly 1 px) vanish.
    pub expansion_threshold: f32,
    /// `Paper` inverts the disparities as given; `Enhanced` first fills unknowns and grows
    /// the foreground of both maps (see [`SynthesisMode`]).
    pub mode: SynthesisMode,
    /// `None`: the forward maps `x − α·d_l` and `x + (1−α)·d_r`. `Some`: a non-linear
    /// disparity mapping, `x − p(d_l)` and `x + d_r − p(d_r)` (see [`Remap`]), `alpha` its
    /// nominal position (blending weights, which camera is farther, the sweep order).
    pub remap: Option<Remap>,
}

impl BackwardMapParams {
    /// The paper's values: `alpha = 0.5`, `expansion_threshold = 2` px, enhanced mode.
    pub const DEFAULT: Self =
        Self { alpha: 0.5, expansion_threshold: 2.0, mode: SynthesisMode::DEFAULT, remap: None };
    /// Valid `alpha`: from one baseline beyond the left camera (−1) to one beyond the right
    /// camera (2). Outside `[0, 1]` the view is extrapolated: the disocclusions grow with the
    /// distance from the nearer camera and are filled from the background side.
    pub const ALPHA: ParamRange = ParamRange::new("alpha", -1.0, 2.0);
    /// Valid `expansion_threshold`, in pixels.
    pub const EXPANSION_THRESHOLD: ParamRange = ParamRange::new("expansion_threshold", 1.01, 1000.0);

    /// Errors naming the first parameter outside its range (NaN included).
    pub fn validate(&self) -> Result<()> {
        Self::ALPHA.check_f32(self.alpha)?;
        Self::EXPANSION_THRESHOLD.check_f32(self.expansion_threshold)?;
        self.remap.map_or(Ok(()), |remap| remap.check(self.alpha))
    }
}

impl Default for BackwardMapParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// For every pixel of the new view, the x coordinate in each original view it comes from
/// (NaN = not visible from that view). A map is `None` when the new view cannot use it
/// (at `alpha = 0` only the left view contributes, at `alpha = 1` only the right one).
#[derive(Debug, Clone, PartialEq)]
pub struct BackwardMaps {
    /// Source x in the left view.
    pub left: Option<Plane>,
    /// Source x in the right view.
    pub right: Option<Plane>,
    /// The alpha the maps were built for.
    pub alpha: f32,
    /// The synthesis mode the maps were built for; [`synthesize`](crate::synthesis::synthesize)
    /// and [`confidence`](crate::confidence::confidence) sample with it.
    pub mode: SynthesisMode,
}

/// No maps yet: a workspace for [`backward_maps_into`] (synthesis errors on it).
impl Default for BackwardMaps {
    fn default() -> Self {
        Self {
            left: None,
            right: None,
            alpha: BackwardMapParams::DEFAULT.alpha,
            mode: SynthesisMode::DEFAULT,
        }
    }
}

impl BackwardMaps {
    /// `(width, height)` of the new view, from whichever map is present.
    pub fn size(&self) -> Option<(usize, usize)> {
        self.left.as_ref().or(self.right.as_ref()).map(Plane::size)
    }

    /// Blending weight of the left view (see [`blend_weights`]).
    pub fn left_weight(&self) -> f32 {
        blend_weights(self.alpha).0
    }

    /// Blending weight of the right view (see [`blend_weights`]).
    pub fn right_weight(&self) -> f32 {
        blend_weights(self.alpha).1
    }
}

/// The blending weights `(left, right)` of a pixel both views see, at `alpha`: `(1−α, α)`
/// between the cameras. Beyond a camera the nearer view's sample is taken alone (weights
/// clamped to `[0, 1]`): beyond the right camera `(0, 1)`, beyond the left one `(1, 0)`. The
/// unclamped weights would extrapolate the colours too (a negative weight amplifies every
/// difference between the views' samples, noise and exposure alike); the farther view still
/// fills what the nearer one does not see.
pub fn blend_weights(alpha: f32) -> (f32, f32) {
    ((1.0 - alpha).clamp(0.0, 1.0), alpha.clamp(0.0, 1.0))
}

/// Whether a forward map `x + sign·d(x)` is swept left to right (nearer segments come later
/// in the sweep order; see the module docs).
pub(crate) fn sweeps_left_to_right(sign: f32) -> bool {
    sign < 0.0
}

#[cfg(test)]
/// Which forward map a sweep inverts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// `φ_l(x) = x − α·d_l(x)`, swept left to right.
    Left,
    /// `φ_r(x) = x + (1−α)·d_r(x)`, swept right to left.
    Right,
}

/// Builds both backward maps from the left and right disparity maps.
///
/// Errors when the parameters are invalid or the maps differ in size or are empty.
/// Non-finite disparities reject the segments they touch; disparities far outside the
/// image only produce segments that land outside it (nothing is written).
pub fn backward_maps(
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
) -> Result<BackwardMaps> {
    backward_maps_with(disparity_left, disparity_right, params, params.mode.enhancements())
}

/// [`backward_maps`] into `maps`, reusing its planes when they have the frame's size (a
/// sequence allocates them once; see [`Plane::reshape`]). Every sample is written; on error
/// `maps` is unchanged.
pub fn backward_maps_into(
    maps: &mut BackwardMaps,
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
) -> Result<()> {
    write_backward_maps(maps, disparity_left, disparity_right, params, params.mode.enhancements())
}

/// The size of the two disparity maps, after checking the parameters and that both maps
/// have the same, non-empty size.
fn check_inputs(
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
) -> Result<(usize, usize)> {
    params.validate()?;
    let (width, height) = disparity_left.size();
    if width == 0 || height == 0 {
        return Err(CoreError::InvalidImage(format!("left disparity map is {width}x{height}")));
    }
    disparity_right.expect_size("right disparity map", width, height)?;
    Ok((width, height))
}

/// [`backward_maps`] with an explicit choice of improvements (to measure each one); only
/// `foreground_growth`, `keep_nearer`, `background_beyond` and `median_beyond` act here.
pub fn backward_maps_with(
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
    enhancements: Enhancements,
) -> Result<BackwardMaps> {
    written(|maps| write_backward_maps(maps, disparity_left, disparity_right, params, enhancements))
}

/// The one implementation of the functions above: builds the maps into `maps`.
fn write_backward_maps(
    maps: &mut BackwardMaps,
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
    enhancements: Enhancements,
) -> Result<()> {
    let (width, height) = check_inputs(disparity_left, disparity_right, params)?;
    let alpha = params.alpha;
    // Foreground growth is `enhance_disparities`, computed band by band inside the inversion
    // (no intermediate planes); a test checks the two agree bit for bit.
    let grow = enhancements.foreground_growth;
    let threshold = params.expansion_threshold;
    if alpha == 0.0 {
        write_identity_map(Plane::reshape_slot(&mut maps.left, width, height));
        maps.right = None;
    } else if alpha == 1.0 {
        maps.left = None;
        write_identity_map(Plane::reshape_slot(&mut maps.right, width, height));
    } else {
        // A remap becomes the disparities whose linear maps at `alpha` are its maps: `p(d)/α`
        // and `(d − p(d))/(1 − α)`, increasing in `d` ([`Remap::check`]), so filling, growth
        // and the sweep order treat them as disparities. The two no longer agree on a surface
        // seen by both views, so `keep_nearer` compares the disparities they invert to.
        let remapped = params.remap.map(|remap| {
            let mapped = |plane: &Plane, f: &dyn Fn(f32) -> f32| {
                let mut mapped = plane.clone();
                mapped.data_mut().iter_mut().for_each(|d| *d = f(*d));
                mapped
            };
            let left = mapped(disparity_left, &|d| remap.position(d) / alpha);
            let right = mapped(disparity_right, &|d| (d - remap.position(d)) / (1.0 - alpha));
            (left, right)
        });
        let (disparity_left, disparity_right) =
            remapped.as_ref().map_or((disparity_left, disparity_right), |(left, right)| (left, right));
        let prepared = beyond::prepare(disparity_left, disparity_right, alpha, enhancements);
        let (disparity_left, disparity_right) =
            prepared.as_ref().map_or((disparity_left, disparity_right), |(left, right)| (left, right));
        let threshold = beyond::expansion_threshold(threshold, alpha, enhancements);
        let sweeps = [
            Sweep { disparity: disparity_left, grow, sign: -alpha, threshold },
            Sweep { disparity: disparity_right, grow, sign: 1.0 - alpha, threshold },
        ];
        let mut left = maps.left.take();
        let mut right = maps.right.take();
        let outputs =
            [Plane::reshape_slot(&mut left, width, height), Plane::reshape_slot(&mut right, width, height)];
        let keep_nearer = enhancements.keep_nearer.then_some(KeepNearer { alpha, remap: params.remap });
        invert_both(sweeps, keep_nearer, outputs);
        if enhancements.background_beyond {
            leave_out_farther_view(left.as_mut(), right.as_mut(), alpha);
        }
        (maps.left, maps.right) = (left, right);
    }
    (maps.alpha, maps.mode) = (alpha, params.mode);
    Ok(())
}

/// Beyond a camera ([`Enhancements::background_beyond`]), makes the farther view's map
/// unseen everywhere: the left map beyond the right camera, the right map beyond the left.
pub(crate) fn leave_out_farther_view(left: Option<&mut Plane>, right: Option<&mut Plane>, alpha: f32) {
    let farther = match alpha {
        a if a > 1.0 => left,
        a if a < 0.0 => right,
        _ => None,
    };
    if let Some(map) = farther {
        map.data_mut().fill(f32::NAN);
    }
}

/// Writes the map of a view at its own camera into `map`: every pixel is its own source,
/// whatever the disparities hold.
fn write_identity_map(map: &mut Plane) {
    let (width, height) = map.size();
    map.data_mut().par_chunks_mut(width * rows_per_band(height)).for_each(|band| {
        for row in band.chunks_exact_mut(width) {
            for (x, value) in row.iter_mut().enumerate() {
                *value = x as f32;
            }
        }
    });
}

/// One forward map to invert: `φ(x) = x + sign·d(x)`, swept in the order of `sign`
/// ([`sweeps_left_to_right`]).
#[derive(Clone, Copy)]
struct Sweep<'a> {
    disparity: &'a Plane,
    /// Invert [`enhance_disparities`] of `disparity`.
    grow: bool,
    sign: f32,
    threshold: f32,
}

/// What [`keep_nearer_row`] needs: the maps' alpha and, with a non-linear mapping, the remap
/// whose inverse turns each map's shift back into a disparity.
#[derive(Clone, Copy)]
struct KeepNearer {
    alpha: f32,
    remap: Option<Remap>,
}

/// Inverts both forward maps into `outputs` (the left and right map, of the disparities'
/// size) in bands of rows (growing each band's disparities first when asked), then (with
/// `keep_nearer`) forgets the farther source where the two maps disagree, while the band is
/// in cache.
fn invert_both(sweeps: [Sweep; 2], keep_nearer: Option<KeepNearer>, outputs: [&mut Plane; 2]) {
    let [left_sweep, right_sweep] = sweeps;
    let [left, right] = outputs;
    let (width, height) = left_sweep.disparity.size();
    let band = width * rows_per_band(height);
    left.data_mut()
        .par_chunks_mut(band)
        .zip(right.data_mut().par_chunks_mut(band))
        .enumerate()
        .for_each_init(BandScratch::default, |scratch, (index, (left_band, right_band))| {
            let first_row = index * band / width;
            let rows = left_band.len();
            let left_disparity =
                band_disparity(&left_sweep, first_row, rows, &mut scratch.grow, &mut scratch.grown_left);
            let right_disparity =
                band_disparity(&right_sweep, first_row, rows, &mut scratch.grow, &mut scratch.grown_right);
            let sources = left_disparity.chunks_exact(width).zip(right_disparity.chunks_exact(width));
            let rows = left_band.chunks_exact_mut(width).zip(right_band.chunks_exact_mut(width));
            for ((left_source, right_source), (left_row, right_row)) in sources.zip(rows) {
                invert_row(left_source, &left_sweep, &mut scratch.invert, left_row);
                invert_row(right_source, &right_sweep, &mut scratch.invert, right_row);
                match keep_nearer {
                    Some(KeepNearer { alpha, remap: None }) => {
                        keep_nearer_row(left_row, right_row, alpha, |left, right| (left, right))
                    }
                    Some(KeepNearer { alpha, remap: Some(remap) }) => {
                        keep_nearer_row(left_row, right_row, alpha, |left, right| {
                            (remap.left_disparity(alpha * left), remap.right_disparity((1.0 - alpha) * right))
                        })
                    }
                    None => {}
                }
            }
        });
}

/// Scratch of one worker of [`invert_both`].
#[derive(Default)]
struct BandScratch {
    invert: InvertScratch,
    grow: GrowScratch,
    grown_left: Vec<f32>,
    grown_right: Vec<f32>,
}

/// The disparities of `samples` samples from row `first_row` that `sweep` inverts: the
/// plane's own, or grown into `grown`.
fn band_disparity<'a>(
    sweep: &Sweep<'a>,
    first_row: usize,
    samples: usize,
    scratch: &mut GrowScratch,
    grown: &'a mut Vec<f32>,
) -> &'a [f32] {
    let start = first_row * sweep.disparity.width();
    if !sweep.grow {
        return &sweep.disparity.data()[start..start + samples];
    }
    grown.resize(samples, 0.0);
    grow_band(sweep.disparity, first_row, true, scratch, grown);
    grown
}

/// Where both maps see a pixel but the disparities they imply differ by more than
/// [`DISAGREEMENT_PX`], forgets the farther source. The implied disparities are
/// `disparity` of the linear maps' (`(s_l − x)/α` and `(x − s_r)/(1−α)`): themselves for a
/// linear mapping, the remap's inverse of each view's shift for a non-linear one. Branch-free
/// for a linear mapping, so the loop vectorises.
fn keep_nearer_row(
    left: &mut [f32],
    right: &mut [f32],
    alpha: f32,
    disparity: impl Fn(f32, f32) -> (f32, f32),
) {
    let right_scale = 1.0 - alpha;
    for (x, (l, r)) in left.iter_mut().zip(right.iter_mut()).enumerate() {
        let (source_left, source_right) = (*l, *r);
        let x = x as u32 as f32;
        let (from_left, from_right) = disparity((source_left - x) / alpha, (x - source_right) / right_scale);
        let disagree = source_left.is_finite()
            && source_right.is_finite()
            && (from_left - from_right).abs() > DISAGREEMENT_PX;
        let left_is_nearer = from_left > from_right;
        *r = if disagree && left_is_nearer { f32::NAN } else { source_right };
        *l = if disagree && !left_is_nearer { f32::NAN } else { source_left };
    }
}

/// Scratch rows of one worker inverting forward maps.
#[derive(Default)]
struct InvertScratch {
    phi: Vec<f32>,
    /// `0, 1, 2, …` as `f32`, one per pixel of the row.
    positions: Vec<f32>,
    /// Per segment, where its first and second integer go (`trash` when it has none).
    first_index: Vec<u32>,
    second_index: Vec<u32>,
    first_value: Vec<f32>,
    second_value: Vec<f32>,
    /// The output row plus one trash sample at its end.
    row: Vec<f32>,
}

/// Inverts `φ(x) = x + sign·d(x)` of one row into `out`.
fn invert_row(disparity: &[f32], sweep: &Sweep, scratch: &mut InvertScratch, out: &mut [f32]) {
    let width = disparity.len();
    if width < 2 {
        out.fill(f32::NAN);
        return;
    }
    if sweep.threshold <= 2.0 && width <= SMALL_LIMIT as usize {
        invert_row_short_segments(disparity, sweep, scratch, out);
        return;
    }
    out.fill(f32::NAN);
    let phi = &mut scratch.phi;
    phi.clear();
    phi.extend(disparity.iter().enumerate().map(|(x, &d)| x as u32 as f32 + sweep.sign * d));
    let last = (width - 1) as f32;
    let segments = phi.windows(2).enumerate();
    if sweeps_left_to_right(sweep.sign) {
        segments.for_each(|(x, ends)| write_segment(x, ends[0], ends[1], sweep.threshold, last, out));
    } else {
        segments.rev().for_each(|(x, ends)| write_segment(x, ends[0], ends[1], sweep.threshold, last, out));
    }
}

/// [`invert_row`] when segments are shorter than 2 px, so each covers at most two integers:
/// first every segment's (at most) two targets and values, in a loop without branches that
/// vectorises; then the writes in sweep order, also without branches (a missing target
/// writes to a trash sample). The values are [`write_segment`]'s, bit for bit.
fn invert_row_short_segments(disparity: &[f32], sweep: &Sweep, scratch: &mut InvertScratch, out: &mut [f32]) {
    let width = disparity.len();
    let segments = width - 1;
    let trash = width as u32;
    let InvertScratch { positions, first_index, second_index, first_value, second_value, row, .. } = scratch;
    for buffer in [&mut *first_index, &mut *second_index] {
        buffer.resize(segments, 0);
    }
    for buffer in [&mut *first_value, &mut *second_value] {
        buffer.resize(segments, 0.0);
    }
    let (sign, threshold, last) = (sweep.sign, sweep.threshold, (width - 1) as f32);
    if positions.len() != width {
        positions.clear();
        positions.extend((0..width).map(|x| x as u32 as f32));
    }
    let ends = disparity.iter().zip(&disparity[1..]).zip(positions.iter().zip(&positions[1..]));
    let targets = first_index.iter_mut().zip(second_index.iter_mut());
    let values = first_value.iter_mut().zip(second_value.iter_mut());
    for (
        (((&d_start, &d_end), (&source, &next)), (first_target, second_target)),
        (first_sample, second_sample),
    ) in ends.zip(targets).zip(values)
    {
        let start = source + sign * d_start;
        let end = next + sign * d_end;
        let length = end - start;
        let valid =
            (length > 0.0) & (length < threshold) & start.is_finite() & (end >= 0.0) & (start <= last);
        // Clamped into [0, last] whatever the ends hold (NaN clamps to 0); for valid segments
        // `first` and `to` are `write_segment`'s first and last integers (ceil and floor).
        let from = clamp_to_row(start, last);
        let nearest = round_small(from);
        let first = nearest + if nearest < from { 1.0 } else { 0.0 };
        let until = clamp_to_row(end, last);
        let nearest = round_small(until);
        let to = nearest - if nearest > until { 1.0 } else { 0.0 };
        let inverse = 1.0 / length;
        *first_sample = source + (first - start) * inverse;
        *second_sample = source + ((first + 1.0) - start) * inverse;
        *first_target = if valid & (first <= to) { small_index(first) } else { trash };
        *second_target = if valid & (first < to) { small_index(first + 1.0) } else { trash };
    }
    row.clear();
    row.resize(width + 1, f32::NAN);
    let writes = first_index.iter().zip(&*second_index).zip(first_value.iter().zip(&*second_value));
    let mut write = |((&first, &second), (&first_sample, &second_sample)): ((&u32, &u32), (&f32, &f32))| {
        row[first as usize] = first_sample;
        row[second as usize] = second_sample;
    };
    if sweeps_left_to_right(sweep.sign) {
        writes.for_each(&mut write);
    } else {
        writes.rev().for_each(&mut write);
    }
    out.copy_from_slice(&row[..width]);
}

/// `value` clamped to `[0, last]`, NaN to 0: two compare-and-selects (single `maxps` and
/// `minps` instructions, where `f32::max` and `f32::min` need four each for their NaN rule).
#[inline(always)]
fn clamp_to_row(value: f32, last: f32) -> f32 {
    let low = if value > 0.0 { value } else { 0.0 };
    if low < last { low } else { last }
}

/// Writes the segment from source `x` (landing at `start`) to `x + 1` (at `end`) into `out`:
/// every integer of `[start, end]` that is a pixel of the row (`last` = its last index) gets
/// `x + (x_α − start) / (end − start)`. Rejected unless `0 < end − start < threshold` with
/// finite ends (NaN and Inf fail the comparisons or give a non-finite length).
#[inline(always)]
fn write_segment(x: usize, start: f32, end: f32, threshold: f32, last: f32, out: &mut [f32]) {
    let length = end - start;
    if !(length > 0.0 && length < threshold && start.is_finite() && end >= 0.0 && start <= last) {
        return;
    }
    // Both ends are finite and the span meets [0, last]: clamping in floating point first,
    // the casts truncate non-negative values (their floor); no `ceil`/`floor` calls.
    let from = start.max(0.0);
    let truncated = from as u32;
    let first = (truncated + u32::from((truncated as f32) < from)) as usize;
    let to = end.min(last) as u32 as usize;
    if first > to {
        return;
    }
    let inverse = 1.0 / length;
    let source = x as u32 as f32;
    for (x_alpha, value) in (first..).zip(&mut out[first..=to]) {
        *value = source + (x_alpha as u32 as f32 - start) * inverse;
    }
}

/// Fills unknown (non-finite) disparities along each scanline with the block matcher's rule:
/// the smaller (= farther) of the nearest known values to the left and right; at the row
/// ends, the nearest known value. A row with no known value at all stays unknown (NaN).
pub fn fill_unknown_disparity(disparity: &Plane) -> Plane {
    let (width, height) = disparity.size();
    let mut filled = Plane::zeros(width, height);
    if width == 0 {
        return filled;
    }
    let band = width * rows_per_band(height);
    filled.data_mut().par_chunks_mut(band).zip(disparity.data().par_chunks(band)).for_each(|(out, rows)| {
        out.copy_from_slice(rows);
        out.chunks_exact_mut(width).for_each(fill_row_farther);
    });
    filled
}

/// [`fill_unknown_disparity`] on one row, in place.
pub(crate) fn fill_row_farther(row: &mut [f32]) {
    if row.iter().all(|value| value.is_finite()) {
        return;
    }
    let mut previous: Option<f32> = None;
    let mut x = 0;
    while x < row.len() {
        if row[x].is_finite() {
            previous = Some(row[x]);
            x += 1;
            continue;
        }
        let run_end = row[x..].iter().position(|value| value.is_finite()).map_or(row.len(), |run| x + run);
        let next = row.get(run_end).copied();
        let value = match (previous, next) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) => a,
            (None, Some(b)) => b,
            (None, None) => f32::NAN,
        };
        row[x..run_end].fill(value);
        x = run_end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row_plane(values: &[f32]) -> Plane {
        Plane::from_vec(values.len(), 1, values.to_vec()).unwrap()
    }

    fn params(alpha: f32) -> BackwardMapParams {
        BackwardMapParams { alpha, mode: SynthesisMode::Paper, ..BackwardMapParams::DEFAULT }
    }

    #[test]
    fn fill_takes_the_farther_neighbour_and_the_nearest_at_row_ends() {
        let nan = f32::NAN;
        let plane = row_plane(&[nan, 3.0, nan, nan, 7.0, nan, f32::INFINITY]);
        let filled = fill_unknown_disparity(&plane);
        assert_eq!(filled.data(), &[3.0, 3.0, 3.0, 3.0, 7.0, 7.0, 7.0]);
        let empty = fill_unknown_disparity(&row_plane(&[nan, nan]));
        assert!(empty.data().iter().all(|v| v.is_nan()));
    }

    #[test]
    fn constant_disparity_gives_a_shifted_identity() {
        let d = Plane::filled(12, 2, 4.0);
        let maps = backward_maps(&d, &d, &params(0.5)).unwrap();
        let left = maps.left.unwrap();
        let right = maps.right.unwrap();
        for x in 0..12 {
            // φ_l(x) = x − 2 → source x_α + 2; φ_r(x) = x + 2 → source x_α − 2.
            let expect_left = if x + 2 < 12 { (x + 2) as f32 } else { f32::NAN };
            let expect_right = if x >= 2 { (x - 2) as f32 } else { f32::NAN };
            assert!(left.get(x, 1) == expect_left || (expect_left.is_nan() && left.get(x, 1).is_nan()));
            assert!(right.get(x, 1) == expect_right || (expect_right.is_nan() && right.get(x, 1).is_nan()));
        }
    }

    #[test]
    fn cameras_leave_out_the_unused_map_and_ignore_unknown_disparity() {
        let d = Plane::filled(5, 3, f32::NAN);
        let at_left = backward_maps(&d, &d, &params(0.0)).unwrap();
        assert!(at_left.right.is_none());
        assert_eq!(at_left.left.unwrap().row(2), &[0.0, 1.0, 2.0, 3.0, 4.0]);
        let at_right = backward_maps(&d, &d, &params(1.0)).unwrap();
        assert!(at_right.left.is_none());
        assert_eq!(at_right.right.unwrap().row(0), &[0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn segments_at_the_expansion_threshold_are_discontinuities() {
        // φ_l with alpha 1 (left map at alpha just below 1 is not needed; use alpha 0.5 and d·2).
        // d = [0, 0, -4, -4]: φ = [0, 1, 4, 5] → segment 1→2 has length 3 > 2: rejected.
        let d = row_plane(&[0.0, 0.0, -4.0, -4.0, -4.0, -4.0]);
        let map = backward_maps(&d, &d, &params(0.5)).unwrap().left.unwrap();
        assert_eq!(&map.data()[..2], &[0.0, 1.0]);
        assert!(map.data()[2].is_nan() && map.data()[3].is_nan());
        assert_eq!(&map.data()[4..], &[2.0, 3.0]);
        // Exactly at the threshold (length 2) is rejected too: the test is strict.
        let d = row_plane(&[0.0, 0.0, -2.0, -2.0]);
        let map = backward_maps(&d, &d, &params(0.5)).unwrap().left.unwrap();
        assert!(map.data()[2].is_nan(), "{:?}", map.data());
        assert_eq!(map.data()[3], 2.0);
    }

    #[test]
    fn extreme_disparities_write_nothing_and_never_panic() {
        let values = [1e6, -1e6, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, f32::MAX, f32::MIN];
        for &value in &values {
            let d = Plane::filled(7, 2, value);
            for alpha in [0.25, 0.5, 0.75] {
                let maps = backward_maps(&d, &d, &params(alpha)).unwrap();
                for map in [maps.left.unwrap(), maps.right.unwrap()] {
                    assert!(map.data().iter().all(|v| v.is_nan()), "d = {value}: {:?}", map.data());
                }
            }
        }
        for size in [(1, 1), (1, 9), (9, 1)] {
            let d = Plane::filled(size.0, size.1, 1.0);
            let maps = backward_maps(&d, &d, &params(0.5)).unwrap();
            assert!(maps.left.unwrap().data().iter().all(|v| v.is_nan() || (0.0..9.0).contains(v)));
        }
    }

    #[test]
    fn invalid_parameters_and_sizes_are_named() {
        let d = Plane::zeros(4, 4);
        let bad = BackwardMapParams { alpha: f32::NAN, ..BackwardMapParams::DEFAULT };
        let err = backward_maps(&d, &d, &bad).unwrap_err().to_string();
        assert!(err.contains("`alpha`"), "{err}");
        let bad = BackwardMapParams { expansion_threshold: 0.5, ..BackwardMapParams::DEFAULT };
        let err = backward_maps(&d, &d, &bad).unwrap_err().to_string();
        assert!(err.contains("`expansion_threshold`"), "{err}");
        let err = backward_maps(&d, &Plane::zeros(4, 3), &params(0.5)).unwrap_err().to_string();
        assert!(err.contains("right disparity map"), "{err}");
        assert!(backward_maps(&Plane::zeros(0, 3), &Plane::zeros(0, 3), &params(0.5)).is_err());
    }

    #[test]
    fn inverse_of_a_piecewise_linear_forward_map_is_analytic() {
        // d_l is piecewise linear and continuous: slope −0.5 up to x = 20, then +0.4.
        // At alpha 0.5, φ(x) = x − 0.5·d(x) has slopes 1.25 and 0.8 (both below e = 2).
        let d = |x: f32| if x <= 20.0 { 3.0 - 0.5 * x } else { -7.0 + 0.4 * (x - 20.0) };
        let width = 48;
        let plane = Plane::from_fn(width, 1, |x, _| d(x as f32));
        let map = backward_maps(&plane, &plane, &params(0.5)).unwrap().left.unwrap();
        let phi_at_20 = 20.0 - 0.5 * d(20.0);
        for x_alpha in 0..width {
            let target = x_alpha as f32;
            // Invert each linear piece analytically.
            let source =
                if target <= phi_at_20 { (target + 1.5) / 1.25 } else { 20.0 + (target - phi_at_20) / 0.8 };
            let got = map.get(x_alpha, 0);
            if (0.0..=(width - 1) as f32).contains(&source) && target >= -1.5 {
                assert!((got - source).abs() < 1e-4, "x_α {x_alpha}: {got} vs {source}");
            } else {
                assert!(got.is_nan(), "x_α {x_alpha}: {got} should be unseen");
            }
        }
    }

    #[test]
    fn keep_nearer_compares_a_remaps_disparities_not_its_shifts() {
        use crate::retarget::{Curve, Remap};
        // p = r: slopes 0.9 and 0.4, a view at nominal 0.25. At d = 60 the linear maps' implied
        // disparities are p/α = 136 and (d − p)/(1 − α) ≈ 34.7: one surface all the same.
        let curve = Curve::new(&[[0.0, 0.0], [20.0, 18.0], [100.0, 50.0]]).unwrap();
        let params = BackwardMapParams {
            alpha: 0.25,
            remap: Some(Remap { curve, weights: [0.0, 1.0] }),
            ..params(0.25)
        };
        let keep = Enhancements { keep_nearer: true, ..Enhancements::NONE };
        let maps_of = |left: f32, right: f32| {
            let (left, right) = (Plane::filled(100, 1, left), Plane::filled(100, 1, right));
            let maps = backward_maps_with(&left, &right, &params, keep).unwrap();
            (maps.left.unwrap().get(40, 0), maps.right.unwrap().get(40, 0))
        };
        let (left, right) = maps_of(60.0, 60.0);
        assert!(left.is_finite() && right.is_finite(), "one surface: {left}, {right}");
        // The right view's 5 px against the left's 60: the farther (right) source goes.
        let (left, right) = maps_of(60.0, 5.0);
        assert!(left.is_finite() && right.is_nan(), "two surfaces: {left}, {right}");
    }

    /// The sweep result of one row, next to a brute-force z-buffer on interpolated disparity.
    fn z_buffer_row(disparity: &[f32], alpha: f32, side: Side) -> Vec<f32> {
        let width = disparity.len();
        let sign = if side == Side::Left { -alpha } else { 1.0 - alpha };
        let mut source = vec![f32::NAN; width];
        let mut depth = vec![f32::NEG_INFINITY; width];
        for x in 0..width.saturating_sub(1) {
            let (start, end) = (x as f32 + sign * disparity[x], (x + 1) as f32 + sign * disparity[x + 1]);
            let length = end - start;
            if !(length > 0.0 && length < 2.0) {
                continue;
            }
            for x_alpha in 0..width {
                let target = x_alpha as f32;
                if target < start || target > end {
                    continue;
                }
                let t = (target - start) / length;
                let z = disparity[x] + t * (disparity[x + 1] - disparity[x]);
                if z > depth[x_alpha] {
                    depth[x_alpha] = z;
                    source[x_alpha] = x as f32 + t;
                }
            }
        }
        source
    }

    proptest::proptest! {
        #[test]
        fn painter_sweep_equals_a_z_buffer(
            row in proptest::collection::vec(0u8..24, 2..40),
            alpha_steps in -8i8..=16,
        ) {
            // Quarter-pixel disparities with large jumps (occlusions and disocclusions), at
            // alphas on an eighth grid from −1 to 2 (extrapolation included), the cameras
            // (identity maps) aside.
            proptest::prop_assume!(alpha_steps != 0 && alpha_steps != 8);
            let disparity: Vec<f32> = row.iter().map(|&v| f32::from(v) * 0.75).collect();
            let alpha = f32::from(alpha_steps) / 8.0;
            let plane = Plane::from_vec(disparity.len(), 1, disparity.clone()).unwrap();
            let maps = backward_maps(&plane, &plane, &params(alpha)).unwrap();
            for (side, map) in [(Side::Left, maps.left.unwrap()), (Side::Right, maps.right.unwrap())] {
                let expected = z_buffer_row(&disparity, alpha, side);
                for (x, (&got, &want)) in map.data().iter().zip(&expected).enumerate() {
                    proptest::prop_assert!(
                        (got.is_nan() && want.is_nan()) || (got - want).abs() < 1e-3,
                        "{side:?} x {x}: sweep {got}, z-buffer {want}, d {disparity:?}"
                    );
                }
            }
        }
    }
}
