//! EXR pixel chunks decompressed and compressed in parallel on the caller's rayon pool.
//!
//! The `exr` crate's own parallel mode builds a thread pool per file; here the file's chunks
//! go through `exr`'s block API instead: read in file order, decompressed (or compressed)
//! batch by batch with `rayon` on whatever pool runs the caller (the run's pool, so a frame's
//! I/O shares the threads of its stages), and handed to `exr`'s image collector (or written)
//! in order. A batch holds a few chunks per thread, so decoding needs about one batch of
//! decompressed pixels besides the image itself.
//!
//! ZIP and ZIPS chunks are deflated and inflated here with libdeflate at level 4, what the
//! OpenEXR library uses: the files come out the library's size, in about half the time of
//! `exr`'s own `miniz_oxide` (which also makes them 5% larger). The byte layout around the
//! deflate stream (the two halves of each sample's bytes, then byte differences) is OpenEXR's.
//! Every other compression goes through `exr`.

use std::io::{Cursor, Seek, Write};

use exr::block::chunk::{
    Chunk, CompressedBlock, CompressedScanLineBlock, CompressedTileBlock, TileCoordinates,
};
use exr::block::reader::ChunksReader as _;
use exr::block::{BlockIndex, UncompressedBlock, enumerate_ordered_header_block_indices};
use exr::compression::Compression as ExrCompression;
use exr::error::{Result, UnitResult};
use exr::image::FlatImage;
use exr::image::read::image::{LayersReader as _, ReadLayers as _};
use exr::image::write::layers::{LayersWriter as _, WritableLayers as _};
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude::ReadChannels as _;
use rayon::prelude::*;

use crate::exr_file::Compression;

/// Chunks per thread in a batch: enough to keep every thread busy between two hand-overs.
const CHUNKS_PER_THREAD: usize = 8;

fn batch_size() -> usize {
    CHUNKS_PER_THREAD * rayon::current_num_threads().max(1)
}

/// Decodes every part and channel (largest resolution level, flat samples, all attributes) of
/// an EXR file held in memory, chunks decompressed in parallel.
pub(crate) fn decode(bytes: &[u8]) -> Result<FlatImage> {
    let read_layers =
        exr::prelude::read().no_deep_data().largest_resolution_level().all_channels().all_layers();
    let reader = exr::block::read(Cursor::new(bytes), false)?;
    if crate::exr_scanlines::covers(reader.headers()) {
        let chunks = reader.filter_chunks(false, |_, _, _| true)?;
        let meta = chunks.meta_data().clone();
        return crate::exr_scanlines::decode(&meta, chunks);
    }
    let mut layers = read_layers.create_layers_reader(reader.headers())?;
    let attributes = reader.headers()[0].shared_attributes.clone();
    let chunks = reader.filter_chunks(false, |meta, tile, block| layers.filter_block(meta, tile, block))?;
    let meta: MetaData = chunks.meta_data().clone();
    let mut chunks = chunks.peekable();
    while chunks.peek().is_some() {
        let batch = chunks.by_ref().take(batch_size()).collect::<Result<Vec<Chunk>>>()?;
        let blocks: Vec<Result<UncompressedBlock>> = batch
            .into_par_iter()
            .map(|chunk| UncompressedBlock::decompress_chunk(inflate_zip(chunk, &meta)?, &meta, false))
            .collect();
        for block in blocks {
            layers.read_block(&meta.headers, block?)?;
        }
    }
    Ok(FlatImage { attributes, layer_data: layers.into_layers() })
}

/// The headers `image` is written with: its own, or with every part's compression replaced.
fn headers_of(image: &FlatImage, compression: Option<Compression>) -> exr::meta::Headers {
    let headers = image.layer_data.infer_headers(&image.attributes);
    match compression {
        None => headers,
        Some(compression) => headers
            .into_iter()
            .map(|header: Header| {
                let (blocks, line_order) = (header.blocks, header.line_order);
                header.with_encoding(compression.to_exr(), blocks, line_order)
            })
            .collect(),
    }
}

