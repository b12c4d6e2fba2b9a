//! Decoding EXR files that may be damaged or hostile, in bounded time and memory.
//!
//! Three defences, in order:
//! 1. the headers are read first, checked ([`crate::exr_header`]: valid, supported, a display
//!    window of bounded size), and every layer's decoded size is checked against what the
//!    file's size can hold under its compression ([`check_plausible_size`]), before any pixel
//!    buffer is allocated;
//! 2. the pixels are decoded chunk by chunk, in parallel on the caller's rayon pool
//!    ([`crate::exr_chunks`]; the crate's own parallel decoder would build a pool per file);
//! 3. a panic inside the decoder is caught here, at the I/O boundary, and becomes
//!    [`IoError::DecoderPanic`] naming the file.

use std::io::Cursor;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use exr::compression::Compression as ExrCompression;
use exr::image::FlatImage;
use exr::meta::MetaData;
use exr::meta::header::Header;

use crate::error::{IoError, Result};

/// Bytes every file may decode to regardless of its size (headers of tiny valid images).
const SIZE_SLACK_BYTES: u64 = 1 << 16;

/// The largest decoded-to-stored ratio each compression can reach, rounded up generously.
/// Deflate cannot exceed 1032:1; RLE stores at most 128 equal bytes in 2; B44 packs a 4×4
/// block of halves into at least 3 bytes (f32/u32 channels stay raw); PIZ's run-length
/// Huffman code stays well below deflate's ratio. DWA stores constant 8×8 blocks as one
/// deflated DC value, so its bound is 64 times deflate's.
fn max_expansion(compression: ExrCompression) -> u64 {
    match compression {
        ExrCompression::Uncompressed => 1,
        ExrCompression::RLE => 64,
        ExrCompression::B44 | ExrCompression::B44A => 16,
        ExrCompression::ZIP1 | ExrCompression::ZIP16 | ExrCompression::PIZ => 1100,
        ExrCompression::PXR24 => 1500,
        _ => 64 * 1100,
    }
}

/// Bytes of pixel data a layer's largest resolution level decodes to (saturating).
fn decoded_bytes(header: &Header) -> u64 {
    let (width, height) = (header.layer_size.x() as u64, header.layer_size.y() as u64);
    header.channels.list.iter().fold(0u64, |total, channel| {
        let (sx, sy) = (channel.sampling.x().max(1) as u64, channel.sampling.y().max(1) as u64);
        let samples = width.div_ceil(sx).saturating_mul(height.div_ceil(sy));
        total.saturating_add(samples.saturating_mul(channel.sample_type.bytes_per_sample() as u64))
    })
}

/// Refuses headers that announce more pixel data than the file could possibly hold.
pub(crate) fn check_plausible_size(path: &Path, file_bytes: u64, headers: &[Header]) -> Result<()> {
    let refuse = |announced_bytes: u64, reason: String| IoError::ImplausibleSize {
        path: path.to_owned(),
        announced_bytes,
        file_bytes,
        reason,
    };
    let mut total = 0u64;
    for (index, header) in headers.iter().enumerate() {
        if header.deep {
            return Err(IoError::unsupported(
                path,
                format!("part {index} holds deep data, which is not supported"),
            ));
        }
        let offset_table_bytes = (header.chunk_count as u64).saturating_mul(8);
        if offset_table_bytes > file_bytes {
            return Err(refuse(
                offset_table_bytes,
                format!(
                    "part {index} lists {} chunks, whose offset table alone exceeds the file",
                    header.chunk_count
                ),
            ));
        }
        let bytes = decoded_bytes(header);
        let limit =
            file_bytes.saturating_mul(max_expansion(header.compression)).saturating_add(SIZE_SLACK_BYTES);
        if bytes > limit {
            return Err(refuse(
                bytes,
                format!(
                    "part {index} is {}x{} with {} channels under {}",
                    header.layer_size.x(),
                    header.layer_size.y(),
                    header.channels.list.len(),
                    header.compression
                ),
            ));
        }
        total = total.saturating_add(bytes);
    }
    let limit = file_bytes.saturating_mul(64 * 1100).saturating_add(SIZE_SLACK_BYTES);
    if total > limit {
        return Err(refuse(total, "all parts together".into()));
    }
    Ok(())
}

/// Runs decoder code, turning a panic into [`IoError::DecoderPanic`] for `path`.
///
/// With `exr` 1.74.3 no file of OpenEXR's damaged-file corpus (`openexr/Damaged/`, 75 files,
/// checked with the test build, whose overflow checks turn arithmetic overflow into panics too)
/// panics the decoder once the size check has run; without that check
/// `openexr_2.2.0_memory_allocation_error_2_exr` (23 million chunks announced in a 20 kB file)
/// makes it request 590 GB, an abort no `catch_unwind` could stop. The guard stays for fuzzed
/// files outside the corpus (the decoder indexes buffers with sizes read from the file), because
/// no panic may reach a host application through the plugin.
pub(crate) fn catch_decoder_panic<T>(path: &Path, decode: impl FnOnce() -> Result<T>) -> Result<T> {
    catch_panic(decode)
        .unwrap_or_else(|message| Err(IoError::DecoderPanic { path: path.to_owned(), message }))
}

