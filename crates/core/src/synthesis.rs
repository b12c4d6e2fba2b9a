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

use rayon::prelude::*;

use crate::backward_map::BackwardMaps;
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};

/// Which synthesis method runs: the published one, or the measured improvements on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SynthesisMode {
    /// Exactly the paper's method, for reproduction.
    Paper,
    /// The paper's method plus measured improvements: unknown disparities filled and the
    /// foreground of both disparity maps grown by one pixel before inversion (edge pixels,
    /// blends of foreground and background, stay with the foreground).
    Enhanced,
}

impl SynthesisMode {
    /// The default: `Enhanced`.
    pub const DEFAULT: Self = Self::Enhanced;
    /// Every mode, in declaration order.
    pub const ALL: [Self; 2] = [Self::Paper, Self::Enhanced];

    /// The name pipeline files and the CLI use (`paper`, `enhanced`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Enhanced => "enhanced",
        }
    }

    /// The mode called `name`; errors (naming parameter `mode`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|mode| mode.name() == name).ok_or_else(|| CoreError::InvalidParameter {
            name: "mode",
            value: name.to_owned(),
            reason: "must be `paper` or `enhanced`".into(),
        })
    }
}

impl Default for SynthesisMode {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl SynthesisMode {
    /// The improvements this mode applies.
    pub const fn enhancements(self) -> Enhancements {
        match self {
            Self::Paper => Enhancements::NONE,
            Self::Enhanced => Enhancements::ENHANCED,
        }
    }
}

/// The improvements of enhanced mode, one switch each (so each can be measured alone).
/// Gains on the shared Middlebury scenes are listed in the README's quality section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Enhancements {
    /// Fill unknown disparities and grow the foreground of both maps by one pixel (3×3
    /// maximum filter) before inversion: edge pixels, blends of foreground and background
    /// that ground truth and matchers put 1–2 px inside the foreground, stay with it instead
    /// of leaving ghost outlines.
    pub foreground_growth: bool,
    /// Where both views see a pixel but their disparities disagree by more than
    /// [`DISAGREEMENT_PX`], keep only the nearer one instead of blending the two surfaces.
    pub keep_nearer: bool,
    /// Sample with Keys' 4-tap cubic kernel ([`CUBIC_A`]) instead of linear interpolation.
    pub cubic_sampling: bool,
    /// Fill holes from the background side: interpolate across a hole only when both sides
    /// lie at similar depth ([`SIMILAR_DEPTH_PX`]), otherwise extend the farther side.
    pub background_fill: bool,
    /// A 3×3 box smoothing restricted to the 1-px line on the foreground side of the new
    /// view's depth edges (jumps above [`EDGE_JUMP_PX`]).
    pub edge_smoothing: bool,
}

