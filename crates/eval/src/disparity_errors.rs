//! How far a disparity map is from the ground truth: the fraction of bad pixels.
//!
//! A pixel is bad-*t* when `|d − d_gt| > t` pixels of the image's own resolution (the ground
//! truth is the disparity file divided by the scene's divisor), counted at every pixel of the
//! image, over two sets: the pixels with a known ground truth (Middlebury: 0 = unknown), and
//! those of them that are not occluded, i.e. pass a left-right check of the two ground-truth
//! maps ([`unoccluded`]). An unknown estimate (NaN) is bad.

use interaxial_core::Plane;

/// Two ground-truth disparities closer than this (pixels) see the same surface point.
const CONSISTENT_PX: f32 = 1.0;

/// The bad-pixel fractions of one map (in [0, 1]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BadPixels {
    /// `|d − d_gt| > 1` px, over the unoccluded pixels with a known ground truth.
    pub bad1_unoccluded: f64,
    /// `|d − d_gt| > 2` px, over the unoccluded pixels.
    pub bad2_unoccluded: f64,
    /// `|d − d_gt| > 1` px, over every pixel with a known ground truth.
    pub bad1_all: f64,
    /// `|d − d_gt| > 2` px, over every pixel with a known ground truth.
    pub bad2_all: f64,
}

/// The left view's pixels whose ground truth is known and whose correspondence in the right
/// view (`x − d_l`) carries a right-view ground truth within 1 px of it: seen by both views.
/// `truth_left` and `truth_right` are the raw maps (NaN = unknown), the same size.
pub fn unoccluded(truth_left: &Plane, truth_right: &Plane) -> Vec<bool> {
    let (width, height) = truth_left.size();
    let mut seen = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let d = truth_left.get(x, y);
            let target = (x as f32 - d).round();
            let consistent = d.is_finite()
                && (0.0..width as f32).contains(&target)
                && (truth_right.get(target as usize, y) - d).abs() <= CONSISTENT_PX;
            seen.push(consistent);
        }
    }
    seen
}

/// The bad pixels of `estimate` against `truth` (NaN = unknown), `unoccluded` from
/// [`unoccluded`]; `None` when the ground truth knows no pixel.
pub fn bad_pixels(estimate: &Plane, truth: &Plane, unoccluded: &[bool]) -> Option<BadPixels> {
    let mut counts = [0usize; 6]; // known, bad1, bad2, unoccluded, bad1 there, bad2 there
    for ((&d, &truth), &seen) in estimate.data().iter().zip(truth.data()).zip(unoccluded) {
        if !truth.is_finite() {
            continue;
        }
        // An unknown estimate (NaN) is bad at any threshold.
        let error = if d.is_nan() { f32::INFINITY } else { (d - truth).abs() };
        let (bad1, bad2) = (error > 1.0, error > 2.0);
        let add = [true, bad1, bad2, seen, seen && bad1, seen && bad2];
        for (count, add) in counts.iter_mut().zip(add) {
            *count += usize::from(add);
        }
    }
    let fraction = |count: usize, of: usize| if of == 0 { 0.0 } else { count as f64 / of as f64 };
    (counts[0] > 0).then(|| BadPixels {
        bad1_unoccluded: fraction(counts[4], counts[3]),
        bad2_unoccluded: fraction(counts[5], counts[3]),
        bad1_all: fraction(counts[1], counts[0]),
        bad2_all: fraction(counts[2], counts[0]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_occluded_pixel_fails_the_left_right_check() {
        // Left: 2 everywhere but x = 5 (4, seen at 1 where the right map says 2) and an unknown.
        let left = Plane::from_fn(8, 1, |x, _| match x {
            5 => 4.0,
            6 => f32::NAN,
            _ => 2.0,
        });
        let right = Plane::from_fn(8, 1, |_, _| 2.0);
        let seen = unoccluded(&left, &right);
        // x = 0, 1 land outside the right view; 5 disagrees; 6 is unknown.
        assert_eq!(seen, [false, false, true, true, true, false, false, true]);
    }

    #[test]
    fn bad_pixels_count_errors_beyond_one_and_two_pixels_where_the_truth_is_known() {
        let truth = Plane::from_fn(5, 1, |x, _| if x == 4 { f32::NAN } else { 10.0 });
        let estimate = Plane::from_vec(5, 1, vec![10.5, 11.5, 12.5, f32::NAN, 0.0]).unwrap();
        let seen = [true, true, false, true, true];
        let bad = bad_pixels(&estimate, &truth, &seen).unwrap();
        // Known: x = 0..4; bad-1: 11.5, 12.5, NaN; bad-2: 12.5, NaN.
        assert_eq!((bad.bad1_all, bad.bad2_all), (0.75, 0.5));
        // Unoccluded and known: x = 0, 1, 3; bad-1: 11.5, NaN; bad-2: NaN.
        assert_eq!((bad.bad1_unoccluded, bad.bad2_unoccluded), (2.0 / 3.0, 1.0 / 3.0));
        assert_eq!(bad_pixels(&estimate, &Plane::from_fn(5, 1, |_, _| f32::NAN), &seen), None);
    }
}
