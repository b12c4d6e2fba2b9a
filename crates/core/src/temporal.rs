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
//! growth (`d_{t−1} = d_t / s`, `s` the motion's [local scale](Motion::scale_at)), so
//! `m_t(p) = m^l_t(q) − α·d_t(q)·(1 − 1/s)`, from this frame's disparities only. A pixel the
//! left view does not see takes the right view's point the same way (`+ (1 − α)·d_r`). It is
//! visible where the source pixel's motion is. No ground truth: a real plate's motion layers
//! give `m^l` and `m^r`.
//!
//! **The filter** ([`ViewFilter`]). The previous output is sampled along the new view's motion
//! with Catmull-Rom cubic weights (bilinear ones, frame after frame, blur a texture: −2 dB
//! with exact disparities). Where the new frame differs from that past by more than a
//! threshold in some channel — an artifact that came or went — the two are blended, a
//! recursive average along motion, `o_t = (1 − w)·v_t + w·o_{t−1}(p − m_t)`. The threshold
//! grows with the local texture (`threshold + texture · g`, `g` the new frame's local
//! gradient): on a texture a sample of the past differs more by resampling alone, on a flat
//! patch a small change is already an artifact. Elsewhere the new
//! frame stands untouched: where it agrees with its past (so exact disparities give the same
//! view), where the point was not visible in the previous frame (a disocclusion, the border),
//! and at motion edges (a neighbour within one pixel moving more than `edge_step` pixels
//! otherwise), where a sample of the past would mix two surfaces and a moving edge smear.
//!
//! **One pass.** The filter runs row-parallel over the frame and keeps no plane but its
//! output and its past (two buffers, swapped frame after frame). Per pixel it finds the
//! motion ([`ViewMotion::Derived`] computes it there from the maps, the input motion and its
//! [local scale](Motion::scale_at)), samples the past along it with bilinear weights, and only
//! where the new frame differs from that sample by more than half the threshold takes the
//! cubic sample; only where that one differs by more than the threshold, the texture, the
//! neighbours' motion (the edge check) and the blend. [`view_motion`] computes the same motion
//! whole, for a measure along it.
//!
//! The figures (moving synthetic scene, matched and exact disparities) and the variants tried
//! are in the README's section on flicker.

use rayon::prelude::*;

use crate::backward_map::BackwardMaps;
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::motion::{LinearTap, Motion};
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

/// The new view's backward motion as the [`ViewFilter`] takes it.
#[derive(Debug, Clone, Copy)]
pub enum ViewMotion<'a> {
    /// Given whole: the exact motion, or one [`view_motion`] computed for a measure.
    Given(&'a Motion),
    /// Derived from the backward maps and the input views' motion (see the [module
    /// docs](self)) in the filter's own pass, at the pixels where it is needed.
    Derived(&'a BackwardMaps, InputMotion<'a>),
}

impl<'a> ViewMotion<'a> {
    /// The per-pixel field, once its planes are checked against `width × height`.
    fn field(self, width: usize, height: usize) -> Result<Field<'a>> {
        match self {
            ViewMotion::Given(motion) => {
                motion.x.expect_size("new view's motion", width, height)?;
                Ok(Field::Given(motion))
            }
            ViewMotion::Derived(maps, input) => {
                let map = maps.left.as_ref().or(maps.right.as_ref());
                map.ok_or_else(no_maps)?.expect_size("backward maps", width, height)?;
                Field::derived(maps, input)
            }
        }
    }
}

/// The error of a motion derived from no backward maps.
fn no_maps() -> CoreError {
    CoreError::InvalidImage("no backward maps".into())
}

