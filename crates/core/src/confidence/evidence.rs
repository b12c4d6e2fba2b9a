//! The per-pixel evidence, in one pass over bands of rows.
//!
//! Each worker keeps the channel means of three consecutive rows of each image, computes a
//! pair of measures per row from them (the intensity and its 5-point Laplacian, or the two
//! central-difference gradients), and samples both originals' pairs through the backward
//! maps: each view's taps are computed once per pixel and applied to both measures at once
//! (the pairs are stored interleaved, in rows padded so that clamped taps need no test).
//! Then the blended differences (and, for consistent detection, the left/right terms) are
//! written out, with the maxima and histograms the later stages need.

use rayon::prelude::*;

use super::select::Histogram;
use crate::image::{Image, Plane};
use crate::synthesis::{SynthesisMode, cubic_weights};

/// Rows per parallel task.
const BAND_ROWS: usize = 32;

/// The inputs of the stage, checked against each other.
#[derive(Clone, Copy)]
pub(super) struct Sources<'a> {
    pub(super) synthesized: &'a Image,
    pub(super) left: &'a Image,
    pub(super) right: &'a Image,
    pub(super) left_map: Option<&'a Plane>,
    pub(super) right_map: Option<&'a Plane>,
    pub(super) alpha: f32,
    pub(super) mode: SynthesisMode,
}

/// The two measures compared per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Measures {
    /// The intensity and its 5-point Laplacian.
    IntensityLaplacian,
    /// The x and y central-difference gradients.
    Gradient,
}

/// The blended differences of both measures, and the consistency terms when asked for.
pub(super) struct Evidence {
    /// Blended difference of the first measure (intensity, or x gradient), row-major.
    pub(super) first: Vec<f32>,
    /// Blended difference of the second measure (Laplacian, or y gradient), row-major.
    pub(super) second: Vec<f32>,
    /// Largest finite value of `first` (0 when none is positive).
    pub(super) first_max: f32,
    /// Largest finite value of `second` (0 when none is positive).
    pub(super) second_max: f32,
    /// Whether every value of `second` is finite.
    pub(super) second_finite: bool,
    /// The terms of consistent detection, when asked for.
    pub(super) consistency: Option<Consistency>,
}

/// The per-pixel terms of consistent detection (of the intensity/Laplacian measures).
pub(super) struct Consistency {
    /// `|I_l − I_r|` where both views see the pixel, NaN elsewhere.
    pub(super) disagreement: Vec<f32>,
    /// The smaller of the Laplacian differences to each valid view (0 for none).
    pub(super) lap_difference: Vec<f32>,
    /// The smaller absolute Laplacian of the valid views (0 for none).
    pub(super) texture: Vec<f32>,
    /// Histogram of the disagreements that are not NaN.
    pub(super) disagreement_histogram: Histogram,
    /// Histogram of all Laplacian differences.
    pub(super) lap_histogram: Histogram,
}

/// Computes the evidence of `measures` (and the consistency terms when `consistency`).
pub(super) fn evidence(sources: &Sources, measures: Measures, consistency: bool) -> Evidence {
    match sources.mode {
        SynthesisMode::Paper => evidence_with::<2>(sources, measures, consistency),
        SynthesisMode::Enhanced => evidence_with::<4>(sources, measures, consistency),
    }
}

/// One band's output rows.
struct Band<'a> {
    first_row: usize,
    first: &'a mut [f32],
    second: &'a mut [f32],
    disagreement: &'a mut [f32],
    lap_difference: &'a mut [f32],
    texture: &'a mut [f32],
}

/// What a worker accumulates over its bands.
struct Summary {
    first_max: f32,
    second_max: f32,
    second_finite: bool,
    histograms: Option<(Histogram, Histogram)>,
}

impl Summary {
    fn new(consistency: bool) -> Self {
        Self {
            first_max: 0.0,
            second_max: 0.0,
            second_finite: true,
            histograms: consistency.then(|| (Histogram::new(), Histogram::new())),
        }
    }

