//! The error type of every reader and writer: each variant names the file.
//!
//! Variants carry the underlying error as their [`std::error::Error::source`] where there is
//! one (the operating system's, the `exr` decoder's, the core's), so callers can print the
//! whole chain.

use std::path::PathBuf;

/// Why a file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The file could not be opened, read or written (missing file, permissions, full disk).
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// Neither the file's first bytes nor its extension name a format this crate handles.
    #[error("{path}: unknown image format (expected .exr, .png, .jpg, .ppm/.pgm or .pfm)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The file ends before the data its header announces.
    #[error("{path}: truncated file: {reason}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What was missing.
        reason: String,
    },
    /// The file is not a valid image of its format.
    #[error("{path}: cannot decode: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        reason: String,
    },
    /// The EXR decoder or encoder reported an error.
    #[error("{path}: invalid or unsupported EXR: {source}")]
    Exr {
        /// The file.
        path: PathBuf,
        /// The `exr` crate's error.
        #[source]
        source: exr::error::Error,
    },
    /// The header announces more pixel data than the file's size can hold (a damaged or
    /// hostile file); refused before anything is allocated.
    #[error(
        "{path}: header announces {announced_bytes} bytes of pixels, more than a {file_bytes}-byte file can hold: {reason}"
    )]
    ImplausibleSize {
        /// The file.
        path: PathBuf,
        /// Decoded bytes the header claims.
        announced_bytes: u64,
        /// The file's size on disk.
        file_bytes: u64,
        /// Which limit was exceeded.
        reason: String,
    },
    /// The decoder crashed on this file; the crash was caught and turned into this error.
    #[error("{path}: damaged file: the decoder failed ({message})")]
    DecoderPanic {
        /// The file.
        path: PathBuf,
        /// The decoder's panic message.
        message: String,
    },
    /// A channel the caller asked for is not in the file.
    #[error("{path}: no channel {channel:?} (available: {available})")]
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The channel asked for.
        channel: String,
        /// The channels the file has, comma separated.
        available: String,
    },
    /// A view the caller asked for is not in the file.
    #[error("{path}: no view {view:?} (views: {available})")]
    MissingView {
        /// The file.
        path: PathBuf,
        /// The view asked for.
        view: String,
        /// The views the file has, comma separated (empty for a file without views).
        available: String,
    },
    /// Two inputs that must share a pixel grid do not.
    #[error("{path}: {what} is {found_width}x{found_height}, expected {expected_width}x{expected_height}")]
    SizeMismatch {
        /// The file whose data does not fit.
        path: PathBuf,
        /// Which data.
        what: String,
        /// Width it should have.
        expected_width: usize,
        /// Height it should have.
        expected_height: usize,
        /// Width it has.
        found_width: usize,
        /// Height it has.
        found_height: usize,
    },
    /// NaN or infinite samples where only finite values are allowed.
    #[error("{path}: {what} has {count} non-finite samples (first at x={x}, y={y})")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Which data.
        what: String,
        /// How many samples are NaN or infinite.
        count: usize,
        /// Column of the first one.
        x: usize,
        /// Row of the first one.
        y: usize,
    },
    /// The request cannot be written or read as asked (bad channel name, unsupported
    /// channel count for the format, unsupported compression…).
    #[error("{path}: {reason}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The decoded data does not fit the core's image model.
    #[error("{path}: {source}")]
    Core {
        /// The file.
        path: PathBuf,
        /// The core's reason.
        #[source]
        source: interaxial_core::CoreError,
    },
}

impl IoError {
    /// The file this error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            Self::Io { path, .. }
            | Self::UnknownFormat { path }
            | Self::Truncated { path, .. }
            | Self::Decode { path, .. }
            | Self::Exr { path, .. }
            | Self::ImplausibleSize { path, .. }
            | Self::DecoderPanic { path, .. }
            | Self::MissingChannel { path, .. }
            | Self::MissingView { path, .. }
            | Self::SizeMismatch { path, .. }
            | Self::NonFinite { path, .. }
            | Self::Unsupported { path, .. }
            | Self::Core { path, .. } => path,
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_owned(), source }
    }

    pub(crate) fn unsupported(path: &std::path::Path, reason: impl Into<String>) -> Self {
        Self::Unsupported { path: path.to_owned(), reason: reason.into() }
    }

    /// Wraps an `exr` error; end-of-file errors become [`IoError::Truncated`].
    pub(crate) fn exr(path: &std::path::Path, source: exr::error::Error) -> Self {
        match source {
            exr::error::Error::Io(source) => Self::Io { path: path.to_owned(), source },
            exr::error::Error::Invalid(ref reason) if reason.contains("missing bytes") => {
                Self::Truncated { path: path.to_owned(), reason: reason.to_string() }
            }
            source => Self::Exr { path: path.to_owned(), source },
        }
    }
}

/// `Result` with [`IoError`].
pub type Result<T> = std::result::Result<T, IoError>;
