//! Stage 3: confidence (artifact map). Compares intensity, gradient and Laplacian of the
//! synthesized view with the originals seen through the same backward maps.
//!
//! For each measure, the synthesized view's value at a pixel is compared with the left and
//! right originals' values sampled (linear interpolation along x) at the pixel's backward-map
//! coordinates: absolute difference, blended by `1 − α` and `α` where both views see the
//! pixel, the one valid term where one does, 0 in holes. Gradients are central differences
//! (their difference is the L1 norm of the vector difference), Laplacians the 5-point
//! stencil, both with replicated borders.
//!
//! **Channel reduction.** The measures are computed on the mean of the colour channels (a
//! luminance proxy). Sampling, gradient and Laplacian are linear, so this equals comparing
//! the channel-mean of the signed per-channel differences; it costs one channel instead of
//! three, and an artifact that cancels exactly between channels is not one a viewer sees.
//!
//! **Artifact map (paper detection).** `D = dilate₃ₓ₃(Laplacian difference) × intensity
//! difference`, computed on the two factors each divided by its maximum (so HDR inputs of
//! any magnitude cannot overflow); then only the largest values are kept so that at most
//! `max_fraction` of the pixels are non-zero: an exact selection of the threshold with
//! `select_nth_unstable_by(total_cmp)` (no sort), values strictly above it survive, so ties
//! at the threshold are all dropped and the fraction is never exceeded; selection is skipped
//! when fewer pixels than the quota are non-zero. Finally the map is divided by its maximum,
//! so it lies in [0, 1]; an all-zero map (a constant image, a perfect synthesis) stays zero.
//! A pixel whose evidence is non-finite (a non-finite input sample) counts as the worst
//! artifact: it is selected first and gets value 1.
//!
//! **Consistent detection.** The paper's rule marks 5% of every image, even
//! a perfect synthesis, and the diffusion then blurs real texture. [`Detection::Consistent`]
//! keeps the paper's map only where the evidence is real: the two originals, sampled
//! through the maps, disagree by more than [`DISAGREEMENT_SIGMAS`] robust standard
//! deviations of their disagreement over the whole view; the Laplacian difference exceeds
//! [`TEXTURE_RATIO`] × (local texture energy — the 3×3 maximum of the smaller of the two
//! originals' absolute Laplacians — + its own robust noise level);
//! and the pixel belongs to an 8-connected group of at least [`MIN_COMPONENT`] such pixels.
//! The `max_fraction` cap still applies.

use rayon::prelude::*;

use crate::backward_map::BackwardMaps;
use crate::error::Result;
use crate::image::{Image, Plane};
use crate::param::ParamRange;
use crate::synthesis::{SynthesisMode, Taps, Views};

/// How artifacts are detected from the evidence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detection {
    /// The paper's rule: keep the top `max_fraction` of the artifact map, whatever the scene.
    Paper,
    /// Only real inconsistencies: pixels where the two views disagree far beyond the
    /// image's own noise level (a robust estimate, `1.4826 × median`), where the Laplacian
    /// difference is large against the local texture energy of the originals (so fine
    /// texture is not mistaken for an artifact), in connected groups of at least
    /// [`MIN_COMPONENT`] pixels. A clean synthesis gives an all-zero map.
    Consistent,
}

/// Left/right disagreement threshold of [`Detection::Consistent`], in robust standard
/// deviations of the disagreement over the pixels both views see.
pub const DISAGREEMENT_SIGMAS: f32 = 6.0;
/// Laplacian-difference threshold of [`Detection::Consistent`], relative to the local
/// texture energy of the originals plus the difference's own robust noise level.
pub const TEXTURE_RATIO: f32 = 2.0;
/// Smallest 8-connected group of pixels [`Detection::Consistent`] keeps.
pub const MIN_COMPONENT: usize = 6;

impl Detection {
    /// The default detection: `Consistent`, so artifact removal leaves a correct synthesis
    /// alone (`Paper` reproduces the published method).
    pub const DEFAULT: Self = Self::Consistent;
    /// Every detection, in declaration order.
    pub const ALL: [Self; 2] = [Self::Paper, Self::Consistent];

    /// The name pipeline files and the CLI use.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Consistent => "consistent",
        }
    }

    /// The detection called `name`; errors (naming parameter `detection`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name).ok_or_else(|| crate::CoreError::InvalidParameter {
            name: "detection",
            value: name.to_owned(),
            reason: format!("must be one of: {}", Self::ALL.map(Self::name).join(", ")),
        })
    }
}

