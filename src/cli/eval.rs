//! `interaxial eval`: measures the pipeline against real captured views.
//!
//! Reads a folder in the layout of the shared Middlebury set (an index `scenes.tsv` and one
//! folder per scene), runs disparities → backward maps → synthesis → confidence → diffusion
//! on every scene and every requested alpha that has a ground-truth view, and writes
//! `eval.csv` and `eval.md` (per scene PSNR and SSIM before and after artifact removal, the
//! fraction of pixels removal changed, time per stage; means at the bottom). With
//! `--figures`, also one PNG and JSON sidecar per scene and alpha in `figures/` (see
//! [`eval_figures`](super::eval_figures)), linked from `eval.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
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
use interaxial_io::{PngDepth, read_image, read_middlebury_disparity, write_png};

use super::eval_figures::{self, Figure, FigureInputs};
use super::run::write_atomically;

/// Where the disparities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DisparitySource {
    /// The scene's ground-truth maps (unknown pixels filled along the scanline).
    Gt,
    /// The paper's block matcher on the two views.
    Match,
}

/// Arguments of `interaxial eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Folder with `scenes.tsv` and one folder per scene (the shared Middlebury layout).
    #[arg(long)]
    data: PathBuf,
    /// Comma-separated alphas; each scene runs at those it has a ground-truth view for.
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,0.75")]
    alpha: Vec<f32>,
    /// Disparities: ground truth, or the block matcher's.
    #[arg(long, value_enum, default_value = "gt")]
    disparity: DisparitySource,
    /// Synthesis mode: `paper` or `enhanced`.
    #[arg(long, default_value = SynthesisMode::DEFAULT.name(), value_parser = parse_mode)]
    mode: SynthesisMode,
    /// Artifact detection of the confidence stage.
    #[arg(long, default_value = Detection::DEFAULT.name(), value_parser = parse_detection)]
    detection: Detection,
    /// Replace the detection's map by the pixels whose error against the ground truth (mean
    /// absolute difference over the colour channels, on [0, 1] images) exceeds this value,
    /// each with conductance 1: a detection that knows the answer, so its gain bounds what any
    /// detection can gain with this artifact removal.
    #[arg(long, value_parser = parse_oracle_threshold)]
    oracle_mask: Option<f32>,
    /// The mode without these improvements (comma-separated: foreground_growth,
    /// keep_nearer, cubic_sampling, background_fill, edge_smoothing), to measure each one.
    #[arg(long, value_delimiter = ',')]
    without: Vec<String>,
    /// The mode plus these improvements (same names).
    #[arg(long, value_delimiter = ',')]
    with: Vec<String>,
    /// Only these scenes (comma-separated names from `scenes.tsv`); default: all.
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Post-processing of the block matcher's disparities (`none`, `weighted_median`);
    /// default: the `match` node's (`weighted_median`) in enhanced mode, `none` in paper mode.
    #[arg(long, value_parser = parse_refinement)]
    refine: Option<Refinement>,
    /// Largest disparity the block matcher searches; default: the scene's ground-truth
    /// maximum rounded up to a multiple of 16 (the range Middlebury publishes with a scene).
    #[arg(long)]
    max_disp: Option<usize>,
    /// Folder for `eval.csv` and `eval.md` (and `figures/`).
    #[arg(long, default_value = "interaxial-eval")]
    out: PathBuf,
    /// Also write one PNG and JSON sidecar per scene and alpha in `figures/`, linked from
    /// `eval.md`.
    #[arg(long, long_help = figures_help())]
    figures: bool,
}

fn figures_help() -> String {
    format!(
        "Also write, per scene and alpha, `figures/<scene>_a<alpha>.png` (alpha with 2 decimals or more) \
         and a `.json` sidecar beside it (the crop windows, their PSNR before and after removal, \
         every panel's and tile's rectangle in the PNG), linked from `eval.md`. The PNG: {}",
        eval_figures::description()
    )
}

fn parse_mode(text: &str) -> Result<SynthesisMode, String> {
    SynthesisMode::from_name(text).map_err(|err| err.to_string())
}

fn parse_refinement(text: &str) -> Result<Refinement, String> {
    Refinement::from_name(text).map_err(|err| err.to_string())
}

fn parse_detection(text: &str) -> Result<Detection, String> {
    Detection::from_name(text).map_err(|err| err.to_string())
}

