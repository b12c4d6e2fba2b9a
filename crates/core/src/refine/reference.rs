//! The weighted median as first written: one rayon task per row, the window's extrema by
//! direct scans, every window's samples sorted. Kept as the slow, obviously correct reference
//! the fast implementation is tested against.

use rayon::prelude::*;

use super::{
    COLOUR_SIGMA, EDGE_JUMP_PX, WEIGHT_STEPS, WINDOW_RADIUS, WINDOW_STRIDE, interleaved_colours,
    sorted_weighted_median,
};
use crate::image::{Image, Plane};

/// `disparity` with the joint weighted median of `image`'s colours wherever its window holds
/// a depth edge.
pub(crate) fn weighted_median_at_edges(image: &Image, disparity: &Plane) -> Plane {
    let (width, height) = disparity.size();
    let colours = interleaved_colours(image);
    let span = window_span(disparity, WINDOW_RADIUS);
    let table_len = (3.0 * WEIGHT_STEPS) as usize + 1;
    let weights: Vec<f32> =
        (0..table_len).map(|i| (-(i as f32 / WEIGHT_STEPS) / COLOUR_SIGMA).exp()).collect();
    let mut out = disparity.clone();
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let mut samples: Vec<(f32, f32)> = Vec::with_capacity((2 * WINDOW_RADIUS / WINDOW_STRIDE + 1).pow(2));
        for (x, value) in row.iter_mut().enumerate() {
            if span.get(x, y) <= EDGE_JUMP_PX {
                continue;
            }
            samples.clear();
            let centre = colours[y * width + x];
            for yy in window(y, height) {
                let disparity_row = disparity.row(yy);
                let colour_row = &colours[yy * width..(yy + 1) * width];
                for xx in window(x, width) {
                    let d = disparity_row[xx];
                    if !d.is_finite() {
                        continue;
                    }
                    let c = colour_row[xx];
                    let difference =
                        (c[0] - centre[0]).abs() + (c[1] - centre[1]).abs() + (c[2] - centre[2]).abs();
                    // NaN colours fall to index 0 (weight 1): never a panic.
                    let index = ((difference * WEIGHT_STEPS) as usize).min(table_len - 1);
                    samples.push((d, weights[index]));
                }
            }
            if !samples.is_empty() {
                *value = sorted_weighted_median(&mut samples);
            }
        }
    });
    out
}

/// The sample positions of a window around `centre` along an axis of `len`: every
/// [`WINDOW_STRIDE`]-th pixel within [`WINDOW_RADIUS`], the centre included.
fn window(centre: usize, len: usize) -> impl Iterator<Item = usize> + Clone {
    let reach = WINDOW_RADIUS / WINDOW_STRIDE * WINDOW_STRIDE;
    let first = centre - (centre.min(reach) / WINDOW_STRIDE * WINDOW_STRIDE);
    (first..=(centre + reach).min(len - 1)).step_by(WINDOW_STRIDE)
}

/// The range (max − min) of the finite disparities in the `(2r+1)²` window of each pixel, by
/// separable sliding extrema (0 where the window holds none).
pub(crate) fn window_span(disparity: &Plane, r: usize) -> Plane {
    let (width, height) = disparity.size();
    let mut low = Plane::zeros(width, height);
    let mut high = Plane::zeros(width, height);
    low.data_mut().par_chunks_mut(width).zip(high.data_mut().par_chunks_mut(width)).enumerate().for_each(
        |(y, (low_row, high_row))| {
            let row = disparity.row(y);
            for x in 0..width {
                let window = &row[x.saturating_sub(r)..=(x + r).min(width - 1)];
                let finite = window.iter().copied().filter(|d| d.is_finite());
                low_row[x] = finite.clone().fold(f32::INFINITY, f32::min);
                high_row[x] = finite.fold(f32::NEG_INFINITY, f32::max);
            }
        },
    );
    let mut span = Plane::zeros(width, height);
    span.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, out)| {
        let rows = y.saturating_sub(r)..=(y + r).min(height - 1);
        for (x, value) in out.iter_mut().enumerate() {
            let lo = rows.clone().map(|yy| low.get(x, yy)).fold(f32::INFINITY, f32::min);
            let hi = rows.clone().map(|yy| high.get(x, yy)).fold(f32::NEG_INFINITY, f32::max);
            let range = hi - lo;
            *value = if range.is_finite() { range } else { 0.0 };
        }
    });
    span
}
