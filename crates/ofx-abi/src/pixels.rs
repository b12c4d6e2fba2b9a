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
//! Samples are converted a run of one row at a time: the depth and the components are matched
//! once per run, and each run's loop is compiled for its depth and pixel size (`f32` runs are
//! strided copies). Rows are converted in parallel on the caller's rayon pool, into planes and
//! buffers the caller may keep from frame to frame ([`read_window_into`], [`write_image`]).
//! Single samples are encoded the same way ([`BitDepth::encode`], [`BitDepth::decode`]). How the
//! channels of a *graph image* map onto components is the host's rule ([`interleave`],
//! [`conform`]); the plugin writes its own kinds of output (backward maps, disparity planes)
//! with its own mapping, run by run through [`write_rows`].

use half::f16;
use interaxial_core::{Image, Plane};
use rayon::prelude::*;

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
            Self::Byte => U8::store(value, out),
            Self::Short => U16::store(value, out),
            Self::Half => F16::store(value, out),
            Self::Float => F32::store(value, out),
        }
    }

    /// The sample at the start of `bytes` (integer depths as 0‥1).
    pub fn decode(self, bytes: &[u8]) -> f32 {
        match self {
            Self::Byte => U8::load(bytes),
            Self::Short => U16::load(bytes),
            Self::Half => F16::load(bytes),
            Self::Float => F32::load(bytes),
        }
    }
}

/// How samples of one depth are stored: the row loops are generic over it, so each is
/// compiled for its depth.
trait Sample {
    /// Bytes per sample.
    const BYTES: usize;
    /// The sample at the start of `bytes`.
    fn load(bytes: &[u8]) -> f32;
    /// Writes `value` at the start of `out`.
    fn store(value: f32, out: &mut [u8]);
}

/// [`BitDepth::Byte`].
struct U8;
/// [`BitDepth::Short`].
struct U16;
/// [`BitDepth::Half`].
struct F16;
/// [`BitDepth::Float`].
struct F32;

impl Sample for U8 {
    const BYTES: usize = 1;
    #[inline(always)]
    fn load(bytes: &[u8]) -> f32 {
        f32::from(bytes[0]) / 255.0
    }
    #[inline(always)]
    fn store(value: f32, out: &mut [u8]) {
        out[0] = (value.clamp(0.0, 1.0) * 255.0).round() as u8;
    }
}

impl Sample for U16 {
    const BYTES: usize = 2;
    #[inline(always)]
    fn load(bytes: &[u8]) -> f32 {
        f32::from(u16::from_ne_bytes([bytes[0], bytes[1]])) / 65535.0
    }
    #[inline(always)]
    fn store(value: f32, out: &mut [u8]) {
        let level = (value.clamp(0.0, 1.0) * 65535.0).round() as u16;
        out[..2].copy_from_slice(&level.to_ne_bytes());
    }
}

impl Sample for F16 {
    const BYTES: usize = 2;
    #[inline(always)]
    fn load(bytes: &[u8]) -> f32 {
        f16::from_ne_bytes([bytes[0], bytes[1]]).to_f32()
    }
    #[inline(always)]
    fn store(value: f32, out: &mut [u8]) {
        out[..2].copy_from_slice(&f16::from_f32(value).to_ne_bytes());
    }
}

impl Sample for F32 {
    const BYTES: usize = 4;
    #[inline(always)]
    fn load(bytes: &[u8]) -> f32 {
        f32::from_ne_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])
    }
    #[inline(always)]
    fn store(value: f32, out: &mut [u8]) {
        out[..4].copy_from_slice(&value.to_ne_bytes());
    }
}

/// Calls `$kernel::<S, N>(args)` for the sample type `S` and the components per pixel `N` of
/// `$format`: the one match on the format for a run of samples.
macro_rules! per_format {
    ($format:expr, $kernel:ident($($arg:expr),* $(,)?)) => {
        match $format.depth {
            BitDepth::Byte => per_format!(@components U8, $format, $kernel($($arg),*)),
            BitDepth::Short => per_format!(@components U16, $format, $kernel($($arg),*)),
            BitDepth::Half => per_format!(@components F16, $format, $kernel($($arg),*)),
            BitDepth::Float => per_format!(@components F32, $format, $kernel($($arg),*)),
        }
    };
    (@components $sample:ty, $format:expr, $kernel:ident($($arg:expr),*)) => {
        match $format.components {
            Components::Alpha => $kernel::<$sample, 1>($($arg),*),
            Components::Xy => $kernel::<$sample, 2>($($arg),*),
            Components::Rgb => $kernel::<$sample, 3>($($arg),*),
            Components::Rgba => $kernel::<$sample, 4>($($arg),*),
        }
    };
}

