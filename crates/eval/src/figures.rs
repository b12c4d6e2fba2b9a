//! The figures of an evaluation: one picture per scene and alpha in the manner of the paper's
//! Figure 1 ([`compose`]), and a JSON sidecar that says where everything in it is; [`write`]
//! saves both (`<scene>_a<alpha>.png` and `.json`, see [`file_stem`]).
//!
//! Layout (every panel at full image size, gaps of [`GAP`] px on a dark grey ground):
//!
//! | row | column 1 | column 2 | column 3 |
//! |---|---|---|---|
//! | 1 | synthesized view (before removal) | result after removal | ground truth |
//! | 2 | \|before − truth\| × 4 | \|after − truth\| × 4 | confidence map |
//! | 3… | crop *k* of before | crop *k* of after | crop *k* of ground truth |
//!
//! The absolute error is the mean over the colour channels (alpha is left out), shown ×
//! [`ERROR_GAIN`] (white = an error of 0.25 or more), the same scale on every figure. The
//! confidence panel shows the artifact score the diffusion is driven by: black where no
//! pixel is marked, `0.25 + 0.75 × score` where one is (so that isolated marked pixels stay
//! visible). Grey images are shown as grey; samples are clamped to `[0, 1]`.
//!
//! The crops are the [`CROP_COUNT`] disjoint square windows of side [`CROP_SIDE`] (less when
//! the image is smaller; exact windows are left out) with the largest summed squared error
//! **after** removal — the windows that cost the delivered view the most PSNR: the worst
//! window, then the worst window disjoint from it, and so on (ties go to the first in raster
//! order). Squared, not absolute, error ranks them so that a few strong artifacts (ghost
//! edges, smears) outweigh the faint resampling noise of a whole textured window. Every
//! window position is evaluated, in constant time each, from a summed-area table. Each crop
//! row shows the window magnified (nearest neighbour, integer factor up to
//! [`MAX_MAGNIFICATION`]) and framed in its colour; the same colour outlines the window (its
//! inner [`OUTLINE`] px) on the six full panels: crop 1 red, crop 2 green, crop 3 blue. The
//! sidecar gives the windows, their summed squared error and PSNR before and after removal,
//! and every panel's and tile's rectangle in the PNG.

use std::path::Path;

use interaxial_core::{Image, Plane};
use interaxial_io::{PngDepth, write_png};
use serde::Serialize;

use crate::error::Result;
use crate::output::{create_folder, write_atomically};

/// Side of a crop window in image pixels (smaller images get windows as large as they are).
pub const CROP_SIDE: usize = 64;
/// Number of crops.
pub const CROP_COUNT: usize = 3;
/// Largest magnification of a crop.
pub const MAX_MAGNIFICATION: usize = 4;
/// Gap between panels and around the figure, in figure pixels.
pub const GAP: usize = 8;
/// Thickness of a crop window's outline on the full panels, in image pixels.
pub const OUTLINE: usize = 2;
/// Thickness of the frame around a magnified crop (in the gap around it).
pub const FRAME: usize = 3;
/// Gain of the error panels.
pub const ERROR_GAIN: f32 = 4.0;
/// Grey of the figure's ground.
const GROUND: f32 = 0.15;
/// Colours of crops 1, 2, 3: name and 8-bit RGB.
pub const CROP_COLOURS: [(&str, [u8; 3]); CROP_COUNT] =
    [("red", [235, 30, 30]), ("green", [30, 215, 40]), ("blue", [40, 110, 255])];

/// What a figure shows where, in words: for help texts, `eval.md` and the sidecar.
pub fn description() -> String {
    let colours: Vec<&str> = CROP_COLOURS.iter().map(|(name, _)| *name).collect();
    format!(
        "row 1: synthesized view before removal, after removal, ground truth; row 2: \
         |before - truth| x{ERROR_GAIN}, |after - truth| x{ERROR_GAIN} (mean over the colour \
         channels), confidence map (black = not marked); then one row per crop, worst first: \
         before, after, ground truth, magnified up to x{MAX_MAGNIFICATION}. The crops are the \
         {CROP_COUNT} disjoint {CROP_SIDE}-px windows with the largest squared error after \
         removal, outlined on every panel in {}.",
        colours.join(", ")
    )
}

