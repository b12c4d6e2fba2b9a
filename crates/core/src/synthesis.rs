//! Stage 2: synthesis. Samples both originals through the backward maps, blends them by
//! alpha and fills the remaining holes along the scanline.
//!
//! Paper mode, per pixel of the new view: sample the left image at the left backward map and
//! the right image at the right one by linear interpolation along x. Both valid:
//! `(1−α)·I_l + α·I_r`; one valid: that one; none (a hole): linear interpolation between the
//! nearest valid pixels of the same row, the nearest one at the row ends. A row with no
//! valid pixel at all (all disparities unknown) falls back to the unwarped blend
//! `(1−α)·I_l(x) + α·I_r(x)` of the same pixel.
//!
//! Non-finite input samples are not repaired: the pixels that sample one (and holes filled
//! from them) are non-finite too. Finite inputs always give finite outputs.
//!
//! This module holds synthesis itself, with its visibility codes, hole filling and edge
//! smoothing; which improvements run ([`Enhancements`]) is stage 1's configuration, in
//! [`backward_map`](crate::backward_map), and the row sampler it shares with confidence is
//! [`sampling`](crate::sampling).
//!
//! **How it runs.** Bands of rows in parallel. Per row, each view's taps are planned for the
//! whole row in a loop that vectorises, then each view's channels are sampled for the whole
//! row (the sampler's `sample_row_taps`: 8 pixels at once where their taps are consecutive)
//! and blended by visibility with selects; hole runs are found once per row. For edge smoothing each band
//! keeps the new view's disparity of its rows (plus one row above and below) and lists its
//! edge pixels; only those are visited, their means computed from the unsmoothed image
//! before any is written.
//! `synthesis/reference.rs` keeps the straightforward implementation; tests check the two
//! agree (bit for bit, up to the sign of a zero).

use rayon::prelude::*;

use crate::backward_map::{BackwardMaps, Enhancements, blend_weights, is_beyond};
use crate::error::Result;
use crate::image::{Image, Plane, rows_per_band, written};
use crate::sampling::{RowTaps, Views, sample_row_taps};

mod hole_mean;
#[cfg(test)]
mod reference;

pub use self::hole_mean::HOLE_MEAN_ROWS;

/// Disparity difference (pixels) under which the two sides of a hole count as one surface.
pub const SIMILAR_DEPTH_PX: f32 = 2.0;
/// Disparity jump (pixels) between 4-neighbours that makes a depth edge. Smaller jumps are
/// slanted surfaces, whose texture smoothing would only blur (2 px measured 0.2 dB worse).
pub const EDGE_JUMP_PX: f32 = 4.0;
/// Weight of the pixel itself in [`Enhancements::edge_smoothing`]'s 3×3 kernel, its 8
/// neighbours weighing 1 each: half the pixel, half its neighbourhood (a plain 3×3 mean,
/// weight 1, measured 0.1–0.2 dB worse).
pub const EDGE_CENTRE_WEIGHT: f32 = 8.0;

/// Where each pixel of the synthesized view came from (stored as `f32` codes in a [`Plane`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Visibility {
    /// Seen from neither view: filled along the scanline.
    Hole = 0,
    /// Seen from the left view only.
    LeftOnly = 1,
    /// Seen from the right view only.
    RightOnly = 2,
    /// Seen from both views: blended.
    Both = 3,
}

impl Visibility {
    /// The visibility of a pixel seen (or not) from each view.
    pub const fn from_flags(left: bool, right: bool) -> Self {
        // The code is the discriminant, so this match compiles to nothing (a match on the
        // pair of flags compiles to branches).
        match left as u8 | (right as u8) << 1 {
            0 => Self::Hole,
            1 => Self::LeftOnly,
            2 => Self::RightOnly,
            _ => Self::Both,
        }
    }

    /// The visibility stored as code `value` in a mask plane (anything unknown is a hole).
    pub fn from_code(value: f32) -> Self {
        match value as u8 {
            1 => Self::LeftOnly,
            2 => Self::RightOnly,
            3 => Self::Both,
            _ => Self::Hole,
        }
    }

    /// The `f32` code of this visibility in a mask plane.
    pub const fn code(self) -> f32 {
        self as u8 as f32
    }
}

