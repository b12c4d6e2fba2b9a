//! The flow's images and fields: grey frames, their pyramids, clamped bilinear samples, and
//! a displacement field that moves between levels.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::motion::Motion;

/// Rec. 709 luma weights of red, green and blue.
const LUMA: [f32; 3] = [0.2126, 0.7152, 0.0722];
/// Grey levels per image unit: the densification weights are in 8-bit grey levels.
const GREY_LEVELS: f32 = 255.0;

/// The luma of `image` (its only channel when it has fewer than three), in grey levels;
/// errors naming the frame (`what`) when a sample is not finite.
pub(super) fn grey(image: &Image, what: &str) -> Result<Plane> {
    let (width, height) = image.size();
    let planes = image.planes();
    let mut grey = Plane::zeros(width, height);
    grey.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        if planes.len() >= 3 {
            let [r, g, b] = [0, 1, 2].map(|c| planes[c].row(y));
            for (x, out) in row.iter_mut().enumerate() {
                *out = GREY_LEVELS * (LUMA[0] * r[x] + LUMA[1] * g[x] + LUMA[2] * b[x]);
            }
        } else {
            row.iter_mut().zip(planes[0].row(y)).for_each(|(out, &v)| *out = GREY_LEVELS * v);
        }
    });
    if !grey.data().par_iter().all(|v| v.is_finite()) {
        return Err(CoreError::InvalidImage(format!("{what} has non-finite samples (NaN or infinite)")));
    }
    Ok(grey)
}

/// Half of `plane` in each direction (rounded down, at least 1): each sample the mean of a
/// 2×2 block, so sample `X` of the result is centred on `2X + 0.5` of `plane`.
fn half(plane: &Plane) -> Plane {
    let (width, height) = plane.size();
    let (last_x, last_y) = (width - 1, height - 1);
    Plane::par_from_fn((width / 2).max(1), (height / 2).max(1), |x, y| {
        let (x0, y0) = (2 * x, 2 * y);
        let (x1, y1) = ((x0 + 1).min(last_x), (y0 + 1).min(last_y));
        0.25 * (plane.get(x0, y0) + plane.get(x1, y0) + plane.get(x0, y1) + plane.get(x1, y1))
    })
}

/// Levels `0..=coarsest` of the pyramid of `base` (level 0 is `base`).
pub(super) fn pyramid(base: Plane, coarsest: usize) -> Vec<Plane> {
    let mut levels = vec![base];
    for _ in 0..coarsest {
        let next = half(levels.last().expect("level 0 is there"));
        levels.push(next);
    }
    levels
}

/// `plane` at integer `(x, y)`, the position clamped onto the plane (the border repeats).
pub(super) fn clamped(plane: &Plane, x: isize, y: isize) -> f32 {
    let (width, height) = plane.size();
    plane.get(x.clamp(0, width as isize - 1) as usize, y.clamp(0, height as isize - 1) as usize)
}

/// Bilinear weights at a position: the integer corner and the fractions beyond it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Bilinear {
    x: isize,
    y: isize,
    fx: f32,
    fy: f32,
}

impl Bilinear {
    /// The weights at `(x, y)`.
    pub(super) fn at(x: f32, y: f32) -> Self {
        let (floor_x, floor_y) = (x.floor(), y.floor());
        Self { x: floor_x as isize, y: floor_y as isize, fx: x - floor_x, fy: y - floor_y }
    }

    /// `plane` sampled at the weights' position moved by the whole pixels `(dx, dy)`, the
    /// border repeated beyond the plane.
    pub(super) fn sample(&self, plane: &Plane, dx: isize, dy: isize) -> f32 {
        let (x, y) = (self.x + dx, self.y + dy);
        let (width, height) = plane.size();
        let row = |y: isize| -> f32 {
            if x >= 0 && x + 1 < width as isize && y >= 0 && y < height as isize {
                let data = plane.row(y as usize);
                let x = x as usize;
                data[x] + self.fx * (data[x + 1] - data[x])
            } else {
                let left = clamped(plane, x, y);
                left + self.fx * (clamped(plane, x + 1, y) - left)
            }
        };
        let top = row(y);
        top + self.fy * (row(y + 1) - top)
    }
}

