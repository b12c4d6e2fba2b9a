//! An EXR file held in memory with every part, channel and attribute, so that a pipeline can
//! read a few channels, replace or add some, and write the file back with everything else
//! bit for bit as it was.
//!
//! Channels are addressed by view and base name ([`ChannelInfo`]): the multi-view rules are in
//! [`crate::multiview`]. Samples come out as [`Plane`]s on the *display window* grid: pixels of
//! the display window outside a channel's data window read as `fill` (0 for colour, NaN for
//! maps), data outside the display window is not part of the plane.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use exr::compression::Compression as ExrCompression;
use exr::image::{AnyChannel, AnyChannels, FlatImage, FlatSamples, Layer};
use exr::meta::attribute::Text;
use exr::prelude::Vec2;
use exr::prelude::f16;
use interaxial_core::{Image, Plane};

use crate::atomic::write_atomically;
use crate::error::{IoError, Result};
use crate::exr_guard::decode_exr;
use crate::multiview::{self, ViewOf};

/// A rectangle of pixels in EXR's global pixel space (`x` right, `y` down).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Left column.
    pub x: i32,
    /// Top row.
    pub y: i32,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl Window {
    /// A window at the origin.
    pub fn from_size(width: usize, height: usize) -> Self {
        Self { x: 0, y: 0, width, height }
    }

    fn from_exr(bounds: exr::meta::attribute::IntegerBounds) -> Self {
        Self {
            x: bounds.position.x(),
            y: bounds.position.y(),
            width: bounds.size.x(),
            height: bounds.size.y(),
        }
    }

    pub(crate) fn to_exr(self) -> exr::meta::attribute::IntegerBounds {
        exr::meta::attribute::IntegerBounds::new((self.x, self.y), (self.width, self.height))
    }

    /// Whether `other` lies entirely inside this window.
    pub fn contains(&self, other: &Window) -> bool {
        let (x0, y0) = (i64::from(self.x), i64::from(self.y));
        let (ox, oy) = (i64::from(other.x), i64::from(other.y));
        ox >= x0
            && oy >= y0
            && ox + other.width as i64 <= x0 + self.width as i64
            && oy + other.height as i64 <= y0 + self.height as i64
    }
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{} at ({}, {})", self.width, self.height, self.x, self.y)
    }
}

/// How a channel stores its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleType {
    /// 16-bit float (`half`): colour, and most compositing data.
    F16,
    /// 32-bit float: disparity, backward maps, depth.
    F32,
    /// 32-bit unsigned integer (object ids). Read as `f32` (exact up to 2^24); written by
    /// rounding and clamping to `[0, u32::MAX]`, NaN as 0.
    U32,
}

impl SampleType {
    fn of(samples: &FlatSamples) -> Self {
        match samples {
            FlatSamples::F16(_) => Self::F16,
            FlatSamples::F32(_) => Self::F32,
            FlatSamples::U32(_) => Self::U32,
        }
    }
}

/// EXR compression methods (all of OpenEXR's; all are read and written).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// No compression.
    None,
    /// Run-length, lossless.
    Rle,
    /// Deflate per scanline, lossless.
    Zips,
    /// Deflate per 16 scanlines, lossless.
    Zip,
    /// Wavelet + Huffman, lossless; good for grainy footage.
    Piz,
    /// Lossless for f16/u32, rounds f32 to 24 bits.
    Pxr24,
    /// Lossy 4×4 blocks of f16.
    B44,
    /// Like B44, smaller on flat areas.
    B44a,
    /// Lossy DCT (DreamWorks), 32 scanlines per block.
    Dwaa,
    /// Lossy DCT (DreamWorks), 256 scanlines per block.
    Dwab,
}

