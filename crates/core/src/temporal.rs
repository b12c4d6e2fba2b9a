//! Temporal filtering of a shot's disparity maps along motion, against flicker.
//!
//! A matcher run on each frame alone errs differently on each frame (on a repetitive pattern
//! it picks another period, on a flat patch another guess), so the new view's artifacts come
//! and go: flicker. [`DisparityFilter`] keeps the previous frame's filtered maps and, for each
//! pixel, looks at the past disparity of the point it shows: the previous map sampled at
//! `p − m_t(p)` ([`Motion::warp_previous`]), grown by the motion's
//! [`local_scale`](Motion::local_scale) (a surface coming closer grows in disparity as in
//! size). Then:
//!
//! - where the point was not visible in the previous frame (a disocclusion, the frame's
//!   border) or either disparity is unknown, the new disparity stands;
//! - where new and past agree within `tolerance` pixels, they are blended, a recursive
//!   (exponential) average along motion: `d̃_t = (1 − w)·d_t + w·d̃_{t−1}(p − m_t)`;
//! - where they disagree, the one whose match is better in this frame's pair stands, the past
//!   one when its photometric cost (mean absolute colour difference over a 5×5 window
//!   between the view and the other view shifted by that disparity) is within `margin` of the
//!   new one's: a choice the pair cannot make is made once and kept, so an error sticks to the
//!   content instead of coming and going, while a past that no longer matches (a moving
//!   depth edge, a change of the scene) gives way at once instead of smearing.
//!
//! `d_l` follows the left view's motion and is matched against the right view, `d_r` the
//! right view's against the left one.
//!
//! **Measured, not used.** On the moving synthetic scene (`interaxial demo --frames 24 --size
//! 320x180`, alpha 0.5) it lowers the flicker of the matched chain by 13% and costs 1.9 dB of
//! mean PSNR (0.2 dB with exact disparities): short of the aim (half the flicker, no PSNR
//! lost), so no pipeline runs it. The table and the variants tried are in the README.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::motion::{Motion, bilinear};
use crate::param::ParamRange;

/// The parameters of [`DisparityFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemporalParams {
    /// Weight of the past, `w`, where new and past agree: 0 = no averaging.
    pub weight: f32,
    /// Largest difference, pixels, between a new disparity and its past for the two to be
    /// blended.
    pub tolerance: f32,
    /// How much worse (mean absolute difference, image units) the past disparity's match may
    /// be than the new one's and still be kept where they disagree.
    pub margin: f32,
}

impl TemporalParams {
    /// Valid weights of the past: below 1, so every frame counts.
    pub const WEIGHT: ParamRange = ParamRange::new("temporal_weight", 0.0, 0.95);
    /// Valid tolerances, pixels.
    pub const TOLERANCE: ParamRange = ParamRange::new("temporal_tolerance", 0.0, 1000.0);
    /// Valid margins.
    pub const MARGIN: ParamRange = ParamRange::new("temporal_margin", 0.0, 1.0);
    /// The defaults: the variant that lost the least PSNR on the moving synthetic scene.
    pub const DEFAULT: Self = Self { weight: 0.8, tolerance: 1.0, margin: 0.0 };

    /// Checks the parameters against their ranges.
    pub fn validate(&self) -> Result<()> {
        Self::WEIGHT.check_f32(self.weight)?;
        Self::TOLERANCE.check_f32(self.tolerance)?;
        Self::MARGIN.check_f32(self.margin)
    }
}

impl Default for TemporalParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Half the side of the window of the photometric cost.
const COST_RADIUS: usize = 2;

/// The filtered maps of the previous frame, and the parameters (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct DisparityFilter {
    params: TemporalParams,
    previous: Option<[Plane; 2]>,
}

/// One frame's input: both views, `d_l` and `d_r`.
#[derive(Debug, Clone, Copy)]
pub struct StereoFrame<'a> {
    /// The left view.
    pub left: &'a Image,
    /// The right view.
    pub right: &'a Image,
    /// `d_l`, on left-view pixels.
    pub disparity_left: &'a Plane,
    /// `d_r`, on right-view pixels.
    pub disparity_right: &'a Plane,
}

impl DisparityFilter {
    /// A filter that has seen no frame; errors on parameters out of range.
    pub fn new(params: TemporalParams) -> Result<Self> {
        params.validate()?;
        Ok(Self { params, previous: None })
    }