/// Component `component` (below `N`) of consecutive pixels of `N` samples of type `S`,
/// mapped, into `out` (as many pixels as both hold).
#[inline(always)]
fn load_run<S: Sample, const N: usize>(
    pixels: &[u8],
    component: usize,
    out: &mut [f32],
    map: impl Fn(f32) -> f32,
) {
    assert!(component < N, "component {component} of {N}");
    let at = component * S::BYTES;
    for (value, pixel) in out.iter_mut().zip(pixels.chunks_exact(N * S::BYTES)) {
        *value = map(S::load(&pixel[at..at + S::BYTES]));
    }
}

/// `map(value)` for each of `values` as component `component` (below `N`) of consecutive
/// pixels (as many as both hold).
#[inline(always)]
fn store_run<S: Sample, const N: usize>(
    pixels: &mut [u8],
    component: usize,
    values: &[f32],
    map: impl Fn(f32) -> f32,
) {
    assert!(component < N, "component {component} of {N}");
    let at = component * S::BYTES;
    for (pixel, value) in pixels.chunks_exact_mut(N * S::BYTES).zip(values) {
        S::store(map(*value), &mut pixel[at..at + S::BYTES]);
    }
}

/// `value` as component `component` (below `N`) of every pixel of `pixels`.
#[inline(always)]
fn fill_run<S: Sample, const N: usize>(pixels: &mut [u8], component: usize, value: f32) {
    assert!(component < N, "component {component} of {N}");
    let mut sample = [0u8; 4];
    S::store(value, &mut sample);
    let at = component * S::BYTES;
    for pixel in pixels.chunks_exact_mut(N * S::BYTES) {
        pixel[at..at + S::BYTES].copy_from_slice(&sample[..S::BYTES]);
    }
}

/// Every component of consecutive pixels of `N` samples of type `S` into samples
/// `span` of `out[c]`, mapped (a whole pixel at a time: each pixel's bytes read once).
#[inline(always)]
fn deinterleave_run<S: Sample, const N: usize>(
    pixels: &[u8],
    out: &mut [&mut [f32]],
    span: std::ops::Range<usize>,
    map: impl Fn(f32) -> f32,
) {
    let out: &mut [&mut [f32]; N] = out.try_into().expect("one row per component");
    let count = span.len().min(pixels.len() / (N * S::BYTES));
    let mut out = out.each_mut().map(|row| &mut row[span.start..span.start + count]);
    for (x, pixel) in pixels.chunks_exact(N * S::BYTES).take(count).enumerate() {
        for (c, row) in out.iter_mut().enumerate() {
            row[x] = map(S::load(&pixel[c * S::BYTES..(c + 1) * S::BYTES]));
        }
    }
}

