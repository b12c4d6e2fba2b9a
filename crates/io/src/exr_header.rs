//! What an EXR file's headers must satisfy before anything is allocated for its pixels, beyond
//! the size check of [`crate::exr_guard`]:
//!
//! - (checked as they are read, by [`crate::exr_guard::read_headers`]) every attribute the
//!   `exr` writer checks (pixel aspect ratio, screen window width, line order…) is valid, so a
//!   bad input is refused naming the input, not the output it would have been copied to;
//! - no part of a multi-part file has an empty name (parts are told apart by name);
//! - no window is inverted (`xMax < xMin`): the decoder would silently swap the corners;
//! - the compression is one this crate decodes (not HTJ2K);
//! - the display window, on whose grid every plane is allocated, is at most
//!   [`MAX_DISPLAY_SIDE`] pixels on a side and [`MAX_DISPLAY_PIXELS`] in all.

use std::path::Path;

use exr::compression::Compression as ExrCompression;
use exr::meta::header::Header;

use crate::error::{IoError, Result};

/// The widest and tallest display window read (OpenEXR's own tools stop far below `i32`).
pub const MAX_DISPLAY_SIDE: usize = 32_768;
/// The most pixels a display window may hold: 8192 × 8192 (8K UHD is 33 million), so that a
/// plane of the frame takes at most 256 MiB.
pub const MAX_DISPLAY_PIXELS: usize = 8192 * 8192;

/// Refuses headers that are invalid, unsupported or too large to allocate planes for.
pub(crate) fn check_headers(path: &Path, bytes: &[u8], headers: &[Header]) -> Result<()> {
    check_windows_not_inverted(path, bytes)?;
    for (index, header) in headers.iter().enumerate() {
        let empty_name =
            header.own_attributes.layer_name.as_ref().is_some_and(|name| name.as_slice().is_empty());
        if headers.len() > 1 && empty_name {
            return Err(IoError::Decode {
                path: path.to_owned(),
                reason: format!("invalid header: part {index} has an empty name"),
            });
        }
        if matches!(header.compression, ExrCompression::HTJ2K32 | ExrCompression::HTJ2K256) {
            return Err(IoError::unsupported(
                path,
                format!("part {index} uses {}, which is not supported", header.compression),
            ));
        }
    }
    if let Some(header) = headers.first() {
        let size = header.shared_attributes.display_window.size;
        check_display_window(path, (size.width(), size.height()))?;
    }
    Ok(())
}

/// Refuses a display window past [`MAX_DISPLAY_SIDE`] or [`MAX_DISPLAY_PIXELS`].
fn check_display_window(path: &Path, (width, height): (usize, usize)) -> Result<()> {
    if width > MAX_DISPLAY_SIDE
        || height > MAX_DISPLAY_SIDE
        || width.saturating_mul(height) > MAX_DISPLAY_PIXELS
    {
        return Err(IoError::unsupported(
            path,
            format!(
                "display window {width}x{height} is too large (at most {MAX_DISPLAY_SIDE} pixels a side \
                 and {MAX_DISPLAY_PIXELS} pixels)"
            ),
        ));
    }
    Ok(())
}

/// Refuses a `dataWindow` or `displayWindow` whose maximum corner is left of or above its
/// minimum, as OpenEXR does (the `exr` crate would swap the corners).
fn check_windows_not_inverted(path: &Path, bytes: &[u8]) -> Result<()> {
    for attribute in raw_attributes(bytes) {
        let is_window = matches!(attribute.name, b"dataWindow" | b"displayWindow");
        if !is_window || attribute.type_name != b"box2i" || attribute.value.len() != 16 {
            continue;
        }
        let corner = |index: usize| {
            let start = index * 4;
            i32::from_le_bytes(attribute.value[start..start + 4].try_into().expect("4 bytes"))
        };
        let (x_min, y_min, x_max, y_max) = (corner(0), corner(1), corner(2), corner(3));
        if x_max < x_min || y_max < y_min {
            return Err(IoError::Decode {
                path: path.to_owned(),
                reason: format!(
                    "invalid header: {} ({x_min}, {y_min})–({x_max}, {y_max}) is inverted",
                    String::from_utf8_lossy(attribute.name)
                ),
            });
        }
    }
    Ok(())
}

/// One attribute as stored in a header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct RawAttribute<'a> {
    name: &'a [u8],
    type_name: &'a [u8],
    value: &'a [u8],
}

