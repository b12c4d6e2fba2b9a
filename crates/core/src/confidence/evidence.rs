//! The per-pixel evidence, in one pass over bands of rows.
//!
//! Each worker keeps the channel means of three consecutive rows of each image and the
//! per-pixel terms of three consecutive rows, so Laplacians and 3×3 maxima are computed on
//! the fly. Both originals' measure pairs (the intensity and its 5-point Laplacian, or the
//! two central-difference gradients) are sampled through the backward maps with each view's
//! taps computed once per pixel and applied to both measures by synthesis' own sampler
//! (where the taps of 8 consecutive pixels are consecutive, as along most of a smooth
//! backward map, it applies them 8 pixels at once). A band recomputes the
//! terms of the row above and below it, so no pass needs another band's results.
//!
//! What a pass keeps depends on its [`Task`]: full planes of the terms, the paper's two
//! factors, or — for consistent detection — only histograms, maxima and the few pixels that
//! can be marked at all.

use rayon::prelude::*;

use super::select::{Histogram, key};
use super::{TEXTURE_RATIO, larger, sanitised};
use crate::backward_map::{SynthesisMode, blend_weights};
use crate::image::{Image, Plane};
use crate::sampling::{RowTaps, sample_row_taps};

/// Bands per thread: bands of equal size (so no thread waits on a short last band), a few
/// per thread for work stealing, each large enough that its recomputed halo rows stay few.
const BANDS_PER_THREAD: usize = 3;

/// Rows per parallel task for an image of `height` rows.
fn band_rows(height: usize) -> usize {
    let bands = rayon::current_num_threads().max(1) * BANDS_PER_THREAD;
    height.div_ceil(bands).max(16)
}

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

/// What a pass computes and keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Task {
    /// Full planes of both blended differences.
    Terms(Measures),
    /// Full planes of the intensity difference and the 3×3 maximum of the Laplacian difference.
    Paper,
    /// Histograms of the disagreement and the Laplacian difference, and the [`Candidate`]s.
    Consistent,
    /// The disagreements and Laplacian differences whose histogram bins are these
    /// (as [`key`]s), for exact medians.
    Collect { disagreement_bin: usize, lap_bin: usize },
}

/// A pixel consistent detection may mark, whatever the noise levels turn out to be: the
/// views disagree (`disagreement > 0`) and the Laplacian difference exceeds
/// [`TEXTURE_RATIO`] × the 3×3 maximum of the texture energy.
#[derive(Debug, Clone, Copy)]
pub(super) struct Candidate {
    pub(super) index: usize,
    pub(super) disagreement: f32,
    pub(super) lap_difference: f32,
    /// 3×3 maximum of the texture energy.
    pub(super) texture: f32,
    /// 3×3 maximum of the blended Laplacian difference.
    pub(super) laplacian: f32,
    /// Blended intensity difference.
    pub(super) intensity: f32,
}

/// The results of a pass.
#[derive(Default)]
pub(super) struct Evidence {
    /// [`Task::Terms`]: the first measure's blended difference; [`Task::Paper`]: the
    /// intensity difference. Row-major; empty for the other tasks.
    pub(super) first: Vec<f32>,
    /// [`Task::Terms`]: the second measure's blended difference; [`Task::Paper`]: the 3×3
    /// maximum of the Laplacian difference. Row-major; empty for the other tasks.
    pub(super) second: Vec<f32>,
    /// Largest finite intensity difference (0 when none is positive).
    pub(super) intensity_max: f32,
    /// Largest finite value of the 3×3 maximum of the Laplacian difference.
    pub(super) laplacian_max: f32,
    /// [`Task::Consistent`]: histograms of the disagreements that are not NaN, and of all
    /// Laplacian differences.
    pub(super) histograms: Option<(Histogram, Histogram)>,
    /// [`Task::Consistent`]: the candidates, row-major.
    pub(super) candidates: Vec<Candidate>,
    /// [`Task::Collect`]: keys of the disagreements and Laplacian differences in the bins.
    pub(super) collected: (Vec<u32>, Vec<u32>),
}

impl Evidence {
    fn new(task: Task) -> Self {
        let histograms = (task == Task::Consistent).then(|| (Histogram::new(), Histogram::new()));
        Self { histograms, ..Self::default() }
    }

