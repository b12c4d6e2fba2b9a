//! The auxiliary channels of the new view (alpha, depth, masks, motion vectors) and the
//! disparity of the new pair, resampled through the same backward maps as colour.
//!
//! Each channel of the right view is re-synthesized from the matching channel of both views,
//! in one of three ways ([`ChannelKind`]):
//!
//! - **Colour** (alpha, colour layers): exactly as [`synthesize`] samples colour, so alpha and
//!   premultiplied colour stay consistent.
//! - **Surface** (depth, masks, object ids): one sample, never a blend. A pixel seen from one
//!   view takes that view's nearest pixel; a pixel seen from both takes the nearer surface's
//!   (the larger disparity); a hole takes the pixel of the farther of its two row neighbours
//!   that are not holes (holes are disoccluded background).
//! - **Vector** (motion vectors): like a surface, except that a pixel seen from both views
//!   blends the two nearest samples by alpha (the same surface, seen twice).
//!
//! The disparity of a new-view pixel comes from the maps themselves: seen from the left at
//! `x_l = map_l(x)`, it is `(x_l − x)/α`; from the right at `x_r = map_r(x)`, `(x − x_r)/(1−α)`.
//! The new pair (left, new right) has `α` times the old disparities: [`Sources::new_right_disparity`].

use crate::backward_map::{BackwardMaps, blend_weights};
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::synthesis::{Visibility, synthesize};

/// How a channel of the right view is re-synthesized; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind {
    /// Sampled and blended like colour: alpha and colour layers.
    Colour,
    /// One sample of the nearest surface: depth, masks, ids.
    Surface,
    /// One surface's samples, blended by alpha where both views see it: motion vectors.
    Vector,
}

/// Where one pixel of the new view takes its samples from (column indices in the original
/// views' rows).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pick {
    Left(usize),
    Right(usize),
    /// Seen from both views; `bool`: the left sample is the nearer surface.
    Both(usize, usize, bool),
    /// A row with no pixel seen from either view: the same column of both views.
    Unwarped(usize),
}

/// The source pixels of every pixel of the new view, and the disparity of the surface each
/// one shows, from the backward maps and the synthesized view's visibility mask.
#[derive(Debug, Clone, PartialEq)]
pub struct Sources {
    alpha: f32,
    width: usize,
    height: usize,
    picks: Vec<Pick>,
    disparity: Plane,
}

/// The column `source` rounds to in a row of `width`.
fn nearest_column(source: f32, width: usize) -> usize {
    source.round().clamp(0.0, (width - 1) as f32) as usize
}

impl Sources {
    /// The sources of the view synthesized with `maps`, whose visibility codes are `mask`.
    /// Errors when the mask's size is not the maps'.
    pub fn new(maps: &BackwardMaps, mask: &Plane) -> Result<Self> {
        let (width, height) =
            maps.size().ok_or_else(|| CoreError::InvalidImage("no backward maps".to_owned()))?;
        mask.expect_size("visibility mask", width, height)?;
        let alpha = maps.alpha;
        let mut picks = Vec::with_capacity(width * height);
        let mut disparity = Plane::filled(width, height, f32::NAN);
        for y in 0..height {
            let row: Vec<Option<(Pick, f32)>> =
                (0..width).map(|x| seen_pick(maps, Visibility::from_code(mask.get(x, y)), x, y)).collect();
            for (x, (pick, d)) in fill_row_holes(&row).into_iter().enumerate() {
                picks.push(pick);
                disparity.set(x, y, d);
            }
        }
        Ok(Self { alpha, width, height, picks, disparity })
    }

    /// `channel` of the new view from the same channel of the left and the right view
    /// (`Colour` channels go through [`resynthesize`], which needs the maps).
    pub fn resample(&self, kind: ChannelKind, left: &Plane, right: &Plane) -> Result<Plane> {
        left.expect_size("left channel", self.width, self.height)?;
        right.expect_size("right channel", self.width, self.height)?;
        let (weight_left, weight_right) = blend_weights(self.alpha);
        let values = self.picks.iter().enumerate().map(|(index, pick)| {
            let y = index / self.width;
            match *pick {
                Pick::Left(x) => left.get(x, y),
                Pick::Right(x) => right.get(x, y),
                Pick::Both(xl, xr, left_nearer) if kind == ChannelKind::Surface => {
                    if left_nearer {
                        left.get(xl, y)
                    } else {
                        right.get(xr, y)
                    }
                }
                Pick::Both(xl, xr, _) => weight_left * left.get(xl, y) + weight_right * right.get(xr, y),
                Pick::Unwarped(x) if kind == ChannelKind::Surface => {
                    if self.alpha <= 0.5 {
                        left.get(x, y)
                    } else {
                        right.get(x, y)
                    }
                }
                Pick::Unwarped(x) => weight_left * left.get(x, y) + weight_right * right.get(x, y),
            }
        });
        Plane::from_vec(self.width, self.height, values.collect())
    }

