//! Scanline EXR files decoded straight into their channels' sample vectors.
//!
//! Every chunk of a scanline part covers a known band of rows of every channel, so the
//! destination vectors are split into those bands up front (disjoint mutable slices) and each
//! chunk is decompressed and scattered into its own band in parallel on the caller's rayon
//! pool: no intermediate image, no sequential copy of every block. Samples are stored as bit
//! patterns while decoding (`u16` for halves, `u32` for floats and integers), in vectors
//! allocated zeroed (pages the kernel maps on first write, from whichever thread writes
//! them) and reinterpreted in place at the end. Rows no chunk covers stay 0, as with `exr`'s
//! own reader.
//!
//! Files this does not cover (tiles, sub-sampled channels, deep data) go through `exr`'s
//! image reader ([`crate::exr_chunks`]).

use exr::block::UncompressedBlock;
use exr::block::chunk::Chunk;
use exr::error::{Error, Result};
use exr::image::{AnyChannel, AnyChannels, Blocks, Encoding, FlatImage, FlatSamples, Layer};
use exr::meta::attribute::SampleType;
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude::{Vec2, f16};
use rayon::prelude::*;

/// A channel's samples as bit patterns while they are decoded.
enum Bits {
    Half(Vec<u16>),
    Float(Vec<u32>),
    Uint(Vec<u32>),
}

impl Bits {
    fn zeroed(sample_type: SampleType, samples: usize) -> Self {
        match sample_type {
            SampleType::F16 => Self::Half(vec![0; samples]),
            SampleType::F32 => Self::Float(vec![0; samples]),
            SampleType::U32 => Self::Uint(vec![0; samples]),
        }
    }

    /// The samples, reinterpreted in place (same size and alignment: no copy).
    fn into_samples(self) -> FlatSamples {
        match self {
            Self::Half(bits) => FlatSamples::F16(bits.into_iter().map(f16::from_bits).collect()),
            Self::Float(bits) => FlatSamples::F32(bits.into_iter().map(f32::from_bits).collect()),
            Self::Uint(bits) => FlatSamples::U32(bits),
        }
    }

    /// The channel split into bands of `band_samples` samples (the last may be shorter).
    fn bands(&mut self, band_samples: usize) -> Vec<Band<'_>> {
        match self {
            Self::Half(bits) => bits.chunks_mut(band_samples).map(Band::Half).collect(),
            Self::Float(bits) | Self::Uint(bits) => bits.chunks_mut(band_samples).map(Band::Word).collect(),
        }
    }
}

/// The rows of one channel that one chunk fills.
enum Band<'a> {
    Half(&'a mut [u16]),
    Word(&'a mut [u32]),
}

/// A block's decoded bytes: the samples in the file's order (native-endian), or, for ZIP, the
/// first bytes of all samples followed by their second bytes (interleaved while scattered).
enum Decoded<'a> {
    Plain(&'a [u8]),
    Halves(&'a [u8], &'a [u8]),
}

impl Decoded<'_> {
    fn len(&self) -> usize {
        match self {
            Self::Plain(bytes) => bytes.len(),
            Self::Halves(first, second) => first.len() + second.len(),
        }
    }
}

impl Band<'_> {
    /// Copies row `row` of this band from the decoded bytes starting at byte `start` (always
    /// even: samples have 2 or 4 bytes).
    fn fill_row(&mut self, row: usize, width: usize, decoded: &Decoded<'_>, start: usize) {
        match (self, decoded) {
            (Self::Half(band), Decoded::Plain(bytes)) => {
                let bytes = &bytes[start..start + 2 * width];
                for (sample, bytes) in
                    band[row * width..(row + 1) * width].iter_mut().zip(bytes.chunks_exact(2))
                {
                    *sample = u16::from_ne_bytes([bytes[0], bytes[1]]);
                }
            }
            (Self::Word(band), Decoded::Plain(bytes)) => {
                let bytes = &bytes[start..start + 4 * width];
                for (sample, bytes) in
                    band[row * width..(row + 1) * width].iter_mut().zip(bytes.chunks_exact(4))
                {
                    *sample = u32::from_ne_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
                }
            }
            (Self::Half(band), Decoded::Halves(first, second)) => {
                let (first, second) =
                    (&first[start / 2..start / 2 + width], &second[start / 2..start / 2 + width]);
                let row = &mut band[row * width..(row + 1) * width];
                for ((sample, &low), &high) in row.iter_mut().zip(first).zip(second) {
                    *sample = u16::from_le_bytes([low, high]);
                }
            }
            (Self::Word(band), Decoded::Halves(first, second)) => {
                let range = start / 2..start / 2 + 2 * width;
                let (first, second) = (&first[range.clone()], &second[range]);
                let row = &mut band[row * width..(row + 1) * width];
                for ((sample, low), high) in
                    row.iter_mut().zip(first.chunks_exact(2)).zip(second.chunks_exact(2))
                {
                    *sample = u32::from_le_bytes([low[0], high[0], low[1], high[1]]);
                }
            }
        }
    }

    fn rows(&self, width: usize) -> usize {
        let samples = match self {
            Self::Half(band) => band.len(),
            Self::Word(band) => band.len(),
        };
        samples / width.max(1)
    }
}

