//! `interaxial report`: error against run time of each diffusion scheme, swept over its cost
//! knob (paper: iterations at Δt = 0.3; stable: explicit steps at T = 6; exact: Chebyshev
//! terms K), measured against `exp(−T·L)·u₀` computed in `f64`; the whole pipeline at a few
//! diffusion settings with the scene's exact disparities (`pipeline:*`) and the block
//! matcher's (`matched:*`), scored by PSNR/SSIM against the exact view; the growth of the
//! stiff checkerboard per scheme. Writes `report.csv`, `stiff.csv` and `error_vs_time.svg`.
//!
//! With `--input SHOT.exr` or `--left/--right` (and `--disp-left/--disp-right` or `--match`,
//! as for `synth`) the sweep and the pipeline rows run on that frame instead, scored against
//! `--gt` when given. The measuring and writing are the library's
//! ([`interaxial_eval::numerics`]); this module parses the command line and reads the frame.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::{Image, Plane};
use interaxial_eval::numerics::{self, DiffusionInput, PipelineRows, Stereo};
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::Graph;
use interaxial_graph::value::Value;

use super::UsageError;
use super::run::{Job, execute, graph_error};
use super::synth::FrameArgs;

/// Arguments of `interaxial report`.
#[derive(Debug, clap::Args)]
#[command(override_usage = "interaxial report [--size WxH] [--out DIR] [--repeats N]\n       \
    interaxial report (--input SHOT.exr | --left L --right R) \
    [--disp-left DL --disp-right DR [--disp-scale S] | --match [--max-disp N]] \
    [--alpha A] [--gt GT] [--out DIR] [--repeats N]")]
// `--input` is shared with `synth`, whose help says what its `--out` becomes; here it is only read.
#[command(mut_arg("input", |arg| arg.help(
    "A stereo EXR (views `left` and `right`, Nuke `disparityL`/`disparityR` layers unless `--match`): \
     the only input needed. It is only read: --out is the folder of the report's tables and figure",
)))]
pub struct ReportArgs {
    /// Frame size of the synthetic scene, WIDTHxHEIGHT (not with a given frame: it has its own).
    #[arg(long, default_value = "1920x1080", value_parser = parse_size, conflicts_with = "views")]
    size: (usize, usize),
    /// Run on this stereo frame instead of the synthetic scene.
    #[command(flatten)]
    frame: Option<FrameArgs<false>>,
    /// Position of the synthesized view: 0 = left camera, 1 = right camera.
    #[arg(long, value_name = "A", default_value_t = 0.5, allow_hyphen_values = true)]
    alpha: f64,
    /// Ground-truth view at --alpha of the given frame: the pipeline rows get PSNR and SSIM.
    #[arg(long, value_name = "GT", requires = "views")]
    gt: Option<PathBuf>,
    /// Folder for report.csv, stiff.csv and error_vs_time.svg.
    #[arg(long, default_value = "interaxial-report")]
    out: PathBuf,
    /// Repetitions per timing (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeats: u32,
}

/// `WIDTHxHEIGHT`, both at least 1.
fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let (width, height) =
        text.split_once(['x', 'X']).ok_or_else(|| format!("`{text}` is not WIDTHxHEIGHT"))?;
    let parse = |part: &str| match part.trim().parse::<usize>() {
        Ok(value) if (1..=16384).contains(&value) => Ok(value),
        _ => Err(format!("`{text}`: each side must be a whole number in 1..=16384")),
    };
    Ok((parse(width)?, parse(height)?))
}