    fn merge(mut self, other: Self) -> Self {
        self.first_max = self.first_max.max(other.first_max);
        self.second_max = self.second_max.max(other.second_max);
        self.second_finite &= other.second_finite;
        if let (Some(a), Some(b)) = (&mut self.histograms, other.histograms) {
            a.0.add(&b.0);
            a.1.add(&b.1);
        }
        self
    }
}

fn evidence_with<const N: usize>(sources: &Sources, measures: Measures, consistency: bool) -> Evidence {
    let (width, height) = sources.left.size();
    let pixels = width * height;
    let consistency_len = if consistency { pixels } else { 0 };
    let mut first = vec![0.0; pixels];
    let mut second = vec![0.0; pixels];
    let mut disagreement = vec![0.0; consistency_len];
    let mut lap_difference = vec![0.0; consistency_len];
    let mut texture = vec![0.0; consistency_len];
    let band_len = BAND_ROWS * width;
    let mut bands: Vec<Band> = first
        .chunks_mut(band_len)
        .zip(second.chunks_mut(band_len))
        .enumerate()
        .map(|(index, (first, second))| Band {
            first_row: index * BAND_ROWS,
            first,
            second,
            disagreement: &mut [],
            lap_difference: &mut [],
            texture: &mut [],
        })
        .collect();
    if consistency {
        let terms = disagreement
            .chunks_mut(band_len)
            .zip(lap_difference.chunks_mut(band_len))
            .zip(texture.chunks_mut(band_len));
        for (band, ((d, l), t)) in bands.iter_mut().zip(terms) {
            (band.disagreement, band.lap_difference, band.texture) = (d, l, t);
        }
    }
    let summary = bands
        .into_par_iter()
        .with_min_len(2)
        .fold(
            || (Worker::<N>::new(sources, measures), Summary::new(consistency)),
            |(mut worker, mut summary), band| {
                worker.band(band, &mut summary);
                (worker, summary)
            },
        )
        .map(|(_, summary)| summary)
        .reduce(|| Summary::new(consistency), Summary::merge);
    let consistency = summary.histograms.map(|(disagreement_histogram, lap_histogram)| Consistency {
        disagreement,
        lap_difference,
        texture,
        disagreement_histogram,
        lap_histogram,
    });
    Evidence {
        first,
        second,
        first_max: summary.first_max,
        second_max: summary.second_max,
        second_finite: summary.second_finite,
        consistency,
    }
}

/// One view's samples of a row: both measures and whether the view sees the pixel.
struct Sampled {
    first: Vec<f32>,
    second: Vec<f32>,
    valid: Vec<bool>,
}

impl Sampled {
    fn new(width: usize) -> Self {
        Self { first: vec![0.0; width], second: vec![0.0; width], valid: vec![false; width] }
    }
}

/// A worker's scratch rows, reused across its bands.
struct Worker<'a, const N: usize> {
    sources: &'a Sources<'a>,
    measures: Measures,
    /// Channel means of rows `y − 1`, `y`, `y + 1` (clamped) of the synthesized, left and
    /// right images.
    means: [[Vec<f32>; 3]; 3],
    /// The synthesized view's measures at row `y`.
    synthesized: [Vec<f32>; 2],
    /// The originals' measures at row `y`, interleaved and padded (see [`pad_pairs`]).
    padded: [Vec<[f32; 2]>; 2],
    left: Sampled,
    right: Sampled,
}

impl<'a, const N: usize> Worker<'a, N> {
    fn new(sources: &'a Sources<'a>, measures: Measures) -> Self {
        let width = sources.left.width();
        let row = || vec![0.0; width];
        Self {
            sources,
            measures,
            means: std::array::from_fn(|_| std::array::from_fn(|_| row())),
            synthesized: [row(), row()],
            padded: [vec![[0.0; 2]; width + 3], vec![[0.0; 2]; width + 3]],
            left: Sampled::new(width),
            right: Sampled::new(width),
        }
    }

