//! The numerics report: error against run time of each diffusion scheme, swept over its cost
//! knob (paper: iterations at Δt = 0.3; stable: explicit steps at T = 6; exact: Chebyshev
//! terms K), measured against `exp(−T·L)·u₀` computed in `f64`; the whole pipeline at a few
//! diffusion settings, scored by PSNR/SSIM against the exact view when it is known; the growth
//! of the stiff checkerboard per scheme.
//!
//! A [`Stereo`] frame (the synthetic scene, [`Stereo::synthetic`], or any frame in memory)
//! gives the diffusion its input ([`DiffusionInput`]); [`measure`] runs everything into a
//! [`Report`], which renders as CSV ([`Report::csv`], [`Report::stiff_csv`]), terminal tables
//! ([`Report::table`], [`Report::stiff_table`]) and an SVG plot ([`Report::plot`]), and
//! [`Report::write`] saves `report.csv`, `stiff.csv` and `error_vs_time.svg`.

use std::path::Path;
use std::time::Instant;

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

use crate::error::{Context as _, Error, Result};
use crate::output::{create_folder, write_atomically};

/// A stereo pair, its disparities, the position of the new view and, when known, the exact
/// view there.
#[derive(Debug, Clone)]
pub struct Stereo {
    /// The left view.
    pub left: Image,
    /// The right view.
    pub right: Image,
    /// The left view's disparity.
    pub disparity_left: Plane,
    /// The right view's disparity.
    pub disparity_right: Plane,
    /// Position of the new view: 0 = left camera, 1 = right camera.
    pub alpha: f32,
    /// The exact view at `alpha`, if known: pipeline rows get PSNR and SSIM.
    pub truth: Option<Image>,
    /// The largest disparity, for the block matcher's search range (0: the matcher's
    /// smallest range, 16).
    pub disparity_max: f32,
}

impl Stereo {
    /// The synthetic scene at `width × height`, with its exact disparities and view at `alpha`.
    pub fn synthetic(width: usize, height: usize, alpha: f32) -> Result<Self> {
        let scene = SyntheticScene::new(width, height).context_with(|| "synthetic scene")?;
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

    /// The same pair with the block matcher's disparities instead of its own.
    pub fn matched(&self) -> Result<Stereo> {
        let max_disparity = ((self.disparity_max / 16.0).ceil() as usize).max(1) * 16;
        let params = MatchParams { max_disparity, ..MatchParams::DEFAULT };
        let pair = block_match(&self.left, &self.right, &params).context_with(|| "block matcher")?;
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

    /// Stages 1–3 with the `detection` params: the synthesized view and its artifact map.
    fn synthesize(&self, detection: &ConfidenceParams) -> Result<(Image, Plane)> {
        let params = BackwardMapParams { alpha: self.alpha, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps(&self.disparity_left, &self.disparity_right, &params)?;
        let view = synthesize(&self.left, &self.right, &maps)?;
        let map = confidence(&view.image, &self.left, &self.right, &maps, detection)?;
        Ok((view.image, map))
    }
}

/// What the diffusion sweep runs on: a frame's synthesized view and the artifact map of the
/// paper's detection (which fills its 5% quota on any scene: the most work for the diffusion).
#[derive(Debug)]
pub struct DiffusionInput {
    /// How the plot and the summary name the input.
    pub source: String,
    /// The synthesized view.
    pub image: Image,
    /// Its artifact map.
    pub conductance: Plane,
    /// The pixels the diffusion works on.
    pub set: ActiveSet,
}

impl DiffusionInput {
    /// The input of `stereo`, named `name` (e.g. `synthetic scene 96x54`).
    pub fn new(stereo: &Stereo, name: &str) -> Result<Self> {
        let paper_detection = ConfidenceParams { detection: Detection::Paper, ..ConfidenceParams::DEFAULT };
        let (image, conductance) = stereo.synthesize(&paper_detection)?;
        let source = format!("{name}, alpha {}, paper detection", stereo.alpha);
        let set = ActiveSet::new(&conductance).context_with(|| "conductance map")?;
        Ok(Self { source, image, conductance, set })
    }

    /// One line on the input: its source, shape, and how much of it the diffusion works on.
    pub fn summary(&self) -> String {
        let (width, height) = self.image.size();
        let nonzero = self.conductance.data().iter().filter(|&&c| c > 0.0).count();
        format!(
            "diffusion input: {}, {width}x{height}x{}, conductance non-zero on {:.2}%, \
             {} active pixels ({:.2}%), max d(p) = {:.3}",
            self.source,
            self.image.channels(),
            100.0 * nonzero as f64 / (width * height) as f64,
            self.set.len(),
            100.0 * self.set.len() as f64 / (width * height) as f64,
            self.set.max_degree()
        )
    }
}

/// Which pipeline rows a report has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PipelineRows {
    /// `pipeline:*` on the frame's own disparities, then `matched:*` on the block matcher's.
    GivenAndMatched,
    /// `pipeline:*` only: the frame's disparities were given.
    Given,
    /// `matched:*` only: the frame's disparities came from the block matcher.
    Matched,
}

/// One line of `report.csv`: a diffusion run (errors against the reference) or a pipeline
/// run (PSNR/SSIM against the exact view).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `paper`, `stable`, `exact`, or `{prefix}:{scheme}` for the pipeline rows.
    pub scheme: String,
    /// The cost knob: iterations, steps, or Chebyshev terms.
    pub knob: u32,
    /// Median wall time, ms.
    pub time_ms: f64,
    /// Largest deviation from the reference.
    pub max_abs_err: Option<f64>,
    /// RMS deviation from the reference.
    pub rms_err: Option<f64>,
    /// PSNR against the exact view (dB, peak 1).
    pub psnr: Option<f64>,
    /// SSIM against the exact view.
    pub ssim: Option<f64>,
    /// Whether this is the scheme's default setting.
    pub default: bool,
}

/// Growth of the output range over the input range on a stiff case, for one scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct Stiff {
    /// The case.
    pub case: &'static str,
    /// The scheme.
    pub scheme: Scheme,
    /// Output range over the input range (which is 1).
    pub growth: f32,
    /// Smallest and largest output.
    pub range: (f32, f32),
}

