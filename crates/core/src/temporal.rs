//! The new view over time, against flicker: its motion, derived from the input views' motion
//! and the backward maps, and a recursive filter of the synthesized view along that motion.
//!
//! A matcher run on each frame alone errs differently on each frame (on a repetitive pattern
//! it picks another period, on a flat patch another guess), so the new view's artifacts come
//! and go: flicker.
//!
//! **The new view's motion** ([`view_motion`]). A new-view pixel `p` at frame `t` shows the
//! left-view point at `q = B_l(p)` (its backward map), which was at `q − m^l_t(q)` in the
//! previous left frame. Its new-view position then was that point moved by `−α·d_{t−1}`,
//! while `p` is `q − α·d_t`; a point keeps its disparity along the motion but for a dolly's
//! growth (`d_{t−1} = d_t / s`, `s` the motion's [local scale](Motion::local_scale)), so
//! `m_t(p) = m^l_t(q) − α·d_t(q)·(1 − 1/s)`, from this frame's disparities only. A pixel the
//! left view does not see takes the right view's point the same way (`+ (1 − α)·d_r`). It is
//! visible where the source pixel's motion is. No ground truth: a real plate's motion layers
//! give `m^l` and `m^r`.
//!
//! **The filter** ([`ViewFilter`]). The previous output is sampled along the new view's motion
//! with Catmull-Rom cubic weights (bilinear ones, frame after frame, blur a texture: −2 dB
//! with exact disparities). Where the new frame differs from that past by more than
//! `threshold` in some channel — an artifact that came or went — the two are blended, a
//! recursive average along motion, `o_t = (1 − w)·v_t + w·o_{t−1}(p − m_t)`. Elsewhere the new
//! frame stands untouched: where it agrees with its past (so exact disparities give the same
//! view), where the point was not visible in the previous frame (a disocclusion, the border),
//! and at motion edges (a neighbour within one pixel moving more than `edge_step` pixels
//! otherwise), where a sample of the past would mix two surfaces and a moving edge smear.
//!
//! The figures (moving synthetic scene, matched and exact disparities) and the variants tried
//! are in the README's section on flicker.

use rayon::prelude::*;

use crate::backward_map::BackwardMaps;
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::motion::{Motion, bilinear};
use crate::param::ParamRange;

/// The motions and disparities of both input views at one frame.
#[derive(Debug, Clone, Copy)]
pub struct InputMotion<'a> {
    /// The left view's backward motion.
    pub left: &'a Motion,
    /// The right view's backward motion.
    pub right: &'a Motion,
    /// `d_l`, on left-view pixels.
    pub disparity_left: &'a Plane,
    /// `d_r`, on right-view pixels.
    pub disparity_right: &'a Plane,
}

/// One input view as the new view sees it: its backward map, motion, disparity, local scale
/// and the factor of its disparity in the new view's position (`−α` left, `1 − α` right).
struct Source<'a> {
    map: Option<&'a Plane>,
    motion: &'a Motion,
    disparity: &'a Plane,
    scale: Plane,
    factor: f32,
}

impl Source<'_> {
    /// The new view's motion at row `y` through source column `q`, if the source sees it.
    fn motion_at(&self, x: usize, y: usize) -> Option<[f32; 2]> {
        let q = self.map?.get(x, y);
        if !q.is_finite() {
            return None;
        }
        let (width, _) = self.motion.size();
        let column = q.round().clamp(0.0, (width - 1) as f32) as usize;
        if self.motion.visible.get(column, y) == 0.0 {
            return None;
        }
        let (mx, my) = (bilinear(&self.motion.x, q, y as f32), bilinear(&self.motion.y, q, y as f32));
        let d = bilinear(self.disparity, q, y as f32);
        let growth = if d.is_finite() { d * (1.0 - 1.0 / self.scale.get(column, y)) } else { 0.0 };
        (mx.is_finite() && my.is_finite()).then_some([mx + self.factor * growth, my])
    }
}

