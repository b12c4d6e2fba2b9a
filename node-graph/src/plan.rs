//! The execution plan: which nodes a frame needs, which are replaced by short-cuts, which are
//! left out and why. Decided once, before any frame is read, from the graph's structure and
//! parameters (`--explain` prints it).
//!
//! 1. Facts flow downstream: backward maps know their alpha, a confidence map built at
//!    alpha 0 or 1 is known to be zero.
//! 2. Each node decides, from those facts, whether it runs or is replaced by short-cuts
//!    (alpha 0 passes the left image through; an all-zero confidence map skips diffusion).
//! 3. Demand flows upstream from the outputs (`write` and `compare` nodes, or the requested
//!    ports): a node runs only when something that runs needs one of its outputs.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::error::{Diagnostic, ErrorKind, GraphError, Origin};
use crate::node::{Decision, Fact, PlanInput, Shortcut};
use crate::pipeline::{Graph, Source};

/// What happens to one node on every frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// It runs.
    Run,
    /// Its outputs are made by short-cuts.
    Shortcut {
        /// How.
        outputs: Vec<Shortcut>,
        /// Why.
        reason: String,
    },
    /// It is left out.
    Skip {
        /// Why.
        reason: String,
    },
}

/// The plan of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// What happens to it.
    pub action: Action,
    /// The inputs it reads (for a short-cut, only those the short-cut needs).
    pub needed_inputs: Vec<String>,
    /// The outputs something downstream needs.
    pub demanded_outputs: Vec<String>,
    /// When it can start: 0 for sources, else one more than its latest input.
    pub wave: usize,
}

/// The plan of a graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// One step per node, in graph order.
    pub steps: Vec<Step>,
    /// Nodes that run or short-cut, grouped by wave; a wave's nodes are independent.
    pub waves: Vec<Vec<usize>>,
    /// How many downstream reads each `(node, output)` gets on a frame (for freeing
    /// intermediates as soon as their last reader ran). Requested outputs count one more.
    pub readers: BTreeMap<(usize, String), usize>,
    /// The requested outputs whose values the run returns: `(node, port, "name.port" asked for)`.
    pub requested: Vec<(usize, String, String)>,
    /// Each node's inputs, with a node that repeats an earlier one (same type, parameters and
    /// inputs) replaced by that earlier node.
    pub inputs: Vec<BTreeMap<String, Source>>,
}

impl Plan {
    /// Whether node `index` runs or short-cuts.
    pub fn is_active(&self, index: usize) -> bool {
        !matches!(self.steps[index].action, Action::Skip { .. })
    }
}