/// What a figure shows: the view before and after removal, the ground truth (same shape) and
/// the confidence map (same size).
#[derive(Debug, Clone, Copy)]
pub struct FigureInputs<'a> {
    /// The synthesized view, before artifact removal.
    pub before: &'a Image,
    /// The view after artifact removal.
    pub after: &'a Image,
    /// The captured view at the same position.
    pub truth: &'a Image,
    /// The artifact score the diffusion was driven by.
    pub confidence: &'a Plane,
}

/// A rectangle, in image pixels (windows) or figure pixels (panels, tiles).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Rect {
    /// Left column.
    pub x: usize,
    /// Top row.
    pub y: usize,
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
}

impl Rect {
    const fn square(x: usize, y: usize, side: usize) -> Self {
        Self { x, y, width: side, height: side }
    }

    /// Whether the two rectangles share a pixel.
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.x < other.x + other.width
            && other.x < self.x + self.width
            && self.y < other.y + other.height
            && other.y < self.y + self.height
    }
}

/// Sums of a plane over any rectangle in constant time.
#[derive(Debug)]
pub struct SummedArea {
    width: usize,
    /// `(width + 1) × (height + 1)` prefix sums, the first row and column zero.
    table: Vec<f64>,
}

impl SummedArea {
    /// The table of `plane`.
    pub fn new(plane: &Plane) -> Self {
        let (width, height) = plane.size();
        let stride = width + 1;
        let mut table = vec![0.0; stride * (height + 1)];
        for y in 0..height {
            let mut row_sum = 0.0;
            for (x, &value) in plane.row(y).iter().enumerate() {
                row_sum += f64::from(value);
                table[(y + 1) * stride + x + 1] = table[y * stride + x + 1] + row_sum;
            }
        }
        Self { width, table }
    }

    /// Sum over `rect` (which must lie inside the plane).
    pub fn sum(&self, rect: &Rect) -> f64 {
        let stride = self.width + 1;
        let at = |x: usize, y: usize| self.table[y * stride + x];
        let (right, bottom) = (rect.x + rect.width, rect.y + rect.height);
        at(right, bottom) - at(rect.x, bottom) - at(right, rect.y) + at(rect.x, rect.y)
    }
}

/// Up to `count` disjoint `side × side` windows of `error` with the largest sums, worst first
/// (greedy: each is the worst window disjoint from those before it; ties to the first in
/// raster order), with their sums. `side` must not exceed the plane's width or height.
pub fn worst_windows(error: &Plane, side: usize, count: usize) -> Vec<(Rect, f64)> {
    let (width, height) = error.size();
    assert!(side >= 1 && side <= width && side <= height, "window side {side} outside {width}×{height}");
    let table = SummedArea::new(error);
    let mut chosen: Vec<(Rect, f64)> = Vec::with_capacity(count);
    for _ in 0..count {
        let mut best: Option<(Rect, f64)> = None;
        for y in 0..=height - side {
            for x in 0..=width - side {
                let window = Rect::square(x, y, side);
                if chosen.iter().any(|(taken, _)| taken.overlaps(&window)) {
                    continue;
                }
                let sum = table.sum(&window);
                if best.is_none_or(|(_, best_sum)| sum > best_sum) {
                    best = Some((window, sum));
                }
            }
        }
        match best {
            Some(found) => chosen.push(found),
            None => break,
        }
    }
    chosen
}

/// The channels shown as colour: grey (+ alpha) → 1, RGB (+ alpha) → 3.
fn colour_channels(image: &Image) -> usize {
    if image.channels() >= 3 { 3 } else { 1 }
}