    fn band(&mut self, band: Band, summary: &mut Summary) {
        let (width, height) = self.sources.left.size();
        let images = [self.sources.synthesized, self.sources.left, self.sources.right];
        let start = band.first_row;
        let rows = band.first.len() / width;
        for (image, means) in images.iter().zip(&mut self.means) {
            channel_mean(image, start.saturating_sub(1), &mut means[0]);
            channel_mean(image, start, &mut means[1]);
        }
        for index in 0..rows {
            let y = start + index;
            for (image, means) in images.iter().zip(&mut self.means) {
                if index > 0 {
                    means.rotate_left(1);
                }
                channel_mean(image, (y + 1).min(height - 1), &mut means[2]);
            }
            self.sample(y);
            let range = index * width..(index + 1) * width;
            let alpha = self.sources.alpha;
            let [value, measure] = &self.synthesized;
            let (first, second) = (&mut band.first[range.clone()], &mut band.second[range.clone()]);
            blend_row(
                alpha,
                value,
                &self.left.first,
                &self.right.first,
                &self.left.valid,
                &self.right.valid,
                first,
            );
            blend_row(
                alpha,
                measure,
                &self.left.second,
                &self.right.second,
                &self.left.valid,
                &self.right.valid,
                second,
            );
            summary.first_max = summary.first_max.max(finite_max(first));
            let (max, finite) = finite_max_and_all_finite(second);
            summary.second_max = summary.second_max.max(max);
            summary.second_finite &= finite;
            if let Some((disagreement_histogram, lap_histogram)) = &mut summary.histograms {
                let (d, l, t) = (
                    &mut band.disagreement[range.clone()],
                    &mut band.lap_difference[range.clone()],
                    &mut band.texture[range],
                );
                consistency_row(measure, &self.left, &self.right, d, l, t);
                disagreement_histogram.count(d.iter().copied().filter(|v| !v.is_nan()));
                lap_histogram.count(l.iter().copied());
            }
        }
    }

    /// The measures of row `y` of the three images, and both views sampled through the maps.
    fn sample(&mut self, y: usize) {
        let [synthesized, left, right] = &self.means;
        let [first, second] = &mut self.synthesized;
        measure_row(self.measures, synthesized, |x, a, b| {
            first[x] = a;
            second[x] = b;
        });
        for (means, padded) in [left, right].into_iter().zip(&mut self.padded) {
            measure_row(self.measures, means, |x, a, b| padded[x + 1] = [a, b]);
            let last = padded.len() - 4;
            padded[0] = padded[1];
            padded[last + 2] = padded[last + 1];
            padded[last + 3] = padded[last + 1];
        }
        let maps = [self.sources.left_map, self.sources.right_map];
        for ((map, padded), sampled) in maps.iter().zip(&self.padded).zip([&mut self.left, &mut self.right]) {
            match map {
                Some(map) => sample_row::<N>(map.row(y), padded, sampled),
                None => sampled.valid.fill(false),
            }
        }
    }
}

/// The mean of row `y` of an image's channels, into `out`.
fn channel_mean(image: &Image, y: usize, out: &mut [f32]) {
    let scale = 1.0 / image.channels() as f32;
    out.fill(0.0);
    for plane in image.planes() {
        for (out, &value) in out.iter_mut().zip(plane.row(y)) {
            *out += value;
        }
    }
    for out in out.iter_mut() {
        *out *= scale;
    }
}

/// Calls `put(x, first, second)` with both measures at each pixel of the middle row of
/// `rows` (rows `y − 1`, `y`, `y + 1`; borders replicated).
fn measure_row(measures: Measures, rows: &[Vec<f32>; 3], mut put: impl FnMut(usize, f32, f32)) {
    let [north, centre, south] = rows;
    let last = centre.len() - 1;
    for x in 0..centre.len() {
        let west = centre[x.saturating_sub(1)];
        let east = centre[(x + 1).min(last)];
        match measures {
            Measures::IntensityLaplacian => {
                put(x, centre[x], west + east + north[x] + south[x] - 4.0 * centre[x]);
            }
            Measures::Gradient => put(x, 0.5 * (east - west), 0.5 * (south[x] - north[x])),
        }
    }
}

