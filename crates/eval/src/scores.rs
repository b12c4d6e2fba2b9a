//! Scores of the pipeline against real captured views.
//!
//! [`evaluate`] reads a folder in the [`middlebury`](crate::middlebury) layout and runs
//! disparities → backward maps → synthesis → confidence → diffusion on every scene and every
//! requested alpha that has a ground-truth view. Each result is handed to a callback as it
//! comes ([`Scored`]: its [`Row`] and the images, for a [`figure`](Scored::figure)), and the
//! whole run is returned as an [`Evaluation`]: per scene PSNR and SSIM before and after
//! artifact removal, the fraction of pixels removal changed, time per stage, and a mean row
//! per alpha, rendered by [`Evaluation::csv`] and [`Evaluation::markdown`] and written by
//! [`Evaluation::write`] (`eval.csv`, `eval.md`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use interaxial_core::backward_map::{
    BackwardMapParams, Enhancements, SynthesisMode, backward_maps_with, fill_unknown_disparity,
};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::metrics::{psnr, ssim};
use interaxial_core::refine::{Refinement, refine_pair};
use interaxial_core::synthesis::synthesize_with;
use interaxial_core::{Image, Plane};
use interaxial_io::{read_image, read_middlebury_disparity};

use crate::error::{Context as _, Error, Result};
use crate::figures::{self, Figure, FigureInputs, Sidecar};
use crate::middlebury::{INDEX, Scene, read_index};
use crate::output::{create_folder, write_atomically};

/// Where the disparities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DisparitySource {
    /// The scene's ground-truth maps (unknown pixels filled along the scanline).
    #[default]
    Gt,
    /// The paper's block matcher on the two views.
    Match,
}

/// What an evaluation runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Alphas; each scene runs at those it has a ground-truth view for.
    pub alphas: Vec<f32>,
    /// Disparities: ground truth, or the block matcher's.
    pub disparity: DisparitySource,
    /// Synthesis mode.
    pub mode: SynthesisMode,
    /// Artifact detection of the confidence stage.
    pub detection: Detection,
    /// Replace the detection's map by the pixels whose error against the ground truth (mean
    /// absolute difference over the colour channels, on [0, 1] images) exceeds this value,
    /// each with conductance 1: a detection that knows the answer.
    pub oracle_mask: Option<f32>,
    /// Improvements the mode runs without (names of [`Enhancements::set`]).
    pub without: Vec<String>,
    /// Improvements the mode runs with (same names).
    pub with: Vec<String>,
    /// Only these scenes of the index; empty: all.
    pub scenes: Vec<String>,
    /// Post-processing of the block matcher's disparities; `None`: the `match` node's
    /// ([`Refinement::DEFAULT`]) in enhanced mode, none in paper mode.
    pub refine: Option<Refinement>,
    /// Largest disparity the block matcher searches; `None`: the scene's ground-truth maximum
    /// rounded up to a multiple of 16.
    pub max_disp: Option<usize>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            alphas: vec![0.25, 0.5, 0.75],
            disparity: DisparitySource::default(),
            mode: SynthesisMode::DEFAULT,
            detection: Detection::DEFAULT,
            oracle_mask: None,
            without: Vec::new(),
            with: Vec::new(),
            scenes: Vec::new(),
            refine: None,
            max_disp: None,
        }
    }
}

impl EvalOptions {
    /// What is run, in words: disparity source, mode (with its changes) and detection.
    pub fn settings(&self) -> String {
        format!(
            "Disparities: {:?}, mode: {}{}, detection: {}{}",
            self.disparity,
            self.mode.name(),
            [("with", &self.with), ("without", &self.without)]
                .iter()
                .filter(|(_, names)| !names.is_empty())
                .map(|(word, names)| format!(" {word} {}", names.join(", ")))
                .collect::<String>(),
            self.detection.name(),
            self.oracle_mask
                .map(|threshold| format!(" replaced by the oracle mask (ground-truth error > {threshold})"))
                .unwrap_or_default()
        )
    }

