//! Retargeting a shot: which eye is the hero ([`Hero`]: the views synthesized, at which
//! positions), the horizontal image translation that sets the zero-parallax plane
//! ([`Convergence`], applied by [`translate`] with clean frame edges, [`Edges`]), the
//! frame-edge violations it leaves ([`edge_violations`]), and the plan that fits a shot's depth
//! into a target screen's budget ([`plan`]: screen geometry → baseline scale and vergence
//! shift).
//!
//! Conventions are the crate's: a disparity `d` maps left pixel `x` to `x − d` in the right
//! view; bigger is nearer. On a screen `W` metres wide showing an image `w` pixels wide, a
//! disparity `d` is the screen parallax `−d·W/w` (right minus left): positive parallax lies
//! behind the screen, negative in front. A new pair at baseline scale `a` (the `alpha` of
//! [`Hero::positions`]) translated by `c` pixels has the disparity `a·d − c`.

use crate::backward_map::BackwardMapParams;
use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::param::ParamRange;

/// Which views of the new pair are the originals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hero {
    /// The left view is kept, the right one synthesized at `alpha`.
    Left,
    /// The right view is kept, the left one synthesized at `1 − alpha`.
    Right,
    /// Both synthesized, symmetrically about the centre of the rig: `(1 ∓ alpha)/2`. Each
    /// view's disocclusions are half those of a single synthesized view.
    None,
}

impl Hero {
    /// The default: `Left`.
    pub const DEFAULT: Self = Self::Left;
    /// Every choice, in declaration order.
    pub const ALL: [Self; 3] = [Self::Left, Self::Right, Self::None];

    /// The name pipeline files and the CLI use (`left`, `right`, `none`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Left => "left",
            Self::Right => "right",
            Self::None => "none",
        }
    }

    /// The hero called `name`; errors (naming parameter `hero`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("hero", Self::ALL, Self::name, name)
    }

    /// The positions (0 = left camera, 1 = right camera) of the new left and right views of a
    /// pair whose baseline is `alpha` times the original's; `None` for the view kept as it is.
    /// Errors, naming `alpha`, when a position falls outside [`BackwardMapParams::ALPHA`].
    pub fn positions(self, alpha: f32) -> Result<[Option<f32>; 2]> {
        Self::BASELINE.check_f32(alpha)?;
        let positions = match self {
            Self::Left => [None, Some(alpha)],
            Self::Right => [Some(1.0 - alpha), None],
            Self::None => [Some((1.0 - alpha) / 2.0), Some((1.0 + alpha) / 2.0)],
        };
        for position in positions.into_iter().flatten() {
            BackwardMapParams::ALPHA.check_f32(position).map_err(|_| CoreError::InvalidParameter {
                name: "alpha",
                value: alpha.to_string(),
                reason: format!(
                    "puts a view at {position}, outside [{}, {}] (hero {})",
                    BackwardMapParams::ALPHA.min,
                    BackwardMapParams::ALPHA.max,
                    self.name()
                ),
            })?;
        }
        Ok(positions)
    }

    /// How a translation of the pair is shared between its views, `(left, right)`: all of it
    /// on the synthesized view, halves when both are (the kept original is never resampled).
    pub const fn translation_shares(self) -> (f32, f32) {
        match self {
            Self::Left => (0.0, 1.0),
            Self::Right => (1.0, 0.0),
            Self::None => (0.5, 0.5),
        }
    }

    /// The shifts (pixels, content moving right when positive) of the new left and right
    /// views that make the pair's disparity `convergence` pixels smaller: the left view moves
    /// left and the right one right by their [`translation_shares`](Self::translation_shares).
    pub fn shifts(self, convergence: f32) -> [f32; 2] {
        let (left, right) = self.translation_shares();
        [-left * convergence, right * convergence]
    }

    /// The [`Remap::weights`] of the view `eye_right` (or the left one) of this hero's pair
    /// whose disparity is `r(d)`: hero left, the right view at `r`; hero right, the left view at
    /// `d − r`; hero none, `(d ∓ r)/2`. Errors naming `eye` when the eye is the hero's.
    pub fn remap_weights(self, eye_right: bool) -> Result<[f32; 2]> {
        match (self, eye_right) {
            (Self::Left, true) => Ok([0.0, 1.0]),
            (Self::Right, false) => Ok([1.0, -1.0]),
            (Self::None, false) => Ok([0.5, -0.5]),
            (Self::None, true) => Ok([0.5, 0.5]),
            _ => Err(CoreError::InvalidParameter {
                name: "eye",
                value: if eye_right { "right" } else { "left" }.to_owned(),
                reason: format!("is the hero's view with hero {}", self.name()),
            }),
        }
    }

    /// Valid baseline scales: every hero puts its views within [`BackwardMapParams::ALPHA`]
    /// over `[-1, 2]` except [`Hero::None`], which reaches its ends at `[-1, 2]` too (`(1 ∓ 2)/2`
    /// is −0.5 and 1.5).
    pub const BASELINE: ParamRange = ParamRange::new("alpha", -1.0, 2.0);
}

impl Default for Hero {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The zero-parallax plane, as a stereographer gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Convergence {
    /// This disparity of the new pair (pixels) goes onto the screen plane.
    Pixels(f32),
    /// The same, in percent of the image width.
    Percent(f32),
    /// The surface at this left-view pixel `(x, y)` goes onto the screen plane.
    At(usize, usize),
}

impl Convergence {
    /// None: the pair as synthesized.
    pub const NONE: Self = Self::Pixels(0.0);
    /// Valid pixels and percent (of the width): within a width either way.
    pub const PERCENT: ParamRange = ParamRange::new("convergence", -100.0, 100.0);

