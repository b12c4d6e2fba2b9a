//! Enhanced mode's foreground growth: unknown disparities filled, then the foreground grown
//! by one pixel with a 3×3 maximum filter ([`enhance_disparities`], [`max_filter_3x3`]). The
//! filter runs band by band (`grow_band`), so the backward maps grow each band's disparities
//! inside their inversion instead of writing grown planes.

use rayon::prelude::*;

use crate::image::{Plane, rows_per_band};

/// The disparities enhanced mode inverts: unknowns filled
/// ([`fill_unknown_disparity`](crate::backward_map::fill_unknown_disparity)), then the
/// foreground grown by one pixel (3×3 maximum filter) in both maps.
pub fn enhance_disparities(disparity_left: &Plane, disparity_right: &Plane) -> (Plane, Plane) {
    let grow = |plane: &Plane| max_filter_bands(plane, true);
    (grow(disparity_left), grow(disparity_right))
}

/// 3×3 maximum filter (borders replicated). NaN never wins against a finite neighbour.
pub fn max_filter_3x3(plane: &Plane) -> Plane {
    max_filter_bands(plane, false)
}

/// The 3×3 maximum filter, separable (row maxima, then column maxima of those) in bands of
/// rows, each band computing the row maxima of its rows and of the two rows around it; with
/// `fill_unknown`, each row first gets
/// [`fill_unknown_disparity`](crate::backward_map::fill_unknown_disparity)'s rule.
fn max_filter_bands(plane: &Plane, fill_unknown: bool) -> Plane {
    let (width, height) = plane.size();
    let mut result = Plane::zeros(width, height);
    if width == 0 || height == 0 {
        return result;
    }
    let rows = rows_per_band(height);
    result
        .data_mut()
        .par_chunks_mut(width * rows)
        .enumerate()
        .for_each_init(GrowScratch::default, |scratch, (band, out)| {
            grow_band(plane, band * rows, fill_unknown, scratch, out)
        });
    result
}

/// Scratch rows of [`grow_band`].
#[derive(Debug, Default)]
pub(crate) struct GrowScratch {
    row_maxima: Vec<f32>,
    filled: Vec<f32>,
}

/// Rows `first..` (as many as `out` holds) of [`max_filter_3x3`] of `plane` into `out`;
/// with `fill_unknown`, of [`enhance_disparities`]' filled-then-grown plane. The row maxima
/// of the band's rows and of the row on each side are computed, then their column maxima.
pub(crate) fn grow_band(
    plane: &Plane,
    first: usize,
    fill_unknown: bool,
    scratch: &mut GrowScratch,
    out: &mut [f32],
) {
    let (width, height) = plane.size();
    let GrowScratch { row_maxima, filled } = scratch;
    let (top, bottom) = (first.saturating_sub(1), (first + out.len() / width).min(height - 1));
    row_maxima.resize((bottom - top + 1) * width, 0.0);
    for (y, maxima) in (top..=bottom).zip(row_maxima.chunks_exact_mut(width)) {
        // Rows without unknowns (most) are their own filled rows: no copy.
        let source = if fill_unknown && !all_finite(plane.row(y)) {
            filled.clear();
            filled.extend_from_slice(plane.row(y));
            crate::backward_map::fill_row_farther(filled);
            &filled[..]
        } else {
            plane.row(y)
        };
        row_max_3(source, maxima);
    }
    let maxima_row = |y: usize| &row_maxima[(y - top) * width..(y - top + 1) * width];
    for (y, out_row) in (first..).zip(out.chunks_exact_mut(width)) {
        let (up, middle, down) =
            (maxima_row(y.saturating_sub(1)), maxima_row(y), maxima_row((y + 1).min(height - 1)));
        for (((value, &a), &b), &c) in out_row.iter_mut().zip(up).zip(middle).zip(down) {
            *value = a.max(b).max(c);
        }
    }
}

/// Whether every sample of `row` is finite. Blocks of samples are tested without an early
/// exit inside them, so the test vectorises (a sample-by-sample `all` does not).
fn all_finite(row: &[f32]) -> bool {
    const BLOCK: usize = 64;
    row.chunks(BLOCK).all(|block| block.iter().fold(true, |all, value| all & value.is_finite()))
}

/// The maximum of each sample and its two horizontal neighbours (borders replicated).
fn row_max_3(row: &[f32], out: &mut [f32]) {
    let width = row.len();
    if width < 3 {
        for x in 0..width {
            let (lo, hi) = (x.saturating_sub(1), (x + 1).min(width - 1));
            out[x] = row[lo].max(row[x]).max(row[hi]);
        }
        return;
    }
    out[0] = row[0].max(row[0]).max(row[1]);
    let triples = row.iter().zip(&row[1..]).zip(&row[2..]);
    for (value, ((&a, &b), &c)) in out[1..width - 1].iter_mut().zip(triples) {
        *value = a.max(b).max(c);
    }
    out[width - 1] = row[width - 2].max(row[width - 1]).max(row[width - 1]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_filter_grows_the_foreground_by_one_pixel() {
        let plane = Plane::from_fn(5, 5, |x, y| if (x, y) == (2, 2) { 9.0 } else { 1.0 });
        let grown = max_filter_3x3(&plane);
        for y in 0..5_usize {
            for x in 0..5_usize {
                let near = x.abs_diff(2) <= 1 && y.abs_diff(2) <= 1;
                assert_eq!(grown.get(x, y), if near { 9.0 } else { 1.0 });
            }
        }
    }
}
