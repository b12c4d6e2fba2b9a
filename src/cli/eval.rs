//! `interaxial eval`: measures the pipeline against real captured views.
//!
//! Reads a folder in the layout of the shared Middlebury set (an index `scenes.tsv` and one
//! folder per scene), runs disparities → backward maps → synthesis → confidence → diffusion
//! on every scene and every requested alpha (or named target view) that has a ground-truth
//! view, from the index pair or any pair named, and writes `eval.csv` and `eval.md` (per
//! scene PSNR and SSIM before and after artifact removal, interior and border-strip PSNR, the
//! disparities' bad pixels, the fraction of pixels removal changed, time per stage; means at
//! the bottom). With
//! `--figures`, also one PNG and JSON sidecar per scene and alpha in `figures/` (see
//! [`interaxial_eval::figures`]), linked from `eval.md`. The work is the library's
//! ([`interaxial_eval::scores`]); this module turns the command line into its options.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use interaxial_core::backward_map::SynthesisMode;
use interaxial_core::confidence::Detection;
use interaxial_core::refine::Refinement;
use interaxial_eval::{EvalOptions, Matcher, evaluate, figures, scores};

use super::UsageError;

/// Where the disparities come from: the command line's names of [`scores::DisparitySource`]
/// (external maps are `--disparities-from`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DisparitySource {
    /// The scene's ground-truth maps (unknown pixels filled along the scanline); the index
    /// pair only.
    Gt,
    /// The matcher chosen by `--matcher` on the two views.
    Match,
}

/// The command line's names of [`Matcher`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MatcherName {
    /// What users get: the default method over an estimated range, default refinement.
    Default,
    /// The paper's block matcher over the estimated range, default refinement.
    Block,
    /// The paper's block matcher as the paper ran it: 0..=64, no refinement.
    Paper,
}

/// Arguments of `interaxial eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Folder with `scenes.tsv` and one folder per scene (the shared Middlebury layout).
    #[arg(long)]
    data: PathBuf,
    /// Comma-separated alphas from the pair; each scene runs at the views it has there
    /// (from `--pair view1,view3`, view4 is 1.5 and view5 is 2).
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,0.75", allow_negative_numbers = true)]
    alpha: Vec<f32>,
    /// The two views to start from (comma-separated names, with or without extension, e.g.
    /// `view1,view3`); default: each scene's pair in `scenes.tsv`. Scenes without them are
    /// left out.
    #[arg(long, value_delimiter = ',')]
    pair: Vec<String>,
    /// The views to synthesize (comma-separated names), at the alpha their positions give
    /// from the pair, in place of `--alpha`. Scenes without them are left out.
    #[arg(long, value_delimiter = ',', conflicts_with = "alpha")]
    target: Vec<String>,
    /// Disparities: ground truth, or the matcher's (`--matcher`).
    #[arg(long, value_enum, default_value = "gt")]
    disparity: DisparitySource,
    /// The matcher of `--disparity match`: `default` (what the `match` node gives),
    /// `block` (the paper's block matcher with the default range and refinement) or `paper`
    /// (the paper's block matcher as the paper ran it).
    #[arg(long, value_enum, default_value = "default")]
    matcher: MatcherName,
    /// Score the disparity maps another tool wrote into this folder, in place of `--disparity`:
    /// `<folder>/<Scene>/<left>_<right>/left.pfm` and `right.pfm` (or `.exr`, or `.png` in the
    /// scene's divisor), e.g. `Art/view1_view5/left.pfm`; see the README's quality section.
    #[arg(long, conflicts_with = "disparity")]
    disparities_from: Option<PathBuf>,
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
    /// keep_nearer, cubic_sampling, background_fill, background_beyond, texture_fill,
    /// edge_smoothing), to measure each one.
    #[arg(long, value_delimiter = ',')]
    without: Vec<String>,
    /// The mode plus these improvements (same names).
    #[arg(long, value_delimiter = ',')]
    with: Vec<String>,
    /// Only these scenes (comma-separated names from `scenes.tsv`); default: all.
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Post-processing of the matched disparities (`none`, `weighted_median`, `subpixel`); default: the
    /// matcher's.
    #[arg(long, value_parser = parse_refinement)]
    refine: Option<Refinement>,
    /// Smallest disparity the matcher searches; default: the matcher's (estimated, or 0).
    #[arg(long, allow_negative_numbers = true)]
    min_disp: Option<i32>,
    /// Largest disparity the matcher searches; default: the matcher's (estimated, or 64).
    #[arg(long, allow_negative_numbers = true)]
    max_disp: Option<i32>,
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
        figures::description()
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

impl EvalArgs {
    /// The library's options; a `--pair` must name two views.
    fn options(&self) -> anyhow::Result<EvalOptions> {
        let pair = match &self.pair[..] {
            [] => None,
            [left, right] => Some([left.clone(), right.clone()]),
            other => {
                let problem = format!("--pair takes two views (left,right), not {}", other.len());
                return Err(UsageError(problem).into());
            }
        };
        Ok(EvalOptions {
            alphas: self.alpha.clone(),
            pair,
            targets: self.target.clone(),
            disparity: match (&self.disparities_from, self.disparity) {
                (Some(folder), _) => scores::DisparitySource::External(folder.clone()),
                (None, DisparitySource::Gt) => scores::DisparitySource::Gt,
                (None, DisparitySource::Match) => scores::DisparitySource::Match,
            },
            matcher: match self.matcher {
                MatcherName::Default => Matcher::Default,
                MatcherName::Block => Matcher::Block,
                MatcherName::Paper => Matcher::Paper,
            },
            mode: self.mode,
            detection: self.detection,
            oracle_mask: self.oracle_mask,
            without: self.without.clone(),
            with: self.with.clone(),
            scenes: self.scenes.clone(),
            refine: self.refine,
            min_disp: self.min_disp,
            max_disp: self.max_disp,
        })
    }
}

/// Runs `interaxial eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<ExitCode> {
    let options = args.options()?;
    let settings = options.settings();
    let figure_folder = args.out.join("figures");
    let mut sidecars = Vec::new();
    let evaluation = evaluate(&args.data, &options, |scored| {
        if args.figures {
            let figure = scored.figure(&settings);
            figures::write(&figure_folder, &figure)?;
            sidecars.push(figure.sidecar);
        }
        let row = scored.row;
        let decibels = |value: Option<f64>| value.map_or_else(|| "-".to_owned(), |db| format!("{db:.2}"));
        eprintln!(
            "{:<12} {} alpha {:<4} PSNR {:.2} -> {:.2} dB (interior {}, border {}), SSIM {:.4} -> {:.4}{}",
            row.scene,
            row.view,
            row.alpha,
            row.psnr_before,
            row.psnr_after,
            decibels(row.psnr_interior),
            decibels(row.psnr_border),
            row.ssim_before,
            row.ssim_after,
            row.bad.map(|bad| format!(", bad-2 {:.2}%", 100.0 * bad.bad2_all)).unwrap_or_default()
        );
        Ok(())
    })?;
    let table = evaluation.write(&args.out, &sidecars)?;
    print!("{table}");
    Ok(ExitCode::SUCCESS)
}
