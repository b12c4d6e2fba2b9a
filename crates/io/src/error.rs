//! The error type of every reader and writer: each variant names the file.

use std::path::PathBuf;

/// Why a file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The file's extension names no format this crate reads.
    #[error("{path}: unknown image format (expected .exr, .png, .jpg, .ppm/.pgm or .pfm)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The file is not a valid image of its format.
    #[error("{path}: cannot decode: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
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

/// `Result` with [`IoError`].
pub type Result<T> = std::result::Result<T, IoError>;
