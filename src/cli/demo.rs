//! `interaxial demo`: the whole method on the built-in synthetic scene, as a built-in
//! pipeline. Runs it twice over — with the scene's exact disparities and with the block
//! matcher's — and compares both results with the exact view, before and after artifact removal.
//!
//! `interaxial demo --frames N` runs the moving scene over N frames instead, with temporal
//! filtering off and on, and reports flicker beside PSNR (see [`super::shot`]); `--plot`
//! draws the flicker per frame as SVG.
//!
//! `interaxial demo --plates DIR` instead writes the input plates that the pipeline files of
//! `examples/` read, from the same scene (see [`write_plates`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::matcher::MatchMethod;
use interaxial_core::scene::{self, SyntheticScene};
use interaxial_graph::builder::GraphBuilder;
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::Graph;

use super::UsageError;
use super::run::{Job, execute, finish, graph_error, parse_overrides, write_atomically};
use super::synth::{add_write, metric};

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
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    alpha: Option<f64>,
    /// Override a parameter of the built-in pipeline (repeatable).
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    set: Vec<String>,
    /// Write the run report (per-node timings) as JSON; with `--frames`, the shot's figures
    /// (per chain and per frame: PSNR and flicker before and after artifact removal).
    #[arg(long, value_name = "REPORT.json")]
    report: Option<PathBuf>,
    /// Run the moving synthetic scene over frames 1 to N (exact and matched disparities,
    /// temporal filtering off and on) and print PSNR and flicker; writes no images.
    #[arg(long, value_name = "N", conflicts_with_all = ["set", "explain"])]
    frames: Option<usize>,
    /// With `--frames`: draw the flicker after artifact removal, per frame and chain, as SVG.
    #[arg(long, value_name = "PLOT.svg", requires = "frames")]
    plot: Option<PathBuf>,
    /// Print the plan and stop.
    #[arg(long)]
    explain: bool,
    /// Instead of running the demo, write the input plates of `examples/` into DIR (a PNG pair,
    /// stereo EXRs with Nuke disparity layers, EXR sequences); `--size` defaults to 320x180 here.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "alpha", "set", "report", "explain", "frames", "plot"])]
    plates: Option<PathBuf>,
}

/// Default size of the plates `--plates` writes: small, so the examples run in seconds, and with
/// disparities (at most 7% of the width) within the examples' `max_disparity = 32`.
const PLATE_SIZE: (usize, usize) = (320, 180);

/// The largest disparity the examples' block matchers look for (`max_disparity = 32`).
const EXAMPLE_MAX_DISPARITY: f32 = 32.0;

/// Frames of the per-view EXR sequence `shot010_%V.####.exr` (`examples/sequence.toml`).
const VIEW_SEQUENCE_FRAMES: std::ops::RangeInclusive<i64> = 1001..=1003;

/// Frames of the stereo EXR sequence `shot010.####.exr` (`examples/stereo_exr_sequence.toml`).
const STEREO_SEQUENCE_FRAMES: std::ops::RangeInclusive<i64> = 1..=8;

fn parse_size(text: &str) -> anyhow::Result<(usize, usize)> {
    let parsed =
        text.split_once(['x', 'X']).and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
    match parsed {
        Some((width, height)) if width > 0 && height > 0 => Ok((width, height)),
        _ => Err(UsageError(format!("--size `{text}`: expected WIDTHxHEIGHT, e.g. 1920x1080")).into()),
    }
}

