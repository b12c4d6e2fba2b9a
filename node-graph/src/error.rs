//! Errors: a bad pipeline (each problem located at its TOML line and column, or at the
//! command-line option that caused it) and a failing node at run time.

use std::fmt;

/// What kind of mistake a [`Diagnostic`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The file is not valid TOML.
    Syntax,
    /// A top-level setting is unknown or has a bad value (`frames`, `threads`).
    BadSetting,
    /// `type = "…"` names no known node type.
    UnknownNodeType,
    /// A key of a node table is neither a parameter nor an input of its type.
    UnknownParameter,
    /// A parameter has the wrong type or is not one of its choices.
    BadParameter,
    /// A numeric parameter lies outside its range.
    OutOfRange,
    /// A reference names a node that does not exist.
    MissingNode,
    /// A reference names a port its node does not have.
    MissingPort,
    /// An output feeds an input of another type.
    TypeMismatch,
    /// The nodes depend on each other in a circle.
    Cycle,
    /// A required input (or parameter) is not set.
    Unconnected,
}

/// Where a problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// 1-based line and column in the pipeline file.
    File {
        /// Line, from 1.
        line: usize,
        /// Column in characters, from 1.
        column: usize,
    },
    /// A command-line option (`--set …`, `--frames …`).
    CommandLine(String),
    /// Nowhere in particular.
    Graph,
}

/// One problem in a pipeline.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Its class.
    pub kind: ErrorKind,
    /// Where it is.
    pub origin: Origin,
    /// What is wrong, naming the node, port or parameter.
    pub message: String,
}

/// Every problem found in a pipeline, reported before any frame is read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GraphError {
    /// The pipeline file as the user named it.
    pub file: String,
    /// The problems, in file order.
    pub diagnostics: Vec<Diagnostic>,
}

impl fmt::Display for GraphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (index, diagnostic) in self.diagnostics.iter().enumerate() {
            if index > 0 {
                writeln!(f)?;
            }
            match &diagnostic.origin {
                Origin::File { line, column } => write!(f, "{}:{line}:{column}: ", self.file)?,
                Origin::CommandLine(option) => write!(f, "{option}: ")?,
                Origin::Graph => write!(f, "{}: ", self.file)?,
            }
            f.write_str(&diagnostic.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for GraphError {}

/// A boxed error of any crate, kept as the [`NodeError::source`] of a failure.
pub type BoxedError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Why one node failed on one frame. A failure caused by another error (the core's, the
/// file readers', the OpenFX host's) keeps that error as its [`source`](std::error::Error::source);
/// the message is then that error's own text, or a rewording of it.
#[derive(Debug)]
pub struct NodeError {
    /// The reason, naming the file or input at fault.
    pub message: String,
    source: Option<BoxedError>,
}

impl NodeError {
    /// A failure with this message and no underlying error.
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into(), source: None }
    }

    /// A failure caused by `source`, reading as `source` does.
    pub fn caused_by(source: impl Into<BoxedError>) -> Self {
        let source = source.into();
        Self { message: source.to_string(), source: Some(source) }
    }

    /// A failure caused by `source`, reading as `message`.
    pub fn with_source(message: impl Into<String>, source: impl Into<BoxedError>) -> Self {
        Self { message: message.into(), source: Some(source.into()) }
    }
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for NodeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source.as_deref().map(|source| source as &(dyn std::error::Error + 'static))
    }
}

impl From<interaxial_core::CoreError> for NodeError {
    fn from(err: interaxial_core::CoreError) -> Self {
        Self::caused_by(err)
    }
}

impl From<interaxial_io::IoError> for NodeError {
    fn from(err: interaxial_io::IoError) -> Self {
        Self::caused_by(err)
    }
}

/// A frame that failed: which frame, which node, why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameError {
    /// The frame (`None` for a run without frame numbers).
    pub frame: Option<i64>,
    /// The node that failed.
    pub node: String,
    /// Why.
    pub message: String,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.frame {
            Some(frame) => write!(f, "frame {frame}, node `{}`: {}", self.node, self.message),
            None => write!(f, "node `{}`: {}", self.node, self.message),
        }
    }
}

impl std::error::Error for FrameError {}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use interaxial_core::CoreError;
    use interaxial_io::IoError;

    use super::*;

    fn core_error() -> CoreError {
        interaxial_core::ParamRange::new("alpha", 0.0, 1.0).check(2.0).unwrap_err()
    }

    #[test]
    fn a_core_error_is_the_source_and_the_message() {
        let err = NodeError::from(core_error());
        assert_eq!(err.to_string(), core_error().to_string());
        let source = err.source().expect("keeps its source");
        let core = source.downcast_ref::<CoreError>().expect("the core error");
        assert!(matches!(core, CoreError::InvalidParameter { name: "alpha", .. }), "{core:?}");
    }

    #[test]
    fn an_io_error_is_the_source_and_the_message() {
        let missing = std::path::Path::new("no/such/file.exr");
        let io = interaxial_io::read_image(missing).unwrap_err();
        let text = io.to_string();
        let err = NodeError::from(io);
        assert_eq!(err.to_string(), text);
        assert!(err.source().and_then(|source| source.downcast_ref::<IoError>()).is_some());
    }

    #[test]
    fn a_reworded_failure_keeps_its_source_and_a_plain_one_has_none() {
        let err = NodeError::with_source("frame 3: alpha is wrong", core_error());
        assert_eq!(err.to_string(), "frame 3: alpha is wrong");
        assert!(err.source().and_then(|source| source.downcast_ref::<CoreError>()).is_some());
        assert!(NodeError::new("input `left` is not connected").source().is_none());
    }
}