impl Default for Detection {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Parameters of [`confidence`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfidenceParams {
    /// At most this fraction of pixels keeps a non-zero value (the paper: 5%).
    pub max_fraction: f32,
    /// How artifacts are detected.
    pub detection: Detection,
}

impl ConfidenceParams {
    /// The paper's 5% cap and default detection.
    pub const DEFAULT: Self = Self { max_fraction: 0.05, detection: Detection::DEFAULT };
    /// Valid `max_fraction`.
    pub const MAX_FRACTION: ParamRange = ParamRange::new("max_fraction", 0.0, 1.0);

    /// Errors naming the first parameter outside its range (NaN included).
    pub fn validate(&self) -> Result<()> {
        Self::MAX_FRACTION.check(f64::from(self.max_fraction))
    }
}

impl Default for ConfidenceParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The three difference maps the artifact map is made from (channel-mean, unnormalised).
#[derive(Debug, Clone, PartialEq)]
pub struct ConfidenceTerms {
    /// Intensity difference.
    pub intensity: Plane,
    /// Gradient difference (L1 norm of the vector difference).
    pub gradient: Plane,
    /// Laplacian difference.
    pub laplacian: Plane,
}

/// The artifact map in [0, 1]: 0 = trusted, 1 = the worst artifact.
///
/// Errors when the parameters are invalid or the inputs differ in shape (or a needed map is
/// missing, as for [`synthesize`](crate::synthesis::synthesize)).
pub fn confidence(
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
pub fn confidence_terms(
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
        let alpha = self.views.alpha;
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
                        (Some(l), Some(r)) => (1.0 - alpha) * l + alpha * r,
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
    crate::synthesis::max_filter_3x3(&sanitised)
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
/// (strictly above the threshold; ties at it are dropped). Values are non-negative.
///
/// The threshold is found exactly: a histogram of the values' bit patterns (monotonic for
/// non-negative floats) narrows the candidates to those at or above the bin that holds it,
/// then `select_nth_unstable_by(total_cmp)` picks it among them. No sort.
pub(crate) fn keep_largest(values: &mut [f32], fraction: f32) {
    let quota = ((f64::from(fraction) * values.len() as f64).floor() as usize).min(values.len());
    let nonzero = values.par_iter().filter(|&&v| v != 0.0).count();
    if nonzero <= quota {
        return;
    }
    let bin = |v: f32| (v.to_bits() >> BIN_SHIFT) as usize;
    let histogram = values
        .par_chunks(1 << 16)
        .fold(
            || vec![0usize; BINS],
            |mut histogram, chunk| {
                for &v in chunk {
                    histogram[bin(v)] += 1;
                }
                histogram
            },
        )
        .reduce(
            || vec![0usize; BINS],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(a, b)| *a += b);
                a
            },
        );
    // The bin holding the (quota+1)-th largest value, scanning from the top.
    let mut above = 0;
    let mut threshold_bin = 0;
    for (index, &count) in histogram.iter().enumerate().rev() {
        above += count;
        if above > quota {
            threshold_bin = index;
            break;
        }
    }
    let mut candidates: Vec<f32> = values.iter().copied().filter(|&v| bin(v) >= threshold_bin).collect();
    let rank = candidates.len() - quota - 1;
    let (_, &mut threshold, _) = candidates.select_nth_unstable_by(rank, f32::total_cmp);
    values.par_iter_mut().for_each(|v| {
        if v.total_cmp(&threshold).is_le() {
            *v = 0.0;
        }
    });
}

/// Bits dropped from an `f32` bit pattern to get its histogram bin (sign, exponent and the
/// top 7 mantissa bits remain: bins under 1% wide).
const BIN_SHIFT: u32 = 16;
/// Number of histogram bins.
const BINS: usize = 1 << (32 - BIN_SHIFT);

/// Divides by the largest finite value so the map lies in [0, 1]; `+∞` becomes 1.
fn normalise_by_max(values: &mut [f32]) {
    let scale = reciprocal_of_max(values);
    values.par_iter_mut().for_each(|v| {
        *v = if v.is_finite() { *v * scale } else { 1.0 };
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_largest_is_strict_at_ties_and_skips_small_maps() {
        let mut values = vec![0.0, 5.0, 3.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        keep_largest(&mut values, 0.2); // quota 2; threshold = 3 (third largest): keep only 5.
        assert_eq!(values, [0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut few = vec![0.0, 2.0, 0.0, 0.0, 0.0];
        keep_largest(&mut few, 0.2); // one non-zero, quota 1: unchanged.
        assert_eq!(few, [0.0, 2.0, 0.0, 0.0, 0.0]);
        let mut none = vec![1.0, 2.0];
        keep_largest(&mut none, 0.0);
        assert_eq!(none, [0.0, 0.0]);
    }

    #[test]
    fn normalise_maps_infinity_to_one_and_keeps_zero() {
        let mut values = vec![0.0, 2.0, 4.0, f32::INFINITY];
        normalise_by_max(&mut values);
        assert_eq!(values, [0.0, 0.5, 1.0, 1.0]);
        let mut zero = vec![0.0; 3];
        normalise_by_max(&mut zero);
        assert_eq!(zero, [0.0; 3]);
    }

    #[test]
    fn detection_names_round_trip() {
        for detection in Detection::ALL {
            assert_eq!(Detection::from_name(detection.name()).unwrap(), detection);
        }
        assert!(Detection::from_name("x").unwrap_err().to_string().contains("`detection`"));
        let bad = ConfidenceParams { max_fraction: 1.5, ..ConfidenceParams::DEFAULT };
        assert!(bad.validate().unwrap_err().to_string().contains("`max_fraction`"));
    }
}
