//! The one checker of graph descriptions, whether read from a pipeline file or built in code:
//! unknown node types, parameters or inputs, values of the wrong type or out of range,
//! references to missing nodes or ports, type mismatches, cycles, required inputs left
//! unconnected. Every problem is reported at once, at the origin of the value at fault: a
//! value a command-line option gave (`--alpha`) in the option's own words
//! (`--alpha: 2.5 is outside [-1, 2]`).

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::builder::{
    Entry, GraphDescription, NodeDescription, NodeType, Provenance, Role, TableEntry, Written,
};
use crate::declaration::{
    AUTO, DefaultValue, NodeDeclaration, ParamDeclaration, ParamType, PortDeclaration, list_names,
};
use crate::error::{Diagnostic, ErrorKind, GraphError, Origin};
use crate::frames::FrameRange;
use crate::node::{Catalog, NodeKind};
use crate::pipeline::{Graph, GraphNode, MAX_FRAME_OFFSET, Source};
use crate::run::MAX_THREADS;
use crate::value::{Interpolation, Keys, ParamValue, Params};

/// Checks `description` against the node types of `catalog`.
pub fn check(description: &GraphDescription, catalog: &Catalog) -> Result<Graph, GraphError> {
    let mut checker = Checker { catalog, description, diagnostics: description.problems.clone() };
    let graph = checker.graph();
    if checker.diagnostics.is_empty() {
        return Ok(graph);
    }
    let mut diagnostics: Vec<Diagnostic> = Vec::with_capacity(checker.diagnostics.len());
    for diagnostic in checker.diagnostics {
        // A value given once to several nodes (`--alpha`) is one problem.
        if !diagnostics.contains(&diagnostic) {
            diagnostics.push(diagnostic);
        }
    }
    // File order first, then the command line's problems as they were found.
    diagnostics.sort_by_key(|diagnostic| match diagnostic.origin {
        Origin::File { line, column } => (0, line, column),
        _ => (1, 0, 0),
    });
    Err(GraphError { file: description.name.clone(), diagnostics })
}

/// A reference `"node.port"` (or `"node.port@-1"`) of one input.
struct Reference {
    input: String,
    node: String,
    port: String,
    offset: i64,
    at: Origin,
}

/// A node with its type resolved and its entries read, before references are resolved.
struct Read {
    name: String,
    origin: Origin,
    kind: Option<Arc<dyn NodeKind>>,
    params: Params,
    references: Vec<Reference>,
    /// Inputs whose reference could not be read (reported; not "unconnected" as well).
    unreadable: Vec<String>,
    /// Where each parameter's value came from.
    param_origins: BTreeMap<String, Origin>,
    /// Whether a required parameter is missing (its node's own checks are then left out).
    missing_param: bool,
}

/// Why a parameter value is refused, in a pipeline's words and in a command-line option's.
struct Refusal {
    kind: ErrorKind,
    /// `parameter `alpha` = 2.5 is out of range [-1, 2]`.
    message: String,
    /// `2.5 is outside [-1, 2]`.
    short: String,
}

impl Refusal {
    fn new(kind: ErrorKind, message: String) -> Self {
        Self { kind, short: message.clone(), message }
    }
}

struct Checker<'a> {
    catalog: &'a Catalog,
    description: &'a GraphDescription,
    diagnostics: Vec<Diagnostic>,
}

