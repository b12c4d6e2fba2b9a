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
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::matcher::MatchMethod;
use interaxial_core::metrics::{psnr, ssim};
use interaxial_core::refine::Refinement;
use interaxial_core::synthesis::synthesize_with;
use interaxial_core::{Image, Plane};
use interaxial_io::{read_image, read_middlebury_disparity};

use crate::border::{border_mask, psnr_where};
use crate::disparity_errors::{BadPixels, bad_pixels, unoccluded};
use crate::error::{Context as _, Error, Result};
use crate::external;
use crate::figures::{self, Figure, FigureInputs, Sidecar};
use crate::middlebury::{INDEX, Scene, read_index};
use crate::output::{create_folder, write_atomically};
use crate::pairs::{Pair, Target};

/// Where the disparities come from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum DisparitySource {
    /// The scene's ground-truth maps (unknown pixels filled along the scanline); only for
    /// the index's pair, the one they belong to.
    #[default]
    Gt,
    /// A matcher ([`Matcher`]) on the two views.
    Match,
    /// Maps another tool wrote into this folder, in the [`external`](crate::external) layout.
    External(PathBuf),
}

/// Which matcher [`DisparitySource::Match`] runs, through
/// [`compute_disparities`], the entry point every user of the core goes through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Matcher {
    /// What users get: [`DisparitySettings::DEFAULT`] (the default method over an estimated
    /// range, the default refinement).
    #[default]
    Default,
    /// The paper's block matcher over the estimated range, with the default refinement: the
    /// `match` node with `method = "block"`.
    Block,
    /// The paper's block matcher as the paper ran it: [`DisparitySettings::PAPER`].
    Paper,
}

impl Matcher {
    /// Every matcher, in the order of the quality table.
    pub const ALL: [Self; 3] = [Self::Default, Self::Block, Self::Paper];

    /// The name the command line uses.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Default => "default",
            Self::Block => "block",
            Self::Paper => "paper",
        }
    }

    /// Its settings for [`compute_disparities`].
    pub fn settings(self) -> DisparitySettings {
        match self {
            Self::Default => DisparitySettings::DEFAULT,
            Self::Block => DisparitySettings { method: MatchMethod::Block, ..DisparitySettings::DEFAULT },
            Self::Paper => DisparitySettings::PAPER,
        }
    }
}

/// What an evaluation runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Alphas; each scene runs at the views it has at these alphas from the pair (ignored
    /// when `targets` are named).
    pub alphas: Vec<f32>,
    /// The two views disparities and syntheses start from, by name (`view1`, `view3.png`);
    /// `None`: each scene's index pair. A scene without either view is left out.
    pub pair: Option<[String; 2]>,
    /// The views to synthesize, by name, at the alpha their positions give; empty: the views
    /// at `alphas`. A scene without them is left out.
    pub targets: Vec<String>,
    /// Disparities: ground truth, matched, or another tool's.
    pub disparity: DisparitySource,
    /// The matcher of [`DisparitySource::Match`].
    pub matcher: Matcher,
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
    /// Post-processing of the matched disparities; `None`: the matcher's.
    pub refine: Option<Refinement>,
    /// Smallest disparity the matcher searches; `None`: the matcher's (estimated, or 0).
    pub min_disp: Option<i32>,
    /// Largest disparity the matcher searches; `None`: the matcher's (estimated, or 64).
    pub max_disp: Option<i32>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            alphas: vec![0.25, 0.5, 0.75],
            pair: None,
            targets: Vec::new(),
            disparity: DisparitySource::default(),
            matcher: Matcher::default(),
            mode: SynthesisMode::DEFAULT,
            detection: Detection::DEFAULT,
            oracle_mask: None,
            without: Vec::new(),
            with: Vec::new(),
            scenes: Vec::new(),
            refine: None,
            min_disp: None,
            max_disp: None,
        }
    }
}