/// Samples a row's measure pairs at each pixel's backward-map coordinate: linear for
/// `N = 2`, Keys cubic for `N = 4`, exactly as synthesis does. `padded` holds the row with
/// one pixel replicated on the left and two on the right, so the `N` taps at `base` are
/// `padded[base + 2 − N/2..]`: the clamped indices without a test.
fn sample_row<const N: usize>(map: &[f32], padded: &[[f32; 2]], out: &mut Sampled) {
    let last = padded.len() - 4;
    let offset = 2 - N / 2;
    let rows = out.first.iter_mut().zip(out.second.iter_mut()).zip(out.valid.iter_mut());
    for (&s, ((first, second), valid)) in map.iter().zip(rows) {
        *valid = s.is_finite();
        if !*valid {
            continue;
        }
        let s = s.clamp(0.0, last as f32);
        let base = s as usize;
        let weights = tap_weights::<N>(s - base as f32);
        let taps = &padded[base + offset..base + offset + N];
        let (mut a, mut b) = (0.0, 0.0);
        for (weight, tap) in weights.iter().zip(taps) {
            a += weight * tap[0];
            b += weight * tap[1];
        }
        *first = a;
        *second = b;
    }
}

/// Weights of the `N` taps at fraction `t`: linear or Keys cubic.
#[inline]
fn tap_weights<const N: usize>(t: f32) -> [f32; N] {
    let mut weights = [0.0; N];
    if N == 2 {
        weights[0] = 1.0 - t;
        weights[1] = t;
    } else {
        weights.copy_from_slice(&cubic_weights(t)[..N]);
    }
    weights
}

/// The blended absolute difference of the synthesized `value` with each valid view's sample.
fn blend_row(
    alpha: f32,
    value: &[f32],
    left: &[f32],
    right: &[f32],
    left_valid: &[bool],
    right_valid: &[bool],
    out: &mut [f32],
) {
    let n = out.len();
    let (value, left, right, left_valid, right_valid) =
        (&value[..n], &left[..n], &right[..n], &left_valid[..n], &right_valid[..n]);
    for x in 0..n {
        let l = (value[x] - left[x]).abs();
        let r = (value[x] - right[x]).abs();
        out[x] = match (left_valid[x], right_valid[x]) {
            (true, true) => (1.0 - alpha) * l + alpha * r,
            (true, false) => l,
            (false, true) => r,
            (false, false) => 0.0,
        };
    }
}

/// Consistent detection's terms of one row: the left/right disagreement where both views
/// see the pixel (NaN elsewhere), the smaller Laplacian difference to a valid view, and the
/// smaller absolute Laplacian of the valid views (texture energy).
fn consistency_row(
    lap: &[f32],
    left: &Sampled,
    right: &Sampled,
    disagreement: &mut [f32],
    lap_difference: &mut [f32],
    texture: &mut [f32],
) {
    let n = lap.len();
    let (a0, a1, av) = (&left.first[..n], &left.second[..n], &left.valid[..n]);
    let (b0, b1, bv) = (&right.first[..n], &right.second[..n], &right.valid[..n]);
    let (disagreement, lap_difference, texture) =
        (&mut disagreement[..n], &mut lap_difference[..n], &mut texture[..n]);
    for x in 0..n {
        let l = (lap[x] - a1[x]).abs();
        let r = (lap[x] - b1[x]).abs();
        let (d, difference, energy) = match (av[x], bv[x]) {
            (true, true) => ((a0[x] - b0[x]).abs(), l.min(r), a1[x].abs().min(b1[x].abs())),
            (true, false) => (f32::NAN, l, a1[x].abs()),
            (false, true) => (f32::NAN, r, b1[x].abs()),
            (false, false) => (f32::NAN, 0.0, 0.0),
        };
        disagreement[x] = d;
        lap_difference[x] = difference;
        texture[x] = energy;
    }
}

/// The largest finite value (0 when none is positive).
fn finite_max(values: &[f32]) -> f32 {
    values.iter().fold(0.0, |max: f32, &v| if v.is_finite() { max.max(v) } else { max })
}

/// The largest finite value (0 when none is positive) and whether all values are finite.
fn finite_max_and_all_finite(values: &[f32]) -> (f32, bool) {
    let finite = values.iter().all(|v| v.is_finite());
    (finite_max(values), finite)
}
