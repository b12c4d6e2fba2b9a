//! The implementation the fast path is measured against: every measure a full plane, each
//! stage a separate pass, selections over all pixels. Slow and obviously correct.

use rayon::prelude::*;

use super::{
    ConfidenceParams, ConfidenceTerms, DISAGREEMENT_SIGMAS, Detection, MIN_COMPONENT, TEXTURE_RATIO,
};
use crate::backward_map::{BackwardMaps, SynthesisMode, blend_weights};
use crate::error::Result;
use crate::image::{Image, Plane};
use crate::sampling::{Taps, Views};

/// The artifact map in [0, 1]: 0 = trusted, 1 = the worst artifact.
///
/// Errors when the parameters are invalid or the inputs differ in shape (or a needed map is
/// missing, as for [`synthesize`](crate::synthesis::synthesize)).
pub(super) fn confidence(
    synthesized: &Image,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    params: &ConfidenceParams,
) -> Result<Plane> {
    params.validate()?;
    let evidence = Evidence::new(synthesized, left, right, maps)?;
    let (intensity, laplacian) = evidence.intensity_and_laplacian();
    let mut score = product(&dilate_3x3(&laplacian), &intensity);
    if params.detection == Detection::Consistent {
        let inconsistent = evidence.inconsistencies();
        for (value, keep) in score.data_mut().iter_mut().zip(inconsistent) {
            if !keep {
                *value = 0.0;
            }
        }
    }
    keep_largest(score.data_mut(), params.max_fraction);
    normalise_by_max(score.data_mut());
    Ok(score)
}

/// The intensity, gradient and Laplacian differences, for inspection.
pub(super) fn confidence_terms(
    synthesized: &Image,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
) -> Result<ConfidenceTerms> {
    let evidence = Evidence::new(synthesized, left, right, maps)?;
    let (intensity, laplacian) = evidence.intensity_and_laplacian();
    Ok(ConfidenceTerms { intensity, gradient: evidence.gradient(), laplacian })
}

/// Channel means of the three images, and the maps between them.
struct Evidence<'a> {
    views: Views<'a>,
    mode: SynthesisMode,
    synthesized: Plane,
    left: Plane,
    right: Plane,
}

impl<'a> Evidence<'a> {
    fn new(synthesized: &Image, left: &'a Image, right: &'a Image, maps: &'a BackwardMaps) -> Result<Self> {
        let views = Views::new(left, right, maps)?;
        left.expect_same_shape("synthesized image", synthesized)?;
        Ok(Self {
            views,
            mode: maps.mode,
            synthesized: channel_mean(synthesized),
            left: channel_mean(left),
            right: channel_mean(right),
        })
    }

    /// Intensity and Laplacian differences.
    fn intensity_and_laplacian(&self) -> (Plane, Plane) {
        let laplacian = [&self.synthesized, &self.left, &self.right].map(|plane| filter(plane, laplacian_at));
        let measures =
            [[&self.synthesized, &self.left, &self.right], [&laplacian[0], &laplacian[1], &laplacian[2]]];
        let [intensity, laplacian] = match self.mode {
            SynthesisMode::Paper => self.differences::<2, 2>(measures),
            SynthesisMode::Enhanced => self.differences::<4, 2>(measures),
        };
        (intensity, laplacian)
    }

