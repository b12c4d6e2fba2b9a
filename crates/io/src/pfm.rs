//! PFM (portable float map): `PF` (RGB) or `Pf` (grey) header, width and height, then a scale
//! whose sign gives the byte order (negative = little-endian), then `f32` rows from the
//! bottom of the image to the top. Written little-endian with scale `-1`.

use std::fs::File;
use std::io::{ErrorKind, Read, Seek, SeekFrom, Write};
use std::path::Path;

use interaxial_core::{Image, Plane};
use rayon::prelude::*;

use crate::atomic::write_atomically;
use crate::error::{IoError, Result};
use crate::format::expect_regular_file;

/// The longest header this reader accepts (three short text lines).
const MAX_HEADER_BYTES: usize = 256;

struct Header {
    channels: usize,
    width: usize,
    height: usize,
    little_endian: bool,
    data_offset: usize,
}

fn decode_error(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Decode { path: path.to_owned(), reason: reason.into() }
}

/// Splits the header into its four whitespace-separated tokens and finds where the samples start
/// (one whitespace byte after the scale).
fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let mut tokens = Vec::with_capacity(4);
    let mut position = 0;
    while tokens.len() < 4 {
        while position < bytes.len() && bytes[position].is_ascii_whitespace() {
            position += 1;
        }
        let start = position;
        while position < bytes.len() && !bytes[position].is_ascii_whitespace() {
            position += 1;
        }
        if start == position || position >= bytes.len().min(MAX_HEADER_BYTES) {
            return Err(IoError::Truncated { path: path.to_owned(), reason: "incomplete PFM header".into() });
        }
        tokens.push(String::from_utf8_lossy(&bytes[start..position]).into_owned());
    }
    let channels = match tokens[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        other => return Err(decode_error(path, format!("not a PFM file (magic {other:?})"))),
    };
    let dimension = |token: &str, what: &str| {
        token
            .parse::<usize>()
            .ok()
            .filter(|&value| value > 0)
            .ok_or_else(|| decode_error(path, format!("bad PFM {what} {token:?}")))
    };
    let width = dimension(&tokens[1], "width")?;
    let height = dimension(&tokens[2], "height")?;
    let scale: f32 = tokens[3]
        .parse()
        .ok()
        .filter(|value: &f32| value.is_finite() && *value != 0.0)
        .ok_or_else(|| decode_error(path, format!("bad PFM scale {:?}", tokens[3])))?;
    Ok(Header { channels, width, height, little_endian: scale < 0.0, data_offset: position + 1 })
}

/// Rows of output converted per parallel task: enough to amortise a task, few enough to share
/// an HD map between the threads.
const ROWS_PER_TASK: usize = 16;

/// Bytes of samples read at a time into the one reused buffer (whole rows, at least one): the
/// buffer stays in cache and the file is never held whole.
const READ_BYTES: usize = 1 << 20;

/// Converts `data` (`rows` file rows, bottom row first, `channels` interleaved `f32` per
/// pixel) into channel `channel` of the same rows of a top-first plane, `out`, rows in
/// parallel on the caller's rayon pool.
fn decode_rows(
    data: &[u8],
    out: &mut [f32],
    width: usize,
    channels: usize,
    channel: usize,
    decode: impl Fn([u8; 4]) -> f32 + Sync,
) {
    out.par_chunks_mut(width)
        .rev()
        .zip(data.par_chunks_exact(width * channels * 4))
        .with_min_len(ROWS_PER_TASK)
        .for_each(|(out, row)| {
            for (value, pixel) in out.iter_mut().zip(row.chunks_exact(channels * 4)) {
                let sample = &pixel[channel * 4..channel * 4 + 4];
                *value = decode([sample[0], sample[1], sample[2], sample[3]]);
            }
        });
}

/// The first bytes of the file (at most [`MAX_HEADER_BYTES`]), where the header is.
fn read_head(path: &Path, file: &mut File) -> Result<Vec<u8>> {
    let mut head = Vec::with_capacity(MAX_HEADER_BYTES);
    Read::by_ref(file)
        .take(MAX_HEADER_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|source| IoError::io(path, source))?;
    Ok(head)
}

