//! Stereo EXR frames: both views and Nuke's disparity layers in, the synthesized view out next
//! to every channel the pipeline did not touch, with the right view's other channels and the
//! disparity layers re-synthesized for it when the backward maps are given ([`Resynthesis`]).
//!
//! **Nuke/Ocula disparity.** Layers `disparityL` and `disparityR` (channels `.x`, `.y`, in
//! pixels), stored once without a view prefix. `disparityR` lives on left-view pixels
//! (`x_right = x_left + disparityR.x`), `disparityL` on right-view pixels
//! (`x_left = x_right + disparityL.x`). In the core's convention (`d_l` maps `x_l` to
//! `x_l − d_l`, `d_r` maps `x_r` to `x_r + d_r`): **`d_l = −disparityR.x`, `d_r =
//! disparityL.x`**. The vertical components follow [`YAxis`]: with Nuke's y axis pointing
//! up (the default), a positive `.y` moves *up*, i.e. to a smaller EXR row.
//!
//! **Pixel grid.** Every plane of a [`StereoFrame`] covers the file's *display window*: pixels
//! of the display window outside a channel's data window are 0 for colour and NaN (unknown)
//! for disparity; data outside the display window is not part of the planes. Writing back,
//! each replaced channel keeps its data window (so the synthesized view's data window is the
//! right view's), and its pixels outside the display window are written as 0.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::SystemTime;

use exr::image::{AnyChannel, AnyChannels, FlatImage, Layer};
use exr::meta::attribute::Text;
use exr::meta::header::LayerAttributes;
use interaxial_core::backward_map::BackwardMaps;
use interaxial_core::channels::{ChannelKind, Sources, resynthesize, scaled};
use interaxial_core::nuke::Eye;
use interaxial_core::{Image, Plane};

use crate::error::{IoError, Result};
use crate::exr_file::{
    ChannelInfo, ExrFile, ExrWriteOptions, SampleType, Window, new_file_encoding, samples_on_window,
};
use crate::format::check_finite;
use crate::multiview::channel_name_in_view;

/// Which way the `.y` component of Nuke disparity points, against EXR rows (which go down).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum YAxis {
    /// Nuke's convention (default): positive `.y` points up, to smaller rows.
    #[default]
    Up,
    /// Positive `.y` points down, along EXR rows.
    Down,
}

impl YAxis {
    /// `+1` or `−1`: the factor turning a stored `.y` into a row offset (rows grow downwards),
    /// and back.
    pub(crate) fn row_sign(self) -> f32 {
        match self {
            Self::Up => -1.0,
            Self::Down => 1.0,
        }
    }
}

/// How to read a stereo frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StereoReadOptions {
    /// Name of the left view (default `left`).
    pub left_view: String,
    /// Name of the right view (default `right`).
    pub right_view: String,
    /// Sign convention of the vertical disparity components.
    pub y_axis: YAxis,
}

impl Default for StereoReadOptions {
    fn default() -> Self {
        Self { left_view: "left".into(), right_view: "right".into(), y_axis: YAxis::Up }
    }
}

/// Both disparity maps of a frame in the core's convention, on the display-window grid, NaN
/// where unknown.
#[derive(Debug, Clone, PartialEq)]
pub struct NukeDisparity {
    /// On left pixels: `x_right = x_left − d_l` (`= −disparityR.x`).
    pub d_l: Plane,
    /// On right pixels: `x_left = x_right + d_r` (`= disparityL.x`).
    pub d_r: Plane,
    /// On left pixels: `row_right = row_left + dy_l` (from `disparityR.y` and [`YAxis`]).
    pub dy_l: Plane,
    /// On right pixels: `row_left = row_right + dy_r` (from `disparityL.y` and [`YAxis`]).
    pub dy_r: Plane,
}

