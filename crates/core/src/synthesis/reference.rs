//! Synthesis as first written: one rayon task per row, taps clamped per sample, the whole
//! image scanned for depth edges. Kept as the slow, obviously correct reference the fast
//! implementation is tested against.

use rayon::prelude::*;

use super::{EDGE_CENTRE_WEIGHT, EDGE_JUMP_PX, HoleFill, Synthesis, Visibility, fill_holes};
use crate::backward_map::{BackwardMaps, Enhancements, blend_weights};
use crate::error::Result;
use crate::image::{Image, Plane};
use crate::sampling::{Taps, Views};

/// [`synthesize`] with an explicit choice of improvements (to measure each one).
pub fn synthesize_with(
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    enhancements: Enhancements,
) -> Result<Synthesis> {
    let views = Views::new(left, right, maps)?;
    let (width, height) = left.size();
    let mut image = Image::zeros(width, height, left.channels());
    let mut mask = Plane::zeros(width, height);
    let mut disparity = Plane::zeros(width, height);
    let rows = split_rows(&mut image, &mut mask, &mut disparity);
    if enhancements.cubic_sampling {
        synthesize_rows::<4>(&views, rows, enhancements);
    } else {
        synthesize_rows::<2>(&views, rows, enhancements);
    }
    if enhancements.edge_smoothing {
        smooth_depth_edges(&mut image, &disparity);
    }
    if enhancements.hole_mean_beyond && crate::backward_map::is_beyond(maps.alpha) {
        super::hole_mean::average_hole_columns(&mut image, &mask);
    }
    Ok(Synthesis { image, mask })
}

/// The disparity of new-view pixel `x` implied by its backward-map sources: from the left
/// view `x = s − α·d`, from the right one `x = s + (1−α)·d`. The nearer of the two when
/// both see it; NaN when neither does (or at a camera, where it is not defined).
#[inline]
fn implied_disparity(x: usize, alpha: f32, left: Option<f32>, right: Option<f32>) -> f32 {
    let x = x as f32;
    let from_left = left.filter(|_| alpha != 0.0).map(|s| (s - x) / alpha);
    let from_right = right.filter(|_| alpha != 1.0).map(|s| (x - s) / (1.0 - alpha));
    match (from_left, from_right) {
        (Some(a), Some(b)) => a.max(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => f32::NAN,
    }
}

/// One output row: its index, its mask row, its disparity row and one row per channel.
type OutputRow<'a> = (usize, &'a mut [f32], &'a mut [f32], Vec<&'a mut [f32]>);

/// Splits an image, its mask and its disparity into rows that can be written in parallel.
fn split_rows<'a>(image: &'a mut Image, mask: &'a mut Plane, disparity: &'a mut Plane) -> Vec<OutputRow<'a>> {
    let width = image.width();
    let channels = image.channels();
    let mut rows: Vec<OutputRow<'a>> = mask
        .data_mut()
        .chunks_mut(width)
        .zip(disparity.data_mut().chunks_mut(width))
        .enumerate()
        .map(|(y, (mask_row, disparity_row))| (y, mask_row, disparity_row, Vec::with_capacity(channels)))
        .collect();
    for plane in image.planes_mut() {
        for (row, chunk) in rows.iter_mut().zip(plane.data_mut().chunks_mut(width)) {
            row.3.push(chunk);
        }
    }
    rows
}

/// Scratch buffers of one row, reused across rows by a worker.
struct RowPlan<const N: usize> {
    left: Vec<Taps<N>>,
    right: Vec<Taps<N>>,
    visibility: Vec<Visibility>,
}

impl<const N: usize> RowPlan<N> {
    fn new(width: usize) -> Self {
        Self {
            left: vec![Taps::default(); width],
            right: vec![Taps::default(); width],
            visibility: vec![Visibility::Hole; width],
        }
    }

    /// Fills the plan of row `y` (and its implied disparity into `disparity`); returns
    /// whether any pixel is visible.
    fn plan(&mut self, views: &Views, y: usize, disparity: &mut [f32]) -> bool {
        let width = self.left.len();
        let left_map = views.left_map.map(|map| map.row(y));
        let right_map = views.right_map.map(|map| map.row(y));
        let mut any = false;
        for x in 0..width {
            let from_left = left_map.map(|row| row[x]).filter(|s| s.is_finite());
            let from_right = right_map.map(|row| row[x]).filter(|s| s.is_finite());
            if let Some(s) = from_left {
                self.left[x] = Taps::at(s, width);
            }
            if let Some(s) = from_right {
                self.right[x] = Taps::at(s, width);
            }
            let visibility = Visibility::from_flags(from_left.is_some(), from_right.is_some());
            disparity[x] = implied_disparity(x, views.alpha, from_left, from_right);
            any |= visibility != Visibility::Hole;
            self.visibility[x] = visibility;
        }
        any
    }
}