/// A displacement field `u` on one level: the pixel at `p` of the current frame is at `p + u`
/// in the previous one (the opposite of a [`Motion`]), in pixels of its level.
#[derive(Debug, Clone)]
pub(super) struct Flow {
    pub(super) x: Plane,
    pub(super) y: Plane,
}

impl Flow {
    /// No displacement.
    pub(super) fn zeros(width: usize, height: usize) -> Self {
        Self { x: Plane::zeros(width, height), y: Plane::zeros(width, height) }
    }

    /// The field on a level `factor` times finer (`width × height`): bilinear samples at the
    /// finer pixels' centres, the displacements multiplied by `factor`.
    pub(super) fn scaled(&self, width: usize, height: usize, factor: f32) -> Self {
        let [x, y, _] = self.scaled_planes(width, height, factor, 1.0);
        Self { x, y }
    }

    /// The field scaled up as [`scaled`](Self::scaled) does, as a [`Motion`] (`m = −u`),
    /// visible where `p + u` lies inside the frame.
    pub(super) fn motion(&self, width: usize, height: usize, factor: f32) -> Result<Motion> {
        let [x, y, visible] = self.scaled_planes(width, height, factor, -1.0);
        Motion::new(x, y, visible)
    }

    /// The field `factor` times finer times `sign`, and where its displacement lands inside
    /// the frame, in one pass.
    fn scaled_planes(&self, width: usize, height: usize, factor: f32, sign: f32) -> [Plane; 3] {
        let mut planes = [0, 1, 2].map(|_| Plane::zeros(width, height));
        let inside = |v: f32, n: usize| v >= -0.5 && v <= n as f32 - 0.5;
        let [x_plane, y_plane, visible] = &mut planes;
        let rows = x_plane.data_mut().par_chunks_mut(width).zip(y_plane.data_mut().par_chunks_mut(width));
        rows.zip(visible.data_mut().par_chunks_mut(width)).enumerate().for_each(|(y, ((xs, ys), marks))| {
            let source_y = (y as f32 + 0.5) / factor - 0.5;
            for x in 0..width {
                let at = Bilinear::at((x as f32 + 0.5) / factor - 0.5, source_y);
                let u = [factor * at.sample(&self.x, 0, 0), factor * at.sample(&self.y, 0, 0)];
                (xs[x], ys[x]) = (sign * u[0], sign * u[1]);
                marks[x] =
                    f32::from(u8::from(inside(x as f32 + u[0], width) && inside(y as f32 + u[1], height)));
            }
        });
        planes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_repeat_the_border_and_interpolate_inside() {
        let plane = Plane::from_fn(4, 3, |x, y| (x + 10 * y) as f32);
        assert_eq!(Bilinear::at(1.5, 0.25).sample(&plane, 0, 0), 1.5 + 2.5);
        assert_eq!(Bilinear::at(1.5, 0.25).sample(&plane, 1, 1), 2.5 + 12.5);
        assert_eq!(Bilinear::at(-3.0, -2.0).sample(&plane, 0, 0), 0.0);
        assert_eq!(Bilinear::at(3.5, 2.0).sample(&plane, 0, 0), 23.0);
        let pyramid = pyramid(plane.clone(), 2);
        assert_eq!(pyramid[1].size(), (2, 1));
        assert_eq!(pyramid[1].get(1, 0), (2.0 + 3.0 + 12.0 + 13.0) / 4.0);
        assert_eq!(pyramid[2].size(), (1, 1));
    }

    #[test]
    fn a_uniform_field_doubles_when_scaled_up() {
        let coarse = Flow { x: Plane::filled(3, 2, 1.5), y: Plane::filled(3, 2, -0.5) };
        let fine = coarse.scaled(6, 4, 2.0);
        assert!(fine.x.data().iter().all(|&v| v == 3.0) && fine.y.data().iter().all(|&v| v == -1.0));
        let motion = coarse.motion(6, 4, 2.0).unwrap();
        assert_eq!(motion.x.get(0, 0), -3.0);
        // x + 3 > 5.5 from x = 3 on; y − 1 < −0.5 on row 0.
        assert_eq!(motion.visible.get(2, 1), 1.0);
        assert_eq!(motion.visible.get(3, 1), 0.0);
        assert_eq!(motion.visible.get(1, 0), 0.0);
    }
}
