//! The colour space of a file's values, and the conversion to and from the scene-linear values
//! the pipeline works on (as Nuke's Read and Write nodes do).
//!
//! [`ColourSpace::of_format`] is the default by file type: **linear** for EXR and PFM (float
//! formats hold scene-linear light), **sRGB** for 8/16-bit PNG, JPEG and PNM. Reading an sRGB
//! file decodes its code values to linear ([`ColourSpace::to_linear`]); writing one encodes
//! linear values back ([`ColourSpace::from_linear`]), with the exact IEC 61966-2-1 curve of
//! [`interaxial_core::colour`] (mirrored below 0, the power curve continued above 1; an 8/16-bit
//! file then clamps to `[0, 1]`). 8-bit codes round-trip exactly. For linear files both are
//! the identity: the image is returned untouched, bit for bit. Colour management beyond these
//! two spaces (OCIO configs, ACES, camera log curves) belongs to the host application.

use std::borrow::Cow;

use interaxial_core::Image;
use interaxial_core::colour::{map_samples, srgb_decode, srgb_encode};

use crate::format::Format;

/// The encoding of a file's colour values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourSpace {
    /// Scene-linear light: no conversion.
    Linear,
    /// sRGB-encoded (IEC 61966-2-1) code values.
    Srgb,
}

impl ColourSpace {
    /// Every colour space, in the order the docs list them.
    pub const ALL: [Self; 2] = [Self::Linear, Self::Srgb];

    /// The word pipeline files use for it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Srgb => "srgb",
        }
    }

    /// The colour space named `name` (`linear`, `srgb`), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|space| space.name() == name)
    }

    /// The default for a file format: linear for EXR and PFM, sRGB for PNG, JPEG and PNM.
    pub const fn of_format(format: Format) -> Self {
        match format {
            Format::Exr | Format::Pfm => Self::Linear,
            Format::Png | Format::Jpeg | Format::Pnm => Self::Srgb,
        }
    }

    /// A file's values in this space, as scene-linear values.
    pub fn to_linear(self, image: Image) -> Image {
        match self {
            Self::Linear => image,
            Self::Srgb => map_samples(&image, srgb_decode),
        }
    }

    /// Scene-linear values, encoded in this space for writing (borrowed when linear).
    pub fn from_linear(self, image: &Image) -> Cow<'_, Image> {
        match self {
            Self::Linear => Cow::Borrowed(image),
            Self::Srgb => Cow::Owned(map_samples(image, srgb_encode)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{PngDepth, WriteOptions, read_image, write_image};

    #[test]
    fn defaults_follow_the_file_type_and_names_round_trip() {
        assert_eq!(ColourSpace::of_format(Format::Exr), ColourSpace::Linear);
        assert_eq!(ColourSpace::of_format(Format::Pfm), ColourSpace::Linear);
        for format in [Format::Png, Format::Jpeg, Format::Pnm] {
            assert_eq!(ColourSpace::of_format(format), ColourSpace::Srgb);
        }
        for space in ColourSpace::ALL {
            assert_eq!(ColourSpace::from_name(space.name()), Some(space));
        }
        assert_eq!(ColourSpace::from_name("rec709"), None);
    }

    #[test]
    fn every_8_and_16_bit_code_survives_a_round_trip_through_linear() {
        let folder = tempfile::tempdir().unwrap();
        for (depth, levels, name) in
            [(PngDepth::Eight, 255.0, "8.png"), (PngDepth::Sixteen, 65535.0, "16.png")]
        {
            let codes =
                Image::from_fn(256, 4, 1, |_, x, y| ((x * 4 + y) as f32 / 1023.0 * levels).round() / levels);
            let path = folder.path().join(name);
            let options = WriteOptions { png_depth: depth, ..WriteOptions::default() };
            write_image(&path, &codes, &options).unwrap();
            let linear = ColourSpace::Srgb.to_linear(read_image(&path).unwrap());
            let again = folder.path().join(format!("again-{name}"));
            write_image(&again, &ColourSpace::Srgb.from_linear(&linear), &options).unwrap();
            assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&again).unwrap(), "{name}");
        }
    }

    #[test]
    fn linear_is_the_identity_bit_for_bit() {
        let image = Image::from_fn(3, 2, 3, |c, x, y| (c + x * y) as f32 * 0.37 - 0.5);
        let bits = |image: &Image| -> Vec<u32> {
            image.planes().iter().flat_map(|p| p.data().iter().map(|v| v.to_bits())).collect()
        };
        assert_eq!(bits(&ColourSpace::Linear.to_linear(image.clone())), bits(&image));
        assert_eq!(bits(&ColourSpace::Linear.from_linear(&image)), bits(&image));
    }
}