fn parse_oracle_threshold(text: &str) -> Result<f32, String> {
    let value: f32 = text.parse().map_err(|_| format!("`{text}` is not a number"))?;
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(format!("the oracle threshold must be a finite number >= 0, not {text}"))
    }
}

/// The conductance map of `--oracle-mask`: 1 where the mean absolute difference of `view`
/// and `truth` over the channels exceeds `threshold`, else 0.
fn oracle_mask(view: &Image, truth: &Image, threshold: f32) -> anyhow::Result<Plane> {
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

/// One scene of the index.
#[derive(Debug, Clone)]
struct Scene {
    name: String,
    folder: PathBuf,
    left: PathBuf,
    right: PathBuf,
    disparity_left: PathBuf,
    disparity_right: PathBuf,
    divisor: f32,
    /// Ground-truth views and their alpha.
    views: Vec<(f32, PathBuf)>,
}

/// Reads `scenes.tsv`: columns scene, set, size, WxH, left, right, disp_left, disp_right,
/// divisor, ground-truth views (`file@alpha,…`). Scenes without a right disparity map or a
/// ground-truth view are left out.
fn read_index(data: &Path) -> anyhow::Result<Vec<Scene>> {
    let index_path = data.join("scenes.tsv");
    let text = std::fs::read_to_string(&index_path)
        .with_context(|| format!("cannot read the scene index {}", index_path.display()))?;
    let mut scenes = Vec::new();
    for (line_number, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split('\t').collect();
        if fields.len() < 10 {
            bail!("{}:{}: expected at least 10 tab-separated columns", index_path.display(), line_number + 1);
        }
        let views: Vec<(f32, PathBuf)> = fields[9]
            .split(',')
            .filter_map(|item| {
                let (file, alpha) = item.split_once('@')?;
                Some((alpha.trim().parse().ok()?, PathBuf::from(file.trim())))
            })
            .collect();
        if fields[7] == "-" || views.is_empty() {
            continue;
        }
        let folder = data.join(fields[0]);
        let divisor: f32 = fields[8].parse().with_context(|| {
            format!("{}:{}: bad disparity divisor {:?}", index_path.display(), line_number + 1, fields[8])
        })?;
        scenes.push(Scene {
            name: fields[0].to_owned(),
            left: folder.join(fields[4]),
            right: folder.join(fields[5]),
            disparity_left: folder.join(fields[6]),
            disparity_right: folder.join(fields[7]),
            divisor,
            views: views.into_iter().map(|(alpha, file)| (alpha, folder.join(file))).collect(),
            folder,
        });
    }
    Ok(scenes)
}

/// Milliseconds since `start`.
fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// The figures of one scene at one alpha.
#[derive(Debug, Clone, Default)]
struct Row {
    scene: String,
    alpha: f32,
    psnr_before: f64,
    psnr_after: f64,
    ssim_before: f64,
    ssim_after: f64,
    changed_fraction: f64,
    match_ms: f64,
    backward_maps_ms: f64,
    synthesize_ms: f64,
    confidence_ms: f64,
    diffuse_ms: f64,
}

/// The two views and their disparities, ready for any alpha.
struct Inputs {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    match_ms: f64,
}

fn load(scene: &Scene, args: &EvalArgs) -> anyhow::Result<Inputs> {
    let left = read_image(&scene.left)?;
    let right = read_image(&scene.right)?;
    let truth_left = read_middlebury_disparity(&scene.disparity_left, scene.divisor)?;
    let truth_right = read_middlebury_disparity(&scene.disparity_right, scene.divisor)?;
    let start = Instant::now();
    let (disparity_left, disparity_right) = match args.disparity {
        DisparitySource::Gt => (fill_unknown_disparity(&truth_left), fill_unknown_disparity(&truth_right)),
        DisparitySource::Match => {
            let max_truth = truth_left.data().iter().copied().filter(|v| v.is_finite()).fold(0.0, f32::max);
            let max_disparity = args.max_disp.unwrap_or(((max_truth / 16.0).ceil() as usize).max(1) * 16);
            let params = MatchParams { max_disparity, ..MatchParams::DEFAULT };
            let pair = block_match(&left, &right, &params)
                .with_context(|| format!("block matching scene {}", scene.name))?;
            // The `match` node's refinement in enhanced mode; the paper's matcher as it is in paper mode.
            let refinement = args.refine.unwrap_or(match args.mode {
                SynthesisMode::Paper => Refinement::None,
                SynthesisMode::Enhanced => Refinement::DEFAULT,
            });
            let pair = refine_pair(&left, &right, pair, refinement)?;
            (pair.left, pair.right)
        }
    };
    let match_ms = if args.disparity == DisparitySource::Match { ms(start) } else { 0.0 };
    Ok(Inputs { left, right, disparity_left, disparity_right, match_ms })
}

/// The mode's improvements minus `--without`.
fn enhancements(args: &EvalArgs) -> anyhow::Result<Enhancements> {
    let mut enhancements = args.mode.enhancements();
    for name in &args.with {
        enhancements.set(name, true)?;
    }
    for name in &args.without {
        enhancements.set(name, false)?;
    }
    Ok(enhancements)
}

/// The images of one run, for the figures.
struct Outcome {
    view: Image,
    confidence: Plane,
    removed: Image,
}

fn evaluate(
    scene: &Scene,
    inputs: &Inputs,
    alpha: f32,
    truth: &Image,
    args: &EvalArgs,
) -> anyhow::Result<(Row, Outcome)> {
    let context = || format!("scene {} at alpha {alpha}", scene.name);
    let start = Instant::now();
    let params = BackwardMapParams { alpha, mode: args.mode, ..BackwardMapParams::DEFAULT };
    let enhancements = enhancements(args)?;
    let maps = backward_maps_with(&inputs.disparity_left, &inputs.disparity_right, &params, enhancements)
        .with_context(context)?;
    let backward_maps_ms = ms(start);
    let start = Instant::now();
    let view = synthesize_with(&inputs.left, &inputs.right, &maps, enhancements).with_context(context)?;
    let synthesize_ms = ms(start);
    truth.expect_same_shape(&format!("synthesized view of scene {}", scene.name), &view.image)?;
    let start = Instant::now();
    let confidence_params = ConfidenceParams { detection: args.detection, ..ConfidenceParams::DEFAULT };
    let map = confidence(&view.image, &inputs.left, &inputs.right, &maps, &confidence_params)
        .with_context(context)?;
    let map = match args.oracle_mask {
        Some(threshold) => oracle_mask(&view.image, truth, threshold)?,
        None => map,
    };
    let confidence_ms = ms(start);
    let start = Instant::now();
    let removed = diffuse(&view.image, &map, &DiffusionParams::DEFAULT).with_context(context)?.image;
    let diffuse_ms = ms(start);
    let pixels = view.image.width() * view.image.height();
    let changed = (0..pixels)
        .filter(|&i| {
            view.image.planes().iter().zip(removed.planes()).any(|(a, b)| a.data()[i] != b.data()[i])
        })
        .count();
    let row = Row {
        scene: scene.name.clone(),
        alpha,
        psnr_before: psnr(truth, &view.image, 1.0)?,
        psnr_after: psnr(truth, &removed, 1.0)?,
        ssim_before: ssim(truth, &view.image, 1.0)?,
        ssim_after: ssim(truth, &removed, 1.0)?,
        changed_fraction: changed as f64 / pixels as f64,
        match_ms: inputs.match_ms,
        backward_maps_ms,
        synthesize_ms,
        confidence_ms,
        diffuse_ms,
    };
    Ok((row, Outcome { view: view.image, confidence: map, removed }))
}

const COLUMNS: [&str; 12] = [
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
    fn fields(&self) -> Vec<String> {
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
    fn mean(rows: &[&Row], alpha: f32) -> Row {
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

/// The rows followed by one mean row per alpha.
fn with_means(rows: &[Row], alphas: &[f32]) -> Vec<Row> {
    let mut all = rows.to_vec();
    for &alpha in alphas {
        let at: Vec<&Row> = rows.iter().filter(|row| row.alpha == alpha).collect();
        if !at.is_empty() {
            all.push(Row::mean(&at, alpha));
        }
    }
    all
}

fn csv(rows: &[Row]) -> String {
    let mut text = COLUMNS.join(",") + "\n";
    for row in rows {
        text += &(row.fields().join(",") + "\n");
    }
    text
}

/// What was run: disparity source, mode (with its changes) and detection.
fn settings(args: &EvalArgs) -> String {
    format!(
        "Disparities: {:?}, mode: {}{}, detection: {}{}",
        args.disparity,
        args.mode.name(),
        [("with", &args.with), ("without", &args.without)]
            .iter()
            .filter(|(_, names)| !names.is_empty())
            .map(|(word, names)| format!(" {word} {}", names.join(", ")))
            .collect::<String>(),
        args.detection.name(),
        args.oracle_mask
            .map(|threshold| format!(" replaced by the oracle mask (ground-truth error > {threshold})"))
            .unwrap_or_default()
    )
}

fn markdown(rows: &[Row], figures: &[eval_figures::Sidecar], args: &EvalArgs) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "{}. PSNR in dB (RGB, peak 1, all pixels).\n", settings(args));
    let _ = writeln!(text, "| {} |", COLUMNS.join(" | "));
    let _ = writeln!(text, "|{}", "---|".repeat(COLUMNS.len()));
    for row in rows {
        let fields = row.fields();
        let _ = writeln!(text, "| {} |", fields.join(" | "));
    }
    if !figures.is_empty() {
        text += &figure_index(figures);
    }
    text
}

/// The Markdown list of figures: a link to each and its crops (window, mean error before →
/// after removal).
fn figure_index(figures: &[eval_figures::Sidecar]) -> String {
    let mut text = format!(
        "\nFigures: {} Below: each crop's window (`x,y size` in image pixels) and its PSNR \
         before → after removal.\n\n",
        eval_figures::description()
    );
    for figure in figures {
        let stem = eval_figures::file_stem(&figure.scene, figure.alpha);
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

/// Composes and writes the figure of one scene at one alpha (PNG and JSON sidecar).
fn write_figure(
    scene: &Scene,
    alpha: f32,
    outcome: &Outcome,
    truth: &Image,
    args: &EvalArgs,
) -> anyhow::Result<eval_figures::Sidecar> {
    let inputs = FigureInputs {
        before: &outcome.view,
        after: &outcome.removed,
        truth,
        confidence: &outcome.confidence,
    };
    let Figure { image, sidecar } = eval_figures::compose(inputs, &scene.name, alpha, &settings(args));
    let folder = args.out.join("figures");
    std::fs::create_dir_all(&folder).with_context(|| format!("cannot create {}", folder.display()))?;
    let stem = eval_figures::file_stem(&scene.name, alpha);
    write_png(&folder.join(format!("{stem}.png")), &image, PngDepth::Eight)?;
    let json = serde_json::to_string_pretty(&sidecar)? + "\n";
    write_atomically(&folder.join(format!("{stem}.json")), json.as_bytes())?;
    Ok(sidecar)
}

/// Runs `interaxial eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<ExitCode> {
    for &alpha in &args.alpha {
        BackwardMapParams::ALPHA.check(f64::from(alpha))?;
    }
    let mut scenes = read_index(&args.data)?;
    if !args.scenes.is_empty() {
        for name in &args.scenes {
            if !scenes.iter().any(|scene| &scene.name == name) {
                bail!(
                    "scene {name:?} is not in {} (or has no ground-truth view)",
                    args.data.join("scenes.tsv").display()
                );
            }
        }
        scenes.retain(|scene| args.scenes.contains(&scene.name));
    }
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    for scene in &scenes {
        let wanted: Vec<&(f32, PathBuf)> = scene
            .views
            .iter()
            .filter(|(alpha, _)| args.alpha.iter().any(|a| (a - alpha).abs() < 1e-6))
            .collect();
        if wanted.is_empty() {
            continue;
        }
        let inputs = load(scene, &args)
            .with_context(|| format!("scene {} in {}", scene.name, scene.folder.display()))?;
        for (alpha, truth_path) in wanted {
            let truth = read_image(truth_path)?;
            let (row, outcome) = evaluate(scene, &inputs, *alpha, &truth, &args)?;
            if args.figures {
                figures.push(write_figure(scene, *alpha, &outcome, &truth, &args)?);
            }
            eprintln!(
                "{:<12} alpha {:<4} PSNR {:.2} -> {:.2} dB, SSIM {:.4} -> {:.4}",
                row.scene, row.alpha, row.psnr_before, row.psnr_after, row.ssim_before, row.ssim_after
            );
            rows.push(row);
        }
    }
    if rows.is_empty() {
        bail!("no scene in {} has a ground-truth view at alpha {:?}", args.data.display(), args.alpha);
    }
    let all = with_means(&rows, &args.alpha);
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    write_atomically(&args.out.join("eval.csv"), csv(&all).as_bytes())?;
    let table = markdown(&all, &figures, &args);
    write_atomically(&args.out.join("eval.md"), table.as_bytes())?;
    print!("{table}");
    Ok(ExitCode::SUCCESS)
}