impl Compression {
    /// Every method, in the order of their names in [`Compression::NAMES`].
    pub const ALL: [Compression; 10] = [
        Self::None,
        Self::Rle,
        Self::Zips,
        Self::Zip,
        Self::Piz,
        Self::Pxr24,
        Self::B44,
        Self::B44a,
        Self::Dwaa,
        Self::Dwab,
    ];
    /// The names accepted by [`FromStr`] and printed by [`fmt::Display`] (OpenEXR's, lowercase).
    pub const NAMES: [&'static str; 10] =
        ["none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"];

    /// Whether decoding gives back exactly what was encoded (for every sample type).
    pub fn is_lossless(self) -> bool {
        matches!(self, Self::None | Self::Rle | Self::Zips | Self::Zip | Self::Piz)
    }

    fn from_exr(compression: ExrCompression) -> Self {
        match compression {
            ExrCompression::Uncompressed => Self::None,
            ExrCompression::RLE => Self::Rle,
            ExrCompression::ZIP1 => Self::Zips,
            ExrCompression::ZIP16 => Self::Zip,
            ExrCompression::PIZ => Self::Piz,
            ExrCompression::PXR24 => Self::Pxr24,
            ExrCompression::B44 => Self::B44,
            ExrCompression::B44A => Self::B44a,
            ExrCompression::DWAA(_) => Self::Dwaa,
            _ => Self::Dwab,
        }
    }

    pub(crate) fn to_exr(self) -> ExrCompression {
        match self {
            Self::None => ExrCompression::Uncompressed,
            Self::Rle => ExrCompression::RLE,
            Self::Zips => ExrCompression::ZIP1,
            Self::Zip => ExrCompression::ZIP16,
            Self::Piz => ExrCompression::PIZ,
            Self::Pxr24 => ExrCompression::PXR24,
            Self::B44 => ExrCompression::B44,
            Self::B44a => ExrCompression::B44A,
            Self::Dwaa => ExrCompression::DWAA(None),
            Self::Dwab => ExrCompression::DWAB(None),
        }
    }
}

impl fmt::Display for Compression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let index = Self::ALL.iter().position(|c| c == self).expect("every method is listed");
        f.write_str(Self::NAMES[index])
    }
}

impl FromStr for Compression {
    type Err = String;

    fn from_str(name: &str) -> std::result::Result<Self, String> {
        let lower = name.to_ascii_lowercase();
        Self::NAMES
            .iter()
            .position(|candidate| *candidate == lower)
            .map(|index| Self::ALL[index])
            .ok_or_else(|| format!("unknown EXR compression {name:?} (one of {})", Self::NAMES.join(", ")))
    }
}

/// How to write an EXR file. `None` fields keep what the file had (or, for new channels,
/// the defaults named on each field).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExrWriteOptions {
    /// Compression of every part; default: each part keeps its own (new files: ZIP).
    pub compression: Option<Compression>,
    /// Sample type of the channels being written; default: the replaced channel's type
    /// (new colour channels: f16, new maps: f32).
    pub sample_type: Option<SampleType>,
}

/// One channel of an [`ExrFile`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Index of the part holding it (0 for single-part files).
    pub part: usize,
    /// The channel's full name in its part (`left.R`, `disparityL.x`, `R`).
    pub name: String,
    /// The view it belongs to, if any (see [`crate::multiview`]).
    pub view: Option<String>,
    /// The name without its view component (`left.R` → `R`, `forward.left.u` → `forward.u`).
    pub base_name: String,
    /// Storage type.
    pub sample_type: SampleType,
    /// Its part's data window.
    pub data_window: Window,
}

/// An EXR file in memory: all parts, channels and attributes. See the module docs.
#[derive(Debug, Clone)]
pub struct ExrFile {
    path: PathBuf,
    image: FlatImage,
    views: Vec<String>,
    channels: Vec<ChannelInfo>,
}

fn text(value: &str) -> Text {
    Text::new_or_panic(value)
}

impl ExrFile {
    /// Reads every part, channel and attribute of `path` (largest resolution level of tiled
    /// files), refusing damaged files with an error.
    pub fn read(path: &Path) -> Result<Self> {
        let image = decode_exr(path)?;
        Self::from_image(path, image)
    }

    pub(crate) fn from_image(path: &Path, image: FlatImage) -> Result<Self> {
        let mut file = Self { path: path.to_owned(), image, views: Vec::new(), channels: Vec::new() };
        file.index_channels();
        Ok(file)
    }

