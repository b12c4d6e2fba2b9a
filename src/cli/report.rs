//! `interaxial report`: error against run time of each diffusion scheme, swept over its cost
//! knob (paper: iterations at Δt = 0.3; stable: explicit steps at T = 6; exact: Chebyshev
//! terms K), measured against `exp(−T·L)·u₀` computed in `f64`; the whole pipeline at a few
//! diffusion settings with the scene's exact disparities (`pipeline:*`) and the block
//! matcher's (`matched:*`), scored by PSNR/SSIM against the exact view; the growth of the
//! stiff checkerboard per scheme. Writes `report.csv`, `stiff.csv` and `error_vs_time.svg`.
//!
//! With `--input SHOT.exr` or `--left/--right` (and `--disp-left/--disp-right` or `--match`,
//! as for `synth`) the sweep and the pipeline rows run on that frame instead, scored against
//! `--gt` when given.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, Detection, confidence};
use interaxial_core::diffusion::{
    self, ActiveSet, DiffusionParams, Plan, STABLE_SAFETY, Scheme, terms_for_tolerance,
};
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::metrics::{psnr, ssim};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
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

/// What the diffusion sweep runs on.
#[derive(Debug)]
struct Input {
    image: Image,
    conductance: Plane,
    set: ActiveSet,
}

/// One line of `report.csv`.
#[derive(Debug, Clone)]
struct Row {
    scheme: String,
    knob: u32,
    time_ms: f64,
    max_abs_err: Option<f64>,
    rms_err: Option<f64>,
    psnr: Option<f64>,
    ssim: Option<f64>,
    default: bool,
}

