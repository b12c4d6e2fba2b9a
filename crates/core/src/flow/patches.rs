//! One level of Dense Inverse Search: the patch grid, each patch's inverse search, and the
//! densification of the patches' displacements (see the [flow module docs](super)).

use rayon::prelude::*;

use super::FlowParams;
use super::pyramid::{Bilinear, Flow, clamped};
use crate::image::Plane;

/// Largest patch side (the range of [`FlowParams::PATCH_SIZE`]), for the patch buffers.
const MAX_PATCH: usize = 32;
/// A Gauss–Newton step shorter than this (pixels, squared) ends a patch's search.
const CONVERGED: f32 = 1e-4;
/// Damping added to the Hessian's diagonal per patch pixel (grey levels squared): a flat
/// patch does not move.
const DAMPING: f32 = 1e-3;

/// The patches of one level: their left columns and top rows, every `stride` pixels and one
/// more flush with the far border, so every pixel is covered.
#[derive(Debug, Clone)]
pub(super) struct PatchGrid {
    size: usize,
    columns: Vec<usize>,
    rows: Vec<usize>,
}

impl PatchGrid {
    /// The grid of a level of `width × height` (each at least `params.patch_size`).
    pub(super) fn new(width: usize, height: usize, params: &FlowParams) -> Self {
        let (size, stride) = (params.patch_size, params.patch_stride);
        let starts = |length: usize| -> Vec<usize> {
            let last = length - size;
            let mut starts: Vec<usize> = (0..=last).step_by(stride).collect();
            if starts.last() != Some(&last) {
                starts.push(last);
            }
            starts
        };
        Self { size, columns: starts(width), rows: starts(height) }
    }
}

/// A patch of the current frame, ready for inverse search: its samples and the zero-mean
/// gradients with their Hessian, computed once.
struct Template {
    left: usize,
    top: usize,
    size: usize,
    values: [f32; MAX_PATCH * MAX_PATCH],
    gradient_x: [f32; MAX_PATCH * MAX_PATCH],
    gradient_y: [f32; MAX_PATCH * MAX_PATCH],
    /// The inverse of the damped Hessian `Σ g gᵀ + λ`, `[xx, xy, yy]`.
    inverse: [f32; 3],
}

impl Template {
    fn new(image: &Plane, left: usize, top: usize, size: usize) -> Self {
        let mut template = Self {
            left,
            top,
            size,
            values: [0.0; MAX_PATCH * MAX_PATCH],
            gradient_x: [0.0; MAX_PATCH * MAX_PATCH],
            gradient_y: [0.0; MAX_PATCH * MAX_PATCH],
            inverse: [0.0; 3],
        };
        let count = size * size;
        for j in 0..size {
            for i in 0..size {
                let (x, y) = ((left + i) as isize, (top + j) as isize);
                let k = j * size + i;
                template.values[k] = image.get(left + i, top + j);
                template.gradient_x[k] = 0.5 * (clamped(image, x + 1, y) - clamped(image, x - 1, y));
                template.gradient_y[k] = 0.5 * (clamped(image, x, y + 1) - clamped(image, x, y - 1));
            }
        }
        // Zero-mean gradients: the search then ignores a change of brightness of the patch.
        for gradient in [&mut template.gradient_x, &mut template.gradient_y] {
            let mean = gradient[..count].iter().sum::<f32>() / count as f32;
            gradient[..count].iter_mut().for_each(|g| *g -= mean);
        }
        let (gx, gy) = (&template.gradient_x[..count], &template.gradient_y[..count]);
        let damping = DAMPING * count as f32;
        let xx = gx.iter().map(|g| g * g).sum::<f32>() + damping;
        let yy = gy.iter().map(|g| g * g).sum::<f32>() + damping;
        let xy = gx.iter().zip(gy).map(|(a, b)| a * b).sum::<f32>();
        let determinant = xx * yy - xy * xy;
        template.inverse = [yy / determinant, -xy / determinant, xx / determinant];
        template
    }

    /// The Gauss–Newton step at displacement `u` (`Σ g·e` solved by the Hessian) and the
    /// zero-mean squared difference `Σ (e − ē)²` there, `e = I_{t−1}(p + u) − I_t(p)`.
    fn step(&self, target: &Plane, u: [f32; 2]) -> ([f32; 2], f32) {
        let weights = Bilinear::at(self.left as f32 + u[0], self.top as f32 + u[1]);
        let size = self.size;
        let (mut bx, mut by, mut sum, mut squares) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for j in 0..size {
            for i in 0..size {
                let k = j * size + i;
                let e = weights.sample(target, i as isize, j as isize) - self.values[k];
                bx += self.gradient_x[k] * e;
                by += self.gradient_y[k] * e;
                sum += e;
                squares += e * e;
            }
        }
        let [xx, xy, yy] = self.inverse;
        let cost = squares - sum * sum / (size * size) as f32;
        ([xx * bx + xy * by, xy * bx + yy * by], cost)
    }