    /// Parses `12px` / `12` (pixels), `1.5%` (of the width) or `at:x,y` (a left-view pixel).
    /// Errors naming `convergence` and the accepted forms.
    pub fn parse(text: &str) -> Result<Self> {
        let refuse = || CoreError::InvalidParameter {
            name: "convergence",
            value: text.to_owned(),
            reason: "must be pixels (`12px` or `12`), percent of the width (`1.5%`) or a left-view \
                     pixel (`at:x,y`)"
                .to_owned(),
        };
        let text = text.trim();
        if let Some(point) = text.strip_prefix("at:") {
            let (x, y) = point.split_once(',').ok_or_else(refuse)?;
            let coordinate = |v: &str| v.trim().parse::<usize>().map_err(|_| refuse());
            return Ok(Self::At(coordinate(x)?, coordinate(y)?));
        }
        let (number, percent) = match text.strip_suffix('%') {
            Some(number) => (number, true),
            None => (text.strip_suffix("px").unwrap_or(text), false),
        };
        let value: f32 = number.trim().parse().map_err(|_| refuse())?;
        if !value.is_finite() {
            return Err(refuse());
        }
        Ok(if percent { Self::Percent(value) } else { Self::Pixels(value) })
    }

    /// The disparity (pixels) of the new pair that goes onto the screen, for images `width`
    /// wide with left disparity `disparity` (needed by [`Convergence::At`]), `mapping` taking
    /// a disparity of `disparity` to the new pair's (`scale·d`, or a [`Curve`]'s `r(d)`).
    /// Errors when the point is outside the image, its disparity unknown, or the value outside
    /// the image's width.
    pub fn pixels(
        self,
        width: usize,
        disparity: Option<&Plane>,
        mapping: impl Fn(f32) -> f32,
    ) -> Result<f32> {
        let value = match self {
            Self::Pixels(pixels) => pixels,
            Self::Percent(percent) => {
                Self::PERCENT.check_f32(percent)?;
                percent / 100.0 * width as f32
            }
            Self::At(x, y) => {
                let unknown = |reason: String| CoreError::InvalidParameter {
                    name: "convergence",
                    value: format!("at:{x},{y}"),
                    reason,
                };
                let plane = disparity.ok_or_else(|| unknown("needs the left disparity map".to_owned()))?;
                let (w, h) = plane.size();
                if x >= w || y >= h {
                    return Err(unknown(format!("is outside the {w}x{h} disparity map")));
                }
                let d = plane.get(x, y);
                if !d.is_finite() {
                    return Err(unknown("has no known disparity".to_owned()));
                }
                mapping(d)
            }
        };
        if value.abs() > width as f32 {
            return Err(CoreError::InvalidParameter {
                name: "convergence",
                value: value.to_string(),
                reason: format!("moves the views by more than the image width ({width} px)"),
            });
        }
        Ok(value)
    }
}

/// What fills the strip a translation uncovers at a frame edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edges {
    /// The edge column repeats over it.
    Extend,
    /// Black in both views over the strips either view uncovers (a floating window: both
    /// frames end at the same columns).
    Crop,
    /// Both views scaled up about the centre until no strip shows.
    Scale,
}

impl Edges {
    /// The default: `crop`.
    pub const DEFAULT: Self = Self::Crop;
    /// Every choice, in declaration order.
    pub const ALL: [Self; 3] = [Self::Extend, Self::Crop, Self::Scale];

    /// The name pipeline files and the CLI use.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Extend => "extend",
            Self::Crop => "crop",
            Self::Scale => "scale",
        }
    }

    /// The choice called `name`; errors (naming parameter `edges`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("edges", Self::ALL, Self::name, name)
    }
}

/// The two views of a pair translated by `shifts` (pixels, content moving right when
/// positive; see [`Hero::shifts`]) with `edges` for the uncovered strips. Sub-pixel shifts
/// interpolate linearly; integer ones copy samples exactly (a view with shift 0 and no
/// scaling is returned unchanged). Errors when the views differ in shape.
pub fn translate(pair: [&Image; 2], shifts: [f32; 2], edges: Edges) -> Result<[Image; 2]> {
    let [left, right] = pair;
    left.expect_same_shape("right view", right)?;
    let width = left.width() as f32;
    // Uncovered columns: a right shift uncovers the left edge, a left shift the right one.
    let uncovered_left = shifts.iter().fold(0.0f32, |most, &s| most.max(s));
    let uncovered_right = shifts.iter().fold(0.0f32, |most, &s| most.max(-s));
    // With `Scale`, the columns both views cover (pixel edges included) stretch over the frame.
    let covered = (width - uncovered_left - uncovered_right).max(1.0);
    let scaled = edges == Edges::Scale && covered < width;
    let blank = (edges == Edges::Crop).then_some((uncovered_left.ceil(), width - uncovered_right.ceil()));
    let shifted = |view: &Image, shift: f32| -> Result<Image> {
        let source = |x: f32| match scaled {
            true => uncovered_left - 0.5 + (x + 0.5) * covered / width - shift,
            false => x - shift,
        };
        resample_columns(view, source, blank)
    };
    Ok([shifted(left, shifts[0])?, shifted(right, shifts[1])?])
}