/// The two chains (exact and matched disparities) from the scene to the cleaned view.
fn pipeline(
    width: usize,
    height: usize,
    alpha: Option<f64>,
    max_disparity: usize,
    out: &Path,
) -> GraphBuilder {
    let mut builder = Graph::builder("interaxial demo");
    builder.node("scene", "scene").param("width", width).param("height", height);
    if let Some(alpha) = alpha {
        builder.param("alpha", alpha).from_option("--alpha");
    }
    // The paper's block matcher over the scene's own range, as the demo's table names it
    // (`--set match.method=sgm` shows the default matcher).
    builder
        .node("match", "match")
        .connect("left", "scene.left")
        .connect("right", "scene.right")
        .param("method", MatchMethod::Block.name())
        .param("min_disparity", 0)
        .param("max_disparity", max_disparity);
    for (suffix, source) in [("", "match"), ("_gt", "scene")] {
        let node = |name: &str| format!("{name}{suffix}");
        builder
            .node(&node("backward_maps"), "backward_maps")
            .connect("disparity_left", &format!("{source}.disparity_left"))
            .connect("disparity_right", &format!("{source}.disparity_right"));
        if let Some(alpha) = alpha {
            builder.param("alpha", alpha).from_option("--alpha");
        }
        let maps = format!("{}.maps", node("backward_maps"));
        builder
            .node(&node("synthesize"), "synthesize")
            .connect("left", "scene.left")
            .connect("right", "scene.right")
            .connect("maps", &maps);
        let raw = format!("{}.image", node("synthesize"));
        builder
            .node(&node("confidence"), "confidence")
            .connect("image", &raw)
            .connect("left", "scene.left")
            .connect("right", "scene.right")
            .connect("maps", &maps);
        builder
            .node(&node("diffuse"), "diffuse")
            .connect("image", &raw)
            .connect("confidence", &format!("{}.confidence", node("confidence")));
        let clean = format!("{}.image", node("diffuse"));
        builder
            .node(&node("compare_before"), "compare")
            .connect("image", &raw)
            .connect("reference", "scene.view");
        builder
            .node(&node("compare_after"), "compare")
            .connect("image", &clean)
            .connect("reference", "scene.view");
    }
    for (name, image, file_name) in [
        ("write_left", "scene.left", "left.exr"),
        ("write_raw", "synthesize.image", "right_raw.exr"),
        ("write_clean", "diffuse.image", "right_clean.exr"),
        ("write_confidence", "confidence.confidence", "confidence.exr"),
    ] {
        add_write(&mut builder, name, image, &out.join(file_name), "--out");
    }
    builder.node("preview", "side_by_side").connect("left", "scene.left").connect("right", "diffuse.image");
    add_write(&mut builder, "write_preview", "preview.image", &out.join("preview.png"), "--out");
    builder
}

pub fn main(args: DemoArgs) -> anyhow::Result<ExitCode> {
    let default_size =
        if args.plates.is_some() { PLATE_SIZE } else { (scene::DEFAULT_WIDTH, scene::DEFAULT_HEIGHT) };
    let (width, height) = match &args.size {
        Some(text) => parse_size(text)?,
        None => default_size,
    };
    let layout = SyntheticScene::new(width, height).map_err(|err| UsageError(format!("--size: {err}")))?;
    if let Some(dir) = &args.plates {
        check_folder("--plates", dir)?;
        return write_plates(dir, &layout);
    }
    if let Some(frames) = args.frames {
        return run_frames(&args, width, height, frames);
    }
    check_folder("--out", &args.out)?;
    let max_disparity = layout.disparity_max().max(0.0).ceil() as usize + 1;
    let overrides = parse_overrides(&args.set)?;
    let cwd = std::env::current_dir()?;
    let graph = pipeline(width, height, args.alpha, max_disparity, &args.out)
        .base_dir(&cwd)
        .overrides(&overrides)
        .build(&Catalog::builtin())
        .map_err(graph_error)?;
    let job = Job { explain: args.explain, report: args.report.clone(), quiet: true, ..Job::default() };
    let Some(outcome) = execute(&graph, &job)? else { return Ok(ExitCode::SUCCESS) };
    if outcome.ok() {
        print_table(&outcome.report, width, height);
        println!("\nwrote {}", args.out.display());
    }
    finish(&outcome)
}