/// Encodes `image` (every part with `compression` when given, else its own) to `out`, chunks
/// compressed in parallel and written in the file's line order, after the same compatibility
/// checks as `exr`'s image writer.
pub(crate) fn encode(
    image: &FlatImage,
    compression: Option<Compression>,
    out: impl Write + Seek,
) -> UnitResult {
    let headers = headers_of(image, compression);
    let layers = image.layer_data.create_writer(&headers);
    exr::block::write(out, headers, true, |meta, chunk_writer| {
        use exr::block::writer::ChunksWriter as _;
        let blocks: Vec<(usize, BlockIndex)> =
            enumerate_ordered_header_block_indices(&meta.headers).collect();
        for batch in blocks.chunks(batch_size()) {
            let chunks: Vec<Result<Chunk>> = batch
                .par_iter()
                .map(|&(_, index)| {
                    let data = layers.extract_uncompressed_block(&meta.headers, index);
                    let header = &meta.headers[index.layer];
                    if is_zip(header) {
                        zip_chunk(header, index, data)
                    } else {
                        UncompressedBlock { index, data }.compress_to_chunk(&meta.headers)
                    }
                })
                .collect();
            for (&(index_in_header, _), chunk) in batch.iter().zip(chunks) {
                chunk_writer.write_chunk(index_in_header, chunk?)?;
            }
        }
        Ok(())
    })
}

fn invalid(reason: &'static str) -> exr::error::Error {
    exr::error::Error::Invalid(reason.into())
}

/// Whether a part's chunks are ZIP or ZIPS, coded here (on little-endian machines, where the
/// samples in memory are already in the file's byte order).
fn is_zip(header: &Header) -> bool {
    cfg!(target_endian = "little")
        && matches!(header.compression, ExrCompression::ZIP1 | ExrCompression::ZIP16)
}

/// The deflate level of ZIP chunks: OpenEXR's default.
const ZIP_LEVEL: i32 = 4;

thread_local! {
    static COMPRESSOR: std::cell::RefCell<libdeflater::Compressor> = std::cell::RefCell::new(
        libdeflater::Compressor::new(libdeflater::CompressionLvl::new(ZIP_LEVEL).expect("a valid level")),
    );
    static DECOMPRESSOR: std::cell::RefCell<libdeflater::Decompressor> =
        std::cell::RefCell::new(libdeflater::Decompressor::new());
}

/// A block's bytes as ZIP stores them before deflate: the first byte of every sample, then the
/// second, then each byte as its difference to the previous one plus 128 (mod 256).
fn zip_predict(raw: &[u8]) -> Vec<u8> {
    let half = raw.len().div_ceil(2);
    let mut separated = Vec::with_capacity(raw.len());
    separated.extend(raw.iter().step_by(2));
    separated.extend(raw.iter().skip(1).step_by(2));
    debug_assert_eq!(separated.len() - half, raw.len() / 2);
    let mut previous = separated.first().copied().unwrap_or(0);
    for byte in separated.iter_mut().skip(1) {
        let current = *byte;
        *byte = current.wrapping_sub(previous).wrapping_add(128);
        previous = current;
    }
    separated
}

/// Undoes ZIP's byte differences in place (the first half of [`zip_predict`]'s inverse): the
/// bytes become the two halves of the samples.
fn undo_differences(predicted: &mut [u8]) {
    let mut previous = predicted.first().copied().unwrap_or(0);
    for byte in predicted.iter_mut().skip(1) {
        previous = previous.wrapping_add(*byte).wrapping_sub(128);
        *byte = previous;
    }
}

/// The samples' bytes from their two halves (first bytes, then second bytes): the second
/// half of [`zip_predict`]'s inverse.
fn interleave_halves(halves: &[u8]) -> Vec<u8> {
    let (first, second) = halves.split_at(halves.len().div_ceil(2));
    let mut raw = vec![0; halves.len()];
    for ((pair, a), b) in raw.chunks_exact_mut(2).zip(first).zip(second) {
        pair[0] = *a;
        pair[1] = *b;
    }
    if first.len() > second.len() {
        raw[halves.len() - 1] = first[first.len() - 1];
    }
    raw
}

