//! The frame-border strips of a new view: its pixels whose ground-truth correspondence in
//! either view of the pair falls outside the image, so that only one camera sees them. Their
//! PSNR is reported apart from the interior's ([`psnr_where`]).

use interaxial_core::backward_map::{BackwardMapParams, SynthesisMode, backward_maps};
use interaxial_core::{Image, Plane};

use crate::error::Result;

/// The border pixels (row by row) of the view at position `target` synthesized from the views
/// at positions `pair`, from the index pair's ground-truth maps `truth_left` (view at 0) and
/// `truth_right` (view at 1), unknowns filled. Each new-view pixel takes its disparity from
/// the exact inversion of those maps (paper mode), then its correspondence in the view at
/// position `p` is `x_l − p·d_l` through the left map, `x_r + (1 − p)·d_r` through the right.
pub fn border_mask(
    truth_left: &Plane,
    truth_right: &Plane,
    target: f32,
    pair: [f32; 2],
) -> Result<Vec<bool>> {
    let params =
        BackwardMapParams { alpha: target, mode: SynthesisMode::Paper, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(truth_left, truth_right, &params)?;
    let (width, height) = truth_left.size();
    let outside = |x: f32| x < -0.5 || x > width as f32 - 0.5;
    // Through one map: the source x, its disparity, and the correspondence at position p.
    let leaves = |map: &Option<Plane>, truth: &Plane, at: fn(f32, f32, f32) -> f32, x: usize, y: usize| {
        let Some(source) = map.as_ref().map(|map| map.get(x, y)).filter(|source| source.is_finite()) else {
            return false;
        };
        let d = truth.get((source.round().max(0.0) as usize).min(width - 1), y);
        pair.iter().any(|&p| outside(at(source, d, p)))
    };
    let through_left = |source: f32, d: f32, p: f32| source - p * d;
    let through_right = |source: f32, d: f32, p: f32| source + (1.0 - p) * d;
    let mut border = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            border.push(
                leaves(&maps.left, truth_left, through_left, x, y)
                    || leaves(&maps.right, truth_right, through_right, x, y),
            );
        }
    }
    Ok(border)
}

/// The PSNR (dB, peak 1, over every channel) of `test` against `reference` over the pixels
/// where `mask` is `wanted`; `None` when there are none.
pub fn psnr_where(reference: &Image, test: &Image, mask: &[bool], wanted: bool) -> Option<f64> {
    let pixels: Vec<usize> = (0..mask.len()).filter(|&i| mask[i] == wanted).collect();
    if pixels.is_empty() {
        return None;
    }
    let total: f64 = reference
        .planes()
        .iter()
        .zip(test.planes())
        .map(|(a, b)| {
            pixels.iter().map(|&i| (f64::from(a.data()[i]) - f64::from(b.data()[i])).powi(2)).sum::<f64>()
        })
        .sum();
    let mse = total / (pixels.len() * reference.planes().len()) as f64;
    Some(if mse == 0.0 { f64::INFINITY } else { -10.0 * mse.log10() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_strips_are_as_wide_as_the_disparity_seen_from_each_side() {
        // A constant disparity of 8 px, the view halfway: the left camera alone sees the 4
        // columns on the left edge, the right camera alone the 4 on the right edge.
        let (width, d) = (40, 8.0);
        let truth = Plane::from_fn(width, 2, |_, _| d);
        let mask = border_mask(&truth, &truth, 0.5, [0.0, 1.0]).unwrap();
        let columns: Vec<usize> = (0..width).filter(|&x| mask[x]).collect();
        assert_eq!(columns, [0, 1, 2, 3, 36, 37, 38, 39]);
        assert_eq!(mask[..width], mask[width..], "the same on every row");
        // From the narrower pair (0, 0.5), the view at 0.25 has strips of 2 px.
        let narrow = border_mask(&truth, &truth, 0.25, [0.0, 0.5]).unwrap();
        assert_eq!((0..width).filter(|&x| narrow[x]).collect::<Vec<_>>(), [0, 1, 38, 39]);
    }

    #[test]
    fn the_masked_psnr_splits_the_error_between_the_two_sets() {
        let reference = Image::from_fn(4, 1, 1, |_, _, _| 0.5);
        let test = Image::from_fn(4, 1, 1, |_, x, _| if x == 0 { 0.6 } else { 0.5 });
        let mask = [true, false, false, false];
        let border = psnr_where(&reference, &test, &mask, true).unwrap();
        assert!((border - 20.0).abs() < 1e-4, "{border}");
        assert_eq!(psnr_where(&reference, &test, &mask, false), Some(f64::INFINITY));
        assert_eq!(psnr_where(&reference, &test, &[true; 4], false), None);
    }
}