/// The synthesized view and its visibility mask.
#[derive(Debug, Clone, PartialEq)]
pub struct Synthesis {
    /// The new view.
    pub image: Image,
    /// [`Visibility`] code of each pixel.
    pub mask: Plane,
}

/// Nothing yet (a 0×0 view): a workspace for [`synthesize_into`].
impl Default for Synthesis {
    fn default() -> Self {
        Self { image: Image::zeros(0, 0, 0), mask: Plane::default() }
    }
}

/// Synthesizes the view at `maps.alpha` from the two originals.
///
/// Errors when the images differ in shape, or the maps in size from the images, or a map
/// needed at this alpha (the left one below 1, the right one above 0) is missing.
pub fn synthesize(left: &Image, right: &Image, maps: &BackwardMaps) -> Result<Synthesis> {
    synthesize_with(left, right, maps, maps.mode.enhancements())
}

/// [`synthesize`] into `synthesis`, reusing its planes when they have the frame's shape (a
/// sequence allocates them once; see [`Plane::reshape`]). Every sample is written; on error
/// `synthesis` is unchanged.
pub fn synthesize_into(
    synthesis: &mut Synthesis,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
) -> Result<()> {
    write_synthesis(synthesis, left, right, maps, maps.mode.enhancements())
}

/// [`synthesize`] with an explicit choice of improvements (to measure each one).
pub fn synthesize_with(
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    enhancements: Enhancements,
) -> Result<Synthesis> {
    written(|synthesis| write_synthesis(synthesis, left, right, maps, enhancements))
}

/// The one implementation of the functions above: synthesizes into `synthesis`.
fn write_synthesis(
    synthesis: &mut Synthesis,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    enhancements: Enhancements,
) -> Result<()> {
    let views = Views::new(left, right, maps)?;
    let (width, height) = left.size();
    let Synthesis { image, mask } = synthesis;
    image.reshape(width, height, left.channels());
    mask.reshape(width, height);
    let bands = split_bands(image, mask);
    // With edge smoothing, each band lists its depth-edge pixels (found from the new view's
    // disparity while the band is in cache); their means are computed once all are written.
    let edges = if enhancements.cubic_sampling {
        synthesize_bands::<4>(&views, bands, enhancements)
    } else {
        synthesize_bands::<2>(&views, bands, enhancements)
    };
    if enhancements.edge_smoothing {
        smooth_depth_edges(image, &edges);
    }
    if enhancements.hole_mean_beyond && is_beyond(maps.alpha) {
        hole_mean::average_hole_columns(image, mask);
    }
    Ok(())
}

/// A band of output rows: its first row, its mask and its rows of every channel, all
/// row-major over the band.
struct Band<'a> {
    first_row: usize,
    mask: &'a mut [f32],
    channels: Vec<&'a mut [f32]>,
}

/// Splits an image and its mask into bands of rows written in parallel.
fn split_bands<'a>(image: &'a mut Image, mask: &'a mut Plane) -> Vec<Band<'a>> {
    let (width, height, channels) = (image.width(), image.height(), image.channels());
    let rows = rows_per_band(height);
    let band = width * rows;
    let mut bands: Vec<Band<'a>> = mask
        .data_mut()
        .chunks_mut(band)
        .enumerate()
        .map(|(index, mask)| Band { first_row: index * rows, mask, channels: Vec::with_capacity(channels) })
        .collect();
    for plane in image.planes_mut() {
        for (band, chunk) in bands.iter_mut().zip(plane.data_mut().chunks_mut(band)) {
            band.channels.push(chunk);
        }
    }
    bands
}

