//! The effects' inputs and outputs over host images, in absolute pixel coordinates. Samples are
//! read and written by the shared conversion ([`interaxial_ofx_abi::pixels`]); what is here is
//! the plugin's own part: regions of the host's coordinate space, the maps and planes its
//! clips carry, and how each kind of graph value fills the components of the Output clip.
//!
//! A *region* is the rectangle of absolute pixel coordinates a core image covers: core pixel
//! `(x, y)` is host pixel `(region.x1 + x, region.y2 − 1 − y)`.

use interaxial_core::backward_map::{BackwardMaps, SynthesisMode};
use interaxial_core::motion::Motion;
use interaxial_core::{Image, Plane};
use interaxial_ofx_abi::OfxRectI;
use interaxial_ofx_abi::pixels::{self, Rows, Window};

use crate::compute::pooled;
use crate::host_suites::HostImage;
use interaxial_graph::value::Value;

/// Width and height of a rectangle (0 when empty or inverted).
pub fn rect_size(rect: OfxRectI) -> (usize, usize) {
    ((rect.x2 - rect.x1).max(0) as usize, (rect.y2 - rect.y1).max(0) as usize)
}

/// The intersection of two rectangles (possibly empty).
pub fn intersect(a: OfxRectI, b: OfxRectI) -> OfxRectI {
    OfxRectI { x1: a.x1.max(b.x1), y1: a.y1.max(b.y1), x2: a.x2.min(b.x2), y2: a.y2.min(b.y2) }
}

/// The buffer window of a host image covering `region` (absolute pixel coordinates).
fn window(image: &HostImage, region: OfxRectI) -> Window {
    let (width, height) = rect_size(region);
    let bounds = image.bounds;
    Window { x: (region.x1 - bounds.x1) as isize, bottom: (region.y1 - bounds.y1) as isize, width, height }
}

/// All channels of a host image over `region` into `out` (its planes kept; 0 outside the
/// image's bounds).
pub fn read_image_into(image: &HostImage, region: OfxRectI, out: &mut Image) {
    pooled(|| pixels::read_window_into(image, window(image, region), 0.0, out));
}

/// All channels of a host image over `region` (0 outside its bounds).
pub fn read_image(image: &HostImage, region: OfxRectI) -> Image {
    let mut out = Image::zeros(0, 0, 0);
    read_image_into(image, region, &mut out);
    out
}

/// One map from a host image over `region` into `out` (its buffer kept): R (or A of an Alpha
/// image) times `scale`; NaN outside the bounds (unknown).
pub fn read_plane_into(image: &HostImage, region: OfxRectI, scale: f32, out: &mut Plane) {
    let window = window(image, region);
    pooled(|| pixels::read_component_into(image, window, 0, f32::NAN, |value| value * scale, out));
}

/// [`read_plane_into`] a new plane.
pub fn read_plane(image: &HostImage, region: OfxRectI, scale: f32) -> Plane {
    let mut out = Plane::zeros(0, 0);
    read_plane_into(image, region, scale, &mut out);
    out
}

/// A motion from a host image over `region`, as [`write_output`] writes one: the motion in R
/// and G (pixels, G down the core's rows), visible where B is above one half and R, G are
/// finite.
pub fn read_motion(image: &HostImage, region: OfxRectI) -> Motion {
    let window = window(image, region);
    let channel = |c: usize| {
        let mut out = Plane::zeros(0, 0);
        pooled(|| pixels::read_component_into(image, window, c, f32::NAN, |value| value, &mut out));
        out
    };
    let (mut x, mut y, marks) = (channel(0), channel(1), channel(2));
    let (width, height) = x.size();
    let visible = Plane::from_fn(width, height, |column, row| {
        let finite = x.get(column, row).is_finite() && y.get(column, row).is_finite();
        f32::from(u8::from(finite && marks.get(column, row) > 0.5))
    });
    for plane in [&mut x, &mut y] {
        plane.data_mut().iter_mut().filter(|v| !v.is_finite()).for_each(|v| *v = 0.0);
    }
    Motion { x, y, visible }
}

/// Backward maps from a host image over `region`: source x of the left view in R, of the
/// right view in G, in absolute pixel coordinates.
pub fn read_maps(image: &HostImage, region: OfxRectI, alpha: f32, mode: SynthesisMode) -> BackwardMaps {
    let offset = region.x1 as f32;
    let last = image.format().components.count() - 1;
    let channel = |c: usize| {
        let mut plane = Plane::zeros(0, 0);
        pixels::read_component_into(
            image,
            window(image, region),
            c.min(last),
            f32::NAN,
            |v| v - offset,
            &mut plane,
        );
        plane
    };
    BackwardMaps { left: Some(channel(0)), right: Some(channel(1)), alpha, mode }
}

/// How a backward-maps clip stores the synthesis mode (in A; alpha is in B).
pub fn mode_code(mode: SynthesisMode) -> f32 {
    SynthesisMode::ALL.iter().position(|known| *known == mode).unwrap_or(0) as f32
}

/// The mode stored as [`mode_code`].
pub fn mode_of_code(code: f32) -> SynthesisMode {
    SynthesisMode::ALL.get(code.round().max(0.0) as usize).copied().unwrap_or(SynthesisMode::DEFAULT)
}

