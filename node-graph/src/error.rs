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

/// Why one node failed on one frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeError {
    /// The reason, naming the file or input at fault.
    pub message: String,
}

impl NodeError {
    /// A failure with this message.
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into() }
    }
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for NodeError {}

impl From<interaxial_core::CoreError> for NodeError {
    fn from(err: interaxial_core::CoreError) -> Self {
        Self::new(err.to_string())
    }
}

impl From<interaxial_io::IoError> for NodeError {
    fn from(err: interaxial_io::IoError) -> Self {
        Self::new(err.to_string())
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