/// Samples, blends and fills every row.
fn synthesize_rows<const N: usize>(views: &Views, rows: Vec<OutputRow>, enhancements: Enhancements) {
    let width = views.left.width();
    let (weight_left, weight_right) = blend_weights(views.alpha);
    let fill = HoleFill::of(enhancements, views.alpha);
    rows.into_par_iter().for_each_init(
        || RowPlan::<N>::new(width),
        |plan, (y, mask_row, disparity_row, mut channel_rows)| {
            let any_visible = plan.plan(views, y, disparity_row);
            for (code, visibility) in mask_row.iter_mut().zip(&plan.visibility) {
                *code = visibility.code();
            }
            for (c, out) in channel_rows.iter_mut().enumerate() {
                let (left_row, right_row) = (views.left.plane(c).row(y), views.right.plane(c).row(y));
                if !any_visible {
                    for (x, value) in out.iter_mut().enumerate() {
                        *value = weight_left * left_row[x] + weight_right * right_row[x];
                    }
                    continue;
                }
                for (x, value) in out.iter_mut().enumerate() {
                    *value = match plan.visibility[x] {
                        Visibility::Both => {
                            weight_left * plan.left[x].apply(left_row)
                                + weight_right * plan.right[x].apply(right_row)
                        }
                        Visibility::LeftOnly => plan.left[x].apply(left_row),
                        Visibility::RightOnly => plan.right[x].apply(right_row),
                        Visibility::Hole => 0.0,
                    };
                }
                let mut holes = Vec::new();
                for_each_hole(&plan.visibility, |start, end| holes.push((start, end)));
                fill_holes(fill, out, &holes, disparity_row);
            }
            if fill != HoleFill::Interpolate || enhancements.edge_smoothing {
                fill_disparity_holes(disparity_row, &plan.visibility);
            }
        },
    );
}

/// The new view's disparity in holes: the farther of the two sides (the surface a
/// disocclusion uncovers), the nearest side at the row ends.
fn fill_disparity_holes(disparity: &mut [f32], visibility: &[Visibility]) {
    for_each_hole(visibility, |start, end| super::fill_disparity_hole(disparity, start, end));
}

/// Calls `f(start, end)` for every maximal run of holes `start..end`.
fn for_each_hole(visibility: &[Visibility], mut f: impl FnMut(usize, usize)) {
    let width = visibility.len();
    let mut x = 0;
    while x < width {
        if visibility[x] != Visibility::Hole {
            x += 1;
            continue;
        }
        let end = (x..width).find(|&i| visibility[i] != Visibility::Hole).unwrap_or(width);
        f(x, end);
        x = end;
    }
}

/// Replaces each pixel on either side of a depth edge (a 4-neighbour whose disparity differs
/// by more than [`EDGE_JUMP_PX`]) by the 3×3 weighted mean ([`EDGE_CENTRE_WEIGHT`]) of the
/// unsmoothed image (borders replicated).
fn smooth_depth_edges(image: &mut Image, disparity: &Plane) {
    let (width, height) = disparity.size();
    let is_edge = |x: usize, y: usize| {
        let d = disparity.get(x, y);
        let neighbours = [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)];
        neighbours
            .iter()
            .any(|&(nx, ny)| nx < width && ny < height && (d - disparity.get(nx, ny)).abs() > EDGE_JUMP_PX)
    };
    for plane in image.planes_mut() {
        let source = plane.clone();
        plane.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, value) in row.iter_mut().enumerate() {
                if !is_edge(x, y) {
                    continue;
                }
                let mut sum = 0.0;
                for dy in [-1isize, 0, 1] {
                    let yy = (y as isize + dy).clamp(0, height as isize - 1) as usize;
                    let source_row = source.row(yy);
                    for dx in [-1isize, 0, 1] {
                        let weight = if dx == 0 && dy == 0 { EDGE_CENTRE_WEIGHT } else { 1.0 };
                        sum += weight * source_row[(x as isize + dx).clamp(0, width as isize - 1) as usize];
                    }
                }
                *value = sum / (EDGE_CENTRE_WEIGHT + 8.0);
            }
        });
    }
}

/// The fast implementation against this reference.
#[cfg(test)]
mod tests {
    use super::super::{self as fast, EDGE_JUMP_PX, Synthesis};
    use crate::backward_map::reference::tests::{assert_identical, enhancement_sets, scene_disparities};
    use crate::backward_map::{BackwardMapParams, BackwardMaps, Enhancements, backward_maps_with};
    use crate::image::Image;
    use crate::scene::SyntheticScene;