    fn merge(mut self, other: Self) -> Self {
        self.intensity_max = self.intensity_max.max(other.intensity_max);
        self.laplacian_max = self.laplacian_max.max(other.laplacian_max);
        if let (Some(a), Some(b)) = (&mut self.histograms, &other.histograms) {
            a.0.add(&b.0);
            a.1.add(&b.1);
        }
        self.candidates.extend(other.candidates);
        self.collected.0.extend(other.collected.0);
        self.collected.1.extend(other.collected.1);
        self
    }
}

/// Runs one pass. `first` is a buffer for [`Evidence::first`], reused when the task needs
/// full planes (its contents do not matter).
pub(super) fn evidence(sources: &Sources, task: Task, first: Vec<f32>) -> Evidence {
    match sources.mode {
        SynthesisMode::Paper => evidence_with::<2>(sources, task, first),
        SynthesisMode::Enhanced => evidence_with::<4>(sources, task, first),
    }
}

/// One band: its first row, its number of rows and its rows of the full-plane outputs.
struct Band<'a> {
    first_row: usize,
    rows: usize,
    first: &'a mut [f32],
    second: &'a mut [f32],
}

fn evidence_with<const N: usize>(sources: &Sources, task: Task, mut first: Vec<f32>) -> Evidence {
    let (width, height) = sources.left.size();
    let planes = matches!(task, Task::Terms(_) | Task::Paper);
    let plane_len = if planes { width * height } else { 0 };
    first.resize(plane_len, 0.0);
    let mut second = vec![0.0; plane_len];
    let band_rows = band_rows(height);
    let band_len = if planes { band_rows * width } else { 0 };
    let mut first_chunks = first.chunks_mut(band_len.max(1));
    let mut second_chunks = second.chunks_mut(band_len.max(1));
    let bands: Vec<Band> = (0..height)
        .step_by(band_rows)
        .map(|first_row| Band {
            first_row,
            rows: band_rows.min(height - first_row),
            first: if planes { first_chunks.next().expect("one chunk per band") } else { &mut [] },
            second: if planes { second_chunks.next().expect("one chunk per band") } else { &mut [] },
        })
        .collect();
    let mut evidence = bands
        .into_par_iter()
        .with_min_len(2)
        .fold(
            || (Worker::<N>::new(sources, task), Evidence::new(task)),
            |(mut worker, mut evidence), band| {
                worker.band(band, &mut evidence);
                (worker, evidence)
            },
        )
        .map(|(_, evidence)| evidence)
        .reduce(|| Evidence::new(task), Evidence::merge);
    evidence.candidates.sort_unstable_by_key(|candidate| candidate.index);
    evidence.first = first;
    evidence.second = second;
    evidence
}

/// One view's samples of a row: both measures and whether the view sees the pixel.
struct Sampled<const N: usize> {
    first: Vec<f32>,
    second: Vec<f32>,
    /// 1 where the view sees the pixel, else 0 (an integer mask, which vectorises).
    valid: Vec<u32>,
    /// The taps of each pixel, as synthesis computes them.
    taps: RowTaps<N>,
}

impl<const N: usize> Sampled<N> {
    fn new(width: usize) -> Self {
        Self {
            first: vec![0.0; width],
            second: vec![0.0; width],
            valid: vec![0; width],
            taps: RowTaps::new(width),
        }
    }
}

/// The per-pixel terms of one row.
struct Terms {
    /// Blended difference of the first measure.
    first: Vec<f32>,
    /// Blended difference of the second measure.
    second: Vec<f32>,
    /// `|I_l − I_r|` where both views see the pixel, NaN elsewhere.
    disagreement: Vec<f32>,
    /// The smaller of the Laplacian differences to each valid view (0 for none).
    lap_difference: Vec<f32>,
    /// The smaller absolute Laplacian of the valid views (0 for none): texture energy.
    texture: Vec<f32>,
}

impl Terms {
    fn new(width: usize, consistency: bool) -> Self {
        let row = |needed: bool| vec![0.0; if needed { width } else { 0 }];
        Self {
            first: row(true),
            second: row(true),
            disagreement: row(consistency),
            lap_difference: row(consistency),
            texture: row(consistency),
        }
    }
}

/// A worker's scratch rows, reused across its bands. Ring buffers hold row `r` in slot
/// `r % 3`.
struct Worker<'a, const N: usize> {
    sources: &'a Sources<'a>,
    task: Task,
    measures: Measures,
    /// Channel means of the synthesized, left and right images.
    means: [[Vec<f32>; 3]; 3],
    terms: [Terms; 3],
    /// The synthesized view's measures of the current row.
    synthesized: [Vec<f32>; 2],
    /// The originals' two measures of the current row.
    measured: [[Vec<f32>; 2]; 2],
    left: Sampled<N>,
    right: Sampled<N>,
    dilated: Vec<f32>,
    dilated_texture: Vec<f32>,
    scratch: Vec<f32>,
}