    /// Filters the next frame's `d_l` and `d_r`, given the backward motions of the left and
    /// the right view from the previous frame (`None` at a cut: the frame starts afresh).
    /// Returns the filtered maps, which become the past of the next frame. Errors on sizes
    /// that differ between the views, the maps, the motions or from the previous frame.
    pub fn filter(&mut self, frame: StereoFrame<'_>, motion: Option<[&Motion; 2]>) -> Result<[Plane; 2]> {
        let (width, height) = frame.left.size();
        frame.right.expect_same_shape("right view", frame.left)?;
        frame.disparity_left.expect_size("d_l", width, height)?;
        frame.disparity_right.expect_size("d_r", width, height)?;
        let filtered = match (&self.previous, motion) {
            (Some(previous), Some(motions)) => {
                if previous[0].size() != (width, height) {
                    return Err(CoreError::InvalidImage(format!(
                        "frame of {width}×{height} after one of {}×{}",
                        previous[0].width(),
                        previous[0].height()
                    )));
                }
                let [past_left, past_right] = previous;
                let [motion_left, motion_right] = motions;
                let left = Side { view: frame.left, other: frame.right, direction: -1.0 };
                let right = Side { view: frame.right, other: frame.left, direction: 1.0 };
                [
                    self.combine(&left, frame.disparity_left, &past(past_left, motion_left)?),
                    self.combine(&right, frame.disparity_right, &past(past_right, motion_right)?),
                ]
            }
            _ => [frame.disparity_left.clone(), frame.disparity_right.clone()],
        };
        self.previous = Some(filtered.clone());
        Ok(filtered)
    }

    /// The new map combined with the past one (already moved along the motion).
    fn combine(&self, side: &Side<'_>, now: &Plane, past: &Plane) -> Plane {
        let TemporalParams { weight, tolerance, margin } = self.params;
        let (width, height) = now.size();
        let mut data = vec![0.0f32; width * height];
        data.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let (d, p) = (now.get(x, y), past.get(x, y));
                *out = if !(d.is_finite() && p.is_finite()) {
                    d
                } else if (d - p).abs() <= tolerance {
                    (1.0 - weight) * d + weight * p
                } else if side.cost(x, y, p) <= side.cost(x, y, d) + margin {
                    p
                } else {
                    d
                };
            }
        });
        Plane::from_vec(width, height, data).expect("a plane of the same size")
    }
}

/// The past map of a view seen from the new frame, grown by the motion's local scale.
fn past(previous: &Plane, motion: &Motion) -> Result<Plane> {
    let mut warped = motion.warp_previous(previous)?;
    for (d, s) in warped.data_mut().iter_mut().zip(motion.local_scale().data()) {
        *d *= s;
    }
    Ok(warped)
}

/// A view, the other view, and the direction disparities point to in it (`d_l` maps `x` to
/// `x − d`, `d_r` to `x + d`).
struct Side<'a> {
    view: &'a Image,
    other: &'a Image,
    direction: f32,
}