/// The attributes of every header of an EXR file, as stored; stops quietly where the bytes
/// stop making sense (the `exr` decoder has already read these headers).
fn raw_attributes(bytes: &[u8]) -> Vec<RawAttribute<'_>> {
    const MULTIPART_FLAG: u32 = 0x1000;
    let Some(version) = bytes.get(4..8) else { return Vec::new() };
    let multipart = u32::from_le_bytes(version.try_into().expect("4 bytes")) & MULTIPART_FLAG != 0;
    let mut attributes = Vec::new();
    let mut rest = &bytes[8..];
    loop {
        match rest.first() {
            None => break,
            Some(0) => {
                // The end of a header; a multi-part file ends its headers with an empty one.
                rest = &rest[1..];
                if !multipart || rest.first() == Some(&0) {
                    break;
                }
            }
            Some(_) => {
                let Some((attribute, after)) = raw_attribute(rest) else { break };
                attributes.push(attribute);
                rest = after;
            }
        }
    }
    attributes
}

/// The null-terminated text at the start of `bytes` and what follows it.
fn split_text(bytes: &[u8]) -> Option<(&[u8], &[u8])> {
    let end = bytes.iter().position(|&b| b == 0)?;
    Some((&bytes[..end], &bytes[end + 1..]))
}

/// The attribute at the start of `bytes` (`name\0type\0size value`) and what follows it.
fn raw_attribute(bytes: &[u8]) -> Option<(RawAttribute<'_>, &[u8])> {
    let (name, rest) = split_text(bytes)?;
    let (type_name, rest) = split_text(rest)?;
    let size = usize::try_from(i32::from_le_bytes(rest.get(..4)?.try_into().ok()?)).ok()?;
    let value = rest.get(4..4 + size)?;
    Some((RawAttribute { name, type_name, value }, &rest[4 + size..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn attribute(name: &str, type_name: &str, value: &[u8]) -> Vec<u8> {
        let mut bytes = [name.as_bytes(), b"\0", type_name.as_bytes(), b"\0"].concat();
        bytes.extend((value.len() as i32).to_le_bytes());
        bytes.extend(value);
        bytes
    }

    fn window(corners: [i32; 4]) -> Vec<u8> {
        corners.iter().flat_map(|c| c.to_le_bytes()).collect()
    }

    #[test]
    fn raw_attributes_walk_every_header_of_a_multi_part_file() {
        let mut bytes = [exr::meta::magic_number::BYTES.to_vec(), 0x1002u32.to_le_bytes().to_vec()].concat();
        bytes.extend(attribute("name", "string", b"left"));
        bytes.push(0);
        bytes.extend(attribute("displayWindow", "box2i", &window([0, 0, 9, 9])));
        bytes.extend([0, 0, 1, 2, 3]);
        let names: Vec<&[u8]> = raw_attributes(&bytes).iter().map(|a| a.name).collect();
        assert_eq!(names, [b"name".as_slice(), b"displayWindow"]);
        assert!(check_windows_not_inverted(Path::new("a.exr"), &bytes).is_ok());
    }

    #[test]
    fn an_inverted_window_is_named() {
        let mut bytes = [exr::meta::magic_number::BYTES.to_vec(), 2u32.to_le_bytes().to_vec()].concat();
        bytes.extend(attribute("displayWindow", "box2i", &window([2047, 1555, 0, 0])));
        bytes.push(0);
        let err = check_windows_not_inverted(Path::new("a.exr"), &bytes).unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.exr: cannot decode: invalid header: displayWindow (2047, 1555)–(0, 0) is inverted"
        );
    }

    #[test]
    fn an_empty_part_name_is_refused_in_a_multi_part_file() {
        use exr::meta::attribute::{ChannelDescription, SampleType, Text};
        let channels =
            || exr::prelude::SmallVec::from_vec(vec![ChannelDescription::named("R", SampleType::F16)]);
        let named = |name: &str| Header::new(Text::from(name), (4, 4), channels());
        let path = Path::new("parts.exr");
        assert!(check_headers(path, &[], &[named("left"), named("right")]).is_ok());
        assert!(check_headers(path, &[], &[named("")]).is_ok(), "one part needs no name");
        let err = check_headers(path, &[], &[named("left"), named("")]).unwrap_err();
        assert_eq!(err.to_string(), "parts.exr: cannot decode: invalid header: part 1 has an empty name");
    }

    #[test]
    fn display_windows_past_the_limits_are_refused() {
        let path = Path::new("a.exr");
        assert!(check_display_window(path, (8192, 8192)).is_ok());
        assert!(check_display_window(path, (MAX_DISPLAY_SIDE, 2048)).is_ok());
        for size in [(65536, 1), (1, MAX_DISPLAY_SIDE + 1), (2048, 99521), (8193, 8192)] {
            let err = check_display_window(path, size).unwrap_err();
            assert!(err.to_string().contains("is too large (at most 32768 pixels a side"), "{err}");
        }
    }
}