/// The new view's motion pixel by pixel: `Some` where the point was visible in the previous
/// frame.
enum Field<'a> {
    Given(&'a Motion),
    Derived([Source<'a>; 2]),
}

impl<'a> Field<'a> {
    /// The derived field of `maps` (their size); errors when the motions and disparities
    /// have another.
    fn derived(maps: &'a BackwardMaps, input: InputMotion<'a>) -> Result<Self> {
        let (width, height) = maps.size().ok_or_else(no_maps)?;
        for (what, plane) in [
            ("left motion", &input.left.x),
            ("right motion", &input.right.x),
            ("d_l", input.disparity_left),
            ("d_r", input.disparity_right),
        ] {
            plane.expect_size(what, width, height)?;
        }
        let source = |map: &'a Option<Plane>, motion, disparity, factor| Source {
            map: map.as_ref(),
            motion,
            disparity,
            factor,
        };
        Ok(Field::Derived([
            source(&maps.left, input.left, input.disparity_left, -maps.alpha),
            source(&maps.right, input.right, input.disparity_right, 1.0 - maps.alpha),
        ]))
    }

    /// The motion at `(x, y)`, if the point was visible in the previous frame.
    fn at(&self, x: usize, y: usize) -> Option<[f32; 2]> {
        match self {
            Field::Given(motion) => {
                (motion.visible.get(x, y) != 0.0).then(|| [motion.x.get(x, y), motion.y.get(x, y)])
            }
            Field::Derived(sources) => sources.iter().find_map(|source| source.motion_at(x, y)),
        }
    }

    /// Whether every pixel within [`EDGE_RADIUS`] of `(x, y)` (in the frame) is visible and
    /// moves within `step` of `motion` (the pixel's own): away from motion edges, where a
    /// sample of the past would mix two surfaces.
    fn smooth_at(
        &self,
        x: usize,
        y: usize,
        motion: [f32; 2],
        step: f32,
        (width, height): (usize, usize),
    ) -> bool {
        let rows = y.saturating_sub(EDGE_RADIUS)..(y + EDGE_RADIUS + 1).min(height);
        rows.into_iter().all(|ny| {
            (x.saturating_sub(EDGE_RADIUS)..(x + EDGE_RADIUS + 1).min(width)).all(|nx| {
                self.at(nx, ny)
                    .is_some_and(|[mx, my]| (mx - motion[0]).abs() <= step && (my - motion[1]).abs() <= step)
            })
        })
    }
}

/// One input view as the new view sees it: its backward map, motion, disparity and the
/// factor of its disparity in the new view's position (`−α` left, `1 − α` right).
struct Source<'a> {
    map: Option<&'a Plane>,
    motion: &'a Motion,
    disparity: &'a Plane,
    factor: f32,
}

impl Source<'_> {
    /// The new view's motion at row `y` through source column `q`, if the source sees it.
    /// The motion and disparity are interpolated along the row (`q` is fractional, `y` whole).
    fn motion_at(&self, x: usize, y: usize) -> Option<[f32; 2]> {
        let q = self.map?.get(x, y);
        let (width, _) = self.motion.size();
        let tap = LinearTap::new(q, width)?;
        if self.motion.visible.get(nearest(q, width), y) == 0.0 {
            return None;
        }
        let (mx, my) = (tap.sample(self.motion.x.row(y)), tap.sample(self.motion.y.row(y)));
        let d = tap.sample(self.disparity.row(y));
        let growth =
            if d.is_finite() { d * (1.0 - 1.0 / self.motion.scale_at(nearest(q, width), y)) } else { 0.0 };
        (mx.is_finite() && my.is_finite()).then_some([mx + self.factor * growth, my])
    }
}

/// The sample nearest to position `q` (rounded half up), clamped into `0..n`.
fn nearest(q: f32, n: usize) -> usize {
    let q = q.clamp(0.0, (n - 1) as f32);
    let below = q as usize;
    if q - below as f32 >= 0.5 { below + 1 } else { below }
}

/// The backward motion of the new view of `maps` (see the [module docs](self)), whole: for
/// a measure along it. The [`ViewFilter`] derives it itself ([`ViewMotion::Derived`]).
/// Errors when the sizes of the maps, motions and disparities differ.
pub fn view_motion(maps: &BackwardMaps, input: InputMotion<'_>) -> Result<Motion> {
    let field = Field::derived(maps, input)?;
    let (width, height) = maps.size().unwrap_or_default();
    let [mut x, mut y, mut visible] = [(); 3].map(|_| Plane::zeros(width, height));
    if width > 0 {
        let rows = x.data_mut().par_chunks_mut(width).zip(y.data_mut().par_chunks_mut(width));
        rows.zip(visible.data_mut().par_chunks_mut(width)).enumerate().for_each(
            |(row, ((x, y), visible))| {
                for column in 0..width {
                    if let Some([mx, my]) = field.at(column, row) {
                        (x[column], y[column], visible[column]) = (mx, my, 1.0);
                    }
                }
            },
        );
    }
    Motion::new(x, y, visible)
}