impl Side<'_> {
    /// Mean absolute difference over channels and the window around `(x, y)` between the view
    /// and the other view shifted by `disparity` (samples outside the other view left out;
    /// infinite when all are).
    fn cost(&self, x: usize, y: usize, disparity: f32) -> f32 {
        let (width, height) = self.view.size();
        let (mut sum, mut count) = (0.0f32, 0usize);
        for wy in y.saturating_sub(COST_RADIUS)..(y + COST_RADIUS + 1).min(height) {
            for wx in x.saturating_sub(COST_RADIUS)..(x + COST_RADIUS + 1).min(width) {
                let source_x = wx as f32 + self.direction * disparity;
                for (mine, theirs) in self.view.planes().iter().zip(self.other.planes()) {
                    let other = bilinear(theirs, source_x, wy as f32);
                    if other.is_finite() {
                        sum += (mine.get(wx, wy) - other).abs();
                        count += 1;
                    }
                }
            }
        }
        if count == 0 { f32::INFINITY } else { sum / count as f32 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_on_a_still_surface_is_averaged_away() {
        let params = TemporalParams { weight: 0.75, tolerance: 2.0, ..TemporalParams::DEFAULT };
        let mut filter = DisparityFilter::new(params).unwrap();
        let still = Motion::still(4, 1);
        let view = Image::zeros(4, 1, 3);
        let mut last = 0.0;
        for t in 0..40 {
            let d = Plane::filled(4, 1, if t % 2 == 0 { 9.5 } else { 10.5 });
            let [left, right] = filter.filter(frame(&view, &view, &d, &d), Some([&still, &still])).unwrap();
            last = left.get(0, 0);
            assert_eq!(left, right);
        }
        // The ±0.5 alternation shrinks to ±0.5·(1 − w)/(1 + w) = ±0.071 around 10.
        assert!((last - 10.0).abs() < 0.08, "{last}");
    }

    /// A pair whose right view is the left one shifted by 10 pixels (`d_l = d_r = 10`), with a
    /// texture of period `period` along the rows.
    fn shifted_pair(period: usize) -> (Image, Image) {
        let texture =
            |x: usize| ((x % period) as f32 * 0.37).sin().abs() + ((x % period) as f32 * 1.7).cos().abs();
        let left = Image::from_fn(60, 7, 3, |c, x, _| texture(x) * (0.3 + 0.2 * c as f32));
        let right = Image::from_fn(60, 7, 3, |c, x, _| texture(x + 10) * (0.3 + 0.2 * c as f32));
        (left, right)
    }

    fn frame<'a>(left: &'a Image, right: &'a Image, d_l: &'a Plane, d_r: &'a Plane) -> StereoFrame<'a> {
        StereoFrame { left, right, disparity_left: d_l, disparity_right: d_r }
    }

    #[test]
    fn the_better_match_stands_and_an_ambiguous_choice_is_kept() {
        let still = Motion::still(60, 7);
        let run = |period: usize, past: f32, new: f32| -> f32 {
            let (left, right) = shifted_pair(period);
            let mut filter = DisparityFilter::new(TemporalParams::DEFAULT).unwrap();
            let (past, new) = (Plane::filled(60, 7, past), Plane::filled(60, 7, new));
            filter.filter(frame(&left, &right, &past, &past), None).unwrap();
            filter.filter(frame(&left, &right, &new, &new), Some([&still, &still])).unwrap()[0].get(30, 3)
        };
        // Aperiodic texture: a wrong new disparity gives way to the right past one, and a
        // wrong past one to the right new one.
        assert_eq!(run(1000, 10.0, 17.0), 10.0);
        assert_eq!(run(1000, 17.0, 10.0), 10.0);
        // Period 5: 10 and 15 match equally well; the past choice is kept.
        assert_eq!(run(5, 15.0, 10.0), 15.0);
        assert_eq!(run(5, 10.0, 15.0), 10.0);
    }

    #[test]
    fn disocclusions_and_unknowns_start_afresh() {
        let mut filter = DisparityFilter::new(TemporalParams::DEFAULT).unwrap();
        let (left, right) = shifted_pair(1000);
        let mut visible = Plane::filled(60, 7, 1.0);
        visible.set(1, 0, 0.0);
        let motion = Motion::new(Plane::zeros(60, 7), Plane::zeros(60, 7), visible).unwrap();
        let first = Plane::filled(60, 7, 10.0);
        filter.filter(frame(&left, &right, &first, &first), None).unwrap();
        let mut next = Plane::filled(60, 7, 10.5);
        next.set(1, 0, 30.0);
        next.set(2, 0, f32::NAN);
        let [d_l, _] = filter.filter(frame(&left, &right, &next, &next), Some([&motion, &motion])).unwrap();
        // Not visible before, unknown, blended.
        assert_eq!(d_l.get(1, 0), 30.0);
        assert!(d_l.get(2, 0).is_nan());
        assert!((d_l.get(3, 0) - 10.1).abs() < 1e-5);
        let [after_nan, _] =
            filter.filter(frame(&left, &right, &first, &first), Some([&motion, &motion])).unwrap();
        assert_eq!(after_nan.get(2, 0), 10.0);
    }

    #[test]
    fn bad_parameters_and_sizes_are_refused() {
        let err =
            DisparityFilter::new(TemporalParams { weight: 1.0, ..TemporalParams::DEFAULT }).unwrap_err();
        assert!(err.to_string().contains("temporal_weight"), "{err}");
        let mut filter = DisparityFilter::new(TemporalParams::DEFAULT).unwrap();
        let (view, small) = (Image::zeros(2, 2, 3), Plane::zeros(2, 2));
        assert!(filter.filter(frame(&view, &view, &small, &Plane::zeros(3, 2)), None).is_err());
        filter.filter(frame(&view, &view, &small, &small), None).unwrap();
        let (big_view, big) = (Image::zeros(3, 3, 3), Plane::zeros(3, 3));
        let still = Motion::still(3, 3);
        assert!(filter.filter(frame(&big_view, &big_view, &big, &big), Some([&still, &still])).is_err());
    }
}
