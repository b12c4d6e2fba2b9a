//! `interaxial synth --frames RANGE`: a whole shot, frame after frame, through
//! [`NewViewChain`]. Every file option is a frame pattern (`####`, `%04d`); the views come
//! from `--left/--right` or stereo EXRs (`--input`), the disparities from files, the EXRs'
//! Nuke layers or the matcher, the motion of both views from Nuke motion layers (`--motion`
//! or the `--input` files) or, with `--motion flow`, from consecutive frames of each view by
//! the optical flow ([`interaxial_core::flow`], its default preset). With `--temporal on` the new view is filtered along its motion
//! ([`interaxial_core::temporal`]). The JSON report lists each frame's PSNR and flicker
//! before and after artifact removal (with `--gt`) and the warping error along the new view's
//! motion.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use interaxial_core::disparities::{Bound, DisparitySettings, compute_disparities};
use interaxial_core::flow::{FlowParams, optical_flow};
use interaxial_core::image::{Image, Plane};
use interaxial_core::matcher::MatchMethod;
use interaxial_core::motion::Motion;
use interaxial_core::temporal::ViewFilterParams;
use interaxial_graph::frames::{FramePattern, FrameRange};
use interaxial_io::{ExrFile, StereoReadOptions, WriteOptions, YAxis};
use serde::Serialize;

use super::UsageError;
use super::run::write_atomically;
use super::shot::{ChainReport, NewViewChain, ShotInput, print_chains};
use super::synth::SynthArgs;

/// The JSON report of `synth --frames`.
#[derive(Debug, Serialize)]
pub struct ShotSynthReport {
    /// The frames run.
    pub frames: Vec<i64>,
    /// Position of the new view.
    pub alpha: f64,
    /// The chain's figures over the shot and per frame.
    pub shot: ChainReport,
}

/// A frame pattern given by `option`.
fn pattern(option: &str, path: &Path) -> anyhow::Result<FramePattern> {
    FramePattern::parse(&path.to_string_lossy()).map_err(|why| UsageError(format!("{option}: {why}")).into())
}

/// The file of `frame` for a pattern.
fn file(pattern: &FramePattern, frame: i64) -> PathBuf {
    PathBuf::from(pattern.render(Some(frame), None))
}

/// The word of `--motion` that computes the motion by optical flow.
const FLOW: &str = "flow";

/// Where a shot's views, disparities and motion come from.
struct Sources {
    input: Option<FramePattern>,
    views: Option<[FramePattern; 2]>,
    disparities: Option<[FramePattern; 2]>,
    disparity_scale: f32,
    matcher: Option<DisparitySettings>,
    motion: Option<FramePattern>,
    /// `--motion flow`: the motion is computed from the views.
    flow: bool,
    motion_scale: f32,
    truth: Option<FramePattern>,
}

/// One frame's inputs, and the motion layers of its file.
struct Frame {
    left: Image,
    right: Image,
    disparity: [Plane; 2],
    motion: Option<Arc<ExrFile>>,
}

impl Sources {
    fn new(args: &SynthArgs) -> anyhow::Result<Self> {
        let frame = &args.frame;
        let pair = |a: &Option<PathBuf>, b: &Option<PathBuf>, options: [&str; 2]| -> anyhow::Result<_> {
            match (a, b) {
                (Some(a), Some(b)) => Ok(Some([pattern(options[0], a)?, pattern(options[1], b)?])),
                _ => Ok(None),
            }
        };
        let matcher = frame.match_disparities.then(|| matcher_settings(args)).transpose()?;
        let flow = args.motion.as_deref().is_some_and(|path| path == Path::new(FLOW));
        let layers = args.motion.as_deref().filter(|_| !flow);
        Ok(Self {
            input: frame.input.as_deref().map(|path| pattern("--input", path)).transpose()?,
            views: pair(&frame.left, &frame.right, ["--left", "--right"])?,
            disparities: pair(&frame.disp_left, &frame.disp_right, ["--disp-left", "--disp-right"])?,
            disparity_scale: frame.disp_scale.unwrap_or(1.0) as f32,
            matcher,
            motion: layers.map(|path| pattern("--motion", path)).transpose()?,
            flow,
            motion_scale: args.motion_scale as f32,
            truth: args.gt.as_deref().map(|path| pattern("--gt", path)).transpose()?,
        })
    }