/// `view` with each output column `x` sampled at column `source(x)` (linear interpolation,
/// edge columns repeated beyond the image), black outside the columns `blank` keeps.
fn resample_columns(view: &Image, source: impl Fn(f32) -> f32, blank: Option<(f32, f32)>) -> Result<Image> {
    let width = view.width();
    let last = width.saturating_sub(1) as f32;
    let taps: Vec<Option<(usize, usize, f32)>> = (0..width)
        .map(|x| {
            let column = x as f32;
            if let Some((from, to)) = blank
                && (column < from || column >= to)
            {
                return None;
            }
            let s = source(column).clamp(0.0, last);
            let below = s.floor();
            Some((below as usize, (below as usize + 1).min(width - 1), s - below))
        })
        .collect();
    let planes = view
        .planes()
        .iter()
        .map(|plane| {
            Plane::from_fn(plane.width(), plane.height(), |x, y| match taps[x] {
                None => 0.0,
                Some((a, _, 0.0)) => plane.get(a, y),
                Some((a, b, t)) => plane.get(a, y) * (1.0 - t) + plane.get(b, y) * t,
            })
        })
        .collect();
    Image::from_planes(planes)
}

/// The frame-edge violations of a pair: how much of each vertical frame edge cuts something
/// in front of the screen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeViolations {
    /// Fraction of the rows whose left edge shows a surface in front of the screen.
    pub left: f64,
    /// The same at the right edge.
    pub right: f64,
}

/// How many pixels in from each edge [`edge_violations`] looks.
pub const EDGE_BAND_PX: usize = 4;

/// The frame-edge violations of the pair whose left-view disparity is `disparity` (after
/// retargeting: `a·d − c`): a row counts when a pixel of the [`EDGE_BAND_PX`]-wide band at
/// the edge lies in front of the screen (disparity above `tolerance` pixels).
pub fn edge_violations(disparity: &Plane, tolerance: f32) -> EdgeViolations {
    let (width, height) = disparity.size();
    let band = EDGE_BAND_PX.min(width);
    let fraction = |columns: std::ops::Range<usize>| {
        let rows = (0..height).filter(|&y| columns.clone().any(|x| disparity.get(x, y) > tolerance)).count();
        rows as f64 / height.max(1) as f64
    };
    EdgeViolations { left: fraction(0..band), right: fraction(width - band..width) }
}

/// Robust disparity statistics of a shot: low and high percentiles over every known sample
/// of every frame, so one frame's outlier does not move the plan and the depth does not
/// breathe from frame to frame (the plan is one for the whole shot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShotDepth {
    /// The farthest disparity kept (the `percentile`-th from the bottom), pixels.
    pub far: f32,
    /// The nearest (the `percentile`-th from the top), pixels.
    pub near: f32,
    /// Image width, pixels.
    pub width: usize,
}

/// Valid percentile: how much of each end [`shot_depth`] ignores.
pub const PERCENTILE: ParamRange = ParamRange::new("percentile", 0.0, 25.0);

/// The [`ShotDepth`] of frames' left disparities (unknown samples ignored), ignoring
/// `percentile` percent of the samples at each end. Errors when no frame has a known sample
/// or the frames differ in width.
pub fn shot_depth<'a>(frames: impl IntoIterator<Item = &'a Plane>, percentile: f32) -> Result<ShotDepth> {
    PERCENTILE.check_f32(percentile)?;
    let mut values = Vec::new();
    let mut width = None;
    for plane in frames {
        if *width.get_or_insert(plane.width()) != plane.width() {
            return Err(CoreError::InvalidImage(format!(
                "disparity frames differ in width ({} and {})",
                width.unwrap_or(0),
                plane.width()
            )));
        }
        values.extend(plane.data().iter().copied().filter(|d| d.is_finite()));
    }
    if values.is_empty() {
        return Err(CoreError::InvalidImage("the shot has no known disparity".to_owned()));
    }
    values.sort_unstable_by(f32::total_cmp);
    let at = |fraction: f32| values[((values.len() - 1) as f32 * fraction).round() as usize];
    let fraction = percentile / 100.0;
    Ok(ShotDepth { far: at(fraction), near: at(1.0 - fraction), width: width.unwrap_or(0) })
}

/// The most knots a [`Curve`] has.
pub const CURVE_KNOTS: usize = 4;

/// A monotone piecewise-linear disparity mapping `r(d)` (Lang et al., "Nonlinear Disparity
/// Mapping for Stereoscopic 3D", 2010): through 2 to [`CURVE_KNOTS`] knots `(d, r(d))`,
/// increasing in both, continued beyond the end knots with the end segments' slopes. Used in
/// place of `α·d` ([`Remap`]) to compress the background and keep the subject's depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curve {
    knots: [[f32; 2]; CURVE_KNOTS],
    len: usize,
}

impl Curve {
    /// The curve through `knots`; errors (naming `curve`) unless there are 2 to
    /// [`CURVE_KNOTS`] finite knots, strictly increasing in both coordinates.
    pub fn new(knots: &[[f32; 2]]) -> Result<Self> {
        let refuse = |reason: &str| CoreError::InvalidParameter {
            name: "curve",
            value: format!("{knots:?}"),
            reason: reason.to_owned(),
        };
        if !(2..=CURVE_KNOTS).contains(&knots.len()) {
            return Err(refuse("needs 2 to 4 knots `d:r`"));
        }
        if knots.iter().flatten().any(|v| !v.is_finite()) {
            return Err(refuse("has a knot that is not a finite number"));
        }
        if knots.windows(2).any(|pair| !(pair[1][0] > pair[0][0] && pair[1][1] > pair[0][1])) {
            return Err(refuse("must increase in both d and r from knot to knot (a monotone mapping)"));
        }
        let mut curve = Self { knots: [[0.0; 2]; CURVE_KNOTS], len: knots.len() };
        curve.knots[..knots.len()].copy_from_slice(knots);
        Ok(curve)
    }