/// Per pixel, the mean over the colour channels of `penalty(a − b)` (`f32::abs` for the
/// absolute error, a square for the squared error); a non-finite difference counts as a
/// penalty of 1 (full scale), so that a NaN in a view is an artifact, not a hole in the search.
pub fn error_plane(a: &Image, b: &Image, penalty: fn(f32) -> f32) -> Plane {
    let channels = colour_channels(a).min(colour_channels(b));
    Plane::from_fn(a.width(), a.height(), |x, y| {
        let total: f32 = (0..channels)
            .map(|c| {
                let difference = a.plane(c).get(x, y) - b.plane(c).get(x, y);
                if difference.is_finite() { penalty(difference) } else { 1.0 }
            })
            .sum();
        total / channels as f32
    })
}

fn square(value: f32) -> f32 {
    value * value
}

/// An RGB raster being drawn, samples in `[0, 1]`.
#[derive(Debug, Clone)]
struct Canvas {
    planes: [Plane; 3],
}

impl Canvas {
    fn new(width: usize, height: usize) -> Self {
        let ground = Plane::filled(width, height, GROUND);
        Self { planes: [ground.clone(), ground.clone(), ground] }
    }

    fn set(&mut self, x: usize, y: usize, rgb: [f32; 3]) {
        for (plane, value) in self.planes.iter_mut().zip(rgb) {
            plane.set(x, y, value);
        }
    }

    fn fill(&mut self, rect: &Rect, rgb: [f32; 3]) {
        for y in rect.y..rect.y + rect.height {
            for x in rect.x..rect.x + rect.width {
                self.set(x, y, rgb);
            }
        }
    }

    /// The inner `thickness` px of `rect` in `rgb`.
    fn outline(&mut self, rect: &Rect, thickness: usize, rgb: [f32; 3]) {
        let band = |start: usize, length: usize, at: usize| {
            at < start + thickness || at + thickness >= start + length
        };
        for y in rect.y..rect.y + rect.height {
            for x in rect.x..rect.x + rect.width {
                if band(rect.x, rect.width, x) || band(rect.y, rect.height, y) {
                    self.set(x, y, rgb);
                }
            }
        }
    }

    /// Draws `window` of `source` at (`x`, `y`), each source pixel as a `scale × scale` block.
    fn draw(&mut self, source: &[Plane; 3], window: &Rect, scale: usize, x: usize, y: usize) {
        for sy in 0..window.height * scale {
            for sx in 0..window.width * scale {
                let (ix, iy) = (window.x + sx / scale, window.y + sy / scale);
                let rgb = [0, 1, 2].map(|c| source[c].get(ix, iy));
                self.set(x + sx, y + sy, rgb);
            }
        }
    }

    fn into_image(self) -> Image {
        Image::from_planes(self.planes.into()).expect("three planes of one size")
    }
}

/// `image` as display RGB: grey repeated, alpha dropped, samples clamped to `[0, 1]` (NaN → 0).
fn display(image: &Image) -> [Plane; 3] {
    let shown =
        |plane: &Plane| Plane::from_fn(plane.width(), plane.height(), |x, y| clamp_unit(plane.get(x, y)));
    if colour_channels(image) == 3 {
        [0, 1, 2].map(|c| shown(image.plane(c)))
    } else {
        let grey = shown(image.plane(0));
        [grey.clone(), grey.clone(), grey]
    }
}

fn clamp_unit(value: f32) -> f32 {
    if value.is_nan() { 0.0 } else { value.clamp(0.0, 1.0) }
}

fn grey(plane: Plane) -> [Plane; 3] {
    [plane.clone(), plane.clone(), plane]
}

/// The error panel: `error × ERROR_GAIN`, clamped.
fn error_display(error: &Plane) -> [Plane; 3] {
    grey(Plane::from_fn(error.width(), error.height(), |x, y| clamp_unit(error.get(x, y) * ERROR_GAIN)))
}

/// The confidence panel: 0 black, any marked pixel at least a quarter grey.
fn confidence_display(confidence: &Plane) -> [Plane; 3] {
    grey(Plane::from_fn(confidence.width(), confidence.height(), |x, y| {
        let score = confidence.get(x, y);
        if score > 0.0 { 0.25 + 0.75 * clamp_unit(score) } else { 0.0 }
    }))
}

/// The six full-size panels, in layout order (row 1 then row 2).
pub const PANELS: [&str; 6] = ["before", "after", "truth", "error_before", "error_after", "confidence"];
/// The panels of each crop row.
pub const TILE_PANELS: [&str; 3] = ["before", "after", "truth"];

