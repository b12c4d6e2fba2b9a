//! Graph descriptions: what a pipeline says — its nodes, their types, parameters and
//! connections — before it is checked, each value with where it came from (a pipeline file's
//! line and column, a `--set`, a command-line option such as `--alpha`).
//!
//! Pipeline files are read into a [`GraphDescription`] ([`crate::pipeline`]); the built-in
//! commands build one in code with a [`GraphBuilder`]:
//!
//! ```
//! use interaxial_graph::node::Catalog;
//! use interaxial_graph::pipeline::Graph;
//!
//! let mut builder = Graph::builder("example");
//! builder.node("scene", "scene").param("width", 64).param("height", 32);
//! builder
//!     .node("maps", "backward_maps")
//!     .connect("disparity_left", "scene.disparity_left")
//!     .connect("disparity_right", "scene.disparity_right")
//!     .param("alpha", 2.5)
//!     .from_option("--alpha");
//! let err = builder.build(&Catalog::builtin()).unwrap_err();
//! assert_eq!(err.to_string(), "--alpha: 2.5 is outside [-1, 2]");
//! ```
//!
//! Both go through the one checker ([`crate::check`]), which reports every problem at its origin.

use std::path::{Path, PathBuf};

use crate::check;
use crate::error::{Diagnostic, GraphError, Origin};
use crate::node::Catalog;
use crate::pipeline::Graph;

/// Where a value of a description came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Provenance {
    /// 1-based line and column in the pipeline file.
    File {
        /// Line, from 1.
        line: usize,
        /// Column in characters, from 1.
        column: usize,
    },
    /// A `--set node.param=value` override, as typed.
    Set(String),
    /// A command-line option of a built-in command (`--alpha`, `--frames 1-10`).
    Option(String),
    /// The command that built the graph, not the user.
    Builtin,
}

impl Provenance {
    /// Where a problem with this value is reported.
    pub fn origin(&self) -> Origin {
        match self {
            Provenance::File { line, column } => Origin::File { line: *line, column: *column },
            Provenance::Set(option) | Provenance::Option(option) => Origin::CommandLine(option.clone()),
            Provenance::Builtin => Origin::Graph,
        }
    }
}

/// A value as written, before it is read as the type its parameter declares.
#[derive(Debug, Clone, PartialEq)]
pub enum Written {
    /// A string: text, a path, a choice, or an input's `"node.port"`.
    Text(String),
    /// A boolean.
    Bool(bool),
    /// A whole number; `None` when it does not fit 64 bits.
    Integer(Option<i64>),
    /// A real number and its text as written (`None` when the text is no number).
    Float {
        /// The value.
        value: Option<f64>,
        /// The text, for messages.
        text: String,
    },
    /// Command-line text (`--set`), read as whatever type the parameter declares.
    Untyped(String),
    /// An inline table (`{ 1001 = 0.2, 1010 = 0.5 }`: a float parameter's keyframes), its
    /// entries in file order.
    Table(Vec<TableEntry>),
    /// A value of no type a parameter takes (a TOML array or date), by its type's name.
    Other(String),
}

/// One `key = value` of an inline table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableEntry {
    /// The key as written.
    pub key: String,
    /// Where the key is.
    pub key_at: Provenance,
    /// The value.
    pub value: Written,
    /// Where the value is.
    pub value_at: Provenance,
}

impl Written {
    /// The type's name, for "must be …, not a …" messages (with its article: "not an integer").
    pub fn type_name(&self) -> &str {
        match self {
            Written::Text(_) | Written::Untyped(_) => "string",
            Written::Bool(_) => "boolean",
            Written::Integer(_) => "integer",
            Written::Float { .. } => "float",
            Written::Table(_) => "table",
            Written::Other(name) => name,
        }
    }
}

impl From<f64> for Written {
    fn from(value: f64) -> Self {
        Written::Float { value: Some(value), text: format!("{value:?}") }
    }
}

impl From<i64> for Written {
    fn from(value: i64) -> Self {
        Written::Integer(Some(value))
    }
}

impl From<i32> for Written {
    fn from(value: i32) -> Self {
        Written::Integer(Some(value.into()))
    }
}