/// Everything the numerics report measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// How the input is named ([`DiffusionInput::source`]).
    pub source: String,
    /// The diffusion sweep, then the pipeline rows.
    pub rows: Vec<Row>,
    /// The stiff cases.
    pub stiff: Vec<Stiff>,
}

/// The whole report: the diffusion sweep on `input`, the `pipelines` rows on `stereo` (each
/// timing the median of `repeats` runs, at least 1) and the stiff cases.
pub fn measure(
    input: &DiffusionInput,
    stereo: &Stereo,
    pipelines: PipelineRows,
    repeats: u32,
) -> Result<Report> {
    let mut rows = diffusion_rows(input, repeats);
    match pipelines {
        PipelineRows::GivenAndMatched => {
            rows.extend(pipeline_rows("pipeline", stereo, repeats)?);
            rows.extend(pipeline_rows("matched", &stereo.matched()?, repeats)?);
        }
        PipelineRows::Given => rows.extend(pipeline_rows("pipeline", stereo, repeats)?),
        PipelineRows::Matched => rows.extend(pipeline_rows("matched", stereo, repeats)?),
    }
    Ok(Report { source: input.source.clone(), rows, stiff: stiff_rows()? })
}

/// The sweep of each scheme's cost knob, timed (median of `repeats`, at least 1) and
/// compared with the f64 reference.
pub fn diffusion_rows(input: &DiffusionInput, repeats: u32) -> Vec<Row> {
    let DiffusionInput { image, set, .. } = input;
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
        rows.push(measure_plan("paper", iterations, default, input, &plan, &reference, repeats));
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
        rows.push(measure_plan("stable", steps, factor == 1, input, &plan, &reference, repeats));
    }

    let default_terms = terms_for_tolerance(final_time * max_degree, f64::from(defaults.tolerance));
    let mut term_counts = vec![2, 4, 8, 12, 16, 20, 24, 32, 48, default_terms];
    term_counts.sort_unstable();
    term_counts.dedup();
    for terms in term_counts {
        let plan = Plan::Chebyshev { final_time, terms };
        let default = terms == default_terms;
        rows.push(measure_plan("exact", terms, default, input, &plan, &reference, repeats));
    }
    rows
}

