//! Conversion between the graph's planar `f32` images and OpenFX interleaved pixel buffers.
//!
//! OpenFX images are interleaved (`RGBA RGBA …`), of one of four depths, with their origin at the
//! bottom-left: buffer row 0 is the image's *bottom* row. Core images are planar and top-down.
//! [`interleave`] and [`deinterleave`] convert, flipping rows, for any row stride (including the
//! negative strides a plugin may hand back).

use half::f16;
use interaxial_core::{Image, Plane};

/// An OpenFX pixel depth (`OfxBitDepth*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum BitDepth {
    /// 8-bit unsigned, 0‥255 ↔ 0‥1.
    Byte,
    /// 16-bit unsigned, 0‥65535 ↔ 0‥1.
    Short,
    /// IEEE half float.
    Half,
    /// IEEE single float.
    Float,
}

impl BitDepth {
    /// All depths, shallowest first.
    pub const ALL: [BitDepth; 4] = [Self::Byte, Self::Short, Self::Half, Self::Float];

    /// The OFX property string (`OfxBitDepthFloat`…).
    pub fn ofx_name(self) -> &'static str {
        match self {
            Self::Byte => "OfxBitDepthByte",
            Self::Short => "OfxBitDepthShort",
            Self::Half => "OfxBitDepthHalf",
            Self::Float => "OfxBitDepthFloat",
        }
    }

    /// Parses an OFX depth string.
    pub fn from_ofx_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.ofx_name() == name)
    }

    /// Bytes per sample.
    pub fn bytes(self) -> usize {
        match self {
            Self::Byte => 1,
            Self::Short | Self::Half => 2,
            Self::Float => 4,
        }
    }

    fn encode(self, value: f32, out: &mut [u8]) {
        match self {
            Self::Byte => out[0] = (value.clamp(0.0, 1.0) * 255.0).round() as u8,
            Self::Short => {
                let v = (value.clamp(0.0, 1.0) * 65535.0).round() as u16;
                out[..2].copy_from_slice(&v.to_ne_bytes());
            }
            Self::Half => out[..2].copy_from_slice(&f16::from_f32(value).to_ne_bytes()),
            Self::Float => out[..4].copy_from_slice(&value.to_ne_bytes()),
        }
    }

    fn decode(self, bytes: &[u8]) -> f32 {
        match self {
            Self::Byte => f32::from(bytes[0]) / 255.0,
            Self::Short => f32::from(u16::from_ne_bytes([bytes[0], bytes[1]])) / 65535.0,
            Self::Half => f16::from_ne_bytes([bytes[0], bytes[1]]).to_f32(),
            Self::Float => f32::from_ne_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        }
    }
}

/// OpenFX pixel components (`OfxImageComponent*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Components {
    /// Red, green, blue, alpha.
    Rgba,
    /// Red, green, blue.
    Rgb,
    /// Alpha only (one channel).
    Alpha,
}

impl Components {
    /// All components, richest first.
    pub const ALL: [Components; 3] = [Self::Rgba, Self::Rgb, Self::Alpha];

    /// The OFX property string.
    pub fn ofx_name(self) -> &'static str {
        match self {
            Self::Rgba => "OfxImageComponentRGBA",
            Self::Rgb => "OfxImageComponentRGB",
            Self::Alpha => "OfxImageComponentAlpha",
        }
    }

    /// Parses an OFX components string.
    pub fn from_ofx_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.ofx_name() == name)
    }

    /// Samples per pixel.
    pub fn count(self) -> usize {
        match self {
            Self::Rgba => 4,
            Self::Rgb => 3,
            Self::Alpha => 1,
        }
    }

    /// The components that carry an image of `channels` planes without loss, if any.
    pub fn natural_for(channels: usize) -> Option<Self> {
        match channels {
            1 => Some(Self::Alpha),
            3 => Some(Self::Rgb),
            4 => Some(Self::Rgba),
            _ => None,
        }
    }
}

/// Depth and components of one interleaved buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PixelFormat {
    /// Sample depth.
    pub depth: BitDepth,
    /// Samples per pixel and their meaning.
    pub components: Components,
}

impl PixelFormat {
    /// Bytes per pixel.
    pub fn pixel_bytes(self) -> usize {
        self.depth.bytes() * self.components.count()
    }
}