/// The chunk of a ZIP block: deflated, or stored raw when deflate does not make it smaller
/// (as OpenEXR does; readers tell the two apart by the size).
fn zip_chunk(header: &Header, index: BlockIndex, raw: Vec<u8>) -> Result<Chunk> {
    let predicted = zip_predict(&raw);
    let deflated = COMPRESSOR.with_borrow_mut(|compressor| {
        let mut out = vec![0; compressor.zlib_compress_bound(predicted.len())];
        let written = compressor.zlib_compress(&predicted, &mut out).ok()?;
        out.truncate(written);
        Some(out)
    });
    let compressed_pixels_le = match deflated {
        Some(deflated) if deflated.len() < raw.len() => deflated,
        _ => raw,
    };
    let compressed_block = match header.blocks {
        BlockDescription::ScanLines => {
            let y = i32::try_from(index.pixel_position.y()).map_err(|_| invalid("block position"))?;
            CompressedBlock::ScanLine(CompressedScanLineBlock {
                y_coordinate: y + header.own_attributes.layer_position.y(),
                compressed_pixels_le,
            })
        }
        BlockDescription::Tiles(_) => CompressedBlock::Tile(CompressedTileBlock {
            coordinates: TileCoordinates {
                tile_index: index.pixel_position / header.max_block_pixel_size(),
                level_index: index.level,
            },
            compressed_pixels_le,
        }),
    };
    Ok(Chunk { layer_index: index.layer, compressed_block })
}

/// A ZIP chunk with its pixels inflated and unpredicted, which `exr` then takes as stored raw
/// (they have the block's full size); other chunks as they are.
fn inflate_zip(mut chunk: Chunk, meta: &MetaData) -> Result<Chunk> {
    if let Some(halves) = inflated_zip_halves(&chunk, meta)? {
        match &mut chunk.compressed_block {
            CompressedBlock::ScanLine(block) => block.compressed_pixels_le = interleave_halves(&halves),
            CompressedBlock::Tile(block) => block.compressed_pixels_le = interleave_halves(&halves),
            _ => {}
        }
    }
    Ok(chunk)
}

/// The pixels of a deflated ZIP chunk, inflated and with the byte differences undone: the
/// first bytes of all its samples, then their second bytes (see [`zip_predict`]). `None` for
/// other chunks, and for ZIP chunks stored raw.
pub(crate) fn inflated_zip_halves(chunk: &Chunk, meta: &MetaData) -> Result<Option<Vec<u8>>> {
    let header = meta.headers.get(chunk.layer_index).ok_or_else(|| invalid("chunk part"))?;
    if !is_zip(header) {
        return Ok(None);
    }
    let tile = header.get_block_data_indices(&chunk.compressed_block)?;
    let bounds = header.get_absolute_block_pixel_coordinates(tile)?;
    let expected = bounds.size.area() * header.channels.bytes_per_pixel;
    let pixels = match &chunk.compressed_block {
        CompressedBlock::ScanLine(block) => &block.compressed_pixels_le,
        CompressedBlock::Tile(block) => &block.compressed_pixels_le,
        _ => return Ok(None),
    };
    if pixels.len() == expected {
        return Ok(None);
    }
    let mut predicted = vec![0; expected];
    let inflated =
        DECOMPRESSOR.with_borrow_mut(|decompressor| decompressor.zlib_decompress(pixels, &mut predicted));
    match inflated {
        Ok(length) if length == expected => {
            undo_differences(&mut predicted);
            Ok(Some(predicted))
        }
        _ => Err(invalid("zlib-compressed data malformed")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_zip_predictor_inverts_for_even_and_odd_lengths() {
        for length in [0, 1, 2, 7, 64, 301] {
            let raw: Vec<u8> = (0..length).map(|i| (i * 37 % 251) as u8).collect();
            let predicted = zip_predict(&raw);
            let mut halves = predicted.clone();
            undo_differences(&mut halves);
            assert_eq!(interleave_halves(&halves), raw, "length {length}");
            if length >= 3 {
                // First the even bytes, the second one as its difference to the first.
                assert_eq!(predicted[0], raw[0]);
                assert_eq!(predicted[1], raw[2].wrapping_sub(raw[0]).wrapping_add(128));
            }
        }
    }
}