    /// Recomputes the views and the channel list after a change of parts or channels.
    fn index_channels(&mut self) {
        let layers = &self.image.layer_data;
        self.views = multiview::views_of(layers.iter().map(|layer| &layer.attributes));
        self.channels = layers
            .iter()
            .enumerate()
            .flat_map(|(part, layer)| {
                let part_view = layer.attributes.view_name.as_ref().map(ToString::to_string);
                let views = &self.views;
                let data_window = Window::from_exr(layer.absolute_bounds());
                layer.channel_data.list.iter().map(move |channel| {
                    let name = channel.name.to_string();
                    let ViewOf { view, base_name } = match &part_view {
                        Some(view) => ViewOf { view: Some(view.clone()), base_name: name.clone() },
                        None if layers.len() > 1 && layer.attributes.multi_view_names.is_none() => {
                            ViewOf { view: None, base_name: name.clone() }
                        }
                        None => multiview::view_of_channel(&name, views),
                    };
                    ChannelInfo {
                        part,
                        name,
                        view,
                        base_name,
                        sample_type: SampleType::of(&channel.sample_data),
                        data_window,
                    }
                })
            })
            .collect();
    }

    /// The same file, named `path` in errors.
    pub(crate) fn named(mut self, path: &Path) -> Self {
        path.clone_into(&mut self.path);
        self
    }

    /// The file this was read from (or will be named after in errors).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The display window, shared by all parts.
    pub fn display_window(&self) -> Window {
        Window::from_exr(self.image.attributes.display_window)
    }

    /// `(width, height)` of the display window: the size of every plane this file returns.
    pub fn size(&self) -> (usize, usize) {
        let window = self.display_window();
        (window.width, window.height)
    }

    /// Number of parts (1 for single-part files).
    pub fn part_count(&self) -> usize {
        self.image.layer_data.len()
    }

    /// The name attribute of part `part`, if it has one.
    pub fn part_name(&self, part: usize) -> Option<&str> {
        let name = self.image.layer_data.get(part)?.attributes.layer_name.as_ref()?;
        std::str::from_utf8(name.as_slice()).ok()
    }

    /// The first part's compression (what [`ExrWriteOptions::compression`] defaults to).
    pub fn compression(&self) -> Compression {
        Compression::from_exr(self.image.layer_data[0].encoding.compression)
    }

    /// The views, default (hero) view first; empty for a file without views.
    pub fn views(&self) -> &[String] {
        &self.views
    }

    /// The default (hero) view, if the file has views.
    pub fn default_view(&self) -> Option<&str> {
        self.views.first().map(String::as_str)
    }