/// Plans `graph`. `requested` are `node.port` outputs the caller wants returned; the graph's
/// sinks (`write`, `compare`) are outputs too when `requested` is empty or `with_sinks` is set. Errors before any frame is read
/// when the request names a missing port, when nothing would be produced, or when a node
/// uses frame numbers and the run has none.
pub fn plan(graph: &Graph, requested: &[String], with_sinks: bool) -> Result<Plan, GraphError> {
    let fail = |message: String, origin: Origin| GraphError {
        file: graph.file.clone(),
        diagnostics: vec![Diagnostic { kind: ErrorKind::Unconnected, origin, message }],
    };
    let order = topological_order(graph);
    // 0. A node that repeats an earlier one is not run twice: its readers read the first.
    let (canonical, inputs) = merge_repeats(graph, &order);
    // 1–2. Facts and decisions, upstream first.
    let mut facts: Vec<BTreeMap<String, Fact>> = vec![BTreeMap::new(); graph.nodes.len()];
    let mut decisions = Vec::with_capacity(graph.nodes.len());
    decisions.resize(graph.nodes.len(), Decision::Run);
    for &index in &order {
        let node = &graph.nodes[index];
        let input_facts: BTreeMap<String, Fact> = inputs[index]
            .iter()
            .map(|(port, source)| {
                (port.clone(), facts[source.node].get(&source.port).copied().unwrap_or_default())
            })
            .collect();
        let input = PlanInput { params: &node.params, facts: &input_facts };
        // An animated node runs on every frame, and what it gives is not known ahead.
        if node.params.is_animated() {
            continue;
        }
        let decision = node.kind.decide(&input);
        let mut output_facts: BTreeMap<String, Fact> =
            node.kind.facts(&input).into_iter().map(|(port, fact)| (port.to_owned(), fact)).collect();
        if let Decision::Shortcut { outputs, .. } = &decision {
            for shortcut in outputs {
                match shortcut {
                    Shortcut::PassThrough { output, input: from } => {
                        output_facts.insert((*output).to_owned(), input.fact(from));
                    }
                    Shortcut::Constant { output, value, .. } => {
                        let fact = Fact { alpha: None, all_zero: *value == 0.0 };
                        output_facts.insert((*output).to_owned(), fact);
                    }
                }
            }
        }
        facts[index] = output_facts;
        decisions[index] = decision;
    }

    // 3. Demand, downstream first.
    let mut seeds = vec![false; graph.nodes.len()];
    let mut requested_ports = Vec::new();
    for text in requested {
        let origin = Origin::CommandLine(format!("--output {text}"));
        let Some((name, port)) = text.split_once('.') else {
            return Err(fail(format!("`{text}`: expected `node.port`"), origin));
        };
        let Some(index) = graph.index_of(name) else {
            return Err(fail(format!("no node `{name}`"), origin));
        };
        if graph.nodes[index].declaration().output(port).is_none() {
            return Err(fail(format!("node `{name}` has no output `{port}`"), origin));
        }
        let index = canonical[index];
        seeds[index] = true;
        requested_ports.push((index, port.to_owned(), text.clone()));
    }
    if requested.is_empty() || with_sinks {
        for (index, node) in graph.nodes.iter().enumerate() {
            seeds[index] |= node.kind.is_sink();
        }
    }
    if !seeds.iter().any(|&a| a) {
        return Err(fail(
            "nothing to do: the graph has no `write` or `compare` node (or pass --output node.port)".into(),
            Origin::Graph,
        ));
    }
    // A loop through an earlier frame (`@-1`) may demand a node the pass has gone by: the
    // pass is repeated with every node found active from the start, until none is added.
    let mut demand = demand_pass(graph, &order, &inputs, &decisions, &seeds, &requested_ports);
    while demand.active != seeds {
        seeds = demand.active.clone();
        demand = demand_pass(graph, &order, &inputs, &decisions, &seeds, &requested_ports);
    }
    let Demand { active, mut demanded, readers, mut dropped_by, mut needed } = demand;

    // Frames: a node that names one file per frame needs a frame range.
    let framed = graph
        .nodes
        .iter()
        .enumerate()
        .find(|(index, node)| active[*index] && node.kind.uses_frames(&node.params));
    if let (None, Some((_, node))) = (&graph.frames, framed) {
        return Err(fail(
            format!(
                "node `{}`: its path has a frame placeholder but no frames are given (set `frames = \"1-100\"` in the file or pass --frames)",
                node.name
            ),
            node.origin.clone(),
        ));
    }

    // Several frames into one file: every frame would overwrite the last.
    let frame_count = graph.frames.as_ref().map_or(1, |range| range.frames().len());
    let fixed_output = graph.nodes.iter().enumerate().find(|(index, node)| {
        active[*index] && node.kind.writes_files() && !node.kind.uses_frames(&node.params)
    });
    if let (true, Some((_, node))) = (frame_count > 1, fixed_output) {
        return Err(fail(
            format!(
                "node `{}`: the run has {frame_count} frames but its path has no frame placeholder (`####` or `%04d`): each frame would overwrite the last",
                node.name
            ),
            node.origin.clone(),
        ));
    }

    // Waves.
    let mut wave = vec![0usize; graph.nodes.len()];
    for &index in &order {
        if !active[index] {
            continue;
        }
        wave[index] = needed[index]
            .iter()
            .filter_map(|port| inputs[index].get(port))
            .filter(|source| source.offset == 0)
            .map(|source| wave[source.node] + 1)
            .max()
            .unwrap_or(0);
    }
    let wave_count = order.iter().filter(|&&i| active[i]).map(|&i| wave[i] + 1).max().unwrap_or(0);
    let mut waves = vec![Vec::new(); wave_count];
    for &index in &order {
        if active[index] {
            waves[wave[index]].push(index);
        }
    }

    let steps = (0..graph.nodes.len())
        .map(|index| {
            let action = if !active[index] {
                let reason = if canonical[index] != index {
                    format!(
                        "same type, parameters and inputs as `{}`: its readers use that node's outputs",
                        graph.nodes[canonical[index]].name
                    )
                } else {
                    dropped_by[index].take().unwrap_or_else(|| "not needed by any output".to_owned())
                };
                Action::Skip { reason }
            } else {
                match &decisions[index] {
                    Decision::Run => Action::Run,
                    Decision::Shortcut { outputs, reason, .. } => {
                        Action::Shortcut { outputs: outputs.clone(), reason: reason.clone() }
                    }
                }
            };
            Step {
                action,
                needed_inputs: std::mem::take(&mut needed[index]),
                demanded_outputs: std::mem::take(&mut demanded[index]),
                wave: wave[index],
            }
        })
        .collect();
    Ok(Plan { steps, waves, readers, requested: requested_ports, inputs })
}

