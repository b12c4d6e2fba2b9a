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
//! right = "plate.right"
//! max_disparity = 120         # a parameter
//! ```
//!
//! Every problem — syntax, unknown node type or parameter, bad or out-of-range value, a
//! reference to a missing node or port, a type mismatch, a cycle, a required input left
//! unconnected — is reported with its line and column, all at once, before any frame is read.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::declaration::{DefaultValue, NodeDeclaration, ParamDeclaration, ParamType, list_names};
use crate::error::{Diagnostic, ErrorKind, GraphError, Origin};
use crate::frames::FrameRange;
use crate::node::{Catalog, NodeKind};
use crate::value::{ParamValue, Params};

/// Where an input's value comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source {
    /// Index of the producing node in [`Graph::nodes`].
    pub node: usize,
    /// Its output port.
    pub port: String,
}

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
    /// The pipeline file as the user named it (for messages).
    pub file: String,
    /// Relative paths in parameters are relative to this folder.
    pub base_dir: PathBuf,
    /// The file's `frames` setting (or `--frames`).
    pub frames: Option<FrameRange>,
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
        let (key, value) =
            text.split_once('=').ok_or_else(|| format!("`{text}`: expected `node.param=value`"))?;
        let (node, param) =
            key.trim().split_once('.').ok_or_else(|| format!("`{text}`: expected `node.param=value`"))?;
        if node.is_empty() || param.is_empty() {
            return Err(format!("`{text}`: expected `node.param=value`"));
        }
        Ok(Self { node: node.to_owned(), param: param.to_owned(), value: value.trim().to_owned() })
    }

    fn option(&self) -> String {
        format!("--set {}.{}={}", self.node, self.param, self.value)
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
    let mut checker = Checker { text, diagnostics: Vec::new() };
    let mut graph = checker.check(base_dir, options);
    graph.file = file.to_owned();
    if checker.diagnostics.is_empty() {
        Ok(graph)
    } else {
        Err(GraphError { file: file.to_owned(), diagnostics: checker.diagnostics })
    }
}

/// A node table as written, before references are resolved.
struct Written {
    name: String,
    origin: Origin,
    kind: Option<Arc<dyn NodeKind>>,
    params: Params,
    references: Vec<(String, String, String, Range<usize>)>,
    param_spans: BTreeMap<String, Range<usize>>,
    overridden: BTreeMap<String, Origin>,
}

struct Checker<'t> {
    text: &'t str,
    diagnostics: Vec<Diagnostic>,
}

impl<'t> Checker<'t> {
    fn origin(&self, span: Range<usize>) -> Origin {
        let before = &self.text[..span.start.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |tail| tail.chars().count()) + 1;
        Origin::File { line, column }
    }

    fn error(&mut self, kind: ErrorKind, origin: Origin, message: String) {
        self.diagnostics.push(Diagnostic { kind, origin, message });
    }

    fn error_at(&mut self, kind: ErrorKind, span: Range<usize>, message: String) {
        let origin = self.origin(span);
        self.error(kind, origin, message);
    }

    fn check(&mut self, base_dir: &Path, options: LoadOptions<'_>) -> Graph {
        let mut graph = Graph {
            file: String::new(),
            base_dir: base_dir.to_owned(),
            frames: None,
            threads: None,
            nodes: Vec::new(),
        };
        let document = match DeTable::parse(self.text) {
            Ok(document) => document,
            Err(err) => {
                let span = err.span().unwrap_or(0..0);
                self.error_at(ErrorKind::Syntax, span, format!("invalid TOML: {}", err.message()));
                return graph;
            }
        };
        let document: &DeTable<'_> = document.get_ref();
        let mut written = Vec::new();
        for (key, value) in sorted(document) {
            match key.get_ref().as_ref() {
                "frames" => graph.frames = self.frames_setting(value),
                "threads" => graph.threads = self.threads_setting(value),
                "nodes" => match value.get_ref() {
                    DeValue::Table(nodes) => {
                        for (name, table) in sorted(nodes) {
                            written.push(self.node_table(name, table, options.catalog, base_dir));
                        }
                    }
                    _ => self.error_at(
                        ErrorKind::BadSetting,
                        value.span(),
                        "`nodes` must be a table of node tables (`[nodes.NAME]`)".into(),
                    ),
                },
                other => self.error_at(
                    ErrorKind::BadSetting,
                    key.span(),
                    format!(
                        "unknown setting `{other}` (expected `frames`, `threads` or `[nodes.NAME]` tables)"
                    ),
                ),
            }
        }
        if let Some(frames) = options.frames {
            match FrameRange::parse(frames) {
                Ok(range) => graph.frames = Some(range),
                Err(why) => {
                    self.error(ErrorKind::BadSetting, Origin::CommandLine(format!("--frames {frames}")), why)
                }
            }
        }
        self.apply_overrides(&mut written, options.overrides);
        self.fill_defaults(&mut written);
        graph.nodes = self.resolve(&written);
        if self.diagnostics.is_empty() {
            self.find_cycles(&graph);
        }
        graph
    }

