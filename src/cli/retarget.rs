//! `interaxial retarget`: fits a shot's depth into a target screen's budget. Reads (or
//! matches) the disparities, takes robust percentiles, computes the plan (baseline scale and
//! vergence shift, [`interaxial_core::retarget::plan`]), prints it with the budget before and
//! after, and applies it: the new pair synthesized at the planned baseline (the `hero` kept),
//! translated by the planned shift (`retarget` node), written to `--out-left`/`--out-right`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use interaxial_core::Plane;
use interaxial_core::retarget::{
    Budget, Hero, Mapping, NearLimit, Plan, ShotDepth, Viewing, edge_violations, plan, plan_nonlinear,
    shot_depth,
};
use interaxial_graph::builder::GraphBuilder;
use interaxial_graph::frames::FrameRange;
use interaxial_graph::node::Catalog;
use interaxial_graph::pipeline::Graph;
use interaxial_graph::value::Value;

use super::UsageError;
use super::run::{Job, execute, finish, graph_error, write_atomically};
use super::synth::{Eye, FrameArgs, add_eye, add_write};

mod pipeline_file;

/// Arguments of `interaxial retarget`.
#[derive(Debug, Args)]
pub struct RetargetArgs {
    #[command(flatten)]
    frame: FrameArgs<true>,
    /// Width of the screen the shot was made for, metres.
    #[arg(long, value_name = "M")]
    source_width: f64,
    /// Viewing distance of that screen, metres.
    #[arg(long, value_name = "M")]
    source_distance: f64,
    /// Width of the target screen, metres (a 65-inch 16:9 television: 1.44).
    #[arg(long, value_name = "M")]
    target_width: f64,
    /// Viewing distance of the target screen, metres.
    #[arg(long, value_name = "M")]
    target_distance: f64,
    /// Interocular distance, metres.
    #[arg(long, value_name = "M", default_value_t = Viewing::INTEROCULAR)]
    interocular: f64,
    /// Largest parallax behind the target screen, as a fraction of the interocular.
    #[arg(long, value_name = "F", default_value_t = Budget::DEFAULT.far_of_interocular)]
    far: f64,
    /// Largest parallax in front of the target screen, degrees of vergence.
    #[arg(long, value_name = "DEG", conflicts_with = "near_percent")]
    near_degrees: Option<f64>,
    /// Largest parallax in front of the target screen, percent of its width.
    #[arg(long, value_name = "P")]
    near_percent: Option<f64>,
    /// Percent of the disparities ignored at each end (outliers).
    #[arg(long, value_name = "P", default_value_t = 1.0)]
    percentile: f32,
    /// How the disparities are mapped: `linear` (one baseline scale) or `nonlinear` (a
    /// monotone curve that keeps the subject's disparity gradient and compresses the rest).
    #[arg(long, value_name = "MAPPING", default_value = "linear")]
    mapping: String,
    /// The subject's disparities (pixels, `LOW:HIGH`) the non-linear mapping keeps at slope 1;
    /// by default the nearest quarter of the shot's (its 75th percentile to the near end).
    #[arg(long, value_name = "LOW:HIGH")]
    subject: Option<String>,
    /// The shot's frames (`1001-1100`, `1,3,7-9`) for inputs given as frame patterns (`####`):
    /// the percentiles are taken over all of them, one plan applied to each.
    #[arg(long, value_name = "RANGE")]
    frames: Option<String>,
    /// The view kept as it is: left, right or none (both synthesized).
    #[arg(long, value_name = "EYE", default_value = "left")]
    hero: String,
    /// What fills the strips the vergence shift uncovers: extend, crop or scale.
    #[arg(long, value_name = "EDGES", default_value = "crop")]
    edges: String,
    /// The new left view.
    #[arg(long, value_name = "L")]
    out_left: Option<PathBuf>,
    /// The new right view.
    #[arg(long, value_name = "R")]
    out_right: Option<PathBuf>,
    /// A histogram of the shot's parallax on the target screen before and after (SVG).
    #[arg(long, value_name = "OUT.svg")]
    histogram: Option<PathBuf>,
    /// Instead of applying the plan, save the pipeline that applies it (a pipeline file, its
    /// paths made absolute) for `interaxial run FILE --chunk START-END` on a farm: the plan is
    /// computed once over the shot, each chunk applies it.
    #[arg(long, value_name = "FILE.toml")]
    save_pipeline: Option<PathBuf>,
}

