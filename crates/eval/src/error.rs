//! The error type of the crate: what went wrong, with the failure underneath kept as the
//! [`source`](std::error::Error::source).

use std::path::PathBuf;

use interaxial_core::CoreError;
use interaxial_io::IoError;

/// Why an evaluation, a figure or a report could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A core computation refused its input.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// An image or map could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A file or folder could not be read, created or written (the path is the message).
    #[error("{}", path.display())]
    File {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The scene index `scenes.tsv` could not be read.
    #[error("cannot read the scene index {}", path.display())]
    ReadIndex {
        /// The index file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A line of the scene index is malformed.
    #[error("{}:{line}: {problem}", path.display())]
    Index {
        /// The index file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// What is wrong with it.
        problem: String,
        /// The parse failure, if any.
        #[source]
        source: Option<std::num::ParseFloatError>,
    },
    /// A scene asked for is not in the index.
    #[error("scene {name:?} is not in {} (or has no ground-truth view)", index.display())]
    UnknownScene {
        /// The scene asked for.
        name: String,
        /// The index file.
        index: PathBuf,
    },
    /// No scene has the pair and a ground-truth view asked for.
    #[error("no scene in {} has {wanted}", data.display())]
    NothingToEvaluate {
        /// The data folder.
        data: PathBuf,
        /// What was asked for, in words (`the pair view1.png, view5.png and a view at alpha [0.5]`).
        wanted: String,
    },
    /// Ground-truth disparities were asked for a pair they do not belong to.
    #[error(
        "scene {scene} has ground-truth disparities for its pair {index_left}, {index_right} only, not for \
         {left}, {right}: use matched or external disparities for another pair"
    )]
    NoGroundTruthForPair {
        /// The scene.
        scene: String,
        /// The index's left view.
        index_left: String,
        /// The index's right view.
        index_right: String,
        /// The pair asked for, left.
        left: String,
        /// The pair asked for, right.
        right: String,
    },
    /// The two views of a pair are the same.
    #[error("the pair names the view {0:?} twice")]
    SameViewTwice(String),
    /// An external disparity map is not there.
    #[error("no {side} disparity map: expected {} (or .exr, .png beside it)", expected.display())]
    MissingExternalMap {
        /// `left` or `right`.
        side: &'static str,
        /// The PFM path looked for first.
        expected: PathBuf,
    },
    /// An external disparity map is not one a map can be read from.
    #[error("{}: {problem}", path.display())]
    ExternalMap {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// The optional time file beside external maps does not hold a number.
    #[error("{}: expected a time in milliseconds, found {text:?}", path.display())]
    BadTime {
        /// The file.
        path: PathBuf,
        /// What it holds.
        text: String,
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
    /// A sidecar could not be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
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