    /// The patch's displacement: Gauss–Newton from `start`, kept only when it fits better
    /// than `start` and moved less than the patch's size.
    fn search(&self, target: &Plane, start: [f32; 2], iterations: usize) -> [f32; 2] {
        let (mut step, start_cost) = self.step(target, start);
        let mut u = start;
        for iteration in 0..iterations {
            u = [u[0] - step[0], u[1] - step[1]];
            if step[0] * step[0] + step[1] * step[1] < CONVERGED || iteration + 1 == iterations {
                break;
            }
            step = self.step(target, u).0;
        }
        let (_, cost) = self.step(target, u);
        let moved = (u[0] - start[0]).hypot(u[1] - start[1]);
        if cost.is_finite() && cost <= start_cost && moved <= self.size as f32 { u } else { start }
    }
}

/// Every patch's displacement, row by row of the grid: each searched from `start` at its
/// centre.
pub(super) fn search_patches(
    image: &Plane,
    target: &Plane,
    start: &Flow,
    grid: &PatchGrid,
    iterations: usize,
) -> Vec<[f32; 2]> {
    let size = grid.size;
    grid.rows
        .par_iter()
        .flat_map_iter(|&top| {
            grid.columns.iter().map(move |&left| {
                let (cx, cy) = (left + size / 2, top + size / 2);
                let template = Template::new(image, left, top, size);
                template.search(target, [start.x.get(cx, cy), start.y.get(cx, cy)], iterations)
            })
        })
        .collect()
}

/// The dense field of one level: each pixel the average of the displacements `found` of the
/// patches covering it, weighted by `1 / max(1, |I_{t−1}(p + u) − I_t(p)|)`.
pub(super) fn densify(image: &Plane, target: &Plane, grid: &PatchGrid, found: &[[f32; 2]]) -> Flow {
    let (width, height) = image.size();
    let size = grid.size;
    let mut flow = Flow::zeros(width, height);
    let rows = flow.x.data_mut().par_chunks_mut(width).zip(flow.y.data_mut().par_chunks_mut(width));
    rows.enumerate().for_each_init(
        || vec![[0.0f32; 3]; width],
        |sums, (y, (row_x, row_y))| {
            sums.iter_mut().for_each(|s| *s = [0.0; 3]);
            let current = image.row(y);
            let covering = grid.rows.iter().enumerate().filter(|&(_, &top)| top <= y && y < top + size);
            for (patch_row, _) in covering {
                for (patch_column, &left) in grid.columns.iter().enumerate() {
                    let u = found[patch_row * grid.columns.len() + patch_column];
                    let weights = Bilinear::at(u[0], y as f32 + u[1]);
                    for x in left..left + size {
                        let difference = weights.sample(target, x as isize, 0) - current[x];
                        let weight = 1.0 / difference.abs().max(1.0);
                        let sum = &mut sums[x];
                        *sum = [sum[0] + weight * u[0], sum[1] + weight * u[1], sum[2] + weight];
                    }
                }
            }
            for ((out_x, out_y), sum) in row_x.iter_mut().zip(row_y.iter_mut()).zip(sums.iter()) {
                (*out_x, *out_y) = (sum[0] / sum[2], sum[1] / sum[2]);
            }
        },
    );
    flow
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_covers_every_pixel() {
        let params = FlowParams { patch_size: 8, patch_stride: 3, ..FlowParams::DEFAULT };
        let grid = PatchGrid::new(20, 8, &params);
        assert_eq!(grid.columns, [0, 3, 6, 9, 12]);
        assert_eq!(grid.rows, [0]);
        let exact = PatchGrid::new(14, 14, &FlowParams { patch_size: 8, patch_stride: 6, ..params });
        assert_eq!(exact.columns, [0, 6]);
    }

    #[test]
    fn a_patch_finds_a_subpixel_shift() {
        let texture = |x: f32, y: f32| 100.0 * ((0.4 * x).sin() + (0.3 * y).cos() + (0.15 * (x - y)).sin());
        let image = Plane::from_fn(40, 40, |x, y| texture(x as f32, y as f32));
        // The point at p now was at p + (1.3, −0.6) in the previous frame.
        let target = Plane::from_fn(40, 40, |x, y| texture(x as f32 - 1.3, y as f32 + 0.6));
        let template = Template::new(&image, 16, 16, 8);
        let u = template.search(&target, [0.0, 0.0], 20);
        assert!((u[0] - 1.3).abs() < 0.02 && (u[1] + 0.6).abs() < 0.02, "{u:?}");
        // A flat patch stays where it starts.
        let flat = Plane::filled(40, 40, 5.0);
        assert_eq!(Template::new(&flat, 16, 16, 8).search(&target, [0.5, 0.0], 20), [0.5, 0.0]);
    }
}
