//! Interaxial I/O: EXR through the `exr` crate, PNG/JPEG/PNM through `image`, PFM;
//! every output written atomically (temporary file in the same folder, then rename).
//!
//! Errors name the file and what is wrong with it ([`IoError`]).
#![forbid(unsafe_code)]

mod error;
mod raster;

pub use error::{IoError, Result};
pub use raster::{read_image, read_middlebury_disparity};
