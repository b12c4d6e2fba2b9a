//! `interaxial demo`: the whole method on the built-in synthetic scene, as a built-in
//! pipeline. Runs it twice over — with the scene's exact disparities and with the block
//! matcher's — and compares both results with the exact view, before and after artifact removal.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use interaxial_core::scene::{self, SyntheticScene};
use interaxial_graph::builder::PipelineText;
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::{self, LoadOptions};

use super::UsageError;
use super::run::{Job, execute, finish, graph_error, parse_overrides};
use super::synth::metric;

/// Arguments of `interaxial demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Where the images go.
    #[arg(long, value_name = "DIR", default_value = "interaxial-demo")]
    out: PathBuf,
    /// Size of the synthetic scene, `WIDTHxHEIGHT`.
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Position of the new view.
    #[arg(long, value_name = "A")]
    alpha: Option<f64>,
    /// Override a parameter of the built-in pipeline (repeatable).
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    set: Vec<String>,
    /// Write the run report (per-node timings) as JSON.
    #[arg(long, value_name = "REPORT.json")]
    report: Option<PathBuf>,
    /// Print the plan and stop.
    #[arg(long)]
    explain: bool,
}

fn parse_size(text: &str) -> anyhow::Result<(usize, usize)> {
    let parsed =
        text.split_once(['x', 'X']).and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
    match parsed {
        Some((width, height)) if width > 0 && height > 0 => Ok((width, height)),
        _ => Err(UsageError(format!("--size `{text}`: expected WIDTHxHEIGHT, e.g. 1920x1080")).into()),
    }
}

/// The two chains (exact and matched disparities) from the scene to the cleaned view.
fn pipeline_text(
    width: usize,
    height: usize,
    alpha: Option<f64>,
    max_disparity: usize,
    out: &std::path::Path,
) -> PipelineText {
    let file = |name: &str| out.join(name).display().to_string();
    let mut text = PipelineText::new();
    text.node("scene", "scene").integer("width", width as i64).integer("height", height as i64);
    if let Some(alpha) = alpha {
        text.number("alpha", alpha);
    }
    text.node("match", "match")
        .input("left", "scene.left")
        .input("right", "scene.right")
        .integer("max_disparity", max_disparity as i64);
    for (suffix, source) in [("", "match"), ("_gt", "scene")] {
        let node = |name: &str| format!("{name}{suffix}");
        text.node(&node("backward_maps"), "backward_maps")
            .input("disparity_left", &format!("{source}.disparity_left"))
            .input("disparity_right", &format!("{source}.disparity_right"));
        if let Some(alpha) = alpha {
            text.number("alpha", alpha);
        }
        let maps = format!("{}.maps", node("backward_maps"));
        text.node(&node("synthesize"), "synthesize")
            .input("left", "scene.left")
            .input("right", "scene.right")
            .input("maps", &maps);
        let raw = format!("{}.image", node("synthesize"));
        text.node(&node("confidence"), "confidence")
            .input("image", &raw)
            .input("left", "scene.left")
            .input("right", "scene.right")
            .input("maps", &maps);
        text.node(&node("diffuse"), "diffuse")
            .input("image", &raw)
            .input("confidence", &format!("{}.confidence", node("confidence")));
        let clean = format!("{}.image", node("diffuse"));
        text.node(&node("compare_before"), "compare").input("image", &raw).input("reference", "scene.view");
        text.node(&node("compare_after"), "compare").input("image", &clean).input("reference", "scene.view");
    }
    text.node("write_left", "write").input("image", "scene.left").text("path", &file("left.exr"));
    text.node("write_raw", "write").input("image", "synthesize.image").text("path", &file("right_raw.exr"));
    text.node("write_clean", "write").input("image", "diffuse.image").text("path", &file("right_clean.exr"));
    text.node("write_confidence", "write")
        .input("image", "confidence.confidence")
        .text("path", &file("confidence.exr"));
    text.node("preview", "side_by_side").input("left", "scene.left").input("right", "diffuse.image");
    text.node("write_preview", "write").input("image", "preview.image").text("path", &file("preview.png"));
    text
}

pub fn main(args: DemoArgs) -> anyhow::Result<ExitCode> {
    let (width, height) = match &args.size {
        Some(text) => parse_size(text)?,
        None => (scene::DEFAULT_WIDTH, scene::DEFAULT_HEIGHT),
    };
    let layout = SyntheticScene::new(width, height).map_err(|err| UsageError(format!("--size: {err}")))?;
    let max_disparity = layout.disparity_max().max(0.0).ceil() as usize + 1;
    let overrides = parse_overrides(&args.set)?;
    let catalog = Catalog::builtin();
    let options = LoadOptions { catalog: &catalog, overrides: &overrides, frames: None };
    let cwd = std::env::current_dir()?;
    let text = pipeline_text(width, height, args.alpha, max_disparity, &args.out);
    let graph = pipeline::parse(text.as_str(), "interaxial demo", &cwd, options).map_err(graph_error)?;
    let job = Job { explain: args.explain, report: args.report.clone(), quiet: true, ..Job::default() };
    let Some(outcome) = execute(&graph, &job)? else { return Ok(ExitCode::SUCCESS) };
    if outcome.ok() {
        print_table(&outcome.report, width, height);
        println!("\nwrote {}", args.out.display());
    }
    finish(&outcome)
}

fn print_table(report: &interaxial_graph::run::RunReport, width: usize, height: usize) {
    let show = |node: &str, name: &str, digits: usize| {
        metric(report, node, name).map_or_else(|| "inf".to_owned(), |v| format!("{v:.digits$}"))
    };
    println!("synthetic scene {width}x{height}, quality against the exact view:");
    println!(
        "  {:<22} {:>12} {:>12} {:>12} {:>12}",
        "disparities", "PSNR before", "PSNR after", "SSIM before", "SSIM after"
    );
    for (label, suffix) in [("exact (ground truth)", "_gt"), ("block matcher", "")] {
        println!(
            "  {label:<22} {:>9} dB {:>9} dB {:>12} {:>12}",
            show(&format!("compare_before{suffix}"), "psnr", 2),
            show(&format!("compare_after{suffix}"), "psnr", 2),
            show(&format!("compare_before{suffix}"), "ssim", 4),
            show(&format!("compare_after{suffix}"), "ssim", 4),
        );
    }
    println!("\nstage times (ms, with matched disparities; exact-disparity chain in brackets):");
    let ms = |node: &str| report.nodes.get(node).map_or(0.0, |total| total.total_ms);
    for stage in ["scene", "match", "backward_maps", "synthesize", "confidence", "diffuse"] {
        let gt = report.nodes.get(&format!("{stage}_gt")).map(|total| format!(" [{:.1}]", total.total_ms));
        println!("  {stage:<15} {:>9.1}{}", ms(stage), gt.unwrap_or_default());
    }
    let writes: f64 = report.nodes.values().filter(|t| t.type_name == "write").map(|t| t.total_ms).sum();
    println!("  {:<15} {writes:>9.1}", "write");
}
