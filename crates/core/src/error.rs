//! The error type of every fallible core function.

/// Why a core computation refused its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// Two inputs that must share a size do not.
    #[error(
        "size mismatch: {what} is {found_width}x{found_height}, expected {expected_width}x{expected_height}"
    )]
    SizeMismatch {
        /// Which input has the wrong size.
        what: String,
        /// Expected width.
        expected_width: usize,
        /// Expected height.
        expected_height: usize,
        /// Actual width.
        found_width: usize,
        /// Actual height.
        found_height: usize,
    },
    /// Two images that must share a channel count do not.
    #[error("channel mismatch: {what} has {found} channels, expected {expected}")]
    ChannelMismatch {
        /// Which input has the wrong channel count.
        what: String,
        /// Expected channel count.
        expected: usize,
        /// Actual channel count.
        found: usize,
    },
    /// A parameter is outside its valid range.
    #[error("parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Parameter name, as the node declarations spell it.
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What a valid value looks like.
        reason: String,
    },
    /// An image with zero width, height or channels, or a buffer of the wrong length.
    #[error("invalid image: {0}")]
    InvalidImage(String),
}

/// `Result` with [`CoreError`].
pub type Result<T> = std::result::Result<T, CoreError>;
