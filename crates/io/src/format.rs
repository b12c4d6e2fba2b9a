//! Which format a file is, and the format-independent entry points: [`read_image`],
//! [`write_image`], [`read_map`], [`write_maps`].

use std::io::Read as _;
use std::path::Path;

use exr::image::{AnyChannel, AnyChannels, FlatImage, Layer};
use exr::meta::attribute::Text;
use exr::meta::header::LayerAttributes;
use interaxial_core::{Image, Plane};
use rayon::prelude::*;

use crate::error::{IoError, Result};
use crate::exr_file::{
    Compression, ExrFile, ExrWriteOptions, SampleType, Window, new_file_encoding, samples_on_window,
    write_flat_image,
};
use crate::multiview::check_channel_name;
use crate::pfm::{read_pfm, write_pfm};
use crate::raster::{read_raster, write_png};

/// The file formats this crate reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// OpenEXR (any channels, views, parts).
    Exr,
    /// PNG, 8 or 16 bits.
    Png,
    /// JPEG (read only).
    Jpeg,
    /// PPM/PGM (read only).
    Pnm,
    /// Portable float map.
    Pfm,
}

/// Bits per sample of a written PNG.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum PngDepth {
    /// 8 bits (previews).
    Eight,
    /// 16 bits (the default: keeps gradients smooth).
    #[default]
    Sixteen,
}

/// How [`write_image`] writes, per format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// PNG bit depth.
    pub png_depth: PngDepth,
    /// EXR compression and sample type (defaults for a new file: ZIP, f16 for images and f32
    /// for maps).
    pub exr: ExrWriteOptions,
}

/// Errors when `path` exists but is not a regular file once symlinks are followed (a device
/// such as `/dev/zero`, a FIFO, a folder): such an input could be read without end.
pub(crate) fn expect_regular_file(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(metadata) if !metadata.is_file() => Err(IoError::unsupported(
            path,
            "not a regular file (a device, pipe or folder), which is not read as an image",
        )),
        _ => Ok(()),
    }
}

/// Replaces the contents of `bytes` with the whole of the regular file `path`, in the memory
/// `bytes` already holds when it is large enough (see [`expect_regular_file`]).
pub(crate) fn read_regular_file_into(path: &Path, bytes: &mut Vec<u8>) -> Result<()> {
    use std::io::Read as _;
    expect_regular_file(path)?;
    let mut file = std::fs::File::open(path).map_err(|source| IoError::io(path, source))?;
    let size = file.metadata().map_or(0, |metadata| metadata.len());
    bytes.clear();
    bytes.reserve(usize::try_from(size).unwrap_or(0));
    file.read_to_end(bytes).map_err(|source| IoError::io(path, source))?;
    Ok(())
}

impl Format {
    /// The format of `path`: from its first bytes when it exists, else from its extension.
    /// An existing path that is not a regular file is an error.
    pub fn of(path: &Path) -> Result<Self> {
        expect_regular_file(path)?;
        if let Ok(mut file) = std::fs::File::open(path) {
            let mut magic = [0u8; 8];
            let mut filled = 0;
            while filled < magic.len() {
                match file.read(&mut magic[filled..]) {
                    Ok(0) => break,
                    Ok(n) => filled += n,
                    Err(source) => return Err(IoError::io(path, source)),
                }
            }
            if let Some(format) = Self::from_magic(&magic[..filled]) {
                return Ok(format);
            }
        }
        Self::from_extension(path).ok_or_else(|| IoError::UnknownFormat { path: path.to_owned() })
    }

    fn from_magic(bytes: &[u8]) -> Option<Self> {
        if bytes.starts_with(&exr::meta::magic_number::BYTES) {
            Some(Self::Exr)
        } else if bytes.starts_with(b"\x89PNG") {
            Some(Self::Png)
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            Some(Self::Jpeg)
        } else if bytes.starts_with(b"PF") || bytes.starts_with(b"Pf") {
            Some(Self::Pfm)
        } else if bytes.len() >= 2 && bytes[0] == b'P' && (b'1'..=b'6').contains(&bytes[1]) {
            Some(Self::Pnm)
        } else {
            None
        }
    }

    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_extension(path: &Path) -> Option<Self> {
        let extension = path.extension()?.to_str()?.to_ascii_lowercase();
        match extension.as_str() {
            "exr" => Some(Self::Exr),
            "png" => Some(Self::Png),
            "jpg" | "jpeg" => Some(Self::Jpeg),
            "ppm" | "pgm" | "pnm" => Some(Self::Pnm),
            "pfm" => Some(Self::Pfm),
            _ => None,
        }
    }
}

