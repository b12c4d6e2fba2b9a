//! `interaxial synth`: one stereo pair to its new right view, as a built-in pipeline
//! (read → [match] → backward_maps → synthesize → confidence → diffuse → write). With
//! `--input`, one stereo EXR is the whole input (views and Nuke disparity layers) and the
//! output is a copy of it with the new right view. With `--frames RANGE`, a whole shot
//! (see [`super::synth_shot`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use interaxial_core::disparities::Bound;
use interaxial_core::matcher::MatchParams;
use interaxial_graph::builder::{GraphBuilder, Written};
use interaxial_graph::node::Catalog;
use interaxial_graph::nodes::matching::{MAX_DISPARITY, METHOD, METHODS, Match};
use interaxial_graph::pipeline::Graph;
use interaxial_graph::run::{Remark, RunReport};
use interaxial_graph::value::Value;
use serde::Serialize;

use interaxial_core::retarget::Hero;

use super::UsageError;
use super::run::{Job, execute, finish, graph_error, parse_overrides, write_atomically};

/// The stereo frame and where its disparities come from: `--input SHOT.exr` (views and Nuke
/// disparity layers) or `--left/--right`, and either `--disp-left/--disp-right
/// [--disp-scale]` or `--match [--min-disp] [--max-disp] [--match-method]`. Shared by `synth` (`REQUIRED`) and `report`
/// (flattened as an `Option`, a frame only when one is given: clap would otherwise demand the
/// required arguments of an optional flattened struct, clap issue 5092).
#[derive(Debug, Args)]
#[group(requires_all = ["views", "disparities"])]
#[command(group(clap::ArgGroup::new("views").args(["input", "left"]).required(REQUIRED)))]
#[command(group(
    clap::ArgGroup::new("disparities")
        .args(["input", "disp_left", "match_disparities"])
        .multiple(true)
        .required(REQUIRED)
))]
pub struct FrameArgs<const REQUIRED: bool> {
    /// A stereo EXR (views `left` and `right`, Nuke `disparityL`/`disparityR` layers unless
    /// `--match`): the only input needed. `--out` becomes a copy of it with the new right view
    /// and every other channel kept bit for bit.
    #[arg(long, value_name = "SHOT.exr", conflicts_with_all = ["left", "right", "disp_left", "disp_right"])]
    pub input: Option<PathBuf>,
    /// Left view (EXR, PNG, JPEG, PNM or PFM).
    #[arg(long, value_name = "L", requires = "right")]
    pub left: Option<PathBuf>,
    /// Right view.
    #[arg(long, value_name = "R", requires = "left")]
    pub right: Option<PathBuf>,
    /// Left disparity map d_l (pixels; PNG values are divided by --disp-scale, 0 = unknown).
    #[arg(long, value_name = "DL", requires = "disp_right")]
    pub disp_left: Option<PathBuf>,
    /// Right disparity map d_r.
    #[arg(long, value_name = "DR", requires = "disp_left")]
    pub disp_right: Option<PathBuf>,
    /// Divisor of 8/16-bit disparity PNGs (Middlebury: 1 for full size, 4 for quarter size…).
    #[arg(long, value_name = "S", requires = "disp_left", allow_negative_numbers = true)]
    pub disp_scale: Option<f64>,
    /// Compute the disparities with the matcher (the `match` node) instead of reading them.
    #[arg(long = "match", conflicts_with_all = ["disp_left", "disp_right"])]
    pub match_disparities: bool,
    /// Smallest disparity the matcher searches, pixels (negative: behind the screen
    /// plane of a converged plate), or `auto` (the default): estimated from the pair.
    #[arg(long, value_name = "N|auto", requires = "match_disparities", allow_negative_numbers = true)]
    pub min_disp: Option<String>,
    /// Largest disparity the matcher searches, pixels, or `auto` (the default): estimated
    /// from the pair.
    #[arg(long, value_name = "N|auto", requires = "match_disparities", allow_negative_numbers = true)]
    pub max_disp: Option<String>,
    /// The matcher: `sgm` (semi-global, a signed range; the default) or `block` (the paper's,
    /// from 0).
    #[arg(
        long,
        value_name = "METHOD",
        requires = "match_disparities",
        value_parser = clap::builder::PossibleValuesParser::new(METHODS)
    )]
    pub match_method: Option<String>,
}

/// The name of the matching node of the built-in pipelines.
pub const MATCH_NODE: &str = "match";