    fn frames_setting(&mut self, value: &Spanned<DeValue<'_>>) -> Option<FrameRange> {
        let parsed = match value.get_ref() {
            DeValue::String(text) => FrameRange::parse(text),
            DeValue::Integer(integer) => {
                integer_value(integer).map(FrameRange::single).ok_or_else(|| "frame number too large".into())
            }
            _ => Err("`frames` must be a string such as \"1001-1100\" or a frame number".into()),
        };
        parsed.map_err(|why| self.error_at(ErrorKind::BadSetting, value.span(), why)).ok()
    }

    fn threads_setting(&mut self, value: &Spanned<DeValue<'_>>) -> Option<usize> {
        let threads = match value.get_ref() {
            DeValue::Integer(integer) => integer_value(integer).filter(|n| (0..=1024).contains(n)),
            _ => None,
        };
        if threads.is_none() {
            self.error_at(
                ErrorKind::BadSetting,
                value.span(),
                "`threads` must be a whole number in [0, 1024] (0 = one per core)".into(),
            );
        }
        threads.map(|n| n as usize)
    }

    fn node_table(
        &mut self,
        name: &Spanned<std::borrow::Cow<'_, str>>,
        value: &Spanned<DeValue<'_>>,
        catalog: &Catalog,
        base_dir: &Path,
    ) -> Written {
        let mut written = Written {
            name: name.get_ref().to_string(),
            origin: self.origin(name.span()),
            kind: None,
            params: Params::default(),
            references: Vec::new(),
            param_spans: BTreeMap::new(),
            overridden: BTreeMap::new(),
        };
        let DeValue::Table(table) = value.get_ref() else {
            self.error_at(
                ErrorKind::BadSetting,
                value.span(),
                format!("node `{}` must be a table (`[nodes.{}]`)", written.name, written.name),
            );
            return written;
        };
        let type_entry = table.iter().find(|(key, _)| key.get_ref() == "type");
        let Some((_, type_value)) = type_entry else {
            self.error_at(
                ErrorKind::Unconnected,
                name.span(),
                format!(
                    "node `{}` has no `type` (one of {})",
                    written.name,
                    list_names(catalog.type_names())
                ),
            );
            return written;
        };
        let Some(type_name) = type_value.get_ref().as_str() else {
            self.error_at(ErrorKind::UnknownNodeType, type_value.span(), "`type` must be a string".into());
            return written;
        };
        let family = catalog.find_family(type_name).map(|family| {
            let setting = |key: &str| {
                let found = table.iter().find(|(name, _)| name.get_ref() == key);
                found.and_then(|(_, value)| value.get_ref().as_str().map(str::to_owned))
            };
            family.resolve(&setting, base_dir)
        });
        let kind = match family {
            Some(Ok(kind)) => Some(kind),
            Some(Err(why)) => {
                self.error_at(
                    ErrorKind::UnknownNodeType,
                    type_value.span(),
                    format!("node `{}`: {why}", written.name),
                );
                return written;
            }
            None => catalog.find(type_name).cloned(),
        };
        let Some(kind) = kind else {
            self.error_at(
                ErrorKind::UnknownNodeType,
                type_value.span(),
                format!(
                    "node `{}`: unknown node type `{type_name}` (known types: {})",
                    written.name,
                    list_names(catalog.type_names())
                ),
            );
            return written;
        };
        for (key, value) in sorted(table) {
            let key_name = key.get_ref().as_ref();
            if key_name == "type" {
                continue;
            }
            let declaration = kind.declaration();
            if declaration.input(key_name).is_some() {
                match value.get_ref().as_str().and_then(|text| text.split_once('.')) {
                    Some((node, port)) if !node.is_empty() && !port.is_empty() => written.references.push((
                        key_name.to_owned(),
                        node.to_owned(),
                        port.to_owned(),
                        value.span(),
                    )),
                    _ => self.error_at(
                        ErrorKind::BadParameter,
                        value.span(),
                        format!(
                            "node `{}`: input `{key_name}` must be a reference \"<node>.<port>\"",
                            written.name
                        ),
                    ),
                }
            } else if let Some(param) = declaration.param(key_name) {
                match toml_param(param, value.get_ref()) {
                    Ok(parsed) => {
                        if let Err((kind, why)) = check_param(param, &parsed) {
                            self.error_at(kind, value.span(), format!("node `{}`: {why}", written.name));
                        } else {
                            written.params.insert(key_name, parsed);
                            written.param_spans.insert(key_name.to_owned(), value.span());
                        }
                    }
                    Err(why) => self.error_at(
                        ErrorKind::BadParameter,
                        value.span(),
                        format!("node `{}`: {why}", written.name),
                    ),
                }
            } else {
                self.error_at(
                    ErrorKind::UnknownParameter,
                    key.span(),
                    format!(
                        "node `{}` ({}) has no parameter or input `{key_name}` (parameters: {}; inputs: {})",
                        written.name,
                        declaration.type_name,
                        or_none(list_names(declaration.params.iter().map(|p| p.name.as_ref()))),
                        or_none(list_names(declaration.inputs.iter().map(|p| p.name.as_ref()))),
                    ),
                );
            }
        }
        written.kind = Some(kind);
        written
    }

