//! Interaxial I/O: every file a stereo pipeline reads or writes.
//!
//! - [`read_image`] / [`write_image`]: any supported file ↔ a core [`Image`] (EXR, PNG 8/16,
//!   JPEG, PPM/PGM, PFM; the format is found from the file's first bytes, then its extension).
//! - [`ColourSpace`]: a file's colour encoding (linear for EXR/PFM, sRGB for PNG/JPEG/PNM by
//!   default) and the conversion to and from the scene-linear values the pipeline works on;
//!   [`read_image`] and [`write_image`] themselves move code values unchanged.
//! - [`read_map`] / [`write_maps`]: single-channel maps (disparity, backward maps, confidence)
//!   as named EXR channels or PFM.
//! - [`ExrFile`]: an EXR file with all its parts, channels and attributes, for reading views
//!   by name and writing a file back with only some channels changed; [`multiview`] has the
//!   OpenEXR multi-view rules.
//! - [`read_stereo_frame`] / [`StereoFrame`]: one stereo EXR with Nuke disparity layers as a
//!   complete input for one frame (left, right, `d_l`, `d_r` on the display-window grid), and
//!   [`StereoFrame::write_with_new_view`] to write the result next to every untouched channel;
//!   [`write_stereo`] writes a stereo file from two views.
//!
//! Every output is written atomically (temporary file in the same folder, then rename); a
//! program that calls [`remove_temporary_files_on_termination`] removes its temporary files
//! when SIGINT or SIGTERM stops it. Only regular files are read (not devices or pipes). EXR
//! chunks are decoded and encoded in parallel on the caller's rayon pool, a file's pixels only
//! after its headers are checked against its size, and a decoder panic becomes an error:
//! damaged files give an [`IoError`] naming the file.
//!
//! One frame of a stereo shot, in and out (a stereo EXR with Nuke disparity layers written,
//! read back, and copied with a new right view):
//!
//! ```
//! use interaxial_io::{
//!     ExrWriteOptions, NukeDisparity, StereoReadOptions, StereoWriteOptions, read_stereo_frame,
//!     write_stereo,
//! };
//! use interaxial_io::{Image, Plane};
//!
//! let folder = std::env::temp_dir().join(format!("interaxial-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&folder)?;
//! let shot = folder.join("shot.0001.exr");
//! let grey = |value: f32| Image::from_planes(vec![Plane::filled(8, 4, value); 3]).unwrap();
//! let shift = Plane::filled(8, 4, 2.0);
//! let zero = Plane::filled(8, 4, 0.0);
//! let disparity = NukeDisparity { d_l: shift.clone(), d_r: shift, dy_l: zero.clone(), dy_r: zero };
//! write_stereo(&shot, &grey(0.25), &grey(0.5), Some(&disparity), &StereoWriteOptions::default())?;
//!
//! let frame = read_stereo_frame(&shot, &StereoReadOptions::default())?;
//! let read = frame.disparity.as_ref().expect("the file has Nuke disparity layers");
//! assert_eq!(read.d_l.data()[0], 2.0);
//! // … synthesize `new_right` from frame.left, frame.right, read.d_l and read.d_r …
//! let new_right = grey(0.375);
//! let out = folder.join("out.0001.exr");
//! frame.write_with_new_view(&out, &new_right, None, &ExrWriteOptions::default())?;
//! assert_eq!(read_stereo_frame(&out, &StereoReadOptions::default())?.right, new_right);
//! # std::fs::remove_dir_all(&folder)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod atomic;
mod colour;
mod error;
mod exr_chunks;
mod exr_file;
mod exr_guard;
mod exr_header;
mod exr_scanlines;
mod format;
mod motion;
pub mod multiview;
mod pfm;
mod raster;
mod stereo;
mod temporary;

pub use colour::ColourSpace;
pub use error::{IoError, Result};
pub use exr_file::{ChannelInfo, Compression, ExrFile, ExrWriteOptions, SampleType, Window};
pub use exr_header::{MAX_DISPLAY_PIXELS, MAX_DISPLAY_SIDE};
pub use format::{
    Format, PngDepth, WriteOptions, check_finite, check_size, read_image, read_map, write_image, write_maps,
};
pub use motion::{Displacement, NukeMotion, read_nuke_motion};
pub use pfm::{read_pfm, write_pfm};
pub use raster::{read_middlebury_disparity, write_png};
pub use stereo::{
    Layout, NukeDisparity, Resynthesis, StereoFrame, StereoReadOptions, StereoWriteOptions, YAxis,
    channel_kind, read_nuke_disparity, read_stereo_frame, write_stereo,
};
pub use temporary::{
    atomic_write_target, keep_on_termination, remove_on_termination, remove_temporary_files_on_termination,
};

pub use interaxial_core::{Image, Plane};
