//! The method over a shot, frame after frame: [`NewViewChain`] runs the four stages on each
//! frame, with the temporal filter ([`ViewFilter`]) on or off, and measures each result —
//! PSNR and flicker against a ground truth where there is one, the warping error along the new
//! view's motion always. `interaxial synth --frames` runs it over files, `interaxial demo
//! --frames N` ([`run_shot`]) over the moving synthetic scene, with the scene's exact
//! disparities and with matched ones, each with temporal filtering off and on.
//!
//! Only one frame of the shot is held at a time, with each chain's past (its previous output
//! and errors): memory does not grow with the shot.

use interaxial_core::Result;
use interaxial_core::backward_map::{BackwardMapParams, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::image::{Image, Plane};
use interaxial_core::metrics::{TemporalMeter, error_image, psnr};
use interaxial_core::motion::Motion;
use interaxial_core::scene::sequence::SceneSequence;
use interaxial_core::synthesis::synthesize;
use interaxial_core::temporal::{InputMotion, ViewFilter, ViewFilterParams, ViewMotion, view_motion};
use serde::Serialize;

/// What the synthetic shot's run measured, chain by chain.
#[derive(Debug, Serialize)]
pub struct ShotReport {
    /// `[width, height]`.
    pub size: [usize; 2],
    /// The frames run, from 1.
    pub frames: usize,
    /// Position of the new view.
    pub alpha: f32,
    /// Exact and matched disparities, temporal filtering off and on.
    pub chains: Vec<ChainReport>,
}

/// The figures of one chain (disparity source × temporal mode).
#[derive(Debug, Serialize)]
pub struct ChainReport {
    /// `exact` (the scene's), `matched`, or `read` (from files).
    pub disparities: &'static str,
    /// Whether the new view was filtered along motion.
    pub temporal: bool,
    /// Mean PSNR (dB) of the raw synthesized view over the frames (with a ground truth).
    pub mean_psnr_before: Option<f64>,
    /// Mean PSNR (dB) after artifact removal (and temporal filtering, when on).
    pub mean_psnr_after: Option<f64>,
    /// Flicker (RMS, see `metrics`) of the raw view over the shot (with a ground truth).
    pub flicker_before: Option<f64>,
    /// Flicker of the output over the shot.
    pub flicker_after: Option<f64>,
    /// Warping error (RMS) of the raw view along the new view's motion over the shot.
    pub warping_error_before: Option<f64>,
    /// Warping error of the output.
    pub warping_error_after: Option<f64>,
    /// Frame by frame.
    pub per_frame: Vec<FrameFigures>,
}

/// One frame's figures (`null` where there is no ground truth, or no previous frame).
#[derive(Debug, Serialize)]
pub struct FrameFigures {
    /// The frame number.
    pub frame: i64,
    /// PSNR (dB) before artifact removal.
    pub psnr_before: Option<f64>,
    /// PSNR (dB) of the output.
    pub psnr_after: Option<f64>,
    /// Flicker against the previous frame before removal.
    pub flicker_before: Option<f64>,
    /// Flicker of the output.
    pub flicker_after: Option<f64>,
    /// Warping error against the previous frame before removal.
    pub warping_error_before: Option<f64>,
    /// Warping error of the output.
    pub warping_error_after: Option<f64>,
}

/// One frame of a shot as a chain takes it.
#[derive(Debug, Clone, Copy)]
pub struct ShotInput<'a> {
    /// The frame number.
    pub number: i64,
    /// The left view.
    pub left: &'a Image,
    /// The right view.
    pub right: &'a Image,
    /// `d_l`.
    pub disparity_left: &'a Plane,
    /// `d_r`.
    pub disparity_right: &'a Plane,
    /// The backward motions of the left and right views from the previous frame (`None` on
    /// the first frame, or at a cut).
    pub motion: Option<[&'a Motion; 2]>,
    /// The exact new view, if known.
    pub truth: Option<&'a Image>,
    /// The exact motion of the new view, for the flicker (else the derived one is used).
    pub truth_motion: Option<&'a Motion>,
}

/// A frame's results.
#[derive(Debug)]
pub struct NewViewFrame {
    /// The new view before artifact removal.
    pub raw: Image,
    /// The artifact (confidence) map.
    pub confidence: Plane,
    /// The output: after artifact removal and, when on, temporal filtering.
    pub out: Image,
}

/// The four stages and, when on, the temporal filter over a shot, with the chain's past and
/// figures (see the [module docs](self)).
#[derive(Debug)]
pub struct NewViewChain {
    alpha: f32,
    filter: Option<ViewFilter>,
    flicker: [TemporalMeter; 2],
    warping: [TemporalMeter; 2],
    report: ChainReport,
}

impl NewViewChain {
    /// A chain at `alpha` whose disparities are `disparities`; temporal when `temporal` holds
    /// the filter's parameters.
    pub fn new(disparities: &'static str, alpha: f32, temporal: Option<ViewFilterParams>) -> Result<Self> {
        Ok(Self {
            alpha,
            filter: temporal.map(ViewFilter::new).transpose()?,
            flicker: Default::default(),
            warping: Default::default(),
            report: ChainReport {
                disparities,
                temporal: temporal.is_some(),
                mean_psnr_before: None,
                mean_psnr_after: None,
                flicker_before: None,
                flicker_after: None,
                warping_error_before: None,
                warping_error_after: None,
                per_frame: Vec::new(),
            },
        })
    }

    /// Runs the stages on `frame`, filters the result along the new view's motion when the
    /// chain is temporal, and measures it.
    pub fn step(&mut self, frame: &ShotInput<'_>) -> Result<NewViewFrame> {
        let (d_l, d_r) = (frame.disparity_left, frame.disparity_right);
        let params = BackwardMapParams { alpha: self.alpha, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps(d_l, d_r, &params)?;
        let raw = synthesize(frame.left, frame.right, &maps)?.image;
        let artifacts = confidence(&raw, frame.left, frame.right, &maps, &ConfidenceParams::DEFAULT)?;
        let clean = diffuse(&raw, &artifacts, &DiffusionParams::DEFAULT)?.image;
        let motion = frame
            .motion
            .map(|[left, right]| {
                view_motion(&maps, InputMotion { left, right, disparity_left: d_l, disparity_right: d_r })
            })
            .transpose()?;
        let out = match &mut self.filter {
            Some(filter) => filter.filter(&clean, motion.as_ref().map(ViewMotion::Given))?.clone(),
            None => clean,
        };
        let [warp_before, warp_after] = &mut self.warping;
        let mut figures = FrameFigures {
            frame: frame.number,
            psnr_before: None,
            psnr_after: None,
            flicker_before: None,
            flicker_after: None,
            warping_error_before: warp_before.push(raw.clone(), motion.as_ref())?,
            warping_error_after: warp_after.push(out.clone(), motion.as_ref())?,
        };
        if let Some(truth) = frame.truth {
            let along = frame.truth_motion.or(motion.as_ref());
            let [before, after] = &mut self.flicker;
            figures.psnr_before = Some(psnr(truth, &raw, 1.0)?);
            figures.psnr_after = Some(psnr(truth, &out, 1.0)?);
            figures.flicker_before = before.push(error_image(&raw, truth)?, along)?;
            figures.flicker_after = after.push(error_image(&out, truth)?, along)?;
        }
        self.report.per_frame.push(figures);
        Ok(NewViewFrame { raw, confidence: artifacts, out })
    }

    /// The chain's figures over the shot.
    pub fn finish(mut self) -> ChainReport {
        let frames = &self.report.per_frame;
        let mean = |of: fn(&FrameFigures) -> Option<f64>| -> Option<f64> {
            let values: Option<Vec<f64>> = frames.iter().map(of).collect();
            values.filter(|values| !values.is_empty()).map(|v| v.iter().sum::<f64>() / v.len() as f64)
        };
        self.report.mean_psnr_before = mean(|figures| figures.psnr_before);
        self.report.mean_psnr_after = mean(|figures| figures.psnr_after);
        self.report.flicker_before = self.flicker[0].shot();
        self.report.flicker_after = self.flicker[1].shot();
        self.report.warping_error_before = self.warping[0].shot();
        self.report.warping_error_after = self.warping[1].shot();
        self.report
    }
}

/// Frame `number` of the synthetic shot: its views, the exact new view and disparities, and
/// the backward motions of the left, right and new views (none on the first frame).
struct SceneFrame {
    left: Image,
    right: Image,
    truth: Image,
    exact: [Plane; 2],
    motion: Option<[Motion; 3]>,
}

impl SceneFrame {
    fn new(shot: &SceneSequence, number: i64, first: bool, alpha: f32) -> Result<Self> {
        let scene = shot.frame(number)?;
        let motion = match first {
            true => None,
            false => {
                Some([shot.motion(number, 0.0)?, shot.motion(number, 1.0)?, shot.motion(number, alpha)?])
            }
        };
        Ok(Self {
            left: scene.left(),
            right: scene.right(),
            truth: scene.view(alpha)?,
            exact: [scene.disparity_left(), scene.disparity_right()],
            motion,
        })
    }

    /// The frame as a chain takes it, with disparities `d_l`, `d_r`.
    fn input<'a>(&'a self, number: i64, d_l: &'a Plane, d_r: &'a Plane) -> ShotInput<'a> {
        ShotInput {
            number,
            left: &self.left,
            right: &self.right,
            disparity_left: d_l,
            disparity_right: d_r,
            motion: self.motion.as_ref().map(|[left, right, _]| [left, right]),
            truth: Some(&self.truth),
            truth_motion: self.motion.as_ref().map(|[_, _, view]| view),
        }
    }
}