/// Errors unless every sample of `plane` is finite; `what` names the data in the message.
pub fn check_finite(path: &Path, what: &str, plane: &Plane) -> Result<()> {
    if all_finite(plane.data()) {
        return Ok(());
    }
    let mut bad = plane.data().iter().enumerate().filter(|(_, v)| !v.is_finite());
    let Some((first, _)) = bad.next() else { return Ok(()) };
    Err(IoError::NonFinite {
        path: path.to_owned(),
        what: what.to_owned(),
        count: 1 + bad.count(),
        x: first % plane.width(),
        y: first / plane.width(),
    })
}

/// Samples checked per parallel task by [`all_finite`].
const FINITE_CHECK_CHUNK: usize = 1 << 16;

/// Whether every sample is finite: chunks in parallel on the caller's rayon pool, each with a
/// branch-free fold that vectorises (the common case; the error path then finds the first).
fn all_finite(samples: &[f32]) -> bool {
    samples
        .par_chunks(FINITE_CHECK_CHUNK)
        .all(|chunk| chunk.iter().fold(true, |finite, value| finite & value.is_finite()))
}

/// Errors unless `found` (width, height) is `expected`: for inputs that must share a pixel grid
/// (a view and its disparity, frames of a sequence); `what` names the data in the message.
pub fn check_size(path: &Path, what: &str, found: (usize, usize), expected: (usize, usize)) -> Result<()> {
    if found == expected {
        return Ok(());
    }
    Err(IoError::SizeMismatch {
        path: path.to_owned(),
        what: what.to_owned(),
        expected_width: expected.0,
        expected_height: expected.1,
        found_width: found.0,
        found_height: found.1,
    })
}

/// Reads an image of any supported format. EXR: the default view's `R G B` (or `Y`) on the
/// display window (0 outside the data window); PNG/JPEG/PNM: RGB or grey scaled to `[0, 1]`;
/// PFM: its 1 or 3 channels. NaN or infinite samples are an error.
pub fn read_image(path: &Path) -> Result<Image> {
    let image = match Format::of(path)? {
        Format::Exr => ExrFile::read(path)?.colour(None)?,
        Format::Pfm => read_pfm(path)?,
        Format::Png | Format::Jpeg | Format::Pnm => read_raster(path)?,
    };
    for (index, plane) in image.planes().iter().enumerate() {
        check_finite(path, &format!("colour channel {index}"), plane)?;
    }
    Ok(image)
}

/// Reads a single-channel map: the EXR channel named `channel` (full name, NaN outside its
/// data window), or a one-channel PFM (`channel` is ignored).
pub fn read_map(path: &Path, channel: &str) -> Result<Plane> {
    match Format::of(path)? {
        Format::Exr => ExrFile::read(path)?.map(channel),
        Format::Pfm => {
            let image = read_pfm(path)?;
            if image.channels() != 1 {
                return Err(IoError::unsupported(path, "a map must be a one-channel (Pf) PFM"));
            }
            Ok(image.into_planes().remove(0))
        }
        _ => Err(IoError::unsupported(path, "maps are read from EXR or PFM files")),
    }
}

/// Channel names of an image written to EXR, by channel count.
fn colour_channel_names(path: &Path, channels: usize) -> Result<&'static [&'static str]> {
    match channels {
        1 => Ok(&["Y"]),
        2 => Ok(&["Y", "A"]),
        3 => Ok(&["R", "G", "B"]),
        4 => Ok(&["R", "G", "B", "A"]),
        other => Err(IoError::unsupported(path, format!("cannot name {other} channels (1 to 4)"))),
    }
}