/// The parameters of [`ViewFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewFilterParams {
    /// Weight of the past, `w`, where the new frame changed.
    pub weight: f32,
    /// Smallest difference (image units, largest over channels) between the new frame and its
    /// past for the pixel to be blended: below it the new frame stands as it is.
    pub threshold: f32,
    /// How much the threshold grows with the new frame's local texture: it is `threshold +
    /// texture · g`, `g` the largest over channels of the mean of the horizontal and vertical
    /// central differences' sizes (0: an absolute threshold).
    pub texture: f32,
    /// Largest difference, pixels, between a pixel's motion and a neighbour's within a smooth
    /// motion (a larger one is a motion edge, where the past is not used).
    pub edge_step: f32,
}

impl ViewFilterParams {
    /// Valid weights of the past: below 1, so every frame counts.
    pub const WEIGHT: ParamRange = ParamRange::new("temporal_weight", 0.0, 0.95);
    /// Valid thresholds, image units.
    pub const THRESHOLD: ParamRange = ParamRange::new("temporal_threshold", 0.0, 1000.0);
    /// Valid texture factors.
    pub const TEXTURE: ParamRange = ParamRange::new("temporal_texture", 0.0, 1000.0);
    /// Valid motion steps, pixels.
    pub const EDGE_STEP: ParamRange = ParamRange::new("temporal_edge_step", 0.0, 1000.0);
    /// The defaults: on the moving synthetic scene, the variant that lowered the flicker most
    /// within 0.05 dB of the PSNR and without raising it with exact disparities (see the
    /// README).
    pub const DEFAULT: Self = Self { weight: 0.7, threshold: 0.05, texture: 1.5, edge_step: 0.5 };

    /// Checks the parameters against their ranges.
    pub fn validate(&self) -> Result<()> {
        Self::WEIGHT.check_f32(self.weight)?;
        Self::THRESHOLD.check_f32(self.threshold)?;
        Self::TEXTURE.check_f32(self.texture)?;
        Self::EDGE_STEP.check_f32(self.edge_step)
    }
}

impl Default for ViewFilterParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The previous output of the new view, and the parameters (see the [module docs](self)).
/// Two buffers, swapped frame after frame: the past read and the output written; from the
/// second frame of one shape on, filtering allocates nothing.
#[derive(Debug, Clone)]
pub struct ViewFilter {
    params: ViewFilterParams,
    /// The last output, `o_{t−1}` (meaningful once `has_past`).
    past: Image,
    /// The output before it, overwritten by the next frame's.
    spare: Image,
    has_past: bool,
}

impl ViewFilter {
    /// A filter that has seen no frame; errors on parameters out of range.
    pub fn new(params: ViewFilterParams) -> Result<Self> {
        params.validate()?;
        let empty = || Image::zeros(0, 0, 0);
        Ok(Self { params, past: empty(), spare: empty(), has_past: false })
    }

    /// Filters the next frame of the new view along its backward motion (`None` at a cut:
    /// the frame starts afresh); the result, returned, becomes the past of the next frame.
    /// Errors on a shape that differs from the previous frame's or the motion's (the past
    /// then stays as it was).
    pub fn filter(&mut self, view: &Image, motion: Option<ViewMotion<'_>>) -> Result<&Image> {
        let (width, height) = view.size();
        self.spare.reshape(width, height, view.channels());
        match (self.has_past, motion) {
            (true, Some(motion)) => {
                self.past.expect_same_shape("frame after it", view)?;
                let field = motion.field(width, height)?;
                blend_into(&mut self.spare, view, &self.past, &field, self.params);
            }
            _ => {
                for (out, now) in self.spare.planes_mut().iter_mut().zip(view.planes()) {
                    out.data_mut().copy_from_slice(now.data());
                }
            }
        }
        std::mem::swap(&mut self.past, &mut self.spare);
        self.has_past = true;
        Ok(&self.past)
    }
}

/// The fraction of the threshold a bilinear sample of the past must differ by for the cubic
/// one to be taken.
const SCREEN: f32 = 0.5;