/// Runs frames `1..=frames` of the moving scene at `width × height` through the four chains
/// (exact and matched disparities, temporal off and on).
pub fn run_shot(width: usize, height: usize, frames: usize, alpha: f32) -> Result<ShotReport> {
    let shot = SceneSequence::new(width, height)?;
    let last = frames as i64;
    let max_disparity = shot.disparity_max(1..=last)?.ceil() as i32 + 1;
    let settings = DisparitySettings {
        min_disparity: Bound::Given(0),
        max_disparity: Bound::Given(max_disparity),
        ..DisparitySettings::DEFAULT
    };
    let temporal = Some(ViewFilterParams::DEFAULT);
    let mut chains = [
        NewViewChain::new("exact", alpha, None)?,
        NewViewChain::new("exact", alpha, temporal)?,
        NewViewChain::new("matched", alpha, None)?,
        NewViewChain::new("matched", alpha, temporal)?,
    ];
    for number in 1..=last {
        let frame = SceneFrame::new(&shot, number, number == 1, alpha)?;
        let (matched, _) = compute_disparities(&frame.left, &frame.right, &settings)?;
        let (exact_chains, matched_chains) = chains.split_at_mut(2);
        for chain in exact_chains {
            chain.step(&frame.input(number, &frame.exact[0], &frame.exact[1]))?;
        }
        for chain in matched_chains {
            chain.step(&frame.input(number, &matched.left, &matched.right))?;
        }
    }
    Ok(ShotReport { size: [width, height], frames, alpha, chains: chains.map(NewViewChain::finish).into() })
}