/// Runs encoder code, turning a panic into an error for `path` (no panic may leave the crate).
pub(crate) fn catch_encoder_panic<T>(path: &Path, encode: impl FnOnce() -> Result<T>) -> Result<T> {
    catch_panic(encode).unwrap_or_else(|message| {
        Err(IoError::unsupported(path, format!("the EXR encoder failed ({message})")))
    })
}

/// Runs `work`, returning its panic message if it panics.
fn catch_panic<T>(work: impl FnOnce() -> T) -> std::result::Result<T, String> {
    catch_unwind(AssertUnwindSafe(work)).map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|text| (*text).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into())
    })
}

/// Reads the headers of an EXR file held in memory and validates them as the `exr` writer
/// would (so that an input the pipeline accepts can be written back).
pub(crate) fn read_headers(path: &Path, bytes: &[u8]) -> Result<Vec<Header>> {
    catch_decoder_panic(path, || {
        let meta =
            MetaData::read_from_buffered(Cursor::new(bytes), false).map_err(|e| IoError::exr(path, e))?;
        MetaData::validate(&meta.headers, true).map_err(|e| IoError::exr(path, e))?;
        Ok(meta.headers.into_vec())
    })
}

/// Reads every part and channel (largest resolution level, flat data) of an EXR file with all
/// attributes, after checking that its headers are plausible for its size.
pub(crate) fn decode_exr(path: &Path) -> Result<FlatImage> {
    let mut bytes = KEPT_FILE.lock().map(|mut kept| std::mem::take(&mut *kept)).unwrap_or_default();
    let image =
        crate::format::read_regular_file_into(path, &mut bytes).and_then(|()| decode_bytes(path, &bytes));
    if bytes.capacity() <= MAX_KEPT_FILE_BYTES
        && let Ok(mut kept) = KEPT_FILE.lock()
        && kept.capacity() < bytes.capacity()
    {
        *kept = bytes;
    }
    image
}

/// The largest file buffer kept for the next read.
const MAX_KEPT_FILE_BYTES: usize = 256 << 20;

/// The bytes of the last file read, kept so that the next read (the next frame) fills memory
/// that is already mapped instead of faulting in fresh pages. A read that finds it taken (reads
/// on several threads at once) uses a buffer of its own.
static KEPT_FILE: std::sync::Mutex<Vec<u8>> = std::sync::Mutex::new(Vec::new());

/// [`decode_exr`] of a file's bytes.
fn decode_bytes(path: &Path, bytes: &[u8]) -> Result<FlatImage> {
    if !bytes.starts_with(&exr::meta::magic_number::BYTES) {
        return Err(IoError::Decode {
            path: path.to_owned(),
            reason: "not an OpenEXR file (bad magic number)".into(),
        });
    }
    let headers = read_headers(path, bytes)?;
    crate::exr_header::check_headers(path, bytes, &headers)?;
    check_plausible_size(path, bytes.len() as u64, &headers)?;
    catch_decoder_panic(path, || crate::exr_chunks::decode(bytes).map_err(|e| IoError::exr(path, e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decoder_panic_becomes_an_error_naming_the_file() {
        let err = catch_decoder_panic(Path::new("shot.0001.exr"), || -> Result<()> {
            panic!("index out of bounds")
        })
        .unwrap_err();
        assert!(matches!(err, IoError::DecoderPanic { .. }), "{err}");
        assert_eq!(err.to_string(), "shot.0001.exr: damaged file: the decoder failed (index out of bounds)");
    }

    /// A constant image is the best case of every compression: each must still read, i.e. its
    /// real expansion stays within the bound (printed with `--nocapture`).
    #[test]
    fn constant_images_compress_within_the_bounds() {
        use crate::exr_file::{Compression, ExrFile, ExrWriteOptions, SampleType};
        let folder = tempfile::tempdir().unwrap();
        let plane = interaxial_core::Plane::filled(512, 512, 0.25);
        for compression in Compression::ALL {
            let path = folder.path().join(format!("{compression}.exr"));
            let options =
                ExrWriteOptions { compression: Some(compression), sample_type: Some(SampleType::F16) };
            crate::format::write_maps(&path, &[("R", &plane), ("G", &plane)], &options).unwrap();
            let file_bytes = std::fs::metadata(&path).unwrap().len();
            let ratio = (512 * 512 * 2 * 2) as f64 / file_bytes as f64;
            println!("{compression}: {file_bytes} bytes, expansion {ratio:.0}");
            let file = ExrFile::read(&path).unwrap_or_else(|err| panic!("{compression}: {err}"));
            assert!(ratio < max_expansion(compression.to_exr()) as f64, "{compression}: {ratio}");
            assert!((file.map("G").unwrap().get(511, 511) - 0.25).abs() < 1e-3, "{compression}");
        }
    }

    #[test]
    fn expansion_bounds_follow_the_compression() {
        assert_eq!(max_expansion(ExrCompression::Uncompressed), 1);
        assert!(max_expansion(ExrCompression::ZIP16) >= 1032, "deflate reaches 1032:1");
        assert!(max_expansion(ExrCompression::DWAA(None)) > max_expansion(ExrCompression::ZIP16));
    }
}