impl RetargetArgs {
    fn viewing(width: f64, distance: f64, interocular: f64) -> Viewing {
        Viewing { screen_width: width, distance, interocular }
    }

    fn budget(&self) -> Budget {
        let near = match (self.near_degrees, self.near_percent) {
            (_, Some(percent)) => NearLimit::PercentOfWidth(percent),
            (degrees, None) => NearLimit::Degrees(degrees.unwrap_or(1.0)),
        };
        Budget { far_of_interocular: self.far, near }
    }
}

/// The shot's frames (`--frames`); `None`: one frame, the inputs as given.
fn shot_frames(args: &RetargetArgs) -> anyhow::Result<Option<Vec<i64>>> {
    let Some(text) = &args.frames else { return Ok(None) };
    let range = FrameRange::parse(text).map_err(|why| UsageError(format!("--frames: {why}")))?;
    Ok(Some(range.frames().to_vec()))
}

/// The left disparity of each of the shot's `frames` (or of the one frame), through the same
/// inputs the pipeline reads.
fn left_disparities(args: &RetargetArgs, cwd: &Path, frames: Option<&[i64]>) -> anyhow::Result<Vec<Plane>> {
    match frames {
        None => Ok(vec![left_disparity(args, cwd, None)?]),
        Some(frames) => frames.iter().map(|&frame| left_disparity(args, cwd, Some(frame))).collect(),
    }
}

/// The left disparity of `frame` (or of the inputs as given).
fn left_disparity(args: &RetargetArgs, cwd: &Path, frame: Option<i64>) -> anyhow::Result<Plane> {
    let mut builder = Graph::builder("interaxial retarget: disparities");
    let ports = args.frame.add_inputs(&mut builder);
    if let Some(frame) = frame {
        builder.frames(&frame.to_string());
    }
    let graph = builder.base_dir(cwd).build(&Catalog::builtin()).map_err(graph_error)?;
    let job = Job { requested: vec![ports.disparity_left.into()], quiet: true, ..Job::default() };
    let outcome = execute(&graph, &job)?.ok_or_else(|| anyhow::anyhow!("no disparities"))?;
    match outcome.outputs.get(ports.disparity_left) {
        Some(Value::Disparity(plane)) => Ok((**plane).clone()),
        _ => Err(anyhow::anyhow!("the disparities could not be computed")),
    }
}

/// The plan as text: the shot's disparities, the scale and shift, the parallax on the source
/// screen, and on the target before and after, against the budget.
fn describe(plan: &Plan) -> String {
    let mm = |metres: f64| metres * 1e3;
    let mut text = String::new();
    let depth = plan.depth;
    let _ = writeln!(
        text,
        "shot disparity: {:.2} px (far) .. {:.2} px (near), image {} px wide",
        depth.far, depth.near, depth.width
    );
    let mapping = match plan.curve {
        None => format!(" (d' = {:.3}·d − {:.2})", plan.scale, plan.shift),
        Some(_) => String::new(),
    };
    let _ = writeln!(text, "plan: baseline x{:.3}, vergence shift {:.2} px{mapping}", plan.scale, plan.shift);
    if let Some(curve) = plan.curve {
        let knots: Vec<String> = curve.knots().iter().map(|[d, r]| format!("{d:.2} -> {r:.2}")).collect();
        let slopes: Vec<String> = curve.slopes().map(|slope| format!("{slope:.3}")).collect();
        let _ = writeln!(
            text,
            "mapping: nonlinear, d' = r(d) − {:.2} through {} px (slopes {})",
            plan.shift,
            knots.join(", "),
            slopes.join(", ")
        );
    }
    let _ = writeln!(
        text,
        "budget on the target: {:.1} mm behind, {:.1} mm in front",
        mm(plan.budget.0),
        mm(plan.budget.1)
    );
    for (label, parallax) in
        [("source screen", plan.source), ("target, before", plan.before), ("target, after", plan.after)]
    {
        let _ = writeln!(
            text,
            "{label:>15}: {:7.1} mm behind, {:7.1} mm in front ({:.2}° of vergence)",
            mm(parallax.behind),
            mm(parallax.in_front),
            parallax.in_front_degrees
        );
    }
    text
}