/// The pipeline outputs (`node.port`) of the inputs [`FrameArgs::add_inputs`] declares.
#[derive(Debug, Clone, Copy)]
pub struct FramePorts {
    /// The left view.
    pub left: &'static str,
    /// The right view.
    pub right: &'static str,
    /// d_l, read or matched.
    pub disparity_left: &'static str,
    /// d_r, read or matched.
    pub disparity_right: &'static str,
}

impl<const REQUIRED: bool> FrameArgs<REQUIRED> {
    /// The files of the left and the right view (both `--input` for a stereo EXR).
    pub fn view_files<'a>(&'a self) -> (&'a Path, &'a Path) {
        let input = self.input.as_deref();
        let file = |view: Option<&'a Path>| input.or(view).unwrap_or(Path::new(""));
        (file(self.left.as_deref()), file(self.right.as_deref()))
    }

    /// Adds the nodes that read both views and read (or match) both disparity maps.
    pub fn add_inputs(&self, builder: &mut GraphBuilder) -> FramePorts {
        let (left, right) = match &self.input {
            Some(input) => {
                builder.node("read_input", "read").param("path", input).from_option("--input");
                ("read_input.left", "read_input.right")
            }
            None => {
                let (left, right) = self.view_files();
                builder.node("read_left", "read").param("path", left).from_option("--left");
                builder.node("read_right", "read").param("path", right).from_option("--right");
                ("read_left.image", "read_right.image")
            }
        };
        let (disparity_left, disparity_right) = match (&self.disp_left, &self.disp_right) {
            _ if self.input.is_some() && !self.match_disparities => {
                ("read_input.disparity_left", "read_input.disparity_right")
            }
            (Some(left), Some(right)) => {
                for (name, path, option) in [
                    ("read_disparity_left", left, "--disp-left"),
                    ("read_disparity_right", right, "--disp-right"),
                ] {
                    builder.node(name, "read").param("path", path).from_option(option);
                    if let Some(scale) = self.disp_scale {
                        builder.param("disparity_scale", scale).from_option("--disp-scale");
                    }
                }
                ("read_disparity_left.disparity", "read_disparity_right.disparity")
            }
            _ => {
                builder.node(MATCH_NODE, "match").connect("left", left).connect("right", right);
                for (param, value, option) in [
                    (METHOD, &self.match_method, "--match-method"),
                    (MatchParams::MIN_DISPARITY.name, &self.min_disp, "--min-disp"),
                    (MAX_DISPARITY.name, &self.max_disp, "--max-disp"),
                ] {
                    if let Some(value) = value {
                        builder.param(param, Written::Untyped(value.clone())).from_option(option);
                    }
                }
                ("match.disparity_left", "match.disparity_right")
            }
        };
        FramePorts { left, right, disparity_left, disparity_right }
    }
}

/// Arguments of `interaxial synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    #[command(flatten)]
    pub frame: FrameArgs<true>,
    /// Position of the new view: 0 = left camera, 1 = right camera, −1..2 (beyond [0, 1]
    /// extrapolated); with `--hero right` or `none`, the new baseline over the original.
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    pub alpha: f64,
    /// The view kept as it is: `left` (OUT is the new right view), `right` (OUT is the new
    /// left view, at 1 − alpha) or `none` (both synthesized at (1 ∓ alpha)/2: OUT the right
    /// one, `--out-left` the left one).
    #[arg(long, value_name = "EYE", default_value = "left")]
    pub hero: String,
    /// Vergence: the disparity put on the screen plane, `12px`, `1.5%` (of the width) or
    /// `at:x,y` (a left pixel); the synthesized view moves, the hero stays.
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    convergence: Option<String>,
    /// With `--convergence`: what fills the uncovered strips (`extend`, `crop`, `scale`).
    #[arg(long, value_name = "EDGES", requires = "convergence")]
    edges: Option<String>,
    /// The new pair's left view (needed with `--hero none`).
    #[arg(long, value_name = "L")]
    out_left: Option<PathBuf>,
    /// The new view after artifact removal.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// The new view before artifact removal.
    #[arg(long, value_name = "RAW")]
    pub raw: Option<PathBuf>,
    /// The artifact (confidence) map.
    #[arg(long, value_name = "C")]
    pub confidence: Option<PathBuf>,
    /// Ground-truth view: PSNR and SSIM before and after removal go to the report.
    #[arg(long, value_name = "GT")]
    pub gt: Option<PathBuf>,
    /// Write a JSON report: `timings_ms`, `confidence_nonzero_fraction`, `psnr`, `ssim`,
    /// `disparity_range` (with `--match`), `warnings`, `notes`.
    #[arg(long, value_name = "REPORT.json")]
    pub json: Option<PathBuf>,
    /// Override a parameter of the built-in pipeline, e.g. `diffuse.scheme=paper` (repeatable).
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    set: Vec<String>,
    /// With `--input`: channels kept bit for bit instead of re-synthesized for the new view
    /// (comma list of channels, base names or layers: `Z,disparityL`).
    #[arg(long, value_name = "CHANNELS", requires = "input")]
    keep: Option<String>,
    /// Print the plan and stop.
    #[arg(long)]
    explain: bool,
    /// Run a whole shot over these frames (`1-8`, `1001-1100x2`): every file option is then a
    /// frame pattern (`####`, `%04d`), disparity maps are PFM or EXR (`--disp-scale` divides
    /// them), and the JSON report lists each frame's figures.
    #[arg(
        long,
        value_name = "RANGE",
        allow_hyphen_values = true,
        conflicts_with_all = ["explain", "set", "keep", "convergence", "out_left"]
    )]
    pub frames: Option<String>,
    /// With `--frames`: `on` filters the new view along its motion where it changed from
    /// frame to frame (less flicker); `off` (the default) runs each frame alone. Off by
    /// default: on the moving synthetic scene it lowers the flicker by 46.5%, short of the 50%
    /// aimed at (see the README's section on flicker).
    #[arg(long, value_name = "off|on", default_value = "off", requires = "frames")]
    pub temporal: String,
    /// With `--frames`: EXRs whose Nuke `forward`/`backward` layers (views `left`, `right`)
    /// give the motion of both views (default: the `--input` files' own layers), or `flow`:
    /// each view's motion computed from its previous frame by optical flow (Dense Inverse
    /// Search, preset `fast`). Without motion, temporal filtering and the warping error have
    /// nothing to follow.
    #[arg(long, value_name = "MOTION.####.exr|flow", requires = "frames")]
    pub motion: Option<PathBuf>,
    /// With `--frames`: a factor on the motion vectors as stored (Beachball's files are three
    /// vector lengths apart: 3).
    #[arg(long, value_name = "S", default_value_t = 1.0, requires = "frames")]
    pub motion_scale: f64,
}

