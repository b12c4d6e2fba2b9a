//! Motion between consecutive frames of one view, and sampling of the previous frame along it.
//!
//! A [`Motion`] belongs to frame `t` and looks back: the pixel at `p` in frame `t` shows the
//! point that was at `p − m_t(p)` in frame `t − 1` (`m_t = (x, y)`, in pixels, `y` down the
//! rows as the image rows go). `visible` is 1.0 where that point was visible in frame `t − 1`
//! (not hidden and inside the frame), 0.0 where it was not: a pixel that just appeared has no
//! past. [`Motion::warp_previous`] samples a plane of frame `t − 1` at `p − m_t(p)` with
//! bilinear weights, NaN where `visible` is 0 or the position falls outside the frame.

use crate::error::{CoreError, Result};
use crate::image::Plane;

/// The backward motion of one view at one frame (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Horizontal motion, pixels: the point was at `x − m.x` in the previous frame.
    pub x: Plane,
    /// Vertical motion, pixels, down the rows.
    pub y: Plane,
    /// 1.0 where the point was visible in the previous frame, 0.0 where it was not.
    pub visible: Plane,
}

impl Motion {
    /// Motion from its planes; errors when their sizes differ or a visible motion is not
    /// finite.
    pub fn new(x: Plane, y: Plane, visible: Plane) -> Result<Self> {
        let (width, height) = x.size();
        y.expect_size("vertical motion", width, height)?;
        visible.expect_size("motion visibility", width, height)?;
        let bad = (0..width * height)
            .any(|i| visible.data()[i] != 0.0 && !(x.data()[i].is_finite() && y.data()[i].is_finite()));
        if bad {
            return Err(CoreError::InvalidImage("motion is not finite where it is marked visible".into()));
        }
        Ok(Self { x, y, visible })
    }

    /// No motion, every pixel visible: the previous frame is the same image.
    pub fn still(width: usize, height: usize) -> Self {
        Self {
            x: Plane::zeros(width, height),
            y: Plane::zeros(width, height),
            visible: Plane::filled(width, height, 1.0),
        }
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        self.x.size()
    }

    /// Mean end-point error of this motion against `exact`, in pixels, over the pixels visible
    /// in `exact` (0 when none is); the sizes must agree.
    pub fn end_point_error(&self, exact: &Motion) -> f64 {
        let (found_x, found_y) = (self.x.data(), self.y.data());
        let (exact_x, exact_y) = (exact.x.data(), exact.y.data());
        let visible: Vec<usize> = (0..exact_x.len()).filter(|&i| exact.visible.data()[i] != 0.0).collect();
        let error = |i: usize| f64::from((found_x[i] - exact_x[i]).hypot(found_y[i] - exact_y[i]));
        visible.iter().map(|&i| error(i)).sum::<f64>() / visible.len().max(1) as f64
    }

    /// Fraction of the pixels marked visible in the previous frame.
    pub fn visible_fraction(&self) -> f64 {
        let data = self.visible.data();
        data.iter().filter(|&&v| v != 0.0).count() as f64 / data.len().max(1) as f64
    }

    /// How much the neighbourhood of pixel `(x, y)` grew since the previous frame, from the vertical
    /// derivative of the motion: a point at `y` came from `y − m_y(y)`, so the rows around it
    /// were stretched by `1 / (1 − ∂m_y/∂y)`. The derivative is the smaller (in size) of the
    /// two one-sided differences whose neighbour is visible, so a pixel beside an edge takes it
    /// from its own side; 1 where neither neighbour is visible. Clamped to [0.8, 1.25].
    /// Disparities grow by the same factor when a surface comes closer (the image of a
    /// fronto-parallel surface and its disparity both scale as `1/Z`); rows, not columns,
    /// because rectified views are shifted along the rows by the disparity itself. From the
    /// pixel's column alone (three rows), so a pass computes it only where it needs it.
    pub fn scale_at(&self, x: usize, y: usize) -> f32 {
        let height = self.x.height();
        let visible = |y: usize| self.visible.get(x, y) != 0.0;
        let m = |y: usize| self.y.get(x, y);
        let above = (y > 0 && visible(y - 1)).then(|| m(y) - m(y - 1));
        let below = (y + 1 < height && visible(y + 1)).then(|| m(y + 1) - m(y));
        let derivative = match (above, below) {
            (Some(a), Some(b)) => {
                if a.abs() <= b.abs() {
                    a
                } else {
                    b
                }
            }
            (Some(d), None) | (None, Some(d)) => d,
            (None, None) => 0.0,
        };
        (1.0 / (1.0 - derivative)).clamp(0.8, 1.25)
    }

    /// `previous` (a plane of frame `t − 1`) seen from frame `t`: bilinear samples at
    /// `p − m_t(p)`, NaN where the point was not visible or falls outside `previous` (a
    /// position within half a pixel of the border is clamped onto it). A NaN among the four
    /// neighbours makes the sample NaN.
    pub fn warp_previous(&self, previous: &Plane) -> Result<Plane> {
        let (width, height) = self.size();
        previous.expect_size("previous frame", width, height)?;
        Ok(Plane::from_fn(width, height, |x, y| {
            if self.visible.get(x, y) == 0.0 {
                return f32::NAN;
            }
            let source_x = x as f32 - self.x.get(x, y);
            let source_y = y as f32 - self.y.get(x, y);
            bilinear(previous, source_x, source_y)
        }))
    }
}

