//! OpenFX pixels and the core's images: one conversion for both sides of the ABI, the plugin
//! (reading its inputs, writing its output) and the host adapter (feeding clips, reading the
//! output back).
//!
//! OpenFX images are interleaved (`RGBA RGBA …`), of one of four depths ([`BitDepth`]), with
//! their origin at the bottom-left: row 0 is the image's *bottom* row, and the stride from one
//! row to the next may be negative. Core images are planar `f32` and top-down. Everything here
//! is safe code over rows of bytes ([`Rows`]): a [`PixelBuffer`] checks bytes against their
//! [`BufferLayout`] once; the plugin's host images give their rows from the host's memory.
//!
//! Samples are encoded one way everywhere ([`BitDepth::encode`], [`BitDepth::decode`]). How the
//! channels of a *graph image* map onto components is the host's rule ([`interleave`],
//! [`conform`]); the plugin writes its own kinds of output (backward maps, disparity planes)
//! with its own mapping, sample by sample through [`RowsMut`].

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

    /// Writes `value` as one sample at the start of `out` (integer depths clamp to 0‥1 and
    /// round to the nearest level).
    pub fn encode(self, value: f32, out: &mut [u8]) {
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

    /// The sample at the start of `bytes` (integer depths as 0‥1).
    pub fn decode(self, bytes: &[u8]) -> f32 {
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
    /// Two channels, x and y: the Nuke extension's stereo disparity and motion vector planes
    /// (read from hosts, never offered in negotiation, so not in [`Components::ALL`]).
    Xy,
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
            Self::Xy => "uk.co.thefoundry.OfxImageComponentStereoDisparity",
        }
    }

    /// Parses an OFX components string.
    pub fn from_ofx_name(name: &str) -> Option<Self> {
        const MOTION_VECTORS: &str = "uk.co.thefoundry.OfxImageComponentMotionVectors";
        match name {
            MOTION_VECTORS => Some(Self::Xy),
            _ => Self::ALL.into_iter().chain([Self::Xy]).find(|c| c.ofx_name() == name),
        }
    }

    /// Samples per pixel.
    pub fn count(self) -> usize {
        match self {
            Self::Rgba => 4,
            Self::Rgb => 3,
            Self::Alpha => 1,
            Self::Xy => 2,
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

/// The rows of an interleaved image, row 0 the bottom one.
pub trait Rows {
    /// Depth and components.
    fn format(&self) -> PixelFormat;
    /// Pixels per row.
    fn width(&self) -> usize;
    /// Number of rows.
    fn height(&self) -> usize;
    /// The bytes of row `row` (`row < height`), `width × pixel_bytes` long.
    fn row(&self, row: usize) -> &[u8];
}

/// Rows that can be written.
pub trait RowsMut: Rows {
    /// The bytes of row `row`, writable.
    fn row_mut(&mut self, row: usize) -> &mut [u8];
}

/// Sample `channel` of pixel `x` of row `row` (buffer coordinates, row 0 at the bottom), or
/// `None` outside the image.
pub fn sample(rows: &(impl Rows + ?Sized), x: isize, row: isize, channel: usize) -> Option<f32> {
    let (x, row) = (usize::try_from(x).ok()?, usize::try_from(row).ok()?);
    let format = rows.format();
    if x >= rows.width() || row >= rows.height() || channel >= format.components.count() {
        return None;
    }
    let start = (x * format.components.count() + channel) * format.depth.bytes();
    Some(format.depth.decode(&rows.row(row)[start..]))
}

/// Writes sample `channel` of pixel `x` of row `row` (inside the image).
pub fn set_sample(rows: &mut (impl RowsMut + ?Sized), x: usize, row: usize, channel: usize, value: f32) {
    let format = rows.format();
    let start = (x * format.components.count() + channel) * format.depth.bytes();
    format.depth.encode(value, &mut rows.row_mut(row)[start..]);
}

/// A rectangle of pixels in buffer coordinates: `x` the left column, `bottom` the bottom row
/// (either may lie outside the image).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Left column.
    pub x: isize,
    /// Bottom row.
    pub bottom: isize,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

/// The pixels of `window` as a planar top-down image, one plane per component; samples outside
/// the image are `outside`.
pub fn read_window(rows: &(impl Rows + ?Sized), window: Window, outside: f32) -> Image {
    let Window { x: left, bottom, width, height } = window;
    Image::from_fn(width, height, rows.format().components.count(), |c, x, y| {
        let row = bottom + (height - 1 - y) as isize;
        sample(rows, left + x as isize, row, c).unwrap_or(outside)
    })
}

/// The whole image as planar top-down `f32`.
pub fn to_image(rows: &(impl Rows + ?Sized)) -> Image {
    read_window(rows, Window { x: 0, bottom: 0, width: rows.width(), height: rows.height() }, 0.0)
}

/// Where the rows of an interleaved buffer lie in a byte slice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

impl BufferLayout {
    /// Tightly packed rows, bottom row first in memory (`top_down`: last, with a negative stride).
    pub fn packed(width: usize, height: usize, format: PixelFormat, top_down: bool) -> Self {
        let row_len = width * format.pixel_bytes();
        let (bottom_row_offset, row_bytes) = if top_down {
            (row_len * height.saturating_sub(1), -(row_len as isize))
        } else {
            (0, row_len as isize)
        };
        Self { bottom_row_offset, row_bytes, width, height, format }
    }

    /// Bytes a slice needs for [`BufferLayout::packed`] rows.
    pub fn packed_len(&self) -> usize {
        self.width * self.height * self.format.pixel_bytes()
    }

    fn row_len(&self) -> usize {
        self.width * self.format.pixel_bytes()
    }

    fn row_start(&self, row: usize, len: usize) -> Option<usize> {
        let offset =
            (self.bottom_row_offset as isize).checked_add(self.row_bytes.checked_mul(row as isize)?)?;
        let start = usize::try_from(offset).ok()?;
        (start.checked_add(self.row_len())? <= len).then_some(start)
    }

    fn check(&self, len: usize) -> Result<(), LayoutError> {
        let fits = (0..self.height).all(|row| self.row_start(row, len).is_some());
        let error = LayoutError {
            len,
            width: self.width,
            height: self.height,
            pixel_bytes: self.format.pixel_bytes(),
            row_bytes: self.row_bytes,
        };
        if fits { Ok(()) } else { Err(error) }
    }
}

/// Why a buffer does not hold its layout's rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LayoutError {
    len: usize,
    width: usize,
    height: usize,
    pixel_bytes: usize,
    row_bytes: isize,
}

impl std::fmt::Display for LayoutError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Self { len, width, height, pixel_bytes, row_bytes } = self;
        write!(
            f,
            "pixel buffer of {len} bytes cannot hold {width}x{height} pixels of {pixel_bytes} bytes with row stride {row_bytes}"
        )
    }
}