/// Runs the report.
pub fn run(args: ReportArgs) -> anyhow::Result<ExitCode> {
    BackwardMapParams::ALPHA.check(args.alpha).map_err(|err| UsageError(format!("--alpha: {err}")))?;
    let alpha = args.alpha as f32;
    let (stereo, name) = match &args.frame {
        None => {
            let (width, height) = args.size;
            (stereo_scene(width, height, alpha)?, format!("synthetic scene {width}x{height}"))
        }
        Some(frame) => (read_frame(frame, args.gt.as_deref(), alpha)?, frame_name(frame)),
    };
    let (width, height) = stereo.left.size();
    // The paper's detection fills its 5% quota on any scene: the most work for the diffusion.
    let paper_detection = ConfidenceParams { detection: Detection::Paper, ..ConfidenceParams::DEFAULT };
    let (image, conductance) = synthesize_with(&stereo, &paper_detection)?;
    let source = format!("{name}, alpha {alpha}, paper detection");
    let set = ActiveSet::new(&conductance).context("conductance map")?;
    let nonzero = conductance.data().iter().filter(|&&c| c > 0.0).count();
    println!(
        "diffusion input: {source}, {width}x{height}x{}, conductance non-zero on {:.2}%, \
         {} active pixels ({:.2}%), max d(p) = {:.3}",
        image.channels(),
        100.0 * nonzero as f64 / (width * height) as f64,
        set.len(),
        100.0 * set.len() as f64 / (width * height) as f64,
        set.max_degree()
    );
    let input = Input { image, conductance, set };
    let mut rows = diffusion_rows(&input, args.repeats);
    match &args.frame {
        None => {
            rows.extend(pipeline_rows("pipeline", &stereo, args.repeats)?);
            rows.extend(pipeline_rows("matched", &stereo.matched()?, args.repeats)?);
        }
        Some(frame) => {
            let prefix = if frame.match_disparities { "matched" } else { "pipeline" };
            rows.extend(pipeline_rows(prefix, &stereo, args.repeats)?);
        }
    }
    let stiff = stiff_rows()?;

    print_table(&rows);
    print_stiff(&stiff);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the report folder {}", args.out.display()))?;
    write_atomically(&args.out.join("report.csv"), csv(&rows).as_bytes())?;
    write_atomically(&args.out.join("stiff.csv"), stiff_csv(&stiff).as_bytes())?;
    write_atomically(&args.out.join("error_vs_time.svg"), plot(&rows, &source)?.as_bytes())?;
    println!("wrote report.csv, stiff.csv and error_vs_time.svg to {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

/// A stereo pair, its disparities, the position of the new view and, when known, the exact
/// view there.
struct Stereo {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    alpha: f32,
    truth: Option<Image>,
    disparity_max: f32,
}

impl Stereo {
    /// The same pair with the block matcher's disparities instead of the exact ones.
    fn matched(&self) -> anyhow::Result<Stereo> {
        let max_disparity = ((self.disparity_max / 16.0).ceil() as usize).max(1) * 16;
        let params = MatchParams { max_disparity, ..MatchParams::DEFAULT };
        let pair = block_match(&self.left, &self.right, &params).context("block matcher")?;
        Ok(Stereo {
            left: self.left.clone(),
            right: self.right.clone(),
            disparity_left: pair.left,
            disparity_right: pair.right,
            alpha: self.alpha,
            truth: self.truth.clone(),
            disparity_max: self.disparity_max,
        })
    }
}

fn stereo_scene(width: usize, height: usize, alpha: f32) -> anyhow::Result<Stereo> {
    let scene = SyntheticScene::new(width, height).context("synthetic scene")?;
    Ok(Stereo {
        left: scene.left(),
        right: scene.right(),
        disparity_left: scene.disparity_left(),
        disparity_right: scene.disparity_right(),
        alpha,
        truth: Some(scene.view(alpha)?),
        disparity_max: scene.disparity_max(),
    })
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

/// Stages 1–3 with the default detection: the synthesized view and its artifact map.
fn synthesize_with_artifacts(stereo: &Stereo) -> anyhow::Result<(Image, Plane)> {
    synthesize_with(stereo, &ConfidenceParams::DEFAULT)
}

/// Stages 1–3 with `params`.
fn synthesize_with(stereo: &Stereo, detection: &ConfidenceParams) -> anyhow::Result<(Image, Plane)> {
    let params = BackwardMapParams { alpha: stereo.alpha, ..BackwardMapParams::DEFAULT };
    let maps = backward_maps(&stereo.disparity_left, &stereo.disparity_right, &params)?;
    let view = synthesize(&stereo.left, &stereo.right, &maps)?;
    let map = confidence(&view.image, &stereo.left, &stereo.right, &maps, detection)?;
    Ok((view.image, map))
}

/// The sweep of each scheme's cost knob, timed and compared with the f64 reference.
fn diffusion_rows(input: &Input, repeats: u32) -> Vec<Row> {
    let Input { image, set, .. } = input;
    let defaults = DiffusionParams::DEFAULT;
    let max_degree = f64::from(set.max_degree());
    let final_time = defaults.final_time();
    let mut rows = Vec::new();
    let mut references = Vec::<(u32, Vec<Vec<f64>>)>::new();
    let mut reference_at = |iterations: u32| -> Vec<Vec<f64>> {
        if let Some((_, reference)) = references.iter().find(|(i, _)| *i == iterations) {
            return reference.clone();
        }
        let time = f64::from(iterations) * f64::from(defaults.time_step);
        let reference = diffusion::reference(image, set, time);
        references.push((iterations, reference.clone()));
        reference
    };

    for iterations in [1, 2, 5, 10, 20, 40] {
        let plan = Plan::Explicit { time_step: defaults.time_step, steps: iterations };
        let reference = reference_at(iterations);
        let default = iterations == defaults.iterations;
        rows.push(measure("paper", iterations, default, input, &plan, &reference, repeats));
    }

    let reference = reference_at(defaults.iterations);
    let Plan::Explicit { steps: stable_steps, .. } =
        DiffusionParams { scheme: Scheme::Stable, ..defaults }.plan(set)
    else {
        unreachable!("the stable scheme plans explicit steps")
    };
    debug_assert!(f64::from(stable_steps) >= final_time * max_degree / STABLE_SAFETY);
    for factor in [1, 2, 4, 8, 16] {
        let steps = stable_steps * factor;
        let plan = Plan::Explicit { time_step: (final_time / f64::from(steps)) as f32, steps };
        rows.push(measure("stable", steps, factor == 1, input, &plan, &reference, repeats));
    }

    let default_terms = terms_for_tolerance(final_time * max_degree, f64::from(defaults.tolerance));
    let mut term_counts = vec![2, 4, 8, 12, 16, 20, 24, 32, 48, default_terms];
    term_counts.sort_unstable();
    term_counts.dedup();
    for terms in term_counts {
        let plan = Plan::Chebyshev { final_time, terms };
        let default = terms == default_terms;
        rows.push(measure("exact", terms, default, input, &plan, &reference, repeats));
    }
    rows
}

/// Times `plan` (building the active set included, as `diffuse` does) and measures its error.
fn measure(
    scheme: &str,
    knob: u32,
    default: bool,
    input: &Input,
    plan: &Plan,
    reference: &[Vec<f64>],
    repeats: u32,
) -> Row {
    let Input { image, conductance, set } = input;
    let mut times = Vec::new();
    let mut output = image.clone();
    for _ in 0..repeats {
        let mut work = image.clone();
        let start = Instant::now();
        let timed_set = ActiveSet::new(conductance).expect("the map was accepted before");
        diffusion::run_plan(&mut work, &timed_set, plan);
        times.push(start.elapsed().as_secs_f64() * 1e3);
        output = work;
    }
    let (max_abs_err, rms_err) = error(&output, set, reference);
    Row {
        scheme: scheme.into(),
        knob,
        time_ms: median(&mut times),
        max_abs_err: Some(max_abs_err),
        rms_err: Some(rms_err),
        psnr: None,
        ssim: None,
        default,
    }
}

/// Largest and RMS deviation from the reference, over the active pixels of every channel.
fn error(output: &Image, set: &ActiveSet, reference: &[Vec<f64>]) -> (f64, f64) {
    let mut worst = 0.0_f64;
    let mut squares = 0.0_f64;
    let mut count = 0usize;
    for (plane, values) in output.planes().iter().zip(reference) {
        for (&pixel, &value) in set.pixels().iter().zip(values) {
            let difference = f64::from(plane.data()[pixel as usize]) - value;
            worst = worst.max(difference.abs());
            squares += difference * difference;
            count += 1;
        }
    }
    (worst, (squares / count.max(1) as f64).sqrt())
}

fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The whole pipeline (stages 1–4) at a few settings, scored against the exact view if known;
/// rows are named `{prefix}:{scheme}` (`none` = no diffusion).
fn pipeline_rows(prefix: &str, stereo: &Stereo, repeats: u32) -> anyhow::Result<Vec<Row>> {
    let defaults = DiffusionParams::DEFAULT;
    let settings: [(&str, Option<DiffusionParams>); 7] = [
        ("none", None),
        ("paper", Some(DiffusionParams { scheme: Scheme::Paper, ..defaults })),
        ("stable", Some(DiffusionParams { iterations: 10, ..defaults })),
        ("stable", Some(defaults)),
        ("stable", Some(DiffusionParams { iterations: 40, ..defaults })),
        ("exact", Some(DiffusionParams { scheme: Scheme::Exact, tolerance: 1e-3, ..defaults })),
        ("exact", Some(DiffusionParams { scheme: Scheme::Exact, ..defaults })),
    ];
    let mut rows = Vec::new();
    for (name, params) in settings {
        let mut times = Vec::new();
        let mut result = None;
        for _ in 0..repeats {
            let start = Instant::now();
            let (mut image, map) = synthesize_with_artifacts(stereo)?;
            let steps = match &params {
                Some(params) => diffusion::diffuse_in_place(&mut image, &map, params)?.steps,
                None => 0,
            };
            times.push(start.elapsed().as_secs_f64() * 1e3);
            result = Some((image, steps));
        }
        let (image, steps) = result.expect("at least one repetition");
        let knob = match params {
            Some(DiffusionParams { scheme: Scheme::Exact, .. }) => steps + 1,
            Some(params) if params.scheme == Scheme::Stable => params.iterations,
            _ => steps,
        };
        rows.push(Row {
            scheme: format!("{prefix}:{name}"),
            knob,
            time_ms: median(&mut times),
            max_abs_err: None,
            rms_err: None,
            psnr: stereo.truth.as_ref().map(|truth| psnr(truth, &image, 1.0)).transpose()?,
            ssim: stereo.truth.as_ref().map(|truth| ssim(truth, &image, 1.0)).transpose()?,
            default: params.is_some_and(|p| p == defaults),
        });
    }
    Ok(rows)
}

/// Growth of the output range over the input range on the stiff cases, per scheme.
#[derive(Debug)]
struct Stiff {
    case: &'static str,
    scheme: Scheme,
    growth: f32,
    range: (f32, f32),
}

fn stiff_rows() -> anyhow::Result<Vec<Stiff>> {
    let size = 64;
    let checkerboard = Image::from_fn(size, size, 1, |_, x, y| if (x + y) % 2 == 0 { 1.0 } else { 0.0 });
    let cases = [
        ("checkerboard, c=1 everywhere", Plane::filled(size, size, 1.0)),
        ("checkerboard, 4x4 plateau of c=1", plateau(size, 4)),
        ("checkerboard, 9x9 plateau of c=1", plateau(size, 9)),
    ];
    let mut rows = Vec::new();
    for (case, conductance) in cases {
        for scheme in Scheme::ALL {
            let params = DiffusionParams { scheme, ..DiffusionParams::DEFAULT };
            let out = diffusion::diffuse(&checkerboard, &conductance, &params)?;
            let data = out.image.plane(0).data();
            let low = data.iter().copied().fold(f32::INFINITY, f32::min);
            let high = data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            rows.push(Stiff { case, scheme, growth: high - low, range: (low, high) });
        }
    }
    Ok(rows)
}

fn plateau(size: usize, side: usize) -> Plane {
    let start = (size - side) / 2;
    Plane::from_fn(size, size, |x, y| {
        let inside = |v: usize| (start..start + side).contains(&v);
        if inside(x) && inside(y) { 1.0 } else { 0.0 }
    })
}

fn optional(value: Option<f64>, precision: usize) -> String {
    value.map(|v| format!("{v:.precision$e}")).unwrap_or_default()
}

/// Digits of the optional measures when printed: more in the CSV than on the terminal.
#[derive(Debug, Clone, Copy)]
struct Precision {
    error: usize,
    psnr: usize,
    ssim: usize,
}

impl Precision {
    const CSV: Self = Self { error: 4, psnr: 3, ssim: 5 };
    const TABLE: Self = Self { error: 2, psnr: 2, ssim: 4 };
}

impl Row {
    /// `max_abs_err`, `rms_err`, `psnr`, `ssim` as text (empty when not measured).
    fn measures(&self, precision: Precision) -> [String; 4] {
        let fixed =
            |value: Option<f64>, digits: usize| value.map(|v| format!("{v:.digits$}")).unwrap_or_default();
        [
            optional(self.max_abs_err, precision.error),
            optional(self.rms_err, precision.error),
            fixed(self.psnr, precision.psnr),
            fixed(self.ssim, precision.ssim),
        ]
    }
}

fn csv(rows: &[Row]) -> String {
    let mut text = String::from("scheme,knob,time_ms,max_abs_err,rms_err,psnr,ssim\n");
    for row in rows {
        let [max_abs_err, rms_err, psnr, ssim] = row.measures(Precision::CSV);
        let _ = writeln!(
            text,
            "{},{},{:.4},{max_abs_err},{rms_err},{psnr},{ssim}",
            row.scheme, row.knob, row.time_ms
        );
    }
    text
}

fn stiff_csv(rows: &[Stiff]) -> String {
    let mut text = String::from("case,scheme,growth,min,max\n");
    for row in rows {
        let _ = writeln!(
            text,
            "\"{}\",{},{:.4},{},{}",
            row.case, row.scheme, row.growth, row.range.0, row.range.1
        );
    }
    text
}

fn print_table(rows: &[Row]) {
    println!(
        "\n{:<16} {:>6} {:>10} {:>12} {:>12} {:>8} {:>8}",
        "scheme", "knob", "time_ms", "max_abs_err", "rms_err", "psnr", "ssim"
    );
    for row in rows {
        let marker = if row.default { " (default)" } else { "" };
        let [max_abs_err, rms_err, psnr, ssim] = row.measures(Precision::TABLE);
        println!(
            "{:<16} {:>6} {:>10.3} {max_abs_err:>12} {rms_err:>12} {psnr:>8} {ssim:>8}{marker}",
            row.scheme, row.knob, row.time_ms
        );
    }
}

fn print_stiff(rows: &[Stiff]) {
    println!("\nstiff cases (64x64 checkerboard in [0, 1], T = 6): output range / input range");
    for row in rows {
        println!(
            "{:<38} {:<7} growth {:>10.4}  range [{:.4}, {:.4}]",
            row.case, row.scheme, row.growth, row.range.0, row.range.1
        );
    }
}

/// Log–log plot of max error against time, one curve per scheme; default settings circled.
fn plot(rows: &[Row], source: &str) -> anyhow::Result<String> {
    use plotters::prelude::*;

    let points: Vec<&Row> = rows.iter().filter(|row| row.max_abs_err.is_some()).collect();
    let floor = 1e-9;
    let error_of = |row: &Row| row.max_abs_err.unwrap_or(floor).max(floor);
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for row in &points {
        t0 = t0.min(row.time_ms);
        t1 = t1.max(row.time_ms);
        e0 = e0.min(error_of(row));
        e1 = e1.max(error_of(row));
    }
    if points.is_empty() {
        (t0, t1, e0, e1) = (0.1, 1.0, floor, 1.0);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("diffusion: max error vs time ({source})"), ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d((t0 / 1.5..t1 * 1.5).log_scale(), (e0 / 3.0..e1 * 3.0).log_scale())
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("median wall time (ms)")
            .x_labels(8)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_desc("max |u - exp(-TL) u0|")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(plot_error)?;
        let colours = [("paper", RED), ("stable", BLUE), ("exact", GREEN)];
        for (scheme, colour) in colours {
            let curve: Vec<(f64, f64)> = points
                .iter()
                .filter(|row| row.scheme == scheme)
                .map(|row| (row.time_ms, error_of(row)))
                .collect();
            chart
                .draw_series(LineSeries::new(curve.clone(), colour.stroke_width(2)))
                .map_err(plot_error)?
                .label(scheme)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            chart
                .draw_series(curve.iter().map(|&point| Circle::new(point, 3, colour.filled())))
                .map_err(plot_error)?;
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|row| row.scheme == scheme && row.default)
                        .map(|row| Circle::new((row.time_ms, error_of(row)), 8, colour)),
                )
                .map_err(plot_error)?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

fn plot_error(err: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing the plot failed: {err}")
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("output");
    let temporary = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&temporary, bytes).with_context(|| format!("cannot write {}", temporary.display()))?;
    std::fs::rename(&temporary, path).with_context(|| {
        let _ = std::fs::remove_file(&temporary);
        format!("cannot move {} to {}", temporary.display(), path.display())
    })
}