impl Checker<'_> {
    fn error(&mut self, kind: ErrorKind, origin: Origin, message: String) {
        self.diagnostics.push(Diagnostic { kind, origin, message });
    }

    fn graph(&mut self) -> Graph {
        let description = self.description;
        let mut graph = Graph {
            file: description.name.clone(),
            base_dir: description.base_dir.clone(),
            frames: None,
            span: None,
            threads: None,
            nodes: Vec::new(),
        };
        for (value, at) in &description.frames {
            graph.frames = self.frames_setting(value, at).or(graph.frames);
        }
        graph.span = graph.frames.as_ref().and_then(FrameRange::span);
        for (value, at) in &description.threads {
            graph.threads = self.threads_setting(value, at).or(graph.threads);
        }
        for (index, node) in description.nodes.iter().enumerate() {
            if description.nodes[..index].iter().any(|earlier| earlier.name == node.name) {
                let message = format!("node `{}` is declared twice", node.name);
                self.error(ErrorKind::BadSetting, node.at.origin(), message);
            }
        }
        let mut read: Vec<Read> = description.nodes.iter().map(|node| self.node(node)).collect();
        self.apply_overrides(&mut read);
        self.fill_defaults(&mut read);
        graph.nodes = self.resolve(&read);
        if self.diagnostics.is_empty() {
            self.find_cycles(&graph);
            self.find_later_frame_loops(&graph);
        }
        graph
    }

    fn frames_setting(&mut self, value: &Written, at: &Provenance) -> Option<FrameRange> {
        let parsed = match value {
            Written::Text(text) => FrameRange::parse(text),
            Written::Integer(integer) => {
                integer.map(FrameRange::single).ok_or_else(|| "frame number too large".into())
            }
            _ => Err("`frames` must be a string such as \"1001-1100\" or a frame number".into()),
        };
        parsed.map_err(|why| self.error(ErrorKind::BadSetting, at.origin(), why)).ok()
    }

    fn threads_setting(&mut self, value: &Written, at: &Provenance) -> Option<usize> {
        let threads = match value {
            Written::Integer(Some(integer)) => usize::try_from(*integer).ok().filter(|n| *n <= MAX_THREADS),
            _ => None,
        };
        if threads.is_none() {
            self.error(
                ErrorKind::BadSetting,
                at.origin(),
                format!("`threads` must be a whole number in [0, {MAX_THREADS}] (0 = one per core)"),
            );
        }
        threads
    }

    /// Resolves the node's type (asking a family, if its type is one) and reads its entries.
    fn node(&mut self, node: &NodeDescription) -> Read {
        let mut read = Read {
            name: node.name.clone(),
            origin: node.at.origin(),
            kind: None,
            params: Params::default(),
            references: Vec::new(),
            unreadable: Vec::new(),
            param_origins: BTreeMap::new(),
            missing_param: false,
        };
        let (type_name, type_at) = match &node.node_type {
            NodeType::Named(type_name, at) => (type_name, at),
            NodeType::Missing => {
                let message = format!(
                    "node `{}` has no `type` (one of {})",
                    node.name,
                    list_names(self.catalog.type_names())
                );
                self.error(ErrorKind::Unconnected, read.origin.clone(), message);
                return read;
            }
            NodeType::Unreadable => return read,
        };
        let family = self.catalog.find_family(type_name).map(|family| {
            let setting = |key: &str| {
                node.entries.iter().find(|entry| entry.key == key).and_then(|entry| match &entry.value {
                    Written::Text(text) => Some(text.clone()),
                    _ => None,
                })
            };
            family.resolve(&setting, &self.description.base_dir)
        });
        let kind = match family {
            Some(Ok(kind)) => Some(kind),
            Some(Err(why)) => {
                self.error(
                    ErrorKind::UnknownNodeType,
                    type_at.origin(),
                    format!("node `{}`: {why}", node.name),
                );
                return read;
            }
            None => self.catalog.find(type_name).cloned(),
        };
        let Some(kind) = kind else {
            self.error(
                ErrorKind::UnknownNodeType,
                type_at.origin(),
                format!(
                    "node `{}`: unknown node type `{type_name}` (known types: {})",
                    node.name,
                    list_names(self.catalog.type_names())
                ),
            );
            return read;
        };
        for entry in &node.entries {
            self.entry(&mut read, kind.as_ref(), entry);
        }
        read.kind = Some(kind);
        read
    }

    /// Reads one entry of a node of type `kind`: a reference, or a checked parameter value.
    fn entry(&mut self, read: &mut Read, kind: &dyn NodeKind, entry: &Entry) {
        let declaration = kind.declaration();
        let is_input = entry.role != Role::Param && declaration.input(&entry.key).is_some();
        let param = declaration.param(&entry.key).filter(|_| entry.role != Role::Input);
        if is_input {
            self.reference(read, entry);
        } else if let Some(param) = param {
            self.param(read, param, entry);
        } else {
            self.unknown_key(read, declaration, entry);
        }
    }

    fn reference(&mut self, read: &mut Read, entry: &Entry) {
        let at = entry.value_at.origin();
        let Written::Text(text) = &entry.value else {
            let message =
                format!("node `{}`: input `{}` must be a reference \"<node>.<port>\"", read.name, entry.key);
            read.unreadable.push(entry.key.clone());
            return self.error(ErrorKind::BadParameter, at, message);
        };
        match parse_reference(text) {
            Ok((node, port, offset)) => read.references.push(Reference {
                input: entry.key.clone(),
                node: node.to_owned(),
                port: port.to_owned(),
                offset,
                at,
            }),
            Err((kind, why)) => {
                read.unreadable.push(entry.key.clone());
                self.error(kind, at, format!("node `{}`: input `{}`: {why}", read.name, entry.key));
            }
        }
    }

    /// A parameter's value; a refused one is reported in the words of where it came from.
    fn param(&mut self, read: &mut Read, param: &ParamDeclaration, entry: &Entry) {
        let value = match (&param.param_type, &entry.value) {
            (ParamType::Float, Written::Table(table)) => self.keyed(&read.name, param, table),
            (_, value) => Some(param_value(param, value)),
        };
        let Some(value) = value else { return };
        match value {
            Ok(value) => {
                read.params.insert(entry.key.as_str(), value);
                read.param_origins.insert(entry.key.clone(), entry.value_at.origin());
            }
            Err(refusal) => {
                let message = match &entry.value_at {
                    Provenance::Option(_) => refusal.short,
                    _ => format!("node `{}`: {}", read.name, refusal.message),
                };
                self.error(refusal.kind, entry.value_at.origin(), message);
            }
        }
    }

    /// Keyframes written as an inline table (`{ 1001 = 0.2, 1010 = 0.5, interpolation =
    /// "constant" }`), each problem reported at its key or value; `None` when one was.
    fn keyed(
        &mut self,
        node: &str,
        param: &ParamDeclaration,
        table: &[TableEntry],
    ) -> Option<Result<ParamValue, Refusal>> {
        let mut keys = Vec::new();
        let mut interpolation = Interpolation::default();
        let mut refused = false;
        for item in table {
            let found = match item.key.as_str() {
                "interpolation" => interpolation_of(param, &item.value)
                    .map(|how| interpolation = how)
                    .map_err(|why| (&item.value_at, why)),
                _ => keyframe(param, item).map(|key| keys.push(key)),
            };
            if let Err((at, refusal)) = found {
                refused = true;
                self.error(refusal.kind, at.origin(), format!("node `{node}`: {}", refusal.message));
            }
        }
        if refused {
            return None;
        }
        let name = &param.name;
        Some(
            Keys::new(keys, interpolation)
                .map(ParamValue::Keyed)
                .map_err(|why| Refusal::new(ErrorKind::BadParameter, format!("parameter `{name}`: {why}"))),
        )
    }

    fn unknown_key(&mut self, read: &Read, declaration: &NodeDeclaration, entry: &Entry) {
        let names =
            |items: &[PortDeclaration]| or_none(list_names(items.iter().map(|port| port.name.as_ref())));
        let params = or_none(list_names(declaration.params.iter().map(|param| param.name.as_ref())));
        let (what, known) = match entry.role {
            Role::Either => (
                "parameter or input",
                format!("parameters: {params}; inputs: {}", names(&declaration.inputs)),
            ),
            Role::Param => ("parameter", format!("parameters: {params}")),
            Role::Input => ("input", format!("inputs: {}", names(&declaration.inputs))),
        };
        self.error(
            ErrorKind::UnknownParameter,
            entry.key_at.origin(),
            format!(
                "node `{}` ({}) has no {what} `{}` ({known})",
                read.name, declaration.type_name, entry.key
            ),
        );
    }

    fn apply_overrides(&mut self, read: &mut [Read]) {
        for item in &self.description.overrides {
            let entry = item.entry();
            let Some(node) = read.iter_mut().find(|node| node.name == item.node) else {
                let names = list_names(read.iter().map(|node| node.name.as_str()));
                self.error(
                    ErrorKind::MissingNode,
                    entry.value_at.origin(),
                    format!("no node `{}` (nodes: {names})", item.node),
                );
                continue;
            };
            let Some(kind) = node.kind.clone() else { continue };
            self.entry(node, kind.as_ref(), &entry);
        }
    }

    fn fill_defaults(&mut self, read: &mut [Read]) {
        for node in read.iter_mut() {
            let Some(kind) = node.kind.clone() else { continue };
            for param in kind.declaration().params.iter() {
                if node.params.get(&param.name).is_some() {
                    continue;
                }
                let value = match &param.default {
                    DefaultValue::Required => {
                        node.missing_param = true;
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

    fn resolve(&mut self, read: &[Read]) -> Vec<GraphNode> {
        let mut nodes = Vec::new();
        for node in read {
            let Some(kind) = node.kind.clone() else { continue };
            let declaration = kind.declaration();
            let inputs: BTreeMap<String, Source> = node
                .references
                .iter()
                .filter_map(|reference| Some((reference.input.clone(), self.source(read, node, reference)?)))
                .collect();
            for port in declaration.inputs.iter().filter(|port| port.required) {
                let written = node.unreadable.iter().any(|input| *input == port.name);
                if !written && !node.references.iter().any(|reference| reference.input == port.name) {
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
            let connected: Vec<&str> =
                node.references.iter().map(|reference| reference.input.as_str()).collect();
            // A node's own checks read its parameters: not when a required one is missing.
            // At every key of an animated parameter (once when none is).
            let at_keys = node.params.at_key_frames();
            let checked = match node.missing_param {
                true => Ok(()),
                false => at_keys.iter().try_for_each(|params| kind.check(&connected, params)),
            };
            if let Err(why) = checked {
                self.error(
                    ErrorKind::Unconnected,
                    node.origin.clone(),
                    format!("node `{}` ({}): {why}", node.name, declaration.type_name),
                );
            }
            let used: Vec<&str> = read
                .iter()
                .flat_map(|other| &other.references)
                .filter(|reference| reference.node == node.name)
                .map(|reference| reference.port.as_str())
                .collect();
            if let Err(why) = kind.check_outputs(&connected, &used) {
                self.error(
                    ErrorKind::Unconnected,
                    node.origin.clone(),
                    format!("node `{}` ({}): {why}", node.name, declaration.type_name),
                );
            }
            let checked = match node.missing_param {
                true => Ok(()),
                false => at_keys.iter().try_for_each(|params| kind.check_params(params)),
            };
            if let Err(problem) = checked {
                let origin = problem.param.as_ref().and_then(|param| node.param_origins.get(param));
                self.error(
                    ErrorKind::BadParameter,
                    origin.unwrap_or(&node.origin).clone(),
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

    /// The output `reference` of `node` names, when it exists and has the input's type.
    fn source(&mut self, read: &[Read], node: &Read, reference: &Reference) -> Option<Source> {
        let Reference { input, node: source_node, port: source_port, offset, at } = reference;
        let Some(source_index) = read.iter().position(|other| other.name == *source_node) else {
            self.error(
                ErrorKind::MissingNode,
                at.clone(),
                format!(
                    "node `{}`: input `{input}` refers to a missing node `{source_node}` (nodes: {})",
                    node.name,
                    list_names(read.iter().map(|other| other.name.as_str()))
                ),
            );
            return None;
        };
        let source_declaration = read[source_index].kind.as_ref()?.declaration();
        let Some(output) = source_declaration.output(source_port) else {
            self.error(
                ErrorKind::MissingPort,
                at.clone(),
                format!(
                    "node `{}`: input `{input}` refers to `{source_node}.{source_port}`, but `{source_node}` ({}) has no output `{source_port}` (outputs: {})",
                    node.name,
                    source_declaration.type_name,
                    or_none(list_names(source_declaration.outputs.iter().map(|p| p.name.as_ref())))
                ),
            );
            return None;
        };
        let wanted = node.kind.as_ref()?.declaration().input(input).map(|port| port.port_type);
        if let Some(wanted) = wanted.filter(|wanted| !output.port_type.fits(*wanted)) {
            self.error(
                ErrorKind::TypeMismatch,
                at.clone(),
                format!(
                    "node `{}`: input `{input}` takes {wanted}, but `{source_node}.{source_port}` is {}",
                    node.name, output.port_type
                ),
            );
            return None;
        }
        Some(Source { node: source_index, port: source_port.clone(), offset: *offset })
    }

    /// Reports every cycle of same-frame references once, naming its nodes in order (a loop
    /// through an earlier frame, `@-1`, is no cycle: that frame is computed first).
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
            for source in graph.nodes[index].inputs.values().filter(|source| source.offset == 0) {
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

impl Checker<'_> {
    /// Reports every reference to a later frame (`@+1`) inside a loop: the loop would need
    /// its own future, which no order of frames gives (loops may read earlier frames only).
    fn find_later_frame_loops(&mut self, graph: &Graph) {
        for (index, node) in graph.nodes.iter().enumerate() {
            for (port, source) in node.inputs.iter().filter(|(_, source)| source.offset > 0) {
                if depends_on(graph, source.node, index) {
                    let upstream = &graph.nodes[source.node];
                    let message = format!(
                        "node `{}`: input `{port}` reads `{}.{}@{:+}`, a later frame, inside a loop through `{}`: a loop may read earlier frames only (`@-1`)",
                        node.name, upstream.name, source.port, source.offset, node.name
                    );
                    self.error(ErrorKind::Cycle, node.origin.clone(), message);
                }
            }
        }
    }
}

/// Whether node `from` reads node `to`'s outputs, directly or through other nodes, at any
/// frame offset (`from == to` included).
pub(crate) fn depends_on(graph: &Graph, from: usize, to: usize) -> bool {
    let mut seen = vec![false; graph.nodes.len()];
    let mut stack = vec![from];
    while let Some(index) = stack.pop() {
        if index == to {
            return true;
        }
        if !std::mem::replace(&mut seen[index], true) {
            stack.extend(graph.nodes[index].inputs.values().map(|source| source.node));
        }
    }
    false
}

/// `"node.port"` or `"node.port@OFFSET"` (`@-1`, `@+2`, `@0`) as its parts, or why not.
fn parse_reference(text: &str) -> Result<(&str, &str, i64), (ErrorKind, String)> {
    let (reference, offset) = match text.split_once('@') {
        Some((reference, offset)) => (reference, Some(offset)),
        None => (text, None),
    };
    let malformed = || {
        (
            ErrorKind::BadParameter,
            format!("`{text}` must be a reference \"<node>.<port>\" (or \"<node>.<port>@-1\")"),
        )
    };
    let (node, port) = reference.split_once('.').ok_or_else(malformed)?;
    if node.is_empty() || port.is_empty() {
        return Err(malformed());
    }
    let Some(offset) = offset else { return Ok((node, port, 0)) };
    let digits = offset.strip_prefix(['+', '-']).unwrap_or(offset);
    if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
        let message = format!(
            "`{text}`: the frame offset `@{offset}` must be a whole number of frames, such as `@-1` (the previous frame) or `@+1`"
        );
        return Err((ErrorKind::BadParameter, message));
    }
    let value = offset.parse::<i64>().ok().filter(|value| value.abs() <= MAX_FRAME_OFFSET);
    let value = value.ok_or_else(|| {
        let message = format!(
            "`{text}`: the frame offset {offset} is outside [-{MAX_FRAME_OFFSET}, +{MAX_FRAME_OFFSET}]"
        );
        (ErrorKind::OutOfRange, message)
    })?;
    Ok((node, port, value))
}

fn or_none(names: String) -> String {
    if names.is_empty() { "none".into() } else { names }
}

/// Text typed by a user (`--set`, a host's string field) as a value of `param`: its type,
/// range and choices checked; the error names the parameter.
pub fn parse_param_text(param: &ParamDeclaration, text: &str) -> Result<ParamValue, String> {
    param_value(param, &Written::Untyped(text.trim().to_owned())).map_err(|refusal| refusal.message)
}

/// Whether `value` fits `param` (its range and choices; for an int-or-auto parameter, a
/// whole number or `auto`); the error names the parameter.
pub fn check_param_value(param: &ParamDeclaration, value: &ParamValue) -> Result<(), String> {
    check_value(param, value).map_err(|refusal| refusal.message)
}

/// A written value as a parameter of the declared type, range and choices checked.
fn param_value(param: &ParamDeclaration, value: &Written) -> Result<ParamValue, Refusal> {
    let typed = typed_value(param, value).map_err(|why| Refusal::new(ErrorKind::BadParameter, why))?;
    check_value(param, &typed)?;
    Ok(typed)
}

/// A written value read as the declared type.
fn typed_value(param: &ParamDeclaration, value: &Written) -> Result<ParamValue, String> {
    let name = &param.name;
    match (&param.param_type, value) {
        (_, Written::Untyped(text)) => untyped_value(param, text),
        (ParamType::Float, Written::Float { value, text }) => value
            .map(ParamValue::Number)
            .ok_or_else(|| format!("parameter `{name}`: `{text}` is not a number")),
        (ParamType::Float | ParamType::Int | ParamType::IntOrAuto, Written::Integer(integer)) => integer
            .map(|value| ParamValue::Number(value as f64))
            .ok_or_else(|| format!("parameter `{name}`: integer too large")),
        (ParamType::Int | ParamType::IntOrAuto, Written::Float { text, .. }) => {
            Err(format!("parameter `{name}` must be {}, not {text}", describe(&param.param_type)))
        }
        (ParamType::IntOrAuto, Written::Text(text)) => auto_value(param, text),
        (ParamType::Bool, Written::Bool(value)) => Ok(ParamValue::Bool(*value)),
        (ParamType::Text | ParamType::Path | ParamType::Choice(_), Written::Text(text)) => {
            Ok(ParamValue::Text(text.clone()))
        }
        (wanted, found) => {
            let found = crate::declaration::with_article(found.type_name());
            Err(format!("parameter `{name}` must be {}, not {found}", describe(wanted)))
        }
    }
}

/// The `interpolation` of a keyframe table.
fn interpolation_of(param: &ParamDeclaration, value: &Written) -> Result<Interpolation, Refusal> {
    let name = &param.name;
    let message = match value {
        Written::Text(word) => match Interpolation::named(word) {
            Some(how) => return Ok(how),
            None => {
                let names = list_names(Interpolation::NAMES.iter().copied());
                format!("parameter `{name}`: interpolation {word:?} is not one of {names}")
            }
        },
        other => format!(
            "parameter `{name}`: `interpolation` must be a string, not {}",
            crate::declaration::with_article(other.type_name())
        ),
    };
    Err(Refusal::new(ErrorKind::BadParameter, message))
}

/// One `frame = value` of a keyframe table, typed and checked like a plain value; a refusal
/// comes with where it is (the key or the value).
fn keyframe<'e>(
    param: &ParamDeclaration,
    item: &'e TableEntry,
) -> Result<(i64, f64), (&'e Provenance, Refusal)> {
    let frame = key_frame(param, &item.key).map_err(|why| (&item.key_at, why))?;
    let at_value = |refusal| (&item.value_at, at_key(frame, refusal));
    let value = typed_value(param, &item.value)
        .map_err(|why| at_value(Refusal::new(ErrorKind::BadParameter, why)))?;
    check_value(param, &value).map_err(at_value)?;
    match value {
        ParamValue::Number(value) => Ok((frame, value)),
        _ => Err(at_value(Refusal::new(
            ErrorKind::BadParameter,
            format!("parameter `{}` must be a number", param.name),
        ))),
    }
}

/// A refusal of the value at key `frame`, saying so.
fn at_key(frame: i64, refusal: Refusal) -> Refusal {
    Refusal { message: format!("{} (key {frame})", refusal.message), ..refusal }
}

/// A keyframe table's key as a frame number.
fn key_frame(param: &ParamDeclaration, key: &str) -> Result<i64, Refusal> {
    let name = &param.name;
    key.parse::<i64>().map_err(|_| {
        let whole = !key.is_empty() && key.trim_start_matches('-').chars().all(|c| c.is_ascii_digit());
        match whole {
            true => Refusal::new(ErrorKind::OutOfRange, format!("parameter `{name}`: key frame {key} is too large")),
            false => Refusal::new(
                ErrorKind::BadParameter,
                format!("parameter `{name}`: key `{key}` is not a frame number (keys are whole frame numbers, or `interpolation`)"),
            ),
        }
    })
}

/// Command-line text (`--set`) read as the declared type.
fn untyped_value(param: &ParamDeclaration, text: &str) -> Result<ParamValue, String> {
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
        ParamType::IntOrAuto => match text.parse::<i64>() {
            Ok(value) => Ok(ParamValue::Number(value as f64)),
            Err(_) => auto_value(param, text),
        },
        ParamType::Bool => text
            .parse::<bool>()
            .map(ParamValue::Bool)
            .map_err(|_| format!("parameter `{name}`: `{text}` is not `true` or `false`")),
        ParamType::Text | ParamType::Path | ParamType::Choice(_) => Ok(ParamValue::Text(text.to_owned())),
    }
}

/// The text of an int-or-auto parameter: [`AUTO`], or a refusal saying what it may be.
fn auto_value(param: &ParamDeclaration, text: &str) -> Result<ParamValue, String> {
    match text == AUTO {
        true => Ok(ParamValue::Text(AUTO.to_owned())),
        false => Err(format!("parameter `{}`: `{text}` is not {}", param.name, describe(&param.param_type))),
    }
}

fn describe(param_type: &ParamType) -> String {
    match param_type {
        ParamType::Float => "a number".into(),
        ParamType::Int => "a whole number".into(),
        ParamType::IntOrAuto => format!("a whole number or \"{AUTO}\""),
        ParamType::Bool => "`true` or `false`".into(),
        ParamType::Text | ParamType::Path => "a string".into(),
        ParamType::Choice(choices) => format!("one of {}", list_names(choices.iter().copied())),
    }
}

/// Range and choice checks of a typed value.
fn check_value(param: &ParamDeclaration, value: &ParamValue) -> Result<(), Refusal> {
    let name = &param.name;
    match (value, &param.param_type) {
        (ParamValue::Number(number), _) => {
            if let Some(range) = param.range.filter(|range| !range.contains(*number)) {
                return Err(Refusal {
                    kind: ErrorKind::OutOfRange,
                    message: format!("parameter `{name}` = {number} is out of range {range}"),
                    short: format!("{number} is outside {range}"),
                });
            }
            if !number.is_finite() {
                return Err(Refusal {
                    kind: ErrorKind::OutOfRange,
                    message: format!("parameter `{name}` = {number} is not finite"),
                    short: format!("{number} is not finite"),
                });
            }
            Ok(())
        }
        (ParamValue::Keyed(keys), ParamType::Float) => {
            for (frame, value) in keys.keys() {
                check_value(param, &ParamValue::Number(*value)).map_err(|refusal| Refusal {
                    message: format!("{} (key {frame})", refusal.message),
                    ..refusal
                })?;
            }
            Ok(())
        }
        (ParamValue::Keyed(_), _) => Err(Refusal::new(
            ErrorKind::BadParameter,
            format!("parameter `{name}` cannot animate: only float parameters take keyframes"),
        )),
        (ParamValue::Text(text), ParamType::Choice(choices)) if !choices.contains(&text.as_str()) => {
            let choices = list_names(choices.iter().copied());
            Err(Refusal {
                kind: ErrorKind::BadParameter,
                message: format!("parameter `{name}` = {text:?} is not one of {choices}"),
                short: format!("{text:?} is not one of {choices}"),
            })
        }
        (ParamValue::Text(text), ParamType::IntOrAuto) if text != AUTO => {
            Err(Refusal::new(ErrorKind::BadParameter, auto_value(param, text).unwrap_err()))
        }
        (ParamValue::Text(text), ParamType::Path) if text.is_empty() => Err(Refusal {
            kind: ErrorKind::BadParameter,
            message: format!("parameter `{name}` is empty"),
            short: "the path is empty".into(),
        }),
        _ => Ok(()),
    }
}