    /// The mode's improvements plus `with`, minus `without`.
    fn enhancements(&self) -> Result<Enhancements> {
        let mut enhancements = self.mode.enhancements();
        for name in &self.with {
            enhancements.set(name, true)?;
        }
        for name in &self.without {
            enhancements.set(name, false)?;
        }
        Ok(enhancements)
    }

    /// The block matcher's refinement: the option's, else the mode's.
    fn refinement(&self) -> Refinement {
        // The `match` node's refinement in enhanced mode; the paper's matcher as it is in paper mode.
        self.refine.unwrap_or(match self.mode {
            SynthesisMode::Paper => Refinement::None,
            SynthesisMode::Enhanced => Refinement::DEFAULT,
        })
    }
}

/// The scores of one scene at one alpha (or their mean over scenes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Row {
    /// Scene name, or `mean (n)`.
    pub scene: String,
    /// Position of the synthesized view.
    pub alpha: f32,
    /// PSNR (dB, RGB, peak 1, all pixels) of the synthesized view.
    pub psnr_before: f64,
    /// PSNR after artifact removal.
    pub psnr_after: f64,
    /// SSIM of the synthesized view.
    pub ssim_before: f64,
    /// SSIM after artifact removal.
    pub ssim_after: f64,
    /// Fraction of the pixels artifact removal changed.
    pub changed_fraction: f64,
    /// Block matching time (0 with ground-truth disparities), ms.
    pub match_ms: f64,
    /// Backward map time, ms.
    pub backward_maps_ms: f64,
    /// Synthesis time, ms.
    pub synthesize_ms: f64,
    /// Confidence (or oracle mask) time, ms.
    pub confidence_ms: f64,
    /// Diffusion time, ms.
    pub diffuse_ms: f64,
}

/// The column names of [`Evaluation::csv`] and [`Evaluation::markdown`], in order.
pub const COLUMNS: [&str; 12] = [
    "scene",
    "alpha",
    "psnr_before",
    "psnr_after",
    "ssim_before",
    "ssim_after",
    "changed_fraction",
    "match_ms",
    "backward_maps_ms",
    "synthesize_ms",
    "confidence_ms",
    "diffuse_ms",
];

impl Row {
    /// The [`COLUMNS`] as text.
    pub fn fields(&self) -> Vec<String> {
        vec![
            self.scene.clone(),
            format!("{}", self.alpha),
            format!("{:.3}", self.psnr_before),
            format!("{:.3}", self.psnr_after),
            format!("{:.4}", self.ssim_before),
            format!("{:.4}", self.ssim_after),
            format!("{:.4}", self.changed_fraction),
            format!("{:.1}", self.match_ms),
            format!("{:.1}", self.backward_maps_ms),
            format!("{:.1}", self.synthesize_ms),
            format!("{:.1}", self.confidence_ms),
            format!("{:.1}", self.diffuse_ms),
        ]
    }

    /// The mean of `rows` (scene `mean (n)`), at `alpha`.
    pub fn mean(rows: &[&Row], alpha: f32) -> Row {
        let n = rows.len().max(1) as f64;
        let mean = |f: fn(&Row) -> f64| rows.iter().map(|row| f(row)).sum::<f64>() / n;
        Row {
            scene: format!("mean ({})", rows.len()),
            alpha,
            psnr_before: mean(|r| r.psnr_before),
            psnr_after: mean(|r| r.psnr_after),
            ssim_before: mean(|r| r.ssim_before),
            ssim_after: mean(|r| r.ssim_after),
            changed_fraction: mean(|r| r.changed_fraction),
            match_ms: mean(|r| r.match_ms),
            backward_maps_ms: mean(|r| r.backward_maps_ms),
            synthesize_ms: mean(|r| r.synthesize_ms),
            confidence_ms: mean(|r| r.confidence_ms),
            diffuse_ms: mean(|r| r.diffuse_ms),
        }
    }
}

