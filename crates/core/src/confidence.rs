//! Stage 3: confidence (artifact map). Compares intensity, gradient and Laplacian of the
//! synthesized view with the originals seen through the same backward maps.
//!
//! For each measure, the synthesized view's value at a pixel is compared with the left and
//! right originals' values sampled along x at the pixel's backward-map coordinates, as
//! synthesis samples them, with the row sampler the two share ([`sampling`](crate::sampling):
//! linear, or Keys cubic for maps built in enhanced mode): absolute difference, blended by
//! `1 − α` and `α` where both views see the pixel, the one valid term where one does, 0 in
//! holes. Gradients are central differences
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
//! `max_fraction` of the pixels are non-zero: an exact selection of the threshold (the
//! value `select_nth_unstable_by(total_cmp)` would pick; no sort), values strictly above it
//! survive, so ties at the threshold are all dropped and the fraction is never exceeded;
//! selection is skipped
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
//!
//! **Implementation.** One parallel pass over bands of rows computes every per-pixel term
//! (`evidence`); the medians and the selection threshold are exact order statistics found
//! from histograms of the values' bit patterns (`select`), never by sorting. For
//! consistent detection that pass keeps only histograms and the few pixels that can be
//! marked whatever the noise levels (the views disagree, and the Laplacian difference
//! exceeds [`TEXTURE_RATIO`] × the local texture energy); the median's histogram bin bounds
//! each noise level, which decides almost every such pixel, and only when one lies within
//! those bounds does a second pass collect the bins' members for the exact medians. The
//! paper's product is computed only at the pixels kept. A slow, direct implementation of
//! the same definitions is kept for the tests (`reference`).

mod evidence;
mod select;

#[cfg(test)]
mod reference;
#[cfg(test)]
mod tests;

use rayon::prelude::*;

use self::evidence::{Candidate, Measures, Sources, Task, evidence};
use self::select::{Histogram, NoiseLevel, nth_smallest, quota};
use crate::backward_map::BackwardMaps;
use crate::error::Result;
use crate::image::{Image, Plane, written};
use crate::param::ParamRange;
use crate::sampling::Views;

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
        crate::param::choice("detection", Self::ALL, Self::name, name)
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
        Self::MAX_FRACTION.check_f32(self.max_fraction)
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
    written(|map| confidence_into(map, synthesized, left, right, maps, params))
}

/// [`confidence`] into `map`, reusing its buffer when it has the frame's size (a sequence
/// allocates it once; see [`Plane::reshape`]). Every sample is written; on error `map` is
/// unchanged.
pub fn confidence_into(
    map: &mut Plane,
    synthesized: &Image,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    params: &ConfidenceParams,
) -> Result<()> {
    confidence_listed_into(map, synthesized, left, right, maps, params, &mut Vec::new()).map(|_| ())
}

/// [`confidence_into`], also listing the map's non-zero samples when the detection knows
/// them without a scan: returns `true` when `nonzero` then holds the row-major indices of
/// every non-zero sample, increasing (consistent detection), `false` when it is left empty.
pub(crate) fn confidence_listed_into(
    map: &mut Plane,
    synthesized: &Image,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
    params: &ConfidenceParams,
    nonzero: &mut Vec<u32>,
) -> Result<bool> {
    params.validate()?;
    let sources = sources(synthesized, left, right, maps)?;
    let (width, height) = left.size();
    map.reshape(width, height);
    nonzero.clear();
    Ok(match params.detection {
        Detection::Paper => {
            paper_map(&sources, params.max_fraction, map);
            false
        }
        Detection::Consistent => consistent_map(&sources, params.max_fraction, false, map, nonzero),
    })
}