/// The JSON report of `synth`.
#[derive(Debug, Serialize)]
pub struct SynthReport {
    /// Milliseconds per stage that ran (`read` and `write` summed over files).
    pub timings_ms: BTreeMap<String, f64>,
    /// Fraction of pixels with a non-zero artifact value.
    pub confidence_nonzero_fraction: Option<f64>,
    /// PSNR against `--gt`, before and after artifact removal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psnr: Option<BeforeAfter>,
    /// SSIM against `--gt`, before and after artifact removal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ssim: Option<BeforeAfter>,
    /// With `--match`: the disparity range the matcher searched, how it was chosen, the method.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disparity_range: Option<RangeReport>,
    /// The nodes' warnings (the result may be wrong), as the run report has them.
    pub warnings: Vec<Remark>,
    /// The nodes' notes (short-cuts taken), as the run report has them.
    pub notes: Vec<Remark>,
}

/// The disparity range a `match` node searched.
#[derive(Debug, Serialize)]
pub struct RangeReport {
    /// Smallest disparity searched, pixels.
    pub min: i64,
    /// Largest disparity searched, pixels.
    pub max: i64,
    /// Whether the smallest was estimated from the pair (`auto`).
    pub min_estimated: bool,
    /// Whether the largest was estimated from the pair (`auto`).
    pub max_estimated: bool,
    /// The matcher (`sgm`, `block`).
    pub method: &'static str,
}

impl RangeReport {
    /// The range the node `node` of `graph` searched in the one frame of `report`, if it ran.
    pub fn of(graph: &Graph, report: &RunReport, node: &str) -> Option<Self> {
        let settings =
            Match::settings(&graph.nodes.iter().find(|graph_node| graph_node.name == node)?.params).ok()?;
        let bound = |name: &str| metric(report, node, name).map(|value| value as i64);
        Some(Self {
            min: bound(MatchParams::MIN_DISPARITY.name)?,
            max: bound(MAX_DISPARITY.name)?,
            min_estimated: settings.min_disparity == Bound::Auto,
            max_estimated: settings.max_disparity == Bound::Auto,
            method: settings.method.name(),
        })
    }
}

/// A metric before and after artifact removal (`null` = infinite PSNR: identical images).
#[derive(Debug, Serialize)]
pub struct BeforeAfter {
    /// Of the raw synthesized view.
    pub before: Option<f64>,
    /// Of the view after artifact removal.
    pub after: Option<f64>,
}

/// The eye `--out` gets and, with `--hero none`, the second synthesized eye.
fn synthesized_eyes(hero: Hero) -> (&'static str, Option<&'static str>) {
    match hero {
        Hero::Left => ("right", None),
        Hero::Right => ("left", None),
        Hero::None => ("right", Some("left")),
    }
}