/// Where everything goes in a figure of `width × height` images with `crops` crop rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Figure size.
    pub size: (usize, usize),
    /// The [`PANELS`], in order.
    pub panels: [Rect; 6],
    /// Crop window side, image pixels.
    pub side: usize,
    /// Magnification of the crops.
    pub magnification: usize,
    /// Per crop row, the tiles of [`TILE_PANELS`].
    pub tiles: Vec<[Rect; 3]>,
}

impl Layout {
    /// The crop window side for an image of `width × height`.
    pub fn crop_side(width: usize, height: usize) -> usize {
        CROP_SIDE.min(width).min(height)
    }

    /// The layout for `width × height` images and `crops` crop rows.
    pub fn new(width: usize, height: usize, crops: usize) -> Self {
        let side = Self::crop_side(width, height);
        let magnification = width.checked_div(side).unwrap_or(1).clamp(1, MAX_MAGNIFICATION);
        let tile = side * magnification;
        let column = |c: usize| GAP + c * (width + GAP);
        let panel_row = |r: usize| GAP + r * (height + GAP);
        let panels =
            [0, 1, 2, 3, 4, 5].map(|i| Rect { x: column(i % 3), y: panel_row(i / 3), width, height });
        let tiles = (0..crops)
            .map(|k| {
                let y = panel_row(2) + k * (tile + GAP);
                [0, 1, 2].map(|c| Rect::square(column(c) + (width - tile) / 2, y, tile))
            })
            .collect();
        let size = (3 * width + 4 * GAP, panel_row(2) + crops * (tile + GAP));
        Self { size, panels, side, magnification, tiles }
    }
}

/// One crop as the sidecar gives it.
#[derive(Debug, Clone, Serialize)]
pub struct Crop {
    /// 1 = worst.
    pub rank: usize,
    /// Colour name (`red`, `green`, `blue`).
    pub colour: &'static str,
    /// 8-bit RGB of the outline and frame.
    pub rgb: [u8; 3],
    /// The window, in image pixels.
    pub window: Rect,
    /// Summed squared error after removal over the window (the ranking).
    pub squared_error_after: f64,
    /// Summed squared error before removal over the window.
    pub squared_error_before: f64,
    /// PSNR of the window after removal (dB, peak 1; `null` when it is exact).
    pub psnr_after: Option<f64>,
    /// PSNR of the window before removal.
    pub psnr_before: Option<f64>,
    /// Its magnified tiles in the figure, named by [`TILE_PANELS`].
    pub tiles: Vec<Panel>,
}

/// A named rectangle of the figure.
#[derive(Debug, Clone, Serialize)]
pub struct Panel {
    /// One of [`PANELS`].
    pub name: &'static str,
    /// Where it is in the figure.
    pub rect: Rect,
}

/// Everything a reader of a figure needs to know, written beside it as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct Sidecar {
    /// Scene name.
    pub scene: String,
    /// Position of the synthesized view.
    pub alpha: f32,
    /// What was run (mode, disparity source, detection, improvements).
    pub settings: String,
    /// Size of the images.
    pub image_width: usize,
    /// Size of the images.
    pub image_height: usize,
    /// Size of the PNG.
    pub figure_width: usize,
    /// Size of the PNG.
    pub figure_height: usize,
    /// What the figure shows where ([`description`]).
    pub layout: String,
    /// Gain of the error panels.
    pub error_gain: f32,
    /// Magnification of the crop tiles.
    pub magnification: usize,
    /// The full-size panels.
    pub panels: Vec<Panel>,
    /// The crops, worst first.
    pub crops: Vec<Crop>,
}

/// A composed figure and its sidecar.
#[derive(Debug, Clone)]
pub struct Figure {
    /// RGB, `[0, 1]`.
    pub image: Image,
    /// Where everything in it is.
    pub sidecar: Sidecar,
}

fn to_unit(rgb: [u8; 3]) -> [f32; 3] {
    rgb.map(|v| f32::from(v) / 255.0)
}