    /// Every channel of every part.
    pub fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }

    fn available_channels(&self) -> String {
        self.channels
            .iter()
            .map(|c| match (&c.view, self.part_count() > 1) {
                (Some(view), true) => format!("{view}:{}", c.name),
                _ => c.name.clone(),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn missing_channel(&self, channel: String) -> IoError {
        IoError::MissingChannel { path: self.path.clone(), channel, available: self.available_channels() }
    }

    /// Errors unless `view` is one of the file's views.
    pub fn expect_view(&self, view: &str) -> Result<()> {
        if self.views.iter().any(|v| v == view) {
            Ok(())
        } else {
            Err(IoError::MissingView {
                path: self.path.clone(),
                view: view.to_owned(),
                available: self.views.join(", "),
            })
        }
    }

    /// The channel of `view` (or of no view, for `None`) whose base name is `base_name`.
    pub fn find(&self, view: Option<&str>, base_name: &str) -> Option<&ChannelInfo> {
        self.channels.iter().find(|c| c.view.as_deref() == view && c.base_name == base_name)
    }

    /// The channel whose full name is `name`: the one of the default view or of no view when
    /// several parts have a channel of that name (multi-part files), else the first.
    pub fn find_by_name(&self, name: &str) -> Option<&ChannelInfo> {
        self.channels
            .iter()
            .find(|c| c.name == name && (c.view.as_deref() == self.default_view() || c.view.is_none()))
            .or_else(|| self.channels.iter().find(|c| c.name == name))
    }

    fn samples(&self, info: &ChannelInfo) -> &AnyChannel<FlatSamples> {
        let layer = &self.image.layer_data[info.part];
        layer.channel_data.list.iter().find(|c| c.name == text(&info.name)).expect("indexed channel exists")
    }

    /// The channel's samples on the display-window grid; pixels outside its data window are
    /// `fill`. Sub-sampled channels cannot be read as planes.
    pub fn plane(&self, info: &ChannelInfo, fill: f32) -> Result<Plane> {
        let channel = self.samples(info);
        if channel.sampling != Vec2(1, 1) {
            return Err(IoError::unsupported(
                &self.path,
                format!("channel {} is sub-sampled, which cannot be read as a plane", info.name),
            ));
        }
        let display = self.display_window();
        let data = info.data_window;
        let value = |index: usize| match &channel.sample_data {
            FlatSamples::F16(samples) => samples[index].to_f32(),
            FlatSamples::F32(samples) => samples[index],
            FlatSamples::U32(samples) => samples[index] as f32,
        };
        Ok(Plane::from_fn(display.width, display.height, |x, y| {
            let global_x = i64::from(display.x) + x as i64 - i64::from(data.x);
            let global_y = i64::from(display.y) + y as i64 - i64::from(data.y);
            if (0..data.width as i64).contains(&global_x) && (0..data.height as i64).contains(&global_y) {
                value(global_y as usize * data.width + global_x as usize)
            } else {
                fill
            }
        }))
    }

    /// The channel's stored samples on its data window, row-major, as bit patterns (f16 and
    /// f32 bits widened to `u32`, u32 as is): for exact comparisons of whole channels,
    /// including data outside the display window.
    pub fn sample_bits(&self, info: &ChannelInfo) -> Vec<u32> {
        bits_of(&self.samples(info).sample_data)
    }

    /// The channel of a map named `name`: the channel of that name (see
    /// [`ExrFile::find_by_name`]), else the `R` of a layer of that name (`confidence.R`, the
    /// way maps are written so that Nuke lists them as layers).
    pub fn find_map(&self, name: &str) -> Option<&ChannelInfo> {
        self.find_by_name(name).or_else(|| self.find_by_name(&format!("{name}.R")))
    }

    /// The channel of the map named `name` (see [`ExrFile::find_map`]) as a plane, NaN outside
    /// its data window.
    pub fn map(&self, name: &str) -> Result<Plane> {
        let info = self.find_map(name).ok_or_else(|| self.missing_channel(name.to_owned()))?;
        self.plane(info, f32::NAN)
    }

    /// The colour channels of `view` (`None`: the default view, or a file without views):
    /// `R G B` when present, else `Y`; 0 outside the data window.
    pub fn colour(&self, view: Option<&str>) -> Result<Image> {
        let view = match view {
            Some(view) => {
                self.expect_view(view)?;
                Some(view)
            }
            None => self.default_view(),
        };
        let names = self.colour_names(view)?;
        let planes = names
            .iter()
            .map(|name| self.plane(self.find(view, name).expect("colour channel exists"), 0.0))
            .collect::<Result<Vec<_>>>()?;
        Image::from_planes(planes).map_err(|source| IoError::Core { path: self.path.clone(), source })
    }

    /// Base names of the colour channels of `view`: `[R, G, B]` or `[Y]`.
    fn colour_names(&self, view: Option<&str>) -> Result<&'static [&'static str]> {
        const RGB: &[&str] = &["R", "G", "B"];
        const LUMINANCE: &[&str] = &["Y"];
        if RGB.iter().all(|name| self.find(view, name).is_some()) {
            Ok(RGB)
        } else if self.find(view, "Y").is_some() {
            Ok(LUMINANCE)
        } else {
            let what = match view {
                Some(view) => format!("R, G, B or Y of view {view}"),
                None => "R, G, B or Y".to_owned(),
            };
            Err(self.missing_channel(what))
        }
    }

    /// Replaces the colour channels of `view` with `image` (same channel count: 3 for RGB,
    /// 1 for Y), keeping each channel's part, data window and (unless `sample_type` is given)
    /// sample type. Pixels of the data window outside the display window become 0.
    pub fn replace_colour(
        &mut self,
        view: Option<&str>,
        image: &Image,
        sample_type: Option<SampleType>,
    ) -> Result<()> {
        let view = match view {
            Some(view) => {
                self.expect_view(view)?;
                Some(view.to_owned())
            }
            None => self.default_view().map(str::to_owned),
        };
        let names = self.colour_names(view.as_deref())?;
        if names.len() != image.channels() {
            return Err(IoError::unsupported(
                &self.path,
                format!("view has {} colour channels, the new image {}", names.len(), image.channels()),
            ));
        }
        self.expect_display_size("the new view", image.width(), image.height())?;
        for (name, plane) in names.iter().zip(image.planes()) {
            let info = self.find(view.as_deref(), name).expect("colour channel exists").clone();
            self.replace_samples(&info, plane, sample_type);
        }
        Ok(())
    }

    fn expect_display_size(&self, what: &str, width: usize, height: usize) -> Result<()> {
        let (expected_width, expected_height) = self.size();
        if (width, height) == (expected_width, expected_height) {
            Ok(())
        } else {
            Err(IoError::SizeMismatch {
                path: self.path.clone(),
                what: what.to_owned(),
                expected_width,
                expected_height,
                found_width: width,
                found_height: height,
            })
        }
    }

    /// Sets a channel's samples from a display-grid plane, resampled onto its data window.
    fn replace_samples(&mut self, info: &ChannelInfo, plane: &Plane, sample_type: Option<SampleType>) {
        let sample_type = sample_type.unwrap_or(info.sample_type);
        let samples = samples_on_window(plane, self.display_window(), info.data_window, sample_type);
        let layer = &mut self.image.layer_data[info.part];
        let channel =
            layer.channel_data.list.iter_mut().find(|c| c.name == text(&info.name)).expect("exists");
        channel.sample_data = samples;
        self.index_channels();
    }

    /// Sets the channel named `name` of part `part` to `plane` (display-window size), adding it
    /// when missing (f32 unless `sample_type` says otherwise).
    pub fn set_channel(
        &mut self,
        part: usize,
        name: &str,
        plane: &Plane,
        sample_type: Option<SampleType>,
    ) -> Result<()> {
        self.expect_display_size(name, plane.width(), plane.height())?;
        multiview::check_channel_name(&self.path, name)?;
        if part >= self.part_count() {
            return Err(IoError::unsupported(&self.path, format!("no part {part}")));
        }
        if let Some(info) = self.channels.iter().find(|c| c.part == part && c.name == name).cloned() {
            self.replace_samples(&info, plane, sample_type);
            return Ok(());
        }
        let data_window = Window::from_exr(self.image.layer_data[part].absolute_bounds());
        let samples = samples_on_window(
            plane,
            self.display_window(),
            data_window,
            sample_type.unwrap_or(SampleType::F32),
        );
        let layer = &mut self.image.layer_data[part];
        let mut list = std::mem::take(&mut layer.channel_data.list);
        list.push(AnyChannel::new(text(name), samples));
        layer.channel_data = AnyChannels::sort(list);
        self.index_channels();
        Ok(())
    }

    /// Adds a part holding `planes` (display-window size, data window = display window), with
    /// `view` as its view attribute; its encoding is the first part's.
    pub fn add_part(
        &mut self,
        name: &str,
        view: Option<&str>,
        planes: &[(&str, &Plane)],
        sample_type: SampleType,
    ) -> Result<()> {
        let display = self.display_window();
        for (channel, plane) in planes {
            multiview::check_channel_name(&self.path, channel)?;
            self.expect_display_size(channel, plane.width(), plane.height())?;
        }
        let list = planes
            .iter()
            .map(|(channel, plane)| {
                AnyChannel::new(text(channel), samples_on_window(plane, display, display, sample_type))
            })
            .collect();
        let mut attributes = exr::meta::header::LayerAttributes::named(text(name));
        attributes.layer_position = Vec2(display.x, display.y);
        attributes.view_name = view.map(text);
        let encoding = self.image.layer_data[0].encoding;
        self.image.layer_data.push(Layer::new(
            (display.width, display.height),
            attributes,
            encoding,
            AnyChannels::sort(list),
        ));
        self.index_channels();
        Ok(())
    }

    /// Adds `view` holding `image` (`Y`, `R G B` or `R G B A` by channel count, display-window
    /// size) to a multi-view file: as `view.`-prefixed channels and a `multiView` entry in a
    /// single-part file, as a new part with a `view` attribute in a multi-part one. The sample
    /// type defaults to that of the default view's first colour channel.
    pub fn add_view(&mut self, view: &str, image: &Image, sample_type: Option<SampleType>) -> Result<()> {
        let Some(default_view) = self.default_view().map(str::to_owned) else {
            return Err(IoError::unsupported(&self.path, "not a multi-view file: it has no views to add to"));
        };
        if view.is_empty() || view.contains('.') || self.views.iter().any(|v| v == view) {
            return Err(IoError::unsupported(
                &self.path,
                format!("cannot add view {view:?}: empty, dotted or present"),
            ));
        }
        self.expect_display_size("the new view", image.width(), image.height())?;
        let names: &[&str] = match image.channels() {
            1 => &["Y"],
            3 => &["R", "G", "B"],
            4 => &["R", "G", "B", "A"],
            other => {
                return Err(IoError::unsupported(
                    &self.path,
                    format!("cannot name {other} channels as a view"),
                ));
            }
        };
        let sample_type = sample_type
            .or_else(|| {
                let first = self.colour_names(Some(&default_view)).ok()?[0];
                Some(self.find(Some(&default_view), first)?.sample_type)
            })
            .unwrap_or(SampleType::F16);
        let multi_part = self.image.layer_data.iter().any(|layer| layer.attributes.view_name.is_some());
        if multi_part {
            let planes: Vec<(&str, &Plane)> = names.iter().copied().zip(image.planes()).collect();
            return self.add_part(view, Some(view), &planes, sample_type);
        }
        let attributes = &mut self.image.layer_data[0].attributes;
        attributes.multi_view_names.get_or_insert_with(Vec::new).push(text(view));
        for (name, plane) in names.iter().zip(image.planes()) {
            let full_name = multiview::channel_name_in_view(name, view, &default_view);
            self.set_channel(0, &full_name, plane, Some(sample_type))?;
        }
        Ok(())
    }

    /// Writes the whole file atomically; see [`ExrWriteOptions`] (its `sample_type` does not
    /// apply here: channels keep their types).
    pub fn write(&self, path: &Path, options: &ExrWriteOptions) -> Result<()> {
        write_image_with(path, &self.image, options.compression)
    }
}

/// The encoding of a new file: scanlines in increasing Y (what Nuke and most readers expect,
/// and what they read fastest), with `compression` (default ZIP).
pub(crate) fn new_file_encoding(compression: Option<Compression>) -> exr::image::Encoding {
    exr::image::Encoding {
        compression: compression.unwrap_or(Compression::Zip).to_exr(),
        blocks: exr::image::Blocks::ScanLines,
        line_order: exr::meta::attribute::LineOrder::Increasing,
    }
}

/// Writes an `exr` image atomically, catching encoder panics.
pub(crate) fn write_flat_image(path: &Path, image: FlatImage) -> Result<()> {
    write_image_with(path, &image, None)
}

/// Writes an `exr` image atomically with every part's compression replaced when given,
/// chunks compressed in parallel on the caller's rayon pool, catching encoder panics.
fn write_image_with(path: &Path, image: &FlatImage, compression: Option<Compression>) -> Result<()> {
    write_atomically(path, |out| {
        crate::exr_guard::catch_encoder_panic(path, || {
            crate::exr_chunks::encode(image, compression, out).map_err(|e| IoError::exr(path, e))
        })
    })
}

/// Samples as bit patterns (f16 and f32 bits widened to `u32`, u32 as is), for exact comparisons.
pub(crate) fn bits_of(samples: &FlatSamples) -> Vec<u32> {
    match samples {
        FlatSamples::F16(samples) => samples.iter().map(|v| u32::from(v.to_bits())).collect(),
        FlatSamples::F32(samples) => samples.iter().map(|v| v.to_bits()).collect(),
        FlatSamples::U32(samples) => samples.clone(),
    }
}

/// The samples of a display-grid `plane` on `data_window`, stored as `sample_type`; pixels of
/// the data window outside the display window are 0.
pub(crate) fn samples_on_window(
    plane: &Plane,
    display: Window,
    data_window: Window,
    sample_type: SampleType,
) -> FlatSamples {
    let value = |x: usize, y: usize| {
        let plane_x = i64::from(data_window.x) + x as i64 - i64::from(display.x);
        let plane_y = i64::from(data_window.y) + y as i64 - i64::from(display.y);
        if (0..plane.width() as i64).contains(&plane_x) && (0..plane.height() as i64).contains(&plane_y) {
            plane.get(plane_x as usize, plane_y as usize)
        } else {
            0.0
        }
    };
    let positions = (0..data_window.height).flat_map(|y| (0..data_window.width).map(move |x| (x, y)));
    match sample_type {
        SampleType::F16 => FlatSamples::F16(positions.map(|(x, y)| f16::from_f32(value(x, y))).collect()),
        SampleType::F32 => FlatSamples::F32(positions.map(|(x, y)| value(x, y)).collect()),
        SampleType::U32 => FlatSamples::U32(
            positions.map(|(x, y)| value(x, y).round().clamp(0.0, u32::MAX as f32) as u32).collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exr::image::{Blocks, Encoding};
    use exr::meta::header::{ImageAttributes, LayerAttributes};

    /// A tiled file with a data window offset from a larger display window: read, written back
    /// and read again bit for bit, still tiled.
    #[test]
    fn tiled_files_with_offset_data_windows_round_trip() {
        let folder = tempfile::tempdir().unwrap();
        let (width, height) = (70, 45);
        let samples = |seed: f32| {
            FlatSamples::F16((0..width * height).map(|i| f16::from_f32(i as f32 * seed)).collect())
        };
        let list = vec![AnyChannel::new(text("A"), samples(0.01)), AnyChannel::new(text("Z"), samples(0.5))];
        let encoding = Encoding { blocks: Blocks::Tiles(Vec2(32, 32)), ..Encoding::SMALL_LOSSLESS };
        let attributes = LayerAttributes { layer_position: Vec2(-5, 10), ..LayerAttributes::default() };
        let layer = Layer::new((width, height), attributes, encoding, AnyChannels::sort(list.into()));
        let display = Window { x: 0, y: 0, width: 64, height: 64 };
        let image = FlatImage::from_layers(ImageAttributes::new(display.to_exr()), vec![layer]);
        let path = folder.path().join("tiled.exr");
        write_flat_image(&path, image).unwrap();

        let file = ExrFile::read(&path).unwrap();
        assert_eq!(file.display_window(), display);
        assert_eq!(file.channels()[0].data_window, Window { x: -5, y: 10, width, height });
        // Display pixel (0, 10) is data pixel (5, 0); display row 9 is above the data window.
        assert_eq!(file.map("Z").unwrap().get(0, 10), f16::from_f32(5.0 * 0.5).to_f32());
        assert!(file.map("Z").unwrap().get(0, 9).is_nan());
        let copy = folder.path().join("copy.exr");
        file.write(&copy, &ExrWriteOptions::default()).unwrap();
        let back = ExrFile::read(&copy).unwrap();
        assert_eq!(back.channels(), file.channels());
        for channel in file.channels() {
            assert!(back.sample_bits(channel) == file.sample_bits(channel), "{}", channel.name);
        }
        assert!(matches!(back.image.layer_data[0].encoding.blocks, Blocks::Tiles(_)), "still tiled");
    }
}