/// The intensity, gradient and Laplacian differences, for inspection.
pub fn confidence_terms(
    synthesized: &Image,
    left: &Image,
    right: &Image,
    maps: &BackwardMaps,
) -> Result<ConfidenceTerms> {
    let sources = sources(synthesized, left, right, maps)?;
    let (width, height) = left.size();
    let plane = |data| Plane::from_vec(width, height, data).expect("one value per pixel");
    let terms = evidence(&sources, Task::Terms(Measures::IntensityLaplacian), Vec::new());
    let gradients = evidence(&sources, Task::Terms(Measures::Gradient), Vec::new());
    let gradient = gradients.first.iter().zip(&gradients.second).map(|(x, y)| x + y).collect();
    Ok(ConfidenceTerms {
        intensity: plane(terms.first),
        gradient: plane(gradient),
        laplacian: plane(terms.second),
    })
}

/// Checks the inputs against each other (the maps as synthesis does).
fn sources<'a>(
    synthesized: &'a Image,
    left: &'a Image,
    right: &'a Image,
    maps: &'a BackwardMaps,
) -> Result<Sources<'a>> {
    let views = Views::new(left, right, maps)?;
    left.expect_same_shape("synthesized image", synthesized)?;
    Ok(Sources {
        synthesized,
        left,
        right,
        left_map: views.left_map,
        right_map: views.right_map,
        alpha: views.alpha,
        mode: maps.mode,
    })
}

/// The paper's map into `map` (of the views' size): `dilate₃ₓ₃(Laplacian difference) ×
/// intensity difference` (each factor divided by its maximum), the largest `fraction` kept,
/// divided by its maximum.
fn paper_map(sources: &Sources, fraction: f32, map: &mut Plane) {
    let (width, height) = map.size();
    // The intensity differences are computed into the map's buffer, then turned into scores.
    let buffer = std::mem::take(map).into_vec();
    let evidence = evidence(sources, Task::Paper, buffer);
    let laplacian_scale = reciprocal(evidence.laplacian_max);
    let intensity_scale = reciprocal(evidence.intensity_max);
    let (mut score, laplacian) = (evidence.first, evidence.second);
    let chunk = 1 << 16;
    let summary = score
        .par_chunks_mut(chunk)
        .zip(laplacian.par_chunks(chunk))
        .fold(ScoreSummary::new, |mut summary, (score, laplacian)| {
            for (value, &lap) in score.iter_mut().zip(laplacian) {
                *value = product(lap, laplacian_scale, *value, intensity_scale);
            }
            summary.add(score);
            summary
        })
        .reduce(ScoreSummary::new, ScoreSummary::merge);
    let quota = quota(fraction, score.len());
    // Zeros (not in the histogram) hold the lowest ranks: scores are non-negative.
    let threshold = (summary.nonzero > quota)
        .then(|| nth_smallest(&score, |v| v != 0.0, &summary.histogram, summary.nonzero - quota - 1));
    let scale = match threshold {
        Some(threshold) if summary.finite_max.total_cmp(&threshold).is_le() => 0.0,
        _ => reciprocal(summary.finite_max),
    };
    score.par_iter_mut().for_each(|value| {
        let kept = threshold.is_none_or(|threshold| value.total_cmp(&threshold).is_gt());
        *value = normalised(if kept { *value } else { 0.0 }, scale);
    });
    *map = Plane::from_vec(width, height, score).expect("one value per pixel");
}

/// The histogram of the non-zero values of a score map, their count and its largest finite
/// value.
struct ScoreSummary {
    histogram: Histogram,
    nonzero: usize,
    finite_max: f32,
}

impl ScoreSummary {
    fn new() -> Self {
        Self { histogram: Histogram::new(), nonzero: 0, finite_max: 0.0 }
    }

    fn add(&mut self, values: &[f32]) {
        self.histogram.count(values.iter().copied().filter(|&v| v != 0.0));
        self.nonzero += values.iter().filter(|&&v| v != 0.0).count();
        self.finite_max = self.finite_max.max(evidence::finite_max(values));
    }