/// Writes an image, atomically, in the format of `path`'s extension: EXR (channels `Y`,
/// `Y A`, `R G B` or `R G B A`), PNG (8/16 bits), PFM (1 or 3 channels).
pub fn write_image(path: &Path, image: &Image, options: &WriteOptions) -> Result<()> {
    match Format::from_extension(path) {
        Some(Format::Exr) => {
            let names = colour_channel_names(path, image.channels())?;
            let channels: Vec<(&str, &Plane)> = names.iter().copied().zip(image.planes()).collect();
            let sample_type = options.exr.sample_type.unwrap_or(SampleType::F16);
            write_exr_channels(path, &channels, options.exr.compression, sample_type)
        }
        Some(Format::Png) => write_png(path, image, options.png_depth),
        Some(Format::Pfm) => write_pfm(path, image),
        Some(Format::Jpeg | Format::Pnm) => {
            Err(IoError::unsupported(path, "JPEG and PNM are read, not written"))
        }
        None => Err(IoError::UnknownFormat { path: path.to_owned() }),
    }
}

/// Writes single-channel maps, atomically: as named channels of one EXR (f32 unless
/// `options.sample_type` says otherwise), or a single map as a one-channel PFM.
pub fn write_maps(path: &Path, maps: &[(&str, &Plane)], options: &ExrWriteOptions) -> Result<()> {
    match Format::from_extension(path) {
        Some(Format::Exr) => write_exr_channels(
            path,
            maps,
            options.compression,
            options.sample_type.unwrap_or(SampleType::F32),
        ),
        Some(Format::Pfm) => match maps {
            [(_, plane)] => {
                let image = Image::from_planes(vec![(*plane).clone()])
                    .map_err(|source| IoError::Core { path: path.to_owned(), source })?;
                write_pfm(path, &image)
            }
            _ => Err(IoError::unsupported(path, format!("a PFM holds one map, not {}", maps.len()))),
        },
        _ => Err(IoError::unsupported(path, "maps are written to .exr or .pfm files")),
    }
}

/// Writes named planes of one size as a new single-part scanline EXR whose display and data
/// windows are the planes' size at the origin.
pub(crate) fn write_exr_channels(
    path: &Path,
    channels: &[(&str, &Plane)],
    compression: Option<Compression>,
    sample_type: SampleType,
) -> Result<()> {
    let image = new_exr_image(path, channels, compression, sample_type)?;
    write_flat_image(path, image)
}