impl EvalOptions {
    /// What is run, in words: disparities, pair, mode (with its changes) and detection.
    pub fn settings(&self) -> String {
        format!(
            "Disparities: {}{}, mode: {}{}, detection: {}{}",
            self.disparity_label(),
            self.pair.as_ref().map(|[left, right]| format!(", pair: {left}, {right}")).unwrap_or_default(),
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

    /// Where the disparities come from, in words (`ground truth`, `matcher default (sgm, range
    /// auto..auto, refinement weighted_median)`, `external maps (opencv-sgbm)`).
    pub fn disparity_label(&self) -> String {
        match &self.disparity {
            DisparitySource::Gt => "ground truth".to_owned(),
            DisparitySource::Match => {
                let settings = self.disparity_settings();
                let bound = |bound: Bound| match bound {
                    Bound::Auto => Bound::AUTO.to_owned(),
                    Bound::Given(value) => value.to_string(),
                };
                format!(
                    "matcher {} ({}, range {}..{}, refinement {})",
                    self.matcher.name(),
                    settings.method.name(),
                    bound(settings.min_disparity),
                    bound(settings.max_disparity),
                    settings.refinement.name()
                )
            }
            DisparitySource::External(folder) => format!(
                "external maps ({})",
                folder
                    .file_name()
                    .map_or_else(|| folder.display().to_string(), |name| name.to_string_lossy().into())
            ),
        }
    }

    /// The settings [`DisparitySource::Match`] runs: the matcher's, with the options' range
    /// and refinement in place of its own when given.
    pub fn disparity_settings(&self) -> DisparitySettings {
        let mut settings = self.matcher.settings();
        if let Some(refinement) = self.refine {
            settings.refinement = refinement;
        }
        if let Some(min) = self.min_disp {
            settings.min_disparity = Bound::Given(min);
        }
        if let Some(max) = self.max_disp {
            settings.max_disparity = Bound::Given(max);
        }
        settings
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

    /// What a scene must have to be scored, in words, for [`Error::NothingToEvaluate`].
    fn wanted(&self) -> String {
        let pair = match &self.pair {
            Some([left, right]) => format!("the pair {left}, {right}"),
            None => "its index pair".to_owned(),
        };
        match self.targets.is_empty() {
            true => format!("{pair} and a ground-truth view at alpha {:?}", self.alphas),
            false => format!("{pair} and a view called {}", self.targets.join(" or ")),
        }
    }
}

/// The scores of one scene at one alpha (or their mean over scenes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Row {
    /// Scene name, or `mean (n)`.
    pub scene: String,
    /// The synthesized view's file name (empty in a mean row).
    pub view: String,
    /// Position of the synthesized view from the pair.
    pub alpha: f32,
    /// PSNR (dB, RGB, peak 1, all pixels) of the synthesized view.
    pub psnr_before: f64,
    /// PSNR after artifact removal.
    pub psnr_after: f64,
    /// SSIM of the synthesized view.
    pub ssim_before: f64,
    /// SSIM after artifact removal.
    pub ssim_after: f64,
    /// PSNR of the synthesized view away from the border strips ([`crate::border`]).
    pub psnr_interior: Option<f64>,
    /// PSNR of the synthesized view on the border strips; `None` without any.
    pub psnr_border: Option<f64>,
    /// Fraction of the view's pixels in the border strips.
    pub border_fraction: f64,
    /// The left map's bad pixels against the ground truth ([`crate::disparity_errors`]);
    /// `None` when the pair's left view has no ground truth.
    pub bad: Option<BadPixels>,
    /// Fraction of the pixels artifact removal changed.
    pub changed_fraction: f64,
    /// Matching time (0 with ground-truth disparities; an external tool's if it wrote it), ms.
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
pub const COLUMNS: [&str; 20] = [
    "scene",
    "view",
    "alpha",
    "psnr_before",
    "psnr_after",
    "ssim_before",
    "ssim_after",
    "psnr_interior",
    "psnr_border",
    "border_fraction",
    "bad1_unoccluded",
    "bad2_unoccluded",
    "bad1_all",
    "bad2_all",
    "changed_fraction",
    "match_ms",
    "backward_maps_ms",
    "synthesize_ms",
    "confidence_ms",
    "diffuse_ms",
];

/// `value` with `decimals`, or empty when there is none.
fn optional(value: Option<f64>, decimals: usize) -> String {
    value.map(|value| format!("{value:.decimals$}")).unwrap_or_default()
}

/// The mean of the values that are there; `None` when none is.
fn mean_of(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let present: Vec<f64> = values.flatten().collect();
    (!present.is_empty()).then(|| present.iter().sum::<f64>() / present.len() as f64)
}

impl Row {
    /// The [`COLUMNS`] as text (an unknown value is empty).
    pub fn fields(&self) -> Vec<String> {
        let bad = |field: fn(&BadPixels) -> f64| optional(self.bad.as_ref().map(field), 4);
        vec![
            self.scene.clone(),
            self.view.clone(),
            format!("{}", self.alpha),
            format!("{:.3}", self.psnr_before),
            format!("{:.3}", self.psnr_after),
            format!("{:.4}", self.ssim_before),
            format!("{:.4}", self.ssim_after),
            optional(self.psnr_interior, 3),
            optional(self.psnr_border, 3),
            format!("{:.4}", self.border_fraction),
            bad(|bad| bad.bad1_unoccluded),
            bad(|bad| bad.bad2_unoccluded),
            bad(|bad| bad.bad1_all),
            bad(|bad| bad.bad2_all),
            format!("{:.4}", self.changed_fraction),
            format!("{:.1}", self.match_ms),
            format!("{:.1}", self.backward_maps_ms),
            format!("{:.1}", self.synthesize_ms),
            format!("{:.1}", self.confidence_ms),
            format!("{:.1}", self.diffuse_ms),
        ]
    }

    /// The mean of `rows` (scene `mean (n)`), at `alpha`; an optional value is the mean over
    /// the rows that have it.
    pub fn mean(rows: &[&Row], alpha: f32) -> Row {
        let n = rows.len().max(1) as f64;
        let mean = |f: fn(&Row) -> f64| rows.iter().map(|row| f(row)).sum::<f64>() / n;
        let some = |f: fn(&Row) -> Option<f64>| mean_of(rows.iter().map(|row| f(row)));
        let bad = |f: fn(&BadPixels) -> f64| mean_of(rows.iter().map(|row| row.bad.as_ref().map(f)));
        let bad = bad(|b| b.bad1_all).map(|bad1_all| BadPixels {
            bad1_unoccluded: bad(|b| b.bad1_unoccluded).unwrap_or_default(),
            bad2_unoccluded: bad(|b| b.bad2_unoccluded).unwrap_or_default(),
            bad1_all,
            bad2_all: bad(|b| b.bad2_all).unwrap_or_default(),
        });
        Row {
            scene: format!("mean ({})", rows.len()),
            view: String::new(),
            alpha,
            psnr_before: mean(|r| r.psnr_before),
            psnr_after: mean(|r| r.psnr_after),
            ssim_before: mean(|r| r.ssim_before),
            ssim_after: mean(|r| r.ssim_after),
            psnr_interior: some(|r| r.psnr_interior),
            psnr_border: some(|r| r.psnr_border),
            border_fraction: mean(|r| r.border_fraction),
            bad,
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
    /// Where the disparities came from ([`EvalOptions::disparity_label`]), the first column
    /// of the [`summary`](Self::summary).
    pub label: String,
}

/// The header of [`Evaluation::summary`], the README's quality table.
pub const SUMMARY_HEADER: &str = "| disparities | alpha | scenes | PSNR | bad-2 unoccluded | bad-2 all | \
                                  interior PSNR | border PSNR | match ms |\n|---|---|---|---|---|---|---|---|---|\n";

impl Evaluation {
    /// The rows as CSV, a header of [`COLUMNS`] first.
    pub fn csv(&self) -> String {
        let mut text = COLUMNS.join(",") + "\n";
        for row in &self.rows {
            text += &(row.fields().join(",") + "\n");
        }
        text
    }

    /// The mean rows as lines of the README's quality table ([`SUMMARY_HEADER`]): PSNR before
    /// → after removal, bad-2 in percent, interior and border PSNR before removal, and the
    /// matching time, so runs with different disparities stack into one table.
    pub fn summary(&self) -> String {
        let mut text = String::new();
        for mean in self.rows.iter().filter(|row| row.view.is_empty()) {
            let scenes =
                self.rows.iter().filter(|row| !row.view.is_empty() && row.alpha == mean.alpha).count();
            let percent = |field: fn(&BadPixels) -> f64| {
                mean.bad.as_ref().map_or_else(|| "–".to_owned(), |bad| format!("{:.2}%", 100.0 * field(bad)))
            };
            let decibels = |value: Option<f64>| value.map_or_else(|| "–".to_owned(), |db| format!("{db:.2}"));
            let _ = writeln!(
                text,
                "| {} | {} | {scenes} | {:.2} → {:.2} | {} | {} | {} | {} | {:.0} |",
                self.label,
                mean.alpha,
                mean.psnr_before,
                mean.psnr_after,
                percent(|bad| bad.bad2_unoccluded),
                percent(|bad| bad.bad2_all),
                decibels(mean.psnr_interior),
                decibels(mean.psnr_border),
                mean.match_ms
            );
        }
        text
    }

    /// The settings, the [`summary`](Self::summary), the rows as a Markdown table and, when
    /// `figures` are given, a list of them (linked as `figures/<stem>.png`).
    pub fn markdown(&self, figures: &[Sidecar]) -> String {
        let mut text = String::new();
        let _ = writeln!(text, "{}. PSNR in dB (RGB, peak 1, all pixels).\n", self.settings);
        let _ = writeln!(text, "{SUMMARY_HEADER}{}", self.summary());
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

/// Runs `options` on every scene of `data` (a folder in the Middlebury layout) that has the
/// pair and targets asked for, calling `each` with every result as it comes (in index order,
/// then by the target's position); an error from `each` ends the run. An alpha outside what
/// the synthesis accepts is the synthesis's error, naming the scene.
pub fn evaluate(
    data: &Path,
    options: &EvalOptions,
    mut each: impl FnMut(Scored<'_>) -> Result<()>,
) -> Result<Evaluation> {
    let scenes = chosen_scenes(data, &options.scenes)?;
    let mut rows = Vec::new();
    for scene in &scenes {
        let Some(pair) = Pair::of(scene, options.pair.as_ref()) else { continue };
        if pair.left.path == pair.right.path {
            return Err(Error::SameViewTwice(pair.left.name()));
        }
        let targets = pair.targets(scene, &options.targets, &options.alphas);
        if targets.is_empty() {
            continue;
        }
        let inputs = load(scene, &pair, options)
            .context_with(|| format!("scene {} in {}", scene.name, scene.folder.display()))?;
        for target in &targets {
            let truth = read_image(&target.view.path)?;
            let run = Run { scene, pair: &pair, inputs: &inputs, target, truth: &truth };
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
        return Err(Error::NothingToEvaluate { data: data.to_owned(), wanted: options.wanted() });
    }
    // The alphas asked for first, in their order, then any others the named targets gave.
    let mut alphas = options.alphas.clone();
    for row in &rows {
        if !alphas.contains(&row.alpha) {
            alphas.push(row.alpha);
        }
    }
    Ok(Evaluation {
        rows: with_means(&rows, &alphas),
        settings: options.settings(),
        label: options.disparity_label(),
    })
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
    /// The index pair's ground-truth maps, unknowns filled, for the border strips.
    truth_left: Plane,
    truth_right: Plane,
    /// The left map's errors, when the pair's left view has a ground truth.
    bad: Option<BadPixels>,
}

fn load(scene: &Scene, pair: &Pair, options: &EvalOptions) -> Result<Inputs> {
    let left = read_image(&pair.left.path)?;
    let right = read_image(&pair.right.path)?;
    let truth_left = read_middlebury_disparity(&scene.disparity_left, scene.divisor)?;
    let truth_right = read_middlebury_disparity(&scene.disparity_right, scene.divisor)?;
    let start = Instant::now();
    let (disparity_left, disparity_right, match_ms) = match &options.disparity {
        DisparitySource::Gt if !pair.is_index_pair(scene) => {
            let name = |path: &Path| path.file_name().unwrap_or_default().to_string_lossy().into_owned();
            return Err(Error::NoGroundTruthForPair {
                scene: scene.name.clone(),
                index_left: name(&scene.left),
                index_right: name(&scene.right),
                left: pair.left.name(),
                right: pair.right.name(),
            });
        }
        DisparitySource::Gt => {
            (fill_unknown_disparity(&truth_left), fill_unknown_disparity(&truth_right), 0.0)
        }
        DisparitySource::Match => {
            let (matched, _) = compute_disparities(&left, &right, &options.disparity_settings())
                .context_with(|| format!("matching scene {}", scene.name))?;
            (matched.left, matched.right, ms(start))
        }
        DisparitySource::External(root) => {
            let maps = external::read(root, scene, pair, left.size())?;
            let filled = (fill_unknown_disparity(&maps.left), fill_unknown_disparity(&maps.right));
            (filled.0, filled.1, maps.match_ms.unwrap_or(0.0))
        }
    };
    let bad = pair_truth_left(scene, pair, &truth_left)
        .and_then(|truth| bad_pixels(&disparity_left, &truth, &unoccluded(&truth_left, &truth_right)));
    Ok(Inputs {
        left,
        right,
        disparity_left,
        disparity_right,
        match_ms,
        truth_left: fill_unknown_disparity(&truth_left),
        truth_right: fill_unknown_disparity(&truth_right),
        bad,
    })
}

/// The ground truth of the pair's left view: the index's left map scaled by the pair's
/// baseline (disparity is proportional to it), when the pair's left view is the index's;
/// `None` otherwise (the maps exist for the index's two views only). Its occlusions are
/// those of the index pair, a superset of a narrower pair's.
fn pair_truth_left(scene: &Scene, pair: &Pair, truth_left: &Plane) -> Option<Plane> {
    (pair.left.path == scene.left).then(|| {
        let (width, height) = truth_left.size();
        Plane::from_fn(width, height, |x, y| truth_left.get(x, y) * pair.baseline())
    })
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
    pair: &'a Pair,
    inputs: &'a Inputs,
    target: &'a Target,
    truth: &'a Image,
}

impl Run<'_> {
    /// Stages 1–4, timed and scored.
    fn score(&self, options: &EvalOptions) -> Result<(Row, Outcome)> {
        let Run { scene, pair, inputs, target, truth } = *self;
        let alpha = target.alpha;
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
        let border = border_mask(
            &inputs.truth_left,
            &inputs.truth_right,
            target.view.position,
            [pair.left.position, pair.right.position],
        )
        .context_with(|| format!("border strips of scene {}", scene.name))?;
        let row = Row {
            scene: scene.name.clone(),
            view: target.view.name(),
            alpha,
            psnr_before: psnr(truth, &view.image, 1.0)?,
            psnr_after: psnr(truth, &removed, 1.0)?,
            ssim_before: ssim(truth, &view.image, 1.0)?,
            ssim_after: ssim(truth, &removed, 1.0)?,
            psnr_interior: psnr_where(truth, &view.image, &border, false),
            psnr_border: psnr_where(truth, &view.image, &border, true),
            border_fraction: border.iter().filter(|&&inside| inside).count() as f64 / border.len() as f64,
            bad: inputs.bad,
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
