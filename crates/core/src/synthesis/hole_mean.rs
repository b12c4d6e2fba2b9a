//! Enhanced mode's hole fill beyond a camera, second step ([`Enhancements::hole_mean_beyond`]):
//! the row-by-row fill of the background side gives each row of a wide disocclusion its own
//! value (streaks); each hole pixel becomes the mean of the hole pixels of its column within
//! [`HOLE_MEAN_ROWS`], all read from the row fill, so the hole shows the background's local
//! mean. Visible pixels are untouched.
//!
//! [`Enhancements::hole_mean_beyond`]: crate::backward_map::Enhancements::hole_mean_beyond

use rayon::prelude::*;

use super::Visibility;
use crate::image::{Image, Plane, rows_per_band};

/// Rows above and below a hole pixel whose hole pixels its mean takes (5 and 20 measured
/// within 0.05 dB of 10 at alpha 1.5 and 2).
pub const HOLE_MEAN_ROWS: usize = 10;

/// Replaces every hole pixel of `image` (`mask` holds the [`Visibility`] codes) by the mean
/// of the hole pixels of its column within [`HOLE_MEAN_ROWS`] rows, read from `image` as it
/// was.
pub(crate) fn average_hole_columns(image: &mut Image, mask: &Plane) {
    let (width, height) = mask.size();
    let hole = Visibility::Hole.code();
    if !mask.data().contains(&hole) {
        return;
    }
    let rows = rows_per_band(height);
    for plane in image.planes_mut() {
        let source = plane.clone();
        plane.data_mut().par_chunks_mut(width * rows).enumerate().for_each(|(band, out)| {
            for (y, row) in (band * rows..).zip(out.chunks_exact_mut(width)) {
                let window = y.saturating_sub(HOLE_MEAN_ROWS)..(y + HOLE_MEAN_ROWS + 1).min(height);
                for (x, value) in row.iter_mut().enumerate() {
                    if mask.get(x, y) != hole {
                        continue;
                    }
                    let (mut sum, mut count) = (0.0f32, 0.0f32);
                    for other in window.clone().filter(|&other| mask.get(x, other) == hole) {
                        sum += source.get(x, other);
                        count += 1.0;
                    }
                    *value = sum / count;
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hole_pixels_take_their_columns_hole_mean_and_the_rest_stays() {
        // Column 1 is a hole on rows 0..4 with the row fills 0, 1, 2, 3; column 0 is seen.
        let image = Image::from_fn(2, 5, 1, |_, x, y| (x * 10 + y) as f32);
        let mask = Plane::from_fn(2, 5, |x, y| {
            if x == 1 && y < 4 { Visibility::Hole.code() } else { Visibility::RightOnly.code() }
        });
        let mut averaged = image.clone();
        average_hole_columns(&mut averaged, &mask);
        assert_eq!(averaged.plane(0).data(), &[0.0, 11.5, 1.0, 11.5, 2.0, 11.5, 3.0, 11.5, 4.0, 14.0]);
    }
}