/// Samples and blends `C` channels (from `first_channel`) of row `y` into `outputs`, holes
/// left at 0: each view's channels are sampled at its taps (planned in `taps`) for the whole
/// row, the right view's into `right_samples`, then blended by visibility in a loop without
/// branches.
fn sample_pixels<const N: usize, const C: usize>(
    views: &Views,
    y: usize,
    first_channel: usize,
    taps: &(RowTaps<N>, RowTaps<N>),
    visibility: &[Visibility],
    right_samples: &mut [Vec<f32>; 4],
    outputs: &mut [&mut [f32]; C],
) {
    let width = visibility.len();
    let lefts: [&[f32]; C] = std::array::from_fn(|c| views.left.plane(first_channel + c).row(y));
    let rights: [&[f32]; C] = std::array::from_fn(|c| views.right.plane(first_channel + c).row(y));
    let (left_taps, right_taps) = taps;
    sample_row_taps(left_taps, lefts, outputs.each_mut().map(|output| &mut output[..width]));
    let [a, b, c, d] = right_samples;
    let mut samples = [a, b, c, d].into_iter();
    let mut right_rows: [&mut [f32]; C] =
        std::array::from_fn(|_| &mut samples.next().expect("at most four channels")[..width]);
    sample_row_taps(right_taps, rights, right_rows.each_mut().map(|row| &mut **row));
    let (weight_left, weight_right) = blend_weights(views.alpha);
    for (output, right) in outputs.iter_mut().zip(&right_rows) {
        for ((value, &right), &visibility) in output[..width].iter_mut().zip(&right[..width]).zip(visibility)
        {
            let left = *value;
            let both = weight_left * left + weight_right * right;
            // Selects on the visibility code, not a `match` (which compiles to branches).
            let code = visibility as u8;
            let seen_left = if code == Visibility::Both as u8 { both } else { left };
            let seen = if code & Visibility::LeftOnly as u8 != 0 { seen_left } else { right };
            *value = if code == Visibility::Hole as u8 { 0.0 } else { seen };
        }
    }
}

/// Scratch of one worker, reused across rows.
struct RowScratch<const N: usize> {
    /// The taps of the left and the right view.
    taps: (RowTaps<N>, RowTaps<N>),
    visibility: Vec<Visibility>,
    /// The row's runs of holes, `start..end`.
    holes: Vec<(usize, usize)>,
    /// The row's implied disparity when the band keeps none.
    disparity: Vec<f32>,
    /// With edge smoothing: the band's disparity, with one row above and below it.
    band_disparity: Vec<f32>,
    /// The depth-edge flags of one row.
    edges: Vec<bool>,
    /// Sources of a view without a map (not needed at this alpha): unseen everywhere.
    unseen: Vec<f32>,
    /// The right view's samples of up to four channels of a row.
    samples: [Vec<f32>; 4],
}

impl<const N: usize> RowScratch<N> {
    fn new(width: usize) -> Self {
        Self {
            taps: (RowTaps::new(width), RowTaps::new(width)),
            visibility: vec![Visibility::Hole; width],
            holes: Vec::new(),
            disparity: vec![0.0; width],
            band_disparity: Vec::new(),
            edges: vec![false; width],
            unseen: vec![f32::NAN; width],
            samples: std::array::from_fn(|_| vec![0.0; width]),
        }
    }
}

/// Samples, blends and fills every band; with edge smoothing, returns each band's depth-edge
/// pixels (indices into a plane), in band order.
fn synthesize_bands<const N: usize>(
    views: &Views,
    bands: Vec<Band>,
    enhancements: Enhancements,
) -> Vec<Vec<usize>> {
    let (width, height) = views.left.size();
    bands
        .into_par_iter()
        .map_init(
            || RowScratch::<N>::new(width),
            |scratch, band| {
                let Band { first_row, mask, mut channels } = band;
                let rows = mask.len() / width;
                let smoothing = enhancements.edge_smoothing;
                // Row `first_row + r` of the band's disparity is row `r + 1` of `band_disparity`.
                let mut band_disparity = std::mem::take(&mut scratch.band_disparity);
                band_disparity.resize(if smoothing { (rows + 2) * width } else { 0 }, 0.0);
                for (row_in_band, mask_row) in mask.chunks_exact_mut(width).enumerate() {
                    let range = row_in_band * width..(row_in_band + 1) * width;
                    let disparity_row =
                        smoothing.then(|| &mut band_disparity[range.start + width..range.end + width]);
                    let mut channel_rows: Vec<&mut [f32]> =
                        channels.iter_mut().map(|channel| &mut channel[range.clone()]).collect();
                    let row =
                        OutputRow { y: first_row + row_in_band, mask: mask_row, disparity: disparity_row };
                    synthesize_row::<N>(views, enhancements, scratch, row, &mut channel_rows);
                }
                let edges = if smoothing {
                    let last = first_row + rows;
                    if first_row > 0 {
                        row_disparity(views, first_row - 1, scratch, &mut band_disparity[..width]);
                    }
                    if last < height {
                        row_disparity(views, last, scratch, &mut band_disparity[(rows + 1) * width..]);
                    }
                    band_depth_edges(&band_disparity, first_row, rows, height, &mut scratch.edges)
                } else {
                    Vec::new()
                };
                scratch.band_disparity = band_disparity;
                edges
            },
        )
        .collect()
}