/// Times `plan` (building the active set included, as `diffuse` does) and measures its error.
fn measure_plan(
    scheme: &str,
    knob: u32,
    default: bool,
    input: &DiffusionInput,
    plan: &Plan,
    reference: &[Vec<f64>],
    repeats: u32,
) -> Row {
    let DiffusionInput { image, conductance, set, .. } = input;
    let mut times = Vec::new();
    let mut output = image.clone();
    for _ in 0..repeats.max(1) {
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

/// The median of `times` (the upper one of an even count); `times` must not be empty.
fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The whole pipeline (stages 1–4, default detection) at a few diffusion settings, timed
/// (median of `repeats`, at least 1) and scored against the exact view if known; rows are
/// named `{prefix}:{scheme}` (`none` = no diffusion).
pub fn pipeline_rows(prefix: &str, stereo: &Stereo, repeats: u32) -> Result<Vec<Row>> {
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
        for _ in 0..repeats.max(1) {
            let start = Instant::now();
            let (mut image, map) = stereo.synthesize(&ConfidenceParams::DEFAULT)?;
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

/// Each scheme on a 64×64 checkerboard in [0, 1] at the default `T`, with conductance 1
/// everywhere and on 4×4 and 9×9 plateaus.
pub fn stiff_rows() -> Result<Vec<Stiff>> {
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

/// A `size × size` map with conductance 1 on the centred `side × side` square, 0 elsewhere.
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

impl Report {
    /// `report.csv`: scheme, knob, time_ms, max_abs_err, rms_err, psnr, ssim (empty fields for
    /// what a row does not measure).
    pub fn csv(&self) -> String {
        lines("scheme,knob,time_ms,max_abs_err,rms_err,psnr,ssim\n", &self.rows, |row| {
            let [max_abs_err, rms_err, psnr, ssim] = row.measures(Precision::CSV);
            format!("{},{},{:.4},{max_abs_err},{rms_err},{psnr},{ssim}", row.scheme, row.knob, row.time_ms)
        })
    }

    /// `stiff.csv`: case, scheme, growth, min, max.
    pub fn stiff_csv(&self) -> String {
        lines("case,scheme,growth,min,max\n", &self.stiff, |row| {
            format!("\"{}\",{},{:.4},{},{}", row.case, row.scheme, row.growth, row.range.0, row.range.1)
        })
    }

    /// The rows as an aligned terminal table after a blank line, default settings marked.
    pub fn table(&self) -> String {
        let header = format!(
            "\n{:<16} {:>6} {:>10} {:>12} {:>12} {:>8} {:>8}\n",
            "scheme", "knob", "time_ms", "max_abs_err", "rms_err", "psnr", "ssim"
        );
        lines(&header, &self.rows, |row| {
            let marker = if row.default { " (default)" } else { "" };
            let [max_abs_err, rms_err, psnr, ssim] = row.measures(Precision::TABLE);
            format!(
                "{:<16} {:>6} {:>10.3} {max_abs_err:>12} {rms_err:>12} {psnr:>8} {ssim:>8}{marker}",
                row.scheme, row.knob, row.time_ms
            )
        })
    }

    /// The stiff cases as a terminal table after a blank line.
    pub fn stiff_table(&self) -> String {
        let header = "\nstiff cases (64x64 checkerboard in [0, 1], T = 6): output range / input range\n";
        lines(header, &self.stiff, |row| {
            format!(
                "{:<38} {:<7} growth {:>10.4}  range [{:.4}, {:.4}]",
                row.case, row.scheme, row.growth, row.range.0, row.range.1
            )
        })
    }

    /// Log–log SVG plot of max error against time, one curve per scheme; default settings
    /// circled.
    pub fn plot(&self) -> Result<String> {
        plot(&self.rows, &self.source)
    }

    /// Writes `report.csv`, `stiff.csv` and `error_vs_time.svg` into `out`, created if needed.
    pub fn write(&self, out: &Path) -> Result<()> {
        create_folder(out, "the report folder ")?;
        write_atomically(&out.join("report.csv"), self.csv().as_bytes())?;
        write_atomically(&out.join("stiff.csv"), self.stiff_csv().as_bytes())?;
        write_atomically(&out.join("error_vs_time.svg"), self.plot()?.as_bytes())
    }
}

/// `header`, then the line of each row, each ended by a newline.
fn lines<T>(header: &str, rows: &[T], line: impl Fn(&T) -> String) -> String {
    let mut text = header.to_owned();
    for row in rows {
        text += &line(row);
        text.push('\n');
    }
    text
}

/// Log–log plot of max error against time, one curve per scheme; default settings circled.
fn plot(rows: &[Row], source: &str) -> Result<String> {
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

fn plot_error(err: impl std::fmt::Display) -> Error {
    Error::Plot(err.to_string())
}