/// Reads a PFM file: one plane for `Pf`, three for `PF`, top row first. The samples are read a
/// few rows at a time and converted in parallel.
pub fn read_pfm(path: &Path) -> Result<Image> {
    expect_regular_file(path)?;
    let mut file = File::open(path).map_err(|source| IoError::io(path, source))?;
    let header = parse_header(path, &read_head(path, &mut file)?)?;
    let file_bytes = file.metadata().map_err(|source| IoError::io(path, source))?.len();
    let samples = header
        .width
        .checked_mul(header.height)
        .and_then(|pixels| pixels.checked_mul(header.channels))
        .ok_or_else(|| decode_error(path, "PFM size overflows"))?;
    let expected = samples.checked_mul(4).and_then(|n| n.checked_add(header.data_offset));
    if expected.is_none_or(|expected| file_bytes < expected as u64) {
        return Err(IoError::Truncated {
            path: path.to_owned(),
            reason: format!(
                "a {}x{} PFM with {} channel(s) needs {} bytes of samples, the file has {}",
                header.width,
                header.height,
                header.channels,
                samples.saturating_mul(4),
                file_bytes.saturating_sub(header.data_offset as u64)
            ),
        });
    }
    let (width, height, channels) = (header.width, header.height, header.channels);
    file.seek(SeekFrom::Start(header.data_offset as u64)).map_err(|source| IoError::io(path, source))?;
    let row_bytes = width * channels * 4;
    let rows_per_read = (READ_BYTES / row_bytes).clamp(1, height);
    let mut buffer = vec![0u8; rows_per_read * row_bytes];
    let mut planes = vec![vec![0.0f32; width * height]; channels];
    // File rows run bottom to top: file rows `done..done + rows` are the plane's rows
    // `height - done - rows..height - done`.
    let mut done = 0;
    while done < height {
        let rows = rows_per_read.min(height - done);
        let data = &mut buffer[..rows * row_bytes];
        file.read_exact(data).map_err(|source| match source.kind() {
            ErrorKind::UnexpectedEof => {
                IoError::Truncated { path: path.to_owned(), reason: "the samples end early".into() }
            }
            _ => IoError::io(path, source),
        })?;
        let out_rows = (height - done - rows) * width..(height - done) * width;
        for (channel, plane) in planes.iter_mut().enumerate() {
            let out = &mut plane[out_rows.clone()];
            if header.little_endian {
                decode_rows(data, out, width, channels, channel, f32::from_le_bytes);
            } else {
                decode_rows(data, out, width, channels, channel, f32::from_be_bytes);
            }
        }
        done += rows;
    }
    planes
        .into_iter()
        .map(|data| Plane::from_vec(width, height, data))
        .collect::<std::result::Result<Vec<_>, _>>()
        .and_then(Image::from_planes)
        .map_err(|source| IoError::Core { path: path.to_owned(), source })
}

/// Writes a 1- or 3-channel image as PFM (little-endian), atomically.
pub fn write_pfm(path: &Path, image: &Image) -> Result<()> {
    let channels = image.channels();
    let magic = match channels {
        1 => "Pf",
        3 => "PF",
        other => {
            return Err(IoError::unsupported(path, format!("PFM holds 1 or 3 channels, not {other}")));
        }
    };
    let (width, height) = image.size();
    let mut bytes = Vec::with_capacity(32 + width * height * channels * 4);
    bytes.extend_from_slice(format!("{magic}\n{width} {height}\n-1.0\n").as_bytes());
    for y in (0..height).rev() {
        for x in 0..width {
            for plane in image.planes() {
                bytes.extend_from_slice(&plane.get(x, y).to_le_bytes());
            }
        }
    }
    write_atomically(path, |out| out.write_all(&bytes).map_err(|source| IoError::io(path, source)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_and_rows_are_bottom_up() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("d.pfm");
        let image = Image::from_fn(3, 2, 1, |_, x, y| (10 * y + x) as f32 + 0.25);
        write_pfm(&path, &image).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let data_start = bytes.len() - 6 * 4;
        // The first stored row is the bottom one (y = 1).
        assert_eq!(f32::from_le_bytes(bytes[data_start..data_start + 4].try_into().unwrap()), 10.25);
        assert_eq!(read_pfm(&path).unwrap(), image);
    }

    #[test]
    fn big_endian_files_are_read() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("be.pfm");
        let mut bytes = b"Pf\n2 1\n1.0\n".to_vec();
        bytes.extend_from_slice(&1.5f32.to_be_bytes());
        bytes.extend_from_slice(&(-2.0f32).to_be_bytes());
        std::fs::write(&path, bytes).unwrap();
        assert_eq!(read_pfm(&path).unwrap().plane(0).data(), &[1.5, -2.0]);
    }

    #[test]
    fn three_channel_big_endian_rows_are_flipped_and_deinterleaved() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("rgb.pfm");
        // Rows of 12 kB: several reads of whole rows, the last one short.
        let (width, height) = (1000, 203);
        let mut bytes = format!("PF\n{width} {height}\n1.0\n").into_bytes();
        let value = |c: usize, x: usize, y: usize| (1_000_000 * c + 1000 * y + x) as f32;
        for y in (0..height).rev() {
            for x in 0..width {
                for c in 0..3 {
                    bytes.extend_from_slice(&value(c, x, y).to_be_bytes());
                }
            }
        }
        std::fs::write(&path, bytes).unwrap();
        let image = read_pfm(&path).unwrap();
        assert_eq!(image, Image::from_fn(width, height, 3, value));
    }

    #[test]
    fn truncated_files_are_refused_before_allocating() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("t.pfm");
        std::fs::write(&path, b"PF\n100000 100000\n-1.0\n\0\0\0\0").unwrap();
        let err = read_pfm(&path).unwrap_err();
        assert!(matches!(err, IoError::Truncated { .. }), "{err}");
        assert!(err.to_string().contains("t.pfm"), "{err}");
    }
}