    /// Parses `d:r,d:r,…` (pixels), as the `curve` parameter holds it.
    pub fn parse(text: &str) -> Result<Self> {
        let refuse = || CoreError::InvalidParameter {
            name: "curve",
            value: text.to_owned(),
            reason: "must be 2 to 4 knots `d:r` separated by commas (pixels), e.g. `-30:-40,20:10,60:50`"
                .to_owned(),
        };
        let knot = |pair: &str| -> Result<[f32; 2]> {
            let (d, r) = pair.split_once(':').ok_or_else(refuse)?;
            let number = |v: &str| v.trim().parse::<f32>().map_err(|_| refuse());
            Ok([number(d)?, number(r)?])
        };
        let knots = text.split(',').map(knot).collect::<Result<Vec<_>>>()?;
        Self::new(&knots)
    }

    /// The knots, `(d, r(d))`.
    pub fn knots(&self) -> &[[f32; 2]] {
        &self.knots[..self.len]
    }

    /// The text [`Curve::parse`] reads back.
    pub fn text(&self) -> String {
        let knots: Vec<String> = self.knots().iter().map(|[d, r]| format!("{d}:{r}")).collect();
        knots.join(",")
    }

    /// The slope of each segment, in order.
    pub fn slopes(&self) -> impl Iterator<Item = f32> + '_ {
        self.knots().windows(2).map(|pair| (pair[1][1] - pair[0][1]) / (pair[1][0] - pair[0][0]))
    }

    /// `r(d)`; NaN stays NaN.
    pub fn apply(&self, d: f32) -> f32 {
        let knots = self.knots();
        let segment = knots[1..knots.len() - 1].iter().take_while(|knot| d > knot[0]).count();
        let ([d0, r0], [d1, r1]) = (knots[segment], knots[segment + 1]);
        r0 + (d - d0) * (r1 - r0) / (d1 - d0)
    }
}

/// A non-linear view position for [`BackwardMapParams`]: the new view lands at
/// `x − p(d)` of the left view's pixel `x`, with `p(d) = weights[0]·d + weights[1]·r(d)` and
/// `r` the new pair's disparity ([`Hero::remap_weights`] places each eye). With `r(d) = α·d`
/// this is the linear position `α` of the hero-left right view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remap {
    /// The new pair's disparity as a function of the original's.
    pub curve: Curve,
    /// `p(d) = weights[0]·d + weights[1]·r(d)`.
    pub weights: [f32; 2],
}

impl Remap {
    /// `p(d)`: how far left of its left-view pixel a surface of disparity `d` lands.
    pub fn position(&self, d: f32) -> f32 {
        self.weights[0] * d + self.weights[1] * self.curve.apply(d)
    }

    /// The disparity `d` with `p(d) = shift` (how far a surface lands from its left-view
    /// pixel), the left map's implied disparity.
    pub fn left_disparity(&self, shift: f32) -> f32 {
        self.inverse(|d| self.position(d), shift)
    }

    /// The disparity `d` with `d − p(d) = shift` (how far a surface lands from its
    /// right-view pixel), the right map's implied disparity.
    pub fn right_disparity(&self, shift: f32) -> f32 {
        self.inverse(|d| d - self.position(d), shift)
    }

    /// The `d` where the piecewise-linear, monotone `f` (knots at the curve's, continued with
    /// its end slopes) takes `value`; on a flat piece its start, out of reach the nearest
    /// knot's `d`. NaN stays NaN.
    fn inverse(&self, f: impl Fn(f32) -> f32, value: f32) -> f32 {
        let mut points = [(0.0, 0.0); CURVE_KNOTS];
        for (point, &[d, _]) in points.iter_mut().zip(self.curve.knots()) {
            *point = (d, f(d));
        }
        let knots = &points[..self.curve.knots().len()];
        let on = |(d0, v0): (f32, f32), (d1, v1): (f32, f32)| {
            let slope = (v1 - v0) / (d1 - d0);
            (slope != 0.0).then(|| d0 + (value - v0) / slope)
        };
        let (first, last) = (knots[0], knots[knots.len() - 1]);
        let before = on(first, knots[1]).filter(|&d| d <= first.0);
        let after = on(knots[knots.len() - 2], last).filter(|&d| d >= last.0);
        let inside = knots.windows(2).find_map(|pair| {
            let (low, high) = (pair[0].1.min(pair[1].1), pair[0].1.max(pair[1].1));
            (low..=high).contains(&value).then(|| on(pair[0], pair[1]).unwrap_or(pair[0].0))
        });
        let nearest = || {
            let distance = |knot: &(f32, f32)| (knot.1 - value).abs();
            knots.iter().min_by(|a, b| distance(a).total_cmp(&distance(b))).map_or(f32::NAN, |knot| knot.0)
        };
        if value.is_nan() {
            return f32::NAN;
        }
        inside.or(before).or(after).unwrap_or_else(nearest)
    }