/// Radius of the neighbourhood over which the motion must be smooth for a pixel to be blended.
const EDGE_RADIUS: usize = 1;

/// Writes into `out` (`view`'s shape) the new frame blended with its past where it changed,
/// row-parallel, in one pass (see the [module docs](self)): per pixel, its motion, then the
/// past sampled along it, then, only where the two differ by more than the threshold, the
/// motion of its neighbours (the edge check) and the blend.
fn blend_into(out: &mut Image, view: &Image, past: &Image, field: &Field<'_>, params: ViewFilterParams) {
    let (width, height) = view.size();
    if width == 0 {
        return;
    }
    let mut rows: Vec<Vec<&mut [f32]>> = (0..height).map(|_| Vec::with_capacity(view.channels())).collect();
    for plane in out.planes_mut() {
        for (row, samples) in rows.iter_mut().zip(plane.data_mut().chunks_mut(width)) {
            row.push(samples);
        }
    }
    rows.par_iter_mut().enumerate().for_each(|(y, row)| {
        let mut then = vec![0.0f32; view.channels()];
        for (out, now) in row.iter_mut().zip(view.planes()) {
            out.copy_from_slice(now.row(y));
        }
        for x in 0..width {
            // The bilinear sample screens, against a fraction of the threshold (the two
            // samples differ on sharp texture): the cubic one (blended) only where it passes.
            let changed = field.at(x, y).is_some_and(|motion| {
                let source = (x as f32 - motion[0], y as f32 - motion[1]);
                let largest = |then: &[f32]| largest_difference(view.planes(), x, y, then);
                let differs = |largest: f32| {
                    largest > params.threshold
                        && (params.texture == 0.0
                            || largest > params.threshold + params.texture * texture(view.planes(), x, y))
                };
                sample_bilinear(past.planes(), source, &mut then)
                    && largest(&then).is_some_and(|largest| largest > SCREEN * params.threshold)
                    && sample_cubic(past.planes(), source, &mut then)
                    && largest(&then).is_some_and(differs)
                    && field.smooth_at(x, y, motion, params.edge_step, (width, height))
            });
            if changed {
                for ((out, now), then) in row.iter_mut().zip(view.planes()).zip(&then) {
                    out[x] = (1.0 - params.weight) * now.get(x, y) + params.weight * then;
                }
            }
        }
    });
}

/// The largest difference over channels between the new frame at `(x, y)` and its past
/// `then`; `None` where a sample is not finite.
fn largest_difference(now: &[Plane], x: usize, y: usize, then: &[f32]) -> Option<f32> {
    let mut largest = 0.0f32;
    for (now, then) in now.iter().zip(then) {
        let difference = (now.get(x, y) - then).abs();
        if !difference.is_finite() {
            return None;
        }
        largest = largest.max(difference);
    }
    Some(largest)
}

/// The local texture of `planes` at `(x, y)`: the largest over channels of the mean size of
/// the horizontal and vertical central differences (one-sided at the border).
fn texture(planes: &[Plane], x: usize, y: usize) -> f32 {
    let (width, height) = planes.first().map_or((1, 1), Plane::size);
    let (left, right) = (x.saturating_sub(1), (x + 1).min(width - 1));
    let (up, down) = (y.saturating_sub(1), (y + 1).min(height - 1));
    let across = (right - left).max(1) as f32;
    let along = (down - up).max(1) as f32;
    planes.iter().fold(0.0f32, |largest, plane| {
        let dx = (plane.get(right, y) - plane.get(left, y)).abs() / across;
        let dy = (plane.get(x, down) - plane.get(x, up)).abs() / along;
        largest.max(0.5 * (dx + dy))
    })
}

/// The planes of `previous` at `(sx, sy)` into `out`, with bilinear weights (the taps found
/// once for all planes); false, `out` untouched, where the position falls outside the frame.
fn sample_bilinear(previous: &[Plane], (sx, sy): (f32, f32), out: &mut [f32]) -> bool {
    let Some((width, height)) = previous.first().map(Plane::size) else { return false };
    let (Some(across), Some(down)) = (LinearTap::new(sx, width), LinearTap::new(sy, height)) else {
        return false;
    };
    for (plane, out) in previous.iter().zip(out.iter_mut()) {
        *out = across.sample_down(&down, plane);
    }
    true
}