/// Which core channel feeds each OFX component (`None`: the constant given).
///
/// RGB(A) take channels 0‥2 as R, G, B (a one-channel image is replicated as grey; missing
/// channels are 0, so a 2-channel disparity map lands in R and G) and channel 3 as A (else 1).
/// Alpha takes channel 3 of a four-channel image, otherwise channel 0.
fn source_channels(channels: usize, components: Components) -> Vec<Result<usize, f32>> {
    let colour = |c: usize| match channels {
        1 => Ok(0),
        n if c < n.min(3) => Ok(c),
        _ => Err(0.0),
    };
    let alpha = if channels >= 4 { Ok(3) } else { Err(1.0) };
    match components {
        Components::Rgba => vec![colour(0), colour(1), colour(2), alpha],
        Components::Rgb => vec![colour(0), colour(1), colour(2)],
        Components::Alpha => vec![if channels >= 4 { Ok(3) } else { Ok(0) }],
    }
}

/// An image as a bottom-up interleaved buffer with row stride `width * pixel_bytes`.
pub fn interleave(image: &Image, format: PixelFormat) -> Vec<u8> {
    let (width, height) = image.size();
    let pixel_bytes = format.pixel_bytes();
    let sample_bytes = format.depth.bytes();
    let sources = source_channels(image.channels(), format.components);
    let mut buffer = vec![0u8; width * height * pixel_bytes];
    if buffer.is_empty() {
        return buffer;
    }
    for (buffer_row, out_row) in buffer.chunks_exact_mut(width * pixel_bytes).enumerate() {
        let y = height - 1 - buffer_row;
        for (x, pixel) in out_row.chunks_exact_mut(pixel_bytes).enumerate() {
            for (component, source) in sources.iter().enumerate() {
                let value = match source {
                    Ok(channel) => image.plane(*channel).get(x, y),
                    Err(constant) => *constant,
                };
                format.depth.encode(value, &mut pixel[component * sample_bytes..]);
            }
        }
    }
    buffer
}

/// `image` with the channel layout of `components`, by the same rules as [`interleave`] (grey
/// replicated, missing colour 0, missing alpha 1, alpha dropped); to Alpha, a colour image gives
/// its first channel, the one a grey image was replicated from.
pub fn conform(image: Image, components: Components) -> Image {
    let channels = image.channels();
    if channels == components.count() {
        return image;
    }
    let (width, height) = image.size();
    let sources = match components {
        Components::Alpha => vec![Ok(0)],
        _ => source_channels(channels, components),
    };
    let planes = sources
        .into_iter()
        .map(|source| match source {
            Ok(channel) => image.plane(channel).clone(),
            Err(constant) => Plane::filled(width, height, constant),
        })
        .collect();
    Image::from_planes(planes).unwrap_or(image)
}

/// A buffer handed back by a plugin: where row 0 (the bottom row) starts and the row stride.
#[derive(Debug, Clone, Copy)]
pub struct BufferLayout {
    /// Byte offset of the bottom row's first pixel inside the slice.
    pub bottom_row_offset: usize,
    /// Bytes from one row to the next one up; may be negative.
    pub row_bytes: isize,
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Depth and components.
    pub format: PixelFormat,
}

/// Why a buffer could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "pixel buffer of {len} bytes cannot hold {width}x{height} pixels of {pixel_bytes} bytes with row stride {row_bytes}"
)]
pub struct LayoutError {
    len: usize,
    width: usize,
    height: usize,
    pixel_bytes: usize,
    row_bytes: isize,
}