    /// The pixels [`Detection::Consistent`] marks (row-major).
    fn inconsistencies(&self) -> Vec<bool> {
        let (width, height) = self.synthesized.size();
        let laplacian = [&self.synthesized, &self.left, &self.right].map(|plane| filter(plane, laplacian_at));
        let mut disagreement = vec![f32::NAN; width * height];
        let mut lap_difference = vec![0.0f32; width * height];
        let mut texture = vec![0.0f32; width * height];
        match self.mode {
            SynthesisMode::Paper => {
                self.consistency_terms::<2>(&laplacian, &mut disagreement, &mut lap_difference, &mut texture)
            }
            SynthesisMode::Enhanced => {
                self.consistency_terms::<4>(&laplacian, &mut disagreement, &mut lap_difference, &mut texture)
            }
        }
        let both: Vec<f32> = disagreement.iter().copied().filter(|v| !v.is_nan()).collect();
        let sigma = robust_sigma(both);
        let lap_sigma = robust_sigma(lap_difference.clone());
        let texture = dilate_3x3(&Plane::from_vec(width, height, texture).expect("same size"));
        let mut marked: Vec<bool> = (0..width * height)
            .into_par_iter()
            .map(|i| {
                let d = disagreement[i];
                !d.is_nan()
                    && d > DISAGREEMENT_SIGMAS * sigma
                    && lap_difference[i] > TEXTURE_RATIO * (texture.data()[i] + lap_sigma)
            })
            .collect();
        remove_small_components(&mut marked, width, height, MIN_COMPONENT);
        marked
    }

    /// Per pixel: the left/right disagreement `|I_l − I_r|` where both views see it (NaN
    /// elsewhere), the smaller of the Laplacian differences to each valid view, and the
    /// smaller absolute Laplacian of the valid views (texture energy: real texture is in
    /// both views, an artifact of one view is not texture).
    fn consistency_terms<const N: usize>(
        &self,
        laplacian: &[Plane; 3],
        disagreement: &mut [f32],
        lap_difference: &mut [f32],
        texture: &mut [f32],
    ) {
        let width = self.synthesized.width();
        disagreement
            .par_chunks_mut(width)
            .zip(lap_difference.par_chunks_mut(width))
            .zip(texture.par_chunks_mut(width))
            .enumerate()
            .for_each(|(y, ((disagreement, lap_difference), texture))| {
                let left_map = self.views.left_map.map(|map| map.row(y));
                let right_map = self.views.right_map.map(|map| map.row(y));
                for x in 0..width {
                    let taps = |map: Option<&[f32]>| {
                        map.map(|row| row[x]).filter(|s| s.is_finite()).map(|s| Taps::<N>::at(s, width))
                    };
                    let lap = laplacian[0].row(y)[x];
                    let from_left =
                        taps(left_map).map(|t| (t.apply(self.left.row(y)), t.apply(laplacian[1].row(y))));
                    let from_right =
                        taps(right_map).map(|t| (t.apply(self.right.row(y)), t.apply(laplacian[2].row(y))));
                    let (d, l, e) = match (from_left, from_right) {
                        (Some(a), Some(b)) => (
                            (a.0 - b.0).abs(),
                            (lap - a.1).abs().min((lap - b.1).abs()),
                            a.1.abs().min(b.1.abs()),
                        ),
                        (Some(a), None) | (None, Some(a)) => (f32::NAN, (lap - a.1).abs(), a.1.abs()),
                        (None, None) => (f32::NAN, 0.0, 0.0),
                    };
                    disagreement[x] = d;
                    lap_difference[x] = l;
                    texture[x] = e;
                }
            });
    }

    /// Gradient difference: L1 norm of the difference of the central-difference gradients.
    fn gradient(&self) -> Plane {
        let planes = [&self.synthesized, &self.left, &self.right];
        let gx = planes.map(|plane| filter(plane, |p, x, y| gradient_at(p, x, y).0));
        let gy = planes.map(|plane| filter(plane, |p, x, y| gradient_at(p, x, y).1));
        let measures = [[&gx[0], &gx[1], &gx[2]], [&gy[0], &gy[1], &gy[2]]];
        let [x, y] = match self.mode {
            SynthesisMode::Paper => self.differences::<2, 2>(measures),
            SynthesisMode::Enhanced => self.differences::<4, 2>(measures),
        };
        Plane::from_vec(x.width(), x.height(), x.data().iter().zip(y.data()).map(|(a, b)| a + b).collect())
            .expect("same size")
    }