    /// The slopes of `p` over the curve's segments.
    fn position_slopes(&self) -> impl Iterator<Item = f32> + '_ {
        self.curve.slopes().map(|slope| self.weights[0] + self.weights[1] * slope)
    }

    /// Errors (naming `curve`) unless both forward maps of a view at nominal position `alpha`
    /// keep their painter's order: `p(d)/α` and `(d − p(d))/(1 − α)` never decrease, i.e.
    /// every slope of `p` lies between 0 and 1 on the sides `alpha` does.
    pub fn check(&self, alpha: f32) -> Result<()> {
        // A slope of 1 (or 0) rounded to the wrong side by a few ulps is no reversal.
        const ROUNDING: f32 = 1e-4;
        let fits = |slope: f32| slope * alpha >= -ROUNDING && (1.0 - slope) * (1.0 - alpha) >= -ROUNDING;
        if self.position_slopes().all(fits) {
            return Ok(());
        }
        Err(CoreError::InvalidParameter {
            name: "curve",
            value: self.curve.text(),
            reason: format!(
                "moves the view inconsistently with alpha {alpha}: each segment must widen the baseline if \
                 alpha does (slopes all at least 1 above alpha 1, all at most 1 below), or occlusions \
                 would reverse"
            ),
        })
    }
}

/// Viewing conditions: a screen and where its audience sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewing {
    /// Screen width, metres.
    pub screen_width: f64,
    /// Viewing distance, metres.
    pub distance: f64,
    /// Interocular distance, metres.
    pub interocular: f64,
}

impl Viewing {
    /// The default interocular: 65 mm.
    pub const INTEROCULAR: f64 = 0.065;
    /// Valid screen widths, metres.
    pub const SCREEN_WIDTH: ParamRange = ParamRange::new("screen_width", 0.05, 100.0);
    /// Valid viewing distances, metres.
    pub const DISTANCE: ParamRange = ParamRange::new("distance", 0.1, 200.0);
    /// Valid interoculars, metres.
    pub const INTEROCULAR_RANGE: ParamRange = ParamRange::new("interocular", 0.04, 0.08);

    /// Errors naming the first value outside its range.
    pub fn validate(&self) -> Result<()> {
        Self::SCREEN_WIDTH.check(self.screen_width)?;
        Self::DISTANCE.check(self.distance)?;
        Self::INTEROCULAR_RANGE.check(self.interocular)
    }

    /// The screen parallax (metres, behind the screen positive) of disparity `d` in an image
    /// `width` pixels wide.
    pub fn parallax(&self, d: f64, width: usize) -> f64 {
        -d * self.screen_width / width as f64
    }

    /// The disparity (pixels of an image `width` wide) of screen parallax `parallax` (metres).
    pub fn disparity(&self, parallax: f64, width: usize) -> f64 {
        -parallax * width as f64 / self.screen_width
    }

    /// The angular disparity (degrees) of a negative parallax of `magnitude` metres: how much
    /// more the eyes converge on it than on the screen.
    pub fn vergence_degrees(&self, magnitude: f64) -> f64 {
        let angle = |separation: f64| 2.0 * (separation / (2.0 * self.distance)).atan();
        (angle(self.interocular + magnitude) - angle(self.interocular)).to_degrees()
    }

    /// The negative parallax (metres) whose angular disparity is `degrees`
    /// (the inverse of [`vergence_degrees`](Self::vergence_degrees)).
    pub fn parallax_of_vergence(&self, degrees: f64) -> f64 {
        let screen = 2.0 * (self.interocular / (2.0 * self.distance)).atan();
        2.0 * self.distance * ((screen + degrees.to_radians()) / 2.0).tan() - self.interocular
    }
}

/// How much depth the target screen may show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Largest parallax behind the screen, as a fraction of the interocular (at most 1: the
    /// eyes never diverge).
    pub far_of_interocular: f64,
    /// Largest parallax in front of the screen.
    pub near: NearLimit,
}

/// The limit of negative (in front of the screen) parallax.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NearLimit {
    /// Degrees of vergence beyond the screen's.
    Degrees(f64),
    /// Percent of the screen width.
    PercentOfWidth(f64),
}

impl Budget {
    /// The default: behind the screen up to the interocular, in front up to 1° of vergence.
    pub const DEFAULT: Self = Self { far_of_interocular: 1.0, near: NearLimit::Degrees(1.0) };
    /// Valid `far_of_interocular`.
    pub const FAR: ParamRange = ParamRange::new("far", 0.05, 1.0);
    /// Valid near limit in degrees.
    pub const NEAR_DEGREES: ParamRange = ParamRange::new("near_degrees", 0.05, 5.0);
    /// Valid near limit in percent of the screen width.
    pub const NEAR_PERCENT: ParamRange = ParamRange::new("near_percent", 0.05, 10.0);

    /// The budget on `screen`, as parallaxes in metres: `(behind, in front)`, both positive.
    pub fn on(&self, screen: &Viewing) -> Result<(f64, f64)> {
        Self::FAR.check(self.far_of_interocular)?;
        let near = match self.near {
            NearLimit::Degrees(degrees) => {
                Self::NEAR_DEGREES.check(degrees)?;
                screen.parallax_of_vergence(degrees)
            }
            NearLimit::PercentOfWidth(percent) => {
                Self::NEAR_PERCENT.check(percent)?;
                percent / 100.0 * screen.screen_width
            }
        };
        Ok((self.far_of_interocular * screen.interocular, near))
    }
}

/// The parallax range of a shot on a screen: behind (positive) and in front (negative, as a
/// positive magnitude), metres, and the in-front part as degrees of vergence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parallax {
    /// The farthest surface's parallax behind the screen (negative when it is in front).
    pub behind: f64,
    /// The nearest surface's parallax in front of the screen (negative when it is behind).
    pub in_front: f64,
    /// `in_front` as degrees of vergence beyond the screen's.
    pub in_front_degrees: f64,
}

impl Parallax {
    /// The parallax of disparities `far..near` (pixels of an image `width` wide) on `screen`.
    pub fn of(far: f64, near: f64, width: usize, screen: &Viewing) -> Self {
        let behind = screen.parallax(far, width);
        let in_front = -screen.parallax(near, width);
        Self { behind, in_front, in_front_degrees: screen.vergence_degrees(in_front) }
    }
}