/// Builds a single-part `exr` image from named planes of one size.
pub(crate) fn new_exr_image(
    path: &Path,
    channels: &[(&str, &Plane)],
    compression: Option<Compression>,
    sample_type: SampleType,
) -> Result<FlatImage> {
    let Some((_, first)) = channels.first() else {
        return Err(IoError::unsupported(path, "nothing to write: no channels"));
    };
    let window = Window::from_size(first.width(), first.height());
    let mut list = Vec::with_capacity(channels.len());
    for (name, plane) in channels {
        check_channel_name(path, name)?;
        if plane.size() != first.size() {
            return Err(IoError::SizeMismatch {
                path: path.to_owned(),
                what: format!("channel {name}"),
                expected_width: first.width(),
                expected_height: first.height(),
                found_width: plane.width(),
                found_height: plane.height(),
            });
        }
        if list.iter().any(|c: &AnyChannel<_>| c.name == Text::new_or_panic(name)) {
            return Err(IoError::unsupported(path, format!("channel {name} given twice")));
        }
        list.push(AnyChannel::new(
            Text::new_or_panic(name),
            samples_on_window(plane, window, window, sample_type),
        ));
    }
    let encoding = new_file_encoding(compression);
    let layer = Layer::new(
        (window.width, window.height),
        LayerAttributes::default(),
        encoding,
        AnyChannels::sort(list.into()),
    );
    let attributes = exr::meta::header::ImageAttributes::new(layer.absolute_bounds());
    Ok(FlatImage::from_layers(attributes, vec![layer]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gradient(channels: usize) -> Image {
        Image::from_fn(7, 5, channels, |c, x, y| (c * 35 + y * 7 + x) as f32 / 128.0)
    }

    /// New files are increasing-Y scanlines: half colour, f32 maps, stereo files alike.
    #[test]
    fn new_files_are_increasing_y_scanlines() {
        use exr::meta::attribute::{LineOrder, SampleType as ExrType};
        let folder = tempfile::tempdir().unwrap();
        let (image, map) = (gradient(3), gradient(1).plane(0).clone());
        let [colour, maps, stereo] =
            ["colour", "maps", "stereo"].map(|name| folder.path().join(format!("{name}.exr")));
        write_image(&colour, &image, &WriteOptions::default()).unwrap();
        write_maps(&maps, &[("confidence.R", &map)], &ExrWriteOptions::default()).unwrap();
        crate::write_stereo(&stereo, &image, &image, None, &crate::StereoWriteOptions::default()).unwrap();
        for (path, sample_type) in [(colour, ExrType::F16), (maps, ExrType::F32), (stereo, ExrType::F16)] {
            let meta = exr::meta::MetaData::read_from_file(&path, false).unwrap();
            for header in &meta.headers {
                assert_eq!(header.blocks, exr::meta::BlockDescription::ScanLines, "{}", path.display());
                assert_eq!(header.line_order, LineOrder::Increasing, "{}", path.display());
                assert!(header.channels.list.iter().all(|c| c.sample_type == sample_type));
            }
        }
    }

    #[test]
    fn the_format_comes_from_the_first_bytes_before_the_extension() {
        let folder = tempfile::tempdir().unwrap();
        let disguised = folder.path().join("frame.png");
        write_image(&folder.path().join("frame.exr"), &gradient(3), &WriteOptions::default()).unwrap();
        std::fs::rename(folder.path().join("frame.exr"), &disguised).unwrap();
        assert_eq!(Format::of(&disguised).unwrap(), Format::Exr);
        assert_eq!(read_image(&disguised).unwrap(), gradient(3), "these values are exact in f16");
        assert_eq!(Format::of(&folder.path().join("new.pfm")).unwrap(), Format::Pfm, "a file to be written");
    }

    #[test]
    fn images_round_trip_through_every_written_format() {
        let folder = tempfile::tempdir().unwrap();
        for (name, channels) in [("a.exr", 1), ("b.exr", 3), ("c.exr", 4), ("d.pfm", 3), ("e.pfm", 1)] {
            let path = folder.path().join(name);
            write_image(&path, &gradient(channels), &WriteOptions::default()).unwrap();
            assert_eq!(read_image(&path).unwrap().channels(), channels.min(3), "{name}");
        }
        let f32_options = WriteOptions {
            exr: ExrWriteOptions { sample_type: Some(SampleType::F32), compression: Some(Compression::Piz) },
            ..WriteOptions::default()
        };
        let precise = Image::from_fn(7, 5, 3, |c, x, y| 1.0 / (1.0 + (c + x + y) as f32));
        let path = folder.path().join("f32.exr");
        write_image(&path, &precise, &f32_options).unwrap();
        assert_eq!(read_image(&path).unwrap(), precise);
        assert_eq!(ExrFile::read(&path).unwrap().compression(), Compression::Piz);
    }

    #[test]
    fn maps_round_trip_as_named_exr_channels_and_pfm() {
        let folder = tempfile::tempdir().unwrap();
        let disparity =
            Plane::from_fn(9, 4, |x, y| if x == y { f32::NAN } else { x as f32 * 0.37 - y as f32 });
        let confidence = Plane::from_fn(9, 4, |x, _| x as f32 / 8.0);
        let path = folder.path().join("maps.exr");
        write_maps(
            &path,
            &[("disparity.x", &disparity), ("confidence", &confidence)],
            &ExrWriteOptions::default(),
        )
        .unwrap();
        let same =
            |a: &Plane, b: &Plane| a.data().iter().zip(b.data()).all(|(u, v)| u.to_bits() == v.to_bits());
        assert!(same(&read_map(&path, "disparity.x").unwrap(), &disparity), "f32 by default, NaN kept");
        assert!(same(&read_map(&path, "confidence").unwrap(), &confidence));
        let pfm = folder.path().join("d.pfm");
        write_maps(&pfm, &[("d", &disparity)], &ExrWriteOptions::default()).unwrap();
        assert!(same(&read_map(&pfm, "ignored").unwrap(), &disparity));
    }

    #[test]
    fn check_size_names_the_data() {
        let err = check_size(Path::new("d.exr"), "left disparity", (4, 3), (4, 4)).unwrap_err();
        assert_eq!(err.to_string(), "d.exr: left disparity is 4x3, expected 4x4");
    }
}