/// Planar top-down image from an interleaved bottom-up buffer, one plane per component.
pub fn deinterleave(buffer: &[u8], layout: BufferLayout) -> Result<Image, LayoutError> {
    let BufferLayout { bottom_row_offset, row_bytes, width, height, format } = layout;
    let pixel_bytes = format.pixel_bytes();
    let error = || LayoutError { len: buffer.len(), width, height, pixel_bytes, row_bytes };
    let row_len = width * pixel_bytes;
    let row_start = |row: usize| -> Option<usize> {
        let offset = (bottom_row_offset as isize).checked_add(row_bytes.checked_mul(row as isize)?)?;
        let start = usize::try_from(offset).ok()?;
        (start.checked_add(row_len)? <= buffer.len()).then_some(start)
    };
    let channels = format.components.count();
    let sample_bytes = format.depth.bytes();
    let mut planes = vec![Plane::zeros(width, height); channels];
    for row in 0..height {
        let start = row_start(row).ok_or_else(error)?;
        let y = height - 1 - row;
        for (x, pixel) in buffer[start..start + row_len].chunks_exact(pixel_bytes).enumerate() {
            for (c, plane) in planes.iter_mut().enumerate() {
                plane.set(x, y, format.depth.decode(&pixel[c * sample_bytes..]));
            }
        }
    }
    Image::from_planes(planes).map_err(|_| error())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(channels: usize) -> Image {
        Image::from_fn(5, 3, channels, |c, x, y| (c * 15 + y * 5 + x) as f32 / 64.0)
    }

    fn layout(width: usize, height: usize, format: PixelFormat) -> BufferLayout {
        let row_bytes = (width * format.pixel_bytes()) as isize;
        BufferLayout { bottom_row_offset: 0, row_bytes, width, height, format }
    }

    #[test]
    fn float_and_half_round_trip_exactly() {
        for depth in [BitDepth::Float, BitDepth::Half] {
            let image = ramp(4); // multiples of 1/64 are exact in half
            let format = PixelFormat { depth, components: Components::Rgba };
            let back = deinterleave(&interleave(&image, format), layout(5, 3, format)).unwrap();
            assert_eq!(back, image, "{depth:?}");
        }
    }

    #[test]
    fn byte_and_short_quantise_to_their_step() {
        let image = ramp(3);
        for (depth, step) in [(BitDepth::Byte, 1.0 / 255.0), (BitDepth::Short, 1.0 / 65535.0)] {
            let format = PixelFormat { depth, components: Components::Rgb };
            let back = deinterleave(&interleave(&image, format), layout(5, 3, format)).unwrap();
            for (a, b) in back.planes().iter().zip(image.planes()) {
                for (x, y) in a.data().iter().zip(b.data()) {
                    assert!((x - y).abs() <= step / 2.0 + 1e-7, "{depth:?}: {x} vs {y}");
                }
            }
        }
    }

    #[test]
    fn buffer_row_zero_is_the_bottom_row() {
        let image = ramp(1);
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Alpha };
        let buffer = interleave(&image, format);
        let first = f32::from_ne_bytes(buffer[..4].try_into().unwrap());
        assert_eq!(first, image.plane(0).get(0, 2));
    }

    #[test]
    fn negative_row_stride_reads_top_down_buffers() {
        let image = ramp(4);
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };
        let bottom_up = interleave(&image, format);
        let row_len = 5 * format.pixel_bytes();
        // Reverse the row order: the bottom row now sits last in memory.
        let top_down: Vec<u8> = bottom_up.chunks(row_len).rev().flatten().copied().collect();
        let layout = BufferLayout {
            bottom_row_offset: 2 * row_len,
            row_bytes: -(row_len as isize),
            ..layout(5, 3, format)
        };
        assert_eq!(deinterleave(&top_down, layout).unwrap(), image);
    }

    #[test]
    fn channel_mapping_pads_and_replicates() {
        let grey = Image::from_fn(1, 1, 1, |_, _, _| 0.5);
        let rgba = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };
        let back = deinterleave(&interleave(&grey, rgba), layout(1, 1, rgba)).unwrap();
        let samples: Vec<f32> = back.planes().iter().map(|p| p.get(0, 0)).collect();
        assert_eq!(samples, vec![0.5, 0.5, 0.5, 1.0]);

        let disparity = Image::from_fn(1, 1, 2, |c, _, _| [3.0, -1.0][c]);
        let back = deinterleave(&interleave(&disparity, rgba), layout(1, 1, rgba)).unwrap();
        let samples: Vec<f32> = back.planes().iter().map(|p| p.get(0, 0)).collect();
        assert_eq!(samples, vec![3.0, -1.0, 0.0, 1.0]);
    }

    #[test]
    fn conform_keeps_colour_and_adds_or_drops_alpha() {
        let rgba = ramp(4);
        let rgb = conform(rgba.clone(), Components::Rgb);
        assert_eq!(rgb.planes(), &rgba.planes()[..3]);
        let back = conform(rgb, Components::Rgba);
        assert_eq!(&back.planes()[..3], &rgba.planes()[..3]);
        assert!(back.plane(3).data().iter().all(|a| *a == 1.0));
        let grey = conform(rgba.clone(), Components::Alpha);
        assert_eq!(grey.planes(), &rgba.planes()[..1]);
    }

    #[test]
    fn short_buffers_are_an_error_not_a_panic() {
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };
        assert!(deinterleave(&[0u8; 10], layout(5, 3, format)).is_err());
        let upside = BufferLayout { row_bytes: -80, ..layout(5, 3, format) };
        assert!(deinterleave(&[0u8; 240], upside).is_err());
    }
}