    /// For each of `M` measures given as `[synthesized, left, right]` planes: the blended
    /// absolute difference between the synthesized value and the originals' values sampled
    /// (with `N` taps) through the backward maps.
    fn differences<const N: usize, const M: usize>(&self, measures: [[&Plane; 3]; M]) -> [Plane; M] {
        let (width, height) = self.synthesized.size();
        let weights = blend_weights(self.views.alpha);
        let mut outputs: [Plane; M] = std::array::from_fn(|_| Plane::zeros(width, height));
        let mut rows: Vec<(usize, Vec<&mut [f32]>)> =
            (0..height).map(|y| (y, Vec::with_capacity(M))).collect();
        for output in outputs.iter_mut() {
            for (row, chunk) in rows.iter_mut().zip(output.data_mut().chunks_mut(width)) {
                row.1.push(chunk);
            }
        }
        rows.into_par_iter().for_each(|(y, mut out)| {
            let left_map = self.views.left_map.map(|map| map.row(y));
            let right_map = self.views.right_map.map(|map| map.row(y));
            for x in 0..width {
                let from_left =
                    left_map.map(|row| row[x]).filter(|s| s.is_finite()).map(|s| Taps::<N>::at(s, width));
                let from_right =
                    right_map.map(|row| row[x]).filter(|s| s.is_finite()).map(|s| Taps::<N>::at(s, width));
                for (measure, out) in measures.iter().zip(out.iter_mut()) {
                    let value = measure[0].row(y)[x];
                    let left = from_left.map(|taps| (value - taps.apply(measure[1].row(y))).abs());
                    let right = from_right.map(|taps| (value - taps.apply(measure[2].row(y))).abs());
                    out[x] = match (left, right) {
                        (Some(l), Some(r)) => weights.0 * l + weights.1 * r,
                        (Some(l), None) => l,
                        (None, Some(r)) => r,
                        (None, None) => 0.0,
                    };
                }
            }
        });
        outputs
    }
}

/// A robust standard deviation of non-negative deviations: `1.4826 × median` (the
/// median absolute deviation from zero); 0 for no values. Non-finite values count as large.
fn robust_sigma(mut values: Vec<f32>) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let middle = values.len() / 2;
    let (_, &mut median, _) = values.select_nth_unstable_by(middle, f32::total_cmp);
    if median.is_finite() { 1.4826 * median } else { 0.0 }
}

/// Unmarks the 8-connected groups of marked pixels smaller than `min_size`.
fn remove_small_components(marked: &mut [bool], width: usize, height: usize, min_size: usize) {
    let mut seen = vec![false; marked.len()];
    let mut stack = Vec::new();
    let mut component = Vec::new();
    for start in 0..marked.len() {
        if !marked[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        component.clear();
        while let Some(index) = stack.pop() {
            component.push(index);
            let (x, y) = (index % width, index / width);
            for ny in y.saturating_sub(1)..=(y + 1).min(height - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(width - 1) {
                    let neighbour = ny * width + nx;
                    if marked[neighbour] && !seen[neighbour] {
                        seen[neighbour] = true;
                        stack.push(neighbour);
                    }
                }
            }
        }
        if component.len() < min_size {
            for &index in &component {
                marked[index] = false;
            }
        }
    }
}

/// The mean of an image's channels.
fn channel_mean(image: &Image) -> Plane {
    let (width, height) = image.size();
    let scale = 1.0 / image.channels() as f32;
    let mut mean = Plane::zeros(width, height);
    mean.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for plane in image.planes() {
            for (out, &value) in row.iter_mut().zip(plane.row(y)) {
                *out += value;
            }
        }
        for out in row.iter_mut() {
            *out *= scale;
        }
    });
    mean
}

/// `f(plane, x, y)` at every pixel, rows in parallel.
fn filter(plane: &Plane, f: impl Fn(&Plane, usize, usize) -> f32 + Sync) -> Plane {
    let (width, height) = plane.size();
    let mut out = Plane::zeros(width, height);
    out.data_mut().par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, value) in row.iter_mut().enumerate() {
            *value = f(plane, x, y);
        }
    });
    out
}