/// The rows followed by one mean row per alpha that has rows.
pub fn with_means(rows: &[Row], alphas: &[f32]) -> Vec<Row> {
    let mut all = rows.to_vec();
    for &alpha in alphas {
        let at: Vec<&Row> = rows.iter().filter(|row| row.alpha == alpha).collect();
        if !at.is_empty() {
            all.push(Row::mean(&at, alpha));
        }
    }
    all
}

/// One scene at one alpha, as [`evaluate`] hands it to its callback.
#[derive(Debug, Clone, Copy)]
pub struct Scored<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Its scores.
    pub row: &'a Row,
    /// The synthesized view, before artifact removal.
    pub view: &'a Image,
    /// The artifact map the diffusion was driven by.
    pub confidence: &'a Plane,
    /// The view after artifact removal.
    pub removed: &'a Image,
    /// The captured view at the same position.
    pub truth: &'a Image,
}

impl Scored<'_> {
    /// The figure of this result (`settings` recorded in its sidecar, see
    /// [`EvalOptions::settings`]).
    pub fn figure(&self, settings: &str) -> Figure {
        let inputs = FigureInputs {
            before: self.view,
            after: self.removed,
            truth: self.truth,
            confidence: self.confidence,
        };
        figures::compose(inputs, &self.scene.name, self.row.alpha, settings)
    }
}

/// The result of [`evaluate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// One row per scene and alpha, then one mean row per alpha.
    pub rows: Vec<Row>,
    /// What was run ([`EvalOptions::settings`]).
    pub settings: String,
}

impl Evaluation {
    /// The rows as CSV, a header of [`COLUMNS`] first.
    pub fn csv(&self) -> String {
        let mut text = COLUMNS.join(",") + "\n";
        for row in &self.rows {
            text += &(row.fields().join(",") + "\n");
        }
        text
    }

    /// The settings, the rows as a Markdown table and, when `figures` are given, a list of
    /// them (linked as `figures/<stem>.png`).
    pub fn markdown(&self, figures: &[Sidecar]) -> String {
        let mut text = String::new();
        let _ = writeln!(text, "{}. PSNR in dB (RGB, peak 1, all pixels).\n", self.settings);
        let _ = writeln!(text, "| {} |", COLUMNS.join(" | "));
        let _ = writeln!(text, "|{}", "---|".repeat(COLUMNS.len()));
        for row in &self.rows {
            let _ = writeln!(text, "| {} |", row.fields().join(" | "));
        }
        if !figures.is_empty() {
            text += &figure_index(figures);
        }
        text
    }

    /// Writes `eval.csv` and `eval.md` (see [`markdown`](Self::markdown)) into `out`, created
    /// if needed; returns the Markdown.
    pub fn write(&self, out: &Path, figures: &[Sidecar]) -> Result<String> {
        create_folder(out, "")?;
        write_atomically(&out.join("eval.csv"), self.csv().as_bytes())?;
        let markdown = self.markdown(figures);
        write_atomically(&out.join("eval.md"), markdown.as_bytes())?;
        Ok(markdown)
    }
}

/// The Markdown list of figures: a link to each and its crops (window, PSNR before → after
/// removal).
fn figure_index(figures: &[Sidecar]) -> String {
    let mut text = format!(
        "\nFigures: {} Below: each crop's window (`x,y size` in image pixels) and its PSNR \
         before → after removal.\n\n",
        figures::description()
    );
    for figure in figures {
        let stem = figures::file_stem(&figure.scene, figure.alpha);
        let decibels = |psnr: Option<f64>| psnr.map_or_else(|| "exact".to_owned(), |db| format!("{db:.2}"));
        let crops: Vec<String> = figure
            .crops
            .iter()
            .map(|crop| {
                format!(
                    "{} {},{} {}×{}: {} → {} dB",
                    crop.colour,
                    crop.window.x,
                    crop.window.y,
                    crop.window.width,
                    crop.window.height,
                    decibels(crop.psnr_before),
                    decibels(crop.psnr_after)
                )
            })
            .collect();
        let _ = writeln!(
            text,
            "- [{stem}](figures/{stem}.png) ([sidecar](figures/{stem}.json)): {}",
            crops.join("; ")
        );
    }
    text
}