/// One stereo frame read from a multi-view EXR: both views, the disparity layers when present,
/// and the whole file to write the result back with every untouched channel.
#[derive(Debug, Clone)]
pub struct StereoFrame {
    /// The file, all parts and channels (shared with the reader's copy of the last file, see
    /// [`read_stereo_frame`]; a write copies it once to change it).
    pub file: Arc<ExrFile>,
    /// Name of the left view in the file.
    pub left_view: String,
    /// Name of the right view in the file.
    pub right_view: String,
    /// The left view's colour (`R G B` or `Y`), display-window size.
    pub left: Image,
    /// The right view's colour, same channels and size.
    pub right: Image,
    /// The disparity layers, when the file has `disparityL` and `disparityR`.
    pub disparity: Option<NukeDisparity>,
}

/// Reads one stereo frame from a single-part (`multiView`) or multi-part (`view` per part)
/// EXR. The views must exist and have finite colour; disparity is read when both layers'
/// `.x` channels exist (a missing `.y` reads as 0), and may be NaN but not infinite.
pub fn read_stereo_frame(path: &Path, options: &StereoReadOptions) -> Result<StereoFrame> {
    let file = read_exr_kept_once(path)?;
    let left = file.colour(Some(&options.left_view))?;
    let right = file.colour(Some(&options.right_view))?;
    if left.channels() != right.channels() {
        return Err(IoError::unsupported(
            path,
            format!("left view has {} colour channels, right view {}", left.channels(), right.channels()),
        ));
    }
    for (view, image) in [(&options.left_view, &left), (&options.right_view, &right)] {
        check_colour(path, &format!("view {view}"), image)?;
    }
    let disparity = read_nuke_disparity(&file, options.y_axis)?;
    Ok(StereoFrame {
        file,
        left_view: options.left_view.clone(),
        right_view: options.right_view.clone(),
        left,
        right,
        disparity,
    })
}

/// The size and modification time of a file at its canonical path: a file read again with
/// the same stamp has not been rewritten in between.
#[derive(Debug, PartialEq, Eq)]
struct FileStamp {
    path: PathBuf,
    bytes: u64,
    modified: SystemTime,
}

impl FileStamp {
    fn of(path: &Path) -> Option<Self> {
        let metadata = std::fs::metadata(path).ok()?;
        Some(Self {
            path: path.canonicalize().ok()?,
            bytes: metadata.len(),
            modified: metadata.modified().ok()?,
        })
    }
}

/// The last stereo EXR [`read_stereo_frame`] decoded, shared for the next read of that file:
/// a frame's input that is also the template of its output (`synth --input`) is decoded once,
/// and nothing is copied to keep it.
static LAST_STEREO_FILE: Mutex<Option<(FileStamp, Arc<ExrFile>)>> = Mutex::new(None);

/// Reads `path`, or takes it from [`LAST_STEREO_FILE`] when that holds it unchanged (and
/// empties it: a file is decoded at most once for two reads); shares what it decodes there.
fn read_exr_kept_once(path: &Path) -> Result<Arc<ExrFile>> {
    let stamp = FileStamp::of(path);
    let last = || LAST_STEREO_FILE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(stamp) = &stamp {
        let mut last = last();
        if last.as_ref().is_some_and(|(kept, _)| kept == stamp) {
            let (_, file) = last.take().expect("checked");
            return Ok(if file.path() == path { file } else { Arc::new((*file).clone().named(path)) });
        }
    }
    let file = Arc::new(ExrFile::read(path)?);
    if let Some(stamp) = stamp {
        *last() = Some((stamp, Arc::clone(&file)));
    }
    Ok(file)
}

/// Errors unless every colour sample of `image` is finite (NaN colour would poison a comp).
fn check_colour(path: &Path, what: &str, image: &Image) -> Result<()> {
    for (index, plane) in image.planes().iter().enumerate() {
        check_finite(path, &format!("{what} colour channel {index}"), plane)?;
    }
    Ok(())
}

/// Finds a disparity channel (`layer` = `disparityL`/`disparityR`, `component` = `x`/`y`):
/// `layer.component` of no view, then a part named `layer` holding `component`, then
/// `layer.component` in any view.
fn find_disparity_channel<'f>(file: &'f ExrFile, layer: &str, component: &str) -> Option<&'f ChannelInfo> {
    let full = format!("{layer}.{component}");
    file.find(None, &full)
        .or_else(|| {
            file.channels().iter().find(|c| file.part_name(c.part) == Some(layer) && c.name == component)
        })
        .or_else(|| file.channels().iter().find(|c| c.base_name == full))
}