/// The planes of `previous` at `(sx, sy)` into `out`, with Catmull-Rom cubic weights (sharper
/// than bilinear ones: a texture resampled frame after frame keeps its detail), the taps and
/// weights found once for all planes, along the rows and then down; false, `out` untouched, where the position falls
/// outside the frame (beyond half a pixel).
fn sample_cubic(previous: &[Plane], (sx, sy): (f32, f32), out: &mut [f32]) -> bool {
    let Some((width, height)) = previous.first().map(Plane::size) else { return false };
    let inside = |v: f32, n: usize| v >= -0.5 && v <= n as f32 - 0.5;
    if !(inside(sx, width) && inside(sy, height)) {
        return false;
    }
    let clamp = |v: f32, n: usize| v.clamp(0.0, (n - 1) as f32) as usize;
    let (x0, y0) = (floor(sx), floor(sy));
    let (wx, wy) = (catmull_rom(sx - x0), catmull_rom(sy - y0));
    let taps = |v0: f32, n: usize| [clamp(v0 - 1.0, n), clamp(v0, n), clamp(v0 + 1.0, n), clamp(v0 + 2.0, n)];
    let (rows, columns) = (taps(y0, height), taps(x0, width));
    // Separably, each sum as a tree: short chains of additions, not one of sixteen.
    let dot = |w: &[f32; 4], v: [f32; 4]| (w[0] * v[0] + w[1] * v[1]) + (w[2] * v[2] + w[3] * v[3]);
    let [c0, c1, c2, c3] = columns;
    for (plane, out) in previous.iter().zip(out.iter_mut()) {
        let across = |row: usize| {
            let row = plane.row(row);
            dot(&wx, [row[c0], row[c1], row[c2], row[c3]])
        };
        *out = dot(&wy, [across(rows[0]), across(rows[1]), across(rows[2]), across(rows[3])]);
    }
    true
}