    fn assert_syntheses_identical(what: &str, fast: &Synthesis, reference: &Synthesis) {
        assert_identical(&format!("{what}: mask"), &fast.mask, &reference.mask);
        assert_eq!(fast.image.channels(), reference.image.channels(), "{what}");
        for (c, (a, b)) in fast.image.planes().iter().zip(reference.image.planes()).enumerate() {
            assert_identical(&format!("{what}: channel {c}"), a, b);
        }
    }

    fn assert_same_synthesis(left: &Image, right: &Image, maps: &BackwardMaps, enhancements: Enhancements) {
        let what = format!("alpha {} {enhancements:?}", maps.alpha);
        let fast = fast::synthesize_with(left, right, maps, enhancements).unwrap();
        let reference = super::synthesize_with(left, right, maps, enhancements).unwrap();
        assert_syntheses_identical(&what, &fast, &reference);
    }

    #[test]
    fn fast_synthesis_equals_the_reference_on_the_scene() {
        let (width, height) = (131, 47);
        let scene = SyntheticScene::new(width, height).unwrap();
        let (mut left, right) = (scene.left(), scene.right());
        // A non-finite input sample spreads the same way through both.
        left.plane_mut(1).set(60, 20, f32::NAN);
        let (disparity_left, disparity_right) = scene_disparities(width, height);
        for alpha in [-1.0, -0.4, 0.0, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0] {
            for map_enhancements in [Enhancements::NONE, Enhancements::ENHANCED] {
                let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
                let maps =
                    backward_maps_with(&disparity_left, &disparity_right, &params, map_enhancements).unwrap();
                for enhancements in enhancement_sets() {
                    assert_same_synthesis(&left, &right, &maps, enhancements);
                }
            }
        }
    }

    /// Depth jumps of exactly, just under and just over the edge threshold, horizontal and
    /// vertical: the edge tests' strict comparison must match.
    #[test]
    fn fast_synthesis_equals_the_reference_at_the_edge_threshold() {
        let (width, height) = (48, 24);
        let scene = SyntheticScene::new(width, height).unwrap();
        let disparity = crate::Plane::from_fn(width, height, |x, y| {
            let step = ((x / 8 + y / 6) % 3) as f32 * EDGE_JUMP_PX;
            step + if y >= 12 && (x / 8) % 2 == 1 { 0.25 } else { 0.0 }
        });
        let params = BackwardMapParams { alpha: 0.5, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps_with(&disparity, &disparity, &params, Enhancements::NONE).unwrap();
        for enhancements in enhancement_sets() {
            assert_same_synthesis(&scene.left(), &scene.right(), &maps, enhancements);
        }
    }

    #[test]
    fn fast_synthesis_equals_the_reference_on_unseen_rows_and_tiny_images() {
        for (width, height) in [(1, 1), (2, 3), (3, 1), (5, 4)] {
            let scene = SyntheticScene::new(width.max(8), height.max(8)).unwrap();
            let crop = |image: Image| {
                Image::from_fn(width, height, image.channels(), |c, x, y| image.plane(c).get(x, y))
            };
            let (left, right) = (crop(scene.left()), crop(scene.right()));
            let (disparity_left, disparity_right) = scene_disparities(width.max(8), height.max(8));
            let cut = |plane: &crate::Plane| crate::Plane::from_fn(width, height, |x, y| plane.get(x, y));
            for alpha in [0.0, 0.5, 1.0] {
                let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
                let maps = backward_maps_with(
                    &cut(&disparity_left),
                    &cut(&disparity_right),
                    &params,
                    Enhancements::NONE,
                )
                .unwrap();
                for enhancements in enhancement_sets() {
                    assert_same_synthesis(&left, &right, &maps, enhancements);
                }
            }
        }
        // A row nobody sees falls back to the unwarped blend in both.
        let scene = SyntheticScene::new(40, 12).unwrap();
        let params = BackwardMapParams { alpha: 0.4, ..BackwardMapParams::DEFAULT };
        let (dl, dr) = (scene.disparity_left(), scene.disparity_right());
        let mut maps = backward_maps_with(&dl, &dr, &params, Enhancements::ENHANCED).unwrap();
        for map in [maps.left.as_mut().unwrap(), maps.right.as_mut().unwrap()] {
            map.row_mut(5).fill(f32::NAN);
            map.row_mut(0).fill(f32::NAN);
        }
        for enhancements in enhancement_sets() {
            assert_same_synthesis(&scene.left(), &scene.right(), &maps, enhancements);
        }
    }
}