impl Enhancements {
    /// None: the paper's method.
    pub const NONE: Self = Self {
        foreground_growth: false,
        keep_nearer: false,
        cubic_sampling: false,
        background_fill: false,
        edge_smoothing: false,
    };
    /// Enhanced mode: every improvement that measured a gain. Background-side hole filling
    /// (rows only) measured −0.01 dB on the shared scenes and stays off.
    pub const ENHANCED: Self = Self {
        foreground_growth: true,
        keep_nearer: true,
        cubic_sampling: true,
        background_fill: false,
        edge_smoothing: true,
    };
    /// The switch names, as [`Enhancements::set`] spells them.
    pub const NAMES: [&'static str; 5] =
        ["foreground_growth", "keep_nearer", "cubic_sampling", "background_fill", "edge_smoothing"];

    /// Turns the improvement called `name` on or off; errors on an unknown name.
    pub fn set(&mut self, name: &str, on: bool) -> Result<()> {
        let switch = match name {
            "foreground_growth" => &mut self.foreground_growth,
            "keep_nearer" => &mut self.keep_nearer,
            "cubic_sampling" => &mut self.cubic_sampling,
            "background_fill" => &mut self.background_fill,
            "edge_smoothing" => &mut self.edge_smoothing,
            _ => {
                return Err(CoreError::InvalidParameter {
                    name: "enhancements",
                    value: name.to_owned(),
                    reason: format!("must be one of: {}", Self::NAMES.join(", ")),
                });
            }
        };
        *switch = on;
        Ok(())
    }
}

/// Disparity disagreement (pixels) above which [`Enhancements::keep_nearer`] keeps only the
/// nearer view.
pub const DISAGREEMENT_PX: f32 = 24.0;
/// Disparity difference (pixels) under which the two sides of a hole count as one surface.
pub const SIMILAR_DEPTH_PX: f32 = 2.0;
/// Disparity jump (pixels) between 4-neighbours that makes a depth edge.
pub const EDGE_JUMP_PX: f32 = 2.0;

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
        match (left, right) {
            (false, false) => Self::Hole,
            (true, false) => Self::LeftOnly,
            (false, true) => Self::RightOnly,
            (true, true) => Self::Both,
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

/// Synthesizes the view at `maps.alpha` from the two originals.
///
/// Errors when the images differ in shape, or the maps in size from the images, or a map
/// needed at this alpha (the left one below 1, the right one above 0) is missing.
pub fn synthesize(left: &Image, right: &Image, maps: &BackwardMaps) -> Result<Synthesis> {
    synthesize_with(left, right, maps, maps.mode.enhancements())
}

/// [`synthesize`] with an explicit choice of improvements (to measure each one).
pub fn synthesize_with(
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    enhancements: Enhancements,
) -> Result<Synthesis> {
    let views = Views::new(left, right, maps)?;
    let (width, height) = left.size();
    let mut image = Image::zeros(width, height, left.channels());
    let mut mask = Plane::zeros(width, height);
    let mut disparity = Plane::zeros(width, height);
    let rows = split_rows(&mut image, &mut mask, &mut disparity);
    if enhancements.cubic_sampling {
        synthesize_rows::<4>(&views, rows, enhancements);
    } else {
        synthesize_rows::<2>(&views, rows, enhancements);
    }
    if enhancements.edge_smoothing {
        smooth_depth_edges(&mut image, &disparity);
    }
    Ok(Synthesis { image, mask })
}

/// The disparity of new-view pixel `x` implied by its backward-map sources: from the left
/// view `x = s − α·d`, from the right one `x = s + (1−α)·d`. The nearer of the two when
/// both see it; NaN when neither does (or at a camera, where it is not defined).
#[inline]
fn implied_disparity(x: usize, alpha: f32, left: Option<f32>, right: Option<f32>) -> f32 {
    let x = x as f32;
    let from_left = left.filter(|_| alpha > 0.0).map(|s| (s - x) / alpha);
    let from_right = right.filter(|_| alpha < 1.0).map(|s| (x - s) / (1.0 - alpha));
    match (from_left, from_right) {
        (Some(a), Some(b)) => a.max(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => f32::NAN,
    }
}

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
        if !(0.0..=1.0).contains(&alpha) {
            return Err(CoreError::InvalidParameter {
                name: "alpha",
                value: alpha.to_string(),
                reason: "must be a finite number in [0, 1]".into(),
            });
        }
        let needed = [
            ("left backward map", &maps.left, alpha < 1.0),
            ("right backward map", &maps.right, alpha > 0.0),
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

/// One output row: its index, its mask row, its disparity row and one row per channel.
type OutputRow<'a> = (usize, &'a mut [f32], &'a mut [f32], Vec<&'a mut [f32]>);

/// Splits an image, its mask and its disparity into rows that can be written in parallel.
fn split_rows<'a>(image: &'a mut Image, mask: &'a mut Plane, disparity: &'a mut Plane) -> Vec<OutputRow<'a>> {
    let width = image.width();
    let channels = image.channels();
    let mut rows: Vec<OutputRow<'a>> = mask
        .data_mut()
        .chunks_mut(width)
        .zip(disparity.data_mut().chunks_mut(width))
        .enumerate()
        .map(|(y, (mask_row, disparity_row))| (y, mask_row, disparity_row, Vec::with_capacity(channels)))
        .collect();
    for plane in image.planes_mut() {
        for (row, chunk) in rows.iter_mut().zip(plane.data_mut().chunks_mut(width)) {
            row.3.push(chunk);
        }
    }
    rows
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

    /// The weighted sum of `row` at these taps.
    #[inline]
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
pub(crate) fn cubic_weights(t: f32) -> [f32; 4] {
    let a = CUBIC_A;
    let near = |x: f32| ((a + 2.0) * x - (a + 3.0)) * x * x + 1.0;
    let far = |x: f32| ((a * x - 5.0 * a) * x + 8.0 * a) * x - 4.0 * a;
    [far(1.0 + t), near(t), near(1.0 - t), far(2.0 - t)]
}

/// Scratch buffers of one row, reused across rows by a worker.
struct RowPlan<const N: usize> {
    left: Vec<Taps<N>>,
    right: Vec<Taps<N>>,
    visibility: Vec<Visibility>,
}

impl<const N: usize> RowPlan<N> {
    fn new(width: usize) -> Self {
        Self {
            left: vec![Taps::default(); width],
            right: vec![Taps::default(); width],
            visibility: vec![Visibility::Hole; width],
        }
    }

    /// Fills the plan of row `y` (and its implied disparity into `disparity`); returns
    /// whether any pixel is visible.
    fn plan(&mut self, views: &Views, y: usize, disparity: &mut [f32]) -> bool {
        let width = self.left.len();
        let left_map = views.left_map.map(|map| map.row(y));
        let right_map = views.right_map.map(|map| map.row(y));
        let mut any = false;
        for x in 0..width {
            let from_left = left_map.map(|row| row[x]).filter(|s| s.is_finite());
            let from_right = right_map.map(|row| row[x]).filter(|s| s.is_finite());
            if let Some(s) = from_left {
                self.left[x] = Taps::at(s, width);
            }
            if let Some(s) = from_right {
                self.right[x] = Taps::at(s, width);
            }
            let visibility = Visibility::from_flags(from_left.is_some(), from_right.is_some());
            disparity[x] = implied_disparity(x, views.alpha, from_left, from_right);
            any |= visibility != Visibility::Hole;
            self.visibility[x] = visibility;
        }
        any
    }
}

/// Samples, blends and fills every row.
fn synthesize_rows<const N: usize>(views: &Views, rows: Vec<OutputRow>, enhancements: Enhancements) {
    let width = views.left.width();
    let (weight_left, weight_right) = (1.0 - views.alpha, views.alpha);
    rows.into_par_iter().for_each_init(
        || RowPlan::<N>::new(width),
        |plan, (y, mask_row, disparity_row, mut channel_rows)| {
            let any_visible = plan.plan(views, y, disparity_row);
            for (code, visibility) in mask_row.iter_mut().zip(&plan.visibility) {
                *code = visibility.code();
            }
            for (c, out) in channel_rows.iter_mut().enumerate() {
                let (left_row, right_row) = (views.left.plane(c).row(y), views.right.plane(c).row(y));
                if !any_visible {
                    for (x, value) in out.iter_mut().enumerate() {
                        *value = weight_left * left_row[x] + weight_right * right_row[x];
                    }
                    continue;
                }
                for (x, value) in out.iter_mut().enumerate() {
                    *value = match plan.visibility[x] {
                        Visibility::Both => {
                            weight_left * plan.left[x].apply(left_row)
                                + weight_right * plan.right[x].apply(right_row)
                        }
                        Visibility::LeftOnly => plan.left[x].apply(left_row),
                        Visibility::RightOnly => plan.right[x].apply(right_row),
                        Visibility::Hole => 0.0,
                    };
                }
                if enhancements.background_fill {
                    fill_holes_background(out, &plan.visibility, disparity_row);
                } else {
                    fill_holes_linear(out, &plan.visibility);
                }
            }
            if enhancements.background_fill || enhancements.edge_smoothing {
                fill_disparity_holes(disparity_row, &plan.visibility);
            }
        },
    );
}

/// Fills holes from the background side: across a hole whose two sides lie within
/// [`SIMILAR_DEPTH_PX`] of each other, linear interpolation; otherwise the farther side's
/// value (smaller disparity) extends over the whole hole. Row ends extend the nearest pixel.
fn fill_holes_background(row: &mut [f32], visibility: &[Visibility], disparity: &[f32]) {
    for_each_hole(visibility, |start, end| {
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
    });
}

/// The new view's disparity in holes: the farther of the two sides (the surface a
/// disocclusion uncovers), the nearest side at the row ends.
fn fill_disparity_holes(disparity: &mut [f32], visibility: &[Visibility]) {
    for_each_hole(visibility, |start, end| {
        let before = start.checked_sub(1).map(|b| disparity[b]);
        let after = disparity.get(end).copied();
        let value = match (before, after) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => f32::NAN,
        };
        disparity[start..end].fill(value);
    });
}

/// Calls `f(start, end)` for every maximal run of holes `start..end`.
fn for_each_hole(visibility: &[Visibility], mut f: impl FnMut(usize, usize)) {
    let width = visibility.len();
    let mut x = 0;
    while x < width {
        if visibility[x] != Visibility::Hole {
            x += 1;
            continue;
        }
        let end = (x..width).find(|&i| visibility[i] != Visibility::Hole).unwrap_or(width);
        f(x, end);
        x = end;
    }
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

/// Replaces each pixel on the foreground side of a depth edge (a 4-neighbour farther by more
/// than [`EDGE_JUMP_PX`]) by the 3×3 mean of the unsmoothed image (borders replicated).
fn smooth_depth_edges(image: &mut Image, disparity: &Plane) {
    let (width, height) = disparity.size();
    let is_edge = |x: usize, y: usize| {
        let d = disparity.get(x, y);
        let neighbours = [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)];
        neighbours
            .iter()
            .any(|&(nx, ny)| nx < width && ny < height && d - disparity.get(nx, ny) > EDGE_JUMP_PX)
    };
    for plane in image.planes_mut() {
        let source = plane.clone();
        plane.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, value) in row.iter_mut().enumerate() {
                if !is_edge(x, y) {
                    continue;
                }
                let mut sum = 0.0;
                for dy in [-1isize, 0, 1] {
                    let yy = (y as isize + dy).clamp(0, height as isize - 1) as usize;
                    let source_row = source.row(yy);
                    for dx in [-1isize, 0, 1] {
                        sum += source_row[(x as isize + dx).clamp(0, width as isize - 1) as usize];
                    }
                }
                *value = sum / 9.0;
            }
        });
    }
}