/// `plane` at `(x, y)` with bilinear weights; NaN outside the frame (beyond half a pixel).
pub fn bilinear(plane: &Plane, x: f32, y: f32) -> f32 {
    let (width, height) = plane.size();
    match (LinearTap::new(x, width), LinearTap::new(y, height)) {
        (Some(across), Some(down)) => across.sample_down(&down, plane),
        _ => f32::NAN,
    }
}

/// The two samples and the weight of linear interpolation at one position along `n` samples:
/// found once, applied to several rows (a pass that samples three planes at one position).
#[derive(Debug, Clone, Copy)]
pub struct LinearTap {
    first: usize,
    second: usize,
    weight: f32,
}

impl LinearTap {
    /// The tap at `v`, clamped onto the samples within half a pixel of them; `None` beyond
    /// (or at NaN).
    pub fn new(v: f32, n: usize) -> Option<Self> {
        if !(v >= -0.5 && v <= n as f32 - 0.5) {
            return None;
        }
        let v = v.clamp(0.0, (n - 1) as f32);
        // Truncation is the floor of this non-negative position (and no call to libm's floorf).
        let first = v as usize;
        Some(Self { first, second: (first + 1).min(n - 1), weight: v - first as f32 })
    }

    /// `row` interpolated at the tap.
    pub fn sample(&self, row: &[f32]) -> f32 {
        row[self.first] * (1.0 - self.weight) + row[self.second] * self.weight
    }

    /// `plane` interpolated at this tap across its rows and `down` (a tap along its columns):
    /// the [`bilinear`] sample.
    pub fn sample_down(&self, down: &LinearTap, plane: &Plane) -> f32 {
        let (top, bottom) = (self.sample(plane.row(down.first)), self.sample(plane.row(down.second)));
        top * (1.0 - down.weight) + bottom * down.weight
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_end_point_error_is_the_mean_distance_over_the_visible_pixels() {
        let exact = Motion::new(
            Plane::from_fn(2, 1, |_, _| 3.0),
            Plane::from_fn(2, 1, |_, _| 4.0),
            Plane::from_fn(2, 1, |x, _| if x == 0 { 1.0 } else { 0.0 }),
        )
        .unwrap();
        assert_eq!(Motion::still(2, 1).end_point_error(&exact), 5.0);
        assert_eq!(exact.end_point_error(&exact), 0.0);
        assert_eq!(exact.end_point_error(&Motion::still(2, 1)), 5.0);
        let hidden = Motion { visible: Plane::zeros(2, 1), ..exact.clone() };
        assert_eq!(Motion::still(2, 1).end_point_error(&hidden), 0.0);
    }

    #[test]
    fn a_uniform_shift_samples_the_previous_frame_there() {
        let previous = Plane::from_fn(8, 6, |x, y| (3 * x + 10 * y) as f32);
        let motion =
            Motion::new(Plane::filled(8, 6, 1.5), Plane::filled(8, 6, -1.0), Plane::filled(8, 6, 1.0));
        let warped = motion.unwrap().warp_previous(&previous).unwrap();
        // p − m = (x − 1.5, y + 1): a linear ramp is sampled exactly.
        assert_eq!(warped.get(4, 2), 3.0 * 2.5 + 10.0 * 3.0);
        // x − 1.5 < −0.5 at x = 0: outside the previous frame.
        assert!(warped.get(0, 2).is_nan());
        // y + 1 = 6 > 5.5 on the last row.
        assert!(warped.get(4, 5).is_nan());
    }

    #[test]
    fn a_zoom_has_its_scale() {
        // p = 1.02·p' about row 0: m_y = y − y/1.02.
        let motion = Motion::new(
            Plane::zeros(3, 6),
            Plane::from_fn(3, 6, |_, y| y as f32 * (1.0 - 1.0 / 1.02)),
            Plane::filled(3, 6, 1.0),
        )
        .unwrap();
        for (x, y) in [(0, 0), (2, 3), (1, 5)] {
            assert!((motion.scale_at(x, y) - 1.02).abs() < 1e-5, "{}", motion.scale_at(x, y));
        }
        assert_eq!(Motion::still(2, 2).scale_at(1, 1), 1.0);
    }

    #[test]
    fn invisible_pixels_have_no_past_and_bad_motion_is_refused() {
        let mut visible = Plane::filled(4, 4, 1.0);
        visible.set(1, 1, 0.0);
        let motion = Motion::new(Plane::zeros(4, 4), Plane::zeros(4, 4), visible.clone()).unwrap();
        let warped = motion.warp_previous(&Plane::filled(4, 4, 2.0)).unwrap();
        assert!(warped.get(1, 1).is_nan());
        assert_eq!(warped.get(2, 1), 2.0);
        assert!((motion.visible_fraction() - 15.0 / 16.0).abs() < 1e-12);
        let mut x = Plane::zeros(4, 4);
        x.set(2, 2, f32::NAN);
        assert!(Motion::new(x, Plane::zeros(4, 4), visible).is_err());
        assert!(Motion::new(Plane::zeros(4, 4), Plane::zeros(3, 4), Plane::zeros(4, 4)).is_err());
    }
}