/// PSNR (peak 1) of a window of `area` pixels with summed squared error `sum`; `None` if 0.
fn window_psnr(sum: f64, area: usize) -> Option<f64> {
    let mse = sum / area as f64;
    (mse > 0.0).then(|| -10.0 * mse.log10())
}

/// The crops: `side × side` windows ranked by the squared error after removal, leaving out
/// exact windows (nothing to show); tiles not yet placed.
fn find_crops(squared_before: &Plane, squared_after: &Plane, side: usize) -> Vec<Crop> {
    if side == 0 {
        return Vec::new();
    }
    let before_table = SummedArea::new(squared_before);
    worst_windows(squared_after, side, CROP_COUNT)
        .into_iter()
        .filter(|(_, sum)| *sum > 0.0)
        .zip(CROP_COLOURS)
        .enumerate()
        .map(|(index, ((window, squared_error_after), (colour, rgb)))| {
            let squared_error_before = before_table.sum(&window);
            Crop {
                rank: index + 1,
                colour,
                rgb,
                window,
                squared_error_after,
                squared_error_before,
                psnr_after: window_psnr(squared_error_after, side * side),
                psnr_before: window_psnr(squared_error_before, side * side),
                tiles: Vec::new(),
            }
        })
        .collect()
}

/// Composes the figure of `inputs` (`settings` is recorded in the sidecar). The images must
/// have one shape and the confidence map their size.
pub fn compose(inputs: FigureInputs<'_>, scene: &str, alpha: f32, settings: &str) -> Figure {
    let (width, height) = inputs.before.size();
    let mut crops = find_crops(
        &error_plane(inputs.before, inputs.truth, square),
        &error_plane(inputs.after, inputs.truth, square),
        Layout::crop_side(width, height),
    );
    let error_before = error_plane(inputs.before, inputs.truth, f32::abs);
    let error_after = error_plane(inputs.after, inputs.truth, f32::abs);
    let layout = Layout::new(width, height, crops.len());
    let sources = [
        display(inputs.before),
        display(inputs.after),
        display(inputs.truth),
        error_display(&error_before),
        error_display(&error_after),
        confidence_display(inputs.confidence),
    ];
    let mut canvas = Canvas::new(layout.size.0, layout.size.1);
    let full = Rect { x: 0, y: 0, width, height };
    for (source, panel) in sources.iter().zip(&layout.panels) {
        canvas.draw(source, &full, 1, panel.x, panel.y);
    }
    for (crop, tiles) in crops.iter_mut().zip(&layout.tiles) {
        let colour = to_unit(crop.rgb);
        for panel in &layout.panels {
            let outline = Rect { x: panel.x + crop.window.x, y: panel.y + crop.window.y, ..crop.window };
            canvas.outline(&outline, OUTLINE.min(crop.window.width.div_ceil(2)), colour);
        }
        for (source, tile) in sources.iter().zip(tiles) {
            let frame = Rect {
                x: tile.x - FRAME,
                y: tile.y - FRAME,
                width: tile.width + 2 * FRAME,
                height: tile.height + 2 * FRAME,
            };
            canvas.fill(&frame, colour);
            canvas.draw(source, &crop.window, layout.magnification, tile.x, tile.y);
        }
        crop.tiles = TILE_PANELS.iter().zip(tiles).map(|(&name, &rect)| Panel { name, rect }).collect();
    }
    let sidecar = Sidecar {
        scene: scene.to_owned(),
        alpha,
        settings: settings.to_owned(),
        image_width: width,
        image_height: height,
        figure_width: layout.size.0,
        figure_height: layout.size.1,
        layout: description(),
        error_gain: ERROR_GAIN,
        magnification: layout.magnification,
        panels: PANELS.iter().zip(layout.panels).map(|(&name, rect)| Panel { name, rect }).collect(),
        crops,
    };
    Figure { image: canvas.into_image(), sidecar }
}

/// The figure's file stem: `<scene>_a<alpha>`, alpha with 2 decimals (more when it has more,
/// so that two alphas never share a file).
pub fn file_stem(scene: &str, alpha: f32) -> String {
    let two_decimals = format!("{alpha:.2}");
    if two_decimals.parse::<f32>() == Ok(alpha) {
        format!("{scene}_a{two_decimals}")
    } else {
        format!("{scene}_a{alpha}")
    }
}