/// Where component `c` of an output pixel of `components` showing `value` comes from.
enum Source<'a> {
    /// The same pixel of a plane.
    Plane(&'a Plane),
    /// The same pixel of a backward map, plus the offset to absolute x.
    Shifted(&'a Plane, f32),
    /// One value for every pixel.
    Constant(f32),
}

/// The source of channel `c` of output pixels of `components` showing `value`; `x_offset` turns
/// core x coordinates (backward maps) into absolute ones.
fn output_source<'a>(value: &'a Value, c: usize, components: usize, x_offset: f32) -> Source<'a> {
    let is_alpha = (components == 4 && c == 3) || components == 1;
    let plane = Source::Plane;
    match value {
        Value::Image(image) => {
            if components == 1 {
                plane(image.plane(image.channels() - 1))
            } else if c < image.channels() && !(image.channels() < 3 && c > 0) {
                plane(image.plane(c))
            } else if is_alpha {
                Source::Constant(1.0)
            } else {
                plane(image.plane(0))
            }
        }
        Value::BackwardMaps(maps) => {
            let map = |map: &'a Option<Plane>| match map {
                Some(map) => Source::Shifted(map, x_offset),
                None => Source::Constant(f32::NAN),
            };
            match c {
                _ if is_alpha => Source::Constant(mode_code(maps.mode)),
                0 => map(&maps.left),
                1 => map(&maps.right),
                _ => Source::Constant(maps.alpha),
            }
        }
        Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => {
            if is_alpha && components == 4 { Source::Constant(1.0) } else { Source::Plane(plane) }
        }
        Value::Scalar(value) => Source::Constant(*value as f32),
        Value::Motion(motion) => match c {
            _ if is_alpha => Source::Constant(1.0),
            0 => plane(&motion.x),
            1 => plane(&motion.y),
            _ => plane(&motion.visible),
        },
    }
}

/// Samples `x..x + count` of row `row` of `plane`.
fn run(plane: &Plane, row: usize, x: usize, count: usize) -> &[f32] {
    &plane.row(row)[x..x + count]
}

/// Writes `value` (covering `region`) into the output image inside `window`; pixels of the
/// window outside `region` become 0. Rows are written in parallel.
pub fn write_output(output: &mut HostImage, window: OfxRectI, region: OfxRectI, value: &Value) {
    let target = intersect(window, output.bounds);
    let (width, _) = rect_size(target);
    let components = output.format().components.count();
    let sources: Vec<Source> =
        (0..components).map(|c| output_source(value, c, components, region.x1 as f32)).collect();
    // The planes of the components when each comes from one as it is (an image's view).
    let planes: Option<Vec<&Plane>> = sources
        .iter()
        .map(|source| match source {
            Source::Plane(plane) => Some(*plane),
            _ => None,
        })
        .collect();
    let bounds = output.bounds;
    // The target's columns inside the region: `first..last`, counted from the target's left.
    let first = (region.x1 - target.x1).clamp(0, width as i32) as usize;
    let last = (region.x2 - target.x1).clamp(first as i32, width as i32) as usize;
    pooled(|| {
        pixels::write_rows(output, |row, out| {
            let y = bounds.y1 + row as i32;
            if y < target.y1 || y >= target.y2 {
                return;
            }
            let x = (target.x1 - bounds.x1) as usize;
            let inside = y >= region.y1 && y < region.y2;
            let (first, last) = if inside { (first, last) } else { (width, width) };
            // Core pixel of the first column inside the region.
            let (core_x, core_y) =
                ((target.x1 + first as i32 - region.x1).max(0) as usize, region.y2 - 1 - y);
            let row = core_y.max(0) as usize;
            let count = last - first;
            if let Some(planes) = planes.as_ref().filter(|_| first < last) {
                // Every component from a plane: whole pixels at a time.
                for c in 0..components {
                    out.fill(c, x, first, 0.0);
                    out.fill(c, x + last, width - last, 0.0);
                }
                let rows: Vec<&[f32]> = planes.iter().map(|plane| run(plane, row, core_x, count)).collect();
                out.put_pixels(x + first, &rows);
                return;
            }
            for (c, source) in sources.iter().enumerate() {
                out.fill(c, x, first, 0.0);
                out.fill(c, x + last, width - last, 0.0);
                if first == last {
                    continue;
                }
                match *source {
                    Source::Plane(plane) => {
                        out.put(c, x + first, run(plane, row, core_x, count), |value| value)
                    }
                    Source::Shifted(plane, offset) => {
                        out.put(c, x + first, run(plane, row, core_x, count), |value| value + offset)
                    }
                    Source::Constant(value) => out.fill(c, x + first, last - first, value),
                }
            }
        })
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intersection_of_disjoint_rectangles_is_empty() {
        let a = OfxRectI { x1: 0, y1: 0, x2: 4, y2: 4 };
        let b = OfxRectI { x1: 5, y1: 1, x2: 9, y2: 3 };
        assert_eq!(rect_size(intersect(a, b)), (0, 2));
        assert_eq!(
            intersect(a, OfxRectI { x1: 2, y1: 2, x2: 9, y2: 9 }),
            OfxRectI { x1: 2, y1: 2, x2: 4, y2: 4 }
        );
    }
}
