//! The variational refinement of one level's dense field (Brox et al. 2004, as DIS uses it):
//! an increment `du` of the field that minimises brightness and gradient constancy along the
//! field (each under the robust penaliser `Ψ(s²) = √(s² + ε²)`) plus the field's smoothness,
//! by fixed-point iterations (the penalisers' weights frozen, then the linear system solved by
//! red-black successive over-relaxation).

use rayon::prelude::*;

use super::pyramid::{Bilinear, Flow, clamped};
use crate::image::Plane;

/// Weight of the smoothness term.
const SMOOTHNESS: f32 = 20.0;
/// Weight of brightness constancy.
const BRIGHTNESS: f32 = 5.0;
/// Weight of gradient constancy.
const GRADIENT: f32 = 10.0;
/// `ε²` of the robust penaliser.
const EPSILON_SQUARED: f32 = 1e-6;
/// Successive over-relaxation: sweeps per fixed-point iteration, and the relaxation factor.
const SOR_SWEEPS: usize = 5;
const OMEGA: f32 = 1.6;
/// The refinement's grey levels per the flow's: the weights above are for images in [0, 1].
const SCALE: f32 = 1.0 / 255.0;
/// `ζ²` of the data terms' normalisation: each is divided by its gradient's squared length
/// plus `ζ²`, so it counts in pixels of motion wherever the image has texture.
const ZETA_SQUARED: f32 = 0.01;

/// The first and second derivatives of the frames along the field, per pixel.
struct Derivatives {
    /// `I_{t−1}(p + u) − I_t(p)`, and the gradient and second derivatives of the two frames'
    /// mean: `[z, x, y, xx, xy, yy, xz, yz]`.
    terms: Vec<[f32; 8]>,
}

impl Derivatives {
    fn new(image: &Plane, target: &Plane, flow: &Flow) -> Self {
        let (width, height) = image.size();
        let warped = Plane::par_from_fn(width, height, |x, y| {
            let at = Bilinear::at(x as f32 + flow.x.get(x, y), y as f32 + flow.y.get(x, y));
            SCALE * at.sample(target, 0, 0)
        });
        let current = Plane::par_from_fn(width, height, |x, y| SCALE * image.get(x, y));
        let central = |plane: &Plane, x: usize, y: usize| {
            let (x, y) = (x as isize, y as isize);
            let dx = 0.5 * (clamped(plane, x + 1, y) - clamped(plane, x - 1, y));
            let dy = 0.5 * (clamped(plane, x, y + 1) - clamped(plane, x, y - 1));
            (dx, dy)
        };
        let mean = Plane::par_from_fn(width, height, |x, y| 0.5 * (current.get(x, y) + warped.get(x, y)));
        let gradient: Vec<(f32, f32)> =
            (0..width * height).into_par_iter().map(|i| central(&mean, i % width, i / width)).collect();
        let gradient_x =
            Plane::from_vec(width, height, gradient.iter().map(|g| g.0).collect()).expect("size");
        let gradient_y =
            Plane::from_vec(width, height, gradient.iter().map(|g| g.1).collect()).expect("size");
        let terms = (0..width * height)
            .into_par_iter()
            .map(|i| {
                let (x, y) = (i % width, i / width);
                let (xx, xy) = central(&gradient_x, x, y);
                let (_, yy) = central(&gradient_y, x, y);
                let (wx, wy) = central(&warped, x, y);
                let (cx, cy) = central(&current, x, y);
                let (gx, gy) = gradient[i];
                [warped.get(x, y) - current.get(x, y), gx, gy, xx, xy, yy, wx - cx, wy - cy]
            })
            .collect();
        Self { terms }
    }
}

/// `flow` refined by `iterations` fixed-point iterations on the level's frames.
pub(super) fn refine(image: &Plane, target: &Plane, flow: Flow, iterations: usize) -> Flow {
    if iterations == 0 {
        return flow;
    }
    let (width, height) = image.size();
    let derivatives = Derivatives::new(image, target, &flow);
    let mut field = flow.clone();
    for _ in 0..iterations {
        let edges = Edges::new(&field);
        let system: Vec<[f32; 5]> = (0..width * height)
            .into_par_iter()
            .map(|i| {
                let du = [field.x.data()[i] - flow.x.data()[i], field.y.data()[i] - flow.y.data()[i]];
                linear_system(&derivatives.terms[i], du)
            })
            .collect();
        for _ in 0..SOR_SWEEPS {
            for colour in [0, 1] {
                field = sweep(&flow, &field, &edges, &system, colour);
            }
        }
    }
    field
}

/// The smoothness weights of the edges from each pixel to its right and lower neighbours
/// (0 at the border): `α` times the mean of the two pixels' penaliser weights.
struct Edges {
    right: Vec<f32>,
    down: Vec<f32>,
}