impl<'a, const N: usize> Worker<'a, N> {
    fn new(sources: &'a Sources<'a>, task: Task) -> Self {
        let width = sources.left.width();
        let row = || vec![0.0; width];
        let measures = match task {
            Task::Terms(measures) => measures,
            _ => Measures::IntensityLaplacian,
        };
        let consistency = matches!(task, Task::Consistent | Task::Collect { .. });
        Self {
            sources,
            task,
            measures,
            means: std::array::from_fn(|_| std::array::from_fn(|_| row())),
            terms: std::array::from_fn(|_| Terms::new(width, consistency)),
            synthesized: [row(), row()],
            measured: std::array::from_fn(|_| std::array::from_fn(|_| row())),
            left: Sampled::new(width),
            right: Sampled::new(width),
            dilated: row(),
            dilated_texture: row(),
            scratch: row(),
        }
    }

    fn band(&mut self, band: Band, evidence: &mut Evidence) {
        let height = self.sources.left.height();
        let last = height - 1;
        let (first_row, end) = (band.first_row, band.first_row + band.rows);
        let mut next_terms = first_row.saturating_sub(1);
        let mut next_mean = next_terms.saturating_sub(1);
        for y in first_row..end {
            while next_terms <= (y + 1).min(last) {
                while next_mean <= (next_terms + 1).min(last) {
                    self.channel_means(next_mean);
                    next_mean += 1;
                }
                self.terms_row(next_terms);
                next_terms += 1;
            }
            let offset = (y - first_row) * self.sources.left.width();
            self.emit(y, offset, &mut *band.first, &mut *band.second, evidence);
        }
    }

    /// Row `y` of the three images' channel means.
    fn channel_means(&mut self, y: usize) {
        let images = [self.sources.synthesized, self.sources.left, self.sources.right];
        for (image, means) in images.iter().zip(&mut self.means) {
            channel_mean(image, y, &mut means[y % 3]);
        }
    }

    /// The per-pixel terms of row `y`.
    fn terms_row(&mut self, y: usize) {
        let last = self.sources.left.height() - 1;
        let slots = [y.saturating_sub(1) % 3, y % 3, (y + 1).min(last) % 3];
        fn rows(means: &[Vec<f32>; 3], slots: [usize; 3]) -> [&[f32]; 3] {
            slots.map(|slot| means[slot].as_slice())
        }
        let [synthesized, left, right] = &self.means;
        let [value, measure] = &mut self.synthesized;
        measure_row(self.measures, rows(synthesized, slots), value, measure);
        for (means, [first, second]) in [left, right].into_iter().zip(&mut self.measured) {
            measure_row(self.measures, rows(means, slots), first, second);
        }
        let maps = [self.sources.left_map, self.sources.right_map];
        for ((map, measured), sampled) in
            maps.iter().zip(&self.measured).zip([&mut self.left, &mut self.right])
        {
            match map {
                Some(map) => sample_row(map.row(y), measured, sampled),
                None => sampled.valid.fill(0),
            }
        }
        let terms = &mut self.terms[y % 3];
        let views = [&self.left, &self.right];
        if terms.disagreement.is_empty() {
            terms_of_row::<N, false>(self.sources.alpha, [value, measure], views, terms);
        } else {
            terms_of_row::<N, true>(self.sources.alpha, [value, measure], views, terms);
        }
    }

