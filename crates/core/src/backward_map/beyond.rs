//! Enhanced mode's preparation of the disparities beyond a camera ([`Enhancements::median_beyond`]).
//! Beyond a camera each surface moves farther than the pair's baseline, so the nearer view's
//! disparity errors are amplified (doubled at alpha 2): the disparities are taken through a
//! 3×3 median ([`median_3x3`]), which removes isolated wrong matches and keeps depth edges,
//! and segments up to [`EXPANSION_BEYOND_PX`] stay surfaces (a slanted surface stretches
//! more the farther the view moves). Between the cameras nothing changes.

use rayon::prelude::*;

use super::Enhancements;
use crate::image::{Plane, rows_per_band};

/// The expansion threshold enhanced mode uses at least beyond a camera, pixels (2 px
/// measured 0.07 dB lower at alpha 2 with matched disparities).
pub const EXPANSION_BEYOND_PX: f32 = 3.0;

/// Whether `alpha` lies beyond a camera (outside `[0, 1]`).
pub(crate) fn is_beyond(alpha: f32) -> bool {
    !(0.0..=1.0).contains(&alpha)
}

/// Both disparity maps through [`median_3x3`] when `enhancements` ask for it beyond a camera;
/// `None` otherwise (the maps as they are).
pub(crate) fn prepare(
    left: &Plane,
    right: &Plane,
    alpha: f32,
    enhancements: Enhancements,
) -> Option<(Plane, Plane)> {
    (enhancements.median_beyond && is_beyond(alpha)).then(|| (median_3x3(left), median_3x3(right)))
}

/// The expansion threshold the maps use: `threshold`, at least [`EXPANSION_BEYOND_PX`] when
/// `enhancements` prepare the disparities beyond a camera.
pub(crate) fn expansion_threshold(threshold: f32, alpha: f32, enhancements: Enhancements) -> f32 {
    match enhancements.median_beyond && is_beyond(alpha) {
        true => threshold.max(EXPANSION_BEYOND_PX),
        false => threshold,
    }
}

/// The 3×3 median of the finite samples around each pixel (the upper median of an even
/// count; borders use the samples inside the plane); a pixel with no finite sample around it
/// keeps its value.
pub fn median_3x3(plane: &Plane) -> Plane {
    let (width, height) = plane.size();
    let mut result = plane.clone();
    if width == 0 || height == 0 {
        return result;
    }
    let rows = rows_per_band(height);
    result.data_mut().par_chunks_mut(width * rows).enumerate().for_each(|(band, out)| {
        for (y, row) in (band * rows..).zip(out.chunks_exact_mut(width)) {
            median_row(plane, y, row);
        }
    });
    result
}

/// Row `y` of [`median_3x3`] into `out`.
fn median_row(plane: &Plane, y: usize, out: &mut [f32]) {
    let (width, height) = plane.size();
    let neighbours: Vec<&[f32]> = (y.saturating_sub(1)..(y + 2).min(height)).map(|y| plane.row(y)).collect();
    for (x, value) in out.iter_mut().enumerate() {
        let mut window = [0.0f32; 9];
        let mut count = 0;
        for row in &neighbours {
            for &sample in &row[x.saturating_sub(1)..(x + 2).min(width)] {
                if sample.is_finite() {
                    window[count] = sample;
                    count += 1;
                }
            }
        }
        if count > 0 {
            let window = &mut window[..count];
            window.sort_unstable_by(f32::total_cmp);
            *value = window[count / 2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_removes_a_wrong_match_and_keeps_a_depth_edge() {
        // A step from 10 to 30 at column 4, a wrong match of 90 at (2, 2), an unknown at (6, 1).
        let mut plane = Plane::from_fn(8, 5, |x, _| if x < 4 { 10.0 } else { 30.0 });
        plane.set(2, 2, 90.0);
        plane.set(6, 1, f32::NAN);
        let median = median_3x3(&plane);
        for y in 0..5 {
            for x in 0..8 {
                assert_eq!(median.get(x, y), if x < 4 { 10.0 } else { 30.0 }, "({x}, {y})");
            }
        }
        // Nothing finite around: the pixel keeps its value.
        let unknown = median_3x3(&Plane::filled(3, 3, f32::NAN));
        assert!(unknown.data().iter().all(|v| v.is_nan()));
    }

    #[test]
    fn only_beyond_a_camera_with_the_switch() {
        let plane = Plane::from_fn(6, 3, |x, y| (x * y) as f32);
        let on = Enhancements { median_beyond: true, ..Enhancements::NONE };
        assert!(prepare(&plane, &plane, 0.5, on).is_none());
        assert!(prepare(&plane, &plane, 1.5, Enhancements::NONE).is_none());
        assert!(prepare(&plane, &plane, -0.5, on).is_some());
        assert_eq!(expansion_threshold(2.0, 2.0, on), EXPANSION_BEYOND_PX);
        assert_eq!(expansion_threshold(2.0, 1.0, on), 2.0);
        assert_eq!(expansion_threshold(5.0, 2.0, on), 5.0);
    }
}