/// The new view's disparity along row `y`, as [`synthesize_row`] computes it, into `out`.
fn row_disparity<const N: usize>(views: &Views, y: usize, scratch: &mut RowScratch<N>, out: &mut [f32]) {
    let left_sources = views.left_map.map_or(&scratch.unseen[..], |map| map.row(y));
    let right_sources = views.right_map.map_or(&scratch.unseen[..], |map| map.row(y));
    let mut any_visible = false;
    for ((visibility, &left), &right) in scratch.visibility.iter_mut().zip(left_sources).zip(right_sources) {
        *visibility = Visibility::from_flags(left.is_finite(), right.is_finite());
        any_visible |= *visibility != Visibility::Hole;
    }
    if !any_visible {
        out.fill(f32::NAN);
        return;
    }
    find_holes(&scratch.visibility, &mut scratch.holes);
    implied_disparity_row(views.alpha, left_sources, right_sources, out);
    fill_disparity_holes(out, &scratch.holes);
}

/// The depth-edge pixels (plane indices) of the `rows` rows from `first_row`, whose
/// disparity `band_disparity` holds with one row on each side (unused at the image borders).
fn band_depth_edges(
    band_disparity: &[f32],
    first_row: usize,
    rows: usize,
    height: usize,
    edges: &mut [bool],
) -> Vec<usize> {
    let width = edges.len();
    let row = |r: usize| &band_disparity[r * width..(r + 1) * width];
    let mut indices = Vec::new();
    for r in 1..=rows {
        let y = first_row + r - 1;
        let up = (y > 0).then(|| row(r - 1));
        let down = (y + 1 < height).then(|| row(r + 1));
        mark_depth_edges(row(r), [up, down], edges);
        // Edges are rare: blocks without any are skipped with one vectorised test each.
        const BLOCK: usize = 32;
        for (block_index, block) in edges.chunks(BLOCK).enumerate() {
            if block.iter().fold(false, |any, &edge| any | edge) {
                let start = y * width + block_index * BLOCK;
                indices.extend(block.iter().enumerate().filter_map(|(x, &edge)| edge.then_some(start + x)));
            }
        }
    }
    indices
}

/// One row of the outputs.
struct OutputRow<'a> {
    y: usize,
    mask: &'a mut [f32],
    disparity: Option<&'a mut [f32]>,
}

/// Samples, blends and fills one row of every channel.
fn synthesize_row<const N: usize>(
    views: &Views,
    enhancements: Enhancements,
    scratch: &mut RowScratch<N>,
    row: OutputRow,
    channel_rows: &mut [&mut [f32]],
) {
    let OutputRow { y, mask, disparity } = row;
    let left_sources = views.left_map.map_or(&scratch.unseen[..], |map| map.row(y));
    let right_sources = views.right_map.map_or(&scratch.unseen[..], |map| map.row(y));
    let mut any_visible = false;
    for (((visibility, code), &left), &right) in
        scratch.visibility.iter_mut().zip(mask.iter_mut()).zip(left_sources).zip(right_sources)
    {
        *visibility = Visibility::from_flags(left.is_finite(), right.is_finite());
        *code = visibility.code();
        any_visible |= *visibility != Visibility::Hole;
    }
    let (weight_left, weight_right) = blend_weights(views.alpha);
    if !any_visible {
        for (c, out) in channel_rows.iter_mut().enumerate() {
            let (left_row, right_row) = (views.left.plane(c).row(y), views.right.plane(c).row(y));
            for ((value, &l), &r) in out.iter_mut().zip(left_row).zip(right_row) {
                *value = weight_left * l + weight_right * r;
            }
        }
        if let Some(disparity) = disparity {
            disparity.fill(f32::NAN);
        }
        return;
    }
    find_holes(&scratch.visibility, &mut scratch.holes);
    let fill = HoleFill::of(enhancements, views.alpha);
    let needs_disparity = fill != HoleFill::Interpolate || disparity.is_some();
    let disparity = disparity.unwrap_or(&mut scratch.disparity[..]);
    if needs_disparity {
        implied_disparity_row(views.alpha, left_sources, right_sources, disparity);
    }
    scratch.taps.0.plan(left_sources);
    scratch.taps.1.plan(right_sources);
    let (taps, visibility, samples) = (&scratch.taps, &scratch.visibility[..], &mut scratch.samples);
    match channel_rows {
        [r, g, b] => sample_pixels::<N, 3>(views, y, 0, taps, visibility, samples, &mut [r, g, b]),
        [r, g, b, a] => sample_pixels::<N, 4>(views, y, 0, taps, visibility, samples, &mut [r, g, b, a]),
        _ => {
            for (c, out) in channel_rows.iter_mut().enumerate() {
                sample_pixels::<N, 1>(views, y, c, taps, visibility, samples, &mut [out]);
            }
        }
    }
    for out in channel_rows.iter_mut() {
        fill_holes(fill, out, &scratch.holes, disparity);
    }
    if needs_disparity {
        fill_disparity_holes(disparity, &scratch.holes);
    }
}

