//! `interaxial eval`: measures the pipeline against real captured views.
//!
//! Reads a folder in the layout of the shared Middlebury set (an index `scenes.tsv` and one
//! folder per scene), runs disparities → backward maps → synthesis → confidence → diffusion
//! on every scene and every requested alpha that has a ground-truth view, and writes
//! `eval.csv` and `eval.md` (per scene PSNR and SSIM before and after artifact removal, the
//! fraction of pixels removal changed, time per stage; means at the bottom). With
//! `--figures`, also one PNG and JSON sidecar per scene and alpha in `figures/` (see
//! [`interaxial_eval::figures`]), linked from `eval.md`. The work is the library's
//! ([`interaxial_eval::scores`]); this module turns the command line into its options.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use interaxial_core::backward_map::SynthesisMode;
use interaxial_core::confidence::Detection;
use interaxial_core::refine::Refinement;
use interaxial_eval::{EvalOptions, evaluate, figures, scores};

/// Where the disparities come from: the command line's names of [`scores::DisparitySource`].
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
    /// The library's options.
    fn options(&self) -> EvalOptions {
        EvalOptions {
            alphas: self.alpha.clone(),
            disparity: match self.disparity {
                DisparitySource::Gt => scores::DisparitySource::Gt,
                DisparitySource::Match => scores::DisparitySource::Match,
            },
            mode: self.mode,
            detection: self.detection,
            oracle_mask: self.oracle_mask,
            without: self.without.clone(),
            with: self.with.clone(),
            scenes: self.scenes.clone(),
            refine: self.refine,
            max_disp: self.max_disp,
        }
    }
}

/// Runs `interaxial eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<ExitCode> {
    let options = args.options();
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
        eprintln!(
            "{:<12} alpha {:<4} PSNR {:.2} -> {:.2} dB, SSIM {:.4} -> {:.4}",
            row.scene, row.alpha, row.psnr_before, row.psnr_after, row.ssim_before, row.ssim_after
        );
        Ok(())
    })?;
    let table = evaluation.write(&args.out, &sidecars)?;
    print!("{table}");
    Ok(ExitCode::SUCCESS)
}