impl From<usize> for Written {
    fn from(value: usize) -> Self {
        Written::Integer(i64::try_from(value).ok())
    }
}

impl From<bool> for Written {
    fn from(value: bool) -> Self {
        Written::Bool(value)
    }
}

impl From<&str> for Written {
    fn from(value: &str) -> Self {
        Written::Text(value.to_owned())
    }
}

impl From<String> for Written {
    fn from(value: String) -> Self {
        Written::Text(value)
    }
}

impl From<&Path> for Written {
    fn from(value: &Path) -> Self {
        Written::Text(value.display().to_string())
    }
}

impl From<&PathBuf> for Written {
    fn from(value: &PathBuf) -> Self {
        Written::from(value.as_path())
    }
}

/// What a node's entry sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A pipeline file's key: an input when the type has an input of that name, else a parameter.
    Either,
    /// A parameter.
    Param,
    /// An input, connected to `"node.port"`.
    Input,
}

/// One key of a node: a parameter value or an input connection.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The parameter's or input's name.
    pub key: String,
    /// Which of the two it is.
    pub role: Role,
    /// The value.
    pub value: Written,
    /// Where the key is.
    pub key_at: Provenance,
    /// Where the value is.
    pub value_at: Provenance,
}

/// The type of a described node.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeType {
    /// The type's name, and where it is.
    Named(String, Provenance),
    /// No type is given (the checker reports it).
    Missing,
    /// The type could not be read (the problem is among [`GraphDescription::problems`]).
    Unreadable,
}

/// One node as described.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeDescription {
    /// Its name.
    pub name: String,
    /// Where it is declared.
    pub at: Provenance,
    /// Its type.
    pub node_type: NodeType,
    /// Its keys, in order; a later value of a parameter replaces an earlier one.
    pub entries: Vec<Entry>,
}

/// A `--set node.param=value` override.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Override {
    /// The node's name.
    pub node: String,
    /// The parameter's name.
    pub param: String,
    /// The value as typed.
    pub value: String,
}

impl Override {
    /// Parses `node.param=value`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let malformed = || format!("`{text}`: expected `node.param=value`");
        let (key, value) = text.split_once('=').ok_or_else(malformed)?;
        let (node, param) = key.trim().split_once('.').ok_or_else(malformed)?;
        if node.is_empty() || param.is_empty() {
            return Err(malformed());
        }
        Ok(Self { node: node.to_owned(), param: param.to_owned(), value: value.trim().to_owned() })
    }

    /// The override as an entry of its node.
    pub fn entry(&self) -> Entry {
        let at = Provenance::Set(format!("--set {}.{}={}", self.node, self.param, self.value));
        Entry {
            key: self.param.clone(),
            role: Role::Param,
            value: Written::Untyped(self.value.clone()),
            key_at: at.clone(),
            value_at: at,
        }
    }
}

/// A whole pipeline as described, not yet checked.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphDescription {
    /// The pipeline's name in messages (its file, or the command that built it).
    pub name: String,
    /// Relative paths in parameters are relative to this folder.
    pub base_dir: PathBuf,
    /// Frame ranges, in order (a pipeline file's `frames`, then `--frames`); the last wins.
    pub frames: Vec<(Written, Provenance)>,
    /// Worker thread counts, in order; the last wins.
    pub threads: Vec<(Written, Provenance)>,
    /// The nodes, in order.
    pub nodes: Vec<NodeDescription>,
    /// `--set` overrides, applied after the nodes' own entries.
    pub overrides: Vec<Override>,
    /// Problems found while describing (a pipeline file's syntax, unknown settings).
    pub problems: Vec<Diagnostic>,
}

impl GraphDescription {
    /// An empty description called `name`, relative paths relative to `base_dir`.
    pub fn new(name: &str, base_dir: &Path) -> Self {
        Self {
            name: name.to_owned(),
            base_dir: base_dir.to_owned(),
            frames: Vec::new(),
            threads: Vec::new(),
            nodes: Vec::new(),
            overrides: Vec::new(),
            problems: Vec::new(),
        }
    }

    /// Checks the description: the graph, or every problem at its origin.
    pub fn check(&self, catalog: &Catalog) -> Result<Graph, GraphError> {
        check::check(self, catalog)
    }
}