/// Reads Nuke's disparity layers in the core's convention; `None` when the file has no
/// `disparityL.x` or no `disparityR.x`.
pub fn read_nuke_disparity(file: &ExrFile, y_axis: YAxis) -> Result<Option<NukeDisparity>> {
    let (Some(left_x), Some(right_x)) =
        (find_disparity_channel(file, "disparityL", "x"), find_disparity_channel(file, "disparityR", "x"))
    else {
        return Ok(None);
    };
    let read = |info: Option<&ChannelInfo>, scale: f32| read_scaled(file, info, scale, "disparity");
    let row = y_axis.row_sign();
    Ok(Some(NukeDisparity {
        d_l: read(Some(right_x), Eye::Left.nuke_x_factor())?,
        d_r: read(Some(left_x), Eye::Right.nuke_x_factor())?,
        dy_l: read(find_disparity_channel(file, "disparityR", "y"), row)?,
        dy_r: read(find_disparity_channel(file, "disparityL", "y"), row)?,
    }))
}

/// The channel `info` times `scale` on the display-window grid (NaN outside its data
/// window), 0 everywhere without a channel; errors on an infinite sample, naming the channel
/// as `what channel NAME`.
pub(crate) fn read_scaled(
    file: &ExrFile,
    info: Option<&ChannelInfo>,
    scale: f32,
    what: &str,
) -> Result<Plane> {
    let (width, height) = file.size();
    let Some(info) = info else { return Ok(Plane::zeros(width, height)) };
    let mut plane = file.plane(info, f32::NAN)?;
    plane.data_mut().iter_mut().for_each(|v| *v *= scale);
    if let Some(index) = plane.data().iter().position(|v| v.is_infinite()) {
        return Err(IoError::NonFinite {
            path: file.path().to_owned(),
            what: format!("{what} channel {}", info.name),
            count: plane.data().iter().filter(|v| v.is_infinite()).count(),
            x: index % width,
            y: index / width,
        });
    }
    Ok(plane)
}

impl StereoFrame {
    /// Writes the frame's file with the right view's colour replaced by `new_right` (same
    /// channel count and display-window size), keeping every other channel, part and
    /// attribute bit for bit. Compression defaults to the input's; the new channels keep the
    /// replaced channels' sample type and data window unless `options` say otherwise.
    ///
    /// With `resynthesis`, the right view's other channels (alpha, depth, masks, motion) and
    /// the disparity layers are re-synthesized for the new view instead of kept; see
    /// [`channel_kind`].
    pub fn write_with_new_view(
        &self,
        path: &Path,
        new_right: &Image,
        resynthesis: Option<&Resynthesis<'_>>,
        options: &ExrWriteOptions,
    ) -> Result<()> {
        check_colour(path, "the new view", new_right)?;
        let mut file = ExrFile::clone(&self.file);
        file.replace_colour(Some(&self.right_view), new_right, options.sample_type)?;
        if let Some(with) = resynthesis {
            self.resynthesize_channels(&mut file, with)?;
        }
        file.write(path, options)
    }
}

/// The backward maps a new right view was synthesized with and its visibility mask: what
/// [`StereoFrame::write_with_new_view`] needs to re-synthesize the right view's other channels.
#[derive(Debug, Clone, Copy)]
pub struct Resynthesis<'a> {
    /// The backward maps of the new view.
    pub maps: &'a BackwardMaps,
    /// The synthesized view's visibility codes.
    pub mask: &'a Plane,
    /// Channels kept as they are: full names (`Z`), base names (`forward.u`) or layers
    /// (`disparityL`, `whitebarmask`).
    pub keep: &'a [String],
}