/// The subject's disparities: `text` (`LOW:HIGH`), or the nearest quarter of `frames`'.
fn subject<'a>(
    text: Option<&str>,
    frames: impl IntoIterator<Item = &'a Plane>,
    depth: ShotDepth,
) -> anyhow::Result<[f32; 2]> {
    let Some(text) = text else {
        return Ok([shot_depth(frames, 25.0)?.near, depth.near]);
    };
    let refuse =
        || UsageError(format!("--subject: `{text}` must be two disparities `LOW:HIGH` (pixels), low first"));
    let (low, high) = text.split_once(':').ok_or_else(refuse)?;
    let number = |v: &str| v.trim().parse::<f32>().ok().filter(|v| v.is_finite()).ok_or_else(refuse);
    let (low, high) = (number(low)?, number(high)?);
    if low >= high {
        return Err(refuse().into());
    }
    Ok([low, high])
}

/// The pipeline that applies `plan`: each synthesized view's maps, synthesis, artifact
/// removal, then the vergence shift on the pair and the writes.
fn pipeline(args: &RetargetArgs, plan: &Plan, hero: Hero) -> GraphBuilder {
    let mut builder = Graph::builder("interaxial retarget");
    let ports = args.frame.add_inputs(&mut builder);
    if let Some(range) = &args.frames {
        builder.frames(range);
    }
    let mut views = [ports.left.to_owned(), ports.right.to_owned()];
    for (index, eye) in ["left", "right"].into_iter().enumerate() {
        if hero_views(hero)[index] {
            let suffix = format!("_{eye}");
            let curve = plan.curve.map(|curve| curve.text()).unwrap_or_default();
            let spec =
                Eye { alpha: plan.scale, alpha_option: None, hero, eye, suffix: &suffix, curve: &curve };
            views[index] = add_eye(&mut builder, &ports, spec);
        }
    }
    builder
        .node("retarget", "retarget")
        .connect("left", &views[0])
        .connect("right", &views[1])
        .param("convergence", format!("{}px", plan.shift))
        .param("hero", hero.name())
        .connect("disparity", ports.disparity_left)
        .param("disparity_scale", plan.scale);
    if let Some(curve) = plan.curve {
        builder.param("curve", curve.text());
    }
    builder.param("edges", args.edges.as_str()).from_option("--edges");
    if let Some(path) = &args.out_left {
        add_write(&mut builder, "write_left", "retarget.left", path, "--out-left");
    }
    if let Some(path) = &args.out_right {
        add_write(&mut builder, "write_right", "retarget.right", path, "--out-right");
    }
    builder
}

/// Which views `hero` synthesizes, `[left, right]`.
fn hero_views(hero: Hero) -> [bool; 2] {
    [hero != Hero::Left, hero != Hero::Right]
}

/// An SVG histogram of the parallax (mm on the target screen) of `before` and `after`
/// (disparities, pixels), with the budget's limits as lines.
fn histogram(plan: &Plan, target: &Viewing, disparity: &Plane) -> String {
    let width = plan.depth.width;
    let to_mm = |d: f64| target.parallax(d, width) * 1e3;
    let known: Vec<f64> = disparity.data().iter().filter(|d| d.is_finite()).map(|&d| f64::from(d)).collect();
    let before: Vec<f64> = known.iter().map(|&d| to_mm(d)).collect();
    let after: Vec<f64> = known.iter().map(|&d| to_mm(plan.remap(d))).collect();
    let (budget_behind, budget_front) = (plan.budget.0 * 1e3, -plan.budget.1 * 1e3);
    let low = before.iter().chain(&after).copied().fold(budget_front, f64::min) - 5.0;
    let high = before.iter().chain(&after).copied().fold(budget_behind, f64::max) + 5.0;
    const BINS: usize = 80;
    let (plot_w, plot_h, margin) = (720.0, 260.0, 50.0);
    let counts = |values: &[f64]| {
        let mut bins = [0usize; BINS];
        for &v in values {
            let index = (((v - low) / (high - low)) * BINS as f64) as usize;
            bins[index.min(BINS - 1)] += 1;
        }
        bins
    };
    let (a, b) = (counts(&before), counts(&after));
    let most = a.iter().chain(&b).copied().max().unwrap_or(1).max(1) as f64;
    let x_of = |mm: f64| margin + (mm - low) / (high - low) * plot_w;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"12\">\n",
        plot_w + 2.0 * margin,
        plot_h + 2.0 * margin
    );
    let _ = writeln!(svg, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    for (bins, colour, label, row) in [(a, "#888888", "before", 0.0), (b, "#1f77b4", "after", 1.0)] {
        for (index, &count) in bins.iter().enumerate() {
            let h = count as f64 / most * plot_h;
            let x = margin + index as f64 * plot_w / BINS as f64;
            let _ = writeln!(
                svg,
                "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{h:.1}\" fill=\"{colour}\" fill-opacity=\"0.6\"/>",
                margin + plot_h - h,
                plot_w / BINS as f64
            );
        }
        let _ = writeln!(
            svg,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"12\" height=\"12\" fill=\"{colour}\"/><text x=\"{:.1}\" y=\"{:.1}\">{label}</text>",
            margin + plot_w - 120.0,
            margin + 4.0 + row * 18.0,
            margin + plot_w - 102.0,
            margin + 14.0 + row * 18.0
        );
    }
    for (mm, label) in [(budget_front, "budget in front"), (0.0, "screen"), (budget_behind, "budget behind")]
    {
        let x = x_of(mm);
        let _ = writeln!(
            svg,
            "<line x1=\"{x:.1}\" y1=\"{margin}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/><text x=\"{:.1}\" y=\"{:.1}\">{label}</text>",
            margin + plot_h,
            x + 3.0,
            margin - 6.0
        );
    }
    let _ = writeln!(
        svg,
        "<line x1=\"{margin}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"black\"/><text x=\"{2:.1}\" y=\"{3:.1}\" text-anchor=\"middle\">parallax on the target screen, mm (behind the screen positive); {4:.1} .. {5:.1}</text>",
        margin + plot_h,
        margin + plot_w,
        margin + plot_w / 2.0,
        margin + plot_h + 30.0,
        low,
        high
    );
    svg + "</svg>\n"
}