    /// The outputs of row `y` (at `offset` in the band's planes).
    fn emit(
        &mut self,
        y: usize,
        offset: usize,
        first: &mut [f32],
        second: &mut [f32],
        evidence: &mut Evidence,
    ) {
        let width = self.sources.left.width();
        let last = self.sources.left.height() - 1;
        let [north, centre, south] =
            [y.saturating_sub(1), y, (y + 1).min(last)].map(|row| &self.terms[row % 3]);
        let out = offset..offset + width;
        match self.task {
            Task::Terms(_) => {
                first[out.clone()].copy_from_slice(&centre.first);
                second[out].copy_from_slice(&centre.second);
                return;
            }
            Task::Collect { disagreement_bin, lap_bin } => {
                let in_bin = |value: f32, bin: usize| (key(value) >> 16) as usize == bin;
                let (disagreements, lap_differences) = &mut evidence.collected;
                for (&d, &l) in centre.disagreement.iter().zip(&centre.lap_difference) {
                    if !d.is_nan() && in_bin(d, disagreement_bin) {
                        disagreements.push(key(d));
                    }
                    if in_bin(l, lap_bin) {
                        lap_differences.push(key(l));
                    }
                }
                return;
            }
            Task::Paper | Task::Consistent => {}
        }
        dilate_rows([&north.second, &centre.second, &south.second], &mut self.scratch, &mut self.dilated);
        evidence.intensity_max = evidence.intensity_max.max(finite_max(&centre.first));
        evidence.laplacian_max = evidence.laplacian_max.max(finite_max(&self.dilated));
        if self.task == Task::Paper {
            first[out.clone()].copy_from_slice(&centre.first);
            second[out].copy_from_slice(&self.dilated);
            return;
        }
        let (disagreement_histogram, lap_histogram) = evidence.histograms.as_mut().expect("consistent task");
        disagreement_histogram.count(centre.disagreement.iter().copied().filter(|d| !d.is_nan()));
        lap_histogram.count(centre.lap_difference.iter().copied());
        dilate_rows(
            [&north.texture, &centre.texture, &south.texture],
            &mut self.scratch,
            &mut self.dilated_texture,
        );
        let row = centre.disagreement.iter().zip(&centre.lap_difference).zip(&self.dilated_texture);
        for (x, ((&disagreement, &lap_difference), &texture)) in row.enumerate() {
            // Necessary for a mark: the noise levels are non-negative (see `marked`).
            if disagreement > 0.0 && lap_difference > TEXTURE_RATIO * texture {
                evidence.candidates.push(Candidate {
                    index: y * width + x,
                    disagreement,
                    lap_difference,
                    texture,
                    laplacian: self.dilated[x],
                    intensity: centre.first[x],
                });
            }
        }
    }
}

/// The mean of row `y` of an image's channels, into `out`.
fn channel_mean(image: &Image, y: usize, out: &mut [f32]) {
    let scale = 1.0 / image.channels() as f32;
    match image.planes() {
        [a, b, c] => {
            for (((out, &a), &b), &c) in out.iter_mut().zip(a.row(y)).zip(b.row(y)).zip(c.row(y)) {
                *out = (a + b + c) * scale;
            }
        }
        planes => {
            let (first, rest) = planes.split_first().expect("an image has a channel");
            out.copy_from_slice(first.row(y));
            for plane in rest {
                for (out, &value) in out.iter_mut().zip(plane.row(y)) {
                    *out += value;
                }
            }
            for out in out.iter_mut() {
                *out *= scale;
            }
        }
    }
}

/// Both measures of the middle row of `rows` (rows `y − 1`, `y`, `y + 1`; borders
/// replicated).
fn measure_row(measures: Measures, rows: [&[f32]; 3], first: &mut [f32], second: &mut [f32]) {
    let [north, centre, south] = rows;
    let width = centre.len();
    let (north, south, first, second) =
        (&north[..width], &south[..width], &mut first[..width], &mut second[..width]);
    let last = width - 1;
    let at = |x: usize| {
        let (west, east) = (centre[x.saturating_sub(1)], centre[(x + 1).min(last)]);
        match measures {
            Measures::IntensityLaplacian => (centre[x], west + east + north[x] + south[x] - 4.0 * centre[x]),
            Measures::Gradient => (0.5 * (east - west), 0.5 * (south[x] - north[x])),
        }
    };
    if width > 2 {
        match measures {
            Measures::IntensityLaplacian => {
                first.copy_from_slice(centre);
                for x in 1..last {
                    second[x] = centre[x - 1] + centre[x + 1] + north[x] + south[x] - 4.0 * centre[x];
                }
            }
            Measures::Gradient => {
                for x in 1..last {
                    first[x] = 0.5 * (centre[x + 1] - centre[x - 1]);
                    second[x] = 0.5 * (south[x] - north[x]);
                }
            }
        }
    }
    for x in [0, last] {
        (first[x], second[x]) = at(x);
    }
    if width <= 2 {
        for x in 0..width {
            (first[x], second[x]) = at(x);
        }
    }
}

/// Samples a row's two measures at each pixel's backward-map coordinate: linear for
/// `N = 2`, Keys cubic for `N = 4`, with synthesis' taps and sums
/// ([`sample_row_taps`]).
fn sample_row<const N: usize>(map: &[f32], measures: &[Vec<f32>; 2], out: &mut Sampled<N>) {
    let width = map.len();
    out.taps.plan(map);
    for (valid, &s) in out.valid[..width].iter_mut().zip(map) {
        *valid = u32::from(s.is_finite());
    }
    let [values, measures] = measures;
    sample_row_taps(&out.taps, [values, measures], [&mut out.first[..width], &mut out.second[..width]]);
}