    /// The disparity `d_r` of the new right view in the new pair (left, new right), on the
    /// new view's pixels: `x_left = x + d_r`. NaN on rows with no pixel seen from a view.
    pub fn new_right_disparity(&self) -> Plane {
        let mut plane = self.disparity.clone();
        plane.data_mut().iter_mut().for_each(|d| *d *= self.alpha);
        plane
    }

    /// The vertical disparity of the new right view in the new pair (`row_left = row + dy`),
    /// from the old pair's `dy_l` (left pixels, `row_right = row_left + dy_l`) and `dy_r`
    /// (right pixels, `row_left = row_right + dy_r`).
    pub fn new_right_vertical(&self, dy_l: &Plane, dy_r: &Plane) -> Result<Plane> {
        let towards_left = scaled(dy_l, -1.0);
        Ok(scaled(&self.resample(ChannelKind::Vector, &towards_left, dy_r)?, self.alpha))
    }
}

/// `plane` times `factor`.
pub fn scaled(plane: &Plane, factor: f32) -> Plane {
    let mut plane = plane.clone();
    plane.data_mut().iter_mut().for_each(|v| *v *= factor);
    plane
}

/// The pick of pixel `(x, y)` seen as `visibility`, with the disparity it shows; `None` for
/// a hole (or a view whose map is unknown there).
fn seen_pick(maps: &BackwardMaps, visibility: Visibility, x: usize, y: usize) -> Option<(Pick, f32)> {
    let alpha = maps.alpha;
    let source = |map: &Option<Plane>| map.as_ref().map(|m| m.get(x, y)).filter(|s| s.is_finite());
    let width = maps.size().map_or(1, |(w, _)| w);
    let left = source(&maps.left).filter(|_| matches!(visibility, Visibility::LeftOnly | Visibility::Both));
    let right =
        source(&maps.right).filter(|_| matches!(visibility, Visibility::RightOnly | Visibility::Both));
    let column = x as f32;
    match (left, right) {
        (Some(l), Some(r)) => {
            let (from_left, from_right) = ((l - column) / alpha, (column - r) / (1.0 - alpha));
            let left_nearer = from_left >= from_right;
            let pick = Pick::Both(nearest_column(l, width), nearest_column(r, width), left_nearer);
            Some((pick, from_left.max(from_right)))
        }
        (Some(l), None) => Some((Pick::Left(nearest_column(l, width)), (l - column) / alpha)),
        (None, Some(r)) => Some((Pick::Right(nearest_column(r, width)), (column - r) / (1.0 - alpha))),
        (None, None) => None,
    }
}

/// A row's picks with each hole given the pick of the farther (smaller-disparity) of its
/// nearest non-hole neighbours; a row without any becomes unwarped.
fn fill_row_holes(row: &[Option<(Pick, f32)>]) -> Vec<(Pick, f32)> {
    let mut previous: Vec<Option<(Pick, f32)>> = Vec::with_capacity(row.len());
    let mut last = None;
    for seen in row {
        last = seen.or(last);
        previous.push(last);
    }
    let mut next = None;
    let mut filled = vec![(Pick::Unwarped(0), f32::NAN); row.len()];
    for x in (0..row.len()).rev() {
        next = row[x].or(next);
        filled[x] = match (row[x], previous[x], next) {
            (Some(seen), _, _) => seen,
            (None, Some(before), Some(after)) => {
                if after.1 < before.1 {
                    after
                } else {
                    before
                }
            }
            (None, Some(one), None) | (None, None, Some(one)) => one,
            (None, None, None) => (Pick::Unwarped(x), f32::NAN),
        };
    }
    filled
}

/// A `Colour` channel of the new view: `left` and `right` synthesized with `maps` exactly as
/// colour is (what [`synthesize`] would give if the channel were part of the colour image).
pub fn resynthesize_colour(left: &Plane, right: &Plane, maps: &BackwardMaps) -> Result<Plane> {
    let single = |plane: &Plane| Image::from_planes(vec![plane.clone()]);
    let synthesis = synthesize(&single(left)?, &single(right)?, maps)?;
    Ok(synthesis.image.into_planes().remove(0))
}