/// How a channel of the right view (by base name and type) is re-synthesized; `None` for the
/// colour channels, which the new view replaces. Alpha and colour layers go like colour;
/// depth (`Z`, a `depth` layer), masks (a layer named `…mask…`) and integer channels are one
/// surface's samples; motion vectors (`forward`, `backward`, `motion` layers) are vectors.
pub fn channel_kind(base_name: &str, sample_type: SampleType) -> Option<ChannelKind> {
    if ["R", "G", "B", "Y"].contains(&base_name) {
        return None;
    }
    let (layer, channel) = base_name.rsplit_once('.').unwrap_or(("", base_name));
    let layer = layer.to_ascii_lowercase();
    let kind =
        if channel == "Z" || layer == "depth" || layer.contains("mask") || sample_type == SampleType::U32 {
            ChannelKind::Surface
        } else if ["forward", "backward", "motion"].contains(&layer.as_str()) {
            ChannelKind::Vector
        } else {
            ChannelKind::Colour
        };
    Some(kind)
}

/// Whether `keep` names `channel` (its full name, base name or layer).
fn is_kept(keep: &[String], channel: &ChannelInfo) -> bool {
    keep.iter().any(|name| {
        let layer = |full: &str| full.strip_prefix(name.as_str()).is_some_and(|rest| rest.starts_with('.'));
        *name == channel.name
            || *name == channel.base_name
            || layer(&channel.name)
            || layer(&channel.base_name)
    })
}

impl StereoFrame {
    /// Re-synthesizes, in `file`, every channel of the right view that has a counterpart in
    /// the left view (see [`channel_kind`]), and rewrites both disparity layers for the new
    /// pair (left, new right): `disparityR` (left pixels) times alpha, `disparityL` the new
    /// view's through the maps. Kept channels, the left view's and those of no view stay.
    fn resynthesize_channels(&self, file: &mut ExrFile, with: &Resynthesis<'_>) -> Result<()> {
        let core = |source| IoError::Core { path: self.file.path().to_owned(), source };
        let sources = Sources::new(with.maps, with.mask).map_err(core)?;
        let targets: Vec<ChannelInfo> = self
            .file
            .channels()
            .iter()
            .filter(|c| c.view.as_deref() == Some(self.right_view.as_str()) && !is_kept(with.keep, c))
            .cloned()
            .collect();
        for right in targets {
            let Some(kind) = channel_kind(&right.base_name, right.sample_type) else { continue };
            let Some(left) = self.file.find(Some(&self.left_view), &right.base_name) else { continue };
            let (left, right_plane) = (self.file.plane(left, 0.0)?, self.file.plane(&right, 0.0)?);
            let plane = resynthesize(kind, &left, &right_plane, with.maps, &sources).map_err(core)?;
            file.set_channel(right.part, &right.name, &plane, None)?;
        }
        self.rewrite_disparity(file, with, &sources)
    }

    /// Rewrites the disparity layers for the new pair; see [`Self::resynthesize_channels`].
    fn rewrite_disparity(&self, file: &mut ExrFile, with: &Resynthesis<'_>, sources: &Sources) -> Result<()> {
        let core = |source| IoError::Core { path: self.file.path().to_owned(), source };
        let find = |layer, component| find_disparity_channel(&self.file, layer, component).cloned();
        let (Some(left_x), Some(right_x)) = (find("disparityL", "x"), find("disparityR", "x")) else {
            return Ok(());
        };
        let alpha = with.maps.alpha;
        let raw = |info: &ChannelInfo| self.file.plane(info, f32::NAN);
        let mut replaced = vec![(left_x, sources.new_right_disparity())];
        replaced.push((right_x.clone(), scaled(&raw(&right_x)?, alpha)));
        if let (Some(left_y), Some(right_y)) = (find("disparityL", "y"), find("disparityR", "y")) {
            let vertical = sources.new_right_vertical(&raw(&right_y)?, &raw(&left_y)?).map_err(core)?;
            replaced.push((right_y.clone(), scaled(&raw(&right_y)?, alpha)));
            replaced.push((left_y, vertical));
        }
        for (info, plane) in replaced.into_iter().filter(|(info, _)| !is_kept(with.keep, info)) {
            file.set_channel(info.part, &info.name, &plane, None)?;
        }
        Ok(())
    }
}