/// A retargeting plan: the baseline scale and the vergence shift that put a shot's depth
/// onto the target screen's budget, with the parallax before and after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// The new baseline over the original (the `alpha` of [`Hero::positions`]).
    pub scale: f64,
    /// The convergence shift (pixels): the new pair's disparity is `scale·d − shift`.
    pub shift: f64,
    /// The shot's disparities (pixels).
    pub depth: ShotDepth,
    /// The shot on the source screen, as it was made.
    pub source: Parallax,
    /// The shot on the target screen without retargeting.
    pub before: Parallax,
    /// The shot on the target screen after retargeting.
    pub after: Parallax,
    /// The budget asked for, metres behind and in front.
    pub budget: (f64, f64),
    /// `None`: the linear mapping `scale·d`. `Some`: the non-linear `r(d)` in its place
    /// ([`plan_nonlinear`]), with the same ends (`scale` stays the nominal baseline).
    pub curve: Option<Curve>,
}

impl Plan {
    /// The disparity after retargeting of disparity `d` (pixels).
    pub fn remap(&self, d: f64) -> f64 {
        match self.curve {
            None => self.scale * d - self.shift,
            Some(curve) => f64::from(curve.apply(d as f32)) - self.shift,
        }
    }

    /// The maps' [`Remap`] of the view `eye_right` (or the left one) of `hero`'s pair; `None`
    /// for a linear plan.
    pub fn view_remap(&self, hero: Hero, eye_right: bool) -> Result<Option<Remap>> {
        self.curve.map(|curve| Ok(Remap { curve, weights: hero.remap_weights(eye_right)? })).transpose()
    }
}

/// How a plan maps the shot's disparities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mapping {
    /// `scale·d − shift` ([`plan`]).
    Linear,
    /// A monotone curve that keeps the subject's disparity gradient and compresses the rest
    /// ([`plan_nonlinear`]).
    Nonlinear,
}

impl Mapping {
    /// Every choice, in declaration order.
    pub const ALL: [Self; 2] = [Self::Linear, Self::Nonlinear];

    /// The name the CLI uses.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Nonlinear => "nonlinear",
        }
    }

    /// The choice called `name`; errors (naming parameter `mapping`) on anything else.
    pub fn from_name(name: &str) -> Result<Self> {
        crate::param::choice("mapping", Self::ALL, Self::name, name)
    }
}

/// The least slope of a non-linear plan's compressed segments, as a share of the linear plan's
/// scale (they flatten no further, or depth would vanish there).
pub const LEAST_SLOPE_SHARE: f64 = 0.25;

/// The non-linear plan (Lang et al. 2010): the same budget at both ends and the same vergence
/// shift as [`plan`], but through a piecewise-linear `r(d)` that keeps slope 1 (the original
/// disparity gradient) over the `subject`'s disparities (pixels, `[low, high]`) and stretches or
/// compresses the rest of the shot's range. When slope 1 would flatten the rest below
/// [`LEAST_SLOPE_SHARE`] of the linear scale or steepen it beyond the widest baseline, the
/// subject's slope gives way just enough; with no room at all, the linear plan is returned.
pub fn plan_nonlinear(
    depth: ShotDepth,
    source: &Viewing,
    target: &Viewing,
    budget: &Budget,
    subject: [f32; 2],
) -> Result<Plan> {
    let linear = plan(depth, source, target, budget)?;
    let (far, near) = (f64::from(depth.far), f64::from(depth.near));
    let low = f64::from(subject[0]).clamp(far, near);
    let high = f64::from(subject[1]).clamp(low, near);
    let (span, kept) = (near - far, high - low);
    let (new_span, rest) = (linear.scale * span, span - kept);
    if kept <= 0.0 || rest <= 0.0 {
        return Ok(linear);
    }
    let (least, most) = (LEAST_SLOPE_SHARE * linear.scale, Hero::BASELINE.max);
    let rest_slope = ((new_span - kept) / rest).clamp(least, most);
    let subject_slope = (new_span - rest_slope * rest) / kept;
    if !(subject_slope > 0.0 && subject_slope <= most) {
        return Ok(linear);
    }
    let r_far = linear.scale * far;
    let r_low = r_far + rest_slope * (low - far);
    let r_high = r_low + subject_slope * kept;
    let mut knots = vec![[far, r_far], [low, r_low], [high, r_high], [near, linear.scale * near]];
    knots.dedup_by(|next, previous| next[0] <= previous[0]);
    let knots: Vec<[f32; 2]> = knots.iter().map(|[d, r]| [*d as f32, *r as f32]).collect();
    Ok(Plan { curve: Some(Curve::new(&knots)?), ..linear })
}