    fn apply_overrides(&mut self, written: &mut [Written], overrides: &[Override]) {
        for item in overrides {
            let origin = Origin::CommandLine(item.option());
            let Some(node) = written.iter_mut().find(|node| node.name == item.node) else {
                let names = list_names(written.iter().map(|node| node.name.as_str()));
                self.error(
                    ErrorKind::MissingNode,
                    origin,
                    format!("no node `{}` (nodes: {names})", item.node),
                );
                continue;
            };
            let Some(kind) = node.kind.clone() else { continue };
            let Some(param) = kind.declaration().param(&item.param) else {
                let names = list_names(kind.declaration().params.iter().map(|p| p.name.as_ref()));
                self.error(
                    ErrorKind::UnknownParameter,
                    origin,
                    format!(
                        "node `{}` ({}) has no parameter `{}` (parameters: {})",
                        item.node,
                        kind.declaration().type_name,
                        item.param,
                        or_none(names)
                    ),
                );
                continue;
            };
            let checked = text_param(param, &item.value)
                .map_err(|why| (ErrorKind::BadParameter, why))
                .and_then(|value| check_param(param, &value).map(|()| value));
            match checked {
                Ok(value) => {
                    node.params.insert(item.param.clone(), value);
                    node.overridden.insert(item.param.clone(), origin);
                }
                Err((kind, why)) => self.error(kind, origin, format!("node `{}`: {why}", item.node)),
            }
        }
    }

    fn fill_defaults(&mut self, written: &mut [Written]) {
        for node in written.iter_mut() {
            let Some(kind) = node.kind.clone() else { continue };
            for param in kind.declaration().params.iter() {
                if node.params.get(&param.name).is_some() {
                    continue;
                }
                let value = match &param.default {
                    DefaultValue::Required => {
                        self.error(
                            ErrorKind::Unconnected,
                            node.origin.clone(),
                            format!(
                                "node `{}` ({}): required parameter `{}` is not set ({})",
                                node.name,
                                kind.declaration().type_name,
                                param.name,
                                param.doc
                            ),
                        );
                        continue;
                    }
                    DefaultValue::Number(value) => ParamValue::Number(*value),
                    DefaultValue::Bool(value) => ParamValue::Bool(*value),
                    DefaultValue::Text(value) => ParamValue::Text(value.to_string()),
                };
                node.params.insert(param.name.to_string(), value);
            }
        }
    }