    fn merge(mut self, other: Self) -> Self {
        self.histogram.add(&other.histogram);
        self.nonzero += other.nonzero;
        self.finite_max = self.finite_max.max(other.finite_max);
        self
    }
}

/// Consistent detection: the paper's map only at the pixels with real evidence (see the
/// module docs), then the same cap and normalisation. `exact_levels` looks the exact noise
/// levels up even when their ranges decide every pixel (the tests compare both ways). The
/// map is written into `map` (of the views' size). Returns whether its background (the
/// samples not kept) is zero: the indices of its non-zero samples, increasing, are then
/// appended to `nonzero` (left unchanged otherwise).
fn consistent_map(
    sources: &Sources,
    fraction: f32,
    exact_levels: bool,
    map: &mut Plane,
    nonzero: &mut Vec<u32>,
) -> bool {
    let (width, height) = sources.left.size();
    let evidence = evidence(sources, Task::Consistent, Vec::new());
    let (disagreement_histogram, lap_histogram) = evidence.histograms.as_ref().expect("consistent task");
    let mut levels = [NoiseLevel::new(disagreement_histogram), NoiseLevel::new(lap_histogram)];
    let decided = if exact_levels { None } else { marked(&evidence.candidates, &levels) };
    let marked = match decided {
        Some(marked) => marked,
        None => {
            let [disagreement_bin, lap_bin] = levels.map(|level| level.bin().unwrap_or(usize::MAX));
            let mut collected =
                self::evidence::evidence(sources, Task::Collect { disagreement_bin, lap_bin }, Vec::new())
                    .collected;
            levels[0].resolve(&mut collected.0);
            levels[1].resolve(&mut collected.1);
            marked(&evidence.candidates, &levels).expect("exact noise levels decide every pixel")
        }
    };
    let kept = without_small_components(marked, width, height, MIN_COMPONENT);
    let laplacian_scale = reciprocal(evidence.laplacian_max);
    let intensity_scale = reciprocal(evidence.intensity_max);
    let scores: Vec<(usize, f32)> = kept
        .into_iter()
        .map(|c| (c.index, product(c.laplacian, laplacian_scale, c.intensity, intensity_scale)))
        .filter(|&(_, score)| score != 0.0)
        .collect();
    let quota = quota(fraction, width * height);
    let threshold = (scores.len() > quota).then(|| {
        let mut values: Vec<f32> = scores.iter().map(|&(_, score)| score).collect();
        let rank = values.len() - quota - 1;
        *values.select_nth_unstable_by(rank, f32::total_cmp).1
    });
    let survives = |score: f32| threshold.is_none_or(|threshold| score.total_cmp(&threshold).is_gt());
    let finite_max = scores
        .iter()
        .map(|&(_, score)| score)
        .filter(|&score| score.is_finite() && survives(score))
        .fold(0.0, f32::max);
    let scale = reciprocal(finite_max);
    let background = normalised(0.0, scale);
    // A reused map holds the last frame's background almost everywhere: reading a chunk is
    // cheaper than writing it, so only chunks holding another value are written.
    let background_bits = background.to_bits();
    map.data_mut().par_chunks_mut(1 << 14).for_each(|chunk| {
        if chunk.iter().fold(0, |differs, value| differs | (value.to_bits() ^ background_bits)) != 0 {
            chunk.fill(background);
        }
    });
    let map = map.data_mut();
    // The scores are in increasing index order (that of the candidates).
    let listed = background == 0.0;
    for (index, score) in scores {
        if survives(score) {
            let value = normalised(score, scale);
            map[index] = value;
            if listed && value != 0.0 {
                nonzero.push(index as u32);
            }
        }
    }
    listed
}