/// One synthesized eye of a new pair: the baseline `alpha` (given by the command-line option
/// `alpha_option`, if any), the `hero`, the `eye` built, and the suffix of its nodes' names.
#[derive(Debug, Clone, Copy)]
pub struct Eye<'a> {
    /// The new baseline over the original.
    pub alpha: f64,
    /// The option that gave `alpha`, for error messages.
    pub alpha_option: Option<&'a str>,
    /// The view kept as it is.
    pub hero: Hero,
    /// The view built: `left` or `right`.
    pub eye: &'a str,
    /// Appended to each stage's node name (`backward_maps` + suffix…).
    pub suffix: &'a str,
    /// The maps' non-linear `curve` (empty: linear).
    pub curve: &'a str,
}

/// Adds one synthesized eye's four stages (maps, synthesis, artifact map, removal); returns
/// the `node.port` of its view after artifact removal.
pub fn add_eye(builder: &mut GraphBuilder, ports: &FramePorts, eye: Eye<'_>) -> String {
    let FramePorts { left, right, disparity_left, disparity_right } = *ports;
    let [maps, synthesize, confidence, diffuse] = ["backward_maps", "synthesize", "confidence", "diffuse"]
        .map(|stage| format!("{stage}{}", eye.suffix));
    builder
        .node(&maps, "backward_maps")
        .connect("disparity_left", disparity_left)
        .connect("disparity_right", disparity_right)
        .param("alpha", eye.alpha);
    if let Some(option) = eye.alpha_option {
        builder.from_option(option);
    }
    builder.param("hero", eye.hero.name()).param("eye", eye.eye);
    if !eye.curve.is_empty() {
        builder.param("curve", eye.curve);
    }
    let maps = format!("{maps}.maps");
    builder
        .node(&synthesize, "synthesize")
        .connect("left", left)
        .connect("right", right)
        .connect("maps", &maps);
    let image = format!("{synthesize}.image");
    builder
        .node(&confidence, "confidence")
        .connect("image", &image)
        .connect("left", left)
        .connect("right", right)
        .connect("maps", &maps);
    builder
        .node(&diffuse, "diffuse")
        .connect("image", &image)
        .connect("confidence", &format!("{confidence}.confidence"));
    format!("{diffuse}.image")
}

/// The built-in pipeline of `synth`.
fn pipeline(args: &SynthArgs, hero: Hero) -> GraphBuilder {
    let mut builder = Graph::builder("interaxial synth");
    let ports = args.frame.add_inputs(&mut builder);
    let (first, second) = synthesized_eyes(hero);
    let eye =
        |eye, suffix| Eye { alpha: args.alpha, alpha_option: Some("--alpha"), hero, eye, suffix, curve: "" };
    let out = add_eye(&mut builder, &ports, eye(first, ""));
    let other = second.map(|second| add_eye(&mut builder, &ports, eye(second, "_left")));
    // The new pair, `[left, right]`, before the vergence shift.
    let mut pair = match hero {
        Hero::Left => [ports.left.to_owned(), out.clone()],
        Hero::Right => [out.clone(), ports.right.to_owned()],
        Hero::None => [other.unwrap_or_default(), out.clone()],
    };
    let mut out = out;
    if let Some(convergence) = &args.convergence {
        builder
            .node("retarget", "retarget")
            .connect("left", &pair[0])
            .connect("right", &pair[1])
            .param("convergence", convergence.as_str())
            .from_option("--convergence")
            .param("hero", hero.name())
            .connect("disparity", ports.disparity_left)
            .param("disparity_scale", args.alpha);
        if let Some(edges) = &args.edges {
            builder.param("edges", edges.as_str()).from_option("--edges");
        }
        pair = ["retarget.left".to_owned(), "retarget.right".to_owned()];
        out = pair[usize::from(first == "right")].clone();
    }
    add_write(&mut builder, "write_out", &out, &args.out, "--out");
    if let Some(path) = &args.out_left {
        add_write(&mut builder, "write_left", &pair[0], path, "--out-left");
    }
    if let Some(input) = &args.frame.input {
        builder.param(interaxial_graph::registry::WRITE_TEMPLATE, input).from_option("--input");
        builder.connect("maps", "backward_maps.maps").connect("mask", "synthesize.mask");
        builder.param("keep", args.keep.as_deref().unwrap_or("")).from_option("--keep");
    }
    if let Some(raw) = &args.raw {
        add_write(&mut builder, "write_raw", "synthesize.image", raw, "--raw");
    }
    if let Some(confidence) = &args.confidence {
        add_write(&mut builder, "write_confidence", "confidence.confidence", confidence, "--confidence");
    }
    if let Some(gt) = &args.gt {
        builder.node("read_gt", "read").param("path", gt).from_option("--gt");
        builder
            .node("compare_before", "compare")
            .connect("image", "synthesize.image")
            .connect("reference", "read_gt.image");
        builder
            .node("compare_after", "compare")
            .connect("image", "diffuse.image")
            .connect("reference", "read_gt.image");
    }
    builder
}