/// The disparity of each new-view pixel implied by its backward-map sources: from the left
/// view `x = s − α·d`, from the right one `x = s + (1−α)·d`. The nearer of the two when both
/// see it; NaN when neither does (or at a camera, where it is not defined).
fn implied_disparity_row(alpha: f32, left: &[f32], right: &[f32], disparity: &mut [f32]) {
    let (use_left, use_right) = (alpha != 0.0, alpha != 1.0);
    let right_scale = 1.0 - alpha;
    for (x, ((value, &left), &right)) in disparity.iter_mut().zip(left).zip(right).enumerate() {
        let x = x as u32 as f32;
        let from_left = if use_left && left.is_finite() { (left - x) / alpha } else { f32::NAN };
        let from_right = if use_right && right.is_finite() { (x - right) / right_scale } else { f32::NAN };
        // `max` returns the other operand when one is NaN: the one valid value, if any.
        *value = from_left.max(from_right);
    }
}

/// The maximal runs of holes `start..end` of a row, into `holes`.
fn find_holes(visibility: &[Visibility], holes: &mut Vec<(usize, usize)>) {
    holes.clear();
    let width = visibility.len();
    let mut x = 0;
    while x < width {
        match visibility[x..].iter().position(|&v| v == Visibility::Hole) {
            None => break,
            Some(offset) => {
                let start = x + offset;
                let end = visibility[start..]
                    .iter()
                    .position(|&v| v != Visibility::Hole)
                    .map_or(width, |n| start + n);
                holes.push((start, end));
                x = end;
            }
        }
    }
}

/// How a row's holes are filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HoleFill {
    /// Linear interpolation across the row (the paper's rule).
    Interpolate,
    /// [`Enhancements::background_fill`]: the farther side's value.
    Background,
    /// [`Enhancements::texture_fill`], beyond a camera: the farther side's texture mirrored.
    Texture,
}

impl HoleFill {
    /// The rule `enhancements` give at `alpha`: beyond a camera (`alpha` outside `[0, 1]`)
    /// the texture or the value of the background side when asked; else, anywhere, the
    /// background side's value when asked; else interpolation.
    pub(crate) fn of(enhancements: Enhancements, alpha: f32) -> Self {
        let beyond = is_beyond(alpha);
        if beyond && enhancements.texture_fill {
            Self::Texture
        } else if enhancements.background_fill || (beyond && enhancements.background_beyond) {
            Self::Background
        } else {
            Self::Interpolate
        }
    }
}

/// Fills the row's holes `holes` (its maximal runs, in order) by `fill`; `disparity` is the
/// row's implied disparity (NaN in holes), unused by [`HoleFill::Interpolate`].
pub(crate) fn fill_holes(fill: HoleFill, row: &mut [f32], holes: &[(usize, usize)], disparity: &[f32]) {
    for (index, &(start, end)) in holes.iter().enumerate() {
        match fill {
            HoleFill::Interpolate => interpolate_hole(row, start, end),
            HoleFill::Background => fill_hole_background(row, start, end, disparity),
            HoleFill::Texture => fill_hole_texture(row, holes, index, disparity),
        }
    }
}

/// How far (pixels of disparity) the background run `fill_hole_texture` copies from may
/// depart from the disparity at the hole's border: a slanted background stays one surface.
pub const BACKGROUND_RUN_PX: f32 = 4.0;