/// Whether every part is made of scanlines of full-resolution, flat channels.
pub(crate) fn covers(headers: &[Header]) -> bool {
    headers.iter().all(|header| {
        !header.deep
            && matches!(header.blocks, BlockDescription::ScanLines)
            && header.channels.list.iter().all(|channel| channel.sampling == Vec2(1, 1))
    })
}

/// One part's channels while its chunks are decoded.
struct Part {
    channels: Vec<Bits>,
}

impl Part {
    fn new(header: &Header) -> Self {
        let samples = header.layer_size.area();
        Self {
            channels: header
                .channels
                .list
                .iter()
                .map(|channel| Bits::zeroed(channel.sample_type, samples))
                .collect(),
        }
    }

    /// For each block of the part, the band of every channel it fills.
    fn blocks(&mut self, header: &Header) -> Vec<Vec<Band<'_>>> {
        let band_samples = (header.compression.scan_lines_per_block() * header.layer_size.width()).max(1);
        let block_count = header.layer_size.height().div_ceil(header.compression.scan_lines_per_block());
        let mut blocks: Vec<Vec<Band<'_>>> = (0..block_count).map(|_| Vec::new()).collect();
        for channel in &mut self.channels {
            for (block, band) in blocks.iter_mut().zip(channel.bands(band_samples)) {
                block.push(band);
            }
        }
        blocks
    }

    fn into_layer(self, header: &Header) -> Layer<AnyChannels<FlatSamples>> {
        let list = header
            .channels
            .list
            .iter()
            .zip(self.channels)
            .map(|(description, bits)| AnyChannel {
                name: description.name.clone(),
                sample_data: bits.into_samples(),
                quantize_linearly: description.quantize_linearly,
                sampling: description.sampling,
            })
            .collect();
        Layer {
            channel_data: AnyChannels { list },
            attributes: header.own_attributes.clone(),
            size: header.layer_size,
            encoding: Encoding {
                compression: header.compression,
                line_order: header.line_order,
                blocks: Blocks::ScanLines,
            },
        }
    }
}

fn invalid(reason: &'static str) -> Error {
    Error::Invalid(reason.into())
}

/// Decompresses `chunk` and scatters its rows into `bands`, one per channel in the header's
/// order.
fn decode_chunk(chunk: Chunk, meta: &MetaData, bands: &mut [Band<'_>]) -> Result<()> {
    let header = meta.headers.get(chunk.layer_index).ok_or_else(|| invalid("chunk part"))?;
    if let Some(halves) = crate::exr_chunks::inflated_zip_halves(&chunk, meta)? {
        let tile = header.get_block_data_indices(&chunk.compressed_block)?;
        let size = header.get_absolute_block_pixel_coordinates(tile)?.size;
        if halves.len() % 2 != 0 {
            return Err(invalid("decompressed data"));
        }
        let (first, second) = halves.split_at(halves.len() / 2);
        scatter(header, size, &Decoded::Halves(first, second), bands)
    } else {
        let block = UncompressedBlock::decompress_chunk(chunk, meta, false)?;
        scatter(header, block.index.pixel_size, &Decoded::Plain(&block.data), bands)
    }
}

/// Scatters a decoded block of `size` pixels into `bands`.
fn scatter(header: &Header, size: Vec2<usize>, decoded: &Decoded<'_>, bands: &mut [Band<'_>]) -> Result<()> {
    let width = header.layer_size.width();
    let rows = size.height();
    let channels = &header.channels.list;
    let row_bytes: usize =
        channels.iter().map(|channel| width * channel.sample_type.bytes_per_sample()).sum();
    if size.width() != width
        || bands.iter().any(|band| band.rows(width) != rows)
        || decoded.len() != rows * row_bytes
    {
        return Err(invalid("scan line block size"));
    }
    let mut start = 0;
    for row in 0..rows {
        for (band, channel) in bands.iter_mut().zip(channels) {
            band.fill_row(row, width, decoded, start);
            start += width * channel.sample_type.bytes_per_sample();
        }
    }
    Ok(())
}