impl std::error::Error for LayoutError {}

/// Bytes (a slice, a mutable slice, a vector) checked to hold every row of their layout.
#[derive(Debug, Clone, Copy)]
pub struct PixelBuffer<D> {
    data: D,
    layout: BufferLayout,
}

impl<D: AsRef<[u8]>> PixelBuffer<D> {
    /// Checks that every row of `layout` lies inside `data`.
    pub fn new(data: D, layout: BufferLayout) -> Result<Self, LayoutError> {
        layout.check(data.as_ref().len())?;
        Ok(Self { data, layout })
    }

    fn row_range(&self, row: usize) -> std::ops::Range<usize> {
        let start =
            self.layout.row_start(row, self.data.as_ref().len()).expect("rows were checked against the data");
        start..start + self.layout.row_len()
    }
}

impl<D: AsRef<[u8]>> Rows for PixelBuffer<D> {
    fn format(&self) -> PixelFormat {
        self.layout.format
    }
    fn width(&self) -> usize {
        self.layout.width
    }
    fn height(&self) -> usize {
        self.layout.height
    }
    fn row(&self, row: usize) -> &[u8] {
        &self.data.as_ref()[self.row_range(row)]
    }
}

impl<D: AsRef<[u8]> + AsMut<[u8]>> RowsMut for PixelBuffer<D> {
    fn row_mut(&mut self, row: usize) -> &mut [u8] {
        let range = self.row_range(row);
        &mut self.data.as_mut()[range]
    }
}

/// Which core channel feeds each OFX component (`Err`: the constant given).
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
        Components::Xy => vec![colour(0), colour(1)],
    }
}

