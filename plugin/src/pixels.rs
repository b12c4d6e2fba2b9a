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

/// Sample `channel` of the host pixel at absolute `(x, y)`, or `None` outside the bounds.
fn sample(image: &HostImage, channel: usize, x: i32, y: i32) -> Option<f32> {
    let bounds = image.bounds;
    pixels::sample(image, (x - bounds.x1) as isize, (y - bounds.y1) as isize, channel)
}

/// All channels of a host image over `region` (0 outside its bounds).
pub fn read_image(image: &HostImage, region: OfxRectI) -> Image {
    let (width, height) = rect_size(region);
    let bounds = image.bounds;
    let window = Window {
        x: (region.x1 - bounds.x1) as isize,
        bottom: (region.y1 - bounds.y1) as isize,
        width,
        height,
    };
    pixels::read_window(image, window, 0.0)
}

/// One map from a host image over `region`: R (or A of an Alpha image) times `scale`; NaN
/// outside the bounds (unknown).
pub fn read_plane(image: &HostImage, region: OfxRectI, scale: f32) -> Plane {
    let (width, height) = rect_size(region);
    Plane::from_fn(width, height, |x, y| {
        sample(image, 0, region.x1 + x as i32, region.y2 - 1 - y as i32)
            .map_or(f32::NAN, |value| value * scale)
    })
}

/// A motion from a host image over `region`, as [`write_output`] writes one: the motion in R
/// and G (pixels, G down the core's rows), visible where B is above one half and R, G are
/// finite.
pub fn read_motion(image: &HostImage, region: OfxRectI) -> Motion {
    let (width, height) = rect_size(region);
    let channel = |c: usize| {
        Plane::from_fn(width, height, |x, y| {
            sample(image, c, region.x1 + x as i32, region.y2 - 1 - y as i32).unwrap_or(f32::NAN)
        })
    };
    let (mut x, mut y, marks) = (channel(0), channel(1), channel(2));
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
    let (width, height) = rect_size(region);
    let offset = region.x1 as f32;
    let channel = |c: usize| {
        Plane::from_fn(width, height, |x, y| {
            let last = image.format().components.count() - 1;
            sample(image, c.min(last), region.x1 + x as i32, region.y2 - 1 - y as i32)
                .map_or(f32::NAN, |value| value - offset)
        })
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

/// Channel `c` of an output pixel showing `value` at core pixel `(x, y)`; `x_offset` turns core
/// x coordinates (backward maps) into absolute ones.
fn output_sample(value: &Value, c: usize, components: usize, x: usize, y: usize, x_offset: f32) -> f32 {
    let is_alpha = (components == 4 && c == 3) || components == 1;
    match value {
        Value::Image(image) => {
            if components == 1 {
                return image.plane(image.channels() - 1).get(x, y);
            }
            if c < image.channels() && !(image.channels() < 3 && c > 0) {
                image.plane(c).get(x, y)
            } else if is_alpha {
                1.0
            } else {
                image.plane(0).get(x, y)
            }
        }
        Value::BackwardMaps(maps) => {
            let map =
                |plane: &Option<Plane>| plane.as_ref().map_or(f32::NAN, |plane| plane.get(x, y) + x_offset);
            match c {
                _ if is_alpha => mode_code(maps.mode),
                0 => map(&maps.left),
                1 => map(&maps.right),
                _ => maps.alpha,
            }
        }
        Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => {
            if is_alpha && components == 4 { 1.0 } else { plane.get(x, y) }
        }
        Value::Scalar(value) => *value as f32,
        Value::Motion(motion) => match c {
            _ if is_alpha => 1.0,
            0 => motion.x.get(x, y),
            1 => motion.y.get(x, y),
            _ => motion.visible.get(x, y),
        },
    }
}

/// Writes `value` (covering `region`) into the output image inside `window`; pixels of the
/// window outside `region` become 0.
pub fn write_output(output: &mut HostImage, window: OfxRectI, region: OfxRectI, value: &Value) {
    let target = intersect(window, output.bounds);
    let components = output.format().components.count();
    let x_offset = region.x1 as f32;
    let bounds = output.bounds;
    for y in target.y1..target.y2 {
        for x in target.x1..target.x2 {
            let inside = x >= region.x1 && x < region.x2 && y >= region.y1 && y < region.y2;
            for c in 0..components {
                let sample = if inside {
                    output_sample(
                        value,
                        c,
                        components,
                        (x - region.x1) as usize,
                        (region.y2 - 1 - y) as usize,
                        x_offset,
                    )
                } else {
                    0.0
                };
                pixels::set_sample(output, (x - bounds.x1) as usize, (y - bounds.y1) as usize, c, sample);
            }
        }
    }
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