/// Runs the report.
pub fn run(args: ReportArgs) -> anyhow::Result<ExitCode> {
    BackwardMapParams::ALPHA.check(args.alpha).map_err(|err| UsageError(format!("--alpha: {err}")))?;
    let alpha = args.alpha as f32;
    let (stereo, name) = match &args.frame {
        None => {
            let (width, height) = args.size;
            (Stereo::synthetic(width, height, alpha)?, format!("synthetic scene {width}x{height}"))
        }
        Some(frame) => (read_frame(frame, args.gt.as_deref(), alpha)?, frame_name(frame)),
    };
    let input = DiffusionInput::new(&stereo, &name)?;
    println!("{}", input.summary());
    let pipelines = match &args.frame {
        None => PipelineRows::GivenAndMatched,
        Some(frame) if frame.match_disparities => PipelineRows::Matched,
        Some(_) => PipelineRows::Given,
    };
    let report = numerics::measure(&input, &stereo, pipelines, args.repeats)?;
    print!("{}", report.table());
    print!("{}", report.stiff_table());
    report.write(&args.out)?;
    println!("wrote report.csv, stiff.csv and error_vs_time.svg to {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

/// How the plot names a given frame: its left view's file name.
fn frame_name(frame: &FrameArgs<false>) -> String {
    let (left, _) = frame.view_files();
    let name = left.file_name().unwrap_or(left.as_os_str());
    format!("frame {}", name.to_string_lossy())
}

/// Reads a given frame (and `gt`) through the same `read`/`match` nodes as `synth`, then
/// checks that everything shares the left view's pixel grid, naming the file that does not.
fn read_frame(frame: &FrameArgs<false>, gt: Option<&Path>, alpha: f32) -> anyhow::Result<Stereo> {
    let mut builder = Graph::builder("interaxial report");
    let ports = frame.add_inputs(&mut builder);
    let mut requested = vec![ports.left, ports.right, ports.disparity_left, ports.disparity_right];
    if let Some(gt) = gt {
        builder.node("read_gt", "read").param("path", gt).from_option("--gt");
        requested.push("read_gt.image");
    }
    let cwd = std::env::current_dir()?;
    let graph = builder.base_dir(&cwd).build(&Catalog::builtin()).map_err(graph_error)?;
    let job = Job {
        requested: requested.iter().map(|&port| port.to_owned()).collect(),
        quiet: true,
        ..Job::default()
    };
    let Some(outcome) = execute(&graph, &job)? else { anyhow::bail!("reading the frame did not run") };
    if let Some(failure) = &outcome.first_error {
        anyhow::bail!("{failure}");
    }
    let output =
        |port: &str| outcome.outputs.get(port).with_context(|| format!("reading the frame gave no `{port}`"));
    let image = |port: &str| match output(port)? {
        Value::Image(image) => Ok(Image::clone(image)),
        _ => anyhow::bail!("`{port}` is not an image"),
    };
    let map = |port: &str| match output(port)? {
        Value::Disparity(map) => Ok(Plane::clone(map)),
        _ => anyhow::bail!("`{port}` is not a disparity map"),
    };
    let stereo = Stereo {
        left: image(ports.left)?,
        right: image(ports.right)?,
        disparity_left: map(ports.disparity_left)?,
        disparity_right: map(ports.disparity_right)?,
        alpha,
        truth: gt.map(|_| image("read_gt.image")).transpose()?,
        disparity_max: 0.0,
    };
    check_frame(frame, gt, &stereo)?;
    Ok(stereo)
}

/// Every input on the left view's grid, the views and `gt` with its channel count.
fn check_frame(frame: &FrameArgs<false>, gt: Option<&Path>, stereo: &Stereo) -> anyhow::Result<()> {
    use interaxial_io::check_size;
    let (left_file, right_file) = frame.view_files();
    let grid = stereo.left.size();
    let channels = stereo.left.channels();
    let same_channels = |path: &Path, what: &str, image: &Image| {
        if image.channels() == channels {
            return Ok(());
        }
        Err(anyhow::anyhow!(
            "{}: the {what} has {} channels, the left view {} has {channels}",
            path.display(),
            image.channels(),
            left_file.display()
        ))
    };
    check_size(right_file, "right view", stereo.right.size(), grid)?;
    same_channels(right_file, "right view", &stereo.right)?;
    if let (Some(left), Some(right)) = (&frame.disp_left, &frame.disp_right) {
        check_size(left, "left disparity", stereo.disparity_left.size(), grid)?;
        check_size(right, "right disparity", stereo.disparity_right.size(), grid)?;
    }
    if let (Some(path), Some(truth)) = (gt, &stereo.truth) {
        check_size(path, "ground-truth view", truth.size(), grid)?;
        same_channels(path, "ground-truth view", truth)?;
    }
    Ok(())
}
