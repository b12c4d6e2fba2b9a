//! The backward maps as first written: one rayon task per row, a plane per intermediate step.
//! Kept as the slow, obviously correct reference the fast implementation is tested against.

use rayon::prelude::*;

use super::{
    BackwardMapParams, BackwardMaps, DISAGREEMENT_PX, Enhancements, Side, check_inputs, fill_row_farther,
    leave_out_farther_view, sweeps_left_to_right,
};
use crate::error::Result;
use crate::image::Plane;

/// [`backward_maps`] with an explicit choice of improvements (to measure each one); only
/// `foreground_growth`, `keep_nearer`, `background_beyond` and `median_beyond` act here.
pub fn backward_maps_with(
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
    enhancements: Enhancements,
) -> Result<BackwardMaps> {
    check_inputs(disparity_left, disparity_right, params)?;
    let alpha = params.alpha;
    let beyond = super::beyond::prepare(disparity_left, disparity_right, alpha, enhancements);
    let (disparity_left, disparity_right) =
        beyond.as_ref().map_or((disparity_left, disparity_right), |(left, right)| (left, right));
    let threshold = super::beyond::expansion_threshold(params.expansion_threshold, alpha, enhancements);
    let prepared;
    let (disparity_left, disparity_right) = if enhancements.foreground_growth {
        prepared = enhance_disparities(disparity_left, disparity_right);
        (&prepared.0, &prepared.1)
    } else {
        (disparity_left, disparity_right)
    };
    let mut left = (alpha != 1.0).then(|| invert(disparity_left, alpha, threshold, Side::Left));
    let mut right = (alpha != 0.0).then(|| invert(disparity_right, 1.0 - alpha, threshold, Side::Right));
    if let (true, Some(left), Some(right)) = (enhancements.keep_nearer, left.as_mut(), right.as_mut()) {
        keep_nearer(left, right, alpha);
    }
    if enhancements.background_beyond {
        leave_out_farther_view(left.as_mut(), right.as_mut(), alpha);
    }
    Ok(BackwardMaps { left, right, alpha, mode: params.mode })
}

/// Where both maps see a pixel but the disparities they imply (`(s_l − x)/α` and
/// `(x − s_r)/(1−α)`) differ by more than [`DISAGREEMENT_PX`], forgets the farther source.
fn keep_nearer(left: &mut Plane, right: &mut Plane, alpha: f32) {
    let width = left.width();
    left.data_mut().par_chunks_mut(width).zip(right.data_mut().par_chunks_mut(width)).for_each(
        |(left_row, right_row)| {
            for (x, (l, r)) in left_row.iter_mut().zip(right_row.iter_mut()).enumerate() {
                if !(l.is_finite() && r.is_finite()) {
                    continue;
                }
                let from_left = (*l - x as f32) / alpha;
                let from_right = (x as f32 - *r) / (1.0 - alpha);
                if (from_left - from_right).abs() > DISAGREEMENT_PX {
                    if from_left > from_right {
                        *r = f32::NAN;
                    } else {
                        *l = f32::NAN;
                    }
                }
            }
        },
    );
}

/// Inverts one forward map over all rows; `scale` is `α` (left) or `1 − α` (right).
fn invert(disparity: &Plane, scale: f32, threshold: f32, side: Side) -> Plane {
    let (width, height) = disparity.size();
    let mut map = Plane::filled(width, height, f32::NAN);
    if scale == 0.0 {
        // The view sits at this camera: the identity, whatever the disparities.
        map.data_mut().par_chunks_mut(width).for_each(|row| {
            for (x, value) in row.iter_mut().enumerate() {
                *value = x as f32;
            }
        });
        return map;
    }
    let sign = match side {
        Side::Left => -scale,
        Side::Right => scale,
    };
    map.data_mut()
        .par_chunks_mut(width)
        .zip(disparity.data().par_chunks(width))
        .for_each(|(out, row)| invert_row(row, sign, threshold, out));
    map
}

/// Inverts `φ(x) = x + sign·d(x)` on one row into `out` (pre-filled with NaN).
fn invert_row(disparity: &[f32], sign: f32, threshold: f32, out: &mut [f32]) {
    let width = disparity.len();
    let phi = |x: usize| x as f32 + sign * disparity[x];
    let mut write_segment = |x: usize| {
        let (start, end) = (phi(x), phi(x + 1));
        let length = end - start;
        // NaN/Inf fail both comparisons (or give a non-finite length): the segment is rejected.
        if !(length > 0.0 && length < threshold && start.is_finite()) {
            return;
        }
        let Some((first, last)) = integer_span(start, end, width) else {
            return;
        };
        let inverse = 1.0 / length;
        for (x_alpha, value) in out[first..=last].iter_mut().enumerate() {
            *value = x as f32 + ((first + x_alpha) as f32 - start) * inverse;
        }
    };
    if width < 2 {
        return;
    }
    if sweeps_left_to_right(sign) {
        (0..width - 1).for_each(&mut write_segment);
    } else {
        (0..width - 1).rev().for_each(&mut write_segment);
    }
}