/// For each node, the first node (in `order`) that repeats it — same type, same parameters,
/// same inputs after merging — and every node's inputs rewired to those first nodes. Sinks
/// (files, reports) are never merged.
fn merge_repeats(graph: &Graph, order: &[usize]) -> (Vec<usize>, Vec<BTreeMap<String, Source>>) {
    let mut canonical: Vec<usize> = (0..graph.nodes.len()).collect();
    let mut inputs: Vec<BTreeMap<String, Source>> = vec![BTreeMap::new(); graph.nodes.len()];
    let mut firsts: Vec<usize> = Vec::new();
    for &index in order {
        let node = &graph.nodes[index];
        inputs[index] = node
            .inputs
            .iter()
            .map(|(port, source)| (port.clone(), Source { node: canonical[source.node], ..source.clone() }))
            .collect();
        if node.kind.is_sink() {
            continue;
        }
        let repeat = firsts.iter().copied().find(|&first| {
            let other = &graph.nodes[first];
            other.declaration().type_name == node.declaration().type_name
                && other.params == node.params
                && inputs[first] == inputs[index]
        });
        match repeat {
            Some(first) => canonical[index] = first,
            None => firsts.push(index),
        }
    }
    (canonical, inputs)
}

/// Which nodes run, what each needs and gives, from the nodes `seeds` marks active.
struct Demand {
    active: Vec<bool>,
    demanded: Vec<Vec<String>>,
    readers: BTreeMap<(usize, String), usize>,
    dropped_by: Vec<Option<String>>,
    needed: Vec<Vec<String>>,
}

/// One pass of demand, downstream first, from the nodes `seeds` marks active and the
/// requested outputs.
fn demand_pass(
    graph: &Graph,
    order: &[usize],
    inputs: &[BTreeMap<String, Source>],
    decisions: &[Decision],
    seeds: &[bool],
    requested: &[(usize, String, String)],
) -> Demand {
    let count = graph.nodes.len();
    let mut demand = Demand {
        active: seeds.to_vec(),
        demanded: vec![Vec::new(); count],
        readers: BTreeMap::new(),
        dropped_by: vec![None; count],
        needed: vec![Vec::new(); count],
    };
    for (index, port, _) in requested {
        push_unique(&mut demand.demanded[*index], port);
        *demand.readers.entry((*index, port.clone())).or_default() += 1;
    }
    for &index in order.iter().rev() {
        if !demand.active[index] {
            continue;
        }
        let node = &graph.nodes[index];
        let node_inputs = &inputs[index];
        let (needs, reason): (Vec<String>, Option<&str>) = match &decisions[index] {
            Decision::Run => (node_inputs.keys().cloned().collect(), None),
            Decision::Shortcut { needs, reason, .. } => (
                needs
                    .iter()
                    .filter(|port| node_inputs.contains_key(**port))
                    .map(|p| (*p).to_owned())
                    .collect(),
                Some(reason.as_str()),
            ),
        };
        for (port, source) in node_inputs {
            if needs.contains(port) {
                demand.active[source.node] = true;
                push_unique(&mut demand.demanded[source.node], &source.port);
                *demand.readers.entry((source.node, source.port.clone())).or_default() += 1;
            } else if let Some(reason) = reason {
                demand.dropped_by[source.node]
                    .get_or_insert_with(|| format!("`{}` does not need it ({reason})", node.name));
            }
        }
        demand.needed[index] = needs;
    }
    demand
}

fn push_unique(list: &mut Vec<String>, item: &str) {
    if !list.iter().any(|existing| existing == item) {
        list.push(item.to_owned());
    }
}