/// The terms of one row, from the synthesized view's two measures and both views' samples:
/// the blended absolute differences of each measure (`(1 − α)·left + α·right` where both
/// views see the pixel, the one valid term where one does, 0 in holes) and, with
/// `CONSISTENCY`, the left/right disagreement where both see it (NaN elsewhere), the smaller
/// Laplacian difference to a valid view and the smaller absolute Laplacian of the valid views.
fn terms_of_row<const N: usize, const CONSISTENCY: bool>(
    alpha: f32,
    synthesized: [&[f32]; 2],
    views: [&Sampled<N>; 2],
    terms: &mut Terms,
) {
    let n = terms.first.len();
    let [value, measure] = synthesized.map(|row| &row[..n]);
    let [left, right] = views;
    let (a0, a1, av) = (&left.first[..n], &left.second[..n], &left.valid[..n]);
    let (b0, b1, bv) = (&right.first[..n], &right.second[..n], &right.valid[..n]);
    let (first, second) = (&mut terms.first[..n], &mut terms.second[..n]);
    let consistency_len = if CONSISTENCY { n } else { 0 };
    let (disagreement, lap_difference, texture) = (
        &mut terms.disagreement[..consistency_len],
        &mut terms.lap_difference[..consistency_len],
        &mut terms.texture[..consistency_len],
    );
    // Every case is computed and the result picked by selects (a `match` on the visibility
    // compiles to branches and keeps the loop scalar).
    let pick = |left_valid: bool, right_valid: bool, both: f32, l: f32, r: f32, none: f32| {
        let one = if left_valid { l } else { r };
        let seen = if left_valid & right_valid { both } else { one };
        if left_valid | right_valid { seen } else { none }
    };
    let (left_weight, right_weight) = blend_weights(alpha);
    for x in 0..n {
        let (left_valid, right_valid) = (av[x] != 0, bv[x] != 0);
        let blend =
            |l: f32, r: f32| pick(left_valid, right_valid, left_weight * l + right_weight * r, l, r, 0.0);
        let (l, r) = ((measure[x] - a1[x]).abs(), (measure[x] - b1[x]).abs());
        first[x] = blend((value[x] - a0[x]).abs(), (value[x] - b0[x]).abs());
        second[x] = blend(l, r);
        if CONSISTENCY {
            let (left_energy, right_energy) = (a1[x].abs(), b1[x].abs());
            let both = left_valid & right_valid;
            disagreement[x] = if both { (a0[x] - b0[x]).abs() } else { f32::NAN };
            lap_difference[x] = pick(left_valid, right_valid, l.min(r), l, r, 0.0);
            texture[x] =
                pick(left_valid, right_valid, left_energy.min(right_energy), left_energy, right_energy, 0.0);
        }
    }
}

/// The 3×3 maximum (sanitised, borders replicated) of the middle one of three rows.
fn dilate_rows(rows: [&[f32]; 3], scratch: &mut [f32], out: &mut [f32]) {
    let n = out.len();
    let [north, centre, south] = rows.map(|row| &row[..n]);
    let vertical = &mut scratch[..n];
    for x in 0..n {
        vertical[x] = larger(larger(sanitised(north[x]), sanitised(centre[x])), sanitised(south[x]));
    }
    let last = n - 1;
    out[0] = larger(vertical[0], vertical[1.min(last)]);
    out[last] = larger(vertical[last.saturating_sub(1)], vertical[last]);
    if n > 2 {
        let (west, middle, east) = (&vertical[..n - 2], &vertical[1..n - 1], &vertical[2..]);
        for (((out, &w), &m), &e) in out[1..n - 1].iter_mut().zip(west).zip(middle).zip(east) {
            *out = larger(larger(w, m), e);
        }
    }
}

/// The largest finite value (0 when none is positive).
pub(super) fn finite_max(values: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, &v) in lanes.iter_mut().zip(chunk) {
            *lane = larger(*lane, if v.is_finite() { v } else { 0.0 });
        }
    }
    let max = rest.iter().fold(0.0, |max, &v| larger(max, if v.is_finite() { v } else { 0.0 }));
    lanes.iter().fold(max, |max, &lane| larger(max, lane))
}