/// Builds a [`GraphDescription`] in code, one node at a time; values come from the command
/// itself unless marked with [`GraphBuilder::from_option`].
#[derive(Debug, Clone)]
pub struct GraphBuilder {
    description: GraphDescription,
}

impl Graph {
    /// A builder of a graph called `name` in messages (relative paths relative to the
    /// current folder until [`GraphBuilder::base_dir`] says otherwise).
    pub fn builder(name: &str) -> GraphBuilder {
        GraphBuilder { description: GraphDescription::new(name, Path::new("")) }
    }
}

impl GraphBuilder {
    /// Relative paths in parameters are relative to `dir`.
    pub fn base_dir(&mut self, dir: &Path) -> &mut Self {
        self.description.base_dir = dir.to_owned();
        self
    }

    /// The frame range (`"1001-1100"`).
    pub fn frames(&mut self, range: &str) -> &mut Self {
        self.description.frames.push((Written::Text(range.to_owned()), Provenance::Builtin));
        self
    }

    /// Starts node `name` of type `type_name`; the following entries are its own.
    pub fn node(&mut self, name: &str, type_name: &str) -> &mut Self {
        self.description.nodes.push(NodeDescription {
            name: name.to_owned(),
            at: Provenance::Builtin,
            node_type: NodeType::Named(type_name.to_owned(), Provenance::Builtin),
            entries: Vec::new(),
        });
        self
    }

    /// Sets parameter `name` of the current node.
    pub fn param(&mut self, name: &str, value: impl Into<Written>) -> &mut Self {
        self.entry(name, Role::Param, value.into())
    }

    /// Connects input `input` of the current node to `source` (`"node.port"`).
    pub fn connect(&mut self, input: &str, source: &str) -> &mut Self {
        self.entry(input, Role::Input, Written::Text(source.to_owned()))
    }

    /// Marks the last value as given by command-line option `option` (`"--alpha"`): its
    /// problems are reported against the option.
    pub fn from_option(&mut self, option: &str) -> &mut Self {
        let last = self.description.nodes.last_mut().and_then(|node| node.entries.last_mut());
        if let Some(entry) = last {
            entry.key_at = Provenance::Option(option.to_owned());
            entry.value_at = entry.key_at.clone();
        }
        self
    }

    /// Adds `--set` overrides, applied after every node's own entries.
    pub fn overrides(&mut self, overrides: &[Override]) -> &mut Self {
        self.description.overrides.extend_from_slice(overrides);
        self
    }

    /// The description built so far.
    pub fn description(&self) -> &GraphDescription {
        &self.description
    }

    /// Checks the graph built so far.
    pub fn build(&self, catalog: &Catalog) -> Result<Graph, GraphError> {
        self.description.check(catalog)
    }

    fn entry(&mut self, key: &str, role: Role, value: Written) -> &mut Self {
        let node = self.description.nodes.last_mut().expect("GraphBuilder: `node` comes before its entries");
        node.entries.push(Entry {
            key: key.to_owned(),
            role,
            value,
            key_at: Provenance::Builtin,
            value_at: Provenance::Builtin,
        });
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_node_param_and_value() {
        let parsed = Override::parse("diffuse.scheme = paper").unwrap();
        assert_eq!(
            (parsed.node.as_str(), parsed.param.as_str(), parsed.value.as_str()),
            ("diffuse", "scheme", "paper")
        );
        assert_eq!(parsed.entry().value_at, Provenance::Set("--set diffuse.scheme=paper".into()));
        for bad in ["novalue", "node=1", ".param=1", "node.=1"] {
            assert!(Override::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn an_option_marks_only_the_last_value() {
        let mut builder = Graph::builder("test");
        builder
            .node("maps", "backward_maps")
            .connect("disparity_left", "s.d")
            .param("alpha", 0.25)
            .from_option("--alpha");
        let entries = &builder.description().nodes[0].entries;
        assert_eq!(entries[0].value_at, Provenance::Builtin);
        assert_eq!(entries[1].value_at, Provenance::Option("--alpha".into()));
        assert_eq!(entries[1].value, Written::Float { value: Some(0.25), text: "0.25".into() });
    }
}