/// 5-point Laplacian at `(x, y)`, borders replicated.
#[inline]
fn laplacian_at(plane: &Plane, x: usize, y: usize) -> f32 {
    let (width, height) = plane.size();
    let row = plane.row(y);
    let centre = row[x];
    let west = row[x.saturating_sub(1)];
    let east = row[(x + 1).min(width - 1)];
    let north = plane.row(y.saturating_sub(1))[x];
    let south = plane.row((y + 1).min(height - 1))[x];
    west + east + north + south - 4.0 * centre
}

/// Central-difference gradient at `(x, y)`, borders replicated.
#[inline]
fn gradient_at(plane: &Plane, x: usize, y: usize) -> (f32, f32) {
    let (width, height) = plane.size();
    let row = plane.row(y);
    let gx = 0.5 * (row[(x + 1).min(width - 1)] - row[x.saturating_sub(1)]);
    let gy = 0.5 * (plane.row((y + 1).min(height - 1))[x] - plane.row(y.saturating_sub(1))[x]);
    (gx, gy)
}

/// 3×3 maximum filter of a non-negative map (borders replicated). A non-finite value
/// spreads as `+∞`, so its neighbourhood is kept as the worst evidence.
fn dilate_3x3(plane: &Plane) -> Plane {
    let sanitised = Plane::from_vec(
        plane.width(),
        plane.height(),
        plane.data().iter().map(|&v| if v.is_finite() { v } else { f32::INFINITY }).collect(),
    )
    .expect("same size");
    crate::backward_map::max_filter_3x3(&sanitised)
}

/// `a / max(a) × b / max(b)` per pixel (maxima over finite values; a non-finite product
/// becomes `+∞`). Every finite factor lies in [0, 1], so the product cannot overflow.
fn product(a: &Plane, b: &Plane) -> Plane {
    let scale_a = reciprocal_of_max(a.data());
    let scale_b = reciprocal_of_max(b.data());
    let mut out = Plane::zeros(a.width(), a.height());
    out.data_mut().par_iter_mut().zip(a.data().par_iter().zip(b.data().par_iter())).for_each(
        |(out, (&x, &y))| {
            let value = (x * scale_a) * (y * scale_b);
            *out = if value.is_finite() {
                value
            } else if x == 0.0 || y == 0.0 {
                0.0
            } else {
                f32::INFINITY
            };
        },
    );
    out
}

/// `1 / max` over the finite values, or 0 when there is no positive finite value.
fn reciprocal_of_max(values: &[f32]) -> f32 {
    let max = values.par_iter().copied().filter(|v| v.is_finite()).reduce(|| 0.0, f32::max);
    if max > 0.0 { 1.0 / max } else { 0.0 }
}

/// Zeroes all but the largest values so that at most `fraction` of them stay non-zero
/// (strictly above the threshold; ties at it are dropped): the threshold is the value of
/// rank `quota` from the top, selected over all values.
fn keep_largest(values: &mut [f32], fraction: f32) {
    let quota = ((f64::from(fraction) * values.len() as f64).floor() as usize).min(values.len());
    let nonzero = values.iter().filter(|&&v| v != 0.0).count();
    if nonzero <= quota {
        return;
    }
    let mut sorted = values.to_vec();
    let rank = sorted.len() - quota - 1;
    let (_, &mut threshold, _) = sorted.select_nth_unstable_by(rank, f32::total_cmp);
    for v in values.iter_mut() {
        if v.total_cmp(&threshold).is_le() {
            *v = 0.0;
        }
    }
}

/// Divides by the largest finite value so the map lies in [0, 1]; `+∞` becomes 1.
fn normalise_by_max(values: &mut [f32]) {
    let scale = reciprocal_of_max(values);
    values.par_iter_mut().for_each(|v| {
        *v = if v.is_finite() { *v * scale } else { 1.0 };
    });
}
