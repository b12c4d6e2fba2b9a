//! Whether a disparity map's values are plausible for its image: a check for the commonest
//! input mistake, 8/16-bit disparity codes (Middlebury's PNGs store 2·d, 4·d or 8·d) read as
//! pixels because their divisor was not given.
//!
//! The rule looks at the map's *reach*, the 99th percentile of |d| over its known samples (so
//! that a few stray values do not count), against the map's width:
//!
//! 1. a reach above half the width is implausible whatever the file: no stereo pair shows the
//!    same point more than half a frame apart;
//! 2. whole values on at least [`MIN_CODE_LEVELS`] levels with a reach above a fifth of the
//!    width are codes read as pixels. A disparity that was measured, refined or rendered to a
//!    fraction of a pixel is almost never whole at every sample, while codes divided by the
//!    wrong divisor (1) all are; and real scenes stay below a fifth of the width (Middlebury's
//!    close-range scenes, the widest common data, reach 18% of it with the right divisor),
//!    while codes of a divisor of 2 or more at least double that. A genuine whole-valued map
//!    (a block matcher without sub-pixel refinement) passes unless it reaches past a fifth of
//!    the width; a map of a few labels (a constant test disparity) passes always.

use std::fmt;

use crate::image::Plane;

/// The percentile of |d| that is a map's reach.
pub const REACH_PERCENTILE: f64 = 0.99;

/// Rule 1: a reach above this fraction of the width is implausible.
pub const WIDTH_FRACTION: f32 = 0.5;

/// Rule 2: a whole-valued map reaching above this fraction of the width looks like codes.
pub const CODE_WIDTH_FRACTION: f32 = 0.2;

/// Rule 2: the fewest distinct whole values that look like codes rather than labels.
pub const MIN_CODE_LEVELS: usize = 16;

/// Why a disparity map's values look wrong for its image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Implausible {
    /// Rule 1: the reach is above half the width.
    WiderThanHalf {
        /// The 99th percentile of |d|, pixels.
        reach: f32,
        /// The map's width, pixels.
        width: usize,
    },
    /// Rule 2: whole values on many levels reaching above a fifth of the width.
    UnscaledCodes {
        /// The 99th percentile of |d|, pixels.
        reach: f32,
        /// The map's width, pixels.
        width: usize,
    },
}

impl fmt::Display for Implausible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Implausible::WiderThanHalf { reach, width } => {
                write!(f, "disparities reach {reach:.0} px, more than half the {width} px width of the image")
            }
            Implausible::UnscaledCodes { reach, width } => write!(
                f,
                "disparities are whole numbers reaching {reach:.0} px ({:.0}% of the {width} px \
                 width), like 8/16-bit codes read as pixels",
                100.0 * reach / width.max(1) as f32
            ),
        }
    }
}

/// Checks `disparity` (NaN or infinite = unknown) by the rules of the module's docs; `None`
/// when its values are plausible or it has no known sample.
pub fn check_disparity(disparity: &Plane) -> Option<Implausible> {
    let width = disparity.width();
    let reach = reach(disparity.data())?;
    if reach > WIDTH_FRACTION * width as f32 {
        return Some(Implausible::WiderThanHalf { reach, width });
    }
    if reach > CODE_WIDTH_FRACTION * width as f32 && whole_levels(disparity.data()) >= MIN_CODE_LEVELS {
        return Some(Implausible::UnscaledCodes { reach, width });
    }
    None
}

/// The [`REACH_PERCENTILE`] of |d| over the finite samples, `None` when there is none.
fn reach(data: &[f32]) -> Option<f32> {
    let mut magnitudes: Vec<f32> = data.iter().filter(|d| d.is_finite()).map(|d| d.abs()).collect();
    if magnitudes.is_empty() {
        return None;
    }
    let index = ((magnitudes.len() - 1) as f64 * REACH_PERCENTILE).round() as usize;
    let (_, reach, _) = magnitudes.select_nth_unstable_by(index, f32::total_cmp);
    Some(*reach)
}

/// How many distinct values the finite samples take, counted up to [`MIN_CODE_LEVELS`], when
/// every one is whole; 0 when one is not.
fn whole_levels(data: &[f32]) -> usize {
    let mut levels: Vec<f32> = Vec::with_capacity(MIN_CODE_LEVELS);
    for &d in data.iter().filter(|d| d.is_finite()) {
        if d.fract() != 0.0 {
            return 0;
        }
        if levels.len() < MIN_CODE_LEVELS && !levels.contains(&d) {
            levels.push(d);
        }
    }
    levels.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SyntheticScene;

    /// A `width`×8 map whose column `x` holds `value(x)`.
    fn map(width: usize, value: impl Fn(usize) -> f32) -> Plane {
        Plane::from_fn(width, 8, |x, _| value(x))
    }

    /// Middlebury-like codes: whole values from 20 to 80 across a 200 px wide map.
    fn codes(x: usize) -> f32 {
        (20 + x * 60 / 199) as f32
    }

    #[test]
    fn codes_read_as_pixels_are_found_and_their_scaled_values_pass() {
        let found = check_disparity(&map(200, codes));
        assert!(
            matches!(found, Some(Implausible::UnscaledCodes { width: 200, reach }) if reach >= 79.0),
            "{found:?}"
        );
        let text = found.unwrap().to_string();
        assert!(text.contains("whole numbers") && text.contains("200 px"), "{text}");
        // The same codes divided by 2 are half-integers within a fifth of the width.
        assert_eq!(check_disparity(&map(200, |x| codes(x) / 2.0)), None);
        // A whole-valued map within a fifth of the width passes (a matcher without refinement).
        assert_eq!(check_disparity(&map(500, |x| codes(x.min(199)))), None);
    }

    #[test]
    fn a_few_labels_are_no_codes_but_half_the_width_is_too_wide() {
        assert_eq!(check_disparity(&map(200, |x| if x < 100 { 60.0 } else { 70.0 })), None);
        let wide = check_disparity(&map(200, |x| 101.5 + x as f32 / 1000.0));
        assert!(matches!(wide, Some(Implausible::WiderThanHalf { width: 200, .. })), "{wide:?}");
        assert!(wide.unwrap().to_string().contains("more than half"), "{wide:?}");
        let negative = check_disparity(&map(200, |x| -150.25 - x as f32 / 1000.0));
        assert!(matches!(negative, Some(Implausible::WiderThanHalf { .. })), "{negative:?}");
    }

    #[test]
    fn unknown_samples_and_a_few_strays_do_not_count() {
        assert_eq!(check_disparity(&Plane::filled(50, 4, f32::NAN)), None);
        // Codes everywhere but on 1 sample in 200 of unknown or stray values.
        let with_unknown = map(200, |x| if x % 2 == 0 { f32::NAN } else { codes(x) });
        assert!(matches!(check_disparity(&with_unknown), Some(Implausible::UnscaledCodes { .. })));
        let strays = map(200, |x| if x == 7 { 190.0 } else { x as f32 / 10.0 + 0.25 });
        assert_eq!(check_disparity(&strays), None);
    }

    #[test]
    fn the_synthetic_scene_is_plausible() {
        for (width, height) in [(32, 16), (192, 108), (640, 360)] {
            let scene = SyntheticScene::new(width, height).unwrap();
            assert_eq!(check_disparity(&scene.disparity_left()), None, "{width}x{height}");
            assert_eq!(check_disparity(&scene.disparity_right()), None, "{width}x{height}");
        }
    }
}