/// Writes `figure` into `folder` (created if needed) as `<stem>.png` (8-bit) and the sidecar
/// beside it as `<stem>.json` (pretty-printed), the stem from [`file_stem`].
pub fn write(folder: &Path, figure: &Figure) -> Result<()> {
    create_folder(folder, "")?;
    let stem = file_stem(&figure.sidecar.scene, figure.sidecar.alpha);
    write_png(&folder.join(format!("{stem}.png")), &figure.image, PngDepth::Eight)?;
    let json = serde_json::to_string_pretty(&figure.sidecar)? + "\n";
    write_atomically(&folder.join(format!("{stem}.json")), json.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic plane of multiples of 1/8 (sums exact in f64).
    fn dyadic_plane(width: usize, height: usize, seed: u64) -> Plane {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        Plane::from_fn(width, height, |_, _| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 33) % 9) as f32 / 8.0
        })
    }

    fn brute_sum(plane: &Plane, rect: &Rect) -> f64 {
        (rect.y..rect.y + rect.height)
            .flat_map(|y| (rect.x..rect.x + rect.width).map(move |x| (x, y)))
            .map(|(x, y)| f64::from(plane.get(x, y)))
            .sum()
    }

    /// The same greedy search by direct summation.
    fn brute_worst(plane: &Plane, side: usize, count: usize) -> Vec<(Rect, f64)> {
        let mut chosen: Vec<(Rect, f64)> = Vec::new();
        for _ in 0..count {
            let mut best: Option<(Rect, f64)> = None;
            for y in 0..=plane.height() - side {
                for x in 0..=plane.width() - side {
                    let window = Rect::square(x, y, side);
                    let disjoint = chosen.iter().all(|(taken, _)| {
                        window.x >= taken.x + side
                            || taken.x >= window.x + side
                            || window.y >= taken.y + side
                            || taken.y >= window.y + side
                    });
                    let sum = brute_sum(plane, &window);
                    if disjoint && best.is_none_or(|(_, b)| sum > b) {
                        best = Some((window, sum));
                    }
                }
            }
            chosen.extend(best);
        }
        chosen
    }

    #[test]
    fn the_summed_area_table_sums_every_rectangle() {
        let plane = dyadic_plane(9, 7, 3);
        let table = SummedArea::new(&plane);
        for (x, y, width, height) in [(0, 0, 9, 7), (2, 3, 4, 1), (8, 6, 1, 1), (0, 5, 9, 2), (3, 0, 0, 4)] {
            let rect = Rect { x, y, width, height };
            assert_eq!(table.sum(&rect), brute_sum(&plane, &rect), "{rect:?}");
        }
    }

    #[test]
    fn the_worst_windows_are_those_of_a_brute_force_search() {
        for (width, height, side, seed) in [(40, 30, 8, 1), (33, 17, 9, 2), (20, 20, 7, 3), (15, 9, 9, 4)] {
            let plane = dyadic_plane(width, height, seed);
            let found = worst_windows(&plane, side, 3);
            assert_eq!(found, brute_worst(&plane, side, 3), "{width}×{height} side {side}");
            for (i, (a, _)) in found.iter().enumerate() {
                for (b, _) in &found[i + 1..] {
                    assert!(!a.overlaps(b), "{a:?} overlaps {b:?}");
                }
            }
        }
    }

    #[test]
    fn a_planted_artifact_is_found_first() {
        let mut plane = Plane::filled(50, 40, 0.01);
        for y in 20..26 {
            for x in 31..37 {
                plane.set(x, y, 1.0);
            }
        }
        let found = worst_windows(&plane, 10, 3);
        let first = found[0].0;
        assert!(first.x <= 31 && first.x + 10 >= 37 && first.y <= 20 && first.y + 10 >= 26, "{first:?}");
    }

    #[test]
    fn fewer_crops_when_no_disjoint_window_is_left() {
        let plane = dyadic_plane(13, 9, 5);
        // A 9-px window in a 13×9 image: any two overlap.
        assert_eq!(worst_windows(&plane, 9, 3).len(), 1);
        assert_eq!(worst_windows(&plane, 4, 3).len(), 3);
    }

    #[test]
    fn the_error_is_the_mean_over_colour_channels_and_nan_counts_as_full_scale() {
        let a = Image::from_fn(2, 1, 4, |c, x, _| if c == 3 { 0.9 } else { 0.1 * (c + x) as f32 });
        let b = Image::zeros(2, 1, 4);
        let error = error_plane(&a, &b, f32::abs);
        assert!((error_plane(&a, &b, square).get(1, 0) - (0.01 + 0.04 + 0.09) / 3.0).abs() < 1e-6);
        assert!((error.get(0, 0) - 0.1).abs() < 1e-6, "alpha left out: {}", error.get(0, 0));
        let mut nan = Image::zeros(2, 1, 1);
        nan.plane_mut(0).set(1, 0, f32::NAN);
        assert_eq!(error_plane(&nan, &Image::zeros(2, 1, 1), square).get(1, 0), 1.0);
    }

    #[test]
    fn the_layout_has_three_columns_two_panel_rows_and_one_row_per_crop() {
        let layout = Layout::new(100, 70, 3);
        assert_eq!(layout.side, 64);
        assert_eq!(layout.magnification, 1);
        assert_eq!(layout.size, (3 * 100 + 4 * GAP, 2 * 70 + 3 * 64 + 6 * GAP));
        let wide = Layout::new(450, 375, 2);
        assert_eq!(wide.magnification, 4);
        assert_eq!(
            wide.tiles[1][2],
            Rect::square(GAP + 2 * (450 + GAP) + (450 - 256) / 2, GAP + 2 * (375 + GAP) + 256 + GAP, 256)
        );
        let small = Layout::new(21, 13, 1);
        assert_eq!((small.side, small.magnification), (13, 1));
        // Nothing outside the figure, no two panels or tiles (with frames) overlapping.
        for layout in [layout, wide, small] {
            let framed = |r: &Rect| Rect {
                x: r.x - FRAME,
                y: r.y - FRAME,
                width: r.width + 2 * FRAME,
                height: r.height + 2 * FRAME,
            };
            let all: Vec<Rect> =
                layout.panels.iter().copied().chain(layout.tiles.iter().flatten().map(framed)).collect();
            for (i, a) in all.iter().enumerate() {
                assert!(a.x + a.width <= layout.size.0 && a.y + a.height <= layout.size.1, "{a:?}");
                for b in &all[i + 1..] {
                    assert!(!a.overlaps(b), "{a:?} overlaps {b:?}");
                }
            }
        }
    }

    fn pixel(image: &Image, x: usize, y: usize) -> [f32; 3] {
        [0, 1, 2].map(|c| image.plane(c).get(x, y))
    }

    #[test]
    fn the_figure_shows_the_views_outlines_and_magnified_crops() {
        let (width, height) = (300, 90);
        let truth = Image::from_fn(width, height, 3, |c, x, y| ((x + 2 * y + 30 * c) % 100) as f32 / 100.0);
        let mut after = truth.clone();
        // Three wrong pixels, each off by `error` in every channel, far enough apart for three
        // disjoint windows.
        for (x, error) in [(100, 0.5), (200, 0.4), (290, 0.3)] {
            for c in 0..3 {
                let value = truth.plane(c).get(x, 40);
                after.plane_mut(c).set(x, 40, if value >= 0.5 { value - error } else { value + error });
            }
        }
        let before = Image::from_fn(width, height, 3, |c, x, y| truth.plane(c).get(x, y) * 0.5);
        let confidence = Plane::zeros(width, height);
        let figure = compose(
            FigureInputs { before: &before, after: &after, truth: &truth, confidence: &confidence },
            "s",
            0.5,
            "",
        );
        let sidecar = &figure.sidecar;
        assert_eq!(figure.image.size(), (sidecar.figure_width, sidecar.figure_height));
        assert_eq!(sidecar.crops.len(), 3);
        let worst = &sidecar.crops[0];
        for (crop, x) in sidecar.crops.iter().zip([100, 200, 290]) {
            assert!(crop.window.overlaps(&Rect::square(x, 40, 1)), "{:?}", crop.window);
        }
        assert!(worst.squared_error_after > 0.0 && worst.squared_error_before > worst.squared_error_after);
        assert!(worst.psnr_after.unwrap() > worst.psnr_before.unwrap());
        // A window with one wrong pixel of a 64 × 64: the PSNR of its mean squared error.
        let expected = -10.0 * (worst.squared_error_after / 4096.0).log10();
        assert!((worst.psnr_after.unwrap() - expected).abs() < 1e-9);
        let panels = &sidecar.panels;
        // Outside the outlines the panels are the images.
        let (px, py) = (2, 80);
        assert_eq!(pixel(&figure.image, panels[2].rect.x + px, panels[2].rect.y + py), pixel(&truth, px, py));
        assert_eq!(
            pixel(&figure.image, panels[0].rect.x + px, panels[0].rect.y + py),
            pixel(&before, px, py)
        );
        // The window's corner is outlined in its colour on every panel.
        for panel in panels {
            let corner = pixel(&figure.image, panel.rect.x + worst.window.x, panel.rect.y + worst.window.y);
            assert_eq!(corner, to_unit(worst.rgb), "{}", panel.name);
        }
        // Tiles are the window magnified; frames in the crop's colour.
        let scale = sidecar.magnification;
        for (tile, source) in worst.tiles.iter().map(|tile| tile.rect).zip([&before, &after, &truth]) {
            for (dx, dy) in [(0, 0), (5, 9), (worst.window.width - 1, worst.window.height - 1)] {
                let shown = pixel(&figure.image, tile.x + dx * scale + scale - 1, tile.y + dy * scale);
                assert_eq!(shown, pixel(source, worst.window.x + dx, worst.window.y + dy));
            }
            assert_eq!(pixel(&figure.image, tile.x - 1, tile.y - 1), to_unit(worst.rgb));
        }
    }

    #[test]
    fn grey_alpha_and_tiny_images_compose() {
        for channels in [1, 2, 4] {
            for (width, height) in [(7, 5), (64, 64), (65, 3), (0, 0), (4, 0)] {
                let truth = Image::from_fn(width, height, channels, |c, x, y| ((c + x * y) % 5) as f32 / 4.0);
                let after = Image::from_fn(width, height, channels, |_, x, _| x as f32 / width as f32);
                let confidence = Plane::filled(width, height, f32::NAN);
                let figure = compose(
                    FigureInputs { before: &after, after: &after, truth: &truth, confidence: &confidence },
                    "s",
                    0.25,
                    "",
                );
                let expected = Layout::new(width, height, figure.sidecar.crops.len());
                assert_eq!(figure.image.size(), expected.size);
                assert_eq!(figure.image.channels(), 3);
                assert_eq!(figure.sidecar.crops.is_empty(), width * height == 0);
                assert!(
                    figure.image.planes().iter().all(|p| p.data().iter().all(|v| (0.0..=1.0).contains(v)))
                );
            }
        }
        assert_eq!(file_stem("Teddy", 0.5), "Teddy_a0.50");
        assert_eq!(file_stem("Teddy", 0.75), "Teddy_a0.75");
        assert_eq!(file_stem("Teddy", 0.125), "Teddy_a0.125");
    }

    #[test]
    fn an_exact_result_has_no_crops() {
        let view = Image::from_fn(90, 70, 3, |c, x, y| ((c + x + y) % 7) as f32 / 6.0);
        let mut before = view.clone();
        before.plane_mut(1).set(10, 10, 0.0);
        let confidence = Plane::zeros(90, 70);
        let figure = compose(
            FigureInputs { before: &before, after: &view, truth: &view, confidence: &confidence },
            "s",
            0.5,
            "",
        );
        assert!(figure.sidecar.crops.is_empty());
        assert_eq!(figure.image.size(), (3 * 90 + 4 * GAP, 2 * 70 + 3 * GAP));
    }
}
