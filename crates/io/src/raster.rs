//! 8/16-bit raster formats through the `image` crate (PNG, JPEG, PNM), as `[0, 1]` floats.

use std::path::Path;

use image::ImageEncoder as _;
use interaxial_core::{Image, Plane};

use crate::atomic::write_atomically;
use crate::error::{IoError, Result};
use crate::format::{PngDepth, check_finite};

fn decode(path: &Path) -> Result<image::DynamicImage> {
    crate::format::expect_regular_file(path)?;
    let reader = image::ImageReader::open(path)
        .map_err(|source| IoError::Io { path: path.to_owned(), source })?
        .with_guessed_format()
        .map_err(|source| IoError::Io { path: path.to_owned(), source })?;
    if reader.format().is_none() {
        return Err(IoError::UnknownFormat { path: path.to_owned() });
    }
    reader.decode().map_err(|err| IoError::Decode { path: path.to_owned(), reason: err.to_string() })
}

/// Reads an 8- or 16-bit PNG, JPEG or PNM as RGB (or luminance) planes scaled to `[0, 1]`,
/// with its alpha as a last plane when it has one (RGBA, or luminance + alpha).
pub(crate) fn read_raster(path: &Path) -> Result<Image> {
    let decoded = decode(path)?;
    let colour = decoded.color();
    let channels = usize::from(if colour.has_color() { 3u8 } else { 1 }) + usize::from(colour.has_alpha());
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    let samples = match channels {
        1 => decoded.to_luma32f().into_raw(),
        2 => decoded.to_luma_alpha32f().into_raw(),
        3 => decoded.into_rgb32f().into_raw(),
        _ => decoded.into_rgba32f().into_raw(),
    };
    let planes = (0..channels)
        .map(|c| Plane::from_fn(width, height, |x, y| samples[(y * width + x) * channels + c]))
        .collect();
    Image::from_planes(planes).map_err(|source| IoError::Core { path: path.to_owned(), source })
}

/// Reads a Middlebury disparity map (grey PNG/PGM): disparity = value / `divisor`, 0 = unknown (NaN).
pub fn read_middlebury_disparity(path: &Path, divisor: f32) -> Result<Plane> {
    if !(divisor.is_finite() && divisor > 0.0) {
        return Err(IoError::unsupported(
            path,
            format!("disparity divisor must be positive and finite, not {divisor}"),
        ));
    }
    let decoded = decode(path)?;
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    let raw: Vec<f32> = if decoded.color().bytes_per_pixel() / decoded.color().channel_count() == 1 {
        decoded.into_luma8().into_raw().into_iter().map(f32::from).collect()
    } else {
        decoded.into_luma16().into_raw().into_iter().map(f32::from).collect()
    };
    Ok(Plane::from_fn(width, height, |x, y| {
        let value = raw[y * width + x];
        if value == 0.0 { f32::NAN } else { value / divisor }
    }))
}

/// Writes a 1 (grey), 2 (grey + alpha), 3 (RGB) or 4 (RGBA) channel image as an 8- or 16-bit
/// PNG, atomically. Samples are clamped to `[0, 1]`; NaN or infinite samples are an error.
pub fn write_png(path: &Path, image: &Image, depth: PngDepth) -> Result<()> {
    use image::ExtendedColorType as Colour;
    let colour = match (image.channels(), depth) {
        (1, PngDepth::Eight) => Colour::L8,
        (2, PngDepth::Eight) => Colour::La8,
        (3, PngDepth::Eight) => Colour::Rgb8,
        (4, PngDepth::Eight) => Colour::Rgba8,
        (1, PngDepth::Sixteen) => Colour::L16,
        (2, PngDepth::Sixteen) => Colour::La16,
        (3, PngDepth::Sixteen) => Colour::Rgb16,
        (4, PngDepth::Sixteen) => Colour::Rgba16,
        (channels, _) => {
            return Err(IoError::unsupported(path, format!("PNG holds 1 to 4 channels, not {channels}")));
        }
    };
    for (index, plane) in image.planes().iter().enumerate() {
        check_finite(path, &format!("channel {index}"), plane)?;
    }
    let (width, height) = image.size();
    let mut bytes = Vec::with_capacity(width * height * image.channels() * 2);
    for y in 0..height {
        for x in 0..width {
            for plane in image.planes() {
                let value = plane.get(x, y).clamp(0.0, 1.0);
                match depth {
                    PngDepth::Eight => bytes.push((value * 255.0).round() as u8),
                    // The encoder takes 16-bit samples in native byte order.
                    PngDepth::Sixteen => {
                        bytes.extend_from_slice(&((value * 65535.0).round() as u16).to_ne_bytes())
                    }
                }
            }
        }
    }
    let (width, height) = (
        u32::try_from(width).map_err(|_| IoError::unsupported(path, "image too wide for PNG"))?,
        u32::try_from(height).map_err(|_| IoError::unsupported(path, "image too tall for PNG"))?,
    );
    write_atomically(path, |out| {
        image::codecs::png::PngEncoder::new(out).write_image(&bytes, width, height, colour).map_err(|err| {
            IoError::Decode { path: path.to_owned(), reason: format!("PNG encoding failed: {err}") }
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_bit_png_round_trips_to_the_nearest_code() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("i.png");
        let image = Image::from_fn(5, 4, 3, |c, x, y| ((c * 20 + x * 4 + y) as f32 / 59.0).min(1.0));
        write_png(&path, &image, PngDepth::Sixteen).unwrap();
        let back = read_raster(&path).unwrap();
        for (a, b) in image.planes().iter().zip(back.planes()) {
            for (x, y) in a.data().iter().zip(b.data()) {
                assert!((x - y).abs() <= 0.5 / 65535.0 + 1e-7, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn alpha_is_read_as_a_last_plane() {
        let folder = tempfile::tempdir().unwrap();
        for channels in [2, 4] {
            let path = folder.path().join(format!("a{channels}.png"));
            let image = Image::from_fn(4, 3, channels, |c, x, y| (c * 12 + x * 3 + y) as f32 / 255.0);
            write_png(&path, &image, PngDepth::Eight).unwrap();
            let back = read_raster(&path).unwrap();
            assert_eq!(back.channels(), channels, "alpha is kept");
            let last = channels - 1;
            for (x, y) in image.plane(last).data().iter().zip(back.plane(last).data()) {
                assert!((x - y).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn eight_bit_grey_png_round_trips_exactly_on_codes() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("g.png");
        let image = Image::from_fn(4, 3, 1, |_, x, y| (x * 3 + y) as f32 * 17.0 / 255.0);
        write_png(&path, &image, PngDepth::Eight).unwrap();
        let back = read_raster(&path).unwrap();
        assert_eq!(back.channels(), 1);
        for (x, y) in image.plane(0).data().iter().zip(back.plane(0).data()) {
            assert!((x - y).abs() < 1e-6);
        }
    }

    #[test]
    fn nan_is_refused_and_nothing_is_written() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("n.png");
        let mut image = Image::zeros(3, 3, 3);
        image.plane_mut(1).set(2, 1, f32::NAN);
        let err = write_png(&path, &image, PngDepth::Eight).unwrap_err();
        assert!(matches!(err, IoError::NonFinite { count: 1, x: 2, y: 1, .. }), "{err}");
        assert_eq!(std::fs::read_dir(folder.path()).unwrap().count(), 0);
    }
}