/// `demo --frames N`: the moving scene's figures, printed and (with `--report`) written.
fn run_frames(args: &DemoArgs, width: usize, height: usize, frames: usize) -> anyhow::Result<ExitCode> {
    if !(2..=100_000).contains(&frames) {
        return Err(UsageError(format!("--frames {frames}: expected 2 to 100000 frames")).into());
    }
    let alpha = args.alpha.unwrap_or(f64::from(BackwardMapParams::DEFAULT.alpha)) as f32;
    let report =
        super::shot::run_shot(width, height, frames, alpha).map_err(|err| UsageError(err.to_string()))?;
    super::shot::print_table(&report);
    if let Some(path) = &args.report {
        write_atomically(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if let Some(path) = &args.plot {
        let label = |chain: &super::shot::ChainReport| {
            format!("{}, temporal {}", chain.disparities, if chain.temporal { "on" } else { "off" })
        };
        write_atomically(path, super::shot::flicker_plot(&report.chains, label).as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Fails with a usage error naming `option` when a file stands at `dir`, or at one of its
/// parent folders, where a folder is to be created or written into.
fn check_folder(option: &str, dir: &Path) -> anyhow::Result<()> {
    let blocked =
        dir.ancestors().find(|path| std::fs::metadata(path).is_ok_and(|metadata| !metadata.is_dir()));
    match blocked {
        Some(file) => Err(UsageError(format!(
            "{option} {}: {} is a file, not a folder (remove it or choose another folder)",
            dir.display(),
            file.display()
        ))
        .into()),
        None => Ok(()),
    }
}

/// Writes into `dir` the plates the pipeline files of `examples/` read, all from `layout`'s
/// scene (each sequence frame with its own textures, seeded by its frame number):
///
/// - `left.png`, `right.png`: a stereo pair (`stereo_pair.toml`, `confidence_only.toml`);
/// - `shot010_disparity.exr`: a stereo EXR with the exact disparities as Nuke `disparityL`/
///   `disparityR` layers (`given_disparities.toml`);
/// - `shot010_left.####.exr`, `shot010_right.####.exr`: one file per view and frame,
///   1001-1003 (`sequence.toml`);
/// - `shot010.####.exr`: stereo EXRs with disparity layers, frames 1-8 (`stereo_exr_sequence.toml`).
fn write_plates(dir: &Path, layout: &SyntheticScene) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the plates folder {}", dir.display()))?;
    let (width, height) = layout.size();
    let image_options = interaxial_io::WriteOptions::default();
    let write_pair = |scene: &SyntheticScene, left: &str, right: &str| -> anyhow::Result<()> {
        for (name, image) in [(left, scene.left()), (right, scene.right())] {
            interaxial_io::write_image(&dir.join(name), &image, &image_options)?;
        }
        Ok(())
    };
    write_pair(layout, "left.png", "right.png")?;
    write_stereo_plate(&dir.join("shot010_disparity.exr"), layout)?;
    for frame in VIEW_SEQUENCE_FRAMES {
        let scene = SyntheticScene::with_seed(width, height, frame as u64)?;
        write_pair(
            &scene,
            &format!("shot010_left.{frame:04}.exr"),
            &format!("shot010_right.{frame:04}.exr"),
        )?;
    }
    for frame in STEREO_SEQUENCE_FRAMES {
        let scene = SyntheticScene::with_seed(width, height, frame as u64)?;
        write_stereo_plate(&dir.join(format!("shot010.{frame:04}.exr")), &scene)?;
    }
    println!("wrote the plates of examples/ ({width}x{height}) into {}", dir.display());
    if layout.disparity_max() > EXAMPLE_MAX_DISPARITY {
        eprintln!(
            "note: disparities reach {:.0} px at this size, beyond the examples' max_disparity = {EXAMPLE_MAX_DISPARITY}: \
             raise it, e.g. --set disp.max_disparity={}",
            layout.disparity_max(),
            layout.disparity_max().ceil() as usize + 1
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes `scene`'s views as a stereo EXR with its exact disparities as Nuke layers.
fn write_stereo_plate(path: &Path, scene: &SyntheticScene) -> anyhow::Result<()> {
    let (width, height) = scene.size();
    let vertical = interaxial_io::Plane::filled(width, height, 0.0);
    let disparity = interaxial_io::NukeDisparity {
        d_l: scene.disparity_left(),
        d_r: scene.disparity_right(),
        dy_l: vertical.clone(),
        dy_r: vertical,
    };
    let options = interaxial_io::StereoWriteOptions::default();
    interaxial_io::write_stereo(path, &scene.left(), &scene.right(), Some(&disparity), &options)?;
    Ok(())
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