/// A figure for the terminal (`-` where there is none).
pub fn show(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

/// The chains' figures as a table for the terminal.
pub fn print_chains(chains: &[ChainReport]) {
    println!(
        "  {:<12} {:<9} {:>12} {:>12} {:>15} {:>15} {:>13} {:>13}",
        "disparities",
        "temporal",
        "PSNR before",
        "PSNR after",
        "flicker before",
        "flicker after",
        "warp before",
        "warp after"
    );
    for chain in chains {
        println!(
            "  {:<12} {:<9} {:>9} dB {:>9} dB {:>15} {:>15} {:>13} {:>13}",
            chain.disparities,
            if chain.temporal { "on" } else { "off" },
            show(chain.mean_psnr_before, 2),
            show(chain.mean_psnr_after, 2),
            show(chain.flicker_before, 5),
            show(chain.flicker_after, 5),
            show(chain.warping_error_before, 5),
            show(chain.warping_error_after, 5),
        );
    }
}

/// The report as a table for the terminal.
pub fn print_table(report: &ShotReport) {
    let [width, height] = report.size;
    println!(
        "moving synthetic scene {width}x{height}, {} frames, alpha {}: quality against the exact view",
        report.frames, report.alpha
    );
    print_chains(&report.chains);
}

/// An SVG plot of the output's flicker per frame, one line per chain (`label(chain)` names
/// it): frames along x, flicker along y from 0.
pub fn flicker_plot(chains: &[ChainReport], label: impl Fn(&ChainReport) -> String) -> String {
    const WIDTH: f64 = 640.0;
    const HEIGHT: f64 = 320.0;
    const MARGIN: f64 = 48.0;
    const COLOURS: [&str; 4] = ["#1b9e77", "#7570b3", "#d95f02", "#e7298a"];
    let points = |chain: &ChainReport| -> Vec<(i64, f64)> {
        chain.per_frame.iter().filter_map(|f| Some((f.frame, f.flicker_after?))).collect()
    };
    let all: Vec<(i64, f64)> = chains.iter().flat_map(points).collect();
    let first = all.iter().map(|p| p.0).min().unwrap_or(0);
    let last = all.iter().map(|p| p.0).max().unwrap_or(0).max(first + 1);
    let top = all.iter().map(|p| p.1).fold(0.0f64, f64::max).max(1e-6) * 1.1;
    let x = |frame: i64| MARGIN + (frame - first) as f64 / (last - first) as f64 * (WIDTH - 2.0 * MARGIN);
    let y = |value: f64| HEIGHT - MARGIN - value / top * (HEIGHT - 2.0 * MARGIN);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" \
         font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let (left, right, bottom) = (MARGIN, WIDTH - MARGIN, HEIGHT - MARGIN);
    svg += &format!(
        "<path d=\"M{left} {MARGIN} V{bottom} H{right}\" stroke=\"black\" fill=\"none\"/>\n\
         <text x=\"{left}\" y=\"{}\">flicker (RMS)</text>\n\
         <text x=\"{right}\" y=\"{}\" text-anchor=\"end\">frame</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"end\">{top:.4}</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"end\">0</text>\n\
         <text x=\"{left}\" y=\"{}\" text-anchor=\"middle\">{first}</text>\n\
         <text x=\"{right}\" y=\"{}\" text-anchor=\"middle\">{last}</text>\n",
        MARGIN - 12.0,
        bottom + 30.0,
        left - 4.0,
        MARGIN + 4.0,
        left - 4.0,
        bottom,
        bottom + 16.0,
        bottom + 16.0,
    );
    for (index, chain) in chains.iter().enumerate() {
        let colour = COLOURS[index % COLOURS.len()];
        let path: Vec<String> =
            points(chain).iter().map(|&(f, v)| format!("{:.1},{:.1}", x(f), y(v))).collect();
        let dash = if chain.temporal { "" } else { " stroke-dasharray=\"5 3\"" };
        svg += &format!(
            "<polyline points=\"{}\" stroke=\"{colour}\" fill=\"none\" stroke-width=\"1.5\"{dash}/>\n\
             <text x=\"{}\" y=\"{}\" fill=\"{colour}\">{}</text>\n",
            path.join(" "),
            right - 150.0,
            MARGIN + 14.0 * index as f64,
            label(chain),
        );
    }
    svg + "</svg>\n"
}