/// The plan that fills `budget` on `target` at both ends: the shot's farthest disparity
/// lands on the budget behind the screen and its nearest on the budget in front, through
/// `scale·d − shift`. Errors, saying what is possible, when that needs a baseline scale
/// outside `(0, 2]` (the views may not swap, nor move beyond a baseline from the cameras)
/// or the shot has no depth range.
pub fn plan(depth: ShotDepth, source: &Viewing, target: &Viewing, budget: &Budget) -> Result<Plan> {
    source.validate()?;
    target.validate()?;
    let (behind, in_front) = budget.on(target)?;
    let width = depth.width;
    let (far, near) = (f64::from(depth.far), f64::from(depth.near));
    if near.partial_cmp(&far) != Some(std::cmp::Ordering::Greater) {
        return Err(CoreError::InvalidParameter {
            name: "disparity",
            value: format!("{far}..{near}"),
            reason: "the shot has no depth range to retarget (its disparities are all equal)".to_owned(),
        });
    }
    let (new_far, new_near) = (target.disparity(behind, width), target.disparity(-in_front, width));
    let scale = (new_near - new_far) / (near - far);
    let most = Hero::BASELINE.max;
    if !(scale > 0.0 && scale <= most) {
        let widest = Parallax::of(most * far, most * near, width, target);
        return Err(CoreError::InvalidParameter {
            name: "budget",
            value: format!("{:.1} mm behind, {:.1} mm in front", behind * 1e3, in_front * 1e3),
            reason: format!(
                "needs a baseline scale of {scale:.3}; possible is up to {most} (alpha in \
                 [{}, {}]), which spans {:.1} mm of parallax on this screen",
                Hero::BASELINE.min,
                most,
                (widest.behind + widest.in_front) * 1e3
            ),
        });
    }
    let shift = scale * near - new_near;
    let after = Parallax::of(scale * far - shift, scale * near - shift, width, target);
    Ok(Plan {
        scale,
        shift,
        depth,
        source: Parallax::of(far, near, width, source),
        before: Parallax::of(far, near, width, target),
        after,
        budget: (behind, in_front),
        curve: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heroes_place_the_views_and_share_the_translation() {
        assert_eq!(Hero::Left.positions(1.5).unwrap(), [None, Some(1.5)]);
        assert_eq!(Hero::Right.positions(1.5).unwrap(), [Some(-0.5), None]);
        assert_eq!(Hero::None.positions(0.5).unwrap(), [Some(0.25), Some(0.75)]);
        assert_eq!(Hero::None.shifts(4.0), [-2.0, 2.0]);
        assert_eq!(Hero::Left.shifts(4.0), [0.0, 4.0]);
        let err = Hero::Left.positions(2.5).unwrap_err().to_string();
        assert!(err.contains("`alpha`") && err.contains("[-1, 2]"), "{err}");
        assert!(Hero::from_name("both").unwrap_err().to_string().contains("left, right, none"));
    }

    #[test]
    fn convergence_parses_pixels_percent_and_points() {
        assert_eq!(Convergence::parse("12px").unwrap(), Convergence::Pixels(12.0));
        assert_eq!(Convergence::parse("-3").unwrap(), Convergence::Pixels(-3.0));
        assert_eq!(Convergence::parse("1.5%").unwrap(), Convergence::Percent(1.5));
        assert_eq!(Convergence::parse("at:10, 4").unwrap(), Convergence::At(10, 4));
        for bad in ["", "px", "at:3", "12 pixels", "nan", "at:-1,2"] {
            assert!(Convergence::parse(bad).unwrap_err().to_string().contains("`convergence`"), "{bad}");
        }
        let disparity = Plane::from_fn(20, 5, |x, _| x as f32);
        let linear = |scale: f32| move |d: f32| scale * d;
        assert_eq!(Convergence::Percent(10.0).pixels(200, None, linear(1.0)).unwrap(), 20.0);
        assert_eq!(Convergence::At(6, 2).pixels(20, Some(&disparity), linear(0.5)).unwrap(), 3.0);
        // A curve maps the point's disparity (6 px) through r, not through a scale.
        let curve = Curve::new(&[[0.0, 0.0], [4.0, 4.0], [10.0, 7.0]]).unwrap();
        let through_curve = Convergence::At(6, 2).pixels(20, Some(&disparity), |d| curve.apply(d)).unwrap();
        assert_eq!(through_curve, 5.0);
        assert!(Convergence::At(30, 2).pixels(20, Some(&disparity), linear(1.0)).is_err());
        assert!(Convergence::Pixels(300.0).pixels(200, None, linear(1.0)).is_err());
    }

    #[test]
    fn translation_moves_the_content_and_cleans_the_edges() {
        let view = Image::from_fn(8, 1, 1, |_, x, _| x as f32 + 1.0);
        let [left, right] = translate([&view, &view], Hero::Left.shifts(2.0), Edges::Extend).unwrap();
        assert_eq!(left, view);
        assert_eq!(right.plane(0).row(0), &[1.0, 1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let [left, right] = translate([&view, &view], Hero::Left.shifts(2.0), Edges::Crop).unwrap();
        assert_eq!(left.plane(0).row(0), &[0.0, 0.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(right.plane(0).row(0), &[0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let [left, right] = translate([&view, &view], Hero::None.shifts(2.0), Edges::Scale).unwrap();
        // Both views zoomed by 8/6 about the centre of the columns both cover: no edge repeats.
        for view in [&left, &right] {
            let row = view.plane(0).row(0);
            assert!(row.windows(2).all(|pair| pair[1] > pair[0]), "{row:?}");
        }
    }

    #[test]
    fn edge_violations_count_rows_cut_in_front_of_the_screen() {
        let disparity = Plane::from_fn(10, 4, |x, y| if x == 0 && y < 2 { 3.0 } else { -1.0 });
        let found = edge_violations(&disparity, 0.5);
        assert_eq!((found.left, found.right), (0.5, 0.0));
    }

    #[test]
    fn shot_depth_ignores_outliers_and_unknowns() {
        let mut values: Vec<f32> = (0..1000).map(|i| i as f32 / 100.0).collect();
        values[0] = -500.0;
        values[1] = f32::NAN;
        let frame = Plane::from_vec(100, 10, values).unwrap();
        let depth = shot_depth([&frame, &frame], 1.0).unwrap();
        assert!((depth.far - 0.1).abs() < 0.02 && (depth.near - 9.89).abs() < 0.02, "{depth:?}");
        assert!(shot_depth([&Plane::filled(3, 3, f32::NAN)], 1.0).is_err());
    }

    #[test]
    fn vergence_and_parallax_invert_each_other() {
        let tv = Viewing { screen_width: 1.44, distance: 3.0, interocular: Viewing::INTEROCULAR };
        for degrees in [0.2, 1.0, 2.5] {
            let parallax = tv.parallax_of_vergence(degrees);
            assert!((tv.vergence_degrees(parallax) - degrees).abs() < 1e-9);
        }
    }

    #[test]
    fn a_plan_lands_on_the_budget_or_says_what_is_possible() {
        let cinema = Viewing { screen_width: 12.0, distance: 15.0, interocular: Viewing::INTEROCULAR };
        let tv = Viewing { screen_width: 1.44, distance: 3.0, interocular: Viewing::INTEROCULAR };
        // 1 px is 0.75 mm on the television: 65 mm behind is 86.7 px, 1° in front 69.9 px.
        let depth = ShotDepth { far: -30.0, near: 60.0, width: 1920 };
        let plan = plan(depth, &cinema, &tv, &Budget::DEFAULT).unwrap();
        assert!((plan.after.behind - 0.065).abs() < 1e-9, "{plan:?}");
        assert!((plan.after.in_front_degrees - 1.0).abs() < 1e-9, "{plan:?}");
        let flat = ShotDepth { far: -0.1, near: 0.1, width: 1920 };
        let err = super::plan(flat, &cinema, &tv, &Budget::DEFAULT).unwrap_err().to_string();
        assert!(err.contains("possible is up to 2"), "{err}");
    }

    #[test]
    fn curves_parse_apply_and_refuse_what_is_not_monotone() {
        let curve = Curve::parse("-10:-20, 0:0, 10:5").unwrap();
        assert_eq!(curve.apply(-20.0), -40.0);
        assert_eq!(curve.apply(4.0), 2.0);
        assert_eq!(curve.apply(30.0), 15.0);
        assert_eq!(Curve::parse(&curve.text()).unwrap(), curve);
        for bad in ["", "1:1", "0:0,1", "0:0,1:-1", "0:0,0:1", "0:0,1:1,2:2,3:3,4:4", "0:nan,1:1"] {
            assert!(Curve::parse(bad).unwrap_err().to_string().contains("`curve`"), "{bad}");
        }
        // Hero left beyond the right camera: slopes at least 1 keep the order, 0.5 would not.
        let widen = Remap { curve: Curve::parse("0:0,10:10,20:30").unwrap(), weights: [0.0, 1.0] };
        assert!(widen.check(1.5).is_ok());
        let mixed = Remap { curve: Curve::parse("0:0,10:5,20:30").unwrap(), weights: [0.0, 1.0] };
        assert!(mixed.check(1.5).unwrap_err().to_string().contains("`curve`"));
    }

    #[test]
    fn a_remap_inverts_each_views_shift() {
        let curve = Curve::new(&[[0.0, 0.0], [20.0, 18.0], [100.0, 50.0]]).unwrap();
        let remap = Remap { curve, weights: [0.0, 1.0] };
        for d in [-10.0, 0.0, 7.5, 20.0, 60.0, 140.0] {
            let (left, right) = (remap.position(d), d - remap.position(d));
            assert!((remap.left_disparity(left) - d).abs() < 1e-3, "{d}");
            assert!((remap.right_disparity(right) - d).abs() < 1e-3, "{d}");
        }
        assert!(remap.left_disparity(f32::NAN).is_nan());
        // A flat piece (the hero-none share of a slope-1 segment) gives its start.
        let flat = Remap { curve: Curve::new(&[[0.0, 0.0], [10.0, 10.0]]).unwrap(), weights: [1.0, -1.0] };
        assert_eq!(flat.left_disparity(0.0), 0.0);
    }

    #[test]
    fn a_nonlinear_plan_keeps_the_ends_and_the_subject_slope() {
        let cinema = Viewing { screen_width: 12.0, distance: 15.0, interocular: Viewing::INTEROCULAR };
        let tv = Viewing { screen_width: 1.44, distance: 3.0, interocular: Viewing::INTEROCULAR };
        let depth = ShotDepth { far: -30.0, near: 60.0, width: 1920 };
        let linear = plan(depth, &cinema, &tv, &Budget::DEFAULT).unwrap();
        let curved = plan_nonlinear(depth, &cinema, &tv, &Budget::DEFAULT, [50.0, 60.0]).unwrap();
        for d in [-30.0, 60.0] {
            assert!((curved.remap(d) - linear.remap(d)).abs() < 1e-3, "{d}: {curved:?}");
        }
        let slopes: Vec<f32> = curved.curve.unwrap().slopes().collect();
        assert!((slopes[1] - 1.0).abs() < 1e-4, "{slopes:?}");
        assert!(curved.view_remap(Hero::Left, true).unwrap().unwrap().check(linear.scale as f32).is_ok());
        assert!(curved.view_remap(Hero::Left, false).is_err());
        // A subject too deep for slope 1 (the rest would pass the widest baseline) gives way.
        let wide = plan_nonlinear(depth, &cinema, &tv, &Budget::DEFAULT, [30.0, 60.0]).unwrap();
        let slopes: Vec<f32> = wide.curve.unwrap().slopes().collect();
        assert!(slopes[0] == 2.0 && slopes[1] > 1.0 && slopes[1] < linear.scale as f32, "{slopes:?}");
    }
}