/// Writes a graph image into `rows` of the same size, by the channel rules of
/// [`source_channels`] (grey replicated, missing colour 0, missing alpha 1).
pub fn write_image(image: &Image, rows: &mut (impl RowsMut + ?Sized)) {
    let (width, height) = image.size();
    let format = rows.format();
    let sources = source_channels(image.channels(), format.components);
    for row in 0..height.min(rows.height()) {
        let y = height - 1 - row;
        let samples = rows.row_mut(row);
        for (x, pixel) in samples.chunks_exact_mut(format.pixel_bytes()).take(width).enumerate() {
            for (component, source) in sources.iter().enumerate() {
                let value = match source {
                    Ok(channel) => image.plane(*channel).get(x, y),
                    Err(constant) => *constant,
                };
                format.depth.encode(value, &mut pixel[component * format.depth.bytes()..]);
            }
        }
    }
}

/// An image as a tightly packed bottom-up interleaved buffer (see [`write_image`]).
pub fn interleave(image: &Image, format: PixelFormat) -> Vec<u8> {
    let (width, height) = image.size();
    let layout = BufferLayout::packed(width, height, format, false);
    let mut buffer = vec![0u8; layout.packed_len()];
    if let Ok(mut rows) = PixelBuffer::new(&mut buffer[..], layout) {
        write_image(image, &mut rows);
    }
    buffer
}

/// Planar top-down image from an interleaved bottom-up buffer, one plane per component.
pub fn deinterleave(buffer: &[u8], layout: BufferLayout) -> Result<Image, LayoutError> {
    Ok(to_image(&PixelBuffer::new(buffer, layout)?))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nuke_disparity_planes_read_as_two_channels() {
        for name in [
            "uk.co.thefoundry.OfxImageComponentStereoDisparity",
            "uk.co.thefoundry.OfxImageComponentMotionVectors",
        ] {
            assert_eq!(Components::from_ofx_name(name), Some(Components::Xy), "{name}");
        }
        assert!(!Components::ALL.contains(&Components::Xy), "never offered in negotiation");
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Xy };
        let xy = ramp(2);
        let buffer = interleave(&xy, format);
        let (width, height) = xy.size();
        assert_eq!(buffer.len(), width * height * 2 * 4);
        let back = deinterleave(&buffer, BufferLayout::packed(width, height, format, false)).unwrap();
        assert_eq!(back, xy);
    }

    fn ramp(channels: usize) -> Image {
        Image::from_fn(5, 3, channels, |c, x, y| (c * 15 + y * 5 + x) as f32 / 64.0)
    }

    fn layout(width: usize, height: usize, format: PixelFormat) -> BufferLayout {
        BufferLayout::packed(width, height, format, false)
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
    fn byte_and_short_quantise_to_their_step_and_clamp() {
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
        let mut bytes = [0u8; 4];
        BitDepth::Byte.encode(7.0, &mut bytes);
        assert_eq!(bytes[0], 255, "out-of-range values clamp");
        BitDepth::Float.encode(-0.25, &mut bytes);
        assert_eq!(BitDepth::Float.decode(&bytes), -0.25, "float keeps the value as is");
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
    fn negative_row_stride_reads_and_writes_top_down_buffers() {
        let image = ramp(4);
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };
        let bottom_up = interleave(&image, format);
        let row_len = 5 * format.pixel_bytes();
        // Reverse the row order: the bottom row now sits last in memory.
        let top_down: Vec<u8> = bottom_up.chunks(row_len).rev().flatten().copied().collect();
        let flipped = BufferLayout::packed(5, 3, format, true);
        assert_eq!(flipped.bottom_row_offset, 2 * row_len);
        assert_eq!(deinterleave(&top_down, flipped).unwrap(), image);
        let mut written = vec![0u8; flipped.packed_len()];
        write_image(&image, &mut PixelBuffer::new(&mut written[..], flipped).unwrap());
        assert_eq!(written, top_down);
    }

    #[test]
    fn windows_read_outside_samples_as_the_fill() {
        let image = ramp(1);
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Alpha };
        let buffer = interleave(&image, format);
        let rows = PixelBuffer::new(&buffer, layout(5, 3, format)).unwrap();
        // Columns 3‥6 of the two top rows: two inside, two to the right of the image.
        let window = read_window(&rows, Window { x: 3, bottom: 1, width: 4, height: 2 }, f32::NAN);
        assert_eq!(window.plane(0).get(0, 0), image.plane(0).get(3, 0));
        assert_eq!(window.plane(0).get(1, 1), image.plane(0).get(4, 1));
        assert!(window.plane(0).get(2, 0).is_nan() && window.plane(0).get(3, 1).is_nan());
        assert_eq!(sample(&rows, -1, 0, 0), None);
        assert_eq!(sample(&rows, 0, 0, 1), None, "an Alpha image has one channel");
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