/// Fills hole `holes[index]` by extending the texture of the background side: the pixels
/// beside the hole on its farther side (smaller disparity; at a row end, the one side), as far
/// as they are no hole and stay within [`BACKGROUND_RUN_PX`] of the border pixel's disparity,
/// are mirrored across the border (back and forth when that run is shorter than the hole), so
/// the texture continues without a seam. A hole whose sides lie within [`SIMILAR_DEPTH_PX`] of
/// each other is one surface: interpolated.
fn fill_hole_texture(row: &mut [f32], holes: &[(usize, usize)], index: usize, disparity: &[f32]) {
    let (start, end) = holes[index];
    let width = row.len();
    let background_after = match (start.checked_sub(1), (end < width).then_some(end)) {
        (Some(b), Some(a)) if (disparity[b] - disparity[a]).abs() <= SIMILAR_DEPTH_PX => {
            return interpolate_hole(row, start, end);
        }
        (Some(b), Some(a)) => disparity[a] < disparity[b],
        (Some(_), None) => false,
        (None, Some(_)) => true,
        (None, None) => return,
    };
    let same_surface =
        |x: usize, border: usize| (disparity[x] - disparity[border]).abs() <= BACKGROUND_RUN_PX;
    if background_after {
        let limit = holes.get(index + 1).map_or(width, |&(next, _)| next);
        let run = (end..limit).take_while(|&x| same_surface(x, end)).count().max(1);
        for x in start..end {
            row[x] = row[end + (end - 1 - x) % run];
        }
    } else {
        let limit = index.checked_sub(1).map_or(0, |previous| holes[previous].1);
        let border = start - 1;
        let run = (limit..start).rev().take_while(|&x| same_surface(x, border)).count().max(1);
        for x in (start..end).rev() {
            row[x] = row[border - (x - start) % run];
        }
    }
}

/// [`fill_holes`]' background rule for the one hole `start..end`: across a hole whose two
/// sides lie within [`SIMILAR_DEPTH_PX`] of each other, linear interpolation; otherwise the
/// farther side's value (smaller disparity) extends over the whole hole. Row ends extend the
/// nearest pixel.
fn fill_hole_background(row: &mut [f32], start: usize, end: usize, disparity: &[f32]) {
    let before = start.checked_sub(1);
    let after = (end < row.len()).then_some(end);
    match (before, after) {
        (Some(b), Some(a)) if (disparity[b] - disparity[a]).abs() > SIMILAR_DEPTH_PX => {
            let source = if disparity[b] < disparity[a] { b } else { a };
            let value = row[source];
            row[start..end].fill(value);
        }
        _ => interpolate_hole(row, start, end),
    }
}

/// The new view's disparity in holes: the farther of the two sides (the surface a
/// disocclusion uncovers), the nearest side at the row ends.
fn fill_disparity_holes(disparity: &mut [f32], holes: &[(usize, usize)]) {
    for &(start, end) in holes {
        fill_disparity_hole(disparity, start, end);
    }
}

/// [`fill_disparity_holes`] for the one hole `start..end`.
pub(crate) fn fill_disparity_hole(disparity: &mut [f32], start: usize, end: usize) {
    let before = start.checked_sub(1).map(|b| disparity[b]);
    let after = disparity.get(end).copied();
    let value = match (before, after) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => f32::NAN,
    };
    disparity[start..end].fill(value);
}

/// Linear interpolation across the hole `start..end` between its valid neighbours (the
/// nearest one at a row end; nothing when the row has none).
fn interpolate_hole(row: &mut [f32], start: usize, end: usize) {
    match (start.checked_sub(1), (end < row.len()).then_some(end)) {
        (Some(before), Some(after)) => {
            let (a, b) = (row[before], row[after]);
            let span = (after - before) as f32;
            for (offset, value) in row[start..end].iter_mut().enumerate() {
                *value = a + (b - a) * ((start + offset - before) as f32 / span);
            }
        }
        (Some(before), None) => {
            let a = row[before];
            row[start..end].fill(a);
        }
        (None, Some(after)) => {
            let b = row[after];
            row[start..end].fill(b);
        }
        (None, None) => {}
    }
}

