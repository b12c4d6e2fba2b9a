//! `interaxial demo --frames N`: the method over the moving synthetic scene, frame after
//! frame, with the scene's exact disparities and with matched ones, each with temporal
//! filtering off (every frame alone) and on ([`DisparityFilter`]); PSNR against the exact
//! view and flicker along its exact motion, before and after artifact removal.
//!
//! Only one frame of the shot is held at a time, with each chain's past (its filtered maps and
//! its previous errors): memory does not grow with the shot.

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
use interaxial_core::temporal::{DisparityFilter, StereoFrame, TemporalParams};
use serde::Serialize;

/// What the shot's run measured, chain by chain.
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
    /// `exact` (the scene's) or `matched`.
    pub disparities: &'static str,
    /// Whether the disparities were filtered along motion.
    pub temporal: bool,
    /// Mean PSNR (dB) of the raw synthesized view over the frames.
    pub mean_psnr_before: f64,
    /// Mean PSNR (dB) after artifact removal.
    pub mean_psnr_after: f64,
    /// Flicker (RMS, see `metrics`) of the raw view over the shot.
    pub flicker_before: Option<f64>,
    /// Flicker after artifact removal over the shot.
    pub flicker_after: Option<f64>,
    /// Frame by frame.
    pub per_frame: Vec<FrameFigures>,
}

/// One frame's figures.
#[derive(Debug, Serialize)]
pub struct FrameFigures {
    /// The frame number.
    pub frame: i64,
    /// PSNR (dB) before artifact removal.
    pub psnr_before: f64,
    /// PSNR (dB) after artifact removal.
    pub psnr_after: f64,
    /// Flicker against the previous frame before removal (`null` on the first frame).
    pub flicker_before: Option<f64>,
    /// Flicker after removal.
    pub flicker_after: Option<f64>,
}

/// One frame of the shot: its views, the exact new view, and the backward motions of the
/// left, right and new views from the previous frame (none on the first frame).
struct ShotFrame {
    number: i64,
    left: Image,
    right: Image,
    truth: Image,
    exact: [Plane; 2],
    motion: Option<[Motion; 3]>,
}

/// A chain's past and figures.
struct Chain {
    filter: Option<DisparityFilter>,
    before: TemporalMeter,
    after: TemporalMeter,
    report: ChainReport,
}

impl Chain {
    fn new(disparities: &'static str, temporal: Option<TemporalParams>) -> Result<Self> {
        Ok(Self {
            filter: temporal.map(DisparityFilter::new).transpose()?,
            before: TemporalMeter::new(),
            after: TemporalMeter::new(),
            report: ChainReport {
                disparities,
                temporal: temporal.is_some(),
                mean_psnr_before: 0.0,
                mean_psnr_after: 0.0,
                flicker_before: None,
                flicker_after: None,
                per_frame: Vec::new(),
            },
        })
    }

    /// Runs the four stages on `frame` with disparities `d_l`, `d_r` (filtered first when the
    /// chain is temporal) and measures the result.
    fn step(&mut self, frame: &ShotFrame, d_l: &Plane, d_r: &Plane, alpha: f32) -> Result<()> {
        let filtered;
        let (d_l, d_r) = match &mut self.filter {
            Some(filter) => {
                let motions = frame.motion.as_ref().map(|[left, right, _]| [left, right]);
                let views = StereoFrame {
                    left: &frame.left,
                    right: &frame.right,
                    disparity_left: d_l,
                    disparity_right: d_r,
                };
                filtered = filter.filter(views, motions)?;
                (&filtered[0], &filtered[1])
            }
            None => (d_l, d_r),
        };
        let params = BackwardMapParams { alpha, ..BackwardMapParams::DEFAULT };
        let maps = backward_maps(d_l, d_r, &params)?;
        let raw = synthesize(&frame.left, &frame.right, &maps)?.image;
        let artifacts = confidence(&raw, &frame.left, &frame.right, &maps, &ConfidenceParams::DEFAULT)?;
        let clean = diffuse(&raw, &artifacts, &DiffusionParams::DEFAULT)?.image;
        let view_motion = frame.motion.as_ref().map(|[_, _, view]| view);
        let figures = FrameFigures {
            frame: frame.number,
            psnr_before: psnr(&frame.truth, &raw, 1.0)?,
            psnr_after: psnr(&frame.truth, &clean, 1.0)?,
            flicker_before: self.before.push(error_image(&raw, &frame.truth)?, view_motion)?,
            flicker_after: self.after.push(error_image(&clean, &frame.truth)?, view_motion)?,
        };
        self.report.per_frame.push(figures);
        Ok(())
    }