pub fn main(args: RetargetArgs) -> anyhow::Result<ExitCode> {
    let hero = Hero::from_name(&args.hero).map_err(|err| UsageError(format!("--hero: {err}")))?;
    let cwd = std::env::current_dir()?;
    let source = RetargetArgs::viewing(args.source_width, args.source_distance, args.interocular);
    let target = RetargetArgs::viewing(args.target_width, args.target_distance, args.interocular);
    let frames = shot_frames(&args)?;
    let disparities = left_disparities(&args, &cwd, frames.as_deref())?;
    let depth = shot_depth(&disparities, args.percentile)?;
    let planned =
        match Mapping::from_name(&args.mapping).map_err(|err| UsageError(format!("--mapping: {err}")))? {
            Mapping::Linear => plan(depth, &source, &target, &args.budget()),
            Mapping::Nonlinear => {
                let subject = subject(args.subject.as_deref(), &disparities, depth)?;
                plan_nonlinear(depth, &source, &target, &args.budget(), subject)
            }
        };
    // A budget the shot cannot meet is the request's fault: no retry helps (exit code 2).
    let plan = planned.map_err(|err| UsageError(err.to_string()))?;
    let described = describe(&plan);
    print!("{described}");
    // The report and the histogram show the shot's first frame.
    let disparity = &disparities[0];
    let mut moved = disparity.clone();
    moved.data_mut().iter_mut().for_each(|d| *d = plan.remap(f64::from(*d)) as f32);
    let cut = edge_violations(&moved, 0.5);
    println!(
        "frame-edge violations after: {:.1}% of the rows at the left edge, {:.1}% at the right",
        cut.left * 100.0,
        cut.right * 100.0
    );
    if let Some(path) = &args.histogram {
        write_atomically(path, histogram(&plan, &target, disparity).as_bytes())?;
    }
    if args.out_left.is_none() && args.out_right.is_none() {
        if args.save_pipeline.is_some() {
            return Err(UsageError(
                "--save-pipeline: give --out-left or --out-right (the pipeline's outputs)".into(),
            )
            .into());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let mut builder = pipeline(&args, &plan, hero);
    let graph = builder.base_dir(&cwd).build(&Catalog::builtin()).map_err(graph_error)?;
    if let Some(path) = &args.save_pipeline {
        let text = pipeline_file::pipeline_file(builder.description(), &cwd, &described)?;
        write_atomically(path, text.as_bytes())?;
        println!("saved the pipeline that applies the plan: {}", path.display());
        return Ok(ExitCode::SUCCESS);
    }
    let job = Job { with_sinks: true, quiet: true, ..Job::default() };
    let Some(outcome) = execute(&graph, &job)? else { return Ok(ExitCode::SUCCESS) };
    finish(&outcome)
}