/// A channel of the new view of `kind` from the same channel of both views.
pub fn resynthesize(
    kind: ChannelKind,
    left: &Plane,
    right: &Plane,
    maps: &BackwardMaps,
    sources: &Sources,
) -> Result<Plane> {
    match kind {
        ChannelKind::Colour => resynthesize_colour(left, right, maps),
        ChannelKind::Surface | ChannelKind::Vector => sources.resample(kind, left, right),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backward_map::{BackwardMapParams, backward_maps};

    /// A row: background (disparity 2) with a foreground block (disparity 8) at columns
    /// 20..30 of the left view.
    fn scene() -> (Plane, Plane, Plane, Plane) {
        let (width, height) = (64, 3);
        let d_l = Plane::from_fn(width, height, |x, _| if (20..30).contains(&x) { 8.0 } else { 2.0 });
        // The block is at 12..22 in the right view.
        let d_r = Plane::from_fn(width, height, |x, _| if (12..22).contains(&x) { 8.0 } else { 2.0 });
        let z_l = Plane::from_fn(width, height, |x, _| if (20..30).contains(&x) { 1.0 } else { 10.0 });
        let z_r = Plane::from_fn(width, height, |x, _| if (12..22).contains(&x) { 1.0 } else { 10.0 });
        (d_l, d_r, z_l, z_r)
    }

    fn sources_at(alpha: f32) -> (BackwardMaps, Sources) {
        let (d_l, d_r, z_l, _) = scene();
        let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps(&d_l, &d_r, &params).unwrap();
        let image = Image::from_planes(vec![z_l]).unwrap();
        let mask = synthesize(&image, &image, &maps).unwrap().mask;
        let sources = Sources::new(&maps, &mask).unwrap();
        (maps, sources)
    }

    #[test]
    fn depth_is_one_surface_never_a_blend() {
        let (_, _, z_l, z_r) = scene();
        let (_, sources) = sources_at(0.5);
        let z = sources.resample(ChannelKind::Surface, &z_l, &z_r).unwrap();
        assert!(z.data().iter().all(|&v| v == 1.0 || v == 10.0), "{:?}", z.row(1));
        // The block moved by half its disparity: 16..26 in the new view.
        assert_eq!(z.get(20, 1), 1.0);
        assert_eq!(z.get(5, 1), 10.0);
        assert_eq!(z.get(40, 1), 10.0);
    }

    #[test]
    fn the_new_pair_has_alpha_times_the_disparity() {
        let (_, sources) = sources_at(0.5);
        let d = sources.new_right_disparity();
        assert_eq!(d.get(20, 1), 4.0, "foreground: 0.5 × 8");
        assert_eq!(d.get(45, 1), 1.0, "background: 0.5 × 2");
        assert!(d.data().iter().all(|&v| v == 4.0 || v == 1.0), "{:?}", d.row(1));
    }

    #[test]
    fn vectors_blend_only_samples_of_one_surface() {
        let (_, _, z_l, z_r) = scene();
        let (_, sources) = sources_at(0.25);
        let u_l = scaled(&z_l, 1.0);
        let u_r = scaled(&z_r, 3.0);
        let u = sources.resample(ChannelKind::Vector, &u_l, &u_r).unwrap();
        // Seen from both: 0.75·1 + 0.25·3 on the block, 0.75·10 + 0.25·30 on the background.
        assert_eq!(u.get(45, 1), 15.0);
        assert!(u.data().iter().all(|&v| [1.5, 15.0, 1.0, 3.0, 10.0, 30.0].contains(&v)), "{:?}", u.row(1));
    }

    #[test]
    fn colour_channels_are_sampled_like_colour() {
        let (_, _, z_l, z_r) = scene();
        let (maps, _) = sources_at(0.5);
        let both = synthesize(
            &Image::from_planes(vec![z_l.clone(), z_r.clone()]).unwrap(),
            &Image::from_planes(vec![z_r.clone(), z_l.clone()]).unwrap(),
            &maps,
        )
        .unwrap();
        assert_eq!(&resynthesize_colour(&z_l, &z_r, &maps).unwrap(), both.image.plane(0));
        assert_eq!(&resynthesize_colour(&z_r, &z_l, &maps).unwrap(), both.image.plane(1));
    }
}