/// Runs `options` on every scene of `data` (a folder in the Middlebury layout) at every
/// alpha it has a ground-truth view for, calling `each` with every result as it comes (in
/// index order, then the scene's alpha order); an error from `each` ends the run.
pub fn evaluate(
    data: &Path,
    options: &EvalOptions,
    mut each: impl FnMut(Scored<'_>) -> Result<()>,
) -> Result<Evaluation> {
    for &alpha in &options.alphas {
        BackwardMapParams::ALPHA.check(f64::from(alpha))?;
    }
    let scenes = chosen_scenes(data, &options.scenes)?;
    let mut rows = Vec::new();
    for scene in &scenes {
        let wanted: Vec<&(f32, PathBuf)> = scene
            .views
            .iter()
            .filter(|(alpha, _)| options.alphas.iter().any(|a| (a - alpha).abs() < 1e-6))
            .collect();
        if wanted.is_empty() {
            continue;
        }
        let inputs = load(scene, options)
            .context_with(|| format!("scene {} in {}", scene.name, scene.folder.display()))?;
        for (alpha, truth_path) in wanted {
            let truth = read_image(truth_path)?;
            let run = Run { scene, inputs: &inputs, alpha: *alpha, truth: &truth };
            let (row, outcome) = run.score(options)?;
            each(Scored {
                scene,
                row: &row,
                view: &outcome.view,
                confidence: &outcome.confidence,
                removed: &outcome.removed,
                truth: &truth,
            })?;
            rows.push(row);
        }
    }
    if rows.is_empty() {
        return Err(Error::NothingToEvaluate { data: data.to_owned(), alphas: options.alphas.clone() });
    }
    Ok(Evaluation { rows: with_means(&rows, &options.alphas), settings: options.settings() })
}

/// The scenes of the index at `data`, only those `names` when it is not empty (each must be
/// there).
fn chosen_scenes(data: &Path, names: &[String]) -> Result<Vec<Scene>> {
    let mut scenes = read_index(data)?;
    if !names.is_empty() {
        if let Some(name) = names.iter().find(|name| !scenes.iter().any(|scene| &scene.name == *name)) {
            return Err(Error::UnknownScene { name: name.clone(), index: data.join(INDEX) });
        }
        scenes.retain(|scene| names.contains(&scene.name));
    }
    Ok(scenes)
}

/// Milliseconds since `start`.
fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// The two views and their disparities, ready for any alpha.
struct Inputs {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    match_ms: f64,
}

fn load(scene: &Scene, options: &EvalOptions) -> Result<Inputs> {
    let left = read_image(&scene.left)?;
    let right = read_image(&scene.right)?;
    let truth_left = read_middlebury_disparity(&scene.disparity_left, scene.divisor)?;
    let truth_right = read_middlebury_disparity(&scene.disparity_right, scene.divisor)?;
    let start = Instant::now();
    let (disparity_left, disparity_right) = match options.disparity {
        DisparitySource::Gt => (fill_unknown_disparity(&truth_left), fill_unknown_disparity(&truth_right)),
        DisparitySource::Match => {
            let max_truth = truth_left.data().iter().copied().filter(|v| v.is_finite()).fold(0.0, f32::max);
            let max_disparity = options.max_disp.unwrap_or(((max_truth / 16.0).ceil() as usize).max(1) * 16);
            let params = MatchParams { max_disparity, ..MatchParams::DEFAULT };
            let pair = block_match(&left, &right, &params)
                .context_with(|| format!("block matching scene {}", scene.name))?;
            let pair = refine_pair(&left, &right, pair, options.refinement())?;
            (pair.left, pair.right)
        }
    };
    let match_ms = if options.disparity == DisparitySource::Match { ms(start) } else { 0.0 };
    Ok(Inputs { left, right, disparity_left, disparity_right, match_ms })
}

/// The images of one run.
struct Outcome {
    view: Image,
    confidence: Plane,
    removed: Image,
}

/// One scene at one alpha, against its ground truth.
struct Run<'a> {
    scene: &'a Scene,
    inputs: &'a Inputs,
    alpha: f32,
    truth: &'a Image,
}