/// Producers before consumers of the same frame; ties in graph order. The graph of same-frame
/// references is known to be acyclic (a reference at a frame offset may close a loop).
fn topological_order(graph: &Graph) -> Vec<usize> {
    let count = graph.nodes.len();
    let same_frame =
        |node: &crate::pipeline::GraphNode| node.inputs.values().filter(|source| source.offset == 0).count();
    let mut pending: Vec<usize> = graph.nodes.iter().map(same_frame).collect();
    let mut consumers = vec![Vec::new(); count];
    for (index, node) in graph.nodes.iter().enumerate() {
        for source in node.inputs.values().filter(|source| source.offset == 0) {
            consumers[source.node].push(index);
        }
    }
    let mut ready: Vec<usize> = (0..count).filter(|&i| pending[i] == 0).collect();
    let mut order = Vec::with_capacity(count);
    while let Some(position) = ready.iter().enumerate().min_by_key(|(_, i)| **i).map(|(p, _)| p) {
        let index = ready.swap_remove(position);
        order.push(index);
        for &consumer in &consumers[index] {
            pending[consumer] -= 1;
            if pending[consumer] == 0 {
                ready.push(consumer);
            }
        }
    }
    order
}

/// The plan as text, for `--explain`: one line per node in execution order, then the nodes
/// left out, each with its reason.
pub fn explain(graph: &Graph, plan: &Plan, frame: Option<i64>) -> String {
    let mut out = String::new();
    let running = plan.steps.iter().filter(|step| step.action == Action::Run).count();
    let frame_text = frame.map_or_else(|| "the run".to_owned(), |frame| format!("frame {frame}"));
    let _ = writeln!(
        out,
        "plan for {frame_text} of {}: {running} of {} nodes run",
        graph.file,
        graph.nodes.len()
    );
    let name_width = graph.nodes.iter().map(|node| node.name.len()).max().unwrap_or(4);
    let type_width = graph.nodes.iter().map(|node| node.declaration().type_name.len()).max().unwrap_or(4);
    let mut line = |index: usize, verb: &str, detail: String| {
        let node = &graph.nodes[index];
        let _ = writeln!(
            out,
            "  {verb:<8} {:<name_width$}  {:<type_width$}  {detail}",
            node.name,
            node.declaration().type_name
        );
    };
    for (wave_index, wave) in plan.waves.iter().enumerate() {
        for &index in wave {
            let node = &graph.nodes[index];
            let step = &plan.steps[index];
            let inputs: Vec<String> = step
                .needed_inputs
                .iter()
                .filter_map(|port| {
                    plan.inputs[index].get(port).map(|source| {
                        let at = graph.nodes[source.node].name.as_str();
                        format!("{port} ← {at}.{}{}", source.port, source.at_offset())
                    })
                })
                .collect();
            let mut detail = format!("wave {wave_index}");
            if !inputs.is_empty() {
                let _ = write!(detail, "; {}", inputs.join(", "));
            }
            let settings = non_default_params(node);
            if !settings.is_empty() {
                let _ = write!(detail, "; {settings}");
            }
            if let Some(touches) = node.kind.describe(&node.params, frame, &graph.base_dir) {
                let _ = write!(detail, "; {touches}");
            }
            match &step.action {
                Action::Run => line(index, "run", detail),
                Action::Shortcut { outputs, reason } => {
                    let how: Vec<String> = outputs.iter().map(describe_shortcut).collect();
                    line(index, "shortcut", format!("{detail}; {reason}: {}", how.join(", ")));
                }
                Action::Skip { .. } => {}
            }
        }
    }
    for (index, step) in plan.steps.iter().enumerate() {
        if let Action::Skip { reason } = &step.action {
            line(index, "skip", reason.clone());
        }
    }
    out
}

/// `name = value` for every parameter that differs from its declared default (paths aside:
/// the file a node touches is shown by `describe`).
fn non_default_params(node: &crate::pipeline::GraphNode) -> String {
    use crate::declaration::{DefaultValue, ParamType};
    use crate::value::ParamValue;
    let mut settings = Vec::new();
    for param in node.declaration().params.iter() {
        let Some(value) = node.params.get(&param.name) else { continue };
        let is_default = match (&param.default, value) {
            (DefaultValue::Number(default), ParamValue::Number(value)) => default == value,
            (DefaultValue::Bool(default), ParamValue::Bool(value)) => default == value,
            (DefaultValue::Text(default), ParamValue::Text(value)) => default == value,
            _ => false,
        };
        if !is_default && param.param_type != ParamType::Path {
            settings.push(format!("{} = {value}", param.name));
        }
    }
    settings.join(", ")
}

fn describe_shortcut(shortcut: &Shortcut) -> String {
    match shortcut {
        Shortcut::PassThrough { output, input } => format!("`{output}` = input `{input}`"),
        Shortcut::Constant { output, like, value } => {
            format!("`{output}` = {value} everywhere (size of `{like}`)")
        }
    }
}