    fn resolve(&mut self, written: &[Written]) -> Vec<GraphNode> {
        let names: Vec<&str> = written.iter().map(|node| node.name.as_str()).collect();
        let mut nodes = Vec::new();
        for node in written {
            let Some(kind) = node.kind.clone() else { continue };
            let declaration = kind.declaration();
            let mut inputs = BTreeMap::new();
            for (input, source_node, source_port, span) in &node.references {
                let Some(source_index) = names.iter().position(|name| name == source_node) else {
                    self.error_at(
                        ErrorKind::MissingNode,
                        span.clone(),
                        format!(
                            "node `{}`: input `{input}` refers to a missing node `{source_node}` (nodes: {})",
                            node.name,
                            list_names(names.iter().copied())
                        ),
                    );
                    continue;
                };
                let Some(source_kind) = written[source_index].kind.as_ref() else { continue };
                let source_declaration = source_kind.declaration();
                let Some(output) = source_declaration.output(source_port) else {
                    self.error_at(
                        ErrorKind::MissingPort,
                        span.clone(),
                        format!(
                            "node `{}`: input `{input}` refers to `{source_node}.{source_port}`, but `{source_node}` ({}) has no output `{source_port}` (outputs: {})",
                            node.name,
                            source_declaration.type_name,
                            or_none(list_names(source_declaration.outputs.iter().map(|p| p.name.as_ref())))
                        ),
                    );
                    continue;
                };
                let wanted = declaration.input(input).map(|port| port.port_type);
                if let Some(wanted) = wanted.filter(|wanted| !output.port_type.fits(*wanted)) {
                    self.error_at(
                        ErrorKind::TypeMismatch,
                        span.clone(),
                        format!(
                            "node `{}`: input `{input}` takes {wanted}, but `{source_node}.{source_port}` is {}",
                            node.name, output.port_type
                        ),
                    );
                    continue;
                }
                inputs.insert(input.clone(), Source { node: source_index, port: source_port.clone() });
            }
            for port in declaration.inputs.iter().filter(|port| port.required) {
                let written_reference = node.references.iter().any(|(input, ..)| *input == port.name);
                if !written_reference {
                    self.error(
                        ErrorKind::Unconnected,
                        node.origin.clone(),
                        format!(
                            "node `{}` ({}): required input `{}` ({}) is not connected",
                            node.name, declaration.type_name, port.name, port.port_type
                        ),
                    );
                }
            }
            let connected: Vec<&str> = node.references.iter().map(|(input, ..)| input.as_str()).collect();
            if let Err(why) = kind.check(&connected, &node.params) {
                self.error(
                    ErrorKind::Unconnected,
                    node.origin.clone(),
                    format!("node `{}` ({}): {why}", node.name, declaration.type_name),
                );
            }
            if let Err(problem) = kind.check_params(&node.params) {
                let param = problem.param.as_ref();
                let origin = match param.and_then(|param| node.overridden.get(param)) {
                    Some(option) => option.clone(),
                    None => param
                        .and_then(|param| node.param_spans.get(param))
                        .map_or_else(|| node.origin.clone(), |span| self.origin(span.clone())),
                };
                self.error(
                    ErrorKind::BadParameter,
                    origin,
                    format!("node `{}` ({}): {}", node.name, declaration.type_name, problem.message),
                );
            }
            nodes.push(GraphNode {
                name: node.name.clone(),
                kind,
                params: node.params.clone(),
                inputs,
                origin: node.origin.clone(),
            });
        }
        nodes
    }

    /// Reports every cycle once, naming its nodes in order.
    fn find_cycles(&mut self, graph: &Graph) {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        fn visit(
            graph: &Graph,
            index: usize,
            marks: &mut [Mark],
            stack: &mut Vec<usize>,
            cycles: &mut Vec<Vec<usize>>,
        ) {
            marks[index] = Mark::Open;
            stack.push(index);
            for source in graph.nodes[index].inputs.values() {
                match marks[source.node] {
                    Mark::New => visit(graph, source.node, marks, stack, cycles),
                    Mark::Open => {
                        let start = stack.iter().position(|&i| i == source.node).unwrap_or(0);
                        cycles.push(stack[start..].to_vec());
                    }
                    Mark::Done => {}
                }
            }
            stack.pop();
            marks[index] = Mark::Done;
        }
        let mut marks = vec![Mark::New; graph.nodes.len()];
        let mut cycles = Vec::new();
        for index in 0..graph.nodes.len() {
            if marks[index] == Mark::New {
                visit(graph, index, &mut marks, &mut Vec::new(), &mut cycles);
            }
        }
        for cycle in cycles {
            // The stack runs consumer → producer; show the data flow producer → consumer.
            let mut names: Vec<&str> = cycle.iter().rev().map(|&i| graph.nodes[i].name.as_str()).collect();
            names.push(names[0]);
            let first = &graph.nodes[*cycle.last().unwrap_or(&0)];
            self.error(
                ErrorKind::Cycle,
                first.origin.clone(),
                format!("cycle: {}", names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(" → ")),
            );
        }
    }
}