/// Every component of consecutive pixels of `N` samples of type `S` from `rows[c]` (a whole
/// pixel at a time: each pixel's bytes written once), as many pixels as all hold.
#[inline(always)]
fn interleave_run<S: Sample, const N: usize>(pixels: &mut [u8], rows: &[&[f32]]) {
    let rows: &[&[f32]; N] = rows.try_into().expect("one row per component");
    let count = rows.iter().map(|row| row.len()).fold(pixels.len() / (N * S::BYTES), usize::min);
    let rows = rows.map(|row| &row[..count]);
    for (x, pixel) in pixels.chunks_exact_mut(N * S::BYTES).take(count).enumerate() {
        for (c, row) in rows.iter().enumerate() {
            S::store(row[x], &mut pixel[c * S::BYTES..(c + 1) * S::BYTES]);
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

/// The rows of an interleaved image, row 0 the bottom one. `Sync`, so that rows are read in
/// parallel.
pub trait Rows: Sync {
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
    /// Every row, writable at once (row 0 first; rows never overlap), so that rows are written
    /// in parallel.
    fn rows_mut(&mut self) -> Vec<&mut [u8]>;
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

/// Runs `fill(y, rows)` for every row `y` of `planes` (all of one size) in parallel, `rows`
/// holding row `y` of each plane.
fn par_plane_rows(planes: &mut [Plane], fill: impl Fn(usize, &mut [&mut [f32]]) + Sync) {
    let Some((width, height)) = planes.first().map(Plane::size) else { return };
    if width == 0 {
        return;
    }
    let mut rows: Vec<Vec<&mut [f32]>> = (0..height).map(|_| Vec::with_capacity(planes.len())).collect();
    for plane in planes.iter_mut() {
        for (row, samples) in rows.iter_mut().zip(plane.data_mut().chunks_exact_mut(width)) {
            row.push(samples);
        }
    }
    rows.into_par_iter().enumerate().for_each(|(y, mut row)| fill(y, &mut row));
}

/// Fills `planes` (resized to `window`) top-down: every component, one plane each
/// (`component` = `None`), or component `component` into the one plane, mapped by `map`;
/// samples outside the image are `outside` (not mapped).
fn read_components(
    rows: &(impl Rows + ?Sized),
    window: Window,
    component: Option<usize>,
    outside: f32,
    map: impl Fn(f32) -> f32 + Copy + Sync,
    planes: &mut [Plane],
) {
    let Window { x: left, bottom, width, height } = window;
    for plane in planes.iter_mut() {
        plane.reshape(width, height);
    }
    let format = rows.format();
    let pixel_bytes = format.pixel_bytes();
    // The window's columns inside the image: `first..last` (window coordinates).
    let first = usize::try_from(-left).unwrap_or(0).min(width);
    let last = usize::try_from(rows.width() as isize - left).unwrap_or(0).clamp(first, width);
    par_plane_rows(planes, |y, out| {
        let row = bottom + (height - 1 - y) as isize;
        let Some(row) = usize::try_from(row).ok().filter(|row| *row < rows.height()) else {
            out.iter_mut().for_each(|samples| samples.fill(outside));
            return;
        };
        for samples in out.iter_mut() {
            samples[..first].fill(outside);
            samples[last..].fill(outside);
        }
        if first == last {
            return;
        }
        // Window column `first` is image column `left + first`.
        let bytes = &rows.row(row)[(left + first as isize) as usize * pixel_bytes..];
        match component {
            None => per_format!(format, deinterleave_run(bytes, out, first..last, map)),
            Some(component) => {
                per_format!(format, load_run(bytes, component, &mut out[0][first..last], map))
            }
        }
    });
}

/// The pixels of `window` into `image` (resized, its planes kept): a planar top-down image,
/// one plane per component; samples outside the image are `outside`.
pub fn read_window_into(rows: &(impl Rows + ?Sized), window: Window, outside: f32, image: &mut Image) {
    let count = rows.format().components.count();
    image.reshape(window.width, window.height, count);
    read_components(rows, window, None, outside, |value| value, image.planes_mut());
}

/// Component `component` (below the format's count) of the pixels of `window` into `plane`
/// (resized, its buffer kept), top-down, each sample `map`ped; samples outside the image are
/// `outside`.
pub fn read_component_into(
    rows: &(impl Rows + ?Sized),
    window: Window,
    component: usize,
    outside: f32,
    map: impl Fn(f32) -> f32 + Copy + Sync,
    plane: &mut Plane,
) {
    read_components(rows, window, Some(component), outside, map, std::slice::from_mut(plane));
}

/// The pixels of `window` as a planar top-down image, one plane per component; samples outside
/// the image are `outside`.
pub fn read_window(rows: &(impl Rows + ?Sized), window: Window, outside: f32) -> Image {
    let mut image = Image::zeros(0, 0, 0);
    read_window_into(rows, window, outside, &mut image);
    image
}

/// The whole image as planar top-down `f32`.
pub fn to_image(rows: &(impl Rows + ?Sized)) -> Image {
    read_window(rows, whole(rows), 0.0)
}

/// The window covering every pixel of `rows`.
fn whole(rows: &(impl Rows + ?Sized)) -> Window {
    Window { x: 0, bottom: 0, width: rows.width(), height: rows.height() }
}

/// One row of interleaved pixels being written, a run of one component at a time.
#[derive(Debug)]
pub struct RowWriter<'a> {
    bytes: &'a mut [u8],
    format: PixelFormat,
}

impl RowWriter<'_> {
    /// Pixels in the row.
    pub fn width(&self) -> usize {
        self.bytes.len() / self.format.pixel_bytes()
    }

    /// The bytes of pixels `x..x + count`.
    fn pixels(&mut self, x: usize, count: usize) -> &mut [u8] {
        let pixel_bytes = self.format.pixel_bytes();
        &mut self.bytes[x * pixel_bytes..(x + count) * pixel_bytes]
    }

    /// Component `component` of pixels `x..x + values.len()`: `map(value)` for each value.
    pub fn put(&mut self, component: usize, x: usize, values: &[f32], map: impl Fn(f32) -> f32) {
        let format = self.format;
        let pixels = self.pixels(x, values.len());
        per_format!(format, store_run(pixels, component, values, map));
    }

    /// Every component of pixels `x..`, component `c` from `rows[c]` (one row per component;
    /// as many pixels as all rows hold).
    pub fn put_pixels(&mut self, x: usize, rows: &[&[f32]]) {
        let format = self.format;
        let pixels = &mut self.bytes[x * format.pixel_bytes()..];
        per_format!(format, interleave_run(pixels, rows));
    }

    /// Component `component` of pixels `x..x + count`: `value`.
    pub fn fill(&mut self, component: usize, x: usize, count: usize, value: f32) {
        let format = self.format;
        let pixels = self.pixels(x, count);
        per_format!(format, fill_run(pixels, component, value));
    }
}

/// Writes every row of `rows` in parallel: `write(row, writer)`, row 0 the bottom one.
pub fn write_rows(rows: &mut (impl RowsMut + ?Sized), write: impl Fn(usize, &mut RowWriter<'_>) + Sync) {
    let format = rows.format();
    rows.rows_mut()
        .into_par_iter()
        .enumerate()
        .for_each(|(row, bytes)| write(row, &mut RowWriter { bytes, format }));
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

    /// Checks that every row lies inside `len` bytes (rows start at a linear offset, so the
    /// first and the last one tell) and that rows do not overlap.
    fn check(&self, len: usize) -> Result<(), LayoutError> {
        let last = self.height.saturating_sub(1);
        let fits = self.row_start(0, len).is_some() && self.row_start(last, len).is_some();
        let apart = self.height < 2 || self.row_bytes.unsigned_abs() >= self.row_len();
        let error = LayoutError {
            len,
            width: self.width,
            height: self.height,
            pixel_bytes: self.format.pixel_bytes(),
            row_bytes: self.row_bytes,
        };
        if fits && apart { Ok(()) } else { Err(error) }
    }
}

/// Why a buffer does not hold its layout's rows (too short, or rows that overlap).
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
    /// Checks that every row of `layout` lies inside `data`, rows apart.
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

impl<D: AsRef<[u8]> + Sync> Rows for PixelBuffer<D> {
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

impl<D: AsRef<[u8]> + AsMut<[u8]> + Sync> RowsMut for PixelBuffer<D> {
    fn rows_mut(&mut self) -> Vec<&mut [u8]> {
        let BufferLayout { row_bytes, height, .. } = self.layout;
        let row_len = self.layout.row_len();
        if height == 0 || row_len == 0 {
            return (0..height).map(|_| <&mut [u8]>::default()).collect();
        }
        // The lowest row in memory, then one row every |stride| bytes (checked: apart).
        let lowest = if row_bytes < 0 { height - 1 } else { 0 };
        let start = self.row_range(lowest).start;
        let stride = row_bytes.unsigned_abs().max(row_len);
        let mut rows: Vec<&mut [u8]> = self.data.as_mut()[start..]
            .chunks_mut(stride)
            .take(height)
            .map(|chunk| &mut chunk[..row_len])
            .collect();
        if row_bytes < 0 {
            rows.reverse();
        }
        rows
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

/// Writes a graph image into `rows` (rows and columns beyond either's size are left out), by
/// the channel rules of [`source_channels`] (grey replicated, missing colour 0, missing alpha
/// 1); rows in parallel.
pub fn write_image(image: &Image, rows: &mut (impl RowsMut + ?Sized)) {
    let (width, height) = image.size();
    let sources = source_channels(image.channels(), rows.format().components);
    // The constants' rows, so that every component has a row to read.
    let constants: Vec<(f32, Vec<f32>)> = sources
        .iter()
        .filter_map(|source| source.err())
        .map(|constant| (constant, vec![constant; width]))
        .collect();
    let constant = |value: f32| constants.iter().find(|(known, _)| known.to_bits() == value.to_bits());
    write_rows(rows, |row, out| {
        if row >= height {
            return;
        }
        let y = height - 1 - row;
        let sources: Vec<&[f32]> = sources
            .iter()
            .map(|source| match source {
                Ok(channel) => image.plane(*channel).row(y),
                Err(value) => constant(*value).map_or(&[][..], |(_, row)| row),
            })
            .collect();
        out.put_pixels(0, &sources);
    });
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

/// [`deinterleave`] into `image` (resized, its planes kept).
pub fn deinterleave_into(buffer: &[u8], layout: BufferLayout, image: &mut Image) -> Result<(), LayoutError> {
    let rows = PixelBuffer::new(buffer, layout)?;
    read_window_into(&rows, whole(&rows), 0.0, image);
    Ok(())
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

    /// The per-sample conversions the row ones replaced, kept as the reference they must equal
    /// bit for bit.
    mod per_sample {
        use super::*;

        pub fn read_window(rows: &PixelBuffer<&[u8]>, window: Window, outside: f32) -> Image {
            let Window { x: left, bottom, width, height } = window;
            Image::from_fn(width, height, rows.format().components.count(), |c, x, y| {
                let row = bottom + (height - 1 - y) as isize;
                sample(rows, left + x as isize, row, c).unwrap_or(outside)
            })
        }

        pub fn write_image(image: &Image, buffer: &mut [u8], layout: BufferLayout) {
            let (width, height) = image.size();
            let format = layout.format;
            let sources = source_channels(image.channels(), format.components);
            for row in 0..height.min(layout.height) {
                let y = height - 1 - row;
                let start = (layout.bottom_row_offset as isize + row as isize * layout.row_bytes) as usize;
                for x in 0..width.min(layout.width) {
                    for (component, source) in sources.iter().enumerate() {
                        let value = match source {
                            Ok(channel) => image.plane(*channel).get(x, y),
                            Err(constant) => *constant,
                        };
                        let at = start + (x * format.components.count() + component) * format.depth.bytes();
                        format.depth.encode(value, &mut buffer[at..]);
                    }
                }
            }
        }
    }

    const ALL_COMPONENTS: [Components; 4] =
        [Components::Rgba, Components::Rgb, Components::Alpha, Components::Xy];

    /// Samples of every kind a conversion meets: in range, exact in half, negative, above 1,
    /// NaN, infinite, and levels' midpoints (rounding).
    fn awkward(channels: usize, width: usize, height: usize) -> Image {
        Image::from_fn(width, height, channels, |c, x, y| match (c * 31 + x * 7 + y * 13) % 11 {
            0 => f32::NAN,
            1 => -0.25,
            2 => 1.75,
            3 => f32::INFINITY,
            4 => 0.5 / 255.0 + 3.0 / 255.0,
            5 => -0.0,
            n => (n as f32 * 0.1371 + x as f32 * 0.013 + y as f32 * 0.021) % 1.0,
        })
    }

    fn bits(image: &Image) -> Vec<Vec<u32>> {
        image.planes().iter().map(|plane| plane.data().iter().map(|v| v.to_bits()).collect()).collect()
    }

    /// Every depth and components, both row orders, windows inside, across and beyond the
    /// image, and images of 1 to 4 channels: the row conversions equal the per-sample ones.
    #[test]
    fn row_conversions_equal_the_per_sample_ones() {
        let (width, height) = (13, 7);
        for depth in BitDepth::ALL {
            for components in ALL_COMPONENTS {
                let format = PixelFormat { depth, components };
                for top_down in [false, true] {
                    let layout = BufferLayout::packed(width, height, format, top_down);
                    for channels in 1..=4 {
                        let what =
                            format!("{depth:?} {components:?} top-down {top_down}, {channels} channels");
                        let image = awkward(channels, width, height);
                        let mut expected = vec![0u8; layout.packed_len()];
                        per_sample::write_image(&image, &mut expected, layout);
                        let mut written = vec![0u8; layout.packed_len()];
                        write_image(&image, &mut PixelBuffer::new(&mut written[..], layout).unwrap());
                        assert!(written == expected, "{what}: written bytes differ");
                        // A narrower, shorter image leaves the rest of the buffer as it was.
                        let small = awkward(channels, width - 3, height - 2);
                        let mut expected = vec![7u8; layout.packed_len()];
                        per_sample::write_image(&small, &mut expected, layout);
                        let mut written = vec![7u8; layout.packed_len()];
                        write_image(&small, &mut PixelBuffer::new(&mut written[..], layout).unwrap());
                        assert!(written == expected, "{what}: a smaller image's bytes differ");
                    }
                    let bytes = interleave(&awkward(components.count(), width, height), format);
                    let rows =
                        PixelBuffer::new(&bytes[..], BufferLayout::packed(width, height, format, false));
                    let rows = rows.unwrap();
                    let mut kept = Image::zeros(2, 2, 1);
                    for window in [
                        Window { x: 0, bottom: 0, width, height },
                        Window { x: -3, bottom: -2, width: width + 5, height: height + 4 },
                        Window { x: 4, bottom: 3, width: 6, height: 2 },
                        Window { x: 20, bottom: 0, width: 3, height: 2 },
                        Window { x: -9, bottom: 9, width: 4, height: 3 },
                        Window { x: 2, bottom: 1, width: 0, height: 3 },
                    ] {
                        let what = format!("{depth:?} {components:?} {window:?}");
                        let expected = per_sample::read_window(&rows, window, f32::NAN);
                        assert!(bits(&read_window(&rows, window, f32::NAN)) == bits(&expected), "{what}");
                        read_window_into(&rows, window, -2.0, &mut kept);
                        let expected = per_sample::read_window(&rows, window, -2.0);
                        assert!(bits(&kept) == bits(&expected), "{what}: into kept planes");
                        let last = components.count() - 1;
                        let mut plane = Plane::zeros(1, 1);
                        read_component_into(&rows, window, last, f32::NAN, |v| v * 2.5 - 1.0, &mut plane);
                        let mapped = Plane::from_fn(window.width, window.height, |x, y| {
                            let value = expected.plane(last).get(x, y);
                            if value == -2.0 { f32::NAN } else { value * 2.5 - 1.0 }
                        });
                        let plane_bits =
                            |plane: &Plane| plane.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                        assert!(plane_bits(&plane) == plane_bits(&mapped), "{what}: one component, mapped");
                    }
                }
            }
        }
    }

    #[test]
    fn rows_written_in_parallel_are_the_layouts_rows() {
        let format = PixelFormat { depth: BitDepth::Short, components: Components::Rgb };
        // Rows 10 bytes apart with 4 bytes of padding, bottom row last in memory.
        let layout = BufferLayout { bottom_row_offset: 20, row_bytes: -10, width: 1, height: 3, format };
        let mut data = [0u8; 26];
        let mut rows = PixelBuffer::new(&mut data[..], layout).unwrap();
        write_rows(&mut rows, |row, out| out.fill(0, 0, 1, row as f32 / 2.0));
        let level = |at: usize| u16::from_ne_bytes([data[at], data[at + 1]]);
        assert_eq!((level(20), level(10), level(0)), (0, 32768, 65535));
        assert!(data[2..10].iter().chain(&data[22..]).all(|byte| *byte == 0), "padding untouched");
    }

    #[test]
    fn overlapping_rows_are_an_error() {
        let format = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };
        let overlapping = BufferLayout { row_bytes: 40, ..BufferLayout::packed(5, 3, format, false) };
        assert!(PixelBuffer::new(&[0u8; 240][..], overlapping).is_err(), "rows 40 bytes apart hold 80");
        let one_row = BufferLayout { row_bytes: 0, ..BufferLayout::packed(5, 1, format, false) };
        assert!(PixelBuffer::new(&[0u8; 80][..], one_row).is_ok(), "a single row has no stride to keep");
    }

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