/// The backward motion of the new view of `maps` (see the [module docs](self)). Errors when
/// the sizes of the maps, motions and disparities differ.
pub fn view_motion(maps: &BackwardMaps, input: InputMotion<'_>) -> Result<Motion> {
    let (width, height) = maps.size().ok_or_else(|| CoreError::InvalidImage("no backward maps".into()))?;
    for (what, plane) in [
        ("left motion", &input.left.x),
        ("right motion", &input.right.x),
        ("d_l", input.disparity_left),
        ("d_r", input.disparity_right),
    ] {
        plane.expect_size(what, width, height)?;
    }
    let sources = [
        Source {
            map: maps.left.as_ref(),
            motion: input.left,
            disparity: input.disparity_left,
            scale: input.left.local_scale(),
            factor: -maps.alpha,
        },
        Source {
            map: maps.right.as_ref(),
            motion: input.right,
            disparity: input.disparity_right,
            scale: input.right.local_scale(),
            factor: 1.0 - maps.alpha,
        },
    ];
    let mut samples = vec![[0.0f32, 0.0, 0.0]; width * height];
    samples.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, out) in row.iter_mut().enumerate() {
            *out = match sources.iter().find_map(|source| source.motion_at(x, y)) {
                Some([mx, my]) => [mx, my, 1.0],
                None => [0.0, 0.0, 0.0],
            };
        }
    });
    let plane = |k: usize| Plane::par_from_fn(width, height, |x, y| samples[y * width + x][k]);
    Motion::new(plane(0), plane(1), plane(2))
}

/// The parameters of [`ViewFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewFilterParams {
    /// Weight of the past, `w`, where the new frame changed.
    pub weight: f32,
    /// Smallest difference (image units, largest over channels) between the new frame and its
    /// past for the pixel to be blended: below it the new frame stands as it is.
    pub threshold: f32,
    /// Largest difference, pixels, between a pixel's motion and a neighbour's within a smooth
    /// motion (a larger one is a motion edge, where the past is not used).
    pub edge_step: f32,
}

impl ViewFilterParams {
    /// Valid weights of the past: below 1, so every frame counts.
    pub const WEIGHT: ParamRange = ParamRange::new("temporal_weight", 0.0, 0.95);
    /// Valid thresholds, image units.
    pub const THRESHOLD: ParamRange = ParamRange::new("temporal_threshold", 0.0, 1000.0);
    /// Valid motion steps, pixels.
    pub const EDGE_STEP: ParamRange = ParamRange::new("temporal_edge_step", 0.0, 1000.0);
    /// The defaults: on the moving synthetic scene, the variant that lowered the flicker most
    /// without lowering the PSNR (see the README).
    pub const DEFAULT: Self = Self { weight: 0.7, threshold: 0.2, edge_step: 0.5 };

    /// Checks the parameters against their ranges.
    pub fn validate(&self) -> Result<()> {
        Self::WEIGHT.check_f32(self.weight)?;
        Self::THRESHOLD.check_f32(self.threshold)?;
        Self::EDGE_STEP.check_f32(self.edge_step)
    }
}