impl StereoFrame {
    /// Writes the frame's file with `view` added to its views (the original right view stays),
    /// keeping everything else bit for bit; see [`ExrFile::add_view`].
    pub fn write_with_added_view(
        &self,
        path: &Path,
        view: &str,
        image: &Image,
        options: &ExrWriteOptions,
    ) -> Result<()> {
        check_colour(path, &format!("view {view}"), image)?;
        let mut file = ExrFile::clone(&self.file);
        file.add_view(view, image, options.sample_type)?;
        file.write(path, options)
    }

    /// The data window the synthesized view gets in [`StereoFrame::write_with_new_view`]: the
    /// right view's.
    pub fn new_view_data_window(&self) -> Window {
        self.file
            .find(Some(&self.right_view), "R")
            .or_else(|| self.file.find(Some(&self.right_view), "Y"))
            .map_or_else(|| self.file.display_window(), |channel| channel.data_window)
    }
}

/// Whether [`write_stereo`] writes one part with a `multiView` attribute or one part per view.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Layout {
    /// One part, `multiView` attribute, views told apart by channel-name prefixes (the
    /// default: what Nuke writes, and what viewers that show only the first part display).
    #[default]
    SinglePart,
    /// One part per view with a `view` attribute, plus one part per disparity layer.
    MultiPart,
}

/// How [`write_stereo`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoWriteOptions {
    /// Single-part `multiView` (default) or multi-part.
    pub layout: Layout,
    /// Name of the left view (default `left`).
    pub left_view: String,
    /// Name of the right view (default `right`).
    pub right_view: String,
    /// Whether the left view is the default (hero) view, listed first (default `true`).
    pub left_is_default: bool,
    /// Sign convention of the written `.y` components.
    pub y_axis: YAxis,
    /// Colour sample type (default f16; disparity is always f32) and compression (default ZIP).
    pub exr: ExrWriteOptions,
}

impl Default for StereoWriteOptions {
    fn default() -> Self {
        Self {
            layout: Layout::SinglePart,
            left_view: "left".into(),
            right_view: "right".into(),
            left_is_default: true,
            y_axis: YAxis::Up,
            exr: ExrWriteOptions::default(),
        }
    }
}