/// The candidates consistent detection marks: the disagreement exceeds
/// [`DISAGREEMENT_SIGMAS`] × its noise level and the Laplacian difference exceeds
/// [`TEXTURE_RATIO`] × (the local texture energy + its noise level). `None` when a
/// candidate's mark depends on where within their ranges the noise levels lie.
fn marked(candidates: &[Candidate], levels: &[NoiseLevel; 2]) -> Option<Vec<Candidate>> {
    let [sigma, lap_sigma] = levels;
    let mut marked = Vec::new();
    for candidate in candidates {
        // Both conditions weaken as the noise levels grow (float rounding is monotonic).
        let disagrees = |sigma: f32| candidate.disagreement > DISAGREEMENT_SIGMAS * sigma;
        let exceeds = |sigma: f32| candidate.lap_difference > TEXTURE_RATIO * (candidate.texture + sigma);
        if !disagrees(sigma.low) || !exceeds(lap_sigma.low) {
            continue;
        }
        if !disagrees(sigma.high) || !exceeds(lap_sigma.high) {
            return None;
        }
        marked.push(*candidate);
    }
    Some(marked)
}

/// `marked` (row-major, increasing indices) without the 8-connected groups smaller than
/// `min_size`. The marks are few: neighbours are looked up in the sorted list, so no plane of
/// the image's size is allocated.
fn without_small_components(
    marked: Vec<Candidate>,
    width: usize,
    height: usize,
    min_size: usize,
) -> Vec<Candidate> {
    const MARKED: u8 = 1;
    const SEEN: u8 = 2;
    const REMOVED: u8 = 3;
    debug_assert!(marked.windows(2).all(|pair| pair[0].index < pair[1].index), "increasing indices");
    let position = |index: usize| marked.binary_search_by_key(&index, |candidate| candidate.index).ok();
    let mut state = vec![MARKED; marked.len()];
    let mut stack = Vec::new();
    let mut component = Vec::new();
    for start in 0..marked.len() {
        if state[start] != MARKED {
            continue;
        }
        state[start] = SEEN;
        stack.push(start);
        component.clear();
        while let Some(k) = stack.pop() {
            component.push(k);
            let index = marked[k].index;
            let (x, y) = (index % width, index / width);
            for ny in y.saturating_sub(1)..=(y + 1).min(height - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(width - 1) {
                    if let Some(neighbour) = position(ny * width + nx)
                        && state[neighbour] == MARKED
                    {
                        state[neighbour] = SEEN;
                        stack.push(neighbour);
                    }
                }
            }
        }
        if component.len() < min_size {
            for &k in &component {
                state[k] = REMOVED;
            }
        }
    }
    marked
        .into_iter()
        .zip(state)
        .filter(|&(_, state)| state != REMOVED)
        .map(|(candidate, _)| candidate)
        .collect()
}

/// `1 / max`, or 0 when `max` is not positive.
fn reciprocal(max: f32) -> f32 {
    if max > 0.0 { 1.0 / max } else { 0.0 }
}

/// A value of the final map: divided by the maximum (`scale` is its reciprocal), `+∞` → 1.
#[inline]
fn normalised(value: f32, scale: f32) -> f32 {
    if value.is_finite() { value * scale } else { 1.0 }
}

/// `x / max(x) × y / max(y)` given both reciprocals; a non-finite product is `+∞` (0 when a
/// factor is 0). Every finite factor lies in [0, 1], so the product cannot overflow.
#[inline]
fn product(x: f32, x_scale: f32, y: f32, y_scale: f32) -> f32 {
    let value = (x * x_scale) * (y * y_scale);
    if value.is_finite() {
        value
    } else if x == 0.0 || y == 0.0 {
        0.0
    } else {
        f32::INFINITY
    }
}

/// A non-negative value for a 3×3 maximum: a non-finite one spreads as `+∞`, so its
/// neighbourhood is kept as the worst evidence.
#[inline]
fn sanitised(value: f32) -> f32 {
    if value.is_finite() { value } else { f32::INFINITY }
}

/// The larger of two values that are not NaN (a plain comparison, which vectorises).
#[inline]
fn larger(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}