    /// Reads (or matches) frame `number`'s views and disparities.
    fn read(&self, number: i64) -> anyhow::Result<Frame> {
        let (left, right, layers, motion) = match (&self.input, &self.views) {
            (Some(input), _) => {
                let path = file(input, number);
                let stereo = interaxial_io::read_stereo_frame(&path, &StereoReadOptions::default())
                    .with_context(|| format!("--input frame {number}"))?;
                let layers = stereo.disparity.map(|d| [d.d_l, d.d_r]);
                (stereo.left, stereo.right, layers, Some(Arc::clone(&stereo.file)))
            }
            (None, Some([left, right])) => {
                let read = |pattern: &FramePattern| interaxial_io::read_image(&file(pattern, number));
                (read(left)?, read(right)?, None, None)
            }
            (None, None) => unreachable!("clap requires --input or --left/--right"),
        };
        let disparity = match (&self.matcher, &self.disparities, layers) {
            (Some(settings), _, _) => {
                let (matched, _) = compute_disparities(&left, &right, settings)
                    .with_context(|| format!("matching frame {number}"))?;
                [matched.left, matched.right]
            }
            (None, Some([dl, dr]), _) => [self.read_map(dl, number)?, self.read_map(dr, number)?],
            (None, None, Some(layers)) => layers,
            (None, None, None) => {
                return Err(anyhow::anyhow!(
                    "--input frame {number}: no disparityL/disparityR layers (give --match)"
                ));
            }
        };
        let motion = match &self.motion {
            Some(pattern) => Some(Arc::new(ExrFile::read(&file(pattern, number))?)),
            None => motion,
        };
        Ok(Frame { left, right, disparity, motion })
    }

    /// A disparity map's first channel, divided by `--disp-scale`.
    fn read_map(&self, pattern: &FramePattern, number: i64) -> anyhow::Result<Plane> {
        let image = interaxial_io::read_image(&file(pattern, number))?;
        let scale = self.disparity_scale;
        let plane = image.plane(0);
        Ok(Plane::from_fn(plane.width(), plane.height(), |x, y| plane.get(x, y) / scale))
    }
}

/// The matcher's settings from `--match-method`, `--min-disp`, `--max-disp`.
fn matcher_settings(args: &SynthArgs) -> anyhow::Result<DisparitySettings> {
    let frame = &args.frame;
    let bound = |option: &str, text: &Option<String>| -> anyhow::Result<Bound> {
        match text.as_deref() {
            None | Some(Bound::AUTO) => Ok(Bound::Auto),
            Some(text) => text.trim().parse().map(Bound::Given).map_err(|_| {
                UsageError(format!("{option} `{text}`: expected a whole number of pixels or `auto`")).into()
            }),
        }
    };
    let method = match &frame.match_method {
        Some(name) => {
            MatchMethod::from_name(name).map_err(|why| UsageError(format!("--match-method: {why}")))?
        }
        None => MatchMethod::DEFAULT,
    };
    Ok(DisparitySettings {
        method,
        min_disparity: bound("--min-disp", &frame.min_disp)?,
        max_disparity: bound("--max-disp", &frame.max_disp)?,
        ..DisparitySettings::DEFAULT
    })
}

/// The backward motion of `view` at frame `t` from its file's Nuke layers: `−backward`, or,
/// with only `forward` (as Beachball's files), the previous frame's forward vectors followed
/// back to the pixel they land on (one fixed-point step, `m(p) = f(p − f(p))`); `None` when
/// the files carry neither. Scaled by `scale`.
fn view_motion_of(
    now: &ExrFile,
    previous: &ExrFile,
    view: &str,
    scale: f32,
) -> anyhow::Result<Option<Motion>> {
    let scaled = |motion: Motion| -> anyhow::Result<Motion> {
        let times =
            |plane: &Plane| Plane::from_fn(plane.width(), plane.height(), |x, y| plane.get(x, y) * scale);
        Ok(Motion::new(times(&motion.x), times(&motion.y), motion.visible)?)
    };
    if let Some(layers) = interaxial_io::read_nuke_motion(now, view, YAxis::Up)?
        && let Some(motion) = layers.backward_motion()
    {
        return Ok(Some(scaled(motion?)?));
    }
    let Some(forward) = interaxial_io::read_nuke_motion(previous, view, YAxis::Up)?.and_then(|l| l.forward)
    else {
        return Ok(None);
    };
    let (width, height) = forward.dx.size();
    let (mut x, mut y, mut visible) =
        (Plane::zeros(width, height), Plane::zeros(width, height), Plane::zeros(width, height));
    for row in 0..height {
        for column in 0..width {
            let (fx, fy) = (forward.dx.get(column, row), forward.dy.get(column, row));
            let source = (column as f32 - fx, row as f32 - fy);
            let back = [&forward.dx, &forward.dy]
                .map(|plane| interaxial_core::motion::bilinear(plane, source.0, source.1));
            if back.iter().all(|v| v.is_finite()) {
                x.set(column, row, back[0] * scale);
                y.set(column, row, back[1] * scale);
                visible.set(column, row, 1.0);
            }
        }
    }
    Ok(Some(Motion::new(x, y, visible)?))
}