impl Edges {
    fn new(field: &Flow) -> Self {
        let (width, height) = field.x.size();
        let (x, y) = (field.x.data(), field.y.data());
        let weights: Vec<f32> = (0..width * height)
            .into_par_iter()
            .map(|i| {
                let right = if (i + 1) % width != 0 { i + 1 } else { i };
                let below = if i + width < width * height { i + width } else { i };
                let squares = (x[right] - x[i]).powi(2)
                    + (x[below] - x[i]).powi(2)
                    + (y[right] - y[i]).powi(2)
                    + (y[below] - y[i]).powi(2);
                SMOOTHNESS * penaliser_weight(squares)
            })
            .collect();
        let edge = |i: usize, j: Option<usize>| j.map_or(0.0, |j| 0.5 * (weights[i] + weights[j]));
        let right = (0..width * height).map(|i| edge(i, ((i + 1) % width != 0).then_some(i + 1))).collect();
        let down =
            (0..width * height).map(|i| edge(i, (i + width < width * height).then_some(i + width))).collect();
        Self { right, down }
    }
}

/// `Ψ'(s²)`, the weight the robust penaliser gives a squared residual.
fn penaliser_weight(squares: f32) -> f32 {
    0.5 / (squares + EPSILON_SQUARED).sqrt()
}

/// The data term's linear system at one pixel and increment: `[a11, a12, a22, b1, b2]`.
fn linear_system(terms: &[f32; 8], du: [f32; 2]) -> [f32; 5] {
    let [z, x, y, xx, xy, yy, xz, yz] = *terms;
    let brightness_norm = 1.0 / (x * x + y * y + ZETA_SQUARED);
    let gradient_norm = 1.0 / (xx * xx + 2.0 * xy * xy + yy * yy + ZETA_SQUARED);
    let brightness = BRIGHTNESS
        * brightness_norm
        * penaliser_weight(brightness_norm * (z + x * du[0] + y * du[1]).powi(2));
    let (gx, gy) = (xz + xx * du[0] + xy * du[1], yz + xy * du[0] + yy * du[1]);
    let gradient = GRADIENT * gradient_norm * penaliser_weight(gradient_norm * (gx * gx + gy * gy));
    [
        brightness * x * x + gradient * (xx * xx + xy * xy),
        brightness * x * y + gradient * (xx * xy + xy * yy),
        brightness * y * y + gradient * (xy * xy + yy * yy),
        -(brightness * x * z + gradient * (xx * xz + xy * yz)),
        -(brightness * y * z + gradient * (xy * xz + yy * yz)),
    ]
}

/// One half-sweep of red-black over-relaxation on the refined field: the pixels with
/// `(x + y) % 2 == colour` updated from their neighbours (the other colour), the others
/// copied.
fn sweep(flow: &Flow, field: &Flow, edges: &Edges, system: &[[f32; 5]], colour: usize) -> Flow {
    let (width, height) = field.x.size();
    let mut next = field.clone();
    let (fx, fy) = (field.x.data(), field.y.data());
    let rows = next.x.data_mut().par_chunks_mut(width).zip(next.y.data_mut().par_chunks_mut(width));
    rows.enumerate().for_each(|(y, (row_x, row_y))| {
        for x in ((y + colour) % 2..width).step_by(2) {
            let i = y * width + x;
            // Each neighbour and its edge's weight (the pixel itself, weight 0, beyond the border).
            let left = if x > 0 { (i - 1, edges.right[i - 1]) } else { (i, 0.0) };
            let up = if y > 0 { (i - width, edges.down[i - width]) } else { (i, 0.0) };
            let right = (if x + 1 < width { i + 1 } else { i }, edges.right[i]);
            let down = (if y + 1 < height { i + width } else { i }, edges.down[i]);
            let (base_x, base_y) = (flow.x.data()[i], flow.y.data()[i]);
            let (mut weight, mut pull_x, mut pull_y) = (0.0f32, 0.0f32, 0.0f32);
            for (j, w) in [left, up, right, down] {
                weight += w;
                pull_x += w * (fx[j] - base_x);
                pull_y += w * (fy[j] - base_y);
            }
            let [a11, a12, a22, b1, b2] = system[i];
            let (mut du, mut dv) = (fx[i] - base_x, fy[i] - base_y);
            du += OMEGA * ((b1 - a12 * dv + pull_x) / (a11 + weight) - du);
            dv += OMEGA * ((b2 - a12 * du + pull_y) / (a22 + weight) - dv);
            (row_x[x], row_y[x]) = (base_x + du, base_y + dv);
        }
    });
    next
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refinement_moves_a_field_towards_the_true_shift() {
        let texture = |x: f32, y: f32| 120.0 + 60.0 * ((0.35 * x).sin() + (0.27 * y).cos());
        let image = Plane::from_fn(48, 40, |x, y| texture(x as f32, y as f32));
        // The point at p now was at p + (0.8, 0) before.
        let target = Plane::from_fn(48, 40, |x, y| texture(x as f32 - 0.8, y as f32));
        // Right but for a square 0.4 px off.
        let wrong = |x: usize, y: usize| (20..26).contains(&x) && (18..24).contains(&y);
        let start = Flow {
            x: Plane::from_fn(48, 40, |x, y| if wrong(x, y) { 0.4 } else { 0.8 }),
            y: Plane::zeros(48, 40),
        };
        let refined = refine(&image, &target, start, 5);
        let (x, y) = (refined.x.get(22, 20), refined.y.get(22, 20));
        assert!((x - 0.8).abs() < 0.2 && y.abs() < 0.1, "({x}, {y})");
    }
}