/// Adds `write` node `name` of `image` (`"node.port"`) to `path`, which command-line `option` gave.
pub fn add_write<'b>(
    builder: &'b mut GraphBuilder,
    name: &str,
    image: &str,
    path: &Path,
    option: &str,
) -> &'b mut GraphBuilder {
    builder.node(name, "write").connect("image", image).param("path", path).from_option(option)
}

/// Milliseconds per stage: the stage nodes by type, `read` and `write` summed.
pub fn stage_timings(report: &RunReport) -> BTreeMap<String, f64> {
    let mut timings = BTreeMap::new();
    for total in report.nodes.values() {
        if total.type_name == "compare" || total.type_name == "scene" {
            continue;
        }
        *timings.entry(total.type_name.clone()).or_insert(0.0) += total.total_ms;
    }
    timings
}

/// Fraction of non-zero pixels of a map value.
pub fn nonzero_fraction(value: Option<&Value>) -> Option<f64> {
    match value? {
        Value::Confidence(plane) => {
            let data = plane.data();
            Some(data.iter().filter(|&&c| c != 0.0).count() as f64 / data.len().max(1) as f64)
        }
        _ => None,
    }
}

/// A metric of a compare node in a one-frame report.
pub fn metric(report: &RunReport, node: &str, name: &str) -> Option<f64> {
    report.frames.first()?.metrics.get(node)?.get(name).copied().flatten()
}

pub fn main(args: SynthArgs) -> anyhow::Result<ExitCode> {
    if let Some(frames) = &args.frames {
        if args.hero != Hero::Left.name() {
            return Err(UsageError("--frames: a shot keeps the left view (--hero left)".to_owned()).into());
        }
        return super::synth_shot::main(&args, frames);
    }
    let overrides = parse_overrides(&args.set)?;
    let hero = Hero::from_name(&args.hero).map_err(|err| UsageError(format!("--hero: {err}")))?;
    if hero != Hero::Left && args.frame.input.is_some() {
        return Err(UsageError(format!(
            "--hero {}: a stereo EXR keeps its left view; give --left/--right",
            hero.name()
        ))
        .into());
    }
    if hero == Hero::None && args.out_left.is_none() {
        return Err(UsageError("--hero none synthesizes both views: give --out-left too".to_owned()).into());
    }
    let cwd = std::env::current_dir()?;
    let graph = pipeline(&args, hero)
        .base_dir(&cwd)
        .overrides(&overrides)
        .build(&Catalog::builtin())
        .map_err(graph_error)?;
    let job = Job {
        requested: vec!["confidence.confidence".into()],
        with_sinks: true,
        explain: args.explain,
        quiet: true,
        ..Job::default()
    };
    let Some(outcome) = execute(&graph, &job)? else { return Ok(ExitCode::SUCCESS) };
    if outcome.ok() {
        let report = &outcome.report;
        let with_gt = args.gt.is_some();
        let before_after = |name: &str| {
            with_gt.then(|| BeforeAfter {
                before: metric(report, "compare_before", name),
                after: metric(report, "compare_after", name),
            })
        };
        let synth_report = SynthReport {
            timings_ms: stage_timings(report),
            confidence_nonzero_fraction: nonzero_fraction(outcome.outputs.get("confidence.confidence")),
            psnr: before_after("psnr"),
            ssim: before_after("ssim"),
            disparity_range: RangeReport::of(&graph, report, MATCH_NODE),
            warnings: report.warnings.clone(),
            notes: report.notes.clone(),
        };
        if let Some(path) = &args.json {
            write_atomically(path, serde_json::to_string_pretty(&synth_report)?.as_bytes())?;
        }
        if let (Some(psnr), Some(ssim)) = (&synth_report.psnr, &synth_report.ssim) {
            let show = |v: Option<f64>| v.map_or_else(|| "inf".to_owned(), |v| format!("{v:.4}"));
            println!("PSNR before {} dB, after {} dB", show(psnr.before), show(psnr.after));
            println!("SSIM before {}, after {}", show(ssim.before), show(ssim.after));
        }
    }
    finish(&outcome)
}