impl Default for ViewFilterParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The previous output of the new view, and the parameters (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct ViewFilter {
    params: ViewFilterParams,
    previous: Option<Image>,
}

impl ViewFilter {
    /// A filter that has seen no frame; errors on parameters out of range.
    pub fn new(params: ViewFilterParams) -> Result<Self> {
        params.validate()?;
        Ok(Self { params, previous: None })
    }

    /// Filters the next frame of the new view given its backward motion (`None` at a cut:
    /// the frame starts afresh); the result becomes the past of the next frame. Errors on a
    /// shape that differs from the previous frame's or the motion's.
    pub fn filter(&mut self, view: &Image, motion: Option<&Motion>) -> Result<Image> {
        let filtered = match (&self.previous, motion) {
            (Some(previous), Some(motion)) => {
                previous.expect_same_shape("frame after it", view)?;
                let (width, height) = view.size();
                motion.x.expect_size("new view's motion", width, height)?;
                self.blend(view, previous, motion)?
            }
            _ => view.clone(),
        };
        self.previous = Some(filtered.clone());
        Ok(filtered)
    }

    /// The new frame blended with its past where it changed (see the [module docs](self)).
    fn blend(&self, view: &Image, previous: &Image, motion: &Motion) -> Result<Image> {
        let ViewFilterParams { weight, threshold, edge_step } = self.params;
        let past = warp_cubic(previous.planes(), motion)?;
        let (width, height) = view.size();
        let smooth = smooth_motion(motion, EDGE_RADIUS, edge_step);
        let changed = Plane::par_from_fn(width, height, |x, y| {
            if smooth.get(x, y) == 0.0 {
                return 0.0;
            }
            let mut largest = 0.0f32;
            for (now, then) in view.planes().iter().zip(&past) {
                let difference = (now.get(x, y) - then.get(x, y)).abs();
                if !difference.is_finite() {
                    return 0.0;
                }
                largest = largest.max(difference);
            }
            f32::from(u8::from(largest > threshold))
        });
        let planes = view
            .planes()
            .iter()
            .zip(&past)
            .map(|(now, then)| {
                Plane::par_from_fn(width, height, |x, y| {
                    let v = now.get(x, y);
                    if changed.get(x, y) != 0.0 { (1.0 - weight) * v + weight * then.get(x, y) } else { v }
                })
            })
            .collect();
        Image::from_planes(planes)
    }
}

/// Radius of the neighbourhood over which the motion must be smooth for a pixel to be blended.
const EDGE_RADIUS: usize = 1;

/// 1.0 where every pixel within `radius` is visible and moves within [`EDGE_STEP`] of the
/// pixel's own motion, 0.0 elsewhere: away from motion edges, where a bilinear sample of the
/// past would mix two surfaces.
fn smooth_motion(motion: &Motion, radius: usize, step: f32) -> Plane {
    let (width, height) = motion.size();
    Plane::par_from_fn(width, height, |x, y| {
        let (mx, my) = (motion.x.get(x, y), motion.y.get(x, y));
        for ny in y.saturating_sub(radius)..(y + radius + 1).min(height) {
            for nx in x.saturating_sub(radius)..(x + radius + 1).min(width) {
                let steady = motion.visible.get(nx, ny) != 0.0
                    && (motion.x.get(nx, ny) - mx).abs() <= step
                    && (motion.y.get(nx, ny) - my).abs() <= step;
                if !steady {
                    return 0.0;
                }
            }
        }
        1.0
    })
}

/// The planes of `previous` seen from the new frame along `motion`, sampled with Catmull-Rom cubic weights
/// (sharper than bilinear ones: a texture resampled frame after frame keeps its detail); NaN
/// where the point was not visible or falls outside the frame.
fn warp_cubic(previous: &[Plane], motion: &Motion) -> Result<Vec<Plane>> {
    let (width, height) = motion.size();
    let count = previous.len();
    let inside = |v: f32, n: usize| v >= -0.5 && v <= n as f32 - 0.5;
    let clamp = |v: f32, n: usize| v.clamp(0.0, (n - 1) as f32) as usize;
    // One pass for all planes, the taps and weights found once per pixel; samples interleaved.
    let mut samples = vec![0.0f32; width * height * count];
    if width > 0 && count > 0 {
        samples.par_chunks_mut(width * count).enumerate().for_each(|(y, row)| {
            for (x, out) in row.chunks_exact_mut(count).enumerate() {
                let (sx, sy) = (x as f32 - motion.x.get(x, y), y as f32 - motion.y.get(x, y));
                if motion.visible.get(x, y) == 0.0 || !(inside(sx, width) && inside(sy, height)) {
                    out.fill(f32::NAN);
                    continue;
                }
                let (x0, y0) = (sx.floor(), sy.floor());
                let (wx, wy) = (catmull_rom(sx - x0), catmull_rom(sy - y0));
                let rows = [0, 1, 2, 3].map(|j| clamp(y0 + j as f32 - 1.0, height));
                let columns = [0, 1, 2, 3].map(|i| clamp(x0 + i as f32 - 1.0, width));
                for (plane, out) in previous.iter().zip(out.iter_mut()) {
                    let mut sum = 0.0;
                    for (wy, &row) in wy.iter().zip(&rows) {
                        let row = plane.row(row);
                        for (wx, &column) in wx.iter().zip(&columns) {
                            sum += wy * wx * row[column];
                        }
                    }
                    *out = sum;
                }
            }
        });
    }
    (0..count)
        .map(|k| Plane::from_vec(width, height, samples.iter().skip(k).step_by(count).copied().collect()))
        .collect()
}

/// The four Catmull-Rom weights of the samples at −1, 0, 1, 2 for a position `t` in [0, 1).
fn catmull_rom(t: f32) -> [f32; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backward_map::{BackwardMapParams, backward_maps};

    /// A still, fully visible shot of `width × 1` pixels.
    fn still(width: usize) -> Motion {
        Motion::still(width, 1)
    }

    #[test]
    fn the_new_view_moves_with_its_source_and_grows_with_the_dolly() {
        let (width, height) = (40, 3);
        let d = Plane::filled(width, height, 4.0);
        let params = BackwardMapParams { alpha: 0.5, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps(&d, &d, &params).unwrap();
        let shift = Motion::new(
            Plane::filled(width, height, 1.5),
            Plane::filled(width, height, -0.5),
            Plane::filled(width, height, 1.0),
        )
        .unwrap();
        let input = InputMotion { left: &shift, right: &shift, disparity_left: &d, disparity_right: &d };
        let motion = view_motion(&maps, input).unwrap();
        assert_eq!((motion.x.get(20, 1), motion.y.get(20, 1), motion.visible.get(20, 1)), (1.5, -0.5, 1.0));
        // A zoom of 2% about row 0 scales d by 1.02: the new view (α = 0.5) moves by
        // −α·d·(1 − 1/1.02) more than the left view.
        let zoom = Motion::new(
            Plane::zeros(width, height),
            Plane::from_fn(width, height, |_, y| y as f32 * (1.0 - 1.0 / 1.02)),
            Plane::filled(width, height, 1.0),
        )
        .unwrap();
        let input = InputMotion { left: &zoom, right: &zoom, disparity_left: &d, disparity_right: &d };
        let grown = view_motion(&maps, input).unwrap();
        assert!((grown.x.get(20, 1) + 0.5 * 4.0 * (1.0 - 1.0 / 1.02)).abs() < 1e-5, "{}", grown.x.get(20, 1));
        let bad = InputMotion { left: &still(3), right: &shift, disparity_left: &d, disparity_right: &d };
        assert!(view_motion(&maps, bad).is_err());
    }

    #[test]
    fn an_artifact_that_comes_and_goes_is_damped_and_the_rest_untouched() {
        let params = ViewFilterParams { weight: 0.5, threshold: 0.2, edge_step: 0.5 };
        let mut filter = ViewFilter::new(params).unwrap();
        let motion = still(4);
        // Pixel 0 flips between 0 and 1 (an artifact); pixel 1 changes by 0.1 (under the
        // threshold); pixels 2 and 3 hold still.
        let frame = |t: usize| {
            let flip = if t.is_multiple_of(2) { 0.0 } else { 1.0 };
            Image::from_fn(4, 1, 1, move |_, x, _| [flip, 0.5 + 0.1 * (t % 2) as f32, 0.3, 0.3][x])
        };
        let mut outputs = Vec::new();
        for t in 0..20 {
            outputs.push(filter.filter(&frame(t), Some(&motion)).unwrap());
        }
        let (last, before) = (&outputs[19], &outputs[18]);
        let swing = (last.plane(0).get(0, 0) - before.plane(0).get(0, 0)).abs();
        assert!(swing < 0.6, "the artifact still swings by {swing}");
        assert_eq!(last.plane(0).get(1, 0), frame(19).plane(0).get(1, 0));
        assert_eq!(last.plane(0).get(2, 0), 0.3);
    }

    #[test]
    fn disocclusions_motion_edges_and_cuts_start_afresh() {
        let mut filter = ViewFilter::new(ViewFilterParams::DEFAULT).unwrap();
        let (dark, bright) = (Image::zeros(6, 1, 1), Image::from_fn(6, 1, 1, |_, _, _| 1.0));
        let mut visible = Plane::filled(6, 1, 1.0);
        visible.set(0, 0, 0.0);
        // Pixels 4 and 5 move by 2 px, the others stand: a motion edge between 3 and 4.
        let x = Plane::from_fn(6, 1, |x, _| if x >= 4 { 2.0 } else { 0.0 });
        let motion = Motion::new(x, Plane::zeros(6, 1), visible).unwrap();
        filter.filter(&dark, None).unwrap();
        let out = filter.filter(&bright, Some(&motion)).unwrap();
        // Not visible before, and both sides of the motion edge: the new frame.
        for x in [0, 1, 3, 4] {
            assert_eq!(out.plane(0).get(x, 0), 1.0, "pixel {x}");
        }
        // Inside the still part and the moving one, the change is damped.
        for x in [2, 5] {
            assert!((out.plane(0).get(x, 0) - 0.3).abs() < 1e-6, "pixel {x}: {}", out.plane(0).get(x, 0));
        }
        assert_eq!(filter.filter(&dark, None).unwrap(), dark);
    }

    #[test]
    fn bad_parameters_and_shapes_are_refused() {
        let err = ViewFilter::new(ViewFilterParams { weight: 1.0, ..ViewFilterParams::DEFAULT }).unwrap_err();
        assert!(err.to_string().contains("temporal_weight"), "{err}");
        let err = ViewFilter::new(ViewFilterParams { threshold: f32::NAN, ..ViewFilterParams::DEFAULT });
        assert!(err.unwrap_err().to_string().contains("temporal_threshold"));
        let mut filter = ViewFilter::new(ViewFilterParams::DEFAULT).unwrap();
        filter.filter(&Image::zeros(4, 1, 3), None).unwrap();
        assert!(filter.filter(&Image::zeros(4, 1, 1), Some(&still(4))).is_err());
        assert!(filter.filter(&Image::zeros(4, 1, 3), Some(&still(5))).is_err());
    }
}