    fn finish(mut self) -> ChainReport {
        let frames = self.report.per_frame.len().max(1) as f64;
        let mean = |of: fn(&FrameFigures) -> f64| self.report.per_frame.iter().map(of).sum::<f64>() / frames;
        self.report.mean_psnr_before = mean(|figures| figures.psnr_before);
        self.report.mean_psnr_after = mean(|figures| figures.psnr_after);
        self.report.flicker_before = self.before.shot();
        self.report.flicker_after = self.after.shot();
        self.report
    }
}

/// Frame `number` of `shot`, with its motions when it is not the first frame.
fn shot_frame(shot: &SceneSequence, number: i64, first: bool, alpha: f32) -> Result<ShotFrame> {
    let scene = shot.frame(number)?;
    let motion = match first {
        true => None,
        false => Some([shot.motion(number, 0.0)?, shot.motion(number, 1.0)?, shot.motion(number, alpha)?]),
    };
    Ok(ShotFrame {
        number,
        left: scene.left(),
        right: scene.right(),
        truth: scene.view(alpha)?,
        exact: [scene.disparity_left(), scene.disparity_right()],
        motion,
    })
}

/// Runs frames `1..=frames` of the moving scene at `width × height` through the four chains.
pub fn run_shot(width: usize, height: usize, frames: usize, alpha: f32) -> Result<ShotReport> {
    let shot = SceneSequence::new(width, height)?;
    let last = frames as i64;
    let max_disparity = shot.disparity_max(1..=last)?.ceil() as i32 + 1;
    let settings = DisparitySettings {
        min_disparity: Bound::Given(0),
        max_disparity: Bound::Given(max_disparity),
        ..DisparitySettings::DEFAULT
    };
    let temporal = Some(TemporalParams::DEFAULT);
    let mut chains = [
        Chain::new("exact", None)?,
        Chain::new("exact", temporal)?,
        Chain::new("matched", None)?,
        Chain::new("matched", temporal)?,
    ];
    for number in 1..=last {
        let frame = shot_frame(&shot, number, number == 1, alpha)?;
        let (matched, _) = compute_disparities(&frame.left, &frame.right, &settings)?;
        let (exact_chains, matched_chains) = chains.split_at_mut(2);
        for chain in exact_chains {
            chain.step(&frame, &frame.exact[0], &frame.exact[1], alpha)?;
        }
        for chain in matched_chains {
            chain.step(&frame, &matched.left, &matched.right, alpha)?;
        }
    }
    Ok(ShotReport { size: [width, height], frames, alpha, chains: chains.map(Chain::finish).into() })
}

/// The report as a table for the terminal.
pub fn print_table(report: &ShotReport) {
    let [width, height] = report.size;
    println!(
        "moving synthetic scene {width}x{height}, {} frames, alpha {}: quality against the exact view",
        report.frames, report.alpha
    );
    println!(
        "  {:<12} {:<9} {:>12} {:>12} {:>15} {:>15}",
        "disparities", "temporal", "PSNR before", "PSNR after", "flicker before", "flicker after"
    );
    let show = |value: Option<f64>| value.map_or_else(|| "-".to_owned(), |v| format!("{v:.5}"));
    for chain in &report.chains {
        println!(
            "  {:<12} {:<9} {:>9.2} dB {:>9.2} dB {:>15} {:>15}",
            chain.disparities,
            if chain.temporal { "on" } else { "off" },
            chain.mean_psnr_before,
            chain.mean_psnr_after,
            show(chain.flicker_before),
            show(chain.flicker_after),
        );
    }
}
