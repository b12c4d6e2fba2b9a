//! The plugin's failure type: an OpenFX status plus a message for the host's message suite.

use std::fmt;

use interaxial_ofx_abi::{OfxStatus, kOfxStatErrMissingHostFeature, kOfxStatFailed, status_name};

/// Why an action failed: the status returned to the host and what to tell the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    /// Returned from the action.
    pub status: OfxStatus,
    /// Shown through the message suite.
    pub message: String,
}

impl Failure {
    /// A failure with a status.
    pub fn new(status: OfxStatus, message: impl Into<String>) -> Self {
        Self { status, message: message.into() }
    }

    /// A missing host feature.
    pub fn missing(what: &str) -> Self {
        Self::new(kOfxStatErrMissingHostFeature, what)
    }

    /// An answer the host may expect, returned without a message (hosts show messages to
    /// users): e.g. "this context is not supported" to a host probing contexts.
    pub fn quiet(status: OfxStatus) -> Self {
        Self::new(status, "")
    }

    /// A failed computation (bad input, core error).
    pub fn failed(message: impl Into<String>) -> Self {
        Self::new(kOfxStatFailed, message)
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.message, status_name(self.status))
    }
}

impl From<interaxial_core::CoreError> for Failure {
    fn from(error: interaxial_core::CoreError) -> Self {
        Self::failed(error.to_string())
    }
}

/// Result of plugin code.
pub type Result<T> = std::result::Result<T, Failure>;