/// Decodes every part of a scanline file (see [`covers`]) from its `chunks`, in parallel: the
/// chunks are read in file order and each is decoded on whichever thread takes it.
pub(crate) fn decode(
    meta: &MetaData,
    chunks: impl Iterator<Item = Result<Chunk>> + Send,
) -> Result<FlatImage> {
    let mut parts: Vec<Part> = meta.headers.iter().map(Part::new).collect();
    let mut blocks: Vec<Vec<Vec<Band<'_>>>> =
        parts.iter_mut().zip(meta.headers.iter()).map(|(part, header)| part.blocks(header)).collect();
    let mut destination = |chunk: Chunk| -> Result<(Chunk, Vec<Band<'_>>)> {
        let header = meta.headers.get(chunk.layer_index).ok_or_else(|| invalid("chunk part"))?;
        let block = header.get_block_data_indices(&chunk.compressed_block)?.tile_index.y();
        let bands = blocks
            .get_mut(chunk.layer_index)
            .and_then(|part| part.get_mut(block))
            .map(std::mem::take)
            .ok_or_else(|| invalid("scan line block position"))?;
        if bands.is_empty() && !header.channels.list.is_empty() {
            return Err(invalid("scan line block stored twice"));
        }
        Ok((chunk, bands))
    };
    chunks.map(|chunk| destination(chunk?)).par_bridge().try_for_each(|work| {
        let (chunk, mut bands) = work?;
        decode_chunk(chunk, meta, &mut bands)
    })?;
    let layer_data =
        parts.into_iter().zip(meta.headers.iter()).map(|(part, header)| part.into_layer(header)).collect();
    let attributes = meta.headers.first().ok_or_else(|| invalid("no part"))?.shared_attributes.clone();
    Ok(FlatImage { attributes, layer_data })
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;
    use std::path::PathBuf;

    use exr::image::{AnyChannel, AnyChannels, Encoding, FlatImage, FlatSamples, Layer};
    use exr::meta::attribute::{LineOrder, Text};
    use exr::meta::header::{ImageAttributes, LayerAttributes};
    use exr::prelude::{ReadChannels as _, ReadLayers as _};
    use exr::prelude::{Vec2, f16};

    use crate::exr_file::{Compression, Window, bits_of};

    /// `exr`'s own reader, sequential, of a file in memory: the reference.
    fn reference(bytes: &[u8]) -> FlatImage {
        exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .non_parallel()
            .from_buffered(Cursor::new(bytes))
            .unwrap()
    }

    fn assert_same_image(ours: &FlatImage, theirs: &FlatImage, what: &str) {
        assert_eq!(ours.attributes, theirs.attributes, "{what}");
        assert_eq!(ours.layer_data.len(), theirs.layer_data.len(), "{what}");
        for (ours, theirs) in ours.layer_data.iter().zip(&theirs.layer_data) {
            assert_eq!(ours.attributes, theirs.attributes, "{what}");
            assert_eq!((ours.size, ours.encoding), (theirs.size, theirs.encoding), "{what}");
            let (ours, theirs) = (&ours.channel_data.list, &theirs.channel_data.list);
            assert_eq!(ours.len(), theirs.len(), "{what}");
            for (ours, theirs) in ours.iter().zip(theirs) {
                assert_eq!(ours.name, theirs.name, "{what}");
                assert_eq!(
                    (ours.sampling, ours.quantize_linearly),
                    (theirs.sampling, theirs.quantize_linearly)
                );
                assert!(bits_of(&ours.sample_data) == bits_of(&theirs.sample_data), "{what}: {}", ours.name);
            }
        }
    }

    /// Two parts of odd sizes (not a multiple of any block height) and offset data windows,
    /// with half, float and integer channels, NaN and infinities among them.
    fn two_part_image(compression: Compression) -> FlatImage {
        let value = |i: usize| match i % 97 {
            0 => f32::NAN,
            1 => f32::INFINITY,
            k => (k as f32 - 40.0) * 0.37 + (i / 97) as f32 * 0.01,
        };
        let part = |name: &str, (width, height): (usize, usize), position: (i32, i32)| {
            let samples = width * height;
            let list = vec![
                AnyChannel::new(
                    Text::from("A"),
                    FlatSamples::F16((0..samples).map(|i| f16::from_f32(value(i))).collect()),
                ),
                AnyChannel::new(
                    Text::from("Z"),
                    FlatSamples::F32((0..samples).map(|i| value(i * 7)).collect()),
                ),
                AnyChannel::new(
                    Text::from("id"),
                    FlatSamples::U32((0..samples).map(|i| (i * 2_654_435_761) as u32).collect()),
                ),
            ];
            let encoding = Encoding {
                compression: compression.to_exr(),
                blocks: exr::image::Blocks::ScanLines,
                line_order: LineOrder::Increasing,
            };
            let mut attributes = LayerAttributes::named(Text::from(name));
            attributes.layer_position = Vec2(position.0, position.1);
            Layer::new((width, height), attributes, encoding, AnyChannels::sort(list.into()))
        };
        let display = Window { x: 0, y: 0, width: 64, height: 64 };
        FlatImage::from_layers(
            ImageAttributes::new(display.to_exr()),
            vec![part("front", (37, 41), (-3, 5)), part("back", (20, 300), (2, -7))],
        )
    }

    fn encoded(image: &FlatImage) -> Vec<u8> {
        let mut bytes = Cursor::new(Vec::new());
        crate::exr_chunks::encode(image, None, &mut bytes).unwrap();
        bytes.into_inner()
    }

    #[test]
    fn every_compression_decodes_like_the_exr_reader() {
        for compression in Compression::ALL {
            let bytes = encoded(&two_part_image(compression));
            let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(&bytes), false).unwrap();
            assert!(super::covers(&meta.headers), "{compression}: decoded here");
            let ours = crate::exr_chunks::decode(&bytes).unwrap();
            assert_same_image(&ours, &reference(&bytes), &compression.to_string());
        }
    }

    /// Every valid sample file (the shared data, when present: scanline ZIPS, PIZ).
    #[test]
    fn the_sample_files_decode_like_the_exr_reader() {
        let root = std::env::var_os("INTERAXIAL_SHARED_DATA")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
        let mut files: Vec<PathBuf> = ["openexr/Beachball", "openexr/MultiView"]
            .iter()
            .filter_map(|folder| std::fs::read_dir(root.join(folder)).ok())
            .flatten()
            .map(|entry| entry.unwrap().path())
            .filter(|path| path.extension().is_some_and(|e| e == "exr"))
            .collect();
        files.sort();
        if !root.is_dir() {
            eprintln!("shared data not found at {}: skipped", root.display());
            return;
        }
        assert!(files.len() >= 10, "{} sample files", files.len());
        for path in files {
            let bytes = std::fs::read(&path).unwrap();
            let ours = crate::exr_chunks::decode(&bytes).unwrap();
            let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(&bytes), false).unwrap();
            assert!(super::covers(&meta.headers), "{}: decoded here", path.display());
            assert_same_image(&ours, &reference(&bytes), &path.display().to_string());
        }
    }

    /// A damaged file whose second chunk claims the rows of the first is refused, not decoded
    /// half-way.
    #[test]
    fn a_block_stored_twice_is_an_error() {
        let mut bytes = encoded(&two_part_image(Compression::None));
        let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(&bytes), false).unwrap();
        let chunk_count: usize = meta.headers.iter().map(|header| header.chunk_count).sum();
        // The first chunk follows the offset tables; each chunk starts with its part number
        // (multi-part files) and its first row.
        let offset = |index: usize, bytes: &[u8]| -> usize {
            let first = bytes.len() - 1;
            let table_end = (0..first)
                .find(|&start| {
                    let value =
                        |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
                    start + 8 * chunk_count <= bytes.len() && value(start) == start + 8 * chunk_count
                })
                .unwrap();
            u64::from_le_bytes(bytes[table_end + 8 * index..table_end + 8 * index + 8].try_into().unwrap())
                as usize
        };
        let (first, second) = (offset(0, &bytes), offset(1, &bytes));
        let first_row: [u8; 4] = bytes[first + 4..first + 8].try_into().unwrap();
        bytes[second + 4..second + 8].copy_from_slice(&first_row);
        let err = crate::exr_chunks::decode(&bytes).unwrap_err();
        assert!(err.to_string().contains("stored twice"), "{err}");
    }
}
