//! The error type of the crate: what went wrong, with the failure underneath kept as the
//! [`source`](std::error::Error::source).

use std::path::PathBuf;

use interaxial_core::CoreError;

/// Why a report could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A core computation refused its input.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A file or folder could not be read, created or written (the path is the message).
    #[error("{}", path.display())]
    File {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A folder could not be created.
    #[error("cannot create {role}{}", path.display())]
    CreateFolder {
        /// What the folder is for, with a trailing space (`the report folder `), or empty.
        role: &'static str,
        /// The folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The plot could not be drawn.
    #[error("drawing the plot failed: {0}")]
    Plot(String),
    /// A failure, and what was being done when it happened.
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// The failure.
        #[source]
        source: Box<Error>,
    },
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Adds what was being done to a failure.
pub(crate) trait Context<T> {
    /// The failure wrapped in [`Error::Context`] with the text `context` returns.
    fn context_with<C: Into<String>>(self, context: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context_with<C: Into<String>>(self, context: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|err| Error::Context { context: context().into(), source: Box::new(err.into()) })
    }
}
