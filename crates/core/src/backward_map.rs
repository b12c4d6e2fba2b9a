//! Stage 1: backward maps. Inverts the piecewise-linear forward maps
//! `φ_l(x) = x − α·d_l(x)` and `φ_r(x) = x + (1−α)·d_r(x)` per scanline, with an expansion
//! threshold separating depth discontinuities from slanted surfaces and the painter's
//! algorithm for occlusions.
//!
//! A segment between source pixels `x` and `x+1` exists iff `0 < φ(x+1) − φ(x) < e` (both
//! ends finite); every integer `x_α` of the closed interval `[φ(x), φ(x+1)]` inside the image
//! gets the source coordinate `x + (x_α − φ(x)) / (φ(x+1) − φ(x))`. The left map is swept left
//! to right and the right map right to left, later writes winning: in both sweep orders a
//! later segment is nearer to the camera, so this equals a z-buffer on the interpolated
//! disparity.
//!
//! **Leave out what the view does not need.** At `alpha = 0` the new view *is* the left view
//! (the right view's blending weight is 0), so [`BackwardMaps::right`] is `None` and the left
//! map is the identity whatever the disparities hold (the term `α·d_l` is 0, even where `d_l`
//! is unknown). Symmetrically at `alpha = 1` only the right map is built, as the identity.
//!
//! [`fill_unknown_disparity`] is the hole-filling rule the pipeline applies to unknown
//! disparities before building maps (the block matcher uses the same rule).

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::Plane;
use crate::param::ParamRange;
use crate::synthesis::{DISAGREEMENT_PX, Enhancements, SynthesisMode};

/// Parameters of [`backward_maps`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardMapParams {
    /// Position of the new view: 0 = left camera, 1 = right camera.
    pub alpha: f32,
    /// A forward-map segment at least this long (pixels) is a depth discontinuity, not a
    /// surface. Must exceed 1, or fronto-parallel surfaces (segments of exactly 1 px) vanish.
    pub expansion_threshold: f32,
    /// `Paper` inverts the disparities as given; `Enhanced` first fills unknowns and grows
    /// the foreground of both maps (see [`SynthesisMode`]).
    pub mode: SynthesisMode,
}

impl BackwardMapParams {
    /// The paper's values: `alpha = 0.5`, `expansion_threshold = 2` px, enhanced mode.
    pub const DEFAULT: Self = Self { alpha: 0.5, expansion_threshold: 2.0, mode: SynthesisMode::DEFAULT };
    /// Valid `alpha`: between the two cameras.
    pub const ALPHA: ParamRange = ParamRange::new("alpha", 0.0, 1.0);
    /// Valid `expansion_threshold`, in pixels.
    pub const EXPANSION_THRESHOLD: ParamRange = ParamRange::new("expansion_threshold", 1.01, 1000.0);

    /// Errors naming the first parameter outside its range (NaN included).
    pub fn validate(&self) -> Result<()> {
        Self::ALPHA.check(f64::from(self.alpha))?;
        Self::EXPANSION_THRESHOLD.check(f64::from(self.expansion_threshold))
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

impl BackwardMaps {
    /// `(width, height)` of the new view, from whichever map is present.
    pub fn size(&self) -> Option<(usize, usize)> {
        self.left.as_ref().or(self.right.as_ref()).map(Plane::size)
    }

    /// Blending weight of the left view, `1 − alpha`.
    pub fn left_weight(&self) -> f32 {
        1.0 - self.alpha
    }

    /// Blending weight of the right view, `alpha`.
    pub fn right_weight(&self) -> f32 {
        self.alpha
    }
}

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

/// [`backward_maps`] with an explicit choice of improvements (to measure each one); only
/// `foreground_growth` and `keep_nearer` act here.
pub fn backward_maps_with(
    disparity_left: &Plane,
    disparity_right: &Plane,
    params: &BackwardMapParams,
    enhancements: Enhancements,
) -> Result<BackwardMaps> {
    params.validate()?;
    let (width, height) = disparity_left.size();
    if width == 0 || height == 0 {
        return Err(CoreError::InvalidImage(format!("left disparity map is {width}x{height}")));
    }
    disparity_right.expect_size("right disparity map", width, height)?;
    let alpha = params.alpha;
    let prepared;
    let (disparity_left, disparity_right) = if enhancements.foreground_growth {
        prepared = crate::synthesis::enhance_disparities(disparity_left, disparity_right);
        (&prepared.0, &prepared.1)
    } else {
        (disparity_left, disparity_right)
    };
    let mut left =
        (alpha < 1.0).then(|| invert(disparity_left, alpha, params.expansion_threshold, Side::Left));
    let mut right =
        (alpha > 0.0).then(|| invert(disparity_right, 1.0 - alpha, params.expansion_threshold, Side::Right));
    if let (true, Some(left), Some(right)) = (enhancements.keep_nearer, left.as_mut(), right.as_mut()) {
        keep_nearer(left, right, alpha);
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
        .for_each(|(out, row)| invert_row(row, sign, threshold, side, out));
    map
}

/// Inverts `φ(x) = x + sign·d(x)` on one row into `out` (pre-filled with NaN).
fn invert_row(disparity: &[f32], sign: f32, threshold: f32, side: Side, out: &mut [f32]) {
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
    match side {
        Side::Left => (0..width - 1).for_each(&mut write_segment),
        Side::Right => (0..width - 1).rev().for_each(&mut write_segment),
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

/// [`fill_unknown_disparity`] on one row, in place.
fn fill_row_farther(row: &mut [f32]) {
    let mut previous: Option<f32> = None;
    let mut x = 0;
    while x < row.len() {
        if row[x].is_finite() {
            previous = Some(row[x]);
            x += 1;
            continue;
        }
        let run_end = (x..row.len()).find(|&i| row[i].is_finite()).unwrap_or(row.len());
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
            alpha_steps in 1u8..8,
        ) {
            // Quarter-pixel disparities with large jumps (occlusions and disocclusions).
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
