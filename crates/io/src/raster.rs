//! 8/16-bit raster formats through the `image` crate (PNG, JPEG, PNM), as `[0, 1]` floats.

use std::path::Path;

use interaxial_core::{Image, Plane};

use crate::error::{IoError, Result};

fn decode(path: &Path) -> Result<image::DynamicImage> {
    let reader = image::ImageReader::open(path)
        .map_err(|source| IoError::Io { path: path.to_owned(), source })?
        .with_guessed_format()
        .map_err(|source| IoError::Io { path: path.to_owned(), source })?;
    if reader.format().is_none() {
        return Err(IoError::UnknownFormat { path: path.to_owned() });
    }
    reader.decode().map_err(|err| IoError::Decode { path: path.to_owned(), reason: err.to_string() })
}

/// Reads an 8- or 16-bit PNG, JPEG or PNM as RGB (or luminance) planes scaled to `[0, 1]`.
pub fn read_image(path: &Path) -> Result<Image> {
    let decoded = decode(path)?;
    let channels = if decoded.color().has_color() { 3 } else { 1 };
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    let samples =
        if channels == 3 { decoded.into_rgb32f().into_raw() } else { decoded.to_luma32f().into_raw() };
    let planes = (0..channels)
        .map(|c| Plane::from_fn(width, height, |x, y| samples[(y * width + x) * channels + c]))
        .collect();
    Image::from_planes(planes).map_err(|source| IoError::Core { path: path.to_owned(), source })
}

/// Reads a Middlebury disparity map (grey PNG/PGM): disparity = value / `divisor`, 0 = unknown (NaN).
pub fn read_middlebury_disparity(path: &Path, divisor: f32) -> Result<Plane> {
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