/// `v`'s floor, for `v` within the range of `i32` (no call to libm's floorf).
fn floor(v: f32) -> f32 {
    let truncated = v as i32 as f32;
    if truncated > v { truncated - 1.0 } else { truncated }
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
        let params = ViewFilterParams { weight: 0.5, threshold: 0.2, texture: 0.0, edge_step: 0.5 };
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
            outputs.push(filter.filter(&frame(t), Some(ViewMotion::Given(&motion))).unwrap().clone());
        }
        let (last, before) = (&outputs[19], &outputs[18]);
        let swing = (last.plane(0).get(0, 0) - before.plane(0).get(0, 0)).abs();
        assert!(swing < 0.6, "the artifact still swings by {swing}");
        assert_eq!(last.plane(0).get(1, 0), frame(19).plane(0).get(1, 0));
        assert_eq!(last.plane(0).get(2, 0), 0.3);
    }

    #[test]
    fn the_threshold_grows_with_the_texture() {
        // The same change, 0.25, at pixel 3 of a flat row and of a ramp (0.4 a pixel: the
        // threshold there is 0.1 + 1.0 · 0.2 = 0.3).
        for (slope, blended) in [(0.0, true), (0.4, false)] {
            let mut filter = ViewFilter::new(ViewFilterParams::DEFAULT).unwrap();
            let frame = |change: f32| {
                Image::from_fn(8, 1, 1, move |_, x, _| {
                    0.5 + slope * x as f32 + if x == 3 { change } else { 0.0 }
                })
            };
            filter.filter(&frame(0.0), None).unwrap();
            let out = filter.filter(&frame(0.25), Some(ViewMotion::Given(&still(8)))).unwrap();
            let expected =
                if blended { 0.5 + slope * 3.0 + 0.3 * 0.25 } else { frame(0.25).plane(0).get(3, 0) };
            assert!(
                (out.plane(0).get(3, 0) - expected).abs() < 1e-6,
                "slope {slope}: {}",
                out.plane(0).get(3, 0)
            );
        }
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
        let out = filter.filter(&bright, Some(ViewMotion::Given(&motion))).unwrap();
        // Not visible before, and both sides of the motion edge: the new frame.
        for x in [0, 1, 3, 4] {
            assert_eq!(out.plane(0).get(x, 0), 1.0, "pixel {x}");
        }
        // Inside the still part and the moving one, the change is damped.
        for x in [2, 5] {
            assert!((out.plane(0).get(x, 0) - 0.3).abs() < 1e-6, "pixel {x}: {}", out.plane(0).get(x, 0));
        }
        assert_eq!(*filter.filter(&dark, None).unwrap(), dark);
    }

    #[test]
    fn the_motion_derived_in_the_pass_is_the_motion_given_whole_and_the_buffers_are_reused() {
        let (width, height) = (48, 20);
        let d = Plane::from_fn(width, height, |x, y| if (10..20).contains(&x) && y > 5 { 6.0 } else { 2.0 });
        let params = BackwardMapParams { alpha: 0.5, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps(&d, &d, &params).unwrap();
        let pan = Motion::new(
            Plane::from_fn(width, height, |x, _| if (10..20).contains(&x) { 2.5 } else { 0.75 }),
            Plane::from_fn(width, height, |_, y| 0.02 * y as f32),
            Plane::from_fn(width, height, |x, _| f32::from(u8::from(x != 30))),
        )
        .unwrap();
        let input = InputMotion { left: &pan, right: &pan, disparity_left: &d, disparity_right: &d };
        let whole = view_motion(&maps, input).unwrap();
        let frame = |t: usize| {
            Image::from_fn(width, height, 3, move |c, x, y| ((x * 7 + y * 3 + c + t * 5) % 11) as f32 * 0.1)
        };
        let [mut given, mut derived] = [(); 2].map(|_| ViewFilter::new(ViewFilterParams::DEFAULT).unwrap());
        let mut addresses = Vec::new();
        let mut blended = 0;
        for t in 0..4 {
            let motion = (t > 0).then_some(());
            let a = given.filter(&frame(t), motion.map(|_| ViewMotion::Given(&whole))).unwrap().clone();
            let b = derived.filter(&frame(t), motion.map(|_| ViewMotion::Derived(&maps, input))).unwrap();
            assert_eq!(&a, b, "frame {t}");
            blended += a.plane(0).data().iter().zip(frame(t).plane(0).data()).filter(|(a, b)| a != b).count();
            addresses.push(b.plane(0).data().as_ptr());
        }
        assert!(blended > 100, "{blended} samples blended");
        // Two buffers, swapped: frame t writes where frame t − 2 was.
        assert_eq!((addresses[0], addresses[1]), (addresses[2], addresses[3]));
        assert_ne!(addresses[0], addresses[1]);
    }

    #[test]
    fn bad_parameters_and_shapes_are_refused() {
        let err = ViewFilter::new(ViewFilterParams { weight: 1.0, ..ViewFilterParams::DEFAULT }).unwrap_err();
        assert!(err.to_string().contains("temporal_weight"), "{err}");
        let err = ViewFilter::new(ViewFilterParams { threshold: f32::NAN, ..ViewFilterParams::DEFAULT });
        assert!(err.unwrap_err().to_string().contains("temporal_threshold"));
        let err = ViewFilter::new(ViewFilterParams { texture: -1.0, ..ViewFilterParams::DEFAULT });
        assert!(err.unwrap_err().to_string().contains("temporal_texture"));
        let mut filter = ViewFilter::new(ViewFilterParams::DEFAULT).unwrap();
        filter.filter(&Image::zeros(4, 1, 3), None).unwrap();
        assert!(filter.filter(&Image::zeros(4, 1, 1), Some(ViewMotion::Given(&still(4)))).is_err());
        assert!(filter.filter(&Image::zeros(4, 1, 3), Some(ViewMotion::Given(&still(5)))).is_err());
        let (d, motion) = (Plane::zeros(5, 1), still(5));
        let maps = backward_maps(&d, &d, &BackwardMapParams::DEFAULT).unwrap();
        let input = InputMotion { left: &motion, right: &motion, disparity_left: &d, disparity_right: &d };
        let err = filter.filter(&Image::zeros(4, 1, 3), Some(ViewMotion::Derived(&maps, input))).unwrap_err();
        assert!(err.to_string().contains("backward maps"), "{err}");
    }
}