impl Run<'_> {
    /// Stages 1–4, timed and scored.
    fn score(&self, options: &EvalOptions) -> Result<(Row, Outcome)> {
        let Run { scene, inputs, alpha, truth } = *self;
        let context = || format!("scene {} at alpha {alpha}", scene.name);
        let start = Instant::now();
        let params = BackwardMapParams { alpha, mode: options.mode, ..BackwardMapParams::DEFAULT };
        let enhancements = options.enhancements()?;
        let maps = backward_maps_with(&inputs.disparity_left, &inputs.disparity_right, &params, enhancements)
            .context_with(context)?;
        let backward_maps_ms = ms(start);
        let start = Instant::now();
        let view = synthesize_with(&inputs.left, &inputs.right, &maps, enhancements).context_with(context)?;
        let synthesize_ms = ms(start);
        truth.expect_same_shape(&format!("synthesized view of scene {}", scene.name), &view.image)?;
        let start = Instant::now();
        let confidence_params =
            ConfidenceParams { detection: options.detection, ..ConfidenceParams::DEFAULT };
        let map = confidence(&view.image, &inputs.left, &inputs.right, &maps, &confidence_params)
            .context_with(context)?;
        let map = match options.oracle_mask {
            Some(threshold) => oracle_mask(&view.image, truth, threshold)?,
            None => map,
        };
        let confidence_ms = ms(start);
        let start = Instant::now();
        let removed = diffuse(&view.image, &map, &DiffusionParams::DEFAULT).context_with(context)?.image;
        let diffuse_ms = ms(start);
        let row = Row {
            scene: scene.name.clone(),
            alpha,
            psnr_before: psnr(truth, &view.image, 1.0)?,
            psnr_after: psnr(truth, &removed, 1.0)?,
            ssim_before: ssim(truth, &view.image, 1.0)?,
            ssim_after: ssim(truth, &removed, 1.0)?,
            changed_fraction: changed_fraction(&view.image, &removed),
            match_ms: inputs.match_ms,
            backward_maps_ms,
            synthesize_ms,
            confidence_ms,
            diffuse_ms,
        };
        Ok((row, Outcome { view: view.image, confidence: map, removed }))
    }
}

/// The fraction of the pixels where any channel of `a` and `b` differ.
fn changed_fraction(a: &Image, b: &Image) -> f64 {
    let pixels = a.width() * a.height();
    let changed = (0..pixels)
        .filter(|&i| a.planes().iter().zip(b.planes()).any(|(a, b)| a.data()[i] != b.data()[i]))
        .count();
    changed as f64 / pixels as f64
}

/// The conductance map of the oracle mask: 1 where the mean absolute difference of `view`
/// and `truth` over the channels exceeds `threshold`, else 0.
pub fn oracle_mask(view: &Image, truth: &Image, threshold: f32) -> Result<Plane> {
    let (width, height) = view.size();
    let channels = view.planes().len() as f32;
    let marks = (0..width * height)
        .map(|i| {
            let error: f32 = view
                .planes()
                .iter()
                .zip(truth.planes())
                .map(|(v, t)| (v.data()[i] - t.data()[i]).abs())
                .sum();
            if error / channels > threshold { 1.0 } else { 0.0 }
        })
        .collect();
    Ok(Plane::from_vec(width, height, marks)?)
}