/// Table entries in file order.
fn sorted<'a, 'd>(
    table: &'a DeTable<'d>,
) -> Vec<(&'a Spanned<std::borrow::Cow<'d, str>>, &'a Spanned<DeValue<'d>>)> {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(key, _)| key.span().start);
    entries
}

fn or_none(names: String) -> String {
    if names.is_empty() { "none".into() } else { names }
}

fn integer_value(integer: &toml::de::DeInteger<'_>) -> Option<i64> {
    i64::from_str_radix(&integer.as_str().replace('_', ""), integer.radix()).ok()
}

/// A TOML value as a parameter of the declared type.
fn toml_param(param: &ParamDeclaration, value: &DeValue<'_>) -> Result<ParamValue, String> {
    let name = &param.name;
    match (&param.param_type, value) {
        (ParamType::Float, DeValue::Float(float)) => float
            .as_str()
            .replace('_', "")
            .parse::<f64>()
            .map(ParamValue::Number)
            .map_err(|_| format!("parameter `{name}`: `{}` is not a number", float.as_str())),
        (ParamType::Float | ParamType::Int, DeValue::Integer(integer)) => integer_value(integer)
            .map(|value| ParamValue::Number(value as f64))
            .ok_or_else(|| format!("parameter `{name}`: integer too large")),
        (ParamType::Int, DeValue::Float(float)) => {
            Err(format!("parameter `{name}` must be a whole number, not {}", float.as_str()))
        }
        (ParamType::Bool, DeValue::Boolean(value)) => Ok(ParamValue::Bool(*value)),
        (ParamType::Text | ParamType::Path | ParamType::Choice(_), DeValue::String(text)) => {
            Ok(ParamValue::Text(text.to_string()))
        }
        (wanted, found) => {
            let found = crate::declaration::with_article(found.type_str());
            Err(format!("parameter `{name}` must be {}, not {found}", describe(wanted)))
        }
    }
}

/// A `--set` text as a parameter of the declared type.
fn text_param(param: &ParamDeclaration, text: &str) -> Result<ParamValue, String> {
    let name = &param.name;
    match &param.param_type {
        ParamType::Float => text
            .parse::<f64>()
            .map(ParamValue::Number)
            .map_err(|_| format!("parameter `{name}`: `{text}` is not a number")),
        ParamType::Int => text
            .parse::<i64>()
            .map(|value| ParamValue::Number(value as f64))
            .map_err(|_| format!("parameter `{name}`: `{text}` is not a whole number")),
        ParamType::Bool => text
            .parse::<bool>()
            .map(ParamValue::Bool)
            .map_err(|_| format!("parameter `{name}`: `{text}` is not `true` or `false`")),
        ParamType::Text | ParamType::Path | ParamType::Choice(_) => Ok(ParamValue::Text(text.to_owned())),
    }
}

fn describe(param_type: &ParamType) -> String {
    match param_type {
        ParamType::Float => "a number".into(),
        ParamType::Int => "a whole number".into(),
        ParamType::Bool => "`true` or `false`".into(),
        ParamType::Text | ParamType::Path => "a string".into(),
        ParamType::Choice(choices) => format!("one of {}", list_names(choices.iter().copied())),
    }
}

/// Range and choice checks of a typed value.
fn check_param(param: &ParamDeclaration, value: &ParamValue) -> Result<(), (ErrorKind, String)> {
    let name = &param.name;
    match (value, &param.param_type) {
        (ParamValue::Number(number), _) => {
            if let Some(range) = param.range.filter(|range| !range.contains(*number)) {
                return Err((
                    ErrorKind::OutOfRange,
                    format!("parameter `{name}` = {number} is out of range {range}"),
                ));
            }
            if !number.is_finite() {
                return Err((ErrorKind::OutOfRange, format!("parameter `{name}` = {number} is not finite")));
            }
            Ok(())
        }
        (ParamValue::Text(text), ParamType::Choice(choices)) if !choices.contains(&text.as_str()) => Err((
            ErrorKind::BadParameter,
            format!("parameter `{name}` = {text:?} is not one of {}", list_names(choices.iter().copied())),
        )),
        (ParamValue::Text(text), ParamType::Path) if text.is_empty() => {
            Err((ErrorKind::BadParameter, format!("parameter `{name}` is empty")))
        }
        _ => Ok(()),
    }
}
