//! Pipeline files: TOML text to a checked [`Graph`].
//!
//! ```toml
//! frames = "1001-1100"        # optional: a frame range (see `frames`)
//! threads = 2                 # optional: worker threads (0 = one per core)
//!
//! [nodes.plate]
//! type = "read"
//! path = "plates/shot010.%04d.exr"
//!
//! [nodes.disp]
//! type = "match"
//! left = "plate.left"         # an input: "<node>.<port>"
//! # previous = "plate.left@-1"  # … at a frame offset: the previous frame (see `Source::offset`)
//! right = "plate.right"
//! max_disparity = 120         # a parameter
//! ```
//!
//! A file is read into a [`GraphDescription`] ([`describe`]), each value located at its line
//! and column, then goes through the same checker as the graphs the built-in commands build
//! ([`crate::check`]): every problem — syntax, unknown node type or parameter, bad or
//! out-of-range value, a reference to a missing node or port, a type mismatch, a cycle, a
//! required input left unconnected — is reported at its line and column, all at once, before
//! any frame is read.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

pub use crate::builder::Override;
use crate::builder::{
    Entry, GraphDescription, NodeDescription, NodeType, Provenance, Role, TableEntry, Written,
};
use crate::declaration::NodeDeclaration;
use crate::error::{Diagnostic, ErrorKind, GraphError, Origin};
use crate::frames::FrameRange;
use crate::node::{Catalog, NodeKind};
use crate::value::Params;

/// Where an input's value comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source {
    /// Index of the producing node in [`Graph::nodes`].
    pub node: usize,
    /// Its output port.
    pub port: String,
    /// The frame it is read at, relative to the reader's (`"plate.left@-1"`: -1, the previous
    /// frame; 0 for a plain reference).
    pub offset: i64,
}

impl Source {
    /// The offset as written after a reference: `@-1`, `@+2`; empty for a same-frame one.
    pub fn at_offset(&self) -> String {
        match self.offset {
            0 => String::new(),
            offset => format!("@{offset:+}"),
        }
    }
}

/// The largest frame offset a reference may name (`@-64` … `@+64`).
pub const MAX_FRAME_OFFSET: i64 = 64;

/// One node of a checked graph.
#[derive(Debug, Clone)]
pub struct GraphNode {
    /// Its name (the key of its `[nodes.…]` table).
    pub name: String,
    /// Its type.
    pub kind: Arc<dyn NodeKind>,
    /// Its parameters, defaults filled in and `--set` applied.
    pub params: Params,
    /// Its connected inputs.
    pub inputs: BTreeMap<String, Source>,
    /// Where its table is.
    pub origin: Origin,
}

impl GraphNode {
    /// The node type's declaration.
    pub fn declaration(&self) -> &NodeDeclaration {
        self.kind.declaration()
    }
}

/// A checked pipeline: every reference resolved, every type matched, no cycle.
#[derive(Debug, Clone)]
pub struct Graph {
    /// The pipeline file as the user named it, or the command that built the graph (for messages).
    pub file: String,
    /// Relative paths in parameters are relative to this folder.
    pub base_dir: PathBuf,
    /// The frames to run: the file's `frames` setting (or `--frames`), which a farm task may
    /// narrow to its chunk.
    pub frames: Option<FrameRange>,
    /// The first and last frame of the shot (the file's `frames` or `--frames`, whatever a
    /// task narrows): a reference at a frame offset reads frames outside it at the nearest end.
    pub span: Option<(i64, i64)>,
    /// The file's `threads` setting.
    pub threads: Option<usize>,
    /// The nodes, in file order.
    pub nodes: Vec<GraphNode>,
}

impl Graph {
    /// The index of the node called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|node| node.name == name)
    }
}

/// How a pipeline is read: the node types it may use and the command-line overrides.
#[derive(Debug, Clone, Copy)]
pub struct LoadOptions<'a> {
    /// Node types.
    pub catalog: &'a Catalog,
    /// `--set` overrides, applied before checking.
    pub overrides: &'a [Override],
    /// `--frames`, replacing the file's `frames`.
    pub frames: Option<&'a str>,
}

/// Why a pipeline file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is read but the graph is wrong.
    #[error(transparent)]
    Graph(#[from] GraphError),
}

/// Reads and checks the pipeline file at `path`; relative paths in it are relative to its folder.
pub fn load(path: &Path, options: LoadOptions<'_>) -> Result<Graph, LoadError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| LoadError::Io { path: path.to_owned(), source })?;
    let base_dir = path.parent().map(Path::to_owned).unwrap_or_default();
    Ok(parse(&text, &path.display().to_string(), &base_dir, options)?)
}

/// Checks the pipeline `text` (named `file` in messages).
pub fn parse(text: &str, file: &str, base_dir: &Path, options: LoadOptions<'_>) -> Result<Graph, GraphError> {
    let mut description = describe(text, file, base_dir);
    if let Some(frames) = options.frames {
        let option = Provenance::Option(format!("--frames {frames}"));
        description.frames.push((Written::Text(frames.to_owned()), option));
    }
    description.overrides.extend_from_slice(options.overrides);
    description.check(options.catalog)
}