/// Fills the holes of `row` by linear interpolation between the nearest valid pixels, the
/// nearest one at the row ends. Rows without any valid pixel are left as they are.
fn fill_holes_linear(row: &mut [f32], visibility: &[Visibility]) {
    for_each_hole(visibility, |start, end| interpolate_hole(row, start, end));
}

/// The disparities enhanced mode inverts: unknowns filled
/// ([`fill_unknown_disparity`](crate::backward_map::fill_unknown_disparity)), then the
/// foreground grown by one pixel (3×3 maximum filter) in both maps.
pub fn enhance_disparities(disparity_left: &Plane, disparity_right: &Plane) -> (Plane, Plane) {
    let grow = |plane: &Plane| max_filter_3x3(&crate::backward_map::fill_unknown_disparity(plane));
    (grow(disparity_left), grow(disparity_right))
}

/// 3×3 maximum filter (borders replicated). NaN never wins against a finite neighbour.
pub fn max_filter_3x3(plane: &Plane) -> Plane {
    let (width, height) = plane.size();
    let mut horizontal = Plane::zeros(width, height);
    horizontal.data_mut().par_chunks_mut(width.max(1)).zip(plane.data().par_chunks(width.max(1))).for_each(
        |(out, row)| {
            for x in 0..width {
                let lo = x.saturating_sub(1);
                let hi = (x + 1).min(width - 1);
                out[x] = row[lo].max(row[x]).max(row[hi]);
            }
        },
    );
    let mut result = Plane::zeros(width, height);
    result.data_mut().par_chunks_mut(width.max(1)).enumerate().for_each(|(y, out)| {
        let (up, down) = (y.saturating_sub(1), (y + 1).min(height - 1));
        let (a, b, c) = (horizontal.row(up), horizontal.row(y), horizontal.row(down));
        for x in 0..width {
            out[x] = a[x].max(b[x]).max(c[x]);
        }
    });
    result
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
        fill_holes_linear(&mut row, &mask);
        assert_eq!(row, [2.0, 2.0, 4.0, 6.0, 8.0, 8.0]);
    }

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

    #[test]
    fn mode_names_round_trip() {
        for mode in SynthesisMode::ALL {
            assert_eq!(SynthesisMode::from_name(mode.name()).unwrap(), mode);
        }
        let err = SynthesisMode::from_name("fancy").unwrap_err().to_string();
        assert!(err.contains("`mode`") && err.contains("fancy"), "{err}");
    }

    #[test]
    fn max_filter_grows_the_foreground_by_one_pixel() {
        let plane = Plane::from_fn(5, 5, |x, y| if (x, y) == (2, 2) { 9.0 } else { 1.0 });
        let grown = max_filter_3x3(&plane);
        for y in 0..5_usize {
            for x in 0..5_usize {
                let near = x.abs_diff(2) <= 1 && y.abs_diff(2) <= 1;
                assert_eq!(grown.get(x, y), if near { 9.0 } else { 1.0 });
            }
        }
    }
}