/// The backward motion of both views of `frame` from `previous` (the frame before it), by
/// optical flow.
fn flow_motion(frame: &Frame, previous: &[Image; 2], number: i64) -> anyhow::Result<(Motion, Motion)> {
    let flow = |view: &str, now: &Image, before: &Image| {
        optical_flow(now, before, &FlowParams::DEFAULT).with_context(|| {
            format!("optical flow of frame {number}'s {view} view from frame {}", number - 1)
        })
    };
    Ok((flow("left", &frame.left, &previous[0])?, flow("right", &frame.right, &previous[1])?))
}

/// `synth --frames`: runs the shot, writes each frame's outputs, prints and writes the figures.
pub fn main(args: &SynthArgs, frames: &str) -> anyhow::Result<ExitCode> {
    let range = FrameRange::parse(frames).map_err(|why| UsageError(format!("--frames: {why}")))?;
    let temporal = match args.temporal.as_str() {
        "on" => Some(ViewFilterParams::DEFAULT),
        "off" => None,
        other => return Err(UsageError(format!("--temporal `{other}`: expected `off` or `on`")).into()),
    };
    if !(args.motion_scale.is_finite() && args.motion_scale > 0.0) {
        return Err(
            UsageError(format!("--motion-scale {}: expected a number above 0", args.motion_scale)).into()
        );
    }
    let sources = Sources::new(args)?;
    let out = pattern("--out", &args.out)?;
    let raw = args.raw.as_deref().map(|path| pattern("--raw", path)).transpose()?;
    let confidence = args.confidence.as_deref().map(|path| pattern("--confidence", path)).transpose()?;
    let source = if sources.matcher.is_some() { "matched" } else { "read" };
    let mut chain = NewViewChain::new(source, args.alpha as f32, temporal)?;
    let mut previous: Option<(i64, Option<Arc<ExrFile>>)> = None;
    let mut previous_views: Option<(i64, [Image; 2])> = None;
    let options = WriteOptions::default();
    for &number in range.frames() {
        let frame = sources.read(number)?;
        let motion = match (&previous, &frame.motion, &previous_views) {
            (_, _, Some((last, views))) if *last == number - 1 => Some(flow_motion(&frame, views, number)?),
            _ if sources.flow => None,
            (Some((last, Some(before))), Some(now), _) if *last == number - 1 => {
                let left = view_motion_of(now, before, "left", sources.motion_scale)?;
                let right = view_motion_of(now, before, "right", sources.motion_scale)?;
                left.zip(right)
            }
            _ => None,
        };
        let truth = match &sources.truth {
            Some(pattern) => Some(interaxial_io::read_image(&file(pattern, number))?),
            None => None,
        };
        let input = ShotInput {
            number,
            left: &frame.left,
            right: &frame.right,
            disparity_left: &frame.disparity[0],
            disparity_right: &frame.disparity[1],
            motion: motion.as_ref().map(|(left, right)| [left, right]),
            truth: truth.as_ref(),
            truth_motion: None,
        };
        let result = chain.step(&input).with_context(|| format!("frame {number}"))?;
        interaxial_io::write_image(&file(&out, number), &result.out, &options)?;
        if let Some(raw) = &raw {
            interaxial_io::write_image(&file(raw, number), &result.raw, &options)?;
        }
        if let Some(confidence) = &confidence {
            let map = Image::from_planes(vec![result.confidence])?;
            interaxial_io::write_image(&file(confidence, number), &map, &options)?;
        }
        previous = Some((number, frame.motion));
        if sources.flow {
            previous_views = Some((number, [frame.left, frame.right]));
        }
    }
    let report = ShotSynthReport { frames: range.frames().to_vec(), alpha: args.alpha, shot: chain.finish() };
    println!("{} frames, alpha {}, temporal {}:", report.frames.len(), report.alpha, args.temporal);
    print_chains(std::slice::from_ref(&report.shot));
    if let Some(path) = &args.json {
        write_atomically(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}