/// The integers of `[start, end]` that are pixel indices of a row of `width`, if any.
/// Clamps in floating point before casting (a cast of a non-negative float truncates, which
/// is its floor), so huge or negative ends are safe; no `ceil`/`floor` library calls.
#[inline]
fn integer_span(start: f32, end: f32, width: usize) -> Option<(usize, usize)> {
    let last = (width - 1) as f32;
    if !(end >= 0.0 && start <= last) {
        return None;
    }
    let first = if start <= 0.0 {
        0
    } else {
        let truncated = start as usize;
        truncated + usize::from((truncated as f32) < start)
    };
    let last = end.min(last) as usize;
    (first <= last).then_some((first, last))
}

/// Fills unknown (non-finite) disparities along each scanline with the block matcher's rule:
/// the smaller (= farther) of the nearest known values to the left and right; at the row
/// ends, the nearest known value. A row with no known value at all stays unknown (NaN).
pub fn fill_unknown_disparity(disparity: &Plane) -> Plane {
    let (width, _) = disparity.size();
    let mut filled = disparity.clone();
    if width == 0 {
        return filled;
    }
    filled.data_mut().par_chunks_mut(width).for_each(fill_row_farther);
    filled
}

/// The disparities enhanced mode inverts: unknowns filled
/// ([`fill_unknown_disparity`](fill_unknown_disparity)), then the
/// foreground grown by one pixel (3×3 maximum filter) in both maps.
pub fn enhance_disparities(disparity_left: &Plane, disparity_right: &Plane) -> (Plane, Plane) {
    let grow = |plane: &Plane| max_filter_3x3(&fill_unknown_disparity(plane));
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

/// The fast implementation against this reference.
#[cfg(test)]
pub(crate) mod tests {
    use super::super::{self as fast, BackwardMapParams, Enhancements, SynthesisMode};
    use crate::image::Plane;
    use crate::scene::SyntheticScene;

    /// Equal bit for bit, NaN (unseen) included; 0 and −0 count as equal (sums starting at
    /// −0 instead of 0 differ only there).
    pub(crate) fn assert_identical(what: &str, fast: &Plane, reference: &Plane) {
        assert_eq!(fast.size(), reference.size(), "{what}");
        for (index, (&a, &b)) in fast.data().iter().zip(reference.data()).enumerate() {
            let same = a == b || (a.is_nan() && b.is_nan());
            assert!(
                same,
                "{what}: sample {index} (x {}, y {}): fast {a}, reference {b}",
                index % fast.width(),
                index / fast.width()
            );
        }
    }

    /// The synthetic scene's disparities with unknown blocks, an unknown row, an unknown
    /// row end and infinities: every case of hole filling and segment rejection.
    pub(crate) fn scene_disparities(width: usize, height: usize) -> (Plane, Plane) {
        let scene = SyntheticScene::new(width, height).unwrap();
        let (mut left, mut right) = (scene.disparity_left(), scene.disparity_right());
        for plane in [&mut left, &mut right] {
            for y in 0..height {
                for x in 0..width {
                    let block = (x / 7 + y / 5) % 11 == 3;
                    if block || y == height / 2 || (y == 3 && x + 4 >= width) || (y == 4 && x < 3) {
                        plane.set(x, y, f32::NAN);
                    }
                }
            }
            plane.set(width / 3, 2, f32::INFINITY);
            plane.set(width / 4, 2, f32::NEG_INFINITY);
        }
        (left, right)
    }

    /// Every switch alone, none, and all of them.
    pub(crate) fn enhancement_sets() -> Vec<Enhancements> {
        let mut sets = vec![Enhancements::NONE, Enhancements::ENHANCED];
        let mut all = Enhancements::NONE;
        for name in Enhancements::NAMES {
            let mut one = Enhancements::NONE;
            one.set(name, true).unwrap();
            all.set(name, true).unwrap();
            sets.push(one);
        }
        sets.push(all);
        sets
    }

    fn assert_maps_identical(
        left: &Plane,
        right: &Plane,
        params: &BackwardMapParams,
        enhancements: Enhancements,
    ) {
        let what =
            format!("alpha {} threshold {} {enhancements:?}", params.alpha, params.expansion_threshold);
        let fast = fast::backward_maps_with(left, right, params, enhancements).unwrap();
        let reference = super::backward_maps_with(left, right, params, enhancements).unwrap();
        assert_eq!((fast.alpha, fast.mode), (reference.alpha, reference.mode), "{what}");
        for (side, a, b) in [("left", &fast.left, &reference.left), ("right", &fast.right, &reference.right)]
        {
            assert_eq!(a.is_some(), b.is_some(), "{what}: {side} map presence");
            if let (Some(a), Some(b)) = (a, b) {
                assert_identical(&format!("{what}: {side} map"), a, b);
            }
        }
    }

    #[test]
    fn fast_maps_equal_the_reference_on_the_scene() {
        let (left, right) = scene_disparities(131, 47);
        for alpha in [-1.0, -0.5, 0.0, 0.25, 0.5, 0.8, 1.0, 1.5, 2.0] {
            for expansion_threshold in [1.0101, 2.0, 3.5, 1000.0] {
                for enhancements in enhancement_sets() {
                    let params = BackwardMapParams {
                        alpha,
                        expansion_threshold,
                        mode: SynthesisMode::Paper,
                        remap: None,
                    };
                    assert_maps_identical(&left, &right, &params, enhancements);
                }
            }
        }
        for mode in SynthesisMode::ALL {
            let params = BackwardMapParams { mode, ..BackwardMapParams::DEFAULT };
            let fast = fast::backward_maps(&left, &right, &params).unwrap();
            let reference = super::backward_maps_with(&left, &right, &params, mode.enhancements()).unwrap();
            assert_eq!(fast.mode, mode);
            assert_identical(
                "default left map",
                fast.left.as_ref().unwrap(),
                reference.left.as_ref().unwrap(),
            );
            assert_identical(
                "default right map",
                fast.right.as_ref().unwrap(),
                reference.right.as_ref().unwrap(),
            );
        }
    }

    /// Backward maps grow the disparities band by band inside the inversion: that must stay
    /// exactly `enhance_disparities` followed by the inversion of its planes (a change to
    /// `enhance_disparities` must reach the band path too).
    #[test]
    fn band_growth_equals_enhance_disparities_then_inversion() {
        let (left, right) = scene_disparities(131, 47);
        let (grown_left, grown_right) = fast::enhance_disparities(&left, &right);
        for alpha in [-0.5, 0.0, 0.3, 0.5, 1.0, 1.5] {
            for keep_nearer in [false, true] {
                let params = BackwardMapParams {
                    alpha,
                    expansion_threshold: 2.0,
                    mode: SynthesisMode::Paper,
                    remap: None,
                };
                let mut grown = Enhancements { keep_nearer, ..Enhancements::NONE };
                let plain = fast::backward_maps_with(&grown_left, &grown_right, &params, grown).unwrap();
                grown.foreground_growth = true;
                let banded = fast::backward_maps_with(&left, &right, &params, grown).unwrap();
                for (a, b) in [(&banded.left, &plain.left), (&banded.right, &plain.right)] {
                    assert_eq!(a.is_some(), b.is_some());
                    if let (Some(a), Some(b)) = (a, b) {
                        assert_identical(&format!("alpha {alpha} keep_nearer {keep_nearer}"), a, b);
                    }
                }
            }
        }
    }

    #[test]
    fn fast_filters_equal_the_reference_at_every_small_size() {
        for (width, height) in [(1, 1), (2, 1), (1, 3), (3, 2), (4, 4), (17, 9), (64, 70)] {
            let (left, _) = scene_disparities(width.max(8), height.max(8));
            let plane = Plane::from_fn(width, height, |x, y| left.get(x, y));
            let what = format!("{width}x{height}");
            assert_identical(
                &what,
                &fast::fill_unknown_disparity(&plane),
                &super::fill_unknown_disparity(&plane),
            );
            assert_identical(&what, &fast::max_filter_3x3(&plane), &super::max_filter_3x3(&plane));
            let (a, b) = fast::enhance_disparities(&plane, &plane);
            let (c, d) = super::enhance_disparities(&plane, &plane);
            assert_identical(&what, &a, &c);
            assert_identical(&what, &b, &d);
        }
    }

    proptest::proptest! {
        /// Quarter-pixel disparities with jumps and unknowns: segment lengths land exactly on
        /// the threshold (and on 0) often, at alphas on an eighth grid from −1 to 2.
        #[test]
        fn fast_maps_equal_the_reference_on_random_rows(
            rows in proptest::collection::vec(proptest::collection::vec(0u8..40, 24), 1..4),
            alpha_steps in -8i8..=16,
            threshold_steps in 0u8..4,
            enhanced in proptest::bool::ANY,
        ) {
            let height = rows.len();
            let values: Vec<f32> = rows.iter().flatten().map(|&v| if v >= 36 { f32::NAN } else { f32::from(v) * 0.75 - 6.0 }).collect();
            let plane = Plane::from_vec(24, height, values).unwrap();
            let alpha = f32::from(alpha_steps) / 8.0;
            let expansion_threshold = [1.0101, 1.5, 2.0, 3.0][usize::from(threshold_steps)];
            let params = BackwardMapParams { alpha, expansion_threshold, mode: SynthesisMode::Paper, remap: None };
            let enhancements = if enhanced { Enhancements::ENHANCED } else { Enhancements::NONE };
            assert_maps_identical(&plane, &plane, &params, enhancements);
        }
    }
}