/// Replaces each depth-edge pixel (`edges`, plane indices listed by band: pixels on either
/// side of a 4-neighbour whose disparity differs by more than [`EDGE_JUMP_PX`]) by the 3×3
/// weighted mean ([`EDGE_CENTRE_WEIGHT`]) of the unsmoothed image (borders replicated).
///
/// Edge pixels are few: the bands compute their means reading the unsmoothed image, then the
/// means are written, so no copy of the image is needed.
fn smooth_depth_edges(image: &mut Image, edges: &[Vec<usize>]) {
    let width = image.width();
    let source = &*image;
    let smoothed: Vec<Vec<f32>> = edges
        .par_iter()
        .map(|indices| {
            let mut means = Vec::with_capacity(indices.len() * source.channels());
            for &index in indices {
                let (x, y) = (index % width, index / width);
                means.extend(source.planes().iter().map(|plane| box_mean_3x3(plane, x, y)));
            }
            means
        })
        .collect();
    let channels = image.channels();
    for (indices, means) in edges.iter().zip(&smoothed) {
        for (&index, pixel_means) in indices.iter().zip(means.chunks_exact(channels)) {
            for (plane, &mean) in image.planes_mut().iter_mut().zip(pixel_means) {
                plane.data_mut()[index] = mean;
            }
        }
    }
}

/// Marks in `edges` the pixels of disparity row `row` on either side of a depth edge: some
/// 4-neighbour's disparity (in the row or the `neighbours` rows above and below, where they
/// exist) differs by more than [`EDGE_JUMP_PX`] (NaN compares false: no edge).
///
/// One pass over the row: a missing neighbour (at the image and row borders) is the pixel
/// itself, whose difference (0, or NaN) is never a jump.
fn mark_depth_edges(row: &[f32], neighbours: [Option<&[f32]>; 2], edges: &mut [bool]) {
    let [up, down] = neighbours.map(|neighbour| neighbour.unwrap_or(row));
    let jump = |a: f32, b: f32| (a - b).abs() > EDGE_JUMP_PX;
    let width = row.len();
    let last = width - 1;
    let at = |x: usize| {
        let d = row[x];
        jump(d, up[x])
            | jump(d, down[x])
            | jump(d, row[x.saturating_sub(1)])
            | jump(d, row[(x + 1).min(last)])
    };
    if width < 3 {
        for (x, edge) in edges.iter_mut().enumerate() {
            *edge = at(x);
        }
        return;
    }
    (edges[0], edges[last]) = (at(0), at(last));
    let triples = row.iter().zip(&row[1..]).zip(&row[2..]);
    let vertical = up[1..].iter().zip(&down[1..]);
    for (edge, (((&left, &d), &right), (&up, &down))) in edges[1..last].iter_mut().zip(triples.zip(vertical))
    {
        *edge = jump(d, up) | jump(d, down) | jump(d, left) | jump(d, right);
    }
}

/// The weighted mean of the 3×3 neighbourhood of `(x, y)`: the pixel itself weighs
/// [`EDGE_CENTRE_WEIGHT`], its 8 neighbours 1 each (borders replicated).
#[inline]
fn box_mean_3x3(plane: &Plane, x: usize, y: usize) -> f32 {
    let (width, height) = plane.size();
    let columns = [x.saturating_sub(1), x, (x + 1).min(width - 1)];
    let mut sum = 0.0;
    for (dy, yy) in [y.saturating_sub(1), y, (y + 1).min(height - 1)].into_iter().enumerate() {
        let row = plane.row(yy);
        for (dx, &xx) in columns.iter().enumerate() {
            let weight = if dx == 1 && dy == 1 { EDGE_CENTRE_WEIGHT } else { 1.0 };
            sum += weight * row[xx];
        }
    }
    sum / (EDGE_CENTRE_WEIGHT + 8.0)
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holes_interpolate_between_neighbours_and_extend_at_row_ends() {
        let hole = Visibility::Hole;
        let seen = Visibility::Both;
        let mut row = [0.0, 2.0, 0.0, 0.0, 8.0, 0.0];
        let mask = [hole, seen, hole, hole, seen, hole];
        let mut holes = Vec::new();
        find_holes(&mask, &mut holes);
        assert_eq!(holes, [(0, 1), (2, 4), (5, 6)]);
        for (start, end) in holes {
            interpolate_hole(&mut row, start, end);
        }
        assert_eq!(row, [2.0, 2.0, 4.0, 6.0, 8.0, 8.0]);
    }
}
