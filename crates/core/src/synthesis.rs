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
    let views = Views::new(left, right, maps)?;
    let (width, height) = left.size();
    let mask = visibility_mask(&views, width, height);
    let planes =
        (0..left.channels()).map(|c| synthesize_channel(&views, c, mask.data(), width, height)).collect();
    Ok(Synthesis { image: Image::from_planes(planes)?, mask })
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
        for (what, map, needed) in
            [("left backward map", &maps.left, alpha < 1.0), ("right backward map", &maps.right, alpha > 0.0)]
        {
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

    /// Source x of pixel `index` in the left view, when it is visible there.
    #[inline]
    pub(crate) fn left_source(&self, index: usize) -> Option<f32> {
        self.left_map.map(|map| map.data()[index]).filter(|s| s.is_finite())
    }

    /// Source x of pixel `index` in the right view, when it is visible there.
    #[inline]
    pub(crate) fn right_source(&self, index: usize) -> Option<f32> {
        self.right_map.map(|map| map.data()[index]).filter(|s| s.is_finite())
    }
}

/// The visibility code of every pixel.
fn visibility_mask(views: &Views, width: usize, height: usize) -> Plane {
    let mut mask = Plane::zeros(width, height);
    mask.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, code) in row.iter_mut().enumerate() {
            let index = y * width + x;
            let visibility = Visibility::from_flags(
                views.left_source(index).is_some(),
                views.right_source(index).is_some(),
            );
            *code = visibility.code();
        }
    });
    mask
}

/// Samples `row` at fractional `x` by linear interpolation (clamped to the row; exact at
/// integer positions).
#[inline]
pub(crate) fn sample_linear(row: &[f32], x: f32) -> f32 {
    let last = row.len() - 1;
    let x = x.clamp(0.0, last as f32);
    let index = x as usize;
    let t = x - index as f32;
    if t == 0.0 || index == last { row[index] } else { row[index] + t * (row[index + 1] - row[index]) }
}

/// One channel of the new view.
fn synthesize_channel(views: &Views, channel: usize, mask: &[f32], width: usize, height: usize) -> Plane {
    let left = views.left.plane(channel);
    let right = views.right.plane(channel);
    let (weight_left, weight_right) = (1.0 - views.alpha, views.alpha);
    let mut out = Plane::zeros(width, height);
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let (left_row, right_row) = (left.row(y), right.row(y));
        let mut any_valid = false;
        for (x, value) in row.iter_mut().enumerate() {
            let index = y * width + x;
            let from_left = views.left_source(index).map(|s| sample_linear(left_row, s));
            let from_right = views.right_source(index).map(|s| sample_linear(right_row, s));
            *value = match (from_left, from_right) {
                (Some(l), Some(r)) => weight_left * l + weight_right * r,
                (Some(l), None) => l,
                (None, Some(r)) => r,
                (None, None) => continue,
            };
            any_valid = true;
        }
        let row_mask = &mask[y * width..(y + 1) * width];
        if any_valid {
            fill_holes_linear(row, row_mask);
        } else {
            for (x, value) in row.iter_mut().enumerate() {
                *value = weight_left * left_row[x] + weight_right * right_row[x];
            }
        }
    });
    out
}

/// Fills the holes of `row` (mask code 0) by linear interpolation between the nearest
/// valid pixels, the nearest one at the row ends. The row has at least one valid pixel.
fn fill_holes_linear(row: &mut [f32], mask: &[f32]) {
    let is_hole = |x: usize| mask[x] == Visibility::Hole.code();
    let width = row.len();
    let mut x = 0;
    while x < width {
        if !is_hole(x) {
            x += 1;
            continue;
        }
        let end = (x..width).find(|&i| !is_hole(i)).unwrap_or(width);
        match (x.checked_sub(1), (end < width).then_some(end)) {
            (Some(before), Some(after)) => {
                let (a, b) = (row[before], row[after]);
                let span = (after - before) as f32;
                for (offset, value) in row[x..end].iter_mut().enumerate() {
                    *value = a + (b - a) * ((x + offset - before) as f32 / span);
                }
            }
            (Some(before), None) => {
                let a = row[before];
                row[x..end].fill(a);
            }
            (None, Some(after)) => {
                let b = row[after];
                row[x..end].fill(b);
            }
            (None, None) => {}
        }
        x = end;
    }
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
        let hole = Visibility::Hole.code();
        let seen = Visibility::Both.code();
        let mut row = [0.0, 2.0, 0.0, 0.0, 8.0, 0.0];
        let mask = [hole, seen, hole, hole, seen, hole];
        fill_holes_linear(&mut row, &mask);
        assert_eq!(row, [2.0, 2.0, 4.0, 6.0, 8.0, 8.0]);
    }

    #[test]
    fn linear_sampling_is_exact_at_integers_and_clamps() {
        let row = [1.0, 3.0, f32::INFINITY];
        assert_eq!(sample_linear(&row, 1.0), 3.0);
        assert_eq!(sample_linear(&row, 0.5), 2.0);
        assert_eq!(sample_linear(&row, -4.0), 1.0);
        assert_eq!(sample_linear(&row, 1e9), f32::INFINITY);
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