/// Writes a stereo EXR from two views of one size and channel count (`Y`, `Y A`, `R G B` or
/// `R G B A`), with Nuke disparity layers when `disparity` is given, atomically. Display and
/// data windows are the images' size at the origin.
pub fn write_stereo(
    path: &Path,
    left: &Image,
    right: &Image,
    disparity: Option<&NukeDisparity>,
    options: &StereoWriteOptions,
) -> Result<()> {
    let size_error = |what: &str, found: (usize, usize)| IoError::SizeMismatch {
        path: path.to_owned(),
        what: what.to_owned(),
        expected_width: left.width(),
        expected_height: left.height(),
        found_width: found.0,
        found_height: found.1,
    };
    if right.size() != left.size() {
        return Err(size_error("right view", right.size()));
    }
    check_colour(path, "left view", left)?;
    check_colour(path, "right view", right)?;
    if right.channels() != left.channels() {
        return Err(IoError::unsupported(
            path,
            format!("left view has {} channels, right view {}", left.channels(), right.channels()),
        ));
    }
    if options.left_view == options.right_view
        || options.left_view.contains('.')
        || options.right_view.contains('.')
    {
        return Err(IoError::unsupported(path, "view names must differ and contain no dot"));
    }
    let names: &[&str] = match left.channels() {
        1 => &["Y"],
        2 => &["Y", "A"],
        3 => &["R", "G", "B"],
        4 => &["R", "G", "B", "A"],
        other => return Err(IoError::unsupported(path, format!("cannot name {other} channels (1 to 4)"))),
    };
    let disparity_planes = match disparity {
        Some(disparity) => {
            let row = options.y_axis.row_sign();
            let planes = [
                ("disparityL", "x", scaled(&disparity.d_r, Eye::Right.nuke_x_factor())),
                ("disparityL", "y", scaled(&disparity.dy_r, row)),
                ("disparityR", "x", scaled(&disparity.d_l, Eye::Left.nuke_x_factor())),
                ("disparityR", "y", scaled(&disparity.dy_l, row)),
            ];
            for (layer, component, plane) in &planes {
                if plane.size() != left.size() {
                    return Err(size_error(&format!("{layer}.{component}"), plane.size()));
                }
            }
            planes.to_vec()
        }
        None => Vec::new(),
    };
    let (default_view, other_view) = if options.left_is_default {
        ((&options.left_view, left), (&options.right_view, right))
    } else {
        ((&options.right_view, right), (&options.left_view, left))
    };
    let window = Window::from_size(left.width(), left.height());
    let colour_type = options.exr.sample_type.unwrap_or(SampleType::F16);
    let channel = |name: &str, plane: &Plane, sample_type| {
        AnyChannel::new(Text::new_or_panic(name), samples_on_window(plane, window, window, sample_type))
    };
    let encoding = new_file_encoding(options.exr.compression);
    let view_list = || vec![Text::new_or_panic(default_view.0), Text::new_or_panic(other_view.0)];
    let layers: Vec<Layer<AnyChannels<_>>> = match options.layout {
        Layout::SinglePart => {
            let mut list = Vec::new();
            for (view, image) in [default_view, other_view] {
                for (name, plane) in names.iter().zip(image.planes()) {
                    list.push(channel(&channel_name_in_view(name, view, default_view.0), plane, colour_type));
                }
            }
            for (layer, component, plane) in &disparity_planes {
                list.push(channel(&format!("{layer}.{component}"), plane, SampleType::F32));
            }
            let attributes =
                LayerAttributes { multi_view_names: Some(view_list()), ..LayerAttributes::default() };
            vec![Layer::new(
                (window.width, window.height),
                attributes,
                encoding,
                AnyChannels::sort(list.into()),
            )]
        }
        Layout::MultiPart => {
            let mut layers = Vec::new();
            for (view, image) in [default_view, other_view] {
                let list =
                    names.iter().zip(image.planes()).map(|(name, plane)| channel(name, plane, colour_type));
                let mut attributes = LayerAttributes::named(Text::new_or_panic(view));
                attributes.view_name = Some(Text::new_or_panic(view));
                layers.push(Layer::new(
                    (window.width, window.height),
                    attributes,
                    encoding,
                    AnyChannels::sort(list.collect()),
                ));
            }
            for layer in ["disparityL", "disparityR"] {
                let list: Vec<_> = disparity_planes
                    .iter()
                    .filter(|(name, _, _)| *name == layer)
                    .map(|(name, component, plane)| {
                        channel(&format!("{name}.{component}"), plane, SampleType::F32)
                    })
                    .collect();
                if !list.is_empty() {
                    layers.push(Layer::new(
                        (window.width, window.height),
                        LayerAttributes::named(Text::new_or_panic(layer)),
                        encoding,
                        AnyChannels::sort(list.into()),
                    ));
                }
            }
            layers
        }
    };
    let mut image = FlatImage::from_layers(exr::meta::header::ImageAttributes::new(window.to_exr()), layers);
    image.attributes.pixel_aspect = 1.0;
    crate::exr_file::write_flat_image(path, image)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file read twice is decoded once and both reads agree; a file rewritten in between is
    /// read anew.
    #[test]
    fn a_stereo_file_read_twice_is_the_same_and_a_rewritten_one_is_read_anew() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("shot.exr");
        let grey = |value: f32| Image::from_planes(vec![Plane::filled(6, 4, value); 3]).unwrap();
        let options = StereoWriteOptions::default();
        write_stereo(&path, &grey(0.25), &grey(0.5), None, &options).unwrap();
        let first = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap();
        assert!(LAST_STEREO_FILE.lock().unwrap().is_some(), "a copy is kept for the next read");
        let second = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap();
        assert_eq!((first.left.clone(), first.right.clone()), (second.left, second.right));
        std::thread::sleep(std::time::Duration::from_millis(20));
        write_stereo(&path, &grey(0.75), &grey(0.5), None, &options).unwrap();
        let rewritten = read_stereo_frame(&path, &StereoReadOptions::default()).unwrap();
        assert_eq!(rewritten.left, grey(0.75));
    }
}