/// The pipeline `text` (named `file` in messages) as a description, each value located at its
/// line and column; what is not a pipeline at all (bad TOML, unknown settings, a node that is
/// no table or has no `type`) is among its problems.
pub fn describe(text: &str, file: &str, base_dir: &Path) -> GraphDescription {
    let mut reader = Reader { text, description: GraphDescription::new(file, base_dir) };
    match DeTable::parse(text) {
        Ok(document) => reader.document(document.get_ref()),
        Err(err) => {
            let at = reader.at(err.span().unwrap_or(0..0));
            reader.problem(ErrorKind::Syntax, at, format!("invalid TOML: {}", err.message()));
        }
    }
    reader.description
}

/// Reads a TOML document into a [`GraphDescription`].
struct Reader<'t> {
    text: &'t str,
    description: GraphDescription,
}

impl Reader<'_> {
    /// The line and column of a byte offset.
    fn at(&self, span: Range<usize>) -> Provenance {
        let before = &self.text[..span.start.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |tail| tail.chars().count()) + 1;
        Provenance::File { line, column }
    }

    fn problem(&mut self, kind: ErrorKind, at: Provenance, message: String) {
        self.description.problems.push(Diagnostic { kind, origin: at.origin(), message });
    }

    fn document(&mut self, document: &DeTable<'_>) {
        for (key, value) in sorted(document) {
            let written = (self.written(value.get_ref()), self.at(value.span()));
            match key.get_ref().as_ref() {
                "frames" => self.description.frames.push(written),
                "threads" => self.description.threads.push(written),
                "nodes" => match value.get_ref() {
                    DeValue::Table(nodes) => {
                        for (name, table) in sorted(nodes) {
                            let node = self.node(name, table);
                            self.description.nodes.push(node);
                        }
                    }
                    _ => self.problem(
                        ErrorKind::BadSetting,
                        written.1,
                        "`nodes` must be a table of node tables (`[nodes.NAME]`)".into(),
                    ),
                },
                other => {
                    let at = self.at(key.span());
                    self.problem(
                        ErrorKind::BadSetting,
                        at,
                        format!(
                            "unknown setting `{other}` (expected `frames`, `threads` or `[nodes.NAME]` tables)"
                        ),
                    );
                }
            }
        }
    }

    /// A TOML value as written (an inline table's entries each located).
    fn written(&self, value: &DeValue<'_>) -> Written {
        match value {
            DeValue::String(text) => Written::Text(text.to_string()),
            DeValue::Boolean(value) => Written::Bool(*value),
            DeValue::Integer(integer) => Written::Integer(
                i64::from_str_radix(&integer.as_str().replace('_', ""), integer.radix()).ok(),
            ),
            DeValue::Float(float) => Written::Float {
                value: float.as_str().replace('_', "").parse::<f64>().ok(),
                text: float.as_str().to_owned(),
            },
            DeValue::Table(table) => Written::Table(
                sorted(table)
                    .into_iter()
                    .map(|(key, value)| TableEntry {
                        key: key.get_ref().to_string(),
                        key_at: self.at(key.span()),
                        value: self.written(value.get_ref()),
                        value_at: self.at(value.span()),
                    })
                    .collect(),
            ),
            other => Written::Other(other.type_str().to_owned()),
        }
    }

    fn node(&mut self, name: &Spanned<Cow<'_, str>>, value: &Spanned<DeValue<'_>>) -> NodeDescription {
        let mut node = NodeDescription {
            name: name.get_ref().to_string(),
            at: self.at(name.span()),
            node_type: NodeType::Unreadable,
            entries: Vec::new(),
        };
        let DeValue::Table(table) = value.get_ref() else {
            let at = self.at(value.span());
            let message = format!("node `{}` must be a table (`[nodes.{}]`)", node.name, node.name);
            self.problem(ErrorKind::BadSetting, at, message);
            return node;
        };
        let Some((_, type_value)) = table.iter().find(|(key, _)| key.get_ref() == "type") else {
            node.node_type = NodeType::Missing;
            return node;
        };
        let type_at = self.at(type_value.span());
        let Some(type_name) = type_value.get_ref().as_str() else {
            self.problem(ErrorKind::UnknownNodeType, type_at, "`type` must be a string".into());
            return node;
        };
        node.node_type = NodeType::Named(type_name.to_owned(), type_at);
        for (key, value) in sorted(table).into_iter().filter(|(key, _)| key.get_ref() != "type") {
            node.entries.push(Entry {
                key: key.get_ref().to_string(),
                role: Role::Either,
                value: self.written(value.get_ref()),
                key_at: self.at(key.span()),
                value_at: self.at(value.span()),
            });
        }
        node
    }
}

/// Table entries in file order.
fn sorted<'a, 'd>(table: &'a DeTable<'d>) -> Vec<(&'a Spanned<Cow<'d, str>>, &'a Spanned<DeValue<'d>>)> {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(key, _)| key.span().start);
    entries
}
